"""The one integration helper behind the analyses (stroboscopic map, contact point, growth,
diffusion, scattering).

Every analysis advances a *stack* of trajectories through :class:`Stack`: ``m`` states of
the reduced system, optionally with the configuration ``(phi, X, Y)`` and with tangent
matrices of the variational equations ``dV/dtau = Df(tau, y) V``. All rows are flattened
into one vector and handed to ``scipy.integrate.solve_ivp`` (DOP853 by default), so one
call of the generated right-hand side serves the whole stack: many initial points cost
little more than one.

Error control. solve_ivp measures the error of a step by the root mean square over all
components, so in a stack of ``m`` rows one row's error could be up to ``sqrt(m)`` times the
tolerance. The tolerances are therefore divided by ``sqrt(m)``: every row then meets
``rtol``/``atol`` on its own (for DOP853 this costs a factor ``m**(1/16)`` in steps).

Failures are never silent: a stack whose integration fails (step size underflow, a
non-finite value) is retried row by row, and the rows that fail alone are marked in
``failed`` (their state becomes NaN) and taken out of ``active``.

This module is the only place that reaches the generated functions with an explicit
parameter array, so that rows can carry their own parameters; switching the analyses to
another integrator means changing this file only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.integrate import solve_ivp

from sleigh.core.errors import SleighError
from sleigh.integrate.base import ATOL, IMPLICIT, METHOD, RTOL, batch_of, check_method


def broadcast_states(system, y0) -> tuple[np.ndarray, np.ndarray, tuple]:
    """``y0`` of shape ``(..., n)`` against the parameter batch: (rows, parameter rows, shape)."""
    y0b, p, shape = batch_of(system, y0)
    if not np.all(np.isfinite(y0b)):
        raise SleighError("initial state: expected finite numbers")
    n = system.dimension
    return y0b.reshape(-1, n).copy(), np.ascontiguousarray(p.reshape(-1, p.shape[-1])), shape


@dataclass
class _Layout:
    m: int
    n: int
    nq: int
    k: int

    @property
    def size(self) -> int:
        return self.m * (self.n + self.nq + self.n * self.k)


class Stack:
    """``m`` trajectories advanced together from time ``t``.

    ``y`` (m, n) states; ``q`` (m, 3) configurations or None; ``V`` (m, n, k) tangent
    matrices or None; ``p`` (m, n_params) parameter rows. ``active`` rows are advanced,
    the others are left as they are. ``failed`` rows could not be integrated.
    """

    def __init__(self, system, y, *, t0: float = 0.0, p=None, q=None, V=None,
                 rtol: float = RTOL, atol: float = ATOL, method: str = METHOD):
        self.system = system
        self._mod = system.functions
        self.y = np.array(y, dtype=float).reshape(-1, system.dimension)
        m, n = self.y.shape
        if p is None:
            p = np.broadcast_to(system.p, (m,) + system.p.shape[-1:])
        self.p = np.ascontiguousarray(np.broadcast_to(np.asarray(p, dtype=float),
                                                      (m,) + system.p.shape[-1:]))
        self.q = None if q is None else np.array(q, dtype=float).reshape(m, -1)
        if self.q is not None and not hasattr(self._mod, "configuration"):
            raise SleighError(f"{system.law} ({system.form}) has no configuration equations")
        self.V = None if V is None else np.array(V, dtype=float).reshape(m, n, -1)
        self.t = float(t0)
        self.rtol, self.atol = float(rtol), float(atol)
        self.method = check_method(method)
        if self.method in IMPLICIT and (self.q is not None or self.V is not None):
            raise SleighError(f"method {method}: implicit methods integrate the state alone; "
                              "use DOP853 with configuration or variational equations")
        self.active = np.ones(m, dtype=bool)
        self.failed = np.zeros(m, dtype=bool)
        self.messages: dict[int, str] = {}
        self.nfev = 0

    @property
    def m(self) -> int:
        return self.y.shape[0]

    # ------------------------------------------------------------------ packing
    def _layout(self, rows) -> _Layout:
        return _Layout(len(rows), self.y.shape[1], 0 if self.q is None else self.q.shape[1],
                       0 if self.V is None else self.V.shape[2])

    def _pack(self, rows) -> np.ndarray:
        parts = [self.y[rows].ravel()]
        if self.q is not None:
            parts.append(self.q[rows].ravel())
        if self.V is not None:
            parts.append(self.V[rows].ravel())
        return np.concatenate(parts)

    def _unpack(self, s, lay: _Layout):
        m, n, nq, k = lay.m, lay.n, lay.nq, lay.k
        y = s[:m * n].reshape(m, n)
        q = s[m * n:m * (n + nq)].reshape(m, nq) if nq else None
        V = s[m * (n + nq):].reshape(m, n, k) if k else None
        return y, q, V

    def _functions(self, rows):
        lay = self._layout(rows)
        p = self.p[rows]
        mod = self._mod

        def f(t, s):
            y, q, V = self._unpack(s, lay)
            with np.errstate(all="ignore"):
                parts = [mod.rhs(t, y, p).ravel()]
                if q is not None:
                    parts.append(mod.configuration(t, y, q, p).ravel())
                if V is not None:
                    parts.append(np.matmul(mod.jacobian(t, y, p), V).ravel())
            return np.concatenate(parts)

        jac = None
        if self.method in IMPLICIT:
            def jac(t, s):
                y, _, _ = self._unpack(s, lay)
                with np.errstate(all="ignore"):
                    blocks = mod.jacobian(t, y, p)
                return sparse.block_diag(list(blocks), format="csc")
        return f, jac, lay

    # ------------------------------------------------------------------ advancing
    def advance(self, t1: float, *, t_eval=None):
        """Advance the active rows to ``t1``.

        With ``t_eval`` (times strictly inside (t, t1]) returns the dense-output samples
        ``(t_eval, y (K, m, n), q (K, m, nq) or None)`` of every row (NaN for inactive rows);
        else returns None. Rows whose integration fails are marked in ``failed``.
        """
        rows = np.flatnonzero(self.active)
        samples = None
        if t_eval is not None:
            t_eval = np.asarray(t_eval, dtype=float)
            samples = (t_eval, np.full((len(t_eval),) + self.y.shape, np.nan),
                       None if self.q is None else np.full((len(t_eval),) + self.q.shape, np.nan))
        if len(rows) and t1 != self.t:
            self._advance_rows(rows, t1, samples)
        self.t = float(t1)
        return samples

    def _advance_rows(self, rows, t1, samples, *, alone: bool = False):
        f, jac, lay = self._functions(rows)
        scale = math.sqrt(len(rows))
        kwargs = {"jac": jac} if jac is not None else {}
        t_eval = None
        if samples is not None:  # the samples, then the end point itself
            t_eval = np.append(samples[0], t1)
        sol = solve_ivp(f, (self.t, t1), self._pack(rows), method=self.method,
                        rtol=self.rtol / scale, atol=self.atol / scale, t_eval=t_eval, **kwargs)
        self.nfev += sol.nfev
        end = sol.y[:, -1] if sol.y.shape[1] else None
        ok = sol.status == 0 and end is not None and np.all(np.isfinite(end))
        if t_eval is not None and ok and sol.y.shape[1] != len(t_eval):
            ok = False
        if not ok:
            if alone or len(rows) == 1:
                r = rows[0]
                self.failed[r] = True
                self.active[r] = False
                self.messages[int(r)] = sol.message if sol.status != 0 else "non-finite state"
                self.y[r] = np.nan
                if self.q is not None:
                    self.q[r] = np.nan
                if self.V is not None:
                    self.V[r] = np.nan
                return
            for r in rows:  # find the culprits
                self._advance_rows(np.array([r]), t1, samples, alone=True)
            return
        y, q, V = self._unpack(end, lay)
        self.y[rows] = y
        if q is not None:
            self.q[rows] = q
        if V is not None:
            self.V[rows] = V
        if samples is not None:
            for j in range(sol.y.shape[1] - 1):
                yj, qj, _ = self._unpack(sol.y[:, j], lay)
                samples[1][j, rows] = yj
                if qj is not None:
                    samples[2][j, rows] = qj


def trajectory(system, y0, t0: float, times, *, q0=None, p=None, rtol: float = RTOL,
               atol: float = ATOL, method: str = METHOD, progress=None, stop=None):
    """Rows ``y0`` (m, n) sampled exactly at ``times`` (increasing, after ``t0``).

    Returns ``(y (K+1, m, n), q (K+1, m, nq) or None, stack)`` including the start. Each
    interval is integrated on its own, so every sample is a step end (no interpolation).
    ``stop(k, stack)`` may take rows out of ``stack.active`` after sample ``k``; ``p``:
    parameter rows (default the system's).
    """
    st = Stack(system, y0, t0=t0, p=p, q=q0, rtol=rtol, atol=atol, method=method)
    times = np.asarray(times, dtype=float)
    Y = np.full((len(times) + 1,) + st.y.shape, np.nan)
    Q = None if st.q is None else np.full((len(times) + 1,) + st.q.shape, np.nan)
    Y[0] = st.y
    if Q is not None:
        Q[0] = st.q
    for k, t in enumerate(times, start=1):
        st.advance(t)
        Y[k, st.active] = st.y[st.active]
        if Q is not None:
            Q[k, st.active] = st.q[st.active]
        if stop is not None:
            stop(k, st)
        if progress is not None:
            progress(k, len(times))
        if not st.active.any():
            break
    return Y, Q, st
