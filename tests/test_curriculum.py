"""husls_lib.curriculum: stage boundaries, sampling ranges."""
import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from husls_lib import curriculum as CU


def test_paper_boundaries_every_100M():
    cfg = CU.CurriculumConfig()
    np.testing.assert_array_equal(cfg.boundaries, [100e6, 200e6, 300e6, 400e6])
    assert [int(CU.stage_of(cfg, s)) for s in (0, 99_999_999, 100_000_000, 450_000_000)] == [0, 0, 1, 4]


def test_small_presets_scale_proportionally():
    cfg = CU.CurriculumConfig(total_steps=1000)
    np.testing.assert_array_equal(cfg.boundaries, [200, 400, 600, 800])
    assert int(CU.stage_of(cfg, 799, jnp)) == 3 and int(CU.stage_of(cfg, 800, jnp)) == 4


@pytest.mark.parametrize("stage", range(5))
def test_sampling_stays_in_the_stage(stage):
    cfg = CU.CurriculumConfig(total_steps=500)
    step = stage * 100 + 50
    keys = jax.random.split(jax.random.PRNGKey(stage), 400)
    mass, pose = jax.vmap(lambda k: CU.sample_task(cfg, step, k))(keys)
    lo, hi = cfg.stage_masses[stage]
    assert float(mass.min()) >= lo and float(mass.max()) <= hi
    assert float(mass.max()) - float(mass.min()) > 0.8 * (hi - lo)  # spread over the range
    names = {CU.POSE_NAMES[int(p)] for p in np.asarray(pose)}
    assert names == set(cfg.stage_poses[stage])


def test_final_stage_reaches_19_to_30_kg_and_forward_pose():
    cfg = CU.CurriculumConfig()
    assert cfg.stage_masses[-1] == (19.0, 30.0) and cfg.stage_masses[0][1] <= 1.0
    assert [p[0] for p in cfg.stage_poses[:4]] == list(CU.POSE_NAMES[1:])
    assert CU.pose_table().shape == (len(CU.POSE_NAMES), 14)
    assert len(CU.schedule_table(cfg)) == 5


@pytest.mark.parametrize("kwargs,match", [({"total_steps": 0}, "total_steps"),
                                          ({"stage_masses": ((0, 50),) * 5}, "outside"),
                                          ({"stage_poses": (("wave",),) * 5}, "unknown curriculum pose")])
def test_bad_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CU.CurriculumConfig(**kwargs).validated()


def test_arm_corner_and_push_sampling():
    import jax

    corner = CU.ArmMotionConfig(max_amplitude=0.5, from_stage=1, probability=1.0, corner_share=1.0)
    amp = CU.sample_arm_motion(corner, 0, jax.random.PRNGKey(0))["arm_amp"]
    np.testing.assert_allclose(np.asarray(amp), 0.5)  # every joint at the corner
    plain = CU.ArmMotionConfig(max_amplitude=0.5, from_stage=1, probability=1.0)
    amp = np.asarray(CU.sample_arm_motion(plain, 0, jax.random.PRNGKey(0))["arm_amp"])
    assert amp.min() < 0.4 and amp.max() <= 0.5
    push = CU.PushRandomization(impulse_range=(10.0, 20.0), window=(1.0, 2.0), probability=1.0)
    draws = [CU.sample_push(push, jax.random.PRNGKey(i)) for i in range(50)]
    starts = np.array([int(d["push_start"]) for d in draws])
    impulse = np.array([np.linalg.norm(np.asarray(d["push_force"])) * push.duration for d in draws])
    assert starts.min() >= 50 and starts.max() <= 100
    assert impulse.min() >= 10 - 1e-3 and impulse.max() <= 20 + 1e-3
    assert int(CU.sample_push(CU.PushRandomization(probability=0.0), jax.random.PRNGKey(0))["push_start"]) == -1
    f = np.array([0.0, 50.0, 0.0])
    assert CU.push_force(push, 60, f, 59)[1] == 0 and CU.push_force(push, 60, f, 60)[1] == 50
    assert CU.push_force(push, 60, f, 60 + push.steps)[1] == 0
    with pytest.raises(ValueError, match="impulse_range"):
        CU.PushRandomization(impulse_range=(5.0, 1.0)).validated()
    with pytest.raises(ValueError, match="corner_share"):
        CU.ArmMotionConfig(corner_share=2.0).validated()


def test_named_push_directions_draw_as_the_former_lateral_pushes_did():
    """One direction vocabulary (curriculum.PUSH_DIRECTIONS) for every push: ("y+", "y-") draws the
    forces the former directions="lateral" drew, bit for bit; one name pushes that way only; a run.json
    of the former spelling resumes."""
    from husls_lib import run_folder as RF
    from husls_lib.env import EnvConfig
    from husls_lib.train import TrainConfig

    side = CU.PushRandomization(impulse_range=(60.0, 60.0), window=(1.5, 1.5), probability=1.0, directions=CU.SIDEWAYS)
    for i in range(20):
        key = jax.random.PRNGKey(i)
        new = np.asarray(CU.sample_push(side, key)["push_force"])
        k_d = jax.random.split(key, 4)[3]  # the former formula
        angle = jnp.where(jax.random.uniform(k_d) < 0.5, np.pi / 2, -np.pi / 2)
        old = np.asarray((60.0 / 0.2 * jnp.stack([jnp.cos(angle), jnp.sin(angle), 0.0])).astype(jnp.float32))
        np.testing.assert_array_equal(new, old)
    back = CU.PushRandomization(probability=1.0, directions=("x-",))
    forces = np.array([np.asarray(CU.sample_push(back, jax.random.PRNGKey(i))["push_force"]) for i in range(10)])
    assert (forces[:, 0] < 0).all() and np.abs(forces[:, 1]).max() < 1e-3 * np.abs(forces[:, 0]).min()
    for bad in ("lateral", (), ("y+", "up")):
        with pytest.raises(ValueError, match="directions"):
            CU.PushRandomization(directions=bad).validated()
    env = EnvConfig(variant="sl", push=side)
    meta = {"variant": "sl", "env_config": json.loads(json.dumps(dataclasses.asdict(env))),
            "train_config": {"policy_layers": [8], "value_layers": [8]}}
    meta["env_config"]["push"]["directions"] = "lateral"  # as run.json files before 2026-12-24 spell it
    RF.check_resume(meta, "runs/x", "sl", env, TrainConfig(1000, 1, (8,), (8,)), None)
    meta["env_config"]["push"]["directions"] = "any"
    with pytest.raises(ValueError, match="directions"):
        RF.check_resume(meta, "runs/x", "sl", env, TrainConfig(1000, 1, (8,), (8,)), None)


def test_single_stage_holds_the_final_task():
    cur = CU.single_stage(1000, 5)
    assert cur.n_stages == 1 and cur.stage_masses == (CU.STAGE_MASSES[-1],)
    with pytest.raises(ValueError, match="curriculum stage 6"):
        CU.single_stage(1000, 6)


def test_pose_weights_set_the_draw_frequencies():
    cur = CU.single_stage(1000, 5, (("static_reach", 3.0), ("neutral", 2.0)))
    probs = cur.pose_probabilities()[0]
    assert probs["static_reach"] == pytest.approx(3 / 8) and probs["curriculum_1"] == pytest.approx(1 / 8)  # 3+2+1+1+1
    keys = jax.random.split(jax.random.PRNGKey(0), 20000)
    _, pose = jax.vmap(lambda k: CU.sample_task(cur, 0, k))(keys)
    freq = np.bincount(np.asarray(pose), minlength=len(CU.POSE_NAMES)) / len(keys)
    for i, name in enumerate(CU.POSE_NAMES):
        assert freq[i] == pytest.approx(probs.get(name, 0.0), abs=0.015), name
    # unit weights draw exactly what the unweighted stage draws (shipped runs stay reproducible)
    plain, ones = CU.single_stage(1000, 5), CU.single_stage(1000, 5, (("neutral", 1.0),))
    a = jax.vmap(lambda k: CU.sample_task(plain, 0, k)[1])(keys[:500])
    b = jax.vmap(lambda k: CU.sample_task(ones, 0, k)[1])(keys[:500])
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("weights, match", [
    ((("reach", 2.0),), "unknown pose 'reach'"),
    ((("neutral", 0.0),), "must be a finite number > 0"),
    ((("neutral", 1.0), ("neutral", 2.0)), "appears twice"),
])
def test_bad_pose_weights(weights, match):
    with pytest.raises(ValueError, match=match):
        CU.single_stage(1000, 5, weights)
    with pytest.raises(ValueError, match="no stage samples"):
        CU.single_stage(1000, 1, (("neutral", 2.0),))


def test_heavy_share_draws_the_top_tercile_and_zero_draws_as_before():
    keys = jax.random.split(jax.random.PRNGKey(4), 400)
    draw = lambda cfg: np.asarray(jax.vmap(lambda k: CU.sample_task(cfg, 0, k)[0])(keys))  # noqa: E731
    plain = CU.single_stage(1000, 5)
    np.testing.assert_array_equal(draw(plain), draw(CU.single_stage(1000, 5, heavy_share=0.0)))
    heavy = draw(CU.single_stage(1000, 5, heavy_share=1.0))
    assert heavy.min() >= 30.0 - 11.0 / 3 - 1e-5 and heavy.max() <= 30.0
    half = draw(CU.single_stage(1000, 5, heavy_share=0.5))
    assert 0.55 < np.mean(half >= 30.0 - 11.0 / 3) < 0.8  # 0.5 + 0.5 / 3 = 0.67 expected
    with pytest.raises(ValueError, match="heavy_share"):
        CU.single_stage(1000, 5, heavy_share=1.5)
