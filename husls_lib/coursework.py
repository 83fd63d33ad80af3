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
gradebook database, no Jupyter server extension), and its results are JSON. Time limits are
part of the tests (a hidden test times the student's function). docs/coursework.md is the
lecturer's guide.
"""
from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

from husls_lib import commands as CM
from husls_lib import paths as P

MASTERS_DIR = P.ROOT / "notebooks" / "coursework"
OUT_DIR = P.RUNS_DIR / "coursework"


def assignments() -> tuple[str, ...]:
    """The names of the master notebooks (``notebooks/coursework/*.ipynb``)."""
    return tuple(sorted(p.stem for p in MASTERS_DIR.glob("*.ipynb")))


def _master(name: str) -> Path:
    if name not in assignments():
        raise ValueError(f"unknown assignment {name!r}; allowed: {list(assignments())}")
    return MASTERS_DIR / f"{name}.ipynb"


def _otter(*args, cwd=None) -> subprocess.CompletedProcess:
    """Run the otter CLI (``python -m otter``); ``RuntimeError`` with its output if it fails."""
    run = subprocess.run([sys.executable, "-m", "otter", *map(str, args)], capture_output=True, text=True, cwd=cwd)
    if run.returncode != 0:
        raise RuntimeError(f"otter {' '.join(map(str, args))} failed:\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}")
    return run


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


def grade(autograder, submission, out) -> dict:
    """``otter run`` of one ``submission`` notebook with the ``autograder`` zip, results into
    ``out`` (``results.json``): ``{"questions": {name: {"score", "max_score"}}, "score", "max_score"}``
    (points; every question is listed, also one that scored 0)."""
    submission, autograder = Path(submission), Path(autograder)
    for p, what in ((submission, "submission"), (autograder, "autograder zip")):
        if not p.is_file():
            raise FileNotFoundError(f"{what} {str(p)!r} does not exist")
    out = P.check_output(Path(out))
    out.mkdir(parents=True, exist_ok=True)
    _otter("run", "-a", autograder.resolve(), "-o", out.resolve(), "--no-logo", submission.resolve())
    tests = json.loads((out / "results.json").read_text())["tests"]
    qs = {t["name"]: {"score": float(t.get("score") or 0.0), "max_score": float(t["max_score"])}
          for t in tests if t.get("max_score") is not None}
    return {"submission": str(submission), "questions": qs, "score": sum(q["score"] for q in qs.values()),
            "max_score": sum(q["max_score"] for q in qs.values())}


@dataclasses.dataclass(frozen=True)
class CourseworkCommand:
    """Everything ``python -m husls_lib.coursework`` takes (the CLI and the repeat line derive from it)."""

    action: str = CM.option("assign", "assign: make the student and autograder versions; grade: score submissions",
                            always=True, choices=["assign", "grade"])
    assignment: str | None = CM.option(None, "one master (notebooks/coursework/<name>.ipynb; default: every one "
                                       "for assign, required for grade)")
    submissions: tuple | None = CM.option(None, "notebooks to grade (grade)", path=True)
    out: str = CM.option(str(OUT_DIR), "folder for the assignments and the grades", path=True)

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
    grades = []
    for s in cmd.submissions:
        g = grade(zip_path, s, out / cmd.assignment / "graded" / Path(s).stem)
        grades.append(g)
        print(f"{g['score']:g} / {g['max_score']:g}  {s}  " +
              ", ".join(f"{q} {v['score']:g}/{v['max_score']:g}" for q, v in g["questions"].items()))
    path = out / cmd.assignment / "grades.json"
    path.write_text(json.dumps({"command": cmd.command(), "grades": grades}, indent=1))
    print("->", path)
    return {"grades": grades, "path": path}


def main() -> None:
    """The command line: ``python -m husls_lib.coursework --help``."""
    CM.run_cli("python -m husls_lib.coursework", CourseworkCommand, run_command, __doc__.split("\n")[0])


if __name__ == "__main__":
    main()
