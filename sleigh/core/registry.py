"""Where the runtime finds generated laws.

Search order: folders passed as ``path=``; the folders of the environment variable
``SLEIGH_PATH`` (separated by ``os.pathsep``); the shipped ``generated`` package. A leading
``~`` in any of them is the user's home folder. Each folder holds a ``registry.py`` written by
``sleigh generate`` and one sub-folder per law.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from sleigh.core.errors import SleighError

_MODULES: dict[tuple, ModuleType] = {}


def shipped_folder() -> Path:
    spec = importlib.util.find_spec("generated")
    if spec is None or not spec.submodule_search_locations:
        raise SleighError("the generated package is missing: run `make generate`")
    return Path(list(spec.submodule_search_locations)[0])


def search_folders(path=None) -> list[Path]:
    folders: list[Path] = []
    if path is not None:
        items = [path] if isinstance(path, (str, os.PathLike)) else list(path)
        folders += [Path(p).expanduser() for p in items]
    env = os.environ.get("SLEIGH_PATH", "")
    folders += [Path(p).expanduser() for p in env.split(os.pathsep) if p]
    folders.append(shipped_folder())
    return folders


def import_file(path: Path) -> ModuleType:
    """Import a generated module by its file path (cached until the file changes)."""
    path = path.resolve()
    if not path.is_file():
        raise SleighError(f"{path}: generated module missing: run `sleigh generate`")
    st = path.stat()
    key = (path, st.st_mtime_ns, st.st_size)
    if key in _MODULES:
        return _MODULES[key]
    name = "sleigh_generated_" + hashlib.sha256(repr(key).encode()).hexdigest()[:16]
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    _MODULES[key] = module
    return module


@dataclass(frozen=True)
class Entry:
    name: str
    folder: Path
    data: dict

    @property
    def summary(self) -> str:
        return self.data["summary"]

    @property
    def forms(self) -> tuple[str, ...]:
        return tuple(self.data["forms"])

    def module(self, form: str, backend: str = "numpy") -> ModuleType:
        return import_file(self.folder / self.data["forms"][form][backend])


def entries(path=None) -> dict[str, Entry]:
    """Every generated law, earlier folders shadowing later ones."""
    out: dict[str, Entry] = {}
    for folder in reversed(search_folders(path)):
        reg = folder / "registry.py"
        if not reg.is_file():
            if folder == shipped_folder():
                continue
            if not folder.is_dir():
                what = "not a folder" if folder.exists() else "no such folder"
                raise SleighError(f"{folder}: {what} (a folder written by "
                                  f"`sleigh generate LAW.toml --out {folder}` is expected)")
            raise SleighError(f"{folder}: no registry.py here (generate into it with "
                              f"`sleigh generate LAW.toml --out {folder}`)")
        laws = getattr(import_file(reg), "LAWS", {})
        for name, data in laws.items():
            out[name] = Entry(name, folder, data)
    return out


def find(name: str, path=None) -> Entry:
    found = entries(path)
    if name not in found:
        known = ", ".join(sorted(found)) or "none"
        raise SleighError(f"law {name!r} is not generated (generated laws: {known}); "
                          "run `sleigh generate LAW.toml --out DIR` and pass path=DIR "
                          "or set SLEIGH_PATH")
    return found[name]
