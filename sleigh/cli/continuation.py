"""``sleigh continue``: continuation of a periodic point of the period map in one
parameter, its stability and bifurcations, and (``--second``) the curves of its fold, flip
and Neimark–Sacker points in two parameters (docs/continuation.md). Thin over
:func:`sleigh.analysis.continuation.continuation`."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from sleigh.cli import options
from sleigh.core.errors import SleighError


def _span(text: str, option: str) -> tuple[str, float, float]:
    """``NAME:LO:HI`` with finite LO < HI."""
    parts = text.split(":")
    if len(parts) != 3 or not parts[0].strip():
        raise SleighError(f"{option} {text!r}: expected NAME:LO:HI, e.g. alpha:0.5:1.5")
    name = parts[0].strip()
    try:
        lo, hi = float(parts[1]), float(parts[2])
    except ValueError:
        raise SleighError(f"{option} {text!r}: expected NAME:LO:HI with numbers LO and HI") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise SleighError(f"{option} {text!r}: expected finite numbers with LO < HI")
    return name, lo, hi


def _check_out(path: str | None) -> None:
    if path is None:
        return
    if Path(path).suffix.lower() not in (".json", ".nc"):
        raise SleighError(f"--out {path}: expected a file name ending in .json or .nc")
    options.check_writable("--out", path)


def _write(path: str, result, curves) -> None:
    from sleigh.core import files

    data = result.as_dict()
    data["curves"] = [_curve_dict(c) for c in curves]
    if Path(path).suffix.lower() == ".json":
        files.write_text(path, json.dumps(options.to_jsonable(data), indent=1) + "\n")
        return
    import xarray as xr

    ds = xr.Dataset(attrs={"law": result.law, "form": result.form,
                           "parameter": result.parameter,
                           "result": json.dumps(options.to_jsonable(data))})
    for j, b in enumerate(result.branches):
        dim = f"point{j}"
        ds[f"branch{j}_{result.parameter}"] = (dim, b.values)
        for i, name in enumerate(result.state):
            ds[f"branch{j}_{name}"] = (dim, b.points[:, i])
        ds[f"branch{j}_multiplier_abs"] = ((dim, "multiplier"), np.abs(b.multipliers))
        ds[f"branch{j}_stable"] = (dim, np.array([s == "stable" for s in b.stability]))
        ds[f"branch{j}_{result.parameter}"].attrs["iterate"] = b.iterate
    files.write_with(Path(path).expanduser(), lambda tmp: ds.to_netcdf(tmp, engine="netcdf4"))


def _curve_dict(c) -> dict:
    return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v) for k, v in c.items()}


def cmd_continue(args) -> int:
    from sleigh.analysis import continuation as cont
    from sleigh.core.system import load

    name, lo, hi = _span(args.param_span, "--param")
    second = _span(args.second, "--second") if args.second else None
    options.check_plot_path(args.plot)
    _check_out(args.out)
    values = options.parse_params(args.param)
    start = values.setdefault(name, lo)
    if second and second[0] not in values:
        raise SleighError(f"--second {second[0]}: give its value with -p {second[0]}=VALUE")
    system = load(args.law, form=args.form, path=args.path,
                  allow_unphysical=args.allow_unphysical, **values)
    point = options.parse_vector(args.point, system.dimension, "--point")
    y0 = options.parse_vector(args.y0, system.dimension, "--y0")
    res = cont.continuation(system, name, (lo, hi), start=start, point=point, y0=y0,
                            transient=args.transient, iterate=args.iterate,
                            direction=args.direction, max_steps=args.max_steps,
                            switch=args.switch, steps=args.steps, detect=not args.no_detect,
                            threshold=args.threshold)
    curves = []
    if second:
        sname, slo, shi = second
        for s in res.branches[0].special:
            kind = {"LP": "fold", "PD": "flip", "NS": "ns"}.get(s.label)
            if kind is None:
                continue
            try:
                curves.append(cont.continue_bifurcation(
                    system, kind, name, (lo, hi), sname, (slo, shi), point=s,
                    iterate=res.branches[0].iterate, max_steps=args.max_steps,
                    steps=args.steps))
            except SleighError as exc:
                s.note += f"; its curve in ({name}, {sname}) was not followed: {exc}"
    if args.out:
        _write(args.out, res, curves)
    if args.plot:
        from sleigh.plotting.continuation import plot_continuation

        comp = 0
        if args.component:
            if args.component not in system.state:
                raise SleighError(f"--component {args.component}: expected one of "
                                  f"{', '.join(system.state)}")
            comp = system.state.index(args.component)
        plot_continuation(args.plot, res, component=comp, curves=curves)
    if args.json:
        data = res.as_dict()
        data["curves"] = [_curve_dict(c) for c in curves]
        options.print_json(data)
        return 0
    print(res.summary())
    for c in curves:
        v = np.asarray(c["values"])
        print(f"{c['kind']} curve in ({c['first']}, {c['second']}): {len(v)} points, "
              f"{c['first']} {v[:, 0].min():.6g}..{v[:, 0].max():.6g}, "
              f"{c['second']} {v[:, 1].min():.6g}..{v[:, 1].max():.6g}; stopped: {c['stop']}")
    return 0


def register(sub) -> None:
    """Add ``continue`` to the ``sleigh`` parser."""
    num = options.number_option
    p = sub.add_parser("continue", help="continuation of periodic points and their "
                                        "bifurcations in a parameter",
                       description="Follow a periodic point of the period map (of period "
                       "--iterate) as --param changes, by pseudo-arclength continuation "
                       "with the exact derivatives of the map; print its stability and its "
                       "fold (LP), branch (BP), flip (PD) and Neimark-Sacker (NS) points "
                       "with their normal-form coefficients, and where it escapes to "
                       "infinity. --second traces the fold, flip and Neimark-Sacker points "
                       "in two parameters.")
    p.add_argument("law", help="law name")
    p.add_argument("--param", dest="param_span", required=True, metavar="NAME:LO:HI",
                   help="the continued parameter and its bounds; it starts at -p NAME=V, "
                        "else at LO")
    p.add_argument("-p", action="append", default=[], dest="param", metavar="NAME=VALUE",
                   help="a parameter value (repeatable)")
    p.add_argument("--form", choices=("dimensional", "dimensionless"))
    p.add_argument("--path", action="append", help="extra folder written by sleigh generate --out")
    p.add_argument("--allow-unphysical", action="store_true",
                   help="accept parameters outside the physical region (the branch stops "
                        "at its boundary otherwise)")
    p.add_argument("--point", metavar="Z1,Z2", help="a guess of the periodic point for "
                   "Newton's method")
    p.add_argument("--y0", metavar="Z", help="without --point: iterate the map --transient "
                   "times from this state first (default 1,0)")
    p.add_argument("--transient", type=num("--transient", positive=True, whole=True, zero=True),
                   default=200, help="iterates from --y0 before Newton (default 200)")
    p.add_argument("--iterate", type=num("--iterate", positive=True, whole=True), default=1,
                   help="the period k of the periodic point: a fixed point of P^k (default 1)")
    p.add_argument("--direction", choices=("both", "up", "down"), default="both",
                   help="continue both ways from the start (default), or up or down")
    p.add_argument("--max-steps", type=num("--max-steps", positive=True, whole=True),
                   default=200, help="continuation steps each way (default 200)")
    p.add_argument("--switch", type=num("--switch", positive=True, whole=True, zero=True),
                   default=0, help="flips to follow onto the doubled branch (a cascade; "
                   "default 0)")
    p.add_argument("--steps", type=num("--steps", positive=True, whole=True), default=None,
                   help="RK8 steps per period of the map (default 96)")
    p.add_argument("--threshold", type=num("--threshold", positive=True), default=None,
                   help="an escape when |y| exceeds this (default 50 max(1, |y| at the start))")
    p.add_argument("--no-detect", action="store_true", help="no bifurcation detection")
    p.add_argument("--second", metavar="NAME:LO:HI", help="trace the fold, flip and "
                   "Neimark-Sacker points found in two parameters (give -p NAME=V)")
    p.add_argument("--component", help="the state variable on the diagram's vertical axis "
                   "(default the first)")
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--out", metavar="FILE", help="write the branches to FILE.json or FILE.nc")
    p.add_argument("--plot", metavar="FILE", help="the bifurcation diagram, FILE.png")
    p.set_defaults(func=cmd_continue)
