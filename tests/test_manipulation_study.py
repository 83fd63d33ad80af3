"""The loco-manipulation study (husls_lib.manipulation_study): the walker as the unit, the command."""
import dataclasses
import json

import numpy as np
import pytest

from husls_lib import commands as CM
from husls_lib import manipulation as MA
from husls_lib import manipulation_study as MS


def _fake_rows():
    rng = np.random.default_rng(0)
    rows = []
    for pol in ("a", "b", "c"):
        for ctl in ("locked", "ik"):
            for seed in range(4):
                rows.append({"policy": pol, "seed": seed, "task": "carry", "controller": ctl, "com_weight": 0.0,
                             **{m: float(rng.normal(10 if ctl == "locked" else 6)) for m in MS.SUMMARY_METRICS}})
    return rows


def test_the_summary_takes_the_walker_as_the_unit():
    summary = MS.summarize(_fake_rows())
    err = next(r for r in summary if (r["controller"], r["metric"]) == ("ik", "object_err_cm"))
    assert set(err["per_policy"]) == {"a", "b", "c"}
    assert err["vs_locked"]["policies"] == 3 and err["vs_locked"]["effect"] < 0
    assert err["vs_locked"]["smallest_p_sign_flip"] == pytest.approx(0.25)
    text = MS.format_summary(summary)
    assert "no exact test can give p below 0.25" in text and "| ik | 0 |" in text
    json.dumps(summary, allow_nan=True)  # plain data


def test_the_command_refuses_bad_input_and_repeats_itself():
    with pytest.raises(ValueError, match="must include 'locked'"):
        MS.ManipulationCommand(controllers=("ik",)).validated()
    with pytest.raises(ValueError, match="variant 'baseline'"):
        MS.ManipulationCommand(policies=("data/policies/baseline",)).validated()
    with pytest.raises(ValueError, match="task .juggle. must be one of"):
        MA.ManipConfig(task="juggle").validated()
    cmd = MS.ManipulationCommand(seeds=2, tasks=("carry",), com_weights=(10.0,))
    assert CM.parse_command(MS.ManipulationCommand, cmd.command()) == cmd
    with pytest.raises(ValueError, match="--seeds 0"):
        MS.ManipulationCommand(seeds=0).validated()
    with pytest.raises(ValueError, match="exceeds Gen3's 4 kg payload"):  # refused before any trial runs
        MS.ManipulationCommand(held_load="grippers", tasks=("touch", "carry")).validated()
    MS.ManipulationCommand(held_load="grippers", tasks=("touch",)).validated()
    fast = MS.ManipulationCommand(tasks=("touch",), arm_accel=50.0)
    assert "--arm-accel 50" in fast.command() and CM.parse_command(MS.ManipulationCommand, fast.command()) == fast
    assert fast.base().scenario_config(0).arm_accel == 50.0  # it reaches the trials' feasibility filter
    assert "--arm-accel" not in MS.ManipulationCommand().command()  # the default: the shipped filter
    with pytest.raises(ValueError, match="--arm-accel 0"):
        MS.ManipulationCommand(arm_accel=0.0).validated()
    with pytest.raises(ValueError, match="arm acceleration"):
        MA.ManipConfig(arm_accel=float("nan")).validated()
    ahead = MS.ManipulationCommand(tasks=("carry",), lead=0.06)
    assert "--lead 0.06" in ahead.command() and CM.parse_command(MS.ManipulationCommand, ahead.command()) == ahead
    assert ahead.base().lead == 0.06 and "--lead" not in MS.ManipulationCommand().command()


@pytest.mark.parametrize("folder", MS.SHIPPED_STUDIES)
def test_the_shipped_study_regenerates_from_its_rows(folder):
    """The shipped summary and its markdown are what the shipped per-trial rows give (check_study)."""
    from husls_lib.paths import DATA_DIR

    shipped = MS.check_study(DATA_DIR / "experiments" / folder)
    walkers = {r["policy"] for r in shipped["rows"]}
    held_out = folder.endswith("_envelope_s1_full")  # one walker held out from tuning, read beside the three-walker studies
    assert len(walkers) >= (1 if held_out else 2 if folder.startswith("manipulation_push_") else 3)  # the push studies: 2
    assert all((DATA_DIR.parent / w / "run.json").is_file() for w in walkers)



def test_docs_quote_the_touch_intercept_study():
    """docs/results.md "Waiting on the target's line": the counts it quotes are the shipped rows', and
    ``touch`` in that study is the computed-torque study's touch (the same code and settings) in every
    trial but one that drifted apart."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = (ROOT / "docs" / "results.md").read_text()
    text = " ".join(docs.split("**Waiting on the target's line**")[1].split("\n## ")[0].split())
    rows = MS.check_study(DATA_DIR / "experiments" / "manipulation_touch_intercept")["rows"]
    fed = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_accel50_lead_inertia")["rows"]
    mine, before = [r for r in rows if r["task"] == "touch"], [r for r in fed if r["task"] == "touch"]
    assert len(mine) == len(before) == 80 and all(a.keys() == b.keys() for a, b in zip(mine, before))
    same = lambda a, b: all(np.isclose(a[k], b[k], rtol=1e-6, equal_nan=True) if isinstance(a[k], float)  # noqa: E731
                            else a[k] == b[k] for k in a)
    assert all(a["touched"] == b["touched"] for a, b in zip(mine, before))
    # rerun on another machine: one trial (curriculum_s2, seed 1, ik_com: the CoM task's QP) drifted apart
    assert sum(not same(a, b) for a, b in zip(mine, before)) <= 1
    hits = lambda task, c, p=None: round(sum(3 * r["touched"] for r in rows if (r["task"], r["controller"]) == (task, c)  # noqa: E731
                                             and p in (None, r["policy"])))
    assert (f"`ik` touches {hits('touch_intercept', 'ik')} of 60 targets ({hits('touch', 'ik')} chasing them), `ik_com` "
            f"{hits('touch_intercept', 'ik_com')} ({hits('touch', 'ik_com')}) and `ik_thesis` "
            f"{hits('touch_intercept', 'ik_thesis')} ({hits('touch', 'ik_thesis')})") in text
    gain = [hits("touch_intercept", "ik", p) - hits("touch", "ik", p) for p in sorted({r["policy"] for r in rows})]
    assert f"more on every walker ({min(gain)}–{max(gain)} targets each)" in text and min(gain) > 0
    per = {(r["task"], r["policy"], r["seed"]): r["touched"] for r in rows if r["controller"] == "ik"}
    pairs = [(per[("touch_intercept", p, k)], per[("touch", p, k)]) for (t, p, k) in per if t == "touch"]
    assert (f"`ik` touches more in {sum(a > b for a, b in pairs)} of {len(pairs)} and fewer in "
            f"{sum(a < b for a, b in pairs)}") in text
    med = lambda task, k: np.mean([r[k] for r in rows if (r["task"], r["controller"]) == (task, "ik")])  # noqa: E731
    assert f"from {med('touch', 'touch_cm'):.2f} to {med('touch_intercept', 'touch_cm'):.2f} cm" in text
    assert f"from {med('touch', 'commanded_cm'):.2f} to {med('touch_intercept', 'commanded_cm'):.2f} cm" in text
    assert f"({sum(r['fell'] for r in rows)} of {len(rows)} trials)" in text
    missed = 60 - hits("touch_intercept", "ik")
    assert f"Of the {missed} targets `ik` misses" in text


def test_docs_quote_the_lead_and_computed_torque_at_the_table():
    """docs/results.md "The lead and the computed torque at the table": the sums it quotes are the three
    shipped place/pick studies' rows (the task controllers, 60 trials per task)."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = (ROOT / "docs" / "results.md").read_text()
    text = " ".join(docs.split("**The lead and the computed torque at the table**")[1].split("**Waiting")[0].split())
    rows = [[r for r in MS.check_study(DATA_DIR / "experiments" / f)["rows"] if r["controller"] != "locked"]
            for f in ("manipulation_place_pick_accel50", "manipulation_place_pick_accel50_lead",
                      "manipulation_place_pick_accel50_lead_inertia")]
    n = lambda rs, task, k: int(sum(r[k] for r in rs if r["task"] == task))  # noqa: E731
    sums = lambda task, k: " / ".join(str(n(rs, task, k)) for rs in rows)  # noqa: E731
    assert all(sum(r["task"] == "pick" for r in rs) == 60 for rs in rows)
    assert (f"placed {sums('place', 'placed')} (falls {sums('place', 'fell')}); placed upright "
            f"{sums('place_upright', 'placed')} (falls {sums('place_upright', 'fell')}); picked "
            f"{sums('pick', 'picked')} (falls {sums('pick', 'fell')})") in text
    ik_pick = [sum(r["picked"] for r in rs if (r["task"], r["controller"]) == ("pick", "ik")) for rs in rows]
    assert f"`ik` picks {ik_pick[1]:.0f} of 20 ({ik_pick[0]:.0f} without it)" in text
    cm = [np.mean([r["pick_cm"] for r in rs if (r["task"], r["controller"]) == ("pick", "ik")]) for rs in rows]
    assert f"rises from {cm[0]:.2f} to {cm[1]:.2f} cm" in text


def test_docs_quote_the_place_contact_study():
    """docs/results.md "Letting go on contact": the counts it quotes are the shipped rows', and the
    study's ``place`` rows are the lead-and-computed-torque study's place rows (the same code and settings)."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = (ROOT / "docs" / "results.md").read_text()
    text = " ".join(docs.split("**Letting go on contact**")[1].split("**Waiting")[0].split())
    rows = MS.check_study(DATA_DIR / "experiments" / "manipulation_place_contact")["rows"]
    before = MS.check_study(DATA_DIR / "experiments" / "manipulation_place_pick_accel50_lead_inertia")["rows"]
    assert [r["placed"] for r in rows if r["task"] == "place"] == [r["placed"] for r in before if r["task"] == "place"]
    ctl = [r for r in rows if r["controller"] != "locked"]
    n = lambda task, k, c=None: int(sum(r[k] for r in ctl if r["task"] == task and c in (None, r["controller"])))  # noqa: E731
    assert (f"place {n('place_contact', 'placed')} of 60 boxes ({n('place', 'placed')} with place), `ik` "
            f"{n('place_contact', 'placed', 'ik')} of 20 ({n('place', 'placed', 'ik')})") in text
    key = lambda r: (r["policy"], r["seed"], r["controller"])  # noqa: E731
    a = {key(r): r["placed"] for r in ctl if r["task"] == "place"}
    b = {key(r): r["placed"] for r in ctl if r["task"] == "place_contact"}
    pairs = [f"{sum(b[k] > a[k] for k in a if k[2] == c)} and {sum(b[k] < a[k] for k in a if k[2] == c)}"
             for c in ("ik", "ik_com", "ik_thesis")]
    assert f"`ik` places more in {pairs[0].replace(' and ', ' and fewer in ')}, `ik_com` {pairs[1]}, `ik_thesis` {pairs[2]}" in text
    contact = [r for r in ctl if r["task"] == "place_contact" and r["contact"] == 1.0]
    assert f"({len(contact)} of 60)" in text and f"in {int(sum(r['placed'] for r in contact))} of the {len(contact)}" in text
    assert f"Falls: {n('place_contact', 'fell')} of 60 ({n('place', 'fell')} with place)" in text
    assert n("place_contact", "fell", "ik_thesis") == 0


def test_docs_where_each_task_stands_is_the_shipped_rows():
    """docs/results.md "Where each task stands": each task's best `ik` row, from the shipped study it names."""
    from husls_lib.paths import DATA_DIR, ROOT

    text = " ".join((ROOT / "docs" / "results.md").read_text().split("**Where each task stands**")[1].split("\n\n")[0].split())
    ik = lambda f, task: [r for r in MS.check_study(DATA_DIR / "experiments" / f)["rows"]  # noqa: E731
                          if (r["task"], r["controller"]) == (task, "ik")]
    touch = ik("manipulation_touch_intercept", "touch_intercept")
    assert f"**touch** {round(sum(3 * r['touched'] for r in touch))} of {3 * len(touch)} targets" in text
    carry = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_accel50_lead_inertia")["rows"]
    acc = {c: np.mean([np.mean([r["object_acc_rms"] for r in carry if (r["task"], r["controller"], r["policy"]) == ("carry", c, p)])
                       for p in sorted({r["policy"] for r in carry})]) for c in ("ik", "locked")}
    assert f"RMS of {acc['ik']:.2f} m/s² against the locked arms' {acc['locked']:.2f}" in text
    place = ik("manipulation_place_contact", "place_contact")
    assert f"**place** {sum(r['placed'] for r in place):.0f} of 20 within 10 cm and flat, {sum(r['fell'] for r in place)} of 20 falling" in text
    assert f"**pick** {sum(r['picked'] for r in ik('manipulation_place_pick_accel50', 'pick')):.0f} of 20" in text

def test_docs_quote_the_envelope_walkers_studies():
    """docs/results.md "On the three envelope walkers" and "Where each task stands": the counts are the shipped
    rows', on the three envelope walkers, and the envelope walker's trials are the earlier studies'."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    rows = [r for f in ("manipulation_envelope_seeds", "manipulation_pick_envelope_seeds")
            for r in MS.check_study(DATA_DIR / "experiments" / f)["rows"]]
    assert {r["policy"] for r in rows} == {f"data/policies/{p}" for p in ("envelope", "envelope_s3", "envelope_s6")}
    n = lambda task, k, c="ik": round(sum((3 if task == "touch_intercept" else 1) * r[k] for r in rows  # noqa: E731
                                          if (r["task"], r["controller"]) == (task, c)))
    rms = {c: np.mean([np.mean([r["object_acc_rms"] for r in rows if (r["task"], r["controller"], r["policy"]) == ("carry", c, p)])
                       for p in sorted({r["policy"] for r in rows})]) for c in ("ik", "locked")}
    assert (f"touch {n('touch_intercept', 'touched')} of 45, carry {rms['ik']:.2f} m/s² against {rms['locked']:.2f}, "
            f"place {n('place_contact', 'placed')} of 15 with {n('place_contact', 'fell')} of 15 falling, "
            f"pick {n('pick', 'picked')} of 15") in docs
    assert f"**Touch:** {n('touch_intercept', 'touched')} of 45 targets within 3 cm (`ik_com` " \
           f"{n('touch_intercept', 'touched', 'ik_com')}, `ik_thesis` {n('touch_intercept', 'touched', 'ik_thesis')})" in docs
    assert f"{rms['ik'] / rms['locked']:.2f} of it (goal 0.5)" in docs
    assert (f"**Place:** {n('place_contact', 'placed')} of 15 boxes placed (`ik_thesis` {n('place_contact', 'placed', 'ik_thesis')} "
            f"too, `ik_com` {n('place_contact', 'placed', 'ik_com')}), falls {n('place_contact', 'fell')} of 15 (`ik_thesis` "
            f"{n('place_contact', 'fell', 'ik_thesis')}, `ik_com` {n('place_contact', 'fell', 'ik_com')})") in docs
    assert (f"**Pick:** {n('pick', 'picked')} of 15 (`ik_thesis` {n('pick', 'picked', 'ik_thesis')}, `ik_com` "
            f"{n('pick', 'picked', 'ik_com')}); no falls") in docs and sum(r["fell"] for r in rows if r["task"] == "pick") == 0
    earlier = {(r["task"], r["controller"], r["seed"]): r for f in ("manipulation_touch_intercept", "manipulation_place_contact",
               "manipulation_study_accel50_lead_inertia", "manipulation_place_pick_accel50")
               for r in MS.check_study(DATA_DIR / "experiments" / f)["rows"] if r["policy"] == "data/policies/envelope"}
    mine = [r for r in rows if r["policy"] == "data/policies/envelope"]
    assert len(mine) == 80 and all(np.isclose(r["gcsm_mm"], earlier[(r["task"], r["controller"], r["seed"])]["gcsm_mm"],
                                              atol=1e-6) for r in mine)


def test_a_quick_look_or_an_edited_study_is_refused(tmp_path):
    import shutil

    from husls_lib import ship as SH
    from husls_lib.paths import DATA_DIR

    src = DATA_DIR / "experiments" / "manipulation_study_bare"
    for f in MS.STUDY_FILES:
        shutil.copy(src / f, tmp_path / f)
    rec = json.loads((tmp_path / "trials.json").read_text())
    rec["rows"][0]["object_err_cm"] += 1.0
    (tmp_path / "trials.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="does not recompute from its rows"):
        SH.ship("experiment", tmp_path, "x")
    rec["meta"]["command"] += " --duration 3"
    (tmp_path / "trials.json").write_text(json.dumps(rec))
    with pytest.raises(ValueError, match="quick look"):
        MS.check_study(tmp_path)


def test_the_push_table_counts_survivors_and_pairs_against_locked():
    rows = [{"policy": p, "seed": s, "controller": c, "com_weight": 0.0, "impulse": i,
             "survived": bool(c == "ik" or s < 2 or i < 60), "push_step": 150, "object_mass_kg": 1.0}
            for p in ("a", "b") for c in ("locked", "ik") for i in (40.0, 60.0) for s in range(4)]
    text = MS.format_push(rows)
    assert "| locked | 0 | 8/8 [4, 4] | 4/8 [2, 2] |  |" in text
    assert "| ik | 0 | 8/8 [4, 4] | 8/8 [4, 4] | 0 / 4 (p 0.12) |" in text
    assert MS.format_push([]) == ""
    both = MS.format_push([dict(r, task="carry") for r in rows] + [dict(r, task="carry_repeat", survived=True) for r in rows])
    carry, learned = both.split("### carry_repeat, pushed")
    assert carry == text + "\n" and carry.startswith("### carry, pushed")  # each task against its own locked trials
    assert "| locked | 0 | 8/8 [4, 4] | 8/8 [4, 4] |  |" in learned


def test_docs_quote_the_shipped_studies():
    """docs/results.md's loco-manipulation tables are the shipped summaries' lines, and the counts its
    reading quotes are the shipped rows'."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = (ROOT / "docs" / "results.md").read_text()
    section = docs.split("## Loco-manipulation")[1].split("\n## ")[0]
    shipped = {f: (DATA_DIR / "experiments" / f / "summary.md").read_text().splitlines() for f in MS.SHIPPED_STUDIES}
    table = [ln for ln in section.splitlines() if ln.startswith("| ")]
    assert len(table) >= 20
    for ln in table:
        assert any(ln in lines for lines in shipped.values()), f"not in a shipped summary: {ln}"
    text = " ".join(section.split())
    rows = MS.check_study(DATA_DIR / "experiments" / "manipulation_study")["rows"]
    grippers = MS.check_study(DATA_DIR / "experiments" / "manipulation_touch_grippers")["rows"]
    touched = lambda rs, c: (round(sum(3 * r["touched"] for r in rs if (r["task"], r["controller"]) == ("touch", c))),  # noqa: E731
                             sum(3 for r in rs if (r["task"], r["controller"]) == ("touch", c)))
    (ik, n), (lk, _), (gr, _) = touched(rows, "ik"), touched(rows, "locked"), touched(grippers, "ik")
    assert f"`ik` touched {ik} of its {n} targets" in text and f"(locked arms: {lk} of {n}" in text
    assert f"with the load in the grippers, {gr} of {n}" in text
    assert f"({sum(r['fell'] for r in rows)} of {len(rows)} trials)" in text
    bare = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_bare")["rows"]
    fell = sum(r["fell"] for r in bare if (r["task"], r["controller"], r["com_weight"]) == ("carry", "ik_com", 10.0))
    assert f"makes walkers fall: {fell} of 20 trials" in text
    table = MS.check_study(DATA_DIR / "experiments" / "manipulation_place_pick")["rows"]
    count = lambda task, key, c=None: round(sum(r[key] or 0 for r in table if r["task"] == task and c in (None, r["controller"])))  # noqa: E731
    n = {t: sum(r["task"] == t for r in table) for t in ("place", "place_upright", "pick")}
    quoted = {f"{count('pick', 'picked')} of {n['pick']} boxes picked", f"{count('pick', 'picked', 'ik')} of 20 with `ik`",
              f"{count('place', 'placed')} of {n['place']} boxes placed",
              f"{count('place_upright', 'placed')} of {n['place_upright']} with the box turned upright",
              f"In {count('place', 'late', 'ik')} of the 20 `ik` trials",
              f"Locked arms never fall ({count('place', 'fell', 'locked') + count('place_upright', 'fell', 'locked')} of 40)",
              f"(`ik` {count('place', 'fell', 'ik')}, `ik_thesis` {count('place', 'fell', 'ik_thesis')}, `ik_com` "
              f"{count('place', 'fell', 'ik_com')}; upright {count('place_upright', 'fell', 'ik')}, "
              f"{count('place_upright', 'fell', 'ik_thesis')}, {count('place_upright', 'fell', 'ik_com')})"}
    for q in quoted:
        assert q in text, q
    assert count("pick", "fell", "ik") + count("pick", "fell", "ik_thesis") == 0 and "(0 of 40)" in text
    # the contrast of one change, --arm-accel 50: its counts beside the default filter's
    fast = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_accel50")["rows"]
    fast_table = MS.check_study(DATA_DIR / "experiments" / "manipulation_place_pick_accel50")["rows"]
    for rec, name in ((fast, "manipulation_study_accel50"), (fast_table, "manipulation_place_pick_accel50")):
        cmd = CM.parse_command(MS.ManipulationCommand, MS.check_study(DATA_DIR / "experiments" / name)["meta"]["command"])
        assert cmd.arm_accel == 50.0 and all(r["arm_accel"] == 50.0 for r in rec)
    (ik50, n), (com50, _), (th50, _) = touched(fast, "ik"), touched(fast, "ik_com"), touched(fast, "ik_thesis")
    fcount = lambda task, key, c=None: round(sum(r[key] or 0 for r in fast_table if r["task"] == task and c in (None, r["controller"])))  # noqa: E731
    quoted = {f"`ik` touches {ik50} of {n} targets ({ik} at the default filter), and so does `ik_com` ({touched(rows, 'ik_com')[0]} before)",
              f"`ik_thesis` touches {th50}", f"no walker falls in touch or carry ({sum(r['fell'] for r in fast)} of {len(fast)})",
              f"{fcount('place', 'placed')} of {sum(r['task'] == 'place' for r in fast_table)} boxes placed",
              f"(`ik` {fcount('place', 'placed', 'ik')} of 20; {count('place', 'placed')} of 80 at the default filter)",
              f"{fcount('place_upright', 'placed')} of 80 turned upright ({count('place_upright', 'placed')} before)",
              f"(`ik` {fcount('place', 'fell', 'ik')}, `ik_com` {fcount('place', 'fell', 'ik_com')}, `ik_thesis` "
              f"{fcount('place', 'fell', 'ik_thesis')} of 20)",
              f"{fcount('pick', 'picked')} of 80 boxes picked** (`ik` {fcount('pick', 'picked', 'ik')} of 20",
              f"{count('pick', 'picked')} of 80 and {count('pick', 'picked', 'ik')} of 20 at the default filter",
              f"`ik_com` falls in {fcount('pick', 'fell', 'ik_com')} of 20",
              f"as at the default filter ({count('place', 'fell', 'ik')}, {count('place', 'fell', 'ik_com')}, "
              f"{count('place', 'fell', 'ik_thesis')})"}
    assert com50 == ik50
    assert (f"the IK touches {ik50} of {n} targets rather than {ik}, picks {fcount('pick', 'picked')} of 80 boxes rather "
            f"than {count('pick', 'picked')} and places {fcount('place', 'placed')} of 80 rather than "
            f"{count('place', 'placed')}") in text
    for q in quoted:
        assert q in text, q
    assert fcount("pick", "fell", "ik") + fcount("pick", "fell", "ik_thesis") == 0
    # leading the body: --lead 0.06 against the same study without it, per walker
    lead = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_accel50_lead")["rows"]
    before = {(r["policy"], r["seed"], r["task"], r["controller"]): r for r in fast}
    mean = lambda rs, task, c, k: np.mean([r[k] for r in rs if (r["task"], r["controller"]) == (task, c)])  # noqa: E731
    change = [np.mean([r["object_acc_rms"] - before[(r["policy"], r["seed"], "carry", c)]["object_acc_rms"]
                       for r in lead if (r["task"], r["controller"], r["policy"]) == ("carry", c, p)])
              for c in ("ik", "ik_com", "ik_thesis") for p in {r["policy"] for r in lead}]
    assert max(change) < 0 and f"(by {-max(change):.2f}–{-min(change):.2f} m/s² per walker)" in text
    for k, fmt, unit in (("object_acc_rms", ".2f", " to "), ("object_err_cm", ".2f", " to "), ("tilt_p95_deg", ".3g", "° to "),
                         ("speed_ratio_peak", ".3g", " to ")):
        assert f"{format(mean(fast, 'carry', 'ik', k), fmt)}{unit}{format(mean(lead, 'carry', 'ik', k), fmt)}" in text, k
    assert f"against the locked arms' {mean(lead, 'carry', 'locked', 'object_acc_rms'):.2f}" in text
    hits = lambda rs, c: round(sum(3 * r["touched"] for r in rs if (r["task"], r["controller"]) == ("touch", c)))  # noqa: E731
    assert (f"`ik` touches {hits(lead, 'ik')} of 60 targets ({hits(fast, 'ik')} without the lead), `ik_com` "
            f"{hits(lead, 'ik_com')} ({hits(fast, 'ik_com')}) and `ik_thesis` {hits(lead, 'ik_thesis')} "
            f"({hits(fast, 'ik_thesis')})") in text
    assert not any(r["fell"] for r in lead) and all(r["lead"] == 0.06 for r in lead)
    # computed torque: --inertia against the lead study, per walker (the walker's mean over seeds)
    fed = MS.check_study(DATA_DIR / "experiments" / "manipulation_study_accel50_lead_inertia")["rows"]
    walkers = sorted({r["policy"] for r in fed})
    per = lambda rs, c, p, k: np.mean([r[k] for r in rs if (r["task"], r["controller"], r["policy"]) == ("carry", c, p)])  # noqa: E731
    delta = {(c, k): [per(fed, c, p, k) - per(lead, c, p, k) for p in walkers]
             for c in ("ik", "ik_com", "ik_thesis") for k in ("object_acc_rms", "object_err_cm")}
    acc = [x for c in ("ik", "ik_com", "ik_thesis") for x in delta[(c, "object_acc_rms")]]
    assert max(acc) < 0 and f"(by {-max(acc):.2f}–{-min(acc):.2f} m/s² per walker)" in text
    assert max(delta[("ik", "object_err_cm")] + delta[("ik_com", "object_err_cm")]) < 0  # "on every walker"
    assert min(delta[("ik_thesis", "object_err_cm")]) < 0 < max(delta[("ik_thesis", "object_err_cm")])  # "mixed"
    for q in (f"`ik` moves from {mean(lead, 'carry', 'ik', 'object_acc_rms'):.2f} to {mean(fed, 'carry', 'ik', 'object_acc_rms'):.2f} m/s²",
              f"falls for `ik` ({mean(lead, 'carry', 'ik', 'object_err_cm'):.2f} to {mean(fed, 'carry', 'ik', 'object_err_cm'):.2f} cm)",
              f"(`ik` {mean(lead, 'carry', 'ik', 'tilt_p95_deg'):.3g}° to {mean(fed, 'carry', 'ik', 'tilt_p95_deg'):.3g}°)",
              f"({mean(lead, 'carry', 'ik', 'speed_ratio_peak'):.3g} to {mean(fed, 'carry', 'ik', 'speed_ratio_peak'):.3g} ×",
              f"`ik` touches {hits(fed, 'ik')} of 60 targets ({hits(lead, 'ik')} without it), `ik_com` {hits(fed, 'ik_com')} "
              f"({hits(lead, 'ik_com')}) and `ik_thesis` {hits(fed, 'ik_thesis')} ({hits(lead, 'ik_thesis')})",
              f"No walker falls ({sum(r['fell'] for r in fed)} of {len(fed)} trials)"):
        assert q in text, q
    assert all(r["inertia"] and r["lead"] == 0.06 for r in fed)
    # why a place falls: the hand's time on the table top against the falls, from the shipped rows
    placing = [r for r in fast_table if r["task"] == "place" and r["controller"] != "locked"]
    fell = [r for r in placing if r["fell"]]
    over = lambda th: [r for r in placing if r["hand_table_s"] >= th]  # noqa: E731
    under = [r for r in placing if r["hand_table_s"] < 0.5]
    upright = [r for r in fast_table if r["task"] == "place_upright" and r["controller"] != "locked"]
    up_ok = [r["hand_table_s"] for r in upright if not r["fell"]]
    for q in (f"{sum(r['late'] for r in fell):.0f} of the {len(fell)} task-controller trials that fell in place had let the box go late",
              f"All {len(over(1.0))} trials whose hand stayed on the table for 1 s or more fell",
              f"as did {sum(r['fell'] for r in over(0.5))} of the {len(over(0.5))} with 0.5 s or more",
              f"Of the {len(under)} with less than 0.5 s, {sum(r['fell'] for r in under)} fell",
              f"{sum(r['hand_table_s'] < 0.1 for r in fell)} of the {len(fell)} falls had less than 0.1 s of it",
              f"in {sum(x > 0 for x in up_ok)} of the {len(up_ok)} trials that did not fall as well (median "
              f"{np.median(up_ok):.2f} s, against {np.median([r['hand_table_s'] for r in upright if r['fell']]):.2f} s "
              f"in the {sum(r['fell'] for r in upright)} that fell)"):
        assert q in text, q
    assert all(r["fell"] for r in over(1.0)) and all(r["hand_table_s"] == 0 for r in fast_table if r["controller"] == "locked")
    pushes = MS.check_study(DATA_DIR / "experiments" / "manipulation_push_25kg")["push_rows"]
    key = lambda r: (r["policy"], r["seed"], r["impulse"])  # noqa: E731
    locked = {key(r): r["survived"] for r in pushes if r["controller"] == "locked"}
    pairs = lambda c: (sum(locked[key(r)] and not r["survived"] for r in pushes if r["controller"] == c),  # noqa: E731
                       sum(r["survived"] and not locked[key(r)] for r in pushes if r["controller"] == c))
    assert f"{pairs('ik')[0]} pairs against {pairs('ik')[1]} for `ik`" in text
    assert f"{pairs('ik_thesis')[0]} against {pairs('ik_thesis')[1]} with the thesis law (p" in text
    pushes = MS.check_study(DATA_DIR / "experiments" / "manipulation_push_25kg_accel50")["push_rows"]
    locked = {key(r): r["survived"] for r in pushes if r["controller"] == "locked"}
    assert (f"`ik` has {pairs('ik')[0]} pair{'s' if pairs('ik')[0] != 1 else ''} against {pairs('ik')[1]} (p" in text
            and f"the thesis law {pairs('ik_thesis')[0]} against {pairs('ik_thesis')[1]}." in text)


def test_the_default_command_is_the_shipped_study_and_reproduce_runs_it(monkeypatch, tmp_path):
    from husls_lib import paths as P
    from husls_lib import reproduce as R

    shipped = MS.check_study(P.DATA_DIR / "experiments" / "manipulation_study")
    cmd = CM.parse_command(MS.ManipulationCommand, shipped["meta"]["command"])
    default = MS.ManipulationCommand()
    assert [P.repo_relative(x) for x in cmd.policies] == [P.repo_relative(x) for x in default.policies]
    assert dataclasses.replace(cmd, out=default.out, policies=default.policies) == default
    ran = []
    monkeypatch.setattr(R, "reproduce", lambda *a, **k: {"tables": {}, "figures": []})
    monkeypatch.setattr(R.RE, "format_markdown", lambda tables: "")
    monkeypatch.setattr(MS, "run_command", lambda c: ran.append(c) or {})
    R.run_command(R.ReproduceConfig(out=str(tmp_path / "results"), figures=str(tmp_path / "figures"), manipulation=True))
    assert [c.out for c in ran] == [str(tmp_path / "results" / "manipulation" / n) for n in MS.SHIPPED_STUDIES]
    for c, name in zip(ran, MS.SHIPPED_STUDIES):  # each study's own recorded command, only the folder changed
        recorded = MS.check_study(P.DATA_DIR / "experiments" / name)["meta"]["command"]
        parsed = CM.parse_command(MS.ManipulationCommand, recorded)
        assert dataclasses.replace(c, out=parsed.out) == parsed
    assert {"--tasks place place_upright pick", "--push-impulses 40 60 80"} <= {x for c in ran for x in (
        "--tasks " + " ".join(c.tasks), "--push-impulses " + " ".join(f"{i:g}" for i in c.push_impulses))}


def test_a_push_while_carrying_runs_the_task_controller(monkeypatch):
    """run_carry_push (the push rows' trial): the task controller runs every control step of a pushed carry."""
    from husls_lib.policy_files import load_any
    from husls_lib.push import PushConfig

    policy = load_any("data/experiments/envelope_seed0")
    calls = []
    real = MA.TaskController.targets
    monkeypatch.setattr(MA.TaskController, "targets", lambda self, st: calls.append(st.time) or real(self, st))
    cfg = MA.ManipConfig(task="carry", controller="ik", duration=1.0)
    out = MS.run_carry_push(policy, 0, cfg, PushConfig(impulse=0.0, earliest=0.2))
    assert out["survived"] and out["push_step"] >= 10 and len(calls) == 50
    assert 0.5 <= out["object_mass_kg"] <= 2.9
    with pytest.raises(ValueError, match="needs task 'carry'"):
        MS.run_carry_push(policy, 0, MA.ManipConfig(task="touch"), PushConfig())
    learned = MS.run_carry_push(policy, 0, dataclasses.replace(cfg, task="carry_repeat"), PushConfig(impulse=0.0, earliest=0.2))
    assert learned["object_mass_kg"] == out["object_mass_kg"] and learned["survived"]  # carry's draws
    with pytest.raises(ValueError, match="push_impulses \\[60.0\\] push a carry trial"):
        MS.ManipulationCommand(tasks=("touch",), push_impulses=(60.0,)).validated()


def test_docs_quote_the_full_size_studies():
    """docs/results.md "At the issue's full size": the counts are the shipped rows' (34 seeds on each of the three
    envelope walkers, locked and ik), and their seeds 0-4 are the 5-seed studies' trials to 1e-6."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    load = lambda f: MS.check_study(DATA_DIR / "experiments" / f)["rows"]  # noqa: E731
    rows = load("manipulation_envelope_full") + load("manipulation_pick_envelope_full")
    pick = lambda task, c="ik": [r for r in rows if (r["task"], r["controller"]) == (task, c)]  # noqa: E731
    assert all(len(pick(t, c)) == 102 for t in ("carry", "touch_intercept", "place_contact", "pick") for c in ("locked", "ik"))
    n = lambda task, k, c="ik": round(sum((3 if task == "touch_intercept" else 1) * r[k] for r in pick(task, c)))  # noqa: E731
    rms = {c: np.mean([np.mean([r["object_acc_rms"] for r in pick("carry", c) if r["policy"] == p])
                       for p in sorted({r["policy"] for r in rows})]) for c in ("ik", "locked")}
    assert (f"touch {n('touch_intercept', 'touched')} of 306, carry {rms['ik']:.2f} m/s² against {rms['locked']:.2f}, "
            f"place {n('place_contact', 'placed')} of 102 with {n('place_contact', 'fell')} of 102 falling, "
            f"pick {n('pick', 'picked')} of 102") in docs
    assert f"**Touch:** {n('touch_intercept', 'touched')} of 306 targets" in docs
    assert f"`locked` {n('touch_intercept', 'touched', 'locked')} of 306; no falls" in docs
    assert f"{rms['ik']:.2f} m/s² against the locked arms' {rms['locked']:.2f}, {rms['ik'] / rms['locked']:.2f} of it" in docs
    assert f"**Place:** {n('place_contact', 'placed')} of 102 boxes" in docs and f"{n('place_contact', 'fell')} of 102 falls" in docs
    per = [round(sum(r["picked"] for r in pick("pick") if r["policy"] == f"data/policies/{w}")) for w in ("envelope", "envelope_s3", "envelope_s6")]
    assert f"**Pick:** {n('pick', 'picked')} of 102 (19 %; the walkers {per[0]}, {per[1]} and {per[2]} of 34" in docs
    over = {t: sum(r["speed_ratio_peak"] > 1.1 for r in pick(t)) for t in ("pick", "place_contact", "carry", "touch_intercept")}
    assert (f"in {over['pick']} of 102 pick trials and {over['place_contact']} of 102 place trials with `ik`" in docs
            and f"in {over['carry']} carry trials ({sum(r['speed_ratio_peak'] > 1.1 for r in pick('carry', 'locked'))} with "
            f"the arms locked" in docs and f"and in {over['touch_intercept']} touch trials" in docs)
    assert all(r["fell"] == 0 for t in ("carry", "touch_intercept", "pick") for r in pick(t))
    earlier = {(r["policy"], r["task"], r["controller"], r["seed"]): r
               for f in ("manipulation_envelope_seeds", "manipulation_pick_envelope_seeds") for r in load(f)}
    same = [(r, earlier[(r["policy"], r["task"], r["controller"], r["seed"])]) for r in rows if r["seed"] < 5]
    assert len(same) == 120
    for a, b in same:
        for k, v in a.items():
            if isinstance(v, float) and np.isfinite(v):
                assert b[k] == pytest.approx(v, abs=1e-6), (a["policy"], a["task"], a["seed"], k)


def test_the_tradeoff_figure_draws_the_curve_over_walkers_with_its_ci():
    """Over walkers (black): ik at its mean over walkers, its bars the CI of its random-effects difference from
    locked on both axes (about the point as about the difference's estimate)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = _fake_rows()
    fig = MS.tradeoff_figure(rows)
    ax = fig.axes[0]
    summary = {(r["controller"], r["metric"]): r for r in MS.summarize(rows)}
    x, y = (np.mean([np.mean([r[m] for r in rows if (r["policy"], r["controller"]) == (p, "ik")]) for p in "abc"])
            for m in ("object_err_cm", "gcsm_mm"))
    a, b = summary[("ik", "object_err_cm")]["vs_locked"], summary[("ik", "gcsm_mm")]["vs_locked"]
    bars = [c for c in ax.containers if isinstance(c, matplotlib.container.ErrorbarContainer)]
    assert len(bars) == 1
    line, _, (xbar, ybar) = bars[0]
    assert line.get_xdata()[0] == pytest.approx(x) and line.get_ydata()[0] == pytest.approx(y)
    xs = xbar.get_segments()[0][:, 0]
    assert sorted(xs) == pytest.approx([x + a["effect_low"] - a["effect"], x + a["effect_high"] - a["effect"]])
    ys = ybar.get_segments()[0][:, 1]
    assert sorted(ys) == pytest.approx([y + b["effect_low"] - b["effect"], y + b["effect_high"] - b["effect"]])
    fig.canvas.draw()  # the legend sits beside the panels, over none of them
    legend = fig.legends[0].get_window_extent()
    assert not any(a.get_legend() for a in fig.axes) and legend.x0 >= max(a.get_window_extent().x1 for a in fig.axes)
    plt.close(fig)
    one = MS.tradeoff_figure([r for r in rows if r["policy"] == "a"])  # one walker: no curve over walkers
    assert not one.axes[0].containers
    plt.close(one)


def test_docs_quote_the_tradeoff_on_the_envelope_walkers():
    """docs/results.md "The trade-off on the three envelope walkers": the weights' task numbers are the shipped
    summary's means over walkers, no unpushed trial fell, and the pushed pairs' Holm p are those quoted."""
    from scipy import stats

    from husls_lib import analysis as A
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    rec = MS.check_study(DATA_DIR / "experiments" / "manipulation_tradeoff_envelope_seeds")
    mean = {(r["task"], r["controller"], r["com_weight"], r["metric"]): np.mean([np.nan if v is None else v for v in
                                                                                 r["per_policy"].values()])
            for r in rec["summary"]}
    err = [mean[("carry", "ik_com", w, "object_err_cm")] for w in (0.3, 1.0, 3.0, 10.0)]
    assert (f"Carry's object error is {mean[('carry', 'ik', 0.0, 'object_err_cm')]:.2f} cm with `ik` and "
            + " / ".join(f"{e:.2f}" for e in err) + " cm at w = 0.3 / 1 / 3 / 10") in docs
    touch = [mean[("touch_intercept", "ik_com", w, "touched")] for w in (0.3, 1.0, 3.0, 10.0)]
    assert (f"touch {mean[('touch_intercept', 'ik', 0.0, 'touched')]:.2f} of the targets with `ik` and "
            + " / ".join(f"{t:.2f}" for t in touch)) in docs
    assert sum(r["fell"] for r in rec["rows"]) == 0 and len(rec["rows"]) == 180 and "(0 of 180)" in docs
    push = rec["push_rows"]
    key = lambda r: (r["policy"], r["seed"], r["impulse"])  # noqa: E731
    locked = {key(r): r["survived"] for r in push if r["controller"] == "locked"}
    ps = []
    for w in (0.0, 0.3, 1.0, 3.0, 10.0):
        mine = [r for r in push if r["controller"] != "locked" and r["com_weight"] == w]
        worse = sum(locked[key(r)] and not r["survived"] for r in mine)
        better = sum(r["survived"] and not locked[key(r)] for r in mine)
        ps.append(stats.binomtest(worse, worse + better).pvalue)
    holm = A.holm(ps)
    assert f"only w = 10 stays below 0.05 ({holm[4]:.2g}; w = 3 {holm[3]:.2g})" in docs and holm[4] < 0.05 <= min(holm[:4])


def test_docs_quote_learning_the_bob():
    """docs/results.md "Learning the bob": carry_repeat steadies every one of the 102 full-size trials, the numbers
    quoted are the shipped rows', and its carry rows are the full-size study's to the bit."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    rows = MS.check_study(DATA_DIR / "experiments" / "manipulation_repeat_envelope_full")["rows"]
    full = {(r["policy"], r["seed"], r["controller"]): r for r in MS.check_study(
        DATA_DIR / "experiments" / "manipulation_envelope_full")["rows"] if r["task"] == "carry"}
    by = {(r["policy"], r["seed"], r["task"], r["controller"]): r for r in rows}
    assert len(rows) == 408 and sum(r["fell"] for r in rows) == 0 and "(0 of 408 trials)" in docs
    assert all(by[(p, s, "carry", c)] == r for (p, s, c), r in full.items())
    walkers = sorted({r["policy"] for r in rows})
    mean = lambda task, c, k: np.mean([np.mean([by[(p, s, task, c)][k] for s in range(34)]) for p in walkers])  # noqa: E731
    assert all(by[(p, s, "carry_repeat", "ik")]["object_acc_rms"] < by[(p, s, "carry", "ik")]["object_acc_rms"]
               for p in walkers for s in range(34))
    assert all(by[(p, s, "carry_repeat", "locked")] == dict(by[(p, s, "carry", "locked")], task="carry_repeat")
               for p in walkers for s in range(34))
    lo, a, b = (mean(t, c, "object_acc_rms") for t, c in (("carry", "locked"), ("carry", "ik"), ("carry_repeat", "ik")))
    ratio = [np.mean([by[(p, s, "carry_repeat", "ik")]["object_acc_rms"] for s in range(34)])
             / np.mean([by[(p, s, "carry", "locked")]["object_acc_rms"] for s in range(34)]) for p in walkers]
    assert (f"falls on each of the 102 trials, from {a:.2f} to {b:.2f} m/s² (mean over walkers), {b / lo:.2f} of "
            f"`locked`'s {lo:.2f} (the walkers " + " / ".join(f"{x:.2f}" for x in ratio) + ")") in docs
    half = {t: sum(by[(p, s, t, "ik")]["object_acc_rms"] <= by[(p, s, "carry", "locked")]["object_acc_rms"] / 2
                   for p in walkers for s in range(34)) for t in ("carry", "carry_repeat")}
    assert (f"by {102 - half['carry_repeat']} of the 102 trials: one is at or below half of its `locked` pair (none "
            f"without learning)") in docs and half == {"carry": 0, "carry_repeat": 1}
    over = {t: sum(by[(p, s, t, "ik")]["speed_ratio_peak"] > 1.1 for p in walkers for s in range(34))
            for t in ("carry", "carry_repeat")}
    assert f"1.1× Gen3's in {over['carry_repeat']} of the 102 trials, against {over['carry']} without learning" in docs
    assert (f"from {mean('carry', 'ik', 'object_err_cm'):.2f} to {mean('carry_repeat', 'ik', 'object_err_cm'):.2f} cm"
            in docs)
    sat = [round(100 * mean(t, "ik", "arm_saturated_share")) for t in ("carry", "carry_repeat")]
    assert f"torque limit from {sat[0]} % to {sat[1]} %" in docs


def test_docs_quote_learning_the_bob_pushed():
    """docs/results.md "Learning the bob, pushed": survivors and trial pairs from the shipped push rows; its carry
    pushes are the trade-off study's trials and its unpushed rows the full-size study's seeds 0-4, to the bit."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    load = lambda f: MS.check_study(DATA_DIR / "experiments" / f)  # noqa: E731
    rec = load("manipulation_repeat_push_envelope_seeds")
    key = lambda r: (r["policy"], r["seed"], r["controller"], r["com_weight"], r["impulse"])  # noqa: E731
    traded = {key(r): r for r in load("manipulation_tradeoff_envelope_seeds")["push_rows"]}
    carry = [r for r in rec["push_rows"] if r["task"] == "carry"]
    assert len(carry) == 180 and all({k: v for k, v in r.items() if k != "task"} == traded[key(r)] for r in carry)
    full = {(r["policy"], r["seed"], r["task"], r["controller"]): r for r in load("manipulation_repeat_envelope_full")["rows"]}
    assert len(rec["rows"]) == 60 and all(full[(r["policy"], r["seed"], r["task"], r["controller"])] == r for r in rec["rows"])
    alive = {(t, c): [sum(r["survived"] for r in rec["push_rows"] if (r["task"], r["controller"], r["impulse"]) == (t, c, i))
                      for i in (60.0, 80.0, 100.0)] for t in ("carry", "carry_repeat") for c in ("locked", "ik")}
    fmt = lambda v: " / ".join(map(str, v))  # noqa: E731
    assert (f"`ik` with learning survives {fmt(alive[('carry_repeat', 'ik')])} of 30, without it {fmt(alive[('carry', 'ik')])}, "
            f"the locked arms {fmt(alive[('carry', 'locked')])}") in docs
    assert alive[("carry_repeat", "locked")] == alive[("carry", "locked")]
    ik = {t: {key(r): r["survived"] for r in rec["push_rows"] if (r["task"], r["controller"]) == (t, "ik")}
          for t in ("carry", "carry_repeat")}
    only = [sum(ik[a][k] and not ik[b][k] for k in ik[a]) for a, b in (("carry", "carry_repeat"), ("carry_repeat", "carry"))]
    assert f"{only[0]} trials fall only with learning and {only[1]} only without" in docs


def test_docs_quote_the_held_out_walker():
    """docs/results.md "A fourth walker, held out": envelope_s1's counts beside the first three walkers', from the
    shipped rows; its studies ran at the full-size studies' settings."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    load = lambda f: MS.check_study(DATA_DIR / "experiments" / f)  # noqa: E731
    mine = load("manipulation_envelope_s1_full")["rows"] + load("manipulation_pick_envelope_s1_full")["rows"]
    three = (load("manipulation_envelope_full")["rows"] + load("manipulation_pick_envelope_full")["rows"]
             + load("manipulation_repeat_envelope_full")["rows"])
    for a, b in (("manipulation_envelope_s1_full", "manipulation_envelope_full"),
                 ("manipulation_pick_envelope_s1_full", "manipulation_pick_envelope_full")):
        ca, cb = (CM.parse_command(MS.ManipulationCommand, load(f)["meta"]["command"]) for f in (a, b))
        assert ca.base() == cb.base() and ca.seeds == cb.seeds == 34 and ca.policies == ("data/policies/envelope_s1",)
    assert {r["policy"] for r in mine} == {"data/policies/envelope_s1"} and sum(r["fell"] for r in mine) == 0
    assert len(mine) == 340 and "No falls in its 340 trials" in docs
    count = lambda rows, task, k, p=None: round(sum((3 if task == "touch_intercept" else 1) * r[k] for r in rows  # noqa: E731
                                                    if (r["task"], r["controller"]) == (task, "ik") and p in (None, r["policy"])))
    walkers = [f"data/policies/{w}" for w in ("envelope", "envelope_s3", "envelope_s6")]
    per = lambda task, k: " / ".join(str(count(three, task, k, p)) for p in walkers)  # noqa: E731
    assert (f"**Touch:** {count(mine, 'touch_intercept', 'touched')} of 102 targets within 3 cm (`locked` "
            f"{round(sum(3 * r['touched'] for r in mine if (r['task'], r['controller']) == ('touch_intercept', 'locked')))}), "
            f"against {per('touch_intercept', 'touched')}") in docs
    assert f"**Place:** {count(mine, 'place_contact', 'placed')} of 34 within 10 cm and flat, against {per('place_contact', 'placed')}" in docs
    assert f"**Pick:** {count(mine, 'pick', 'picked')} of 34, against {per('pick', 'picked')}" in docs
    rms = {(t, c): np.mean([r["object_acc_rms"] for r in mine if (r["task"], r["controller"]) == (t, c)])
           for t, c in (("carry", "locked"), ("carry", "ik"), ("carry_repeat", "ik"))}
    assert (f"{rms[('carry', 'ik')]:.2f} m/s² against the locked arms' {rms[('carry', 'locked')]:.2f}, "
            f"{rms[('carry', 'ik')] / rms[('carry', 'locked')]:.2f} of it; with `carry_repeat` {rms[('carry_repeat', 'ik')]:.2f}, "
            f"{rms[('carry_repeat', 'ik')] / rms[('carry', 'locked')]:.2f}") in docs


def _place_contrast(docs: str, rows: dict, walkers: list, new: str, old: str):
    """The checks two place rows' docs sections share: '**Place:** N of 136 ... against `old`'s M of 136', the
    per-walker counts and the first three walkers' total; returns (placed(task, walker), only(a, b))."""
    placed = lambda task, p: round(sum(rows[(task, "ik", p, s)]["placed"] for s in range(34)))  # noqa: E731
    per = lambda task: " / ".join(str(placed(task, p)) for p in walkers)  # noqa: E731
    total = lambda task, ws=walkers: sum(placed(task, p) for p in ws)  # noqa: E731
    assert (f"**Place:** {total(new)} of 136 boxes within 10 cm and flat ({100 * total(new) / 136:.0f} %; "
            f"goal 90 %), against `{old}`'s {total(old)} of 136") in docs
    assert f"{per(new)} of 34, against {per(old)}" in docs
    assert f"On the first three walkers it is {total(new, walkers[:3])} of 102" in docs
    only = lambda a, b: sum(bool(rows[(a, "ik", p, s)]["placed"]) and not rows[(b, "ik", p, s)]["placed"]  # noqa: E731
                            for p in walkers for s in range(34))
    return placed, only, total


def test_docs_quote_the_place_high_study():
    """docs/results.md "Coming in higher": place_high's counts per walker beside place_contact's, from the shipped
    rows, at the full-size studies' settings; its locked rows are place_contact's (the plan's height unused)."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    load = lambda f: MS.check_study(DATA_DIR / "experiments" / f)  # noqa: E731
    high = load("manipulation_place_high_envelope_full")
    old = load("manipulation_envelope_full")["rows"] + load("manipulation_envelope_s1_full")["rows"]
    ca, cb = (CM.parse_command(MS.ManipulationCommand, c) for c in (high["meta"]["command"],
                                                                 load("manipulation_envelope_full")["meta"]["command"]))
    assert ca.base() == cb.base() and ca.seeds == 34 and ca.tasks == ("place_high",)
    walkers = [f"data/policies/{w}" for w in ("envelope", "envelope_s3", "envelope_s6", "envelope_s1")]
    assert list(ca.policies) == walkers
    rows = {(r["task"], r["controller"], r["policy"], r["seed"]): r for r in high["rows"] + old}
    placed, only, total = _place_contrast(docs, rows, walkers, "place_high", "place_contact")
    assert f"against {total('place_contact', walkers[:3])}. Three walkers gain and the held-out one loses" in docs
    gain = [placed("place_high", p) - placed("place_contact", p) for p in walkers]
    assert sum(g > 0 for g in gain[:3]) == 3 and f"held-out one loses {-gain[3]}" in docs
    assert (f"{only('place_high', 'place_contact')} boxes are placed only when coming in higher and "
            f"{only('place_contact', 'place_high')} only at 0.08 m") in docs
    assert sum(r["fell"] for r in high["rows"]) == 0 and "**No falls** in its 136 trials" in docs
    ik = [r for r in high["rows"] if r["controller"] == "ik"]
    bins = ((0.5, 1.1), (1.1, 1.7), (1.7, 2.3), (2.3, 2.9))
    share = [np.mean([r["placed"] for r in ik if lo <= r["object_mass_kg"] < hi]) for lo, hi in bins]
    assert " / ".join(f"{x:.2f}" for x in share) in docs
    miss = [r for r in ik if not r["placed"]]
    touched = [r for r in miss if r["contact"]]
    assert (f"{len(touched)} of its {len(miss)} misses let go on touching the table, and "
            f"{sum(not r['on_table'] for r in touched)} of them end off it") in docs
    for p in walkers:  # with the arms held the plan's height is never used: place_contact's locked trials
        for s in range(34):
            a, b = rows[("place_high", "locked", p, s)], rows[("place_contact", "locked", p, s)]
            assert a.keys() == b.keys()
            for k in a:
                if k != "task":
                    assert np.isclose(a[k], b[k], rtol=1e-9, atol=0) if isinstance(a[k], float) else a[k] == b[k], (p, s, k)


def test_docs_quote_the_place_deep_study():
    """docs/results.md "A table as deep as the target": place_deep's counts per walker beside place_high's, the
    discordant pairs, falls and misses from the shipped rows, at place_high's settings; the locked box's touches."""
    from husls_lib.paths import DATA_DIR, ROOT

    docs = " ".join((ROOT / "docs" / "results.md").read_text().split())
    load = lambda f: MS.check_study(DATA_DIR / "experiments" / f)  # noqa: E731
    deep, high = load("manipulation_place_deep_envelope_full"), load("manipulation_place_high_envelope_full")
    ca, cb = (CM.parse_command(MS.ManipulationCommand, r["meta"]["command"]) for r in (deep, high))
    assert ca.base() == cb.base() and ca.seeds == cb.seeds == 34 and ca.policies == cb.policies
    assert ca.tasks == ("place_deep",) and cb.tasks == ("place_high",)
    walkers = list(ca.policies)
    rows = {(r["task"], r["controller"], r["policy"], r["seed"]): r for r in deep["rows"] + high["rows"]}
    placed, only, _ = _place_contrast(docs, rows, walkers, "place_deep", "place_high")
    assert all(placed("place_deep", p) > placed("place_high", p) for p in walkers) and "Every walker gains" in docs
    assert only("place_high", "place_deep") == 0
    assert f"{only('place_deep', 'place_high')} boxes are placed only on the deeper top and none only on the built one" in docs
    assert sum(r["fell"] for r in deep["rows"]) == 0 and "**No falls** in its 136 trials." in docs
    miss = [r for r in deep["rows"] if r["controller"] == "ik" and not r["placed"]]
    near = sorted(r["place_err_cm"] for r in miss if r["on_table"])
    slid = sorted(r["place_err_cm"] for r in miss if not r["on_table"] and not r["late"])
    late = sorted(r["place_err_cm"] for r in miss if r["late"])
    assert (f"{len(near)} of its {len(miss)} misses rest flat on the top {near[0]:.1f}–{near[-1]:.1f} cm from the spot"
            in docs and all(r["tilt_end_deg"] < 10 for r in miss if r["on_table"]))
    assert f"{len(slid)} slide off ({slid[0]:.0f}–{slid[-1]:.0f} cm), and {len(late)}, let go at the deadline" in docs
    assert f"end {late[0]:.0f} and {late[1]:.0f} cm away" in docs
    touches = {t: round(sum(r["contact"] for r in rows_ if r["controller"] == "locked"))
               for t, rows_ in (("deep", deep["rows"]), ("high", high["rows"]))}
    assert (f"the carried box now touches the top** in {touches['deep']} of the 136 trials" in docs
            and f"{touches['high']} of 136 on the built top" in docs)
