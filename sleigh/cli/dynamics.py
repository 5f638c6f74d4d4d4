"""CLI commands ``sleigh simulate`` and ``sleigh lyapunov``.

``sleigh simulate [LAW] -p NAME=VALUE ... --y0 Z1,Z2 --periods N`` integrates the reduced
system together with the configuration (phi, X, Y) from zero and prints the final state,
the largest |state| reached and the status; ``sleigh lyapunov ... --json`` prints at least
``{"exponents": [...], "stderr": [...], "divergence_mean": ...}``. Both take the shared
options of :mod:`sleigh.cli.options` (``--json``, ``--out FILE.csv|.npz``, ``--plot FILE.png``)
and show a progress bar on a terminal.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np

from sleigh.cli import options
from sleigh.core.errors import SleighError
from sleigh.integrate.base import period_of
from sleigh.plotting import analyses as plots

DEFAULT_Y0 = (0.0, 0.3)  # fig22: the strange attractor of section 4
METHODS = ("DOP853", "RK45", "Radau", "BDF", "LSODA", "cvodes", "rk8")


_number = options.number_option


_check_out = options.check_out_path


def _prepare(args):
    options.check_plot_path(args.plot)
    _check_out(args.out)
    system = options.system_from_args(args)
    default = DEFAULT_Y0 if system.dimension == 2 else np.zeros(system.dimension)
    y0 = options.y0_from_args(args, system, default)
    if system.batch_shape != ():
        raise SleighError("give one value per parameter on the command line")
    return system, y0


def _period(system, args, *, map_based: bool = True) -> float:
    return period_of(system, args.period_length, map_based=map_based)


def _header(system) -> dict:
    return {"law": system.law, "form": system.form, "parameters": system.values,
            "state": list(system.state)}


def _fmt_state(names, values) -> str:
    return ", ".join(f"{n} = {v:.10g}" for n, v in zip(names, values, strict=True))


# ---------------------------------------------------------------------- simulate
def cmd_simulate(args) -> int:
    from sleigh import integrate
    from sleigh.integrate import ensemble

    system, y0 = _prepare(args)
    T = _period(system, args, map_based=False)   # a trajectory: --periods counts time
    t1 = args.periods * T
    n_samples = args.periods * args.samples_per_period
    _check_simulate_memory(system, args, n_samples)
    grid = np.linspace(0.0, t1, n_samples + 1)
    bar = options.Progress(args.periods, "simulate")
    try:
        if args.method == "cvodes":
            sol = integrate.solve_casadi(system, y0, grid, rtol=args.rtol, atol=args.atol,
                                         blowup=args.blowup, configuration=True)
        elif args.method == "rk8":
            sol = ensemble.solve_ensemble(
                system, y0[None, :], (0.0, t1), steps=args.periods * args.steps_per_period,
                save_every=max(1, args.steps_per_period // args.samples_per_period),
                blowup=args.blowup, configuration=True,
                callback=lambda k, t, y: bar.update(int(t / T)))
            sol.y, sol.q = sol.y[0], sol.q[0]
            sol.status, sol.message = sol.status[0], str(sol.message[0])
            sol.t_final = sol.t_final[0]
        else:
            sol = integrate.solve(system, y0, (0.0, t1), method=args.method, rtol=args.rtol,
                                  atol=args.atol, t_eval=grid, blowup=args.blowup,
                                  configuration=True, progress=lambda t: bar.update(int(t / T)))
    finally:
        bar.close()
    y, q, t = sol.y, sol.q, sol.t
    finite = np.all(np.isfinite(y), axis=-1)
    last = int(np.flatnonzero(finite)[-1]) if finite.any() else 0
    max_abs = np.nanmax(np.abs(y), axis=0) if finite.any() else np.full(system.dimension, np.nan)
    status = integrate.STATUS_NAMES[int(sol.status)]
    cfg = list(system.configuration_names)
    result = dict(_header(system), method=sol.method, rtol=args.rtol, periods=args.periods,
                  period=T, y0=y0, t_end=float(t[last]), status=status,
                  message=str(sol.message),
                  final_state=dict(zip(system.state, y[last], strict=True)),
                  final_configuration=dict(zip(cfg, q[last], strict=True)),
                  max_abs=dict(zip(system.state, max_abs, strict=True)), samples=len(t))
    if args.out:
        cols = {system.time: t}
        cols.update({name: y[:, i] for i, name in enumerate(system.state)})
        cols.update({name: q[:, i] for i, name in enumerate(cfg)})
        options.write_data(args.out, cols)
    if args.plot:
        plots.plot_simulation(args.plot, system, y, q, result, t=t)
    if args.json:
        options.print_json(result)
        return 0
    print(f"{system}")
    print(f"integrated {args.periods} periods ({system.time} from 0 to {t1:.6g}) with "
          f"{sol.method}" + ("" if args.method == "rk8" else f", rtol {args.rtol:g}"))
    print(f"status: {status}" + ("" if status == "ok" else f" ({sol.message})"))
    print(f"final state at {system.time} = {t[last]:.6g}: {_fmt_state(system.state, y[last])}")
    print(f"configuration: {_fmt_state(cfg, q[last])}")
    print("max " + ", ".join(f"|{n}| = {v:.6g}" for n, v in zip(system.state, max_abs,
                                                                  strict=True)))
    return 0


def simulate_memory(n: int, nq: int, samples: int, method: str, out: bool) -> float:
    """Bytes ``simulate`` needs for a time series of ``samples`` samples of ``n`` states and
    ``nq`` configuration coordinates: the output times, the integrator's output (solve_ivp:
    its own, the full array and the stack; rk8: a list of snapshots and their stack;
    CVODES: the output and its samples), ``|y|`` for the maxima and, with ``--out``, the
    table written."""
    w = n + nq
    per = {"rk8": 148 + 16 * w, "cvodes": 32 * w + 24}.get(method, 24 * w)
    return float(samples + 1) * (8 + 8 * n + per + (16 * (1 + w) if out else 0))


def _check_simulate_memory(system, args, n_samples: int) -> None:
    """Refuse, before the output times are made, a time series over the memory limit."""
    from sleigh.core.limits import check_memory

    samples = n_samples
    if args.method == "rk8":
        every = max(1, args.steps_per_period // args.samples_per_period)
        samples = args.periods * args.steps_per_period // every
    check_memory(simulate_memory(system.dimension, len(system.configuration_names), samples,
                                 args.method, bool(args.out)),
                 f"simulate: {args.periods} periods x {args.samples_per_period} samples a "
                 f"period ({samples + 1} samples)", "--periods or --samples-per-period")


# ---------------------------------------------------------------------- lyapunov
def cmd_lyapunov(args) -> int:
    from sleigh.analysis.lyapunov import lyapunov_spectrum

    system, y0 = _prepare(args)
    period = _period(system, args) if system.period is None else None
    if args.blocks is not None and args.blocks > args.periods:
        raise SleighError(f"--blocks {args.blocks}: at most --periods ({args.periods})")
    bar = options.Progress(args.periods + args.transient, "lyapunov")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            r = lyapunov_spectrum(system, y0, periods=args.periods, transient=args.transient,
                                  steps_per_period=args.steps_per_period or "auto",
                                  blocks=args.blocks, period=period, time_direction=args.time_direction,
                                  backend=args.backend, blowup=args.blowup,
                                  progress=lambda done, total: bar.update(done))
    finally:
        bar.close()
    for w in caught:
        if issubclass(w.category, RuntimeWarning):
            print(f"sleigh: warning: {w.message}", file=sys.stderr)
    result = dict(_header(system), y0=y0, **r.to_dict())
    found = None
    if args.find_periodic and r.status == 0:
        from sleigh.analysis.poincare import find_periodic_point

        pp = find_periodic_point(system, r.y_final, k=args.k, t0=0.0, period=period)
        found = pp.as_dicts()[0]
        found["exponents"] = np.append(found["exponents"], 0.0)  # and the time direction
        found["exponents"] = np.sort(found["exponents"])[::-1]
        found["distance"] = float(np.linalg.norm(found["point"] - r.y_final))
        result["periodic_point"] = found
    if args.out:
        k = r.exponents.shape[-1]
        blocks = r.blocks
        if args.out.lower().endswith(".npz"):
            options.write_data(args.out, {"exponents": r.exponents, "stderr": r.stderr,
                                          "blocks": blocks,
                                          "divergence_mean": np.asarray(r.divergence_mean)})
        else:
            cols = {"block": np.arange(1, blocks.shape[0] + 1)}
            cols.update({f"lambda{i + 1}": blocks[:, i] for i in range(k)})
            options.write_data(args.out, cols)
    if args.plot:
        plots.plot_lyapunov(args.plot, system, r)
    rc = 1 if found is not None and not found["converged"] else 0
    if args.json:
        options.print_json(result)
        return rc
    start = ", ".join(f"{v:g}" for v in y0)
    print(f"Lyapunov spectrum of {system} from ({', '.join(system.state)}) = ({start})")
    print(f"{r.periods} periods after {r.transient} transient, {r.steps_per_period} RK8 steps "
          f"per period, {r.blocks.shape[-2]} blocks, backend {r.backend}")
    if r.steps is not None:
        print(f"steps: {r.steps.line()}")
    if r.status != 0:
        print(f"status: {r.message}")
        return 0
    print(f"status: {r.status_name}" + ("" if r.message == "ok" else
                                       f" ({r.message.removeprefix('not converged: ')})"))
    zero_done = False
    drift_threshold = r.extra["drift_threshold"]
    for i, (lam, err) in enumerate(zip(r.exponents, r.stderr, strict=True)):
        note = ""
        if r.time_direction == "exact" and lam == 0.0 and err == 0.0 and not zero_done:
            note, zero_done = "  (time direction, exact)", True
        elif abs(r.drift_t[i]) > drift_threshold:
            note = f"  (not converged: block estimates drift, t = {r.drift_t[i]:.3g})"
        print(f"  lambda{i + 1} = {lam:+.5f} +- {err:.5f}{note}")
    print(f"  sum = {r.exponents.sum():+.6f}, <div> = {r.divergence_mean:+.6f} "
          f"(difference {r.sum_error:.2g})")
    if found is not None:
        from sleigh.cli.analysis import periodic_point_line

        print(f"from the final state (distance {found['distance']:.3g}): "
              + periodic_point_line(r.y_final, found))
    return rc


# ---------------------------------------------------------------------- registration
def register(sub) -> None:
    """Add ``simulate`` and ``lyapunov`` to the ``sleigh`` parser."""
    p = sub.add_parser("simulate", help="integrate the reduced system and the contact point")
    options.add_system_args(p, periods=20)
    p.add_argument("--method", choices=METHODS, default="DOP853",
                   help="solve_ivp method, cvodes (CasADi) or rk8 (fixed step); default DOP853")
    p.add_argument("--rtol", type=_number("--rtol", positive=True), default=1e-10)
    p.add_argument("--atol", type=_number("--atol", positive=True), default=1e-12)
    p.add_argument("--samples-per-period", type=_number("--samples-per-period", positive=True,
                                                        whole=True), default=32)
    p.add_argument("--steps-per-period", type=_number("--steps-per-period", positive=True,
                                                      whole=True), default=64,
                   help="RK8 steps per period for --method rk8 (default 64)")
    p.add_argument("--blowup", type=_number("--blowup", positive=True), default=1e8,
                   help="stop and report when a state component exceeds this (default 1e8)")
    options.add_period_option(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("lyapunov", help="Lyapunov spectrum (state and time) with error bars")
    options.add_system_args(p, periods=1000)
    p.add_argument("--transient", type=_number("--transient", positive=True, whole=True,
                                               zero=True), default=100,
                   help="periods discarded first (default 100)")
    p.add_argument("--steps-per-period", type=_number("--steps-per-period", positive=True,
                                                      whole=True), default=None,
                   help="RK8 steps per period (default: chosen for the run, the fewest whose "
                        "estimated one-period map error x 8 is <= 1e-9; docs/performance.md)")
    p.add_argument("--blocks", type=_number("--blocks", positive=True, whole=True),
                   default=None,
                   help="blocks for the standard error (default min(10, --periods))")
    p.add_argument("--backend", choices=("auto", "compiled", "numpy"), default="auto")
    p.add_argument("--time-direction", choices=("exact", "tangent"), default="exact",
                   help="exact zero for the time direction (default) or integrate it")
    p.add_argument("--blowup", type=_number("--blowup", positive=True), default=1e8)
    p.add_argument("--find-periodic", action="store_true",
                   help="Newton's method for a periodic point from the final state: where the "
                        "orbit converges onto it, its multipliers give the exact exponents "
                        "log|multiplier|/(k T) (exit 1 when Newton does not converge)")
    p.add_argument("--k", type=_number("--k", positive=True, whole=True), default=1,
                   help="period of the periodic point looked for (default 1)")
    options.add_period_option(p)
    p.set_defaults(func=cmd_lyapunov)
