"""The imitation-learning environment (thesis Fig. imitation_loop) for brax PPO.

:class:`WalkEnv` implements brax's ``Env`` interface (``reset``/``step`` on a ``State``)
with MJX physics. The policy controls H1's 10 leg joints and the torso through the
model's position servos: ``target = q_ref(t+1) + action_scale * action`` (reference plus
residual; gains are H1's, see docs/methods.md). In the ``sl`` variant the SL arm servos hold the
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

The observation, the control law and the fall check are the walking task's
(:class:`husls_lib.task.WalkTask`, its block table :data:`husls_lib.task.OBSERVATION_BLOCKS`),
shared with the evaluation episodes and the scenario trials.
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
from husls_lib import feasible as FE
from husls_lib import physics as PH
from husls_lib import reward as RW
from husls_lib.reference import Reference, load_default
from husls_lib.robot import build_robot, check_sl_mass
from husls_lib.native import imitation_site_ids
from husls_lib.task import ACTION_SCALE, FALL_HEIGHT, FALL_TILT, WalkTask


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Environment settings. Units: s, m, rad, kg."""

    variant: str = "sl"                  # "baseline" (H1 alone) or "sl" (H1 + SLs)
    reference_path: str | None = None    # .npz Reference; None = shipped data/reference cycle
    episode_length: int = 500            # control steps per episode (10 s at 50 Hz)
    action_scale: float = ACTION_SCALE   # rad per unit action (residual on the reference)
    fall_height: float = FALL_HEIGHT     # m, pelvis height below which the robot has fallen
    fall_tilt: float = FALL_TILT         # rad, pelvis tilt from vertical counted as a fall
    max_root_deviation: float | None = None  # m, end episode if root xy strays this far (None: off)
    max_site_deviation: float | None = None  # m, end episode if the mean relative-site position
                                             # error exceeds this (DeepMimic-style; None: off)
    arm_motion: CU.ArmMotionConfig | None = None  # smooth random SL arm motion (sl only; None: static)
    push: CU.PushRandomization | None = None  # random pelvis pushes per episode (None: none)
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
    start_perturbation: tuple | None = None  # (rad, rad/s): uniform offsets of the walking joints'
                                         # start positions and velocities within +- these (the
                                         # distinct trials of evaluation, task.START_PERTURBATION;
                                         # None: the reference frame exactly, as in training)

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
        for name, hi in (("action_scale", np.pi), ("fall_height", 2.0), ("fall_tilt", np.pi)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and 0 < v <= hi):
                raise ValueError(f"{name} {v!r} must be a finite number in (0, {hi:.4g}]")
        if int(self.start_step) != self.start_step or self.start_step < 0:
            raise ValueError(f"start_step {self.start_step!r} must be an integer >= 0")
        if self.nthread is not None and (int(self.nthread) != self.nthread or self.nthread < 1):
            raise ValueError(f"nthread {self.nthread!r} must be an integer >= 1 (or None: all cores)")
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
        if self.push is not None:
            self.push.validated()
        if self.start_perturbation is not None and not (
                len(self.start_perturbation) == 2 and all(np.isfinite(v) and 0 <= v <= 1 for v in self.start_perturbation)):
            raise ValueError(f"start_perturbation {self.start_perturbation!r} must be (rad, rad/s), each in 0..1")
        if self.sl_mass_range is not None:
            lo, hi = self.sl_mass_range
            if self.variant != "sl" or self.curriculum is not None:
                raise ValueError("sl_mass_range needs variant 'sl' and no curriculum")
            if not 0 <= lo <= hi <= C.SL_MASS_MAX:
                raise ValueError(f"sl_mass_range ({lo}, {hi}) kg outside 0..{C.SL_MASS_MAX}")
        return self


class WalkEnv(Env):
    """H1 (+ SLs) imitation walking (native MuJoCo or MJX physics); see the module docstring."""

    def __init__(self, config: EnvConfig = EnvConfig(), reference: Reference | None = None):
        self.config = config.validated()
        native = config.backend == "native"
        self.robot = build_robot(config.variant, training=not config.full_contacts, site_sensors=native,
                                 pose=config.pose if config.variant == "sl" else "neutral")
        self.reference = reference or (Reference.load(config.reference_path)
                                       if config.reference_path else load_default())
        self.task = WalkTask(self.robot, self.reference, config.action_scale, config.fall_height,
                             config.fall_tilt, config.max_root_deviation, config.max_site_deviation)
        self._substeps = int(round(C.CONTROL_DT / self.robot.model.opt.timestep))
        site_ids = imitation_site_ids(self.robot.model)  # numpy: static indices
        self.physics = (PH.NativePhysics(self.robot, self._substeps, config.nthread, config.push is not None)
                        if native else PH.MjxPhysics(self.robot, self._substeps, site_ids))
        self.poses = jnp.asarray(CU.pose_table())  # (n_poses, 14) rad, CU.POSE_NAMES order
        self.arm_speed = jnp.asarray(FE.joint_speeds(len(C.SL_ARM_JOINTS) // 7))  # (14,) rad/s, Gen3's
        self.arm_blocks = jnp.asarray(np.kron(np.eye(len(C.SL_ARM_JOINTS) // 7), np.ones(7)))  # (arms, 14) 0/1

    # ------------------------------------------------------------------ brax API --
    @property
    def observation_size(self) -> int:
        return self.task.observation_size

    @property
    def action_size(self) -> int:
        return self.task.action_size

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
            if self.config.arm_motion.feasible:  # the command starts at the pose the arms start in
                info["arm_cmd"] = self.poses[info["pose"]]
                info["arm_cmd_vel"] = jnp.zeros(len(C.SL_ARM_JOINTS))
        if self.config.push is not None:
            info.update(CU.sample_push(self.config.push, jax.random.fold_in(k_task, 2)))
        ref = self.ref_frame(frame0)
        qpos, qvel = self.task.initial_state(frame0, self.poses[info["pose"]], jnp)
        if self.config.start_perturbation is not None:  # a distinct trial: walking joints offset
            (dq, dv), (jq, jv) = self.config.start_perturbation, (self.task.ix["jq"], self.task.ix["jv"])
            k_q, k_v = jax.random.split(jax.random.fold_in(k_task, 3))
            qpos = qpos.at[jq].add(jax.random.uniform(k_q, qpos[jq].shape, minval=-dq, maxval=dq))
            qvel = qvel.at[jv].add(jax.random.uniform(k_v, qvel[jv].shape, minval=-dv, maxval=dv))
        # The start state is the reference frame (H1 joints and root; the start perturbation moves
        # the joints by <= 0.01 rad), so its relative site features are taken as the reference's
        # (tests/test_env.py checks this against FK without the perturbation).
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
        arm_q, arm_v = self.arm_command(info)
        ctrl = self.control(info, action, arm_q)
        if "arm_cmd" in info:
            info["arm_cmd"], info["arm_cmd_vel"] = arm_q, arm_v
        data, r = self.physics.step(state.pipeline_state, ctrl, info["sl_mass"], *self.pelvis_force(info))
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
        last_action, sl_mass): :meth:`WalkTask.observe` at frame ``frame0 + t``."""
        return self.task.observe(r, info["frame0"] + info["t"], info["last_action"], info["sl_mass"], jnp)

    # ----------------------------------------------------------------- pieces --
    def features(self, r: dict, prev_site_pos, xp=jnp) -> dict:
        """Imitation features of the simulated state (what the reward compares)."""
        return self.task.features(r, prev_site_pos, xp)

    @staticmethod
    def ref_features(ref: dict, xp=jnp) -> dict:
        """The same features of a reference frame (``Reference.frame`` output)."""
        return WalkTask.ref_features(ref, xp)

    def fallen(self, r: dict, ref: dict, xp=jnp, sim: dict | None = None,
               ref_features: dict | None = None):
        """:meth:`WalkTask.fallen` (1.0 if the robot has fallen, else 0.0)."""
        return self.task.fallen(r, ref, xp, sim, ref_features)

    def _task(self, key, global_steps) -> dict:
        cfg = self.config
        if cfg.curriculum is not None:
            steps = cfg.start_step + global_steps * cfg.num_envs
            mass, pose = CU.sample_task(cfg.curriculum, steps, key)
            stage = CU.stage_of(cfg.curriculum, steps, jnp).astype(jnp.float32)
        else:
            mass = (jax.random.uniform(key, (), jnp.float32, *cfg.sl_mass_range)
                    if cfg.sl_mass_range is not None
                    else jnp.asarray(cfg.sl_mass if self.task.has_sl else 0.0, jnp.float32))
            pose = jnp.asarray(CU.POSE_NAMES.index(cfg.pose))
            stage = jnp.zeros(())
        return {"sl_mass": mass, "pose": pose, "stage": stage}

    def pelvis_force(self, info) -> tuple:
        """``()`` without pushes, else ``(force (3,) N,)`` on the pelvis during step ``info["t"]``."""
        p = self.config.push
        if p is None:
            return ()
        return (CU.push_force(p, info["push_start"], info["push_force"], info["t"], jnp),)

    def arm_targets(self, info) -> jax.Array:
        """SL arm servo targets (14,) rad at step ``info["t"]``: the episode's pose, plus the
        episode's random arm motion when ``arm_motion`` is on (sines, or a reach and return)."""
        q = self.poses[info["pose"]]
        if self.config.arm_motion is not None:
            t_s = info["t"] * C.CONTROL_DT
            q = q + CU.arm_offset(info["arm_amp"], info["arm_freq"], info["arm_phase"], t_s, jnp)
            if "reach" in info:  # one arm to a task pose and back (CU.reach_offset)
                delta = (self.poses[info["reach_pose"]] - self.poses[info["pose"]]) * self.arm_blocks[info["reach_arm"]]
                q = q + info["reach"] * CU.reach_offset(delta, info["reach_t0"], self.config.arm_motion.reach_hold,
                                                        t_s, self.arm_speed, jnp)
        return q

    def arm_command(self, info) -> tuple:
        """(SL arm servo commands (14,) rad, their speed (14,) rad/s) of the step: :meth:`arm_targets`
        through the feasibility filter (:func:`husls_lib.feasible.limit_step` from
        ``info["arm_cmd"]``) when the arm motion asks for it (speed None otherwise); (None, None)
        for the baseline."""
        if not self.task.has_sl:
            return None, None
        q = self.arm_targets(info)
        if "arm_cmd" not in info:
            return q, None
        return FE.limit_step(info["arm_cmd"], info["arm_cmd_vel"], q, self.arm_speed, C.CONTROL_DT, xp=jnp)

    def control(self, info, action, arm_q=None):
        """Actuator targets (nu,) rad of the step from ``info``'s frame (``frame0 + t``):
        :meth:`WalkTask.ctrl` with the SL arms at ``arm_q`` (default :meth:`arm_command`)."""
        arm_q = self.arm_command(info)[0] if arm_q is None else arm_q
        return self.task.ctrl(info["frame0"] + info["t"], action, arm_q, jnp)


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


def make_batched_rollout(env: WalkEnv, policy, steps: int):
    """The one rollout loop of the jitted env: a function ``keys (B, 2) -> dict`` running
    ``policy`` (obs (obs_size,) -> action (11,), vmapped here) for ``steps`` control steps from ``env.reset`` of each
    key. Build once (one compile per batch size), call with many key batches.

    Once an episode is done its state is frozen (later entries repeat it). Returns numpy:
    ``qpos`` (B, T+1, nq), ``qvel`` (B, T+1, nv), ``obs`` (B, T+1, obs_size), ``ctrl``
    (B, T, nu) the targets of each step, ``reward``/``done`` (B, T), ``alive`` (B, T) True
    while the episode runs after the step, ``terms`` (name -> (B, T)), ``frame0``/``sl_mass`` (B,).
    """
    if steps < 1:
        raise ValueError(f"steps {steps!r} must be >= 1")

    @jax.jit
    def run(keys):
        s0 = jax.vmap(env.reset)(keys)

        def body(s, _):
            action = jax.vmap(policy)(s.obs)
            ctrl = jax.vmap(env.control)(s.info, action)
            nxt = jax.vmap(env.step)(s, action)
            alive = (s.done == 0) & (nxt.done == 0)
            frozen = lambda a, b: jnp.where(jnp.reshape(s.done > 0, s.done.shape + (1,) * (a.ndim - 1)), a, b)  # noqa: E731
            nxt = jax.tree.map(frozen, s, nxt)
            ps = nxt.pipeline_state
            return nxt, (ps.qpos, ps.qvel, nxt.obs, ctrl, nxt.reward, nxt.done, alive, nxt.metrics)

        _, out = jax.lax.scan(body, s0, None, length=steps)
        return s0, out

    def call(keys) -> dict:
        s0, (qpos, qvel, obs, ctrl, reward, done, alive, metrics) = run(keys)
        sw = lambda x: np.swapaxes(np.asarray(x), 0, 1)  # noqa: E731  (T, B, ...) -> (B, T, ...)
        first = lambda x0, x: np.concatenate([np.asarray(x0)[:, None], sw(x)], axis=1)  # noqa: E731
        ps = s0.pipeline_state
        return {"qpos": first(ps.qpos, qpos), "qvel": first(ps.qvel, qvel), "obs": first(s0.obs, obs),
                "ctrl": sw(ctrl), "reward": sw(reward), "done": sw(done), "alive": sw(alive),
                "terms": {k: sw(v) for k, v in metrics.items()},
                "frame0": np.asarray(s0.info["frame0"]), "sl_mass": np.asarray(s0.info["sl_mass"])}

    return call


def make_rollout(env: WalkEnv, policy, steps: int):
    """A function ``key -> dict``: :func:`make_batched_rollout` for one episode (batch axis
    dropped); see :func:`rollout`. Build once, call with many keys."""
    batched = make_batched_rollout(env, policy, steps)

    def call(key) -> dict:
        r = batched(jnp.asarray(key)[None])
        return {k: ({n: a[0] for n, a in v.items()} if isinstance(v, dict) else v[0]) for k, v in r.items()}

    return call


def rollout(env: WalkEnv, policy, key: jax.Array, steps: int) -> dict:
    """Run ``policy`` (obs -> action) for ``steps`` control steps from ``env.reset(key)``.

    Once the episode is done the state is frozen (later entries repeat it). Returns numpy
    arrays: ``qpos`` (T+1, nq), ``qvel`` (T+1, nv), ``obs`` (T+1, obs_size), ``ctrl`` (T, nu),
    ``reward`` (T,), ``done`` (T,), ``alive`` (T,), ``terms`` (name -> (T,)).
    """
    return make_rollout(env, policy, steps)(key)
