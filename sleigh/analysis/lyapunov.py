"""Lyapunov spectra of the extended system (state and time) by QR re-orthonormalisation.

    s = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    r = lyapunov_spectrum(s, [0.0, 0.3], periods=2000)
    r.exponents, r.stderr, r.divergence_mean       # about (0.11, 0, -0.26), ...

Method. A non-autonomous system ``dy/dt = f(t, y)`` becomes autonomous with time as a state,
``x = (y, t)``, ``dx/ds = (f, 1)``. Its variational equations have the block-triangular
Jacobian ``[[df/dy, df/dt], [0, 0]]``. The subspace ``{dt = 0}`` is invariant (the tangent's
time component is constant), and the spectrum of a block-triangular linear cocycle is the
union of the spectra of its diagonal blocks: the ``n`` exponents of ``dY/dt = (df/dy) Y``
and the exponent of the quotient, ``d(dt)/ds = 0``, which is exactly zero. So the default,
``time_direction="exact"``, integrates the ``n x n`` variational equations with the generated
Jacobian (no time derivative is needed) and inserts the exact zero. ``"tangent"`` integrates
the full ``(n + 1) x (n + 1)`` tangent dynamics from a random frame, with ``df/dt`` from a
central difference of the generated right-hand side (numpy) or from CasADi's exact AD
(compiled); the zero then comes out numerically (to ``O(1/T)``), a check on the first way.

Every period the tangent frame is re-orthonormalised (QR, Gram–Schmidt) and the logarithms of
the diagonal of R are accumulated; ``exponents = sum(log |R_ii|) / T``. The run after the
transient is split into ``blocks`` consecutive blocks; ``stderr`` is the standard deviation
of the block estimates over ``sqrt(blocks)`` (blocks much longer than the correlation time
are nearly independent). The same block estimates are tested for a drift
(:func:`sleigh.analysis.stats.drift_test`: the slope of the block estimates on the block index
against their scatter, flagged beyond the 99% Student quantile): an estimate still moving
(an orbit creeping onto a weakly attracting periodic point, an accelerating orbit whose
exponents fall with time) is reported ``converged = False`` with a message that says which
exponent drifts and suggests a longer transient or, where the orbit approaches a periodic
point of the map, the exact exponents ``log|multiplier| / (k T)`` from
:func:`sleigh.analysis.poincare.find_periodic_point` (``sleigh lyapunov --find-periodic``).
Liouville's formula gives ``sum(exponents) = <div f>``: the time
average of the generated divergence is integrated alongside (same RK weights) and returned
as ``divergence_mean``, and ``sum_error`` is the difference.

Integration is the fixed-step 8th-order Runge–Kutta method of :mod:`sleigh.integrate.ensemble` with
``steps_per_period`` steps per period (by default chosen from an error estimate on the
ensemble passed, :mod:`sleigh.tangent.accuracy`), vectorised over the batch (``backend="numpy"``), or
the same scheme compiled to C for the whole ensemble (``backend="compiled"``, see
:mod:`sleigh.tangent`); ``"auto"`` takes the compiled one when a C compiler is available.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from sleigh.analysis.stats import block_sizes, block_stderr, drift_test, sum_over_blocks
from sleigh.core.errors import SleighError
from sleigh.core.limits import check_memory
from sleigh.integrate.base import BLOWUP, DEFAULT_BLOWUP, NAN, OK, batch_of, period_of
from sleigh.tangent import NumpyPeriodMap, period_map  # noqa: F401  (NumpyPeriodMap: API)
from sleigh.tangent.accuracy import MAP_ERROR, PILOT_PERIODS, StepsChoice, choose_steps, combine, enough_steps  # noqa: F401  (API)
from sleigh.tangent.base import KMAX

#: the steps of a pilot that could not integrate any state (``steps_per_period="auto"``
#: otherwise chooses from :data:`sleigh.tangent.accuracy.LADDER`)
DEFAULT_STEPS_PER_PERIOD = 48
DEFAULT_BLOCKS = 10
MIN_CALL = 50  # periods per call of the period map where blocks are short
#: periods of the transient per call of the period map (one call for the usual transients;
#: more calls only for progress reports on long ones)
TRANSIENT_CALL = 1000
MAX_GROUP = KMAX  # blocks per call: what one call of a period map can return


@dataclass
class LyapunovResult:
    """Lyapunov spectrum of each trajectory of a batch.

    ``exponents``, ``stderr``: shape ``batch + (n + 1,)``, sorted descending, the exact zero of
    the time direction included (its stderr is 0 for ``time_direction="exact"``);
    ``divergence_mean``: ``batch``; ``blocks``: ``batch + (K, n + 1)`` block estimates;
    ``status``: ``batch`` (``OK``, ``BLOWUP``, ``NAN``; exponents are NaN where not OK);
    ``message``: ``batch`` strings; ``y_final``: ``batch + (n,)``; ``converged``: ``batch``
    (False where the block estimates drift beyond their scatter, or where not OK);
    ``drift_t``: ``batch + (n + 1,)`` the t-statistics of the drift of each exponent's block
    estimates. ``steps``: how ``steps_per_period`` was chosen and its estimated one-period
    map error (:class:`sleigh.tangent.accuracy.StepsChoice`; ``steps.line()`` says it in one
    line, ``map_error`` is the estimate). For one trajectory ``status``, ``message``, ``converged`` and
    ``divergence_mean`` are plain Python scalars.
    """

    exponents: np.ndarray
    stderr: np.ndarray
    divergence_mean: np.ndarray
    blocks: np.ndarray
    status: np.ndarray
    message: np.ndarray
    y_final: np.ndarray
    periods: int
    transient: int
    steps_per_period: int
    period: np.ndarray | float
    time: np.ndarray | float
    backend: str
    time_direction: str
    extra: dict = field(default_factory=dict)
    converged: np.ndarray | bool = True
    drift_t: np.ndarray | None = None
    steps: StepsChoice | None = None

    @property
    def map_error(self) -> float:
        """The estimated one-period map error at ``steps_per_period`` (relative norm
        ``max(1, |y|)``, see :mod:`sleigh.tangent.accuracy`); NaN where not estimated."""
        return self.steps.error if self.steps is not None else math.nan

    def __post_init__(self):
        if np.ndim(self.status) == 0:
            self.message = str(np.asarray(self.message).item())
            self.status = int(self.status)
            self.divergence_mean = float(self.divergence_mean)
            self.converged = bool(self.converged)

    @property
    def status_name(self):
        """``"ok"``, ``"not converged"`` (integrated, but the block estimates drift),
        ``"blowup"`` or ``"nan"``, per trajectory."""
        names = np.vectorize({OK: "ok", BLOWUP: "blowup", NAN: "nan"}.get,
                             otypes=[object])(self.status)
        names = np.where((np.asarray(self.status) == OK) & ~np.asarray(self.converged, bool),
                         "not converged", names)
        return str(names) if names.ndim == 0 else names

    @property
    def sum_error(self) -> np.ndarray:
        """``sum(exponents) - divergence_mean`` (Liouville), zero up to integration error."""
        return np.sum(self.exponents, axis=-1) - self.divergence_mean

    def to_dict(self) -> dict:
        """Plain data for JSON (one trajectory: flat lists; a batch: nested lists)."""
        return {
            "exponents": self.exponents, "stderr": self.stderr,
            "divergence_mean": self.divergence_mean, "sum_error": self.sum_error,
            "status": self.status_name, "converged": self.converged,
            "message": self.message, "drift_t": self.drift_t,
            "periods": self.periods, "transient": self.transient,
            "steps_per_period": self.steps_per_period, "blocks": int(self.blocks.shape[-2]),
            "steps_choice": self.steps.to_dict() if self.steps is not None else None,
            "time": self.time, "backend": self.backend, "time_direction": self.time_direction,
            "y_final": self.y_final,
        }


def lyapunov_spectrum(system, y0, *, periods: int, transient: int = 100,
                      steps_per_period: int | str | None = "auto",
                      blocks: int | None = None,
                      t0: float = 0.0, period=None, time_direction: str = "exact",
                      backend: str = "auto", blowup: float = DEFAULT_BLOWUP, seed: int = 0,
                      threads: int | None = None, progress=None,
                      record_states: bool = False, check_steps: bool = True) -> LyapunovResult:
    """Lyapunov spectrum of the extended system (state and time) along trajectories.

    ``y0``: shape ``(n,)`` or ``(..., n)``, broadcasting with batched parameters.
    ``periods``: length of the measured run, after ``transient`` periods (tangent frame
    included) that are discarded. ``steps_per_period``: RK8 steps per excitation period;
    ``"auto"`` (the default; ``None`` too) takes the fewest steps of a short ladder whose estimated
    one-period map error on a pilot sample of this ensemble, times a safety factor of 4, is
    at most 1e-9 in the norm ``max(1, |y|)`` (step doubling and Richardson's estimate for
    order 8; :mod:`sleigh.tangent.accuracy`, docs/performance.md). A number is used as
    given, and (``check_steps``, the default) its error is estimated the same way, with a
    ``RuntimeWarning`` when it misses the promise; ``result.steps`` holds the choice and the
    estimate. ``blocks``: number of blocks for the standard
    error (default ``min(10, periods)``). ``period``: the time unit (default: the law's excitation period; needed for an
    autonomous law). ``backend``: ``"auto"`` (compiled when a C compiler is there, else
    numpy), ``"compiled"`` or ``"numpy"``; ``threads``: threads of the compiled backend
    (default: all cores). ``progress(done, total)``: called after each block.
    ``record_states``: one call of the period map per block, and the state at the end of
    each block kept in ``extra["block_states"]`` (``batch + (blocks, n)``; the parameter
    chart's growth test reads them). ``extra["state_exponents"]`` / ``extra["state_stderr"]``
    always hold the ``n`` exponents of the state alone (the time direction's zero left out,
    sorted descending) and ``extra["state_blocks"]`` their block estimates.
    """
    periods, transient = int(periods), int(transient)
    if periods < 1:
        raise SleighError("periods: expected a positive number of periods")
    if blocks is None:  # not the user's choice: as many blocks as the run allows, up to 10
        if periods < 2:
            raise SleighError("periods: expected at least 2 periods (2 blocks for the "
                              f"standard error), got {periods}")
        blocks = min(DEFAULT_BLOCKS, periods)
    blocks = int(blocks)
    if transient < 0:
        raise SleighError("transient: expected a number of periods >= 0")
    if not 2 <= blocks <= periods:
        raise SleighError(f"blocks: expected 2 <= blocks <= periods ({periods}), got {blocks}")
    auto = steps_per_period is None or isinstance(steps_per_period, str)
    if auto and steps_per_period != "auto":
        raise SleighError(f"steps_per_period: expected 'auto' or a positive number of steps, "
                          f"got {steps_per_period!r}")
    if not auto and int(steps_per_period) < 1:
        raise SleighError("steps_per_period: expected a positive number of steps")
    y0b, pb, shape = batch_of(system, y0)
    n = system.dimension
    N = int(np.prod(shape, dtype=int))
    check_memory(memory_estimate(N, n, periods, blocks, record_states),
                 f"lyapunov: {periods} periods" + (f" of {N} trajectories" if N > 1 else ""),
                 "periods" if N == 1 else "periods or the number of trajectories")
    y = np.array(y0b.reshape(N, n))
    p = np.ascontiguousarray(pb.reshape(N, -1))
    per = np.broadcast_to(np.asarray(period_of(system, period, batch=True), dtype=float), shape).reshape(N)
    t0v = np.full(N, float(t0))
    choice = None
    if auto or check_steps:
        maps: dict = {}

        def make_map(k):
            if k not in maps:
                maps[k] = period_map(system, steps=k, time_direction=time_direction,
                                     backend=backend, threads=threads)
            return maps[k]

        # the pilot follows no more periods than the run itself (a short run is not
        # charged many times its own cost for the estimate)
        follow = min(PILOT_PERIODS, max(int(periods) + int(transient), 1))
        choices = [choose_steps(make_map, y, p, per, t0v, blowup=blowup, seed=seed,
                                steps=None if auto else int(steps_per_period), follow=follow)]
        steps_per_period = choices[0].steps
    steps_per_period = int(steps_per_period)
    h = per / steps_per_period
    pm = period_map(system, steps=steps_per_period, time_direction=time_direction,
                    backend=backend, threads=threads)
    m = pm.m
    if time_direction == "tangent":
        rng = np.random.default_rng(seed)
        Q = np.linalg.qr(rng.normal(size=(m, m)))[0]
        Q = np.broadcast_to(Q, (N, m, m)).copy()
    else:
        Q = np.broadcast_to(np.eye(m), (N, m, m)).copy()
    status = np.where(np.all(np.isfinite(y), axis=-1), OK, NAN)
    fail_period = np.where(status == OK, -1, 0)
    sizes = block_sizes(periods, blocks)
    total = transient + periods
    done = 0

    def check(yk, fail, offset):
        nonlocal status, fail_period
        newly = (fail >= 0) & (status == OK)
        if np.any(newly):
            nanlike = ~np.all(np.isfinite(yk), axis=-1)
            status = np.where(newly, np.where(nanlike, NAN, BLOWUP), status)
            fail_period = np.where(newly, offset + fail, fail_period)

    chunk = max(1, min(transient, TRANSIENT_CALL))
    while done < transient:
        k = min(chunk, transient - done)
        y, Q, _, _, fail = pm.advance(y, Q, t0v, p, h, k, blowup, block=k)
        check(y, fail, done)
        done += k
        if progress is not None:
            progress(done, total)
    if choice is None and (auto or check_steps) and transient > 0:
        # the states after the transient (on the attractor): checked again, more steps
        # for the measured run where they need them
        again = choose_steps(make_map, y, p, per, t0v, blowup=blowup, seed=seed,
                             steps=None if auto else steps_per_period, minimum=steps_per_period,
                             follow=follow)
        choices.append(again)
        if again.steps > steps_per_period:
            steps_per_period = again.steps
            h = per / steps_per_period
            pm = make_map(steps_per_period)
    # the block sums in columns, the trajectories last: every statistic below then reduces
    # over a leading axis of whole rows (docs/performance.md, "Overhead")
    block_logs = np.zeros((blocks, m, N))
    block_states = np.full((N, blocks, n), np.nan) if record_states else None
    divint = np.zeros(N)
    block_div = np.full((blocks, N), np.nan)  # per block where a call is one block
    b = 0
    while b < blocks:
        # consecutive blocks of equal length share one call, of at least MIN_CALL periods
        # where the blocks are short (the time/parameter table is built once per call)
        size = sizes[b]
        group = 1
        while (not record_states and b + group < blocks and sizes[b + group] == size
               and group < MAX_GROUP and group * size < MIN_CALL):
            group += 1
        y, Q, logsum, dint, fail = pm.advance(y, Q, t0v, p, h, size * group, blowup,
                                              block=size)
        check(y, fail, done)
        block_logs[b:b + group] = logsum.transpose(1, 2, 0)
        if record_states:
            block_states[:, b] = y
        divint += dint
        if group == 1:
            block_div[b] = dint
        done += size * group
        b += group
        if progress is not None:
            progress(done, total)

    if auto or check_steps:
        # and at the end of the run, unless the last pilot (from the end of the transient)
        # followed its sample that far (its states then span the run, to within its
        # sampling of PILOT_EVERY periods): the estimate reported is the largest at these
        # steps
        if min(follow, KMAX - 1) < periods:
            choices.append(choose_steps(make_map, y, p, per, t0v, blowup=blowup, seed=seed,
                                        steps=steps_per_period, follow=0))
        choice = combine(choices, steps_per_period)
        if not choice.meets and math.isfinite(choice.error):
            more = enough_steps(choice.steps, choice.error, choice.target, choice.safety)
            warnings.warn(f"steps_per_period: {choice.line()}; the promise is a one-period map "
                          f"error <= {choice.target:g}; the states of this run need about "
                          f"steps_per_period={more}", RuntimeWarning, stacklevel=2)
    T = periods * per
    bad = status != OK
    lam = sum_over_blocks(block_logs) / T  # (m, N); a trajectory alone: its row's bits
    floored = np.zeros(N, dtype=bool)
    if time_direction == "exact" and m >= 2:
        floored = _liouville_last(block_logs, block_div, divint, lam, per, T)
    est = block_logs  # the block estimates, (K, m, N), in place of the sums
    est /= np.asarray(sizes, dtype=float)[:, None, None] * per
    state_only = None
    if time_direction == "exact":
        so = _descending(lam, bad)
        s_lam, s_est = _permuted(lam, so), _permuted(est, so)
        s_err = block_stderr(s_est, axis=0)
        state_only = (s_lam, s_err, s_est)
        # the spectrum is the state exponents with the exact zero of the time direction
        # put in its place: the statistics of its columns are those of the state columns
        # (and of a zero series), so they are not computed again
        s_drift = drift_test(s_est, axis=0)
        at = np.sum(s_lam >= 0, axis=0)  # where the zero goes, in each column
        lam, est, err = (_with_zero(v, at) for v in (s_lam, s_est, s_err))
        drift = dict(s_drift)
        for key in ("slope", "t", "first", "last", "drifting"):
            drift[key] = _with_zero(s_drift[key], at)
    else:
        order = _descending(lam, bad)
        lam, est = _permuted(lam, order), _permuted(est, order)
        err = block_stderr(est, axis=0)
        drift = None
    divm = divint / T
    lam[:, bad], err[:, bad], divm[bad] = np.nan, np.nan, np.nan
    est[..., bad] = np.nan
    if drift is None:
        drift = drift_test(est, axis=0)
    else:  # what drift_test says of a NaN row
        for key in ("slope", "t", "first", "last"):
            drift[key][:, bad] = np.nan
        drift["drifting"][:, bad] = False
    converged = ~bad & ~np.any(drift["drifting"], axis=0)
    rows = {k: (v.T if isinstance(v, np.ndarray) else v) for k, v in drift.items()}

    def msgs():
        return _messages(status, converged, floored, rows, fail_period, blowup,
                         transient).reshape(shape)

    k1 = m + (1 if time_direction == "exact" else 0)
    extra = {"fail_period": fail_period.reshape(shape), "drift_threshold": drift["threshold"],
             "liouville_last": floored.reshape(shape)}
    if state_only is not None:
        s_lam, s_err, s_est = state_only
        s_lam[:, bad], s_err[:, bad], s_est[..., bad] = np.nan, np.nan, np.nan
        extra.update(state_exponents=s_lam.T.reshape(shape + (m,)),
                     state_stderr=s_err.T.reshape(shape + (m,)),
                     state_blocks=s_est.transpose(2, 0, 1).reshape(shape + (blocks, m)))
    if record_states:
        extra["block_states"] = block_states.reshape(shape + (blocks, n))
    return LyapunovResult(
        exponents=lam.T.reshape(shape + (k1,)), stderr=err.T.reshape(shape + (k1,)),
        divergence_mean=divm.reshape(shape),
        blocks=est.transpose(2, 0, 1).reshape(shape + (blocks, k1)),
        status=status.reshape(shape), message=msgs,
        y_final=y.reshape(shape + (n,)), periods=periods, transient=transient,
        steps_per_period=int(steps_per_period),
        period=float(per[0]) if np.all(per == per[0]) else per.reshape(shape),
        time=float(T[0]) if np.all(T == T[0]) else T.reshape(shape),
        backend=pm.name, time_direction=time_direction,
        extra=extra,
        converged=converged.reshape(shape), drift_t=rows["t"].reshape(shape + (k1,)),
        steps=choice)


def _message(self) -> np.ndarray | str:
    m = self.__dict__["_message"]
    if callable(m):  # built on first use: formatting a line for every drifting row of a
        m = m()      # large ensemble costs more than the statistics (docs/performance.md)
        self.__dict__["_message"] = m
    return m


def _set_message(self, value) -> None:
    self.__dict__["_message"] = value


LyapunovResult.message = property(_message, _set_message, doc=(
    "``batch`` strings (one trajectory: a str): ``\"ok\"``, or why not (blow-up, NaN, drift), "
    "or the Liouville note"))


def memory_estimate(N: int, n: int, periods: int, blocks: int, record_states: bool) -> float:
    """Bytes :func:`lyapunov_spectrum` allocates for ``N`` trajectories of ``n`` states: the
    tangent frames (``(n + 1) x (n + 1)``, a few copies), the block sums and their sorted
    estimates, the block states (nothing grows with ``periods``: the block lengths are
    counted, :func:`sleigh.analysis.stats.block_sizes`)."""
    m = n + 1
    per_row = blocks * (4 * m + 2 + (n if record_states else 0)) + 4 * m * m + 8 * m
    return 8.0 * N * per_row


#: log of the contraction ratio over one period, between the largest and the smallest state
#: exponent, below which the smallest is taken from Liouville's formula: re-orthonormalising
#: once a period resolves a ratio down to about the double precision (exp(-36)), and at
#: exp(-25) only about five digits are left
FLOOR_LOG = -25.0


def _descending(lam: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """The order of the exponents ``lam`` (m, N) of each column, largest first (a stable
    sort; NaN last); the failed columns ``bad`` (whose numbers are all replaced by NaN) take
    the order of the first good one, so that one order for all, the usual case, stays one."""
    order = np.argsort(-lam, axis=0, kind="stable")
    good = np.flatnonzero(~bad)
    if good.size and bad.any():
        order[:, bad] = order[:, good[:1]]
    return order


def _permuted(a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``a`` (..., m, N) with the exponents (axis -2) of column ``c`` in the order
    ``idx[:, c]``. Where every column has the same order (the exponents of an ensemble mostly
    come out of the re-orthonormalisation in one order), one index of that axis, or ``a``
    itself where it is already in order; the same values either way."""
    if idx.shape[1] and bool((idx == idx[:, :1]).all()):
        first = idx[:, 0]
        return a if bool((first == np.arange(first.size)).all()) else a[..., first, :]
    return np.take_along_axis(a, idx.reshape((1,) * (a.ndim - 2) + idx.shape), axis=-2)


def _with_zero(a: np.ndarray, at: np.ndarray) -> np.ndarray:
    """``a`` (..., m, N) with a zero (False) inserted on axis -2 at row ``at[c]`` of each
    column ``c``: the exponent of the time direction in its place in a descending spectrum
    (what a stable sort of the state exponents and the zero gives)."""
    m = a.shape[-2]
    out = np.zeros(a.shape[:-2] + (m + 1,) + a.shape[-1:], dtype=a.dtype)
    for j in range(m + 1):  # row j: a's row j above the zero, its row j - 1 below it
        if j < m:
            np.copyto(out[..., j, :], a[..., j, :], where=j < at)
        if j:
            np.copyto(out[..., j, :], a[..., j - 1, :], where=j > at)
    return out


def _liouville_last(block_logs, block_div, divint, lam, per, T) -> np.ndarray:
    """Where the smallest state exponent is below the resolution of a once-a-period
    re-orthonormalisation (its contraction relative to the largest over one period below
    ``exp(FLOOR_LOG)``), replace it, in ``lam`` (m, N) and its block sums in ``block_logs``
    (K, m, N) (both in place), by the divergence integral minus the others (Liouville:
    ``sum(log R_ii) = int div``): block by block where each block had its own call
    (``block_div`` (K, N) finite), else the total only (its block sums NaN, so it has no
    standard error). Vectorised over the columns replaced. Returns the columns replaced."""
    spread = (lam.min(axis=0) - lam.max(axis=0)) * per
    floored = np.isfinite(spread) & (spread < FLOOR_LOG)
    cols = np.flatnonzero(floored)
    if not cols.size:
        return floored
    j = np.argmin(lam[:, cols], axis=0)
    others = np.zeros((block_logs.shape[0], cols.size))  # (K, R): the sum without row j
    for i in range(block_logs.shape[1]):
        others += np.where(j == i, 0.0, block_logs[:, i, cols])
    bd = block_div[:, cols]
    full = np.all(np.isfinite(bd), axis=0)
    new = np.where(full, bd - others, np.nan)
    block_logs[:, j, cols] = new
    lam[j, cols] = np.where(full, sum_over_blocks(new),
                            divint[cols] - sum_over_blocks(others)) / T[cols]
    return floored


DRIFT_ADVICE = ("try a longer transient than {transient} periods, or, where the orbit approaches a "
                "periodic point of the map, --find-periodic (poincare.find_periodic_point) gives "
                "the exact exponents log|multiplier|/(k T)")


def _messages(status, converged, floored, drift, fail_period, blowup, transient) -> np.ndarray:
    """The message of every trajectory (an object array of str), built column-wise: the
    failure (blow-up or NaN, with its period), else the drift, else the Liouville note,
    else ``"ok"``; a Python loop only over the failed rows and the exponents."""
    N = status.shape[0]
    ok_text = "ok" if drift["tested"] else "ok (drift not tested: fewer than 4 blocks)"
    msgs = np.full(N, ok_text, dtype=object)
    good = status == OK
    msgs[good & converged & floored] = (
        "ok; the smallest exponent is the mean divergence minus the others "
        "(Liouville): the contraction over one period is below double precision")
    rows = np.flatnonzero(good & ~converged)
    if rows.size:
        msgs[rows] = _drift_messages(drift, rows, transient)
    for i in np.flatnonzero(~good).tolist():
        msgs[i] = (f"{'blow-up' if status[i] == BLOWUP else 'NaN or infinity'} in period "
                   f"{int(fail_period[i]) + 1} (|y| > {blowup:g} or not finite)")
    return msgs


def _drift_messages(drift, rows, transient: int) -> np.ndarray:
    """One line per row of ``rows``: which exponents' block estimates drift, and what to do
    about it (an object array of str; one pass per exponent, not per row)."""
    D = drift["drifting"][rows]
    parts = np.full(rows.size, "", dtype=object)
    for j in range(D.shape[1]):
        sel = np.flatnonzero(D[:, j])
        if not sel.size:
            continue
        r = rows[sel]
        txt = np.array([f"lambda{j + 1} from {a:.4g} to {b:.4g} (t = {c:.3g})" for a, b, c in
                        zip(drift["first"][r, j].tolist(), drift["last"][r, j].tolist(),
                            drift["t"][r, j].tolist(), strict=True)], dtype=object)
        cur = parts[sel]
        parts[sel] = np.where(cur == "", txt, cur + "; " + txt)
    head = (f"not converged: the block estimates drift beyond their scatter over "
            f"{drift['blocks']} blocks (")
    tail = (f"; |t| > {drift['threshold']:.3g}, {100 * drift['confidence']:g}%); "
            + DRIFT_ADVICE.format(transient=transient))
    return head + parts + tail
