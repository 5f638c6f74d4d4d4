"""CLI commands ``sleigh optimize gait`` (the excitation parameters of the fastest gait,
:func:`sleigh.optimize_gait`) and ``sleigh optimize steer`` (a least-effort manoeuvre of
piecewise gaits to a target pose, :func:`sleigh.optimize_steer`); docs/optimize.md.

    sleigh optimize gait reaction_wheel --vary b:0.005:0.05,A:20:45 \\
        -p m_s=1.5 -p I_z=0.00975 -p J_r=0.001 -p Omega=10 -p c_s=0.85 -p c_w=0.5 \\
        --objective mean-speed
    sleigh optimize steer slider --vary h:-0.3:0.3,b:-0.3:0.3 -p ... \\
        --from v1=1,omega=0.5 --to 4,2.7,0.97 --end omega=0 --periods 6

Bad input: one line, exit 2. An optimisation IPOPT does not accept: one line, exit 1.
"""

from __future__ import annotations

import math
import sys

from sleigh.cli import options
from sleigh.core.errors import SleighError


def parse_vary(text: str) -> dict:
    """``NAME:LO:HI[,NAME:LO:HI...]`` as ``{name: (lo, hi)}``."""
    out = {}
    for item in text.split(","):
        parts = item.strip().split(":")
        if len(parts) != 3 or not parts[0]:
            raise SleighError(f"--vary {item!r}: expected NAME:LO:HI, e.g. Omega:10:40")
        name = parts[0].strip()
        try:
            lo, hi = float(parts[1]), float(parts[2])
        except ValueError:
            raise SleighError(f"--vary {name}: expected numbers LO:HI, got "
                              f"{parts[1]!r}:{parts[2]!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise SleighError(f"--vary {name}: expected finite LO < HI, got {lo:g}:{hi:g}")
        if name in out:
            raise SleighError(f"--vary {name}: given twice")
        out[name] = (lo, hi)
    return out


def parse_assignments(items, option: str, hint: str) -> dict:
    """``NAME=VALUE`` items, repeatable or comma-separated, as ``{name: float}``
    (:func:`sleigh.cli.options.parse_params` on the comma-separated pieces)."""
    pieces = [item for chunk in items or [] for item in chunk.split(",")]
    return options.parse_params(pieces, option, hint)


def parse_limits(items) -> dict:
    return parse_assignments(items, "--limit", "e.g. wheel.torque=45, v1=2")


def parse_pose(text: str) -> tuple:
    """``X,Y,PHI`` with ``*`` for a component left free."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 3:
        raise SleighError(f"--to {text!r}: expected X,Y,PHI (a * leaves one free)")
    out = []
    for name, p in zip(("x", "y", "phi"), parts, strict=True):
        if p == "*":
            out.append(None)
            continue
        try:
            v = float(p)
        except ValueError:
            raise SleighError(f"--to {name}: expected a number or *, got {p!r}") from None
        if not math.isfinite(v):
            raise SleighError(f"--to {name}: expected a finite number, got {p!r}")
        out.append(v)
    return tuple(out)


def parse_start(text):
    """``--from``: the reduced state as numbers (``1.5,0``) or the platform velocities
    (``v1=1,omega=0.5``); ``(y0, velocities)``."""
    import numpy as np

    if text is None:
        return None, None
    if "=" in text:
        return None, parse_assignments([text], "--from", "v1=..., omega=...")
    try:
        return np.array([float(v) for v in text.split(",")]), None
    except ValueError:
        raise SleighError(f"--from {text!r}: expected the state as numbers or "
                          "v1=...,omega=...") from None


def write_outputs(args, r, figure: str) -> bool:
    """``--out`` (the re-simulated run as columns t, y0, y1, ..., phi, x, y and v1 where the
    result has it), ``--plot`` (``sleigh.plotting.optimize.<figure>``) and ``--json``;
    True when the JSON was printed (the summary is not)."""
    if args.out:
        traj = r.trajectory
        cols = {"t": traj["t"], **{f"y{i}": traj["y"][:, i] for i in range(traj["y"].shape[1])},
                "phi": traj["q"][:, 0], "x": traj["q"][:, 1], "y": traj["q"][:, 2]}
        if "v1" in traj:
            cols["v1"] = traj["v1"]
        options.write_data(args.out, cols)
    if args.plot:
        from sleigh.plotting import optimize as pictures

        getattr(pictures, figure)(r, args.plot)
    if args.json:
        options.print_json(r.to_dict())
    return bool(args.json)


def cmd_gait(args) -> int:
    import numpy as np

    from sleigh.optimize import OptimizationFailed, optimize_gait

    options.check_out_path(args.out)
    options.check_plot_path(args.plot)
    vary = parse_vary(args.vary)
    fixed = options.parse_params(args.param)
    limits = parse_limits(args.limit)
    y0 = None
    if args.y0 is not None:
        try:
            y0 = np.array([float(v) for v in args.y0.split(",")])
        except ValueError:
            raise SleighError(f"--y0 {args.y0!r}: expected comma-separated numbers") from None
    try:
        r = optimize_gait(args.law, vary=vary, fixed=fixed, objective=args.objective,
                          periods=args.periods, y0=y0, limits=limits, form=args.form,
                          path=args.path, starts=args.starts, seed=args.seed,
                          allow_unphysical=args.allow_unphysical)
    except OptimizationFailed as exc:
        print(f"sleigh optimize gait: {exc}", file=sys.stderr)
        return 1
    if write_outputs(args, r, "gait_figure"):
        return 0
    unit = "mean v1 over the limit cycle" if r.objective == "mean-speed" else \
        f"distance in {r.periods} period(s)"
    what = "optimal gait" if r.optimal else "best gait found, not shown optimal"
    print(f"{r.law} ({r.form}): {what}, {unit}")
    for k, v in r.optimum.items():
        print(f"  {k} = {v:.10g}   d({r.objective})/d{k} = {r.sensitivity[k]:.6g}")
    best = " in the best start" if len(r.values) > 1 else ""
    print(f"  objective {r.value:.10g} (IPOPT: {r.status}, {r.iterations} iterations{best}, "
          f"{r.seconds:.2f} s)")
    print(f"  {r.optimality}")
    print(f"  re-simulated (adaptive DOP853): {r.resimulated:.10g} "
          f"(difference {abs(r.resimulated - r.value):.2g})")
    if r.multipliers:
        print(f"  the cycle's |multipliers|: {', '.join(f'{m:.4g}' for m in r.multipliers)}")
    if len(r.values) > 1:
        done = sorted((v for v in r.values if v is not None), reverse=True)
        print(f"  {len(r.values)} starts, {len(done)} solved ({r.total_iterations} iterations); "
              f"their objectives {', '.join(f'{v:.6g}' for v in done)}")
    if r.active:
        print(f"  active: {'; '.join(r.active)}")
    return 0


def cmd_steer(args) -> int:
    from sleigh.optimize import OptimizationFailed, optimize_steer

    options.check_out_path(args.out)
    options.check_plot_path(args.plot)
    vary = parse_vary(args.vary)
    fixed = options.parse_params(args.param)
    y0, start = parse_start(args.start)
    to = parse_pose(args.to)
    end = parse_assignments(args.end, "--end", "v1, omega or curvature")
    try:
        r = optimize_steer(args.law, vary=vary, to=to, periods=args.periods, fixed=fixed,
                           y0=y0, start=start, end=end, limits=parse_limits(args.limit),
                           form=args.form, path=args.path, starts=args.starts, seed=args.seed,
                           allow_unphysical=args.allow_unphysical)
    except OptimizationFailed as exc:
        print(f"sleigh optimize steer: {exc}", file=sys.stderr)
        return 1
    if write_outputs(args, r, "steer_figure"):
        return 0
    target = ", ".join("*" if v is None else f"{v:g}" for v in r.target)
    print(f"{r.law} ({r.form}): least-effort manoeuvre in {r.periods} period(s) to "
          f"(x, y, phi) = ({target})" + (f", end {', '.join(f'{k} = {v:g}' for k, v in r.end.items())}"
                                         if r.end else ""))
    names = list(r.vary)
    print("  period  " + "  ".join(f"{n:>12}" for n in names))
    for k, w in enumerate(r.schedule):
        print(f"  {k + 1:>6}  " + "  ".join(f"{w[n]:12.6g}" for n in names))
    best = " in the best start" if len(r.efforts) > 1 else ""
    print(f"  effort {r.effort:.10g} (IPOPT: {r.status}, {r.iterations} iterations{best}, "
          f"{r.seconds:.2f} s)")
    x, y, ph = r.reached
    print(f"  re-simulated (adaptive DOP853): (x, y, phi) = ({x:.9g}, {y:.9g}, {ph:.9g}), "
          f"miss {r.miss:.2g}; effort {r.resimulated_effort:.10g}; end v1 = "
          f"{r.end_velocities['v1']:.6g}, omega = {r.end_velocities['omega']:.3g}")
    if len(r.efforts) > 1:
        done = sorted(e for e in r.efforts if e is not None)
        print(f"  {len(r.efforts)} starts, {len(done)} solved ({r.total_iterations} iterations); "
              f"their efforts {', '.join(f'{e:.6g}' for e in done)}")
    if r.active:
        print(f"  active: {'; '.join(r.active)}")
    return 0


def register(sub) -> None:
    """Add ``optimize`` (with ``gait`` and ``steer``) to the ``sleigh`` parser."""
    from sleigh.optimize.gait import STARTS  # numpy only; casadi is imported on use

    p = sub.add_parser("optimize", help="optimal gaits and manoeuvres on the generated CasADi "
                       "model (IPOPT)",
                       description="Optimal periodic excitation, and least-effort manoeuvres "
                       "of piecewise gaits, by IPOPT on the generated CasADi model "
                       "(docs/optimize.md).")
    osub = p.add_subparsers(dest="what", metavar="{gait,steer}", required=True)
    g = osub.add_parser("gait", help="the parameters of the fastest gait",
                        description="Maximise the mean forward speed over the limit cycle "
                        "(mean-speed: a dissipative law, or one whose speed settles on a "
                        "stable cycle) or the distance travelled in N periods (displacement) "
                        "over the varied parameters, from several starts; the best point is "
                        "checked to second order and reported with what it is (optimal, "
                        "on the bounds, a saddle, a stationary point). Exit 1 if IPOPT "
                        "accepts no point.")
    options.add_system_args(g, default_law="reaction_wheel", periods=None)
    g.add_argument("--vary", required=True, metavar="NAME:LO:HI[,...]",
                   help="the varied parameters and their bounds")
    g.add_argument("--objective", choices=("mean-speed", "displacement"), default="mean-speed")
    g.add_argument("--periods", type=options.number_option("--periods", positive=True,
                                                           whole=True), default=1,
                   help="periods of the displacement objective (default 1)")
    g.add_argument("--limit", action="append", metavar="NAME=VALUE",
                   help="a limit on |v1|, |omega| or an actuator (wheel.torque, p1.speed, "
                   "p1.acceleration, NAME.angle, NAME.rate; repeatable)")
    g.add_argument("--starts", type=options.number_option("--starts", positive=True,
                                                          whole=True), default=STARTS,
                   help="solve from this many initial points (the middle of the bounds, then "
                   f"random ones) and keep the best (default {STARTS})")
    g.add_argument("--seed", type=options.number_option("--seed", positive=True, whole=True,
                                                        zero=True),
                   default=0, help="seed of the random initial points (default 0)")
    g.set_defaults(func=cmd_gait)
    st = osub.add_parser("steer", help="a least-effort manoeuvre of piecewise gaits",
                         description="One set of the varied parameters per excitation "
                         "period, bringing the sleigh from --from (default rest) with the "
                         "pose (0, 0, 0) to the pose --to in --periods periods with the least "
                         "actuator effort (integral of m|rho''|^2 + J angle''^2). Exit 1 if "
                         "IPOPT does not accept a point.")
    options.add_system_args(st, default_law="slider", y0=False, periods=None)
    st.add_argument("--vary", required=True, metavar="NAME:LO:HI[,...]",
                    help="the parameters set per period and their bounds")
    st.add_argument("--to", required=True, metavar="X,Y,PHI",
                    help="the target pose of the contact point and the heading (* leaves a "
                    "component free)")
    st.add_argument("--from", dest="start", metavar="STATE",
                    help="the start: the reduced state (comma-separated) or the platform's "
                    "velocities v1=...,omega=... (default rest)")
    st.add_argument("--end", action="append", metavar="NAME=VALUE",
                    help="final platform velocities: v1, omega or curvature (omega/v1); "
                    "e.g. omega=0 for a straight line")
    st.add_argument("--periods", required=True,
                    type=options.number_option("--periods", positive=True, whole=True),
                    help="the number K of periods of the manoeuvre")
    st.add_argument("--limit", action="append", metavar="NAME=VALUE",
                    help="a limit on |v1|, |omega| or an actuator (repeatable)")
    st.add_argument("--starts", type=options.number_option("--starts", positive=True,
                                                           whole=True), default=1,
                    help="solve from this many initial gaits (the middle of the bounds, then "
                    "random ones) and keep the least effort (default 1)")
    st.add_argument("--seed", type=options.number_option("--seed", positive=True, whole=True,
                                                         zero=True),
                    default=0, help="seed of the random initial gaits (default 0)")
    st.set_defaults(func=cmd_steer)
