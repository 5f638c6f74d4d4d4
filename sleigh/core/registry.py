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
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from sleigh.core.errors import SleighError

_MODULES: dict[tuple, ModuleType] = {}
_CHECKED: set[tuple] = set()
#: The modules of one form that must come from one generate run (with the registry entry).
BACKENDS = ("numpy", "casadi", "claims_numpy", "claims_casadi")
_DIGEST = re.compile(rb"^INPUTS_SHA256 = '([0-9a-f]{64})'$", re.MULTILINE)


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
        """The generated module of ``form`` (numpy, casadi, claims_numpy, claims_casadi),
        after :meth:`check` of the form; refuses one written by another generate run."""
        self.check(form)
        module = import_file(self.folder / self.data["forms"][form][backend])
        if getattr(module, "INPUTS_SHA256", None) != self.data.get("sha256"):
            raise self._mixed(f"{self.data['forms'][form][backend]} changed while it was "
                              "loaded")
        return module

    def regenerate(self) -> str:
        """The command that writes this law's folder again."""
        if self.folder == shipped_folder():
            return f"sleigh generate {self.name}"
        return f"sleigh generate {self.data.get('law_file', 'LAW.toml')} --out {self.folder}"

    def _mixed(self, why: str) -> SleighError:
        return SleighError(f"law {self.name} in {self.folder}: its generated modules come from "
                           f"different generate runs ({why}); run `{self.regenerate()}` again")

    def check(self, form: str) -> None:
        """Refuse, in one line, a form whose modules (numpy, CasADi, and the claims ones)
        do not all carry the registry entry's ``sha256`` as INPUTS_SHA256: a run killed
        half way, or a folder written before modules carried it. Read as text (nothing is
        imported); remembered while the files are unchanged."""
        files = self.data["forms"][form]
        paths = [self.folder / files[b] for b in BACKENDS if isinstance(files.get(b), str)]
        try:
            stats = tuple((p, p.stat().st_mtime_ns, p.stat().st_size) for p in paths)
        except FileNotFoundError as exc:
            raise SleighError(f"law {self.name} in {self.folder}: {exc.filename} is missing; "
                              f"run `{self.regenerate()}` again") from None
        want = self.data.get("sha256")
        key = (self.folder, self.name, form, want, stats)
        if key in _CHECKED:
            return
        found = {}
        for p in paths:
            m = _DIGEST.search(p.read_bytes())
            found[p.name] = m.group(1).decode() if m else None
        missing = sorted(n for n, d in found.items() if d is None)
        if missing or not isinstance(want, str):
            what = (f"{', '.join(missing)} {'carries' if len(missing) == 1 else 'carry'} no "
                    "INPUTS_SHA256" if missing else "its registry entry has no sha256")
            raise SleighError(f"law {self.name} in {self.folder}: {what} (written by an older "
                              f"sleigh generate); run `{self.regenerate()}` again")
        odd = sorted(n for n, d in found.items() if d != want)
        if odd:
            raise self._mixed(f"{', '.join(odd)} {'differs' if len(odd) == 1 else 'differ'} "
                              f"from registry.py: INPUTS_SHA256 {found[odd[0]][:12]}, "
                              f"registry {want[:12]}")
        _CHECKED.add(key)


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
