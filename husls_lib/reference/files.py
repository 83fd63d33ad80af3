"""The shipped reference: generate, write and load ``data/reference/``.

Regenerate with ``python -m husls_lib.reference generate`` (writes ``h1_walk.csv``,
``h1_walk_cycle.npz``, ``h1_walk.json`` into ``runs/reference``) and publish with ``python -m
husls_lib.ship reference runs/reference``. Data files (already in ``--out``, else the shipped
ones) that the regenerated arrays match to within :data:`KEEP_TOLERANCE` are kept byte for byte
(the shipped policies were trained on them), and only ``h1_walk.json`` (validation, provenance)
is new; ``h1_walk.json`` says which.
"""
from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib import writes as W
from husls_lib.paths import REFERENCE_DIR
from husls_lib.paths import repo_relative
from husls_lib.provenance import git_revision
from husls_lib.reference.generator import GaitConfig, GeneratedWalk, clip_from_qpos, generate_walk
from husls_lib.reference.lafan import clip_rows
from husls_lib.reference.lafan import write_csv
from husls_lib.reference.motion import Reference, build_reference
from husls_lib.reference.validation import format_report, validate
from husls_lib.writes import copy_file, write_json

DATA_DIR = REFERENCE_DIR  # the shipped reference files (husls_lib.paths)
CSV_NAME, CYCLE_NAME, META_NAME = "h1_walk.csv", "h1_walk_cycle.npz", "h1_walk.json"
COMMAND = "python -m husls_lib.reference generate"
KEEP_TOLERANCE = 1e-5  # m / rad: existing data files this close to the regenerated arrays are kept


def blend_seam(qpos: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """Make a cycle (N+1, 18) with closing frame exactly periodic: frame N := frame 0 + shift.

    The small closure error is spread linearly over the cycle (joints and root position;
    root orientation by a growing fraction of the residual rotation). Returns (N, 18).
    """
    q = qpos.copy()
    n = len(q) - 1
    a = (np.arange(n + 1) / n)[:, None]
    q[:, :3] += a * (q[0, :3] + shift - q[n, :3])
    q[:, 7:] += a * (q[0, 7:] - q[n, 7:])
    resid = Q.to_axis_angle(Q.mul(Q.conj(q[n, 3:7]), q[0, 3:7]))
    q[:, 3:7] = Q.normalize(Q.mul(q[:, 3:7], Q.from_axis_angle(a * resid)))
    return q[:n]


def make_references(walk: GeneratedWalk, dt: float = C.CONTROL_DT) -> tuple[Reference, Reference]:
    """(periodic cycle, whole walk) as :class:`Reference` at ``1/dt`` Hz, from the generator frames."""
    step = int(round(walk.config.rate * dt))
    if abs(walk.config.rate * dt - step) > 1e-9:
        raise ValueError(f"control dt {dt} s is not a multiple of the generator step")
    s = walk.cycle_frames(closing=True)
    cyc = blend_seam(walk.qpos[s], walk.cycle_shift)[::step]
    cycle_clip = clip_from_qpos(cyc, 1.0 / dt)
    contact = walk.plan.contact[s][:-1][::step]
    cycle = build_reference(cycle_clip, dt, loop=True, cycle_shift=walk.cycle_shift,
                            contact=contact, source=COMMAND + " (periodic cycle)")
    full = build_reference(walk.clip(fps=1.0 / dt), dt, contact=walk.plan.contact[::step],
                           source=COMMAND + " (whole walk)")
    return cycle, full


def difference_to_files(out_dir, clip_csv: np.ndarray, cycle: Reference) -> float | None:
    """Largest absolute difference between regenerated arrays (the CSV's rows ``clip_csv``,
    the cycle's arrays) and the files already in ``out_dir``; None if either file is missing."""
    csv, npz = Path(out_dir) / CSV_NAME, Path(out_dir) / CYCLE_NAME
    if not (csv.is_file() and npz.is_file()):
        return None
    old_csv, old = np.loadtxt(csv, delimiter=","), Reference.load(npz)
    if old_csv.shape != clip_csv.shape or old.qpos.shape != cycle.qpos.shape:
        return float("inf")
    diffs = [np.abs(old_csv - clip_csv).max()] + [
        np.abs(getattr(old, k) - getattr(cycle, k)).max()
        for k in ("qpos", "qvel", "site_pos", "site_quat", "site_vel", "com", "cycle_shift")]
    return float(max(diffs))


def generate_reference_files(out_dir=DATA_DIR, cfg: GaitConfig | None = None,
                             replay_seconds: float = 10.0, progress: bool = True) -> dict:
    """Generate, validate and write the reference files to ``out_dir`` (existing data files
    kept when they match, see the module docstring). Returns the validation report."""
    cfg = cfg or GaitConfig()
    out_dir = Path(out_dir)
    t0 = time.time()
    walk = generate_walk(cfg, progress=progress)
    cycle, full = make_references(walk)
    report = validate(walk, cycle, full, replay_seconds=replay_seconds)
    clip = walk.clip(fps=30.0)
    # the data files the policies were trained on are kept byte for byte when the arrays match:
    # those in out_dir, else the shipped ones (copied into out_dir, so `ship reference` keeps them)
    against = out_dir if (out_dir / CYCLE_NAME).is_file() else DATA_DIR
    diff = difference_to_files(against, np.round(clip_rows(clip), 8), cycle)
    kept = diff is not None and diff <= KEEP_TOLERANCE
    if not kept:
        write_csv(out_dir / CSV_NAME, clip)
        cycle.save(out_dir / CYCLE_NAME)
    elif against != out_dir:
        for name in (CSV_NAME, CYCLE_NAME):
            copy_file(against / name, out_dir / name)
    out_dir.mkdir(parents=True, exist_ok=True)
    meta = {"command": f"{COMMAND} --out {repo_relative(out_dir)}", "git_revision": git_revision(),
            "generated_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
            "wall_time_s": round(time.time() - t0, 1), "gait_config": dataclasses.asdict(cfg),
            "files": {CSV_NAME: "whole walk, LAFAN1-H1 CSV layout, 30 fps (H1 arm joints 0)",
                      CYCLE_NAME: "one periodic gait cycle at the control rate (Reference.load)"},
            "data_files": (f"kept: the regenerated arrays match them to {diff:.1e} (<= {KEEP_TOLERANCE:g})"
                           if kept else "written by this command"),
            "validation": report}
    write_json(out_dir / META_NAME, meta)
    if progress:
        print(format_report(report))
    return report


def load_default(path=None) -> Reference:
    """The shipped periodic walking cycle (``data/reference/h1_walk_cycle.npz``)."""
    path = Path(path) if path else DATA_DIR / CYCLE_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found; regenerate it with `{COMMAND}`")
    return Reference.load(path)


def reference_publication(folder):
    """``ship reference``: a reference generated at the default gait size (all three files) ->
    ``data/reference``."""
    folder = W.finished_source(folder, "reference folder")
    files = {n: Path(folder) / n for n in (CSV_NAME, CYCLE_NAME, META_NAME)}
    missing = [n for n, p in files.items() if not p.is_file()]
    if missing:
        raise ValueError(f"{folder}: files missing: {missing}")
    cycles = W.read_json(files[META_NAME]).get("gait_config", {}).get("n_cycles")
    if cycles != GaitConfig.n_cycles:
        raise ValueError(f"{files[META_NAME]}: {cycles} cycles; the shipped reference walks {GaitConfig.n_cycles}")
    return W.Publication(DATA_DIR, files)
