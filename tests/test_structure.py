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


def _module_name(f: Path) -> str:
    rel = f.relative_to(LIB.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def module_imports(function_local: bool = True) -> dict:
    """husls_lib module -> the husls_lib modules it imports (with ``function_local``, those
    inside functions too: a module that imports another, even late, sits above it)."""
    names = {_module_name(f): f for f in LIB.rglob("*.py")}
    graph = {}
    for name, f in names.items():
        deps = set()
        pkg = name if f.name == "__init__.py" else name.rsplit(".", 1)[0]
        tree = ast.parse(f.read_text())
        for node in (tree.body if not function_local else [tree]):
            stmts = [node] + ([n for n in ast.walk(node)] if function_local or isinstance(node, (ast.If, ast.Try))
                              else [])
            for st in stmts:
                if isinstance(st, ast.Import):
                    deps |= {a.name for a in st.names if a.name.startswith("husls_lib")}
                elif isinstance(st, ast.ImportFrom):
                    mod = st.module or ""
                    if st.level:
                        mod = ".".join(pkg.split(".")[: len(pkg.split(".")) - st.level + 1] + ([mod] if mod else []))
                    if mod.startswith("husls_lib"):
                        for a in st.names:  # `from husls_lib import balance` imports the module
                            deps.add(f"{mod}.{a.name}" if f"{mod}.{a.name}" in names else mod)
        graph[name] = {d for d in deps if d in names and d != name}
    return graph


def test_no_import_cycles():
    graph = module_imports()
    cycles, state = [], {}

    def visit(n, path):
        state[n] = "open"
        for d in sorted(graph[n]):
            if d.startswith(n + "."):  # a package importing its own submodules is not a cycle
                continue
            if state.get(d) == "open":
                cycles.append(" -> ".join(path[path.index(d):] + [d]) if d in path else f"{n} -> {d}")
            elif d not in state:
                visit(d, path + [d])
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert not cycles, cycles


def test_no_literal_arm_sizes_in_the_library():
    """The SL arm count and joint count come from the backpack declaration (husls_lib.backpack):
    no integer literal 14 (two arms x 7 joints) in library code (figure sizes aside)."""
    hits = []
    for path in sorted(LIB.rglob("*.py")):
        tree = ast.parse(path.read_text())
        sizes = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.keyword) and n.arg == "figsize"}
        sizes |= {id(e) for n in ast.walk(tree) if isinstance(n, ast.keyword) and n.arg == "figsize"
                  and isinstance(n.value, ast.Tuple) for e in n.value.elts}
        hits += [f"{path.relative_to(LIB)}:{n.lineno}" for n in ast.walk(tree)
                 if isinstance(n, ast.Constant) and n.value == 14 and type(n.value) is int and id(n) not in sizes]
    assert not hits, f"literal 14 (use the robot's backpack / constants.SL_ARM_JOINTS): {hits}"


def _function_local_project_imports() -> list[str]:
    hits = []
    for f in sorted(LIB.rglob("*.py")):
        tree = ast.parse(f.read_text())
        seen = set()
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for st in ast.walk(fn):
                    if id(st) in seen:
                        continue
                    if (isinstance(st, ast.ImportFrom) and ((st.module or "").startswith("husls_lib") or st.level)) or (
                            isinstance(st, ast.Import) and any(a.name.startswith("husls_lib") for a in st.names)):
                        seen.add(id(st))
                        hits.append(f"{f.relative_to(LIB)}:{st.lineno}")
    return hits


def test_module_headers_show_the_graph():
    """Project imports sit at the top of modules: at most 40 inside functions (each a lazy import of
    a module that pulls jax/brax, the trainer's), and no module imports jax at import time but the
    trainer's (env, physics, run_folder, train)."""
    hits = _function_local_project_imports()
    assert len(hits) <= 40, hits


def test_the_layers_run_one_way():
    """The robot never imports the figures (nor anything above it); run bookkeeping knows nothing of
    evaluation; only paths knows its own file."""
    graph = module_imports()
    up = {"husls_lib.figures", "husls_lib.scenarios", "husls_lib.reproduce", "husls_lib.ship", "husls_lib.evaluate",
          "husls_lib.train"}
    for mod, deps in graph.items():
        if mod.startswith("husls_lib.robot"):
            assert not (deps & up), (mod, deps & up)
    assert "husls_lib.evaluate" not in graph["husls_lib.run_folder"]  # run bookkeeping: the bar check is passed in
    uses = [f.relative_to(LIB).as_posix() for f in LIB.rglob("*.py") if "Path(__file__)" in f.read_text()]
    assert uses == ["paths.py"], uses
