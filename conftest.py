"""Test configuration (repo root, so it applies to tests/ and notebooks/): fast mode for every
notebook run by nbmake, headless rendering."""
import os

os.environ.setdefault("HUSLS_FAST", "1")  # inherited by the nbmake kernels; HUSLS_FAST=0 runs full size
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
