"""Lyapunov functions: the derivative along the flow, its sign on regions and the
intervals of a parameter on which the sign is definite (also used by equation claims).
"""

from __future__ import annotations

import sympy as sp

from derive.algebra import signs
from derive.errors import LawError
from derive.verify.context import PROVED, Context, Result, _as_list, _status, _takes_q, nice, show


def _regions(ctx: Context, target, fails, undecided, passes, what: str) -> list[dict]:
    meta = []
    for i, reg in enumerate(ctx.claim.get("regions") or []):
        (want, got), label = ctx.region_sign(target, reg, i)
        line = f"{what} on {label}: {got.describe()}"
        if got.sign == want:
            passes.append(line)
        elif got.sign == signs.UNDECIDED:
            undecided.append(line + f" (claimed {reg['sign']}; "
                             + "; ".join(got.cases[:4]) + ")")
        else:
            fails.append(line + f", not {reg['sign']}"
                         + (" (" + "; ".join(got.cases[:6]) + ")" if got.cases else ""))
        meta.append({
            "state": [str(r) for r in ctx.relations(_as_list(reg.get("state")),
                                                     f"regions[{i}].state")],
            "params": [str(r) for r in ctx.relations(_as_list(reg.get("params")),
                                                      f"regions[{i}].params")],
            "sign": reg["sign"], "verified": got.sign == want,
        })
    return meta


def _region_functions(ctx: Context) -> list:
    out = []
    for i, reg in enumerate(ctx.claim.get("regions") or []):
        rels = ctx.relations(_as_list(reg.get("state")), f"regions[{i}].state")
        prels = ctx.relations(_as_list(reg.get("params")), f"regions[{i}].params")
        margins = [r.margin for r in rels + prels] or [sp.Integer(1)]
        out.append((f"_region{i}", margins,
                    f"margins of region {i} (> 0 inside): {', '.join(map(str, rels + prels))}",
                    _takes_q(ctx.frame, margins)))
    return out


def _bound(ctx: Context, text: str, key: str):
    if text.strip() in ("oo", "+oo"):
        return None
    if text.strip() == "-oo":
        return None
    return ctx.parse(text, key)


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return sp.cancel(a - b) == 0


def _cases(ctx: Context, target, spec: dict, key: str):
    split = ctx.scope().get(spec["parameter"])
    if split not in ctx.params:
        raise LawError(f"{ctx.claim.at(key + '.parameter')}: {spec['parameter']!r} is not a "
                       "parameter")
    labels = spec.get("splits") or [spec.get("state")]
    state_cases = [ctx.relations([s], f"{key}.splits[{i}]") for i, s in enumerate(labels)]
    cases = signs.sign_cases(target, time=ctx.frame.time,
                             state=(*ctx.frame.state, *ctx.frame.config), params=ctx.params,
                             split=split, state_cases=state_cases, assumptions=ctx.assumptions)
    return split, labels, state_cases, cases


def _describe_cases(split, cases) -> list[str]:
    out = []
    for cs in cases:
        parts = ", ".join(f"{lab}: {s.sign}" for lab, s in cs.signs.items())
        out.append(f"{cs.interval(str(split))}: {parts}")
    return out


def check_lyapunov(ctx: Context) -> Result:
    F = ctx.parse(ctx.claim.get("expr"), "expr")
    dF = ctx.frame.flow_derivative(F)
    dFf = nice(dF) if sp.count_ops(dF) < 400 else dF
    fails, undecided, passes = [], [], []
    d = f"dF/d{ctx.frame.time}"
    passes.append(f"{d} = {show(dFf)}")
    latex = [("F", F), ("dF", dFf)]
    meta = {}
    if ctx.claim.get("derivative") is not None:
        printed = ctx.parse(ctx.claim.get("derivative"), "derivative")
        latex.append(("printed", printed))
        ok, how = ctx.zero(dF - printed)
        if ok:
            passes.insert(0, f"the printed derivative is right ({how})")
        elif ok is False:
            pt = ctx.point()
            fd = _finite_difference(ctx, F, pt)
            fails.insert(0, f"the printed derivative {show(printed)} differs from the derived "
                         f"one (difference {show(dF - printed)}); "
                         + ctx.evidence({"derived": dF, "printed": printed})
                         + f", finite difference of F along the flow = {fd:.10g}")
        else:
            undecided.append(f"printed derivative: {how}")
    meta["regions"] = _regions(ctx, dF, fails, undecided, passes, d)
    if ctx.claim.get("cases") is not None:
        spec = ctx.claim.get("cases")
        split, labels, _sc, cases = _cases(ctx, dF, spec, "cases")
        lines = _describe_cases(split, cases)
        passes.append("cases: " + " | ".join(lines))
        want = spec.get("expected", [])
        if want:
            mism = _compare_cases(ctx, cases, want, labels)
            if mism:
                fails.insert(0, "the cases differ from the claimed ones: " + mism)
            else:
                passes.insert(0, f"the {len(want)} claimed cases are the computed ones")
        meta["cases"] = lines
        case_fns = _case_functions(ctx, split, labels, _sc, cases)
        meta["cases_data"] = case_fns[1]
    else:
        case_fns = None
    if ctx.claim.get("grows_on") is not None:
        g = ctx.claim.get("grows_on")
        spec = {"parameter": g["parameter"], "splits": [g["state"]]}
        split, labels, _sc, cases = _cases(ctx, dF, spec, "grows_on")
        got = _positive_union(cases, labels[0])
        want = [(_bound(ctx, a, "grows_on.intervals"), _bound(ctx, b, "grows_on.intervals"))
                for a, b in g["intervals"]]
        text = " or ".join(_interval_text(split, a, b) for a, b in got) or "nowhere"
        if len(got) == len(want) and all(_same(a, c) and _same(b, e)
                                          for (a, b), (c, e) in zip(got, want, strict=True)):
            passes.insert(0, f"{d} > 0 on {labels[0]} for all {ctx.frame.time} exactly when "
                          f"{text}")
        elif any(s.sign == signs.UNDECIDED for cs in cases for s in cs.signs.values()):
            undecided.append(f"{d} > 0 on {labels[0]}: the engine could not decide every "
                             f"interval ({text} found)")
        else:
            fails.insert(0, f"{d} > 0 on {labels[0]} for all {ctx.frame.time} exactly when "
                         f"{text}, not as claimed")
        meta["grows_on"] = text
        if case_fns is None:
            case_fns = _case_functions(ctx, split, labels, _sc, cases)
            meta["cases_data"] = case_fns[1]
    status, detail = _status(fails, undecided, passes)
    fn = []
    if status == PROVED:
        fn = [("", [F], f"the Lyapunov function {sp.sstr(F)}", _takes_q(ctx.frame, [F])),
              ("_derivative", [dF], f"its derivative along the flow, {d}",
               _takes_q(ctx.frame, [dF]))]
        fn += _region_functions(ctx)
        if case_fns is not None:
            fn += case_fns[0]
    return Result(ctx.claim, status, detail, fn, meta=meta, latex=latex)


def _case_functions(ctx, split, labels, state_cases, cases):
    """Generated functions for the numeric check of the cases: the critical values of the
    split parameter (increasing) and the margins of each state case; and their metadata."""
    bounds = [cs.lower for cs in cases[1:]]
    fns = [("_cases", bounds or [sp.Integer(0)],
            f"the critical values of {split} between the cases, increasing", False)]
    for j, rels in enumerate(state_cases):
        fns.append((f"_split{j}", [r.margin for r in rels],
                    f"margins of the state case {labels[j]} (> 0 inside)", False))
    data = {"parameter": str(split), "splits": list(labels),
            "signs": [[cs.signs[lab].sign for lab in labels] for cs in cases]}
    return fns, data


def _interval_text(split, a, b) -> str:
    if a is None and b is None:
        return f"any {split}"
    if a is None:
        return f"{split} < {sp.sstr(b)}"
    if b is None:
        return f"{split} > {sp.sstr(a)}"
    return f"{sp.sstr(a)} < {split} < {sp.sstr(b)}"


def _positive_union(cases, label) -> list[tuple]:
    out = []
    for cs in cases:
        if cs.signs[label].sign != signs.POSITIVE:
            continue
        if out and _same(out[-1][1], cs.lower) and out[-1][1] is not None:
            out[-1] = (out[-1][0], cs.upper)
        else:
            out.append((cs.lower, cs.upper))
    return out


def _compare_cases(ctx, cases, want, labels) -> str:
    if len(cases) != len(want):
        return (f"{len(cases)} intervals computed, {len(want)} claimed")
    for i, (cs, w) in enumerate(zip(cases, want, strict=True)):
        lo = _bound(ctx, w["from"], f"cases.expected[{i}].from")
        up = _bound(ctx, w["to"], f"cases.expected[{i}].to")
        if not (_same(cs.lower, lo) and _same(cs.upper, up)):
            return f"interval {i + 1} is {cs.interval('x')}, claimed {w['from']} < x < {w['to']}"
        for lab in labels:
            if lab in w and cs.signs[lab].sign != signs.CLAIMABLE[w[lab]]:
                return (f"on interval {i + 1} the sign for {lab} is {cs.signs[lab].sign}, "
                        f"claimed {w[lab]}")
    return ""


def _finite_difference(ctx, F, pt) -> float:
    """(F(x + h f) - F(x - h f))/(2h) + F_t at ``pt``: the derivative along the flow
    without symbolic differentiation."""
    h = sp.Rational(1, 10**12)
    fr = ctx.frame
    vals = {v: sp.N(f.xreplace(pt), 40) for v, f in fr.all_flow.items()}
    plus = dict(pt)
    minus = dict(pt)
    for v, f in vals.items():
        plus[v] = pt[v] + h * f
        minus[v] = pt[v] - h * f
    plus[fr.time] = pt[fr.time] + h
    minus[fr.time] = pt[fr.time] - h
    return float(sp.N((F.xreplace(plus) - F.xreplace(minus)) / (2 * h), 40))
