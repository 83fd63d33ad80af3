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


SHIPPED_BUNDLES = sorted(p.parent.name for p in POLICIES_DIR.glob("*/bundle"))


def test_every_shipped_bundle_carries_its_onnx():
    assert SHIPPED_BUNDLES and all((POLICIES_DIR / n / "bundle" / EX.ONNX).is_file() for n in SHIPPED_BUNDLES)


@pytest.mark.parametrize("name", SHIPPED_BUNDLES)
def test_the_onnx_policy_is_the_bundle(name):
    """policy.onnx passes onnx.checker, records the bundle it was built from, and onnx's reference
    evaluator and onnxruntime both give the bundle's actions within 1e-5 on 1000 observations."""
    import onnx
    from onnx.reference import ReferenceEvaluator

    folder = POLICIES_DIR / name / "bundle"
    model = onnx.load(str(folder / EX.ONNX))
    onnx.checker.check_model(model, full_check=True)
    assert [i.name for i in model.graph.input] == ["obs"] and [o.name for o in model.graph.output] == ["action"]
    bundle = BU.load(folder)
    assert EX.onnx_source_digest(folder / EX.ONNX) == bundle.meta["npz_sha256"]
    rng = np.random.default_rng(3)
    mean, std = bundle.arrays["obs_mean"], bundle.arrays["obs_std"]
    obs = mean + std * rng.normal(size=(1000, len(mean)))
    want = bundle(obs)
    ref = ReferenceEvaluator(model).run(None, {"obs": obs.astype(np.float32)})[0]
    np.testing.assert_allclose(ref, want, atol=1e-5)
    np.testing.assert_allclose(EX.onnx_policy(folder / EX.ONNX)(obs), want, atol=1e-5)
    assert EX.onnx_policy(folder / EX.ONNX)(obs[0]).shape == (bundle.meta["action_size"],)


def test_an_onnx_policy_walks_a_cell_as_the_package_does():
    """The shipped baseline driven by onnxruntime walks the baseline cell as the numpy bundle does:
    neither falls, and the CoM paths agree to millimetres over 3 s (float32 against float64)."""
    from husls_lib import scenarios as S

    cfg = S.ScenarioConfig(duration=3.0, seeds=(0, 1))
    folder = POLICIES_DIR / "baseline" / "bundle"
    ours = S.run_scenario("baseline", BU.load(folder), cfg, progress=False)
    theirs = S.run_scenario("baseline", EX.onnx_policy(folder / EX.ONNX), cfg, progress=False)
    assert not ours["fell"].any() and not theirs["fell"].any()
    assert np.abs(ours["com"] - theirs["com"]).max() < 0.005


def test_onnx_export_refuses_what_is_not_a_bundle(tmp_path):
    with pytest.raises(FileNotFoundError, match="no policy bundle"):
        EX.to_onnx(tmp_path)
    (tmp_path / "policy.onnx").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="not a readable ONNX model"):
        EX.onnx_source_digest(tmp_path / "policy.onnx")


def test_ship_bundle_refuses_an_onnx_of_another_bundle(tmp_path):
    import shutil

    from husls_lib import ship as SH

    bad = tmp_path / "b"
    shutil.copytree(POLICIES_DIR / "baseline" / "bundle", bad)
    shutil.copy(POLICIES_DIR / "curriculum" / "bundle" / EX.ONNX, bad / EX.ONNX)
    with pytest.raises(ValueError, match="policy.onnx was built from another bundle"):
        SH.ship("bundle", bad, POLICIES_DIR / "baseline")
