"""husls_lib.evaluate: per-episode numbers on known paths, conditions, end to end."""
import dataclasses
import json

import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import evaluate as EV
from husls_lib import walking_bar as WB
from husls_lib import paths as P
from husls_lib import quat as Q
from husls_lib import train as T
from husls_lib import policy_files as PF

CFG = WB.EvalConfig(episodes=3, duration=0.4)


def _path(yaw_rate=0.0, lateral=0.0, speed=1.0, n=501):
    """A synthetic root path: reference along +x at 1 m/s, robot at ``speed`` with drift."""
    t = np.arange(n) * C.CONTROL_DT
    ref = np.zeros((1, n, 18))
    ref[0, :, 0] = t
    ref[0, :, 3] = 1.0
    qpos = np.zeros((1, n, 32))
    qpos[0, :, 0] = speed * t
    qpos[0, :, 1] = lateral * t / t[-1]
    qpos[0, :, 3:7] = Q.from_euler_xyz(0.0 * t, 0.0 * t, yaw_rate * t)
    return {"qpos": qpos, "ref_qpos": ref, "alive": np.ones((1, n), bool), "qadr": np.arange(18)}


def test_straight_path_at_reference_speed_passes():
    s = WB.episode_stats(_path())
    row = WB.summarize(s, "baseline")
    assert row["speed_error"] == pytest.approx(0.0, abs=1e-9)
    assert row["max_heading_change_deg"] == pytest.approx(0.0, abs=1e-6)
    assert row["max_lateral_drift_m"] == pytest.approx(0.0, abs=1e-9)
    assert row["meets_bar"]


def test_turning_drifting_slow_path_fails_each_bar():
    s = WB.episode_stats(_path(yaw_rate=np.radians(3.0), lateral=2.0, speed=0.5))
    row = WB.summarize(s, "baseline")
    assert row["max_heading_change_deg"] == pytest.approx(30.0, rel=1e-3)
    assert row["max_lateral_drift_m"] == pytest.approx(2.0, rel=1e-6)
    assert row["speed_error"] == pytest.approx(0.5, rel=1e-6)
    assert not any(row["pass"][k] for k in ("speed", "heading", "drift"))


def test_fallen_episode_counts_against_survival():
    run = _path()
    run["alive"][0, 100:] = False
    s = WB.episode_stats(run)
    assert not s["completed"][0] and s["fall_time_s"][0] == pytest.approx(2.0)
    row = WB.summarize(s, "baseline")
    assert row["completed_fraction"] == 0.0 and not row["meets_bar"]


def test_bad_condition_and_config():
    with pytest.raises(ValueError, match="unknown condition 'moon'"):
        EV.run_episodes(lambda o: o[..., :11] * 0, "moon", CFG)
    with pytest.raises(ValueError, match="episodes"):
        WB.EvalConfig(episodes=0).validated()
    with pytest.raises(FileNotFoundError, match="run.json"):
        PF.policy_variant("/nonexistent/policy")


def test_zero_policy_episodes_have_the_right_shapes():
    run = EV.run_episodes(lambda o: o[..., :11] * 0.0, "static_reach", CFG)
    assert run["qpos"].shape == (3, 21, 32) and run["alive"].shape == (3, 21)
    assert ((run["sl_mass"] >= 19.0) & (run["sl_mass"] <= 30.0)).all()
    assert len(set(run["frame0"].tolist())) > 1  # random reference phases
    np.testing.assert_allclose(run["qpos"][:, 0, :2], run["ref_qpos"][:, 0, :2], atol=1e-5)


def test_evaluate_end_to_end_on_a_smoke_policy(tmp_path):
    T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path)), progress=False)
    result = EV.evaluate(tmp_path, CFG, progress=False, out=tmp_path / "ev")
    saved = json.loads((tmp_path / "ev" / EV.EVAL_NAME).read_text())
    assert saved["variant"] == "baseline" and [r["condition"] for r in saved["conditions"]] == ["baseline"]
    row = result["conditions"][0]
    assert 0 <= row["completed_fraction"] <= 1
    for k in ("flight_fraction", "double_support_fraction", "touchdown_rate_hz", "term_means"):
        assert k in saved["conditions"][0]
    assert set(row["pass"]) >= {"survival", "flight", "touchdowns", "grf", "joint_rms"}
    assert (tmp_path / "ev" / EV.VIDEO_NAME).stat().st_size > 1000
    assert "baseline" in WB.format_table(result["conditions"])
    with pytest.raises(ValueError, match="shipped folder"):  # a quick look never writes data/
        EV.evaluate(tmp_path, CFG, progress=False, out=EV.P.POLICIES_DIR / "baseline")
    with pytest.raises(ValueError, match="needs a 'sl' policy"):
        EV.evaluate(tmp_path, CFG, progress=False, out=tmp_path / "ev", conditions=["neutral"])


def test_baseline_rms_constant_is_the_shipped_baseline_evaluation():
    saved = json.loads((EV.P.POLICIES_DIR / "baseline" / EV.EVAL_NAME).read_text())
    rms = next(r["joint_rms_rad"] for r in saved["conditions"] if r["condition"] == "baseline")
    assert WB.BASELINE_POLICY_JOINT_RMS == pytest.approx(rms, abs=5e-4)


def _gait(kind, seconds):
    """Contact (T, 2) at 50 Hz: a walk (0.8 s cycle, 60 % stance, feet half a cycle apart) or
    a hop (both feet together, 0.4 s cycle, half airborne)."""
    i = np.arange(int(round(seconds / C.CONTROL_DT)))
    if kind == "walk":
        return np.stack([i % 40 < 24, (i + 20) % 40 < 24], axis=1)
    return np.stack([i % 20 < 10, i % 20 < 10], axis=1)


def _gait_run(kind, n_eps=3, bw=1000.0):
    """A synthetic recorded condition: GRFs from the synthetic contact of test_metrics."""
    c = _gait(kind, seconds=10.0)  # as long as an episode: the window edges cost < 5 %
    grf = np.where(c, 0.6 * bw, 0.0)[None].repeat(n_eps, 0)
    ref = type("Ref", (), {"contact": _gait("walk", seconds=0.8), "dt": C.CONTROL_DT, "loop": True})()
    return {"grf_z": grf, "gait_alive": np.ones(grf.shape[:2], bool), "body_weight": np.full(n_eps, bw),
            "terms": {"joint_pos": np.full(grf.shape[:2], 0.04)}, "reference": ref}


def test_gait_bar_passes_a_walk_and_fails_a_hop():
    walk, hop = WB.gait_stats(_gait_run("walk")), WB.gait_stats(_gait_run("hop"))
    assert walk["reference_touchdown_rate_hz"] == pytest.approx(1.25)
    assert walk["flight_fraction"] == 0.0 and walk["touchdown_rate_hz"] == pytest.approx(1.25, rel=0.05)
    assert hop["flight_fraction"] == pytest.approx(0.5) and hop["grf_samples_dropped"] > 0
    assert walk["term_means"]["joint_pos"] == pytest.approx(0.04)
    s = WB.episode_stats(_path())
    ok, bad = WB.summarize(s, "baseline", gait=walk), WB.summarize(s, "baseline", gait=hop)
    assert ok["pass"]["flight"] and ok["pass"]["touchdowns"]
    assert not bad["pass"]["flight"] and not bad["pass"]["touchdowns"] and not bad["meets_bar"]



def test_balancer_conditions_use_the_configured_balancer():
    """``EvalConfig.balancer_variant``/``balancer_gain`` set the law and base gain of the balancer
    conditions (here the sweep's sagittal pick), and the repeat command names them."""
    from husls_lib import commands as CM

    cfg = WB.EvalConfig(episodes=1, duration=0.2, balancer_variant="sagittal", balancer_gain=0.2, cross_physics=())
    run = EV.run_balancer_episodes(PF.load_policy(P.POLICIES_DIR / "curriculum"), "balancer_4x", cfg)
    assert run["balancer_gain"] == pytest.approx(0.8)
    cmd = EV.eval_command("data/policies/curriculum", cfg, "runs/x", ["balancer_4x"])
    assert "--balancer sagittal --balancer-gain 0.2" in cmd and "--conditions balancer_4x" in cmd
    assert "--balancer" not in EV.eval_command("data/policies/curriculum", WB.EvalConfig(), "runs/x")
    back = CM.parse_command(EV.EvaluateCommand, cmd)
    assert back.eval_config() == dataclasses.replace(cfg, episodes=back.episodes, duration=back.duration)
    assert back == CM.parse_command(EV.EvaluateCommand, back.command())  # the repeat line round-trips
    assert cfg.balancer().axes == "x"


def test_envelope_conditions_ask_for_survival_only():
    assert set(WB.ENVELOPE) <= set(WB.conditions_for("sl")) and not set(WB.ENVELOPE) & set(WB.conditions_for("baseline"))
    n = 10
    stats = {"completed": np.array([True] * 9 + [False]), "speed": np.full(n, 5.0), "ref_speed": np.ones(n),
             "heading_change_deg": np.full(n, 90.0), "lateral_drift_m": np.full(n, 3.0),
             "joint_rms_rad": np.full(n, 1.0), "fall_time_s": np.full(n, np.nan)}
    row = WB.summarize(stats, "push_lateral", WB.EvalConfig())
    assert row["pass"] == {"survival": True} and row["meets_bar"]  # 9/10, the gait far off: still passes
    stats["completed"][0] = False
    assert not WB.summarize(stats, "reach_return", WB.EvalConfig())["meets_bar"]  # 8/10
    assert not WB.summarize(stats, "neutral", WB.EvalConfig())["meets_bar"]
    stress = WB.summarize(stats, "arm_corner", WB.EvalConfig())  # outside the bar: reported, not judged
    assert stress["stress"] and stress["pass"] == {} and stress["completed"] == 8
    rows = [{"condition": "neutral", "meets_bar": True}, {"condition": "reach_return", "meets_bar": False}]
    assert WB.bar_parts(rows) == {"meets_walking_bar": True, "meets_envelope": False}
    assert WB.bar_parts(rows[:1]) == {"meets_walking_bar": True, "meets_envelope": None}
    assert WB.bar_parts([dict(rows[0], meets_bar=False)] + rows[1:])["meets_walking_bar"] is False
    cfg = WB.EvalConfig(episodes=1, duration=1.0)
    with pytest.raises(ValueError, match="does not fit in episodes of 1 s"):
        EV.run_env_episodes(lambda o: np.zeros(11), "push_lateral", cfg)


def test_the_gen3_corner_stays_within_gen3_speeds_and_the_fast_one_does_not():
    from husls_lib import constants as C

    cfg = WB.EvalConfig()
    peak = lambda m: 2 * np.pi * m.max_amplitude * np.asarray(m.freq_range)  # rad/s at low, high Hz
    assert peak(cfg.arm_corner_gen3)[1] <= min(C.GEN3_SPEED_LIMITS) + 1e-9
    assert peak(cfg.arm_corner)[0] > max(C.GEN3_SPEED_LIMITS)  # even its slowest sine is too fast
    assert cfg.arm_corner_gen3.max_amplitude == cfg.arm_corner.max_amplitude == 0.5
    assert WB.condition_spec("arm_corner_gen3") == ("sl", "neutral", "corner_gen3")
    assert dataclasses.replace(cfg.arm_gen3_feasible, feasible=False) == cfg.arm_corner_gen3  # one thing changed


def test_corner_demand_is_the_commanded_motions_inverse_dynamics():
    """Still arms put no horizontal force on the trunk and need only their gravity torque; the
    demand grows with the band (inertial terms ~ f^2: 4x the frequency, several times the torque
    and >10x the force); bad sizes are refused."""
    still = EV.corner_demand((1.0, 2.0), amplitude=0.0, draws=2, duration=0.2)
    assert max(still["trunk_force_n"]) < 1e-6 and 0 < still["torque_over_gen3"][1] < 3
    slow = EV.corner_demand((0.25, 0.5), draws=4, duration=2.0)
    fast = EV.corner_demand((1.0, 2.0), draws=4, duration=2.0)
    assert fast["torque_over_gen3"][1] > 3 * slow["torque_over_gen3"][1]
    assert fast["trunk_force_n"][1] > 10 * slow["trunk_force_n"][1] > 0
    assert slow["torque_over_gen3"][0] <= slow["torque_over_gen3"][1] <= slow["torque_over_gen3"][2]
    for kw in (dict(draws=0), dict(dt=0.0), dict(duration=-1.0)):
        with pytest.raises(ValueError, match="draws"):
            EV.corner_demand((1.0, 2.0), **kw)
    with pytest.raises(ValueError, match="freq_range"):
        EV.corner_demand((2.0, 1.0))


def test_corner_bands_run_the_corner_per_band(tmp_path, capsys):
    """--corner-bands: one row per band, its peak speeds (2 pi f a) against Gen3's, the corner run at
    that band (a still policy: the arms' motion alone does not topple the robot in 0.3 s), and the
    repeat line; malformed bands and a baseline policy are refused."""
    from husls_lib import constants as C

    cmd = EV.EvaluateCommand(policy=str(P.POLICIES_DIR / "curriculum"), episodes=2, duration=0.3, seed=1000,
                             out=str(tmp_path / "b"), corner_bands=("0.2:0.39", "1:2"))
    out = EV.run_command(cmd)["corner_bands"]
    assert [r["band_hz"] for r in out] == [[0.2, 0.39], [1.0, 2.0]]
    assert out[1]["peak_speed_rad_s"] == pytest.approx([np.pi * 1.0, np.pi * 2.0])  # a = 0.5 rad
    assert out[0]["over_gen3"][1] == pytest.approx(np.pi * 0.39 / min(C.GEN3_SPEED_LIMITS))
    assert all(r["episodes"] == 2 and 0 <= r["completed"] <= 2 for r in out)
    assert out[1]["torque_over_gen3"][1] > out[0]["torque_over_gen3"][1]  # corner_demand per band
    saved = json.loads((tmp_path / "b" / "corner_bands.json").read_text())
    assert saved["seed"] == 1000 and "--corner-bands 0.2:0.39 1:2" in saved["command"] and "--seed 1000" in saved["command"]
    assert "1-2" in capsys.readouterr().out
    assert not WB.EvalConfig(seed=1000).full_size  # only the bar's seeds 0-99 ship
    for kw, says in ((dict(corner_bands=("1-2",)), "must read LOW:HIGH"),
                     (dict(corner_bands=("0:1",)), "freq_range"),
                     (dict(corner_bands=("1:2",), policy=str(P.POLICIES_DIR / "baseline")), "needs an sl policy"),
                     (dict(corner_bands=("1:2",), conditions=("neutral",)), "drop --conditions")):
        with pytest.raises(ValueError, match=says):
            dataclasses.replace(cmd, **kw).validated()


def test_a_new_evaluation_file_is_read_by_the_shipping_check():
    """An evaluation.json written today (nested configs: arm motions, the push) is parsed, and a
    quick look is refused as one."""
    result = {"config": json.loads(json.dumps(dataclasses.asdict(WB.EvalConfig(episodes=8, duration=2.0)))),
              "variant": "sl", "conditions": [], "cross_physics": []}
    with pytest.raises(ValueError, match="quick look"):
        EV.check_evaluation(result, "runs/eval/x/evaluation.json")
