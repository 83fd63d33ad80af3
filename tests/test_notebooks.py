"""Notebooks: jupytext sources in sync with their .ipynb, outputs stripped, every notebook run."""
import tomllib
from pathlib import Path

import jupytext
import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent
NB = ROOT / "notebooks"
SOURCES = sorted(NB.glob("0*_*.py"))
UNTESTED: dict[str, str] = {}  # notebook name -> why the test run does not execute it (none today)


def test_every_notebook_has_a_source_and_a_pair():
    assert len(SOURCES) >= 6
    assert {p.stem for p in SOURCES} == {p.stem for p in NB.glob("*.ipynb")}


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.stem)
def test_pair_is_in_sync_and_outputs_are_stripped(src):
    py = jupytext.read(src)
    nb = nbformat.read(src.with_suffix(".ipynb"), as_version=4)
    strip = lambda cells: [(c.cell_type, c.source.strip()) for c in cells]  # noqa: E731
    assert strip(py.cells) == strip(nb.cells), (
        f"{src.name} and its .ipynb differ: run `jupytext --sync {src.relative_to(ROOT)}`")
    for c in nb.cells:
        if c.cell_type == "code":
            assert not c.outputs and c.execution_count is None, f"{src.stem}: outputs not stripped"


def test_every_notebook_is_executed_by_pytest():
    """pytest runs notebooks/ through nbmake (pyproject), so each .ipynb not listed in UNTESTED
    (with a reason) is executed by the test run."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "notebooks" in cfg["testpaths"] and "--nbmake" in cfg["addopts"]
    assert "--ignore" not in cfg["addopts"] and "deselect" not in cfg["addopts"]
    for name, why in UNTESTED.items():
        assert (NB / name).exists() and why
    assert {p.name for p in NB.glob("*.ipynb")} - set(UNTESTED) == {p.with_suffix(".ipynb").name for p in SOURCES}


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.stem)
def test_each_notebook_shows_figures_teaches_and_checks(src):
    """Static view: shipped figures as markdown images (files that exist), a "Try this" cell,
    its full-size run time, and a final check cell that asserts."""
    import re

    text = src.read_text()
    images = re.findall(r"!\[[^\]]*\]\((\.\./[^)]+\.png)\)", text)
    assert images, f"{src.name} shows no shipped figure"
    for rel in images:
        assert (src.parent / rel).resolve().is_file(), f"{src.name}: {rel} does not exist"
    assert "## Try this" in text and "Run time on a 2-core" in text
    last = jupytext.read(src).cells[-1]
    assert last.cell_type == "code" and "assert" in last.source and "checks passed" in last.source


@pytest.mark.parametrize("src", SOURCES, ids=lambda p: p.stem)
def test_try_this_is_code_that_the_run_executes(src):
    """Each "Try this" section holds code cells (run by nbmake with the rest), not only prose."""
    cells = jupytext.read(src).cells
    start = next(i for i, c in enumerate(cells) if c.cell_type == "markdown" and "## Try this" in c.source)
    end = next(i for i, c in enumerate(cells) if c.cell_type == "markdown" and "## Check" in c.source)
    code = [c for c in cells[start + 1:end] if c.cell_type == "code" and c.source.strip()]
    assert code, f"{src.name}: the Try this section has no code cell"
