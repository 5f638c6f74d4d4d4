"""A generated folder changed as a whole (stdlib only: derive does not import sleigh).

Every writer of a generated folder holds its lock (``flock`` on ``<folder>/.lock``) while it
reads the registry and manifest there, merges, writes and prunes, so two ``sleigh
generate --out`` into one folder at once do not drop each other's laws. The new files are
written into a temporary folder inside it (``.tmp-*``, on the same file system), each
flushed to disk, then moved in with ``os.replace``: the laws' files first, ``registry.py``
and ``MANIFEST.json`` last. A run killed half way leaves each file whole, the old registry
while any law file is not yet in place, and a temporary folder that the next run removes;
``sleigh.load`` refuses a law whose modules then come from two runs (their
``INPUTS_SHA256`` differ). Files get the modes of the umask (``0666 & ~umask``). A failed
write (disk full) removes its temporary files and is reported as one line.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import tempfile
from pathlib import Path

from derive.errors import LawError

LOCK_NAME = ".lock"
TMP_PREFIX = ".tmp-"
#: Moved in last, in this order: a reader that finds a law in the registry finds its files.
LAST = ("registry.py", "MANIFEST.json")


class WriteError(LawError):
    """Writing a generated folder failed (disk full, no permission): one line naming the
    path and the reason."""


def _error(path, exc: OSError, note: str) -> WriteError:
    return WriteError(f"{path}: cannot write ({exc.strerror or exc}){note}")


@contextlib.contextmanager
def locked(folder: Path):
    """Hold the folder's lock (created with the folder if need be) for the ``with`` block;
    waits while another process holds it. Not re-entrant: take it once per process."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = os.open(folder / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise _error(folder / LOCK_NAME, exc, "") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def remove_leftovers(folder: Path) -> list[Path]:
    """Remove the temporary files and folders a killed or failed run left in ``folder``
    (``.tmp-*`` at its top and in its law folders). Call with the lock held."""
    removed = []
    if not folder.is_dir():
        return removed
    for p in sorted(folder.iterdir()):
        if p.name.startswith(TMP_PREFIX):
            shutil.rmtree(p) if p.is_dir() and not p.is_symlink() else p.unlink()
            removed.append(p)
        elif p.is_dir() and not p.is_symlink() and not p.name.startswith("."):
            for q in sorted(p.glob(TMP_PREFIX + "*")):   # an older writer's, one per file
                if (q.is_file() or q.is_symlink()) and q.suffix in (".py", ".md", ".json"):
                    q.unlink()
                    removed.append(q)
    return removed


def _write_new(path: Path, data: bytes) -> None:
    """A new file with ``data``, flushed to disk; its mode is 0666 less the umask."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(fd, view):]
        os.fsync(fd)
    finally:
        os.close(fd)


def _sync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on a folder
        pass
    finally:
        os.close(fd)


def commit(folder: Path, files: dict[str, bytes], *, remove=()) -> list[Path]:
    """Put ``files`` ({path relative to ``folder``: bytes}) into ``folder`` as one change,
    then delete the relative paths ``remove``. Unchanged files are left alone. Call with
    :func:`locked` held. The files written (their final paths)."""
    folder = Path(folder)
    current: Path = folder
    moved: list[Path] = []
    try:
        folder.mkdir(parents=True, exist_ok=True)
        remove_leftovers(folder)
        changed = []
        for rel, data in sorted(files.items()):
            target = folder / rel
            if target.is_file() and not target.is_symlink() and target.read_bytes() == data:
                continue
            changed.append(rel)
        last = [rel for rel in LAST if rel in changed]
        order = [rel for rel in changed if rel not in LAST] + last
        if order:
            tmp = Path(tempfile.mkdtemp(dir=folder, prefix=TMP_PREFIX))
            try:
                for rel in order:                               # stage every new file
                    current = folder / rel
                    staged = tmp / rel
                    staged.parent.mkdir(parents=True, exist_ok=True)
                    _write_new(staged, files[rel])
                first_last = last[0] if last else None
                for rel in order:                               # move in, registry last
                    current = folder / rel
                    if rel == first_last:                       # the laws' files are in
                        for d in sorted({p.parent for p in moved}):
                            _sync_dir(d)
                    current.parent.mkdir(parents=True, exist_ok=True)
                    os.replace(tmp / rel, current)
                    moved.append(current)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
        for rel in sorted(remove):                              # prune
            if Path(rel).is_absolute() or ".." in Path(rel).parts:
                continue  # never outside the folder, whatever an old manifest says
            current = folder / rel
            if current.is_file() or current.is_symlink():
                current.unlink()
                parent = current.parent
                if parent != folder and parent.is_dir() and not any(parent.iterdir()):
                    parent.rmdir()
        _sync_dir(folder)
    except OSError as exc:
        note = ("; nothing in the folder was changed" if not moved else
                "; the folder is partly updated: run the same command again")
        raise _error(current, exc, note) from None
    return moved


__all__ = ["LAST", "LOCK_NAME", "TMP_PREFIX", "WriteError", "commit", "locked",
           "remove_leftovers"]
