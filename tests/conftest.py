"""Shared fixtures: each shipped law is derived once per test session, and its files are
rendered once per session for each stored search result they are rendered with.

The derivation and the rendering of the twelve shipped laws are most of the symbolic cost
of the suite; many tests need them (the generated code against the derivation, generated/
against a regeneration, the CLI's generate and verify, the search store), none needs its
own. So, for the whole session (``_shared_derivations``, autouse):

- ``derive.derive`` (and the names ``derive.mechanics.model.derive``, ``derive.pipeline.derive``) of a
  shipped law, exactly as derive/laws/ holds it, returns the session's one model of it
  (:func:`model_of`, also the ``models`` fixture). Any other law (a file in a tmp folder,
  a changed copy, a law built with ``dataclasses.replace``) is derived afresh.
- ``derive.pipeline.render_law`` of such a law, without a model or results of the caller's,
  is rendered once per (law, inputs digest, stored search result) from that model and its
  claims verified once (:func:`render_of`); the caller gets a copy. The rendering is the
  real ``render_law``; only its repetition is saved. A test that swaps a piece of codegen
  (``monkeypatch.setattr(pipeline, "derive", ...)``) gets the real thing, not the shared one.

A test that needs a fresh derivation or rendering calls :data:`FRESH_DERIVE` or
:data:`FRESH_RENDER_LAW` (the functions as derive defines them).

The one `sleigh generate` in a fresh process of the suite (another hash seed: the output
must not depend on it, test_codegen) is started as soon as collection has chosen that test
(:func:`pytest_collection_finish`), so it runs on the second core while the first works
through the other tests; the test waits for it (``hash_seed_generation``). Under
pytest-xdist (``make test`` runs one worker per core) it starts when the test asks for it.
"""

from __future__ import annotations

import copy
import functools
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import derive
import derive.mechanics.model
from derive import pipeline
from derive.verify import decide as invariants

FRESH_DERIVE = derive.mechanics.model.derive
FRESH_RENDER_LAW = pipeline.render_law
SHIPPED = tuple(derive.shipped_laws())
REPO = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def shipped_law(name: str):
    """The shipped law ``name`` as loaded at its first use in the session."""
    return derive.load_law(name)


def shipped_name(law) -> str | None:
    """The name of ``law`` when it is a shipped law exactly as derive/laws/ holds it (file
    bytes, path and every field), else None."""
    name = getattr(law, "name", None)
    if name not in SHIPPED:
        return None
    try:
        return name if law == shipped_law(name) else None
    except Exception:   # a field that does not compare: not the shipped law
        return None


@functools.lru_cache(maxsize=None)
def model_of(name: str):
    return FRESH_DERIVE(shipped_law(name))


@functools.lru_cache(maxsize=None)
def _results_of(name: str):
    return tuple(invariants.verify(model_of(name)))


def results_of(name: str) -> list:
    """The verdicts of the shipped law ``name``'s claims, verified once per session."""
    return list(_results_of(name))


_RENDERED: dict = {}


def render_of(name: str, stored_search=None):
    """render_law of the shipped law ``name`` with ``stored_search`` (see derive.pipeline),
    once per session for each inputs digest and stored search result; a copy each call."""
    law = shipped_law(name)
    key = (name, pipeline.inputs_digest(law), stored_search[0] if stored_search else None)
    if key not in _RENDERED:
        _RENDERED[key] = FRESH_RENDER_LAW(law, model_of(name), results=list(_results_of(name)),
                                          stored_search=stored_search)
    files, entry = _RENDERED[key]
    return dict(files), copy.deepcopy(entry)


def _shared_derive(law):
    name = shipped_name(law)
    return model_of(name) if name else FRESH_DERIVE(law)


def _shared_render_law(law, model=None, *, results=None, stored_search=None):
    name = shipped_name(law) if model is None and results is None else None
    if name and pipeline.derive is _shared_derive:
        return render_of(name, stored_search)
    return FRESH_RENDER_LAW(law, model, results=results, stored_search=stored_search)


@pytest.fixture(scope="session", autouse=True)
def _shared_derivations():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(derive, "derive", _shared_derive)
        mp.setattr(derive.mechanics.model, "derive", _shared_derive)
        mp.setattr(pipeline, "derive", _shared_derive)
        mp.setattr(pipeline, "render_law", _shared_render_law)
        yield


@pytest.fixture(scope="session")
def models():
    return model_of


@pytest.fixture(scope="session")
def regenerated() -> dict[str, bytes]:
    """The session's one regeneration of generated/: every file `sleigh generate` would
    write there now ({relative path: bytes}: each shipped law rendered with the search
    result stored in generated/, and the registry, __init__ and manifest of them all), as
    derive.pipeline.check compares them. Rendered here one law after another, so that every
    later rendering of the same law and search result (check, generate of a shipped law,
    in this process or in one forked from it) is a copy of it."""
    from derive.search import store as search_store

    laws = [shipped_law(name) for name in SHIPPED]
    rendered = [render_of(law.name, search_store.read(pipeline.GENERATED_DIR, law.name))
                for law in laws]
    return pipeline.folder_files(laws, rendered)


# ------------------------------------------------------------------ the hash-seed generate
HASH_SEED_TEST = "test_regeneration_does_not_depend_on_the_hash_seed"
HASH_SEED_LAW = "transverse"
_HASH_SEED: dict = {}


def _start_hash_seed_generation():
    if not _HASH_SEED:
        folder = Path(tempfile.mkdtemp(prefix="sleigh-hash-seed-"))
        # another hash seed, and sympy's pure-Python integers instead of gmpy2's: the
        # generated code must not depend on either
        env = dict(os.environ, PYTHONHASHSEED="12345", SYMPY_GROUND_TYPES="python")
        proc = subprocess.Popen([sys.executable, "-m", "sleigh.cli", "generate", HASH_SEED_LAW,
                                 "--out", str(folder / "gen")], env=env, cwd=REPO,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        _HASH_SEED.update(proc=proc, folder=folder)
    return _HASH_SEED


def pytest_collection_finish(session):
    # under pytest-xdist every worker collects every test and only one runs it: there the
    # generation starts when the test asks for it (hash_seed_generation)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        return
    if any(getattr(item, "originalname", item.name) == HASH_SEED_TEST for item in session.items):
        _start_hash_seed_generation()


def pytest_sessionfinish(session, exitstatus):
    if _HASH_SEED:
        proc = _HASH_SEED["proc"]
        if proc.poll() is None:
            proc.kill()
        proc.communicate()
        shutil.rmtree(_HASH_SEED["folder"], ignore_errors=True)


@pytest.fixture
def hash_seed_generation():
    """``sleigh generate transverse --out <folder>/gen`` in a fresh process with
    PYTHONHASHSEED=12345 and SYMPY_GROUND_TYPES=python, finished: (its exit status, its stderr, the folder it wrote)."""
    started = _start_hash_seed_generation()
    _out, err = started["proc"].communicate()
    return started["proc"].returncode, err.decode(errors="replace"), started["folder"] / "gen"
