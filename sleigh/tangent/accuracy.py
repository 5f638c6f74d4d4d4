"""The steps per period of the RK8 period map, chosen from an error estimate on the ensemble
that is integrated (see docs/performance.md, "Accuracy of the period map").

The promise: the one-period map of the state, ``y(t0) -> y(t0 + T)``, is within
:data:`MAP_ERROR` (1e-9) of the exact map, in the relative norm

    err(y) = max_i |y_N,i - y_exact,i| / max(1, max_i |y_exact,i|)

(absolute for states of order one, relative for large ones: an accelerating orbit grows
without bound). It is checked on the states the user's ensemble visits, not on one
attractor: a pilot sample of at most :data:`PILOT_TRAJECTORIES` trajectories of the ensemble
(drawn with the run's seed, parameters and periods with them) is followed for the first
:data:`PILOT_PERIODS` periods (at :data:`PILOT_STEPS` steps, those of the first estimate:
the trace's next state is that map of each pilot state, so the first estimate makes only
its reference), and every :data:`PILOT_EVERY`-th state (the start included) is a pilot
state (every state where the sample is smaller, so that it has about as many states). The
other maps start again from each pilot state (:func:`period_maps`): the states of one
trajectory share its time/parameter table, built once for all of them rather than once per
state (on a law whose table is several times the work of a step, that table was most of
the pilot's cost; docs/performance.md, "Where the time goes"). At
each pilot state the map with ``N`` steps is compared with ``2 N`` steps (step
doubling): for a method of order 8 the error of ``N`` steps is ``|y_N - y_2N| * 256/255``
(Richardson); where a map of at least ``1.5 N`` steps was already made on the same states,
it is the reference instead (:func:`map_errors`). The estimate is the largest over the
pilot states; the smallest ``N`` of :data:`LADDER` whose estimate times :data:`SAFETY` is
at most :data:`MAP_ERROR` is used.

:data:`SAFETY` (8) covers what a sample can miss: the errors over an ensemble have a heavy
tail, and the worst member of 10**4 random-parameter trajectories of the transverse law is
several times worse than the worst pilot state (docs/performance.md); a factor 8 in the
error costs ``8**(1/8) = 1.30`` times the steps. Nothing is cached: each call
estimates on its own ensemble.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sleigh.tangent import base
from sleigh.tangent.base import KMAX

#: the promised bound on the one-period map error (relative norm max(1, |y|))
MAP_ERROR = 1e-9
#: the estimate times this must meet MAP_ERROR (what the pilot sample can miss)
SAFETY = 8.0
#: the steps per period tried, smallest first
LADDER = (32, 40, 48, 56, 64, 72, 80, 96, 112, 128, 160, 192, 256, 384, 512)
#: the pilot: trajectories sampled from the ensemble, periods followed, a state every few
PILOT_TRAJECTORIES = 64
PILOT_PERIODS = 32
PILOT_EVERY = 4
PILOT_STEPS = 48
#: the order of the method: err(N) = |y_N - y_r| / (1 - (N/r)^8) against r steps
ORDER = 8
#: a finer map already made serves as the reference where it has at least this many times
#: the steps (else the steps are doubled)
REFERENCE = 1.5


@dataclass
class StepsChoice:
    """The steps per period used and the estimated one-period map error at them.

    ``source``: ``"auto"`` (chosen from the ladder) or ``"given"`` (the caller's);
    ``error``: the estimate (NaN when no pilot state could be integrated); ``meets``:
    ``error * safety <= target``; ``states``: pilot states; ``tried``: steps -> estimate."""

    steps: int
    error: float
    source: str
    meets: bool
    states: int
    target: float = MAP_ERROR
    safety: float = SAFETY
    tried: dict = field(default_factory=dict)

    def line(self) -> str:
        """One line for reports and the CLI."""
        if not math.isfinite(self.error):
            return (f"{self.steps} RK8 steps per period ({self.source}); map error not "
                    "estimated (no pilot state could be integrated)")
        return (f"{self.steps} RK8 steps per period ({self.source}); estimated one-period map "
                f"error {self.error:.2g} (x {self.safety:g} "
                f"{'<=' if self.meets else '>'} {self.target:g}, norm max(1,|y|), "
                f"{self.states} pilot states)")

    def to_dict(self) -> dict:
        return {"steps": self.steps, "error": self.error, "source": self.source,
                "meets": self.meets, "states": self.states, "target": self.target,
                "safety": self.safety, "tried": {str(k): v for k, v in self.tried.items()}}


def pilot_sample(N: int, seed: int, size: int = PILOT_TRAJECTORIES) -> np.ndarray:
    """Indices of the pilot trajectories: all of a small ensemble, else ``size`` drawn
    without replacement with the run's seed."""
    if N <= size:
        return np.arange(N)
    return np.sort(np.random.default_rng(seed).choice(N, size=size, replace=False))


def map_errors(make_map, y, p, per, t0, steps: int, blowup: float, cache: dict,
               period=None) -> np.ndarray:
    """The one-period map error estimate of ``steps`` steps at each state (relative norm
    max(1, |y|)): against a finer map with ``r`` steps, ``|y_N - y_r| / (1 - (N/r)^8)``
    (Richardson for order 8). ``r`` is a finer map already made on these states, where one
    has at least 1.5 N steps (the estimate at 48 steps makes 96, which then serves 64),
    else 2 N (step doubling: the factor 256/255); the factor corrects for the error of the
    finer map, at most (1/1.5)^8 = 4 % of the estimate. ``cache``: steps -> mapped states,
    shared between calls on the same states. ``period(k)``, if given, makes the map of
    ``k`` steps of the states instead of :func:`one_period` (the same bits)."""
    def mapped(k):
        if k not in cache:
            cache[k] = period(k) if period is not None else \
                one_period(make_map, k, y, p, per, t0, blowup)
        return cache[k]

    finer = sorted(k for k in cache if k >= REFERENCE * steps)
    r = finer[0] if finer else 2 * steps
    a, b = mapped(steps), mapped(r)
    scale = np.maximum(1.0, np.max(np.abs(b), axis=-1))
    return np.max(np.abs(a - b), axis=-1) / scale / (1.0 - (steps / r) ** ORDER)


def one_period(make_map, k: int, y, p, per, t0, blowup: float) -> np.ndarray:
    """The state after one period of ``k`` steps from each row of ``y`` (NaN where that
    period fails: not finite, or beyond ``blowup``)."""
    return base.one_period(make_map(k), y, t0, p, per / k, blowup)


def period_maps(make_map, k: int, starts, p, per, t0, blowup: float) -> np.ndarray:
    """The one-period maps of ``k`` steps from ``R`` states of each trajectory, ``starts``
    (M, R, n), row ``i``'s with its parameters ``p[i]``, period ``per[i]`` and phase
    ``t0[i]``: (M, R, n), NaN where a period failed (the maps' ``restarts``: the compiled
    one builds one time/parameter table per block of trajectories for all ``R`` states).
    The same bits as :func:`one_period`."""
    pm = make_map(k)
    R = starts.shape[1]
    return np.concatenate([pm.restarts(np.ascontiguousarray(starts[:, a:a + KMAX]), t0, p,
                                       per / k, blowup) for a in range(0, R, KMAX)], axis=1)


def _worst(e: np.ndarray) -> float:
    e = e[np.isfinite(e)]
    return float(e.max()) if e.size else math.nan


def enough_steps(steps: int, error: float, target: float = MAP_ERROR,
                 safety: float = SAFETY) -> int:
    """The fewest steps of :data:`LADDER` (at least ``steps``) that an error ``error`` at
    ``steps`` predicts to meet the promise (order 8), for the advice of a warning."""
    if not math.isfinite(error) or error <= 0:
        return steps
    want = steps * (error * safety / target) ** (1 / ORDER)
    return next((k for k in LADDER if k >= want), int(math.ceil(want)))


def combine(choices, steps: int) -> StepsChoice:
    """One choice from the checks of one run (before the transient, after it, at the end):
    the estimates made at ``steps``, the steps the measured run used, the largest counts."""
    at = [c for c in choices if c.steps == steps and math.isfinite(c.error)]
    last = choices[-1]
    if not at:
        return StepsChoice(steps, math.nan, choices[0].source, False, 0, last.target,
                           last.safety, dict(last.tried))
    err = max(c.error for c in at)
    tried: dict = {}
    for c in choices:
        for k, v in c.tried.items():
            tried[k] = max(tried.get(k, v), v) if math.isfinite(v) else tried.get(k, v)
    return StepsChoice(steps, err, choices[0].source, err * last.safety <= last.target,
                       sum(c.states for c in at), last.target, last.safety, tried)


def choose_steps(make_map, y, p, per, t0, *, steps=None, blowup: float, seed: int = 0,
                 minimum: int = 0, follow: int = PILOT_PERIODS, target: float = MAP_ERROR,
                 safety: float = SAFETY) -> StepsChoice:
    """The steps per period for the ensemble ``(y, p, per, t0)`` (rows: trajectories);
    ``make_map(steps)`` gives a period map. ``steps=None``: the smallest of :data:`LADDER`
    of at least ``minimum`` meeting ``error * safety <= target`` (the largest if none does,
    ``meets`` False); otherwise ``steps`` itself, with its estimate. ``follow``: periods
    the pilot sample is followed for more states (0: the states given only; at most
    :data:`sleigh.tangent.base.KMAX`). See the module doc."""
    N = y.shape[0]
    idx = pilot_sample(N, seed)
    ys, ps, pers, t0s = y[idx], p[idx], per[idx], t0[idx]
    ok = np.all(np.isfinite(ys), axis=-1)
    ys, ps, pers, t0s = ys[ok], ps[ok], pers[ok], t0s[ok]
    S = ys[:, None]  # the pilot states, (trajectories, states, n)
    images = None  # the map of PILOT_STEPS steps from each pilot state, where traced
    if len(ys) and follow > 0:
        pm = make_map(PILOT_STEPS)
        M = ys.shape[0]
        Q = np.broadcast_to(np.eye(pm.m), (M, pm.m, pm.m)).copy()
        traced = min(follow + 1, KMAX)  # a period more: the image of the last state
        out = pm.advance(ys, Q, t0s, ps, pers / PILOT_STEPS, traced, blowup, block=1,
                         trace=True)
        tr, fail = out[5], out[4]

        def after(k):  # the state after period k + 1 of the trace, NaN where it failed
            return np.where(((fail < 0) | (fail > k))[:, None], tr[:, k], np.nan)

        # a small ensemble gives a state every period, so that the pilot has as many states;
        # a state no later than the trace's last but one, so that its image is traced too
        every = int(np.clip(PILOT_EVERY * M // PILOT_TRAJECTORIES, 1, PILOT_EVERY))
        picks = sorted({min(k, traced - 2) for k in range(every - 1, follow, every)})
        S = np.stack([ys] + [after(k) for k in picks], axis=1)
        # the trace's next state is that map (the same steps, phase and parameters: the
        # same bits as a call of one period from the state), so the first estimate, at
        # PILOT_STEPS, makes only its reference
        images = np.stack([after(k + 1) for k in [-1] + picks], axis=1)
    keep = np.all(np.isfinite(S), axis=-1) & np.all(np.abs(S) <= blowup, axis=-1)
    rows = keep.T  # the states in order of their period, then of their trajectory

    def flat(a):  # (trajectories, states, ...) -> the kept states, (kept, ...)
        return np.swapaxes(a, 0, 1)[rows]

    R = S.shape[1]
    Y = flat(S)
    P, PER, T0 = (flat(np.repeat(a[:, None], R, axis=1)) for a in (ps, pers, t0s))
    safe = np.where(keep[..., None], S, ys[:, None])  # a state left out runs as the first

    def period(k):  # all the states of a trajectory share its time/parameter table
        return flat(period_maps(make_map, k, safe, ps, pers, t0s, blowup))

    cache: dict = {}
    if images is not None:
        cache[PILOT_STEPS] = flat(images)
    tried: dict = {}

    def estimate(k):
        if k not in tried:
            tried[k] = _worst(map_errors(make_map, Y, P, PER, T0, k, blowup, cache,
                                         period)) \
                if len(Y) else math.nan
        return tried[k]

    def passes(k):
        e = estimate(k)
        return math.isfinite(e) and e * safety <= target

    if steps is not None:
        e = estimate(int(steps))
        return StepsChoice(int(steps), e, "given", passes(int(steps)), len(Y), target, safety,
                           tried)
    ladder = [k for k in LADDER if k >= minimum] or [LADDER[-1]]
    if not len(Y):
        k = max(48, ladder[0])
        return StepsChoice(k, math.nan, "auto", False, 0, target, safety, tried)
    # predict from one estimate (error ~ N^-8), then confirm and walk the ladder; the first
    # at the pilot's own steps, whose maps the trace made
    k0 = max(PILOT_STEPS, ladder[0])
    e0 = estimate(k0)
    if math.isfinite(e0) and e0 > 0:
        want = k0 * (e0 * safety / target) ** (1 / ORDER)
        i = next((j for j, k in enumerate(ladder) if k >= want), len(ladder) - 1)
    else:
        i = 0
    while i < len(ladder) - 1 and not passes(ladder[i]):
        i += 1
    k = ladder[i]
    return StepsChoice(k, estimate(k), "auto", passes(k), len(Y), target, safety, tried)
