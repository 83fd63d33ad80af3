"""The one door into the shipped folders (``data/``, ``figures/``).

Every command writes under ``runs/`` (its default; a shipped folder as ``--out`` is refused).
This command publishes a finished run. Each kind is declared by its producer as a
:class:`husls_lib.writes.Publication` (the checked files and the shipped folder), beside the code
that writes them; ``ship`` takes the publishing lock and swaps the files in::

    python -m husls_lib.ship policy runs/NAME NAME [--experiment] [--stopped]
    python -m husls_lib.ship evaluation runs/eval/NAME data/policies/NAME
    python -m husls_lib.ship bundle runs/bundles/NAME data/policies/NAME
    python -m husls_lib.ship results runs/results runs/figures
    python -m husls_lib.ship seeds runs/results_sets runs/figures_sets  # reproduce --policy-sets
    python -m husls_lib.ship sweep runs/results/gain_sweep.json
    python -m husls_lib.ship reference runs/reference
    python -m husls_lib.ship figure runs/robot robot            # or reference_cycle
    python -m husls_lib.ship experiment runs/NAME NAME          # scenario results -> data/experiments
    python -m husls_lib.ship push runs/push_a runs/push_b --name NAME
    python -m husls_lib.ship refresh data/policies/NAME          # relative paths, digests

A source folder that another process is writing (its lock is held) is refused.
"""
from __future__ import annotations

import argparse
import contextlib
from pathlib import Path
from typing import Callable, NamedTuple

from husls_lib import commands as CM
from husls_lib import evaluate as EV
from husls_lib import export as EX
from husls_lib import figures as F
from husls_lib import manipulation_study as MS
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import push as PU
from husls_lib import recording as RC
from husls_lib import reproduce as R
from husls_lib import scenarios as S
from husls_lib import writes as W
from husls_lib.cli import run_main
from husls_lib.reference.files import reference_publication

_HELD = []  # this process's publishing lock, while held (publishing() is re-entrant)


@contextlib.contextmanager
def publishing():
    """``with publishing():`` this process alone publishes: an exclusive lock on the shipped
    ``data/`` folder (:func:`husls_lib.writes.folder_lock`), held across every destination of one
    ship. A second ship meanwhile is refused with a one-line ``ValueError``."""
    if _HELD:
        yield
        return
    with W.folder_lock(P.DATA_DIR):
        _HELD.append(True)
        try:
            yield
        finally:
            _HELD.clear()


KEPT = ("evaluation.json", "README.md")  # an experiment folder keeps these when the new source has none


def experiment_publication(folder, name: str) -> W.Publication:
    """``ship experiment``: a folder of scenario results (``*.npz``, each self-consistent), a
    loco-manipulation study (:func:`husls_lib.manipulation_study.check_study`), push thresholds
    (:func:`husls_lib.push.threshold_files`) and / or a table over walkers
    (:func:`husls_lib.reproduce.walkers_files`), with its JSON files ->
    ``data/experiments/<name>``, swapped in whole (keeping :data:`KEPT` files the source lacks)."""
    folder = W.finished_source(folder, "results folder")
    dest = P.DATA_DIR / "experiments" / W.plain_name(name)
    npz = sorted(folder.glob("*.npz"))
    for f in npz:
        RC.load_results(f, cell=f.stem)
    study = MS.STUDY_FILES if (folder / "trials.json").is_file() else ()
    if study:
        MS.check_study(folder)
    thresholds, walkers = PU.threshold_files(folder), R.walkers_files(folder)
    if not npz and not study and not thresholds and not walkers:
        raise ValueError(f"{folder} holds no scenario results (*.npz), no loco-manipulation study (trials.json), "
                         f"no push thresholds ({PU.THRESHOLDS_FILE}) and no table over walkers ({R.WALKERS_JSON})")
    files = {f.name: f for f in [*npz, *sorted(folder.glob("*.json")), *(folder / s for s in study), *walkers.values()]}
    files.update({k: dest / k for k in KEPT if k not in files and (dest / k).is_file()})
    return W.Publication(dest, files, whole=True)


class Kind(NamedTuple):
    """One thing ``ship`` publishes: its producer's declaration and its command line."""
    publication: Callable  # (*args) -> the Publication (or a tuple of them), checked
    help: str              # the subcommand's one line
    args: tuple            # (name, argparse keywords) per argument


KINDS = {
    "policy": Kind(PF.policy_publication, "a finished training run -> data/policies/NAME", (
        ("run", dict(type=Path, help="the training run folder (runs/<name>)")),
        ("name", dict(help="the shipped folder's name")),
        ("--experiment", dict(action="store_true", help="to data/experiments/NAME instead")),
        ("--stopped", dict(action="store_true", help="also a run that was stopped or interrupted")))),
    "evaluation": Kind(EV.evaluation_publication, "a full evaluation -> the shipped policy folder it evaluated", (
        ("eval_dir", dict(type=Path, help="the evaluation folder (runs/eval/<name>)")),
        ("policy_dir", dict(type=Path, help="the shipped policy folder it evaluated")),
        ("--as", dict(dest="name", default=None, help="file name (default evaluation.json)")))),
    "bundle": Kind(EX.bundle_publication, "a numpy bundle -> <policy_dir>/bundle", (
        ("bundle_dir", dict(type=Path, help="the exported bundle (runs/bundles/<name>)")),
        ("policy_dir", dict(type=Path, help="the shipped policy folder it was exported from")))),
    "results": Kind(R.results_publication, "every study cell + figures + results.md -> data/study, figures", (
        ("results_dir", dict(type=Path, help="reproduce's --out (runs/results)")),
        ("figures_dir", dict(type=Path, help="reproduce's --figures (runs/figures)")))),
    "seeds": Kind(R.seeds_publication, "reproduce --policy-sets' seed-level claims -> data/study, figures", (
        ("results_dir", dict(type=Path, help="reproduce --policy-sets' --out (one folder per set)")),
        ("figures_dir", dict(type=Path, help="its --figures (seed_level.json, seed_level.md)")))),
    "sweep": Kind(S.sweep_publication, "the whole gain sweep -> data/study/gain_sweep.json", (
        ("path", dict(type=Path, help="the sweep's gain_sweep.json")),)),
    "reference": Kind(reference_publication, "a generated reference -> data/reference", (
        ("folder", dict(type=Path, help="reference generate's --out (runs/reference)")),)),
    "figure": Kind(F.figure_publication, f"one of {list(F.SHIPPED_FIGURES)} -> figures/", (
        ("stem", dict(type=Path, help="path without suffix (.png + .pdf)")),
        ("name", dict(choices=F.SHIPPED_FIGURES, help="the shipped figure it replaces")))),
    "experiment": Kind(experiment_publication, "a folder of scenario results, a manipulation study, push "
                       "thresholds (push --thresholds) or a table over walkers (reproduce --walkers) -> data/experiments/NAME", (
        ("folder", dict(type=Path, help="the folder of scenario results, study or push_thresholds*.json files")),
        ("name", dict(help="the experiment's folder name")))),
    "push": Kind(PU.push_publication, "push tables (push --controllers) -> data/experiments/NAME", (
        ("paths", dict(type=Path, nargs="+", help="folders with push_table.json (or the files)")),
        ("--name", dict(required=True, help="the experiment's folder name")))),
    "refresh": Kind(PF.refresh, "fix a shipped run folder's metadata (relative paths, digests)", (
        ("folder", dict(type=Path, help="a shipped run folder")),)),
}


def ship(kind: str, *args, **kwargs) -> list[Path]:
    """Publish one :data:`KINDS` entry: its producer checks the source and declares the files,
    then they are swapped in under :func:`publishing`. Returns the shipped folders or files."""
    if kind not in KINDS:
        raise ValueError(f"kind {kind!r}: allowed {list(KINDS)}")
    with publishing():
        pubs = KINDS[kind].publication(*args, **kwargs)
        return W.publish(*(pubs if isinstance(pubs, tuple) else (pubs,)))


def main(argv=None) -> None:
    """The command line: ``python -m husls_lib.ship --help``."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.ship", description=CM.summary(__doc__),
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=CM.details(__doc__))
    sub = parser.add_subparsers(dest="kind", required=True)
    for kind, k in KINDS.items():
        p = sub.add_parser(kind, help=k.help)
        for name, kw in k.args:
            p.add_argument(name, **kw)

    def act(a):
        params = {k: v for k, v in vars(a).items() if k != "kind"}
        for d in ship(a.kind, **params):
            print("shipped ->", P.repo_relative(d))

    run_main(parser, act, argv)


if __name__ == "__main__":
    main()
