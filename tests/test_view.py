"""husls_lib.view: key handling, headless recording in the scenario runner's format."""
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from husls_lib import figures as F  # noqa: E402
from husls_lib import scenarios as S  # noqa: E402
from husls_lib import recording as RC  # noqa: E402
from husls_lib import view as V  # noqa: E402
from husls_lib.paths import POLICIES_DIR  # noqa: E402
from husls_lib.policy_files import load_policy  # noqa: E402


def test_keys_toggle_streams_reset_and_pause():
    r = V.Recorder()
    assert r.key(ord("C")) == "CoM trajectory on" and r.on == {"C"}
    assert r.key(ord("c")) == "CoM trajectory off" and r.on == set()
    assert r.key(ord("A")) == "everything on" and r.on == set(V.STREAMS)
    assert "foot GRF" in r.status() and "CoM-CoS distance" in r.status()
    assert r.key(ord("A")) == "everything off" and r.status().startswith("recording: nothing")
    assert r.key(ord("R")) == "reset" and r.reset_requested
    assert r.key(ord("P")) == "paused" and "PAUSED" in r.status() and r.key(ord("P")) == "running"
    assert r.key(ord("Z")) is None and r.key(265) is None  # an arrow key


@pytest.mark.parametrize("scenario, policy", [(name, sc.policy) for name, sc in S.SCENARIO_TABLE.items()])
def test_headless_recording_is_a_scenario_result_figures_draw(scenario, policy, tmp_path):
    trial = S.Trial(scenario, load_policy(POLICIES_DIR / policy), 0, S.ScenarioConfig(seeds=(0,)))
    res = V.record_headless(trial, V.Recorder(on=set(V.STREAMS)), seconds=1.0)
    path = RC.save_results(res, tmp_path / f"{scenario}.npz")
    back = RC.load_results(path)
    assert back["com"].shape == (1, 50, 3) and back["valid"].all() and back["meta"]["recorded_streams"] == list("CDFT")
    ref = S.run_trial(scenario, load_policy(POLICIES_DIR / policy), 0, S.ScenarioConfig(duration=1.0, seeds=(0,)))
    np.testing.assert_allclose(back["com"][0], ref["com"], atol=1e-9)  # the viewer's loop is the runner's
    F.grf_phase_plane({scenario: back})
    F.torque_demand({scenario: back}, {a: 100.0 for a in back["meta"]["actuators"]})


def test_streams_that_are_off_are_nan():
    trial = S.Trial("baseline", load_policy(POLICIES_DIR / "baseline"), 0, S.ScenarioConfig(seeds=(0,)))
    res = V.record_headless(trial, V.Recorder(on={"F"}), seconds=0.2)
    assert np.isfinite(res["grf_z"]).all() and np.isnan(res["tau"]).all() and np.isnan(res["cos"]).all()
    assert np.isfinite(res["qpos"]).all()  # always kept (for videos)


def test_cli_without_a_display_says_so():
    env = {"PATH": "/usr/bin:/bin", "HOME": "/tmp", "MUJOCO_GL": "egl"}
    r = subprocess.run([sys.executable, "-m", "husls_lib.view", "--policy", str(POLICIES_DIR / "baseline")],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 2 and "no display" in r.stdout and "--headless" in r.stdout
    r = subprocess.run([sys.executable, "-m", "husls_lib.view", "--policy", str(POLICIES_DIR / "baseline"),
                        "--scenario", "neutral"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 2 and "needs a 'sl' policy" in r.stderr


def test_recording_path_names_the_file_it_writes(tmp_path):
    from husls_lib import view as V

    assert V.recording_path(tmp_path / "rec.npz", "neutral") == tmp_path / "rec.npz"
    assert V.recording_path(tmp_path / "folder", "neutral") == tmp_path / "folder" / "neutral.npz"
    assert V.recording_path(None, "baseline").name == "baseline.npz"
