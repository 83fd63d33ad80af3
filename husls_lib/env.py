"""The imitation-learning environment (thesis Fig. imitation_loop) for brax PPO.

:class:`WalkEnv` implements brax's ``Env`` interface (``reset``/``step`` on a ``State``)
with MJX physics. The policy controls H1's 10 leg joints and the torso through the
model's position servos: ``target = q_ref(t+1) + action_scale * action`` (reference plus
residual; gains are H1's, see README). In the ``sl`` variant the 14 arm servos hold the
episode's curriculum pose; the SL mass and pose are per-environment task parameters
T_i = (m_i, p_i) sampled at every reset from the curriculum, so a stage change never
re-compiles anything.

Episodes start at a random phase of the reference (Reference State Initialisation), last
10 s (500 control steps), and end early on a fall: pelvis below ``fall_height`` or torso
tilt above ``fall_tilt`` — optionally also on a root deviation from the reference path
larger than ``max_root_deviation`` (DeepMimic-style).

Physics is one option (``EnvConfig.backend``, see :mod:`husls_lib.physics`): ``"native"``
(MuJoCo on all CPU cores through ``jax.pure_callback``; the CPU default) or ``"mjx"`` (the
GPU path). Observation, reward and termination read the backends' plain *readings*
(qpos, qvel, imitation-site positions and orientations), never MJX internals, so both
backends — and the native scenario runner — share them.

Observation blocks (baseline 59, sl 88 values):

====================  ====  ==========================================================
block                 size  content
====================  ====  ==========================================================
pelvis height            1  m
gravity in pelvis        3  unit vector, pelvis frame
pelvis lin. velocity     3  m/s, pelvis frame
pelvis ang. velocity     3  rad/s, pelvis frame
joint angles            11  rad, legs + torso
joint velocities        11  rad/s
reference error         11  rad, q_ref(t+1) - q
root reference error     3  m, m, rad: reference root minus root, x/y in the root's heading
                            frame, and the heading (yaw) difference, wrapped
phase                    2  sin, cos of the gait-cycle phase
last action             11  policy output of the previous step
SL arm angles           14  rad (sl only)
SL arm velocities       14  rad/s (sl only)
SL mass                  1  kg / 30 (sl only)
====================  ====  ==========================================================
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

import husls_lib

husls_lib.quiet_mjx_import()  # before brax, which imports MJX
from brax.envs.base import Env, State, Wrapper  # noqa: E402

from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import physics as PH
from husls_lib import quat as Q
from husls_lib import reward as RW
from husls_lib.reference import SITE_KEYS, Reference, load_default, relative_site_features
from husls_lib.robot import build_robot, check_sl_mass


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Environment settings. Units: s, m, rad, kg."""

    variant: str = "sl"                  # "baseline" (H1 alone) or "sl" (H1 + SLs)
    reference_path: str | None = None    # .npz Reference; None = shipped data/reference cycle
    episode_length: int = 500            # control steps per episode (10 s at 50 Hz)
    action_scale: float = 0.3            # rad per unit action (residual on the reference)
    fall_height: float = 0.6             # m, pelvis height below which the robot has fallen
    fall_tilt: float = 0.8               # rad, pelvis tilt from vertical counted as a fall
    max_root_deviation: float | None = None  # m, end episode if root xy strays this far (None: off)
    max_site_deviation: float | None = None  # m, end episode if the mean relative-site position
                                             # error exceeds this (DeepMimic-style; None: off)
    arm_motion: CU.ArmMotionConfig | None = None  # smooth random SL arm motion (sl only; None: static)
    sl_mass: float = C.SL_BARE_MASS      # kg, fixed task mass when curriculum is None
    pose: str = "neutral"                # fixed task pose when curriculum is None
    sl_mass_range: tuple | None = None   # kg, (low, high): uniform task mass per episode instead
                                         # of sl_mass when curriculum is None (evaluation)
    curriculum: CU.CurriculumConfig | None = None  # per-episode task sampling (sl only)
    num_envs: int = 1                    # parallel training envs (global steps = per-env steps x this)
    start_step: int = 0                  # global env steps already trained (resume)
    reward: RW.RewardConfig = RW.RewardConfig()
    backend: str = "native"              # physics: "native" (CPU cores) or "mjx" (GPU path)
    full_contacts: bool = False          # True: the scenario model (all robot-floor contacts, 50
                                         # solver iterations) instead of the training model (native only)
    nthread: int | None = None           # native backend threads (None: all CPU cores)

    def validated(self) -> "EnvConfig":
        if self.variant not in C.VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; allowed: {list(C.VARIANTS)}")
        if self.curriculum is not None and self.variant != "sl":
            raise ValueError("a curriculum needs variant 'sl' (the baseline has no SLs)")
        if self.pose not in CU.POSE_NAMES:
            raise ValueError(f"unknown pose {self.pose!r}; allowed: {list(CU.POSE_NAMES)}")
        check_sl_mass(self.sl_mass)
        PH.check_backend(self.backend)
        self.reward.validated()
        if self.full_contacts and self.backend != "native":
            raise ValueError("full_contacts needs the native backend (MJX runs the training model)")
        if self.episode_length < 1 or self.num_envs < 1:
            raise ValueError("episode_length and num_envs must be >= 1")
        if self.curriculum is not None:
            self.curriculum.validated()
        for name in ("max_root_deviation", "max_site_deviation"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} {v!r} m must be a finite number > 0 (or None: off)")
        if self.arm_motion is not None:
            if self.variant != "sl":
                raise ValueError("arm_motion needs variant 'sl' (the baseline has no SLs)")
            self.arm_motion.validated()
        if self.sl_mass_range is not None:
            lo, hi = self.sl_mass_range
            if self.variant != "sl" or self.curriculum is not None:
                raise ValueError("sl_mass_range needs variant 'sl' and no curriculum")
            if not 0 <= lo <= hi <= C.SL_MASS_MAX:
                raise ValueError(f"sl_mass_range ({lo}, {hi}) kg outside 0..{C.SL_MASS_MAX}")
        return self


def static_index(ids: np.ndarray):
    """``slice(first, last + 1)`` for contiguous indices ``ids`` (int array), else ``ids``:
    in JAX a slice lowers to slicing ops, an index array to gathers/scatters."""
    ids = np.asarray(ids)
    if ids.ndim == 1 and len(ids) > 0 and (np.diff(ids) == 1).all():
        return slice(int(ids[0]), int(ids[-1]) + 1)
    return ids


def imitation_site_ids(model) -> np.ndarray:
    """(n,) int: ids of the imitation sites in ``SITE_KEYS`` order (looked up by name once)."""
    return np.asarray([model.site(C.SITE_PREFIX + k).id for k in SITE_KEYS])


def readings(model, data, site_ids=None) -> dict:
    """Readings of a native ``mujoco.MjData`` after ``mj_forward``/``mj_step`` (copies):
    qpos (nq,), qvel (nv,), imitation-site world positions (n, 3) and orientations (n, 4),
    sites in ``SITE_KEYS`` order — what both training backends return.

    ``site_ids``: from :func:`imitation_site_ids` (pass it in loops; looked up if None).
    Our imitation sites have no rotation of their own, so a site's orientation is its body's.
    """
    ids = imitation_site_ids(model) if site_ids is None else site_ids
    return {"qpos": data.qpos.copy(), "qvel": data.qvel.copy(), "site_xpos": data.site_xpos[ids].copy(),
            "site_xquat": data.xquat[model.site_bodyid[ids]].copy()}


class WalkEnv(Env):
    """H1 (+ SLs) imitation walking (native MuJoCo or MJX physics); see the module docstring."""

    def __init__(self, config: EnvConfig = EnvConfig(), reference: Reference | None = None):
        self.config = config.validated()
        native = config.backend == "native"
        self.robot = build_robot(config.variant, training=not config.full_contacts, site_sensors=native,
                                 pose=config.pose if config.variant == "sl" else "neutral")
        self.reference = reference or (Reference.load(config.reference_path)
                                       if config.reference_path else load_default())
        if not self.reference.loop:
            raise ValueError("the environment needs a looping reference (one gait cycle)")
        idx = self.robot.idx
        self._substeps = int(round(C.CONTROL_DT / self.robot.model.opt.timestep))
        site_ids = imitation_site_ids(self.robot.model)  # numpy: static indices
        self.physics = (PH.NativePhysics(self.robot, self._substeps, config.nthread) if native
                        else PH.MjxPhysics(self.robot, self._substeps, site_ids))
        self._ref_site = SITE_KEYS.index("torso")
        self._qadr = np.r_[0:7, idx.qpos_policy]
        self._vadr = np.r_[0:6, idx.qvel_policy]
        # the same index groups as slices where contiguous (fewer, cheaper XLA ops)
        self._ix = {k: static_index(v) for k, v in (
            ("q", self._qadr), ("v", self._vadr), ("jq", self._qadr[7:]), ("jv", self._vadr[6:]),
            ("q_arm", idx.qpos_arm), ("v_arm", idx.qvel_arm), ("c_policy", idx.ctrl_policy),
            ("c_arm", idx.ctrl_arm))}
        self._stand = jnp.asarray(self.robot.stand_qpos())
        self._has_sl = config.variant == "sl"
        self._poses = jnp.asarray(CU.pose_table())

    # ------------------------------------------------------------------ brax API --
    @property
    def observation_size(self) -> int:
        return 59 + (29 if self._has_sl else 0)

    @property
    def action_size(self) -> int:
        return len(C.H1_POLICY_JOINTS)

    @property
    def backend(self) -> str:
        return self.config.backend

    def ref_frame(self, i):
        """Reference features at frame ``i`` (looping, root shifted one stride per cycle)."""
        return self.reference.frame(i, xp=jnp)

    def reset(self, rng: jax.Array) -> State:
        return self.reset_with(rng, jnp.zeros((), jnp.float32))

    def reset_with(self, rng: jax.Array, global_steps) -> State:
        """Reset with the per-env step counter ``global_steps`` (drives the curriculum)."""
        data, r, info = self.start(rng, global_steps)
        zero = jnp.zeros(())
        metrics = {k: zero for k in RW.TERMS}
        metrics.update(fell=zero, sl_mass=info["sl_mass"], stage=info["stage"], nonfinite=zero)
        return State(data, self.observe(r, info), zero, zero, metrics, info)

    def start(self, rng: jax.Array, global_steps) -> tuple:
        """A new episode's (pipeline state, readings {qpos, qvel}, info), without its
        observation (:meth:`observe`); :meth:`reset_with` is this plus the observation."""
        rng, k_phase, k_task = jax.random.split(rng, 3)
        frame0 = jax.random.randint(k_phase, (), 0, self.reference.n_frames)  # RSI
        info = {"rng": rng, "frame0": frame0, "t": jnp.zeros((), jnp.int32),
                "global_steps": jnp.asarray(global_steps, jnp.float32),
                "last_action": jnp.zeros(self.action_size)}
        info.update(self._task(k_task, info["global_steps"]))
        if self.config.arm_motion is not None:
            info.update(CU.sample_arm_motion(self.config.arm_motion, info["stage"],
                                             jax.random.fold_in(k_task, 1), len(C.SL_ARM_JOINTS)))
        ref = self.ref_frame(frame0)
        ix = self._ix
        qpos = self._stand.at[ix["q"]].set(ref["qpos"])
        if self._has_sl:
            qpos = qpos.at[ix["q_arm"]].set(self._poses[info["pose"]])
        qvel = jnp.zeros(self.robot.model.nv).at[ix["v"]].set(ref["qvel"])
        # The start state *is* the reference frame (H1 joints and root), so its relative site
        # features are the reference's (tests/test_env.py checks this against FK).
        info["prev_site_pos"] = ref["site_pos"] - ref["site_vel"] * C.CONTROL_DT
        return self.physics.init(qpos, qvel), {"qpos": qpos, "qvel": qvel}, info

    def step(self, state: State, action: jax.Array) -> State:
        nstate, r = self.advance(state, action)
        # A non-finite state (rare: a violent fall within one control step) ends the episode
        # with zeroed observation, reward and terms, and is counted in the metrics.
        obs = jnp.where(nstate.metrics["nonfinite"] > 0, 0.0, self.observe(r, nstate.info))
        return nstate.replace(obs=obs)

    def advance(self, state: State, action: jax.Array) -> tuple:
        """One control step without the new observation: (state with the *old* ``obs``,
        readings); :meth:`step` is this plus :meth:`observe`. The training wrapper observes
        once, after its auto-reset, instead of observing both the step and the reset."""
        cfg = self.config
        info = dict(state.info)
        t = info["t"] + 1
        ref = self.ref_frame(info["frame0"] + t)
        ctrl = self.control(ref["qpos"][7:], info, action)
        data, r = self.physics.step(state.pipeline_state, ctrl, info["sl_mass"])
        sim, ref_f = self.features(r, info["prev_site_pos"]), self.ref_features(ref)
        fell = self.fallen(r, ref, sim=sim, ref_features=ref_f)
        terms = RW.reward_terms(sim, ref_f, fell, cfg.reward, jnp)
        info.update(t=t, last_action=action, prev_site_pos=sim["site_pos"],
                    global_steps=info["global_steps"] + 1.0)
        # finite readings, action and reward <=> a finite observation and reward
        bad = ~(jnp.isfinite(r["qpos"]).all() & jnp.isfinite(r["qvel"]).all()
                & jnp.isfinite(action).all() & jnp.isfinite(RW.total(terms)))
        terms = {k: jnp.where(bad, 0.0, v) for k, v in terms.items()}
        done = jnp.maximum(fell, bad.astype(jnp.float32))
        metrics = dict(terms, fell=fell, sl_mass=info["sl_mass"], stage=info["stage"],
                       nonfinite=bad.astype(jnp.float32))
        return state.replace(pipeline_state=data, reward=RW.total(terms), done=done,
                             metrics=metrics, info=info), r

    def observe(self, r: dict, info: dict) -> jax.Array:
        """The observation of readings ``r`` (qpos, qvel) with ``info`` (frame0, t,
        last_action, sl_mass): :func:`observation` at frame ``frame0 + t``."""
        return observation(self, r, info["frame0"] + info["t"], info["last_action"],
                           info["sl_mass"], jnp)

    # ----------------------------------------------------------------- pieces --
    def features(self, r: dict, prev_site_pos, xp=jnp) -> dict:
        """Imitation features of the simulated state (what the reward compares)."""
        site_pos, site_quat = relative_site_features(r["site_xpos"], r["site_xquat"],
                                                     self._ref_site, xp)
        return {"joint_pos": r["qpos"][self._ix["jq"]], "joint_vel": r["qvel"][self._ix["jv"]],
                "site_pos": site_pos, "site_quat": site_quat,
                "site_vel": (site_pos - prev_site_pos) / C.CONTROL_DT,
                "root_yaw": Q.to_euler_xyz(r["qpos"][3:7], xp)[2], "root_vel": r["qvel"][0:2]}

    @staticmethod
    def ref_features(ref: dict, xp=jnp) -> dict:
        """The same features of a reference frame (``Reference.frame`` output)."""
        return {"joint_pos": ref["qpos"][7:], "joint_vel": ref["qvel"][6:], "site_pos": ref["site_pos"],
                "site_quat": ref["site_quat"], "site_vel": ref["site_vel"],
                "root_yaw": Q.to_euler_xyz(ref["qpos"][3:7], xp)[2], "root_vel": ref["qvel"][0:2]}

    def fallen(self, r: dict, ref: dict, xp=jnp, sim: dict | None = None,
               ref_features: dict | None = None):
        """1.0 if the robot has fallen (height, tilt; optional root deviation, and optional
        mean relative-site deviation, which needs ``sim``/``ref_features``), else 0.0."""
        cfg = self.config
        up = Q.rotate(r["qpos"][3:7], xp.asarray([0.0, 0.0, 1.0]), xp)
        fell = (r["qpos"][2] < cfg.fall_height) | (up[2] < np.cos(cfg.fall_tilt))
        if cfg.max_root_deviation is not None:
            dev = xp.linalg.norm(r["qpos"][:2] - ref["qpos"][:2])
            fell = fell | (dev > cfg.max_root_deviation)
        if cfg.max_site_deviation is not None:
            if sim is None or ref_features is None:
                raise ValueError("max_site_deviation needs the sim and reference features")
            dev = site_deviation(sim["site_pos"], ref_features["site_pos"], xp)
            fell = fell | (dev > cfg.max_site_deviation)
        return xp.asarray(fell).astype(xp.float32)

    def _task(self, key, global_steps) -> dict:
        cfg = self.config
        if cfg.curriculum is not None:
            steps = cfg.start_step + global_steps * cfg.num_envs
            mass, pose = CU.sample_task(cfg.curriculum, steps, key)
            stage = CU.stage_of(cfg.curriculum, steps, jnp).astype(jnp.float32)
        else:
            mass = (jax.random.uniform(key, (), jnp.float32, *cfg.sl_mass_range)
                    if cfg.sl_mass_range is not None
                    else jnp.asarray(cfg.sl_mass if self._has_sl else 0.0, jnp.float32))
            pose = jnp.asarray(CU.POSE_NAMES.index(cfg.pose))
            stage = jnp.zeros(())
        return {"sl_mass": mass, "pose": pose, "stage": stage}

    def arm_targets(self, info) -> jax.Array:
        """SL arm servo targets (14,) rad at step ``info["t"]``: the episode's pose, plus the
        episode's random arm motion when ``arm_motion`` is on."""
        q = self._poses[info["pose"]]
        if self.config.arm_motion is not None:
            q = q + CU.arm_offset(info["arm_amp"], info["arm_freq"], info["arm_phase"],
                                  info["t"] * C.CONTROL_DT, jnp)
        return q

    def control(self, q_ref, info, action):
        """Actuator targets (nu,) rad: ``q_ref + action_scale * action`` for legs and torso
        (``q_ref`` (11,) the next reference frame), :meth:`arm_targets` for the SL arms."""
        ctrl = jnp.zeros(self.robot.model.nu)
        ctrl = ctrl.at[self._ix["c_policy"]].set(q_ref + self.config.action_scale * action)
        if self._has_sl:
            ctrl = ctrl.at[self._ix["c_arm"]].set(self.arm_targets(info))
        return ctrl


def site_deviation(site_pos, site_pos_ref, xp=np):
    """Mean over imitation sites of the relative-site position error (m); (..., S, 3) in."""
    return xp.mean(xp.linalg.norm(site_pos - site_pos_ref, axis=-1), axis=-1)


def observation(env: WalkEnv, r: dict, k, last_action, sl_mass, xp=jnp):
    """The policy's observation (see the module docstring) from plain ``readings`` ``r``,
    the reference frame index ``k`` and the previous action; ``xp=numpy`` for native runs."""
    qpos, qvel = r["qpos"], r["qvel"]
    inv = Q.conj(qpos[3:7], xp)
    n = env.reference.n_frames
    phase = 2 * np.pi * (k % n) / n
    q_next = env.reference.frame(k + 1, xp=xp)["qpos"][7:]
    ref_root = env.reference.frame(k, xp=xp)["qpos"][:7]
    jq, jv = env._ix["jq"], env._ix["jv"]
    yaw = Q.to_euler_xyz(qpos[3:7], xp)[2]
    dyaw = Q.to_euler_xyz(ref_root[3:7], xp)[2] - yaw
    dx, dy = ref_root[0] - qpos[0], ref_root[1] - qpos[1]
    root_err = xp.stack([xp.cos(yaw) * dx + xp.sin(yaw) * dy, -xp.sin(yaw) * dx + xp.cos(yaw) * dy,
                         xp.arctan2(xp.sin(dyaw), xp.cos(dyaw))])
    parts = [qpos[2:3], Q.rotate(inv, xp.asarray([0.0, 0.0, -1.0]), xp),
             Q.rotate(inv, qvel[0:3], xp), qvel[3:6], qpos[jq], qvel[jv], q_next - qpos[jq], root_err,
             xp.stack([xp.sin(phase), xp.cos(phase)]), xp.asarray(last_action)]
    if env._has_sl:
        parts += [qpos[env._ix["q_arm"]], qvel[env._ix["v_arm"]],
                  xp.reshape(xp.asarray(sl_mass) / 30.0, (1,))]
    return xp.concatenate(parts)


class TrainingWrapper(Wrapper):
    """Batches a :class:`WalkEnv` for brax PPO (``wrap_env_fn``): vmap, episode length and
    statistics (the ``info`` fields brax expects), and an auto-reset that *re-samples* — a
    finished episode restarts from :meth:`WalkEnv.reset_with` with a fresh key (new
    reference phase and curriculum task at the current global step), unlike brax's default,
    which returns every env to its first state.
    """

    OWN = ("steps", "truncation", "episode_done", "episode_metrics")

    def __init__(self, env: WalkEnv, episode_length: int, action_repeat: int = 1):
        super().__init__(env)
        if action_repeat != 1:
            raise ValueError(f"action_repeat {action_repeat} is not supported (use 1)")
        self.episode_length = int(episode_length)

    def reset(self, rng: jax.Array) -> State:
        state = jax.vmap(self.env.reset)(rng)
        zeros = jnp.zeros(rng.shape[:-1])
        state.info.update(steps=zeros, truncation=zeros, episode_done=zeros,
                          episode_metrics={"sum_reward": zeros, "length": zeros,
                                           **{k: zeros for k in state.metrics}})
        return state

    def step(self, state: State, action: jax.Array) -> State:
        own = {k: state.info[k] for k in self.OWN}
        inner = state.replace(info={k: v for k, v in state.info.items() if k not in self.OWN})
        nstate, r = jax.vmap(self.env.advance)(inner, action)
        steps = own["steps"] + 1
        timeout = (steps >= self.episode_length).astype(jnp.float32)
        done = jnp.maximum(nstate.done, timeout)
        prev = own["episode_done"]
        em = {k: v * (1 - prev) for k, v in own["episode_metrics"].items()}
        em["sum_reward"] += nstate.reward
        em["length"] += 1
        for k in nstate.metrics:
            em[k] += nstate.metrics[k]
        # Auto-reset with re-sampling; the observation is computed once, after the pick
        # (a non-finite state is always done, so it is never observed).
        keys = jax.vmap(lambda k: jax.random.split(k)[0])(nstate.info["rng"])
        f_data, f_r, f_info = jax.vmap(self.env.start)(keys, nstate.info["global_steps"])

        def pick(new, old):
            d = jnp.reshape(done, done.shape + (1,) * (old.ndim - done.ndim))
            return jnp.where(d > 0, new, old)

        info = jax.tree.map(pick, f_info, nstate.info)
        r = {k: pick(f_r[k], r[k]) for k in f_r}
        obs = jax.vmap(self.env.observe)(r, info)
        info.update(steps=jnp.where(done > 0, 0.0, steps), truncation=timeout * (1 - nstate.done),
                    episode_done=done, episode_metrics=em)
        return nstate.replace(pipeline_state=jax.tree.map(pick, f_data, nstate.pipeline_state),
                              obs=obs, done=done, info=info)


def wrap_for_training(env: WalkEnv, episode_length: int = 500, action_repeat: int = 1,
                      randomization_fn=None) -> Env:
    """``wrap_env_fn`` for brax PPO: :class:`TrainingWrapper` around ``env``."""
    if randomization_fn is not None:
        raise ValueError("randomization_fn is not supported: task parameters live in the env")
    return TrainingWrapper(env, episode_length, action_repeat)


def make_rollout(env: WalkEnv, policy, steps: int):
    """A jitted ``key -> dict`` running ``policy`` (obs -> action) for ``steps`` control
    steps from ``env.reset(key)``; see :func:`rollout`. Build once, call with many keys."""
    if steps < 1:
        raise ValueError(f"steps {steps!r} must be >= 1")

    @jax.jit
    def run(key):
        state = env.reset(key)

        def body(s, _):
            nxt = env.step(s, policy(s.obs))
            nxt = jax.tree.map(lambda a, b: jnp.where(s.done > 0, a, b), s, nxt)
            return nxt, (nxt.pipeline_state.qpos, nxt.reward, nxt.done, nxt.metrics, nxt.obs)

        _, (qpos, reward, done, metrics, obs) = jax.lax.scan(body, state, None, length=steps)
        return state, qpos, reward, done, metrics, obs

    def call(key) -> dict:
        s0, qpos, reward, done, metrics, obs = run(key)
        return {"qpos": np.concatenate([np.asarray(s0.pipeline_state.qpos)[None], np.asarray(qpos)]),
                "reward": np.asarray(reward), "done": np.asarray(done),
                "terms": {k: np.asarray(v) for k, v in metrics.items()},
                "obs": np.concatenate([np.asarray(s0.obs)[None], np.asarray(obs)])}

    return call


def rollout(env: WalkEnv, policy, key: jax.Array, steps: int) -> dict:
    """Run ``policy`` (obs -> action) for ``steps`` control steps from ``env.reset(key)``.

    Once the episode is done the state is frozen (later entries repeat it). Returns numpy
    arrays: ``qpos`` (T+1, nq), ``reward`` (T,), ``done`` (T,), ``terms`` (name -> (T,)),
    ``obs`` (T+1, obs_size).
    """
    return make_rollout(env, policy, steps)(key)
