"""Quality bar of a trained walking policy: survival, speed, heading, drift, tracking error.

``python -m husls_lib.evaluate --policy data/policies/<name>`` runs 100 episodes of 10 s
from random reference phases (fixed seeds) per condition, on the training environment's
native-MuJoCo physics with the fall check only (no root-deviation termination), prints a
table, writes ``evaluation.json`` and a short video ``walk.mp4`` into the policy folder.

Conditions: a ``baseline`` policy walks unladen; a ``sl`` (curriculum) policy walks with the
SLs locked in the static forward-reaching pose (``curriculum_4`` = ``static_reach``) and in
the neutral base pose, SL mass uniform in 19-30 kg per episode.

Per completed episode (no fall in 10 s), from the pelvis (root) path:
- speed: mean velocity along the reference direction (m/s), vs the reference's;
- heading change: |yaw(end) - yaw(start)| (deg), reference yaw is constant;
- lateral drift: |displacement perpendicular to the reference direction| (m);
- leg joint RMS error to the reference (rad, legs + torso, whole episode).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib.env import EnvConfig, WalkEnv
from husls_lib.fast import pick

EVAL_NAME, VIDEO_NAME = "evaluation.json", "walk.mp4"


@dataclasses.dataclass(frozen=True)
class EvalConfig:
    """What to run and the bar to check. Units: s, kg, deg, m."""

    episodes: int = 100                 # episodes per condition (fixed seeds 0..episodes-1)
    duration: float = 10.0              # s per episode
    sl_mass_range: tuple = (19.0, 30.0)  # kg, SL mass per episode (sl policies)
    survival_bar: dict = dataclasses.field(default_factory=lambda: {
        "baseline": 0.98, "static_reach": 0.95, "neutral": 0.95})  # fraction completed
    speed_tolerance: float = 0.10        # relative error of mean speed vs the reference
    max_heading_change: float = 15.0     # deg over the episode
    max_lateral_drift: float = 1.0       # m over the episode
    seed: int = 0                        # base seed (episode i uses seed + i)

    def validated(self) -> "EvalConfig":
        if self.episodes < 1:
            raise ValueError(f"episodes {self.episodes!r} must be >= 1")
        if self.duration < C.CONTROL_DT:
            raise ValueError(f"duration {self.duration!r} s must be >= {C.CONTROL_DT}")
        return self


CONDITIONS = {  # condition -> (variant, pose)
    "baseline": ("baseline", "neutral"),
    "static_reach": ("sl", "curriculum_4"),
    "neutral": ("sl", "neutral"),
}


def policy_variant(policy_dir) -> str:
    """The variant (``baseline``/``sl``) a policy folder was trained on (its ``run.json``)."""
    meta = Path(policy_dir) / "run.json"
    if not meta.is_file():
        raise FileNotFoundError(f"{meta} not found: is {policy_dir} a policy folder written by "
                                "`python -m husls_lib.train`?")
    return json.loads(meta.read_text())["variant"]


def run_episodes(policy, condition: str, cfg: EvalConfig = EvalConfig()) -> dict:
    """Run ``cfg.episodes`` episodes of ``policy`` (obs -> action) in one condition.

    Returns arrays: ``qpos`` (E, T+1, nq), ``alive`` (E, T+1) bool (False after a fall),
    ``ref_qpos`` (E, T+1, 7 + 11) reference root + legs/torso, ``sl_mass`` (E,) kg.
    """
    if condition not in CONDITIONS:
        raise ValueError(f"unknown condition {condition!r}; allowed: {list(CONDITIONS)}")
    cfg = cfg.validated()
    variant, pose = CONDITIONS[condition]
    env = WalkEnv(EnvConfig(variant=variant, pose=pose, backend="native",
                            sl_mass_range=cfg.sl_mass_range if variant == "sl" else None))
    steps = int(round(cfg.duration / C.CONTROL_DT))
    keys = jnp.stack([jax.random.PRNGKey(cfg.seed + i) for i in range(cfg.episodes)])

    @jax.jit
    def run(keys):
        s0 = jax.vmap(env.reset)(keys)

        def body(s, _):
            nxt = jax.vmap(env.step)(s, policy(s.obs))
            alive = (s.done == 0) & (nxt.done == 0)
            nxt = nxt.replace(done=jnp.maximum(s.done, nxt.done))
            return nxt, (nxt.pipeline_state.qpos, alive)

        _, (qpos, alive) = jax.lax.scan(body, s0, None, length=steps)
        return s0, qpos, alive

    s0, qpos, alive = run(keys)
    qpos = np.concatenate([np.asarray(s0.pipeline_state.qpos)[:, None],
                           np.swapaxes(np.asarray(qpos), 0, 1)], axis=1)
    alive = np.concatenate([np.ones((cfg.episodes, 1), bool), np.asarray(alive).T], axis=1)
    alive = np.logical_and.accumulate(alive, axis=1)
    frame0 = np.asarray(s0.info["frame0"])
    ref = env.reference.qpos_at(np.asarray(frame0, dtype=int)[:, None] + np.arange(steps + 1))
    return {"qpos": qpos, "alive": alive, "ref_qpos": ref, "sl_mass": np.asarray(s0.info["sl_mass"]),
            "qadr": env._qadr, "frame0": frame0}


def episode_stats(run: dict) -> dict:
    """Per-episode numbers (arrays over episodes; NaN for episodes that fell)."""
    qpos, ref, alive = run["qpos"], run["ref_qpos"], run["alive"]
    done = alive[:, -1]
    duration = (qpos.shape[1] - 1) * C.CONTROL_DT
    d_ref = ref[:, -1, :2] - ref[:, 0, :2]
    ref_speed = np.linalg.norm(d_ref, axis=1) / duration
    u = d_ref / np.linalg.norm(d_ref, axis=1, keepdims=True)      # reference direction
    disp = qpos[:, -1, :2] - qpos[:, 0, :2]
    along = np.sum(disp * u, axis=1)
    lateral = np.abs(disp[:, 0] * u[:, 1] - disp[:, 1] * u[:, 0])
    yaw = Q.to_euler_xyz(qpos[:, :, 3:7])[2]
    dyaw = np.unwrap(yaw, axis=1)
    heading = np.degrees(np.abs(dyaw[:, -1] - dyaw[:, 0]))
    legs = run["qadr"][7:]
    err = qpos[:, :, legs] - ref[:, :, 7:]
    rms = np.sqrt(np.mean(err ** 2, axis=(1, 2)))
    nan = np.where(done, 1.0, np.nan)
    fall_time = np.where(done, np.nan, np.argmin(alive, axis=1) * C.CONTROL_DT)
    return {"completed": done, "speed": along / duration * nan, "ref_speed": ref_speed,
            "heading_change_deg": heading * nan, "lateral_drift_m": lateral * nan,
            "joint_rms_rad": rms * nan, "fall_time_s": fall_time}


def summarize(stats: dict, condition: str, cfg: EvalConfig = EvalConfig()) -> dict:
    """Condition summary (medians / maxima over completed episodes) and pass/fail per bar."""
    done = stats["completed"]
    ok = done.any()
    speed = float(np.nanmean(stats["speed"])) if ok else float("nan")
    ref_speed = float(np.mean(stats["ref_speed"]))
    out = {
        "condition": condition, "episodes": int(done.size), "completed": int(done.sum()),
        "completed_fraction": float(done.mean()),
        "mean_speed_m_s": speed, "reference_speed_m_s": ref_speed,
        "speed_error": abs(speed - ref_speed) / ref_speed if ok else float("nan"),
        "max_heading_change_deg": float(np.nanmax(stats["heading_change_deg"])) if ok else float("nan"),
        "median_heading_change_deg": float(np.nanmedian(stats["heading_change_deg"])) if ok else float("nan"),
        "max_lateral_drift_m": float(np.nanmax(stats["lateral_drift_m"])) if ok else float("nan"),
        "median_lateral_drift_m": float(np.nanmedian(stats["lateral_drift_m"])) if ok else float("nan"),
        "joint_rms_rad": float(np.nanmean(stats["joint_rms_rad"])) if ok else float("nan"),
    }
    out["pass"] = {
        "survival": out["completed_fraction"] >= cfg.survival_bar[condition],
        "speed": bool(out["speed_error"] <= cfg.speed_tolerance),
        "heading": bool(out["max_heading_change_deg"] <= cfg.max_heading_change),
        "drift": bool(out["max_lateral_drift_m"] <= cfg.max_lateral_drift),
    }
    out["meets_bar"] = all(out["pass"].values())
    return out


def format_table(rows: list[dict], cfg: EvalConfig = EvalConfig()) -> str:
    """The printed quality-bar table (one row per condition)."""
    head = (f"{'condition':<13} {'done':>9} {'speed m/s':>10} {'ref':>5} {'|dyaw| max':>10} "
            f"{'drift max':>9} {'RMS rad':>7}  bar")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['condition']:<13} {r['completed']:>4}/{r['episodes']:<4} {r['mean_speed_m_s']:>10.3f} "
            f"{r['reference_speed_m_s']:>5.2f} {r['max_heading_change_deg']:>9.1f}° "
            f"{r['max_lateral_drift_m']:>8.2f}m {r['joint_rms_rad']:>7.3f}  "
            + ("PASS" if r["meets_bar"] else "fail: " + ", ".join(k for k, v in r["pass"].items() if not v)))
    lines.append(f"bar: completed >= {cfg.survival_bar}, speed within {cfg.speed_tolerance:.0%}, "
                 f"heading change <= {cfg.max_heading_change}°, drift <= {cfg.max_lateral_drift} m "
                 "(completed episodes)")
    return "\n".join(lines)


def write_video(run: dict, variant: str, path, seconds: float = 6.0, episode: int = 0) -> Path:
    """A side-view mp4 of one episode (full visual model; 25 fps)."""
    import mediapy

    from husls_lib.robot import build_robot, render_frames

    robot = build_robot(variant)
    n = min(int(round(seconds / C.CONTROL_DT)) + 1, run["qpos"].shape[1])
    alive = run["alive"][episode, :n]
    frames = render_frames(robot, run["qpos"][episode, :n][alive][::2], view="side")
    mediapy.write_video(str(path), frames, fps=int(round(1 / (2 * C.CONTROL_DT))))
    return Path(path)


def evaluate(policy_dir, cfg: EvalConfig = EvalConfig(), video: bool = True,
             progress: bool = True) -> dict:
    """Evaluate a policy folder on its conditions; writes ``evaluation.json`` (+ ``walk.mp4``)."""
    from husls_lib.provenance import git_revision, machine
    from husls_lib.train import load_policy

    policy_dir = Path(policy_dir)
    variant = policy_variant(policy_dir)
    policy = load_policy(policy_dir)
    conditions = ["baseline"] if variant == "baseline" else ["static_reach", "neutral"]
    rows, first = [], None
    for cond in conditions:
        if progress:
            print(f"evaluating {policy_dir.name}: {cond}, {cfg.episodes} episodes of {cfg.duration} s ...",
                  flush=True)
        run = run_episodes(policy, cond, cfg)
        first = run if first is None else first
        rows.append(summarize(episode_stats(run), cond, cfg))
    result = {"policy": str(policy_dir), "variant": variant, "config": dataclasses.asdict(cfg),
              "conditions": rows, "meets_bar": all(r["meets_bar"] for r in rows),
              "git_revision": git_revision(), "machine": machine(),
              "command": f"python -m husls_lib.evaluate --policy {policy_dir}"}
    (policy_dir / EVAL_NAME).write_text(json.dumps(result, indent=1))
    if video:
        write_video(first, variant, policy_dir / VIDEO_NAME)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m husls_lib.evaluate", description=__doc__.split("\n")[0])
    parser.add_argument("--policy", required=True, type=Path, help="policy folder (data/policies/<name>)")
    parser.add_argument("--episodes", type=int, default=pick(100, 8))
    parser.add_argument("--duration", type=float, default=pick(10.0, 2.0), help="s per episode")
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    cfg = EvalConfig(episodes=args.episodes, duration=args.duration)
    result = evaluate(args.policy, cfg, video=not args.no_video)
    print(format_table(result["conditions"], cfg))
    print("meets the bar" if result["meets_bar"] else "does NOT meet the bar")


if __name__ == "__main__":
    main()
