"""One RK8 step of ``(y, Q, integral of div)`` as a CasADi SX function, built from the
generated CasADi right-hand side, Jacobian and divergence after :func:`regroup` has gathered
the parts that depend on time and parameters only (the input of the C emitter,
:mod:`sleigh.tangent.c_emitter`)."""

from __future__ import annotations


def regroup(exprs, fixed):
    """Reassociate sums and products so that the parts that depend only on ``fixed`` symbols
    (time and parameters) form their own subexpressions.

    ``J*c + Z2*delta - c**3*mu`` becomes ``(J*c - c**3*mu) + delta*Z2``, and a product or
    quotient of fixed and state factors becomes ``(fixed factors) * (state factors)``, so the
    compiled step evaluates the fixed parts once per call (and divides by fixed quantities
    through a hoisted reciprocal). The value is unchanged up to rounding. Expressions with an
    operation outside the known set are returned unchanged.
    """
    import casadi as ca

    fixed_ids = {fixed[i].element_hash() for i in range(fixed.numel())}
    unary = {ca.OP_SIN: ca.sin, ca.OP_COS: ca.cos, ca.OP_TAN: ca.tan, ca.OP_EXP: ca.exp,
             ca.OP_LOG: ca.log, ca.OP_SQRT: ca.sqrt, ca.OP_SQ: lambda a: a * a,
             ca.OP_TWICE: lambda a: a + a, ca.OP_FABS: ca.fabs, ca.OP_TANH: ca.tanh,
             ca.OP_SINH: ca.sinh, ca.OP_COSH: ca.cosh, ca.OP_ATAN: ca.atan,
             ca.OP_ASIN: ca.asin, ca.OP_ACOS: ca.acos, ca.OP_ASSIGN: lambda a: a}
    binary = {ca.OP_POW: ca.power, ca.OP_CONSTPOW: ca.constpow, ca.OP_ATAN2: ca.atan2,
              ca.OP_FMIN: ca.fmin, ca.OP_FMAX: ca.fmax}
    sums = (ca.OP_ADD, ca.OP_SUB, ca.OP_NEG)
    prods = (ca.OP_MUL, ca.OP_DIV, ca.OP_INV)
    is_fixed: dict[int, bool] = {}
    done: dict[int, object] = {}

    class Unknown(Exception):
        pass

    def fixed_of(e):
        key = e.element_hash()
        if key not in is_fixed:
            if e.is_constant():
                is_fixed[key] = True
            elif e.is_symbolic():
                is_fixed[key] = key in fixed_ids
            else:
                is_fixed[key] = all(fixed_of(e.dep(i)) for i in range(e.n_dep()))
        return is_fixed[key]

    def terms(e, sign, out):
        if not fixed_of(e) and e.op() in sums:
            if e.op() == ca.OP_NEG:
                terms(e.dep(0), -sign, out)
            else:
                terms(e.dep(0), sign, out)
                terms(e.dep(1), sign if e.op() == ca.OP_ADD else -sign, out)
        else:
            out.append((sign, e))

    def factors(e, power, out):
        if not fixed_of(e) and e.op() in prods:
            if e.op() == ca.OP_INV:
                factors(e.dep(0), -power, out)
            else:
                factors(e.dep(0), power, out)
                factors(e.dep(1), power if e.op() == ca.OP_MUL else -power, out)
        else:
            out.append((power, e))

    def combine_sum(items):
        acc = None
        for sign, e in items:
            if acc is None:
                acc = e if sign > 0 else -e
            else:
                acc = acc + e if sign > 0 else acc - e
        return acc

    def combine_prod(items):
        num = [e for pw, e in items if pw > 0]
        den = [e for pw, e in items if pw < 0]
        acc = None
        for e in num:
            acc = e if acc is None else acc * e
        for e in den:
            acc = (1 / e) if acc is None else acc / e
        return acc

    def rw(e):
        key = e.element_hash()
        if key in done:
            return done[key]
        if fixed_of(e) or e.is_symbolic() or e.is_constant():
            out = e
        elif e.op() in sums:
            items = []
            terms(e, 1, items)
            items = [(s, rw(t)) for s, t in items]
            fx = [(s, t) for s, t in items if fixed_of(t)]
            st = [(s, t) for s, t in items if not fixed_of(t)]
            out = combine_sum(st)
            if fx:
                out = combine_sum(fx) + out
        elif e.op() in prods:
            items = []
            factors(e, 1, items)
            items = [(pw, rw(f)) for pw, f in items]
            fx = [(pw, f) for pw, f in items if fixed_of(f)]
            st = [(pw, f) for pw, f in items if not fixed_of(f)]
            out = combine_prod(st)
            if fx:
                out = combine_prod(fx) * out
        elif e.op() in unary:
            out = unary[e.op()](rw(e.dep(0)))
        elif e.op() in binary:
            out = binary[e.op()](rw(e.dep(0)), rw(e.dep(1)))
        else:
            raise Unknown
        done[key] = out
        return out

    try:
        result = []
        for M in exprs:
            flat = [rw(M[k]) for k in range(M.numel())]
            result.append(ca.reshape(ca.vertcat(*flat), M.shape[0], M.shape[1])
                          if M.numel() else M)
        return result
    except Unknown:
        return list(exprs)


def step_function(system, *, time_direction: str = "exact"):
    """CasADi SX function of one RK8 step of the state, tangent frame and divergence integral.

    ``step(t, h, y, Q, p) -> (y_next, Q_next, dI)``, ``Q`` the ``m x m`` frame flattened row by
    row (``m = n``, or ``n + 1`` with the time row for ``time_direction="tangent"``, where
    ``df/dt`` comes from CasADi's exact AD of the generated right-hand side).
    """
    import casadi as ca

    from sleigh.integrate.ensemble import RK8

    n, npar = system.dimension, len(system.parameters)
    m = n + 1 if time_direction == "tangent" else n
    F = field_function(system, time_direction=time_direction)
    t = ca.SX.sym("t")
    h = ca.SX.sym("h")
    y = ca.SX.sym("y", n)
    Q = ca.SX.sym("Q", m * m)
    p = ca.SX.sym("p", npar)

    def field(tt, yy, QQ):
        return F(tt, yy, QQ, p)

    A, b, c = RK8.A, RK8.b, RK8.c
    ks = []
    for i in range(RK8.stages):
        yi, Qi = y, Q
        for j in range(i):
            if A[i, j] != 0.0:
                yi = yi + (h * A[i, j]) * ks[j][0]
                Qi = Qi + (h * A[i, j]) * ks[j][1]
        ks.append(field(t + c[i] * h, yi, Qi))
    used = [i for i in range(RK8.stages) if b[i] != 0.0]
    hb = {i: h * b[i] for i in used}  # hoisted: each term is one fused multiply-add
    yn, Qn, dI = y, Q, 0
    for i in used:
        yn = yn + hb[i] * ks[i][0]
        Qn = Qn + hb[i] * ks[i][1]
        dI = dI + hb[i] * ks[i][2]
    outs = [ca.densify(e) for e in (yn, Qn, dI)]
    outs = ca.cse(outs) if hasattr(ca, "cse") else outs
    return ca.Function("rk8_step", [t, h, y, Q, p], outs, ["t", "h", "y", "Q", "p"],
                       ["y_next", "Q_next", "dI"], {"live_variables": False})


def field_function(system, *, time_direction: str = "exact"):
    """CasADi SX function of the variational field that :func:`step_function` integrates:
    ``field(t, y, Q, p) -> (f, dQ, div)``, with its time/parameter parts grouped
    (:func:`regroup`); the input of the compiled stage kernel
    (:func:`sleigh.tangent.c_emitter.emit_rk`), which writes the RK8 tableau itself."""
    import casadi as ca

    n, npar = system.dimension, len(system.parameters)
    tangent = time_direction == "tangent"
    m = n + 1 if tangent else n
    rhs, jac, div = _regrouped(system)
    t, y, Q, p = ca.SX.sym("t"), ca.SX.sym("y", n), ca.SX.sym("Q", m * m), ca.SX.sym("p", npar)
    ts = ca.SX.sym("ts")
    Jy = jac(t, y, p)
    Qm = ca.reshape(Q, m, m).T  # row-major
    if tangent:
        ft = ca.substitute(ca.jacobian(rhs(ts, y, p), ts), ts, t)
        top = ca.mtimes(Jy, Qm[:n, :]) + ca.mtimes(ft, Qm[n:, :])
        dQ = ca.vertcat(top, ca.SX.zeros(1, m))
    else:
        dQ = ca.mtimes(Jy, Qm)
    outs = [ca.densify(e) for e in (rhs(t, y, p), ca.reshape(dQ.T, m * m, 1), div(t, y, p))]
    outs = ca.cse(outs) if hasattr(ca, "cse") else outs
    return ca.Function("field", [t, y, Q, p], outs, ["t", "y", "Q", "p"], ["f", "dQ", "div"],
                       {"live_variables": False})


def _regrouped(system):
    """The generated rhs, Jacobian and divergence with their time/parameter parts grouped
    (:func:`regroup`), as CasADi functions of ``(t, y, p)``."""
    import casadi as ca

    mod = system.casadi
    n, npar = system.dimension, len(system.parameters)
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", n), ca.SX.sym("p", npar)
    exprs = [ca.densify(mod.rhs()(t, y, p)), ca.densify(mod.jacobian()(t, y, p)),
             ca.densify(mod.divergence()(t, y, p))]
    exprs = regroup(exprs, ca.vertcat(t, p))
    return tuple(ca.Function(name, [t, y, p], [e])
                 for name, e in zip(("rhs", "jacobian", "divergence"), exprs, strict=True))


def op_counts(fn) -> dict[str, int]:
    """Instruction counts of a CasADi SX function by operation name (inputs, outputs and
    constants excluded): the basis of the flop estimate of the benchmark."""
    import casadi as ca

    names = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_")}
    out: dict[str, int] = {}
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        if op in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER):
            continue
        name = names.get(op, str(op))
        out[name] = out.get(name, 0) + 1
    return out


def _flow_field(system, configuration: bool, quadrature):
    """``f(t, y, q, p) -> (y', q')`` (``q`` of size at least 1; ``q'`` only when the
    configuration or a quadrature is carried) with its time/parameter parts grouped, and the
    size of ``q``."""
    import casadi as ca

    mod = system.casadi
    n, npar = system.dimension, len(system.parameters)
    nc = len(system.configuration_names) if configuration else 0
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", n), ca.SX.sym("p", npar)
    nz = 0 if quadrature is None else int(quadrature.size1_out(0))
    nq = nc + nz
    qs = ca.SX.sym("q", max(nq, 1))
    exprs = [ca.densify(mod.rhs()(t, y, p))]
    if nq:
        parts = []
        if nc:
            parts.append(ca.densify(mod.configuration()(t, y, qs[:nc], p)))
        if nz:
            parts.append(ca.densify(quadrature(t, y, p)))
        exprs.append(ca.vertcat(*parts))
    exprs = regroup(exprs, ca.vertcat(t, p))
    return ca.Function("f", [t, y, qs, p], exprs), nq


def flow_field_function(system, *, configuration: bool = True):
    """The field of :func:`flow_step_function` for the compiled stage kernel
    (:func:`sleigh.tangent.c_emitter.emit_rk`): ``field(t, y, q, p) -> (y', q')`` with the
    configuration, ``field(t, y, p) -> y'`` without."""
    import casadi as ca

    f, nq = _flow_field(system, configuration, None)
    n, npar = system.dimension, len(system.parameters)
    t, y, p = ca.SX.sym("t"), ca.SX.sym("y", n), ca.SX.sym("p", npar)
    if nq:
        q = ca.SX.sym("q", nq)
        ins, outs = [t, y, q, p], f(t, y, q, p)
    else:
        r = f(t, y, ca.SX.zeros(1), p)
        ins, outs = [t, y, p], [r[0] if isinstance(r, (list, tuple)) else r]
    outs = [ca.densify(e) for e in outs]
    outs = ca.cse(outs) if hasattr(ca, "cse") else outs
    return ca.Function("flow_field", ins, outs, {"live_variables": False})


def flow_step_function(system, *, configuration: bool = True, quadrature=None):
    """CasADi SX function of one RK8 step of the state and, with ``configuration``, of
    ``(phi, X, Y)`` from the generated configuration equations; no tangent frame.

    ``step(t, h, y, q, p) -> (y_next, q_next)`` (``q`` of size 0 without the configuration):
    the input of the compiled flow kernel (:func:`sleigh.tangent.c_emitter.flow_source`).
    ``quadrature``: a CasADi function of ``(t, y, p)`` (a column) whose integral is carried
    in the last entries of ``q``, after the configuration (the optimal gaits integrate the
    forward speed this way, :mod:`sleigh.optimize`).
    """
    import casadi as ca

    from sleigh.integrate.ensemble import RK8

    n, npar = system.dimension, len(system.parameters)
    f, nq = _flow_field(system, configuration, quadrature)
    p = ca.SX.sym("p", npar)
    t, y = ca.SX.sym("t"), ca.SX.sym("y", n)
    h = ca.SX.sym("h")
    q = ca.SX.sym("q", nq)

    def field(tt, yy, qq):
        out = f(tt, yy, qq if nq else ca.SX.zeros(1), p)
        out = out if isinstance(out, (list, tuple)) else [out]
        return out[0], (out[1] if nq else ca.SX.zeros(0))

    A, b, c = RK8.A, RK8.b, RK8.c
    ks = []
    for i in range(RK8.stages):
        yi, qi = y, q
        for j in range(i):
            if A[i, j] != 0.0:
                yi = yi + (h * A[i, j]) * ks[j][0]
                if nq:
                    qi = qi + (h * A[i, j]) * ks[j][1]
        ks.append(field(t + c[i] * h, yi, qi))
    yn, qn = y, q
    for i in range(RK8.stages):
        if b[i] != 0.0:
            yn = yn + (h * b[i]) * ks[i][0]
            if nq:
                qn = qn + (h * b[i]) * ks[i][1]
    outs = [ca.densify(yn), ca.densify(qn) if nq else ca.SX.zeros(0)]
    outs = ca.cse(outs) if hasattr(ca, "cse") else outs
    return ca.Function("rk8_flow_step", [t, h, y, q, p], outs, ["t", "h", "y", "q", "p"],
                       ["y_next", "q_next"], {"live_variables": False})
