"""Bench 5: wall time of the whole notebook series in fast mode (``HUSLS_FAST=1``), or at full
size (``--full``: ``HUSLS_FAST=0``, what reproduces the thesis; also checks that full mode works).

    python bench/notebooks_walltime.py [--full]
"""
import os
import subprocess
import sys
import time
from pathlib import Path

from common import StealMeter, header

ROOT = Path(__file__).resolve().parent.parent


def main():
    steal = StealMeter()
    full = "--full" in sys.argv
    print(header(f"notebook series, {'full size' if full else 'fast mode'}"))
    env = dict(os.environ, HUSLS_FAST="0" if full else "1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    total = 0.0
    for nb in sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        t = time.time()
        rc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                             "--nbmake-timeout=3600", str(nb)],
                            cwd=ROOT, env=env, capture_output=True).returncode
        dt = time.time() - t
        total += dt
        print(f"{nb.name:<28} {dt:>7.1f} s  {'ok' if rc == 0 else f'FAILED (rc {rc})'}", flush=True)
    print(f"{'total':<28} {total:>7.1f} s")
    print(steal.line())


if __name__ == "__main__":
    main()
