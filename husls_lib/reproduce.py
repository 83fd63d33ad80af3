"""One command for the thesis's results: scenarios -> metrics -> figures + results table.

    python -m husls_lib.reproduce [--fast] [--reuse]

Runs the three scenarios (baseline walking with the baseline policy; static payload and
dynamic balancing with the curriculum policy) on CPU with the shipped policies in
``data/policies/``, writes ``data/results/<scenario>.npz``, every results figure (PNG + PDF)
under ``figures/`` and the results table ``figures/results.md`` / ``results.csv`` next to
the thesis's numbers. ``--fast``: 2 seeds of 4 s (a quick look, not the thesis's numbers);
``--reuse``: skip the simulation where a results file exists.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from husls_lib import metrics as M
from husls_lib.fast import pick

ROOT = Path(__file__).resolve().parent.parent
RESULTS_DIR = ROOT / "data" / "results"
FIGURES_DIR = ROOT / "figures"
SCENARIO_POLICY = {"baseline": "baseline", "static": "curriculum", "dynamic": "curriculum"}

# The thesis's reported numbers (Results chapter). DTW is a sum over aligned samples, so its
# absolute value depends on the sampling rate and duration: compare the relative change.
THESIS = {
    "dtw": {"static": 123.71, "dynamic": 65.54},                      # CoM path vs baseline
    "grf_orientation_error_deg": {"baseline": 8.37, "static": 5.59, "dynamic": 1.95},
    "gcsm_claim": "dynamic balancing has the lowest GCSM",
}


@dataclasses.dataclass(frozen=True)
class ReproduceConfig:
    """Sizes of the reproduction run. Units: s."""

    seeds: int = 10              # trials per scenario
    duration: float = 10.0       # s per trial
    alpha: float = 0.05          # significance level of the Mann-Whitney tests

    def validated(self) -> "ReproduceConfig":
        if self.seeds < 1 or self.duration <= 0:
            raise ValueError(f"seeds {self.seeds!r} must be >= 1 and duration {self.duration!r} s > 0")
        return self


def per_trial_grf_error(result: dict) -> np.ndarray:
    """GRF-PCA orientation error (deg) of each trial (NaN where a trial has too few samples)."""
    out = []
    for s in range(len(result["valid"])):
        try:
            out.append(M.scenario_grf_pca(result, s).orientation_error_deg)
        except ValueError:
            out.append(np.nan)
    return np.asarray(out)


def _summary(x) -> dict:
    x = np.asarray(x, float)
    if not np.isfinite(x).any():
        return {"n": 0, "median": np.nan, "ci_low": np.nan, "ci_high": np.nan}
    s = M.bootstrap_median_ci(x)
    return {"n": s.n, "median": s.median, "ci_low": s.ci_low, "ci_high": s.ci_high}


def _verdict(a, b, expect_less: bool, alpha: float) -> tuple[str, float]:
    """Is sample ``a`` below ``b`` (``expect_less``) as the thesis says? (text, p-value)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if len(a) < 2 or len(b) < 2:
        return "too few samples", np.nan
    _, p = M.mann_whitney(a, b)
    same_direction = (np.median(a) < np.median(b)) == expect_less
    if same_direction and p < alpha:
        return "agrees (significant)", p
    if same_direction:
        return "same direction, not significant", p
    return ("differs (significant)" if p < alpha else "differs, not significant"), p


def results_table(results: dict, dt: float = 0.02, alpha: float = 0.05) -> list[dict]:
    """Rows (metric, scenario, ours: median [95 % CI] and n, thesis value, verdict)."""
    missing = {"baseline", "static", "dynamic"} - set(results)
    if missing:
        raise ValueError(f"results lack scenarios {sorted(missing)}")
    rows = []
    aligned = {s: M.scenario_dtw_results(results[s], results["baseline"]) for s in ("static", "dynamic")}
    dtw = {s: np.asarray([np.nan if r is None else r.distance for r in a]) for s, a in aligned.items()}
    dtw_norm = {s: np.asarray([np.nan if r is None else r.normalized for r in a]) for s, a in aligned.items()}
    verdict, p = _verdict(dtw["dynamic"], dtw["static"], True, alpha)
    change = 100 * (np.nanmedian(dtw["dynamic"]) / np.nanmedian(dtw["static"]) - 1)
    thesis_change = 100 * (THESIS["dtw"]["dynamic"] / THESIS["dtw"]["static"] - 1)
    for s in ("static", "dynamic"):
        rows.append({"metric": "DTW of CoM path to baseline (sum, m)", "scenario": s, **_summary(dtw[s]),
                     "thesis": THESIS["dtw"][s], "verdict": "" if s == "static" else
                     f"{verdict} (p={p:.3g}); change {change:+.0f} % vs thesis {thesis_change:+.0f} %"})
        rows.append({"metric": "DTW per aligned pair (m)", "scenario": s, **_summary(dtw_norm[s]),
                     "thesis": np.nan, "verdict": ""})
    gcsm = {s: M.scenario_gcsm(results[s], dt) for s in results}
    for s in ("baseline", "static", "dynamic"):
        verdict = ""
        if s != "dynamic":
            v, p = _verdict(gcsm["dynamic"], gcsm[s], True, alpha)
            verdict = f"dynamic < {s}: {v} (p={p:.3g})"
        rows.append({"metric": "GCSM (m, all cycles)", "scenario": s, **_summary(gcsm[s]),
                     "thesis": np.nan, "verdict": verdict or THESIS["gcsm_claim"] + " (thesis)"})
    grf = {s: per_trial_grf_error(results[s]) for s in results}
    for s in ("baseline", "static", "dynamic"):
        pooled = M.scenario_grf_pca(results[s])
        verdict = ""
        if s != "dynamic":
            v, p = _verdict(grf["dynamic"], grf[s], True, alpha)
            verdict = f"dynamic < {s}: {v} (p={p:.3g}); pooled {pooled.orientation_error_deg:.2f} deg, " \
                      f"eigen ratio {pooled.eigen_ratio:.1f}"
        else:
            verdict = f"pooled {pooled.orientation_error_deg:.2f} deg, eigen ratio {pooled.eigen_ratio:.1f}"
        rows.append({"metric": "GRF orientation error (deg, per trial)", "scenario": s, **_summary(grf[s]),
                     "thesis": THESIS["grf_orientation_error_deg"][s], "verdict": verdict})
    falls = {s: int(np.sum(results[s]["fell"])) for s in results}
    for s in ("baseline", "static", "dynamic"):
        rows.append({"metric": "trials that fell", "scenario": s, "n": len(results[s]["fell"]),
                     "median": falls[s], "ci_low": np.nan, "ci_high": np.nan, "thesis": np.nan,
                     "verdict": ""})
    return rows


def format_markdown(rows: list[dict], note: str = "") -> str:
    """The results table as Markdown."""
    def num(x):
        return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.4g}"

    lines = ["| metric | scenario | ours: median [95 % CI] | n | thesis | verdict |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        ci = f" [{num(r['ci_low'])}, {num(r['ci_high'])}]" if np.isfinite(r["ci_low"]) else ""
        lines.append(f"| {r['metric']} | {r['scenario']} | {num(r['median'])}{ci} | {r['n']} | "
                     f"{num(r['thesis'])} | {r['verdict']} |")
    return "\n".join(lines) + ("\n\n" + note if note else "") + "\n"


def write_table(rows: list[dict], out_dir, note: str = "") -> tuple[Path, Path]:
    """Write ``results.md`` and ``results.csv`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / "results.md"
    md.write_text(format_markdown(rows, note))
    path = out_dir / "results.csv"
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return md, path


def torque_limits(variant: str = "sl") -> dict:
    """Actuator name -> real motor torque limit (N m), from the model's force ranges."""
    from husls_lib.robot import build_robot

    m = build_robot(variant).model
    return {m.actuator(i).name: float(m.actuator_forcerange[i, 1]) for i in range(m.nu)}


def make_figures(results: dict, out_dir, policies_dir=None) -> list[Path]:
    """Every results figure from ``results`` and the shipped training logs, saved under
    ``out_dir`` (PNG + PDF); returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from husls_lib import figures as F
    from husls_lib.train import POLICIES_DIR, read_log

    out_dir = Path(out_dir)
    policies_dir = Path(policies_dir or POLICIES_DIR)
    made = []

    def keep(fig, name):
        F.save(fig, out_dir / name)
        plt.close(fig)
        made.append(out_dir / f"{name}.png")

    logs, bounds = {}, []
    for name in ("baseline", "curriculum"):
        if (policies_dir / name / "log.csv").is_file():
            logs[name] = read_log(policies_dir / name)
            meta = json.loads((policies_dir / name / "run.json").read_text())
            bounds = meta.get("curriculum_boundaries", []) if name == "curriculum" else bounds
    if logs:
        keep(F.training_curves(logs, bounds, "Training curves (shipped logs)"), "training_curves")
    keep(F.com_trajectories(results), "com_trajectories")
    keep(F.com_cos_distance_time(results), "com_cos_distance_time")
    keep(F.stability_analysis(results), "stability_analysis")
    keep(F.grf_phase_plane(results), "grf_phase_plane")
    keep(F.sl_joint_angles(results["dynamic"]), "sl_joint_angles")
    keep(F.torque_demand(results, torque_limits("sl")), "torque_demand")
    return made


def reproduce(cfg: ReproduceConfig = ReproduceConfig(), results_dir=RESULTS_DIR, figures_dir=FIGURES_DIR,
              policies_dir=None, reuse: bool = False, progress: bool = True) -> dict:
    """Scenarios (or ``reuse`` saved ones) -> figures + table; returns {"rows", "figures", "results"}."""
    from husls_lib import scenarios as S
    from husls_lib.train import POLICIES_DIR, load_policy

    cfg = cfg.validated()
    policies_dir = Path(policies_dir or POLICIES_DIR)
    results_dir = Path(results_dir)
    scfg = S.ScenarioConfig(duration=cfg.duration, seeds=tuple(range(cfg.seeds)))
    results, policies = {}, {}
    for name in S.SCENARIOS:
        path = results_dir / f"{name}.npz"
        if reuse and path.is_file():
            results[name] = S.load_results(path)
            continue
        pol = policies_dir / SCENARIO_POLICY[name]
        if not (pol / "run.json").is_file():
            raise FileNotFoundError(f"policy {pol} not found: train it with `python -m husls_lib.train "
                                    f"--variant {'baseline' if name == 'baseline' else 'sl'} --out {pol}`")
        policies.setdefault(pol, load_policy(pol))
        t0 = time.time()
        res = S.run_scenario(name, policies[pol], scfg, progress=progress)
        S.save_results(res, path, policy=str(pol), wall_time_s=round(time.time() - t0, 1),
                       command=f"python -m husls_lib.reproduce --seeds {cfg.seeds} --duration {cfg.duration}")
        results[name] = S.load_results(path)
    rows = results_table(results, alpha=cfg.alpha)
    note = (f"Made by `python -m husls_lib.reproduce --seeds {cfg.seeds} --duration {cfg.duration}` "
            f"({cfg.seeds} trials of {cfg.duration} s per scenario). DTW sums depend on sampling "
            "rate (here 50 Hz) and duration, so compare its relative change, not the absolute value. "
            "Trials that fell enter every metric with their recorded (pre-fall) part; the last rows "
            "count them.")
    write_table(rows, figures_dir, note)
    figs = make_figures(results, figures_dir, policies_dir)
    return {"rows": rows, "figures": figs, "results": results}


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m husls_lib.reproduce", description=__doc__.split("\n")[0])
    parser.add_argument("--fast", action="store_true", help="2 seeds of 4 s (a quick look)")
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--duration", type=float, default=None, help="s per trial")
    parser.add_argument("--reuse", action="store_true", help="reuse data/results/*.npz if present")
    parser.add_argument("--results", type=Path, default=RESULTS_DIR)
    parser.add_argument("--figures", type=Path, default=FIGURES_DIR)
    args = parser.parse_args()
    fast = args.fast
    cfg = ReproduceConfig(seeds=args.seeds or (2 if fast else pick(10, 2)),
                          duration=args.duration or (4.0 if fast else pick(10.0, 4.0)))
    out = reproduce(cfg, args.results, args.figures, reuse=args.reuse)
    print(format_markdown(out["rows"]))
    print("figures:", ", ".join(str(p) for p in out["figures"]))


if __name__ == "__main__":
    main()
