"""husls_lib: reproduce *A Hierarchical Framework for Humanoid Locomotion with
Supernumerary Limbs* (B. Zhi, 2025) -- Unitree H1 + two backpack-mounted Kinova Gen3 arms.

Modules follow the thesis (see docs/api.md for the public API): ``constants`` (model facts),
``robot`` (composite model and variants), ``reference``, ``task`` (the walking task),
``reward``, ``curriculum``, ``env``, ``train``, ``evaluate``, ``balance``, ``scenarios``,
``metrics``, ``reproduce``, ``figures``; ``fast`` (the notebook fast-mode switch).
"""
import os as _os
import sys as _sys

# Headless Linux (CI, servers): render offscreen through EGL unless the user chose a backend.
# Must happen before mujoco is imported anywhere.
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")
    _os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

__version__ = "0.1.0"


def _mujoco_warnings_to_console_only() -> None:
    """MuJoCo's warnings (e.g. "Nan, Inf or huge value in QVEL": a diverged trial, which our
    loops detect and record) go to the console only, not to a ``MUJOCO_LOG.TXT`` in the
    current folder (the repository root, for the tests and notebooks)."""
    try:
        import mujoco
    except ImportError:  # the package is being inspected without its dependencies
        return
    if hasattr(mujoco, "MjLogConfig"):
        cfg = mujoco.MjLogConfig.get()
        cfg.logto_file = False
        cfg.set()


_mujoco_warnings_to_console_only()


def quiet_mjx_import() -> None:
    """Import ``mujoco.mjx`` once without its "Failed to import warp" lines (brax imports MJX;
    we never use its optional Warp backend). Anything else it prints is passed on."""
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        import mujoco.mjx  # noqa: F401
    for line in buf.getvalue().splitlines():
        if not line.startswith(("Failed to import warp", "Failed to import mujoco_warp")):
            print(line)
