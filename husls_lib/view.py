"""Watch a policy walk in a scenario and record what you choose, as the thesis's own tools did.

    python -m husls_lib.view --policy data/policies/curriculum --scenario neutral_balanced
    python -m husls_lib.view --policy data/policies/baseline --scenario baseline --headless \\
        --seconds 10 --out runs/view/baseline.npz [--record C T F D] [--html runs/view/baseline.html]
    python -m husls_lib.view --recording runs/view/baseline.npz --html runs/view/baseline.html

Keys in the viewer (the thesis's ``exp_info.py`` set, plus two):

==== ===================================================================
C    record the CoM trajectory on/off
T    record all joint torques on/off
F    record each foot's vertical GRF on/off
D    record the CoM-CoS distance (CoM, CoS, d) on/off
A    record everything on/off
R    reset the trial to its start (keeps what was recorded)
P    pause / resume (space is the MuJoCo viewer's own pause)
==== ===================================================================

The recording is the scenario runner's ``.npz`` (:func:`husls_lib.recording.save_results`,
one trial), so :mod:`husls_lib.metrics` and :mod:`husls_lib.figures` read it; streams that were
off at a step are NaN there. It is written when the window closes (or after ``--seconds``
headless). On a machine with no display the window cannot open: use ``--headless``.
``--html`` also writes an offline HTML replay of it (:mod:`husls_lib.replay`: scrub, turn the
robot round, CoM/CoS/support polygon/GRF drawn in); ``--recording`` replays a recording that
exists (the scenario runner's, a push trial's) with no policy run.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

from husls_lib import balance as B
from husls_lib import balancers as BL
from husls_lib import commands as CM
from husls_lib import curriculum as CU
from husls_lib import constants as C
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import push as PU
from husls_lib import replay as RL
from husls_lib import scenarios as S
from husls_lib import recording as RC

# key -> stream names it toggles; "A" toggles all
STREAMS: dict[str, tuple[str, ...]] = {
    "C": ("com",),
    "T": ("tau", "sl_tau"),
    "F": ("grf_z", "contact", "phase"),
    "D": ("com", "cos", "d_xy"),
}
KEY_NAMES = {"C": "CoM trajectory", "T": "joint torques", "F": "foot GRF", "D": "CoM-CoS distance"}
ALWAYS = ("time", "base_pos", "base_quat", "qpos", "qvel", "sl_q", "sl_target", "d_cmd", "valid", "push_force")


@dataclasses.dataclass
class Recorder:
    """Which streams record (keys C/T/F/D/A toggle them) and what was recorded, per control step."""
    on: set = dataclasses.field(default_factory=set)   # keys of the streams recording now
    rows: list = dataclasses.field(default_factory=list)
    paused: bool = False
    reset_requested: bool = False

    def key(self, keycode: int) -> str | None:
        """Handle one key (GLFW key code = the upper-case ASCII code); returns what it did."""
        k = chr(keycode).upper() if 0 < keycode < 256 else ""
        if k in STREAMS:
            self.on ^= {k}
            return f"{KEY_NAMES[k]} {'on' if k in self.on else 'off'}"
        if k == "A":
            self.on = set() if self.on == set(STREAMS) else set(STREAMS)
            return "everything " + ("on" if self.on else "off")
        if k == "R":
            self.reset_requested = True
            return "reset"
        if k == "P":
            self.paused = not self.paused
            return "paused" if self.paused else "running"
        return None

    def status(self) -> str:
        """The viewer's status line: what is recording."""
        rec = ", ".join(KEY_NAMES[k] for k in STREAMS if k in self.on) or "nothing"
        return f"recording: {rec} | {len(self.rows)} steps" + (" | PAUSED" if self.paused else "")

    def add(self, step: dict) -> None:
        """Keep one control step (a :func:`husls_lib.scenarios.run_trial`-style row); streams
        that are off are stored as NaN (``contact`` as False, ``phase`` as -1)."""
        keep = set(ALWAYS) | {f for k in self.on for f in STREAMS[k]}
        row = {}
        for name, v in step.items():
            v = np.asarray(v)
            if name in keep:
                row[name] = v
            elif v.dtype == bool:
                row[name] = np.zeros_like(v)
            elif np.issubdtype(v.dtype, np.integer):
                row[name] = np.full_like(v, -1)
            else:
                row[name] = np.full(v.shape, np.nan)
        self.rows.append(row)

    def result(self, trial) -> dict:
        """The recording as a scenario-runner result with one trial (seeds axis of length 1)."""
        if not self.rows:
            raise ValueError("nothing was recorded")
        out = {k: np.stack([r[k] for r in self.rows])[None] for k in self.rows[0]}
        out.update(fell=np.array([trial.fall_step >= 0]), fall_step=np.array([trial.fall_step]),
                   start_frame=np.array([trial.k0]), seeds=np.array([trial.seed]),
                   body_weight=np.asarray(B.body_weight(trial.robot.model)))
        sc = S.get_scenario(trial.scenario)
        out["meta"] = {"scenario": trial.scenario, "pose": trial.pose, "thesis_name": sc.thesis,
                       "duration_s": len(self.rows) * C.CONTROL_DT, "sl_mass_kg": trial.mass, "control_dt_s": C.CONTROL_DT,
                       "seeds": [trial.seed], "recorded_streams": sorted(self.on),
                       "balancer": None if trial.balancer is None else dataclasses.asdict(trial.cfg.balance),
                       "actuators": [trial.robot.model.actuator(i).name for i in range(trial.robot.model.nu)]}
        return out


def step_row(trial, est) -> dict:
    """One recorded control step of ``trial`` (the fields of :func:`husls_lib.scenarios.run_trial`)."""
    rec = RC.empty_record(1, trial.robot.model, len(trial.robot.idx.qpos_arm) or len(C.SL_ARM_JOINTS))
    RC.record_step(rec, 0, trial.robot, trial.data, est, trial.d_cmd)
    return {k: v[0] for k, v in rec.items()}


def record_headless(trial, recorder: Recorder, seconds: float) -> dict:
    """Step ``trial`` for ``seconds`` (or until it ends) recording into ``recorder``."""
    for _ in range(int(round(seconds / C.CONTROL_DT))):
        est = trial.step()
        if est is None:
            break
        recorder.add(step_row(trial, est))
        if trial.done:
            break
    return recorder.result(trial)


def record_push(cmd: "ViewCommand", recorder: Recorder) -> dict:
    """A headless recording of one pushed trial (:func:`husls_lib.push.run_push_trial`, run
    for ``cmd.seconds``); adds the ``push_force`` stream ((T, 3) N) and ``meta.push``."""
    push = PU.PushConfig(impulse=cmd.push, direction=cmd.push_direction).validated()
    cfg = dataclasses.replace(cmd.scenario_config(), duration=cmd.seconds)
    seen = {}

    def on_step(trial, est, force):
        seen["trial"] = trial
        recorder.add(dict(step_row(trial, est), push_force=force))
    PU.run_push_trial(cmd.scenario, PF.load_any(cmd.policy), cmd.seed, push, cfg, on_step=on_step)
    if "trial" not in seen:
        raise ValueError(f"the push trial of {cmd.policy} in {cmd.scenario!r} ended before its first step")
    out = recorder.result(seen["trial"])
    out["meta"]["push"] = dataclasses.asdict(push)
    return out


def has_display() -> bool:
    """True where a window can open (not a headless Linux machine)."""
    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def run_viewer(trial, recorder: Recorder, out: Path) -> None:
    """The interactive window (``mujoco.viewer.launch_passive``) in real time; keys as in the
    module docstring; writes the recording to ``out`` when the window closes."""
    import mujoco.viewer

    def on_key(keycode):
        said = recorder.key(keycode)
        if said:
            print(said, flush=True)

    with mujoco.viewer.launch_passive(trial.robot.model, trial.data, key_callback=on_key) as viewer:
        while viewer.is_running():
            t0 = time.time()
            if recorder.reset_requested:
                trial.reset()
                recorder.reset_requested = False
                viewer.cam.lookat[:] = trial.data.qpos[:3]
            if not recorder.paused and not trial.done:
                est = trial.step()
                if est is not None and recorder.on:
                    recorder.add(step_row(trial, est))
            if hasattr(viewer, "set_texts"):
                viewer.set_texts((None, None, recorder.status(), "C T F D A: record  R: reset  P: pause"))
            viewer.sync()
            time.sleep(max(0.0, C.CONTROL_DT - (time.time() - t0)))
    if recorder.rows:
        RC.save_results(recorder.result(trial), out)
        print(f"recording ({len(recorder.rows)} steps) -> {out}")


def recording_path(out, scenario: str) -> Path:
    """Where a recording goes: ``out`` if it names an ``.npz`` file, else ``out/<scenario>.npz``
    (``None``: ``runs/view/<scenario>.npz``)."""
    if out is None:
        return P.RUNS_DIR / "view" / f"{scenario}.npz"
    out = Path(out)
    return out if out.suffix == ".npz" else out / f"{scenario}.npz"


@dataclasses.dataclass(frozen=True)
class ViewCommand:
    """Everything ``python -m husls_lib.view`` takes (the CLI and the repeat line derive from it)."""
    policy: str | None = CM.option(None, "policy folder (data/policies/<name>); not with --recording", path=True,
                                   always=True)
    scenario: str = CM.option("baseline", "the scenario cell")
    seed: int = CM.option(0, "start phase (as in the scenario runner)", low=0)
    headless: bool = CM.option(False, "no window: record --seconds and exit")
    seconds: float = CM.option(10.0, "headless: s to record")
    record: tuple | None = CM.option(None, "streams recording from the start, as the viewer's keys (A: all; None: "
                                     "headless all, window none)", nargs="*", choices=sorted([*STREAMS, "A"]))
    out: str | None = CM.option(None, "recording .npz, or a folder for <scenario>.npz (None: runs/view/<scenario>.npz)",
                                path=True)
    controller: str = CM.option("thesis", "arm controller of a balanced cell (husls_lib.balancers)")
    html: str | None = CM.option(None, "also write an offline HTML replay of the recording here (.html)", path=True)
    recording: str | None = CM.option(None, "replay this recording .npz (with --html; no policy runs)", path=True)
    trial: int = CM.option(0, "which trial of --recording to replay (row of its seeds axis)", low=0)
    push: float | None = CM.option(None, "headless: record a push trial of this impulse (N s; husls_lib.push's "
                                   "protocol, its earliest time and phase)", low=0, high=1000)
    push_direction: str = CM.option("y+", "world direction of --push", choices=sorted(CU.PUSH_DIRECTIONS))

    def scenario_config(self):

        return S.ScenarioConfig(seeds=(self.seed,), controller=BL.ArmControlConfig(self.controller)).validated()

    def validated(self) -> "ViewCommand":
        """``ValueError`` naming the bad value; nothing runs."""
        if self.html is not None:
            RL.check_html_path(self.html)
        if self.recording is not None:
            if self.html is None or self.policy is not None:
                raise ValueError(f"--recording {self.recording!r} replays a recording: give --html OUT.html and no --policy")
            return self
        if self.policy is None:
            raise ValueError("--policy is required (or --recording PATH --html OUT.html to replay a recording)")
        if self.push is not None and not self.headless:
            raise ValueError(f"--push {self.push!r} records a push trial: add --headless")
        sc = S.get_scenario(self.scenario)
        if not (np.isfinite(self.seconds) and 0 < self.seconds <= 3600):
            raise ValueError(f"--seconds {self.seconds!r} must be in (0, 3600]")
        variant = PF.policy_variant(self.policy)
        if variant != sc.variant:
            raise ValueError(f"scenario {self.scenario!r} needs a {sc.variant!r} policy; {self.policy} is {variant!r}")
        self.scenario_config()
        P.check_output(recording_path(self.out, self.scenario).parent)
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.view", self)


def main() -> None:
    """The command line: ``python -m husls_lib.view --help``."""
    CM.run_cli("python -m husls_lib.view", ViewCommand, run_command, CM.summary(__doc__),
               epilog=CM.details(__doc__))


def run_command(cmd: ViewCommand) -> None:
    """Run a :class:`ViewCommand`: the interactive viewer, or a headless recording."""
    cmd = cmd.validated()
    if cmd.recording is not None:
        print(f"replay of trial {cmd.trial} of {cmd.recording} -> {RL.write_replay(cmd.recording, cmd.html, RL.ReplayConfig(cmd.trial))}")
        return
    out = recording_path(cmd.out, cmd.scenario)
    if not cmd.headless and not has_display():
        print("no display here: use --headless --seconds S --out PATH to record without a window")
        sys.exit(2)
    record = set(STREAMS) if cmd.record and "A" in cmd.record else set(cmd.record or ())
    recorder = Recorder(on=record if cmd.record is not None else (set(STREAMS) if cmd.headless else set()))
    if cmd.push is not None:
        RC.save_results(record_push(cmd, recorder), out)
        print(f"recorded a {cmd.push:g} N s {cmd.push_direction} push trial ({len(recorder.rows)} steps) -> {out}")
    else:
        trial = S.Trial(cmd.scenario, PF.load_any(cmd.policy), cmd.seed, cmd.scenario_config())
        if cmd.headless:
            RC.save_results(record_headless(trial, recorder, cmd.seconds), out)
            print(f"recorded {len(recorder.rows)} steps ({recorder.status()}) -> {out}")
        else:
            run_viewer(trial, recorder, out)
    if cmd.html is not None and recorder.rows:  # what this run recorded (not an older file at --out)
        print(f"replay -> {RL.write_replay(out, cmd.html)}")


if __name__ == "__main__":
    main()
