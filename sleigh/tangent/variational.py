"""The variational equations for the stroboscopic map: the monodromy matrix of Newton's
method for periodic points, and the walk of one tangent vector behind the classification
of orbits (:mod:`sleigh.analysis.poincare`).

``method="rk8"`` (the default) uses the fixed-step period map of this layer
(:func:`sleigh.tangent.period_map`: compiled where a C compiler is present, else numpy) with
:data:`sleigh.tangent.sampled.STEPS_PER_PERIOD` steps; an adaptive method (``"DOP853"``,
...) integrates the variational equations with scipy (:class:`sleigh.integrate.flow.Stack`).
"""

from __future__ import annotations

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.integrate import flow
from sleigh.integrate.base import ATOL, DEFAULT_BLOWUP, EXPLICIT, RTOL
from sleigh.tangent.base import KMAX
from sleigh.tangent.sampled import STEPS_PER_PERIOD, check_method


def _fixed(method, what):
    check_method(method)
    if method == "rk8":
        return True
    if method not in EXPLICIT:
        raise SleighError(f"method {method}: {what} needs the variational equations; use rk8 "
                          f"or one of {', '.join(EXPLICIT)}")
    return False


def _pmap(system, steps_per_period, backend):
    from sleigh.tangent import period_map

    return period_map(system, steps=int(steps_per_period or STEPS_PER_PERIOD), backend=backend)


def monodromy(system, rows, p, *, t0: float, T: float, k: int, method: str = "rk8",
              steps_per_period: int | None = None, backend: str = "auto", rtol: float = RTOL,
              atol: float = ATOL) -> tuple[np.ndarray, np.ndarray]:
    """``(P^k(y), M)`` for rows ``y`` (m, n) with parameter rows ``p``: shapes (m, n) and
    (m, n, n), ``M = dP^k/dy`` from the variational equations (``k < 0``: backwards). Rows
    that fail are NaN."""
    m, n = rows.shape
    step = 1 if k >= 0 else -1
    if _fixed(method, "the monodromy matrix"):
        if k == 0:
            return rows.copy(), np.broadcast_to(np.eye(n), (m, n, n)).copy()
        pm = _pmap(system, steps_per_period, backend)
        h = np.full(m, step * T / pm.steps)
        y, V, _, _, fail = pm.advance(np.array(rows, dtype=float),
                                      np.broadcast_to(np.eye(n), (m, n, n)).copy(),
                                      np.full(m, float(t0)), np.ascontiguousarray(p), h,
                                      abs(int(k)), DEFAULT_BLOWUP, block=-1)
        y, V = np.array(y), np.array(V)
        y[fail >= 0], V[fail >= 0] = np.nan, np.nan
        return y, V
    V = np.broadcast_to(np.eye(n), (m, n, n))
    st = flow.Stack(system, rows, t0=t0, p=p, V=V, rtol=rtol, atol=atol, method=method)
    for j in range(1, abs(int(k)) + 1):
        st.advance(t0 + step * j * T)
    return st.y, st.V


def tangent_walk(system, rows, p, *, t0: float, T: float, periods: int, threshold: float,
                 method: str = "rk8", steps_per_period: int | None = None,
                 backend: str = "auto", rtol: float = RTOL, atol: float = ATOL,
                 progress=None):
    """Advance rows ``y`` (m, n) period by period with one tangent vector, started along
    ``(1, ..., 1) / sqrt(n)`` and renormalised every period.

    Returns ``(points (periods + 1, m, n), logs (periods, m), escape (m,), failed (m,),
    messages)``: the state after each period (NaN once a row has stopped), the logarithm of
    the vector's growth over each period, the period at which the norm of the state first
    exceeded ``threshold`` (the row then stops; -1 if never) and the rows whose integration
    failed. On the fixed-step path the vector is the first column of the period map's
    re-orthonormalised frame, whose growth is the same.
    """
    m, n = rows.shape
    pts = np.full((periods + 1, m, n), np.nan)
    logs = np.full((periods, m), np.nan)
    esc_at = np.full(m, -1)
    failed = np.zeros(m, dtype=bool)
    messages: dict[int, str] = {}
    pts[0] = rows
    v0 = np.full(n, 1.0 / np.sqrt(n))
    if _fixed(method, "the classification"):
        pm = _pmap(system, steps_per_period, backend)
        B = np.eye(n)
        B[:, 0] = v0
        Q0, _ = np.linalg.qr(B)
        Q0 = Q0 * np.sign(Q0[0, 0] / v0[0])  # first column exactly along v0
        y = np.array(rows, dtype=float)
        Q = np.broadcast_to(Q0, (m, n, n)).copy()
        p = np.ascontiguousarray(p)
        h = np.full(m, T / pm.steps)
        tt = np.full(m, float(t0))
        active = np.ones(m, dtype=bool)
        j = 0
        while j < periods and active.any():
            # up to KMAX periods per call, with the state after each (the trace)
            k = min(KMAX, periods - j)
            a = np.flatnonzero(active)
            ya, Qa, lg, _, fail, tr = pm.advance(y[a], Q[a], tt[a], p[a], h[a], k,
                                                 DEFAULT_BLOWUP, block=1, trace=True)
            with np.errstate(invalid="ignore"):
                big = ~(np.linalg.norm(tr, axis=-1) <= threshold)  # (len(a), k); NaN is big
            for r, i in enumerate(a):
                hit = np.flatnonzero(big[r])
                stop = int(hit[0]) if hit.size else k  # the period (in this call) it stops
                f = int(fail[r])
                if f >= 0 and f <= stop:  # non-finite or blow-up before leaving the ball
                    failed[i], active[i] = True, False
                    messages[int(i)] = f"non-finite state or blow-up in period {j + f + 1}"
                    pts[j + 1:j + f + 1, i] = tr[r, :f]
                    logs[j:j + f, i] = lg[r, :f, 0]
                    continue
                last = min(stop + 1, k)
                pts[j + 1:j + last + 1, i] = tr[r, :last]
                logs[j:j + last, i] = lg[r, :last, 0]
                if stop < k:
                    esc_at[i], active[i] = j + stop + 1, False
            y[a], Q[a] = ya, Qa
            j += k
            if progress is not None:
                progress(j, periods)
        return pts, logs, esc_at, failed, messages
    v = np.zeros((m, n, 1))
    v[:, :, 0] = v0
    st = flow.Stack(system, rows, t0=t0, p=p, V=v, rtol=rtol, atol=atol, method=method)
    for j in range(1, periods + 1):
        st.advance(t0 + j * T)
        norm = np.linalg.norm(st.y, axis=1)
        big = st.active & ~(norm <= threshold)
        esc_at[big] = j
        st.active &= ~big
        a = st.active
        pts[j, a | big] = st.y[a | big]
        g = np.linalg.norm(st.V[a, :, 0], axis=1)
        st.V[a] /= g[:, None, None]
        logs[j - 1, a] = np.log(g)
        if progress is not None:
            progress(j, periods)
        if not st.active.any():
            break
    failed[:] = st.failed
    messages.update(st.messages)
    return pts, logs, esc_at, failed, messages
