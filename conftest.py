"""Test configuration (repo root, so it applies to tests/ and notebooks/): fast mode for every
notebook run by nbmake, headless rendering, and a temporary runs folder: every default output of
the library (``husls_lib.paths.RUNS_DIR``) goes there, never into the user's ``runs/``."""
import atexit
import os
import shutil
import tempfile

os.environ.setdefault("HUSLS_FAST", "1")  # inherited by the nbmake kernels; HUSLS_FAST=0 runs full size
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
# always a fresh one (a user's own HUSLS_RUNS_DIR is their work too); inherited by CLIs and kernels
_RUNS_PARENT = tempfile.mkdtemp(prefix="husls-pytest-")
os.environ["HUSLS_RUNS_DIR"] = os.path.join(_RUNS_PARENT, "runs")
atexit.register(shutil.rmtree, _RUNS_PARENT, ignore_errors=True)


def pytest_collection_finish(session):
    """Remember how many tests a full default run collects (tests/test_readme_facts.py checks the
    README's count against it); a run narrowed by arguments, -k or -m records nothing."""
    opt = session.config.option
    if not session.config.args or session.config.args == list(session.config.getini("testpaths")):
        if not (opt.keyword or opt.markexpr or opt.lf or opt.deselect):
            os.environ["HUSLS_COLLECTED_TESTS"] = str(len(session.items))
