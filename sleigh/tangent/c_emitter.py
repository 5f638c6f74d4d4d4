"""The C emitter of the compiled period map: the instruction list of the CasADi RK8 step
(:mod:`sleigh.tangent.casadi_step`) written out as C on GCC vectors of ``LANES``
trajectories, with the time/parameter part hoisted into a table, inside a driver with the
casadi external calling convention (see :mod:`sleigh.tangent.compiled` for the whole
design)."""

from __future__ import annotations

from sleigh.core.errors import SleighError
from sleigh.tangent.base import KMAX
from sleigh.tangent.casadi_step import field_function, step_function

LANES = 4  # trajectories per GCC vector (one AVX2 register: measured in docs/performance.md)
#: independent groups of lanes interleaved in one call: one, since two gained nothing
#: measurable and doubled the table a period reads (docs/performance.md, "The kernel")
GROUPS = 1


class UnsupportedOperation(SleighError):
    """The step function uses an operation the C emitter does not translate."""


_BINARY = {"OP_ADD": "+", "OP_SUB": "-", "OP_MUL": "*", "OP_DIV": "/"}
_LIBM1 = {"OP_EXP": "exp", "OP_LOG": "log", "OP_TAN": "tan", "OP_ASIN": "asin",
          "OP_ACOS": "acos", "OP_ATAN": "atan", "OP_SINH": "sinh", "OP_COSH": "cosh",
          "OP_TANH": "tanh", "OP_ASINH": "asinh", "OP_ACOSH": "acosh", "OP_ATANH": "atanh",
          "OP_FLOOR": "floor", "OP_CEIL": "ceil", "OP_ERF": "erf", "OP_LOG1P": "log1p",
          "OP_EXPM1": "expm1"}
_LIBM2 = {"OP_POW": "pow", "OP_CONSTPOW": "pow", "OP_ATAN2": "atan2", "OP_FMOD": "fmod",
          "OP_HYPOT": "hypot", "OP_COPYSIGN": "copysign", "OP_FMIN": "fmin",
          "OP_FMAX": "fmax"}
_CMP = {"OP_LT": "<", "OP_LE": "<=", "OP_EQ": "==", "OP_NE": "!="}

PRELUDE = r"""
#include <math.h>
#include <stdlib.h>
#include <string.h>
#define W @LANES@
typedef double vd __attribute__((vector_size(W * 8)));
typedef long long vl __attribute__((vector_size(W * 8)));
#define ALWAYS static inline __attribute__((always_inline))
ALWAYS vd vbc(double c) { vd r; for (int l = 0; l < W; ++l) r[l] = c; return r; }
ALWAYS vd vsel(vl m, vd a, vd b) { return (vd)((m & (vl)a) | (~m & (vl)b)); }
ALWAYS vd vabs(vd x) { return (vd)((vl)x & 0x7fffffffffffffffLL); }
ALWAYS vd vsqrt(vd x) { vd r; for (int l = 0; l < W; ++l) r[l] = __builtin_sqrt(x[l]); return r; }
ALWAYS vd vtrue(vl m) { return vsel(m, vbc(1.0), vbc(0.0)); }
ALWAYS vd vsign(vd x) { return vsel(x > 0, vbc(1.0), vsel(x < 0, vbc(-1.0), x)); }
#define LIBM1(f, x) ({ vd r_, x_ = (x); for (int l = 0; l < W; ++l) r_[l] = f(x_[l]); r_; })
#define LIBM2(f, x, y) ({ vd r_, x_ = (x), y_ = (y); \
    for (int l = 0; l < W; ++l) r_[l] = f(x_[l], y_[l]); r_; })

/* sin x and cos x on vectors from one reduction: x = k pi/2 + r, |r| <= pi/4 (Cody-Waite,
   fdlibm constants), then fdlibm's __kernel_sin / __kernel_cos polynomials, both of which a
   lone sine or cosine needs too (the quadrant picks one); lanes with |x| > 1e6 use libm. */
ALWAYS void vsincos_pair(vd x, vd* sn, vd* cs) {
    const double M = 6755399441055744.0; /* 1.5 * 2**52: rounds to the nearest integer */
    vd k = (x * 6.36619772367581382433e-01 + M) - M;
    vd r = x - k * 1.57079632673412561417e+00;
    r = r - k * 6.07710050630396597660e-11;
    r = r - k * 2.02226624871116645580e-21;
    vl q = __builtin_convertvector(k, vl);
    vd z = r * r;
    vd s = r + (z * r) * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03
        + z * (-1.98412698298579493134e-04 + z * (2.75573137070700676789e-06
        + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
    vd hz = 0.5 * z, w = 1.0 - hz;
    vd c = w + (((1.0 - w) - hz) + (z * z) * (4.16666666666666019037e-02
        + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
        + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
        + z * -1.13596475577881948265e-11))))));
    vd u = vsel((q & 1) != 0, c, s), v = vsel((q & 1) != 0, s, c);
    u = vsel((q & 2) != 0, -u, u);
    v = vsel(((q + 1) & 2) != 0, -v, v);
    vl big = vabs(x) > 1e6, any = big;
    for (int l = 1; l < W; ++l) any[0] |= big[l];  /* branch-free: one test below */
    if (__builtin_expect(any[0] != 0, 0))
        for (int l = 0; l < W; ++l)
            if (big[l]) { u[l] = sin(x[l]); v[l] = cos(x[l]); }
    *sn = u;
    *cs = v;
}
ALWAYS vd vsin(vd x) { vd s, c; vsincos_pair(x, &s, &c); return s; }
ALWAYS vd vcos(vd x) { vd s, c; vsincos_pair(x, &s, &c); return c; }
ALWAYS vd vload(const double* p) { vd v; memcpy(&v, p, sizeof v); return v; }
ALWAYS void vstore(double* p, vd v) { memcpy(p, &v, sizeof v); }
"""


def _expression(op, a, ins, const):
    """The C expression of one CasADi instruction on vectors (``a``: operand names)."""
    if op == "OP_ASSIGN":
        return a[0]
    if op in _BINARY:
        return f"{a[0]} {_BINARY[op]} {a[1]}"
    if op == "OP_NEG":
        return f"-{a[0]}"
    if op == "OP_SQ":
        return f"{a[0]} * {a[0]}"
    if op == "OP_TWICE":
        return f"{a[0]} + {a[0]}"
    if op == "OP_INV":
        return f"1.0 / {a[0]}"
    if op == "OP_SQRT":
        return f"vsqrt({a[0]})"
    if op == "OP_SIN":
        return f"vsin({a[0]})"
    if op == "OP_COS":
        return f"vcos({a[0]})"
    if op == "OP_FABS":
        return f"vabs({a[0]})"
    if op == "OP_SIGN":
        return f"vsign({a[0]})"
    if op in ("OP_POW", "OP_CONSTPOW") and ins[1] in const \
            and float(const[ins[1]]).is_integer() and abs(const[ins[1]]) <= 16:
        return _int_power(a[0], int(const[ins[1]]))
    if op in _LIBM1:
        return f"LIBM1({_LIBM1[op]}, {a[0]})"
    if op in _LIBM2:
        return f"LIBM2({_LIBM2[op]}, {a[0]}, {a[1]})"
    if op in _CMP:
        return f"vtrue({a[0]} {_CMP[op]} {a[1]})"
    if op == "OP_NOT":
        return f"vtrue({a[0]} == 0)"
    if op == "OP_AND":
        return f"vtrue(({a[0]} != 0) & ({a[1]} != 0))"
    if op == "OP_OR":
        return f"vtrue(({a[0]} != 0) | ({a[1]} != 0))"
    if op == "OP_IF_ELSE_ZERO":
        return f"vsel({a[0]} != 0, {a[1]}, vbc(0.0))"
    raise UnsupportedOperation(f"compiled backend: CasADi operation {op} is not supported; "
                               "use backend='numpy'")


def instructions(fn) -> list[tuple]:
    """A CasADi SX function's instruction list: ``(op, inputs, outputs, constant)`` with
    ``op`` the name of the operation (``"OP_ADD"``, ...) and ``constant`` the value of an
    ``OP_CONST``, else None."""
    import casadi as ca

    opname = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
    out = []
    for k in range(fn.n_instructions()):
        op = opname.get(fn.instruction_id(k), str(fn.instruction_id(k)))
        out.append((op, list(fn.instruction_input(k)), list(fn.instruction_output(k)),
                    float(fn.instruction_constant(k)) if op == "OP_CONST" else None))
    return out


#: the largest integer multiple of an angle whose sine and cosine are made by rotation
#: from those of the angle (see :func:`_angle_multiples`)
MAX_MULTIPLE = 8


def _angle_multiples(instr) -> dict:
    """The sines and cosines of integer multiples of one angle, ``sin(k u)`` and ``cos(k u)``
    with ``1 <= |k| <= MAX_MULTIPLE`` (``k u`` written as ``u + u``, ``2 * u``, ``3 * u``,
    ``-u``, ...), where one angle ``u`` has at least two of them: ``{u: {slot: (func, k)}}``.
    Such a family is made from one reduction of ``u`` (``vsincos_pair``) and the rotation
    ``sin((k+1)u) = sin(ku) cos u + cos(ku) sin u``, ``cos((k+1)u) = cos(ku) cos u -
    sin(ku) sin u``: a law whose points move at harmonics of one frequency (the benchmark
    law's sin, cos of Omega t, 2 Omega t, 3 Omega t) pays one reduction and a few products a
    stage time instead of a sine or cosine per harmonic, which were half of its table's
    time (docs/performance.md, "The kernel"). The values differ from the direct ones by
    rounding only."""
    const = {outs[0]: c for op, _i, outs, c in instr if op == "OP_CONST"}
    mult: dict[int, tuple[int, float]] = {}  # slot -> (angle, k): the slot is k * angle

    def of(v):
        return mult.get(v, (v, 1.0))

    families: dict[int, dict[int, tuple[str, int]]] = {}
    for op, ins, outs, _c in instr:
        if op in ("OP_OUTPUT", "OP_CONST", "OP_INPUT"):
            continue
        o = outs[0]
        if op == "OP_TWICE" or (op == "OP_ADD" and ins[0] == ins[1]):
            b, k = of(ins[0])
            mult[o] = (b, 2 * k)
        elif op == "OP_NEG":
            b, k = of(ins[0])
            mult[o] = (b, -k)
        elif op == "OP_MUL" and (ins[0] in const) != (ins[1] in const):
            c, v = (ins[0], ins[1]) if ins[0] in const else (ins[1], ins[0])
            b, k = of(v)
            mult[o] = (b, const[c] * k)
        elif op in ("OP_SIN", "OP_COS") and ins[0] not in const:
            b, k = of(ins[0])
            if b not in const and float(k).is_integer() and 1 <= abs(k) <= MAX_MULTIPLE:
                families.setdefault(b, {})[o] = (op[3:].lower(), int(k))
    return {b: f for b, f in families.items() if len(f) >= 2}


def _family_lines(b: int, family: dict, arg: str) -> tuple[list[str], dict]:
    """C of the sines and cosines of a family of :func:`_angle_multiples` (the angle's
    expression ``arg``), and its operation counts."""
    top = max(abs(k) for _f, k in family.values())
    lines = [f"  vd s{b}_1, c{b}_1;", f"  vsincos_pair({arg}, &s{b}_1, &c{b}_1);"]
    for k in range(2, top + 1):
        lines.append(f"  const vd s{b}_{k} = s{b}_{k - 1} * c{b}_1 + c{b}_{k - 1} * s{b}_1;")
        lines.append(f"  const vd c{b}_{k} = c{b}_{k - 1} * c{b}_1 - s{b}_{k - 1} * s{b}_1;")
    # one reduction and both polynomials, the work of one vsin (which makes both and picks)
    counts = {"sincos": 1, "mul": 4 * (top - 1), "add": top - 1, "sub": top - 1}
    return lines, counts


def _family_value(b: int, func: str, k: int) -> str:
    if func == "cos":
        return f"c{b}_{abs(k)}"
    return f"s{b}_{k}" if k > 0 else f"-s{b}_{-k}"


def _aliases(instr, part_of) -> dict[int, int]:
    """``{slot: earlier slot}`` for each value that an earlier one of the same part equals
    by :func:`sleigh.tangent.canonical.equal_forms` (constants excluded)."""
    from sleigh.tangent.canonical import equal_forms

    forms = equal_forms(instr)
    first: dict = {}
    alias = {}
    for op, _ins, outs, _c in instr:
        if op in ("OP_OUTPUT", "OP_CONST"):
            continue
        o = outs[0]
        key = (forms[o], part_of(o))
        if key in first:
            alias[o] = first[key]
        else:
            first[key] = o
    return alias


def _live(instr, kind, held, member) -> set[int]:
    """The slots an output needs (through ``held``, the slot that holds each value); a sine
    or cosine of a family (``member``) needs only the family's angle."""
    deps = {outs[0]: ins for op, ins, outs, _c in instr
            if op not in ("OP_OUTPUT", "OP_INPUT", "OP_CONST")}
    stack = [held(ins[0]) for op, ins, _o, _c in instr if op == "OP_OUTPUT"]
    live: set[int] = set()
    while stack:
        v = stack.pop()
        if v in live or kind[v] == "const":
            continue
        live.add(v)
        if v in member:
            stack.append(held(member[v][0]))
        else:
            stack.extend(held(u) for u in deps.get(v, ()) if kind[u] != "const")
    return live


def emit_split(fn, hoisted_inputs=(), *, per_step=(0,), name: str = "kstep",
               stats: dict | None = None, merge: bool = True) -> tuple[str, int, int]:
    """C for a CasADi SX function (built with ``live_variables=False``) on vectors of lanes.

    Instructions that depend only on the inputs in ``hoisted_inputs`` (and constants) are
    taken out of the function into a table. Those that depend on an input of ``per_step``
    (the time, different at each step of a period) go to ``{name}_pre(i..., tc, tab)``, which
    stores in ``tab`` the values the rest needs; the others (the parameters and the step
    size: the same at every step) go to ``{name}_pre0(i..., tc)``, made once per call, which
    stores in ``tc`` what the rest and ``{name}_pre`` need. That keeps the table of a period
    small enough for the core's cache, and nothing that depends on the parameters alone is
    made again at every step. The other instructions form ``{name}(tab, tc, i..., o...)``.
    A division of a non-hoisted value by a hoisted one becomes a product with a hoisted
    reciprocal. With ``merge``, values that are equal by the ring's laws
    (:func:`sleigh.tangent.canonical.equal_forms`; the law's determinant as the rhs, the
    Jacobian and the divergence each write it) are computed once, in the same part, and
    what no output needs then is not emitted. Returns the C code and the number of entries
    of ``tab`` and of ``tc``. With no hoisted inputs, both ``_pre`` functions are empty.
    ``stats``, if given, receives the operation counts of each part (``{"pre": {...},
    "pre0": {...}, "main": {...}}``: a call of ``_pre``, of ``_pre0`` and of the function)
    and the two table sizes.
    """
    hoisted_inputs = set(hoisted_inputs)
    n_in, n_out = fn.n_in(), fn.n_out()
    instr = instructions(fn)
    written = [o[0] for op, _i, o, _c in instr if op != "OP_OUTPUT"]
    if len(set(written)) != len(written):
        raise SleighError("emit_split needs a CasADi function built with live_variables=False")
    kind: dict[int, str] = {}  # slot -> "const" | "pre" | "main"
    stepwise: set[int] = set()  # slots that depend on a per-step input
    for op, ins, outs, _c in instr:
        if op == "OP_OUTPUT":
            continue
        if op == "OP_CONST":
            kind[outs[0]] = "const"
        elif op == "OP_INPUT":
            kind[outs[0]] = "pre" if ins[0] in hoisted_inputs else "main"
            if ins[0] in per_step:
                stepwise.add(outs[0])
        else:
            kinds = {kind[v] for v in ins}
            kind[outs[0]] = "main" if "main" in kinds else ("pre" if "pre" in kinds else "const")
            if any(v in stepwise for v in ins):
                stepwise.add(outs[0])
    if not hoisted_inputs:
        kind = {s: ("main" if k == "pre" else k) for s, k in kind.items()}

    def part_of(v):  # "pre" (per step), "pre0" (per call), "main" or "const"
        return "pre0" if kind[v] == "pre" and v not in stepwise else kind[v]

    families = {b: f for b, f in _angle_multiples(instr).items() if kind[b] != "const"}
    member = {o: (b, fk) for b, f in families.items() for o, fk in f.items()}
    alias = _aliases(instr, part_of) if merge else {}

    def held(v):  # the slot that holds v's value
        return alias.get(v, v)

    live = _live(instr, kind, held, member)

    const: dict[int, float] = {}
    table: dict[str, int] = {}  # per step (depends on the time)
    table_c: dict[str, int] = {}  # per call
    step_in = sorted(hoisted_inputs & set(per_step))
    call_in = sorted(hoisted_inputs - set(per_step))
    pre = [f"ALWAYS void {name}_pre("
           + ", ".join([f"const vd* restrict i{k}" for k in step_in]
                       + ["const vd* restrict tc", "vd* restrict tab"]) + ") {"]
    pre0 = [f"ALWAYS void {name}_pre0("
            + ", ".join([f"const vd* restrict i{k}" for k in call_in] + ["vd* restrict tc"])
            + ") {"]
    main = [f"ALWAYS void {name}(const vd* restrict tab, const vd* restrict tc, "
            + ", ".join([f"const vd* restrict i{k}" for k in range(n_in)
                         if k not in hoisted_inputs]
                        + [f"vd* restrict o{k}" for k in range(n_out)]) + ") {"]
    lines_of = {"pre": pre, "pre0": pre0, "main": main}
    consts: list[str] = []  # defined in every part
    from_call: set[int] = set()  # per-call values that the per-step part reads from tc

    def entry(key, v):
        tab, array = (table, "tab") if v in stepwise else (table_c, "tc")
        if key not in tab:
            tab[key] = len(tab)
        return f"{array}[{tab[key]}]"

    def ref(v):
        v = held(v)
        return entry(f"w{v}", v) if kind[v] == "pre" else f"w{v}"

    def inv_ref(v):
        return entry(f"inv{v}", v)

    def operands(o, ins):  # the per-step part reads the per-call values it uses from tc
        ins = [held(v) for v in ins]
        if part_of(o) == "pre":
            for v in ins:
                if part_of(v) == "pre0":
                    entry(f"w{v}", v)
                    from_call.add(v)
        return [f"w{v}" for v in ins]

    counts: dict = {"pre": {}, "pre0": {}, "main": {}, "const": {}}
    started: set[int] = set()
    for op, ins, outs, c in instr:
        if op == "OP_OUTPUT":
            main.append(f"  o{outs[0]}[{outs[1]}] = {ref(ins[0])};")
            continue
        if kind[outs[0]] != "const" and outs[0] not in live:
            continue  # held by an equal value's slot, or needed by nothing
        if outs[0] in member:  # a sine or cosine of a multiple of an angle
            b, (func, k) = member[outs[0]]
            part, lines = counts[part_of(b)], lines_of[part_of(b)]
            if b not in started:  # the family's first member: the whole family here
                started.add(b)
                fam, fam_counts = _family_lines(b, families[b], f"w{held(b)}")
                lines.extend(fam)
                for key, v in fam_counts.items():
                    part[key] = part.get(key, 0) + v
            lines.append(f"  const vd w{outs[0]} = {_family_value(b, func, k)};")
            continue
        if op not in ("OP_CONST", "OP_INPUT"):
            part = counts[part_of(outs[0])]
            name_ = op[3:].lower()
            if op == "OP_DIV" and kind[outs[0]] == "main" and kind[ins[1]] == "pre":
                name_ = "mul"  # a product with a hoisted reciprocal (counted below)
            part[name_] = part.get(name_, 0) + 1
        o = outs[0]
        if op == "OP_CONST":
            const[o] = c
            consts.append(f"  const vd w{o} = vbc({c!r});")
            continue
        if op == "OP_INPUT":
            lines_of[part_of(o)].append(f"  const vd w{o} = i{ins[0]}[{ins[1]}];")
            continue
        if kind[o] in ("pre", "const"):
            expr = _expression(op, operands(o, ins), ins, const)
            (lines_of[part_of(o)] if kind[o] == "pre" else consts).append(
                f"  const vd w{o} = {expr};")
            continue
        if op == "OP_DIV" and kind[ins[1]] == "pre":
            expr = f"{ref(ins[0])} * {inv_ref(held(ins[1]))}"
        else:
            expr = _expression(op, [ref(v) for v in ins], ins, const)
        main.append(f"  const vd w{o} = {expr};")
    # the per-step part starts from the per-call values it reads
    loads = [f"  const vd w{v} = {entry(f'w{v}', v)};" for v in sorted(from_call)]
    pre[1:1] = consts + loads
    pre0[1:1] = consts
    main[1:1] = consts
    # each part stores its table (values and reciprocals) once everything is computed
    for array, tab, lines, part in (("tab", table, pre, "pre"), ("tc", table_c, pre0, "pre0")):
        invs = sum(1 for key in tab if key.startswith("inv"))
        if invs:
            counts[part]["inv"] = invs
        for key, idx in tab.items():
            if key.startswith("inv"):
                lines.append(f"  {array}[{idx}] = 1.0 / w{key[3:]};")
            else:
                lines.append(f"  {array}[{idx}] = {key};")
    for lines in (pre, pre0):
        lines.append("  (void)tc;" + (" (void)tab;" if lines is pre else ""))
    for k in step_in:
        pre.append(f"  (void)i{k};")
    for k in call_in:
        pre0.append(f"  (void)i{k};")
    pre.append("}")
    pre0.append("}")
    main.append("  (void)tab; (void)tc;")
    main.append("}")
    if stats is not None:
        stats.update(counts)
        stats["table"] = len(table)
        stats["table_call"] = len(table_c)
    return "\n".join(pre0 + pre) + "\n" + "\n".join(main), len(table), len(table_c)


def emit_rk(field, parts: int, *, name: str = "kstep", stats: dict | None = None,
            merge: bool = True) -> tuple[str, int, int, int]:
    """C of one RK8 step (:data:`sleigh.integrate.ensemble.RK8`) of the field
    ``field(t, x_1, ..., x_parts, p) -> (f_1, ..., f_parts, g_1, ...)``: the ``f_k`` are the
    derivatives of the ``x_k``, the ``g_k`` quadratures, summed into the step's last outputs
    and not fed back.

    The field itself is emitted by :func:`emit_split` with the time and the parameters
    hoisted; the tableau is written here as short loops over the state's components, each
    coefficient ``h a_ij`` (per lane, computed once per call) loaded once for all components
    of ``k_j``, so that every multiply-add of the stage sums reads one operand from memory.
    The sums are those of :func:`sleigh.tangent.casadi_step.step_function` in its order.

    ``{name}_pre0(h, p, tc)`` fills the per-call table (the coefficients, then the field's
    values that depend on the parameters alone), once per call; ``{name}_pre(t, h, tc, tab)``
    the per-step one (the field's values at the stage times of the step at ``t``). Where the
    tableau's last stage is at the end of the step and its first at the start (DOP853), the
    last stage reads the next step's first entries (``tabn``): 11 stage times a step in the
    table, not 12, and after the last step of a period the entries of its end time,
    ``{name}_pre_end(t, tc, tab)`` (the period map goes from ``t0`` to ``t0 + steps h``
    exactly; that is the law's period only where ``h`` was chosen so).
    ``{name}(tab, tabn, tc, x_1, ..., xn_1, ..., g_1, ...)`` advances one step. Returns the C,
    the sizes of the per-step table, of the per-call one, and of the end entries (0 where no
    stage is shared).
    """
    from sleigh.integrate.ensemble import RK8

    n_in, n_out = field.n_in(), field.n_out()
    if n_in != parts + 2 or n_out < parts:
        raise SleighError("emit_rk: the field must map (t, parts..., p) to (parts'..., g...)")
    sizes = [int(field.size1_in(k)) for k in range(1, parts + 1)]
    quads = [int(field.size1_out(k)) for k in range(parts, n_out)]
    off = [sum(sizes[:k]) for k in range(parts)]
    ds = sum(sizes)  # the state's size
    qoff = [ds + sum(quads[:k]) for k in range(len(quads))]
    dk = ds + sum(quads)
    fstats: dict = {}
    body, tabf, tcf = emit_split(field, (0, parts + 1), name=f"{name}_field", stats=fstats,
                                 merge=merge)
    A, b, c = RK8.A, RK8.b, RK8.c
    S = RK8.stages
    coef: dict = {}
    for i in range(S):
        for j in range(i):
            if A[i, j] != 0.0:
                coef[("a", i, j)] = (len(coef), float(A[i, j]))
    used = [i for i in range(S) if b[i] != 0.0]
    for i in used:
        coef[("b", i)] = (len(coef), float(b[i]))
    nco = len(coef)
    xs = [f"x{k}" for k in range(parts)]
    xns = [f"xn{k}" for k in range(parts)]
    gs = [f"g{k}" for k in range(len(quads))]
    # the last stage at the end of the step, the first at its start: the last stage's
    # entries are the next step's first ones
    shared = S > 1 and c[0] == 0.0 and c[S - 1] == 1.0
    tabled = list(range(S - 1 if shared else S))  # the stage times of a step in the table
    pre0 = [f"ALWAYS void {name}_pre0(const vd* restrict hv, const vd* restrict p, "
            "vd* restrict tc) {",
            f"  {name}_field_pre0(p, tc + {nco});"]
    for (_k, (idx, val)) in coef.items():
        pre0.append(f"  tc[{idx}] = hv[0] * {val!r};")
    pre0.append("}")
    pre = [f"ALWAYS void {name}_pre(const vd* restrict tv, const vd* restrict hv, "
           "const vd* restrict tc, vd* restrict tab) {"]
    for i in tabled:
        ts = "tv[0]" if c[i] == 0.0 else f"tv[0] + {float(c[i])!r} * hv[0]"
        pre.append(f"  {{ const vd ts[1] = {{{ts}}}; "
                   f"{name}_field_pre(ts, tc + {nco}, tab + {i * tabf}); }}")
    pre.append("  (void)tab; (void)hv;")
    pre.append("}")
    pre.append(f"ALWAYS void {name}_pre_end(const vd* restrict tv, const vd* restrict tc, "
               "vd* restrict tab) {")
    pre.append(f"  {name}_field_pre(tv, tc + {nco}, tab);" if shared
               else "  (void)tv; (void)tc; (void)tab;")
    pre.append("}")

    def call(i, ins):
        outs = [f"k[{i}] + {off[k]}" for k in range(parts)] + [f"k[{i}] + {q}" for q in qoff]
        at = "tabn" if shared and i == S - 1 else f"tab + {i * tabf}"
        return f"  {name}_field({at}, tc + {nco}, " + ", ".join(ins + outs) + ");"

    main = [f"ALWAYS void {name}(const vd* restrict tab, const vd* restrict tabn, "
            "const vd* restrict tc, "
            + ", ".join([f"const vd* restrict {x}" for x in xs]
                        + [f"vd* restrict {x}" for x in xns + gs]) + ") {",
            f"  vd k[{S}][{dk}], z[{ds}];",
            call(0, xs)]
    for i in range(1, S):
        for k in range(parts):
            main.append(f"  for (int c = 0; c < {sizes[k]}; ++c) z[{off[k]} + c] = {xs[k]}[c];")
        for j in range(i):
            if ("a", i, j) in coef:
                main.append(f"  {{ const vd a = tc[{coef[('a', i, j)][0]}]; "
                            f"for (int c = 0; c < {ds}; ++c) z[c] += a * k[{j}][c]; }}")
        main.append(call(i, [f"z + {off[k]}" for k in range(parts)]))
    for k in range(parts):
        main.append(f"  for (int c = 0; c < {sizes[k]}; ++c) {xns[k]}[c] = {xs[k]}[c];")
    for i in used:
        main.append(f"  {{ const vd a = tc[{coef[('b', i)][0]}]; "
                    + " ".join(f"for (int c = 0; c < {sizes[k]}; ++c) {xns[k]}[c] += "
                               f"a * k[{i}][{off[k]} + c];" for k in range(parts)) + " }")
    for q, (g, size) in enumerate(zip(gs, quads, strict=True)):
        first = used[0]
        main.append(f"  for (int c = 0; c < {size}; ++c) {g}[c] = "
                    f"tc[{coef[('b', first)][0]}] * k[{first}][{qoff[q]} + c];")
        for i in used[1:]:
            main.append(f"  for (int c = 0; c < {size}; ++c) {g}[c] += "
                        f"tc[{coef[('b', i)][0]}] * k[{i}][{qoff[q]} + c];")
    main.append("}")
    if stats is not None:
        per_stage = sum(v for v in fstats["main"].values())
        stats["main"] = {k: v * S for k, v in fstats["main"].items()}
        fma = len([1 for key in coef if key[0] == "a"]) * ds + len(used) * dk
        stats["main"]["mul"] = stats["main"].get("mul", 0) + fma
        stats["main"]["add"] = stats["main"].get("add", 0) + fma - len(used) * sum(quads)
        stats["pre"] = {k: v * len(tabled) for k, v in fstats["pre"].items()}
        stats["pre0"] = dict(fstats["pre0"])
        stats["pre0"]["mul"] = stats["pre0"].get("mul", 0) + nco
        stats["table"] = tabf * len(tabled)
        stats["table_call"] = tcf + nco
        stats["field"] = per_stage
    return (body + "\n" + "\n".join(pre0 + pre) + "\n" + "\n".join(main),
            tabf * len(tabled), tcf + nco, tabf if shared else 0)


def _int_power(x: str, e: int) -> str:
    if e == 0:
        return "vbc(1.0)"
    base = "*".join([f"({x})"] * abs(e)) if abs(e) <= 4 else f"LIBM2(pow, {x}, vbc({e}.0))"
    return base if e > 0 else f"1.0 / ({base})"


DRIVER = r"""
/* casadi external: advance BL = G * W trajectories (G groups of W lanes) by nper periods.
   in:  y (BL x N), t0 (BL x 1), Q (BL x M*M), p (BL x NP), h (BL x 1), ctrl (1 x 4)
        = (nper, steps per period, blowup, periods per block)
        (periods per block < 0: no re-orthonormalisation, logsum stays 0)
   out: y, Q, logsum (BL x M*KMAX): the sums of log |R_ii| of each block of the call,
        dI (BL x 1), fail (BL x 1): first failing period or -1, trace (BL x N*KMAX): the
        state after each of the first KMAX periods.
   With restart states (the _restarts entry), period k starts again from the k-th of them
   and from the Q given, so that nper <= KMAX one-period maps of states that share a
   trajectory's phase, parameters and step share one table; the trace then holds each map,
   NaN where its period failed (not finite or beyond blowup).
   The G groups are independent; their steps are interleaved so that the processor can
   overlap one group's chain of stages with the other's. */
#define N @N@
#define M @M@
#define NP @NP@
#define TAB @TAB@
#define TABC @TABC@
#define TABE @TABE@
#define KMAX @KMAX@
#define G @G@
#define BL (G * W)
static int advance_block(const double** arg, double** res, vd* tab, const double* starts) {
  const int nper = (int)arg[5][0], nsteps = (int)arg[5][1];
  const double blow = arg[5][2];
  /* periods per block < 0: no re-orthonormalisation, Q_out is the product of the
     period maps' tangent matrices (the monodromy matrix for Q = I) */
  const int ortho = (int)arg[5][3] >= 0;
  const int blen = (int)arg[5][3] > 0 ? (int)arg[5][3] : 1;
  if (ortho && nper > KMAX * blen) return 1;
  if (starts && nper > KMAX) return 1;
  vd Q0[G][M * M], y[G][N], Q[G][M * M], P[G][NP > 0 ? NP : 1], yn[G][N], Qn[G][M * M], dI[G][1];
  vd lg[G][M * KMAX], t0[G], h[G], acc[G], fail[G], tc[G][TABC > 0 ? TABC : 1];
  for (int g = 0; g < G; ++g) {
    for (int i = 0; i < N; ++i) y[g][i] = vload(arg[0] + i * BL + g * W);
    t0[g] = vload(arg[1] + g * W);
    for (int i = 0; i < M * M; ++i) Q0[g][i] = Q[g][i] = vload(arg[2] + i * BL + g * W);
    for (int i = 0; i < NP; ++i) P[g][i] = vload(arg[3] + i * BL + g * W);
    h[g] = vload(arg[4] + g * W);
    acc[g] = vbc(0.0);
    fail[g] = vbc(-1.0);
    for (int i = 0; i < M * KMAX; ++i) lg[g][i] = vbc(0.0);
  }
  /* values that depend only on time and parameters: the same every period (the step
     times within a period do not change), computed once per call; tab holds those that
     change from step to step, tc those that do not */
  const size_t per_group = (size_t)TAB * (size_t)nsteps + TABE;
  for (int g = 0; g < G; ++g) {
    const vd hv[1] = {h[g]};
    (void)hv;
    PRE0_CALL;
    for (int j = 0; TAB > 0 && j <= nsteps; ++j) {  /* j = nsteps: the end time's */
      const vd tv[1] = {t0[g] + (double)j * h[g]};
      if (j < nsteps) PRE_CALL; else PRE_END_CALL;
    }
  }
  for (int k = 0; k < nper; ++k) {
    for (int g = 0; starts && g < G; ++g) {
      for (int i = 0; i < N; ++i) y[g][i] = vload(starts + (k * N + i) * BL + g * W);
      for (int i = 0; i < M * M; ++i) Q[g][i] = Q0[g][i];
    }
    for (int j = 0; j < nsteps; ++j) {
      for (int g = 0; g < G; ++g) {
        const vd tv[1] = {t0[g] + (double)j * h[g]}, hv[1] = {h[g]};
        (void)tv; (void)hv;
        MAIN_CALL;
      }
      for (int g = 0; g < G; ++g) {
        for (int i = 0; i < N; ++i) y[g][i] = yn[g][i];
        for (int i = 0; i < M * M; ++i) Q[g][i] = Qn[g][i];
        acc[g] += dI[g][0];
      }
    }
    for (int g = 0; g < G; ++g) {
      vl bad = (vl){0};
      vd* q = Q[g];
      for (int c = 0; ortho && c < M; ++c) {
        for (int d = 0; d < c; ++d) {
          vd s = vbc(0.0);
          for (int r = 0; r < M; ++r) s += q[r * M + d] * q[r * M + c];
          for (int r = 0; r < M; ++r) q[r * M + c] -= s * q[r * M + d];
        }
        vd s = vbc(0.0);
        for (int r = 0; r < M; ++r) s += q[r * M + c] * q[r * M + c];
        vd nrm = vsqrt(s);
        bad |= ~(nrm < 1e300) | ~(nrm > 1e-300);
        vd inv = 1.0 / nrm;
        for (int r = 0; r < M; ++r) q[r * M + c] *= inv;
        vd l = LIBM1(log, nrm);
        lg[g][(k / blen) * M + c] += l;
      }
      for (int i = 0; i < N; ++i) bad |= ~(vabs(y[g][i]) <= blow);
      fail[g] = vsel((fail[g] < 0) & bad, vbc((double)k), fail[g]);
      /* the state after each of the first KMAX periods, where asked (after a restart:
         NaN where this period failed) */
      if (res[5] && k < KMAX)
        for (int i = 0; i < N; ++i)
          vstore(res[5] + (k * N + i) * BL + g * W,
                 starts ? vsel(bad, vbc(NAN), y[g][i]) : y[g][i]);
    }
  }
  for (int g = 0; g < G; ++g) {
    if (res[0]) for (int i = 0; i < N; ++i) vstore(res[0] + i * BL + g * W, y[g][i]);
    if (res[1]) for (int i = 0; i < M * M; ++i) vstore(res[1] + i * BL + g * W, Q[g][i]);
    if (res[2]) for (int i = 0; i < M * KMAX; ++i) vstore(res[2] + i * BL + g * W, lg[g][i]);
    if (res[3]) vstore(res[3] + g * W, acc[g]);
    if (res[4]) vstore(res[4] + g * W, fail[g]);
  }
  return 0;
}
static vd* table_for(const double** arg) {
  const size_t n = ((size_t)TAB * (size_t)arg[5][1] + TABE) * G;
  return TAB > 0 ? (vd*)aligned_alloc(sizeof(vd), sizeof(vd) * (n > 0 ? n : 1)) : 0;
}
int @NAME@(const double** arg, double** res, long long* iw, double* wk, int mem) {
  (void)iw; (void)wk; (void)mem;
  vd* tab = table_for(arg);
  if (TAB > 0 && !tab) return 1;
  const int r = advance_block(arg, res, tab, 0);
  free(tab);
  return r;
}
/* nb consecutive blocks in one call (one table for all): block b's inputs and outputs start
   b block sizes after the pointers given (ctrl, arg[5], is shared); a NULL output stays NULL.
   starts: NULL, or the restart states of each block (nper x N x BL after those of the block
   before). Returns 0, or 1 + the first block that was refused. */
static int run_blocks(long long nb, const double** arg, double** res, const double* starts) {
  static const long long in_size[5] = {BL * N, BL, BL * M * M, BL * (NP > 0 ? NP : 1), BL};
  static const long long out_size[6] = {BL * N, BL * M * M, BL * M * KMAX, BL, BL,
                                        BL * N * KMAX};
  const long long start_size = BL * N * (long long)arg[5][0];
  vd* tab = table_for(arg);
  if (TAB > 0 && !tab) return 1;
  for (long long b = 0; b < nb; ++b) {
    const double* a[6];
    double* o[6];
    for (int i = 0; i < 5; ++i) a[i] = arg[i] + b * in_size[i];
    a[5] = arg[5];
    for (int i = 0; i < 6; ++i) o[i] = res[i] ? res[i] + b * out_size[i] : 0;
    if (advance_block(a, o, tab, starts ? starts + b * start_size : 0)) {
      free(tab);
      return (int)(1 + b);
    }
  }
  free(tab);
  return 0;
}
int @NAME@_blocks(long long nb, const double** arg, double** res) {
  return run_blocks(nb, arg, res, 0);
}
/* the same, each period k of block b from its k-th restart state and the Q given */
int @NAME@_restarts(long long nb, const double** arg, double** res, const double* starts) {
  return starts ? run_blocks(nb, arg, res, starts) : 1;
}
static const long long s_y[3] = {BL, N, 1}, s_1[3] = {BL, 1, 1}, s_q[3] = {BL, M * M, 1},
  s_p[3] = {BL, NP, 1}, s_c[3] = {1, 4, 1}, s_m[3] = {BL, M * KMAX, 1},
  s_t[3] = {BL, N * KMAX, 1};
long long @NAME@_n_in(void) { return 6; }
long long @NAME@_n_out(void) { return 6; }
const long long* @NAME@_sparsity_in(long long i) {
  switch (i) { case 0: return s_y; case 1: return s_1; case 2: return s_q; case 3: return s_p;
               case 4: return s_1; case 5: return s_c; default: return 0; } }
const long long* @NAME@_sparsity_out(long long i) {
  switch (i) { case 0: return s_y; case 1: return s_q; case 2: return s_m; case 3: return s_1;
               case 4: return s_1; case 5: return s_t; default: return 0; } }
const char* @NAME@_name_in(long long i) {
  switch (i) { case 0: return "y"; case 1: return "t0"; case 2: return "Q"; case 3: return "p";
               case 4: return "h"; case 5: return "ctrl"; default: return 0; } }
const char* @NAME@_name_out(long long i) {
  switch (i) { case 0: return "y_out"; case 1: return "Q_out"; case 2: return "logsum";
               case 3: return "dI"; case 4: return "fail"; case 5: return "trace";
               default: return 0; } }
int @NAME@_work(long long* sz_arg, long long* sz_res, long long* sz_iw, long long* sz_w) {
  if (sz_arg) *sz_arg = 6;
  if (sz_res) *sz_res = 6;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
int @NAME@_checkout(void) { return 0; }
void @NAME@_release(int mem) { (void)mem; }
void @NAME@_incref(void) {}
void @NAME@_decref(void) {}
"""


def c_source(system, *, time_direction: str = "exact", lanes: int = LANES, hoist: bool = True,
             groups: int = 1, merge: bool = True, name: str = "sleigh_period_map") -> str:
    """The complete C file of the block period map for ``system``'s law and form.

    ``hoist``: compute what depends only on time and parameters (for the transverse law the
    sines, cosines and every division) once per call instead of every period; this relies
    on the law being periodic with its period, which derive checks. ``merge``: compute the
    field's values that are equal by the ring's laws once (:func:`emit_split`); without
    ``hoist``, the whole CasADi step is written as it is.
    """
    n, npar = system.dimension, len(system.parameters)
    m = n + 1 if time_direction == "tangent" else n
    if hoist:
        kernel, ntab, ntabc, ntabe = emit_rk(field_function(system,
                                                            time_direction=time_direction), 2,
                                             merge=merge)
    else:
        kernel, ntab, ntabc = emit_split(step_function(system, time_direction=time_direction),
                                         merge=False)
    if hoist:  # the step's table, the next step's (after the last: the end time's) and tc
        pre0_call = "kstep_pre0(hv, P[g], tc[g])"
        pre_call = "kstep_pre(tv, hv, tc[g], tab + g * per_group + (size_t)j * TAB)"
        end_call = "kstep_pre_end(tv, tc[g], tab + g * per_group + (size_t)j * TAB)"
        main_call = ("kstep(tab + g * per_group + (size_t)j * TAB, "
                     "tab + g * per_group + (size_t)(j + 1) * TAB, "
                     "tc[g], y[g], Q[g], yn[g], Qn[g], dI[g])")
    else:
        ntabe, pre0_call, pre_call, end_call = 0, "(void)0", "(void)0", "(void)0"
        main_call = "kstep(0, 0, tv, hv, y[g], Q[g], P[g], yn[g], Qn[g], dI[g])"
    head = (f"/* period map of {system.law} ({system.form}), RK8 variational step, "
            f"time direction {time_direction}, {lanes} lanes, hoisted table {ntab} per step "
            f"and {ntabc} per call */\n")
    driver = (DRIVER.replace("@NAME@", name).replace("@NP@", str(npar))
              .replace("@N@", str(n)).replace("@M@", str(m)).replace("@TAB@", str(ntab))
              .replace("@TABC@", str(ntabc)).replace("@TABE@", str(ntabe))
              .replace("@KMAX@", str(KMAX)).replace("@G@", str(int(groups)))
              .replace("PRE0_CALL", pre0_call).replace("PRE_END_CALL", end_call)
              .replace("PRE_CALL", pre_call).replace("MAIN_CALL", main_call))
    return head + PRELUDE.replace("@LANES@", str(lanes)) + "\n" + kernel + "\n" + driver


def kernel_stats(system, *, time_direction: str = "exact") -> dict:
    """Operation counts of one compiled RK8 step: ``main`` (per step and trajectory), ``pre``
    (time/parameter part, once per step of a period and per call) and the table size."""
    stats: dict = {}
    emit_rk(field_function(system, time_direction=time_direction), 2, stats=stats)
    return stats


FLOW_DRIVER = r"""
/* advance nb blocks of W trajectories by nper periods of nsteps RK8 steps of the state and
   the configuration (no tangent frame), storing a sample of (y, q) every `every` steps.
   Layouts (lanes fastest): y (nb, N, W), q (nb, NQ, W), p (nb, NP, W), t0 and h (nb, W);
   samples (nb, S + 1, N + NQ, W) with S = nper * nsteps / every, sample 0 the start;
   fail (nb, W): the first sample index at which the state was not finite or |y| > blow,
   else -1. The time/parameter table of a period is built once per block. */
#define N @N@
#define NQ @NQ@
#define NP @NP@
#define TAB @TAB@
#define TABC @TABC@
#define TABE @TABE@
int @NAME@(long long nb, const double* y0, const double* q0, const double* p0,
           const double* t00, const double* h0, long long nper, long long nsteps,
           long long every, double blow, double* samples, double* fail) {
  if (every < 1 || nsteps % every) return 2;
  const long long S = nper * nsteps / every, width = N + NQ;
  vd* tab = TAB > 0 ? (vd*)aligned_alloc(sizeof(vd), sizeof(vd) * ((size_t)TAB * nsteps + TABE))
                    : 0;
  if (TAB > 0 && !tab) return 1;
  for (long long b = 0; b < nb; ++b) {
    vd y[N], q[NQ > 0 ? NQ : 1], P[NP > 0 ? NP : 1], yn[N], qn[NQ > 0 ? NQ : 1];
    vd tc[TABC > 0 ? TABC : 1];
    for (int i = 0; i < N; ++i) y[i] = vload(y0 + (b * N + i) * W);
    for (int i = 0; i < NQ; ++i) q[i] = vload(q0 + (b * NQ + i) * W);
    for (int i = 0; i < NP; ++i) P[i] = vload(p0 + (b * NP + i) * W);
    if (NQ == 0) q[0] = vbc(0.0);
    const vd t0 = vload(t00 + b * W), h = vload(h0 + b * W);
    const vd hv[1] = {h};
    (void)hv;
    PRE0_CALL;
    for (long long j = 0; TAB > 0 && j <= nsteps; ++j) {  /* j = nsteps: the end time's */
      const vd tv[1] = {t0 + (double)j * h};
      if (j < nsteps) PRE_CALL; else PRE_END_CALL;
    }
    double* out = samples + b * (S + 1) * width * W;
    for (int i = 0; i < N; ++i) vstore(out + i * W, y[i]);
    for (int i = 0; i < NQ; ++i) vstore(out + (N + i) * W, q[i]);
    vd fl = vbc(-1.0);
    long long s = 0;
    for (long long k = 0; k < nper; ++k) {
      for (long long j = 0; j < nsteps; ++j) {
        const vd tv[1] = {t0 + (double)j * h};
        (void)tv;
        MAIN_CALL;
        for (int i = 0; i < N; ++i) y[i] = yn[i];
        for (int i = 0; i < NQ; ++i) q[i] = qn[i];
        if ((j + 1) % every == 0) {
          ++s;
          double* o = out + s * width * W;
          vl bad = (vl){0};
          for (int i = 0; i < N; ++i) { vstore(o + i * W, y[i]); bad |= ~(vabs(y[i]) <= blow); }
          for (int i = 0; i < NQ; ++i) { vstore(o + (N + i) * W, q[i]); bad |= ~(vabs(q[i]) < 1e300); }
          fl = vsel((fl < 0) & bad, vbc((double)s), fl);
        }
      }
    }
    vstore(fail + b * W, fl);
  }
  free(tab);
  return 0;
}
"""


def flow_source(system, *, configuration: bool = True, lanes: int = LANES, hoist: bool = True,
                name: str = "sleigh_flow") -> str:
    """The C file of the compiled flow kernel: fixed RK8 steps of the state and (with
    ``configuration``) of ``(phi, X, Y)``, sampled every few steps (:data:`FLOW_DRIVER`).
    Like :func:`c_source`, what depends only on time and parameters is computed once per
    block for the step times of one period (the law is periodic with its period)."""
    from sleigh.tangent.casadi_step import flow_field_function, flow_step_function

    n, npar = system.dimension, len(system.parameters)
    nq = len(system.configuration_names) if configuration else 0
    if hoist:
        kernel, ntab, ntabc, ntabe = emit_rk(flow_field_function(system,
                                                                 configuration=bool(nq)),
                                             2 if nq else 1)
    else:
        kernel, ntab, ntabc = emit_split(flow_step_function(system,
                                                            configuration=configuration),
                                         merge=False)
    if hoist:  # the step's table, the next step's (after the last: the end time's) and tc
        pre0_call = "kstep_pre0(hv, P, tc)"
        pre_call = "kstep_pre(tv, hv, tc, tab + (size_t)j * TAB)"
        end_call = "kstep_pre_end(tv, tc, tab + (size_t)j * TAB)"
        tabs = "tab + (size_t)j * TAB, tab + (size_t)(j + 1) * TAB, tc"
        main_call = f"kstep({tabs}, y, q, yn, qn)" if nq else f"kstep({tabs}, y, yn)"
    else:
        ntabe, pre0_call, pre_call, end_call = 0, "(void)0", "(void)0", "(void)0"
        main_call = "kstep(0, 0, tv, hv, y, q, P, yn, qn)"
    head = (f"/* flow kernel of {system.law} ({system.form}), RK8 step of the state"
            f"{' and configuration' if nq else ''}, {lanes} lanes, hoisted table {ntab} per "
            f"step and {ntabc} per call */\n")
    driver = (FLOW_DRIVER.replace("@NAME@", name).replace("@NP@", str(npar))
              .replace("@N@", str(n)).replace("@NQ@", str(nq)).replace("@TAB@", str(ntab))
              .replace("@TABC@", str(ntabc)).replace("@TABE@", str(ntabe))
              .replace("PRE0_CALL", pre0_call).replace("PRE_END_CALL", end_call)
              .replace("PRE_CALL", pre_call).replace("MAIN_CALL", main_call))
    return head + PRELUDE.replace("@LANES@", str(lanes)) + "\n" + kernel + "\n" + driver
