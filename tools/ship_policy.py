"""Copy a training run into data/policies/<name> with only its newest checkpoint.

    python tools/ship_policy.py runs/NAME <name>
    python tools/ship_policy.py --refresh FOLDER [FOLDER ...]   # fix metadata of shipped folders

Keeps log.csv (rows past that checkpoint dropped) and run.json (its "checkpoints" list then names
the one shipped checkpoint; "shipped_from" records the run folder; the checkpoint's sha256 is
recorded for `load_policy` to verify), so the folder stays small (< 20 MB) and `python -m
husls_lib.train ... --out data/policies/<name> --resume` continues it. Paths in the metadata are
relative to the repository root. ``--refresh`` rewrites an existing folder's metadata that way
(absolute paths of the machine that made it -> relative; checkpoint digests; orbax's marker).
"""
import json
import shutil
import sys
from pathlib import Path

from husls_lib import paths as P
from husls_lib.train import (CKPT_DIR, LOG_NAME, META_NAME, POLICIES_DIR, relative_commit_marker,
                             checkpoint_digest, complete_checkpoints, latest_checkpoint, truncate_log)


def relativize(x, roots=(str(P.ROOT) + "/", "/work/main/")):
    """Strings with an absolute path under the repository (or the machine's old checkout
    ``/work/main``) made relative, recursively."""
    if isinstance(x, dict):
        return {k: relativize(v, roots) for k, v in x.items()}
    if isinstance(x, list):
        return [relativize(v, roots) for v in x]
    if isinstance(x, str):
        for r in roots:
            x = x.replace(r, "")
    return x


def refresh(folder: Path) -> None:
    """Relative paths, checkpoint digests and relative orbax markers for a shipped run folder."""
    meta_file = folder / META_NAME
    meta = relativize(json.loads(meta_file.read_text()))
    digests = {}
    for step, ckpt in complete_checkpoints(folder):
        relative_commit_marker(ckpt)
        digests[str(step)] = checkpoint_digest(ckpt)
    meta["checkpoint_sha256"] = digests
    meta_file.write_text(json.dumps(meta, indent=1, allow_nan=False))
    for extra in ("evaluation.json",):
        f = folder / extra
        if f.is_file():
            f.write_text(json.dumps(relativize(json.loads(f.read_text())), indent=1))


def ship(run: Path, name: str) -> Path:
    ckpt, step = latest_checkpoint(run)
    dest = POLICIES_DIR / name
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    shutil.copytree(ckpt, dest / CKPT_DIR / ckpt.name)
    shutil.copy(run / LOG_NAME, dest / LOG_NAME)
    dropped = truncate_log(dest / LOG_NAME, step)  # rows past the shipped checkpoint
    meta = json.loads((run / META_NAME).read_text())
    if meta.get("status") == "running":  # the run was stopped (or is still going) past this point
        meta["status"] = "stopped"
    meta.update(checkpoints=[step], shipped_from=P.repo_relative(run), shipped_step=step,
                log_rows_dropped_past_checkpoint=dropped)
    (dest / META_NAME).write_text(json.dumps(meta, indent=1))
    refresh(dest)
    size = sum(p.stat().st_size for p in dest.rglob("*") if p.is_file()) / 2 ** 20
    print(f"shipped {run} step {step} -> {dest} ({size:.1f} MB); evaluate it with "
          f"`python -m husls_lib.evaluate --policy {P.repo_relative(dest)} --out {P.repo_relative(dest)}`")
    return dest


if __name__ == "__main__":
    if sys.argv[1] == "--refresh":
        for f in sys.argv[2:]:
            refresh(Path(f))
            print("refreshed", f)
    else:
        ship(Path(sys.argv[1]).resolve(), sys.argv[2])
