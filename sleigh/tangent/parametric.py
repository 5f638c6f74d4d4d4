"""The period map with its exact derivatives in the state and in chosen parameters: the
map of continuation (:mod:`sleigh.analysis.continuation`, docs/continuation.md).

``P^k(y; p)`` is the state after ``k`` periods from phase ``t0``. Time is rescaled to
``s = (t - t0) / T(p)`` so that the map is a flow over a fixed interval ``[0, k]`` of ``s``
even where the period depends on a continued parameter (``2*pi/Omega`` in a dimensional
form): ``dy/ds = T f(t0 + T s, y, p)``. Beside the state, the same fixed-step RK8
(:data:`sleigh.integrate.ensemble.RK8`) advances the variational equations

* ``dY/ds = T J Y`` (``J`` the generated Jacobian; ``Y(0) = I``, so ``Y(k)`` is the
  monodromy matrix ``M = dP^k/dy``),
* ``dY_j/ds = T J Y_j + T f_{p_j} + T_{p_j} (f + T s f_t)`` (``f_{p_j}`` the generated
  ``parameter_jacobian``, ``T_{p_j}`` the generated ``period_gradient``, ``f_t`` CasADi's
  derivative of the generated right-hand side in time; ``Y_j(0) = 0``, so ``Y_j(k)`` is
  ``dP^k/dp_j``).

The Runge–Kutta scheme applied to the variational equations is the derivative of the scheme
applied to the state, so ``M`` and ``dP^k/dp_j`` are the exact derivatives of the discrete map
that Newton's method solves for: a corrector converges quadratically. The step is one CasADi
SX function of ``(s, y, Y, Y_p)`` with ``(t0, p)`` fixed. With a C compiler (the backend
``"compiled"``, the default where :func:`sleigh.tangent.toolchain.unavailable_reason` finds
none missing) CasADi writes that step as C, a loop of ``k * steps`` steps is put around it,
and the library is built once into the cache of compiled libraries and loaded only when
its bytes match the sha256 recorded when it was built (:mod:`sleigh.tangent.toolchain`);
it is called through ctypes; the step and its library are made once per process for a
law, form and set of parameters. Without one (``"casadi"``) the step is folded ``k * steps``
times (``Function.fold``) and evaluated by CasADi's virtual machine. Both give the same
numbers to rounding; on a two-dimensional law with one parameter a period costs about
0.07 ms compiled and 1.3 ms in the virtual machine (docs/continuation.md).
"""

from __future__ import annotations

import numpy as np

from sleigh.core.errors import SleighError

#: the built steps and loaded libraries, by generated module and parameters
_BUILT: dict = {}
#: RK8 steps per period of the continuation map (one-period map error about 1e-12 on the
#: paper's sets, docs/continuation.md)
STEPS = 96


class ParametricMap:
    """``P^k(y; p)``, ``dP^k/dy`` and ``dP^k/dp_j`` for the parameters ``params`` (names of
    ``system.parameters``) of one law and form; see the module doc.

    ``map(y, p, k)`` with ``y`` (n,), ``p`` the full parameter vector (in the order of
    ``system.parameters``) returns ``(Pk (n,), M (n, n), Pp (n, len(params)))``, NaN where
    the integration produced a non-finite number.
    """

    def __init__(self, system, params=(), *, steps: int = STEPS, t0: float = 0.0,
                 backend: str = "auto"):
        if system.period is None:
            raise SleighError(f"{system.law} ({system.form}) has no period: it has no period "
                              "map to continue")
        unknown = [q for q in params if q not in system.parameters]
        if unknown:
            raise SleighError(f"parameter {unknown[0]}: not a parameter of {system.law} "
                              f"({system.form} form); expected one of "
                              f"{', '.join(system.parameters)}")
        self.system = system
        self.params = tuple(params)
        self.index = [system.parameters.index(q) for q in self.params]
        self.n = system.dimension
        self.steps = int(steps)
        if self.steps < 1:
            raise SleighError(f"steps: expected a positive number of steps, got {steps}")
        self.t0 = float(t0)
        self._fold: dict[int, object] = {}
        # the step depends on the law's generated module and the parameters only (the step
        # size and the phase are inputs): built once per process
        key = (id(system.casadi), getattr(system.casadi, "__file__", ""), self.params)
        built = _BUILT.setdefault(key, {})
        if "step" not in built:
            built["step"] = self._build_step()
        self._step = built["step"]
        self._x0 = np.concatenate([[0.0], np.zeros(self.n), np.eye(self.n).ravel(),
                                   np.zeros(self.n * len(self.index))])
        self.calls = 0
        if backend not in ("auto", "compiled", "casadi"):
            raise SleighError(f"backend: expected auto, compiled or casadi, got {backend!r}")
        from sleigh.tangent.toolchain import unavailable_reason

        why = unavailable_reason() if backend != "casadi" else "the casadi backend was asked for"
        if backend == "compiled" and why:
            raise SleighError(f"backend compiled: unavailable ({why})")
        if not why and "lib" not in built:
            built["lib"] = self._compile()
        self._lib = None if why else built["lib"]
        if self._lib is not None:
            self._iw = np.zeros(max(self._step.sz_iw(), 1), dtype=np.int64)
            self._w = np.zeros(max(self._step.sz_w(), 1))
        self.backend = "casadi" if why else "compiled"

    def _build_step(self):
        import casadi as ca

        from sleigh.integrate.ensemble import RK8

        mod = self.system.casadi
        n, c = self.n, len(self.index)
        npar = len(self.system.parameters)
        t0, p = ca.SX.sym("t0"), ca.SX.sym("p", npar)
        x = ca.SX.sym("x", 1 + n + n * n + n * c)  # s, y, Y (row-major), Y_p (row-major)
        T = mod.period()(p)
        Tp = mod.period_gradient()(p)
        tt = ca.SX.sym("tt")
        rhs, jac, fpar = mod.rhs(), mod.jacobian(), mod.parameter_jacobian()
        ft = ca.Function("ft", [tt, x[1:1 + n], p],
                         [ca.jacobian(rhs(tt, x[1:1 + n], p), tt)])

        def field(z):
            s, y = z[0], z[1:1 + n]
            t = t0 + T * s
            f = rhs(t, y, p)
            Jy = jac(t, y, p)
            Y = ca.reshape(z[1 + n:1 + n + n * n], n, n).T
            dY = T * ca.mtimes(Jy, Y)
            parts = [ca.SX(1), T * f, ca.reshape(dY.T, n * n, 1)]
            if c:
                Yp = ca.reshape(z[1 + n + n * n:], c, n).T  # (n, c)
                Fp = fpar(t, y, p)
                cols = []
                for j, i in enumerate(self.index):
                    col = T * ca.mtimes(Jy, Yp[:, j]) + T * Fp[:, i]
                    col = col + Tp[i] * (f + T * s * ft(t, y, p))
                    cols.append(col)
                parts.append(ca.reshape(ca.horzcat(*cols).T, n * c, 1))
            return ca.vertcat(*parts)

        h = ca.SX.sym("h")
        A, b, cc = RK8.A, RK8.b, RK8.c
        ks = []
        for i in range(RK8.stages):
            zi = x
            for j in range(i):
                if A[i, j] != 0.0:
                    zi = zi + (h * A[i, j]) * ks[j]
            ks.append(field(zi))
        del cc  # the stages' times come with s, the first component
        zn = x
        for i in range(RK8.stages):
            if b[i] != 0.0:
                zn = zn + (h * b[i]) * ks[i]
        zn = ca.cse(ca.vertcat(x[0] + h, zn[1:]))  # s advanced exactly; shared subexpressions
        return ca.Function("rk8_parametric", [x, ca.vertcat(h, t0, p)], [zn])

    def _compile(self):
        """The step as C (CasADi's code generator) inside a loop over the steps, built once
        into the cache and loaded through ctypes: ``(x, ctl, nsteps, iw, w) -> status``."""
        import ctypes

        import casadi as ca

        from sleigh.tangent.toolchain import build

        f = self._step
        cg = ca.CodeGenerator("sleigh_parametric", {"with_header": False})
        cg.add(f)
        nx = f.size1_in(0)
        driver = f"""
int sleigh_parametric(double* x, const double* ctl, int nsteps, casadi_int* iw,
                      casadi_real* w) {{
  const casadi_real* arg[{max(f.sz_arg(), 2)}];
  casadi_real* res[{max(f.sz_res(), 1)}];
  double xn[{nx}];
  int i, j;
  for (i = 0; i < nsteps; ++i) {{
    arg[0] = x; arg[1] = ctl; res[0] = xn;
    if ({f.name()}(arg, res, iw, w, 0)) return 1;
    for (j = 0; j < {nx}; ++j) x[j] = xn[j];
  }}
  return 0;
}}
"""
        lib = build(cg.dump() + driver, name="sleigh_parametric")
        fn = ctypes.CDLL(str(lib)).sleigh_parametric
        vp = ctypes.c_void_p
        fn.argtypes = [vp, vp, ctypes.c_int, vp, vp]
        fn.restype = ctypes.c_int
        return fn

    def _run_compiled(self, x0, ctl, nsteps: int) -> np.ndarray:
        """``x0`` (a fresh contiguous float array) advanced in place by ``nsteps`` steps."""
        rc = self._lib(x0.ctypes.data, ctl.ctypes.data, int(nsteps), self._iw.ctypes.data,
                       self._w.ctypes.data)
        if rc:
            x0[:] = np.nan
        return x0

    def _folded(self, k: int):
        if k not in self._fold:
            self._fold[k] = self._step.fold(k * self.steps)
        return self._fold[k]

    def map(self, y, p, k: int = 1):
        """``(P^k(y), M, dP^k/dp)`` at the state ``y`` and the full parameter vector ``p``."""
        n, c = self.n, len(self.index)
        k = int(k)
        if k < 1:
            raise SleighError(f"iterate: expected a positive whole number, got {k}")
        x0 = self._x0.copy()  # (s = 0, y, Y = I, Y_p = 0)
        x0[1:1 + n] = y
        ctl = np.empty(2 + len(self.system.parameters))
        ctl[0], ctl[1] = 1.0 / self.steps, self.t0
        ctl[2:] = p
        self.calls += 1
        if self._lib is not None:
            out = self._run_compiled(x0, ctl, self.steps * k)
        else:
            out = np.asarray(self._folded(k)(x0, np.broadcast_to(ctl, (self.steps * k,
                                                                       len(ctl))).T)).ravel()
        yk = out[1:1 + n]
        M = out[1 + n:1 + n + n * n].reshape(n, n)
        Pp = out[1 + n + n * n:].reshape(n, c) if c else np.zeros((n, 0))
        if not (np.all(np.isfinite(out))):
            return np.full(n, np.nan), np.full((n, n), np.nan), np.full((n, c), np.nan)
        return yk, M, Pp
