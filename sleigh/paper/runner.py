"""Run the catalogue: each item cached by the digest of its inputs, in parallel processes
where asked, one failure never stopping the others (docs/reproduce.md).

The digest of an item is the sha256 of its label, version, the source of its compute
function, its parameters and settings, the generated code (and reports) of the laws it
uses, the generated manifest, every source file of the package that can reach a number or a
figure, and the versions of Python, numpy, scipy, casadi, matplotlib and the C toolchain.
``DIR/.cache/LABEL.json`` keeps the outcome of the last run with its digest; a run
with the same digest and its figures still on disk reuses it.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import inspect
import json
import multiprocessing
import sys
import time
import traceback
from pathlib import Path

from sleigh.core.errors import SleighError
from sleigh.core.plain import to_jsonable
from sleigh.core.progress import Reporter
from sleigh.paper.catalogue import BY_LABEL, ITEMS, law_folder

CACHE = ".cache"
STATUSES = ("agrees", "differs", "none", "failed")


def _law_files(law: str) -> list[tuple[str, str]]:
    from sleigh.core import registry

    entry = registry.find(law)
    out = []
    for path in sorted(law_folder(entry).iterdir()):
        if path.is_file() and path.suffix in (".py", ".md", ".json"):
            out.append((path.name, hashlib.sha256(path.read_bytes()).hexdigest()))
    for name in ("MANIFEST.json", "registry.py"):  # the generated folder the law comes from
        path = entry.folder / name
        if path.is_file():
            out.append((name, hashlib.sha256(path.read_bytes()).hexdigest()))
    return out


#: the package whose code computes the items (a test points it at a copy)
SOURCES = Path(__file__).resolve().parents[1]
#: parts of SOURCES that do not reach a cached outcome: the command line (it only parses the
#: settings, which are in the digest themselves) and the report writer (index.html, REPORT.md
#: and results.json are rewritten from the outcomes on every run, cached or not). The
#: plotting code is an input: the figures an outcome names are reused from disk.
NOT_INPUTS = ("cli", "paper/report.py")


def _source_files() -> list[tuple[str, str]]:
    """(path, sha256) of every .py file under :data:`SOURCES` except :data:`NOT_INPUTS`:
    any of them may change a number (an exponent scaled in ``analysis/lyapunov.py`` must
    not be reported as ``cached (agrees)``)."""
    out = []
    for path in sorted(SOURCES.rglob("*.py")):
        rel = path.relative_to(SOURCES).as_posix()
        if "__pycache__" in rel or any(rel == x or rel.startswith(x + "/") for x in NOT_INPUTS):
            continue
        out.append((rel, hashlib.sha256(path.read_bytes()).hexdigest()))
    return out


def _environment() -> dict:
    """The versions of what computes the numbers besides our own code, and the C toolchain
    of the compiled backend where it is used."""
    import platform
    from importlib import metadata

    env = {"python": platform.python_version()}
    for dist in ("numpy", "scipy", "casadi", "matplotlib"):
        try:
            env[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            env[dist] = None
    from sleigh.tangent import toolchain

    if toolchain.unavailable_reason() is None:
        try:
            env["toolchain"] = toolchain._toolchain()
        except SleighError:
            env["toolchain"] = None
    return env


def inputs() -> dict:
    """What every item depends on besides its own settings and laws (computed once a run)."""
    return {"sources": _source_files(), "environment": _environment()}


def digest(item, settings: dict, common: dict | None = None) -> str:
    """sha256 of everything an item's outcome depends on: its label, version, compute
    function, parameters and settings, the generated files of its laws, and :func:`inputs`
    (the sources of the package, the versions of numpy and friends)."""
    try:
        source = inspect.getsource(item.compute)
    except (OSError, TypeError):
        source = repr(item.compute)
    payload = {"label": item.label, "version": item.version, "source": source,
               "params": item.params, "initial": item.initial, "settings": settings,
               "laws": {law: _law_files(law) for law in item.laws},
               "inputs": inputs() if common is None else common}
    text = json.dumps(payload, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def item_status(outcome: dict) -> str:
    """failed if it raised; differs if any number differs; agrees if any agrees; else none."""
    if outcome.get("error"):
        return "failed"
    statuses = {n["status"] for n in outcome.get("numbers", [])}
    for s in ("differs", "agrees"):
        if s in statuses:
            return s
    return "none"


def run_item(label: str, settings: dict, out: str) -> dict:
    """Compute one item (in this process); never raises: an error is the outcome."""
    item = BY_LABEL[label]
    start = time.perf_counter()
    try:
        outcome = item.compute(settings, Path(out))
        outcome = dict(outcome)
    except Exception as exc:  # one failing item must not stop the report
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        outcome = {"error": f"{type(exc).__name__}: {text}{where}", "figures": [],
                   "numbers": []}
    outcome["seconds"] = time.perf_counter() - start
    outcome["status"] = item_status(outcome)
    return to_jsonable(outcome)


def _load_cached(out: Path, label: str, key: str):
    path = out / CACHE / f"{label}.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("digest") != key or data.get("outcome", {}).get("status") == "failed":
        return None
    if not all((out / f["file"]).is_file() for f in data["outcome"].get("figures", [])):
        return None
    return data["outcome"]


def _store(out: Path, label: str, key: str, outcome: dict) -> None:
    from sleigh.core import files

    folder = out / CACHE
    try:
        folder.mkdir(exist_ok=True)
    except OSError as exc:
        raise files.WriteError(f"{folder}: cannot write ({exc.strerror or exc})") from None
    files.write_text(folder / f"{label}.json",
                     json.dumps({"digest": key, "outcome": outcome}, indent=1))


def select(only) -> list:
    """The items named in ``only`` (labels, in catalogue order), or all."""
    if not only:
        return list(ITEMS)
    names = [n.strip() for n in (only.split(",") if isinstance(only, str) else only)]
    unknown = [n for n in names if n not in BY_LABEL]
    if unknown or not names:
        raise SleighError(f"--only {','.join(names)}: unknown label(s) "
                          f"{', '.join(unknown) or '(none given)'}; expected some of "
                          f"{', '.join(BY_LABEL)}")
    return [item for item in ITEMS if item.label in names]


def _stderr_progress(text: str) -> None:
    """The default ``progress`` of :func:`run`: a line on stderr per event. :func:`run`
    shows it through the one progress reporter (sleigh.core.progress): the same lines, and a
    bar of the items under them when stderr is a terminal."""
    print(text, file=sys.stderr, flush=True)


def run(items, out: Path, *, quick: bool = False, jobs: int = 1, overrides=None,
        progress=_stderr_progress) -> list[dict]:
    """Run ``items`` into the folder ``out``; the list of records (item metadata and
    outcome) in catalogue order."""
    overrides = overrides or {}
    reporter = None
    if progress is _stderr_progress:
        reporter = Reporter(len(items), "reproduce", unit="items")
        progress = reporter.note
    try:
        return _run(items, out, quick, jobs, overrides, progress, reporter)
    finally:
        if reporter is not None:
            reporter.close()


def _run(items, out, quick, jobs, overrides, progress, reporter) -> list[dict]:
    plan = []
    common = inputs()
    for item in items:
        settings = item.settings_for(quick, overrides.get(item.label))
        plan.append((item, settings, digest(item, settings, common)))
    records: dict[str, dict] = {}
    todo = []
    n = len(plan)
    for i, (item, settings, key) in enumerate(plan, 1):
        cached = _load_cached(out, item.label, key)
        if cached is not None:
            records[item.label] = dict(cached, cached=True)
            if progress:
                progress(f"[{i}/{n}] {item.label}: cached ({cached['status']})")
            if reporter is not None:
                reporter.advance()
        else:
            todo.append((item, settings, key))

    done = n - len(todo)

    def finish(item, key, outcome):
        nonlocal done
        done += 1
        outcome["cached"] = False
        records[item.label] = outcome
        if outcome["status"] != "failed":
            _store(out, item.label, key, outcome)
        if progress:
            extra = f": {outcome['error']}" if outcome.get("error") else ""
            progress(f"[{done}/{n}] {item.label}: {outcome['status']} in "
                     f"{outcome['seconds']:.1f} s{extra}")
        if reporter is not None:
            reporter.advance()

    if jobs > 1 and len(todo) > 1:
        ctx = multiprocessing.get_context("fork")
        with cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(run_item, item.label, settings, str(out)): (item, key)
                       for item, settings, key in todo}
            for fut in cf.as_completed(futures):
                item, key = futures[fut]
                try:
                    outcome = fut.result()
                except Exception as exc:  # a worker that died
                    outcome = {"error": f"{type(exc).__name__}: {exc}", "figures": [],
                               "numbers": [], "seconds": 0.0, "status": "failed"}
                finish(item, key, outcome)
    else:
        for item, settings, key in todo:
            if progress:
                progress(f"[{done + 1}/{n}] {item.label}: running ...")
            finish(item, key, run_item(item.label, settings, str(out)))

    result = []
    for item, settings, key in plan:
        rec = {"label": item.label, "kind": item.kind, "title": item.title,
               "params": to_jsonable(item.params), "initial": item.initial,
               "description": item.description, "command": item.command,
               "settings": to_jsonable(settings), "digest": key}
        rec.update(records[item.label])
        result.append(rec)
    return result
