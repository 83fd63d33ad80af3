"""Thesis figures, one function per figure, drawn from recorded arrays / shipped files only.

Figures take scenario results as written by :mod:`husls_lib.scenarios` (dicts of arrays,
``load_results``) and call :mod:`husls_lib.metrics` for every number they show.

* :func:`training_curves` -- Fig. training_curves
* :func:`com_trajectories` -- Fig. com_trajectory_final (with DTW to the baseline)
* :func:`com_cos_distance_time` -- Fig. com_cos_distance_time_final (double support shaded)
* :func:`stability_analysis` -- Fig. stability_analysis_final (GCSM boxplot, recovery cycle)
* :func:`grf_phase_plane` -- Fig. grf_analysis_final (PCA ellipses, orientation errors)
* :func:`sl_joint_angles` -- beyond the thesis: SL joints over the gait cycle (its future work)
* :func:`torque_demand` -- beyond the thesis: actuator torques against the motor limits
* :func:`factorial` -- beyond the thesis: the pose x balancer study at a glance (per-trial
  medians with bootstrap CIs per cell)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import paths as P
from husls_lib import scenario_table as ST
from husls_lib import writes as W
from husls_lib.writes import save_figure

# plot colours and labels of the scenario cells (their table, husls_lib.scenario_table)
COLOURS = {k: s.colour for k, s in ST.SCENARIO_TABLE.items()}
LABELS = {k: s.label for k, s in ST.SCENARIO_TABLE.items()}
FIGURES_DIR = P.FIGURES_DIR


def training_curves(logs: dict, boundaries=(), title: str = "", path=None):
    """Mean episode return (a) and mean episode length (b) against env steps.

    ``logs`` maps a label to a training log (``husls_lib.policy_files.read_log`` dict); curriculum
    stage boundaries (env steps) are drawn as dashed lines. Returns the matplotlib figure;
    with ``path`` also saves it (PNG and PDF next to each other).
    """
    import matplotlib.pyplot as plt

    if not logs:
        raise ValueError("training_curves needs at least one log")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for label, log in logs.items():
        steps = np.asarray(log["env_steps"])
        axes[0].plot(steps, log["mean_episode_return"], label=label)
        axes[1].plot(steps, log["mean_episode_length"], label=label)
    for ax, name in zip(axes, ("(a) mean episode return", "(b) mean episode length (steps)")):
        for i, b in enumerate(boundaries):
            ax.axvline(b, color="0.5", ls="--", lw=0.8, label="curriculum stage change" if i == 0 else None)
        ax.set(xlabel="environment steps", title=name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _plt():
    import matplotlib.pyplot as plt
    return plt


def _check(results: dict, need=("baseline",)):
    if not results:
        raise ValueError("no scenario results given")
    for name in need:
        if name not in results:
            raise ValueError(f"results lack scenario {name!r}; have {sorted(results)}")


def com_trajectories(results: dict, seed_index: int = 0, path=None):
    """Top view of each scenario's CoM path (one trial) with the DTW distance of its 3-D CoM
    path to the baseline's (median over trials in the legend)."""
    _check(results)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9, 4))
    for name, res in results.items():
        v = M.valid_slice(res, seed_index)
        com = res["com"][seed_index][v]
        label = LABELS.get(name, name)
        if name != "baseline":
            d = M.scenario_dtw(res, results["baseline"])
            label += f" (DTW {np.nanmedian(d):.2f})"
        ax.plot(com[:, 0], com[:, 1], color=COLOURS.get(name), label=label)
    ax.set(xlabel="x (m)", ylabel="y (m)", title="CoM trajectories (DTW to baseline, median over trials)")
    ax.axis("equal")
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def com_cos_distance_time(results: dict, seed_index: int = 0, path=None):
    """D(t) over one trial per scenario, each panel's double-support phases shaded (the thesis
    shades the baseline's; every cell's are shown so the cells compare alike)."""
    _check(results)
    plt = _plt()
    fig, axes = plt.subplots(len(results), 1, figsize=(10, 2.2 * len(results)), sharex=True, squeeze=False)
    for ax, (name, res) in zip(axes[:, 0], results.items()):
        v = M.valid_slice(res, seed_index)
        t = res["time"][seed_index][v]
        d = M.com_cos_distance(res["com"][seed_index][v][:, :2], res["cos"][seed_index][v][:, :2])
        ax.plot(t, d, color=COLOURS.get(name))
        ds = res["phase"][seed_index][v] == 3  # balance.DOUBLE
        ax.fill_between(t, 0, np.nanmax(d), where=ds, color="0.85", label="double support")
        if ax is axes[0, 0]:
            ax.legend(fontsize=7, loc="upper right")
        ax.set(ylabel="D (m)", title=LABELS.get(name, name))
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def stability_analysis(results: dict, dt: float = C.CONTROL_DT, path=None):
    """Left: GCSM boxplot per scenario (means as diamonds). Right: averaged time-normalised
    recovery cycle (mean +- s.d.) from peak instability to peak. The caption under the axes
    says what each mark is."""
    _check(results, need=())
    plt = _plt()
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.4))
    names = list(results)
    values = [M.scenario_gcsm(results[n], dt) for n in names]
    ax0.boxplot(values, showfliers=False)
    ax0.set_xticks(range(1, len(names) + 1), [LABELS.get(n, n) for n in names], fontsize=8,
                   rotation=25, ha="right")  # long cell names: slanted so they do not overlap
    for i, v in enumerate(values, start=1):
        if len(v):
            ax0.plot(i, np.mean(v), "D", color=COLOURS.get(names[i - 1], "k"))
    ax0.set(ylabel="GCSM (m)", title="Gait Cycle Stability Minimum")
    for name in names:
        res = results[name]
        cycles = [M.recovery_cycles(d, M.cycle_peaks(d, dt))
                  for d in (M.trial_d(res, s) for s in range(len(res["valid"]))) if len(d) >= 4]
        cycles = np.concatenate([c for c in cycles if len(c)]) if any(len(c) for c in cycles) else None
        if cycles is None:
            continue
        u = np.linspace(0, 1, cycles.shape[1])
        mean, sd = cycles.mean(0), cycles.std(0)
        ax1.plot(u, mean, color=COLOURS.get(name), label=f"{LABELS.get(name, name)} (n={len(cycles)})")
        ax1.fill_between(u, mean - sd, mean + sd, color=COLOURS.get(name), alpha=0.15)
    ax1.set(xlabel="normalised recovery cycle", ylabel="D (m)", title="Average recovery cycle")
    ax1.legend(fontsize=8)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.text(0.01, 0.01, "Left: GCSM of every gait cycle of every trial per cell; box = quartiles with the "
             "median line, whiskers = 1.5 IQR (outliers not drawn), diamond = mean. Right: D = |CoM - CoS| "
             "over a recovery cycle (peak to peak, time-normalised), line = mean, band = ±1 s.d. "
             "across cycles; n = cycles.", fontsize=7, wrap=True, va="bottom")
    if path is not None:
        save_figure(fig, path)
    return fig


def grf_phase_plane(results: dict, path=None):
    """Left vs right vertical GRF (body weights) per scenario, PCA ellipse (2 s.d.), major
    axis, and its orientation error to the 135 deg anti-phase axis."""
    _check(results, need=())
    from matplotlib.patches import Ellipse

    plt = _plt()
    fig, axes = plt.subplots(1, len(results), figsize=(4 * len(results), 4), squeeze=False)
    for ax, (name, res) in zip(axes[0], results.items()):
        pca, dropped = M.scenario_grf_pca_dropped(res)
        grf = np.concatenate([res["grf_z"][s][M.valid_slice(res, s)] for s in range(len(res["valid"]))])
        keep = M.contact_samples(grf, float(res["body_weight"]))
        grf = grf / float(res["body_weight"])
        ax.scatter(grf[keep, 0], grf[keep, 1], s=2, alpha=0.3, color=COLOURS.get(name), label="contact samples")
        if dropped:
            ax.scatter([0], [0], s=25, marker="x", color="k",
                       label=f"flight: {dropped} samples ({dropped / len(grf):.0%}), not fitted")
        w, h = 4 * np.sqrt(np.maximum(pca.variances, 0))
        ax.add_patch(Ellipse(pca.centre, w, h, angle=pca.angle_deg, fill=False, color="k"))
        ax.axline(pca.centre, slope=np.tan(np.radians(pca.angle_deg)), color="k", lw=0.8)
        ax.axline((0, 1), slope=-1, color="0.6", ls="--", lw=0.8, label="135° anti-phase axis")
        ax.set(xlabel="left GRF / BW", ylabel="right GRF / BW", aspect="equal",
               title=f"{LABELS.get(name, name)}\norientation error {pca.orientation_error_deg:.2f}°, "
                     f"variance ratio {pca.eigen_ratio:.1f}")
        ax.legend(fontsize=6, loc="upper right")
    fig.text(0.5, -0.02, "Ellipse: 2 s.d. of the PCA fit on contact samples; solid line: its major axis; "
             "variance ratio = major / minor variance (near 1: the axis angle means little).",
             ha="center", fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def sl_joint_angles(result: dict, dt: float = C.CONTROL_DT, joints=(1, 3, 8, 10), path=None):
    """SL joint angles time-locked to the gait cycle (CoM-CoS peak to peak), mean +- s.d.
    ``joints`` index the SL joints (``constants.SL_ARM_JOINTS``: left arm 0-6, right arm 7-13)."""
    plt = _plt()
    if np.isnan(result["sl_q"]).all():
        raise ValueError("this result has no SL joints (baseline scenario?)")
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for j in joints:
        cycles = []
        for s in range(len(result["valid"])):
            v = M.valid_slice(result, s)
            d = M.com_cos_distance(result["com"][s][v][:, :2], result["cos"][s][v][:, :2])
            ok = np.isfinite(d)
            if ok.sum() < 4:
                continue
            peaks = M.cycle_peaks(np.where(ok, d, np.nanmean(d)), dt)
            cycles.append(M.recovery_cycles(result["sl_q"][s][v][:, j], peaks))
        cycles = [c for c in cycles if len(c)]
        if not cycles:
            continue
        c = np.degrees(np.concatenate(cycles))
        u = np.linspace(0, 1, c.shape[1])
        ax.plot(u, c.mean(0), label=C.SL_ARM_JOINTS[j])
        ax.fill_between(u, c.mean(0) - c.std(0), c.mean(0) + c.std(0), alpha=0.15)
    ax.set(xlabel="gait cycle (peak to peak of D)", ylabel="joint angle (deg)",
           title="SL joint angles over the gait cycle")
    ax.legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def torque_ratios(result: dict, limits: dict) -> dict:
    """Actuator name -> 99th-percentile |torque| over its motor limit (``limits``: name -> N m)
    across the valid steps of a scenario result."""
    acts = result["meta"]["actuators"] if "meta" in result else list(limits)
    tau = np.concatenate([result["tau"][s][M.valid_slice(result, s)] for s in range(len(result["valid"]))])
    p99 = np.percentile(np.abs(tau), 99, axis=0)
    return {a: float(p99[i] / limits[a]) for i, a in enumerate(acts)}


def torque_demand(results: dict, limits: dict, path=None):
    """99th-percentile |torque| per actuator against its motor limit (thesis limitation:
    torques were not saturated). ``limits``: actuator name -> N m."""
    _check(results, need=())
    plt = _plt()
    fig, ax = plt.subplots(figsize=(12, 3.8))
    width = 0.8 / len(results)
    names = None
    for k, (name, res) in enumerate(results.items()):
        demand = torque_ratios(res, limits)
        acts, ratio = list(demand), np.array(list(demand.values()))
        x = np.arange(len(acts))
        ax.bar(x + k * width, ratio, width, color=COLOURS.get(name), label=LABELS.get(name, name))
        names = acts if names is None or len(acts) > len(names) else names
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="motor limit")
    ax.set_xticks(np.arange(len(names)) + 0.4, names, rotation=90, fontsize=7)
    ax.set(ylabel="99th pct |tau| / limit", title="Actuator torque demand")
    ax.legend(fontsize=8)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def factorial(table: dict, metrics=None, path=None):
    """The pose x balancer study at a glance: for each metric one panel, each scenario cell's
    median of per-trial values with its 95 % bootstrap CI (error bar). ``table``:
    ``{metric: {cell: Summary-like dict with median, ci_low, ci_high}}`` (what
    :func:`husls_lib.study.cell_summaries` returns); ``metrics`` picks and orders them."""
    plt = _plt()
    metrics = list(metrics or table)
    if not metrics:
        raise ValueError("factorial needs at least one metric")
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.6 * len(metrics), 3.6), squeeze=False)
    for ax, metric in zip(axes[0], metrics):
        cells = [c for c in LABELS if c in table[metric]]
        for i, c in enumerate(cells):
            r = table[metric][c]
            med, lo, hi = r["median"], r["ci_low"], r["ci_high"]
            if not np.isfinite(med):
                continue
            err = [[med - lo], [hi - med]] if np.isfinite(lo) else None
            ax.errorbar(i, med, yerr=err, fmt="o", color=COLOURS.get(c), capsize=4)
        ax.set_xticks(range(len(cells)), [LABELS[c].replace(" (", "\n(").replace(", ", ",\n") for c in cells],
                      fontsize=6)
        ax.set(title=metric, xlim=(-0.5, len(cells) - 0.5))
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle("Pose x balancer: per-trial medians, 95 % bootstrap CI", fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def mass_effect(rows: list, path=None):
    """The balancer's effect (on - off) per SL mass, one panel per metric: the Hodges-Lehmann
    estimate with its 95 % CI (error bar) and the zero line. ``rows``: what
    :func:`husls_lib.study.mass_effects` returns (mass_kg, metric, effect, effect_low/high)."""
    plt = _plt()
    metrics = list(dict.fromkeys(r["metric"] for r in rows))
    if not metrics:
        raise ValueError("mass_effect needs at least one row")
    scale = {"gcsm": (1000.0, "GCSM (mm)"), "grf_error": (1.0, "GRF orientation error (deg)"),
             "dtw": (1.0, "DTW to the baseline (sum, m)")}
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.8 * len(metrics), 3.4), squeeze=False)
    for ax, metric in zip(axes[0], metrics):
        k, label = scale.get(metric, (1.0, metric))
        rs = sorted((r for r in rows if r["metric"] == metric), key=lambda r: r["mass_kg"])
        m = np.array([r["mass_kg"] for r in rs])
        e, lo, hi = (np.array([r[f] for r in rs]) * k for f in ("effect", "effect_low", "effect_high"))
        ax.errorbar(m, e, yerr=[e - lo, hi - e], fmt="o-", color=COLOURS.get("neutral_balanced", "k"), capsize=4)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set(xlabel="SL payload mass (kg)", ylabel="balancer on - off", title=label, xticks=m)
        ax.grid(alpha=0.3)
    fig.suptitle("The balancer's effect per payload mass (neutral pose; Hodges-Lehmann, 95 % CI)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    if path is not None:
        save_figure(fig, path)
    return fig


CONTROLLER_COLOURS = {"off": "0.35", "thesis": "tab:green", "momentum": "tab:orange", "qp": "tab:purple",
                      "trim": "tab:brown", "thesis+trim": "tab:olive"}  # push figure, per arm controller


def push_recovery(tables: dict, path=None):
    """Push recovery per arm controller: one panel per protocol row (``tables``: name ->
    ``push_table.json`` record, e.g. push directions with limits off / on); in each, the fraction
    of trials that walk on after the push against its impulse (N s), one line per controller, and
    the maximum recoverable impulse I50 (logistic 50 % point) with its bootstrap 95 % CI as a bar at
    0.5 (a hollow marker where survival jumps from all to none between two levels: no slope to fit)."""
    plt = _plt()
    if not tables:
        raise ValueError("push_recovery needs at least one push table")
    fig, axes = plt.subplots(1, len(tables), figsize=(4.2 * len(tables), 3.6), squeeze=False, sharey=True)
    for ax, (name, rec) in zip(axes[0], tables.items()):
        imp = np.asarray(rec["impulses"], float)
        for k, row in enumerate(rec["rows"]):
            c = CONTROLLER_COLOURS.get(row["controller"], f"C{k}")
            ax.plot(imp, np.asarray(row["survived"]) / row["trials"], "o-", color=c, ms=4, label=row["controller"])
            if row.get("i50") is not None:
                y = 0.5 + 0.03 * (k - (len(rec["rows"]) - 1) / 2)  # controllers side by side
                ax.errorbar(row["i50"], y, xerr=[[row["i50"] - row["ci_low"]], [row["ci_high"] - row["i50"]]],
                            fmt="D", color=c, mfc="white" if row.get("separated") else c, capsize=3, ms=5)
        limits = "torque limits on" if rec.get("hardware_limits") else "no torque limits"
        direction = ", ".join(dict.fromkeys(r["direction"] for r in rec["rows"]))
        ax.set(xlabel="pelvis impulse (N s)", title=f"{name}: push {direction}, {limits}\n"
               f"{rec['rows'][0]['trials']} trials per level", ylim=(-0.05, 1.05))
        ax.axhline(0.5, color="0.8", lw=0.8, zorder=0)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("fraction that walks on")
    axes[0][-1].legend(fontsize=8, loc="lower left")
    fig.suptitle("Push recovery by arm controller (diamond: I50 with 95 % CI)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    if path is not None:
        save_figure(fig, path)
    return fig


def push_thresholds(records: dict, path=None):
    """Per-seed push thresholds per arm controller: one panel per protocol row (``records``: name ->
    ``push_thresholds.json`` record); in each, every seed's threshold impulse (N s; the bracket's middle,
    censored seeds left out) per controller, a grey line joining one seed's thresholds across the
    controllers (the pairs the differences use), and the median with its exact 95 % CI."""
    plt = _plt()
    if not records:
        raise ValueError("push_thresholds needs at least one record")
    fig, axes = plt.subplots(1, len(records), figsize=(4.2 * len(records), 3.8), squeeze=False)
    for ax, (name, rec) in zip(axes[0], records.items()):
        for direction, table in rec["directions"].items():
            names = list(rec["controllers"])
            t = np.array([[np.nan if e["threshold"] is None else e["threshold"] for e in table["per_seed"][c]]
                          for c in names])  # (controllers, seeds)
            x = np.arange(len(names))
            ax.plot(x, t, color="0.8", lw=0.6, zorder=1)
            for k, (c, row) in enumerate(zip(names, table["rows"])):
                col = CONTROLLER_COLOURS.get(c, f"C{k}")
                ax.plot(np.full(t.shape[1], k) + np.linspace(-0.12, 0.12, t.shape[1]), t[k], "o", color=col, ms=3,
                        zorder=2)
                if row["ci_low"] is not None and row["ci_high"] is not None:
                    ax.errorbar(k + 0.28, row["i50"], yerr=[[row["i50"] - row["ci_low"]], [row["ci_high"] - row["i50"]]],
                                fmt="D", color=col, capsize=3, ms=5, zorder=3)
            limits = "torque limits on" if rec.get("hardware_limits") else "no torque limits"
            ax.set(xticks=x, xticklabels=names, title=f"{name}: push {direction}, {limits}\n"
                   f"{t.shape[1]} seeds, bisection to {rec['search']['tolerance']:g} N s")
        ax.grid(alpha=0.3, axis="y")
    axes[0][0].set_ylabel("threshold impulse (N s)")
    fig.suptitle("Push thresholds per seed by arm controller (diamond: median with exact 95 % CI)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    if path is not None:
        save_figure(fig, path)
    return fig


def reference_cycle(ref, path=None):
    """One gait cycle of a walking reference (:class:`husls_lib.reference.Reference`): leg joint
    angles over the phase with the double-support phases shaded, and the CoM's lateral sway."""
    plt = _plt()
    phase = np.arange(ref.n_frames) / ref.n_frames
    double = ref.contact.all(axis=1)
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.0))
    for ax, joint in zip(axes[:3], ("hip_pitch", "knee", "ankle")):
        for side, style in (("left", "-"), ("right", "--")):
            ax.plot(phase, np.degrees(ref.joint_pos[:, C.H1_POLICY_JOINTS.index(f"{side}_{joint}")]), style,
                    label=side)
        ax.set(title=joint, xlabel="gait phase", ylabel="deg")
    axes[3].plot(phase, ref.com[:, 1] * 100, color="tab:blue")
    axes[3].set(title="CoM lateral sway", xlabel="gait phase", ylabel="y (cm)")
    for ax in axes:
        ax.fill_between(phase, 0, 1, where=double, step="mid", transform=ax.get_xaxis_transform(), color="0.9", lw=0,
                        label="double support")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Walking reference: one {ref.duration:.2f} s gait cycle at {1 / ref.dt:.0f} Hz "
                 "(shaded: double support)", fontsize=10)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


SHIPPED_FIGURES = ("robot", "reference_cycle", "push_recovery", "push_thresholds")  # not made by reproduce
# (robot: `python -m husls_lib.robot`; reference_cycle: `python -m husls_lib.reference plot`; push_recovery:
# `python -m husls_lib.push --figure TABLES` or reproduce --push; push_thresholds: `push --figure <push_thresholds*.json>`)


def figure_publication(stem, name: str) -> W.Publication:
    """``ship figure``: ``<stem>.png`` + ``<stem>.pdf`` -> ``figures/<name>.*`` (``name`` in
    :data:`SHIPPED_FIGURES`; the results figures ship with ``ship results``)."""
    if name not in SHIPPED_FIGURES:
        raise ValueError(f"figure {name!r}: allowed {list(SHIPPED_FIGURES)} (the results figures ship with "
                         "`ship results`)")
    files = {f"{name}{ext}": Path(stem).with_suffix(ext) for ext in (".png", ".pdf")}
    missing = [str(p) for p in files.values() if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"figure files missing: {missing}")
    W.finished_source(files[f"{name}.png"], "figure")
    return W.Publication(FIGURES_DIR, files)
