"""Physics backends of the training environment: MJX, or native MuJoCo on the CPU cores.

Both step the same training model (:func:`husls_lib.robot.build_robot` with
``training=True``) for one control step (5 physics steps of 4 ms) and return the same
plain *readings* — ``qpos``, ``qvel``, imitation-site world positions ``site_xpos`` and
orientations ``site_xquat`` — so observation, reward and termination code is shared.

* ``"mjx"``: ``mujoco.mjx`` inside ``jit`` (the GPU path; the ``paper`` preset).
* ``"native"``: ``mujoco.rollout`` on all CPU cores, called from JAX through
  ``jax.pure_callback`` once per control step for the whole batch of environments (the
  laptop-CPU default; several times faster than MJX on a CPU).

Native specifics: the PD servos are MuJoCo position actuators, so the open-loop control of
a rollout (one target held for the 5 physics steps) is exact; the state carried between
control steps is ``qpos``/``qvel`` (the model has no activations, mocap bodies or
time-dependent parts), so the solver's warm start restarts every control step; the site
readings are framepos/framequat sensors, evaluated (as MJX's ``site_xpos``) in the forward
pass of the last physics step. MuJoCo silently resets a diverged state to the model's
defaults; the native backend returns NaN for such an env instead (as MJX's state would be), so
the environment ends its episode and counts it as non-finite. Per-env SL masses use one
``MjModel`` copy per env whose body masses are updated only when they change (at resets).
"""
from __future__ import annotations

import copy
import os

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

from husls_lib import constants as C
from husls_lib.robot import Robot, import_mjx, site_sensor_slices, sl_mass_arrays

BACKENDS: tuple[str, ...] = ("native", "mjx")
START_TIME = 1.0  # s, simulation time each native rollout starts at (nothing depends on time);
                  # a MuJoCo reset of a diverged state restarts it from 0, which marks that env


@struct.dataclass
class NativeState:
    """What the native backend carries between control steps (float32 in JAX)."""

    qpos: jax.Array  # (nq,)
    qvel: jax.Array  # (nv,)


def check_backend(name: str) -> str:
    """``name`` if it is a backend (:data:`BACKENDS`), else ``ValueError`` naming them."""
    if name not in BACKENDS:
        raise ValueError(f"unknown physics backend {name!r}; allowed: {list(BACKENDS)}")
    return name


class MjxPhysics:
    """MJX stepping (jit-able); ``sl_mass`` is applied through ``body_mass``/``body_inertia``."""

    name = "mjx"

    def __init__(self, robot: Robot, substeps: int, site_ids: np.ndarray):
        self._mjx = import_mjx()
        self._model = self._mjx.put_model(robot.model)
        self._layout = robot.sl_layout() if robot.has_sl else None
        self._substeps = substeps
        self._site_ids = site_ids
        self._site_bodies = robot.model.site_bodyid[site_ids]
        self._pelvis = robot.model.body(C.PELVIS_BODY).id

    def init(self, qpos, qvel):
        """Pipeline state at (qpos (nq,), qvel (nv,))."""
        return self._mjx.make_data(self._model).replace(qpos=qpos, qvel=qvel)

    def step(self, pipeline, ctrl, sl_mass, pelvis_force=None):
        """One control step holding ``ctrl`` (nu,) and, if given, the world force
        ``pelvis_force`` (3,) N on the pelvis; returns (pipeline, readings)."""
        model = self._model
        if self._layout is not None:
            mass, inertia = sl_mass_arrays(self._layout, sl_mass, xp=jnp)
            model = model.replace(body_mass=mass, body_inertia=inertia)
        data = pipeline.replace(ctrl=ctrl)
        if pelvis_force is not None:
            data = data.replace(xfrc_applied=data.xfrc_applied.at[self._pelvis, :3].set(pelvis_force))
        data = jax.lax.fori_loop(0, self._substeps, lambda _, d: self._mjx.step(model, d), data)
        return data, {"qpos": data.qpos, "qvel": data.qvel,
                      "site_xpos": data.site_xpos[self._site_ids],
                      "site_xquat": data.xquat[self._site_bodies]}


class NativeRollout:
    """Host side of the native backend: steps a batch with ``mujoco.rollout``.

    ``model`` must carry the site sensors (``build_robot(..., site_sensors=True)``).
    Not thread-safe; one instance per environment object. With ``pushes`` the control of a
    rollout also carries ``xfrc_applied`` (a world force on the pelvis, held over the substeps).
    """

    def __init__(self, robot: Robot, substeps: int, nthread: int | None = None, pushes: bool = False):
        import mujoco.rollout as mj_rollout

        model = robot.model
        if model.nsensordata != 7 * len(C.IMITATION_SITES):
            raise ValueError("the native backend needs build_robot(..., site_sensors=True)")
        if model.na or model.nmocap:
            raise ValueError("the native backend carries qpos/qvel only: the model must have "
                             f"no activations (na={model.na}) or mocap bodies (nmocap={model.nmocap})")
        self.robot, self.model, self.substeps = robot, model, int(substeps)
        self.nthread = int(nthread or os.cpu_count() or 1)
        self._runner = mj_rollout.Rollout(nthread=self.nthread)
        self._datas = [mujoco.MjData(model) for _ in range(self.nthread)]
        self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        self.pushes, self._pelvis = bool(pushes), model.body(C.PELVIS_BODY).id
        self._control_spec = int(mujoco.mjtState.mjSTATE_CTRL) | (
            int(mujoco.mjtState.mjSTATE_XFRC_APPLIED) if pushes else 0)
        template = np.empty(mujoco.mj_stateSize(model, self._spec))
        mujoco.mj_getState(model, mujoco.MjData(model), template, self._spec)
        self._template = template
        self._pos_slice, self._quat_slice = site_sensor_slices()
        self._models: list[mujoco.MjModel] = []     # per-env copies (sl variant)
        self._masses = np.zeros(0)                   # kg, mass each copy currently has
        self._layout = robot.sl_layout() if robot.has_sl else None
        self.calls = 0                               # host calls made (for benchmarks)

    def _models_for(self, sl_mass: np.ndarray):
        if self._layout is None:
            return self.model
        n = len(sl_mass)
        while len(self._models) < n:
            self._models.append(copy.copy(self.model))
            self._masses = np.append(self._masses, np.nan)
        changed = np.flatnonzero(self._masses[:n] != sl_mass)
        for i in changed:
            mass, inertia = sl_mass_arrays(self._layout, float(sl_mass[i]))
            self._models[i].body_mass[:] = mass
            self._models[i].body_inertia[:] = inertia
            self._masses[i] = sl_mass[i]
        return self._models[:n]

    def __call__(self, qpos, qvel, ctrl, sl_mass, pelvis_force=None):
        """Step a batch: qpos (..., nq), qvel (..., nv), ctrl (..., nu), sl_mass (...,) kg,
        and (with ``pushes``) pelvis_force (..., 3) N.

        Returns float32 (qpos, qvel, site_xpos (..., n, 3), site_xquat (..., n, 4)).
        """
        self.calls += 1
        m = self.model
        lead = np.shape(qpos)[:-1]
        qpos = np.asarray(qpos, np.float64).reshape(-1, m.nq)
        qvel = np.asarray(qvel, np.float64).reshape(-1, m.nv)
        ctrl = np.asarray(ctrl, np.float64).reshape(-1, 1, m.nu)
        sl_mass = np.broadcast_to(np.asarray(sl_mass, np.float64), lead).reshape(-1)
        state0 = np.tile(self._template, (len(qpos), 1))
        state0[:, 0] = START_TIME
        state0[:, 1:1 + m.nq] = qpos
        state0[:, 1 + m.nq:1 + m.nq + m.nv] = qvel
        if self.pushes:  # control = [ctrl, xfrc_applied (nbody x 6)], the pelvis force set
            xfrc = np.zeros((len(qpos), 1, m.nbody, 6))
            xfrc[:, 0, self._pelvis, :3] = np.asarray(pelvis_force, np.float64).reshape(-1, 3)
            ctrl = np.concatenate([ctrl, xfrc.reshape(len(qpos), 1, -1)], axis=-1)
        state, sens = self._runner.rollout(self._models_for(sl_mass), self._datas, state0, ctrl,
                                           control_spec=self._control_spec, nstep=self.substeps)
        last, s = state[:, -1], sens[:, -1]
        # MuJoCo resets a diverged state (NaN or huge qpos/qvel/qacc) to the model's defaults,
        # time included: report those envs as non-finite, as MJX would, so the episode ends.
        bad = last[:, 0] < START_TIME
        last, s = last.copy(), s.copy()
        last[bad, 1:], s[bad] = np.nan, np.nan
        n = len(C.IMITATION_SITES)
        out = (last[:, 1:1 + m.nq], last[:, 1 + m.nq:1 + m.nq + m.nv],
               s[:, self._pos_slice].reshape(-1, n, 3), s[:, self._quat_slice].reshape(-1, n, 4))
        return tuple(np.asarray(o, np.float32).reshape(lead + o.shape[1:]) for o in out)

    def close(self) -> None:
        self._runner.close()


class NativePhysics:
    """Native MuJoCo stepping called from JAX (``jax.pure_callback``, one host call per
    control step for the whole vmapped batch)."""

    name = "native"

    def __init__(self, robot: Robot, substeps: int, nthread: int | None = None, pushes: bool = False):
        self.host = NativeRollout(robot, substeps, nthread, pushes)
        self._n = len(C.IMITATION_SITES)

    def init(self, qpos, qvel):
        return NativeState(qpos=jnp.asarray(qpos, jnp.float32), qvel=jnp.asarray(qvel, jnp.float32))

    def step(self, pipeline: NativeState, ctrl, sl_mass, pelvis_force=None):
        """One control step (see :class:`NativeRollout`); ``pelvis_force`` (3,) N needs ``pushes``."""
        if (pelvis_force is not None) != self.host.pushes:
            raise ValueError("pelvis_force is given exactly when the backend was built with pushes=True")
        m = self.host.model
        shapes = (jax.ShapeDtypeStruct((m.nq,), jnp.float32), jax.ShapeDtypeStruct((m.nv,), jnp.float32),
                  jax.ShapeDtypeStruct((self._n, 3), jnp.float32),
                  jax.ShapeDtypeStruct((self._n, 4), jnp.float32))
        qpos, qvel, xpos, xquat = jax.pure_callback(
            self.host, shapes, pipeline.qpos, pipeline.qvel, jnp.asarray(ctrl, jnp.float32),
            jnp.asarray(sl_mass, jnp.float32),
            *(() if pelvis_force is None else (jnp.asarray(pelvis_force, jnp.float32),)),
            vmap_method="broadcast_all")
        return NativeState(qpos=qpos, qvel=qvel), {"qpos": qpos, "qvel": qvel, "site_xpos": xpos,
                                                   "site_xquat": xquat}
