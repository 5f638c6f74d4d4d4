"""Values of a CasADi instruction list that are equal by the laws of a commutative ring.

The generated rhs, Jacobian and divergence of a law each come with their own common
subexpressions, so the field the kernel integrates (:mod:`sleigh.tangent.casadi_step`)
computes some quantities several times, written as different sums: on a law with moving
points, the determinant of the velocities' linear system and its square, the inertia and
its products (docs/performance.md, "Equal values computed once"). CasADi's own ``cse`` only
merges expressions written the same way. :func:`equal_forms` gives each value a normal form
(a sum of monomials with exact rational coefficients over atoms: the inputs, and each
other operation of the normal forms of its operands), so that two values with the same
form are equal as functions of the inputs: the same terms and factors, in any order and
grouping. Products are not distributed over sums (a sum that is a factor is an atom), so
the forms stay as small as the expressions; some equal values are missed, none is merged
that is not equal. The values computed from the merged forms differ by rounding only.
"""

from __future__ import annotations

from fractions import Fraction


def equal_forms(instr) -> dict[int, int]:
    """``{slot: form}`` for every value of the instruction list ``instr``
    (:func:`sleigh.tangent.c_emitter.instructions`): two slots have the same form only where
    their values are equal by the ring's laws (commutativity, associativity, the
    distribution of constant coefficients, cancellation of equal terms)."""
    intern: dict = {}

    def iid(key) -> int:
        return intern.setdefault(key, len(intern))

    one = Fraction(1)

    def atom(f: dict) -> int:
        """A form as one atom: itself where it is a lone atom, else the whole sum."""
        if len(f) == 1:
            ((mono, c),) = f.items()
            if c == 1 and len(mono) == 1 and mono[0][1] == 1:
                return mono[0][0]
        return iid(("sum", tuple(sorted(f.items()))))

    def of_atom(a: int) -> dict:
        return {((a, 1),): one}

    def add(f: dict, g: dict, sign: int = 1) -> dict:
        out = dict(f)
        for m, c in g.items():
            s = out.get(m, 0) + sign * c
            if s == 0:
                out.pop(m, None)
            else:
                out[m] = s
        return out

    def term(f: dict) -> tuple:
        """``(monomial, coefficient)`` of a form, a sum of several terms as one atom."""
        if not f:
            return (), Fraction(0)
        if len(f) == 1:
            ((m, c),) = f.items()
            return m, c
        return ((atom(f), 1),), one

    def mul(f: dict, g: dict) -> dict:
        (ma, ca), (mb, cb) = term(f), term(g)
        if ca * cb == 0:
            return {}
        powers = dict(ma)
        for a, e in mb:
            powers[a] = powers.get(a, 0) + e
        mono = tuple(sorted((a, e) for a, e in powers.items() if e != 0))
        return {mono: ca * cb}

    def inv(f: dict) -> dict:
        m, c = term(f)
        if c == 0:  # 1/0: an atom of its own
            return of_atom(iid(("inv", atom(f))))
        return {tuple((a, -e) for a, e in m): 1 / c}

    form: dict[int, dict] = {}
    for op, ins, outs, const in instr:
        if op == "OP_OUTPUT":
            continue
        o = outs[0]
        f = [] if op in ("OP_CONST", "OP_INPUT") else [form[v] for v in ins]
        if op == "OP_CONST":
            form[o] = {(): Fraction(const)} if const != 0 else {}
        elif op == "OP_INPUT":
            form[o] = of_atom(iid(("in", ins[0], ins[1])))
        elif op == "OP_ADD":
            form[o] = add(f[0], f[1])
        elif op == "OP_SUB":
            form[o] = add(f[0], f[1], -1)
        elif op == "OP_NEG":
            form[o] = {m: -c for m, c in f[0].items()}
        elif op == "OP_TWICE":
            form[o] = {m: 2 * c for m, c in f[0].items()}
        elif op == "OP_MUL":
            form[o] = mul(f[0], f[1])
        elif op == "OP_SQ":
            form[o] = mul(f[0], f[0])
        elif op == "OP_DIV":
            form[o] = mul(f[0], inv(f[1]))
        elif op == "OP_INV":
            form[o] = inv(f[0])
        elif op == "OP_ASSIGN":
            form[o] = f[0]
        else:  # any other operation: an atom of the forms of its operands, in their order
            form[o] = of_atom(iid((op, *[atom(g) for g in f])))
    return {o: iid(("form", tuple(sorted(f.items())))) for o, f in form.items()}
