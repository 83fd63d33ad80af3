"""The three experimental scenarios of thesis §2.4, run and recorded.

1. ``baseline``: H1 without SLs, baseline policy.
2. ``static``: SLs locked in the forward-reaching pose (``static_reach``), curriculum
   policy, balancer off.
3. ``dynamic``: curriculum policy + balancer around the neutral base pose.

Trials run on native MuJoCo (4 ms physics, 5 substeps per 20 ms control step, the training
env's actuators and observation code; by default with full robot-floor contacts and 50
solver iterations for faithful ground-reaction forces, ``accurate_contacts``); the balancer's
estimator runs at every physics substep and is averaged per control step. Every trial of a
seed starts at the same reference phase in all three scenarios. A trial that falls stops,
is kept, and is flagged (``fell``, ``fall_step``); later samples are NaN (``valid`` mask).

CLI: ``python -m husls_lib.scenarios --seeds 10`` writes ``data/results/<scenario>.npz``.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import physics as PH
from husls_lib.env import EnvConfig, WalkEnv, imitation_site_ids, observation, readings
from husls_lib.robot import arm_pose, build_robot

SCENARIOS: tuple[str, ...] = ("baseline", "static", "dynamic")
RESULTS_DIR = Path(__file__).resolve().parent.parent / "data" / "results"
FIELDS = ("time", "com", "cos", "d_xy", "phase", "contact", "grf_z", "base_pos", "base_quat",
          "sl_q", "sl_tau", "tau", "qpos", "valid")
OPTIONAL_FIELDS = ("qvel",)  # recorded since 2026-12-15; older result files lack them


@dataclasses.dataclass(frozen=True)
class ScenarioConfig:
    """Trial settings. Units: s, kg."""

    duration: float = 10.0          # s per trial
    seeds: tuple = tuple(range(10))  # one trial per seed (same start phase in every scenario)
    sl_mass: float = 25.0           # kg, backpack-system mass in the static and dynamic trials
    accurate_contacts: bool = True  # full robot-floor contacts, 50 solver iterations (False:
                                    # the training model, 3 iterations: noisier GRFs)
    balance: B.BalanceConfig = B.BalanceConfig()

    def validated(self) -> "ScenarioConfig":
        if not self.duration > 0:
            raise ValueError(f"duration {self.duration!r} s must be > 0")
        if len(self.seeds) < 1:
            raise ValueError("need at least one seed")
        return self


def setup(scenario: str, cfg: ScenarioConfig):
    """(env, robot, pose, balancer) of a scenario: the training env (reference, observation),
    the trial robot (full contacts by default) at the scenario's SL mass, the arm pose name
    and the balancer (None when off); build once, pass to :func:`run_trial`/:func:`run_scenario`."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; allowed: {list(SCENARIOS)}")
    variant = "baseline" if scenario == "baseline" else "sl"
    pose = "static_reach" if scenario == "static" else "neutral"
    # The env's pose ids are the curriculum's; static_reach is the curriculum's final pose.
    env_pose = "curriculum_4" if pose == "static_reach" else pose
    env = WalkEnv(EnvConfig(variant=variant, sl_mass=cfg.sl_mass if variant == "sl" else C.SL_BARE_MASS,
                            pose=env_pose))
    robot = env.robot
    if cfg.accurate_contacts:  # same actuators and timestep, more faithful contact forces
        robot = build_robot(variant, pose=pose if variant == "sl" else "neutral")
    if variant == "sl":
        robot.set_sl_mass(cfg.sl_mass)
    balancer = B.make_balancer(robot, cfg.balance) if scenario == "dynamic" else None
    if balancer is not None:
        B.apply_gains(robot, balancer)
    return env, robot, pose, balancer


def start_frame(seed: int, n_frames: int) -> int:
    """The reference phase (frame) a seed starts at; the same in every scenario."""
    return int(np.random.default_rng(seed).integers(n_frames))


def run_trial(scenario: str, policy, seed: int, cfg: ScenarioConfig = ScenarioConfig(),
              _setup_cache=None) -> dict:
    """One trial. ``policy``: obs -> action (e.g. ``husls_lib.train.load_policy``).

    Returns per-control-step arrays (T = duration / 20 ms): ``time`` (T,) s, ``com`` (T, 3),
    ``cos`` (T, 3), ``d_xy`` (T, 2) m, ``phase`` (T,) contact phase, ``contact`` (T, 2),
    ``grf_z`` (T, 2) N, ``base_pos`` (T, 3), ``base_quat`` (T, 4), ``sl_q`` / ``sl_tau``
    (T, 14) rad / N m (NaN for baseline), ``tau`` (T, nu) N m, ``qpos`` (T, nq) (for videos),
    ``valid`` (T,), and ``fell``,
    ``fall_step`` (-1 if it did not fall).
    """
    cfg.validated()
    env, robot, pose, balancer = _setup_cache or setup(scenario, cfg)
    model, idx, ref = robot.model, robot.idx, env.reference
    data = mujoco.MjData(model)
    k0 = start_frame(seed, ref.n_frames)
    frame = ref.frame(k0)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    data.qpos[np.r_[0:7, idx.qpos_policy]] = frame["qpos"]
    data.qvel[:] = 0
    data.qvel[np.r_[0:6, idx.qvel_policy]] = frame["qvel"]
    if robot.has_sl:
        data.qpos[idx.qpos_arm] = arm_pose(pose)
        data.ctrl[idx.ctrl_arm] = arm_pose(pose)
    mujoco.mj_forward(model, data)
    bw = B.body_weight(model)
    substeps = int(round(C.CONTROL_DT / model.opt.timestep))
    n = int(round(cfg.duration / C.CONTROL_DT))
    nan = np.nan
    rec = {"time": np.full(n, nan), "com": np.full((n, 3), nan), "cos": np.full((n, 3), nan),
           "d_xy": np.full((n, 2), nan), "phase": np.full(n, -1), "contact": np.zeros((n, 2), bool),
           "grf_z": np.full((n, 2), nan), "base_pos": np.full((n, 3), nan),
           "base_quat": np.full((n, 4), nan), "sl_q": np.full((n, 14), nan),
           "sl_tau": np.full((n, 14), nan), "tau": np.full((n, model.nu), nan),
           "qpos": np.full((n, model.nq), nan), "qvel": np.full((n, model.nv), nan),
           "valid": np.zeros(n, bool)}
    last_action = np.zeros(env.action_size)
    d_xy = np.zeros(2)
    fall_step = -1
    site_ids = imitation_site_ids(model)
    for i in range(n):
        k = k0 + i
        r = readings(model, data, site_ids)
        obs = observation(env, r, k, last_action, cfg.sl_mass if robot.has_sl else 0.0, np)
        action = np.asarray(policy(obs), dtype=float)
        if not np.isfinite(action).all():  # a NaN control would be zeroed silently by MuJoCo
            fall_step = i
            break
        q_ref = ref.frame(k + 1)["qpos"][7:]
        data.ctrl[idx.ctrl_policy] = q_ref + env.config.action_scale * action
        if balancer is not None:  # control fusion: arms from the balancer
            data.ctrl[idx.ctrl_arm] = balancer.targets(d_xy)
        samples = []
        for _ in range(substeps):
            mujoco.mj_step(model, data)
            samples.append(B.estimate(model, data, idx, bw, cfg.balance))
        if PH.diverged(data):  # MuJoCo reset a NaN/huge state: the trial ends here, like a fall
            fall_step = i
            break
        est = B.average_estimates(samples)
        d_xy = est.d_xy
        rec["time"][i] = data.time
        rec["com"][i], rec["cos"][i], rec["d_xy"][i] = est.com, est.cos, est.d_xy
        rec["phase"][i] = est.phase
        rec["contact"][i] = [est.phase in (B.LEFT, B.DOUBLE), est.phase in (B.RIGHT, B.DOUBLE)]
        rec["grf_z"][i] = est.fz
        rec["base_pos"][i], rec["base_quat"][i] = data.qpos[:3], data.qpos[3:7]
        rec["tau"][i] = data.actuator_force
        rec["qpos"][i], rec["qvel"][i] = data.qpos, data.qvel
        if robot.has_sl:
            rec["sl_q"][i] = data.qpos[idx.qpos_arm]
            rec["sl_tau"][i] = data.actuator_force[idx.ctrl_arm]
        rec["valid"][i] = True
        last_action = action
        r = {"qpos": data.qpos}
        if float(env.fallen(r, ref.frame(k + 1), xp=np)) > 0:
            fall_step = i
            break
    rec["fell"] = fall_step >= 0
    rec["fall_step"] = fall_step
    rec["start_frame"] = k0
    return rec


def run_scenario(scenario: str, policy, cfg: ScenarioConfig = ScenarioConfig(),
                 progress: bool = True, built=None) -> dict:
    """All seeds of one scenario, stacked: every field gets a leading (seeds,) axis.
    ``built``: :func:`setup`'s output for this scenario and ``cfg`` (built here if None)."""
    built = built or setup(scenario, cfg)
    seeds = cfg.seeds
    if progress:
        from tqdm.auto import tqdm
        seeds = tqdm(seeds, desc=f"{scenario} trials", unit="trial")
    trials = [run_trial(scenario, policy, s, cfg, _setup_cache=built) for s in seeds]
    out = {k: np.stack([t[k] for t in trials]) for k in FIELDS + OPTIONAL_FIELDS}
    out["fell"] = np.array([t["fell"] for t in trials])
    out["fall_step"] = np.array([t["fall_step"] for t in trials])
    out["start_frame"] = np.array([t["start_frame"] for t in trials])
    out["seeds"] = np.asarray(cfg.seeds)
    env, robot, pose, balancer = built
    out["body_weight"] = np.asarray(B.body_weight(robot.model))
    out["meta"] = {"scenario": scenario, "pose": pose, "duration_s": cfg.duration,
                   "sl_mass_kg": cfg.sl_mass if robot.has_sl else 0.0,
                   "control_dt_s": C.CONTROL_DT, "seeds": list(cfg.seeds),
                   "balancer": None if balancer is None else {
                       "gain": cfg.balance.gain, "kp": balancer.kp.tolist(), "kd": balancer.kd.tolist()},
                   "actuators": [robot.model.actuator(i).name for i in range(robot.model.nu)]}
    return out


SWEEP_OBJECTIVE = ("mean CoM-CoS horizontal distance D(t) over all valid control steps of all "
                   "trials (m; lower = CoM kept closer to its support); a gain whose trials fall "
                   "is rejected")


SWEEP_GAINS: tuple[float, ...] = (0.0, 0.02, 0.05, 0.1, 0.25, 0.5)  # low values first, as in the thesis


def gain_sweep(policy, gains=SWEEP_GAINS,
               cfg: ScenarioConfig = ScenarioConfig(duration=5.0, seeds=(0, 1, 2)),
               progress: bool = True) -> dict:
    """Tune the balancer gain ``g`` (``BalanceConfig.gain``) on dynamic-balancing trials.

    Objective: :data:`SWEEP_OBJECTIVE`. Returns ``{"rows": [{gain, falls, mean_d_m,
    median_gcsm_m}], "best_gain": g or None (all rejected), "objective": text}``.
    """
    from husls_lib import metrics as M

    gains = [float(g) for g in gains]
    if not gains or min(gains) < 0:
        raise ValueError(f"gains {gains!r} must be a non-empty list of values >= 0")
    rows = []
    for g in gains:
        c = dataclasses.replace(cfg, balance=dataclasses.replace(cfg.balance, gain=g))
        res = run_scenario("dynamic", policy, c, progress=progress)
        d = np.concatenate([M.trial_d(res, s) for s in range(len(res["valid"]))])
        gc = M.scenario_gcsm(res, C.CONTROL_DT)
        rows.append({"gain": g, "falls": int(res["fell"].sum()), "trials": len(res["fell"]),
                     "mean_d_m": float(np.mean(d)) if len(d) else float("nan"),
                     "median_gcsm_m": float(np.median(gc)) if len(gc) else float("nan")})
    ok = [r for r in rows if r["falls"] == 0 and np.isfinite(r["mean_d_m"])]
    best = min(ok, key=lambda r: r["mean_d_m"])["gain"] if ok else None
    return {"rows": rows, "best_gain": best, "objective": SWEEP_OBJECTIVE}


SWEEP_FILE = "gain_sweep.json"


def write_gain_sweep(policy, gains, cfg: ScenarioConfig, path, policy_path: str = "",
                     progress: bool = True) -> dict:
    """Run :func:`gain_sweep` and write it as JSON (rows, best gain, objective, trial config,
    the policy's folder ``policy_path``, git revision, wall time; NaN metrics as null);
    returns what was written."""
    from husls_lib.provenance import git_revision

    t0 = time.time()
    out = gain_sweep(policy, gains, cfg, progress=progress)
    out.update(seeds=list(cfg.seeds), duration_s=cfg.duration, default_gain=cfg.balance.gain,
               git_revision=git_revision(), wall_time_s=round(time.time() - t0, 1),
               command=(f"python -m husls_lib.scenarios --sweep --seeds {len(cfg.seeds)} "
                        f"--duration {cfg.duration:g} --gains {' '.join(f'{g:g}' for g in gains)}"), policy=str(policy_path))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # strict JSON: a metric without data (NaN) is written as null
    out["rows"] = [{k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in r.items()}
                   for r in out["rows"]]
    path.write_text(json.dumps(out, indent=1, allow_nan=False))
    return out


def save_results(result: dict, path, **meta) -> Path:
    """Write a scenario result as ``.npz`` (plain arrays; metadata as a JSON string)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: v for k, v in result.items() if k != "meta"}
    info = dict(result["meta"], **meta)
    np.savez_compressed(path, meta=np.asarray(json.dumps(info)), **arrays)
    return path


def load_results(path) -> dict:
    """Read a file from :func:`save_results` (``allow_pickle=False``); meta as a dict."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"results file {str(path)!r} does not exist; run "
                                "`python -m husls_lib.scenarios`")
    with np.load(path, allow_pickle=False) as z:
        missing = set(FIELDS) - set(z.files)
        if missing:
            raise ValueError(f"{path} lacks fields {sorted(missing)}")
        out = {k: z[k] for k in z.files if k != "meta"}
        out["meta"] = json.loads(str(z["meta"]))
    return out


def main() -> None:
    from husls_lib.train import POLICIES_DIR, load_policy

    parser = argparse.ArgumentParser(prog="python -m husls_lib.scenarios", description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="trials per scenario")
    parser.add_argument("--duration", type=float, default=10.0, help="s per trial")
    parser.add_argument("--baseline-policy", type=Path, default=POLICIES_DIR / "baseline")
    parser.add_argument("--curriculum-policy", type=Path, default=POLICIES_DIR / "curriculum")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR)
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    parser.add_argument("--sweep", action="store_true",
                        help="instead: tune the balancer gain (gain_sweep) and write gain_sweep.json")
    parser.add_argument("--gains", type=float, nargs="+", default=list(SWEEP_GAINS))
    args = parser.parse_args()
    if args.seeds < 1 or not args.duration > 0:
        parser.error(f"--seeds {args.seeds} must be >= 1 and --duration {args.duration} > 0")
    cfg = ScenarioConfig(duration=args.duration, seeds=tuple(range(args.seeds)))
    if args.sweep:
        out = write_gain_sweep(load_policy(args.curriculum_policy), args.gains, cfg,
                               args.out / SWEEP_FILE, policy_path=str(args.curriculum_policy))
        for r in out["rows"]:
            print(f"gain {r['gain']:g}: {r['falls']}/{r['trials']} fell, mean D {r['mean_d_m']} m")
        print(f"best gain {out['best_gain']} (config default {out['default_gain']}) -> {args.out / SWEEP_FILE}")
        return
    for name in args.scenarios:
        pol_path = args.baseline_policy if name == "baseline" else args.curriculum_policy
        policy = load_policy(pol_path)
        t0 = time.time()
        res = run_scenario(name, policy, cfg)
        path = save_results(res, args.out / f"{name}.npz", policy=str(pol_path),
                            command=f"python -m husls_lib.scenarios --seeds {args.seeds}",
                            wall_time_s=round(time.time() - t0, 1))
        print(f"{name}: {int(res['fell'].sum())}/{len(res['fell'])} trials fell -> {path}")


if __name__ == "__main__":
    main()
