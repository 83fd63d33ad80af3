"""husls_lib.reproduce: results table and figures from synthetic recordings; clear errors."""
import dataclasses
import json
from pathlib import Path
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from husls_lib import analysis as A  # noqa: E402
from husls_lib import recording as RC  # noqa: E402
from husls_lib import reproduce as RP  # noqa: E402
from husls_lib import report as RE
from husls_lib import study as ST  # noqa: E402
from husls_lib.provenance import strict_json  # noqa: E402
from test_figures import synthetic_result  # noqa: E402


@pytest.fixture(scope="module")
def results():
    """The factorial in synthetic recordings: the reach pose wobbles the CoM and skews the GRFs;
    the balancer changes nothing (so the thesis's DTW claim holds, explained by the pose)."""
    return {"baseline": synthetic_result("baseline", seeds=12),
            "static_reach": synthetic_result("static_reach", seeds=12, wobble=0.03, grf_phase=-0.6, seed=1),
            "static_reach_balanced": synthetic_result("static_reach_balanced", seeds=12, wobble=0.03,
                                                      grf_phase=-0.6, seed=3),
            "neutral": synthetic_result("neutral", seeds=12, wobble=0.003, grf_phase=-0.95, seed=2),
            "neutral_balanced": synthetic_result("neutral_balanced", seeds=12, wobble=0.003,
                                                 grf_phase=-0.95, seed=4)}


def test_tables_have_every_declared_metric_cell_and_thesis_number(results, tmp_path):
    t = ST.results_tables(results)
    assert set(t["summaries"]) == set(ST.DECLARED_METRICS)
    assert set(t["summaries"]["gcsm"]) == set(results) and "baseline" not in t["summaries"]["dtw"]
    rows = {(r["metric"], r["scenario"]): r for r in ST.results_rows(t)}
    assert rows[("dtw", "static_reach")]["thesis"] == 123.71 and rows[("dtw", "neutral_balanced")]["thesis"] == 65.54
    assert rows[("grf_error", "baseline")]["thesis"] == 8.37
    assert rows[("dtw", "static_reach")]["median"] > rows[("dtw", "neutral_balanced")]["median"] > 0
    md, csv_path = RE.write_table(t, tmp_path, note="synthetic")
    text = md.read_text()
    assert "| 123.71 |" in text and "| 65.54 |" in text and "| 1.95 |" in text  # quoted exactly
    assert "static_reach (static)" in text and "synthetic" in text and "Declared metrics" in text
    assert len(csv_path.read_text().splitlines()) == len(ST.results_rows(t)) + 1


def test_verdict_splits_pose_from_balancer(results):
    t = ST.results_tables(results)
    v = {x["claim"]: x for x in t["verdicts"]}
    assert v["dtw"]["verdict"] == "reproduced but explained by the pose"
    assert v["dtw"]["tests"]["neutral_balanced < static_reach"]["test"] == "Wilcoxon (paired)"


def _cells(rng, n=12, **means):
    """Per-trial values of the factorial's cells: a shared per-seed term plus a cell mean."""
    seed_term = rng.normal(0, 0.05, n)
    cells = {c: seed_term + means.get(c, 2.0) + rng.normal(0, 0.02, n)
             for c in ("baseline", "static_reach", "static_reach_balanced", "neutral", "neutral_balanced")}
    return cells, {c: np.arange(n) for c in cells}


@pytest.mark.parametrize("means, claim, word", [
    # the balancer carries it (balancer main effect), the pose does not
    ({"neutral_balanced": 1.0, "static_reach_balanced": 1.0}, "dtw", "reproduced"),
    # the pose carries it
    ({"neutral": 1.0, "neutral_balanced": 1.0}, "dtw", "reproduced but explained by the pose"),
    # only the combination: neither main effect alone
    ({}, "gcsm", "reproduced; neither factor alone is significant"),
    # lower than the baseline, but so is the unbalanced laden cell: the payload
    ({"baseline": 3.0}, "gcsm_baseline", "reproduced but explained by the payload"),
    # significantly the other way
    ({"static_reach": 3.0}, "grf_static", "contradicted"),
])
def test_every_verdict_branch(means, claim, word):
    cells, seeds = _cells(np.random.default_rng(1), **means)
    metric = ST.CLAIMS[claim][0]
    per = {metric: cells}
    if claim == "gcsm":  # the pair differs by -1 on every seed; the main effects split it noisily
        x = np.random.default_rng(3).normal(0, 5, 12)   # pose main = x - 0.5, balancer main = -x - 0.5
        cells.update(static_reach=np.zeros(12), neutral_balanced=-np.ones(12), static_reach_balanced=np.zeros(12),
                     neutral=2 * x)
    v = ST.verdict(per, claim, seeds)
    assert v["verdict"] == word, (v["verdict"], {k: (t["effect"], t["p_holm"]) for k, t in v["tests"].items()})
    assert word in ST.VERDICTS


def test_not_detected_and_inconclusive():
    rng = np.random.default_rng(2)
    tight = rng.normal(0, 0.0002, 30)                   # GCSM: no effect, CI far inside +-2 mm
    cells = {"neutral_balanced": 0.02 + tight, "static_reach": 0.02 + tight[::-1] * 0.5, "neutral": 0.02 + tight}
    seeds = {c: np.arange(30) for c in cells}
    v = ST.verdict({"gcsm": cells}, "gcsm", seeds)
    assert v["verdict"] == "not detected" and v["effect_low"] > -0.002
    wide = {"neutral_balanced": 0.02 + rng.normal(0, 0.01, 8), "static_reach": 0.02 + rng.normal(0, 0.01, 8)}
    v = ST.verdict({"gcsm": wide}, "gcsm", {c: np.arange(8) for c in wide})
    assert v["verdict"] == "inconclusive" and v["effect_low"] < -0.002 < 0 < v["effect_high"]


def test_classify_branches():
    assert ST.classify(-1.0, -2.0, -0.5, 0.01, -0.5) == "reproduced"
    assert ST.classify(+1.0, 0.5, 2.0, 0.01, -0.5) == "contradicted"
    assert ST.classify(0.0, -0.1, 0.1, 0.6, -0.5) == "not detected"
    assert ST.classify(-0.2, -0.9, 0.4, 0.3, -0.5) == "inconclusive"
    assert ST.classify(-1.0, -2.0, -0.5, 0.06, -0.5) == "inconclusive"  # Holm took its significance


def test_tests_use_trials_not_pooled_cycles():
    """Cycles of one trial are not independent: two scenarios with no effect, 10 trials x 24
    cycles each, pooled as independent give a 'significant' p; one median per trial does not
    (the old table pooled the cycles)."""
    rng = np.random.default_rng(0)
    a, b = rng.normal(0, 1, 10), rng.normal(0, 1, 10)          # trial effects, same distribution
    pooled_a = np.repeat(a, 24) + rng.normal(0, 0.05, 240)     # cycles share their trial's effect
    pooled_b = np.repeat(b, 24) + rng.normal(0, 0.05, 240)
    assert A.mann_whitney(pooled_a, pooled_b)[1] < 1e-6
    c = A.compare(a, b, seeds_a=np.arange(10), seeds_b=np.arange(10, 20))
    assert c["test"] == "Mann-Whitney" and c["n"] == 10 and c["p"] > 0.05


def test_figures_from_results(results, tmp_path):
    made = RP.make_figures(results, tmp_path, policies_dir=tmp_path / "no_policies")
    names = {p.stem for p in made}
    assert names == {"com_trajectories", "com_cos_distance_time", "stability_analysis",
                     "grf_phase_plane", "sl_joint_angles", "torque_demand", "factorial"}
    assert all(p.stat().st_size > 1000 for p in made)


def test_missing_scenarios_policies_and_mixed_files_raise(results, tmp_path):
    from husls_lib import recording as RC

    with pytest.raises(ValueError, match="lack the baseline"):
        ST.results_tables({"neutral": results["neutral"]})
    with pytest.raises(FileNotFoundError, match="husls_lib.train"):
        RP.reproduce(RP.ReproduceConfig(seeds=1, duration=0.1, out=str(tmp_path / "r"), figures=str(tmp_path / "f")),
                     policies_dir=tmp_path / "none", progress=False)
    short = dict(results["baseline"], meta={**results["baseline"]["meta"], "duration_s": 0.5, "seeds": [0],
                                             "sl_mass_kg": 0.0, "accurate_contacts": True, "balancer": None})
    RC.save_results(short, tmp_path / "r" / "baseline.npz")
    with pytest.raises(ValueError, match="--reuse"):
        RP.reproduce(RP.ReproduceConfig(seeds=2, duration=1.0, out=str(tmp_path / "r"), figures=str(tmp_path / "f"),
                                        reuse=True, scenarios=("baseline",)), progress=False)
    with pytest.raises(ValueError, match="shipped folder"):
        RP.reproduce(RP.ReproduceConfig(seeds=2, duration=1.0, out=str(RP.RESULTS_DIR), figures=str(tmp_path / "f")),
                     progress=False)


def test_payload_mass_is_a_factor_of_the_balancer_contrast(results, tmp_path):
    """The balancer contrast per SL mass: one row per mass and metric, its effect with a CI, a
    table section and a figure (synthetic: the balancer lowers the GCSM at 19 kg only)."""
    from husls_lib import metrics as M

    res = {c: dict(r, meta={**r["meta"], "sl_mass_kg": 25.0}) for c, r in results.items()}
    light_off = synthetic_result("neutral", seeds=12, wobble=0.003, grf_phase=-0.95, seed=7)
    light_on = synthetic_result("neutral_balanced", seeds=12, wobble=0.0005, grf_phase=-0.95, seed=8)
    heavy = {c: synthetic_result(c, seeds=12, wobble=0.003, grf_phase=-0.95, seed=9) for c in ST.MASS_CELLS}
    rows = ST.mass_effects(res, {19.0: {"neutral": light_off, "neutral_balanced": light_on}, 30.0: heavy})
    assert sorted({r["mass_kg"] for r in rows}) == [19.0, 25.0, 30.0]
    assert {r["metric"] for r in rows} == set(ST.MASS_METRICS) and len(rows) == 9
    g = {r["mass_kg"]: r for r in rows if r["metric"] == "gcsm"}
    want = np.median(M.scenario_gcsm_per_trial(light_on, 0.02) - M.scenario_gcsm_per_trial(light_off, 0.02))
    assert g[19.0]["effect_low"] <= g[19.0]["effect"] <= g[19.0]["effect_high"]
    assert np.sign(g[19.0]["effect"]) == np.sign(want) and g[30.0]["effect"] == 0.0  # identical cells: no effect
    tables = ST.results_tables(res)
    tables["mass"] = rows
    text = RE.format_markdown(tables)
    assert "## Payload mass as a factor" in text and "| 19 | gcsm |" in text and "| 30 | dtw |" in text
    from husls_lib import figures as F

    from husls_lib.writes import save_figure

    save_figure(F.mass_effect(rows), tmp_path / "m")
    assert (tmp_path / "m.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="masses 80"):
        RP.ReproduceConfig(masses=(80.0,)).validated()


def test_the_reproduce_command_round_trips():
    from husls_lib import commands as CM

    for cmd in (RP.ReproduceConfig(seeds=5, duration=2.0, masses=(), scenarios=("baseline", "neutral"), workers=1),
                RP.ReproduceConfig(reuse=True, out="runs/r2", figures="runs/f2", masses=(19.0,), workers=1)):
        assert CM.parse_command(RP.ReproduceConfig, cmd.validated().command()) == cmd
    with pytest.raises(ValueError, match="seeds 0"):
        RP.ReproduceConfig(seeds=0).validated()
    with pytest.raises(ValueError, match="seeds 2.5 .an integer.*masses 80"):  # every refusal at once
        RP.ReproduceConfig(seeds=2.5, masses=(80.0,)).validated()
    with pytest.raises(ValueError, match="the thesis's 'dynamic' is 'neutral_balanced'"):
        RP.ReproduceConfig(scenarios=("dynamic",)).validated()


def test_each_arm_controller_runs_in_the_balanced_cell(tmp_path):
    """reproduce --controllers: one balanced neutral cell per controller, each against the balancer
    off on the same seeds (the table's neutral_balanced is the thesis law); --reuse refuses a file
    of another controller."""
    import shutil

    cells = ("baseline", "neutral", "neutral_balanced")
    cfg = RP.ReproduceConfig(seeds=2, duration=1.0, masses=(), controllers=("momentum",), out=str(tmp_path / "r"),
                             figures=str(tmp_path / "f"), scenarios=cells, workers=1)
    out = RP.reproduce(cfg, progress=False)
    # one offline replay per table cell, of its seed-0 trial (husls_lib.replay)
    assert sorted(p.name for p in (tmp_path / "r" / "replays").iterdir()) == sorted(f"{c}.html" for c in cells)
    assert "neutral_balanced, seed 0" in (tmp_path / "r" / "replays" / "neutral_balanced.html").read_text()
    rows = out["tables"]["controllers"]
    assert [(r["controller"], r["metric"]) for r in rows] == [(c, m) for c in ("thesis", "momentum")
                                                              for m in ST.MASS_METRICS]
    import json

    saved = json.loads(str(np.load(tmp_path / "r" / "neutral_balanced_momentum.npz", allow_pickle=False)["meta"]))
    assert saved["controller"]["name"] == "momentum"
    assert all(r["n"] == 2 for r in rows if r["metric"] != "gcsm")  # (1 s trials hold too few gait cycles for GCSM)
    assert "## Each arm controller in unperturbed walking" in (tmp_path / "f" / "results.md").read_text()
    shutil.copy(tmp_path / "r" / "neutral_balanced_momentum.npz", tmp_path / "r" / "neutral_balanced_qp.npz")
    with pytest.raises(ValueError, match="controller='momentum'.*controller='qp'"):
        RP.reproduce(dataclasses.replace(cfg, controllers=("qp",), reuse=True), progress=False)
    with pytest.raises(ValueError, match="controllers 'thesis'"):
        RP.ReproduceConfig(controllers=("thesis",)).validated()


def _policy_sets(shifts, seed=5, trials=12):
    """One synthetic study per policy set: the balanced cell sits ``shift`` below the others (GCSM, m)."""
    rng = np.random.default_rng(seed)

    def study(shift):
        cells = ("baseline", "static_reach", "neutral_balanced")
        return {m: {c: rng.normal(1.0 + (shift if c == "neutral_balanced" else 0.0), 0.1, trials) for c in cells}
                for m in ("dtw", "gcsm", "grf_error")}
    return {f"s{k}": study(s) for k, s in enumerate(shifts)}


def test_claims_over_policy_sets_take_the_policy_as_the_unit():
    """Five policy sets that agree: the per-policy effects are the study's Hodges-Lehmann effects,
    the random-effects CI and p follow, the prediction interval stays on the claim's side, so the
    claim is reproduced; IQM and P(improvement) appear from five policies on, with the power table."""
    sets = _policy_sets([-0.5, -0.3, -0.4, -0.45, -0.35])
    rows = {r["claim"]: r for r in ST.seed_level_claims(sets)}
    g = rows["gcsm"]
    per = [A.hodges_lehmann_paired(sets[n]["gcsm"]["neutral_balanced"], sets[n]["gcsm"]["static_reach"])[0] for n in sets]
    assert list(g["per_policy"].values()) == pytest.approx(per) and g["policies"] == 5 and g["agree"] == 5
    assert g["effect_low"] < g["effect"] < g["effect_high"] < 0 and g["pi_high"] < 0.002
    assert g["verdict"] == "reproduced" and g["p_sign_flip"] == pytest.approx(1 / 16)
    assert g["smallest_p_sign_flip"] == pytest.approx(1 / 16) and g["p_improvement"] == 1.0
    assert rows["grf_static"]["verdict"] in ("inconclusive", "not detected")  # static_reach vs baseline: no effect
    text = RE.format_seed_level(list(rows.values()))
    assert "| 5 of 5 |" in text and "no exact test can give p below 0.0625" in text and "P(improvement)" in text
    assert "| gcsm | -0.002 |" in text


def test_a_claim_whose_sign_changes_with_the_policy_depends_on_the_policy():
    """Policies that disagree in sign beyond the smallest effect: "depends on the policy", whatever the
    mean; three policies get no IQM or P(improvement) and the report says p >= 0.25 is all they can give."""
    rows = {r["claim"]: r for r in ST.seed_level_claims(_policy_sets([-0.5, 0.4, -0.3, 0.5, -0.45]))}
    assert rows["gcsm"]["verdict"] == "depends on the policy" and rows["gcsm"]["pi_low"] < -0.002 < 0.002 < rows["gcsm"]["pi_high"]
    three = {r["claim"]: r for r in ST.seed_level_claims(_policy_sets([-0.5, -0.3, -0.4]))}
    assert "iqm" not in three["gcsm"] and "p_improvement" not in three["gcsm"]
    assert "no exact test can give p below 0.25" in RE.format_seed_level(list(three.values()))
    with pytest.raises(ValueError, match="need >= 2 policy sets"):
        ST.seed_level_claims(_policy_sets([-0.5]))


@pytest.mark.parametrize("prediction, p, low, word", [
    ((-0.5, 0.5), 0.001, -0.3, "depends on the policy"),   # a new policy may go either way: first
    ((-0.5, -0.1), 0.001, -0.3, "reproduced"),
    ((-0.5, 0.0015), 0.001, -0.3, "reproduced"),           # the opposite side, but within the smallest effect
    ((0.1, 0.5), 0.001, 0.2, "contradicted"),
    ((-0.0015, 0.01), 0.5, -0.001, "not detected"),
    ((-0.1, 0.001), 0.5, -0.3, "inconclusive"),
])
def test_every_branch_of_the_policy_level_verdict(prediction, p, low, word):
    effect = 0.3 if word == "contradicted" else -0.2 if p < 0.05 else (low + 0.001) / 2
    assert ST.classify(effect, low, low + 0.4, p, -0.002, prediction=prediction) == word
    assert ST.depends_on_policy(-0.002, 0.002, -0.002) and not ST.depends_on_policy(-0.0019, 0.5, -0.002)


def test_pooled_verdicts_say_when_the_pose_or_the_payload_carries_the_claim():
    """The full factorial in every set: the neutral pose lowers GCSM, the balancer does nothing, the
    laden cells sit below the baseline. Pooled over sets, dynamic vs static is "explained by the
    pose" and dynamic vs baseline "explained by the payload", as in the single-policy verdicts."""
    rng = np.random.default_rng(7)
    level = {"baseline": 1.0, "static_reach": 0.8, "static_reach_balanced": 0.8, "neutral": 0.6,
             "neutral_balanced": 0.6}

    def study():
        return {"gcsm": {c: rng.normal(v, 0.02, 15) for c, v in level.items()}}

    rows = {r["claim"]: r for r in ST.seed_level_claims({f"s{k}": study() for k in range(5)})}
    assert rows["gcsm"]["verdict"] == "reproduced but explained by the pose"
    assert rows["gcsm"]["tests"]["balancer main effect"]["p_holm"] > 0.05
    assert rows["gcsm_baseline"]["verdict"] == "reproduced but explained by the payload"
    text = RE.format_seed_level(list(rows.values()))
    assert "| gcsm | pose main effect |" in text and "payload alone" in text


def _ship_seeds_refusals(tmp_path, record, monkeypatch):
    """ship seeds: a quick look, too few or repeated policies, changed result files and claims that do
    not recompute are refused; a complete record ships seed_level.json + seed_level.md."""
    import shutil

    from husls_lib import paths as P
    from husls_lib import ship as SH

    r, f = tmp_path / "r", tmp_path / "f"
    with pytest.raises(ValueError, match="quick look"):
        SH.ship("seeds", r, f)
    full = dict(record, full_size=True)
    for n in "cde":  # five sets
        full["sets"] = dict(full["sets"], **{n: json.loads(json.dumps(full["sets"]["a"]))})
        shutil.copytree(r / "a", r / n)

    def write(rec):
        (f / RP.SEED_LEVEL_JSON).write_text(json.dumps(rec))
        (f / "seed_level.md").write_text(RE.format_seed_level(RP.claims_from_record(rec)))
    write(dict(full, claims=strict_json(RP.claims_from_record(full))))
    with pytest.raises(ValueError, match=r"5 policy sets \(1 distinct\)"):  # one policy pair five times
        SH.ship("seeds", r, f)
    for i, n in enumerate("abcde"):  # as if each set had its own policies
        full["sets"][n]["policies"]["curriculum"]["checkpoint_sha256"] = str(i) * 64
    full["claims"] = strict_json(RP.claims_from_record(full))
    write(full)
    monkeypatch.setattr(P, "RESULTS_DIR", tmp_path / "data_results")
    monkeypatch.setattr(P, "FIGURES_DIR", tmp_path / "figures")
    SH.ship("seeds", r, f)
    assert json.loads((tmp_path / "data_results" / RP.SEED_LEVEL_JSON).read_text()) == full
    fewer = json.loads(json.dumps(full))
    del fewer["sets"]["e"]
    fewer["claims"] = strict_json(RP.claims_from_record(fewer))
    write(fewer)
    with pytest.raises(ValueError, match=r"4 policy sets .*no fewer than"):  # a shipped table only grows
        SH.ship("seeds", r, f)
    write(full)
    assert (tmp_path / "figures" / "seed_level.md").read_text() == (f / "seed_level.md").read_text()
    bad = json.loads(json.dumps(full))
    bad["claims"][0]["effect"] = 123.0
    write(bad)
    (f / "seed_level.md").write_text(RE.format_seed_level(RP.claims_from_record(bad)))
    with pytest.raises(ValueError, match="do not recompute"):
        SH.ship("seeds", r, f)
    write(full)
    (r / "c" / "neutral.npz").write_bytes((r / "c" / "neutral.npz").read_bytes() + b"x")
    with pytest.raises(ValueError, match="result files differ"):
        SH.ship("seeds", r, f)
    shutil.copyfile(r / "a" / "neutral.npz", r / "c" / "neutral.npz")  # as it was
    res = RC.load_results(r / "e" / "neutral.npz")  # a cell whose second trial copies its first (the draw scheme)
    n = len(res["valid"])
    for k, v in res.items():
        if k != "seeds" and isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n:
            v[1] = v[0]
    RC.save_results(res, r / "e" / "neutral.npz")
    copied = json.loads(json.dumps(full))
    copied["sets"]["e"]["inputs"] = RE.input_digests(r / "e" / name for name in full["sets"]["e"]["inputs"])
    write(copied)
    with pytest.raises(ValueError, match=r"trials \[\(0, 1\)\] \(by index\) are identical copies"):
        SH.ship("seeds", r, f)


def test_the_study_runs_on_each_policy_set(tmp_path, monkeypatch):
    import shutil

    from husls_lib import paths as P

    for name in ("a", "b"):
        for v in ("baseline", "curriculum"):
            shutil.copytree(P.POLICIES_DIR / v, tmp_path / "sets" / name / v)
    cfg = RP.ReproduceConfig(seeds=2, duration=1.0, masses=(), out=str(tmp_path / "r"), figures=str(tmp_path / "f"),
                             workers=1)
    out = RP.reproduce_policy_sets(cfg, {n: tmp_path / "sets" / n for n in ("a", "b")}, progress=False)
    assert (tmp_path / "r" / "a" / "neutral.npz").is_file() and (tmp_path / "f" / "b" / "results.md").is_file()
    dtw = next(r for r in out["claims"] if r["claim"] == "dtw")
    assert dtw["per_policy"]["a"] == dtw["per_policy"]["b"] and dtw["agree"] == 2  # the same policy twice
    assert "seed_level" not in str(out["sets"]["a"]["figures"]) and (tmp_path / "f" / "seed_level.md").is_file()
    record = json.loads((tmp_path / "f" / RP.SEED_LEVEL_JSON).read_text())
    assert strict_json(RP.claims_from_record(record)) == record["claims"] == strict_json(out["claims"])
    from husls_lib import policy_files as PF
    assert record["sets"]["a"]["policies"]["curriculum"]["checkpoint_sha256"] == PF.checkpoint_digest(
        PF.listed_checkpoint(tmp_path / "sets" / "a" / "curriculum")[0])
    assert len(record["sets"]["b"]["per_trial"]["gcsm"]["neutral_balanced"]) == 2
    _ship_seeds_refusals(tmp_path, record, monkeypatch)
    with pytest.raises(FileNotFoundError, match="has no run.json"):
        RP.reproduce_policy_sets(dataclasses.replace(cfg, out=str(tmp_path / "r2"), figures=str(tmp_path / "f2")),
                                 {"x": tmp_path / "nothing"})
    with pytest.raises(ValueError, match="names must differ"):
        RP.ReproduceConfig(policy_sets=("x/a", "y/a")).validated()


def test_the_shipped_results_table_regenerates_from_the_shipped_files(tmp_path):
    """figures/results.md follows, to the character, from data/study/*.npz (reproduce --reuse with the
    default options: the main job makes every section the shipped table holds), and results.csv to
    1e-9: a refactor of the study, the statistics or the writer that changed a shipped number fails here."""
    import csv

    from husls_lib import paths as P

    recorded = RE.recorded_digests(P.FIGURES_DIR / "results.md")
    out = tmp_path / "results"
    out.mkdir()
    for name in recorded:  # the shipped inputs, linked (not copied) into a scratch folder
        (out / name).symlink_to(P.RESULTS_DIR / name)
    RP.reproduce(RP.ReproduceConfig(seeds=30, duration=10.0, no_replays=True, out=str(out),
                                    figures=str(tmp_path / "figures"), reuse=True), progress=False)
    # the main job's defaults make every cell and section of the shipped table, to the character
    assert (tmp_path / "figures" / "results.md").read_text() == (P.FIGURES_DIR / "results.md").read_text()
    rows = [list(csv.reader((d / "results.csv").open())) for d in (tmp_path / "figures", P.FIGURES_DIR)]
    assert len(rows[0]) == len(rows[1]) and rows[0][0] == rows[1][0]
    for new, old in zip(rows[0][1:], rows[1][1:]):
        assert new[:3] == old[:3]
        np.testing.assert_allclose(np.array(new[3:], float), np.array(old[3:], float), rtol=1e-9, equal_nan=True)


def _walker_metrics(shift, seed, trials=10):
    """One walker's per-trial metrics: the controller ``qp`` sits ``shift`` below off (every metric)."""
    rng = np.random.default_rng(seed)
    off = {m: rng.normal(1.0, 0.1, trials) for m in ST.MASS_METRICS}
    return {m: {"off": off[m].tolist(), "thesis": (off[m] + rng.normal(0, 0.01, trials)).tolist(),
                "qp": (off[m] + shift + rng.normal(0, 0.01, trials)).tolist()} for m in ST.MASS_METRICS}


def test_the_controller_table_over_walkers_takes_the_walker_as_the_unit():
    """Each walker's effect is its own Hodges-Lehmann effect of on - off (paired by seed); three walkers
    that agree in sign reach the sign-flip floor 0.25 and no lower; one walker is refused."""
    per = {f"w{k}": _walker_metrics(s, k) for k, s in enumerate([-0.3, -0.2, -0.25])}
    rows = {(r["controller"], r["metric"]): r for r in ST.controller_effects_over_walkers(per)}
    assert sorted(rows) == sorted((c, m) for c in ("thesis", "qp") for m in ST.MASS_METRICS)
    q = rows[("qp", "gcsm")]
    want = [A.hodges_lehmann_paired(np.array(per[w]["gcsm"]["qp"]), np.array(per[w]["gcsm"]["off"]))[0] for w in per]
    assert list(q["per_policy"].values()) == pytest.approx(want) and q["agree"] == 3
    assert q["effect_high"] < 0 and q["p_sign_flip"] == pytest.approx(0.25) == q["smallest_p_sign_flip"]
    text = RE.controller_walkers_markdown(list(rows.values()))
    assert f"| qp | GCSM (mm) | {' / '.join(f'{v * 1000:+.1f}' for v in want).replace('-', '−')} |" in text
    assert "| 0.25 (0.25) |" in text
    with pytest.raises(ValueError, match="needs >= 2 walkers"):
        ST.controller_effects_over_walkers({"w0": per["w0"]})


def test_reproduce_walkers_runs_each_walker_and_repeats_the_shipped_push_commands(tmp_path, monkeypatch):
    """reproduce --walkers: per walker off, the thesis law and each controller with feasible arms, the baseline
    once; the record's rows recompute from its per-trial values; --push issues exactly the commands the shipped
    envelope push study records (up to --out) and writes the table over walkers."""
    from husls_lib import paths as P
    from husls_lib import push as PU

    shipped = P.ROOT / "data" / "experiments" / "push_thresholds_envelope_seeds"
    issued = []

    def fake_push(cmd):  # the shipped record of that walker and row stands in for the 6-14 min run
        issued.append(cmd.command())
        row = Path(cmd.out).name
        rec = json.loads((shipped / f"push_thresholds_{Path(cmd.policy).name}_{row}.json").read_text())
        Path(cmd.out).mkdir(parents=True)
        (Path(cmd.out) / PU.THRESHOLDS_FILE).write_text(json.dumps({**rec, "command": cmd.command()}))

    monkeypatch.setattr(PU, "run_command", fake_push)
    walkers = (str(P.POLICIES_DIR / "envelope"), str(P.POLICIES_DIR / "envelope_s3"))
    cfg = RP.ReproduceConfig(seeds=2, duration=1.0, controllers=("qp",), walkers=walkers, out=str(tmp_path / "r"),
                             figures=str(tmp_path / "f"), workers=1, push=True, push_seeds=20).validated()
    out = RP.reproduce_walkers(cfg, progress=False)
    assert sorted(p.name for p in (tmp_path / "r" / "envelope_s3").iterdir()) == [
        "neutral.npz", "neutral_balanced.npz", "neutral_balanced_qp.npz"]
    meta = RC.load_results(tmp_path / "r" / "envelope" / "neutral_balanced_qp.npz")["meta"]
    assert meta["feasible_arms"] and meta["controller"]["name"] == "qp" and meta["policy"] == "data/policies/envelope"
    record = json.loads((tmp_path / "f" / RP.WALKERS_JSON).read_text())
    assert strict_json(ST.controller_effects_over_walkers(record["per_walker"])) == record["rows"] == strict_json(out["rows"])
    assert record["falls"]["envelope"] == {"neutral": 0, "neutral_balanced": 0, "qp": 0}
    assert set(record["inputs"]) == {"baseline.npz"} | {f"{w}/{f}" for w in ("envelope", "envelope_s3") for f in
                                                        ("neutral.npz", "neutral_balanced.npz", "neutral_balanced_qp.npz")}
    recorded = {json.loads(f.read_text())["command"] for w in ("envelope", "envelope_s3")
                for f in shipped.glob(f"push_thresholds_{w}_y*.json")}
    strip = lambda c: c.split(" --out ")[0] + " " + c.split(" --out ")[1].split(" ", 1)[1]  # noqa: E731
    assert {strip(c) for c in issued} == {strip(c) for c in recorded} and len(issued) == 6
    assert "| y+ | momentum |" in (tmp_path / "f" / "push_thresholds_policies.md").read_text()
    again = RP.reproduce_walkers(dataclasses.replace(cfg, reuse=True), progress=False)  # every file reused
    assert again["rows"] == out["rows"] and len(issued) == 6
    with pytest.raises(ValueError, match="2 trials of 1 s on 2 walkers is a quick look"):
        RP.walkers_files(tmp_path / "f")  # what `ship experiment` takes: full size, recomputing
    big = {**record, "seeds": 30, "duration_s": 10.0, "per_walker": {**record["per_walker"], "c": record["per_walker"]["envelope"]}}
    big["rows"] = strict_json(ST.controller_effects_over_walkers(big["per_walker"]))
    (tmp_path / "f" / RP.WALKERS_JSON).write_text(json.dumps(big))
    (tmp_path / "f" / "controllers_walkers.md").write_text(RE.controller_walkers_markdown(big["rows"]) + "\n")
    assert sorted(RP.walkers_files(tmp_path / "f")) == [RP.WALKERS_JSON, "controllers_walkers.md"]
    big["rows"][0]["effect"] += 1.0
    (tmp_path / "f" / RP.WALKERS_JSON).write_text(json.dumps(big))
    with pytest.raises(ValueError, match="do not recompute"):
        RP.walkers_files(tmp_path / "f")
    with pytest.raises(ValueError, match="give >= 2 folders"):
        RP.ReproduceConfig(walkers=walkers[:1]).validated()
    with pytest.raises(ValueError, match="needs a laden"):
        RP.ReproduceConfig(walkers=(walkers[0], str(P.POLICIES_DIR / "baseline"))).validated()


def test_docs_quote_the_shipped_controller_table_over_walkers():
    """docs/results.md quotes data/experiments/controllers_envelope_seeds line for line; the shipped record
    passes ship's check (full size, four walkers, rows and table recompute) and no trial fell or repeated."""
    from husls_lib import paths as P

    folder = P.DATA_DIR / "experiments" / "controllers_envelope_seeds"
    assert sorted(RP.walkers_files(folder)) == [RP.WALKERS_JSON, "controllers_walkers.md"]
    record = json.loads((folder / RP.WALKERS_JSON).read_text())
    docs = (P.ROOT / "docs" / "results.md").read_text()
    assert sorted(record["per_walker"]) == ["envelope", "envelope_s1", "envelope_s3", "envelope_s6"] and record["feasible_arms"]
    assert sum(n for w in record["falls"].values() for n in w.values()) == 0 and "(0 of 600;" in docs
    for line in (folder / "controllers_walkers.md").read_text().splitlines():
        assert line in docs, line
    for w in record["per_walker"].values():  # 30 distinct trials per cell
        assert all(len(set(v)) == 30 for cells in w.values() for v in cells.values())
