"""husls_lib.bundle: a numpy-only policy that acts as load_policy does."""
import subprocess
import sys

import jax
import numpy as np
import pytest

from husls_lib import bundle as BU
from husls_lib import env as E
from husls_lib import export as EX
from husls_lib import policy_files as PF
from husls_lib.paths import POLICIES_DIR


@pytest.mark.parametrize("name", ["baseline", "curriculum"])
def test_bundle_matches_load_policy_on_recorded_observations(name, tmp_path):
    policy_dir = POLICIES_DIR / name
    out = EX.export(policy_dir, tmp_path / name)
    ref = PF.load_policy(policy_dir)
    env = E.WalkEnv(E.EnvConfig(variant="baseline" if name == "baseline" else "sl", sl_mass=25.0))
    run = E.make_rollout(env, ref, 499)
    obs = np.concatenate([run(jax.random.PRNGKey(k))["obs"] for k in (0, 1)])  # 1000 recorded
    assert obs.shape == (1000, env.observation_size)
    ours = BU.load(out)(obs)
    np.testing.assert_allclose(ours, np.asarray(jax.jit(ref)(obs)), atol=1e-6)
    assert BU.load(out).meta["observation_size"] == sum(n for _, n in BU.load(out).meta["observation_blocks"])
    with pytest.raises(ValueError, match="takes"):
        BU.load(out)(obs[:, :10])


def test_bundle_needs_no_jax(tmp_path):
    out = EX.export(POLICIES_DIR / "baseline", tmp_path / "b")
    code = ("import sys, numpy as np; from husls_lib import bundle; p = bundle.load(sys.argv[1]); "
            "a = p(np.zeros(59)); assert a.shape == (11,); "
            "assert not {'jax', 'brax', 'flax'} & set(sys.modules), sorted(m for m in sys.modules if 'jax' in m); print('ok')")
    r = subprocess.run([sys.executable, "-c", code, str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-2000:]
    with pytest.raises(FileNotFoundError, match="no policy bundle"):
        BU.load(tmp_path)
