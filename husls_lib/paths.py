"""Repository paths in one place, and the guard that keeps quick looks out of shipped folders.

Shipped folders (``data/``, ``figures/``) are written only on purpose: a command writes
there only when the user names the folder (``--out``), and never in fast mode or for a
quick look (fewer episodes/seeds or shorter runs than the full size).
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
ROOT = PACKAGE_DIR.parent  # the repository checkout (for an installed wheel: site-packages)
BUNDLED_DIR = PACKAGE_DIR / "_bundled"  # in a wheel: copies of assets/ and data/reference/ (setup.py)
DATA_DIR = ROOT / "data"
POLICIES_DIR = DATA_DIR / "policies"
RESULTS_DIR = DATA_DIR / "results"
# model files and the shipped reference: the checkout's, else the wheel's bundled copies
ASSETS_DIR = ROOT / "assets" if (ROOT / "assets" / "sl_backpack.xml").is_file() else BUNDLED_DIR / "assets"
REFERENCE_DIR = (DATA_DIR / "reference" if (DATA_DIR / "reference").is_dir()
                 else BUNDLED_DIR / "reference")
FIGURES_DIR = ROOT / "figures"
RUNS_DIR = ROOT / "runs"  # default output of every CLI (git-ignored)
SHIPPED_DIRS = (DATA_DIR, FIGURES_DIR)


def is_shipped(path) -> bool:
    """True if ``path`` lies in a shipped folder (``data/`` or ``figures/``)."""
    p = Path(path).resolve()
    return any(p == d or d in p.parents for d in SHIPPED_DIRS)


def check_output(path, quick: bool, flag: str = "--out") -> Path:
    """``path`` as a folder that can be written: ``ValueError`` if it is shipped and this is
    a quick look (fast mode or reduced size), or if it exists as a file or is not writable."""
    from husls_lib.fast import fast_mode

    p = Path(path)
    if is_shipped(p) and (quick or fast_mode()):
        raise ValueError(f"{flag} {str(p)!r} is a shipped folder, and this run is a quick look "
                         "(fast mode or reduced size): write it elsewhere (the default is runs/)")
    if p.exists() and not p.is_dir():
        raise ValueError(f"{flag} {str(p)!r} exists and is not a folder")
    probe = p
    while not probe.exists():
        probe = probe.parent
    if not os.access(probe, os.W_OK):
        raise ValueError(f"{flag} {str(p)!r} is not writable")
    return p


def repo_relative(path) -> str:
    """``path`` relative to the repository root where it lies inside it (for metadata), else
    the path as given."""
    p = Path(path).resolve()
    try:
        return p.relative_to(ROOT).as_posix()
    except ValueError:
        return str(path)


@contextlib.contextmanager
def staged_writes(out_dir):
    """``with staged_writes(out) as stage:`` write files into ``stage``; they replace the files
    of the same names in ``out`` only when the block finishes without an error, so a run that
    fails half-way leaves ``out`` as it was. The staging folder is always removed."""
    import shutil
    import tempfile

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    try:
        yield stage
        for f in sorted(stage.iterdir()):
            f.replace(out / f.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
