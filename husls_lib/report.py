"""The study's tables as files: ``results.md`` / ``results.csv`` and ``seed_level.md``, formatted
from :mod:`husls_lib.study`'s tables, with the sha256 of every input file they were made from
(:func:`recorded_digests` reads them back for ``ship``)."""
from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np

from husls_lib import analysis as A
from husls_lib import study as ST
from husls_lib import writes as W


def _num(x) -> str:
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.4g}"


def _md_section(title: str, intro: list, columns: list, rows: list) -> list:
    """Markdown lines of one results section: a heading, intro lines, a table."""
    head = ["", f"## {title}", ""] + (intro + [""] if intro else [])
    return head + ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)] + [
        "| " + " | ".join(str(x) for x in r) + " |" for r in rows]


def _effect(c: dict) -> str:
    """``estimate [low, high]`` of a test's effect (empty where there is none)."""
    if not np.isfinite(c.get("effect", np.nan)):
        return ""
    ci = f" [{_num(c['effect_low'])}, {_num(c['effect_high'])}]" if np.isfinite(c.get("effect_low", np.nan)) else ""
    return _num(c["effect"]) + ci


def _interval(t: dict) -> str:
    """``[low, high]`` of a test's prediction interval (empty where there is none)."""
    lo, hi = t.get("pi_low"), t.get("pi_high")
    return f"[{_num(lo)}, {_num(hi)}]" if lo is not None and np.isfinite(lo) else ""


def _count(n) -> str:
    return "> 10000" if n is None else str(n)


def format_markdown(tables: dict, note: str = "") -> str:
    """The results as Markdown: declared metrics, per-cell values, contrasts, verdicts."""
    L = ["## Declared metrics (per trial; fixed before the run)", ""]
    L += [f"* `{k}`: {v}" for k, v in ST.DECLARED_METRICS.items()]
    L += ["", "## Per scenario cell: median of per-trial values [95 % bootstrap CI]", "",
          "| metric | scenario (thesis name) | ours: median [95 % CI] | n | thesis |", "|---|---|---|---|---|"]
    for r in ST.results_rows(tables):
        ci = f" [{_num(r['ci_low'])}, {_num(r['ci_high'])}]" if np.isfinite(r["ci_low"]) else ""
        thesis = "" if not np.isfinite(r["thesis"]) else f"{r['thesis']:g}"
        tn = f" ({r['thesis_name']})" if r["thesis_name"] else ""
        L.append(f"| {r['metric']} | {r['scenario']}{tn} | {_num(r['median'])}{ci} | {r['n']} | {thesis} |")
    L += ["", "## Contrasts (a vs b, per-trial values): effect first", "",
          "Effect: Hodges-Lehmann estimate of a - b (paired by seed) with its exact 95 % signed-rank CI;",
          "then the Wilcoxon signed-rank test (p uncorrected; the claims' family is Holm-corrected below).", "",
          "| metric | contrast | effect a - b [95 % CI] | test | n | median a | median b | p |",
          "|---|---|---|---|---|---|---|---|"]
    for c in tables["contrasts"]:
        L.append(f"| {c['metric']} | {c['contrast']} | {_effect(c)} | {c['test']} | {c['n']} | "
                 f"{_num(c['median_a'])} | {_num(c['median_b'])} | {_num(c['p'])} |")
    if tables.get("factorial"):
        L += _md_section("The 2 x 2 factorial: main effects and interaction (per-seed contrasts vs 0)", [],
                         ["metric", "contrast", "effect [95 % CI]", "n", "p", "p (Holm)"],
                         [[c["metric"], c["contrast"], _effect(c), c["n"], _num(c["p"]), _num(c["p_holm"])]
                          for c in tables["factorial"]])
    L += ["", "## The thesis's claims", "",
          "Verdicts (computed from the effects and the Holm-corrected tests of one family: the claims, the",
          "payload-alone test and the factorial's main effects and interaction): reproduced (significant,",
          "the thesis's direction; \"explained by\" the factor that carries it); contradicted (significant,",
          "the opposite direction); not detected (the CI excludes the smallest effect the claim needs);",
          "inconclusive (the CI holds both that effect and 0). Smallest effects, stated before the run:",
          "DTW -47 % of the higher cell, GCSM 2 mm, GRF orientation error 1 deg.", "",
          "| claim (thesis) | verdict | effect low - high [95 % CI] | smallest effect | p | p (Holm) | tests (p) |",
          "|---|---|---|---|---|---|---|"]
    for v in tables["verdicts"]:
        tests = "; ".join(f"{k}: {t['test']}, p={_num(t['p'])}" for k, t in v["tests"].items())
        L.append(f"| {v['thesis']} | **{v['verdict']}** | {_effect(v)} | {_num(v.get('smallest_effect'))} | "
                 f"{_num(v.get('p'))} | {_num(v.get('p_holm'))} | {tests} |")
    if tables.get("mass"):
        L += _md_section("Payload mass as a factor: the balancer's effect (on - off, neutral pose) per SL mass",
                         ["Exploratory (outside the claims' family): Hodges-Lehmann effect [95 % CI], paired Wilcoxon."],
                         ["SL mass (kg)", "metric", "effect on - off [95 % CI]", "n", "median on", "median off", "p"],
                         [[f"{r['mass_kg']:g}", r["metric"], _effect(r), r["n"], _num(r["median_a"]),
                           _num(r["median_b"]), _num(r["p"])] for r in tables["mass"]])
    if tables.get("controllers"):
        L += _md_section("Each arm controller in unperturbed walking: its balanced neutral cell minus the balancer off",
                         ["Exploratory (outside the claims' family): Hodges-Lehmann effect [95 % CI], paired Wilcoxon;",
                          "`thesis` is the table's own neutral_balanced; the others are study.STUDY_CONTROLLERS (reproduce --controllers)."],
                         ["controller", "metric", "effect on - off [95 % CI]", "n", "median on", "median off", "p"],
                         [[r["controller"], r["metric"], _effect(r), r["n"], _num(r["median_a"]),
                           _num(r["median_b"]), _num(r["p"])] for r in tables["controllers"]])
    if tables.get("power"):
        L += _md_section(f"Trials by power (80 %; from this run's spread; family of {tables['family_size']} tests)", [],
                         ["claim", "metric", "s.d. of paired differences", "smallest effect",
                          "pairs needed (alpha 0.05)", "pairs needed (alpha / family)", "pairs here"],
                         [[r["claim"], r["metric"], _num(r["sd_diff"]), _num(r["smallest_effect"]), r["n_needed"],
                           r["n_needed_family"], r["n"]] for r in tables["power"]])
    if tables.get("push"):
        L += _md_section("Push recovery: maximum recoverable impulse I50 per arm controller (reproduce --push)",
                         ["Pelvis impulse 0.2 s at the first left single support after 3 s; I50: the logistic 50 %",
                          "point with its bootstrap 95 % CI (\"jump\": all to none between two levels, the midpoint);",
                          "difference to off paired on the same seeds and phases."],
                         ["row", "controller", "I50 (N s) [95 % CI]", "vs off (N s) [95 % CI]", "trials per level"],
                         [[r["protocol"], r["controller"],
                           f"{_num(r['i50'])} [{_num(r['ci_low'])}, {_num(r['ci_high'])}]"
                           + (" jump" if r["separated"] else ""),
                           "—" if r["diff_n_s"] is None else
                           f"{_num(r['diff_n_s'])} [{_num(r['diff_ci_low'])}, {_num(r['diff_ci_high'])}]",
                           r["trials"]] for r in tables["push"]])
    if tables.get("gcsm_sensitivity"):
        cells = list(tables["gcsm_sensitivity"][0]["cycles_per_touchdown"])
        L += _md_section("GCSM's cycle: the pinned definition and a sensitivity row",
                         ["The thesis (§3.3, Eq. gcsm) bounds each cycle by consecutive peaks of D: every peak counts. The",
                          "row below cuts cycles at least one reference step apart instead. Effect low - high [95 % CI],",
                          "paired Wilcoxon p (uncorrected; outside the family); cycles per touchdown: median per trial."],
                         ["definition", "claim", "effect [95 % CI]", "p"] + [f"cycles / touchdown: {c}" for c in cells],
                         [[r["definition"], r["claim"], _effect(r), _num(r["p"])]
                          + [_num(r["cycles_per_touchdown"][c]) for c in cells] for r in tables["gcsm_sensitivity"]])
    L += ["", "## Pooled GRF phase-plane fits and falls", "",
          "| scenario | orientation error (deg) | variance ratio | flight samples dropped | trials fell |",
          "|---|---|---|---|---|"]
    for c, g in tables["pooled_grf"].items():
        f, n = tables["falls"][c]
        L.append(f"| {c} | {_num(g['orientation_error_deg'])} | {_num(g['eigen_ratio'])} | "
                 f"{g['dropped']} of {g['samples']} | {f} of {n} |")
    if tables.get("inputs"):
        L += ["", "## Input files (sha256)", ""]
        L += [f"* `{name}` sha256 `{digest}`" for name, digest in sorted(tables["inputs"].items())]
    return "\n".join(L) + ("\n\n" + note if note else "") + "\n"


def format_seed_level(rows: list[dict]) -> str:
    """:func:`husls_lib.study.seed_level_claims` as Markdown: the claims, the tests behind the
    qualified verdicts, and the policies each claim needs."""
    k = max((r.get("policies", 0) for r in rows), default=0)
    L = ["## The thesis's claims over independently trained policies", "",
         "The trained policy is the unit: each policy set's Hodges-Lehmann effect (low - high, trials paired",
         "by seed) with its exact 95 % CI; over the sets a random-effects estimate with the Hartung-Knapp-",
         "Sidik-Jonkman 95 % CI and its t p (k - 1 df), Holm over the claims, payload and factorial tests",
         "together; tau: the policy-to-policy s.d.; I2: its share of the variance; PI: the 95 % prediction",
         "interval for a new policy trained with the same recipe (\"depends on the policy\" when it holds",
         "effects of the claim's size both ways); sign-flip p: exact, over the 2^k sign patterns.",
         f"With k = {k} policies no exact test can give p below {_num(2.0 ** (1 - k)) if k else ''}; "
         "IQM and P(improvement) are given from 5 policies on.", "",
         "| claim (thesis) | verdict | effect [95 % CI] | p (t, Holm) | sign-flip p | tau | I2 | PI | per policy set | agree |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r.get("policies"):
            L.append(f"| {r['thesis']} | not run | | | | | | | | |")
            continue
        per = ", ".join(f"{n}: {_num(v)}" for n, v in r["per_policy"].items())
        L.append(f"| {r['thesis']} | **{r['verdict']}** | {_effect(r)} | {_num(r['p_holm'])} | "
                 f"{_num(r['p_sign_flip'])} | {_num(r['tau'])} | {_num(r['i2'])} | {_interval(r)} | {per} | "
                 f"{r['agree']} of {r['policies']} |")
    if any("iqm" in r for r in rows):
        L += ["", "| claim | IQM of the per-policy effects | P(improvement) |", "|---|---|---|"]
        L += [f"| {r['claim']} | {_num(r['iqm'])} | {_num(r['p_improvement'])} |" for r in rows if "iqm" in r]
    qual = [(r, name, t) for r in rows for name, t in (r.get("tests") or {}).items()]
    if qual:
        L += ["", "The tests behind the qualified verdicts (the same method, the same Holm family):", "",
              "| claim | test | effect [95 % CI] | p (t, Holm) | PI | per policy set | agree |",
              "|---|---|---|---|---|---|---|"]
        for r, name, t in qual:
            per = ", ".join(f"{n}: {_num(v)}" for n, v in t["per_policy"].items())
            L.append(f"| {r['claim']} | {name} | {_effect(t)} | {_num(t['p_holm'])} | {_interval(t)} | {per} | "
                     f"{t['agree']} of {t['policies']} |")
    need = [r for r in rows if r.get("policies")]
    if need:
        fam = need[0]["family_size"]
        L += ["", "Policy pairs needed for 80 % power to detect each claim's smallest effect (a t test on the",
              "per-policy effects, s.d. sqrt(tau^2 + the policies' own variance), from this run's spread):", "",
              f"| claim | smallest effect | s.d. of a policy's effect | pairs (alpha 0.05) | pairs (alpha / {fam}) | pairs here |",
              "|---|---|---|---|---|---|"]
        L += [f"| {r['claim']} | {_num(r['smallest_effect'])} | {_num(r['sd_policy_effect'])} | "
              f"{_count(r['policies_needed'])} | {_count(r['policies_needed_family'])} | {r['policies']} |" for r in need]
    return "\n".join(L) + "\n"


def input_digests(paths) -> dict:
    """File name -> sha256 of each result file (recorded in ``results.md``)."""
    import hashlib

    return {Path(p).name: hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths}


def recorded_digests(md_path) -> dict:
    """The input digests a ``results.md`` records ({} if it records none)."""
    import re

    md_path = Path(md_path)
    if not md_path.is_file():
        raise FileNotFoundError(f"{md_path} does not exist")
    return dict(re.findall(r"^\* `([^`]+\.npz)` sha256 `([0-9a-f]{64})`$", md_path.read_text(), re.M))


def write_table(tables: dict, out_dir, note: str = "") -> tuple[Path, Path]:
    """Write ``results.md`` and ``results.csv`` into ``out_dir`` (atomically)."""
    out_dir = Path(out_dir)
    md = W.write_text(out_dir / "results.md", format_markdown(tables, note))
    rows = ST.results_rows(tables)
    path = out_dir / "results.csv"
    with W.atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return md, path


def push_rows(tables: dict) -> list[dict]:
    """One row per protocol row x controller: I50 (N s) with its CI and the paired difference to off."""
    keys = ("controller", "direction", "hardware_limits", "i50", "ci_low", "ci_high", "separated", "diff_n_s",
            "diff_ci_low", "diff_ci_high", "trials")
    return [dict({k: r.get(k) for k in keys}, protocol=name) for name, rec in tables.items() for r in rec["rows"]]


def format_push_table(rows: list[dict]) -> str:
    """The printed push table: one row per controller x direction."""
    def num(v):
        return "  n/a" if v is None else f"{v:5.1f}"

    lines = [f"{'controller':<12} {'dir':>3} {'limits':>6}  {'I50 N s [95% CI]':<24} {'vs off N s [95% CI]':<24} survived/level"]
    for r in rows:
        i50 = f"{num(r.get('i50'))} [{num(r.get('ci_low'))}, {num(r.get('ci_high'))}]"
        diff = (f"{num(r.get('diff_n_s'))} [{num(r.get('diff_ci_low'))}, {num(r.get('diff_ci_high'))}]"
                if "diff_n_s" in r else "")
        lines.append(f"{r['controller']:<12} {r['direction']:>3} {'on' if r['hardware_limits'] else 'off':>6}  "
                     f"{i50:<24} {diff:<24} {'/'.join(map(str, r['survived']))} of {r['trials']}")
    return "\n".join(lines)


def _f1(v) -> str:
    return "—" if v is None else f"{v:.1f}"  # None: an open end (more than half the seeds censored)


def _signed1(v) -> str:
    return "—" if v is None else f"{v:+.1f}".replace("-", "−")


def threshold_markdown(records: dict) -> str:
    """The docs' table of push_thresholds.json ``records`` ({row name: record}): one line per row x
    direction x controller (I50 N s with its CI, censored seeds, the paired difference to off, p, TOST p
    and verdict), every number formatted here from the record."""
    lines = ["| push | controller | I50 (N s) [95 % CI] | censored below / above | vs off (N s) [95 % CI] | p | "
             "p TOST (±{:g} N s) | verdict |".format(A.EQUIVALENCE_MARGIN), "|---|---|---|---|---|---|---|---|"]
    for name, rec in records.items():
        for d, table in rec["directions"].items():
            label = d + (", hardware limits" if rec.get("hardware_limits") else "")
            for r in table["rows"]:
                vs = (f"{_signed1(r['diff_effect'])} [{_signed1(r['diff_low'])}, {_signed1(r['diff_high'])}] ({r['diff_n']} seeds)"
                      if "diff_effect" in r else "")
                p = f"{r['diff_p']:.2g}" if "diff_p" in r else ""
                pt = f"{r['diff_p_tost']:.2g}" if "diff_p_tost" in r else ""
                lines.append(f"| {label} | {r['controller']} | {_f1(r['i50'])} [{_f1(r['ci_low'])}, {_f1(r['ci_high'])}] | "
                             f"{r['censored_below']} / {r['censored_above']} | {vs} | {p} | {pt} | {r.get('verdict', '')} |")
    return "\n".join(lines)


def threshold_policy_markdown(records: dict) -> str:
    """The docs' table of push thresholds over trained policies: ``records`` {policy: {row name:
    push_thresholds.json record}} (the same rows for each); one line per row x direction x controller
    but off (each policy's I50 of off and its effect against off, the random-effects pooled effect with
    its 95 % CI, I^2, the exact sign-flip p and the smallest p that many policies can give)."""
    policies = list(records)
    lines = ["| push | controller | off's I50 per walker (N s) | vs off per walker (N s) | pooled vs off (N s) [95 % CI] "
             "| I² | sign-flip p (smallest possible) |", "|---|---|---|---|---|---|---|"]
    for name, first in records[policies[0]].items():
        for d in first["directions"]:
            label = d + (", hardware limits" if first.get("hardware_limits") else "")
            per = [records[p][name]["directions"][d]["per_seed"] for p in policies]
            for r in A.thresholds_over_policies(per, first["controllers"]):
                lines.append(f"| {label} | {r['controller']} | {' / '.join(f'{v:.1f}' for v in r['reference_i50'])} | "
                             f"{' / '.join(_signed1(v) for v in r['per_policy'])} | {_signed1(r['effect'])} "
                             f"[{_signed1(r['effect_low'])}, {_signed1(r['effect_high'])}] | {r['i2']:.2f} | "
                             f"{r['p_sign_flip']:.2f} ({r['smallest_p_sign_flip']:.2f}) |")
    return "\n".join(lines)


# metric -> (column label, scale to the shown unit, decimals) of the arm-controller tables
CONTROLLER_UNITS = {"gcsm": ("GCSM (mm)", 1000.0, 1), "grf_error": ("GRF orientation error (deg)", 1.0, 2),
                    "dtw": ("DTW to the baseline", 1.0, 1)}


def controller_walkers_markdown(rows: list[dict]) -> str:
    """The docs' table of :func:`husls_lib.study.controller_effects_over_walkers` ``rows``: one line per
    controller x metric (each walker's effect on - off, the pooled effect [95 % CI], I^2, the exact
    sign-flip p and the smallest p that many walkers can give)."""
    lines = ["| controller | metric | vs off per walker | pooled vs off [95 % CI] | I² | sign-flip p (smallest possible) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        label, scale, k = CONTROLLER_UNITS[r["metric"]]
        f = lambda v: f"{v * scale:+.{k}f}".replace("-", "−")  # noqa: E731
        lines.append(f"| {r['controller']} | {label} | {' / '.join(f(v) for v in r['per_policy'].values())} | "
                     f"{f(r['effect'])} [{f(r['effect_low'])}, {f(r['effect_high'])}] | {r['i2']:.2f} | "
                     f"{r['p_sign_flip']:.2f} ({r['smallest_p_sign_flip']:.2f}) |")
    return "\n".join(lines)


def dropped_content(shipped_md, new_md) -> list[str]:
    """The sections (``## `` headings) and input files of the shipped ``results.md`` that a new one
    lacks ([] when nothing is shipped yet): publishing must never remove content."""
    if not Path(shipped_md).is_file():
        return []
    heads = lambda f: re.findall(r"^## (.+)$", Path(f).read_text(), re.M)  # noqa: E731
    new_heads, new_inputs = set(heads(new_md)), set(recorded_digests(new_md))
    return ([f"section {h!r}" for h in heads(shipped_md) if h not in new_heads]
            + [f"input {n}" for n in recorded_digests(shipped_md) if n not in new_inputs])
