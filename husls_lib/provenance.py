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
