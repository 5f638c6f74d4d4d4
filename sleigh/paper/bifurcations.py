"""The reproduction's item ``continuation``: the paper's statements on the periodic points
of the period map, checked by continuation (docs/continuation.md, docs/reproduce.md).

Three parts, each against direct simulation:

* fig55's fixed point continued in alpha both ways: where it is born and where it goes to
  infinity, against the paper's region ``J/delta < alpha < (J + mu(1 - mu))/delta``, with
  the orbit from the branch's last point followed on both sides of the escape value and of
  the paper's threshold;
* the periodic band of chart (e): its lower edge (the fold curve, by two-parameter
  continuation) and its upper edge (the escape value, by one-parameter continuation at each
  mu of the grid), against the regimes of ``sleigh chart`` on the same grid;
* a periodic window inside the chaotic region of chart (b) (mu = 0.64): found by
  classifying orbits over alpha, its period-doubling cascade followed by branch switching,
  and the ratios of successive flip parameters against Feigenbaum's constant.
"""

from __future__ import annotations

import numpy as np

from sleigh.core.errors import SleighError

FIG55 = {"alpha": 0.95, "delta": 0.3, "mu": 0.1, "J": 0.25}
FIG55_POINT = (0.768, 0.0377)  # near fig55's stable point (its Newton guess)
WINDOW_MU = 0.64  # chart (b)'s mu: the chaotic region the window is looked for in
FEIGENBAUM = 4.669201609
#: RK8 steps per period of the simulations either side of the escape: four times the map's
#: 96, so that they do not share the continuation's discretisation
SIDE_STEPS = 384


def _load(**params):
    from sleigh.core.system import load

    return load("transverse", allow_unphysical=True, **params)


def _paper_threshold(mu, J=0.25, delta=0.3):
    return (J + mu * (1 - mu)) / delta


# ---------------------------------------------------------------------- fig55's branch
def fig55_branch(settings) -> dict:
    """fig55's point continued in alpha, its birth and escape, and the orbits on either
    side of the escape value and of the paper's threshold."""
    from sleigh.analysis.continuation import continuation
    from sleigh.analysis.poincare import stroboscopic_map

    s = _load(**FIG55)
    res = continuation(s, "alpha", (0.5, 2.0), point=FIG55_POINT,
                       max_steps=settings["max_steps"])
    main = res.branches[0]
    folds = [p for p in main.special if p.label == "LP"]
    escapes = [p for p in main.special if p.label == "escape"]
    if not folds or not escapes:
        raise SleighError("continuation: fig55's branch has no fold or no escape in "
                          f"alpha in [0.5, 2] ({main.stop})")
    born, esc = folds[0], escapes[0]
    paper = _paper_threshold(FIG55["mu"])
    y = main.points[-1]  # the branch's last point, |y| ~ 50
    periods = settings["escape_periods"]
    sides = []
    for what, value in (("escape", esc.value), ("paper", paper)):
        for sign in (-1, 1):
            a = value + sign * settings["side"]
            orb = stroboscopic_map(s.with_parameters(alpha=a), y, periods=periods,
                                   steps_per_period=SIDE_STEPS)
            z = np.asarray(orb.points)[:, 0]
            late = z[periods // 2:]
            finite = bool(np.all(np.isfinite(late)))
            grows = finite and bool(np.all(np.diff(late) > 0)) or bool(orb.escaped)
            falls = finite and bool(np.all(np.diff(late) < 0))
            sides.append({"near": what, "alpha": a, "start": float(z[0]),
                          "end": float(z[-1]) if np.isfinite(z[-1]) else float("inf"),
                          "grows": grows, "falls": falls})
    return {"result": res, "branch": main, "born": born, "escape": esc, "paper": paper,
            "sides": sides}


# ---------------------------------------------------------------------- chart (e)'s band
def band(settings, fold_point) -> dict:
    """The band in (mu, alpha) where fig55's stable point exists: the fold curve from its
    fold ``fold_point`` (a SpecialPoint of fig55's branch), the escape value at each mu of
    the grid, and the chart's regimes there."""
    from sleigh.analysis.continuation import continuation, continue_bifurcation
    from sleigh.charts import REGIMES, chart

    s = _load(**FIG55)
    mu_lo, mu_hi = settings["mu_range"]
    al_lo, al_hi = settings["alpha_range"]
    fold = continue_bifurcation(s, "fold", "alpha", (0.5, 2.0), "mu", (0.5 * mu_lo, mu_hi + 0.05),
                                point=fold_point, max_steps=settings["max_steps"])
    fv = np.asarray(fold["values"])
    order = np.argsort(fv[:, 1])
    fold_mu, fold_alpha = fv[order, 1], fv[order, 0]
    ds = chart("transverse", x=("mu", mu_lo, mu_hi, settings["mu_cells"]),
               y=("alpha", al_lo, al_hi, settings["alpha_cells"]),
               fixed={"delta": FIG55["delta"], "J": FIG55["J"]}, y0=(5.0, 0.0),
               periods=settings["periods"], transient=settings["transient"],
               scheduler=settings["scheduler"])
    mus, als = ds.mu.values, ds.alpha.values
    lower = np.interp(mus, fold_mu, fold_alpha, left=np.nan, right=np.nan)
    upper = np.full(len(mus), np.nan)
    stops = []
    for i, mu in enumerate(mus):
        if not np.isfinite(lower[i]):
            stops.append(f"mu = {mu:.4g}: outside the fold curve")
            continue
        start = lower[i] + settings["above_fold"]
        try:
            r = continuation(_load(**dict(FIG55, mu=float(mu), alpha=start)), "alpha",
                             (start, 2.5), y0=(2.0, 0.0), transient=settings["band_transient"],
                             direction="up", max_steps=settings["max_steps"])
        except SleighError as exc:
            stops.append(f"mu = {mu:.4g}: {exc}")
            continue
        esc = [p for p in r.special if p.label == "escape"]
        b = r.branches[0]
        if esc and b.points[0, 0] > 0 and b.stability[0] == "stable":
            upper[i] = esc[0].value
        else:
            stops.append(f"mu = {mu:.4g}: the branch from alpha = {start:.4g} stopped "
                         f"without an escape ({b.stop})")
    drift = _slow_approach(settings["drift_periods"])
    code = np.asarray(ds["regime"])
    phys = np.asarray(ds["physical"], dtype=bool)
    per = np.asarray(ds["period"])
    known = np.isfinite(lower) & np.isfinite(upper)
    MU, AL = np.meshgrid(mus, als, indexing="ij")
    inside = (AL > lower[:, None]) & (AL < upper[:, None])
    cells = phys & known[:, None]
    fixed = (code == REGIMES.index("periodic")) & (per == 1)
    return {"fold": fold, "fold_mu": fold_mu, "fold_alpha": fold_alpha, "mu": mus,
            "alpha": als, "lower": lower, "upper": upper, "stops": stops, "chart": ds,
            "inside": inside, "cells": cells, "fixed": fixed,
            "correct": float(np.sum((fixed == inside) & cells) / max(1, np.sum(cells))),
            "precision": (float(np.sum(fixed & inside & cells) / np.sum(fixed & cells))
                          if np.any(fixed & cells) else float("nan")),
            "recall": float(np.sum(fixed & inside & cells) / max(1, np.sum(inside & cells))),
            "drift": drift, "n_cells": int(np.sum(cells)), "n_fixed": int(np.sum(fixed & cells)),
            "n_inside": int(np.sum(inside & cells))}


def _slow_approach(periods: int) -> dict:
    """How slowly the chart's orbit from Z = (5, 0) reaches fig55's stable point: its
    distance from the point at the start and after ``periods`` periods."""
    from sleigh.analysis.poincare import find_periodic_point, stroboscopic_map

    s = _load(**FIG55)
    fp = find_periodic_point(s, FIG55_POINT)
    orb = np.asarray(stroboscopic_map(s, [5.0, 0.0], periods=periods).points)
    d = np.hypot(*(orb[:, :2] - fp.point[:2]).T)
    return {"periods": periods, "start": float(d[0]), "end": float(d[-1]),
            "multiplier": float(np.max(np.abs(fp.multipliers)))}


# ---------------------------------------------------------------------- the cascade
def _scan(alphas, settings, starts=None):
    """The orbits at ``alphas`` (mu = 0.64) classified, from ``starts`` (one state per
    alpha), else from fig22's start (0, 0.3)."""
    from sleigh.analysis.poincare import classify

    s = _load(**dict(FIG55, mu=WINDOW_MU, alpha=np.asarray(alphas, dtype=float)))
    y0 = (np.tile([0.0, 0.3], (len(alphas), 1)) if starts is None
          else np.asarray(starts, dtype=float))
    return classify(s, y0, periods=settings["scan_periods"], transient=settings["scan_periods"],
                    max_period=settings["max_period"])


def _window(settings):
    """The periodic window: the scan's periodic cells of period >= 2 over alpha in
    (0, J/delta) at mu = 0.64; the first one, refined by a finer scan around it; its
    lowest period and the cell where that period is seen."""
    lo, hi = settings["scan_alpha"]
    coarse = np.linspace(lo, hi, settings["scan_cells"])
    c = _scan(coarse, settings)
    hits = [i for i in range(len(coarse))
            if str(c.kind[i]) == "periodic" and int(c.period[i]) >= 2]
    if not hits:
        raise SleighError(f"continuation: no periodic window of period >= 2 found over alpha "
                          f"in [{lo:g}, {hi:g}] at mu = {WINDOW_MU:g}")
    a = coarse[hits[0]]
    step = coarse[1] - coarse[0]
    fine = np.linspace(a - step, a + step, settings["refine_cells"])
    f = _scan(fine, settings)
    periodic = [i for i in range(len(fine)) if str(f.kind[i]) == "periodic"]
    if not periodic:
        raise SleighError(f"continuation: the window near alpha = {a:.4g} is not seen again "
                          "by the finer scan")
    base = min(int(f.period[i]) for i in periodic)
    j = next(i for i in periodic if int(f.period[i]) == base)
    return {"coarse": coarse, "coarse_kind": [str(k) for k in c.kind], "fine": fine,
            "fine_kind": [str(k) for k in f.kind], "fine_period": np.asarray(f.period),
            "base": base, "alpha": float(fine[j]),
            "point": np.asarray(f.periodic_points[j]["point"]), "found_at": float(a)}


def cascade(settings) -> dict:
    """The window's branch of its lowest period continued in alpha, switched at each flip
    onto the doubled branch; the flip values and their ratios; each flip checked by
    classifying the orbits half-way to the neighbouring flips."""
    from sleigh.analysis.continuation import continuation

    w = _window(settings)
    width = settings["cascade_width"]
    s = _load(**dict(FIG55, mu=WINDOW_MU, alpha=w["alpha"]))
    res = continuation(s, "alpha", (w["alpha"] - width, w["alpha"] + width), point=w["point"],
                       iterate=w["base"], switch=settings["switch"],
                       max_steps=settings["max_steps"])
    flips, k, last = [], w["base"], -np.inf
    while True:  # the chain of flips: period k -> 2k on the branch of period k, k = base, ...
        pds = [p for b in res.branches if b.iterate == k for p in b.special
               if p.label == "PD" and p.value > last]
        if not pds:
            break
        flips.append(min(pds, key=lambda p: p.value))
        last, k = flips[-1].value, 2 * k
    folds = [p for p in res.branches[0].special if p.label == "LP"]
    values = [p.value for p in flips]
    ratios = [(values[i + 1] - values[i]) / (values[i + 2] - values[i + 1])
              for i in range(len(values) - 2)]
    checks = []
    if values:
        edges = [folds[0].value if folds else values[0] - (values[1] - values[0]
                                                           if len(values) > 1 else 1e-3)]
        edges += values
        mids = [0.5 * (edges[i] + edges[i + 1]) for i in range(len(edges) - 1)]
        # from the point of the flip that ends each interval: on the orbit of the period
        # expected there, so in its basin however small the interval
        c = _scan(mids, settings, starts=[p.point for p in flips])
        for i, a in enumerate(mids):
            checks.append({"alpha": float(a), "expected": w["base"] * 2 ** i,
                           "kind": str(c.kind[i]), "period": int(c.period[i])})
    diagram = _diagram(w, folds, values, settings)
    return {"window": w, "result": res, "flips": flips, "folds": folds, "ratios": ratios,
            "checks": checks, "diagram": diagram}


def _diagram(w, folds, flips, settings) -> dict:
    """The orbit diagram of the window over the cascade: the last iterates of the orbit from
    the window's periodic point at each of ``diagram_cells`` values of alpha, from just
    below its fold to a little past its last flip."""
    from sleigh.analysis.poincare import stroboscopic_map

    lo = (folds[0].value if folds else w["alpha"]) - 2e-4
    hi = flips[-1] + 3 * (flips[-1] - flips[-2]) if len(flips) > 1 else w["alpha"] + 2e-3
    alphas = np.linspace(lo, hi, settings["diagram_cells"])
    s = _load(**dict(FIG55, mu=WINDOW_MU, alpha=alphas))
    orb = stroboscopic_map(s, np.tile(w["point"], (len(alphas), 1)), periods=128,
                           transient=settings["scan_periods"])
    return {"alpha": alphas, "points": np.asarray(orb.points)}


# ---------------------------------------------------------------------- the item
def compute_continuation(settings, out):
    """The item: the three parts, their numbers, one figure."""
    from sleigh.paper.outcome import number, save_png
    from sleigh.plotting.continuation import reproduction_figure

    a = fig55_branch(settings)
    b = band(settings, a["born"])
    c = cascade(settings)
    J, delta = FIG55["J"], FIG55["delta"]
    born, esc, paper = a["born"], a["escape"], a["paper"]
    side = {(x["near"], x["alpha"] > (esc.value if x["near"] == "escape" else paper)): x
            for x in a["sides"]}
    evidence = (side[("escape", False)]["falls"] and side[("escape", True)]["grows"]
                and side[("paper", False)]["grows"] and side[("paper", True)]["grows"])
    numbers = [
        number("fig55's point: alpha where it is born (a fold, with the symmetric point on "
               "Z1 = 0)", r"\alpha_{LP}", born.value, None,
               paper_text=f"in J/delta < alpha < (J + mu(1-mu))/delta = ({J / delta:.4g}, "
                          f"{paper:.4g})",
               status="agrees" if J / delta < born.value < paper else "differs",
               rule="inside the paper's region"),
        number("fig55's point: alpha where it goes to infinity (extrapolated in 1/|Z|)",
               r"\alpha_\infty", esc.value, None, paper=paper,
               paper_text=f"(J + mu(1-mu))/delta = {paper:.5g}",
               tol=1e-3, rule="|measured - paper| <= 1e-3 (the escape is located to ~1e-5)",
               note=f"direct simulation ({SIDE_STEPS} RK8 steps a period) from the branch's "
                    "last point (Z1 = "
                    f"{side[('escape', False)]['start']:.3g}): "
                    + "; ".join(f"at alpha = {x['alpha']:.5g} Z1 "
                                f"{'grows' if x['grows'] else 'falls' if x['falls'] else 'neither grows nor falls'}"
                                f" (by {x['end'] - x['start']:+.3g} in {settings['escape_periods']} periods)"
                                for x in a["sides"])
                    + (". The point escapes where the continuation says and the orbits grow "
                       "on both sides of the paper's value: the continuation is right, the "
                       "paper's threshold is a sufficient condition above the escape"
                       if evidence else ". The simulations do not settle it")),
        number("orbits on both sides of each value behave as the continuation says",
               r"\mathrm{sim}", float(evidence), None, paper_text="(evidence)",
               status="agrees" if evidence else "differs",
               rule="falls below the escape, grows above it and on both sides of the paper's "
                    "threshold"),
        number("chart (e)'s band: share of the chart's cells on the correct side of the "
               "continued boundaries", r"N_{\mathrm{correct}}/N", b["correct"], None,
               paper_text="a band of stable fixed points between J/delta and "
                          "(J + mu(1-mu))/delta",
               note=f"{b['n_cells']} physical cells with both edges known; the chart labels "
                    f"{b['n_fixed']} of them periodic of period 1, {b['precision']:.2f} of "
                    f"those inside the band; {b['recall']:.2f} of the {b['n_inside']} cells "
                    "inside the band are labelled so: the point is degenerate (at fig55's "
                    f"cell its leading multiplier is {b['drift']['multiplier']:.4f}) and the "
                    "orbit from Z = (5, 0) creeps towards it, its distance going from "
                    f"{b['drift']['start']:.3g} to {b['drift']['end']:.3g} in "
                    f"{b['drift']['periods']} periods, too slowly for the chart's run to tell "
                    "it from a quasi-periodic one; the period-1 cells lie just below the "
                    "escape curve, where the point is near Z1 = 5"),
        number("chart (e)'s band: share of the chart's period-1 cells inside the band",
               r"N_{\mathrm{p1,in}}/N_{\mathrm{p1}}", b["precision"], None,
               paper_text="stable fixed points only in the band",
               status=("none" if not b["n_fixed"] else
                       "agrees" if b["precision"] >= 0.9 else "differs"), rule=">= 0.9",
               note="" if b["n_fixed"] else "no cell of the chart is periodic of period 1"),
    ]
    numbers.append(number("chart (e)'s band: largest difference of the escape values over the "
                          "grid's mu from (J + 3 mu (1 - mu)/4)/delta", r"\max|\Delta\alpha_\infty|",
                          _closed_form_gap(b), None,
                          note="an observation of the continuation, not derived: the "
                               "paper's threshold has mu (1 - mu) where the escape has "
                               "3/4 of it"))
    w = c["window"]
    for i, p in enumerate(c["flips"]):
        numbers.append(number(f"window at mu = {WINDOW_MU:g}: flip {i + 1} (period "
                              f"{w['base'] * 2 ** i} -> {w['base'] * 2 ** (i + 1)})",
                              rf"\alpha_{{PD,{i + 1}}}", p.value, None,
                              note=f"alpha = {p.value:.10f}; "
                                   f"{p.criticality or 'criticality not resolved'}"
                                   + (f", coefficient {p.coefficient:.3g}"
                                      if p.coefficient is not None else "")))
    ok = all(ch["kind"] == "periodic" and ch["period"] == ch["expected"] for ch in c["checks"])
    numbers.append(number("orbits between successive flips have the period the cascade says",
                          r"\mathrm{sim}", float(ok), None, paper_text="(evidence)",
                          status="agrees" if ok and c["checks"] else "differs",
                          rule="period k, 2k, 4k, ... between the fold and the flips",
                          note="; ".join(f"alpha = {ch['alpha']:.6g}: {ch['kind']} "
                                         f"{ch['period'] or ''} (expected {ch['expected']})"
                                         for ch in c["checks"])))
    for i, r in enumerate(c["ratios"]):
        numbers.append(number(f"ratio of successive flip intervals {i + 1}",
                              rf"\delta_{{{i + 1}}}", r, None, paper=FEIGENBAUM, tol=0.5,
                              paper_text="Feigenbaum's 4.669 (a sanity check, not the paper's)",
                              rule="within 0.5: the ratios tend to 4.669 only as the index "
                                   "grows (the logistic map's first is 4.75)"))
    fig = reproduction_figure(a, b, c)
    notes = [f"fig55's branch: {len(a['branch'].values)} points, stopped: {a['branch'].stop}",
             f"window found at alpha = {w['found_at']:.4g} (mu = {WINDOW_MU:g}, from Z = (0, "
             f"0.3)); its lowest period {w['base']} at alpha = {w['alpha']:.6g}"]
    notes += [f"band: {x}" for x in b["stops"]]
    return {"figures": [{"file": save_png(fig, out, "continuation.png"),
                         "caption": "continuation (a)-(c)"}],
            "numbers": numbers, "outside": False, "notes": notes}


def _closed_form_gap(b) -> float:
    ok = np.isfinite(b["upper"])
    if not ok.any():
        return float("nan")
    mu = b["mu"][ok]
    guess = (FIG55["J"] + 0.75 * mu * (1 - mu)) / FIG55["delta"]
    return float(np.max(np.abs(b["upper"][ok] - guess)))
