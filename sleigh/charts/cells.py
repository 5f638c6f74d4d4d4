"""One block of chart cells: the Lyapunov spectrum, the regime, the final state and the
physical flag of each cell, on the compiled tangent path (docs/architecture.md, "The
parameter chart").

Each cell is one trajectory from the chart's ``y0`` at its own parameters. The spectrum is
:func:`sleigh.analysis.lyapunov.lyapunov_spectrum` (``blocks`` batch means, one call of the
period map per block, the state kept at the end of each block), then ``KMAX`` more
iterations of the map from the final state (not counted in the statistics) give the orbit
tested for a return. The regime of a cell, in this order:

``failed``
    the integration failed (NaN, blow-up), with the period it happened in;
``periodic``
    the last ``KMAX + 1`` iterates return within ``1e-6`` (relative) after ``k <= 10``
    periods (:func:`sleigh.analysis.poincare.return_periods`), ``period = k``; or the largest
    exponent of the map is significantly negative (attracted to a periodic orbit not yet
    reached or of longer period; ``period = 0``);
``accelerating``
    ``|y|`` at the block ends of the second half of the run grows like ``tau^k`` with ``k``
    significantly above 0.1 in every sub-window (:func:`sleigh.analysis.stats.power_law_fit`,
    the rule of ``sleigh growth``), ``growth_exponent = k``, and so it does over the whole
    measured run (a quasi-periodic orbit whose slow oscillation rises through the second
    half passes the first test, not both);
``chaotic`` / ``quasi-periodic`` / ``unresolved``
    from the largest exponent of the map and its standard error
    (:func:`sleigh.analysis.poincare.exponent_verdict`, the rule of ``sleigh poincare
    --classify``), with the resolution ``log(T)/T`` of a run of length ``T``: smaller
    exponents are quasi-periodic, and a chaotic one must exceed it.

Every cell is checked against Liouville's formula: the sum of its exponents must equal the
time average of the divergence (``sum_error``). Where it misses by more than ``SUM_TOL``
(relative) the fixed step is too long for that cell (an accelerating orbit stiffens: its
contracting exponent grows with the speed) and the reason says so: the regime stands, the
exponents do not.

The largest exponent of the map, ``lambda1``, leaves out the exact zero of the time
direction (the paper's chart plots it: negative on a stable periodic orbit); ``lyapunov``
holds the whole spectrum of the extended system, that zero included.

Results do not depend on the block a cell is computed in: the compiled kernel treats its
lanes independently, and every reduction over a cell's series runs along that cell's own row
(so a batch's row gets the bits of the series alone). Cells run in chunks of at most
``CHUNK``, the last one padded with copies of its last cell to a whole block of the kernel
(``LANES x GROUPS`` lanes), not to ``CHUNK``: a chart of 64 cells computes 64, not 256. The
identity is tested across block sizes that give chunks of different shapes
(``tests/runtime/test_chart.py``).
"""

from __future__ import annotations

import math

import numpy as np

from sleigh.analysis.lyapunov import lyapunov_spectrum
from sleigh.analysis.poincare import exponent_verdicts, return_periods
from sleigh.analysis.stats import block_sizes, drift_test, late_exceeds_early, power_law_fit, t_quantile
from sleigh.integrate.base import DEFAULT_BLOWUP, OK
from sleigh.tangent import period_map
from sleigh.tangent.base import KMAX
from sleigh.tangent.c_emitter import GROUPS, LANES

from .grid import ChartSpec, load_system
from .panels import inside_region

#: the regimes, in the order of their codes in a chart's ``regime`` variable
REGIMES = ("accelerating", "periodic", "quasi-periodic", "chaotic", "unresolved", "failed")
CODE = {name: i for i, name in enumerate(REGIMES)}
#: cells per call of the spectrum, at most (a multiple of the compiled kernel's block)
CHUNK = 256
#: a chunk is padded to a multiple of this: one block of the compiled kernel
PAD = LANES * GROUPS
RETURN_TOL = 1e-6
MAX_PERIOD = 10
CONFIDENCE = 0.999
GROWTH_MIN_EXPONENT = 0.1
REASON_WIDTH = 200
#: relative tolerance of the Liouville check (sum of the exponents = mean divergence); an
#: accurate run misses it by about 1e-10
SUM_TOL = 1e-6


def empty(spec: ChartSpec, cells: int) -> dict[str, np.ndarray]:
    """Arrays for ``cells`` results, filled with their missing values."""
    n = len(spec.state)
    return {
        "lyapunov": np.full((cells, n + 1), np.nan),
        "lyapunov_stderr": np.full((cells, n + 1), np.nan),
        "lambda1": np.full(cells, np.nan),
        "lambda1_stderr": np.full(cells, np.nan),
        "divergence_mean": np.full(cells, np.nan),
        "sum_error": np.full(cells, np.nan),
        "regime": np.full(cells, CODE["failed"], dtype=np.int8),
        "period": np.zeros(cells, dtype=np.int16),
        "growth_exponent": np.full(cells, np.nan),
        "final_state": np.full((cells, n), np.nan),
        "physical": np.zeros(cells, dtype=bool),
        "converged": np.zeros(cells, dtype=bool),
        "reason": np.full(cells, "", dtype=f"<U{REASON_WIDTH}"),
    }


def compute_block(spec: ChartSpec, start: int, stop: int, threads: int | None = None,
                  backend: str = "auto") -> dict[str, np.ndarray]:
    """The results of the flat cells ``start..stop-1`` (row-major over (x, y)) as arrays
    with a leading axis of cells (see :func:`empty` for the names)."""
    out = empty(spec, stop - start)
    for a in range(start, stop, CHUNK):
        b = min(a + CHUNK, stop)
        part = _chunk(spec, a, b, threads, backend)
        for key, v in part.items():
            out[key][a - start:b - start] = v[:b - a]
    return out


def _chunk(spec, a, b, threads, backend):
    base = load_system((spec.law, spec.form, spec.path))
    rows = spec.parameter_rows(a, b)
    cells = -(-rows.shape[0] // PAD) * PAD
    if rows.shape[0] < cells:
        rows = np.concatenate([rows, np.repeat(rows[-1:], cells - rows.shape[0], axis=0)])
    system = base.with_parameters(**{n: rows[:, j] for j, n in enumerate(spec.parameters)})
    n = system.dimension
    y0 = np.broadcast_to(np.asarray(spec.y0, dtype=float), (cells, n))
    r = lyapunov_spectrum(system, y0, periods=spec.periods, transient=spec.transient,
                          steps_per_period=spec.steps, blocks=spec.blocks, threads=threads,
                          backend=backend, record_states=True, check_steps=False)
    out = empty(spec, cells)
    out["lyapunov"][:] = r.exponents
    out["lyapunov_stderr"][:] = r.stderr
    out["lambda1"][:] = r.extra["state_exponents"][:, 0]
    out["lambda1_stderr"][:] = r.extra["state_stderr"][:, 0]
    out["divergence_mean"][:] = r.divergence_mean
    out["sum_error"][:] = r.sum_error
    out["final_state"][:] = r.y_final
    out["converged"][:] = np.asarray(r.converged, dtype=bool)
    out["physical"][:] = inside_region(system)
    trace = _trace(system, r, spec, threads, backend)
    per = np.asarray(system.period, dtype=float)
    sizes = block_sizes(spec.periods, spec.blocks)
    ends = spec.transient + np.cumsum(sizes)
    tq = t_quantile(CONFIDENCE, spec.blocks - 1)
    t0q = t_quantile(0.975, spec.blocks - 1)
    status = np.asarray(r.status)
    # the return periods and drift tests of every cell at once (each cell's series a
    # contiguous row: the same bits as one cell at a time)
    qs = return_periods(np.swapaxes(trace, 0, 1), RETURN_TOL, MAX_PERIOD)
    drifts = drift_test(r.extra["state_blocks"][:, :, 0], axis=1)
    norms = np.linalg.norm(r.extra["block_states"], axis=-1)  # (cells, blocks)
    grows = _may_grow(norms)
    judged = b - a  # the padding's cells are computed, not judged
    times = ends[None, :] * np.broadcast_to(np.ravel(per), (cells,))[:judged, None]
    finite = np.all(np.isfinite(trace[:judged]), axis=(1, 2))
    # the verdicts from the exponent of every judged cell at once (the rules of
    # poincare.exponent_verdict); a cell that failed, returns or grows is judged below
    L = times.shape[1]
    T = [float(d) * L / max(L - 1, 1) for d in times[:, -1] - times[:, 0]]
    floor = np.array([math.log(v) / v for v in T])
    kinds, whys = exponent_verdicts(
        out["lambda1"][:judged], out["lambda1_stderr"][:judged],
        {k: (v[:judged] if isinstance(v, np.ndarray) else v) for k, v in drifts.items()},
        tq=tq, t0q=t0q, max_period=MAX_PERIOD, resolution=floor, min_exponent=floor)
    for i in range(judged):
        regime, period, k, why = _regime(
            status[i], r.message[i] if status[i] != OK else "", finite[i], norms[i],
            grows[i], times[i], int(qs[i]), (kinds[i], whys[i]), spec.time)
        out["regime"][i], out["period"][i], out["growth_exponent"][i] = CODE[regime], period, k
        err = out["sum_error"][i]
        if np.isfinite(err) and abs(err) > SUM_TOL * max(1.0, abs(out["divergence_mean"][i])):
            why += (f"; exponents inaccurate: their sum misses the mean divergence by "
                    f"{err:.2g} (Liouville), raise --steps")
        out["reason"][i] = why[:REASON_WIDTH]
    return out


def _trace(system, r, spec, threads, backend) -> np.ndarray:
    """``(cells, KMAX + 1, n)``: the final state and ``KMAX`` more iterates of the map (NaN
    where the spectrum failed)."""
    pm = period_map(system, steps=spec.steps, backend=backend, threads=threads)
    N, n = r.y_final.shape
    y = np.where(np.isfinite(r.y_final), r.y_final, 0.0)
    Q = np.broadcast_to(np.eye(pm.m), (N, pm.m, pm.m)).copy()
    per = np.broadcast_to(np.asarray(system.period, dtype=float), (N,))
    res = pm.advance(y, Q, np.zeros(N), system.p.reshape(N, -1), per / spec.steps, KMAX,
                     DEFAULT_BLOWUP, block=KMAX, trace=True)
    orbit = np.concatenate([y[:, None, :], res[5]], axis=1)
    orbit[np.asarray(r.status) != OK] = np.nan
    orbit[res[4] >= 0] = np.nan
    return orbit


def _regime(status, message, finite, norms, grows, times, q, verdict, tname):
    """``(regime, period, growth exponent, reason)`` of one cell (the module's rules), given
    whether its iterates after the run are finite, its return period ``q``
    (:func:`sleigh.analysis.poincare.return_periods` of its orbit), ``|y|`` at its block ends
    (``norms``, at ``times``) with :func:`_may_grow`'s verdicts ``grows``, and the verdict
    from its exponent (:func:`sleigh.analysis.poincare.exponent_verdicts`)."""
    if status != OK:
        return "failed", 0, np.nan, str(message)
    if not finite:
        return "failed", 0, np.nan, "the iterates after the run failed (NaN or blow-up)"
    if q:
        return "periodic", q, np.nan, f"returns within {RETURN_TOL:g} after {q} period(s)"
    late = slice(len(times) // 2, None)
    fits = []
    for part, may in zip((late, slice(None)), grows, strict=True):
        if len(norms[part]) < 3 or not may:
            break
        fits.append(power_law_fit(times[part], norms[part], confidence=0.99,
                                  min_exponent=GROWTH_MIN_EXPONENT, time_name=tname))
        if not fits[-1]["accelerating"]:
            break
    else:
        fit = fits[0]
        lo, hi = fit["interval"]
        return "accelerating", 0, float(fit["exponent"]), (
            f"|y| grows like {tname}^{fit['exponent']:.3g} (interval {lo:.3g}..{hi:.3g} "
            "over the windows of the second half, and over the whole run)")
    kind, why = verdict
    return str(kind), 0, np.nan, why


def _may_grow(norms) -> np.ndarray:
    """``(cells, 2)``: whether the second half and the whole of each cell's ``|y|`` at its
    block ends (``norms``, (cells, blocks)) pass :func:`sleigh.analysis.stats.
    late_exceeds_early`, the last condition of a power-law fit's ``accelerating``, tested
    first because it is cheap: where it fails, the fit cannot say accelerating."""
    late = norms[:, norms.shape[1] // 2:]
    return np.column_stack([late_exceeds_early(late), late_exceeds_early(norms)])
