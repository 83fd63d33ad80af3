"""husls_lib.reference: LAFAN CSV loader, resampling, FK features, generator validation."""
import dataclasses

import mujoco
import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib import reference as ref
from husls_lib.reference import files, generator, validation
from husls_lib.robot import build_robot


def _row(root=(0, 0, 1), quat_xyzw=(0, 0, 0, 1), joints=None):
    joints = np.zeros(19) if joints is None else joints
    return ",".join(str(v) for v in (*root, *quat_xyzw, *joints))


def _write(tmp_path, rows, name="clip.csv"):
    path = tmp_path / name
    path.write_text("\n".join(rows) + "\n")
    return path


# -------------------------------------------------------------------------- loader --
def test_load_csv_converts_quaternion_and_joint_order(tmp_path):
    joints = np.arange(19) / 100.0
    s = np.sin(0.25)
    path = _write(tmp_path, [_row((1, 2, 1.03), (0, 0, s, np.cos(0.25)), joints),
                             _row((1.1, 2, 1.03), (0, 0, s, np.cos(0.25)), joints)])
    clip = ref.load_csv(path)
    assert clip.n_frames == 2 and clip.fps == 30.0
    np.testing.assert_allclose(clip.root_quat[0], [np.cos(0.25), 0, 0, s])  # w x y z
    assert clip.joint("left_knee")[0] == pytest.approx(0.03)
    assert clip.joint("torso")[0] == pytest.approx(0.10)
    assert clip.joint("right_elbow")[0] == pytest.approx(0.18)
    with pytest.raises(ValueError, match="unknown joint 'knee'"):
        clip.joint("knee")


@pytest.mark.parametrize("bad_row,match", [
    ("1,2,3", r"row 2 has 3 columns, expected 26"),
    (_row().replace("0,0,1,", "0,abc,1,", 1), r"row 2 has non-numeric value 'abc'"),
    (_row().replace("0,0,1,", "0,nan,1,", 1), r"row 2, column 2 is not finite"),
    (_row().replace("0,0,1,", "inf,0,1,", 1), r"row 2, column 1 is not finite"),
    (_row(quat_xyzw=(0, 0, 0, 0)), r"row 2 has a zero root quaternion"),
    (_row(quat_xyzw=(0, 0, 0, 2)), r"row 2 has a root quaternion of norm 2"),
    (_row(root=(0, 0, 5)), r"row 2 has root height 5 m"),
    (_row(joints=np.r_[0, 0, 0, 100.0, np.zeros(15)]), r"row 2, joint left_knee = 100 rad is outside"),
])
def test_load_csv_rejects_malformed_rows(tmp_path, bad_row, match):
    path = _write(tmp_path, [_row(), bad_row, _row()])
    with pytest.raises(ValueError, match=match) as err:
        ref.load_csv(path)
    assert str(path) in str(err.value)


def test_load_csv_refuses_binary_files_and_bad_fps(tmp_path):
    path = tmp_path / "bin.csv"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="bin.csv is not a UTF-8 text CSV"):
        ref.load_csv(path)
    good = _write(tmp_path, [_row(), _row()])
    for fps in (float("inf"), 0.0, float("nan"), -30.0):
        with pytest.raises(ValueError, match="fps .* must be a finite number > 0"):
            ref.load_csv(good, fps=fps)


def test_load_csv_needs_two_frames_and_a_file(tmp_path):
    with pytest.raises(ValueError, match="1 frame"):
        ref.load_csv(_write(tmp_path, [_row()]))
    with pytest.raises(FileNotFoundError, match="nope.csv"):
        ref.load_csv(tmp_path / "nope.csv")


def test_write_then_load_round_trips(tmp_path):
    rng = np.random.default_rng(0)
    lim = ref.lafan.joint_limits()  # a plausible clip: root near 1 m, joints inside their ranges
    clip = ref.Clip(30.0, rng.normal(size=(5, 3)) * 0.1 + [0, 0, 1], Q.normalize(rng.normal(size=(5, 4))),
                    rng.uniform(lim[:, 0], lim[:, 1], size=(5, 19)))
    back = ref.load_csv(ref.write_csv(tmp_path / "c.csv", clip))
    np.testing.assert_allclose(back.root_pos, clip.root_pos, atol=1e-7)
    np.testing.assert_allclose(np.abs(np.sum(back.root_quat * clip.root_quat, 1)), 1, atol=1e-7)
    np.testing.assert_allclose(back.joint_pos, clip.joint_pos, atol=1e-7)


# ----------------------------------------------------------------------- resampling --
def _analytic_clip(fps=30.0, seconds=2.0, yaw_rate=0.7, speed=1.2):
    t = np.arange(int(seconds * fps) + 1) / fps
    joints = np.zeros((len(t), 19))
    joints[:, 3] = 0.5 + 0.3 * np.sin(2 * np.pi * 1.0 * t)  # left knee
    root = np.stack([speed * t, np.zeros_like(t), np.full_like(t, 1.0)], 1)
    quat = Q.from_euler_xyz(np.zeros_like(t), np.zeros_like(t), yaw_rate * t)
    return ref.Clip(fps, root, quat, joints), t


def test_resample_keeps_analytic_motion():
    clip, _ = _analytic_clip()
    out = ref.resample(clip, 50.0)
    t = np.arange(out.n_frames) / 50.0
    assert out.n_frames == 101 and out.fps == 50.0
    np.testing.assert_allclose(out.root_pos[:, 0], 1.2 * t, atol=1e-12)  # linear is exact
    _, _, yaw = Q.to_euler_xyz(out.root_quat)
    np.testing.assert_allclose(yaw, 0.7 * t, atol=1e-9)  # slerp is exact at constant rate
    # Linear interpolation of a 1 Hz sine at 30 fps: error <= (dt^2/8) max|q''|
    bound = (1 / 30) ** 2 / 8 * 0.3 * (2 * np.pi) ** 2
    err = np.abs(out.joint("left_knee") - (0.5 + 0.3 * np.sin(2 * np.pi * t)))
    assert err.max() <= bound + 1e-12 and err.max() > 0


def test_build_reference_velocities_match_analytic():
    clip, _ = _analytic_clip()
    r = ref.build_reference(clip, dt=0.02)
    t = np.arange(r.n_frames) * 0.02
    inner = slice(1, -1)
    np.testing.assert_allclose(r.qvel[inner, 0], 1.2, atol=1e-9)
    np.testing.assert_allclose(r.qvel[inner, 5], 0.7, atol=1e-9)  # body-frame yaw rate
    np.testing.assert_allclose(r.qvel[inner, 3:5], 0, atol=1e-9)
    knee = C.H1_POLICY_JOINTS.index("left_knee")
    expected = 0.3 * 2 * np.pi * np.cos(2 * np.pi * t)
    assert np.abs(r.joint_vel[inner, knee] - expected[inner]).max() < 0.06  # FD + interp error


def test_bad_rates():
    clip, _ = _analytic_clip()
    with pytest.raises(ValueError, match="fps 0"):
        ref.resample(clip, 0)
    with pytest.raises(ValueError, match="dt -1"):
        ref.build_reference(clip, dt=-1)


# --------------------------------------------------------------------- FK features --
@pytest.fixture(scope="module")
def shipped():
    return files.load_default()


def test_site_features_match_mujoco_on_the_sl_model(shipped):
    """Relative site features from the baseline FK equal MuJoCo's on the SL variant."""
    robot = build_robot("sl")
    model, data = robot.model, mujoco.MjData(robot.model)
    for i in (0, 7, 23):
        frame = shipped.frame(i)
        data.qpos[:] = robot.stand_qpos()
        data.qpos[np.r_[0:7, robot.idx.qpos_policy]] = frame["qpos"]
        mujoco.mj_kinematics(model, data)
        ids = [robot.idx.sites[k] for k in ref.SITE_KEYS]
        pos = data.site_xpos[ids]
        quat = np.array([Q.normalize(_mat2quat(data.site_xmat[s])) for s in ids])
        rel_pos, rel_quat = ref.relative_site_features(pos, quat, ref.SITE_KEYS.index("torso"))
        np.testing.assert_allclose(rel_pos, frame["site_pos"], atol=1e-9)
        np.testing.assert_allclose(Q.angle_between(rel_quat, frame["site_quat"]), 0, atol=1e-6)
        # rotating back by the torso orientation gives the world offsets
        torso = ids[ref.SITE_KEYS.index("torso")]
        world = pos - data.site_xpos[torso]
        np.testing.assert_allclose(world @ data.site_xmat[torso].reshape(3, 3), rel_pos, atol=1e-9)


def _mat2quat(mat):
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, mat)
    return q


def test_site_velocity_is_derivative_of_site_position(shipped):
    fd = (np.roll(shipped.site_pos, -1, 0) - np.roll(shipped.site_pos, 1, 0)) / (2 * shipped.dt)
    np.testing.assert_allclose(shipped.site_vel, fd, atol=1e-9)
    assert np.abs(shipped.site_vel).max() > 1.0  # feet do move relative to the torso


def test_com_is_mujoco_com(shipped):
    robot = build_robot("baseline")
    data = mujoco.MjData(robot.model)
    data.qpos[np.r_[0:7, robot.idx.qpos_policy]] = shipped.qpos[5]
    mujoco.mj_forward(robot.model, data)
    np.testing.assert_allclose(shipped.com[5], data.subtree_com[0], atol=1e-9)


# --------------------------------------------------------------- Reference object --
def test_loop_has_no_jump_at_the_seam(shipped):
    assert shipped.loop and shipped.n_frames == 40 and shipped.duration == pytest.approx(0.8)
    last, wrap = shipped.frame(shipped.n_frames - 1), shipped.frame(shipped.n_frames)
    first = shipped.frame(0)
    np.testing.assert_allclose(wrap["qpos"][:3], first["qpos"][:3] + shipped.cycle_shift)
    np.testing.assert_allclose(wrap["qpos"][7:], first["qpos"][7:])
    seam = np.abs(wrap["qpos"][7:] - last["qpos"][7:]).max()
    interior = np.abs(np.diff(shipped.joint_pos, axis=0)).max()
    assert seam <= 1.05 * interior
    np.testing.assert_allclose(shipped.frame(-1)["qpos"][:3],
                               last["qpos"][:3] - shipped.cycle_shift)


def test_frame_lookup_in_jax(shipped):
    import jax
    import jax.numpy as jnp

    f = jax.jit(lambda i: shipped.frame(i, xp=jnp))
    for i in (0, 13, 41, 95):
        ours, theirs = f(i), shipped.frame(i)
        for key in theirs:
            np.testing.assert_allclose(np.asarray(ours[key]), theirs[key], atol=1e-5)
    assert int(shipped.frame_index(0.5)) == 20 and int(shipped.frame_index(1.25)) == 10


def test_qpos_at_matches_frame_lookup(shipped):
    frames = np.array([[0, 13, 41], [95, 200, -7]])
    got = shipped.qpos_at(frames)
    assert got.shape == (2, 3, 18)
    for idx in np.ndindex(frames.shape):
        np.testing.assert_allclose(got[idx], shipped.frame(int(frames[idx]))["qpos"], atol=1e-12)
    with pytest.raises(ValueError, match="integers"):
        shipped.qpos_at(np.array([0.5]))


def test_reference_save_load(tmp_path, shipped):
    path = shipped.save(tmp_path / "r.npz")
    back = ref.Reference.load(path)
    np.testing.assert_array_equal(back.qpos, shipped.qpos)
    assert back.loop and back.source == shipped.source
    with np.load(path, allow_pickle=False) as z:  # plain arrays, no pickle
        assert "meta" in z.files
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="not a husls reference file"):
        ref.Reference.load(tmp_path / "other.npz")
    with pytest.raises(FileNotFoundError, match="husls_lib.reference generate"):
        files.load_default(tmp_path / "missing.npz")


# ------------------------------------------------------------------------ generator --
def test_preview_control_tracks_the_zmp():
    cfg = generator.GaitConfig()
    plan = generator.plan_gait(cfg)
    com, _, zmp = generator.preview_track(plan.zmp, 1 / cfg.rate, cfg.com_height,
                                          int(cfg.preview * cfg.rate))
    s = slice(plan.cycle_start, plan.cycle_start + plan.cycle_frames)
    assert np.abs(zmp[s] - plan.zmp[s]).max() < 0.025  # ZMP stays near the foot centre
    assert np.abs(com[s, 1]).max() < np.abs(plan.zmp[s, 1]).max()  # CoM sways less than ZMP
    assert np.mean(np.diff(com[s, 0])) * cfg.rate == pytest.approx(cfg.speed, rel=0.02)


def test_gait_plan_matches_the_spec():
    cfg = generator.GaitConfig()
    plan = generator.plan_gait(cfg)
    assert 0.10 <= cfg.double_support <= 0.20 and cfg.cycle == 0.8
    s = slice(plan.cycle_start, plan.cycle_start + plan.cycle_frames)
    both = plan.contact[s].all(axis=1).mean()
    assert both == pytest.approx(cfg.double_support, abs=0.02)
    assert plan.feet[:, :, 2].max() == pytest.approx(cfg.swing_height + 0, abs=0.03)
    np.testing.assert_allclose(np.abs(plan.feet[s][..., 1]).max(), cfg.foot_y, atol=1e-9)


@pytest.mark.parametrize("kwargs,match", [({"double_support": 1.2}, "double_support"),
                                          ({"n_cycles": 1}, "n_cycles"),
                                          ({"speed": 0.0}, "speed"),
                                          ({"cycle": 0.8123}, "whole number")])
def test_gait_config_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(generator.GaitConfig(), **kwargs).validated()


@pytest.fixture(scope="module")
def generated():
    walk = generator.generate_walk(generator.GaitConfig())
    cycle, full = files.make_references(walk)
    return walk, cycle, full


def test_generator_passes_its_validation(generated):
    walk, cycle, full = generated
    report = validation.validate(walk, cycle, full, replay_seconds=2.0)
    failed = [k for k, ok in report["passed"].items() if not ok]
    assert not failed, validation.format_report(report)
    assert report["pd_replay_steps"] >= 10  # dynamic plausibility: stays up a while
    assert "PD replay" in validation.format_report(report)


def test_shipped_csv_is_what_the_command_writes(generated):
    """data/reference/h1_walk.csv was written by `python -m husls_lib.reference generate`."""
    walk, cycle, _ = generated
    shipped_clip = ref.load_csv(files.DATA_DIR / files.CSV_NAME)
    regenerated = walk.clip(fps=30.0)
    np.testing.assert_allclose(shipped_clip.joint_pos, regenerated.joint_pos, atol=1e-6)
    np.testing.assert_allclose(shipped_clip.root_pos, regenerated.root_pos, atol=1e-6)
    np.testing.assert_allclose(files.load_default().qpos, cycle.qpos, atol=1e-6)


def test_loader_round_trips_the_generated_csv(generated):
    """CSV (30 fps) -> loader -> 50 Hz matches the generator's own 50 Hz frames."""
    walk, _, full = generated
    loaded = ref.build_reference(ref.load_csv(files.DATA_DIR / files.CSV_NAME), dt=0.02)
    n = min(loaded.n_frames, full.n_frames)
    assert abs(loaded.n_frames - full.n_frames) <= 1
    err = np.abs(loaded.joint_pos[:n] - full.joint_pos[:n])
    # Only the 30 fps linear-interpolation error remains: <= dt^2/8 max|q''| (~0.05 rad in
    # the swing knee), and far smaller on average.
    assert err.max() < 0.06 and err.mean() < 0.005
    assert np.abs(loaded.qpos[:n, :3] - full.qpos[:n, :3]).max() < 0.005


def test_shipped_validation_is_what_the_command_reports(generated):
    """Every number h1_walk.json (and so the README and `reference report`) quotes is what
    `python -m husls_lib.reference generate` computes today."""
    import json

    walk, cycle, full = generated
    shipped = json.loads((files.DATA_DIR / files.META_NAME).read_text())
    now = validation.validate(walk, cycle, full, replay_seconds=10.0)
    assert shipped["command"] == files.COMMAND + " --out data/reference"
    for key, value in now.items():
        if isinstance(value, dict):
            for k, v in value.items():
                assert shipped["validation"][key][k] == pytest.approx(v, rel=1e-3, abs=1e-6), (key, k)
        else:
            assert shipped["validation"][key] == pytest.approx(value, rel=1e-3, abs=1e-6), key
    assert shipped["validation"]["pd_replay_seconds"] == now["pd_replay_seconds"]  # exact: whole steps


def test_matching_data_files_are_kept(generated, tmp_path):
    walk, cycle, _ = generated
    clip = walk.clip(fps=30.0)
    assert files.difference_to_files(tmp_path, ref.lafan.clip_rows(clip), cycle) is None  # nothing there
    ref.lafan.write_csv(tmp_path / files.CSV_NAME, clip)
    cycle.save(tmp_path / files.CYCLE_NAME)
    rows = np.round(ref.lafan.clip_rows(clip), 8)
    assert files.difference_to_files(tmp_path, rows, cycle) <= files.KEEP_TOLERANCE
    rows[3, 8] += 0.01  # one joint angle off by 0.01 rad: rewritten, not kept
    assert files.difference_to_files(tmp_path, rows, cycle) == pytest.approx(0.01, rel=1e-4)
