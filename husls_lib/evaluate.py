"""The walking bar: does a trained policy walk the reference's gait, and keep it under moving arms?

``python -m husls_lib.evaluate --policy data/policies/<name>`` runs 100 episodes of 10 s
from random reference phases (fixed seeds) per condition, prints a table and writes
``evaluation.json`` and a short video ``walk.mp4`` into ``--out`` (default
``runs/eval/<name>``; name the policy folder itself to update a shipped evaluation).

Conditions (:data:`husls_lib.walking_bar.CONDITIONS`): a ``baseline`` policy walks unladen. An ``sl`` (curriculum)
policy walks with the SLs (mass uniform in 19-30 kg per episode) locked in the static
forward-reaching pose (``static_reach``) and in the neutral base pose; with the arms moving
randomly around the neutral pose (``random_arms``: per-joint sines, 0.5-3 Hz, up to 0.3 rad,
asymmetric); and with the balancer in the loop at the scenario's default gain and at 4x it
(``balancer``, ``balancer_4x``; the scenario runner, full contacts, 25 kg). The first four run
on the training environment's native-MuJoCo physics with the fall check only. The envelope
conditions, motions the hardware can make (judged in each third of the 19-30 kg range on survival
>= 90 % and the gait, on the training and the scenario model): ``arm_gen3_feasible`` (every arm
joint swinging at 0.5 rad, 0.2-0.39 Hz, through :mod:`husls_lib.feasible`: ramped in from the pose,
rate-limited to Gen3's speeds), ``reach_return`` (one arm to a task pose and back, min-jerk, held
1 s, filtered: pick-like) and ``push_lateral`` (a 60 N s pelvis push, +y or -y, 0.2 s at t = 1.5 s).
Stress tests outside the bar (``--conditions NAME`` runs them, nothing judges them): ``arm_corner``
(0.5 rad at 0.5-3 Hz: peak joint speeds 1.6-9.4 rad/s, beyond Gen3's 1.22-1.40 rad/s) and
``arm_corner_gen3`` (the Gen3-speed sines as commanded: started at a random phase they jump at
t = 0, which the servos chase at several times Gen3's speed).

Per condition, over completed episodes (no fall in 10 s): speed along the reference
direction vs the reference's, heading change, lateral drift, leg joint RMS error to the
reference; over all recorded steps, from the vertical ground-reaction forces (a foot is
loaded above 5 % of body weight): flight fraction (neither foot loaded), double-support
fraction, touchdowns per foot per second vs the reference's, the GRF phase-plane orientation
error on contact samples (thesis §3.4), and the mean of each weighted imitation reward term.
"""
from __future__ import annotations

import copy
import json
import dataclasses
from pathlib import Path

import mujoco
import numpy as np

from husls_lib import commands as CM
from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import reward as RW
from husls_lib import scenarios as S
from husls_lib import task as TK
from husls_lib import walking_bar as WB
from husls_lib import writes as W
from husls_lib.balance import MAX_GAIN, BalanceConfig
from husls_lib.balance import VARIANTS as BALANCER_VARIANTS
from husls_lib.balance import foot_wrenches
from husls_lib.fast import pick
from husls_lib.native import imitation_site_ids, readings
from husls_lib.provenance import git_revision, machine, strict_json
from husls_lib.robot import build_robot, render_frames
from husls_lib.robot import sl_mass_arrays
from husls_lib.video import write_mp4

EVAL_NAME, VIDEO_NAME = "evaluation.json", "walk.mp4"
CORNER_BANDS_NAME = "corner_bands.json"  # evaluate --corner-bands
IMITATION_TERMS = RW.IMITATION_TERMS  # the reward table's imitation rows




# ------------------------------------------------------------------- env conditions --
def foot_grf(robot, qpos, qvel, ctrl, sl_mass=None) -> np.ndarray:
    """Vertical GRF (T, 2) N of each foot (left, right) at recorded states of ``robot``'s
    model: qpos (T, nq), qvel (T, nv), ctrl (T, nu) the targets held over the step that
    ended there, ``sl_mass`` kg (sl). NaN rows stay NaN. One ``mj_forward`` per sample."""
    model = robot.model
    if robot.has_sl and sl_mass is not None:  # a copy at the episode's SL mass
        model = copy.copy(robot.model)
        model.body_mass[:], model.body_inertia[:] = sl_mass_arrays(robot.sl_layout(), float(sl_mass))
    data = mujoco.MjData(model)
    out = np.full((len(qpos), 2), np.nan)
    for t in range(len(qpos)):
        if not (np.isfinite(qpos[t]).all() and np.isfinite(qvel[t]).all()):
            continue
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos[t], qvel[t], ctrl[t]
        mujoco.mj_forward(model, data)
        w = foot_wrenches(model, data, robot.idx)
        out[t] = np.einsum("fij,fj->fi", w["rot"], w["force"])[:, 2]
    return out


def run_env_episodes(policy, condition: str, cfg: WB.EvalConfig = WB.EvalConfig(),
                     batch: int = 25, progress: bool = False, physics: str = "training") -> dict:
    """``cfg.episodes`` episodes of ``policy`` (obs -> action) in an env condition, in jitted
    batches of ``batch`` episodes. Returns the arrays of :func:`husls_lib.walking_bar.episode_stats` and
    :func:`~husls_lib.walking_bar.gait_stats`: ``qpos`` (E, T+1, nq), ``alive`` (E, T+1), ``ref_qpos`` (E, T+1, 18),
    ``grf_z`` (E, T, 2) N after each step, ``terms`` (name -> (E, T)), ``sl_mass`` (E,)."""
    import jax
    import jax.numpy as jnp

    from husls_lib.env import EnvConfig, WalkEnv, make_batched_rollout

    cfg = cfg.validated()
    variant, pose, arms = WB.condition_spec(condition)
    if arms not in (None, "random", "corner", "corner_gen3", "gen3_feasible", "reach", "push"):
        raise ValueError(f"condition {condition!r} runs on the scenario runner, not the env")
    if physics not in WB.PHYSICS:
        raise ValueError(f"unknown physics {physics!r}; allowed: {list(WB.PHYSICS)}")
    if arms == "push" and cfg.push.window[1] + cfg.push.duration > cfg.duration:
        raise ValueError(f"the {condition} push (t = {cfg.push.window[1]:g} s + {cfg.push.duration:g} s) "
                         f"does not fit in episodes of {cfg.duration:g} s")
    backend, full = WB.PHYSICS[physics]
    env = WalkEnv(EnvConfig(variant=variant, pose=pose, backend=backend, full_contacts=full,
                            sl_mass_range=cfg.sl_mass_range if variant == "sl" else None,
                            arm_motion={"random": cfg.arm_motion, "corner": cfg.arm_corner,
                                        "corner_gen3": cfg.arm_corner_gen3, "gen3_feasible": cfg.arm_gen3_feasible,
                                        "reach": cfg.arm_reach}.get(arms),
                            push=cfg.push if arms == "push" else None,
                            start_perturbation=TK.START_PERTURBATION if cfg.trial_scheme == "distinct" else None))
    steps = int(round(cfg.duration / C.CONTROL_DT))
    run = make_batched_rollout(env, policy, steps)
    chunks = range(0, cfg.episodes, batch)
    if progress:
        from tqdm.auto import tqdm
        chunks = tqdm(chunks, desc=f"{condition}", unit=f"x{batch} ep", leave=False)
    parts = []
    for i0 in chunks:
        n = min(batch, cfg.episodes - i0)
        keys = jnp.stack([jax.random.PRNGKey(cfg.seed + i) for i in range(i0, i0 + batch)])
        r = run(keys)  # a full batch: one compile
        parts.append({"q0": r["qpos"][:n, 0], "qpos": r["qpos"][:n, 1:], "qvel": r["qvel"][:n, 1:],
                      "ctrl": r["ctrl"][:n], "alive": r["alive"][:n],
                      "terms": {k: r["terms"][k][:n] for k in IMITATION_TERMS},
                      "frame0": r["frame0"][:n], "sl_mass": r["sl_mass"][:n]})
    cat = lambda k: np.concatenate([p[k] for p in parts])  # noqa: E731
    qpos_steps, qvel, ctrl, alive_steps = cat("qpos"), cat("qvel"), cat("ctrl"), cat("alive")
    alive_steps = np.logical_and.accumulate(alive_steps, axis=1)
    frame0, sl_mass = cat("frame0"), cat("sl_mass")
    grf = np.stack([foot_grf(env.robot, qpos_steps[e], qvel[e], ctrl[e],
                             sl_mass[e] if variant == "sl" else None) for e in range(len(frame0))])
    qpos = np.concatenate([cat("q0")[:, None], qpos_steps], axis=1)
    alive = np.concatenate([np.ones((len(frame0), 1), bool), alive_steps], axis=1)
    ref = env.reference.qpos_at(frame0.astype(int)[:, None] + np.arange(steps + 1))
    return {"qpos": qpos, "alive": alive, "ref_qpos": ref, "qadr": np.r_[0:7, env.robot.idx.qpos_policy],
            "grf_z": grf, "gait_alive": alive_steps, "body_weight": _body_weight(env.robot, sl_mass),
            "terms": {k: np.concatenate([p["terms"][k] for p in parts]) for k in IMITATION_TERMS},
            "sl_mass": sl_mass, "frame0": frame0, "reference": env.reference, "variant": variant}


def _body_weight(robot, sl_mass) -> np.ndarray:
    """(E,) N: each episode's total weight (the SL system at its episode mass ``sl_mass`` (E,))."""
    if not robot.has_sl:
        return np.full(len(sl_mass), float(robot.model.body_mass.sum()) * C.GRAVITY)
    layout = robot.sl_layout()
    return np.array([float(sl_mass_arrays(layout, float(m))[0].sum()) * C.GRAVITY for m in sl_mass])


# -------------------------------------------------------------- balancer conditions --
def run_balancer_episodes(policy, condition: str, cfg: WB.EvalConfig = WB.EvalConfig(),
                          progress: bool = False) -> dict:
    """``cfg.episodes`` dynamic-balancing trials (scenario runner: balancer in the loop at
    the condition's gain factor x the default gain, ``cfg.balancer_sl_mass``), as the arrays
    of :func:`run_env_episodes` (the imitation terms recomputed from the recorded states)."""
    cfg = cfg.validated()
    _, _, factor = WB.condition_spec(condition)
    if not isinstance(factor, float):
        raise ValueError(f"condition {condition!r} is not a balancer condition")
    bal = dataclasses.replace(cfg.balancer(), gain=cfg.balancer_gain * factor)
    scfg = S.ScenarioConfig(duration=cfg.duration, seeds=tuple(range(cfg.seed, cfg.seed + cfg.episodes)),
                            sl_mass=cfg.balancer_sl_mass, balance=bal, trial_scheme=cfg.trial_scheme)
    built = S.setup("neutral_balanced", scfg)
    res = S.run_scenario("neutral_balanced", policy, scfg, progress=progress, built=built)
    task, robot = built[0], built[1]
    ref = task.reference
    T = res["qpos"].shape[1]
    frames = res["start_frame"][:, None] + 1 + np.arange(T)
    valid = np.asarray(res["valid"], bool)
    terms = {k: np.full(valid.shape, np.nan) for k in IMITATION_TERMS}
    for e in range(len(valid)):
        te = recorded_terms(task, robot.model, res["qpos"][e], res["qvel"][e], frames[e], valid[e])
        for k in IMITATION_TERMS:
            terms[k][e] = te[k]
    return {"balancer_gain": bal.gain, "qpos": res["qpos"], "alive": valid, "ref_qpos": ref.qpos_at(frames),
            "qadr": np.r_[0:7, robot.idx.qpos_policy], "grf_z": res["grf_z"], "gait_alive": valid,
            "body_weight": np.full(len(valid), float(res["body_weight"])), "terms": terms,
            "sl_mass": np.full(len(valid), cfg.balancer_sl_mass), "frame0": res["start_frame"],
            "reference": ref, "variant": "sl"}


def recorded_terms(task, model, qpos, qvel, frames, valid, reward=None) -> dict:
    """The weighted imitation terms (name -> (T,)) of recorded states qpos (T, nq), qvel
    (T, nv) at reference frames (T,) of ``task`` (:class:`husls_lib.task.WalkTask`), with the
    ``reward`` config (default: the training env's); NaN where not ``valid`` and at the first
    sample (its site velocity needs the previous one)."""
    reward = RW.RewardConfig() if reward is None else reward
    data = mujoco.MjData(model)
    ids = imitation_site_ids(model)
    out = {k: np.full(len(qpos), np.nan) for k in IMITATION_TERMS}
    prev = None
    for t in range(len(qpos)):
        if not valid[t]:
            break
        data.qpos[:], data.qvel[:] = qpos[t], qvel[t]
        mujoco.mj_kinematics(model, data)
        r = readings(model, data, ids)
        sim = task.features(r, prev if prev is not None else 0.0, np)
        if prev is not None:
            ref = task.ref_features(task.reference.frame(int(frames[t]), xp=np), np)
            terms = RW.reward_terms(sim, ref, 0.0, reward, np)
            for k in IMITATION_TERMS:
                out[k][t] = terms[k]
        prev = sim["site_pos"]
    return out


def run_episodes(policy, condition: str, cfg: WB.EvalConfig = WB.EvalConfig(), progress: bool = False,
                 physics: str = "training") -> dict:
    """Run one condition (env or balancer) of the bar; see :func:`run_env_episodes`."""
    arms = WB.condition_spec(condition)[2]
    if isinstance(arms, float):
        return run_balancer_episodes(policy, condition, cfg, progress)
    return run_env_episodes(policy, condition, cfg, progress=progress, physics=physics)


def write_video(run: dict, variant: str, path, seconds: float = 6.0, episode: int = 0) -> Path:
    """A side-view mp4 of one episode (full visual model; 25 fps)."""
    robot = build_robot(variant)
    n = min(int(round(seconds / C.CONTROL_DT)) + 1, run["qpos"].shape[1])
    alive = run["alive"][episode, :n]
    frames = render_frames(robot, run["qpos"][episode, :n][alive][::2], view="side")
    return write_mp4(path, frames, fps=int(round(1 / (2 * C.CONTROL_DT))))


def evaluate(policy_dir, cfg: WB.EvalConfig = WB.EvalConfig(), video: bool = True,
             progress: bool = True, out=None, conditions: list | None = None) -> dict:
    """Evaluate a policy folder on its conditions; writes ``evaluation.json`` (+ ``walk.mp4``)
    into ``out`` (default ``runs/eval/<policy name>``; never a shipped folder: a full-size
    evaluation is published with ``python -m husls_lib.ship evaluation``)."""
    cfg = cfg.validated()
    policy_dir = Path(policy_dir)
    variant = PF.policy_variant(policy_dir)
    out = P.check_output(P.RUNS_DIR / "eval" / policy_dir.name if out is None else out)
    with W.folder_lock(out):
        return _evaluate(policy_dir, variant, cfg, video, progress, out, conditions)


def _evaluate(policy_dir: Path, variant: str, cfg: WB.EvalConfig, video: bool, progress: bool, out: Path,
              conditions) -> dict:
    """:func:`evaluate` once ``out`` is locked."""
    command = eval_command(policy_dir, cfg, out, conditions, video)
    conditions = conditions or WB.conditions_for(variant, cfg)
    for cond in conditions:
        if WB.condition_spec(cond)[0] != variant:
            raise ValueError(f"condition {cond!r} needs a {WB.condition_spec(cond)[0]!r} policy; "
                             f"{policy_dir} is {variant!r}")
    ckpt, _ = PF.listed_checkpoint(policy_dir)
    policy = PF.load_policy(policy_dir)
    rows, first = bar_rows(policy, conditions, cfg, progress, desc=f"evaluating {policy_dir.name}")
    cross = []
    for cond in [c for c in conditions if WB.condition_spec(c)[2] is None]:
        for phys in cfg.cross_physics:
            run = run_env_episodes(policy, cond, cfg, progress=progress, physics=phys)
            row = WB.summarize(WB.episode_stats(run), cond, cfg, WB.gait_stats(run, cfg.contact_threshold))
            cross.append(dict(row, physics=phys))
    result = {"policy": P.repo_relative(policy_dir), "variant": variant,
              "checkpoint_sha256": PF.checkpoint_digest(ckpt),
              "config": dataclasses.asdict(cfg), "conditions": rows, "cross_physics": cross,
              "meets_bar": all(r["meets_bar"] for r in rows), **WB.bar_parts(rows),
              "git_revision": git_revision(), "machine": machine(),
              "command": command}
    W.write_json(out / EVAL_NAME, strict_json(result))
    result["out"] = str(out)
    if video:
        try:
            write_video(first, variant, out / VIDEO_NAME)
        except (RuntimeError, OSError) as err:
            print(f"no video written ({err}); the evaluation is in {out / EVAL_NAME}")
    return result


def bar_rows(policy, conditions: list, cfg: WB.EvalConfig, progress: bool = False, desc: str = "evaluating",
             episodes: dict | None = None) -> tuple:
    """Run ``conditions`` with ``policy`` (obs -> action), ``cfg.episodes`` each or ``episodes[condition]``;
    returns (one :func:`husls_lib.walking_bar.summarize` row per condition, each with its ``physics``; the
    first condition's raw run, for the video)."""
    base, episodes = cfg, dict(episodes or {})
    rows, first = [], None
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(conditions, desc=f"{desc} ({cfg.episodes} x {cfg.duration:g} s)", unit="condition")
    for cond in (bar if bar is not None else conditions):
        if bar is not None:
            bar.set_postfix_str(cond)
        cfg = dataclasses.replace(base, episodes=episodes[cond]) if cond in episodes else base
        for physics in (cfg.envelope_physics if cond in WB.ENVELOPE else (None,)):
            run = run_episodes(policy, cond, cfg, progress=progress, physics=physics or "training")
            first = run if first is None else first
            stats = WB.episode_stats(run)
            bins = WB.mass_bin_rows(run, stats, cfg) if cond in WB.ENVELOPE else None
            row = WB.summarize(stats, cond, cfg, WB.gait_stats(run, cfg.contact_threshold), bins)
            if "balancer_gain" in run:
                row["balancer_gain"] = run["balancer_gain"]
            rows.append(dict(row, physics=physics or ("full_contact" if isinstance(WB.condition_spec(cond)[2], float)
                                                      else "training")))
    if bar is not None:
        bar.close()
    return rows, first


def corner_demand(band, amplitude: float = WB.CORNER_AMPLITUDE, draws: int = 50, seed: int = 0,
                  duration: float = 5.0, sl_mass: float = 25.0, pose: str = "neutral", dt: float = 0.01) -> dict:
    """What the arm corner asks of the arms, with no policy: inverse dynamics (``mj_inverse``) of
    the commanded motion q = q_pose + a sin(2 pi f t + phi) on every SL joint (f ~ U(``band``) Hz,
    phi ~ U(0, 2 pi), ``draws`` draws from ``seed``, ``duration`` s sampled every ``dt`` s) with the
    trunk held still at ``sl_mass`` kg. Per draw: the peak |tau| of any SL joint over its Gen3
    torque limit (the model's actuator forcerange: 32 / 13 N m), and the peak horizontal force (N)
    that the arms' motion puts on the trunk. Returns ``{"torque_over_gen3": [p10, median, p90],
    "trunk_force_n": [p10, median, p90]}`` over the draws. The servos lag a fast target, so in
    simulation the arms move (and push) less than this at the band's high end."""
    lo, hi = band
    CU.ArmMotionConfig(max_amplitude=amplitude, freq_range=(lo, hi)).validated()
    if int(draws) != draws or draws < 1 or not (duration > 0 and 0 < dt <= duration):
        raise ValueError(f"draws {draws!r} (integer >= 1), duration {duration!r} s and dt {dt!r} s (0 < dt <= duration)")
    robot = build_robot("sl", sl_mass=sl_mass)
    m, idx = robot.model, robot.idx
    q0 = robot.stand_qpos(pose)
    limit = np.abs(m.actuator_forcerange[idx.ctrl_arm, 1])  # N m, Gen3 joints 1-7 of each arm
    if not np.all(limit > 0):
        raise ValueError("the SL actuators carry no torque limit (forcerange) in this model")
    d, rng = mujoco.MjData(m), np.random.default_rng(seed)
    t = np.arange(0.0, duration, dt)
    ratio, force = [], []
    for _ in range(int(draws)):
        f = rng.uniform(lo, hi, len(idx.qvel_arm))  # Hz
        phi = rng.uniform(0, 2 * np.pi, len(idx.qvel_arm))
        w = 2 * np.pi * f  # rad/s
        tau_peak, f_peak = np.zeros(len(idx.qvel_arm)), 0.0
        for tk in t:
            offset = CU.arm_offset(amplitude, f, phi, tk)  # the motion the env commands, and its derivatives
            d.qpos[:], d.qvel[:], d.qacc[:] = q0, 0.0, 0.0
            d.qpos[idx.qpos_arm] = q0[idx.qpos_arm] + offset
            d.qvel[idx.qvel_arm] = CU.arm_offset(amplitude * w, f, phi + np.pi / 2, tk)
            d.qacc[idx.qvel_arm] = -w ** 2 * offset
            mujoco.mj_inverse(m, d)  # qfrc_inverse: the generalised forces that make this motion
            tau_peak = np.maximum(tau_peak, np.abs(d.qfrc_inverse[idx.qvel_arm]))
            f_peak = max(f_peak, float(np.hypot(*d.qfrc_inverse[:2])))  # free joint x, y: world-frame force
        ratio.append(float(np.max(tau_peak / limit)))
        force.append(f_peak)
    q = lambda v: [float(x) for x in np.percentile(v, [10, 50, 90])]  # noqa: E731
    return {"torque_over_gen3": q(ratio), "trunk_force_n": q(force)}


def corner_bands(policy_dir, bands, cfg: WB.EvalConfig = WB.EvalConfig(), progress: bool = True, out=None,
                 command: str | None = None) -> list[dict]:
    """The arm corner (every SL joint at ``cfg.arm_corner.max_amplitude`` rad) per frequency band:
    one row per (low, high) Hz band with its peak joint speed range (rad/s; 2 pi f a), that over
    Gen3's slowest limit, the torque and trunk force the motion asks for (:func:`corner_demand`, at
    the middle of ``cfg.sl_mass_range``), and episodes completed. Writes ``corner_bands.json`` into ``out``
    (default ``runs/eval/<policy name>``)."""
    cfg = cfg.validated()
    policy_dir = Path(policy_dir)
    out = P.check_output(P.RUNS_DIR / "eval" / policy_dir.name if out is None else out)
    policy = PF.load_policy(policy_dir)
    amp, rows = cfg.arm_corner.max_amplitude, []
    for lo, hi in bands:
        band_cfg = dataclasses.replace(cfg, arm_corner=dataclasses.replace(cfg.arm_corner, freq_range=(lo, hi)))
        row, _ = bar_rows(policy, ["arm_corner"], band_cfg, progress, desc=f"corner {lo:g}-{hi:g} Hz")
        speed = [2 * np.pi * f * amp for f in (lo, hi)]
        rows.append({"band_hz": [lo, hi], "peak_speed_rad_s": speed,
                     "over_gen3": [v / min(C.GEN3_SPEED_LIMITS) for v in speed],
                     **corner_demand((lo, hi), amp, seed=cfg.seed, sl_mass=float(np.mean(cfg.sl_mass_range))),
                     "completed": row[0]["completed"], "episodes": row[0]["episodes"]})
    with W.folder_lock(out):
        W.write_json(out / CORNER_BANDS_NAME, {
            "policy": P.repo_relative(policy_dir),
            "checkpoint_sha256": PF.checkpoint_digest(PF.listed_checkpoint(policy_dir)[0]),
            "amplitude_rad": amp, "duration_s": cfg.duration,
            "seed": cfg.seed, "rows": rows, "command": command, "git_revision": git_revision()})
    return rows


def format_corner_bands(rows: list[dict]) -> str:
    """:func:`corner_bands` rows as a text table."""
    lines = ["band (Hz)   peak speed (rad/s)  x Gen3    torque x Gen3  trunk force (N)  completed", "-" * 82]
    for r in rows:
        (lo, hi), (v0, v1), (g0, g1) = r["band_hz"], r["peak_speed_rad_s"], r["over_gen3"]
        lines.append(f"{lo:4g}-{hi:<5g}  {v0:5.2f}-{v1:<5.2f}        {g0:3.1f}-{g1:<4.1f}  "
                     f"{r['torque_over_gen3'][1]:8.1f}       {r['trunk_force_n'][1]:9.0f}      "
                     f"{r['completed']:>3}/{r['episodes']}")
    return "\n".join(lines)


def check_bar(policy_dir, cfg: WB.EvalConfig, progress: bool = False, conditions=None,
              episodes: dict | None = None) -> dict:
    """The walking bar of ``policy_dir`` (its newest listed checkpoint) on every condition of its
    variant (or the subset ``conditions``; ``episodes[condition]`` episodes instead of ``cfg.episodes``),
    bar physics only (no cross-physics rows, no files written): ``{"meets_bar": bool, "failing":
    [condition, ...], "rows": [...]}``. Training's ``--bar-every`` check calls it."""
    cfg = cfg.validated()
    variant = PF.policy_variant(policy_dir)
    names = WB.bar_condition_names(variant, conditions, cfg)
    rows, _ = bar_rows(PF.load_policy(policy_dir), names, cfg, progress,
                       desc=f"bar check {Path(policy_dir).name}", episodes=episodes)
    failing = [r["condition"] for r in rows if not r["meets_bar"]]
    return {"meets_bar": not failing, "failing": failing, "rows": rows}


@dataclasses.dataclass(frozen=True)
class EvaluateCommand:
    """Everything ``python -m husls_lib.evaluate`` takes (the CLI and the repeat line derive from it)."""
    policy: str = CM.option(None, "policy folder (data/policies/<name>)", path=True, always=True, required=True)
    episodes: int = CM.option(pick(100, 8), "episodes per condition", low=1, high=1000)
    duration: float = CM.option(pick(10.0, 2.0), "s per episode")
    out: str | None = CM.option(None, "folder for evaluation.json and walk.mp4 (default runs/eval/<policy name>; "
                                "publish a full one with `python -m husls_lib.ship evaluation`)", path=True)
    conditions: tuple | None = CM.option(None, f"subset of the policy's conditions ({', '.join(WB.CONDITIONS)} "
                                         "or balancer_<k>x)")
    no_video: bool = CM.option(False, "write no walk.mp4")
    no_cross_physics: bool = CM.option(False, "skip the MJX / full-contact rows (reported beside the bar)")
    balancer: str = CM.option("thesis", "balancer variant of the balancer conditions",
                              choices=list(BALANCER_VARIANTS))
    balancer_gain: float = CM.option(BalanceConfig().gain, "its gain g at 1x (the conditions balancer / "
                                     "balancer_4x use 1x / 4x)", low=0.0, high=MAX_GAIN)
    seed: int = CM.option(0, "base episode seed (episode i uses seed + i; the bar's are 0-99, only those are shipped)",
                          low=0)
    trial_scheme: str = CM.option("distinct", "how an episode makes its start state: distinct (no two episodes "
                                  "alike, task.START_PERTURBATION) or draw (the evaluations shipped before "
                                  "2026-12-24)", choices=list(TK.TRIAL_SCHEMES), always=True)
    corner_bands: tuple | None = CM.option(None, "LOW:HIGH Hz bands: the arm corner's survival per frequency band "
                                           "(corner_bands.json), instead of the conditions", metavar="LOW:HIGH")

    def eval_config(self) -> WB.EvalConfig:
        return WB.EvalConfig(episodes=self.episodes, duration=self.duration, balancer_variant=self.balancer,
                             balancer_gain=self.balancer_gain, seed=self.seed, trial_scheme=self.trial_scheme,
                             cross_physics=() if self.no_cross_physics else WB.EvalConfig().cross_physics).validated()

    def bands(self) -> list[tuple[float, float]]:
        """``corner_bands`` as (low, high) Hz pairs; ``ValueError`` naming a malformed one."""
        out = []
        for item in self.corner_bands or ():
            lo, sep, hi = str(item).partition(":")
            try:
                band = (float(lo), float(hi))
            except ValueError:
                band = None
            if not sep or band is None:
                raise ValueError(f"corner band {item!r} must read LOW:HIGH in Hz, e.g. 0.5:1")
            CU.ArmMotionConfig(max_amplitude=WB.CORNER_AMPLITUDE, freq_range=band).validated()
            out.append(band)
        return out

    def out_dir(self) -> Path:
        return Path(self.out) if self.out is not None else P.RUNS_DIR / "eval" / Path(self.policy).name

    def validated(self) -> "EvaluateCommand":
        """``ValueError``/``FileNotFoundError`` naming the bad value; nothing runs."""
        if self.policy is None or not Path(self.policy).is_dir():
            raise FileNotFoundError(f"policy {str(self.policy)!r} is not a folder")
        CM.check_bounds(self)
        self.eval_config()
        for c in self.conditions or ():
            WB.condition_spec(c)
        if self.corner_bands is not None:
            if self.conditions:
                raise ValueError("corner_bands runs the arm corner only; drop --conditions")
            if PF.policy_variant(self.policy) != "sl":
                raise ValueError(f"corner_bands needs an sl policy; {self.policy} is a baseline one")
            self.bands()
        P.check_output(self.out_dir())
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.evaluate", self)


def eval_command(policy_dir, cfg: WB.EvalConfig, out, conditions=None, video: bool = True) -> str:
    """The ``python -m husls_lib.evaluate`` line that repeats an evaluation (defaults left out)."""
    return EvaluateCommand(policy=str(policy_dir), episodes=cfg.episodes, duration=cfg.duration, out=str(out),
                           conditions=tuple(conditions) if conditions else None, no_video=not video,
                           no_cross_physics=not cfg.cross_physics, balancer=cfg.balancer_variant,
                           balancer_gain=cfg.balancer_gain, seed=cfg.seed, trial_scheme=cfg.trial_scheme).command()


def main() -> None:
    """The command line: ``python -m husls_lib.evaluate --help``."""
    CM.run_cli("python -m husls_lib.evaluate", EvaluateCommand, run_command, CM.summary(__doc__))


def run_command(cmd: EvaluateCommand) -> dict:
    """Run an :class:`EvaluateCommand`: evaluate, print the table, return the result."""
    cmd = cmd.validated()
    cfg = cmd.eval_config()
    if cmd.corner_bands is not None:
        rows = corner_bands(cmd.policy, cmd.bands(), cfg, out=cmd.out_dir(), command=cmd.command())
        print(format_corner_bands(rows))
        return {"corner_bands": rows}
    result = evaluate(cmd.policy, cfg, video=not cmd.no_video, out=cmd.out_dir(),
                      conditions=list(cmd.conditions) if cmd.conditions else None)
    print(WB.format_table(result["conditions"], cfg))
    if result["cross_physics"]:
        print("\nother physics (reported, not part of the bar):")
        print(WB.format_table(result["cross_physics"], cfg).rsplit("\n", 1)[0])
    parts = ("" if result["meets_envelope"] is None else
             f" (walking conditions: {'pass' if result['meets_walking_bar'] else 'fail'}; envelope "
             f"{', '.join(WB.ENVELOPE)}: {'pass' if result['meets_envelope'] else 'fail'})")
    print(("meets the bar" if result["meets_bar"] else "does NOT meet the bar") + parts + f" -> {result['out']}")
    return result


if __name__ == "__main__":
    main()


def check_evaluation(result: dict, path) -> None:
    """``ValueError`` naming ``path`` unless ``result`` is a full-size evaluation of distinct
    episodes with every condition of its variant and every cross-physics row of its config."""
    try:
        cfg = WB.EvalConfig(**{k: v for k, v in result["config"].items()  # nested configs keep defaults
                               if k in {f.name for f in dataclasses.fields(WB.EvalConfig)}
                               and not isinstance(v, dict)})
        variant = result["variant"]
        have = [r["condition"] for r in result["conditions"]]
        cross = {(r["condition"], r["physics"]) for r in result["cross_physics"]}
    except (KeyError, TypeError) as err:
        raise ValueError(f"{path} is not an evaluation file (missing {err})") from None
    if not cfg.full_size:
        raise ValueError(f"{path}: {cfg.episodes} episodes of {cfg.duration:g} s is a quick look; "
                         "the shipped evaluation has 100 of 10 s")
    if result["config"].get("trial_scheme", "draw") != "distinct":  # files without the field predate it
        raise ValueError(f"{path}: episodes of the draw scheme repeat one another (100 episodes, 40 start frames); "
                         "a shipped evaluation runs --trial-scheme distinct")
    want = WB.conditions_for(variant, cfg)
    if set(want) - set(have) or set(have) - set(want) - set(WB.STRESS):  # stress tests may ride along
        raise ValueError(f"{path}: conditions {have}, a shipped evaluation has {want} (and optionally the stress "
                         f"tests {list(WB.STRESS)})")
    held = [c for c in want if WB.condition_spec(c)[2] is None]
    missing = [(c, p) for c in held for p in WB.EvalConfig().cross_physics if (c, p) not in cross]
    if missing:
        raise ValueError(f"{path}: cross-physics rows missing: {missing}")


def evaluation_publication(eval_dir, policy_dir, name: str | None = None) -> W.Publication:
    """``ship evaluation``: ``evaluation.json`` (+ ``walk.mp4``, + ``corner_bands.json`` of ``evaluate
    --corner-bands``) of a complete evaluation (:func:`check_evaluation`) -> the shipped policy folder
    whose checkpoint it evaluated. ``name``: another file name for the JSON (e.g. an extra gain)."""
    eval_dir, policy_dir = W.finished_source(eval_dir, "evaluation folder"), Path(policy_dir)
    if not P.is_shipped(policy_dir) or not (policy_dir / PF.META_NAME).is_file():
        raise ValueError(f"{policy_dir} is not a shipped policy folder (data/policies/<name>)")
    result = W.read_json(eval_dir / EVAL_NAME)
    check_evaluation(result, eval_dir / EVAL_NAME)
    _, step = PF.listed_checkpoint(policy_dir)
    want = W.read_json(policy_dir / PF.META_NAME)["checkpoint_sha256"][str(step)]
    for f in (EVAL_NAME, CORNER_BANDS_NAME):
        if (eval_dir / f).is_file() and W.read_json(eval_dir / f).get("checkpoint_sha256") != want:
            raise ValueError(f"{eval_dir / f} ran another checkpoint than the {want!r} {policy_dir} ships: "
                             "evaluate the shipped policy")
    result.update(shipped_from=P.repo_relative(eval_dir), policy=P.repo_relative(policy_dir))
    files = {name or EVAL_NAME: json.dumps(result, indent=1, allow_nan=False).encode()}
    for extra in (VIDEO_NAME, CORNER_BANDS_NAME):
        if name is None and (eval_dir / extra).is_file():
            files[extra] = eval_dir / extra
    return W.Publication(policy_dir, files)
