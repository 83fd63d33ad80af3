"""The wheel is a complete package: every module imports and both robots build outside the
checkout (assets and the shipped reference bundled)."""
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHECK = """
import importlib, pkgutil, sys
import husls_lib
assert husls_lib.__file__.startswith(sys.argv[1]), husls_lib.__file__
names = [m.name for m in pkgutil.walk_packages(husls_lib.__path__, "husls_lib.")]
for n in names:
    importlib.import_module(n)
from husls_lib import paths, robot
from husls_lib.reference import load_default
assert paths.ASSETS_DIR.is_relative_to(paths.BUNDLED_DIR), paths.ASSETS_DIR
for v in ("baseline", "sl"):
    robot.build_robot(v)
assert load_default().n_frames > 10
print("ok", len(names))
"""


def test_wheel_holds_every_subpackage_and_the_assets_and_works_outside_the_repo(tmp_path):
    import shutil

    src = tmp_path / "src"  # a copy, so the build leaves nothing in the checkout
    for name in ("husls_lib", "assets", "data/reference"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for pol in ("baseline", "curriculum"):  # what the wheel takes of a policy: bundle, run.json, log.csv
        shutil.copytree(ROOT / "data" / "policies" / pol / "bundle", src / "data" / "policies" / pol / "bundle")
        for f in ("run.json", "log.csv"):
            shutil.copy(ROOT / "data" / "policies" / pol / f, src / "data" / "policies" / pol / f)
    for name in ("setup.py", "pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(wheels), str(src)], check=True, capture_output=True)
    wheel = next(wheels.glob("husls_lib-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assert "husls_lib/reference/__init__.py" in names
    assert "husls_lib/_bundled/assets/kinova_gen3_2f85.xml" in names
    assert "husls_lib/_bundled/reference/h1_walk_cycle.npz" in names
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True)
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "MUJOCO_GL": "egl", "HOME": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", CHECK, str(site)], cwd=outside, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().startswith("ok")
    assert "husls_lib/_bundled/policies/curriculum/bundle/policy.npz" in names
    # the study runs from the wheel: numpy-bundle policies, outputs under ./runs of the working dir
    study = subprocess.run([sys.executable, "-c", STUDY, str(site)], cwd=outside, env=env,
                           capture_output=True, text=True, timeout=600)
    assert study.returncode == 0, study.stderr[-3000:]
    assert study.stdout.strip() == "ok", study.stdout[-2000:]
    assert (outside / "runs" / "figures" / "results.md").is_file()
    assert (outside / "runs" / "results" / "neutral.npz").is_file()


STUDY = """
import sys
from husls_lib import reproduce as R, paths
assert paths.POLICIES_DIR.is_relative_to(paths.BUNDLED_DIR), paths.POLICIES_DIR
# the cells with the thesis law alone: the QP controller's mink imports qpsolvers, which imports jax
out = R.reproduce(R.ReproduceConfig(seeds=1, duration=0.4, controllers=(), workers=1,
                                    scenarios=("baseline", "neutral")), progress=False)
assert out["figures"] and all(p.is_file() for p in out["figures"])
assert not {"jax", "brax", "flax"} & set(sys.modules), sorted(m for m in sys.modules if "jax" in m)
print("ok")
"""
