"""Readable forms of derived expressions, for people (``sleigh derive``, reports).

Nothing here changes what is derived or generated: these are presentation rewrites, each
an identity, chosen only where it shortens the expression. They are cheap and targeted
(linear in the size of the expression) so that ``sleigh derive`` stays fast on laws of
several points; ``simplify()`` on whole right-hand sides would take minutes.
"""

from __future__ import annotations

import functools

import sympy as sp

#: above this many operations only the linear-time rewrites are applied
FACTOR_BUDGET = 80

#: an expression of more nodes than this is shown as derived, without rewrites: they compare
#: candidate sizes (count_ops) once per angle and per sum, minutes on a law of 60 harmonics
#: (sums of thousands of terms), and shorten nothing a reader could take in. The largest
#: expression of a shipped law has under 1000 nodes; benchmarks/laws/five_points.toml 1500.
READABLE_NODES = 5000


def _more_nodes_than(e: sp.Expr, limit: int) -> bool:
    """True once ``e`` has more than ``limit`` nodes; stops counting there."""
    for n, _ in enumerate(sp.preorder_traversal(e)):
        if n >= limit:
            return True
    return False


@functools.lru_cache(maxsize=4096)
def _size(e: sp.Expr) -> int:
    """count_ops of ``e``, remembered: the rewrites below compare the same (large) sums
    many times, and counting asks sympy's assumptions about every term."""
    return sp.count_ops(e, visual=False)


def _even_power(f: sp.Expr, func) -> tuple[sp.Expr, int] | None:
    """(angle, n) when ``f`` is func(angle)**(2n), n >= 1."""
    if f.is_Pow and isinstance(f.base, func) and f.exp.is_Integer and f.exp > 0 and f.exp % 2 == 0:
        return f.base.args[0], int(f.exp) // 2
    return None


def _angles_squared(add: sp.Add) -> set:
    """Angles a with both sin(a)**2k and cos(a)**2k factors among the terms of ``add``."""
    found = {sp.sin: set(), sp.cos: set()}
    for term in add.args:
        for f in sp.Mul.make_args(term):
            for func in (sp.sin, sp.cos):
                hit = _even_power(f, func)
                if hit:
                    found[func].add(hit[0])
    return found[sp.sin] & found[sp.cos]


def _replace_square(add: sp.Add, angle, func, other) -> sp.Expr:
    """``add`` with func(angle)**2 = 1 - other(angle)**2 in every term, distributed over
    that factor only (c*cos**2 -> c - c*sin**2), so that like terms merge."""
    sq = func(angle) ** 2
    out = []
    for term in add.args:
        factors = sp.Mul.make_args(term)
        power = next((_even_power(f, func) for f in factors
                      if _even_power(f, func) and _even_power(f, func)[0] == angle), None)
        if power is None:
            out.append(term)
            continue
        rest = sp.Mul(*(f for f in factors if _even_power(f, func) != power))
        rest *= sq ** (power[1] - 1)
        out.append(rest - rest * other(angle) ** 2)
    return sp.Add(*out)


def pythagoras(expr: sp.Expr) -> sp.Expr:
    """Apply sin(a)**2 + cos(a)**2 = 1 in every sum, for every angle a (compound angles
    such as 3*Omega*t or A*sin(Omega*t) included), wherever it shortens the sum:
    ``m_3*r**2*sin(3*Omega*t)**2 + m_3*r**2*cos(3*Omega*t)**2`` becomes ``m_3*r**2``.
    Bottom-up, one pass over the tree."""
    memo: dict = {}

    def walk(e):
        if e.is_Atom:
            return e
        if e in memo:
            return memo[e]
        args = [walk(a) for a in e.args]
        new = e.func(*args) if any(a is not b for a, b in zip(args, e.args, strict=True)) else e
        if new.is_Add:
            for angle in sorted(_angles_squared(new), key=sp.default_sort_key):
                best, size = new, _size(new)
                for func, other in ((sp.cos, sp.sin), (sp.sin, sp.cos)):
                    cand = _replace_square(new, angle, func, other)
                    s = _size(cand)
                    if s < size:
                        best, size = cand, s
                new = best
                if not new.is_Add:
                    break
        memo[e] = new
        return new

    return walk(sp.sympify(expr))


#: coefficients with more terms than this are left as they are by :func:`collect`
COLLECT_TERMS = 12


def collect(expr: sp.Expr, variables) -> sp.Expr:
    """In every sum, group the terms by their part in ``variables`` (state, time) and factor
    each coefficient, a function of the parameters alone, where that shortens the sum:
    ``J - mu**2*sin(tau)**2 + mu*sin(tau)**2`` becomes ``J + mu*(1 - mu)*sin(tau)**2``."""
    variables = set(variables)
    memo: dict = {}

    def split(term):
        coeff, mono = [], []
        for f in sp.Mul.make_args(term):
            (mono if f.free_symbols & variables else coeff).append(f)
        return sp.Mul(*coeff), sp.Mul(*mono)

    def walk(e):
        if e.is_Atom:
            return e
        if e in memo:
            return memo[e]
        args = [walk(a) for a in e.args]
        new = e.func(*args) if any(a is not b for a, b in zip(args, e.args, strict=True)) else e
        if new.is_Add:
            groups: dict = {}
            for term in new.args:
                c, mono = split(term)
                groups.setdefault(mono, []).append(c)
            if any(len(cs) > 1 for cs in groups.values()):
                out = []
                for mono, cs in groups.items():
                    c = sp.Add(*cs)
                    if 1 < len(cs) <= COLLECT_TERMS:
                        f = sp.factor(c)
                        c = f if _size(f) <= _size(c) else c
                    out.append(c * mono)
                cand = sp.Add(*out)
                if _size(cand) < _size(new):
                    new = cand
        memo[e] = new
        return new

    return walk(sp.sympify(expr))


def readable(expr: sp.Expr, variables=()) -> sp.Expr:
    """A short form of ``expr`` for display: Pythagorean identities in every sum, common
    factors pulled out of sums, coefficients of the ``variables`` collected and factored,
    and, for small expressions, the factored rational normal form when it is shorter.
    Always an identity. An expression of more than READABLE_NODES nodes is returned as it
    is."""
    if _more_nodes_than(sp.sympify(expr), READABLE_NODES):
        return sp.sympify(expr)
    e = pythagoras(expr)
    if variables:
        e = collect(e, variables)
    best, best_size = e, _size(e)
    cands = [sp.factor_terms(e, radical=False)]
    if best_size <= FACTOR_BUDGET:
        cands.append(sp.factor(sp.cancel(sp.together(e))))
    for c in cands:
        size = _size(c)
        if size < best_size:
            best, best_size = c, size
    return best


_TEX_ESCAPES = {"\\": r"\backslash{}", "_": r"\_", "$": r"\$", "%": r"\%", "&": r"\&",
                "#": r"\#", "{": r"\{", "}": r"\}", "^": r"\^{}", "~": r"\~{}"}


def tex_text(text: str) -> str:
    """Plain text as a LaTeX ``\\text{...}`` group, special characters escaped."""
    return r"\text{" + "".join(_TEX_ESCAPES.get(ch, ch) for ch in " ".join(text.split())) + "}"


def format_system(law, system, *, latex: bool = False) -> str:
    """The derived system of one form as text, one equation a line: the right-hand sides,
    the velocities, the configuration equations, the divergence, the period and the
    physical region, each in :func:`readable` form. With ``latex`` every line is a LaTeX
    formula (math mode, without delimiters; plain words in ``\\text{}``)."""
    variables = (*system.state, system.time, *system.configuration_state)

    def show(e):
        e = readable(e, variables)
        return sp.latex(e) if latex else sp.sstr(e)

    t = system.time
    names = lambda syms: ", ".join(map(str, syms))  # noqa: E731
    if latex:
        tex = lambda syms: ", ".join(sp.latex(s) for s in syms)  # noqa: E731
        lines = [tex_text(f"{law.name} ({system.form}): {law.summary}"),
                 rf"\text{{state }} ({tex(system.state)}),\ \text{{time }} {sp.latex(t)},\ "
                 rf"\text{{parameters }} ({tex(system.parameters)})"]
        d = lambda v: rf"\frac{{d{sp.latex(v)}}}{{d{sp.latex(t)}}}"  # noqa: E731
        name = lambda k: sp.latex(sp.Symbol(k))  # noqa: E731
        div, period = r"\operatorname{div}", r"\text{period}"
    else:
        lines = [f"{law.name} ({system.form}): {' '.join(law.summary.split())}",
                 f"state ({names(system.state)}), time {t}, "
                 f"parameters ({names(system.parameters)})"]
        d = lambda v: f"d{v}/d{t}"  # noqa: E731
        name = str
        div, period = "div", "period"
    indent = "" if latex else "  "
    for v, e in zip(system.state, system.rhs, strict=True):
        lines.append(f"{indent}{d(v)} = {show(e)}")
    for k, e in system.velocities.items():
        lines.append(f"{indent}{name(k)} = {show(e)}")
    for v, e in zip(system.configuration_state, system.configuration, strict=True):
        lines.append(f"{indent}{d(v)} = {show(e)}")
    lines.append(f"{indent}{div} = {show(system.divergence)}")
    if system.period is not None:
        lines.append(f"{indent}{period} = {show(system.period)}")
    for c in system.region:
        rel = (">" if c.strict else r"\geq") if latex else (">" if c.strict else ">=")
        if latex:
            lines.append(rf"{sp.latex(c.expr)} {rel} 0 \quad {tex_text('(physical: ' + c.origin + ')')}")
        else:
            lines.append(f"  physical: {c}   ({c.origin})")
    return "\n".join(lines)
