"""Coursework: graded exercises on husls_lib, made and graded with Otter-Grader.

The master notebooks ``notebooks/coursework/<name>.ipynb`` (jupytext sources beside them) hold
each exercise's prompt, reference solution (``# SOLUTION`` lines), visible tests and hidden,
weighted tests in Otter's format. ``assign`` runs ``otter assign`` on a master: a **student**
notebook (solutions replaced by ``...``, visible tests as ``grader.check`` cells) and an
**autograder** zip (every test, hidden ones included). ``grade`` runs ``otter run`` (local, no
Docker) on each submission and collects the scores::

    python -m husls_lib.coursework --action assign                       # runs/coursework/<name>/
    python -m husls_lib.coursework --action grade --assignment hw1_methods \\
        --submissions path/to/*.ipynb                                     # scores + grades.json

Why Otter and not nbgrader: one master file per assignment with the hidden tests inside it,
``otter run`` grades a notebook in a plain Python process (what CI here can do; no Docker, no
gradebook database, no Jupyter server extension), and its results are JSON. Each submission
runs in its own process group, stopped past ``--timeout`` s (an endless loop costs one entry, not
the batch); a submission that cannot be graded is a one-line entry in ``grades.json``, which
gathers every submission graded so far (a regraded one replaces its entry). A question's marks are
its ``points``; :func:`marks` sums them. docs/coursework.md is the lecturer's guide.
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

from husls_lib import commands as CM
from husls_lib import paths as P
from husls_lib import writes as W
from husls_lib.cli import one_line

MASTERS_DIR = P.ROOT / "notebooks" / "coursework"
OUT_DIR = P.RUNS_DIR / "coursework"


def assignments() -> tuple[str, ...]:
    """The names of the master notebooks (``notebooks/coursework/*.ipynb``)."""
    return tuple(sorted(p.stem for p in MASTERS_DIR.glob("*.ipynb")))


def _master(name: str) -> Path:
    if name not in assignments():
        raise ValueError(f"unknown assignment {name!r}; allowed: {list(assignments())}")
    return MASTERS_DIR / f"{name}.ipynb"


def _otter(*args, cwd=None, timeout: float | None = None) -> subprocess.CompletedProcess:
    """Run the otter CLI (``python -m otter``) in its own process group; ``RuntimeError`` with its
    output if it fails, ``TimeoutError`` (the whole group killed) past ``timeout`` s."""
    import os
    import signal

    cmd = [sys.executable, "-m", "otter", *map(str, args)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd,
                            start_new_session=True)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # otter and whatever the submission started
        proc.communicate()
        raise TimeoutError(f"otter {args[0]} ran past the {timeout:g} s limit per submission") from None
    if proc.returncode != 0:
        raise RuntimeError(f"otter {' '.join(map(str, args))} failed:\n{out[-2000:]}\n{err[-2000:]}")
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def marks(name: str) -> float:
    """The marks of master ``name``: the sum of its questions' ``points`` (Otter's question configs)."""
    import re

    text = _master(name).with_suffix(".py").read_text()
    blocks = re.findall(r"# # BEGIN QUESTION\n((?:# .*\n)+)", text)
    return float(sum(float(m) for b in blocks for m in re.findall(r"^# points: ([\d.]+)$", b, re.M)))


def assign(name: str, out=OUT_DIR) -> dict:
    """``otter assign`` on master ``name`` into ``out/<name>`` (replaced): returns the paths of
    the ``student`` notebook, the ``solution`` notebook (autograder copy) and the ``autograder`` zip."""
    import shutil

    master = _master(name)
    dest = P.check_output(Path(out)) / name
    if dest.exists():
        shutil.rmtree(dest)
    _otter("assign", master, dest)
    return {"student": dest / "student" / f"{name}.ipynb", "solution": dest / "autograder" / f"{name}.ipynb",
            "autograder": autograder_zip(dest)}


def autograder_zip(dest: Path) -> Path:
    """The one autograder zip ``otter assign`` left in ``dest/autograder`` (its name has a timestamp)."""
    zips = sorted((Path(dest) / "autograder").glob(f"{Path(dest).name}-autograder_*.zip"))
    if len(zips) != 1:
        raise FileNotFoundError(f"{len(zips)} autograder zips in {Path(dest) / 'autograder'} (need one: run "
                                "`python -m husls_lib.coursework --action assign` first)")
    return zips[0]


def grade(autograder, submission, out, timeout: float = 600.0) -> dict:
    """``otter run`` of one ``submission`` notebook with the ``autograder`` zip, results into
    ``out`` (``results.json``), killed past ``timeout`` s: ``{"questions": {name: {"score",
    "max_score"}}, "score", "max_score"}`` (points; every question is listed, also one that scored 0).
    ``ValueError`` if the submission is not a notebook, ``TimeoutError`` past the limit."""
    submission, autograder = Path(submission), Path(autograder)
    for p, what in ((submission, "submission"), (autograder, "autograder zip")):
        if not p.is_file():
            raise FileNotFoundError(f"{what} {str(p)!r} does not exist")
    try:
        nb = json.loads(submission.read_text(encoding="utf-8"))
        if not isinstance(nb, dict) or "cells" not in nb:
            raise ValueError("no cells")
    except (UnicodeDecodeError, ValueError) as err:
        raise ValueError(f"submission {submission} is not a Jupyter notebook ({type(err).__name__}: "
                         f"{str(err).splitlines()[0][:80]})") from None
    out = P.check_output(Path(out))
    out.mkdir(parents=True, exist_ok=True)
    _otter("run", "-a", autograder.resolve(), "-o", out.resolve(), "--no-logo", submission.resolve(), timeout=timeout)
    tests = json.loads((out / "results.json").read_text())["tests"]
    qs = {t["name"]: {"score": float(t.get("score") or 0.0), "max_score": float(t["max_score"])}
          for t in tests if t.get("max_score") is not None}
    return {"submission": str(submission), "questions": qs, "score": sum(q["score"] for q in qs.values()),
            "max_score": sum(q["max_score"] for q in qs.values())}


def grade_batch(autograder, submissions, out, total: float, timeout: float = 600.0) -> list[dict]:
    """:func:`grade` each submission; one that cannot be graded (not a notebook, past the time
    limit, otter failing on it) is an entry with 0 of ``total`` points and its ``error`` in one
    line, and the batch goes on."""
    rows = []
    for s in submissions:
        try:
            rows.append(grade(autograder, s, Path(out) / Path(s).stem, timeout))
        except (ValueError, RuntimeError, TimeoutError, OSError) as err:
            rows.append({"submission": str(s), "questions": {}, "score": 0.0, "max_score": total,
                         "error": one_line(err)})
    return rows


def merge_grades(path, new: list[dict], command: str) -> dict:
    """``grades.json`` at ``path`` with ``new`` entries added (a submission graded again replaces its
    old entry; the others stay), written atomically; returns the record."""
    path = Path(path)
    old = json.loads(path.read_text())["grades"] if path.is_file() else []
    key = lambda g: str(Path(g["submission"]).resolve())  # noqa: E731
    merged = {key(g): g for g in old}
    merged.update({key(g): g for g in new})
    record = {"command": command, "grades": sorted(merged.values(), key=key)}
    W.write_json(path, record)
    return record


@dataclasses.dataclass(frozen=True)
class CourseworkCommand:
    """Everything ``python -m husls_lib.coursework`` takes (the CLI and the repeat line derive from it)."""
    action: str = CM.option("assign", "assign: make the student and autograder versions; grade: score submissions",
                            always=True, choices=["assign", "grade"])
    assignment: str | None = CM.option(None, "one master (notebooks/coursework/<name>.ipynb; default: every one "
                                       "for assign, required for grade)")
    submissions: tuple | None = CM.option(None, "notebooks to grade (grade)", path=True)
    out: str = CM.option(str(OUT_DIR), "folder for the assignments and the grades", path=True)
    timeout: float = CM.option(600.0, "s: the longest one submission may run before it is stopped (grade)",
                               low=1.0, high=86400.0)

    def validated(self) -> "CourseworkCommand":
        if self.assignment is not None:
            _master(self.assignment)
        if self.action == "grade":
            if self.assignment is None or not self.submissions:
                raise ValueError("--action grade needs --assignment NAME and --submissions FILE ...")
            for s in self.submissions:
                if not Path(s).is_file():
                    raise FileNotFoundError(f"submission {s!r} does not exist")
        elif self.submissions:
            raise ValueError("--submissions belongs to --action grade")
        P.check_output(Path(self.out))
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.coursework", self)


def run_command(cmd: CourseworkCommand) -> dict:
    """Run a :class:`CourseworkCommand`; prints what it made or the scores."""
    cmd = cmd.validated()
    out = Path(cmd.out)
    if cmd.action == "assign":
        made = {n: assign(n, out) for n in ([cmd.assignment] if cmd.assignment else assignments())}
        for n, paths in made.items():
            print(f"{n}: student {paths['student']}  autograder {paths['autograder']}")
        return made
    zip_path = autograder_zip(out / cmd.assignment)
    grades = grade_batch(zip_path, cmd.submissions, out / cmd.assignment / "graded", marks(cmd.assignment), cmd.timeout)
    for g in grades:
        print(f"{g['score']:g} / {g['max_score']:g}  {g['submission']}  " +
              (g["error"] if "error" in g else
               ", ".join(f"{q} {v['score']:g}/{v['max_score']:g}" for q, v in g["questions"].items())))
    path = out / cmd.assignment / "grades.json"
    merge_grades(path, grades, cmd.command())
    print("->", path)
    return {"grades": grades, "path": path}


def main() -> None:
    """The command line: ``python -m husls_lib.coursework --help``."""
    CM.run_cli("python -m husls_lib.coursework", CourseworkCommand, run_command, CM.summary(__doc__))


if __name__ == "__main__":
    main()
