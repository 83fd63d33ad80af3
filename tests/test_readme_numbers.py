"""Every number the README and docs/ quote from a shipped file equals that file's value.

Each quote is built here from the shipped file (written by the command named in it: the
reference by ``python -m husls_lib.reference generate``, whose own values
``tests/test_reference.py`` recomputes; the study by ``python -m husls_lib.reproduce``, which
``tests/test_reproduce.py`` recomputes; the walking bar by ``python -m husls_lib.evaluate``;
training by ``python -m husls_lib.train``; each published with ``python -m husls_lib.ship``) and must appear in README.md verbatim. When a shipped file is regenerated,
this test names every README number that went stale.
"""
import csv
import functools
import json
import re

import pytest

from husls_lib import paths as P
from husls_lib import recording as RC
from husls_lib import report as RE
from husls_lib import study as ST

README = "\n".join((P.ROOT / f).read_text() for f in ("README.md", "docs/results.md", "docs/methods.md"))
MINUS = "\u2212"  # the README writes negative numbers with a minus sign


def _json(rel: str) -> dict:
    return json.loads((P.ROOT / rel).read_text())


def signed(x: float, fmt: str) -> str:
    return format(x, "+" + fmt).replace("-", MINUS)


def pct(x: float, digits: int = 0) -> str:
    return f"{100 * x:.{digits}f} %"


# ------------------------------------------------------------------ the reference --
def reference_quotes() -> list[str]:
    v = _json("data/reference/h1_walk.json")["validation"]
    return [f"max joint rate {v['max_joint_rate_rad_s']:.1f} rad/s",
            f"touchdown jump {v['touchdown_jump_rad']:.2f} rad",
            f"slip {1000 * v['stance_slip_m']:.1f} mm",
            f"of the cycle falls after {v['pd_replay_seconds']:.2f} s, of the whole walk after "
            f"{v['pd_replay_walk_seconds']:.2f} s"]


# ----------------------------------------------------------------------- the study --
STUDY_ROWS = {  # README row label -> (metric in results.csv, number format)
    "DTW of the CoM path (sum, m)": ("dtw", ".1f"),
    "DTW, mean height offset removed (sum, m)": ("dtw_height_removed", ".1f"),
    "CoM height above the baseline's (m)": ("com_height_offset", "+.3f"),
    "DTW, detrended paths (sum, m)": ("dtw_detrended", ".1f"),
    "lateral drift (m)": ("lateral_drift", "+.2f"),
    "GCSM (m, per-trial median)": ("gcsm", ".3f"),
    "GRF orientation error (°)": ("grf_error", ".1f"),
    "right foot's load share": ("grf_right_share", ".3f"),
    "GRF variance asymmetry (R − L)/(R + L)": ("grf_variance_asymmetry", "+.3f"),
}
CLAIM_UNITS = {"dtw": ("{:.1f}", ""), "gcsm": ("{:.1f}", " mm"), "grf_error": ("{:.1f}", "°")}
CELLS = ("baseline", "static_reach", "static_reach_balanced", "neutral", "neutral_balanced")


def study_medians() -> dict:
    with (P.ROOT / "figures" / "results.csv").open() as f:
        return {(r["metric"], r["scenario"]): float(r["median"]) for r in csv.DictReader(f)}


def contrast_p(metric: str, contrast: str) -> float:
    """p of a contrast row of figures/results.md."""
    for line in (P.ROOT / "figures" / "results.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 8 and cells[0] == metric and cells[1] == contrast:
            return float(cells[7])
    raise AssertionError(f"figures/results.md has no contrast {metric} / {contrast}")


def study_quotes() -> list[str]:
    med = study_medians()
    out = []
    for label, (metric, fmt) in STUDY_ROWS.items():
        cells = []
        for c in CELLS:
            v = med.get((metric, c))
            cells.append("—" if v is None else signed(v, fmt[1:]) if fmt.startswith("+") else format(v, fmt))
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    out += claim_rows()
    return out


@functools.lru_cache(maxsize=1)
def shipped_tables() -> dict:
    """The study's tables at full precision, recomputed from data/study/*.npz (the table's cells, the
    mass cells, the arm-controller cells): quotes are rounded once, from these, never from the
    4-digit figures/results.md (rounding a rounded number is off by one in the last digit)."""
    from husls_lib import scenarios as S

    def load(name):
        return RC.load_results(P.RESULTS_DIR / name)

    cells = {c: load(f"{c}.npz") for c in S.SCENARIOS}
    tables = ST.results_tables(cells)
    tables["mass"] = ST.mass_effects(cells, {m: {c: load(f"{c}_{m:g}kg.npz") for c in ST.MASS_CELLS}
                                             for m in ST.MASS_LEVELS})
    tables["controllers"] = ST.controller_effects(cells, {c: load(f"neutral_balanced_{c}.npz")
                                                          for c in ("momentum", "qp", "trim")})
    return tables


def claim_rows() -> list[str]:
    """The README's claims table, one row per claim (its verdict, effect [95 % CI] and Holm-corrected
    p), in the README's units, from the full-precision tables."""
    rows = []
    for v in shipped_tables()["verdicts"]:
        fmt, unit = CLAIM_UNITS[ST.CLAIMS[v["claim"]][0]]
        scale = 1000.0 if ST.CLAIMS[v["claim"]][0] == "gcsm" else 1.0
        num = lambda x: fmt.format(x * scale).replace("-", MINUS)  # noqa: E731
        rows.append(f"| {v['thesis']} | **{v['verdict']}** | {num(v['effect'])} [{num(v['effect_low'])}, "
                    f"{num(v['effect_high'])}]{unit} | {num(v['smallest_effect'])}{unit} | {v['p_holm']:.2g} |")
    assert len(rows) == 5, rows
    fact = next(f for f in shipped_tables()["factorial"]
                if f["metric"] == "gcsm" and f["contrast"].startswith("balancer main effect"))
    rows.append(f"lowers the\nGCSM by {-1000 * fact['effect']:.1f} mm [{-1000 * fact['effect_high']:.1f}, "
                f"{-1000 * fact['effect_low']:.1f}] at both poses")
    return rows


def mass_rows() -> list[str]:
    """The README's payload-mass table: the balancer's effect per SL mass, full precision."""
    eff = {(r["mass_kg"], r["metric"]): [(1000.0 if r["metric"] == "gcsm" else 1.0) * r[k]
                                          for k in ("effect", "effect_low", "effect_high")]
           for r in shipped_tables()["mass"]}
    fmt = lambda v: signed(v, ".1f")  # noqa: E731
    rows = []
    for mass in sorted({m for m, _ in eff}):
        parts = [f"{fmt(e)} [{fmt(lo)}, {fmt(hi)}]{u}" for (e, lo, hi), u in
                 ((eff[(mass, "gcsm")], " mm"), (eff[(mass, "grf_error")], "°"), (eff[(mass, "dtw")], ""))]
        rows.append(f"| {mass:g} kg | " + " | ".join(parts) + " |")
    assert len(rows) == 3, rows
    return rows


def gcsm_cycle_quotes() -> list[str]:
    """docs/results.md's paragraph on GCSM's cycle: cycles per touchdown and the GCSM claims' effects
    under the pinned definition and the step-spaced one, and the baseline's peak spacing."""
    import numpy as np

    from husls_lib import constants as C
    from husls_lib import metrics as M

    rows = shipped_tables()["gcsm_sensitivity"]
    pinned, step = ([r for r in rows if r["definition"].startswith(k)] for k in ("pinned", "cycles >="))
    per = [r["cycles_per_touchdown"] for r in (pinned[0], step[0])]
    laden = [v for c, v in per[0].items() if c != "baseline"]
    mm = lambda r: format(1000 * r["effect"], ".1f").replace("-", MINUS)  # noqa: E731
    base = RC.load_results(P.RESULTS_DIR / "baseline.npz")
    gaps = np.concatenate([np.diff(M.cycle_peaks(M.trial_d(base, s), C.CONTROL_DT)) for s in range(len(base["seeds"]))])
    short, long = (C.CONTROL_DT * np.percentile(gaps, q) for q in (25, 75))
    return [f"{min(laden):.2f}–{max(laden):.2f} cycles per touchdown in the laden cells and {per[0]['baseline']:.2f} in the baseline",
            f"peaks come {short:.2f} s and {long:.2f} s apart in turn",
            f"({min(per[1].values()):.2f}–{max(per[1].values()):.2f} cycles per touchdown)",
            f"dynamic vs static {mm(pinned[0])} mm → {mm(step[0])} mm, dynamic vs\nbaseline {mm(pinned[1])} mm → "
            f"{mm(step[1])} mm"]


def controller_rows() -> list[str]:
    """docs/results.md's table of each arm controller in unperturbed walking (effect on - off
    [95 % CI]: GCSM in mm, GRF error in deg, DTW), full precision."""
    labels = {"thesis": "thesis law (g = 0.02)", "momentum": "momentum (k = 5 kg m²)", "qp": "QP (mink)",
              "trim": "static CoM trim"}
    digits = {"thesis": (1, 2, 2), "momentum": (1, 2, 1), "qp": (1, 2, 2), "trim": (1, 2, 1)}
    eff = {(r["controller"], r["metric"]): r for r in shipped_tables()["controllers"]}
    rows = []
    for name, label in labels.items():
        parts = []
        for metric, d in zip(("gcsm", "grf_error", "dtw"), digits[name]):
            r, s = eff[(name, metric)], 1000.0 if metric == "gcsm" else 1.0
            num = lambda x: format(x * s, f".{d}f").replace("-", MINUS)  # noqa: E731
            parts.append(f"{signed(r['effect'] * s, f'.{d}f')} [{num(r['effect_low'])}, {num(r['effect_high'])}]")
        rows.append(f"| {label} | " + " | ".join(parts) + " |")
    return rows


def sweep_quotes() -> list[str]:
    sweep = _json("data/study/gain_sweep.json")
    rows = {(r["variant"], r["gain"]): r for r in sweep["rows"]}
    off, best = rows[("off", 0.0)], rows[(sweep["best"]["variant"], sweep["best"]["gain"])]
    law = [r for r in sweep["rows"] if r["variant"] == "thesis" and r["falls"] == 0]
    default = min(law, key=lambda r: r["median_gcsm_m"])  # the thesis law's best gain: the default since
    from husls_lib.balance import BalanceConfig

    assert default["gain"] == BalanceConfig().gain
    return [f"g = {default['gain']:g} lowered the median GCSM\nfrom {off['median_gcsm_m']:.4f} to "
            f"{default['median_gcsm_m']:.4f} m, p = {default['p_vs_off']:.3f}",
            f"**{sweep['best']['variant']}-only** variant at g = {sweep['best']['gain']:g} brought it\nto "
            f"{best['median_gcsm_m']:.4f} m (p = {best['p_vs_off']:.3f})"]


def confirmation_quotes() -> list[str]:
    """The sagittal balancer on the study's seeds (data/experiments/sagittal_g0.2_study_seeds)."""
    from husls_lib import scenarios as S

    on = RC.load_results(P.ROOT / "data/experiments/sagittal_g0.2_study_seeds/neutral_balanced.npz")
    off = RC.load_results(P.RESULTS_DIR / "neutral.npz")
    assert on["meta"]["seeds"] == off["meta"]["seeds"] and len(on["meta"]["seeds"]) >= 30
    assert on["meta"]["balancer"]["axes"] == "x" and on["meta"]["balancer"]["gain"] == 0.2
    r_off = ST.gcsm_row(off)
    r_on = ST.gcsm_row(on, r_off["gcsm_per_trial"])
    cells = {n: RC.load_results(P.RESULTS_DIR / f"{n}.npz") for n in S.SCENARIOS}
    con = {c["metric"]: c for c in ST.results_tables({**cells, "neutral_balanced": on})["contrasts"]
           if c["contrast"] == "balancer at neutral: on vs off"}
    ev = {r["condition"]: r for r in _json("data/experiments/sagittal_g0.2_study_seeds/evaluation.json")["conditions"]}
    assert ev["balancer"]["balancer_gain"] == 0.2 and ev["balancer"]["meets_bar"]
    return [f"walks with it at g = 0.2 ({ev['balancer']['completed']}/{ev['balancer']['episodes']} completed, GRF "
            f"error {ev['balancer']['grf_orientation_error_deg']:.1f}°), but\nat 4× that gain only "
            f"{ev['balancer_4x']['completed']}/{ev['balancer_4x']['episodes']} complete",
            f"median GCSM {r_on['median_gcsm_m']:.4f} m against {r_off['median_gcsm_m']:.4f} m with the balancer\n"
            f"off, p = {r_on['p_vs_off']:.1g}, {r_on['falls']}/{r_on['trials']} falls",
            f"DTW {con['dtw']['median_a']:.1f} against {con['dtw']['median_b']:.1f} (p = {con['dtw']['p']:.2g})",
            f"rises to {con['grf_error']['median_a']:.1f}° from {con['grf_error']['median_b']:.1f}° "
            f"(p = {con['grf_error']['p']:.1g})"]


def distance_quotes() -> list[str]:
    """Mean CoM-CoS distance D of the study's cells (data/study)."""
    import numpy as np

    from husls_lib import metrics as M
    from husls_lib import scenarios as S

    def mean_d(cell):
        r = RC.load_results(P.RESULTS_DIR / f"{cell}.npz")
        return float(np.concatenate([M.trial_d(r, s) for s in range(len(r["valid"]))]).mean())
    laden = [mean_d(c) for c in S.SCENARIOS if c != "baseline"]
    span = f"{min(laden):.2f}–{max(laden):.2f} m"
    return [f"mean CoM–CoS distance D of {span} in the\nladen cells ({mean_d('baseline'):.2f} m unladen",
            f"while D is {span}, most of it"]


def torque_quote() -> list[str]:
    from husls_lib import figures as F
    from husls_lib import reproduce as RP

    res = RC.load_results(P.RESULTS_DIR / "static_reach.npz")
    ratios = F.torque_ratios(res, RP.torque_limits("sl"))
    joint1 = max(r for a, r in ratios.items() if a.startswith("sl_") and a.endswith("joint_1"))
    return [f"joint 1 needs up to {joint1:.1f}× Kinova's 32 N m (99th percentile, reach\npose"]


# ------------------------------------------------------------- the walking bar --
EVAL_ROWS = {  # (policy, condition) -> README row label
    ("baseline", "baseline"): "| `baseline` · unladen | training |",
    ("curriculum", "static_reach"): "| `curriculum` · `static_reach` | training |",
    ("curriculum", "neutral"): "| `curriculum` · `neutral` | training |",
    ("curriculum", "random_arms"): "| `curriculum` · `random_arms` | training |",
    ("curriculum", "balancer"): "| `curriculum` · `balancer` (g = 0.02, the default) | full contact |",
    ("curriculum", "balancer_4x"): "| `curriculum` · `balancer_4x` (g = 0.08) | full contact |",
}


def eval_row(r: dict) -> str:
    td = f"{r['touchdown_rate_hz']:.2f}"
    rel = r["touchdown_rate_hz"] / r["reference_touchdown_rate_hz"] - 1
    if abs(rel) >= 0.2:  # the README marks deviations near the bar's 25 % tolerance
        td += f" ({signed(100 * rel, '.0f')} %)".replace(MINUS, "-" if rel >= 0 else MINUS)
    return (f" {r['completed']}/{r['episodes']} | {r['mean_speed_m_s']:.3f} | {r['max_heading_change_deg']:.1f}° | "
            f"{r['max_lateral_drift_m']:.2f} m | {r['joint_rms_rad']:.3f} | {pct(r['flight_fraction'], 1)} | "
            f"{pct(r['double_support_fraction'])} | {td} | {r['grf_orientation_error_deg']:.1f}° |")


def eval_quotes() -> list[str]:
    out = []
    for (policy, condition), label in EVAL_ROWS.items():
        rows = {r["condition"]: r for r in _json(f"data/policies/{policy}/evaluation.json")["conditions"]}
        out.append(label + eval_row(rows[condition]))
    return out


def training_quotes() -> list[str]:
    cur, base = _json("data/policies/curriculum/run.json"), _json("data/policies/baseline/run.json")
    steps = lambda m: f"{m['final_step'] / 1e6:.2f} M steps"  # noqa: E731
    return [f"it met the bar at {steps(cur)}, {cur['total_wall_time_s'] / 60:.0f} min of training",
            f"(shipped `baseline`, {steps(base)})"]


def policies_readme_quotes() -> list[str]:
    cur, base = _json("data/policies/curriculum/run.json"), _json("data/policies/baseline/run.json")
    spaced = lambda n: f"{n:,}".replace(",", " ")  # noqa: E731
    s3, s4 = _json("data/policies/baseline_s3/run.json"), _json("data/policies/baseline_s4/run.json")
    for k, r in ((3, s3), (4, s4)):
        assert r["run_config"]["bar_episodes"] == 30 and r["seed"] == k
        assert _json(f"data/policies/baseline_s{k}/evaluation.json")["meets_bar"]
    return [f"stopped at the {spaced(base['final_step'])}-step checkpoint",
            f"its checkpoint at {spaced(cur['final_step'])} steps ({cur['total_wall_time_s'] / 60:.0f} min of training",
            f"bar met at {s3['bar_met_at_step'] / 1e6:.2f} M steps / {s3['wall_time_to_bar_s'] / 60:.1f} min",
            f"bar met at {s4['bar_met_at_step'] / 1e6:.2f} M steps / {s4['wall_time_to_bar_s'] / 60:.1f} min"]


def envelope_quotes() -> list[str]:
    """The envelope fine-tune (data/experiments/envelope_seed0) and its push tables."""
    import numpy as np

    ev = {r["condition"]: r for r in _json("data/experiments/envelope_seed0/evaluation.json")["conditions"]}
    bands = _json("data/experiments/envelope_seed0/corner_bands.json")
    out = [f"`push_lateral` **{ev['push_lateral']['completed']}/100**, `arm_corner_gen3` "
           f"**{ev['arm_corner_gen3']['completed']}/100**",
           f"**{ev['arm_corner']['completed']}/100 — fails**"]
    for r in bands["rows"]:
        (lo, hi), (v0, v1), (g0, g1) = r["band_hz"], r["peak_speed_rad_s"], r["over_gen3"]
        out.append(f"| {lo:g}–{hi:g} | {v0:.1f}–{v1:.1f} | {g0:.1f}–{g1:.1f} | {r['torque_over_gen3'][1]:.1f} | "
                   f"{r['trunk_force_n'][1]:.0f} | {r['completed']}/{r['episodes']} |")
    rows = {r["controller"]: r for r in _json("data/experiments/push_tables_envelope/push_table_1.json")["rows"]}
    off = rows["off"]
    out.append(f"**{off['i50']:.1f} N s** [{off['ci_low']:.1f}, {off['ci_high']:.1f}]")
    for name, label in (("thesis", "thesis law **{} N s**"), ("momentum", "law **{}**"), ("qp", "QP **{}**")):
        r = rows[name]
        out.append(label.format(signed(r["diff_n_s"], ".1f")) +
                   f" [{signed(r['diff_ci_low'], '.1f')}, {signed(r['diff_ci_high'], '.1f')}]")
    assert np.isclose(bands["amplitude_rad"], 0.5)
    return out


def seed_quotes() -> list[str]:
    """The independent seeds (their run.json and evaluation.json) and the study over the three
    policy pairs (data/study/seed_level.json, by reproduce --policy-sets + ship seeds)."""
    def num(x, fmt):
        return format(x, fmt).replace("-", MINUS)

    out = []
    for folder, label in (("data/policies/baseline_s1", "baseline · 1 (`baseline_s1`)"),
                          ("data/policies/baseline_s2", "baseline · 2 (`baseline_s2`)"),
                          ("data/policies/baseline_s3", "baseline · 3 (`baseline_s3`)"),
                          ("data/policies/baseline_s4", "baseline · 4 (`baseline_s4`)"),
                          ("data/policies/curriculum_s1", "curriculum · 1 (`curriculum_s1`)"),
                          ("data/experiments/curriculum_s2", "curriculum · 2 (`data/experiments/curriculum_s2`)"),
                          ("data/policies/curriculum_s3", "curriculum · 3 (`curriculum_s3`)"),
                          ("data/policies/curriculum_s4", "curriculum · 4 (`curriculum_s4`)")):
        run = _json(f"{folder}/run.json")
        wall = run["wall_time_to_bar_s"] / 60
        out.append(f"| {label} | {run['bar_met_at_step'] / 1e6:.2f} M | "
                   + (f"{wall:.1f} min |" if "baseline" in label else f"{wall:.0f} min |"))
    ev = {r["condition"]: r for r in _json("data/experiments/curriculum_s2/evaluation.json")["conditions"]}
    ev1 = _json("data/policies/curriculum_s1/evaluation.json")
    assert not ev1["meets_envelope"] and ev1["meets_walking_bar"] and not _json(
        "data/experiments/curriculum_s2/evaluation.json")["meets_walking_bar"]
    out.append(f"`static_reach` completes {ev['static_reach']['completed']}/100 (bar 95 %)")
    c1 = {r["condition"]: r for r in ev1["conditions"]}
    out.append(f"passes (`static_reach` {c1['static_reach']['completed']}/100)")
    c0 = _json("data/policies/curriculum/evaluation.json")
    assert c0["meets_walking_bar"] and not c0["meets_envelope"]
    c0 = {r["condition"]: r for r in c0["conditions"]}
    env = [[c[k]["completed"] for c in (c0, c1, ev)] for k in ("arm_corner", "arm_corner_gen3", "push_lateral")]
    out.append(", ".join(f"{min(v)}–{max(v)}" for v in env[:2]) + f" and {min(env[2])}–{max(env[2])} of 100")
    rec = _json("data/study/seed_level.json")
    labels = {"dtw": ("DTW, dynamic vs static", ".1f", ""), "gcsm": ("GCSM, dynamic vs static", ".4f", " m"),
              "gcsm_baseline": ("GCSM, dynamic vs baseline", ".4f", " m"),
              "grf_static": ("GRF error, static payload vs baseline", ".1f", "°"),
              "grf_dynamic": ("GRF error, dynamic vs static", ".1f", "°")}
    for r in rec["claims"]:
        label, fmt, unit = labels[r["claim"]]
        per = ", ".join(num(r["per_policy"][name], fmt) for name in rec["sets"])
        out.append(f"| {label} | **{r['verdict']}** | {num(r['effect'], fmt)} [{num(r['effect_low'], fmt)}, "
                   f"{num(r['effect_high'], fmt)}]{unit} | [{num(r['pi_low'], fmt)}, {num(r['pi_high'], fmt)}]{unit} | "
                   f"{r['i2']:.2f} | {per} | {r['policies_needed']}, {r['policies_needed_family']} |")
    c = {r["claim"]: r for r in rec["claims"]}
    s = lambda x, fmt: num(x, "+" + fmt)  # noqa: E731
    out.append(f"(seed 1: DTW {s(c['dtw']['per_policy']['seed_1'], '.1f')}, GCSM "
               f"{s(c['gcsm']['per_policy']['seed_1'], '.4f')} m:")
    g = c["gcsm_baseline"]
    out.append(f"(t p {g['p']:.3f} before Holm, {g['p_holm']:.3f} after; PI up to {s(g['pi_high'], '.4f')} m)")
    pay = g["tests"]["static_reach < baseline (payload alone)"]
    out.append(f"({num(pay['effect'], '.4f')} m, 95 % CI [{num(pay['effect_low'], '.4f')}, "
               f"{num(pay['effect_high'], '.4f')}], Holm p {pay['p_holm']:.3f}:")
    verdicts = [r["verdict"] for r in rec["claims"]]
    words = {4: "Four", 5: "five"}
    out.append(f"{words[verdicts.count('depends on the policy')]} of the {words[len(verdicts)]} claims depend on the policy "
               f"at k = {len(rec['sets'])}")
    assert c["gcsm"]["per_policy"]["seed_4"] > 0 and c["dtw"]["per_policy"]["seed_4"] < 0  # "seed 4 reverses the GCSM one"
    out.append(f"(seed 3: {s(c['grf_static']['per_policy']['seed_3'], '.1f')}° static, "
               f"{s(c['grf_dynamic']['per_policy']['seed_3'], '.1f')}° dynamic)")
    need = {r["claim"]: (r["policies_needed"], r["policies_needed_family"]) for r in rec["claims"]}
    gcsm = sorted(need["gcsm"] + need["gcsm_baseline"])
    out.append(f"the DTW claim needs {need['dtw'][0]}–{need['dtw'][1]} pairs, the GCSM claims {gcsm[0]}–{gcsm[-1]}")
    from husls_lib import analysis as A

    assert min(r["i2"] for r in rec["claims"]) >= 0.9
    assert {r["smallest_p_sign_flip"] for r in rec["claims"]} == {A.smallest_sign_flip_p(len(rec["sets"]))}
    return out


def test_the_shipped_seed_level_table_recomputes():
    """data/study/seed_level.json's claims (and figures/seed_level.md) follow from its per-trial values."""
    from husls_lib import reproduce as RP
    from husls_lib.provenance import strict_json

    rec = _json("data/study/seed_level.json")
    again = RP.claims_from_record(rec)
    assert strict_json(again) == rec["claims"] and rec["full_size"] and len(rec["sets"]) >= 3
    assert (P.ROOT / "figures" / "seed_level.md").read_text() == RE.format_seed_level(again)


PUSH_THRESHOLDS = "data/experiments/push_thresholds_curriculum"  # push --thresholds, one file per protocol row


def push_threshold_quotes() -> list[str]:
    """docs/results.md's per-seed threshold table: report.threshold_markdown of the shipped records, line
    by line, in the protocol's row order."""
    from husls_lib import push as PU

    records = {row: _json(f"{PUSH_THRESHOLDS}/push_thresholds_{row}.json") for row in PU.PUSH_PROTOCOL}
    for row, rec in records.items():
        PU.check_thresholds(rec)
        assert rec["trial_scheme"] == "distinct" and len(rec["seeds"]) >= 20, row
    return RE.threshold_markdown(records).splitlines()


DOCS = ("README.md", "docs/results.md", "docs/methods.md")  # the user guide and the docs it points to
QUOTES = {  # name -> (files that quote, quotes built from the shipped files)
    "reference": (DOCS, reference_quotes), "study": (DOCS, study_quotes),
    "sweep": (DOCS, sweep_quotes), "torque": (DOCS, torque_quote),
    "confirmation": (DOCS, confirmation_quotes), "distance": (DOCS, distance_quotes),
    "mass": (DOCS, mass_rows), "controllers": (DOCS, controller_rows),
    "gcsm cycle": (DOCS, gcsm_cycle_quotes), "push thresholds": (DOCS, push_threshold_quotes),
    "walking bar": (DOCS, eval_quotes), "training": (DOCS, training_quotes),
    "envelope": (DOCS, envelope_quotes), "seeds": (DOCS, seed_quotes),
    "policies": (("data/policies/README.md",), policies_readme_quotes),
}


@pytest.mark.parametrize("source", list(QUOTES))
def test_readme_quotes_the_shipped_files(source):
    files, quotes = QUOTES[source]
    where = " + ".join(files)
    text = re.sub(r"[ \t]+\n", "\n", "\n".join((P.ROOT / f).read_text() for f in files))
    missing = [q for q in quotes() if q not in text]
    assert not missing, f"{where} is stale; it should say:\n" + "\n".join(missing)


def test_the_quotes_would_catch_a_changed_number():
    """The check is not vacuous: a quote built from a changed value is not in the README."""
    q = eval_row({**_json("data/policies/baseline/evaluation.json")["conditions"][0], "mean_speed_m_s": 0.5})
    assert q not in README
    assert signed(-0.25, ".2f") == MINUS + "0.25" and pct(0.4889) == "49 %"


def test_every_markdown_table_has_its_rows():
    """Each table in README.md and docs/ has a header, a separator and at least one row, all with
    the header's number of columns (a table pasted without its body renders as one bare line)."""
    for name in ("README.md", *sorted(p.relative_to(P.ROOT).as_posix() for p in (P.ROOT / "docs").glob("*.md"))):
        lines = (P.ROOT / name).read_text().splitlines()
        i = 0
        while i < len(lines):
            if not lines[i].startswith("|"):
                i += 1
                continue
            j = i
            while j < len(lines) and lines[j].startswith("|"):
                j += 1
            block, cols = lines[i:j], lines[i].count("|")
            where = f"{name}:{i + 1}"
            assert len(block) >= 3 and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", block[1]), f"{where}: no separator or no rows"
            assert all(ln.count("|") == cols for ln in block), f"{where}: rows differ from the header's columns"
            i = j
