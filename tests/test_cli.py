"""Every CLI in its smallest form: it runs, says where its output went, and never writes the
shipped folders (data/, figures/); a quick look aimed at them is refused with a one-line error."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENV = dict(os.environ, HUSLS_FAST="1")
RUNS_DIR = Path(os.environ["HUSLS_RUNS_DIR"])  # conftest.py: a temporary folder, not the user's runs/
RUNS = [  # (args, what its output must mention)
    (["husls_lib.evaluate", "--policy", "data/policies/baseline", "--episodes", "1", "--duration", "0.2",
      "--no-video", "--no-cross-physics"], "runs/eval/baseline"),
    (["husls_lib.scenarios", "--seeds", "1", "--duration", "0.2", "--scenarios", "baseline"], "runs/results"),
    (["husls_lib.reproduce", "--seeds", "1", "--duration", "0.4", "--scenarios", "baseline", "neutral"],
     "runs/figures"),
    (["husls_lib.export", "--policy", "data/policies/baseline"], "runs/bundles/baseline"),
    (["husls_lib.view", "--policy", "data/policies/baseline", "--headless", "--seconds", "0.2"], "runs/view"),
    (["husls_lib.reference", "generate", "--replay-seconds", "1"], "runs/reference"),
    (["husls_lib.robot", "--table"], "SL system total"),
    (["husls_lib.train", "--preset", "smoke", "--variant", "baseline", "--out", str(RUNS_DIR / "cli_smoke"),
      "--overwrite", "--steps", "2048"], "final_step"),
]
USER_RUNS = ROOT / "runs"  # a user's own work: the CLIs' default outputs there must not change


def _user_runs_state() -> dict:
    """Path -> (size, mtime) of every file under the user's runs/ folders the CLIs above default to."""
    names = ("eval", "results", "figures", "bundles", "view", "reference", "cli_smoke")
    return {str(f): (f.stat().st_size, f.stat().st_mtime_ns) for n in names if (USER_RUNS / n).is_dir()
            for f in (USER_RUNS / n).rglob("*") if f.is_file()}


def _shipped_status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "data", "figures"], cwd=ROOT, capture_output=True,
                          text=True).stdout


def test_every_cli_runs_small_and_leaves_shipped_files_alone():
    """... and the user's runs/: under pytest the default outputs go to a temporary folder."""
    from husls_lib import paths as P

    assert P.RUNS_DIR == RUNS_DIR.resolve() and P.RUNS_DIR != USER_RUNS
    before, user = _shipped_status(), _user_runs_state()
    for args, where in RUNS:
        r = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=ENV, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, (args, r.stderr[-2000:])
        assert where in r.stdout, (args, r.stdout[-1000:])
        assert "Failed to import warp" not in r.stdout + r.stderr
    assert _shipped_status() == before
    assert _user_runs_state() == user
    assert (RUNS_DIR / "results" / "baseline.npz").is_file() and (RUNS_DIR / "eval" / "baseline").is_dir()


@pytest.mark.parametrize("args, error", [
    (["husls_lib.evaluate", "--policy", "data/policies/baseline", "--episodes", "2", "--out",
      "data/policies/baseline"], "shipped folder"),
    (["husls_lib.reproduce", "--seeds", "0"], "seeds 0"),
    (["husls_lib.reproduce", "--seeds", "2", "--duration", "nan"], "duration nan"),
    (["husls_lib.scenarios", "--seeds", "2", "--out", "data/study"], "shipped folder"),
    (["husls_lib.train", "--out", "runs/x", "--max-root-deviation", "0"], "max_root_deviation 0.0"),
    (["husls_lib.train", "--out", "runs/x", "--root-weight", "nan"], "root_weight nan"),
    (["husls_lib.evaluate", "--policy", "data/policies/baseline", "--conditions", "moon"], "unknown condition"),
    (["husls_lib.reference", "generate", "--cycles", "3", "--out", "data/reference"], "shipped folder"),
    (["husls_lib.reference", "generate", "--cycles", "1"], "--cycles 1"),
    (["husls_lib.scenarios", "--seeds", "1", "--baseline-policy", "data/policies/curriculum"], "trained on variant 'sl'"),
    (["husls_lib.scenarios", "--seeds", "1", "--balancer", "sagittal", "--gain", "nan"], "gain nan"),
    (["husls_lib.evaluate", "--policy", "data/policies/curriculum", "--balancer-gain", "-1"], "--balancer-gain -1"),
    (["husls_lib.coursework", "--action", "grade", "--assignment", "hw9"], "unknown assignment 'hw9'"),
    (["husls_lib.train", "--out", "runs/x", "--bar-every", "0"], "bar_every 0"),
    (["husls_lib.scenarios", "--seeds", "1", "--gain", "1e12"], "--gain 1000000000000.0 (allowed 0.0..5.0)"),
    (["husls_lib.scenarios", "--seeds", "100000000"], "--seeds 100000000 (allowed 1..1000)"),
    (["husls_lib.evaluate", "--policy", "data/policies/baseline", "--episodes", "100000000", "--seed", "-3"],
     "--episodes 100000000 (allowed 1..1000); --seed -3 (allowed 0..)"),  # every refusal at once
    (["husls_lib.view", "--policy", "data/policies/baseline", "--seed", "-1"], "--seed -1 (allowed 0..)"),
    (["husls_lib.view", "--policy", "data/policies/baseline", "--out", b"runs/\xff.npz".decode("utf-8", "surrogateescape")],
     "(not valid UTF-8)"),
])
def test_bad_values_are_refused_at_the_door(args, error):
    r = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and error in r.stderr and "Traceback" not in r.stderr, r.stderr[-1500:]
