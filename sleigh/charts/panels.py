"""Iterations of the period map at chosen cells of a parameter chart: the panels (a), (b),
... drawn beside the chart (``sleigh chart --panels``; docs/architecture.md).

At each cell (values of the charted parameters; the other parameters fixed) several initial
points are iterated by the stroboscopic map (:func:`sleigh.analysis.poincare.stroboscopic_map`,
fixed RK8 steps, compiled where possible); all cells and all starts are advanced as one
batch. A cell outside the derived physical region is computed all the same
(``allow_unphysical=True``) and marked so (:func:`inside_region`).
"""

from __future__ import annotations

import json
import re
import string
from dataclasses import dataclass, field

import numpy as np

from sleigh.analysis.poincare import stroboscopic_map
from sleigh.core.errors import ParameterError, SleighError
from sleigh.core.system import System, load, region_conditions

#: the number of default starts besides y0 (see :func:`default_starts`)
STARTS = 10
#: letters of the panels, in order
LETTERS = string.ascii_lowercase


@dataclass
class Panel:
    """The map's iterates at one cell.

    ``points`` has shape ``(periods + 1, k, n)``: the state after ``transient + j`` periods
    of each of the ``k`` orbits started at ``starts`` ``(k, n)``; NaN after an escape
    (``escaped``) or a failed integration (``failed``), both of shape ``(k,)``.
    ``cell`` holds the values given for the cell, ``values`` all the parameters;
    ``physical`` says whether the cell is inside the physical region, ``violated`` lists the
    conditions of the region it breaks (empty inside).
    """

    letter: str
    cell: dict
    values: dict
    description: str
    physical: bool
    violated: list
    state: tuple
    starts: np.ndarray
    points: np.ndarray
    escaped: np.ndarray
    failed: np.ndarray
    periods: int
    transient: int
    meta: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """``(a)``, ``(b)``, ..."""
        return f"({self.letter})"


def region_values(system: System) -> np.ndarray:
    """The generated region functions at the system's parameters, shape
    ``batch_shape + (conditions,)``: each must be > 0 (>= 0 where the condition is not
    strict; the module's ``REGION``)."""
    return region_conditions(system.functions, system.p)[0]


def inside_region(system: System) -> np.ndarray:
    """Whether each parameter point of the (batched) system is inside the derived physical
    region: every condition of the module's ``REGION`` holds (an undefined value is
    outside). Shape ``batch_shape``."""
    return np.all(region_conditions(system.functions, system.p)[1], axis=-1)


def region_margin(system: System) -> np.ndarray:
    """The smallest of the region functions at each parameter point (NaN where one is
    undefined): positive inside the physical region, negative outside, so its zero contour
    is the region's boundary. Shape ``batch_shape``."""
    vals = region_values(system)
    if not vals.shape[-1]:
        return np.full(vals.shape[:-1], np.inf)
    return np.min(vals, axis=-1)


def parse_cell(text: str, *, where: str = "--panels") -> dict:
    """``"alpha=0.5,mu=0.25"`` -> ``{"alpha": 0.5, "mu": 0.25}``; a malformed entry is one
    :class:`ParameterError` line naming ``where`` and the entry."""
    out = {}
    for item in str(text).split(","):
        name, eq, value = item.partition("=")
        name = name.strip()
        if not eq or not re.fullmatch(r"[A-Za-z_]\w*", name):
            raise ParameterError(f"{where} {text!r}: expected NAME=VALUE[,NAME=VALUE...], got {item.strip()!r}")
        try:
            v = float(value)
        except ValueError:
            raise ParameterError(f"{where} {text!r}: {name}: expected a number, got {value.strip()!r}") from None
        if not np.isfinite(v):
            raise ParameterError(f"{where} {text!r}: {name}: expected a finite number, got {value.strip()!r}")
        if name in out:
            raise ParameterError(f"{where} {text!r}: {name} given twice")
        out[name] = v
    return out


def default_starts(y0, count: int = STARTS) -> np.ndarray:
    """``count + 1`` initial points on the line through the origin and ``y0``: ``s * y0``
    for ``s`` evenly spaced in [-1, 1], so ``y0`` itself is the last one (and the origin the
    middle one for an even ``count``). For ``y0 = 0`` the line is the first state axis,
    ``s`` in [-1, 1]. Shape ``(count + 1, n)``."""
    y0 = np.asarray(y0, dtype=float).reshape(-1)
    if count < 1:
        raise SleighError(f"starts: expected at least 1 start besides y0, got {count}")
    s = np.linspace(-1.0, 1.0, count + 1)
    direction = y0 if np.any(y0 != 0) else np.eye(len(y0))[0]
    return s[:, None] * direction


def _source(source, fixed, form, path, y0, steps):
    """(law, form, fixed, y0, steps, charted names) from a chart Dataset, a System or a law
    name."""
    charted = ()
    attrs = getattr(source, "attrs", None)
    if isinstance(source, System):
        law, form = source.law, form or source.form
        base = {n: float(v) for n, v in source.values.items() if np.ndim(v) == 0}
    elif isinstance(attrs, dict) and "law" in attrs:     # a chart Dataset (docs/architecture.md)
        law, form = attrs["law"], form or attrs.get("form")
        base = json.loads(attrs["fixed"]) if isinstance(attrs.get("fixed"), str) else dict(attrs.get("fixed") or {})
        if y0 is None and attrs.get("y0") is not None:
            y0 = [float(v) for v in np.atleast_1d(attrs["y0"])]
        if steps is None and attrs.get("steps") is not None:
            steps = int(attrs["steps"])
        charted = tuple(str(attrs[k]) for k in ("x", "y") if k in attrs)
    elif isinstance(source, str):
        law, base = source, {}
    else:
        raise SleighError(f"panels: expected a law name, a System or a chart Dataset, got {type(source).__name__}")
    base.update(fixed or {})
    return law, form, base, y0, steps, charted


def panel_orbits(source, cells, *, fixed: dict | None = None, y0=None, starts=None,
                 periods: int = 400, transient: int = 100, steps: int | None = None,
                 threshold: float = 1e3, letters: str | None = None, form: str | None = None,
                 path=None) -> list[Panel]:
    """The stroboscopic map's iterates at each of ``cells`` (dicts of parameter values, or
    texts ``"alpha=0.5,mu=0.25"``), lettered (a), (b), ... in order, or by ``letters`` (one
    letter a cell, e.g. ``"abd"``).

    ``source`` is a chart Dataset (its attrs give the law, form, fixed parameters, y0 and
    steps per period, and each cell must give both charted parameters), a :class:`System`
    (its scalar parameters are the defaults) or a law name; ``fixed`` overrides or completes
    the other parameters. ``starts`` ``(k, n)`` are the initial points; by default
    :func:`default_starts` of ``y0`` (the chart's y0). Each orbit is iterated ``transient``
    periods, then ``periods`` more are kept; ``steps`` RK8 steps per period (the chart's,
    else the default of :mod:`sleigh.tangent.sampled`); an orbit is cut (NaN) once its norm
    passes ``threshold``.
    """
    law, form, base, y0, steps, charted = _source(source, fixed, form, path, y0, steps)
    cells = [parse_cell(c) if isinstance(c, str) else dict(c) for c in cells]
    if not cells:
        raise SleighError("panels: expected at least one cell")
    letters = LETTERS[:len(cells)] if letters is None else str(letters)
    if len(cells) > len(LETTERS):
        raise SleighError(f"panels: at most {len(LETTERS)} cells, got {len(cells)}")
    if len(letters) != len(cells) or len(set(letters)) != len(letters):
        raise SleighError(f"panels: letters: expected {len(cells)} different letters, one a cell, "
                          f"got {letters!r}")
    values = []
    for i, cell in enumerate(cells):
        missing = [n for n in charted if n not in cell]
        if missing:
            raise ParameterError(f"panel ({letters[i]}) {_cell_text(cell)}: give the charted "
                                 f"parameter(s) {', '.join(missing)} too")
        values.append({**base, **{k: float(v) for k, v in cell.items()}})
    names = sorted(set().union(*values))
    # one batch: parameters of shape (cells, 1) against the starts (k, n)
    batch = {n: np.array([[v.get(n, np.nan)] for v in values]) for n in names}
    if any(np.isnan(batch[n]).any() for n in names):
        missing = sorted(n for n in names if np.isnan(batch[n]).any())
        raise ParameterError(f"panels: no value for {', '.join(missing)} in some cell; "
                             "give it in every cell or as a fixed parameter")
    system = load(law, form=form, path=path, allow_unphysical=True, **batch)
    if starts is None:
        if y0 is None:
            raise SleighError("panels: give y0 or starts (the initial points)")
        starts = default_starts(y0)
    starts = np.asarray(starts, dtype=float)
    if starts.ndim == 1:
        starts = starts[None, :]
    if starts.ndim != 2 or starts.shape[1] != system.dimension:
        raise SleighError(f"panels: starts: expected points of {system.dimension} components "
                          f"({', '.join(system.state)}), got shape {starts.shape}")
    orbits = stroboscopic_map(system, starts, periods=periods, transient=transient,
                              threshold=threshold, method="rk8", steps_per_period=steps)
    holds = region_conditions(system.functions, system.p)[1][:, 0]
    inside = np.all(holds, axis=-1)
    out = []
    for i, cell in enumerate(cells):
        one = load(law, form=form, path=path, allow_unphysical=True, **values[i])
        violated = [t for j, (t, _strict, _) in enumerate(system.functions.REGION)
                    if not holds[i, j]]
        out.append(Panel(letter=letters[i], cell=dict(cell), values=dict(one.values),
                         description=one.description, physical=bool(inside[i]),
                         violated=violated, state=system.state,
                         starts=starts.copy(), points=orbits.points[:, i],
                         escaped=np.asarray(orbits.escaped[i]), failed=np.asarray(orbits.failed[i]),
                         periods=int(periods), transient=int(transient),
                         meta={"law": law, "form": system.form, "steps": steps}))
    return out


def _cell_text(cell: dict) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in cell.items())
