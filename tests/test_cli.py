"""Every CLI in its smallest form: it runs, says where its output went, and never writes the
shipped folders (data/, figures/); a quick look aimed at them is refused with a one-line error."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ENV = dict(os.environ, HUSLS_FAST="1")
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
    (["husls_lib.train", "--preset", "smoke", "--variant", "baseline", "--out", "runs/cli_smoke", "--overwrite",
      "--steps", "2048"], "final_step"),
]


def _shipped_status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "data", "figures"], cwd=ROOT, capture_output=True,
                          text=True).stdout


def test_every_cli_runs_small_and_leaves_shipped_files_alone():
    before = _shipped_status()
    for args, where in RUNS:
        r = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=ENV, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, (args, r.stderr[-2000:])
        assert where in r.stdout, (args, r.stdout[-1000:])
        assert "Failed to import warp" not in r.stdout + r.stderr
    assert _shipped_status() == before


@pytest.mark.parametrize("args, error", [
    (["husls_lib.evaluate", "--policy", "data/policies/baseline", "--episodes", "2", "--out",
      "data/policies/baseline"], "shipped folder"),
    (["husls_lib.reproduce", "--seeds", "0"], "seeds 0"),
    (["husls_lib.reproduce", "--seeds", "2", "--duration", "nan"], "duration nan"),
    (["husls_lib.scenarios", "--seeds", "2", "--out", "data/results"], "shipped folder"),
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
])
def test_bad_values_are_refused_at_the_door(args, error):
    r = subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and error in r.stderr and "Traceback" not in r.stderr, r.stderr[-1500:]
