"""Copy a training run into data/policies/<name> with only its newest checkpoint.

    python tools/ship_policy.py runs/NAME <name>

Keeps log.csv (rows past that checkpoint dropped) and run.json (its "checkpoints" list then names the one shipped checkpoint;
"shipped_from" records the run folder), so the folder stays small (< 20 MB) and
`python -m husls_lib.train ... --out data/policies/<name> --resume` continues it.
"""
import json
import shutil
import sys
from pathlib import Path

from husls_lib.train import CKPT_DIR, LOG_NAME, META_NAME, POLICIES_DIR, latest_checkpoint, truncate_log


def ship(run: Path, name: str) -> Path:
    ckpt, step = latest_checkpoint(run)
    dest = POLICIES_DIR / name
    keep = {p.name for p in dest.glob("*")} & {"evaluation.json", "walk.mp4"}
    if dest.exists():
        for p in dest.iterdir():
            if p.name not in keep:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copytree(ckpt, dest / CKPT_DIR / ckpt.name)
    shutil.copy(run / LOG_NAME, dest / LOG_NAME)
    dropped = truncate_log(dest / LOG_NAME, step)  # rows past the shipped checkpoint
    meta = json.loads((run / META_NAME).read_text())
    if meta.get("status") == "running":  # the run was stopped (or is still going) past this point
        meta["status"] = "stopped"
    meta.update(checkpoints=[step], shipped_from=str(run), shipped_step=step,
                log_rows_dropped_past_checkpoint=dropped)
    (dest / META_NAME).write_text(json.dumps(meta, indent=1))
    size = sum(p.stat().st_size for p in dest.rglob("*") if p.is_file()) / 2 ** 20
    print(f"shipped {run} step {step} -> {dest} ({size:.1f} MB)")
    return dest


if __name__ == "__main__":
    ship(Path(sys.argv[1]).resolve(), sys.argv[2])
