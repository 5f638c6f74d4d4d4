"""CLI commands of the map and trajectory analyses: ``sleigh poincare``, ``sleigh growth``,
``sleigh diffusion``, ``sleigh scattering`` and ``sleigh figure``.

Each takes the shared options of :mod:`sleigh.cli.options` (``-p NAME=VALUE``, ``--y0 Z1,Z2``,
``--periods N``, ``--json``, ``--out FILE.csv|.npz``, ``--plot FILE.png``), prints a short
summary by default and shows a progress bar on a terminal. ``sleigh figure`` draws one of
the paper's figures from its caption (``-p`` overrides caption parameters).
"""

from __future__ import annotations

import numpy as np

from sleigh.cli import options
from sleigh.core.errors import SleighError
from sleigh.plotting import analyses as plots
from sleigh.plotting.base import pyplot, save_figure

DEFAULT_Y0 = (0.0, 0.3)


# ---------------------------------------------------------------------- helpers
def _int_option(name: str, *, zero: bool = False):
    return options.number_option(name, positive=True, whole=True, zero=zero)


def _float_option(name: str, *, positive: bool = False, below: float | None = None,
                  closed: bool = False):
    return options.number_option(name, positive=positive, below=below, closed=closed)


_check_out = options.check_out_path


def _prepare(args):
    """System, checked output paths; common to every command."""
    options.check_plot_path(getattr(args, "plot", None))
    _check_out(getattr(args, "out", None))
    return options.system_from_args(args)


class _Bar:
    """A options.Progress as a ``progress(done, total)`` callback."""

    def __init__(self, label: str):
        self.label = label
        self.bar = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None or self.bar.total != max(int(total), 1):
            if self.bar is not None:
                self.bar.close()
            self.bar = options.Progress(total, self.label)
        self.bar.update(done)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _run(label: str, func, *a, **kw):
    bar = _Bar(label)
    try:
        return func(*a, progress=bar, **kw)
    finally:
        bar.close()


def _range(text: str, option: str) -> np.ndarray:
    """``A:B:N`` (N points from A to B) or a comma-separated list."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            n = int(n)
            if n < 1:
                raise ValueError
            vals = np.linspace(float(a), float(b), n)
        else:
            vals = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise SleighError(f"{option} {text!r}: expected A:B:N or comma-separated numbers") from None
    if not np.all(np.isfinite(vals)):
        raise SleighError(f"{option} {text!r}: expected finite numbers")
    return vals


def _initial_points(args, system) -> np.ndarray:
    if args.grid and args.y0:
        raise SleighError("give --y0 or --grid, not both")
    if args.grid:
        parts = args.grid.split(",")
        if len(parts) != system.dimension or any(":" not in p for p in parts):
            raise SleighError(f"--grid {args.grid!r}: expected one A:B:N per state variable "
                              f"({', '.join(system.state)}), e.g. -1:1:5,0:0.5:3")
        axes = [_range(p, "--grid") for p in parts]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=-1)
    default = DEFAULT_Y0 if system.dimension == 2 else np.zeros(system.dimension)
    return options.y0_from_args(args, system, default)[None, :]


def _params_json(system) -> dict:
    return {"law": system.law, "form": system.form, "parameters": system.values,
            "state": list(system.state)}


# ---------------------------------------------------------------------- poincare
def cmd_poincare(args) -> int:
    from sleigh.analysis import poincare

    system = _prepare(args)
    y0 = _initial_points(args, system)
    if args.transient is None:
        args.transient = 100 if args.classify else 0
    out: dict = dict(_params_json(system), t0=args.t0, transient=args.transient,
                     periods=args.periods)
    orbits = None
    if args.classify:
        cls = _run("poincare", poincare.classify, system, y0, periods=args.periods,
                   transient=args.transient, t0=args.t0, threshold=args.threshold,
                   tol=args.tol, max_period=args.max_period, period=args.period_length,
                   rtol=args.rtol, atol=args.rtol * 1e-2, **_method(args))
        orbits = cls.orbits
        out["orbits"] = cls.as_dicts()
    else:
        orbits = _run("poincare", poincare.stroboscopic_map, system, y0, periods=args.periods,
                      transient=args.transient, t0=args.t0, threshold=args.threshold,
                      period=args.period_length, rtol=args.rtol, atol=args.rtol * 1e-2,
                      **_method(args))
        fate, why = poincare.orbit_fates(orbits, time_name=system.time)
        out["orbits"] = [{"start": y0[i], "final": orbits.points[-1, i],
                          "escaped": bool(orbits.escaped[i]), "failed": bool(orbits.failed[i]),
                          "escape_period": int(orbits.escape_period[i]),
                          "fate": str(fate[i]), "reason": str(why[i])}
                         for i in range(y0.shape[0])]
    out["period"] = orbits.period
    if args.find_periodic:
        pp = poincare.find_periodic_point(system, y0, k=args.k, t0=args.t0,
                                          period=args.period_length, **_method(args))
        out["periodic_points"] = pp.as_dicts()
    if args.out:
        _write_orbits(args.out, orbits)
    if args.plot:
        plots.plot_orbits(args.plot, system, orbits, out)
    if args.json:
        options.print_json(out)
        return _periodic_status(out)
    print(f"{system}: stroboscopic map at t0 = {args.t0:g}, period {orbits.period:.6g}, "
          f"{args.periods} iterates after {args.transient}")
    for d in out["orbits"]:
        start = ", ".join(f"{v:.6g}" for v in d["start"])
        if "class" in d:
            per = f" (period {d['period']})" if d["period"] else ""
            print(f"  ({start}): {d['class']}{per}; {d['reason']}")
        else:
            final = ", ".join(f"{v:.6g}" for v in d["final"])
            print(f"  ({start}) -> ({final}): {d['fate']}; {d['reason']}")
    for start, d in zip(y0, out.get("periodic_points", []), strict=False):
        print("  " + periodic_point_line(start, d))
    return _periodic_status(out)


def _periodic_status(out) -> int:
    """1 when a periodic point asked for did not converge (Newton failed, or its monodromy
    matrix is not finite), else 0."""
    return 0 if all(d["converged"] for d in out.get("periodic_points", [])) else 1


def periodic_point_line(start, d) -> str:
    """One line for a periodic point found by Newton from ``start``: point, multipliers and
    exact exponents, or "not converged" (a failed Newton run has no multipliers)."""
    s0 = ", ".join(f"{v:.6g}" for v in start)
    if not d["converged"]:
        return (f"periodic point of period {d['period']} from ({s0}): not converged after "
                f"{d['iterations']} Newton steps (residual {d['residual']:.3g})")
    pt = ", ".join(f"{v:.10g}" for v in d["point"])
    mul = ", ".join(f"{complex(a, b):.6g}" for a, b in
                    zip(d["multipliers"]["real"], d["multipliers"]["imag"], strict=True))
    lam = ", ".join(f"{v:+.6g}" for v in d["exponents"])
    return (f"periodic point ({pt}), period {d['period']}, converged after "
            f"{d['iterations']} Newton steps; multipliers {mul}; {d['stability']}; "
            f"exponents log|multiplier|/(k T) = {lam}")


def _write_orbits(path: str, orbits) -> None:
    pts = orbits.points.reshape(orbits.points.shape[0], -1, orbits.points.shape[-1])
    K, m, n = pts.shape
    if path.lower().endswith(".npz"):
        options.write_data(path, {"tau": orbits.times, "points": pts,
                                  "escaped": orbits.escaped, "state": np.array(orbits.state)})
        return
    cols = {"orbit": np.repeat(np.arange(m), K), "iterate": np.tile(np.arange(K), m),
            "tau": np.tile(orbits.times, m)}
    for j, name in enumerate(orbits.state):
        cols[name] = pts[:, :, j].T.ravel()
    options.write_data(path, cols)


# ---------------------------------------------------------------------- growth
def cmd_growth(args) -> int:
    from sleigh.analysis import growth

    system = _prepare(args)
    y0 = options.y0_from_args(args, system, DEFAULT_Y0 if system.dimension == 2 else
                              np.zeros(system.dimension))
    res = _run("growth", growth.fit_growth, system, y0, periods=args.periods, t0=args.t0,
               fit_fraction=args.fit_fraction, confidence=args.confidence,
               min_exponent=args.min_exponent, component=args.component or 0,
               windows=args.windows,
               period=args.period_length, rtol=args.rtol, atol=args.rtol * 1e-2,
               **_method(args))
    out = dict(_params_json(system), y0=y0, periods=args.periods, **res.summary())
    if args.out:
        cols = {"tau": res.tau}
        cols.update({name: res.y[:, j] for j, name in enumerate(system.state)})
        options.write_data(args.out, cols)
    if args.plot:
        plots.plot_growth(args.plot, system, res)
    if args.json:
        options.print_json(out)
        return 0
    lo, hi = res.interval
    t = system.time
    print(f"{system}: |{res.component}| ~ {t}^k on {t} in [{res.fit_from:.6g}, "
          f"{res.tau[-1]:.6g}] ({len(res.tau)} period samples)")
    print(f"  k = {res.exponent:.6g}, {100 * res.confidence:g}% interval [{lo:.6g}, {hi:.6g}]"
          + (f" (regression alone [{res.regression_interval[0]:.6g}, "
             f"{res.regression_interval[1]:.6g}]; widened to the {len(res.window_exponents)} "
             "windows)" if res.window_exponents else ""))
    print(f"  {res.convergence}")
    print(f"  slope d{res.component}/d{t} = {res.rate:.8g} "
          f"[{res.rate_interval[0]:.8g}, {res.rate_interval[1]:.8g}]; {res.rate_convergence}")
    print(f"  accelerating: {'yes' if res.accelerating else 'no'} ({res.reason})")
    return 0


# ---------------------------------------------------------------------- diffusion
def cmd_diffusion(args) -> int:
    from sleigh.analysis import diffusion

    system = _prepare(args)
    y0 = options.y0_from_args(args, system, DEFAULT_Y0 if system.dimension == 2 else
                              np.zeros(system.dimension))
    res = _run("diffusion", diffusion.diffusion, system, y0, segment_periods=args.periods,
               segments=args.segments, transient=args.transient,
               trajectories=args.trajectories, groups=args.groups, t0=args.t0,
               period=args.period_length, rtol=args.rtol, atol=args.rtol * 1e-2,
               seed=args.seed, **_method(args))
    out = dict(_params_json(system), y0=y0, **res.summary())
    if args.out:
        options.write_data(args.out, {"dX": res.dX, "dY": res.dY, "r": res.r,
                                      "theta": res.theta})
    if args.plot:
        fig = plots.plot_diffusion(res, title=f"diffusion: {system}")
        save_figure(fig, args.plot)
        pyplot().close(fig)
    if args.json:
        options.print_json(out)
        return 0
    print(f"{system}: {res.segments} segments of {args.periods} periods "
          f"(t = {res.segment_time:.6g}) from {res.trajectories} trajectory(ies)")
    print(f"  D = {res.D:.6g} +- {res.D_stderr:.2g}  (<r^2> = 4 D t; var(dX)+var(dY) = 4 D t)")
    print(f"  distances vs Rayleigh (scale {res.rayleigh_scale:.4g}): KS p = {res.rayleigh_p:.3g}"
          f" (scale fitted, bootstrap p = {res.rayleigh_p_fitted:.3g})")
    print(f"  azimuths vs uniform on [0, 2 pi): KS p = {res.uniform_p:.3g}")
    print(f"  verdict: {res.verdict[1]}")
    return 0


# ---------------------------------------------------------------------- scattering
def cmd_scattering(args) -> int:
    from sleigh.analysis import scattering

    system = _prepare(args)
    if system.dimension != 2:
        raise SleighError(f"scattering: the scattering map of section 3.3 needs a state of "
                          f"two components (Z1, Z2); {system.law} has {system.dimension}")
    eps = args.eps
    if args.y0 and args.z1:
        raise SleighError("give --y0 Z1,EPS or --z1, not both")
    if args.y0:
        y0 = options.parse_vector(args.y0, system.dimension)
        z1, eps = y0[:1], float(y0[1])
    else:
        z1 = _range(args.z1 or "-3:-0.1:30", "--z1")
    res = _run("scattering", scattering.scattering_map, system, z1, eps=eps, tau0=args.tau0,
               max_periods=args.periods, rtol=args.rtol, **_method(args))
    out = dict(_params_json(system), eps=eps, tau0=args.tau0, max_periods=args.periods,
               points=[{"z1_minus": a, "z1_plus": b, "delta": c, "converged": bool(d),
                        "periods": int(e)}
                       for a, b, c, d, e in zip(res.z1_minus, res.z1_plus, res.delta,
                                                res.converged, res.periods, strict=True)])
    if args.out:
        options.write_data(args.out, res.columns())
    if args.plot:
        plots.plot_scattering(args.plot, system, res)
    if args.json:
        options.print_json(out)
        return 0
    print(f"{system}: scattering map from (Z1^-, {eps:g}) at tau0 = {args.tau0:g}")
    print(f"  {'Z1^-':>12} {'Z1^+':>14} {'Delta Z':>14}  periods")
    for d in out["points"]:
        flag = "" if d["converged"] else "  (not converged)"
        print(f"  {d['z1_minus']:12.6g} {d['z1_plus']:14.8g} {d['delta']:14.6g}  "
              f"{d['periods']}{flag}")
    return 0


# ---------------------------------------------------------------------- figure
def cmd_figure(args) -> int:
    from sleigh.plotting.figures import FIGURES, make_figure

    if args.list:
        for name, (_f, what, params, _s) in FIGURES.items():
            print(f"{name:<6} {what}  ({', '.join(f'{k}={v:g}' for k, v in params.items())})")
        return 0
    if args.name is None:
        raise SleighError("give a figure name (sleigh figure --list shows them)")
    if args.name not in FIGURES:
        raise SleighError(f"figure {args.name!r}: expected one of {', '.join(FIGURES)}")
    if args.plot is None:
        raise SleighError("give --plot FILE.png to write the figure")
    options.check_plot_path(args.plot)
    params = options.parse_params(args.param) or None
    bar = _Bar(args.name)
    try:
        fig = make_figure(args.name, periods=args.periods, points=args.points, params=params,
                          progress=bar)
    finally:
        bar.close()
    save_figure(fig, args.plot)
    pyplot().close(fig)
    _f, what, base, _s = FIGURES[args.name]
    info = {"figure": args.name, "what": what, "parameters": dict(base, **(params or {})),
            "plot": args.plot}
    if args.json:
        options.print_json(info)
    else:
        print(f"{args.name}: {what} -> {args.plot}")
    return 0


# ---------------------------------------------------------------------- parsers
def _method(args) -> dict:
    """The integrator options of an analysis: ``method`` and ``steps_per_period``."""
    return {"method": args.method, "steps_per_period": args.steps_per_period}


def _method_options(p, default: str = "rk8") -> None:
    from sleigh.tangent.sampled import METHODS, STEPS_PER_PERIOD

    p.add_argument("--method", choices=METHODS, default=default,
                   help=f"integrator (default {default}): rk8 takes fixed RK8 steps, compiled "
                        "to C where a compiler is present (else numpy); DOP853, Radau, ... "
                        "and cvodes are adaptive, with --rtol")
    p.add_argument("--steps-per-period", type=_int_option("--steps-per-period"), default=None,
                   help=f"RK8 steps per period for --method rk8 (default {STEPS_PER_PERIOD}: "
                        "per-period map error below 1e-9 at the paper's parameter sets)")


def _common(p, *, periods: int, tolerance: float = 1e-10) -> None:
    options.add_system_args(p, periods=periods)
    p.add_argument("--t0", type=_float_option("--t0"), default=0.0,
                   help="phase (start time) of the map (default 0)")
    options.add_period_option(p)
    p.add_argument("--rtol", type=_float_option("--rtol", positive=True), default=tolerance,
                   help=f"relative tolerance of the integrator (default {tolerance:g}; "
                        "atol = rtol / 100)")


def register(sub) -> None:
    """Add the analysis sub-commands to the ``sleigh`` parser."""
    p = sub.add_parser("poincare", help="stroboscopic map: orbits, periodic points, classes",
                       description="Iterate the stroboscopic map over the excitation period "
                       "from --y0 or a --grid of points; --classify labels each orbit escape / "
                       "periodic / quasi-periodic / chaotic / unresolved; --find-periodic "
                       "runs Newton's method for a periodic point and prints its multipliers "
                       "and exact exponents (exit 1 when it does not converge).")
    _common(p, periods=200, tolerance=1e-9)
    p.add_argument("--grid", help="a grid of initial points, A:B:N per state variable "
                   "(e.g. --grid=-1:1:5,0:0.5:3; use = when it starts with a minus)")
    p.add_argument("--transient", type=_int_option("--transient", zero=True),
                   help="iterates dropped before recording (default 0; 100 with --classify)")
    p.add_argument("--threshold", type=_float_option("--threshold", positive=True),
                   default=1e3, help="an orbit escapes when |y| exceeds this (default 1000)")
    p.add_argument("--classify", action="store_true", help="classify each orbit")
    p.add_argument("--tol", type=_float_option("--tol", positive=True), default=1e-6,
                   help="return tolerance of a periodic orbit (default 1e-6)")
    p.add_argument("--max-period", type=_int_option("--max-period"), default=16,
                   help="longest period looked for (default 16)")
    p.add_argument("--find-periodic", action="store_true",
                   help="Newton's method for a periodic point from each initial point")
    p.add_argument("--k", type=_int_option("--k"), default=1,
                   help="period of the periodic point looked for (default 1)")
    _method_options(p)
    p.set_defaults(func=cmd_poincare)

    p = sub.add_parser("growth", help="unbounded growth: fit |Z1| ~ tau^k with an interval",
                       description="Integrate from --y0, sample once per period and fit "
                       "|Z1| ~ tau^k (log-log least squares, Student-t interval widened to "
                       "cover the exponents of --windows sub-windows) and Z1 ~ r tau on the "
                       "late part of the run (t instead of tau for a dimensional law).")
    _common(p, periods=200)
    p.add_argument("--fit-fraction", type=_float_option("--fit-fraction", positive=True,
                                                        below=1, closed=True), default=0.5,
                   help="fraction of the run (at its end) used in the fit")
    p.add_argument("--confidence", type=_float_option("--confidence", positive=True,
                                                      below=1), default=0.95,
                   help="confidence level of the intervals (default 0.95)")
    p.add_argument("--min-exponent", type=_float_option("--min-exponent"), default=0.1,
                   help="growth counts as acceleration when the interval of k lies above "
                        "this (default 0.1)")
    p.add_argument("--windows", type=_int_option("--windows"), default=4,
                   help="sub-windows of the fit window whose exponents the interval covers "
                        "and that must all agree for 'accelerating' (default 4)")
    p.add_argument("--component", help="state variable to fit (default the first, Z1)")
    _method_options(p)
    p.set_defaults(func=cmd_growth)

    p = sub.add_parser("diffusion", help="diffusion of the contact point on an attractor",
                       description="Cut a long trajectory into segments of --periods periods; "
                       "test the distances against the Rayleigh law and the azimuths against "
                       "the uniform one (Kolmogorov-Smirnov) and estimate D from "
                       "<r^2> = 4 D t with an error bar from groups of segments.")
    options.add_system_args(p, periods=None)
    p.add_argument("--periods", type=_int_option("--periods"), default=20,
                   help="periods per segment, the paper's N (default 20)")
    p.add_argument("--segments", type=_int_option("--segments"), default=200,
                   help="number of segments (default 200)")
    p.add_argument("--transient", type=_int_option("--transient", zero=True), default=50,
                   help="periods dropped first (default 50)")
    p.add_argument("--trajectories", type=_int_option("--trajectories"), default=1,
                   help="trajectories advanced together, sharing the segments (default 1)")
    p.add_argument("--groups", type=_int_option("--groups"), default=20,
                   help="groups of segments for the error bar (default 20)")
    p.add_argument("--seed", type=_int_option("--seed", zero=True), default=0)
    p.add_argument("--t0", type=_float_option("--t0"), default=0.0)
    options.add_period_option(p)
    p.add_argument("--rtol", type=_float_option("--rtol", positive=True), default=1e-9,
                   help="relative tolerance of the integrator (default 1e-9)")
    _method_options(p)
    p.set_defaults(func=cmd_diffusion)

    p = sub.add_parser("scattering", help="scattering map Z1^- -> Z1^+ for alpha = 0",
                       description="Start at (Z1^-, eps) at tau0 and follow the orbit until it "
                       "lands back on Z2 = 0 at Z1^+; print Z1^+ and Delta Z = Z1^+ + Z1^-. "
                       "--y0=Z1,EPS gives one start; --z1=A:B:N several.")
    _common(p, periods=2000)
    p.add_argument("--z1", help="values of Z1^-: A:B:N or a comma-separated list, written "
                   "with = since they start with a minus (default --z1=-3:-0.1:30)")
    p.add_argument("--eps", type=_float_option("--eps", positive=True), default=1e-7,
                   help="initial Z2 (default 1e-7)")
    p.add_argument("--tau0", type=_float_option("--tau0"), default=0.0,
                   help="start time (default 0)")
    _method_options(p, default="DOP853")
    p.set_defaults(func=cmd_scattering)

    p = sub.add_parser("figure", help="redraw one of the paper's figures",
                       description="Draw fig20, fig07, fig25, fig50, fig22, fig55, fig16, Scatt, fig27, "
                       "Scatt02 or fig42 from the caption's parameters and initial conditions.")
    p.add_argument("name", nargs="?", help="figure label (see --list)")
    p.add_argument("--list", action="store_true", help="list the figures")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="override a caption parameter (repeatable)")
    p.add_argument("--periods", type=_int_option("--periods"),
                   help="length of the runs in periods (contact-point figures)")
    p.add_argument("--points", type=_int_option("--points"),
                   help="number of Z1^- values (scattering figures)")
    p.add_argument("--plot", help="write the figure to FILE.png")
    p.add_argument("--json", action="store_true", help="machine-readable summary")
    p.set_defaults(func=cmd_figure)
