"""Claims about the flow itself: first integrals, invariant relations and invariant
measures (with the analysis of their singular sets).
"""

from __future__ import annotations

import sympy as sp

from derive.verify.context import (
    NOT_CHECKABLE,
    PROVED,
    REFUTED,
    Context,
    Frame,
    Result,
    _status,
    _takes_q,
    _time_name,
    show,
)


def check_first_integral(ctx: Context) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    ok, how = ctx.zero(dF)
    d = _time_name(ctx)
    fn = [("", [F], f"the first integral {sp.sstr(F)}", _takes_q(ctx.frame, [F]))]
    latex = [("F", F)]
    if ok:
        return Result(ctx.claim, PROVED, f"{d}({show(F)}) = 0 identically ({how})", fn,
                      latex=latex)
    if ok is False:
        return Result(ctx.claim, REFUTED, f"{d}({show(F)}) = {show(dF)}, not identically "
                      f"zero; {ctx.evidence({d + ' F': dF})}", latex=latex)
    return Result(ctx.claim, NOT_CHECKABLE, f"{d}F: {how}", latex=latex)


def _solve_on(ctx: Context, F) -> dict | None:
    """A substitution that puts ``F = 0``: F solved for a variable it is linear in."""
    num = sp.numer(sp.together(F))
    for v in (*ctx.frame.state, *ctx.frame.config):
        if not num.has(v):
            continue
        try:
            if sp.degree(num, v) != 1:
                continue
        except sp.PolynomialError:
            continue
        sol = sp.solve(num, v)
        if len(sol) == 1:
            return {v: sol[0]}
    return None


def check_invariant_relation(ctx: Context) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    on = _solve_on(ctx, F)
    fn = [("", [F], f"the invariant relation {sp.sstr(F)} = 0", _takes_q(ctx.frame, [F]))]
    if on is None:
        return Result(ctx.claim, NOT_CHECKABLE, f"cannot solve {show(F)} = 0 for a variable")
    (v, val), = on.items()
    r = sp.together(dF.xreplace(on))
    ok, how = ctx.zero(r)
    d = _time_name(ctx)
    if ok:
        return Result(ctx.claim, PROVED, f"{d}({show(F)}) = {show(dF)} vanishes on "
                      f"{v} = {show(val)} ({how})", fn, latex=[("F", F), ("dF", dF)])
    if ok is False:
        return Result(ctx.claim, REFUTED, f"on {v} = {show(val)}: {d}F = {show(r)}, not zero",
                      latex=[("F", F), ("dF", dF)])
    return Result(ctx.claim, NOT_CHECKABLE, how)


def singular_set(ctx_frame: Frame, rho, zero) -> list[dict]:
    """Factors of the denominator of ``rho`` in the state: each with whether its zero set
    is invariant and whether it is filled with fixed points."""
    num, den = sp.fraction(sp.together(rho))
    out = []
    for g, _e in sp.factor_list(den)[1]:
        if not g.free_symbols & set(ctx_frame.state):
            continue
        on = None
        gn = sp.numer(sp.together(g))
        for v in ctx_frame.state:
            if gn.has(v) and sp.degree(gn, v) == 1:
                on = {v: sp.solve(gn, v)[0]}
                break
        if on is None:
            out.append({"factor": g, "invariant": None, "fixed_points": None})
            continue
        inv = zero(sp.together(ctx_frame.flow_derivative(g).xreplace(on)))[0]
        fixed = all(zero(sp.together(f.xreplace(on)))[0] for f in ctx_frame.flow.values())
        out.append({"factor": g, "invariant": inv, "fixed_points": fixed, "on": on})
    return out


def check_invariant_measure(ctx: Context) -> Result:
    rho = ctx.parse(ctx.claim.get("expr"), "expr")
    L = ctx.frame.liouville(rho)
    ok, how = ctx.zero(L)
    fails, undecided, passes = [], [], []
    d = f"d rho/d{ctx.frame.time} + div(rho f)"
    if ok:
        passes.append(f"{d} = 0 identically ({how}) for rho = {show(rho)}")
    elif ok is False:
        fails.append(f"{d} = {show(L)}, not zero for rho = {show(rho)}")
    else:
        undecided.append(how)
    sing = singular_set(ctx.frame, rho, ctx.zero)
    for s in sing:
        g = show(s["factor"])
        if s["invariant"] is None:
            passes.append(f"singular on {g} = 0 (not analysed)")
            continue
        txt = f"singular on {g} = 0: {'invariant' if s['invariant'] else 'not invariant'}"
        if s["fixed_points"]:
            txt += ", filled with fixed points"
        passes.append(txt)
    want = [ctx.parse(x, f"singular[{i}]") for i, x in enumerate(ctx.claim.strings("singular"))]
    if want:
        got = [s["factor"] for s in sing]
        for w in want:
            if not any(sp.cancel(w / g).is_number for g in got):
                fails.append(f"the density is not singular on {show(w)} = 0")
        for s in sing:
            if not any(sp.cancel(w / s["factor"]).is_number for w in want):
                fails.append(f"the density is also singular on {show(s['factor'])} = 0")
            elif s["invariant"] is False:
                fails.append(f"{show(s['factor'])} = 0 is not invariant")
    if ctx.claim.get("fixed_points") is not None:
        filled = bool(sing) and all(s["fixed_points"] for s in sing)
        if filled != ctx.claim.get("fixed_points"):
            fails.append("the singular set is " + ("" if filled else "not ") +
                         "filled with fixed points")
    status, detail = _status(fails, undecided, passes)
    fn = [("", [rho], f"the invariant density {sp.sstr(rho)}", False)] if status == PROVED else []
    return Result(ctx.claim, status, detail, fn,
                  meta={"singular": [sp.sstr(s["factor"]) for s in sing]},
                  latex=[("rho", rho)])
