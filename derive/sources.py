"""Digests of derive's own sources, narrowed to what decides each product
(docs/architecture.md, "Digests"). A change to the report writer does not touch the digest
of the generated code, and a change to a claim checker does not make a stored search stale.

Each product names the sources it is a function of: files and whole stage folders, relative
to derive/. A source that is not named cannot change that product; the tests check that
every source of derive/ is named by at least one product (tests/derive/test_layout.py).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

DERIVE_DIR = Path(__file__).resolve().parent

#: the generated code (dynamics and claims modules, registry.py, MANIFEST.json): the law
#: read, the algebra, the mechanics, the verdicts (which claims get functions) and the
#: emitters; the pipeline writes the registry and the manifest
CODE = ("__init__.py", "errors.py", "budget.py", "sources.py", "pipeline.py", "law", "algebra",
        "mechanics", "verify", "codegen", "asymptotics")
#: REPORT.md: the code's sources and the report writer (the stored search is an input of
#: its own, with its own digest)
REPORT = CODE + ("report",)
#: a stored search (search.json): the law read (not its dimension check), the algebra, the
#: mechanics (not the law notes), the search itself and the large-speed expansion stored
#: with it
SEARCH = ("__init__.py", "errors.py", "budget.py", "progress.py", "sources.py", "law/__init__.py",
          "law/format.py", "law/grammar.py", "law/names.py", "law/relations.py",
          "law/symbols.py", "algebra", "mechanics/__init__.py", "mechanics/equations.py",
          "mechanics/model.py", "search", "asymptotics")


def files_of(names) -> list[Path]:
    """The source files of derive/ that ``names`` (files and folders) cover, sorted."""
    out = set()
    for name in names:
        p = DERIVE_DIR / name
        out |= set(p.rglob("*.py")) if p.is_dir() else {p}
    return sorted(out)


def digest(names, prefix: bytes = b"") -> str:
    """sha256 over ``prefix`` and every source file ``names`` covers, each with its path."""
    h = hashlib.sha256(prefix)
    for p in files_of(names):
        h.update(p.relative_to(DERIVE_DIR).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


__all__ = ["CODE", "DERIVE_DIR", "REPORT", "SEARCH", "digest", "files_of"]
