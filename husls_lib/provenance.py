"""Where a file came from: the git revision and machine that made it (for metadata)."""
from __future__ import annotations

import platform
import subprocess
from pathlib import Path

from husls_lib import paths as P


def git_revision() -> str:
    """Short git revision of the husls_lib checkout, or "unknown" outside git."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, cwd=P.PACKAGE_DIR, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def git_state(repo=None) -> dict:
    """Where the code that runs now lives in git: ``{"commit": full sha, "dirty": bool,
    "diff_sha256": sha256 of the patch or None, "patch": the patch text or ""}`` for the
    checkout of ``repo`` (default: husls_lib's). The patch is ``git diff HEAD --binary`` plus
    every untracked, not ignored file as an addition, so a dirty tree's exact code can be
    recovered from the commit and the patch. Outside git: commit "unknown", dirty None."""
    import hashlib

    cwd = Path(repo) if repo is not None else P.PACKAGE_DIR

    def git(*args, check=True):
        return subprocess.run(["git", *args], capture_output=True, text=True, cwd=cwd, check=check).stdout

    try:
        commit = git("rev-parse", "HEAD").strip()
        top = Path(git("rev-parse", "--show-toplevel").strip())
        patch = git("diff", "HEAD", "--binary")
        for f in git("ls-files", "--others", "--exclude-standard", "-z").split("\0"):
            if f:  # untracked files as additions (exit status 1 = "differs", not an error)
                patch += subprocess.run(["git", "diff", "--no-index", "--binary", "/dev/null", f],
                                        capture_output=True, text=True, cwd=top).stdout
    except (OSError, subprocess.CalledProcessError):
        return {"commit": "unknown", "dirty": None, "diff_sha256": None, "patch": ""}
    dirty = bool(patch)
    return {"commit": commit, "dirty": dirty,
            "diff_sha256": hashlib.sha256(patch.encode()).hexdigest() if dirty else None, "patch": patch}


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
