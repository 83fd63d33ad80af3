"""Curriculum scheduler (thesis §2.2.3, Fig. control_framework): task T_i = (m_i, p_i^arm).

Two parallel ramps over the global training steps: the SL mass (the backpack-system total,
see :mod:`husls_lib.robot`) goes from negligible to the final range 19-30 kg (sampled per
episode), and the arm pose moves through four phases from close-to-body to forward-reaching.
The paper preset changes stage every 100 M steps over 500 M; other presets scale the
boundaries with their total steps.

Our reading of the thesis (which gives no per-stage numbers): 5 stages, pose phases 1-4
in stages 1-4, stage 5 keeps the final mass range and samples among all named poses so the
policy also meets the balancer's neutral pose and the static-payload pose.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from husls_lib import constants as C
from husls_lib.robot import arm_pose

STAGE_POSES: tuple[tuple[str, ...], ...] = (
    ("curriculum_1",), ("curriculum_2",), ("curriculum_3",), ("static_reach",),
    ("neutral", "curriculum_1", "curriculum_2", "curriculum_3", "static_reach"),
)
STAGE_MASSES: tuple[tuple[float, float], ...] = (  # kg, uniform per episode
    (0.0, 1.0), (0.0, 10.0), (5.0, 19.0), (12.0, 25.0), (19.0, 30.0))
POSE_NAMES: tuple[str, ...] = C.POSE_NAMES  # index order of the env's pose ids


@dataclasses.dataclass(frozen=True)
class CurriculumConfig:
    """Stage schedule over global env steps."""
    total_steps: int = 500_000_000                      # env steps the schedule spans
    stage_masses: tuple = STAGE_MASSES                  # kg, (low, high) per stage
    stage_poses: tuple = STAGE_POSES                    # pose names sampled per stage
    pose_weights: tuple = ()                            # (pose name, weight > 0) pairs: relative
                                                        # draw weight where a stage has that pose (1)
    heavy_share: float = 0.0                            # share of episodes whose SL mass is drawn from the
                                                        # top third of the stage's range (the heavy tercile)

    def validated(self) -> "CurriculumConfig":
        if self.total_steps <= 0:
            raise ValueError(f"total_steps {self.total_steps!r} must be > 0")
        if not 0 <= self.heavy_share <= 1:
            raise ValueError(f"heavy_share {self.heavy_share!r} must be in 0..1")
        if len(self.stage_masses) != len(self.stage_poses):
            raise ValueError("stage_masses and stage_poses need one entry per stage")
        for lo, hi in self.stage_masses:
            if not 0 <= lo <= hi <= C.SL_MASS_MAX:
                raise ValueError(f"stage mass range ({lo}, {hi}) kg outside 0..{C.SL_MASS_MAX}")
        for poses in self.stage_poses:
            for p in poses:
                if p not in POSE_NAMES:
                    raise ValueError(f"unknown curriculum pose {p!r}; allowed: {list(POSE_NAMES)}")
        seen = set()
        for item in self.pose_weights:
            if len(item) != 2:
                raise ValueError(f"pose weight {item!r} must be a (pose name, weight) pair")
            name, w = item
            if name not in POSE_NAMES:
                raise ValueError(f"unknown pose {name!r} in pose_weights; allowed: {list(POSE_NAMES)}")
            if name in seen:
                raise ValueError(f"pose {name!r} appears twice in pose_weights")
            seen.add(name)
            if not (np.isfinite(w) and w > 0):
                raise ValueError(f"pose weight {w!r} of {name!r} must be a finite number > 0")
            if not any(name in poses for poses in self.stage_poses):
                raise ValueError(f"pose_weights names {name!r}, which no stage samples")
        return self

    @property
    def n_stages(self) -> int:
        return len(self.stage_masses)

    @property
    def boundaries(self) -> np.ndarray:
        """(n_stages - 1,) global steps where a new stage starts (paper: 100 M, 200 M, ...)."""
        return np.arange(1, self.n_stages) * self.total_steps // self.n_stages

    def tables(self):
        """Arrays for :func:`sample_task`: mass ranges (n, 2) kg and pose draw weights (n, P)
        (0 where a stage lacks the pose, else its ``pose_weights`` entry or 1)."""
        masses = np.asarray(self.stage_masses, dtype=np.float32)
        weight = dict(self.pose_weights)
        masks = np.array([[float(weight.get(p, 1.0)) if p in poses else 0.0 for p in POSE_NAMES]
                          for poses in self.stage_poses], dtype=np.float32)
        return masses, masks

    def pose_probabilities(self) -> list[dict]:
        """Per stage, ``{pose name: probability}`` of the episode draw (for printing, tests)."""
        _, w = self.tables()
        return [{p: float(x / row.sum()) for p, x in zip(POSE_NAMES, row) if x > 0} for row in w]


def single_stage(total_steps: int, stage: int, pose_weights: tuple = (), heavy_share: float = 0.0) -> CurriculumConfig:
    """A curriculum that holds stage ``stage`` (1-based) of the default one for all
    ``total_steps`` (fine-tuning a trained policy on the final task), its poses drawn with
    ``pose_weights`` ((name, weight) pairs; unnamed poses weigh 1), ``heavy_share`` of its
    episodes at the top third of its mass range."""
    if int(stage) != stage or not 1 <= stage <= len(STAGE_MASSES):
        raise ValueError(f"curriculum stage {stage!r} must be in 1..{len(STAGE_MASSES)}")
    return CurriculumConfig(total_steps=total_steps, stage_masses=(STAGE_MASSES[stage - 1],),
                            stage_poses=(STAGE_POSES[stage - 1],),
                            pose_weights=tuple((str(n), float(w)) for n, w in pose_weights),
                            heavy_share=float(heavy_share)).validated()


def stage_of(cfg: CurriculumConfig, global_steps, xp=np):
    """Stage index (0-based) at ``global_steps`` env steps; traceable."""
    return xp.searchsorted(xp.asarray(cfg.boundaries), global_steps, side="right")


def sample_task(cfg: CurriculumConfig, global_steps, key):
    """Sample (SL mass in kg, pose index into ``POSE_NAMES``) for a new episode, in JAX."""
    import jax
    import jax.numpy as jnp

    masses, masks = cfg.tables()
    stage = stage_of(cfg, global_steps, jnp)
    lo, hi = jnp.asarray(masses)[stage]
    k_mass, k_pose = jax.random.split(key)
    mass = jax.random.uniform(k_mass, minval=lo, maxval=hi)
    if cfg.heavy_share > 0:  # fresh keys: runs without the heavy share draw what they drew before
        k_on, k_top = jax.random.split(jax.random.fold_in(key, 13))
        top = jax.random.uniform(k_top, minval=hi - (hi - lo) / 3, maxval=hi)
        mass = jnp.where(jax.random.uniform(k_on) < cfg.heavy_share, top, mass)
    mask = jnp.asarray(masks)[stage]
    pose = jax.random.categorical(k_pose, jnp.where(mask > 0, jnp.log(jnp.maximum(mask, 1e-30)), -jnp.inf))
    return mass, pose


def pose_table() -> np.ndarray:
    """(P, 14) rad: the thesis backpack's arm targets for each pose in ``POSE_NAMES``."""
    return np.stack([arm_pose(p) for p in POSE_NAMES])


def schedule_table(cfg: CurriculumConfig) -> list[dict]:
    """One row per stage: step range, mass range (kg), poses (for printing)."""
    edges = [0, *cfg.boundaries.tolist(), cfg.total_steps]
    return [{"stage": i + 1, "from_step": edges[i], "to_step": edges[i + 1],
             "mass_kg": f"{lo:g}-{hi:g}", "poses": ", ".join(p)}
            for i, ((lo, hi), p) in enumerate(zip(cfg.stage_masses, cfg.stage_poses))]


# ----------------------------------------------------------------- dynamic poses --
@dataclasses.dataclass(frozen=True)
class ArmMotionConfig:
    """Smooth random SL arm motion around the episode's pose: the thesis's "dynamic poses of
    the SLs" (our reading; the thesis trains on static poses only). Each SL arm joint
    gets its own sine per episode, so the two arms move differently (asymmetric):
    ``offset_j(t) = a_j sin(2 pi f_j t + phi_j)``, a_j ~ U(0, max_amplitude),
    f_j ~ U(freq_range), phi_j ~ U(0, 2 pi)."""
    max_amplitude: float = 0.3          # rad, largest per-joint sine amplitude
    freq_range: tuple = (0.5, 3.0)      # Hz, (low, high) per-joint frequency
    from_stage: int = 3                 # 1-based curriculum stage from which arms move (1: always)
    probability: float = 0.8            # fraction of episodes with moving arms once active
    corner_share: float = 0.0           # fraction of moving episodes with every joint at
                                        # max_amplitude (the all-joints-large corner)
    feasible: bool = False              # ramp the motion in from the pose and rate-limit it to
                                        # Gen3's joint speeds (husls_lib.feasible)
    reach_share: float = 0.0            # fraction of moving episodes that reach instead: one arm to
                                        # a task pose and back (min-jerk, within Gen3's speed; pick-like)
    reach_hold: float = 1.0             # s held at the reached pose before the return

    def validated(self) -> "ArmMotionConfig":
        lo, hi = self.freq_range
        if not (np.isfinite(self.max_amplitude) and 0 <= self.max_amplitude <= 1.0):
            raise ValueError(f"max_amplitude {self.max_amplitude!r} rad must be in 0..1")
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi <= 10.0):
            raise ValueError(f"freq_range {self.freq_range!r} Hz must satisfy 0 < low <= high <= 10")
        if int(self.from_stage) != self.from_stage or self.from_stage < 1:
            raise ValueError(f"from_stage {self.from_stage!r} must be an integer >= 1")
        if not 0 <= self.probability <= 1:
            raise ValueError(f"probability {self.probability!r} must be in 0..1")
        if not 0 <= self.corner_share <= 1:
            raise ValueError(f"corner_share {self.corner_share!r} must be in 0..1")
        if not 0 <= self.reach_share <= 1:
            raise ValueError(f"reach_share {self.reach_share!r} must be in 0..1")
        if not (np.isfinite(self.reach_hold) and 0 <= self.reach_hold <= 5):
            raise ValueError(f"reach_hold {self.reach_hold!r} s must be in 0..5")
        return self


def sample_arm_motion(cfg: ArmMotionConfig, stage, key, n_joints: int = len(C.SL_ARM_JOINTS)) -> dict:
    """Per-episode sine parameters (JAX): ``arm_amp`` (n,) rad, ``arm_freq`` (n,) Hz,
    ``arm_phase`` (n,) rad; amplitudes are 0 before ``cfg.from_stage`` (0-based ``stage``)
    and in the ``1 - probability`` share of episodes without motion; in the ``corner_share`` of
    moving episodes every joint swings at ``max_amplitude``."""
    import jax
    import jax.numpy as jnp

    k_on, k_a, k_f, k_p = jax.random.split(key, 4)
    on = (stage + 1 >= cfg.from_stage) & (jax.random.uniform(k_on) < cfg.probability)
    amp = jax.random.uniform(k_a, (n_joints,), maxval=cfg.max_amplitude)
    if cfg.corner_share > 0:  # a fresh key: runs without the corner draw what they drew before
        corner = jax.random.uniform(jax.random.fold_in(k_on, 7)) < cfg.corner_share
        amp = jnp.where(corner, cfg.max_amplitude, amp)
    amp = amp * on
    freq = jax.random.uniform(k_f, (n_joints,), minval=cfg.freq_range[0], maxval=cfg.freq_range[1])
    phase = jax.random.uniform(k_p, (n_joints,), maxval=2 * np.pi)
    out = {"arm_amp": amp, "arm_freq": freq, "arm_phase": phase}
    if cfg.reach_share > 0:  # fresh keys: runs without reaches draw what they drew before
        k_r = jax.random.fold_in(k_on, 11)
        k_s, k_arm, k_pose, k_t = jax.random.split(k_r, 4)
        reach = on & (jax.random.uniform(k_s) < cfg.reach_share)
        out["arm_amp"] = jnp.where(reach, 0.0, out["arm_amp"])
        out.update(reach=reach.astype(jnp.float32), reach_arm=jax.random.randint(k_arm, (), 0, n_joints // 7),
                   reach_pose=jax.random.randint(k_pose, (), 1, len(POSE_NAMES)),
                   reach_t0=jax.random.uniform(k_t, minval=REACH_START[0], maxval=REACH_START[1]))
    return out


def arm_offset(amp, freq, phase, t_s, xp=np):
    """Arm-target offset (n,) rad at time ``t_s`` (s) of the episode."""
    return amp * xp.sin(2 * np.pi * freq * t_s + phase)


# ------------------------------------------------------------- reach and return --
REACH_START = (1.0, 4.0)  # s, the reach starts at t ~ U(REACH_START)
MIN_JERK_PEAK = 1.875     # peak speed of a min-jerk move over (distance / duration)


def min_jerk(tau, xp=np):
    """The min-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on tau clipped to [0, 1]."""
    tau = xp.clip(tau, 0.0, 1.0)
    return tau ** 3 * (10.0 + tau * (-15.0 + 6.0 * tau))


def reach_duration(delta, speed, xp=np):
    """s: the shortest min-jerk move of joint offsets ``delta`` (n,) rad within joint speeds
    ``speed`` (n,) rad/s (peak speed 1.875 |delta| / T), at least 0.5 s."""
    return xp.maximum(0.5, (MIN_JERK_PEAK * xp.abs(delta) / speed).max())


def reach_offset(delta, t0, hold, t_s, speed, xp=np):
    """Arm-target offset (n,) rad at ``t_s`` s of a reach-and-return: from 0 to ``delta`` (one
    arm's joints from the pose to a task pose) starting at ``t0`` s by min-jerk, held ``hold`` s,
    and back the same way (:func:`reach_duration` each way)."""
    T = reach_duration(delta, speed, xp)
    return delta * (min_jerk((t_s - t0) / T, xp) - min_jerk((t_s - t0 - T - hold) / T, xp))


# ------------------------------------------------------------------------ pushes --
# World push directions (x: the walking direction), the one vocabulary of every push: training's
# randomisation, the bar's push_lateral and the push study (push.PushConfig). Spelt "y-" rather
# than "-y" so that a CLI value never reads as a flag.
PUSH_DIRECTIONS: dict[str, tuple[float, float]] = {"x+": (1.0, 0.0), "x-": (-1.0, 0.0), "y+": (0.0, 1.0),
                                                   "y-": (0.0, -1.0)}
SIDEWAYS = ("y+", "y-")


@dataclasses.dataclass(frozen=True)
class PushRandomization:
    """Pelvis pushes during training episodes (domain randomisation; the push-recovery issue):
    in a ``probability`` share of episodes a horizontal force of ``impulse / duration`` N acts on
    the pelvis for ``duration`` s, starting at t ~ U(window) s, with impulse ~ U(impulse_range)
    N s, in a direction drawn from ``directions`` ("any": uniform angle; else one of the named
    :data:`PUSH_DIRECTIONS`, each as likely). The bar uses it with a fixed impulse
    (``impulse_range=(60, 60)``, sideways); the push study pushes one :class:`husls_lib.push.PushConfig`."""
    impulse_range: tuple = (0.0, 80.0)  # N s, (low, high) uniform per episode
    duration: float = 0.2               # s the force acts
    window: tuple = (1.0, 8.0)          # s, (earliest, latest) push start in the episode
    directions: str | tuple = "any"     # "any" (a uniform angle) or PUSH_DIRECTIONS names (SIDEWAYS: +-y, 50/50)
    probability: float = 0.5            # fraction of episodes with a push

    def validated(self) -> "PushRandomization":
        lo, hi = self.impulse_range
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi <= 500):
            raise ValueError(f"impulse_range {self.impulse_range!r} N s must satisfy 0 <= low <= high <= 500")
        if not (np.isfinite(self.duration) and C.CONTROL_DT <= self.duration <= 1.0):
            raise ValueError(f"duration {self.duration!r} s must be in {C.CONTROL_DT}..1")
        a, b = self.window
        if not (np.isfinite(a) and np.isfinite(b) and 0 <= a <= b):
            raise ValueError(f"window {self.window!r} s must satisfy 0 <= earliest <= latest")
        if self.directions != "any" and (isinstance(self.directions, str) or not self.directions
                                         or not set(self.directions) <= set(PUSH_DIRECTIONS)):
            raise ValueError(f"directions {self.directions!r}; allowed: 'any' or a tuple of {list(PUSH_DIRECTIONS)}")
        if not 0 <= self.probability <= 1:
            raise ValueError(f"probability {self.probability!r} must be in 0..1")
        return self

    @property
    def steps(self) -> int:
        """Control steps the force acts."""
        return int(round(self.duration / C.CONTROL_DT))


def sample_push(cfg: PushRandomization, key) -> dict:
    """Per-episode push (JAX): ``push_start`` (control step the force starts; -1: no push this
    episode) and ``push_force`` (3,) N, the world force while it acts."""
    import jax
    import jax.numpy as jnp

    k_on, k_t, k_i, k_d = jax.random.split(key, 4)
    on = jax.random.uniform(k_on) < cfg.probability
    t0 = jax.random.uniform(k_t, minval=cfg.window[0], maxval=cfg.window[1])
    start = jnp.where(on, jnp.round(t0 / C.CONTROL_DT), -1).astype(jnp.int32)
    impulse = jax.random.uniform(k_i, minval=cfg.impulse_range[0], maxval=cfg.impulse_range[1])
    if cfg.directions == "any":
        angle = jax.random.uniform(k_d, maxval=2 * np.pi)
    else:  # one of the named directions, each as likely
        angles = jnp.asarray([np.arctan2(PUSH_DIRECTIONS[d][1], PUSH_DIRECTIONS[d][0]) for d in cfg.directions])
        pick = jnp.minimum((jax.random.uniform(k_d) * len(angles)).astype(jnp.int32), len(angles) - 1)
        angle = angles[pick]
    force = impulse / cfg.duration * jnp.stack([jnp.cos(angle), jnp.sin(angle), 0.0])
    return {"push_start": start, "push_force": force.astype(jnp.float32)}


def push_force(cfg: PushRandomization, start, force, t, xp=np):
    """(3,) N: the pelvis force at control step ``t`` (``force`` while start <= t < start + steps)."""
    on = (start >= 0) & (t >= start) & (t < start + cfg.steps)
    return xp.where(on, force, 0.0 * force)
