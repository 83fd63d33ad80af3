"""Writes that cannot leave a half-made file, and a lock per output folder.

Every file the package writes (JSON, Markdown/CSV, PNG/PDF, npz, mp4, checkpoint markers) goes
through :func:`atomic_path`: the bytes go to a temporary file beside the target, which replaces
the target with ``os.replace`` only once it is complete, with the mode the umask gives (not
mkstemp's 0600: a lecturer's shared runs folder stays readable). A process killed mid-write (or a
full disk) leaves the old file, never a 0-byte or truncated one. :func:`folder_lock` keeps a second
process from writing a folder that one is writing (``train --overwrite`` included).

The artefact layer: a producer declares what it ships as a :class:`Publication` (checked files and
the shipped folder) beside the code that writes them; :func:`publish` swaps them in
(``python -m husls_lib.ship`` is the door).
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import tempfile
from pathlib import Path

LOCK_NAME = ".husls.lock"       # in a folder being written (held with flock while the process lives)
STAGING_PREFIX = ".staging-"    # folders of staged writes (paths.staged_writes)
TMP_PREFIX = ".tmp-"            # temporary files of atomic_path


def umask() -> int:
    """The process's umask (read by setting and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path):
    """``with atomic_path(p) as tmp:`` write the file ``tmp`` (same folder, same suffix); it
    replaces ``p`` when the block ends without an error, else it is removed and ``p`` is as it
    was. The folder is created."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=TMP_PREFIX + path.stem + "-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        with open(tmp, "rb+") as fh:  # on disk before the rename
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~umask())  # as open() would make it (mkstemp's are 0600)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path, text: str) -> Path:
    """``path`` holds ``text`` (UTF-8), written atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_json(path, obj, **kw) -> Path:
    """``obj`` as strict JSON (no NaN: ``ValueError``), indented, written atomically."""
    kw.setdefault("indent", 1)
    return write_text(path, json.dumps(obj, allow_nan=False, **kw))


def savez(path, compressed: bool = True, **arrays) -> Path:
    """``np.savez(_compressed)`` of ``arrays`` to ``path`` (must end in .npz), written atomically."""
    import numpy as np

    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"{path}: an npz file must end in .npz")
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            (np.savez_compressed if compressed else np.savez)(fh, **arrays)
    return path


def copy_file(src, dest) -> Path:
    """Copy ``src`` to ``dest`` atomically (a reader never sees a part of it)."""
    with atomic_path(dest) as tmp:
        shutil.copyfile(src, tmp)
    return Path(dest)


def remove_stale(folder) -> list[str]:
    """Remove leftovers of killed runs in ``folder`` (staging folders, temporary files); returns
    their names. Call it while holding the folder's lock."""
    folder = Path(folder)
    gone = []
    if folder.is_dir():
        for p in folder.iterdir():
            if p.name.startswith(STAGING_PREFIX) and p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
                gone.append(p.name)
            elif p.name.startswith(TMP_PREFIX) and p.is_file():
                p.unlink(missing_ok=True)
                gone.append(p.name)
    return gone


@contextlib.contextmanager
def folder_lock(folder):
    """``with folder_lock(out):`` this process alone writes ``out`` (created): an exclusive
    ``flock`` on ``out/.husls.lock``, released when the block ends or the process dies.
    ``ValueError`` naming the folder (and the holder's pid) if another process holds it. Stale
    staging folders and temporary files of killed runs are removed once the lock is held; a
    folder this call created that holds nothing else at the end is removed again."""
    import fcntl

    folder = Path(folder)
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    fh = open(folder / LOCK_NAME, "a+")
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.seek(0)
        holder = fh.read().strip() or "?"
        fh.close()
        raise ValueError(f"{folder} is being written by another process (pid {holder}); wait for it "
                         "to finish or write elsewhere") from None
    try:
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        remove_stale(folder)
        yield folder
    finally:
        with contextlib.suppress(OSError):
            fh.truncate(0)
        if created and [p.name for p in folder.iterdir()] == [LOCK_NAME]:  # refused or failed before
            with contextlib.suppress(OSError):                           # writing: no empty folder
                (folder / LOCK_NAME).unlink()
                folder.rmdir()
        fh.close()  # closing releases the flock


def is_locked(folder) -> bool:
    """True if another process holds :func:`folder_lock` on ``folder`` now."""
    import fcntl

    lock = Path(folder) / LOCK_NAME
    if not lock.is_file():
        return False
    with open(lock, "a+") as fh:
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
    return False


def save_figure(fig, path) -> list[Path]:
    """Save a matplotlib ``fig`` as PNG and PDF, each atomically, (``path`` without or with either suffix); the PDF carries no
    creation date, so the same figure gives the same bytes."""
    path = Path(path)
    path = path.with_suffix("") if path.suffix in (".png", ".pdf") else path
    out = [path.with_name(path.name + ".png"), path.with_name(path.name + ".pdf")]
    for p in out:
        with atomic_path(p) as tmp:  # a killed run leaves the old figure, not a 0-byte one
            meta = {"CreationDate": None} if p.suffix == ".pdf" else None
            fig.savefig(tmp, dpi=150, bbox_inches="tight", format=p.suffix[1:], metadata=meta)
    return out


# ------------------------------------------------------------------ the artefact layer --
def read_json(path) -> dict:
    """A JSON file's object; ``FileNotFoundError`` / ``ValueError`` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON ({err})") from None


def finished_source(path, what: str) -> Path:
    """``path`` (a file or folder a producer wrote), checked to exist and not to be in writing (its
    folder's lock not held by another process)."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{what} {str(p)!r} does not exist")
    folder = p if p.is_dir() else p.parent
    if is_locked(folder):
        raise ValueError(f"{folder} is being written by another process: ship it when that run ends")
    return p


def plain_name(name: str) -> str:
    """``name`` if it is a plain folder name (no ``/``, no leading dot), else ``ValueError``."""
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"name {name!r} must be a plain folder name")
    return name


@dataclasses.dataclass(frozen=True)
class Publication:
    """What a producer ships: checked files into one shipped folder."""
    dest: Path            # the shipped folder (under data/ or figures/)
    files: dict           # name relative to dest -> source Path, or bytes the check made (e.g. metadata)
    whole: bool = False   # True: dest holds exactly these files after (swapped in); False: they replace their namesakes
    verify: object = None  # optional (dest) -> None, run on the shipped copy (e.g. its checkpoint digest)


def _put(src, target: Path) -> None:
    if isinstance(src, bytes):
        target.write_bytes(src)
    else:
        shutil.copyfile(src, target)


def swap_folder(src_files: dict, dest) -> Path:
    """Make folder ``dest`` hold exactly ``src_files`` (relative name -> source path or bytes):
    built in a staging folder beside it, then swapped in by two renames (the old one removed after)."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(dest.parent)  # leftovers of a killed ship (the caller holds the publishing lock)
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX + dest.name + "-", dir=dest.parent))
    os.chmod(stage, 0o777 & ~umask())  # the folder as mkdir would make it (mkdtemp's are 0700)
    try:
        for rel, src in src_files.items():
            (stage / rel).parent.mkdir(parents=True, exist_ok=True)
            _put(src, stage / rel)
        old = None
        if dest.exists():
            old = dest.parent / f"{STAGING_PREFIX}old-{dest.name}-{stage.name[-8:]}"
            dest.rename(old)
        stage.rename(dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    return dest


def replace_files(src_files: dict, dest_dir) -> list[Path]:
    """Copy ``src_files`` (name -> source path or bytes) into ``dest_dir``: each staged beside its
    target under a unique name first, then every target replaced (``os.replace``) once all exist."""
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    remove_stale(dest_dir)  # leftovers of a killed ship (the caller holds the publishing lock)
    staged = []
    try:
        for name, src in src_files.items():
            fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{Path(name).stem}-", suffix=Path(name).suffix,
                                       dir=dest_dir)
            os.close(fd)
            staged.append((Path(tmp), dest_dir / name))
            _put(src, Path(tmp))
            os.chmod(tmp, 0o666 & ~umask())
        for tmp, target in staged:
            tmp.replace(target)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
    return [t for _, t in staged]


def publish(*pubs: Publication) -> list[Path]:
    """Swap each publication in (every source is read before its folder changes); returns the
    shipped folders (``whole``) or files."""
    out = []
    for pub in pubs:
        out += [swap_folder(pub.files, pub.dest)] if pub.whole else replace_files(pub.files, pub.dest)
        if pub.verify is not None:
            pub.verify(pub.dest)
    return out
