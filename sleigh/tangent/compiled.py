"""The period map of the variational equations compiled to C, for large ensembles.

The variational field ``(f, J Q, div)`` is built as a CasADi SX function from the generated
CasADi right-hand side, Jacobian and divergence, after :func:`regroup` has gathered the
parts that depend on time and parameters only, with common subexpressions shared
(``casadi.cse``). Its instruction list is written out as C (:func:`emit_split`) in which
every CasADi work variable is a vector of ``LANES`` trajectories (GCC vector extensions, one
AVX2 register), so each instruction is one SIMD instruction over ``LANES`` trajectories.
Values that are equal by the ring's laws but written differently (the rhs, the Jacobian and
the divergence each write the law's determinant their own way) are computed once
(:mod:`sleigh.tangent.canonical`; ``merge=False`` keeps them apart). The instructions that
depend on time and parameters only (sines, cosines, every division by such a quantity) go to
a table computed once per call for the stage times of a period: the law is periodic with its
period, so these values repeat every period; those that depend on the parameters alone are
made once per call. The last stage of a DOP853 step is at the step's end, so it reads the
next step's first entries: 11 stage times a step in the table. The RK8 tableau around the
field is written by :func:`emit_rk` as short loops over the state's components, each
coefficient ``h a_ij`` (per lane, once per call) loaded once for all the components of a
stage, so that each multiply-add of the stage sums reads one operand from memory. ``GROUPS``
groups of lanes per call (default one) can be interleaved so that one group's chain of
stages overlaps the other's; that gained nothing measurable and doubled the table a period
reads, which then no longer fit a core's L2 on a law with a large table (both choices
measured in docs/performance.md, "The kernel"). sin and cos are evaluated branch-free on the
vectors (fdlibm's kernels after a Cody–Waite reduction by pi/2; libm beyond 1e6); the sines
and cosines of integer multiples of one angle (the harmonics of one frequency) come from one
reduction of the angle and rotations. Around the step sits a driver with the casadi external
calling convention that advances ``GROUPS x LANES`` trajectories by ``nper`` periods,
re-orthonormalises the tangent frame each period (modified Gram–Schmidt), and accumulates
the logarithms of the norms for each block of periods, the integral of the divergence and a
per-trajectory failure flag (NaN or ``|y| > blowup``). ``hoist=False`` writes the whole
CasADi RK8 step (:func:`sleigh.tangent.casadi_step.step_function`) instead, nothing hoisted:
the reference the tests compare the kernel with.

The C file is compiled once with ``gcc -O3 -march=native`` into a shared library in a user
cache folder (``$SLEIGH_CACHE_DIR``, else ``$XDG_CACHE_HOME/sleigh``, else
``~/.cache/sleigh``), named by the sha256 of its inputs (the generated CasADi module, the
modules that write the C, the options), the compiler and the CPU, with the sha256 of the
library itself recorded beside it when it is built; a library whose bytes no longer match
that record is rebuilt, not loaded. The library keeps the casadi external calling
convention; it is called through ctypes, block of lanes by block, from ``threads`` Python
threads (ctypes releases the GIL), on arrays laid out as the external expects, so there is
no copy through CasADi's matrices. The same module runs the flow kernel
(:class:`CompiledFlow`): the state and the configuration without a tangent frame, sampled
every few steps, for the analyses (:mod:`sleigh.tangent.sampled`). Without a C compiler (or
with ``SLEIGH_NO_COMPILE=1``) :func:`unavailable_reason` says why and
:func:`sleigh.lyapunov_spectrum` falls back to numpy.

The parts: the CasADi step (:mod:`sleigh.tangent.casadi_step`), the C emitter
(:mod:`sleigh.tangent.c_emitter`), the toolchain and cache (:mod:`sleigh.tangent.toolchain`)
and, here, the runtime map that loads and calls the library.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.tangent.base import KMAX
from sleigh.tangent.c_emitter import GROUPS, LANES, c_source, flow_source, kernel_stats  # noqa: F401
from sleigh.tangent.toolchain import build, compiler, ensure, library_path, unavailable_reason  # noqa: F401

_LOADED: dict = {}
#: block-periods of a call below which it runs on the calling thread
SERIAL_BELOW = 16


_POOL: dict = {}


def _pool(workers: int):
    """The process's helper threads (at least ``workers``), made once: starting threads per
    call cost about 1 ms, a chart's chunk makes dozens of calls. Keyed by the process, so a
    forked worker makes its own."""
    from concurrent.futures import ThreadPoolExecutor

    key = os.getpid()
    pool = _POOL.get(key)
    if pool is None or pool[1] < workers:
        if pool is not None:
            pool[0].shutdown(wait=False)  # its queued work still runs
        pool = _POOL[key] = (ThreadPoolExecutor(workers, thread_name_prefix="sleigh"), workers)
    return pool[0]


def in_threads(run, nb: int, threads: int, nper: int) -> None:
    """``run((b0, b1))`` over ``nb`` blocks split into contiguous ranges, one per thread (the
    ctypes calls release the GIL): the first range on the calling thread, the others on the
    process's helper threads (:func:`_pool`); all on the calling thread where there is
    little work: handing work to a thread costs about as much as a few blocks of one period
    (the Newton steps of the periodic-point search)."""
    threads = max(1, min(threads, nb)) if nb * max(nper, 1) >= SERIAL_BELOW else 1
    cuts = np.linspace(0, nb, threads + 1).astype(int)
    parts = [(int(a), int(b)) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]
    if len(parts) == 1:
        run(parts[0])
        return
    futures = [_pool(len(parts) - 1).submit(run, part) for part in parts[1:]]
    try:
        run(parts[0])
    finally:
        for f in futures:  # every range finishes before the caller reads the outputs
            f.exception()
    for f in futures:
        f.result()
#: the modules whose text the generated C depends on (part of the cache key)
_SOURCES = ("casadi_step.py", "c_emitter.py", "canonical.py", "compiled.py")


def _inputs_key(system, **options) -> str:
    """A key that changes whenever the generated C could: the generated CasADi module of the
    law, the modules that write the C (:data:`_SOURCES`), the RK tableau and the options."""
    from sleigh.integrate.ensemble import RK8

    gen = Path(system.casadi.__file__).read_bytes()
    here = Path(__file__).parent
    own = b"".join((here / name).read_bytes() for name in _SOURCES)
    parts = [hashlib.sha256(gen).hexdigest(), hashlib.sha256(own).hexdigest(),
             repr(RK8.A.tolist()), repr(sorted(options.items()))]
    return "\n".join(parts)


class CompiledPeriodMap:
    """Advance ensembles by whole periods with the compiled block map (see the module doc).

    A :class:`sleigh.tangent.base.PeriodMap`, like
    :class:`sleigh.tangent.numpy_map.NumpyPeriodMap`: ``advance(y, Q, t0, p, h, nper, blowup,
    block) -> (y, Q, logsum, divint, fail)`` on arrays with a leading axis of
    trajectories; ``logsum`` has one row per block of ``block`` periods (at most ``KMAX``).
    """

    name = "compiled"

    def __init__(self, system, *, steps: int, time_direction: str = "exact",
                 lanes: int = LANES, threads: int | None = None, hoist: bool = True,
                 groups: int = GROUPS, merge: bool = True):
        import casadi as ca

        self.n = system.dimension
        self.m = self.n + 1 if time_direction == "tangent" else self.n
        self.npar = len(system.parameters)
        self.steps = int(steps)
        self.lanes = int(lanes)
        self.groups = int(groups)
        self.width = self.lanes * self.groups  # trajectories per call of the C function
        self.threads = int(threads or os.cpu_count() or 1)
        key = (system.entry.folder, system.law, system.form, time_direction, self.lanes, hoist,
               self.groups, merge)
        if key not in _LOADED:
            opts = dict(time_direction=time_direction, lanes=self.lanes, hoist=hoist,
                        groups=self.groups, merge=merge)
            lib = library_path(_inputs_key(system, **opts))
            ensure(lib, lambda: c_source(system, **opts))
            fn = ca.external("sleigh_period_map", str(lib))
            _LOADED[key] = (fn, lib, {})
        self.fn, self.library, self._maps = _LOADED[key]

    def _ctypes(self, entry: str = "blocks"):
        """The library's entry point for consecutive blocks through ctypes (shared by every map
        of this law): one call per Python thread for its range of blocks, with the GIL
        released during the call (one table allocation, no Python work per block).
        ``entry``: ``"blocks"`` or ``"restarts"`` (the same with restart states)."""
        if entry not in self._maps:
            import ctypes

            fn = getattr(ctypes.CDLL(str(self.library)), f"sleigh_period_map_{entry}")
            dp = ctypes.POINTER(ctypes.c_double)
            dpp = ctypes.POINTER(dp)
            fn.argtypes = [ctypes.c_longlong, dpp, dpp] + ([dp] if entry == "restarts" else [])
            fn.restype = ctypes.c_int
            self._maps[entry] = fn
        return self._maps[entry]

    def _blocks(self, a, N, nb):
        """(N, d) rows -> (nb, d, W) contiguous: per block the external's layout (lanes
        fastest, then component); the last block padded with the last row."""
        W = self.width
        a = np.asarray(a, dtype=float).reshape(N, -1)
        pad = nb * W - N
        if pad:
            a = np.concatenate([a, np.repeat(a[-1:], pad, axis=0)])
        return np.ascontiguousarray(a.reshape(nb, W, -1).transpose(0, 2, 1))

    @staticmethod
    def _rows(a, N):
        """(nb, d, W) -> (N, d)."""
        nb, d, W = a.shape
        return a.transpose(0, 2, 1).reshape(nb * W, d)[:N]

    def _call(self, y, Q, t0, p, h, ctrl, trace: bool, starts=None):
        """Run the library on the blocks of ``N`` rows (threads over ranges of blocks):
        returns the outputs in the blocks' layout, ``(nb, d, W)`` each, and ``nb``.
        ``starts`` (N, nper, n): restart states (the ``_restarts`` entry)."""
        import ctypes

        N = y.shape[0]
        W, n, m = self.width, self.n, self.m
        nb = -(-N // W)
        ins = [self._blocks(y, N, nb), self._blocks(np.broadcast_to(t0, (N,)), N, nb),
               self._blocks(Q.reshape(N, m * m), N, nb),
               self._blocks(p if self.npar else np.zeros((N, 1)), N, nb),
               self._blocks(np.broadcast_to(h, (N,)), N, nb)]
        outs = [np.zeros((nb, n, W)), np.zeros((nb, m * m, W)), np.zeros((nb, m * KMAX, W)),
                np.zeros((nb, 1, W)), np.zeros((nb, 1, W))]
        if trace:
            outs.append(np.zeros((nb, n * KMAX, W)))
        fn = self._ctypes("blocks" if starts is None else "restarts")
        dp = ctypes.POINTER(ctypes.c_double)
        cp = ctypes.cast(ctrl.ctypes.data, dp)
        extra = []
        if starts is not None:  # (nb, nper, n, W): period k of block b from [b, k]
            R = starts.shape[1]
            sb = self._blocks(starts.reshape(N, R * n), N, nb).reshape(nb, R * n, W)
            extra = [sb]

        def run(bounds):
            arg = (dp * 6)()
            res = (dp * 6)()  # res[5], the trace, stays NULL unless asked
            arg[5] = cp
            b0, b1 = bounds
            for i, a in enumerate(ins):
                arg[i] = ctypes.cast(a.ctypes.data + b0 * a[0].nbytes, dp)
            for i, a in enumerate(outs):
                res[i] = ctypes.cast(a.ctypes.data + b0 * a[0].nbytes, dp)
            more = [ctypes.cast(a.ctypes.data + b0 * a[0].nbytes, dp) for a in extra]
            if fn(b1 - b0, arg, res, *more):
                raise SleighError("compiled backend: the period map refused its input")

        in_threads(run, nb, self.threads, int(ctrl[0]))
        return outs, nb

    def advance(self, y, Q, t0, p, h, nper: int, blowup: float, block: int | None = None,
                trace: bool = False):
        """See :class:`sleigh.tangent.base.PeriodMap`; ``trace=True`` also returns the
        state after each period (N, nper, n), ``nper <= KMAX``."""
        N = y.shape[0]
        m = self.m
        block = nper if block is None else int(block)
        nblk = -(-nper // block) if block > 0 else 1  # block < 0: no re-orthonormalisation
        if nblk > KMAX:
            raise SleighError(f"compiled backend: at most {KMAX} blocks per call")
        if trace and nper > KMAX:
            raise SleighError(f"compiled backend: a trace of at most {KMAX} periods per call")
        ctrl = np.array([float(nper), float(self.steps), float(blowup), float(block)])
        outs, nb = self._call(y, Q, t0, p, h, ctrl, trace)
        yo = self._rows(outs[0], N)
        Qo = self._rows(outs[1], N).reshape(N, m, m)
        # only the rows written are copied out (of the KMAX the kernel has room for)
        lg = self._rows(outs[2].reshape(nb, KMAX, m, self.width)[:, :nblk]
                        .reshape(nb, nblk * m, self.width), N).reshape(N, nblk, m)
        dI = self._rows(outs[3], N)[:, 0]
        fail = self._rows(outs[4], N)[:, 0].astype(int)
        if trace:
            return yo, Qo, lg, dI, fail, self._trace(outs[5], nb, nper, N)
        return yo, Qo, lg, dI, fail

    def _trace(self, tr, nb, nper, N):
        """The trace output's first ``nper`` periods as (N, nper, n)."""
        tr = tr.reshape(nb, KMAX, self.n, self.width)[:, :nper]
        return self._rows(tr.reshape(nb, nper * self.n, self.width), N).reshape(N, nper, self.n)

    def restarts(self, starts, t0, p, h, blowup: float):
        """The one-period map of each of ``R`` states per trajectory, ``starts`` (N, R, n)
        with ``R <= KMAX``: row ``i``'s states share its phase ``t0``, parameters ``p`` and
        step ``h``, so the ``R`` maps share one time/parameter table (built once per block
        of lanes, not once per state). Returns (N, R, n), NaN where a period failed (not
        finite, or beyond ``blowup``): the bits of ``advance(starts[:, r], I, t0, p, h, 1,
        blowup, block=-1)`` where that did not fail."""
        N, R, n = starts.shape
        if R > KMAX:
            raise SleighError(f"compiled backend: at most {KMAX} restarts per call")
        Q = np.broadcast_to(np.eye(self.m), (N, self.m, self.m))
        ctrl = np.array([float(R), float(self.steps), float(blowup), -1.0])
        outs, nb = self._call(starts[:, 0], Q, t0, p, h, ctrl, True, starts=starts)
        return self._trace(outs[5], nb, R, N)


_FLOWS: dict = {}


class CompiledFlow:
    """Fixed RK8 steps of the state and (``configuration=True``) of ``(phi, X, Y)`` for an
    ensemble, compiled to C (:func:`sleigh.tangent.c_emitter.flow_source`), sampled every
    ``every`` steps; no tangent frame. The library is built once and cached like the period
    map's; it is called through ctypes, which releases the GIL, so ``threads`` Python
    threads run disjoint blocks of lanes at once.

    ``run(y, q, t0, p, h, nper, nsteps, every, blowup) -> (samples, fail)``: ``samples``
    (S + 1, N, n + nq) with sample 0 the start, ``fail`` (N,) the first bad sample or -1.
    """

    name = "compiled"

    def __init__(self, system, *, configuration: bool = True, lanes: int = LANES,
                 threads: int | None = None, hoist: bool = True):
        import ctypes

        self.n = system.dimension
        self.nq = len(system.configuration_names) if configuration else 0
        self.npar = len(system.parameters)
        self.lanes = int(lanes)
        self.threads = int(threads or os.cpu_count() or 1)
        key = (system.entry.folder, system.law, system.form, bool(self.nq), self.lanes, hoist)
        if key not in _FLOWS:
            options = dict(kernel="flow", configuration=bool(self.nq), lanes=self.lanes)
            if not hoist:  # the reference of the tests; the key of the default is unchanged
                options["hoist"] = False
            lib = library_path(_inputs_key(system, **options), name="sleigh_flow")
            ensure(lib, lambda: flow_source(system, configuration=bool(self.nq),
                                            lanes=self.lanes, hoist=hoist), name="sleigh_flow")
            cdll = ctypes.CDLL(str(lib))
            fn = cdll.sleigh_flow
            dp = ctypes.POINTER(ctypes.c_double)
            ll = ctypes.c_longlong
            fn.argtypes = [ll, dp, dp, dp, dp, dp, ll, ll, ll, ctypes.c_double, dp, dp]
            fn.restype = ctypes.c_int
            _FLOWS[key] = (cdll, fn, lib)
        self._cdll, self.fn, self.library = _FLOWS[key]

    def _blocks(self, a, nb):
        """(N, d) rows -> (nb, d, W) contiguous, the last block padded with its last row."""
        W = self.lanes
        a = np.asarray(a, dtype=float).reshape(a.shape[0], -1)
        pad = nb * W - a.shape[0]
        if pad:
            a = np.concatenate([a, np.repeat(a[-1:], pad, axis=0)])
        return np.ascontiguousarray(a.reshape(nb, W, -1).transpose(0, 2, 1))

    def run(self, y, q, t0, p, h, nper: int, nsteps: int, every: int, blowup: float):
        import ctypes

        N, W, n, nq = y.shape[0], self.lanes, self.n, self.nq
        if nsteps % every:
            raise SleighError(f"samples: {nsteps} steps per period are not a multiple of "
                              f"{every} steps per sample")
        nb = -(-N // W)
        S = nper * nsteps // every
        yb = self._blocks(y, nb)
        qb = self._blocks(q if nq else np.zeros((N, 1)), nb)
        pb = self._blocks(p if self.npar else np.zeros((N, 1)), nb)
        tb = self._blocks(np.broadcast_to(np.asarray(t0, dtype=float), (N,))[:, None], nb)
        hb = self._blocks(np.broadcast_to(np.asarray(h, dtype=float), (N,))[:, None], nb)
        out = np.empty((nb, S + 1, n + nq, W))
        fail = np.empty((nb, W))
        dp = ctypes.POINTER(ctypes.c_double)

        def ptr(a, b0):
            return ctypes.cast(a.ctypes.data + b0 * a[0].nbytes, dp) if a.size else \
                ctypes.cast(0, dp)

        def chunk(bounds):
            b0, b1 = bounds
            rc = self.fn(b1 - b0, ptr(yb, b0), ptr(qb, b0), ptr(pb, b0), ptr(tb, b0),
                         ptr(hb, b0), int(nper), int(nsteps), int(every), float(blowup),
                         ptr(out, b0), ptr(fail, b0))
            if rc:
                raise SleighError(f"compiled flow kernel failed (code {rc})")

        in_threads(chunk, nb, self.threads, nper)
        samples = out.transpose(1, 0, 3, 2).reshape(S + 1, nb * W, n + nq)[:, :N]
        return samples, fail.reshape(nb * W)[:N].astype(int)
