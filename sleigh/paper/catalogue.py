"""The paper's results as a catalogue of items: one per figure and per group of numbers,
and one for the errata (docs/reproduce.md).

Each :class:`Item` has a label, the parameters and initial conditions of the caption or
text, a short description of what the paper shows and what to compare, its settings (full
and ``quick``) and a ``compute(settings, out)`` function that writes PNG(s) into ``out``
and returns an outcome: ``figures`` (file names and captions), ``numbers`` (each with the
paper's value, the measured one, its uncertainty and a status), ``outside`` (parameters
outside the physical region eqN (3.4)), ``notes`` and, for the errata, ``errata``.

A number's status is ``agrees`` when ``|measured - paper|`` is within the tolerance it
states (the printed precision plus three standard errors, or the rule it names),
``differs`` when not, and ``none`` when the paper prints no value.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.core.system import load, region_conditions
from sleigh.paper import asymptotics as _asymptotics
from sleigh.paper import bifurcations as _bifurcations
from sleigh.paper.outcome import number
from sleigh.paper.outcome import save_png as _save

LAW = "transverse"


@dataclass(frozen=True)
class Item:
    label: str
    kind: str  # "figure", "numbers" or "errata"
    title: str
    params: dict
    initial: str
    description: str
    compute: object
    settings: dict = field(default_factory=dict)
    quick: dict = field(default_factory=dict)
    version: int = 1
    laws: tuple = (LAW,)
    figure: str | None = None  # the name `sleigh figure` knows it by

    def settings_for(self, quick: bool, overrides: dict | None = None) -> dict:
        out = dict(self.settings)
        if quick:
            out.update(self.quick)
        for key, value in (overrides or {}).items():
            if key not in out:
                raise SleighError(f"--set {self.label}.{key}: {self.label} has no setting "
                                  f"{key!r}; its settings are {', '.join(out) or 'none'}")
            out[key] = type(out[key])(value) if not isinstance(out[key], bool) else value
        return out

    @property
    def command(self) -> str:
        cmd = f"sleigh reproduce --only {self.label} --out DIR"
        if self.figure:
            cmd += f"  (or: sleigh figure {self.figure} --plot {self.figure}.png)"
        return cmd


def _printed_half_unit(text: str) -> float:
    """Half a unit of the last printed digit of ``text`` ("0.11" -> 0.005, "0" -> 0.5)."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


def _physical(system) -> bool:
    return bool(np.all(region_conditions(system.functions, system.p)[1]))


def law_folder(entry) -> Path:
    """The folder of a law's generated modules and REPORT.md."""
    first = next(iter(entry.data["forms"].values()))
    return (entry.folder / first["numpy"]).parent


def _system(**params):
    return load(LAW, allow_unphysical=True, **params)


# ------------------------------------------------------------------ figures
def _figure_item(name: str):
    """compute() for a figure of :mod:`sleigh.plotting.figures` drawn from its caption."""

    def compute(settings, out):
        from sleigh.plotting.figures import FIGURES, make_figure

        fig = make_figure(name, **settings)
        params = FIGURES[name][2]
        outside = []
        if "alpha" in params:
            outside = [] if _physical(_system(**params)) else [name]
        return {"figures": [{"file": _save(fig, out, f"{name}.png"), "caption": name}],
                "numbers": [], "outside": bool(outside)}

    compute.__name__ = f"figure_{name}"
    return compute


def compute_fig42(settings, out):
    from sleigh.plotting.figures import FIG42, FIG42_CASES, make_figure

    fig = make_figure("fig42", **settings)
    outside = [f"{label}) alpha = {a:g}" for label, a in FIG42_CASES
               if not _physical(_system(**dict(FIG42, alpha=a)))]
    return {"figures": [{"file": _save(fig, out, "fig42.png"), "caption": "fig42 (a)-(c)"}],
            "numbers": [], "outside": bool(outside),
            "notes": [f"outside the physical region eqN (3.4): {', '.join(outside)}"]
            if outside else []}


def compute_fig25(settings, out):
    """fig25 and the growth exponents of sqrt(X^2 + Y^2): O(tau) and tau^2 (section 3.1)."""
    from sleigh.analysis.contact import c0_for_rotation, contact_path
    from sleigh.analysis.stats import power_law_fit
    from sleigh.plotting.figures import FIG07, FIG07_CASES, make_figure

    fig = make_figure("fig25", periods=settings["periods"])
    files = [{"file": _save(fig, out, "fig25.png"), "caption": "fig25"}]
    s = _system(**FIG07)
    C0 = np.array([c0_for_rotation(w, FIG07["mu"], FIG07["J"]) for _, w, _ in FIG07_CASES])
    path = contact_path(s, np.stack([np.zeros_like(C0), C0], -1),
                        periods=settings["fit_periods"], samples_per_period=8)
    numbers = []
    for j, ((label, w, _t), k_paper) in enumerate(zip(FIG07_CASES, (1.0, 2.0), strict=True)):
        sel = path.tau > 0.5 * path.tau[-1]
        fit = power_law_fit(path.tau[sel], path.distance[sel, j])
        err = max(fit["interval"][1] - fit["exponent"], fit["exponent"] - fit["interval"][0])
        numbers.append(number(
            f"exponent k of sqrt(X^2+Y^2) ~ tau^k, case {label}) Omega_0 = {w:g}",
            rf"k_{{{label}}}", fit["exponent"], err, paper=k_paper, tol=0.05 + err,
            paper_text=("O(tau): k = 1" if k_paper == 1 else "B tau^2 / 2: k = 2"),
            rule="|k - k_paper| <= 0.05 + half-width of the 95 % interval (widened over "
                 "sub-windows); the bounded periodic part makes the local exponent converge "
                 "slowly"))
    return {"figures": files, "numbers": numbers, "outside": False}


def compute_fig20(settings, out):
    """fig20 and the four behaviours of the contact point it shows (section 3.1): a) not
    closed but bounded, b) 2 pi-periodic, c) closed after 2 pi q = 4 pi, d) the same
    displacement every period."""
    from sleigh.analysis.contact import c0_for_rotation, contact_path
    from sleigh.plotting.figures import FIG20, FIG20_CASES, make_figure

    fig = make_figure("fig20", periods=settings["periods"])
    files = [{"file": _save(fig, out, "fig20.png"), "caption": "fig20 (a)-(d)"}]
    s = _system(**FIG20)
    C0 = np.array([c0_for_rotation(w, FIG20["mu"], FIG20["J"]) for _, w, _ in FIG20_CASES])
    k = settings["periods"]
    z = []
    for spp in (48, 96):  # two step sizes: their difference estimates the integration error
        path = contact_path(s, np.stack([np.zeros_like(C0), C0], -1), periods=k,
                            samples_per_period=spp)
        q = path.q[path.period_index]
        z.append(q[..., 1] + 1j * q[..., 2])  # (k + 1, 4) at whole periods
    za, zb = z

    def closure(j, m):  # |z(2 pi m) - z(0)| of case j, and its error
        va, vb = abs(za[m, j] - za[0, j]), abs(zb[m, j] - zb[0, j])
        return vb, abs(va - vb) + 1e-12

    numbers = []
    v, e = closure(1, 1)
    numbers.append(number("b) Omega_0 = 2: |R(2 pi) - R(0)|", r"|z(2\pi)-z(0)|_b", v, e,
                          paper=0.0, tol=1e-8 + 3 * e, paper_text="0 (periodic)",
                          rule="within 1e-8 + 3 x the integration error"))
    v, e = closure(2, 2)
    numbers.append(number("c) Omega_0 = 3/2: |R(4 pi) - R(0)|", r"|z(4\pi)-z(0)|_c", v, e,
                          paper=0.0, tol=1e-8 + 3 * e, paper_text="0 (2 pi q-periodic, q = 2)",
                          rule="within 1e-8 + 3 x the integration error"))
    steps = np.abs(np.diff(zb[:, 3]))
    steps_a = np.abs(np.diff(za[:, 3]))
    e = float(np.max(np.abs(steps - steps_a))) + 1e-12
    numbers.append(number("d) Omega_0 = 1: displacement per period", r"|\Delta z|_d",
                          float(steps.mean()), e))
    numbers.append(number("d) Omega_0 = 1: spread of the displacement per period",
                          r"\max|\Delta z|-\min|\Delta z|", float(steps.max() - steps.min()),
                          e, paper=0.0, tol=1e-8 + 3 * e, paper_text="0 (a fixed value)",
                          rule="within 1e-8 + 3 x the integration error"))
    gaps = np.abs(zb[1:, 0] - zb[0, 0])
    half = max(1, k // 2)
    r1, r2 = np.abs(zb[: half + 1, 0]).max(), np.abs(zb[half:, 0]).max()
    numbers.append(number(f"a) Omega_0 = sqrt(2)/2: min over m <= {k} of |R(2 pi m) - R(0)|",
                          r"\min_m|z(2\pi m)-z(0)|_a", float(gaps.min()), None,
                          paper_text="> 0 (not closed)",
                          status="agrees" if gaps.min() > 1e-3 else "differs",
                          rule="> 1e-3"))
    numbers.append(number("a) max |R| over the second half / over the first half",
                          r"\max|z|_{2}/\max|z|_{1}", float(r2 / r1), None,
                          paper_text="bounded", status="agrees" if r2 <= 1.05 * r1 else "differs",
                          rule="<= 1.05 (no growth)"))
    return {"figures": files, "numbers": numbers, "outside": False,
            "notes": [f"{k} periods; R at whole periods"]}


FIG50 = {"alpha": 0.5, "delta": 0.3, "mu": 0.25, "J": 0.25}


def compute_fig50(settings, out):
    """fig50 and the largest Lyapunov exponent of its two orbits: chaotic and quasi-periodic."""
    from sleigh.analysis.lyapunov import lyapunov_spectrum
    from sleigh.plotting.figures import make_figure

    fig = make_figure("fig50", periods=settings["periods"])
    files = [{"file": _save(fig, out, "fig50.png"), "caption": "fig50"}]
    s = _system(**FIG50)
    numbers = []
    for y0, regime in (([0.0, 0.4], "chaotic"), ([0.0, 0.2], "quasi-periodic")):
        r = lyapunov_spectrum(s, y0, periods=settings["lyapunov_periods"], transient=200)
        if r.status_name != "ok":
            raise SleighError(f"lyapunov spectrum from {y0}: {r.status_name}: {r.message}")
        # the largest exponent other than the exact zero of the time direction
        i = int(np.argmax(np.where(r.stderr > 0, r.exponents, -np.inf)))
        lam, err = float(r.exponents[i]), float(r.stderr[i])
        if regime == "chaotic":
            st, rule = ("agrees" if lam > 3 * err else "differs"), "lambda1 > 3 standard errors"
        else:
            st = "agrees" if abs(lam) <= 3 * err + 1e-4 else "differs"
            rule = "|lambda1| <= 3 standard errors + 1e-4"
        numbers.append(number(f"lambda1 of the orbit from (0, {y0[1]:g})", r"\lambda_1", lam, err,
                              paper_text=f"{regime} ({'> 0' if regime == 'chaotic' else '0'})",
                              status=st, rule=rule))
    return {"figures": files, "numbers": numbers, "outside": False,
            "notes": [f"exponents over {settings['lyapunov_periods']} periods after 200"]}


def compute_fig55(settings, out):
    """fig55 and the stable fixed point of the map the iterates tend to (chart d)."""
    from sleigh.analysis.poincare import find_periodic_point, stroboscopic_map
    from sleigh.plotting.figures import FIG55, make_figure

    fig = make_figure("fig55", periods=settings["periods"])
    files = [{"file": _save(fig, out, "fig55.png"), "caption": "fig55"}]
    s = _system(**FIG55)
    fp = find_periodic_point(s, [0.77, 0.038])
    if not fp.converged:
        raise SleighError("fig55: Newton's method did not find the fixed point near (0.77, 0.038)")
    m = float(np.max(np.abs(fp.multipliers)))
    orb = stroboscopic_map(s, [0.0, 1.0], periods=settings["periods"])
    pts = np.asarray(orb.points).reshape(-1, 2)
    d0, d1 = (float(np.hypot(*(pts[i] - fp.point))) for i in (0, -1))
    numbers = [number("largest |multiplier| of the fixed point", r"\max|m|", m, None,
                      paper_text="asymptotically stable (< 1)",
                      status="agrees" if m < 1 else "differs", rule="< 1"),
               number(f"distance of the iterate from it after {settings['periods']} periods "
                      "/ at the start", r"d_N/d_0", d1 / d0, None,
                      paper_text="tends to the fixed point",
                      status="agrees" if d1 < d0 else "differs", rule="< 1")]
    return {"figures": files, "numbers": numbers, "outside": False,
            "notes": [f"fixed point ({fp.point[0]:.6g}, {fp.point[1]:.6g}); multipliers' moduli "
                      + ", ".join(f"{abs(x):.4g}" for x in fp.multipliers)]}


def compute_chart(settings, out):
    """The chart of lambda1 on (mu, alpha) (e) and the point maps (a)-(d), by sleigh.chart."""
    from sleigh.charts import REGIMES, chart
    from sleigh.charts.panels import panel_orbits
    from sleigh.plotting.chart import chart_figure

    ds = chart(LAW, x=("mu", 0.01, 0.99, settings["mu_cells"]),
               y=("alpha", 0.0, 2.0, settings["alpha_cells"]),
               fixed={"delta": 0.3, "J": 0.25}, y0=(5.0, 0.0), periods=settings["periods"],
               transient=settings["transient"], scheduler=settings["scheduler"])
    c, c_note = _chart_cell_c(ds, REGIMES)
    cells = [{"mu": 0.25, "alpha": 0.5}, {"mu": 0.64, "alpha": 0.5}, c,
             {"mu": 0.1, "alpha": 0.95}]
    panels = panel_orbits(ds, cells, periods=settings["panel_periods"],
                          transient=settings["panel_transient"])
    fig = chart_figure(ds, panels=panels, curves=("(J + mu*(1 - mu))/delta", "J/delta"),
                       path=None, region=True)
    lam = np.asarray(ds["lambda1"], dtype=float)
    phys = np.asarray(ds["physical"], dtype=bool)
    code = np.asarray(ds["regime"])
    chaotic = code == REGIMES.index("chaotic")
    mu, al = np.meshgrid(ds.mu.values, ds.alpha.values, indexing="ij")
    above = al > (0.25 + mu * (1 - mu)) / 0.3
    acc = code == REGIMES.index("accelerating")
    big, small = above & (mu >= 0.1), above & (mu < 0.1)
    share = float(np.sum(acc & big) / max(1, np.sum(big)))
    share_small = float(np.sum(acc & small) / max(1, np.sum(small)))
    ib = int(np.argmin(np.abs(ds.mu.values - 0.64)))
    jb = int(np.argmin(np.abs(ds.alpha.values - 0.5)))
    lam_b, se_b = float(lam[ib, jb]), float(ds["lambda1_stderr"].values[ib, jb])
    numbers = [
        number(f"lambda1 of the chart's cell nearest (b) (mu = {ds.mu.values[ib]:.4g}, "
               f"alpha = {ds.alpha.values[jb]:.4g}), from Z = (5, 0)", r"\lambda_1",
               lam_b, se_b, paper=0.11, tol=0.005 + 3 * se_b,
               rule="|measured - 0.11| <= 0.005 + 3 se"),
        number("cells chaotic (lambda1 > 0 beyond its error) inside the physical region",
               r"N_{\mathrm{chaotic}}", float(np.sum(chaotic & phys)), 0.0),
        number("share of the cells with mu >= 0.1 above (J + mu(1-mu))/delta (eq33) "
               "labelled accelerating", r"N_{\mathrm{acc}}/N_{\alpha > \alpha^*}", share, None,
               paper_text="acceleration (sufficient condition)",
               status="agrees" if share >= 0.9 else "differs", rule=">= 0.9",
               note=f"for mu < 0.1 the share is {share_small:.2f}: the moving mass is small, "
                    "the speed grows too slowly to be told from a bounded orbit in this run")]
    return {"figures": [{"file": _save(fig, out, "chart.png"), "caption": "chart (a)-(e)"}],
            "numbers": numbers, "outside": bool(np.any(~phys)),
            "notes": ["cells right of the curve (1 - mu)(J - delta^2) - mu(alpha - delta)^2 = 0 "
                      "are outside the physical region eqN (3.4) and are marked on the chart",
                      c_note]}


def _chart_cell_c(ds, regimes):
    """Panel (c): the paper gives no parameters, only "in the region lambda1 > 0 there are
    areas for which lambda1 < 0" with high-period points; the chart's periodic cell of the
    highest period below J/delta (nearest the strange attractor's cell), else (0.4, 0.6)."""
    code, per = np.asarray(ds["regime"]), np.asarray(ds["period"])
    mu, al = np.meshgrid(ds.mu.values, ds.alpha.values, indexing="ij")
    ok = (code == regimes.index("periodic")) & (per >= 2) & (al < 0.25 / 0.3) & (al > 0.1)
    if not ok.any():
        return {"mu": 0.4, "alpha": 0.6}, "panel (c): no periodic cell of period >= 2 below " \
            "J/delta in this chart; drawn at mu = 0.4, alpha = 0.6"
    best = np.max(per[ok])
    idx = np.argwhere(ok & (per == best))
    d = [(mu[i, j] - 0.64) ** 2 + (al[i, j] - 0.5) ** 2 for i, j in idx]
    i, j = idx[int(np.argmin(d))]
    cell = {"mu": float(mu[i, j]), "alpha": float(al[i, j])}
    return cell, (f"panel (c): the chart's periodic cell of period {best} nearest chart (b): "
                  f"mu = {cell['mu']:.4g}, alpha = {cell['alpha']:.4g}")


# ------------------------------------------------------------------ numbers
FIG22 = {"alpha": 0.5, "delta": 0.3, "mu": 0.64, "J": 0.25}


def compute_spectrum(settings, out):
    """Lyapunov spectrum on the strange attractor of fig22 / chart (b)."""
    from sleigh.analysis.lyapunov import lyapunov_spectrum

    s = _system(**FIG22)
    r = lyapunov_spectrum(s, [0.0, 0.3], periods=settings["periods"],
                          transient=settings["transient"])
    if r.status_name != "ok":
        raise SleighError(f"lyapunov spectrum: {r.status_name}: {r.message}")
    numbers = []
    for i, printed in enumerate(("0.11", "0", "-0.26")):
        lam, err = float(r.exponents[i]), float(r.stderr[i])
        tol = _printed_half_unit(printed) + 3 * err
        note = ("the exact zero of the time direction of the extended system (tau' = 1)"
                if i == 1 else "")
        numbers.append(number(f"lambda{i + 1} (per unit tau)", rf"\lambda_{i + 1}", lam, err,
                              paper=float(printed), paper_text=f"≈ {printed}", tol=tol,
                              rule="half a unit of the printed digit + 3 standard errors",
                              note=note))
    numbers.append(number("sum of the exponents - mean divergence (Liouville)",
                          r"\sum\lambda_i-\langle\mathrm{div}\rangle", float(r.sum_error),
                          float(np.sqrt(np.sum(np.asarray(r.stderr) ** 2)))))
    return {"figures": [], "numbers": numbers, "outside": not _physical(s),
            "notes": [f"{r.periods} periods after {r.transient}, {r.steps_per_period} RK8 "
                      f"steps a period, backend {r.backend}; the standard errors are from "
                      f"{r.blocks.shape[-2]} blocks"]}


FIG20 = {"alpha": 0.0, "delta": 0.0, "J": 1 / 16, "mu": 1 / 4}
FIG07 = {"alpha": 1 / 3, "delta": 0.0, "J": 1 / 16, "mu": 1 / 4}


def compute_averages(settings, out):
    """Omega_0 and <g> of eq1713 (3.8): the printed closed forms against the integrated
    flow (mean slope of Z1 and of phi over whole periods)."""
    from sleigh.analysis.contact import contact_path, mean_rotation_rate
    from sleigh.analysis.growth import average_growth_rate, mean_growth_closed_form

    C0 = settings["C0"]
    k = settings["periods"]
    numbers = []
    for tag, p in (("fig20: alpha = 0", FIG20), ("fig07: alpha = 1/3", FIG07)):
        s = _system(**p)
        rates = [average_growth_rate(s, [0.0, C0], periods=k, rtol=rtol, atol=rtol * 1e-2)
                 for rtol in (1e-10, 1e-7)]
        g_paper = float(mean_growth_closed_form(p["alpha"], p["mu"], p["J"])) + 0.0
        err = abs(rates[0] - rates[1]) + 1e-12
        numbers.append(number(f"<g>, {tag}, Z2 = C0 = {C0:g}", r"\langle g\rangle", rates[0],
                              err, paper=g_paper, tol=1e-6 * max(1.0, abs(g_paper)) + 3 * err,
                              paper_text=f"{g_paper:.10g} (eq1713 (3.8))",
                              rule="relative 1e-6 + 3 x the change from rtol 1e-10 to 1e-7"))
        phis = []
        for spp in (64, 128):
            path = contact_path(s, [0.0, C0], periods=k, samples_per_period=spp)
            phis.append(float(path.phi[-1] - path.phi[0]) / float(path.tau[-1] - path.tau[0]))
        w_paper = float(mean_rotation_rate(C0, p["mu"], p["J"]))
        err = abs(phis[0] - phis[1]) + 1e-12
        numbers.append(number(f"Omega_0, {tag}, Z2 = C0 = {C0:g}", r"\Omega_0", phis[1], err,
                              paper=w_paper, tol=1e-6 * max(1.0, abs(w_paper)) + 3 * err,
                              paper_text=f"{w_paper:.10g} (C0 / (J sqrt(1 + B^2)))",
                              rule="relative 1e-6 + 3 x the change from 64 to 128 RK8 steps a "
                                   "period"))
    return {"figures": [], "numbers": numbers, "outside": False,
            "notes": [f"mean over {k} periods from Z1 = 0, Z2 = {C0:g}; for delta = 0 both "
                      "means are exact over any whole number of periods"]}


FIG42 = {"delta": 0.3, "mu": 0.3, "J": 0.25}
#: (name, parameters, does the paper say it accelerates?)
GROWTH_POINTS = (
    ("fig42 a) alpha = -0.5 < 0", dict(FIG42, alpha=-0.5), True),
    ("fig42 b) 0 < alpha = 0.3 < J/delta", dict(FIG42, alpha=0.3), False),
    ("fig42 c) alpha = 2 > (J + mu(1-mu))/delta", dict(FIG42, alpha=2.0), True),
    ("chart: mu = 0.1, alpha = 1.4 > (J + mu(1-mu))/delta",
     {"alpha": 1.4, "delta": 0.3, "mu": 0.1, "J": 0.25}, True),
    ("fig55: J/delta < alpha = 0.95 < (J + mu(1-mu))/delta",
     {"alpha": 0.95, "delta": 0.3, "mu": 0.1, "J": 0.25}, False),
)


def compute_growth(settings, out):
    """Growth laws: linear for delta = 0 (Proposition of section 3.1), and the region
    eq33 (4.4) where Z1 grows without bound, with the measured exponent."""
    from sleigh.analysis.growth import fit_growth, mean_growth_closed_form

    periods = settings["periods"]
    numbers, outside = [], []
    s = _system(**FIG07)
    g = fit_growth(s, [0.0, 0.1], periods=periods)
    err = max(g.interval[1] - g.exponent, g.exponent - g.interval[0])
    numbers.append(number("delta = 0 (fig07): exponent k of |Z1| ~ tau^k", r"k_{\delta=0}",
                          g.exponent, err, paper=1.0, tol=max(3 * err, 1e-3),
                          paper_text="1 (linear in time)",
                          rule="|k - 1| <= max(3 x half-width of the 95 % interval, 1e-3)"))
    g_paper = float(mean_growth_closed_form(FIG07["alpha"], FIG07["mu"], FIG07["J"]))
    rerr = max(g.rate_interval[1] - g.rate, g.rate - g.rate_interval[0])
    numbers.append(number("delta = 0 (fig07): slope dZ1/dtau of the fit", r"dZ_1/d\tau",
                          g.rate, rerr, paper=g_paper, tol=1e-6 + 3 * rerr,
                          paper_text=f"<g> = {g_paper:.6g}",
                          rule="1e-6 + 3 x half-width of the slope's interval"))
    for name, p, accel in GROWTH_POINTS:
        s = _system(**p)
        if not _physical(s):
            outside.append(name)
        g = fit_growth(s, [5.0, 0.0], periods=periods)
        where = " [outside eqN (3.4)]" if not _physical(s) else ""
        numbers.append(number(f"{name}{where}: accelerating (1 yes, 0 no)",
                              r"\mathrm{accel}", 1.0 if g.accelerating else 0.0, None,
                              paper_text="accelerates (eq33)" if accel else
                              "no acceleration (bounded, stable point)",
                              status="agrees" if bool(g.accelerating) == accel else "differs",
                              rule="the growth analysis' verdict (sleigh growth)",
                              note=g.reason))
        err = (max(g.interval[1] - g.exponent, g.exponent - g.interval[0])
               if math.isfinite(g.exponent) else None)
        if g.accelerating:
            numbers.append(number(f"{name}{where}: exponent k of Z1 ~ tau^k", r"k", g.exponent,
                                  err, note="the paper gives no exponent; |Z1| grows like "
                                  f"tau^{g.exponent:.3g}"))
    return {"figures": [], "numbers": numbers, "outside": bool(outside),
            "notes": [f"fit over the last half of {periods} periods from Z1 = 5, Z2 = 0 "
                      "(the chart's initial conditions)"]
            + ([f"outside the physical region eqN (3.4): {'; '.join(outside)}"] if outside
               else [])}


def compute_diffusion(settings, out):
    """Diffusion of the contact point on the strange attractor (fig22 parameters)."""
    from sleigh.analysis.diffusion import diffusion

    s = _system(**FIG22)
    d = diffusion(s, [0.0, 0.3], segment_periods=settings["segment_periods"],
                  segments=settings["segments"], transient=settings["transient"],
                  trajectories=settings["trajectories"], bootstrap=settings["bootstrap"])
    drift = float(np.hypot(*d.drift))
    spread = math.sqrt(2 * d.D / d.segment_time / max(d.segments, 1)) if d.D > 0 else 0.0
    numbers = [
        number("diffusion coefficient D (half-sum of the variances / time)", "D", d.D,
               d.D_stderr),
        number("drift |<dr>| / t per unit tau", r"|\langle\Delta r\rangle|/t", drift, spread,
               paper=0.0, tol=3 * spread, paper_text="no directed drift",
               rule="within 3 x sqrt(2 D / (t M)), the standard error of the mean "
                    "displacement rate of M independent segments"),
        number("Rayleigh distribution of the distances: KS p-value", r"p_{\mathrm{Rayleigh}}",
               d.rayleigh_p_fitted, None, paper_text="Rayleigh distribution",
               status="agrees" if d.rayleigh_p_fitted > 0.01 else "differs",
               rule="p > 0.01 (bootstrap-corrected KS with the fitted scale)"),
        number("uniform azimuths: KS p-value", r"p_{\mathrm{uniform}}", d.uniform_p, None,
               paper_text="uniform in (0, 2 pi)",
               status="agrees" if d.uniform_p > 0.01 else "differs", rule="p > 0.01"),
    ]
    return {"figures": [], "numbers": numbers, "outside": not _physical(s),
            "notes": [f"{d.segments} segments of {d.segment_periods} periods after "
                      f"{settings['transient']}, {d.trajectories} trajectories"]}


SCATT = {"alpha": 0.0, "delta": 0.3, "mu": 0.6, "J": 0.7}


def _crossings_per_unit(z, delta) -> float:
    ok = np.isfinite(delta)
    z, delta = z[ok], delta[ok]
    if z.size < 2:
        return math.nan
    return float(np.sum(np.diff(np.sign(delta)) != 0) / (z.max() - z.min()))


def compute_scattering(settings, out):
    """The symmetry eq2413 (3.14) Z1+ = -Z1- of the scattering map for large |Z1-|, and
    the deviation Delta Z = Z1+ + Z1-, whose oscillations quicken as Z1- -> 0."""
    from sleigh.analysis.scattering import scattering_map

    s = _system(**SCATT)
    n = settings["points"]
    far = np.linspace(-40.0, -20.0, n)
    mid = np.linspace(-10.0, -5.0, n)
    near = np.linspace(-1.0, -0.05, 2 * n)
    res = {k: scattering_map(s, z, eps=1e-7, tau0=0.0) for k, z in
           (("far", far), ("mid", mid), ("near", near))}
    rel = {k: np.abs(r.delta[r.converged] / r.z1_minus[r.converged]) for k, r in res.items()}
    numbers = []
    for k, label in (("far", "-40 <= Z1^- <= -20"), ("mid", "-10 <= Z1^- <= -5")):
        v = rel[k]
        numbers.append(number(f"mean |Delta Z| / |Z1^-| over {label}",
                              r"\langle|\Delta Z|/|Z_1^-|\rangle", float(np.mean(v)),
                              float(np.std(v) / math.sqrt(max(v.size, 1))),
                              paper=0.0, tol=settings["symmetry_tol"],
                              paper_text="Z1+ = -Z1- for large |Z1-| (eq2413)",
                              rule=f"mean relative deviation <= {settings['symmetry_tol']:g}"
                              " and below that of -10 <= Z1^- <= -5"
                              if k == "far" else "reported; the symmetry is claimed only for "
                              "large |Z1^-|", status="none" if k == "mid" else None))
    if numbers[0]["status"] == "agrees" and not np.mean(rel["far"]) < np.mean(rel["mid"]):
        numbers[0]["status"] = "differs"
    moderate = np.linspace(-3.0, -1.0, n)
    res["moderate"] = scattering_map(s, moderate, eps=1e-7, tau0=0.0)
    f_mid = _crossings_per_unit(moderate, res["moderate"].delta)
    f_near = _crossings_per_unit(near, res["near"].delta)
    numbers.append(number("sign changes of Delta Z per unit Z1^- on [-3, -1]",
                          r"\nu_{[-3,-1]}", f_mid, None))
    numbers.append(number("sign changes of Delta Z per unit Z1^- on [-1, -0.05]",
                          r"\nu_{[-1,-0.05]}", f_near, None,
                          paper_text="frequency grows as Z1- -> 0",
                          status="agrees" if f_near > f_mid else "differs",
                          rule="more sign changes per unit near 0 than on [-3, -1]"))
    failed = sum(int(np.sum(~r.converged)) for r in res.values())
    return {"figures": [], "numbers": numbers, "outside": not _physical(s),
            "notes": [f"eps = 1e-7, tau0 = 0; {failed} of {5 * n} orbits did not land back "
                      "on Sigma_s and are left out"]}


# ------------------------------------------------------------------ errata
#: what a refuted claim means for the paper's results (the toolkit's assessment)
CONSEQUENCES = {
    "eq0044-v1": "The contact-point figures with alpha != 0 (fig07, fig25, fig50, fig22, "
                 "fig55) depend on v1; they are drawn here with the derived v1, with which "
                 "eq15 (3.6) holds. For alpha = 0 (fig20, ZZ1) the two forms coincide.",
    "sec3.1-Phi": "Only the periodic part Phi(tau) of phi for alpha != 0 is affected: the "
                  "missing term is periodic, so the mean rotation rate Omega_0 (and the "
                  "classification of fig20, fig07, fig25 by Omega_0) stands; the item "
                  "'averages' measures it.",
    "eq2312-F-": "The signs eq2412 (3.13) still hold with the correct derivative (claim "
                 "eq2412-F- is proved), so the Proposition on the stability of Sigma_s and "
                 "fig27 are unaffected.",
    "sec4-delta-sign": "'Without loss of generality delta > 0' flips alpha as well "
                       "(sec4-delta-sign-corrected): results for delta < 0 are those for "
                       "delta > 0 with -alpha, which changes which side of the eq33 (4.4) "
                       "region a parameter lies on.",
    "eqVL2-k": "Section 2.2 holds only when the points move on the line of the platform's "
               "centre of mass (h = d2); for h != d2 its reduced system, the relation "
               "L = 0 and straight-line motion along the knife edge fail.",
    "sec2.2-L": "Follows from eqVL2-k: L = (I - m c2^2) omega only for h = d2.",
    "sec2.2-reduced": "Follows from eqVL2-k: the printed system in (P, L) only for h = d2.",
    "sec2.2-L0": "Straight-line motion along the knife edge (L = 0) is invariant only for "
                 "h = d2.",
    "eqVL-holds": "eqVL (2.4) holds only for h = d2 in the setting of section 2.2.",
    "eqVL-omega": "omega = 0 is invariant only for h = d2 in the setting of section 2.2.",
}

_MATH = re.compile(r"```math\n(.*?)\n```", re.S)


def parse_errata(report: str) -> tuple[list[dict], list[dict], dict]:
    """From a generated REPORT.md: the errata of its section 'Where the printed paper and
    the derivation disagree' (id, paper, note, labelled math blocks, numeric check), the
    claims 'Refuted on purpose', and the status of every claim of its table."""
    statuses = {m.group(1): m.group(2) for m in
                re.finditer(r"^\| `([^`]+)` \|[^|]*\|[^|]*\| \*\*([a-z ]+)\*\* \|", report,
                            re.M)}
    on_purpose = []
    m = re.search(r"^## Refuted on purpose\n(.*?)(?=^## )", report, re.S | re.M)
    if m:
        for line in m.group(1).splitlines():
            mm = re.match(r"- `([^`]+)` \(([^)]*(?:\([^)]*\))?[^)]*)\): (.*)", line)
            if mm:
                on_purpose.append({"id": mm.group(1), "paper": mm.group(2),
                                   "note": mm.group(3)})
    errata = []
    m = re.search(r"^## Where the printed paper and the derivation disagree\n(.*?)(?=^## |\Z)",
                  report, re.S | re.M)
    if m:
        for part in re.split(r"^### ", m.group(1), flags=re.M)[1:]:
            head, _, body = part.partition("\n")
            hm = re.match(r"`([^`]+)` \((.*)\)\s*$", head)
            if not hm:
                continue
            body = re.sub(r"<details>.*?</details>", "", body, flags=re.S)
            blocks, text_parts = [], []
            pos = 0
            for mb in _MATH.finditer(body):
                label = ""
                before = body[pos:mb.start()].strip()
                if before:
                    lines = [ln for ln in before.splitlines() if ln.strip()]
                    if lines and lines[-1].rstrip().endswith(":") and len(lines[-1]) < 40:
                        label = lines.pop().strip().rstrip(":")
                    text_parts.extend(lines)
                blocks.append({"label": label, "tex": mb.group(1).strip()})
                pos = mb.end()
            tail = body[pos:].strip()
            note = text_parts[0] if text_parts else ""
            checks = text_parts[1:] + ([tail] if tail else [])
            errata.append({"id": hm.group(1), "paper": hm.group(2), "note": note,
                           "math": blocks, "check": " ".join(checks)})
    return errata, on_purpose, statuses


def compute_errata(settings, out):
    """Every claim the derivation refutes (the generated REPORT.md of each law, written by
    `sleigh generate` from `sleigh verify`'s results)."""
    from sleigh.core import registry

    errata, expected, counts = [], [], {}
    for law in settings["laws"]:
        report = (law_folder(registry.find(law)) / "REPORT.md").read_text()
        e, on_purpose, statuses = parse_errata(report)
        refuted = {cid for cid, st in statuses.items() if st == "refuted"}
        listed = {x["id"] for x in e} | {x["id"] for x in on_purpose}
        missing = sorted(refuted - listed)
        if missing:
            raise SleighError(f"{law}: refuted claims neither listed as errata nor as refuted "
                              f"on purpose in REPORT.md: {', '.join(missing)}")
        for x in e:
            x["law"] = law
            x["consequence"] = CONSEQUENCES.get(x["id"], "not assessed")
        for x in on_purpose:
            x["law"] = law
        errata.extend(e)
        expected.extend(on_purpose)
        counts[law] = len(refuted)
    numbers = [number("claims refuted by the derivation (all laws of the paper)",
                      r"N_{\mathrm{refuted}}", float(sum(counts.values())), 0.0),
               number("of which misprints or errors of the paper (errata)",
                      r"N_{\mathrm{errata}}", float(len(errata)), 0.0)]
    return {"figures": [], "numbers": numbers, "outside": False, "errata": errata,
            "refuted_on_purpose": expected,
            "notes": ["refuted per law: " + ", ".join(f"{k} {v}" for k, v in counts.items())]}


# ------------------------------------------------------------------ the catalogue
_S = "the caption"
ITEMS: tuple[Item, ...] = (
    Item("fig20", "figure", "Contact-point paths of the balanced sleigh, alpha = delta = 0",
         {"alpha": 0, "delta": 0, "J": "1/16", "mu": "1/4"},
         "Z1 = 0, tau = 0, phi = X = Y = 0; Z2 = C0 chosen for each Omega_0 (the paper gives "
         "no C0)",
         "Four paths of R for Omega_0 irrational (a: lobes turning by an incommensurate angle), "
         "an even integer (b: periodic), a rational p/q (c: closed after 2 pi q) and an odd "
         "integer (d: a fixed drift a period). Compare the shapes of the four panels.",
         compute_fig20, {"periods": 24}, {"periods": 12}, figure="fig20"),
    Item("fig07", "figure", "Contact-point paths with acceleration, alpha = 1/3, delta = 0",
         {"alpha": "1/3", "delta": 0, "J": "1/16", "mu": "1/4"},
         "Z1 = 0, tau = 0, phi = X = Y = 0; Z2 = C0 for Omega_0 = 1/2 and 1",
         "Z1 grows linearly (<g> != 0); the path leaves the origin like tau when Omega_0 is not "
         "an integer and like tau^2 when it is. Compare the two kinds of unbounded paths.",
         _figure_item("fig07"), {"periods": 12}, {"periods": 8}, figure="fig07"),
    Item("fig25", "figure", "Distance sqrt(X^2 + Y^2) of the contact point against tau",
         {"alpha": "1/3", "delta": 0, "J": "1/16", "mu": "1/4"},
         "Z1 = 0, tau = 0, phi = X = Y = 0; Z2 = C0 for Omega_0 = 1/2 and 1",
         "The distance grows like tau (Omega_0 = 1/2) or like tau^2 (Omega_0 = 1). Compare the "
         "log-log slopes; the measured exponents are given.",
         compute_fig25, {"periods": 40, "fit_periods": 400}, {"periods": 20, "fit_periods": 100},
         figure="fig25"),
    Item("fig27", "figure", "Level lines of F+ and F- (eq2312 (3.12)) with the flow arrows",
         {"alpha": 0, "delta": 0.3, "mu": 0.6, "J": 0.7, "k": 1.5},
         "the paper gives none; the section's parameters (those of Scatt02) and k+- = 1.5",
         "Level lines of the two Lyapunov-type functions; the arrows show how the system ZZ1 "
         "moves them: for Z1 > 0, F+ decreases and F- increases, so the region between them "
         "shrinks onto the line of fixed points Z2 = 0. Compare the direction of the arrows "
         "on each side of Z1 = 0.",
         _figure_item("fig27"), {"periods": 12}, {"periods": 6}, figure="fig27"),
    Item("Scatt02", "figure", "Trajectories of ZZ1 (3.11) for delta = 0.3, mu = 0.6, J = 0.7",
         {"alpha": 0, "delta": 0.3, "mu": 0.6, "J": 0.7},
         "the paper gives none; here Z1^- in [-3, -0.3], Z2 = 1e-3, tau = 0",
         "Each trajectory leaves the line of fixed points Z2 = 0 at Z1^- < 0 and lands on it "
         "again at some Z1^+ > 0. Compare the arches.",
         _figure_item("Scatt02"), {"periods": 30}, {"periods": 15}, figure="Scatt02"),
    Item("fig16", "figure", "Scattering map Z1^+(Z1^-) for tau0 = 0 and pi/5",
         {"alpha": 0, "delta": 0.3, "mu": 0.6, "J": 0.7, "eps": "1e-7"},
         "Z1(tau0) = Z1^-, Z2(tau0) = eps; a) tau0 = 0, b) tau0 = pi/5",
         "The map depends strongly on tau0 and, for large |Z1^-|, approaches Z1^+ = -Z1^- "
         "(dotted). Compare both panels with the symmetry line.",
         _figure_item("fig16"), {"points": 200}, {"points": 40}, figure="fig16"),
    Item("Scatt", "figure", "Deviation Delta Z(Z1^-) = Z1^+ + Z1^- of the scattering map",
         {"alpha": 0, "delta": 0.3, "mu": 0.6, "J": 0.7, "eps": "1e-7", "tau0": 0},
         "Z1(0) = Z1^-, Z2(0) = eps",
         "The oscillations of Delta Z quicken without bound as Z1^- -> 0 (like x sin(1/x)). "
         "Compare the growth of the frequency near 0.",
         _figure_item("Scatt"), {"points": 240}, {"points": 50}, figure="Scatt"),
    Item("fig42", "figure", "Level lines of F0 (eq30 (4.2)) and trajectories",
         {"delta": 0.3, "mu": 0.3, "J": 0.25, "alpha": "-0.5, 0.3, 2"},
         "the paper gives none; here four starts in the strip |Z2| < 0.4",
         "a) alpha < 0: hyperbolas, trajectories escape to Z1 -> +inf; b) 0 < alpha < J/delta: "
         "ellipses, F0 decreases for Z1 > 0; c) alpha > (J + mu(1 - mu))/delta: ellipses, F0 "
         "increases for Z1 > 0 (acceleration). a) and c) lie outside the physical region eqN "
         "(3.4) and are drawn marked as such.",
         compute_fig42, {"periods": 20}, {"periods": 10}, figure="fig42"),
    Item("chart", "figure", "Chart of lambda1 on (mu, alpha) (e) and point maps (a)-(d)",
         {"delta": 0.3, "J": 0.25, "mu": "0.01..0.99", "alpha": "0..2"},
         "Z1 = 5, Z2 = 0, tau = 0 (caption)",
         "The largest Lyapunov exponent over the (mu, alpha) plane with the physical region's "
         "boundary, and the stroboscopic map at four points: a) chaos with invariant curves, "
         "b) a strange attractor, c) high-period points, d) a stable degenerate fixed point. "
         "Compare the regions and the panels (the paper gives no parameters for c).",
         compute_chart,
         {"mu_cells": 200, "alpha_cells": 200, "periods": 1000, "transient": 200,
          "scheduler": "local", "panel_periods": 600, "panel_transient": 100},
         {"mu_cells": 24, "alpha_cells": 24, "periods": 200, "transient": 50,
          "scheduler": "serial", "panel_periods": 150, "panel_transient": 50}),
    Item("fig50", "figure", "A chaotic and a quasi-periodic trajectory and their contact paths",
         {"alpha": 0.5, "delta": 0.3, "mu": 0.25, "J": 0.25},
         "tau = 0, Z1 = 0, Z2 = 0.4 (chaotic) and Z2 = 0.2 (quasi-periodic); phi = X = Y = 0",
         "In the (Z1, Z2) plane one orbit fills a chaotic layer while the other stays on an "
         "invariant curve; the contact point wanders or follows a regular path. Compare the "
         "two kinds of orbit.",
         compute_fig50, {"periods": 150, "lyapunov_periods": 20000},
         {"periods": 50, "lyapunov_periods": 2000}, figure="fig50"),
    Item("fig22", "figure", "Trajectory on the strange attractor and the contact point",
         {"alpha": 0.5, "delta": 0.3, "mu": 0.64, "J": 0.25},
         "tau = 0, Z1 = 0, Z2 = 0.3, phi = X = Y = 0",
         "The attractor of chart (b) and the diffusive, direction-less path of the contact "
         "point. Compare the attractor's shape and the random-walk look of the path.",
         _figure_item("fig22"), {"periods": 300}, {"periods": 100}, figure="fig22"),
    Item("fig55", "figure", "Contact point when the map tends to a stable fixed point",
         {"alpha": 0.95, "delta": 0.3, "mu": 0.1, "J": 0.25},
         "tau = 0, Z1 = 0, Z2 = 1, phi = X = Y = 0",
         "The iterates approach the stable fixed point of chart (d) and the sleigh settles into "
         "a steady drift with periodic wiggles. Compare the straightening path.",
         compute_fig55, {"periods": 400}, {"periods": 120}, figure="fig55"),
    Item("asymptotics", "numbers", "The law of acceleration from large speed, derived by "
         "averaging: its threshold against eq33, simulations on both sides, the growth law "
         "against growth, the reaction wheel",
         {"alpha": "1.0..2", "delta": 0.3, "mu": "0.1; 0.3", "J": 0.25},
         "Z1 = 10 on the slow manifold Z2 = alpha*mu; Z = (5, 0); the growth law from Z1 = 5",
         "The paper proves acceleration with the Lyapunov function of eq33 (4.4), for alpha > "
         "(J + mu(1-mu))/delta, and says that trajectories with J/delta < alpha < (J + "
         "mu(1-mu))/delta tend to a stable point. Compare the threshold derived by averaging "
         "on the slow manifold, simulations from large speed on both sides of both "
         "thresholds, the derived exponent and prefactor against growth, and the reaction "
         "wheel's hand-derived law and mean speed.",
         _asymptotics.compute_asymptotics,
         {"side": 0.02, "start": 10.0, "start_fast": 5.0, "periods": 2000,
          "physical_periods": 16000, "wheel_periods": 400},
         {"periods": 800, "physical_periods": 4000, "wheel_periods": 300},
         laws=("transverse", "reaction_wheel")),
    Item("continuation", "numbers", "Periodic points of the map by continuation: fig55's "
         "point, the band of chart (e), a period-doubling cascade",
         {"alpha": "0.5..2", "delta": 0.3, "mu": "0.1; 0.02..0.24; 0.64", "J": 0.25},
         "fig55's stable point near (0.768, 0.0377); the chart's Z = (5, 0); the window's "
         "orbits from Z = (0, 0.3)",
         "The paper: stable and unstable degenerate fixed points arise in J/delta < alpha < "
         "(J + mu(1-mu))/delta and go to infinity as alpha increases, after which the sleigh "
         "accelerates; inside the chaotic region there are windows of stable high-period "
         "points. Compare where fig55's point is born and escapes (with simulations on both "
         "sides), the band's edges against the chart's regimes, and the cascade's flips.",
         _bifurcations.compute_continuation,
         {"max_steps": 300, "side": 0.01, "escape_periods": 40, "mu_range": (0.02, 0.24),
          "alpha_range": (0.76, 1.34), "mu_cells": 23, "alpha_cells": 30, "periods": 1000,
          "transient": 200, "scheduler": "local", "above_fold": 0.01, "band_transient": 300,
          "scan_alpha": (0.1, 0.83), "scan_cells": 147, "refine_cells": 161,
          "scan_periods": 400, "max_period": 64, "cascade_width": 0.0025, "switch": 4,
          "drift_periods": 4000, "diagram_cells": 400},
         {"mu_cells": 12, "alpha_cells": 15, "periods": 400, "transient": 100,
          "scheduler": "serial", "scan_cells": 74, "refine_cells": 81, "switch": 3,
          "drift_periods": 2000, "diagram_cells": 160}),
    Item("spectrum", "numbers", "Lyapunov spectrum on the strange attractor (fig22, chart b)",
         dict(FIG22), "tau = 0, Z1 = 0, Z2 = 0.3 (fig22)",
         "The paper quotes lambda1 ≈ 0.11, lambda2 ≈ 0, lambda3 ≈ -0.26 for the attractor of "
         "chart (b). Compare the measured spectrum with its standard errors.",
         compute_spectrum, {"periods": 20000, "transient": 500},
         {"periods": 2000, "transient": 200}),
    Item("averages", "numbers", "Omega_0 and <g> of eq1713 (3.8) for delta = 0",
         {"alpha": "0 and 1/3", "delta": 0, "J": "1/16", "mu": "1/4"},
         "Z1 = 0, Z2 = C0 = 0.2, tau = 0",
         "The closed forms of the mean growth rate <g> and the mean rotation rate Omega_0 "
         "against the integrated flow, for alpha = 0 (<g> = 0) and alpha = 1/3.",
         compute_averages, {"C0": 0.2, "periods": 8}, {"C0": 0.2, "periods": 4}),
    Item("growth", "numbers", "Growth laws: linear for delta = 0; the region eq33 (4.4)",
         {"delta": "0 and 0.3", "mu": "1/4, 0.3, 0.1", "J": "1/16, 0.25"},
         "Z1 = 0, Z2 = 0.1 (delta = 0); Z1 = 5, Z2 = 0 (eq33 points)",
         "For delta = 0 the paper proves |Z1| grows linearly at the rate <g>; for delta > 0 it "
         "states acceleration where alpha < 0 or alpha > (J + mu(1 - mu))/delta and none "
         "elsewhere (fig42 b, fig55). Compare the verdicts; the exponents are the toolkit's.",
         compute_growth, {"periods": 20000}, {"periods": 2000}),
    Item("diffusion", "numbers", "Diffusion of the contact point on the strange attractor",
         dict(FIG22), "tau = 0, Z1 = 0, Z2 = 0.3 (fig22)",
         "The paper describes isotropic random motion: Rayleigh-distributed distances and "
         "uniform azimuths over segments of N periods, with D from the half-sum of the "
         "variances. Compare the statistics; the paper gives no value of D.",
         compute_diffusion,
         {"segment_periods": 50, "segments": 800, "transient": 100, "trajectories": 4,
          "bootstrap": 1000},
         {"segment_periods": 20, "segments": 200, "transient": 50, "trajectories": 2,
          "bootstrap": 200}),
    Item("scattering", "numbers", "Scattering symmetry eq2413 (3.14) and its deviation",
         dict(SCATT), "Z1(0) = Z1^-, Z2(0) = eps = 1e-7, tau0 = 0",
         "For large |Z1^-| the scattering map approaches Z1^+ = -Z1^-; the deviation Delta Z "
         "oscillates faster as Z1^- -> 0. Compare the relative deviation and the frequency.",
         compute_scattering, {"points": 120, "symmetry_tol": 0.05},
         {"points": 16, "symmetry_tol": 0.05}),
    Item("errata", "errata", "Errata: the claims the derivation refutes",
         {}, "none",
         "Every claim of the paper that `sleigh verify` refutes, with the printed and the "
         "derived forms, the check that settles it and what it changes.",
         compute_errata, {"laws": ["transverse", "longitudinal", "classic"]}, {},
         laws=("transverse", "longitudinal", "classic")),
)

BY_LABEL = {item.label: item for item in ITEMS}

__all__ = ["BY_LABEL", "ITEMS", "Item", "law_folder", "number", "parse_errata"]
