"""What a parameter chart computes: the two charted axes, the fixed parameters, the start and
the run settings, checked before any work (docs/architecture.md, "The parameter chart").

A :class:`ChartSpec` is small and picklable: it travels to every dask worker, which loads the
law from it (:func:`load_system`, cached per process), and its :meth:`ChartSpec.arguments`
are what a store records, so that resuming into a store made with other arguments is
refused by name.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from sleigh.core import limits, registry
from sleigh.core.errors import ParameterError, SleighError

#: the version of the cell computation: part of a store's arguments, so that a store written
#: by another version of the algorithm is not resumed
ALGORITHM = 1


@dataclass(frozen=True)
class Axis:
    """One charted parameter: ``n`` values from ``lo`` to ``hi`` (both included)."""

    name: str
    lo: float
    hi: float
    n: int

    @property
    def values(self) -> np.ndarray:
        return np.linspace(self.lo, self.hi, self.n)

    def as_list(self) -> list:
        return [self.name, self.lo, self.hi, self.n]


def parse_axis(text: str, option: str) -> Axis:
    """``"mu:0.01:0.99:50"`` -> :class:`Axis`; one-line errors naming ``option``."""
    parts = str(text).split(":")
    if len(parts) != 4 or not parts[0].strip():
        raise SleighError(f"{option}: expected NAME:LO:HI:N (e.g. mu:0.01:0.99:50), got {text!r}")
    name = parts[0].strip()
    try:
        lo, hi = float(parts[1]), float(parts[2])
    except ValueError:
        raise SleighError(f"{option}: LO and HI must be numbers, got {text!r}") from None
    try:
        n = int(parts[3])
    except ValueError:
        raise SleighError(f"{option}: N must be a whole number of cells, got {parts[3]!r}") from None
    return axis_of((name, lo, hi, n), option)


def axis_of(value, option: str) -> Axis:
    """An :class:`Axis` from ``(name, lo, hi, n)`` (or an Axis), checked: finite bounds,
    ``lo < hi`` (``lo == hi`` allowed only with ``n == 1``), ``n >= 1``."""
    if isinstance(value, Axis):
        name, lo, hi, n = value.name, value.lo, value.hi, value.n
    else:
        try:
            name, lo, hi, n = value
        except (TypeError, ValueError):
            raise SleighError(f"{option}: expected (name, lo, hi, n), got {value!r}") from None
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_]\w*", name):
        raise SleighError(f"{option}: expected a parameter name, got {name!r}")
    try:
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise SleighError(f"{option}: the bounds must be numbers, got {lo!r}, {hi!r}") from None
    if isinstance(n, bool) or not float(n).is_integer():
        raise SleighError(f"{option}: the number of cells must be a whole number, got {n!r}")
    n = int(n)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise SleighError(f"{option}: the bounds must be finite, got {lo:g}..{hi:g}")
    if n < 1:
        raise SleighError(f"{option}: a grid of {n} cells along {name}; expected at least 1")
    if hi < lo:
        raise SleighError(f"{option}: reversed range {name} {lo:g}..{hi:g}; expected LO < HI")
    if hi == lo and n > 1:
        raise SleighError(f"{option}: empty range {name} {lo:g}..{hi:g} for {n} cells; "
                          "expected LO < HI")
    return Axis(name, lo, hi, n)


@dataclass(frozen=True)
class ChartSpec:
    """Everything a cell's result depends on (and nothing it does not: not the number of
    workers, not the block size)."""

    law: str
    form: str
    path: tuple[str, ...]
    x: Axis
    y: Axis
    fixed: tuple[tuple[str, float], ...]
    y0: tuple[float, ...]
    periods: int
    transient: int
    steps: int
    blocks: int
    digest: str
    time: str
    state: tuple[str, ...]
    parameters: tuple[str, ...]

    @property
    def shape(self) -> tuple[int, int]:
        return (self.x.n, self.y.n)

    @property
    def cells(self) -> int:
        return self.x.n * self.y.n

    def parameter_rows(self, start: int, stop: int) -> np.ndarray:
        """The parameter vectors (in the law's order) of the flat cells ``start..stop-1``
        (row-major over (x, y))."""
        idx = np.arange(start, stop)
        xv, yv = self.x.values[idx // self.y.n], self.y.values[idx % self.y.n]
        fixed = dict(self.fixed)
        cols = []
        for name in self.parameters:
            if name == self.x.name:
                cols.append(xv)
            elif name == self.y.name:
                cols.append(yv)
            else:
                cols.append(np.full(idx.size, fixed[name]))
        return np.stack(cols, axis=-1) if cols else np.zeros((idx.size, 0))

    def arguments(self) -> dict:
        """The arguments a store records (JSON-ready); equal arguments mean equal results."""
        return {"law": self.law, "form": self.form, "inputs_digest": self.digest,
                "x": self.x.as_list(), "y": self.y.as_list(), "fixed": dict(self.fixed),
                "y0": list(self.y0), "periods": self.periods, "transient": self.transient,
                "steps": self.steps, "blocks": self.blocks, "algorithm": ALGORITHM}


def inputs_digest(system) -> str:
    """sha256 of the generated numpy and CasADi modules of the law and form: the code every
    cell runs."""
    h = hashlib.sha256()
    for backend in ("numpy", "casadi"):
        h.update(Path(system.entry.folder / system.entry.data["forms"][system.form][backend])
                 .read_bytes())
    return h.hexdigest()


def make_spec(system_or_law, *, x, y, fixed=None, y0=None, periods: int, transient: int,
              steps: int, blocks: int | None = None, form=None, path=None) -> ChartSpec:
    """Check the chart's arguments against the law and return its :class:`ChartSpec`.

    ``system_or_law``: a law name, or a :class:`sleigh.System` whose parameter values are the
    defaults of ``fixed``. Every refusal is one line naming the argument."""
    from sleigh.core.system import System, load

    if isinstance(system_or_law, System):
        base = system_or_law
        if base.batch_shape:
            raise ParameterError("chart: the system's parameters must be scalars (the chart "
                                 "makes the batch)")
        defaults = dict(base.values)
        entry, form = base.entry, base.form
    else:
        entry = registry.find(str(system_or_law), path)
        form = form or ("dimensionless" if "dimensionless" in entry.forms else "dimensional")
        if form not in entry.forms:
            raise SleighError(f"law {entry.name!r} has no {form} form "
                              f"(it has: {', '.join(entry.forms)})")
        defaults = {}
    module = entry.module(form)
    names = tuple(module.PARAMETERS)
    ax, ay = axis_of(x, "x"), axis_of(y, "y")
    for opt, a in (("x", ax), ("y", ay)):
        if a.name not in names:
            raise ParameterError(f"{opt}: {a.name!r} is not a parameter of {entry.name} "
                                 f"({form} form); expected one of: {', '.join(names)}")
    if ax.name == ay.name:
        raise ParameterError(f"y: the two axes must be different parameters, both are {ax.name!r}")
    given = dict(fixed or {})
    for n in (ax.name, ay.name):
        if n in given:
            raise ParameterError(f"fixed: {n} is charted (an axis); do not fix it")
    values = {k: v for k, v in defaults.items() if k not in (ax.name, ay.name)}
    values.update(given)
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ParameterError(f"fixed: unknown parameter(s) {', '.join(unknown)} for "
                             f"{entry.name} ({form} form); expected: {', '.join(names)}")
    missing = [n for n in names if n not in values and n not in (ax.name, ay.name)]
    if missing:
        raise ParameterError(f"fixed: missing parameter(s) {', '.join(missing)} for "
                             f"{entry.name}; give {', '.join(f'{n}=...' for n in missing)}")
    for n, v in values.items():
        try:
            fv = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"fixed: parameter {n}: expected a number, got {v!r}") from None
        if not math.isfinite(fv) or isinstance(v, bool):
            raise ParameterError(f"fixed: parameter {n}: expected a finite number, got {v!r}")
        values[n] = fv
    probe = load(entry.name, form=form, path=path if not isinstance(system_or_law, System)
                 else _entry_path(entry), allow_unphysical=True,
                 **values, **{ax.name: ax.lo, ay.name: ay.lo})
    n_state = probe.dimension
    if y0 is None:
        raise SleighError(f"y0: give the initial state ({', '.join(probe.state)})")
    try:
        y0t = tuple(float(v) for v in np.ravel(np.asarray(y0, dtype=float)))
    except (TypeError, ValueError):
        raise SleighError(f"y0: expected {n_state} numbers ({', '.join(probe.state)}), "
                          f"got {y0!r}") from None
    if len(y0t) != n_state or not all(math.isfinite(v) for v in y0t):
        raise SleighError(f"y0: expected {n_state} finite numbers ({', '.join(probe.state)}), "
                          f"got {y0!r}")
    periods, transient, steps = (_whole(periods, "periods", 2), _whole(transient, "transient", 0),
                                 _whole(steps, "steps", 1))
    blocks = default_blocks(periods) if blocks is None else _whole(blocks, "blocks", 2)
    if blocks > periods:
        raise SleighError(f"blocks: expected at most periods ({periods}), got {blocks}")
    from sleigh.integrate.base import check_period_map

    check_period_map(probe)        # time-dependent without a period: no map to chart
    if probe.period is None:
        raise SleighError(f"{entry.name} is autonomous: a chart needs the excitation period "
                          "(its stroboscopic map)")
    folders = () if path is None else tuple(
        str(Path(p).expanduser()) for p in ([path] if isinstance(path, (str, Path)) else path))
    if isinstance(system_or_law, System):
        folders = _entry_path(entry)
    limits.check_memory(memory_estimate(ax.n * ay.n, n_state, periods, blocks),
                        f"chart: {ax.n} x {ay.n} cells", "the cells along x and y")
    return ChartSpec(law=entry.name, form=form, path=folders, x=ax, y=ay,
                     fixed=tuple(sorted(values.items())), y0=y0t, periods=periods,
                     transient=transient, steps=steps, blocks=blocks,
                     digest=inputs_digest(probe), time=probe.time, state=probe.state,
                     parameters=names)


#: characters of a cell's reason (``sleigh.charts.cells.REASON_WIDTH``; a test checks they
#: agree) and cells of one call of the spectrum (``cells.CHUNK``)
_REASON_WIDTH, _CHUNK = 200, 256


def cell_bytes(n_state: int) -> int:
    """Bytes of one cell's results (``sleigh.charts.cells.empty``) and its ``done`` mark:
    two spectra of ``n + 1`` exponents, the final state, six numbers, four small codes and
    the reason (``<U200``: 4 bytes a character)."""
    return 8 * (2 * (n_state + 1) + n_state + 6) + 1 + 2 + 1 + 1 + 1 + 4 * _REASON_WIDTH


def memory_estimate(cells: int, n_state: int, periods: int, blocks: int) -> float:
    """Bytes a chart needs in the process that holds it: its results twice (the store's
    template or in-memory arrays, and the Dataset returned), and one call of the spectrum
    (the chunk's tangent frames, block sums and states; the block lengths are counted, not
    listed, so nothing grows with ``periods``)."""
    m = n_state + 1
    chunk = 8 * _CHUNK * (blocks * (3 * m + n_state) + 4 * m * m + (33 + 4) * n_state)
    return 2.0 * cells * cell_bytes(n_state) + chunk


def default_blocks(periods: int) -> int:
    """Blocks of the chart's batch means: 32 (the growth test and the drift test want many),
    fewer for short runs (at least 4 periods a block where the run allows)."""
    return int(max(2, min(32, periods // 4)))


def _entry_path(entry) -> tuple[str, ...]:
    """The folder to find ``entry`` again in another process (empty for a shipped law)."""
    shipped = registry.shipped_folder().resolve()
    folder = Path(entry.folder).resolve()
    return () if folder == shipped else (str(folder),)


def _whole(v, name: str, least: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer)) or not float(v).is_integer():
        raise SleighError(f"{name}: expected a whole number, got {v!r}")
    if int(v) < least:
        raise SleighError(f"{name}: expected at least {least}, got {int(v)}")
    return int(v)


@lru_cache(maxsize=8)
def load_system(spec_key: tuple):
    """The law of a spec, loaded once per process (``spec_key`` = (law, form, path))."""
    from sleigh.core.system import load

    law, form, path = spec_key
    entry = registry.find(law, list(path) or None)
    module = entry.module(form)
    values = {n: 0.0 for n in module.PARAMETERS}
    return load(law, form=form, path=list(path) or None, allow_unphysical=True, **values)


def differing_argument(recorded: dict, wanted: dict) -> str | None:
    """The first argument (in a fixed order) whose recorded value differs, with both values;
    None when they agree."""
    for key in wanted:
        a, b = recorded.get(key), wanted[key]
        if json.dumps(a, sort_keys=True) != json.dumps(b, sort_keys=True):
            return f"{key} (store: {json.dumps(a)}, now: {json.dumps(b)})"
    return None
