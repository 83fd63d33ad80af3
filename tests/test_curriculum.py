"""husls_lib.curriculum: stage boundaries, sampling ranges."""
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
