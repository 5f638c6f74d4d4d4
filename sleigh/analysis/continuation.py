"""Continuation of periodic points of the period map and their bifurcations
(docs/continuation.md).

A periodic point of period ``k`` solves ``G(y, a) = P^k(y; a) - y = 0`` for a parameter
``a``. Its branch is followed by pseudo-arclength continuation on ``u = (y, a)``: a
predictor along the unit tangent ``v`` (the null vector of ``G_u = [M - I, P_a]``) and a
Newton corrector on ``G = 0``, ``v . (u - u_pred) = 0``, with the exact derivatives of the
map (:class:`sleigh.tangent.parametric.ParametricMap`: the monodromy ``M`` and ``P_a`` from
the variational equations in the state and in the parameter). The step grows after a quick
corrector and is halved after a slow or failed one.

At every accepted point the multipliers (eigenvalues of ``M``) give the stability, and four
test functions are evaluated; a sign change between two points is located by the secant
(Illinois) method on the arclength, each trial corrected onto the branch:

* fold (``LP``, a multiplier through +1): the parameter component of the tangent;
* branch point (``BP``): the determinant of the bordered matrix ``[G_u; v]``;
* flip (``PD``, a multiplier through -1): ``det(M + I)``;
* Neimark–Sacker (``NS``, a complex pair through the unit circle): ``det(M ⊙ M - I)``
  (the bialternate product; ``det M - 1`` in two dimensions), kept only where the
  critical pair is complex (else a neutral saddle, not a bifurcation).

The flip and Neimark–Sacker coefficients are Kuznetsov's normal-form coefficients for maps
(Elements of Applied Bifurcation Theory, sections 5.4 and 5.6 of the 3rd edition), from
``B`` and ``C``, the second and third derivatives of the map, by central differences of the
exact monodromy matrix: a flip with ``c > 0`` is supercritical (a stable period-2k orbit is
born where the fixed point loses stability); a Neimark–Sacker point with ``d < 0`` is
supercritical (a stable invariant curve). At a flip the branch of period ``2k`` can be
followed (``switch``): it leaves the flip point along the critical eigenvector.

A branch stops at the bounds of the parameter, at the boundary of the law's physical region,
after ``max_steps``, when the corrector fails at the smallest step, or when ``|y|`` exceeds
``threshold``: an escape, whose parameter value is estimated by extrapolating ``a`` linearly
in ``1/|y|`` over the last points.

Two-parameter continuation (:func:`continue_bifurcation`) follows a fold, flip or
Neimark–Sacker point in ``(y, a, b)`` on ``G = 0`` and its test function ``= 0``, whose
derivatives are central differences of the exact ``M``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sleigh.core.errors import SleighError

KINDS = {"LP": "fold", "BP": "branch point", "PD": "flip", "NS": "Neimark-Sacker"}
#: the codimension-one points a two-parameter continuation can follow
CURVES = {"fold": "LP", "flip": "PD", "ns": "NS"}
#: the largest map error (step doubling, relative to max(1, |y|)) a branch point may have
MAP_ERROR = 1e-8


# ---------------------------------------------------------------------- results
@dataclass
class SpecialPoint:
    """A located special point of a branch: ``label`` LP, BP, PD, NS or ``escape``;
    ``kind`` its name; ``value`` the parameter; ``point`` the state; ``multipliers``;
    ``index`` the branch point after which it lies; ``coefficient`` the normal-form
    coefficient (flip: ``c``; Neimark–Sacker: ``d``; fold: ``a``) and ``criticality``
    ("supercritical", "subcritical" or "" where not computed); ``note`` a sentence."""

    label: str
    kind: str
    value: float
    point: np.ndarray
    multipliers: np.ndarray
    index: int
    coefficient: float | None = None
    criticality: str = ""
    note: str = ""

    def as_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "value": self.value,
                "point": [float(x) for x in self.point],
                "multipliers": _complex_list(self.multipliers), "index": self.index,
                "coefficient": self.coefficient, "criticality": self.criticality,
                "note": self.note}


@dataclass
class Branch:
    """One continued branch of periodic points of period ``iterate``: per point the
    parameter ``values`` (N,), the ``points`` (N, n), the ``multipliers`` (N, n) sorted by
    decreasing modulus, the ``stability`` (N,) and the ``residuals`` ``|P^k(y) - y|``;
    the located ``special`` points, why it stopped (``stop``) and where it came from
    (``origin``)."""

    parameter: str
    iterate: int
    values: np.ndarray
    points: np.ndarray
    multipliers: np.ndarray
    stability: np.ndarray
    residuals: np.ndarray
    special: list[SpecialPoint] = field(default_factory=list)
    stop: str = ""
    origin: str = "start"

    def as_dict(self) -> dict:
        return {"parameter": self.parameter, "iterate": self.iterate, "origin": self.origin,
                "stop": self.stop, "values": self.values.tolist(),
                "points": self.points.tolist(),
                "multipliers": [_complex_list(m) for m in self.multipliers],
                "stability": [str(s) for s in self.stability],
                "residuals": self.residuals.tolist(),
                "special": [s.as_dict() for s in self.special]}


@dataclass
class Continuation:
    """The result of :func:`continuation`: the ``branches`` (the start branch first, then
    those switched to at flips), the law, form, state names, the continued ``parameter``
    with its ``bounds``, the fixed ``values`` of the others, and the cost (``map_calls``,
    ``seconds``)."""

    law: str
    form: str
    state: tuple
    parameter: str
    bounds: tuple
    values: dict
    branches: list[Branch]
    settings: dict
    map_calls: int = 0
    seconds: float = 0.0

    @property
    def special(self) -> list[SpecialPoint]:
        return [s for b in self.branches for s in b.special]

    def as_dict(self) -> dict:
        return {"law": self.law, "form": self.form, "state": list(self.state),
                "parameter": self.parameter, "bounds": list(self.bounds),
                "values": {k: float(v) for k, v in self.values.items()},
                "settings": self.settings, "map_calls": self.map_calls,
                "seconds": self.seconds, "branches": [b.as_dict() for b in self.branches]}

    def summary(self) -> str:
        """A few readable lines: each branch, its range, why it stopped, its special
        points."""
        lines = [f"{self.law} ({self.form}): continuation in {self.parameter} over "
                 f"[{self.bounds[0]:g}, {self.bounds[1]:g}]; "
                 + ", ".join(f"{k}={v:g}" for k, v in self.values.items())]
        for b in self.branches:
            n = len(b.values)
            rng = (f"{self.parameter} {b.values.min():.6g}..{b.values.max():.6g}" if n else
                   "no point")
            lines.append(f"branch of period {b.iterate} ({b.origin}): {n} points, {rng}; "
                         f"stopped: {b.stop}")
            for s in b.special:
                y = ", ".join(f"{x:.6g}" for x in s.point)
                extra = ""
                if s.coefficient is not None:
                    extra = f", coefficient {s.coefficient:.4g}"
                    extra += f" ({s.criticality})" if s.criticality else ""
                lines.append(f"  {s.label:6s} {self.parameter} = {s.value:.8g} at ({y})"
                             f"{extra}{'; ' + s.note if s.note else ''}")
        lines.append(f"{self.map_calls} evaluations of the map and its derivatives, "
                     f"{self.seconds:.2f} s")
        return "\n".join(lines)


def _complex_list(m) -> dict:
    m = np.asarray(m, dtype=complex)
    return {"real": m.real.tolist(), "imag": m.imag.tolist()}


# ---------------------------------------------------------------------- the problem
class LawMap:
    """The period map of a law in the continued parameters: ``(y, a) -> (P^k, M, P_a)``
    with ``a`` the values of ``params`` (the other parameters as ``system`` binds them)."""

    def __init__(self, system, params, *, steps: int | None = None, t0: float = 0.0):
        from sleigh.tangent.parametric import STEPS, ParametricMap

        if system.batch_shape:
            raise SleighError("continuation: expected one value per parameter, got a batch "
                              f"of shape {system.batch_shape}")
        self.system = system
        self.map = ParametricMap(system, params, steps=steps or STEPS, t0=t0)
        self.base = np.array(system.p, dtype=float)
        self.n = system.dimension

    def full(self, a) -> np.ndarray:
        p = self.base.copy()
        p[self.map.index] = a
        return p

    def __call__(self, y, a, k: int):
        return self.map.map(y, self.full(np.atleast_1d(a)), k)

    def physical(self, a) -> bool:
        if self.system.allow_unphysical:
            return True
        from sleigh.core.system import region_conditions

        _, ok = region_conditions(self.system.functions, self.full(np.atleast_1d(a)))
        return bool(np.all(ok))

    @property
    def calls(self) -> int:
        return self.map.calls

    def error(self, y, a, k: int) -> float:
        """The map's error at ``(y, a)`` estimated by step doubling, relative to
        ``max(1, |y|)``: large where the orbit is faster than the RK8 steps resolve."""
        from sleigh.tangent.parametric import ParametricMap

        if not hasattr(self, "_fine"):
            self._fine = ParametricMap(self.system, (), steps=2 * self.map.steps,
                                       t0=self.map.t0)
        fine = self._fine.map(y, self.full(np.atleast_1d(a)), k)[0]
        coarse = self(y, a, k)[0]
        return float(np.linalg.norm(fine - coarse) / max(1.0, np.linalg.norm(y)))


class CallableMap:
    """A map given as a function ``fun(y, a) -> (P(y), M, P_a)`` of the state (n,) and the
    parameter values (c,), with ``M`` (n, n) and ``P_a`` (n, c): test maps (the logistic
    map) and maps the user writes. ``k > 1`` composes it with the chain rule."""

    def __init__(self, fun, n: int):
        self.fun, self.n, self.calls = fun, int(n), 0

    def __call__(self, y, a, k: int):
        a = np.atleast_1d(np.asarray(a, dtype=float))
        y = np.asarray(y, dtype=float)
        M = np.eye(self.n)
        Pa = np.zeros((self.n, len(a)))
        with np.errstate(over="ignore", invalid="ignore"):  # a far trial: inf, rejected
            for _ in range(int(k)):
                self.calls += 1
                y, Mi, Pai = self.fun(y, a)
                y, Mi, Pai = (np.asarray(y, dtype=float), np.atleast_2d(Mi),
                              np.asarray(Pai, dtype=float).reshape(self.n, len(a)))
                M, Pa = Mi @ M, Mi @ Pa + Pai
        return y, M, Pa

    def physical(self, a) -> bool:
        return True

    def error(self, y, a, k: int) -> float:
        return 0.0


# ---------------------------------------------------------------------- linear algebra
def _bialternate_minus_identity(M: np.ndarray) -> float:
    """``det(M ⊙ M - I)``: zero where two multipliers have product 1 (a pair on the unit
    circle). For n = 2 it is ``det M - 1``."""
    n = M.shape[0]
    if n < 2:
        return 1.0
    if n == 2:
        return float(np.linalg.det(M) - 1.0)
    pairs = [(i, j) for i in range(1, n) for j in range(i)]
    B = np.empty((len(pairs), len(pairs)))
    for r, (p, q) in enumerate(pairs):
        for c, (s, t) in enumerate(pairs):
            B[r, c] = M[p, s] * M[q, t] - M[p, t] * M[q, s]
    return float(np.linalg.det(B - np.eye(len(pairs))))


def _sorted_eigs(M):
    ev = np.linalg.eigvals(M)
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def _ns_possible(Ms, tol: float) -> bool:
    """Whether a sign change of the Neimark-Sacker test between points with monodromies
    ``Ms`` can be one: not where each has a complex pair within ``tol`` of the unit circle
    (a conservative or reversible law's elliptic points, where the test is zero but for
    rounding), nor where none has a complex pair (a neutral saddle, product 1)."""
    complex_pairs = [w[np.abs(w.imag) > 1e-8] for w in map(np.linalg.eigvals, Ms)]
    if not any(w.size for w in complex_pairs):
        return False
    return not all(w.size and np.min(np.abs(np.abs(w) - 1)) <= tol for w in complex_pairs)


def stability_of(multipliers, neutral_tol: float = 1e-6) -> str:
    """"stable", "unstable", "saddle" or "neutral" (a multiplier within ``neutral_tol`` of
    the unit circle), as :func:`sleigh.analysis.poincare.find_periodic_point` says."""
    a = np.abs(multipliers)
    if np.any(np.abs(a - 1) <= neutral_tol):
        return "neutral"
    if np.all(a < 1):
        return "stable"
    if np.all(a > 1):
        return "unstable"
    return "saddle"


# ---------------------------------------------------------------------- the corrector
@dataclass
class _Point:
    u: np.ndarray         # (y, a...)
    F: np.ndarray         # residual
    J: np.ndarray         # d F / d u
    M: np.ndarray         # monodromy
    v: np.ndarray | None = None  # unit tangent


class _Curve:
    """Pseudo-arclength continuation of ``F(u) = 0``, ``F: R^d -> R^(d-1)``, with
    ``F`` and its Jacobian from ``system(u) -> (F, J, M)``."""

    def __init__(self, system, *, tol: float, maxiter: int = 8):
        self.system, self.tol, self.maxiter = system, tol, maxiter

    def point(self, u) -> _Point | None:
        F, J, M = self.system(u)
        if not (np.all(np.isfinite(F)) and np.all(np.isfinite(J))):
            return None
        return _Point(np.array(u, dtype=float), F, J, M)

    def tangent(self, pt: _Point, v_old) -> np.ndarray:
        d = pt.J.shape[1]
        A = np.vstack([pt.J, v_old[None, :]])
        rhs = np.zeros(d)
        rhs[-1] = 1.0
        try:
            v = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            v = np.linalg.lstsq(A, rhs, rcond=None)[0]
        return v / np.linalg.norm(v)

    def advance(self, cur: _Point, h: float, hmin: float, accept=None):
        """One predictor-corrector step from ``cur`` along its tangent: ``(new point, step
        used, corrector iterations)``, the step halved until the corrector converges to a
        point within 3 steps of ``cur`` that ``accept`` takes; ``(None, h, 0)`` below
        ``hmin``."""
        while h >= hmin:
            new, its = self.correct(cur.u + h * cur.v, cur.v)
            if (new is not None and np.linalg.norm(new.u - cur.u) < 3 * h
                    and (accept is None or accept(new))):
                return new, h, its
            h *= 0.5
        return None, h, 0

    def correct(self, u_pred, v) -> tuple[_Point | None, int]:
        u = np.array(u_pred, dtype=float)
        scale = 1.0 + np.linalg.norm(u)
        for it in range(1, self.maxiter + 1):
            pt = self.point(u)
            if pt is None:
                return None, it
            A = np.vstack([pt.J, v[None, :]])
            b = -np.concatenate([pt.F, [v @ (u - u_pred)]])
            try:
                du = np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                return None, it
            if np.linalg.norm(du) <= 1e-10 * scale and np.linalg.norm(pt.F) <= self.tol * scale:
                return pt, it  # converged at u: the next step would move it by |du| only
            u = u + du
        pt = self.point(u)
        if pt is not None and np.linalg.norm(pt.F) <= self.tol * scale:
            return pt, self.maxiter
        return None, self.maxiter


# ---------------------------------------------------------------------- normal forms
def _derivatives(mp, y, a, k, eps):
    """``dM(w)``: the derivative of ``M`` along ``w`` and ``d2M(w)`` the second one, by
    central differences of the exact monodromy matrix."""
    def M_at(x):
        return mp(x, a, k)[1]

    M0 = M_at(y)

    def dM(w):
        w = np.asarray(w)
        if np.iscomplexobj(w):
            return dM(w.real) + 1j * dM(w.imag)
        s = eps * max(1.0, np.linalg.norm(y)) / max(np.linalg.norm(w), 1e-300)
        return (M_at(y + s * w) - M_at(y - s * w)) / (2 * s)

    def d2M(w):
        w = np.asarray(w, dtype=float)
        s = 10 * eps * max(1.0, np.linalg.norm(y)) / max(np.linalg.norm(w), 1e-300)
        return (M_at(y + s * w) - 2 * M0 + M_at(y - s * w)) / s**2

    return M0, dM, d2M


def flip_coefficient(mp, y, a, k: int = 1, eps: float = 1e-5) -> float:
    """Kuznetsov's period-doubling coefficient ``c = <p, C(q,q,q)>/6 + <p, B(q, (I - A)^-1
    B(q, q))>/2`` (``A q = -q``, ``A^T p = -p``, ``<p, q> = 1``); ``c > 0``: supercritical."""
    A, dM, d2M = _derivatives(mp, y, a, k, eps)
    n = A.shape[0]
    w, V = np.linalg.eig(A)
    q = np.real(V[:, np.argmin(np.abs(w + 1))])
    wt, U = np.linalg.eig(A.T)
    p = np.real(U[:, np.argmin(np.abs(wt + 1))])
    q = q / np.linalg.norm(q)
    p = p / (p @ q)
    Bqq = dM(q) @ q
    h = np.linalg.solve(np.eye(n) - A, Bqq)
    Bqh = dM(h) @ q
    Cqqq = d2M(q) @ q
    return float(p @ Cqqq / 6 + p @ Bqh / 2)


def ns_coefficient(mp, y, a, k: int = 1, eps: float = 1e-5) -> float:
    """Kuznetsov's Neimark–Sacker coefficient ``d = Re(e^(-i theta) [<p, C(q,q,qbar)> +
    2 <p, B(q, (I - A)^-1 B(q, qbar))> + <p, B(qbar, (e^(2 i theta) I - A)^-1 B(q, q))>])/2``
    (``A q = e^(i theta) q``, ``A^T p = e^(-i theta) p``, ``<p, q> = pbar . q = 1``);
    ``d < 0``: supercritical."""
    A, dM, d2M = _derivatives(mp, y, a, k, eps)
    n = A.shape[0]
    w, V = np.linalg.eig(A)
    i = int(np.argmax(np.where(w.imag > 0, -np.abs(np.abs(w) - 1), -np.inf)))
    lam, q = w[i], V[:, i]
    wt, U = np.linalg.eig(A.T)
    p = U[:, np.argmin(np.abs(wt - np.conj(lam)))]
    q = q / np.linalg.norm(q)
    p = p / np.conj(np.conj(p) @ q)
    B = lambda u, v: dM(v) @ u  # noqa: E731  (symmetric bilinear, complex by linearity)
    Cqqqb = (d2M(q.real) + d2M(q.imag)) @ q  # C(q, q, qbar)
    Bqqb = B(q, np.conj(q))
    Bqq = B(q, q)
    r1 = np.linalg.solve(np.eye(n) - A, Bqqb)
    r2 = np.linalg.solve(lam**2 * np.eye(n) - A, Bqq)
    inner = (np.conj(p) @ Cqqqb + 2 * (np.conj(p) @ B(q, r1)) + np.conj(p) @ B(np.conj(q), r2))
    return float(0.5 * np.real(np.conj(lam) / abs(lam) * inner))


def fold_coefficient(mp, y, a, k: int = 1, eps: float = 1e-5) -> float:
    """``a = <p, B(q, q)>/2`` (``A q = q``, ``A^T p = p``, ``<p, q> = 1``): nonzero at a
    non-degenerate fold."""
    A, dM, _ = _derivatives(mp, y, a, k, eps)
    w, V = np.linalg.eig(A)
    q = np.real(V[:, np.argmin(np.abs(w - 1))])
    wt, U = np.linalg.eig(A.T)
    p = np.real(U[:, np.argmin(np.abs(wt - 1))])
    q = q / np.linalg.norm(q)
    pq = p @ q
    if abs(pq) < 1e-8 * np.linalg.norm(p):  # the multiplier 1 is not simple (a Jordan block)
        return float("nan")
    p = p / pq
    return float(p @ (dM(q) @ q) / 2)


# ---------------------------------------------------------------------- one branch
def _tests(pt: _Point, n: int) -> dict[str, float]:
    M = pt.M
    A = np.vstack([pt.J, pt.v[None, :]])
    return {"LP": float(pt.v[n]), "BP": float(np.linalg.det(A)),
            "PD": float(np.linalg.det(M + np.eye(n))), "NS": _bialternate_minus_identity(M)}


def _branch_system(mp, k):
    n = mp.n

    def system(u):
        y, a = u[:n], u[n:]
        Pk, M, Pa = mp(y, a, k)
        F = Pk - y
        J = np.hstack([M - np.eye(n), Pa])
        return F, J, M

    return system


#: a Newton iterate beyond this is no periodic point (the orbit bound of the start guess)
NEWTON_BOUND = 1e6


def _newton(mp, y, a, k, tol, maxiter=40):
    """A periodic point of period k near ``y`` at the parameter ``a`` (None if Newton
    does not converge, or runs away: the relative residual ``tol (1 + |y|)`` of a point
    pushed beyond NEWTON_BOUND would accept anything, e.g. the translation Z -> Z + beta
    of a gait, whose multiplier 1 sends every step to the bound)."""
    n = mp.n
    y = np.array(y, dtype=float)
    for _ in range(maxiter):
        if np.linalg.norm(y) > NEWTON_BOUND:
            return None
        Pk, M, _ = mp(y, a, k)
        r = Pk - y
        if not np.all(np.isfinite(r)):
            return None
        if np.linalg.norm(r) <= tol * (1 + np.linalg.norm(y)):
            return y
        dy = np.linalg.lstsq(M - np.eye(n), -r, rcond=1e-12)[0]
        size = np.linalg.norm(dy)
        lim = max(1.0, np.linalg.norm(y))
        if size > lim:
            dy *= lim / size
        y = y + dy
    return None


def _growing(pts, m: int = 5) -> bool:
    """Whether ``|y|`` increased over the last ``m`` points of a branch."""
    norms = [np.linalg.norm(p.u[:-1]) for p in pts[-m:]]
    return len(norms) == m and bool(np.all(np.diff(norms) > 0))


def _escape_value(values, norms) -> float:
    """The parameter where ``|y| -> infinity``, extrapolated linearly in ``1/|y|`` from
    the last points of a branch whose ``|y|`` grows."""
    m = min(6, len(values))
    x = 1.0 / np.asarray(norms[-m:])
    a = np.asarray(values[-m:])
    if m < 2 or np.ptp(x) == 0:
        return float(a[-1])
    c = np.polyfit(x, a, 1 if m < 4 else 2)
    return float(np.polyval(c, 0.0))


@dataclass
class _Settings:
    lo: float
    hi: float
    h0: float
    hmin: float
    hmax: float
    max_steps: int
    tol: float
    threshold: float
    neutral_tol: float
    detect: bool
    switch: int


def _run_branch(mp, k, start: _Point, v0, st: _Settings, name: str, origin: str,
                out: list, depth: int) -> Branch:
    n = mp.n
    system = _branch_system(mp, k)
    curve = _Curve(system, tol=st.tol)
    pts = [start]
    start.v = v0
    h = st.h0
    special: list[SpecialPoint] = []
    stop = f"{st.max_steps} steps"
    tests_prev = _tests(start, n)
    norm0 = max(1.0, float(np.linalg.norm(start.u[:n])))
    threshold = st.threshold if st.threshold else 50 * norm0
    def detect(cur, new, before):
        """The tests at ``new``; a sign change since ``before`` (at ``cur``) located."""
        after = _tests(new, n)
        if st.detect:
            for label in ("LP", "BP", "PD", "NS"):
                g0, g1 = before[label], after[label]
                if not (g0 * g1 < 0 and min(abs(g0), abs(g1)) > 0):
                    continue
                if label == "NS" and not _ns_possible((cur.M, new.M), st.neutral_tol):
                    continue
                sp = _locate(mp, k, curve, cur, new, label, n, name, len(pts) - 1, st)
                if sp is not None:
                    special.append(sp)
                    if label == "PD" and depth < st.switch:
                        _switch(mp, k, sp, st, name, out, depth)
        return after

    for _step in range(st.max_steps):
        cur = pts[-1]
        hmax = st.hmax * max(1.0, np.linalg.norm(cur.u[:n]))  # long steps on an escape
        new, h, its = curve.advance(cur, h, st.hmin,
                                    lambda q, a0=cur.u[n]: abs(q.u[n] - a0) <= st.hmax)
        if new is None:
            stop = "the corrector failed at the smallest step"
            break
        new.v = curve.tangent(new, cur.v)
        a = float(new.u[n])
        norm = float(np.linalg.norm(new.u[:n]))
        unresolved = (norm > 10 * norm0 and mp.error(new.u[:n], new.u[n:], k) > MAP_ERROR)
        if unresolved and not _growing(pts):
            stop = (f"the map's steps no longer resolve the orbit at |y| = {norm:.3g} "
                    "(give more --steps)")
            break
        if norm > threshold or unresolved:
            pts.append(new)
            vals = [p.u[n] for p in pts]
            norms = [np.linalg.norm(p.u[:n]) for p in pts]
            ainf = _escape_value(vals, norms)
            special.append(SpecialPoint(
                "escape", "escape", ainf, new.u[:n], _sorted_eigs(new.M), len(pts) - 1,
                note=f"|y| grows without bound as {name} -> {ainf:.6g} (extrapolated in "
                     f"1/|y| from the last points; |y| = {norm:.3g} at {name} = {a:.6g})"))
            stop = (f"escape: |y| > {threshold:.3g}" if not unresolved else
                    f"escape: |y| grows to {norm:.3g}, where the map's steps no longer "
                    "resolve the orbit")
            break
        if not (st.lo <= a <= st.hi):
            bound = st.lo if a < st.lo else st.hi
            stop = f"the bound {name} = {bound:g}"
            last = _at_bound(curve, cur, bound, n)
            if last is not None:  # the last step, onto the bound, is tested too
                detect(cur, last, tests_prev)
                pts.append(last)
            break
        if not mp.physical(new.u[n:]):
            stop = f"the boundary of the physical region near {name} = {a:.6g}"
            break
        tests = detect(cur, new, tests_prev)
        pts.append(new)
        tests_prev = tests
        h = min(h * (1.5 if its <= 3 else 1.0 if its <= 5 else 0.5), hmax)
    U = np.array([p.u for p in pts])
    mult = np.array([_sorted_eigs(p.M) for p in pts])
    br = Branch(parameter=name, iterate=k, values=U[:, n].copy(), points=U[:, :n].copy(),
                multipliers=mult,
                stability=np.array([stability_of(m, st.neutral_tol) for m in mult]),
                residuals=np.array([np.linalg.norm(p.F) for p in pts]),
                special=special, stop=stop, origin=origin)
    return br


def _at_bound(curve, cur: _Point, bound: float, n: int) -> _Point | None:
    """The branch point at the parameter ``bound`` (the last step shortened onto it): the
    corrector with the parameter held at ``bound``."""
    if abs(cur.v[n]) < 1e-12:
        return None
    u = cur.u + (bound - cur.u[n]) / cur.v[n] * cur.v
    e = np.zeros_like(cur.u)
    e[n] = 1.0
    pt, _ = curve.correct(u, e)
    if pt is None or abs(pt.u[n] - bound) > 1e-9 * (1 + abs(bound)):
        return None
    pt.v = curve.tangent(pt, cur.v)
    return pt


def _locate(mp, k, curve, a_pt, b_pt, label, n, name, index, st) -> SpecialPoint | None:
    """The zero of test ``label`` between two consecutive points, by the Illinois method on
    the arclength from ``a_pt`` along its tangent, each trial corrected onto the branch."""
    def at(s):
        pt, _ = curve.correct(a_pt.u + s * a_pt.v, a_pt.v)
        if pt is None:
            return None, None
        pt.v = curve.tangent(pt, a_pt.v)
        return pt, _tests(pt, n)[label]

    s0, s1 = 0.0, float(a_pt.v @ (b_pt.u - a_pt.u))
    g0, g1 = _tests(a_pt, n)[label], _tests(b_pt, n)[label]
    best = b_pt
    side = 0
    last = s1
    for _ in range(40):
        s = s1 - g1 * (s1 - s0) / (g1 - g0)
        pt, g = at(s)
        if pt is None:
            break
        best = pt
        # converged, or stalled: near a degenerate point (a symmetric fold is a fold and a
        # branch point at once) the tests are flat to rounding and the secant stops moving
        if (abs(g) < 1e-13 or abs(s1 - s0) < 1e-13 * (1 + abs(s))
                or abs(s - last) < 1e-10 * (1 + abs(s))):
            break
        last = s
        if g * g1 < 0:
            s0, g0 = s1, g1
            side = 0
        else:
            side += 1
            if side >= 2:
                g0 *= 0.5
        s1, g1 = s, g
    y, a = best.u[:n], best.u[n:]
    mult = _sorted_eigs(best.M)
    kind = KINDS[label]
    coef, crit, note = None, "", ""
    if label == "NS":
        close = np.abs(np.abs(mult) - 1)
        i = int(np.argmin(close))
        theta = abs(np.angle(mult[i]))
        if abs(mult[i].imag) < 1e-8 or min(theta, np.pi - theta) < 1e-3:
            return None  # a neutral saddle (real multipliers, product 1) or a 1:1 / 1:2
            # resonance, where the fold or flip test speaks
        note = f"critical pair exp(±{theta:.4g} i)"
        try:
            coef = ns_coefficient(mp, y, a, k)
            crit = "supercritical" if coef < 0 else "subcritical"
        except np.linalg.LinAlgError:
            pass
    elif label == "PD":
        try:
            coef = flip_coefficient(mp, y, a, k)
            crit = "supercritical" if coef > 0 else "subcritical"
        except np.linalg.LinAlgError:
            pass
        note = f"a branch of period {2 * k} is born"
    elif label == "LP":
        try:
            coef = fold_coefficient(mp, y, a, k)
        except np.linalg.LinAlgError:
            pass
        note = "two periodic points merge"
        if coef is not None and not math.isfinite(coef):
            coef = None
            note += ("; the multiplier 1 is not simple (a Jordan block, as at a branch point "
                     "of a reversible law), so no fold coefficient")
    return SpecialPoint(label, kind, float(a[0]), y.copy(), mult, index, coef, crit, note)


def _switch(mp, k, sp: SpecialPoint, st: _Settings, name: str, out: list, depth: int):
    """Onto the branch of period 2k at a flip: it leaves the flip point along the
    eigenvector of the multiplier -1, orthogonally to the parameter axis."""
    n = mp.n
    y, a = sp.point, sp.value
    _, M, _ = mp(y, [a], k)
    w, V = np.linalg.eig(M)
    q = np.real(V[:, np.argmin(np.abs(w + 1))])
    q /= np.linalg.norm(q)
    system = _branch_system(mp, 2 * k)
    curve = _Curve(system, tol=st.tol)
    v0 = np.concatenate([q, [0.0]])
    u0 = np.concatenate([y, [a]])
    eps = 1e-2 * max(1.0, np.linalg.norm(y))
    for _ in range(20):
        pt, _its = curve.correct(u0 + eps * v0, v0)
        if pt is not None and st.lo <= pt.u[n] <= st.hi:
            # on the new branch, not back on the branch of period k, and near the flip; at a
            # supercritical flip the new branch is born stable, so a landing point that is
            # not has gone past the next bifurcation (a cascade's flips crowd together)
            Pk = mp(pt.u[:n], pt.u[n:], k)[0]
            born_stable = (sp.criticality != "supercritical"
                           or np.max(np.abs(np.linalg.eigvals(pt.M))) < 1.0)
            if (np.linalg.norm(Pk - pt.u[:n]) > 10 * st.tol * (1 + np.linalg.norm(pt.u[:n]))
                    and abs(pt.u[n] - a) <= st.hmax and born_stable):
                break
        pt = None
        eps *= 0.5
    if pt is None:
        sp.note += "; the switch to it failed"
        return
    v = curve.tangent(pt, v0)
    # go away from the flip point
    if v @ (pt.u - u0) < 0:
        v = -v
    br = _run_branch(mp, 2 * k, pt, v, st, name, f"flip at {name} = {a:.6g}", out, depth + 1)
    out.append(br)


# ---------------------------------------------------------------------- the API
def _parse_bounds(param, bounds):
    try:
        lo, hi = (float(x) for x in bounds)
    except (TypeError, ValueError):
        raise SleighError(f"bounds of {param}: expected (LO, HI), two numbers, got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise SleighError(f"bounds of {param}: expected finite LO < HI, got {lo:g}, {hi:g}")
    return lo, hi


def continuation(system, param: str, bounds, *, start: float | None = None, point=None,
                 y0=None, transient: int = 200, iterate: int = 1, direction: str = "both",
                 max_steps: int = 200, h0: float | None = None, hmax: float | None = None,
                 tol: float = 1e-10, threshold: float | None = None, detect: bool = True,
                 switch: int = 0, steps: int | None = None, t0: float = 0.0,
                 neutral_tol: float = 1e-6) -> Continuation:
    """Continue a periodic point of period ``iterate`` of ``system``'s period map in the
    parameter ``param`` over ``bounds = (lo, hi)`` (docs/continuation.md).

    The start is at ``start`` (default: the value ``system`` binds), from the Newton guess
    ``point``, or else from the state after ``transient`` periods from ``y0`` (default
    ``(1, 0, ...)``). ``direction``: "both", "up" or "down" in ``param``. ``switch``: how
    many flips to follow onto the doubled branch (a cascade). ``steps``: RK8 steps per
    period of the map. Returns a :class:`Continuation`.
    """
    T0 = time.perf_counter()
    lo, hi = _parse_bounds(param, bounds)
    if direction not in ("both", "up", "down"):
        raise SleighError(f"direction: expected both, up or down, got {direction!r}")
    k = int(iterate)
    if k < 1 or k != iterate:
        raise SleighError(f"iterate: expected a positive whole number, got {iterate!r}")
    if param not in system.parameters:
        raise SleighError(f"parameter {param}: not a parameter of {system.law} ({system.form} "
                          f"form); expected one of {', '.join(system.parameters)}")
    a0 = float(system.values[param]) if start is None else float(start)
    if not lo <= a0 <= hi:
        raise SleighError(f"start {param} = {a0:g}: outside the bounds [{lo:g}, {hi:g}]")
    mp = LawMap(system, (param,), steps=steps, t0=t0)
    guess = _start_guess(mp, system, a0, point, y0, transient, k)
    others = {q: float(system.values[q]) for q in system.parameters if q != param}
    branches = _continue(mp, guess, a0, k, lo, hi, direction=direction, max_steps=max_steps,
                         h0=h0, hmax=hmax, tol=tol, threshold=threshold, detect=detect,
                         switch=switch, neutral_tol=neutral_tol, name=param)
    settings = {"iterate": k, "direction": direction, "max_steps": max_steps, "tol": tol,
                "threshold": threshold, "detect": detect, "switch": switch,
                "steps": mp.map.steps, "t0": t0, "start": a0}
    return Continuation(system.law, system.form, tuple(system.state), param, (lo, hi), others,
                        branches, settings, map_calls=mp.calls,
                        seconds=time.perf_counter() - T0)


def continue_map(fun, n: int, guess, start: float, bounds, *, iterate: int = 1,
                 name: str = "a", **options) -> list[Branch]:
    """:func:`continuation` for a map given as a function ``fun(y, a) -> (P(y), M, P_a)``
    (:class:`CallableMap`): the branches."""
    lo, hi = _parse_bounds(name, bounds)
    mp = CallableMap(fun, n)
    return _continue(mp, np.atleast_1d(np.asarray(guess, dtype=float)), float(start),
                     int(iterate), lo, hi, name=name, **options)


def _start_guess(mp, system, a0, point, y0, transient, k):
    n = mp.n
    if point is not None:
        g = np.asarray(point, dtype=float).ravel()
        if g.shape != (n,):
            raise SleighError(f"point: expected {n} components ({', '.join(system.state)}), "
                              f"got {len(g)}")
        return g
    y = np.zeros(n) if y0 is None else np.asarray(y0, dtype=float).ravel()
    if y0 is None:
        y[0] = 1.0
    if y.shape != (n,):
        raise SleighError(f"y0: expected {n} components ({', '.join(system.state)}), got {len(y)}")
    for _ in range(int(transient)):
        y = mp(y, [a0], k)[0]
        if not np.all(np.isfinite(y)) or np.linalg.norm(y) > NEWTON_BOUND:
            raise SleighError(f"y0: the orbit from it leaves every bound within {transient} "
                              "periods; give a guess of the periodic point with point= "
                              "(CLI: --point)")
    return y


def _continue(mp, guess, a0, k, lo, hi, *, direction="both", max_steps=200, h0=None,
              hmax=None, tol=1e-10, threshold=None, detect=True, switch=0,
              neutral_tol=1e-6, name="a") -> list[Branch]:
    n = mp.n
    y = _newton(mp, guess, [a0], k, tol)
    if y is None:
        raise SleighError(f"no periodic point of period {k} found by Newton's method from "
                          f"({', '.join(f'{x:.6g}' for x in guess)}) at {name} = {a0:g}; "
                          "give another guess (point=, CLI --point)")
    width = hi - lo
    st = _Settings(lo, hi, h0 or width / 100, 1e-9 * width, hmax or width / 10,
                   int(max_steps), tol, threshold, neutral_tol, detect, int(switch))
    system = _branch_system(mp, k)
    curve = _Curve(system, tol=tol)
    start = curve.point(np.concatenate([y, [a0]]))
    _, _, Vt = np.linalg.svd(start.J)
    v = Vt[-1] / np.linalg.norm(Vt[-1])
    if v[n] < 0:
        v = -v
    out: list[Branch] = []
    dirs = {"both": (1, -1), "up": (1,), "down": (-1,)}[direction]
    mains = []
    for d in dirs:
        start_copy = _Point(start.u.copy(), start.F, start.J, start.M)
        mains.append(_run_branch(mp, k, start_copy, d * v, st, name, "start", out, 0))
    if len(mains) == 2:  # one branch through the start, in increasing arclength
        up, down = mains
        main = Branch(name, k, np.concatenate([down.values[::-1], up.values[1:]]),
                      np.concatenate([down.points[::-1], up.points[1:]]),
                      np.concatenate([down.multipliers[::-1], up.multipliers[1:]]),
                      np.concatenate([down.stability[::-1], up.stability[1:]]),
                      np.concatenate([down.residuals[::-1], up.residuals[1:]]),
                      stop=f"down: {down.stop}; up: {up.stop}", origin="start")
        nd = len(down.values)
        for s in down.special:
            s.index = nd - 1 - s.index - 1 if s.label != "escape" else 0
        for s in up.special:
            s.index = s.index + nd - 1
        main.special = sorted(down.special + up.special, key=lambda s: s.value)
    else:
        main = mains[0]
    return [main] + sorted(out, key=lambda b: b.iterate)


# ---------------------------------------------------------------------- two parameters
def _curve_test(label, M, n):
    if label == "LP":
        return float(np.linalg.det(M - np.eye(n)))
    if label == "PD":
        return float(np.linalg.det(M + np.eye(n)))
    return _bialternate_minus_identity(M)


def continue_bifurcation(system, kind: str, first: str, first_bounds, second: str,
                         second_bounds, *, point, iterate: int = 1, max_steps: int = 200,
                         h0: float | None = None, hmax: float | None = None,
                         tol: float = 1e-9, steps: int | None = None, t0: float = 0.0,
                         eps: float = 1e-6) -> dict:
    """Follow a fold, flip or Neimark–Sacker point (``kind`` "fold", "flip" or "ns") of
    period ``iterate`` in the two parameters ``first`` and ``second`` from a located point
    (``point``: a :class:`SpecialPoint` of that kind, or ``(y, a, b)``): the curve of that
    bifurcation in the plane, as ``{"kind", "first", "second", "values" (N, 2), "points"
    (N, n), "stop"}``, both ways from the start."""
    if kind not in CURVES:
        raise SleighError(f"kind: expected one of {', '.join(CURVES)}, got {kind!r}")
    label = CURVES[kind]
    lo1, hi1 = _parse_bounds(first, first_bounds)
    lo2, hi2 = _parse_bounds(second, second_bounds)
    for q in (first, second):
        if q not in system.parameters:
            raise SleighError(f"parameter {q}: not a parameter of {system.law}; expected one "
                              f"of {', '.join(system.parameters)}")
    if first == second:
        raise SleighError(f"the second parameter must differ from the first ({first})")
    mp = LawMap(system, (first, second), steps=steps, t0=t0)
    n, k = mp.n, int(iterate)
    if isinstance(point, SpecialPoint):
        u0 = np.concatenate([point.point, [point.value, float(system.values[second])]])
    else:
        u0 = np.asarray(point, dtype=float).ravel()
    if u0.shape != (n + 2,):
        raise SleighError(f"point: expected {n + 2} numbers (the state, {first}, {second})")

    def sysfun(u):
        y, a = u[:n], u[n:]
        Pk, M, Pa = mp(y, a, k)
        g = _curve_test(label, M, n)
        grad = np.empty(n + 2)
        for j in range(n + 2):
            e = eps * max(1.0, abs(u[j]))
            up, dn = u.copy(), u.copy()
            up[j] += e
            dn[j] -= e
            grad[j] = (_curve_test(label, mp(up[:n], up[n:], k)[1], n)
                       - _curve_test(label, mp(dn[:n], dn[n:], k)[1], n)) / (2 * e)
        F = np.concatenate([Pk - y, [g]])
        J = np.vstack([np.hstack([M - np.eye(n), Pa]), grad[None, :]])
        return F, J, M

    curve = _Curve(sysfun, tol=tol)
    # first put the start exactly on the curve (the second parameter held)
    v_fix = np.zeros(n + 2)
    v_fix[n + 1] = 1.0
    start, _ = curve.correct(u0, v_fix)
    if start is None:
        raise SleighError(f"no {KINDS[label]} point of period {k} near the start "
                          f"({first} = {u0[n]:g}, {second} = {u0[n + 1]:g})")
    _, _, Vt = np.linalg.svd(start.J)
    v = Vt[-1] / np.linalg.norm(Vt[-1])
    w1, w2 = hi1 - lo1, hi2 - lo2
    width = min(w1, w2)
    h0 = h0 or width / 50
    hmax = hmax or width / 10
    halves = []
    stops = []
    for d in (1, -1):
        pts = [start]
        start.v = d * v
        h = h0
        stop = f"{max_steps} steps"
        for _ in range(max_steps):
            cur = pts[-1]
            new, h, its = curve.advance(cur, h, 1e-9 * width)
            if new is None:
                stop = "the corrector failed at the smallest step"
                break
            new.v = curve.tangent(new, cur.v)
            a, b = new.u[n], new.u[n + 1]
            if not (lo1 <= a <= hi1 and lo2 <= b <= hi2):
                pts.append(new)
                stop = "the bounds"
                break
            if not mp.physical(new.u[n:]):
                stop = "the boundary of the physical region"
                break
            if np.linalg.norm(new.u[:n]) > 1e3:
                stop = "escape: |y| > 1000"
                break
            pts.append(new)
            h = min(h * (1.5 if its <= 3 else 1.0), hmax)
        halves.append(pts)
        stops.append(stop)
    pts = halves[1][::-1] + halves[0][1:]
    U = np.array([p.u for p in pts])
    return {"kind": kind, "label": label, "first": first, "second": second, "iterate": k,
            "values": U[:, n:], "points": U[:, :n], "stop": "; ".join(stops),
            "map_calls": mp.calls}


# ---------------------------------------------------------------------- results on disk
def read_result(path) -> dict:
    """A result written by ``sleigh continue --out FILE.json|FILE.nc``, checked before it is
    believed: its law, form, parameter values, two-parameter ``curves`` (each ``values`` an
    (N, 2) array of finite numbers) and the special points of its branches. A file that is
    not such a result is refused in one line naming it and the field."""
    import json
    from pathlib import Path

    p = Path(path).expanduser()
    where = f"{path}"
    if not p.is_file():
        raise SleighError(f"{where}: no such file")
    try:
        if p.suffix.lower() == ".nc":
            import xarray as xr

            with xr.open_dataset(p, engine="netcdf4") as ds:
                text = ds.attrs.get("result")
            if not isinstance(text, str):
                raise SleighError(f"{where}: a NetCDF file without the attribute 'result' of "
                                  "sleigh continue --out")
        else:
            text = p.read_text()
        data = json.loads(text)
    except SleighError:
        raise
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise SleighError(f"{where}: not a result of sleigh continue --out "
                          f"({type(exc).__name__}: {str(exc).splitlines()[0][:80]})") from None
    if not isinstance(data, dict):
        raise SleighError(f"{where}: not a result of sleigh continue --out (expected an object)")
    for key, kind in (("law", str), ("form", str), ("parameter", str), ("values", dict),
                      ("branches", list), ("curves", list)):
        if not isinstance(data.get(key), kind):
            raise SleighError(f"{where}: field {key!r}: missing or not a {kind.__name__} "
                              "(expected a result of sleigh continue --out)")
    values = {}
    for k, v in data["values"].items():
        if not isinstance(v, (int, float)) or not math.isfinite(v):
            raise SleighError(f"{where}: field 'values.{k}': expected a finite number")
        values[str(k)] = float(v)
    curves = []
    for i, c in enumerate(data["curves"]):
        name = f"curves[{i}]"
        if not isinstance(c, dict):
            raise SleighError(f"{where}: field {name!r}: expected an object")
        for key in ("kind", "first", "second"):
            if not isinstance(c.get(key), str):
                raise SleighError(f"{where}: field '{name}.{key}': missing or not a text")
        try:
            v = np.asarray(c.get("values"), dtype=float)
        except (TypeError, ValueError):
            v = np.zeros((0, 3))
        if v.ndim != 2 or v.shape[1] != 2 or not len(v) or not np.all(np.isfinite(v)):
            raise SleighError(f"{where}: field '{name}.values': expected pairs of finite "
                              f"numbers ({c['first']}, {c['second']})")
        it = c.get("iterate", 1)
        curves.append({"kind": c["kind"], "first": c["first"], "second": c["second"],
                       "iterate": int(it) if isinstance(it, int) and it > 0 else 1,
                       "values": v})
    special = []
    for j, b in enumerate(data["branches"]):
        for s in (b.get("special", []) if isinstance(b, dict) else []):
            v = s.get("value") if isinstance(s, dict) else None
            if isinstance(v, (int, float)) and math.isfinite(v) and isinstance(s.get("label"), str):
                special.append({"label": s["label"], "value": float(v), "branch": j})
    return {"law": data["law"], "form": data["form"], "parameter": data["parameter"],
            "values": values, "curves": curves, "special": special, "path": str(path)}


def curves_on(result: dict, law: str, form: str, x: str, y: str, fixed: dict) -> list[dict]:
    """The curves and special points of ``result`` (:func:`read_result`) in the plane of a
    chart of ``law`` over ``(x, y)`` with the other parameters ``fixed``: a list of
    ``{"label", "x", "y", "point"}`` (``point`` False for a curve, True for a special point
    of a branch: its label LP, BP, PD, NS or escape). Refused in one line when the result
    is of another law or form, in other parameters, or at other values of the fixed ones."""
    where = result["path"]
    if result["law"] != law or result["form"] != form:
        raise SleighError(f"{where}: a continuation of {result['law']} ({result['form']} "
                          f"form); the chart is of {law} ({form} form)")
    own = dict(result["values"])
    for name, v in fixed.items():
        if name in own and not math.isclose(own[name], float(v), rel_tol=1e-9, abs_tol=1e-12):
            raise SleighError(f"{where}: its {name} = {own[name]:g} differs from the chart's "
                              f"{name} = {float(v):g}")
    out = []
    for c in result["curves"]:
        if {c["first"], c["second"]} != {x, y}:
            raise SleighError(f"{where}: a curve in ({c['first']}, {c['second']}); the "
                              f"chart's axes are ({x}, {y})")
        v = c["values"] if c["first"] == x else c["values"][:, ::-1]
        out.append({"label": f"{c['kind']} (period {c['iterate']})", "x": v[:, 0],
                    "y": v[:, 1], "point": False})
    p = result["parameter"]
    other = y if p == x else x if p == y else None
    if other is not None and other in own:
        for s in result["special"]:
            xy = (s["value"], own[other]) if p == x else (own[other], s["value"])
            out.append({"label": s["label"], "x": np.array([xy[0]]), "y": np.array([xy[1]]),
                        "point": True})
    if not out:
        raise SleighError(f"{where}: nothing to draw in ({x}, {y}): no curves (run sleigh "
                          f"continue with --second) and its parameter {p} is not an axis")
    return out

