"""husls_lib.fanout: Ray tasks give the serial path's numbers (a local Ray with 2 CPUs)."""
import json

import numpy as np
import pytest

from husls_lib import fanout as FO
from husls_lib import scenarios as S
from husls_lib import feasible as FE
from husls_lib import recording as RC
from husls_lib import train as T
from husls_lib import policy_files as PF
from husls_lib.policy_files import POLICIES_DIR


@pytest.fixture(scope="module")
def local_ray():
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_ray_map_keeps_item_order(local_ray):
    from husls_lib.analysis import iqm  # a library function: the workers import it by name

    items = [([k, 2 * k, 10 * k, 0],) for k in range(7)]
    assert FO.ray_map(iqm, items) == [iqm(*a) for a in items]


def test_scenario_trials_as_ray_tasks_give_the_same_numbers(local_ray):
    cfg = S.ScenarioConfig(duration=0.4, seeds=(0, 1, 2))
    one = S.run_scenario("neutral_balanced", POLICIES_DIR / "curriculum", cfg, progress=False)
    ray = S.run_scenario("neutral_balanced", POLICIES_DIR / "curriculum", cfg, progress=False, ray=True, workers=2)
    for k in RC.FIELDS + RC.OPTIONAL_FIELDS + FE.LIMIT_FIELDS + ("fell", "start_frame"):
        np.testing.assert_array_equal(one[k], ray[k], err_msg=k)
    assert one["meta"] == ray["meta"]
    with pytest.raises(ValueError, match="ray needs the policy as a folder"):
        S.run_scenario("neutral", lambda o: o, cfg, ray=True)


def test_training_seeds_as_ray_tasks_equal_serial_runs(local_ray, tmp_path):
    run = T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "ray" / "b"))
    assert [(r.seed, r.out) for r in T.seed_runs(run, (0, 3))] == [(0, run.out + "_s0"), (3, run.out + "_s3")]
    metas = T.train_seeds(run, seeds=(3,))  # one seed keeps the test short; each seed is its own task
    assert [m["seed"] for m in metas] == [3] and (tmp_path / "ray" / "b_s3" / "run.json").is_file()
    serial = T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(tmp_path / "serial"), seed=3),
                     progress=False)
    ray_meta = json.loads((tmp_path / "ray" / "b_s3" / "run.json").read_text())
    assert ray_meta["final_step"] == serial["final_step"] and ray_meta["seed"] == 3
    a, b = PF.read_log(tmp_path / "ray" / "b_s3"), PF.read_log(tmp_path / "serial")
    for col in ("env_steps", "mean_episode_return", "mean_episode_length", "term_site_pos"):
        np.testing.assert_array_equal(a[col], b[col])  # the same training, update by update
    obs = np.random.default_rng(0).normal(size=(3, 59)).astype(np.float32)
    np.testing.assert_array_equal(np.asarray(PF.load_policy(tmp_path / "ray" / "b_s3")(obs)),
                                  np.asarray(PF.load_policy(tmp_path / "serial")(obs)))
    with pytest.raises(ValueError, match="distinct seeds"):
        T.seed_runs(run, (1, 1))
