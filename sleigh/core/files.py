"""The one atomic writer of sleigh: every output file (data, figures, reports, caches,
charts) is written whole or not at all.

The new content goes to a temporary file in the target's folder (so the rename stays on one
file system), is flushed to disk, gets the modes the umask gives a new file (``0666 &
~umask``; a temporary file is created 0600), and replaces the target with ``os.replace``.
On any failure the temporary file is removed; an ``OSError`` (disk full, no permission) is
raised as :class:`WriteError`, one line naming the path and the reason.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from sleigh.core.errors import SleighError


class WriteError(SleighError):
    """An output could not be written (disk full, no permission, ...): one line naming the
    path and the reason. Nothing half-written is left behind."""


def umask() -> int:
    """The process's umask (read from /proc where there is one, so nothing is changed)."""
    try:
        with open("/proc/self/status", encoding="ascii", errors="replace") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def _error(path: Path, exc: OSError) -> WriteError:
    return WriteError(f"{path}: cannot write ({exc.strerror or exc})")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _remove(path: Path) -> None:
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        elif path.exists() or path.is_symlink():
            path.unlink()
    except OSError:
        pass


def write_with(path: str | os.PathLike, writer: Callable[[Path], object], *,
               suffix: str | None = None) -> Path:
    """Write ``path`` atomically through ``writer(tmp)``, which writes the whole file at the
    temporary path ``tmp`` (an empty file there already, ending in ``suffix``, default the
    target's, so ``savefig`` and ``numpy.savez`` see the right extension). The path
    written. ``~`` is the home folder."""
    target = Path(path).expanduser()
    tmp = None
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.",
                                    suffix=".tmp" + (target.suffix if suffix is None else suffix))
        os.close(fd)
        tmp = Path(name)
        writer(tmp)
        _fsync(tmp)
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise _error(target, exc) from None
    finally:
        if tmp is not None:
            _remove(tmp)
    return target


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; the path written."""
    def write(tmp: Path) -> None:
        fd = os.open(tmp, os.O_WRONLY | os.O_TRUNC)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
        finally:
            os.close(fd)

    return write_with(path, write)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; the path written."""
    return write_bytes(path, text.encode("utf-8"))


def write_folder(path: str | os.PathLike, writer: Callable[[Path], object]) -> Path:
    """Create the folder ``path`` (which must not exist yet, or be empty) atomically through
    ``writer(tmp)``, which fills the empty temporary folder ``tmp`` beside it (e.g. a zarr
    store); it gets the modes the umask gives a new folder. The path written."""
    target = Path(path).expanduser()
    tmp = None
    try:
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
        writer(tmp)
        os.chmod(tmp, 0o777 & ~umask())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise _error(target, exc) from None
    finally:
        if tmp is not None:
            _remove(tmp)
    return target


__all__ = ["WriteError", "umask", "write_bytes", "write_folder", "write_text", "write_with"]
