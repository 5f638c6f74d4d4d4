"""CLI command ``sleigh optimize gait``: the excitation parameters of the fastest gait
(docs/optimize.md; the API is :func:`sleigh.optimize_gait`).

    sleigh optimize gait reaction_wheel --vary b:0.005:0.05,A:20:45 \\
        -p m_s=1.5 -p I_z=0.00975 -p J_r=0.001 -p Omega=10 -p c_s=0.85 -p c_w=0.5 \\
        --objective mean-speed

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


def parse_limits(items) -> dict:
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep:
            raise SleighError(f"--limit {item!r}: expected NAME=VALUE (v1 or omega)")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise SleighError(f"--limit {name}: expected a number, got {value!r}") from None
    return out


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
                          path=args.path, allow_unphysical=args.allow_unphysical)
    except OptimizationFailed as exc:
        print(f"sleigh optimize gait: {exc}", file=sys.stderr)
        return 1
    if args.out:
        traj = r.trajectory
        cols = {"t": traj["t"], **{f"y{i}": traj["y"][:, i] for i in range(traj["y"].shape[1])},
                "phi": traj["q"][:, 0], "x": traj["q"][:, 1], "y": traj["q"][:, 2]}
        if "v1" in traj:
            cols["v1"] = traj["v1"]
        options.write_data(args.out, cols)
    if args.plot:
        from sleigh.plotting.optimize import gait_figure

        gait_figure(r, args.plot)
    if args.json:
        options.print_json(r.to_dict())
        return 0
    unit = "mean v1 over the limit cycle" if r.objective == "mean-speed" else \
        f"distance in {r.periods} period(s)"
    print(f"{r.law} ({r.form}): optimal gait, {unit}")
    for k, v in r.optimum.items():
        print(f"  {k} = {v:.10g}   d({r.objective})/d{k} = {r.sensitivity[k]:.6g}")
    print(f"  objective {r.value:.10g} (IPOPT: {r.status}, {r.iterations} iterations, "
          f"{r.seconds:.2f} s)")
    print(f"  re-simulated (adaptive DOP853): {r.resimulated:.10g} "
          f"(difference {abs(r.resimulated - r.value):.2g})")
    if r.active:
        print(f"  active: {'; '.join(r.active)}")
    return 0


def register(sub) -> None:
    """Add ``optimize`` (with ``gait``) to the ``sleigh`` parser."""
    p = sub.add_parser("optimize", help="optimal gaits on the generated CasADi model (IPOPT)",
                       description="Optimal periodic excitation by IPOPT on the generated "
                       "CasADi model (docs/optimize.md).")
    osub = p.add_subparsers(dest="what", metavar="{gait}", required=True)
    g = osub.add_parser("gait", help="the parameters of the fastest gait",
                        description="Maximise the mean forward speed over the limit cycle "
                        "(mean-speed, a dissipative law) or the distance travelled in N "
                        "periods (displacement) over the varied parameters. Exit 1 if IPOPT "
                        "does not accept a point.")
    options.add_system_args(g, default_law="reaction_wheel", periods=None)
    g.add_argument("--vary", required=True, metavar="NAME:LO:HI[,...]",
                   help="the varied parameters and their bounds")
    g.add_argument("--objective", choices=("mean-speed", "displacement"), default="mean-speed")
    g.add_argument("--periods", type=options.number_option("--periods", positive=True,
                                                           whole=True), default=1,
                   help="periods of the displacement objective (default 1)")
    g.add_argument("--limit", action="append", metavar="NAME=VALUE",
                   help="a limit on |v1| or |omega| of the platform (repeatable)")
    g.set_defaults(func=cmd_gait)
