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
