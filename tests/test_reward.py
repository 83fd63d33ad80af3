"""husls_lib.reward: thesis weights, perfect tracking = maximum, analytic values."""
import dataclasses

import numpy as np
import pytest

from husls_lib import quat as Q
from husls_lib import reward as RW

CFG = RW.RewardConfig()


def _features(rng, s=8, j=11):
    return {"joint_pos": rng.normal(size=j), "joint_vel": rng.normal(size=j),
            "site_pos": rng.normal(size=(s, 3)), "site_quat": Q.normalize(rng.normal(size=(s, 4))),
            "site_vel": rng.normal(size=(s, 3)), "root_yaw": rng.uniform(-3, 3),
            "root_vel": rng.normal(size=2)}


def test_weights_are_the_thesis_table():
    assert (CFG.w_joint_pos, CFG.w_joint_vel, CFG.w_site_pos, CFG.w_site_quat, CFG.w_site_vel,
            CFG.w_survival, CFG.w_fall) == (0.05, 0.01, 0.1, 0.05, 0.01, 5.0, 4.0)


def test_perfect_tracking_gives_each_maximum():
    f = _features(np.random.default_rng(0))
    terms = RW.reward_terms(f, f, fell=0.0)
    assert terms["joint_pos"] == pytest.approx(0.05) and terms["joint_vel"] == pytest.approx(0.01)
    assert terms["site_pos"] == pytest.approx(0.1) and terms["site_quat"] == pytest.approx(0.05)
    assert terms["site_vel"] == pytest.approx(0.01)
    assert terms["survival"] == 5.0 and terms["fall"] == 0.0
    assert terms["root"] == 0.0  # ours, off by default (thesis)
    assert RW.total(terms) == pytest.approx(5.22)


def test_known_deviation_gives_the_analytic_value():
    rng = np.random.default_rng(1)
    ref = _features(rng)
    sim = dict(ref)
    sim["joint_pos"] = ref["joint_pos"] + 0.1            # 11 joints x 0.1 rad
    sim["site_pos"] = ref["site_pos"] + [0.05, 0.0, 0.0]  # 8 sites x 5 cm
    sim["site_quat"] = Q.mul(ref["site_quat"], Q.from_axis_angle(np.array([0.2, 0.0, 0.0])))
    terms = RW.reward_terms(sim, ref, fell=0.0)
    assert terms["joint_pos"] == pytest.approx(0.05 * np.exp(-5.0 * 11 * 0.01))
    assert terms["site_pos"] == pytest.approx(0.1 * np.exp(-40.0 * 8 * 0.0025))
    assert terms["site_quat"] == pytest.approx(0.05 * np.exp(-2.0 * 8 * 0.04), rel=1e-6)
    assert terms["joint_vel"] == pytest.approx(0.01)  # untouched terms stay at their maximum


def test_fall_step_pays_the_penalty_and_no_survival():
    f = _features(np.random.default_rng(2))
    terms = RW.reward_terms(f, f, fell=1.0)
    assert terms["survival"] == 0.0 and terms["fall"] == -4.0


def test_terms_work_in_jax():
    import jax
    import jax.numpy as jnp

    rng = np.random.default_rng(3)
    sim, ref = _features(rng), _features(rng)
    ours = jax.jit(lambda a, b: RW.reward_terms(a, b, 0.0, xp=jnp))(sim, ref)
    theirs = RW.reward_terms(sim, ref, 0.0)
    for k in theirs:
        assert float(ours[k]) == pytest.approx(float(theirs[k]), rel=1e-5, abs=1e-7)


def test_root_term_heading_wraps_and_velocity():
    cfg = RW.RewardConfig(w_root=2.0)
    f = _features(np.random.default_rng(3))
    ref = dict(f, root_yaw=np.pi - 0.1)
    sim = dict(f, root_yaw=-np.pi + 0.1, root_vel=f["root_vel"] + [0.3, 0.0])  # 0.2 rad across +-pi
    expected = 2.0 * np.exp(-cfg.alpha_root_yaw * 0.04) * np.exp(-cfg.alpha_root_vel * 0.09)
    assert RW.reward_terms(sim, ref, 0.0, cfg)["root"] == pytest.approx(expected)
    assert RW.reward_terms(ref, ref, 0.0, cfg)["root"] == pytest.approx(2.0)


def test_locomujoco_kernel_term_by_term_on_hand_computed_errors():
    """LocoMuJoCo's MimicReward: w exp(-alpha mean(squared error)) with alpha 10/2/100/10/0.1."""
    cfg = RW.locomujoco_config()
    assert cfg.kernel == "mean" and (cfg.w_joint_pos, cfg.w_site_pos) == (0.05, 0.1)
    ref = _features(np.random.default_rng(1))
    sim = {k: np.array(v, dtype=float, copy=True) for k, v in ref.items()}
    sim["joint_pos"] = ref["joint_pos"] + 0.1                    # mean sq err 0.01
    sim["joint_vel"] = ref["joint_vel"] + np.r_[np.ones(1), np.zeros(10)]  # mean 1/11
    sim["site_pos"] = ref["site_pos"] + np.r_[0.05, 0.0, 0.0]    # mean over 24 values: 0.0025/3
    sim["site_vel"] = ref["site_vel"] + 1.0                      # mean 1
    turn = Q.from_axis_angle(np.array([0.2, 0.0, 0.0]))          # 0.2 rad about x per site
    sim["site_quat"] = Q.mul(ref["site_quat"], np.broadcast_to(turn, ref["site_quat"].shape))
    t = RW.reward_terms(sim, ref, 0.0, cfg)
    assert t["joint_pos"] == pytest.approx(0.05 * np.exp(-10 * 0.01))
    assert t["joint_vel"] == pytest.approx(0.01 * np.exp(-2 * 1 / 11))
    assert t["site_pos"] == pytest.approx(0.1 * np.exp(-100 * 0.0025 / 3))
    assert t["site_quat"] == pytest.approx(0.05 * np.exp(-10 * 0.04), rel=1e-6)
    assert t["site_vel"] == pytest.approx(0.01 * np.exp(-0.1 * 1.0))
    ours = RW.reward_terms(sim, ref, 0.0, CFG)  # sum kernel: the same errors summed
    assert ours["joint_pos"] == pytest.approx(0.05 * np.exp(-CFG.alpha_joint_pos * 11 * 0.01))


def test_reward_config_validation():
    with pytest.raises(ValueError, match="unknown reward kernel 'max'"):
        RW.RewardConfig(kernel="max").validated()
    with pytest.raises(ValueError, match="w_root nan"):
        RW.RewardConfig(w_root=float("nan")).validated()


def test_the_term_table_drives_weights_log_columns_and_evaluation():
    """Every row has its weight field; the log columns and the walking bar's imitation terms
    follow the table; reward_terms gives exactly its rows, weighted and signed."""
    from husls_lib import evaluate as EV
    from husls_lib.policy_files import log_columns

    fields = {f.name for f in dataclasses.fields(RW.RewardConfig)}
    assert all(f"w_{t.name}" in fields for t in RW.REWARD_TERMS)
    assert [c for c in log_columns() if c.startswith("term_")] == [f"term_{t}" for t in RW.TERMS]
    assert EV.IMITATION_TERMS == tuple(t.name for t in RW.REWARD_TERMS if t.imitation) == (
        "joint_pos", "joint_vel", "site_pos", "site_quat", "site_vel")
    cfg = RW.RewardConfig(w_root=1.5)
    sim = {"joint_pos": np.zeros(11), "joint_vel": np.zeros(11), "site_pos": np.zeros((8, 3)),
           "site_quat": np.tile([1.0, 0, 0, 0], (8, 1)), "site_vel": np.zeros((8, 3)), "root_yaw": 0.0,
           "root_vel": np.zeros(2)}
    terms = RW.reward_terms(sim, sim, 1.0, cfg)  # perfect tracking, on the step it falls
    assert list(terms) == list(RW.TERMS)
    assert terms["fall"] == -cfg.w_fall and terms["survival"] == 0.0 and terms["root"] == 1.5
    assert terms["joint_pos"] == cfg.w_joint_pos and RW.total(terms) == pytest.approx(
        cfg.w_joint_pos + cfg.w_joint_vel + cfg.w_site_pos + cfg.w_site_quat + cfg.w_site_vel + 1.5 - cfg.w_fall)
