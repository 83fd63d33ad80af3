"""Repository paths in one place, and the guard that keeps every command out of shipped folders.

Shipped folders (``data/``, ``figures/``) have one door: ``python -m husls_lib.ship``, which
publishes a *complete* run (:mod:`husls_lib.ship`). Every other command writes under ``runs/``
(or any folder the user names outside ``data/`` and ``figures/``); :func:`check_output` refuses
a shipped folder, whatever the run's size.
"""
from __future__ import annotations

import contextlib
import os
from pathlib import Path
from husls_lib.writes import STAGING_PREFIX

PACKAGE_DIR = Path(__file__).resolve().parent
ROOT = PACKAGE_DIR.parent  # the repository checkout (for an installed wheel: site-packages)
BUNDLED_DIR = PACKAGE_DIR / "_bundled"  # in a wheel: copies of assets/ and data/reference/ (setup.py)
IN_CHECKOUT = (ROOT / "setup.py").is_file() and (ROOT / "husls_lib").is_dir()  # False in a wheel
DATA_DIR = ROOT / "data"
# shipped policies: the checkout's, else the wheel's bundled copies (run.json, log.csv, bundle/)
POLICIES_DIR = (DATA_DIR / "policies" if (DATA_DIR / "policies").is_dir() or IN_CHECKOUT
                else BUNDLED_DIR / "policies")
RESULTS_DIR = DATA_DIR / "study"  # the study's shipped cells
# model files and the shipped reference: the checkout's, else the wheel's bundled copies
ASSETS_DIR = ROOT / "assets" if (ROOT / "assets" / "sl_backpack.xml").is_file() else BUNDLED_DIR / "assets"
REFERENCE_DIR = (DATA_DIR / "reference" if (DATA_DIR / "reference").is_dir()
                 else BUNDLED_DIR / "reference")
FIGURES_DIR = ROOT / "figures"
# default output of every CLI: $HUSLS_RUNS_DIR where set (the test suite sets a temporary one, so
# pytest never writes into a user's runs/), else the checkout's runs/ (git-ignored); installed,
# ./runs of the working directory the process started in
RUNS_ENV = "HUSLS_RUNS_DIR"
RUNS_DIR = (Path(os.environ[RUNS_ENV]).expanduser().resolve() if os.environ.get(RUNS_ENV)
            else ROOT / "runs" if IN_CHECKOUT else Path.cwd().resolve() / "runs")
SHIPPED_DIRS = (DATA_DIR, FIGURES_DIR, BUNDLED_DIR)  # the wheel's bundled copies are shipped folders too


def is_shipped(path) -> bool:
    """True if ``path`` lies in a shipped folder (``data/`` or ``figures/``)."""
    p = Path(path).resolve()
    return any(p == d or d in p.parents for d in SHIPPED_DIRS)


def check_output(path, flag: str = "--out") -> Path:
    """``path`` as a folder that can be written: ``ValueError`` if it lies in a shipped folder
    (those are written by ``python -m husls_lib.ship`` alone), exists as a file or is not writable."""
    p = Path(path)
    if is_shipped(p):
        raise ValueError(f"{flag} {str(p)!r} is a shipped folder: write under runs/ (the default) and "
                         "publish a complete run with `python -m husls_lib.ship`")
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
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out))
    try:
        yield stage
        for f in sorted(stage.iterdir()):
            f.replace(out / f.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
