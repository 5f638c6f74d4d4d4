"""The numpy backend of the period map (the reference path): the fixed-step RK8 of
:mod:`sleigh.integrate.ensemble` on ``(y, Q, I)``, vectorised over the ensemble."""

from __future__ import annotations

import numpy as np

from sleigh.integrate.adaptive import time_derivative
from sleigh.integrate.base import module_of
from sleigh.integrate.ensemble import rk_step
from sleigh.tangent.base import one_period


class NumpyPeriodMap:
    """Advance states and tangent frames by whole periods with numpy (the reference path).

    The combined state is ``(y, Q, I)``: ``Q`` the tangent frame (``n x n``, or
    ``(n + 1) x (n + 1)`` with the time row), ``I`` the integral of the divergence.
    """

    name = "numpy"

    def __init__(self, system, *, steps: int, time_direction: str = "exact"):
        self.system = system
        self.mod = module_of(system)
        self.n = system.dimension
        self.steps = int(steps)
        self.tangent = time_direction == "tangent"
        self.m = self.n + 1 if self.tangent else self.n

    def _fun(self, p):
        n, m, mod, system = self.n, self.m, self.mod, self.system
        tangent = self.tangent

        def fun(t, z):
            y = z[..., :n]
            Q = z[..., n:n + m * m].reshape(z.shape[:-1] + (m, m))
            f = mod.rhs(t, y, p)
            Jy = mod.jacobian(t, y, p)
            div = mod.divergence(t, y, p)
            if tangent:
                ft = time_derivative(system, t, y, p=p)
                top = Jy @ Q[..., :n, :] + ft[..., :, None] * Q[..., n:, :]
                dQ = np.concatenate([top, np.zeros_like(Q[..., n:, :])], axis=-2)
            else:
                dQ = Jy @ Q
            return np.concatenate([f, dQ.reshape(z.shape[:-1] + (m * m,)), div[..., None]],
                                  axis=-1)

        return fun

    def advance(self, y, Q, t0, p, h, nper: int, blowup: float, block: int | None = None,
                trace: bool = False):
        """``nper`` periods from phase ``t0``: returns ``(y, Q, logsum, divint, fail)``;
        ``logsum`` (shape ``(N, blocks, m)``) holds the sums of ``log |R_ii|`` over each
        block of ``block`` periods (default: one block), ``fail`` the period index (in
        this call) of the first failure, or -1. ``block < 0``: no re-orthonormalisation,
        ``Q`` comes back as the product of the tangent maps (the monodromy for ``Q = I``).
        ``trace=True`` also returns the state after each period, shape (N, nper, n)."""
        n, m = self.n, self.m
        N = y.shape[0]
        block = nper if block is None else int(block)
        ortho = block > 0  # block < 0: no re-orthonormalisation (Q becomes the monodromy)
        fun = self._fun(p)
        z = np.concatenate([y, Q.reshape(N, m * m), np.zeros((N, 1))], axis=-1)
        logsum = np.zeros((N, -(-nper // block) if ortho else 1, m))
        divint = np.zeros(N)
        fail = np.full(N, -1)
        states = np.full((N, nper, n), np.nan) if trace else None
        for k in range(nper):
            z[:, -1] = 0.0
            with np.errstate(all="ignore"):
                for j in range(self.steps):
                    z = rk_step(fun, t0 + j * h, z, h)
                Qk = z[:, n:n + m * m].reshape(N, m, m)
                finite = np.all(np.isfinite(z), axis=-1)
                divint += z[:, -1]
                bad = ~finite | np.any(~(np.abs(z[:, :n]) <= blowup), axis=-1)
                if ortho:
                    Qk = np.where(finite[:, None, None], Qk, np.eye(m))
                    q, r = np.linalg.qr(Qk)
                    d = np.abs(np.diagonal(r, axis1=-2, axis2=-1))
                    logsum[:, k // block] += np.log(d)
            fail = np.where((fail < 0) & bad, k, fail)
            if trace:
                states[:, k] = z[:, :n]
            if ortho:
                z[:, n:n + m * m] = q.reshape(N, m * m)
        out = (z[:, :n], z[:, n:n + m * m].reshape(N, m, m), logsum, divint, fail)
        return out + (states,) if trace else out

    def restarts(self, starts, t0, p, h, blowup: float):
        """See :class:`sleigh.tangent.base.PeriodMap`: one call of one period on all the
        ``N x R`` states (numpy has no table to share)."""
        N, R, n = starts.shape
        rep = [np.repeat(np.broadcast_to(np.asarray(a, dtype=float), (N,)), R) for a in (t0, h)]
        return one_period(self, starts.reshape(N * R, n), rep[0], np.repeat(p, R, axis=0),
                          rep[1], blowup).reshape(N, R, n)
