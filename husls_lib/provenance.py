"""Where a file came from: the git revision and machine that made it (for metadata)."""
from __future__ import annotations

import platform
import subprocess
from pathlib import Path


def git_revision() -> str:
    """Short git revision of the husls_lib checkout, or "unknown" outside git."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine() -> str:
    """One line describing this machine (OS, CPU architecture, Python)."""
    return f"{platform.platform()} ({platform.machine()}, Python {platform.python_version()})"


def strict_json(x):
    """``x`` with NaN/inf as None and numpy scalars as Python values, recursively: writable by
    ``json.dumps(..., allow_nan=False)`` (strict JSON for every file we write)."""
    import numpy as np

    if isinstance(x, dict):
        return {k: strict_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict_json(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x
