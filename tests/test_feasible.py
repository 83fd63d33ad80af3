"""The feasibility filter (husls_lib.feasible): arm commands ramped in from the pose and within
Gen3's joint speeds from the first step, in the training env and in the scenario runner."""
import dataclasses

import jax
import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import env as E
from husls_lib import feasible as FE
from husls_lib import scenarios as S
from husls_lib.paths import POLICIES_DIR
from husls_lib.policy_files import load_policy

SPEED = FE.joint_speeds(2)


def test_limit_step_passes_a_feasible_target_bit_for_bit_and_clips_the_rest():
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, 14)
    near = q + rng.uniform(-1, 1, 14) * SPEED * C.CONTROL_DT  # within one step's reach
    v = (near - q) / C.CONTROL_DT * 0.95  # moving already, at nearly that speed
    np.testing.assert_array_equal(FE.limit_step(q, v, near, SPEED)[0], near)
    far = q + 1.0
    out, vel = FE.limit_step(q, np.zeros(14), far, SPEED)  # from rest: the acceleration limit binds
    np.testing.assert_allclose(vel, FE.ACCEL * C.CONTROL_DT)
    np.testing.assert_allclose(out - q, vel * C.CONTROL_DT)
    cruising, vel = FE.limit_step(q, SPEED, far, SPEED)  # at full speed: the speed limit binds
    np.testing.assert_allclose(vel, SPEED)
    jq, jv = FE.limit_step(q, np.zeros(14), far, SPEED, xp=jax.numpy)
    np.testing.assert_allclose(np.asarray(jq), out, atol=1e-6)  # float32


def test_a_sine_started_at_a_random_phase_is_ramped_in_not_jumped_to():
    t = np.arange(500) * C.CONTROL_DT
    q0 = np.zeros(14)
    sine = 0.5 * np.sin(2 * np.pi * 0.38 * t[:, None] + np.linspace(0.5, 3.0, 14))  # starts 0.24-0.5 rad away
    assert FE.speed_ratio(np.vstack([q0, sine])).max() > 15  # as commanded: a jump at t = 0
    cmd = FE.limit_stream(q0, sine, SPEED)
    assert FE.speed_ratio(np.vstack([q0, cmd])).max() <= 1 + 1e-9
    acc = np.abs(np.diff(np.vstack([q0, q0, cmd]), 2, axis=0)).max() / C.CONTROL_DT ** 2
    assert acc <= FE.ACCEL + 1e-6 or np.isclose(acc, np.abs(np.diff(sine, 2, axis=0)).max() / C.CONTROL_DT ** 2)
    assert np.abs(cmd[-100:] - sine[-100:]).max() < 1e-12  # caught up: from then on the sine itself
    fast = 0.5 * np.sin(2 * np.pi * 3.0 * t[:, None]) * np.ones(14)  # 9.4 rad/s asked: the fastest motion toward it
    assert FE.speed_ratio(FE.limit_stream(q0, fast, SPEED)).max() <= 1 + 1e-9
    with pytest.raises(ValueError, match="reset"):
        FE.Limiter()(np.zeros(14))
    with pytest.raises(ValueError, match="speed scale"):
        FE.joint_speeds(2, scale=0.0)


@pytest.fixture(scope="module")
def curriculum():
    return load_policy(POLICIES_DIR / "curriculum")


def _env_rollout(policy, arm_motion, steps=100, seed=3):
    """Arm commands and realised arm joint speeds of one training-env episode (the policy walking)."""
    env = E.WalkEnv(E.EnvConfig(variant="sl", pose="neutral", sl_mass=25.0, arm_motion=arm_motion))
    _, _, info = env.start(jax.random.PRNGKey(seed), 0.0)
    state = env.reset(jax.random.PRNGKey(seed))
    step = jax.jit(env.step)
    idx = env.robot.idx
    cmds, speeds = [np.asarray(info.get("arm_cmd", env.poses[info["pose"]]))], []
    for _ in range(steps):
        state = step(state, policy(state.obs))
        cmds.append(np.asarray(state.info["arm_cmd"]))
        speeds.append(np.abs(np.asarray(state.pipeline_state.qvel)[idx.qvel_arm]) / SPEED)
    return np.asarray(cmds), np.asarray(speeds), env


def test_the_env_filters_its_arm_motion_from_the_first_step(curriculum):
    """The corner at Gen3 speed (every joint 0.5 rad, 0.2-0.39 Hz, random phases): unfiltered, the
    sine's start is a jump the servos chase at several times Gen3's speed; filtered, the command
    stays within the limits from the pose on and the first 0.2 s realise no more than 1.1x.
    (Later the walking itself shakes the arms: held arms realise 0.7-1.0x on their own, so the
    realised speed of any motion is not bounded by the command: docs/methods.md.)"""
    gen3 = CU.ArmMotionConfig(max_amplitude=0.5, freq_range=(0.2, 0.389), from_stage=1, probability=1.0,
                              corner_share=1.0, feasible=True)
    cmds, speeds, env = _env_rollout(curriculum, gen3, steps=30)
    assert FE.speed_ratio(cmds).max() <= 1 + 1e-5  # the command, from the pose on (float32)
    assert speeds[:10].max() <= 1.1, f"realised arm speed {speeds[:10].max():.2f} x Gen3's in the first 0.2 s"
    raw = E.WalkEnv(E.EnvConfig(variant="sl", pose="neutral", sl_mass=25.0,
                                arm_motion=dataclasses.replace(gen3, feasible=False)))
    state = raw.reset(jax.random.PRNGKey(3))
    state = jax.jit(raw.step)(state, curriculum(state.obs))
    jump = np.abs(np.asarray(state.pipeline_state.qvel)[raw.robot.idx.qvel_arm]) / SPEED
    assert jump.max() > 2.0, jump.max()  # what the filter removes
    plain = E.WalkEnv(E.EnvConfig(variant="sl", arm_motion=CU.ArmMotionConfig(from_stage=1, probability=1.0)))
    _, _, info = plain.start(jax.random.PRNGKey(0), 0.0)
    assert "arm_cmd" not in info  # off by default: the shipped recipes' motion, unchanged


def test_the_scenario_runner_filters_every_arm_target_and_off_changes_nothing(curriculum):
    far = np.asarray(CU.pose_table())[CU.POSE_NAMES.index("static_reach")]  # (14,) rad
    hook = lambda trial: far  # noqa: E731  (asks for another pose at once)
    cfg = S.ScenarioConfig(duration=1.0, seeds=(0,))
    on = S.run_trial("neutral", curriculum, 0, S.ScenarioConfig(duration=1.0, seeds=(0,), feasible_arms=True),
                     arm_hook=hook)
    v = on["valid"]
    q0 = S.Trial("neutral", curriculum, 0, cfg).data.qpos[S.setup("neutral", cfg).robot.idx.qpos_arm]
    assert FE.speed_ratio(np.vstack([q0, on["sl_target"][v]])).max() <= 1 + 1e-9
    assert FE.speed_ratio(on["sl_q"][v]).max() <= 1.1
    off = S.run_trial("neutral", curriculum, 0, cfg)
    held = S.run_trial("neutral", curriculum, 0, S.ScenarioConfig(duration=1.0, seeds=(0,), feasible_arms=True))
    np.testing.assert_array_equal(off["qpos"], held["qpos"])  # a held pose is feasible: the same trial


def test_the_filter_acceleration_is_an_option_and_its_default_is_the_shipped_filter(curriculum):
    q, far = np.zeros(14), np.ones(14)
    lim = FE.Limiter(2, accel=FE.ACCEL_MAX)
    lim.reset(q)
    np.testing.assert_allclose(lim(far), SPEED * C.CONTROL_DT)  # from rest straight to full speed
    default = FE.Limiter(2)
    default.reset(q)
    np.testing.assert_allclose(default(far), FE.ACCEL * C.CONTROL_DT ** 2)  # the ramp of ACCEL
    for bad in (0.0, -1.0, np.inf, FE.ACCEL_MAX * 2):
        with pytest.raises(ValueError, match="arm acceleration"):
            FE.Limiter(2, accel=bad)
        with pytest.raises(ValueError, match="arm acceleration"):
            S.ScenarioConfig(arm_accel=bad).validated()
    hook = lambda trial: np.asarray(CU.pose_table())[CU.POSE_NAMES.index("static_reach")]  # noqa: E731
    cfg = S.ScenarioConfig(duration=0.4, seeds=(0,), feasible_arms=True)
    base = S.run_trial("neutral", curriculum, 0, cfg, arm_hook=hook)
    same = S.run_trial("neutral", curriculum, 0, dataclasses.replace(cfg, arm_accel=FE.ACCEL), arm_hook=hook)
    fast = S.run_trial("neutral", curriculum, 0, dataclasses.replace(cfg, arm_accel=50.0), arm_hook=hook)
    np.testing.assert_array_equal(base["sl_target"], same["sl_target"])
    assert np.abs(fast["sl_target"][1] - fast["sl_target"][0]).max() > 2 * np.abs(
        base["sl_target"][1] - base["sl_target"][0]).max()  # it gets up to speed sooner
    assert FE.speed_ratio(fast["sl_target"][fast["valid"]]).max() <= 1 + 1e-9  # still within Gen3's speeds


def test_acceleration_p95_is_the_worst_joints_on_known_paths():
    t = np.arange(101) * C.CONTROL_DT
    qvel = np.stack([2.0 * t, -7.0 * t, np.zeros_like(t)], axis=1)  # constant accelerations 2, -7, 0 rad/s^2
    assert FE.acceleration_p95(qvel) == pytest.approx(7.0)
    qvel[50, 2] = 1.0  # one jerk: two steps of 50 rad/s^2 out of 100 stay above the 95th percentile's reach
    assert FE.acceleration_p95(qvel) == pytest.approx(7.0)
    assert np.isnan(FE.acceleration_p95(qvel[:1]))


def test_speed_along_is_the_joint_speed_lp_on_known_jacobians():
    """feasible.speed_along: a decoupled arm moves along x at its x joint's limit, along the diagonal
    at the slower joint's times sqrt 2, not at all along an axis no joint moves; doubling every
    limit doubles it; a bad shape is refused by name."""
    J, w = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), np.array([2.0, 3.0])
    assert np.isclose(FE.speed_along(J, [1.0, 0.0, 0.0], w), 2.0)
    assert np.isclose(FE.speed_along(J, [-1.0, -1.0, 0.0], w), 2.0 * np.sqrt(2.0))
    assert FE.speed_along(J, [0.0, 0.0, 1.0], w) == 0.0
    J2 = np.array([[0.5, 0.5], [0.0, 0.0], [0.0, 0.0]])  # two joints share x: each at its own limit
    assert np.isclose(FE.speed_along(J2, [1.0, 0.0, 0.0], w), 0.5 * 2 + 0.5 * 3)
    J2[2] = [0.2, -0.2]  # no z: the two must turn alike, the faster held to the slower's limit
    assert np.isclose(FE.speed_along(J2, [1.0, 0.0, 0.0], w), 0.5 * 2 + 0.5 * 2)
    assert np.isclose(FE.speed_along(J2, [1.0, 0.0, 0.0], 2 * w), 2 * FE.speed_along(J2, [1.0, 0.0, 0.0], w))
    with pytest.raises(ValueError, match="must be"):
        FE.speed_along(J, [0.0, 0.0, 0.0], w)


def test_servo_modes_are_sqrt_k_over_i_on_a_known_pendulum():
    """One hinge (rotor inertia 0.2 + armature 0.05 kg m^2): f = sqrt(K / I) / 2 pi; two hinges in a
    chain: the eigenvalues of M^-1 K, lowest first, below the first joint's alone."""
    import mujoco

    xml = """<mujoco><worldbody><body><joint name="a" type="hinge" axis="0 0 1" armature="0.05"/>
      <geom type="sphere" size="0.01" mass="0"/><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.2"/>
      <body pos="0.5 0 0"><joint name="b" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="2" diaginertia="0.01 0.01 0.01"/></body></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    alone = FE.servo_modes(m, np.zeros(m.nq), [0], [400.0])
    inertia = 0.2 + 0.05 + 2 * 0.5 ** 2 + 0.01  # the second body moves with the first when b is held
    np.testing.assert_allclose(alone, [np.sqrt(400.0 / inertia) / (2 * np.pi)], rtol=1e-9)
    both = FE.servo_modes(m, np.zeros(m.nq), [0, 1], [400.0, 50.0])
    assert both.shape == (2,) and both[0] < alone[0] < both[1]


def test_train_takes_the_filter_as_an_option():
    from husls_lib import train as T
    run = T.RunConfig(out="runs/x", arm_motion=0.5, feasible_arms=True)
    assert run.arm_motion_config().feasible and "--feasible-arms" in run.command()
    with pytest.raises(ValueError, match="feasible_arms has no effect without arm_motion"):
        T.RunConfig(out="runs/x", feasible_arms=True).validated()


def test_reach_and_return_is_min_jerk_within_gen3_speed_one_arm_at_a_time():
    assert CU.min_jerk(0.0) == 0.0 and CU.min_jerk(1.0) == 1.0 and CU.min_jerk(2.0) == 1.0
    delta = np.r_[np.linspace(0.2, 1.2, 7), np.zeros(7)]
    t = np.arange(0, 10, C.CONTROL_DT)
    off = np.stack([CU.reach_offset(delta, 1.5, 1.0, x, SPEED) for x in t])
    T = CU.reach_duration(delta, SPEED)
    assert FE.speed_ratio(off).max() <= 1.0 + 1e-3  # min-jerk peak 1.875 |delta| / T, at the limit
    assert np.allclose(off[t < 1.5], 0) and np.allclose(off[(t > 1.5 + T) & (t < 2.5 + T)], delta)
    assert np.allclose(off[t > 2.5 + 2 * T], 0) and np.allclose(off[:, 7:], 0)  # back; the other arm still
    env = E.WalkEnv(E.EnvConfig(variant="sl", arm_motion=EV_REACH))
    _, _, info = env.start(jax.random.PRNGKey(1), 0.0)
    assert float(info["reach"]) == 1.0 and float(jax.numpy.abs(info["arm_amp"]).max()) == 0.0
    q = np.stack([np.asarray(env.arm_targets(dict(info, t=jax.numpy.asarray(i)))) for i in range(500)])
    moved = np.abs(q - q[0]).max(axis=0) > 1e-6
    arm = int(info["reach_arm"])
    assert moved[7 * arm:7 * arm + 7].any() and not moved[7 * (1 - arm):7 * (2 - arm)].any()
    np.testing.assert_allclose(q[-1], q[0], atol=1e-6)


EV_REACH = CU.ArmMotionConfig(from_stage=1, probability=1.0, reach_share=1.0, feasible=True)


def test_the_new_envelope_conditions_run_in_evaluate_with_feasible_arm_paths(curriculum):
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB
    cfg = WB.EvalConfig(episodes=2, duration=6.0)
    for condition in ("arm_gen3_feasible", "reach_return"):
        run = EV.run_env_episodes(curriculum, condition, cfg, batch=2)
        env = E.WalkEnv(E.EnvConfig(variant="sl"))
        arm = np.asarray(run["qpos"])[:, :, env.robot.idx.qpos_arm]
        assert arm.shape[:2] == (2, 301) and np.abs(arm - arm[:, :1]).max() > 0.1, condition  # the arms moved
        row = WB.summarize(WB.episode_stats(run), condition, cfg)
        assert set(row["pass"]) == {"survival"}, condition


def test_the_envelope_is_judged_per_mass_tercile_on_both_models(curriculum):
    """A condition that holds at 19-22.7 kg and falls at 26.3-30 kg fails the bar, though its
    pooled survival would pass; each bin is judged on survival and gait."""
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB
    cfg = WB.EvalConfig(episodes=6, duration=4.0, envelope_physics=("training", "full_contact"))
    run = EV.run_env_episodes(curriculum, "reach_return", cfg, batch=6)
    stats = WB.episode_stats(run)
    bins = WB.mass_bin_rows(run, stats, cfg)
    assert [b["mass_kg"] for b in bins] == [[19.0, 22 + 2 / 3], [22 + 2 / 3, 26 + 1 / 3], [26 + 1 / 3, 30.0]]
    assert sum(b["episodes"] for b in bins) == 6
    for b in bins:
        assert b["episodes"] == 0 or set(b["pass"]) == {"survival", "flight", "touchdowns", "grf"}
    heavy = np.asarray(run["sl_mass"]) >= 26 + 1 / 3
    stats["completed"] = ~heavy  # the heavy bin falls, the rest walk
    if heavy.any() and (~heavy).any():
        row = WB.summarize(stats, "reach_return", cfg, None, WB.mass_bin_rows(run, stats, cfg))
        assert not row["meets_bar"] and not row["pass"]["survival 26.3-30.0 kg"]
    rows, _ = EV.bar_rows(curriculum, ["reach_return"], dataclasses.replace(cfg, episodes=2, duration=1.0))
    assert [r["physics"] for r in rows] == ["training", "full_contact"]
    with pytest.raises(ValueError, match="envelope_physics"):
        WB.EvalConfig(envelope_physics=("mjx",)).validated()


def test_every_envelope_arm_condition_is_a_motion_gen3_can_make_from_the_first_step(curriculum):
    """Each envelope condition that moves the arms, as ``evaluate`` builds it (19-30 kg, distinct
    starts): the realised arm joint speed over the ramp-in (the first 0.1 s) stays <= 1.1x Gen3's
    limits; the stress test ``arm_corner_gen3`` (the same sines unfiltered) jumps past 1.5x, which is
    why it left the bar. (Later the walking swings the compliant wrist servos: 0.8-1.2x with the arms
    held, up to 2.3x under the filtered sines at 30 kg, with the command at 1.0x: docs/methods.md.)"""
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB

    qadr = E.WalkEnv(E.EnvConfig(variant="sl")).robot.idx.qpos_arm
    cfg = WB.EvalConfig(episodes=2, duration=0.2, cross_physics=())
    peak = {}
    for cond in [c for c in WB.ENVELOPE if WB.condition_spec(c)[2] != "push"] + ["arm_corner_gen3"]:
        q = EV.run_env_episodes(curriculum, cond, cfg)["qpos"][:, :6, qadr]  # (E, 6, 14): t = 0..0.1 s
        peak[cond] = float(max(FE.speed_ratio(e).max() for e in q))
    assert set(peak) == {"arm_gen3_feasible", "reach_return", "arm_corner_gen3"}
    assert all(peak[c] <= 1.1 for c in WB.ENVELOPE if c in peak), peak
    assert peak["arm_corner_gen3"] > 1.5, peak
