"""docs/api.md's Public API table is the one generated from the modules."""
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _tool():
    spec = importlib.util.spec_from_file_location("api_table", ROOT / "tools" / "api_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_readme_api_table_is_current():
    tool = _tool()
    text = (ROOT / "docs" / "api.md").read_text()
    assert tool.with_table(text, tool.api_table()) == text, "run `python tools/api_table.py --write`"


def test_every_public_function_has_a_docstring():
    import importlib
    import inspect
    import pkgutil

    import husls_lib

    missing = []
    for info in pkgutil.walk_packages(husls_lib.__path__, "husls_lib."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name in _tool().public_names(mod):
            if not inspect.getdoc(getattr(mod, name)):
                missing.append(f"{info.name}.{name}")
    assert not missing, missing
