"""The "Public API" table of docs/api.md, generated from the modules (so it cannot drift).

    python tools/api_table.py          # prints the table
    python tools/api_table.py --write  # replaces it in docs/api.md

One row per module of ``husls_lib``: the public functions and classes defined there (not
imported), in source order. ``tests/test_api_table.py`` checks docs/api.md against it.
"""
import importlib
import inspect
import pkgutil
import re
import sys
from pathlib import Path

import husls_lib

README = Path(__file__).resolve().parent.parent / "docs" / "api.md"  # the file holding the table
START, END = "<!-- api-table:start -->", "<!-- api-table:end -->"


def public_names(module) -> list[str]:
    """Functions and classes defined in ``module`` whose names do not start with "_"."""
    out = []
    for name, obj in vars(module).items():
        if name.startswith("_") or not (inspect.isfunction(obj) or inspect.isclass(obj)):
            continue
        if getattr(obj, "__module__", None) == module.__name__:
            out.append((inspect.getsourcelines(obj)[1], name))
    return [n for _, n in sorted(out)]


def api_table() -> str:
    rows = ["| module | what it is | functions and classes |", "|---|---|---|"]
    for info in sorted(pkgutil.walk_packages(husls_lib.__path__, "husls_lib."), key=lambda m: m.name):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        names = public_names(mod)
        if not names:
            continue
        doc = (mod.__doc__ or "").strip().splitlines()[0].rstrip(".")
        rows.append(f"| `{info.name}` | {doc} | " + ", ".join(f"`{n}`" for n in names) + " |")
    return "\n".join(rows)


def with_table(text: str, table: str) -> str:
    pattern = re.compile(re.escape(START) + ".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        raise ValueError(f"{README.name} has no {START} ... {END} block")
    return pattern.sub(START + "\n" + table + "\n" + END, text)


if __name__ == "__main__":
    table = api_table()
    if "--write" in sys.argv:
        README.write_text(with_table(README.read_text(), table))
        print("docs/api.md: API table updated")
    else:
        print(table)
