"""husls_lib.coursework: Otter makes the student and autograder versions; the solutions score full
marks and the untouched stubs zero on every question; hidden tests differ from the visible ones."""
import ast
import json
import zipfile
from pathlib import Path

import nbformat
import pytest

from husls_lib import coursework as CW


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("coursework")
    return out, {name: CW.assign(name, out) for name in CW.assignments()}


def test_there_are_masters_with_six_exercises_and_a_capstone():
    assert CW.assignments() == ("hw1_methods", "hw2_capstone", "hw3_manipulation")


def _cases(test: dict) -> list[dict]:
    return [c for s in test["suites"] for c in s["cases"]]


def test_hidden_tests_are_not_the_visible_ones(made):
    _, paths = made
    n_questions = 0
    for name, p in paths.items():
        visible = nbformat.read(p["student"], 4).metadata["otter"]["tests"]
        with zipfile.ZipFile(p["autograder"]) as z:  # each test file is `OK_FORMAT = True; test = {...}`
            full = {}
            for n in z.namelist():
                if n.startswith("tests/") and n.endswith(".py"):
                    tree = ast.parse(z.read(n).decode())
                    value = next(a.value for a in tree.body if isinstance(a, ast.Assign) and a.targets[0].id == "test")
                    full[n.split("/")[-1][:-3]] = ast.literal_eval(value)
        assert set(visible) == set(full)
        for q, test in visible.items():
            shown = {c["code"] for c in _cases(test)}
            hidden = {c["code"] for c in _cases(full[q]) if c["hidden"]}
            assert shown and not any(c["hidden"] for c in _cases(test))  # the student sees no hidden case
            assert shown <= {c["code"] for c in _cases(full[q])}  # the autograder runs the visible ones ...
            assert hidden and not hidden & shown  # ... and hidden ones that differ
        n_questions += len(visible)
        student = "".join(c.source for c in nbformat.read(p["student"], 4).cells)
        assert "# SOLUTION" not in student and "grader.check(" in student
    assert n_questions >= 7  # six exercises + the capstone


@pytest.mark.parametrize("name", CW.assignments())
def test_solutions_score_full_marks_and_stubs_zero(made, name):
    out, paths = made
    solved = CW.grade(paths[name]["autograder"], paths[name]["solution"], out / "graded_solution" / name)
    stub = CW.grade(paths[name]["autograder"], paths[name]["student"], out / "graded_stub" / name)
    assert solved["questions"] and set(solved["questions"]) == set(stub["questions"])
    for q, v in solved["questions"].items():
        assert v["score"] == v["max_score"] > 0, (q, v)
        assert stub["questions"][q]["score"] == 0, (q, stub["questions"][q])
    assert json.loads((out / "graded_stub" / name / "results.json").read_text())["tests"]


def test_the_command_refuses_bad_input(made, tmp_path):
    with pytest.raises(ValueError, match="unknown assignment 'hw9'"):
        CW.CourseworkCommand(assignment="hw9").validated()
    with pytest.raises(ValueError, match="needs --assignment"):
        CW.CourseworkCommand(action="grade").validated()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        CW.CourseworkCommand(action="grade", assignment="hw1_methods", submissions=("nope.ipynb",)).validated()
    out, paths = made
    sub = tmp_path / "alice.ipynb"
    sub.write_bytes(paths["hw1_methods"]["student"].read_bytes())
    res = CW.run_command(CW.CourseworkCommand(action="grade", assignment="hw1_methods", submissions=(str(sub),),
                                              out=str(out)))
    assert res["grades"][0]["score"] == 0 and res["path"].is_file()


@pytest.mark.parametrize("name", ["hw1_methods", "hw2_capstone", "hw3_manipulation"])
def test_the_stated_marks_are_the_questions_points(name):
    import re

    text = (CW.MASTERS_DIR / f"{name}.py").read_text()
    stated = [float(x) for x in re.findall(r"Marks: (\d+)", text)]
    assert stated == [CW.marks(name)], (stated, CW.marks(name))


def test_a_bad_or_endless_submission_is_one_entry_and_grades_accumulate(made, tmp_path):
    """Not a notebook: a one-line entry; an endless loop: stopped at --timeout (its process group
    killed), one entry; the batch goes on; grading again adds to grades.json, written atomically."""
    out, paths = made
    alice, bob, carol = tmp_path / "alice.ipynb", tmp_path / "bob.txt", tmp_path / "carol.ipynb"
    alice.write_bytes(paths["hw1_methods"]["student"].read_bytes())
    bob.write_text("print('my answers')\n")
    nb = json.loads(alice.read_text())
    nb["cells"].insert(0, {"cell_type": "code", "metadata": {}, "execution_count": None, "outputs": [],
                           "source": ["while True:\n", "    pass\n"]})
    carol.write_text(json.dumps(nb))
    res = CW.run_command(CW.CourseworkCommand(action="grade", assignment="hw1_methods",
                                              submissions=(str(bob), str(alice)), out=str(out)))
    by = {Path(g["submission"]).name: g for g in res["grades"]}
    assert "not a Jupyter notebook" in by["bob.txt"]["error"] and "\n" not in by["bob.txt"]["error"]
    assert by["bob.txt"]["score"] == 0 and by["bob.txt"]["max_score"] == CW.marks("hw1_methods")
    assert "error" not in by["alice.ipynb"] and by["alice.ipynb"]["score"] == 0
    import time
    t0 = time.time()
    res = CW.run_command(CW.CourseworkCommand(action="grade", assignment="hw1_methods", submissions=(str(carol),),
                                              out=str(out), timeout=20.0))
    assert time.time() - t0 < 60 and "past the 20 s limit" in res["grades"][0]["error"]
    kept = {Path(g["submission"]).name for g in json.loads(res["path"].read_text())["grades"]}
    assert {"alice.ipynb", "bob.txt", "carol.ipynb"} <= kept
    assert not list(res["path"].parent.glob(".tmp-*"))
