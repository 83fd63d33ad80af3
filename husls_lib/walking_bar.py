"""The walking bar: its conditions, its thresholds, and the judgement of recorded episodes.

A policy meets the bar when, in every condition of its variant, enough episodes complete and
the completed ones walk the reference's gait: speed, heading, drift and leg RMS error against
the reference; flight, touchdowns per foot per second and the GRF phase-plane orientation
(thesis §3.4) from the vertical ground-reaction forces. The envelope conditions are judged in
each SL-mass bin on survival and the gait; the stress tests are reported and judged on nothing.
Everything here is numpy over the arrays :mod:`husls_lib.evaluate` records; it runs nothing.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import metrics as M
from husls_lib import quat as Q
from husls_lib import scenario_table as ST
from husls_lib import task as TK
from husls_lib.balance import BalanceConfig, variant_config

# Leg joint RMS error (rad) of the shipped baseline policy over 100 x 10 s episodes
# (data/policies/baseline/evaluation.json, `python -m husls_lib.evaluate --policy
# data/policies/baseline`); the bar allows 1.5x it. tests/test_evaluate.py checks the file.
BASELINE_POLICY_JOINT_RMS = 0.1581
CORNER_AMPLITUDE = 0.5  # rad, every SL joint's sine amplitude in the arm-corner conditions
# Hz: the fastest sine of that amplitude whose peak speed (2 pi f a) stays within the slowest
# Gen3 joint's limit (1.2218 rad/s, joints 5-7): 0.389 Hz
GEN3_CORNER_MAX_HZ = min(C.GEN3_SPEED_LIMITS) / (2 * np.pi * CORNER_AMPLITUDE)


@dataclasses.dataclass(frozen=True)
class EvalConfig:
    """What to run and the bar to check. Units: s, kg, deg, m, rad."""
    episodes: int = 100                 # episodes per condition (fixed seeds 0..episodes-1)
    duration: float = 10.0              # s per episode
    sl_mass_range: tuple = (19.0, 30.0)  # kg, SL mass per episode (sl policies, env conditions)
    balancer_sl_mass: float = 25.0      # kg, SL mass in the balancer conditions (the scenario's)
    balancer_gains: tuple = (1.0, 4.0)  # x the balancer's gain, one condition each
    balancer_variant: str = "thesis"    # the balancer law of those conditions (balance.VARIANTS)
    balancer_gain: float = BalanceConfig().gain  # its gain g at 1x
    arm_motion: CU.ArmMotionConfig = CU.ArmMotionConfig(from_stage=1, probability=1.0)
    arm_corner: CU.ArmMotionConfig = CU.ArmMotionConfig(max_amplitude=CORNER_AMPLITUDE, from_stage=1,
                                                        probability=1.0, corner_share=1.0)  # arm_corner
    arm_corner_gen3: CU.ArmMotionConfig = CU.ArmMotionConfig(
        max_amplitude=CORNER_AMPLITUDE, freq_range=(0.2, GEN3_CORNER_MAX_HZ), from_stage=1, probability=1.0,
        corner_share=1.0)  # arm_corner_gen3: the corner at speeds Gen3 reaches
    arm_gen3_feasible: CU.ArmMotionConfig = CU.ArmMotionConfig(
        max_amplitude=CORNER_AMPLITUDE, freq_range=(0.2, GEN3_CORNER_MAX_HZ), from_stage=1, probability=1.0,
        corner_share=1.0, feasible=True)  # arm_gen3_feasible: the same, ramped in and rate-limited
    arm_reach: CU.ArmMotionConfig = CU.ArmMotionConfig(from_stage=1, probability=1.0, reach_share=1.0,
                                                       feasible=True)  # reach_return: one arm to a pose and back
    push: CU.PushRandomization = CU.PushRandomization(impulse_range=(60.0, 60.0), window=(1.5, 1.5),
                                                      directions=CU.SIDEWAYS, probability=1.0)  # push_lateral
    envelope_survival_bar: float = 0.90  # fraction completed (the envelope conditions)
    survival_bar: float = 0.95          # fraction completed (sl conditions)
    baseline_survival_bar: float = 0.98  # fraction completed (baseline condition)
    speed_tolerance: float = 0.10        # relative error of mean speed vs the reference
    max_heading_change: float = 15.0     # deg over the episode
    max_lateral_drift: float = 1.0       # m over the episode
    max_flight_fraction: float = 0.02    # of recorded control steps with neither foot loaded
    touchdown_tolerance: float = 0.25    # relative error of touchdowns/foot/s vs the reference's
    max_grf_error: float = 15.0          # deg, GRF phase-plane orientation error
    max_joint_rms: float = 1.5 * BASELINE_POLICY_JOINT_RMS  # rad, leg RMS error
    contact_threshold: float = 0.05      # fraction of body weight: a foot is loaded above it
    seed: int = 0                        # base seed (episode i uses seed + i)
    trial_scheme: str = "distinct"       # how episode i makes its start state (task.TRIAL_SCHEMES): "distinct"
                                         # offsets the walking joints (task.START_PERTURBATION; env conditions) or
                                         # runs the scenario runner's distinct scheme (balancer conditions), so no
                                         # two episodes are copies; "draw": the evaluations shipped before 2026-12-24
    mass_bins: int = 3                   # envelope conditions are judged in each of this many equal bins of
                                         # sl_mass_range (terciles); a pass needs every bin
    envelope_physics: tuple = ("training", "full_contact")  # the envelope is judged on each (training
                                         # model, and the scenario model's full contacts)
    cross_physics: tuple = ("mjx", "full_contact")  # extra physics the held-pose conditions are
                                         # reported on (not part of the bar): MJX on the training
                                         # model, native on the scenario model (full contacts)

    def validated(self) -> "EvalConfig":
        if int(self.episodes) != self.episodes or self.episodes < 1:
            raise ValueError(f"episodes {self.episodes!r} must be an integer >= 1")
        if not (np.isfinite(self.duration) and C.CONTROL_DT <= self.duration <= 3600):
            raise ValueError(f"duration {self.duration!r} s must be finite, in {C.CONTROL_DT}..3600")
        if self.trial_scheme not in TK.TRIAL_SCHEMES:
            raise ValueError(f"trial_scheme {self.trial_scheme!r}; allowed: {list(TK.TRIAL_SCHEMES)}")
        lo, hi = self.sl_mass_range
        if not 0 <= lo <= hi <= C.SL_MASS_MAX:
            raise ValueError(f"sl_mass_range {self.sl_mass_range!r} kg outside 0..{C.SL_MASS_MAX}")
        self.balancer()
        self.arm_motion.validated()
        self.arm_corner.validated()
        self.arm_corner_gen3.validated()
        self.arm_gen3_feasible.validated()
        self.arm_reach.validated()
        self.push.validated()
        if int(self.mass_bins) != self.mass_bins or not 1 <= self.mass_bins <= 10:
            raise ValueError(f"mass_bins {self.mass_bins!r} must be an integer in 1..10")
        if not self.envelope_physics or "training" not in self.envelope_physics:
            raise ValueError(f"envelope_physics {self.envelope_physics!r} must include 'training'")
        unknown = set(self.cross_physics) - set(PHYSICS) | set(self.envelope_physics) - set(PHYSICS)
        if unknown:
            raise ValueError(f"unknown physics {sorted(unknown)}; allowed: {list(PHYSICS)}")
        return self

    def balancer(self) -> BalanceConfig:
        """The balancer of the balancer conditions at 1x (its gain checked by BalanceConfig)."""
        return variant_config(self.balancer_variant, self.balancer_gain)

    @property
    def full_size(self) -> bool:
        """True at the bar's full size (100 episodes of 10 s on the bar's seeds 0-99): only those
        may update a shipped ``evaluation.json``."""
        return self.episodes >= 100 and self.duration >= 10.0 and self.seed == 0


# physics -> (env backend, full contacts): "training" is the bar's; the others are reported
PHYSICS: dict[str, tuple[str, bool]] = {"training": ("native", False), "mjx": ("mjx", False),
                                        "full_contact": ("native", True)}


# condition -> (variant, pose, arms), from the bar's table (husls_lib.scenario_table.BAR_CONDITIONS):
# arms None (held), "random" (EvalConfig.arm_motion), "corner" (EvalConfig.arm_corner),
# "corner_gen3" (EvalConfig.arm_corner_gen3), "push"
# (held arms, EvalConfig.push) or a balancer gain factor
CONDITIONS: dict[str, tuple] = {k: (c.variant, c.pose, c.arms) for k, c in ST.BAR_CONDITIONS.items()}


ENVELOPE = tuple(k for k, c in ST.BAR_CONDITIONS.items() if c.envelope)  # judged on survival only


STRESS = tuple(k for k, c in ST.BAR_CONDITIONS.items() if c.stress)  # run by name only, judged on nothing


def conditions_for(variant: str, cfg: EvalConfig = EvalConfig()) -> list[str]:
    """The conditions a policy of ``variant`` is evaluated in."""
    if variant == "baseline":
        return ["baseline"]
    names = {1.0: "balancer", 4.0: "balancer_4x"}
    return ["static_reach", "neutral", "random_arms"] + [
        names.get(float(g), f"balancer_{g:g}x") for g in cfg.balancer_gains] + list(ENVELOPE)


def bar_condition_names(variant: str, conditions=None, cfg: EvalConfig = EvalConfig()) -> list[str]:
    """``conditions`` (default: all of ``variant``'s) checked against ``variant``'s conditions;
    ``ValueError`` naming the ones it lacks."""
    allowed = conditions_for(variant, cfg)
    if conditions is None:
        return allowed
    allowed = allowed + ([k for k in STRESS if CONDITIONS[k][0] == variant])
    bad = [c for c in conditions if c not in allowed]
    if bad or not conditions:
        raise ValueError(f"bar conditions {bad or list(conditions)} are not conditions of a {variant} policy; "
                         f"allowed: {allowed}")
    return list(dict.fromkeys(conditions))


def condition_spec(condition: str) -> tuple:
    """(variant, pose, arms) of ``condition``; ``balancer_<k>x`` is the balancer at k x gain."""
    if condition in CONDITIONS:
        return CONDITIONS[condition]
    if condition.startswith("balancer_") and condition.endswith("x"):
        try:
            return ("sl", "neutral", float(condition[len("balancer_"):-1]))
        except ValueError:
            pass
    raise ValueError(f"unknown condition {condition!r}; allowed: {list(CONDITIONS)} "
                     "or balancer_<k>x")


# ------------------------------------------------------------ judging the episodes --
def episode_stats(run: dict) -> dict:
    """Per-episode numbers (arrays over episodes; NaN for episodes that fell)."""
    qpos, ref, alive = run["qpos"], run["ref_qpos"], run["alive"]
    done = alive[:, -1]
    duration = (qpos.shape[1] - 1) * C.CONTROL_DT
    d_ref = ref[:, -1, :2] - ref[:, 0, :2]
    ref_speed = np.linalg.norm(d_ref, axis=1) / duration
    u = d_ref / np.linalg.norm(d_ref, axis=1, keepdims=True)      # reference direction
    q = np.where(alive[..., None], qpos, qpos[:, :1])             # fallen samples -> start (unused)
    disp = q[:, -1, :2] - q[:, 0, :2]
    along = np.sum(disp * u, axis=1)
    lateral = np.abs(disp[:, 0] * u[:, 1] - disp[:, 1] * u[:, 0])
    yaw = Q.to_euler_xyz(q[:, :, 3:7])[2]
    dyaw = np.unwrap(yaw, axis=1)
    heading = np.degrees(np.abs(dyaw[:, -1] - dyaw[:, 0]))
    legs = run["qadr"][7:]
    err = q[:, :, legs] - ref[:, :, 7:]
    rms = np.sqrt(np.mean(err ** 2, axis=(1, 2)))
    nan = np.where(done, 1.0, np.nan)
    fall_time = np.where(done, np.nan, np.argmin(alive, axis=1) * C.CONTROL_DT)
    return {"completed": done, "speed": along / duration * nan, "ref_speed": ref_speed,
            "heading_change_deg": heading * nan, "lateral_drift_m": lateral * nan,
            "joint_rms_rad": rms * nan, "fall_time_s": fall_time}


def reference_touchdown_rate(reference) -> float:
    """Touchdowns per foot per second of the reference's stance labels (one cycle, looped)."""
    return M.touchdown_rate(reference.contact, reference.dt, periodic=reference.loop)


def gait_stats(run: dict, threshold: float = 0.05) -> dict:
    """Gait figures over all recorded (alive) steps of a condition, from ``grf_z``."""
    alive = np.asarray(run["gait_alive"], bool)
    grf, bw = np.asarray(run["grf_z"], float), np.asarray(run["body_weight"], float)
    contacts = [M.foot_contact(grf[e][alive[e]], bw[e], threshold) for e in range(len(alive))]
    pooled = np.concatenate(contacts) if contacts else np.zeros((0, 2), bool)
    n_td = sum(int(M.touchdowns(c).sum()) for c in contacts)
    t_alive = float(alive.sum()) * C.CONTROL_DT
    samples = np.concatenate([grf[e][alive[e]] / bw[e] for e in range(len(alive))])
    out = {"recorded_steps": int(alive.sum()),
           "flight_fraction": M.flight_fraction(pooled) if len(pooled) else float("nan"),
           "double_support_fraction": M.double_support_fraction(pooled) if len(pooled) else float("nan"),
           "touchdown_rate_hz": n_td / 2 / t_alive if t_alive > 0 else float("nan"),
           "reference_touchdown_rate_hz": reference_touchdown_rate(run["reference"])}
    try:  # normalised per episode, so episodes of other masses pool: body weight 1
        pca, dropped = M.grf_pca_contact(samples, 1.0, threshold)
        out.update(grf_orientation_error_deg=pca.orientation_error_deg, grf_samples_dropped=dropped,
                   grf_eigen_ratio=pca.eigen_ratio)
    except ValueError:
        out.update(grf_orientation_error_deg=float("nan"), grf_samples_dropped=int(len(samples)),
                   grf_eigen_ratio=float("nan"))
    alive_terms = {k: np.asarray(v)[alive] for k, v in run["terms"].items()}
    out["term_means"] = {k: float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")
                         for k, v in alive_terms.items()}
    return out


def episodes_subset(run: dict, sel: np.ndarray) -> dict:
    """The run of the episodes ``sel`` (E,) bool: every per-episode array (and dict of them) cut."""
    n = len(sel)

    def cut(v):
        if isinstance(v, dict):
            return {k: cut(x) for k, x in v.items()}
        if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n:
            return v[sel]
        return v
    return {k: cut(np.asarray(v) if isinstance(v, (list, tuple)) else v) for k, v in run.items()}


def mass_bin_rows(run: dict, stats: dict, cfg: EvalConfig) -> list[dict]:
    """An envelope condition per SL-mass bin (``cfg.mass_bins`` equal bins of ``sl_mass_range``):
    completed fraction and gait, and their pass (survival >= envelope bar, flight, touchdowns,
    GRF orientation as in the walking bar); a bin with no episode fails."""
    lo, hi = cfg.sl_mass_range
    edges, mass = np.linspace(lo, hi, cfg.mass_bins + 1), np.asarray(run["sl_mass"], float).reshape(-1)
    rows = []
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (mass >= a) & ((mass < b) | (b == hi))
        row = {"mass_kg": [float(a), float(b)], "episodes": int(sel.sum()),
               "completed": int(stats["completed"][sel].sum())}
        row["completed_fraction"] = row["completed"] / row["episodes"] if row["episodes"] else float("nan")
        if not sel.any():
            rows.append(dict(row, **{"pass": {"survival": False}}))
            continue
        g = gait_stats(episodes_subset(run, sel), cfg.contact_threshold)
        rate_err = abs(g["touchdown_rate_hz"] / g["reference_touchdown_rate_hz"] - 1.0)
        row.update(flight_fraction=g["flight_fraction"], touchdown_rate_error=rate_err,
                   grf_orientation_error_deg=g["grf_orientation_error_deg"])
        row["pass"] = {"survival": bool(row["completed_fraction"] >= cfg.envelope_survival_bar),
                       "flight": bool(g["flight_fraction"] <= cfg.max_flight_fraction),
                       "touchdowns": bool(rate_err <= cfg.touchdown_tolerance),
                       "grf": bool(g["grf_orientation_error_deg"] <= cfg.max_grf_error)}
        rows.append(row)
    return rows


def summarize(stats: dict, condition: str, cfg: EvalConfig = EvalConfig(), gait: dict | None = None,
              mass_bins: list | None = None) -> dict:
    """Condition summary (means / maxima over completed episodes, gait figures) and pass/fail
    per criterion."""
    done = stats["completed"]
    ok = bool(done.any())
    nanf = float("nan")
    speed = float(np.nanmean(stats["speed"])) if ok else nanf
    ref_speed = float(np.mean(stats["ref_speed"]))
    out = {
        "condition": condition, "episodes": int(done.size), "completed": int(done.sum()),
        "completed_fraction": float(done.mean()),
        "mean_speed_m_s": speed, "reference_speed_m_s": ref_speed,
        "speed_error": abs(speed - ref_speed) / ref_speed if ok else nanf,
        "max_heading_change_deg": float(np.nanmax(stats["heading_change_deg"])) if ok else nanf,
        "median_heading_change_deg": float(np.nanmedian(stats["heading_change_deg"])) if ok else nanf,
        "max_lateral_drift_m": float(np.nanmax(stats["lateral_drift_m"])) if ok else nanf,
        "median_lateral_drift_m": float(np.nanmedian(stats["lateral_drift_m"])) if ok else nanf,
        "joint_rms_rad": float(np.nanmean(stats["joint_rms_rad"])) if ok else nanf,
    }
    if condition in STRESS:  # reported, judged on nothing
        out.update(gait or {})
        out.update({"pass": {}, "stress": True, "meets_bar": True})
        return out
    if condition in ENVELOPE:  # per mass bin: survival and gait (survival alone without the bins)
        out["pass"] = {"survival": out["completed_fraction"] >= cfg.envelope_survival_bar}
        if gait is not None:
            out.update(gait)
        if mass_bins is not None:
            out["mass_bins"] = mass_bins
            out["pass"] = {f"{k} {r['mass_kg'][0]:.1f}-{r['mass_kg'][1]:.1f} kg": v
                           for r in mass_bins for k, v in r["pass"].items()}
        out["meets_bar"] = all(out["pass"].values())
        return out
    bar = cfg.baseline_survival_bar if condition == "baseline" else cfg.survival_bar
    out["pass"] = {
        "survival": out["completed_fraction"] >= bar,
        "speed": bool(out["speed_error"] <= cfg.speed_tolerance),
        "heading": bool(out["max_heading_change_deg"] <= cfg.max_heading_change),
        "drift": bool(out["max_lateral_drift_m"] <= cfg.max_lateral_drift),
        "joint_rms": bool(out["joint_rms_rad"] <= cfg.max_joint_rms),
    }
    if gait is not None:
        out.update(gait)
        rate_err = abs(gait["touchdown_rate_hz"] / gait["reference_touchdown_rate_hz"] - 1.0)
        out["touchdown_rate_error"] = rate_err
        out["pass"].update(flight=bool(gait["flight_fraction"] <= cfg.max_flight_fraction),
                           touchdowns=bool(rate_err <= cfg.touchdown_tolerance),
                           grf=bool(gait["grf_orientation_error_deg"] <= cfg.max_grf_error))
    out["meets_bar"] = all(out["pass"].values())
    return out


def bar_parts(rows: list[dict]) -> dict:
    """The bar in its two parts: ``meets_walking_bar`` (every condition but the envelope's; what a
    recipe that never trains the envelope, e.g. the shipped curriculum, is judged on) and
    ``meets_envelope`` (the ``ENVELOPE`` conditions; None where none ran)."""
    env = [r["meets_bar"] for r in rows if r["condition"] in ENVELOPE]
    return {"meets_walking_bar": all(r["meets_bar"] for r in rows if r["condition"] not in ENVELOPE),
            "meets_envelope": all(env) if env else None}


def format_table(rows: list[dict], cfg: EvalConfig = EvalConfig()) -> str:
    """The printed walking-bar table (one row per condition), then the criteria."""
    cols = [("condition", 13, "{}"), ("physics", 12, "{}"), ("done", 9, None), ("speed", 6, "{:.3f}"), ("|dyaw|max", 9, "{:.1f}"),
            ("drift", 6, "{:.2f}"), ("RMS", 6, "{:.3f}"), ("flight", 7, "{:.3f}"), ("double", 7, "{:.3f}"),
            ("td/s", 5, "{:.2f}"), ("GRF°", 5, "{:.1f}")]
    keys = {"speed": "mean_speed_m_s", "|dyaw|max": "max_heading_change_deg", "drift": "max_lateral_drift_m",
            "RMS": "joint_rms_rad", "flight": "flight_fraction", "double": "double_support_fraction",
            "td/s": "touchdown_rate_hz", "GRF°": "grf_orientation_error_deg", "condition": "condition",
            "physics": "physics"}
    head = " ".join(f"{n:<{w}}" if n in ("condition", "physics") else f"{n:>{w}}" for n, w, _ in cols) + "  bar"
    lines = [head, "-" * len(head)]
    for r in rows:
        cells = []
        for n, w, fmt in cols:
            if n == "done":
                cells.append(f"{r['completed']:>4}/{r['episodes']:<4}")
            elif n in ("condition", "physics"):
                cells.append(f"{str(r.get(n, 'training')):<{w}}")
            else:
                v = r.get(keys[n], float("nan"))
                cells.append(f"{fmt.format(v):>{w}}")
        verdict = "stress test (not judged)" if r.get("stress") else "PASS" if r["meets_bar"] else "fail: " + ", ".join(k for k, v in r["pass"].items() if not v)
        lines.append(" ".join(cells) + "  " + verdict)
    ref = next((r["reference_touchdown_rate_hz"] for r in rows if "reference_touchdown_rate_hz" in r), float("nan"))
    lines.append(
        f"bar: completed >= {cfg.survival_bar:.0%} ({cfg.baseline_survival_bar:.0%} baseline); over completed "
        f"episodes speed within {cfg.speed_tolerance:.0%} of the reference's, heading change <= "
        f"{cfg.max_heading_change:g}°, drift <= {cfg.max_lateral_drift:g} m, leg RMS <= {cfg.max_joint_rms:.3f} rad; "
        f"flight <= {cfg.max_flight_fraction:.0%} of steps, touchdowns within {cfg.touchdown_tolerance:.0%} of "
        f"the reference's {ref:.2f}/foot/s, GRF orientation error <= {cfg.max_grf_error:g}°; "
        f"{', '.join(ENVELOPE)}: in each of {cfg.mass_bins} SL-mass bins of {cfg.sl_mass_range[0]:g}-"
        f"{cfg.sl_mass_range[1]:g} kg, completed >= {cfg.envelope_survival_bar:.0%} and the flight, touchdown "
        f"and GRF criteria, on {' and '.join(cfg.envelope_physics)} physics; {', '.join(STRESS)}: reported only")
    return "\n".join(lines)
