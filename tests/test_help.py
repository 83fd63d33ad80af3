"""Every command's --help reads once and whole: its description is its module docstring's first
paragraph (not cut mid-sentence), no paragraph twice, a default stated once, every positional
argument explained."""
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

from husls_lib import commands as CM

ROOT = Path(__file__).resolve().parent.parent
COMMANDS = {"train": "husls_lib.train", "evaluate": "husls_lib.evaluate", "scenarios": "husls_lib.scenarios",
            "reproduce": "husls_lib.reproduce", "push": "husls_lib.push", "view": "husls_lib.view",
            "manipulation_study": "husls_lib.manipulation_study", "export": "husls_lib.export", "coursework": "husls_lib.coursework", "ship": "husls_lib.ship",
            "ship results": "husls_lib.ship", "ship policy": "husls_lib.ship", "ship figure": "husls_lib.ship"}


def _help(words: str) -> str:
    name, *sub = words.split()
    r = subprocess.run([sys.executable, "-m", f"husls_lib.{name}", *sub, "--help"], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr[-1000:]
    return r.stdout


@pytest.mark.parametrize("words", list(COMMANDS))
def test_help_reads_once_and_whole(words):
    text = _help(words)
    flat = " ".join(text.split())
    if " " not in words:
        want = CM.summary(importlib.import_module(COMMANDS[words]).__doc__)
        assert " ".join(want.split()) in flat, f"description cut or missing: {want!r}"
    paras = [" ".join(p.split()) for p in re.split(r"\n\s*\n", text) if len(p.split()) > 6]
    assert len(paras) == len(set(paras)), "a paragraph is printed twice"
    for block in re.split(r"\n  (?=-|\w)", text):  # one option (or positional) and its help
        assert block.count("(default:") <= 1 and not ("(None:" in block and "(default: None)" in block), block
    if "positional arguments:" in text:
        pos = text.split("positional arguments:")[1].split("options:")[0]
        for line in pos.splitlines():
            parts = line.split()
            assert not (len(parts) == 1 and line.startswith("  ") and not parts[0].startswith("{")
                        and not line.startswith("   ")), f"positional {parts[0]} has no help"


def test_view_records_every_stream_with_a(tmp_path):
    """`view --record A` records what the viewer's A key does: every stream."""
    from husls_lib import recording as RC
    from husls_lib import view as V

    assert "A" in _help("view").split("--record")[1].split("\n")[0]
    out = tmp_path / "a.npz"
    V.run_command(V.ViewCommand(policy="data/policies/baseline", headless=True, seconds=0.1, record=("A",), out=str(out)))
    assert RC.load_results(out)["meta"]["recorded_streams"] == sorted(V.STREAMS)
