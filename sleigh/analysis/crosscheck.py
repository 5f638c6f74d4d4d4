"""Numeric cross-checks of the verified claims, on the generated claim functions.

For every claim the derivation proved, the generated claims module of its form
(``<form>_claims_numpy.py``) has functions (``CLAIMS``); these checks integrate the
generated right-hand side with scipy's DOP853 (rtol 1e-11) and test, at parameters drawn
inside the physical region, the claim's assumptions and its specialisation ``when``:

* first integral: the drift of F along trajectories stays below the tolerance;
* invariant relation: a trajectory started on F = 0 stays on it (its distance
  |F| / |grad F| from the set stays below the tolerance);
* Lyapunov function: on every region with a definite sign, F is monotone along
  trajectories while they stay in the region, as the sign analysis says, and the generated
  derivative has that sign there;
* involution: integrate forward, map, integrate the mapped system back, map again; the
  initial point comes back;
* invariant density: a small ensemble (a circle of points) transported by the flow keeps
  rho * area constant (Liouville).

numpy and scipy only; the runtime never imports sympy.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import numpy as np

from sleigh.core import registry
from sleigh.core.errors import SleighError
from sleigh.core.system import System
from sleigh.integrate.adaptive import solve_raw

RTOL, ATOL = 1e-11, 1e-12


@dataclass
class Check:
    """The outcome of one numeric check of one claim."""
    id: str
    kind: str
    ok: bool | None           # None: skipped
    detail: str

    def __post_init__(self):
        if self.ok is not None:
            self.ok = bool(self.ok)

    def as_dict(self) -> dict:
        return {"id": self.id, "kind": self.kind,
                "status": "skipped" if self.ok is None else ("passed" if self.ok else "failed"),
                "detail": self.detail}


# ---------------------------------------------------------------- sampling
def _sample_parameters(mod, entry: dict, rng, *, extra=None, tries: int = 4000):
    """Parameters inside the physical region, the claim's assumptions and ``extra``
    margins, with the specialisation ``when`` applied; None when none is found."""
    names = list(mod.PARAMETERS)
    when = entry.get("when", {})
    if any(not isinstance(v, (int, float)) for v in when.values()):
        return None
    assume = getattr(mod, entry["functions"]["assume"]) if "assume" in entry["functions"] else None
    symbols = entry.get("symbols", {})
    for _ in range(tries):
        p = np.array([when[n] if n in when else rng.uniform(-1.5, 1.5) for n in names])
        try:
            with np.errstate(all="ignore"):
                reg = np.asarray(mod.region(p), dtype=float)
                if reg.size and not np.all(reg > 0):
                    continue
                if assume is not None:
                    a = np.asarray(assume(0.0, np.zeros(len(mod.STATE)), p, **symbols))
                    if not np.all(a > 0):
                        continue
                if extra is not None and not extra(p):
                    continue
        except (ValueError, ZeroDivisionError, FloatingPointError):
            continue
        return p
    return None


def _integrate(mod, p, t0, t1, y0, *, events=None, dense=True):
    def f(t, y):
        return mod.rhs(t, y, p)

    sol = solve_raw(f, (t0, t1), np.asarray(y0, dtype=float), method="DOP853", rtol=RTOL,
                    atol=ATOL, dense_output=dense, events=events)
    return sol


def _period(mod, p) -> float:
    per = mod.period(p)
    return float(per) if per is not None else 2 * math.pi


# ---------------------------------------------------------------- the checks
def _trajectories(kind, mod, entry, rng, start, trials: int = 3):
    """``trials`` trajectories over 3 periods at parameters drawn as for ``entry``, each
    from ``start(p)`` (None: no starting point): a list of ``(p, ts, ys)`` sampled at 200
    times, or a skipped :class:`Check` saying why there is none."""
    out = []
    for _trial in range(trials):
        p = _sample_parameters(mod, entry, rng)
        if p is None:
            return Check("", kind, None, "no parameters found in the region")
        y0 = start(p)
        if y0 is None:
            return Check("", kind, None, "no starting point found")
        sol = _integrate(mod, p, 0.0, 3 * _period(mod, p), y0)
        if not sol.success:
            return Check("", kind, None, f"integration failed: {sol.message}")
        ts = np.linspace(0, sol.t[-1], 200)
        out.append((p, ts, sol.sol(ts).T))
    return out


def _first_integral(cid, mod, entry, rng) -> Check:
    F = getattr(mod, entry["functions"]["value"])
    sym = entry.get("symbols", {})
    runs = _trajectories("first_integral", mod, entry, rng,
                         lambda p: rng.uniform(-1, 1, len(mod.STATE)))
    if isinstance(runs, Check):
        runs.id = cid
        return runs
    worst = 0.0
    for p, ts, ys in runs:
        vals = np.asarray(F(ts, ys, p, **sym), dtype=float)
        scale = 1 + np.max(np.abs(vals))
        worst = max(worst, float(np.max(np.abs(vals - vals[0])) / scale))
    tol = 1e-8
    return Check(cid, "first_integral", worst <= tol,
                 f"relative drift {worst:.2e} over 3 periods, 3 trajectories (tolerance {tol:g})")


def _on_relation(F, t0, p, n, rng, sym):
    """A point with F(t0, y) = 0: a random point moved along one coordinate onto the set
    (bisection on a sign change); None when no coordinate line crosses it."""
    from scipy.optimize import brentq

    for _ in range(40):
        y = rng.uniform(-1, 1, n)
        for k in rng.permutation(n):
            def g(s, k=k, y=y):
                z = y.copy()
                z[k] = s
                return float(np.asarray(F(t0, z, p, **sym), dtype=float))

            grid = np.linspace(-2, 2, 41)
            with np.errstate(all="ignore"):
                vals = np.array([g(s) for s in grid])
            for a, b, va, vb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
                if np.isfinite(va) and np.isfinite(vb) and va * vb <= 0:
                    z = y.copy()
                    z[k] = a if va == 0 else brentq(g, a, b, xtol=1e-15, rtol=1e-15)
                    return z
    return None


def _invariant_relation(cid, mod, entry, rng) -> Check:
    F = getattr(mod, entry["functions"]["value"])
    sym = entry.get("symbols", {})
    n = len(mod.STATE)
    runs = _trajectories("invariant_relation", mod, entry, rng,
                         lambda p: _on_relation(F, 0.0, p, n, rng, sym))
    if isinstance(runs, Check):
        runs.id = cid
        return runs
    worst, eps = 0.0, 1e-6
    for p, ts, ys in runs:
        vals = np.abs(np.asarray(F(ts, ys, p, **sym), dtype=float))
        grad = np.stack([(np.asarray(F(ts, ys + eps * e, p, **sym), dtype=float)
                          - np.asarray(F(ts, ys - eps * e, p, **sym), dtype=float)) / (2 * eps)
                         for e in np.eye(n)], axis=-1)
        dist = vals / np.maximum(np.linalg.norm(grad, axis=-1), 1e-300)
        worst = max(worst, float(np.max(dist / (1 + np.linalg.norm(ys, axis=-1)))))
    tol = 1e-8
    return Check(cid, "invariant_relation", worst <= tol,
                 f"started on F = 0: relative distance |F|/|grad F| at most {worst:.2e} over 3 "
                 f"periods, 3 trajectories (tolerance {tol:g})")


def _margins_fn(mod, name, sym):
    fn = getattr(mod, name)
    return lambda t, y, p: np.atleast_1d(np.asarray(fn(t, y, p, **sym), dtype=float))


def _lyapunov(cid, mod, entry, rng) -> Check:
    F = getattr(mod, entry["functions"]["value"])
    dF = getattr(mod, entry["functions"]["derivative"])
    sym = entry.get("symbols", {})
    lines, ok_all, ran = [], True, False
    for k, reg in enumerate(entry.get("regions", [])):
        if not reg.get("verified") or reg["sign"] not in ("positive", "negative",
                                                          "nonnegative", "nonpositive"):
            continue
        key = f"region{k}"
        if key not in entry["functions"]:
            continue
        margins = _margins_fn(mod, entry["functions"][key], sym)
        want = 1 if reg["sign"] in ("positive", "nonnegative") else -1

        p = None
        y0 = None
        for _ in range(200):
            p = _sample_parameters(mod, entry, rng)
            if p is None:
                break
            y = rng.uniform(-2, 2, len(mod.STATE))
            if np.all(margins(0.0, y, p) > 0):
                y0 = y
                break
        if p is None or y0 is None:
            lines.append(f"{key}: no starting point found")
            continue
        ran = True

        def leave(t, y, p=p, margins=margins):
            return float(np.min(margins(t, y, p)))

        leave.terminal = True
        T = 2 * _period(mod, p)
        sol = _integrate(mod, p, 0.0, T, y0, events=leave)
        t_end = sol.t[-1]
        ts = np.linspace(0, t_end, 300)[:-1] if t_end > 0 else np.array([0.0])
        ys = sol.sol(ts).T
        vals = np.asarray(F(ts, ys, p, **sym), dtype=float)
        ders = np.asarray(dF(ts, ys, p, **sym), dtype=float)
        steps = np.diff(vals) * want
        tol = 1e-9 * (1 + np.max(np.abs(vals)))
        mono = bool(np.all(steps >= -tol))
        sign_ok = bool(np.all(ders * want >= -1e-12 * (1 + np.max(np.abs(ders)))))
        ok = mono and sign_ok
        ok_all &= ok
        lines.append(f"{key} ({', '.join(reg['state'] + reg['params']) or 'everywhere'}): F "
                     f"{'increases' if want > 0 else 'decreases'} monotonically over "
                     f"{t_end:.3g} time units: {'yes' if mono else 'NO'}; derivative sign "
                     f"{'as claimed' if sign_ok else 'VIOLATED'}")
    if entry.get("cases"):
        for line, ok in _lyapunov_cases(mod, entry, rng, F, dF, sym):
            lines.append(line)
            if ok is not None:
                ran = True
                ok_all &= ok
    if not ran:
        return Check(cid, "lyapunov", None, "; ".join(lines) or "no region with a definite sign")
    return Check(cid, "lyapunov", ok_all, "; ".join(lines))


def _monotone(mod, p, y0, margins, F, dF, sym, want):
    """Integrate from y0 while ``margins`` stay positive; whether F is monotone (direction
    ``want``) and dF has that sign on the way; and the time spent."""
    def leave(t, y):
        return float(np.min(margins(t, y, p)))

    leave.terminal = True
    sol = _integrate(mod, p, 0.0, 2 * _period(mod, p), y0, events=leave)
    t_end = sol.t[-1]
    ts = np.linspace(0, t_end, 300)[:-1] if t_end > 0 else np.array([0.0])
    ys = sol.sol(ts).T
    vals = np.asarray(F(ts, ys, p, **sym), dtype=float)
    ders = np.asarray(dF(ts, ys, p, **sym), dtype=float)
    tol = 1e-9 * (1 + np.max(np.abs(vals)))
    mono = bool(np.all(np.diff(vals) * want >= -tol))
    sign_ok = bool(np.all(ders * want >= -1e-12 * (1 + np.max(np.abs(ders)))))
    return mono, sign_ok, t_end


def _lyapunov_cases(mod, entry, rng, F, dF, sym):
    """Monotonicity on each interval of the split parameter where the sign is definite
    (parameters may lie outside the physical region: the sign statement is algebraic)."""
    cases = entry["cases"]
    names = list(mod.PARAMETERS)
    k = names.index(cases["parameter"])
    bounds_fn = getattr(mod, entry["functions"]["cases"])
    out = []
    for i, signs in enumerate(cases["signs"]):
        for j, sign in enumerate(signs):
            if sign not in ("positive", "negative"):
                continue
            split = _margins_fn(mod, entry["functions"][f"split{j}"], sym)
            want = 1 if sign == "positive" else -1
            done = False
            for _ in range(200):
                p = np.array([rng.uniform(0.05, 0.95) if n in ("mu",) else rng.uniform(0.1, 1.5)
                              for n in names])
                for name, v in entry.get("when", {}).items():
                    p[names.index(name)] = v
                with np.errstate(all="ignore"):
                    if "assume" in entry["functions"]:
                        a = np.asarray(getattr(mod, entry["functions"]["assume"])(
                            0.0, np.zeros(len(mod.STATE)), p, **sym))
                        if not np.all(a > 0):
                            continue
                    b = np.atleast_1d(np.asarray(bounds_fn(0.0, np.zeros(len(mod.STATE)), p,
                                                           **sym), dtype=float))
                n_int = len(cases["signs"])
                lo = b[i - 1] if i > 0 else (b[0] - 1.0 if len(b) else -1.0)
                hi = b[i] if i < n_int - 1 else (b[-1] + 1.0 if len(b) else 1.0)
                if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
                    continue
                p[k] = lo + (hi - lo) * rng.uniform(0.2, 0.8)
                y0 = rng.uniform(-2, 2, len(mod.STATE))
                if not np.all(split(0.0, y0, p) > 0):
                    continue
                mono, sign_ok, t_end = _monotone(mod, p, y0, split, F, dF, sym, want)
                label = f"case {i + 1} ({cases['parameter']} = {p[k]:.3g}), {cases['splits'][j]}"
                out.append((f"{label}: F {'increases' if want > 0 else 'decreases'} "
                            f"monotonically over {t_end:.3g}: {'yes' if mono else 'NO'}; "
                            f"derivative sign {'as claimed' if sign_ok else 'VIOLATED'}",
                            mono and sign_ok))
                done = True
                break
            if not done:
                out.append((f"case {i + 1}, {cases['splits'][j]}: no starting point", None))
    return out


def _involution(cid, mod, entry, rng) -> Check:
    mp = getattr(mod, entry["functions"]["map"])
    n = len(mod.STATE)
    p = _sample_parameters(mod, entry, rng)
    if p is None:
        return Check(cid, "involution", None, "no parameters found in the region")
    y0 = rng.uniform(-1, 1, n)
    t0, t1 = 0.3, 0.3 + 1.5 * _period(mod, p)

    def image(t, y, pp):
        out = np.asarray(mp(t, y, pp), dtype=float)
        return float(out[0]), out[1:1 + n], out[1 + n:]

    sol = _integrate(mod, p, t0, t1, y0, dense=False)
    y1 = sol.y[:, -1]
    s1, z1, q = image(t1, y1, p)
    s0, z0, _ = image(t0, y0, p)
    with np.errstate(all="ignore"):
        reg = np.asarray(mod.region(q), dtype=float)
    back = _integrate(mod, q, s1, s0, z1, dense=False)
    err = float(np.max(np.abs(back.y[:, -1] - z0)) / (1 + np.max(np.abs(z0))))
    tol = 1e-7
    note = "" if (not reg.size or np.all(reg > 0)) else " (mapped parameters outside the region)"
    return Check(cid, "involution", err <= tol,
                 f"forward {t1 - t0:.3g}, map, integrate the image back: relative error "
                 f"{err:.2e} (tolerance {tol:g}){note}")


def _density(cid, mod, entry, rng) -> Check:
    rho = getattr(mod, entry["functions"]["value"])
    sym = entry.get("symbols", {})
    n = len(mod.STATE)
    if n != 2:
        return Check(cid, "invariant_measure", None, "ensemble check implemented for 2-D states")
    p = _sample_parameters(mod, entry, rng)
    if p is None:
        return Check(cid, "invariant_measure", None, "no parameters found in the region")
    for _ in range(50):
        c = rng.uniform(-1, 1, n)
        r0 = float(np.asarray(rho(0.0, c, p, **sym)))
        if math.isfinite(r0) and abs(r0) < 50:
            break
    radius = 1e-4
    ang = np.linspace(0, 2 * math.pi, 64, endpoint=False)
    pts = c + radius * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    T = _period(mod, p)

    def f(t, Y):
        return mod.rhs(t, Y.reshape(-1, n), p).reshape(-1)

    sol = solve_raw(f, (0.0, T), np.concatenate([c, pts.reshape(-1)]), method="DOP853",
                    rtol=RTOL, atol=1e-14)
    end = sol.y[:, -1].reshape(-1, n)
    cen, ring = end[0], end[1:]

    def area(q):
        x, y = q[:, 0], q[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    a0, a1 = area(pts), area(ring)
    m0 = r0 * a0
    m1 = float(np.asarray(rho(T, cen, p, **sym))) * a1
    err = abs(m1 - m0) / abs(m0)
    tol = 1e-5
    return Check(cid, "invariant_measure", err <= tol,
                 f"rho*area of a circle of radius {radius:g} after one period: relative change "
                 f"{err:.2e} (area changed by a factor {a1 / a0:.4g}; tolerance {tol:g})")


def _growth_law(cid, mod, entry, rng, bind=None) -> Check:
    """The derived growth law against ``sleigh growth`` (sleigh.analysis.growth.fit_growth,
    the compiled RK8 of the integration core, 256 steps a period) from large speed at the
    claim's ``numeric`` point (``bind(params)`` gives the System): the period samples of |x|
    against (|x0|**n + n*c*tau)**(1/n)
    (n = m + 1; the straight line x0 + <g>*tau for linear growth; the mean over the last
    periods against the leading-order mean speed with drag). The expansion neglects a
    relative O(1/|x|): the check passes where the largest relative error is below
    :data:`GROWTH_TOL` / |x0| (docs/asymptotics.md)."""
    g = entry.get("growth") or {}
    point = dict(g.get("point") or {})
    if not point:
        return Check(cid, "growth_law", None, "the claim gives no numeric point")
    names, state = list(mod.PARAMETERS), list(mod.STATE)
    missing = [n for n in names + state if n not in point]
    if missing:
        return Check(cid, "growth_law", False, f"numeric: missing {', '.join(missing)}")
    p = np.array([float(point[n]) for n in names])
    y0 = np.array([float(point[n]) for n in state])
    periods = int(point.get("periods", 200))
    from sleigh.analysis.growth import fit_growth

    res = fit_growth(bind(dict(zip(names, p, strict=True))), y0, periods=periods,
                     method="rk8", steps_per_period=GROWTH_STEPS)
    tau = res.tau - res.tau[0]
    x = res.y[:, 0] * (1 if g.get("side", 1) > 0 else -1)
    if g.get("regime") == "translation":  # its derived values are the exponent alone
        return _translation(cid, state[0], x, res, periods, y0)
    values = np.asarray(getattr(mod, entry["functions"]["value"])(0.0, y0, p), dtype=float)
    k, pre, c = values[:3]
    x0 = abs(y0[0])
    tol = GROWTH_TOL / x0
    if g.get("drag"):
        want = values[3]
        got = res.mean if res.saturates else float(np.mean(x[-10:]))
        err = abs(abs(got) - want) / want
        tol = GROWTH_TOL / want
        return Check(cid, "growth_law", bool(err < tol),
                     f"{'limit cycle' if res.saturates else 'last 10 periods'}: mean "
                     f"{state[0]} {got:.6g}, derived leading-order mean {want:.6g} (relative "
                     f"error {err:.2g}, bound {tol:.2g} = {GROWTH_TOL}/mean)")
    if g.get("regime") == "linear":
        pred = x[0] + c * tau
        scale = np.maximum(np.abs(x), 1.0)
    else:
        n = round(1 / k)
        pred = (x[0] ** n + n * c * tau) ** (1 / n)
        scale = np.abs(pred)
    err = float(np.max(np.abs(x - pred) / scale))
    grew = abs(pred[-1] - pred[0]) / max(abs(pred[0]), 1.0)
    if grew < 2 * tol:
        return Check(cid, "growth_law", None, f"the derived law changes {state[0]} by "
                     f"{grew:.2g} (relative) over the run, within twice the bound {tol:.2g}: "
                     f"not a test; give more periods")
    return Check(cid, "growth_law", bool(err < tol),
                 f"{periods} periods from {state[0]} = {y0[0]:g}: {state[0]} {x[0]:.6g} -> "
                 f"{x[-1]:.6g}, derived law {pred[-1]:.6g}; largest relative error {err:.2g} "
                 f"(bound {tol:.2g} = {GROWTH_TOL}/|{state[0]}0|); exponent {k:.4g}, "
                 f"prefactor {pre:.6g}")


def _translation(cid, name, x, res, periods, y0) -> Check:
    """One momentum, the period map proved a translation x -> x + G: every period's gain
    equals the first one's, to TRANSLATION_TOL relative to max(1, |x|)."""
    gains = np.diff(x)
    if gains.size < 2:
        return Check(cid, "growth_law", None, "fewer than three periods sampled")
    G = gains[0]
    err = float(np.max(np.abs(gains - G) / np.maximum(np.abs(x[1:]), 1.0)))
    T = float(res.tau[1] - res.tau[0])
    return Check(cid, "growth_law", bool(err < TRANSLATION_TOL),
                 f"{periods} periods from {name} = {y0[0]:g}: every period's gain equals the "
                 f"first's, G = {G:.8g} (slope G/T = {G / T:.6g}), to {err:.2g} (bound "
                 f"{TRANSLATION_TOL:g}); exponent 1")


#: the largest change of a translation's gain over the run, relative to max(1, |x|): the
#: integration error of GROWTH_STEPS RK8 steps a period, summed over the periods
TRANSLATION_TOL = 1e-8
#: the relative error of the growth law allowed, times |x0|: the expansion neglects terms of
#: relative size O(1/|x|), so the bound is that size with the constant 1 (on the transverse
#: law the error measured is far below: 5e-3 from x0 = 5, 1.8e-3 from 10; docs/asymptotics.md)
GROWTH_TOL = 1.0
#: RK8 steps a period of the growth check (4 times the default: the slaving is fast at
#: large speed)
GROWTH_STEPS = 256

_CHECKS = {"first_integral": _first_integral, "invariant_relation": _invariant_relation,
           "lyapunov": _lyapunov,
           "involution": _involution, "invariant_measure": _density,
           "growth_law": _growth_law}


def claims_namespace(entry, form: str):
    """The generated dynamics module of a form and its claims module as one namespace
    (rhs, region, STATE, ... and the claim functions, CLAIMS, CLAIM_STATUS)."""
    mod = entry.module(form)
    if "claims_numpy" not in entry.data["forms"][form]:
        return mod
    claims = entry.module(form, "claims_numpy")
    return types.SimpleNamespace(**{**vars(mod), **vars(claims)})


def crosscheck(law: str, *, path=None, ids=None, seed: int = 1) -> list[Check]:
    """Numeric checks of every proved claim of ``law`` that has one (integrals, invariant
    relations, Lyapunov functions, involutions, densities), in every generated form."""
    entry = registry.find(law, path)
    out = []
    for form in entry.forms:
        mod = claims_namespace(entry, form)
        claims = getattr(mod, "CLAIMS", None)
        if claims is None:
            raise SleighError(f"{law} ({form}): the generated module has no CLAIMS; "
                              "run `sleigh generate`")
        for cid, c in claims.items():
            if ids is not None and cid not in ids:
                continue
            fn = _CHECKS.get(c["kind"])
            if fn is None:
                continue
            if c.get("takes_q"):
                out.append(Check(cid, c["kind"], None, "needs the configuration; not checked"))
                continue
            rng = np.random.default_rng([seed, sum(map(ord, cid))])
            extra = {}
            if c["kind"] == "growth_law":
                extra["bind"] = lambda params, form=form: System(
                    entry, form, entry.module(form), params, allow_unphysical=True)
            try:
                out.append(fn(cid, mod, c, rng, **extra))
            except (ValueError, FloatingPointError, ZeroDivisionError) as exc:
                out.append(Check(cid, c["kind"], False, f"numeric check raised {exc!r}"))
    return out


__all__ = ["Check", "claims_namespace", "crosscheck"]
