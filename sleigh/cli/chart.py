"""CLI command ``sleigh chart``: the Lyapunov and regime chart over two parameters of a law
(docs/architecture.md, "The parameter chart"; the API is :func:`sleigh.chart`).

    sleigh chart transverse --x mu:0.01:0.99:200 --y alpha:0:2:200 -p delta=0.3 -p J=0.25 \\
        --y0 5,0 --periods 1000 --transient 200 --out chart.nc --plot chart.png

Every argument is checked before any work; rerunning the same command resumes from the
store, and with the store complete only redraws the picture.
"""

from __future__ import annotations

import sys
import time

from sleigh.cli import options
from sleigh.core.errors import SleighError

_number = options.number_option
PAPER_Y0 = (5.0, 0.0)  # the chart figure of the paper: Z1 = 5, Z2 = 0, tau = 0
_LOWER_API = "the cells along x and y"  # the end of make_spec's memory refusal


def cmd_chart(args) -> int:
    import numpy as np

    from sleigh.charts import REGIMES, chart, make_spec, parse_axis, scheduler_of
    from sleigh.charts.store import check_out

    options.check_plot_path(args.plot)
    x, y = parse_axis(args.x, "--x"), parse_axis(args.y, "--y")
    fixed = options.parse_params(args.param)
    from sleigh.core import registry

    entry = registry.find(args.law, args.path)
    form = args.form or ("dimensionless" if "dimensionless" in entry.forms else "dimensional")
    if form not in entry.forms:
        raise SleighError(f"--form: law {args.law!r} has no {form} form "
                          f"(it has: {', '.join(entry.forms)})")
    n = len(entry.module(form).STATE)
    y0 = options.parse_vector(args.y0, n)
    if y0 is None:
        if n != 2:
            raise SleighError(f"--y0: give the initial state ({n} numbers) for {args.law}")
        y0 = np.array(PAPER_Y0)
    try:
        spec = make_spec(args.law, x=x, y=y, fixed=fixed, y0=y0, periods=args.periods,
                         transient=args.transient, steps=args.steps, form=form, path=args.path)
    except SleighError as exc:  # the API's "fixed" is the command line's -p
        text = str(exc)
        if text.startswith("fixed: "):
            raise type(exc)("-p: " + text[len("fixed: "):].replace("give ", "give -p ")) from None
        if text.startswith("chart: ") and text.endswith(_LOWER_API):
            raise type(exc)(text[:-len(_LOWER_API)] + "N of --x and --y") from None
        raise
    check_out(args.out)
    scheduler_of(args.scheduler)
    curves, panels = _plot_inputs(args, spec)
    bifurcations = _bifurcations(args, spec)
    t0 = time.perf_counter()
    ds = chart(spec, out=args.out, overwrite=args.overwrite, scheduler=args.scheduler,
               workers=args.workers, threads_per_worker=args.threads_per_worker,
               block_cells=args.block_cells, progress=True,
               announce=lambda text: print(text, file=sys.stderr))
    wall = time.perf_counter() - t0
    if args.plot:
        from sleigh.charts.panels import panel_orbits
        from sleigh.plotting.base import pyplot
        from sleigh.plotting.chart import chart_figure

        cells, letters = panels
        drawn = panel_orbits(ds, cells, letters=letters, path=args.path) if cells else None
        fig = chart_figure(ds, curves=curves, panels=drawn, path=args.plot,
                           law_path=args.path, bifurcations=bifurcations)
        pyplot().close(fig)
    summary = _summary(ds, REGIMES, wall, args)
    if args.json:
        options.print_json(summary)
    else:
        _print(summary)
    return 0


def _plot_inputs(args, spec):
    """The curves and the panel cells, checked before any work (the curves by the
    whitelisting parser of law files)."""
    curves = []
    for text in args.curve or []:
        curves += _asymptotic_curves(spec, args) if text.strip() == "asymptotic" else [text]
    if curves and not args.plot:
        raise SleighError("--curve: draws on the picture; give --plot FILE.png too")
    if args.panels and not args.plot:
        raise SleighError("--panels: draws on the picture; give --plot FILE.png too")
    if curves:
        from sleigh.plotting.chart import parse_curve, plane

        axes = plane(spec.law, spec.x.as_list(), spec.y.as_list(), dict(spec.fixed),
                     form=spec.form, path=args.path)
        for text in curves:
            parse_curve(text, axes)
    from sleigh.charts.panels import parse_cell

    texts = list(args.panels or [])
    letters = [t.partition(":")[0].strip() if ":" in t else "" for t in texts]
    if any(letters) and not all(len(a) == 1 and a.isalpha() and a.islower() for a in letters):
        raise SleighError("--panels: prefix every cell with one letter (d:mu=0.1,alpha=0.95) "
                          "or none")
    panels = [parse_cell(t.partition(":")[2] if ":" in t else t) for t in texts]
    for text, cell in zip(texts, panels, strict=True):
        if set(cell) != {spec.x.name, spec.y.name}:
            raise SleighError(f"--panels {text!r}: expected {spec.x.name}=VALUE,"
                              f"{spec.y.name}=VALUE (the charted parameters)")
    return curves, (panels, "".join(letters) or None)


def _asymptotic_curves(spec, args) -> list[str]:
    """``--curve asymptotic``: the boundary of the region of acceleration from large speed,
    derived for the chart's law and form (derive.asymptotics, docs/asymptotics.md): one
    implicit curve ``P = ROOT`` per root of the averaged coefficient in its parameter, or
    ``CONDITION = 0`` where the region is not intervals of one parameter. Derived here, so
    it imports derive (the CLI's derive commands may)."""
    from pathlib import Path

    import sympy as sp

    import derive
    from derive.asymptotics import NotApplicable, expand
    from sleigh.core import registry

    source = registry.find(spec.law, args.path).data.get("law_file")
    shipped = spec.law in derive.shipped_laws() and not (source and Path(source).is_absolute())
    law = derive.load_law(spec.law if shipped or not source else source)
    model = derive.derive(law)
    form = spec.form or ("dimensionless" if model.dimensionless is not None else "dimensional")
    try:
        a = expand(model, form)
    except NotApplicable as exc:
        raise SleighError(f"--curve asymptotic: the large-speed expansion of {spec.law} "
                          f"({form}) does not apply: {exc}") from None
    reg = a.region
    if reg is None or reg.always:
        raise SleighError(f"--curve asymptotic: {spec.law} ({form}) has no boundary of "
                          f"acceleration from large speed ("
                          f"{reg.text() if reg else 'no averaged term'})")
    if reg.parameter is not None:
        return [f"{reg.parameter} = {sp.sstr(r)}" for r in reg.boundary]
    return [f"{sp.sstr(reg.condition)} = 0"]


def _bifurcations(args, spec) -> list:
    """The curves of ``--bifurcations FILE`` (a result of ``sleigh continue --out``), read
    and checked against the chart's law, axes and fixed parameters before any work."""
    if not args.bifurcations:
        return []
    if not args.plot:
        raise SleighError("--bifurcations: draws on the picture; give --plot FILE.png too")
    from sleigh.analysis.continuation import curves_on, read_result

    out = []
    for path in args.bifurcations:
        try:
            out += curves_on(read_result(path), spec.law, spec.form, spec.x.name, spec.y.name,
                             dict(spec.fixed))
        except SleighError as exc:
            raise type(exc)(f"--bifurcations {exc}") from None
    return out


def _summary(ds, regimes, wall, args) -> dict:
    import numpy as np

    codes = ds.regime.values.reshape(-1)
    counts = {name: int(np.sum(codes == i)) for i, name in enumerate(regimes)}
    lam = ds.lambda1.values
    phys = ds.physical.values
    return {"law": ds.attrs["law"], "form": ds.attrs["form"],
            "x": [ds.attrs["x"], float(ds[ds.attrs["x"]].min()), float(ds[ds.attrs["x"]].max()),
                  int(ds.sizes[ds.attrs["x"]])],
            "y": [ds.attrs["y"], float(ds[ds.attrs["y"]].min()), float(ds[ds.attrs["y"]].max()),
                  int(ds.sizes[ds.attrs["y"]])],
            "fixed": ds.attrs["fixed"], "y0": [float(v) for v in np.ravel(ds.attrs["y0"])],
            "periods": int(ds.attrs["periods"]), "transient": int(ds.attrs["transient"]),
            "cells": int(codes.size), "physical_cells": int(phys.sum()), "regimes": counts,
            "not_converged": int(np.sum(~ds.converged.values.reshape(-1).astype(bool)
                                        & (codes != regimes.index("failed")))),
            "lambda1_min": float(np.nanmin(lam)) if np.isfinite(lam).any() else None,
            "lambda1_max": float(np.nanmax(lam)) if np.isfinite(lam).any() else None,
            "out": args.out, "plot": args.plot, "wall_s": round(wall, 3)}


def _print(s: dict) -> None:
    x, y = s["x"], s["y"]
    print(f"chart of {s['law']} ({s['form']}): {x[0]} {x[1]:g}..{x[2]:g} ({x[3]}) x "
          f"{y[0]} {y[1]:g}..{y[2]:g} ({y[3]}), fixed {s['fixed']}, y0 {s['y0']}")
    print(f"  {s['cells']} cells ({s['physical_cells']} inside the physical region), "
          f"{s['periods']} periods after {s['transient']}, {s['wall_s']:.1f} s")
    print("  regimes: " + ", ".join(f"{k} {v}" for k, v in s["regimes"].items() if v))
    if s["lambda1_min"] is not None:
        print(f"  lambda1 from {s['lambda1_min']:.3g} to {s['lambda1_max']:.3g}")
    if s["not_converged"]:
        print(f"  {s['not_converged']} cells not converged: their block estimates drift "
              "(see each cell's reason; run longer)")
    for key, what in (("out", "store"), ("plot", "picture")):
        if s[key]:
            print(f"  {what}: {s[key]}")


def register(sub) -> None:
    """Add ``chart`` to the ``sleigh`` parser."""
    p = sub.add_parser("chart", help="Lyapunov exponent and regime chart over two parameters "
                                     "(on dask, resumable)")
    p.add_argument("law", help="law name")
    p.add_argument("--x", required=True, metavar="NAME:LO:HI:N",
                   help="the parameter along the horizontal axis, e.g. mu:0.01:0.99:200")
    p.add_argument("--y", required=True, metavar="NAME:LO:HI:N",
                   help="the parameter along the vertical axis, e.g. alpha:0:2:200")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed parameter (repeatable)")
    p.add_argument("--form", choices=("dimensional", "dimensionless"))
    p.add_argument("--path", action="append", help="extra folder written by sleigh generate --out")
    p.add_argument("--y0", help="initial state of every cell, comma-separated "
                               "(default 5,0: the paper's chart)")
    p.add_argument("--periods", type=_number("--periods", positive=True, whole=True),
                   default=1000, help="measured periods per cell (default 1000)")
    p.add_argument("--transient", type=_number("--transient", positive=True, whole=True,
                                               zero=True), default=200,
                   help="periods discarded first (default 200)")
    p.add_argument("--steps", type=_number("--steps", positive=True, whole=True), default=48,
                   help="RK8 steps per period (default 48)")
    p.add_argument("--out", metavar="FILE", help="the store: FILE.nc (NetCDF) or FILE.zarr; "
                   "blocks are written as they finish and a rerun resumes")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a store made with other arguments")
    p.add_argument("--plot", metavar="FILE", help="the picture: lambda1 map and regimes, FILE.png")
    p.add_argument("--curve", action="append", metavar="EXPR",
                   help="a derived curve on the picture: y as an expression of x and the "
                        "fixed parameters, e.g. '(J + mu*(1 - mu))/delta', or 'LHS = RHS'; "
                        "'asymptotic' draws the derived boundary of acceleration from large "
                        "speed (sleigh asymptotics) (repeatable)")
    p.add_argument("--bifurcations", action="append", metavar="FILE",
                   help="draw the curves and special points of a continuation (sleigh "
                        "continue ... --out FILE.json|FILE.nc) over the maps (repeatable)")
    p.add_argument("--panels", action="append", metavar="[L:]X=V,Y=V",
                   help="a cell whose period-map iterations are drawn in a panel, e.g. "
                        "mu=0.64,alpha=0.5, lettered in order or by its prefix "
                        "(d:mu=0.1,alpha=0.95) (repeatable)")
    p.add_argument("--scheduler", help="local (an embedded LocalCluster, default), serial, "
                   "tcp://HOST:PORT (HOST a name, IPv4 or [IPv6]; PORT 1..65535), or dask "
                   "(the address in $DASK_SCHEDULER_ADDRESS, used only when so named); "
                   "the run says which on stderr")
    p.add_argument("--workers", type=_number("--workers", positive=True, whole=True),
                   help="workers of the local cluster (default: one per core)")
    p.add_argument("--threads-per-worker", type=_number("--threads-per-worker", positive=True,
                                                        whole=True),
                   help="threads per worker (default 1; serial: all cores)")
    p.add_argument("--block-cells", type=_number("--block-cells", positive=True, whole=True),
                   help="cells per task (default: about 4 tasks per worker, at most 1024)")
    p.add_argument("--json", action="store_true", help="machine-readable summary on stdout")
    p.set_defaults(func=cmd_chart)
