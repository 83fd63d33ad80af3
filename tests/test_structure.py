"""The structure reads cleanly: no module reaches into another's private attributes; the
loop-heavy modules keep their functions short."""
import ast
import re
from pathlib import Path

LIB = Path(__file__).resolve().parent.parent / "husls_lib"
PRIVATE = re.compile(r"\b(?!self\b|cls\b)([A-Za-z_][A-Za-z0-9_]*)\._[a-z]\w*")


def test_no_module_touches_another_modules_private_names():
    hits = []
    for f in LIB.rglob("*.py"):
        for n, line in enumerate(f.read_text().splitlines(), 1):
            for m in PRIVATE.finditer(line.split("#")[0]):
                hits.append(f"{f.relative_to(LIB)}:{n}: {line.strip()}")
    assert not hits, hits


def test_functions_stay_short_in_the_loop_modules():
    long = []
    for name in ("train.py", "env.py", "scenarios.py", "evaluate.py", "task.py"):
        tree = ast.parse((LIB / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 80:
                    long.append(f"{name}:{node.name} ({n} lines)")
    assert not long, long
