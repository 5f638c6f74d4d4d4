"""The reproduction's item ``asymptotics``: the derived law of acceleration from large speed
against eq33 (4.4), the chart and direct simulation (docs/asymptotics.md, docs/reproduce.md).

The derived quantities come from the generated code of the claims ``asymptotic-growth``
(transverse) and ``asymptotic-mean-speed`` / ``asymptotic-growth-frictionless``
(reaction_wheel): each returns (exponent k, prefactor, c[, mean speed]) of the expansion
derived by derive.asymptotics, so nothing here is transcribed. The threshold of acceleration
from large speed is the positive root of c(alpha).
"""

from __future__ import annotations

import numpy as np

from sleigh.analysis.growth import fit_growth
from sleigh.core import registry
from sleigh.core.errors import SleighError
from sleigh.core.system import load

#: fig55's parameters (chart (d)), where issue 20's continuation found the escape
FIG55 = {"delta": 0.3, "mu": 0.1, "J": 0.25}
#: the fast point of the issue (outside the physical region) and one inside it
FAST = {"alpha": 2.0, "delta": 0.3, "mu": 0.3, "J": 0.25}
PHYSICAL = {"alpha": 1.4, "delta": 0.3, "mu": 0.1, "J": 0.25}
#: the reaction wheel's published parameters (docs/rotors.md) and a frictionless point
WHEEL = {"beta": 0.7758620689655172, "gamma_s": 0.022666666666666668,
         "gamma_w": 0.45977011494252873, "epsilon": 1.6551724137931034}
WHEEL_FREE = {"beta": 0.5, "gamma_s": 0.0, "gamma_w": 0.0, "epsilon": 1.0}
#: RK8 steps a period: the slaving rate grows with Z1 (delta*Z1/D = 24 at Z1 = 20)
STEPS = 256


def derived(law: str, claim: str, params: dict) -> np.ndarray:
    """(k, prefactor, c[, mean speed]) of a growth_law claim's generated function."""
    entry = registry.find(law)
    mod = entry.module("dimensionless", "claims_numpy")
    spec = mod.CLAIMS.get(claim)
    if spec is None:
        raise SleighError(f"{law}: the generated code has no claim {claim!r}; run make generate")
    dyn = entry.module("dimensionless")
    p = np.array([float(params[n]) for n in dyn.PARAMETERS])
    with np.errstate(invalid="ignore"):        # the prefactor of c < 0 is nan
        return np.asarray(getattr(mod, spec["functions"]["value"])(0.0, np.zeros(2), p), float)


def threshold(mu: float, delta: float, J: float) -> float:
    """The positive root of the derived c(alpha) of the transverse law."""
    from scipy.optimize import brentq

    def c(alpha):
        return derived("transverse", "asymptotic-growth", dict(alpha=alpha, delta=delta,
                                                              mu=mu, J=J))[2]

    lo, hi = 1e-3, 1.0
    while c(hi) <= 0:
        hi *= 2
        if hi > 1e3:
            raise SleighError("no positive root of c(alpha)")
    return brentq(c, lo if c(lo) < 0 else 1e-6, hi, xtol=1e-13)


def _run(law: str, params: dict, y0, periods: int, unphysical: bool = False):
    s = load(law, allow_unphysical=unphysical, **params)
    return fit_growth(s, y0, periods=periods, method="rk8", steps_per_period=STEPS)


def sides(settings) -> list[dict]:
    """From large Z1 on the slow manifold (Z2 = alpha*mu), just below and above the derived
    threshold and eq33's: does Z1 grow or fall?"""
    mu, delta, J = FIG55["mu"], FIG55["delta"], FIG55["J"]
    a_as = threshold(mu, delta, J)
    a_33 = (J + mu * (1 - mu)) / delta
    out = []
    eps = settings["side"]
    for near, a0 in (("derived", a_as), ("eq33", a_33)):
        for sign in (-1, 1):
            alpha = a0 + sign * eps
            z0 = settings["start"]
            r = _run("transverse", dict(alpha=alpha, **FIG55), [z0, alpha * mu],
                     settings["periods"])
            # compared from the sample after a tenth of the run: the orbit starts on the slow
            # manifold to its first order only, and settles on it in a few periods
            k0 = len(r.tau) // 10
            out.append({"near": near, "alpha": alpha, "start": float(r.y[k0, 0]),
                        "end": float(r.y[-1, 0]), "tau": r.tau, "z": r.y[:, 0]})
    return out


def band_orbits(settings) -> dict:
    """Inside the band between the derived threshold and eq33's, at fig55's mu, delta, J
    (where the paper says trajectories tend to a stable point): the orbit from Z = (5, 0)
    (the chart's start) and the one from large Z1, each against the derived law from its
    own value after a tenth of the run."""
    mu, delta, J = FIG55["mu"], FIG55["delta"], FIG55["J"]
    a = 0.5 * (threshold(mu, delta, J) + (J + mu * (1 - mu)) / delta)
    params = dict(alpha=a, **FIG55)
    c = derived("transverse", "asymptotic-growth", params)[2]
    out = {"alpha": a, "c": c, "orbits": []}
    for y0 in ([5.0, 0.0], [settings["start"], a * mu]):
        r = _run("transverse", params, y0, settings["periods"])
        k0 = len(r.tau) // 10
        tau, z = r.tau[k0:] - r.tau[k0], r.y[k0:, 0]
        pred = (z[0] ** 3 + 3 * c * tau) ** (1 / 3)
        out["orbits"].append({"y0": y0, "start": float(z[0]), "end": float(z[-1]),
                              "pred": float(pred[-1]),
                              "err": float(np.max(np.abs(z - pred) / pred))})
    return out


def law_check(params: dict, z0: float, periods: int, unphysical: bool) -> dict:
    """The derived growth law against ``growth`` from Z1 = z0: the fit of |Z1| ~ C tau**k
    and the slope of Z1**3 against tau (3c), with the largest relative error of
    Z1 = (z0**3 + 3*c*tau)**(1/3)."""
    k, pre, c = derived("transverse", "asymptotic-growth", params)[:3]
    r = _run("transverse", params, [z0, params["alpha"] * params["mu"]], periods, unphysical)
    tau, z = r.tau - r.tau[0], r.y[:, 0]
    pred = (z[0] ** 3 + 3 * c * tau) ** (1 / 3)
    half = slice(len(tau) // 2, None)
    slope = np.polyfit(tau[half], z[half] ** 3, 1)[0]
    # the derived law's own local exponent d ln Z/d ln tau = c tau/Z**3 on growth's fit
    # window (Z1(0) makes it smaller than 1/3 until 3 c tau >> Z1(0)**3)
    t_fit = r.tau[r.tau >= r.fit_from]
    local = float(np.mean(c * t_fit / (z[0] ** 3 + 3 * c * (t_fit - r.tau[0]))))
    return {"k": k, "pre": pre, "c": c, "local_k": local, "fit_k": r.exponent,
            "fit_interval": r.interval,
            "fit_pre": r.prefactor, "slope": slope, "err": float(np.max(np.abs(z - pred) / pred)),
            "z0": z0, "tau": tau, "z": z, "pred": pred}


def wheel(settings) -> dict:
    """The reaction wheel: the frictionless law against the hand-derived one and the run;
    with friction the leading-order mean speed against the harmonic balance and the
    limit cycle (docs/rotors.md)."""
    from scipy.optimize import brentq

    k, pre, c = derived("reaction_wheel", "asymptotic-growth-frictionless", WHEEL_FREE)[:3]
    b, e = WHEEL_FREE["beta"], WHEEL_FREE["epsilon"]
    hand = (3 * e**2 / (2 * b**2)) ** (1 / 3)
    r = _run("reaction_wheel", WHEEL_FREE, [5.0, 0.0], settings["periods"])
    tau, z = r.tau - r.tau[0], r.y[:, 0]
    err = float(np.max(np.abs(z - (z[0] ** 3 + 3 * c * tau) ** (1 / 3)) / z))
    mean = derived("reaction_wheel", "asymptotic-mean-speed", WHEEL)[3]
    bw, gs, gw, ew = (WHEEL[n] for n in ("beta", "gamma_s", "gamma_w", "epsilon"))
    hb = brentq(lambda x: 2 * gs * x * (1 + (gw + bw * x) ** 2) - ew**2, 1e-6, 1e3)
    cyc = _run("reaction_wheel", WHEEL, [0.0, 0.0], settings["wheel_periods"])
    return {"pre": pre, "hand": hand, "err": err, "mean": mean, "harmonic": hb,
            "cycle": cyc.mean if cyc.saturates else float("nan"), "saturates": cyc.saturates}


def compute_asymptotics(settings, out):
    """The item: the threshold, the simulations, the growth law, the wheel; one figure."""
    from sleigh.paper.outcome import number, save_png
    from sleigh.plotting.asymptotics import reproduction_figure

    mu, delta, J = FIG55["mu"], FIG55["delta"], FIG55["J"]
    a_as = threshold(mu, delta, J)
    a_33 = (J + mu * (1 - mu)) / delta
    closed = (J + 0.75 * mu * (1 - mu)) / delta
    s = sides(settings)
    by = {(x["near"], x["alpha"] > (a_as if x["near"] == "derived" else a_33)): x for x in s}
    below, above = by[("derived", False)], by[("derived", True)]
    right = below["end"] < below["start"] and above["end"] > above["start"] \
        and by[("eq33", False)]["end"] > by[("eq33", False)]["start"]
    bo = band_orbits(settings)
    grow = [o["end"] > o["start"] for o in bo["orbits"]]
    fast = law_check(FAST, settings["start_fast"], settings["periods"], True)
    phys = law_check(PHYSICAL, settings["start_fast"], settings["physical_periods"], False)
    w = wheel(settings)
    numbers = [
        number("threshold of acceleration from large speed at fig55's mu (root of the "
               "derived c(alpha))", r"\alpha_{as}", a_as, None, paper=a_33, tol=1e-3,
               paper_text=f"eq33: (J + mu(1-mu))/delta = {a_33:.6g}",
               rule="|measured - paper| <= 1e-3",
               note=f"the derived c = alpha mu^2 (alpha delta - J - 3 mu (1-mu)/4)/(2 delta^2) "
                    f"has its root at (J + 3 mu (1-mu)/4)/delta = {closed:.6g}; issue 20's "
                    "continuation found fig55's point escaping to infinity at 1.05833: the "
                    "point leaves exactly where acceleration from large speed begins"),
        number("from large Z1, Z1 falls below the derived threshold and grows above it and "
               "on both sides of eq33's", r"\mathrm{sim}", float(right), None,
               paper_text="(evidence)", status="agrees" if right else "differs",
               rule="falls at alpha_as - h, grows at alpha_as + h and at eq33 -+ h",
               note="; ".join(f"alpha = {x['alpha']:.5g}: Z1 {x['start']:g} -> {x['end']:.4g} "
                              f"in {settings['periods']} periods" for x in s)),
        number("inside the band (alpha_as, eq33): share of the orbits (from (5, 0) and from "
               "large Z1) that grow as the derived law says", r"N_{grow}/N",
               sum(grow) / len(grow), None,
               paper_text="trajectories with J/delta < alpha < (J + mu(1-mu))/delta tend to a "
                          "stable point",
               status="differs" if any(grow) else "agrees",
               rule="the paper's statement: no orbit grows",
               note=f"at alpha = {bo['alpha']:.5g} (c = {bo['c']:.3g}): "
                    + "; ".join(f"from Z = ({o['y0'][0]:g}, {o['y0'][1]:.3g}) Z1 "
                                f"{o['start']:.4g} -> {o['end']:.4g}, derived law "
                                f"{o['pred']:.4g} (largest relative error {o['err']:.2g})"
                                for o in bo["orbits"])
                    + ". The stable point of the paper escapes to infinity at the derived "
                      "threshold (issue 20's continuation: 1.05833), so above it there is "
                      "none to tend to: the statement holds only for J/delta < alpha < "
                      "alpha_as"),
    ]
    for tag, r in (("alpha = 2, mu = 0.3 (outside the physical region)", fast),
                   ("alpha = 1.4, mu = 0.1 (physical)", phys)):
        lo, hi = r["fit_interval"]
        numbers += [
            number(f"{tag}: exponent of growth's fit |Z1| ~ C tau^k", r"k", r["fit_k"],
                   (hi - lo) / 2, paper=r["local_k"],
                   tol=max(hi - r["fit_k"], r["fit_k"] - lo, 0.01),
                   paper_text=f"derived: k = {r['k']:.4g} as tau -> oo, "
                              f"{r['local_k']:.4g} on the fit's window",
                   rule="the derived law's local exponent c tau/Z1^3 on growth's window, "
                        "within the fit's interval (at least 0.01)",
                   note=f"growth's prefactor {r['fit_pre']:.4g}, the derived {r['pre']:.4g} "
                        f"(the two agree only once 3 c tau >> Z1(0)^3); the fit of Z1^3 "
                        f"against tau gives the slope {r['slope']:.5g}, the derived 3c = "
                        f"{3 * r['c']:.5g}"),
            number(f"{tag}: largest relative error of Z1 = (Z1(0)^3 + 3 c tau)^(1/3) from "
                   f"Z1(0) = {r['z0']:g}", r"\max|\Delta Z_1|/Z_1", r["err"], None,
                   paper=0.0, tol=1 / r["z0"], paper_text="the derived law",
                   rule="<= 1/Z1(0), the size of the first neglected order"),
        ]
    numbers += [
        number("reaction wheel without friction: derived prefactor against the hand-derived "
               "(3 epsilon^2/(2 beta^2))^(1/3), i.e. (3 A^2 t/(2 M^2 b))^(1/3)",
               r"C_{wheel}", w["pre"], None, paper=w["hand"], tol=1e-9,
               paper_text=f"{w['hand']:.9g}", rule="equal to 1e-9",
               note=f"the run from Z1 = 5 follows the derived law to a relative {w['err']:.2g}"),
        number("reaction wheel with friction (published parameters): leading-order mean "
               "speed (epsilon^2/(2 beta^2 gamma_s))^(1/3)", r"\bar Z_1^*", w["mean"], None,
               paper=w["cycle"], tol=abs(w["cycle"]) / w["mean"],
               paper_text=f"limit cycle mean {w['cycle']:.5g}, harmonic balance "
                          f"{w['harmonic']:.5g}",
               rule="relative difference within 1/Z*, the size of the first neglected order",
               note="the large-speed limit of the harmonic balance 2 gamma_s Z (1 + (gamma_w "
                    "+ beta Z)^2) = epsilon^2; gamma_w and the 1 are the neglected orders"),
    ]
    fig = reproduction_figure(s, fast, phys, a_as, a_33)
    return {"figures": [{"file": save_png(fig, out, "asymptotics.png"),
                         "caption": "asymptotics (a) Z1 from large speed near the thresholds, "
                                    "(b) the derived growth law against the runs"}],
            "numbers": numbers, "outside": True,
            "notes": [f"derived threshold {a_as:.10g}, closed form {closed:.10g}"]}


__all__ = ["compute_asymptotics", "derived", "threshold"]
