"""Involutions (maps of state, time and parameters that carry solutions to solutions)
and averages over one period in closed form.
"""

from __future__ import annotations

import sympy as sp

from derive.algebra import averages
from derive.errors import LawError
from derive.verify.context import NOT_CHECKABLE, PROVED, REFUTED, Context, Result, _status, show


def check_involution(ctx: Context) -> Result:
    fr = ctx.frame
    mp = ctx.claim.get("map")
    scope = ctx.scope()
    variables = (*fr.state, *fr.config)
    amap, pmap = {}, {}
    tmap = fr.time
    for name, text in mp.items():
        e = ctx.parse(text, f"map.{name}")
        sym = scope.get(name)
        if sym == fr.time:
            tmap = e
        elif sym in variables:
            amap[sym] = e
        elif sym in fr.params or sym in fr.sub:
            pmap[sym] = e
        else:
            raise LawError(f"{ctx.claim.at('map.' + name)}: {name!r} is not a state, "
                           "configuration or time variable or a parameter")
    sigma = sp.diff(tmap, fr.time)
    if sigma not in (1, -1) or sp.diff(tmap, fr.time, 2) != 0 or \
            (tmap - sigma * fr.time).free_symbols & set(variables):
        raise LawError(f"{ctx.claim.at('map')}: the time must map to +-{fr.time} + constant")
    use = list(fr.state) + [v for v in fr.config if v in amap]
    full = {v: amap.get(v, v) for v in use}
    sub = {**full, fr.time: tmap, **pmap}
    fails, undecided, passes = [], [], []
    for v in use:
        lhs = fr.flow_derivative(full[v]) / sigma
        rhs = fr.all_flow[v].xreplace(sub)
        ok, how = ctx.zero(lhs - rhs)
        if ok:
            passes.append(f"d{v}' /d{fr.time}' = f(mapped) ({how})")
        elif ok is False:
            fails.append(f"for {v}: d({show(full[v])})/d({show(tmap)}) = {show(lhs)} but the "
                         f"system gives {show(rhs)}; " + ctx.evidence({"lhs": lhs, "rhs": rhs}))
        else:
            undecided.append(how)
    desc = ", ".join(f"{k} -> {sp.sstr(v)}" for k, v in {**amap, fr.time: tmap, **pmap}.items()
                     if k != v)
    passes.insert(0, f"map {desc}")
    status, detail = _status(fails, undecided, passes)
    fn = []
    meta = {"map": {str(k): sp.sstr(v) for k, v in sub.items()}}
    latex = [(sp.latex(k) + r" \mapsto", v) for k, v in {**amap, fr.time: tmap, **pmap}.items()
             if k != v]
    if status == PROVED:
        exprs = [tmap] + [full[v] for v in fr.state]
        exprs += [pmap.get(p, p) for p in fr.system.parameters]
        fn = [("_map", exprs, "the map: (time, state..., parameters...) of the image",
               False)]
    return Result(ctx.claim, status, detail, fn, meta=meta,
                  latex=[(sp.Symbol(n), v) for n, v in latex])


def check_average(ctx: Context) -> Result:
    fr = ctx.frame
    if fr.period is None:
        return Result(ctx.claim, NOT_CHECKABLE, "the law has no period")
    e = ctx.parse(ctx.claim.get("expr"), "expr")
    closed = ctx.parse(ctx.claim.get("closed_form"), "closed_form")
    mean = averages.mean(e, fr.time, fr.period, ctx.charts)
    ok, how = ctx.zero(mean - closed)
    num = _numeric_mean(ctx, e, closed)
    latex = [("mean", mean), ("closed", closed)]
    fn = [("", [closed], f"the mean over a period of {sp.sstr(e)}", False)]
    shown = show(mean) if sp.count_ops(mean) < 25 else "the mean computed in closed form"
    if ok:
        return Result(ctx.claim, PROVED, f"<{show(e)}> = {shown}, equal to the closed form "
                      f"{show(closed)} ({how}); {num}", fn, latex=latex)
    if ok is False:
        return Result(ctx.claim, REFUTED, f"<{show(e)}> = {show(mean)}, not the closed form "
                      f"{show(closed)}; {num}", latex=latex)
    return Result(ctx.claim, NOT_CHECKABLE, f"{how}; {num}", latex=latex)


def _numeric_mean(ctx, e, closed) -> str:
    import mpmath

    fr = ctx.frame
    pt = ctx.point()
    T = float(sp.N(fr.period.xreplace(pt)))
    f = sp.lambdify(fr.time, e.xreplace({k: v for k, v in pt.items() if k != fr.time}), "mpmath")
    q = mpmath.quad(f, [0, T / 4, T / 2, 3 * T / 4, T]) / T
    cf = float(sp.N(closed.xreplace(pt), 20))
    shown = ", ".join(f"{s}={float(v):.4g}" for s, v in pt.items() if s != fr.time
                      and e.has(s) or closed.has(s))
    return f"quadrature at {shown}: {float(q):.12g}, closed form {cf:.12g}"
