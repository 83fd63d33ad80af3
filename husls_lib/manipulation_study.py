"""The loco-manipulation study: every walker x task x arm controller (and CoM weight) x seed of
:mod:`husls_lib.manipulation`, summarised with the walker as the unit, and the trade-off figure.

CLI: ``python -m husls_lib.manipulation_study`` (the shipped study: :data:`WALKERS`, 5 seeds) writes
``runs/manipulation/{trials.json, summary.md, tradeoff.png}``.
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from husls_lib import commands as CM
from husls_lib import feasible as FE
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import writes as W
from husls_lib.manipulation import (CELL, CONTROLLERS, LEAD_MAX, TASKS, ManipConfig,
                                    TaskController, run_task_trial, task_cell, task_hook, task_mass, task_rng)
from husls_lib.manipulation_metrics import trial_row
from husls_lib.push import PushConfig, run_push_trial
from husls_lib.robot import HELD_LOADS
from husls_lib.provenance import git_revision, git_state, strict_json

TASK_ERROR = {"touch": "touch_cm", "carry": "object_err_cm", "place": "place_err_cm", "pick": "pick_cm"}  # trade-off x


def task_error(task: str) -> str:
    """The metric that is ``task``'s error in the trade-off (a task that shares another's draws: that task's)."""
    return TASK_ERROR[TASKS[task].draws_of or task]


SUMMARY_METRICS = {  # metric -> (label, the task or tasks it belongs to, None: every task)
    "touched": ("touched within 3 cm (share)", "touch"), "touch_cm": ("closest approach (cm, median)", "touch"),
    "object_err_cm": ("object error (cm, median)", "carry"), "object_err_p95_cm": ("object error p95 (cm)", "carry"),
    "tilt_p95_deg": ("object tilt p95 (deg)", "carry"), "object_acc_rms": ("object acc. RMS (m/s^2)", "carry"),
    "placed": ("placed within 10 cm, flat (share)", "place"), "place_err_cm": ("box from its spot at the end (cm)", "place"),
    "late": ("let go at the deadline (share)", "place"), "contact": ("let go on touching the table (share)", "place"),
    "tilt_end_deg": ("box tilt at the end (deg)", "place"),
    "picked": ("picked and carried off (share)", "pick"), "pick_cm": ("hand's closest approach to the box (cm)", "pick"),
    "hand_table_s": ("hand on the table top (s)", ("place", "pick")),
    "commanded_cm": ("IK's own error (cm, median)", None), "gcsm_mm": ("GCSM (mm, median)", None),
    "grf_error_deg": ("GRF orientation error (deg)", None), "fell": ("falls (share)", None),
    "speed_ratio_peak": ("realised arm speed / Gen3 (peak)", None),
    "arm_saturated_share": ("arm joint over its torque limit (share of steps, worst joint)", None),
    "arm_acc_p95": ("realised arm acceleration p95 (rad/s^2, worst joint)", None),
}


def _applies(only, task: str) -> bool:
    """Whether a SUMMARY_METRICS row's task(s) ``only`` cover ``task`` (a task that shares another's draws counts as it)."""
    return only is None or (TASKS[task].draws_of or task) in ((only,) if isinstance(only, str) else only)


def study_settings(controllers, com_weights) -> list[tuple[str, float]]:
    """(controller, com_weight) rows: each controller once, ``ik_com`` at each weight > 0."""
    out = []
    for c in controllers:
        if c not in CONTROLLERS:
            raise ValueError(f"unknown controller {c!r}; allowed: {list(CONTROLLERS)}")
        out += [(c, float(w)) for w in com_weights] if CONTROLLERS[c].com else [(c, 0.0)]
    return out


def run_study(policies, tasks, settings, seeds, base: ManipConfig = ManipConfig(), progress: bool = True) -> list[dict]:
    """Rows (:func:`trial_row`) for every policy folder x task x (controller, weight) x seed; a touch
    trial's targets come from that seed's arms-locked trial, run once and reused."""
    from tqdm.auto import tqdm

    jobs = [(pol, task, seed) for pol in policies for task in tasks for seed in seeds]
    bar = tqdm(total=len(jobs) * len(settings), desc="task trials", unit="trial", disable=not progress)
    rows = []
    for pol_dir, task, seed in jobs:
        policy, name = PF.load_any(pol_dir), P.repo_relative(pol_dir)
        locked = None
        for ctl, w in settings:
            cfg = dataclasses.replace(base, task=task, controller=ctl, com_weight=w).validated()
            rec = run_task_trial(policy, seed, cfg, locked=locked)
            if TASKS[task].beside_path and ctl == "locked":
                locked = rec
            rows.append(trial_row(rec, task_cell(seed, cfg, rec["task"]["object_mass_kg"]).robot, cfg, name, seed))
            bar.update()
    bar.close()
    return rows


def carries(task: str) -> bool:
    """Whether ``task`` is carry or a row with carry's draws (``carry_repeat``): what a push while carrying can run."""
    return (TASKS[task].draws_of or task) == "carry"


def run_carry_push(policy, seed: int, cfg: ManipConfig, push) -> dict:
    """One carry trial of ``cfg`` (task carry or ``carry_repeat``) pushed at the pelvis (``push``:
    :class:`husls_lib.push.PushConfig`): :func:`husls_lib.push.run_push_trial`'s outcome (survived,
    push_step, ...) and the object's mass."""
    if not carries(cfg.validated().task):
        raise ValueError(f"a push while carrying needs task 'carry' or 'carry_repeat', not {cfg.task!r}")
    rng, ctl = task_rng(seed, cfg.task), CONTROLLERS[cfg.controller]
    mass = float(rng.uniform(*cfg.object_mass))
    cell = task_cell(seed, cfg, mass)
    plan = TASKS[cfg.task].plan(rng, None, cfg.duration, cell.robot.model)  # a carry plan draws nothing more
    controller = TaskController(cell.robot, plan, ctl.ik, cfg.com_weight, ctl.thesis, lead=cfg.lead, inertia=cfg.inertia)
    out = run_push_trial(CELL, policy, seed, push, cfg.scenario_config(seed, task_mass(cfg, mass)), built=cell,
                         arm_hook=task_hook(controller))
    return dict(out, object_mass_kg=mass)


def run_push_rows(policies, settings, seeds, impulses, base: ManipConfig = ManipConfig(), seconds: float = 6.0,
                  direction: str = "y+", progress: bool = True, tasks=("carry",)) -> list[dict]:
    """Rows {policy, seed, controller, com_weight, impulse, survived, push_step, object_mass_kg, task}: a
    carry trial (each of ``tasks``: carry, ``carry_repeat``) of ``seconds`` pushed at the pelvis (0.2 s, in
    left single support, after 3 s) at each impulse (N s), for every walker x task x (controller, weight) x seed."""
    from tqdm.auto import tqdm

    bar = tqdm(total=len(policies) * len(tasks) * len(settings) * len(seeds) * len(impulses), desc="carry pushes",
               unit="trial", disable=not progress)
    rows = []
    for pol_dir in policies:
        policy, name = PF.load_any(pol_dir), P.repo_relative(pol_dir)
        for task in tasks:
            for ctl, w in settings:
                cfg = dataclasses.replace(base, task=task, controller=ctl, com_weight=w, duration=seconds)
                for imp in impulses:
                    for seed in seeds:
                        r = run_carry_push(policy, seed, cfg, PushConfig(impulse=float(imp), direction=direction))
                        rows.append({"policy": name, "seed": seed, "controller": ctl, "com_weight": w, "impulse": float(imp),
                                     **{k: r[k] for k in ("survived", "push_step", "object_mass_kg")}, "task": task})
                        bar.update()
    bar.close()
    return rows


def format_push(rows: list[dict]) -> str:
    """Markdown, per pushed task (a row without one: carry): survivors per (controller, weight) and impulse, summed
    over walkers (each walker's count beside it), and the discordant pairs against ``locked`` (same walker, seed, impulse)."""
    tasks = sorted({r.get("task", "carry") for r in rows}, key=list(TASKS).index)
    return "\n".join(_format_push(task, [r for r in rows if r.get("task", "carry") == task]) for task in tasks)


def _format_push(task: str, rows: list[dict]) -> str:
    from scipy import stats

    if not rows:
        return ""
    imps = sorted({r["impulse"] for r in rows})
    pols = sorted({r["policy"] for r in rows})
    cells = sorted({(r["controller"], r["com_weight"]) for r in rows}, key=lambda k: (list(CONTROLLERS).index(k[0]), k[1]))
    key = lambda r: (r["policy"], r["seed"], r["impulse"])  # noqa: E731
    locked = {key(r): r["survived"] for r in rows if r["controller"] == "locked"}
    lines = [f"### {task}, pushed (survivors of each impulse, all walkers [each walker]; pairs vs locked: "
             "locked survived and this fell / this survived and locked fell, exact McNemar p)", "",
             "| controller | w | " + " | ".join(f"{i:g} N s" for i in imps) + " | pairs vs locked |",
             "|---|---|" + "---|" * len(imps) + "---|"]
    for ctl, w in cells:
        mine = [r for r in rows if (r["controller"], r["com_weight"]) == (ctl, w)]
        per = []
        for i in imps:
            at = [r for r in mine if r["impulse"] == i]
            each = [sum(r["survived"] for r in at if r["policy"] == p) for p in pols]
            per.append(f"{sum(each)}/{len(at)} [{', '.join(map(str, each))}]")
        worse = sum(locked[key(r)] and not r["survived"] for r in mine if key(r) in locked)
        better = sum(r["survived"] and not locked[key(r)] for r in mine if key(r) in locked)
        p = stats.binomtest(worse, worse + better).pvalue if worse + better else 1.0
        pairs = "" if ctl == "locked" else f"{worse} / {better} (p {p:.2g})"
        lines.append(f"| {ctl} | {w:g} | " + " | ".join(per) + f" | {pairs} |")
    return "\n".join(lines) + "\n"


def _num(x) -> float:
    return np.nan if x is None else float(x)  # a NaN read back from strict JSON is None


def summarize(rows: list[dict], level: float = 0.95) -> list[dict]:
    """Per (task, controller, weight, metric): each policy's mean over its trials, and over
    policies (the unit) the random-effects mean of the paired difference from ``locked``
    (:func:`husls_lib.analysis.random_effects`, >= 2 policies) with its CI and I^2."""
    from husls_lib import analysis as A

    out = []
    keys = sorted({(r["task"], r["controller"], r["com_weight"]) for r in rows}, key=lambda k: (k[0], list(CONTROLLERS).index(k[1]), k[2]))
    policies = sorted({r["policy"] for r in rows})
    for task, ctl, w in keys:
        for metric, (label, only) in SUMMARY_METRICS.items():
            if not _applies(only, task) or not any(metric in r for r in rows):
                continue  # another task's metric, or one that older rows lack
            per, diffs = {}, {}
            for pol in policies:
                mine = {r["seed"]: _num(r.get(metric)) for r in rows if (r["task"], r["controller"], r["com_weight"], r["policy"]) == (task, ctl, w, pol)}
                base = {r["seed"]: _num(r.get(metric)) for r in rows if (r["task"], r["controller"], r["policy"]) == (task, "locked", pol)}
                if mine:
                    per[pol] = float(np.nanmean(list(mine.values()))) if np.isfinite(list(mine.values())).any() else np.nan
                    d = np.array([mine[s] - base[s] for s in mine if s in base], float)
                    if ctl != "locked" and np.isfinite(d).sum() >= 2:
                        diffs[pol] = d[np.isfinite(d)]
            row = {"task": task, "controller": ctl, "com_weight": w, "metric": metric, "label": label, "per_policy": per}
            if len(diffs) >= 2:
                e = [A.policy_effect_ci(d, level) for d in diffs.values()]
                row["vs_locked"] = A.random_effects([x["effect"] for x in e], [x["variance"] for x in e], level)
            out.append(row)
    return out


def format_summary(summary: list[dict]) -> str:
    """Markdown, per task: the mean over policies of each policy's mean (with the policies' range
    where there are several), a row per (controller, weight); then each controller's difference
    from ``locked`` over policies (random effects, CI, I^2) for the task error, GCSM and GRF."""
    lines = []
    for task in TASKS:
        mine = [r for r in summary if r["task"] == task]
        if not mine:
            continue
        metrics = [m for m, (_, only) in SUMMARY_METRICS.items() if _applies(only, task) and any(r["metric"] == m for r in mine)]
        cells = sorted({(r["controller"], r["com_weight"]) for r in mine}, key=lambda k: (list(CONTROLLERS).index(k[0]), k[1]))
        k = len({p for r in mine for p in r["per_policy"]})
        lines += [f"### {task} ({k} walker{'s' if k > 1 else ''}; mean over walkers{' [range]' if k > 1 else ''})", "",
                  "| controller | w | " + " | ".join(SUMMARY_METRICS[m][0] for m in metrics) + " |",
                  "|---|---|" + "---|" * len(metrics)]
        for ctl, w in cells:
            vals = []
            for m in metrics:
                v = np.array([x for r in mine if (r["controller"], r["com_weight"], r["metric"]) == (ctl, w, m)
                              for x in r["per_policy"].values()], float)
                v = v[np.isfinite(v)]
                vals.append("–" if not len(v) else f"{v.mean():.3g}" + (f" [{v.min():.3g}, {v.max():.3g}]" if len(v) > 1 else ""))
            lines.append(f"| {ctl} | {w:g} | " + " | ".join(vals) + " |")
        vs = [r for r in mine if "vs_locked" in r and r["metric"] in (task_error(task), "gcsm_mm", "grf_error_deg")]
        if vs:
            lines += ["", f"Difference from `locked`, the walker as the unit (random effects, 95 % CI; with {k} walkers "
                      f"no exact test can give p below {vs[0]['vs_locked']['smallest_p_sign_flip']:.3g}):", "",
                      "| controller | w | metric | effect [CI] | I^2 |", "|---|---|---|---|---|"]
            for r in vs:
                e = r["vs_locked"]
                lines.append(f"| {r['controller']} | {r['com_weight']:g} | {r['label']} | {e['effect']:+.3g} "
                             f"[{e['effect_low']:+.3g}, {e['effect_high']:+.3g}] | {e['i2']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def _pooled_curve(ax, summary: list[dict], task: str, marks: dict) -> None:
    """The trade-off over walkers (black): each (controller, weight) at its mean over walkers (the summary
    table's), its bars the 95 % CI of its random-effects difference from ``locked`` (:func:`summarize`) on both
    axes, placed about the point as about the difference's estimate; ``ik`` and the ``ik_com`` weights joined
    in weight order."""
    at = {(r["controller"], r["com_weight"], r["metric"]): r for r in summary if r["task"] == task}
    err = task_error(task)
    mean = lambda ctl, w, m: float(np.nanmean(list(at[(ctl, w, m)]["per_policy"].values())))  # noqa: E731
    if ("locked", 0.0, err) not in at or ("locked", 0.0, "gcsm_mm") not in at:
        return
    ax.plot(mean("locked", 0.0, err), mean("locked", 0.0, "gcsm_mm"), "s", color="k", ms=9, mfc="none",
            label="mean over walkers; bars: 95 % CI of the difference from locked")
    curve = []
    for ctl, w in sorted({k[:2] for k in at if k[0] != "locked"}, key=lambda k: (list(CONTROLLERS).index(k[0]), k[1])):
        a, b = (at.get((ctl, w, m), {}).get("vs_locked") for m in (err, "gcsm_mm"))
        if a is None or b is None:
            continue
        x, y = mean(ctl, w, err), mean(ctl, w, "gcsm_mm")
        ax.errorbar(x, y, xerr=[[a["effect"] - a["effect_low"]], [a["effect_high"] - a["effect"]]],
                    yerr=[[b["effect"] - b["effect_low"]], [b["effect_high"] - b["effect"]]], fmt=marks.get(ctl, "x"),
                    color="k", mfc="none", ms=8, capsize=3, lw=0.8)
        if ctl in ("ik", "ik_com"):
            curve.append((w, x, y))
    if len(curve) > 1:
        ax.plot([c[1] for c in sorted(curve)], [c[2] for c in sorted(curve)], "-", color="k", lw=1.5)


def tradeoff_figure(rows: list[dict], summary: list[dict] | None = None):
    """The trade-off: task error (x) against GCSM (y), one panel per task, a marker per policy and
    (controller, weight); the ``ik_com`` weights joined by a line per policy; over walkers in black, with
    the 95 % CIs of the differences from ``locked`` (:func:`_pooled_curve`; ``summary``: the rows'
    :func:`summarize`, computed when not given)."""
    import matplotlib.pyplot as plt

    if len({r["policy"] for r in rows}) < 2:
        summary = []
    elif summary is None:
        summary = summarize(rows)
    tasks = [t for t in TASKS if any(r["task"] == t for r in rows)]
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 4.2), squeeze=False)
    marks = {"locked": "s", "ik": "o", "ik_com": "^", "ik_thesis": "D"}
    for ax, task in zip(axes[0], tasks):
        for j, pol in enumerate(sorted({r["policy"] for r in rows})):
            pts = {}
            for r in rows:
                if r["task"] == task and r["policy"] == pol:
                    pts.setdefault((r["controller"], r["com_weight"]), []).append((r[task_error(task)], r["gcsm_mm"]))
            col = f"C{j}"
            for (ctl, w), v in pts.items():
                x, y = np.nanmean(np.array(v, float), axis=0)
                ax.plot(x, y, marks.get(ctl, "x"), color=col, ms=7, label=Path(pol).name if (ctl, w) == ("locked", 0.0) else None)
            line = sorted(((w, *np.nanmean(np.array(v, float), axis=0)) for (c, w), v in pts.items() if c in ("ik", "ik_com")))
            if len(line) > 1:
                ax.plot([p[1] for p in line], [p[2] for p in line], "-", color=col, lw=1, alpha=0.6)
        _pooled_curve(ax, summary, task, marks)
        ax.set(xlabel=f"task error: {SUMMARY_METRICS[task_error(task)][0]}", ylabel="GCSM (mm, median)", title=task)
        ax.grid(alpha=0.3)
    from matplotlib.lines import Line2D

    handles = axes[0][0].get_legend_handles_labels()[0] + [
        Line2D([], [], ls="", marker=mk, color="0.4", label=c) for c, mk in marks.items()]
    fig.tight_layout()  # the legend beside the last panel, clear of every panel's points
    fig.legend(handles=handles, fontsize=8, title="walker (colour), controller (marker)", title_fontsize=8,
               loc="center left", bbox_to_anchor=(1.0, 0.5))
    return fig


# the shipped study's walkers (under data/): the three curriculum seeds and the envelope walker
WALKERS = ("policies/curriculum", "policies/curriculum_s1", "experiments/curriculum_s2", "policies/envelope")
STUDY_FILES = ("trials.json", "summary.md", "tradeoff.png", "tradeoff.pdf")  # what a study folder holds
# the shipped studies (data/experiments/<name>) that `reproduce --manipulation` reruns from their recorded commands
SHIPPED_STUDIES = ("manipulation_study", "manipulation_touch_grippers", "manipulation_place_pick", "manipulation_study_bare",
                   "manipulation_push_bare", "manipulation_study_accel50", "manipulation_place_pick_accel50",
                   "manipulation_push_25kg", "manipulation_push_25kg_accel50", "manipulation_study_accel50_lead",
                   "manipulation_study_accel50_lead_inertia", "manipulation_touch_intercept",
                   "manipulation_place_pick_accel50_lead", "manipulation_place_pick_accel50_lead_inertia",
                   "manipulation_place_contact", "manipulation_envelope_seeds", "manipulation_pick_envelope_seeds",
                   "manipulation_envelope_full", "manipulation_pick_envelope_full", "manipulation_tradeoff_envelope_seeds",
                   "manipulation_repeat_envelope_full", "manipulation_repeat_push_envelope_seeds",
                   "manipulation_envelope_s1_full", "manipulation_pick_envelope_s1_full",
                   "manipulation_place_high_envelope_full", "manipulation_place_deep_envelope_full")


def check_study(folder) -> dict:
    """A study folder's ``trials.json`` if it is complete and consistent: every file of
    :data:`STUDY_FILES`, its summary and markdown what its rows give, its command at full size
    (10 s trials, >= 5 seeds, or >= 10 seeds per push level); else a ``ValueError`` naming the fault."""
    folder = Path(folder)
    missing = [f for f in STUDY_FILES if not (folder / f).is_file()]
    if missing:
        raise ValueError(f"{folder}: missing {missing}; run `python -m husls_lib.manipulation_study`")
    rec = json.loads((folder / "trials.json").read_text())
    try:
        cmd = CM.parse_command(ManipulationCommand, rec["meta"]["command"])
        rows, summary, pushes = rec["rows"], rec["summary"], rec.get("push_rows", [])
    except (KeyError, ValueError, SystemExit) as err:
        raise ValueError(f"{folder / 'trials.json'} is not a study record ({err})") from None
    if cmd.duration < 10 or not (cmd.seeds >= 5 or (cmd.push_impulses and cmd.push_seeds >= 10)):
        raise ValueError(f"{folder}: {cmd.seeds} seeds of {cmd.duration:g} s is a quick look")
    if strict_json(summarize(rows)) != summary:
        raise ValueError(f"{folder / 'trials.json'}: its summary does not recompute from its rows")
    if (format_summary(summary) not in (folder / "summary.md").read_text()
            or format_push(pushes) not in (folder / "summary.md").read_text()):
        raise ValueError(f"{folder / 'summary.md'} is not the summary of {folder / 'trials.json'}")
    return rec


@dataclasses.dataclass(frozen=True)
class ManipulationCommand:
    """Everything ``python -m husls_lib.manipulation_study`` takes (the CLI and the repeat line derive from it)."""
    policies: tuple = CM.option(tuple(str(P.DATA_DIR / f) for f in WALKERS), "laden walker policy folders (the unit)",
                                path=True)
    tasks: tuple = CM.option(("touch", "carry"), "tasks (the default is the shipped manipulation_study's; place and "
                             "pick: manipulation_place_pick's command)", choices=list(TASKS))
    controllers: tuple = CM.option(tuple(CONTROLLERS), "arm controllers", choices=list(CONTROLLERS))
    com_weights: tuple = CM.option((1.0,), "ik_com's CoM task weights (the trade-off sweep)", type=float,
                                   low=0.0, high=1e4)
    seeds: int = CM.option(5, "trials per cell (seeds 0..N-1)", low=1, high=1000)
    sl_mass: float = CM.option(ManipConfig().sl_mass, "kg of SL mass before the object (the study's 25)")
    held_load: str = CM.option(ManipConfig().held_load, "where the SL mass above the bare hardware sits (grippers: "
                               "the thesis's payload, 2.9 kg each at 25 kg)", choices=list(HELD_LOADS), always=True)
    object_mass: tuple = CM.option(ManipConfig().object_mass, "kg, the carried object's mass range (low high)",
                                   type=float)
    duration: float = CM.option(10.0, "s per trial", low=1.0, high=600.0)
    arm_accel: float = CM.option(ManipConfig().arm_accel, "rad/s^2: the feasibility filter's limit on how fast an arm "
                                 "command's speed changes (the default, husls_lib.feasible.ACCEL: every shipped study "
                                 "not named *_accel50)", low=1e-3, high=FE.ACCEL_MAX)
    lead: float = CM.option(ManipConfig().lead, "s: the IK solves for the body predicted this far ahead (0: none, "
                            "every shipped study not named *_lead*)", low=0.0, high=LEAD_MAX)
    inertia: bool = CM.option(False, "the IK's servo feedforward also gives the commanded acceleration's torque "
                              "(M_arm a / K_p; every shipped study not named *_inertia)")
    push_impulses: tuple = CM.option((), "N s: also push each carry (and carry_repeat) trial sideways at these impulses "
                                     "(none: no pushes)", type=float, low=0.0, high=300.0)
    push_seeds: int = CM.option(10, "seeds per push level (0..N-1)", low=1, high=1000)
    out: str = CM.option(str(P.RUNS_DIR / "manipulation"), "output folder", path=True, always=True)

    def validated(self) -> "ManipulationCommand":
        CM.check_bounds(self)
        for pol in self.policies:
            if PF.policy_variant(pol) != "sl":
                raise ValueError(f"policy folder {pol!r} was trained on variant {PF.policy_variant(pol)!r}; tasks need 'sl'")
        if "locked" not in self.controllers:
            raise ValueError("controllers must include 'locked' (the reference every difference is taken from)")
        study_settings(self.controllers, self.com_weights)
        if self.push_impulses and not any(carries(t) for t in self.tasks):
            raise ValueError(f"push_impulses {list(self.push_impulses)} push a carry trial: tasks {list(self.tasks)} "
                             "must include 'carry' or 'carry_repeat'")
        for task in self.tasks:  # each task's own limits (an object in a gripper that holds a load)
            dataclasses.replace(self.base(), task=task).validated()
        return self

    def base(self) -> ManipConfig:
        """The trial settings every row shares."""
        return ManipConfig(duration=self.duration, sl_mass=self.sl_mass, object_mass=self.object_mass,
                           held_load=self.held_load, arm_accel=self.arm_accel, lead=self.lead,
                           inertia=self.inertia).validated()

    def command(self) -> str:
        return CM.command("python -m husls_lib.manipulation_study", self)


def shipped_commands(out) -> dict[str, "ManipulationCommand"]:
    """{name: the command recorded in data/experiments/<name>} for each of :data:`SHIPPED_STUDIES`,
    writing into ``out/<name>`` instead of its recorded folder."""
    return {name: dataclasses.replace(CM.parse_command(ManipulationCommand, check_study(
        P.DATA_DIR / "experiments" / name)["meta"]["command"]), out=str(Path(out) / name)) for name in SHIPPED_STUDIES}


def main() -> None:
    """The command line: ``python -m husls_lib.manipulation_study --help``."""
    CM.run_cli("python -m husls_lib.manipulation_study", ManipulationCommand, run_command, CM.summary(__doc__))


def run_command(cmd: ManipulationCommand) -> dict:
    """Run a :class:`ManipulationCommand`: ``<out>/trials.json`` (every row), ``summary.md``, ``tradeoff.png``."""
    cmd = cmd.validated()
    out = P.check_output(cmd.out)
    with W.folder_lock(out):
        t0, code = time.time(), {"git": git_revision(), "git_dirty": git_state()["dirty"]}  # the code it starts on
        rows = run_study(cmd.policies, cmd.tasks, study_settings(cmd.controllers, cmd.com_weights),
                         range(cmd.seeds), cmd.base())
        summary = summarize(rows)
        push_rows = run_push_rows(cmd.policies, study_settings(cmd.controllers, cmd.com_weights), range(cmd.push_seeds),
                                  cmd.push_impulses, cmd.base(), tasks=[t for t in cmd.tasks if carries(t)]) \
            if cmd.push_impulses else []
        meta = {"command": cmd.command(), **code, "wall_time_s": round(time.time() - t0, 1),
                "policy_sha256": {P.repo_relative(p): PF.policy_digest(p) for p in cmd.policies}}
        W.write_json(out / "trials.json", strict_json({"meta": meta, "rows": rows, "summary": summary,
                                                       "push_rows": push_rows}))
        W.write_text(out / "summary.md", f"<!-- {cmd.command()} -->\n\n" + format_summary(summary)
                     + "\n" + format_push(push_rows))
        W.save_figure(tradeoff_figure(rows, summary), out / "tradeoff")
    print(format_summary(summary) + "\n" + format_push(push_rows))
    print(f"-> {out / 'trials.json'}, {out / 'summary.md'}, {out / 'tradeoff.png'}")
    return {"rows": rows, "summary": summary, "push_rows": push_rows}


if __name__ == "__main__":
    main()
