"""The symbolic benchmark set (``sleigh derive`` and ``sleigh generate --out`` on every law of
``benchmarks/laws/``, each a fresh process) and derive + generate against
sympy.physics.mechanics (KanesMethod), side by side.

Targets: ``sleigh derive LAW`` (the text) < 10 s and ``sleigh generate LAW --out DIR`` < 20 s
on every law of the set (medians of fresh processes, stopped at ``--cap`` seconds), and our
derive + generate for n = 1, 2, 4, 8 general points within 1.5 times KanesMethod's time in
the same run (ours/peer <= 1.5). The load average is printed with the tables. The
before/after figures are in benchmarks/results_symbolic.md.

    .venv/bin/python benchmarks/bench_derive.py --only rotor_point --repeat 1   # one law
    .venv/bin/python benchmarks/bench_derive.py --no-kane                       # the set only
    .venv/bin/python benchmarks/bench_derive.py --no-set                        # Kane only

The comparison with KanesMethod:

What is measured, per law (the shipped ``transverse`` and general laws of n = 1, 2, 4, 8
points), in one process:

ours
    wall time of ``derive.load_law`` + ``derive.derive`` + ``derive.pipeline.render_law``
    (the numpy and CasADi modules of every form the law declares, kept in memory, nothing
    written). The sympy cache is cleared before every timed run, so each repetition starts
    cold; modules are imported once, before any timing.
peer
    wall time of building the same system with ``sympy.physics.mechanics`` and solving its
    equations for the accelerations: generalized coordinates x, y, phi; generalized speeds
    u1 = v1 (velocity of the contact point R along the knife edge, in the body frame),
    u2 = v2 (across it), u3 = omega; the knife edge as the nonholonomic constraint u2 = 0
    (``u_dependent`` / ``velocity_constraints``); the platform a RigidBody with centre of mass
    d and inertia I_s about R; each moving point a Particle at rho_i(t) in the body frame
    (explicit time dependence through ``dynamicsymbols._t``); ``kanes_equations`` with no
    loads, then the 3x3 system mass_matrix * u' = forcing, taken on u2 = 0, solved
    symbolically (``LUsolve``, no simplification) for d(v1)/dt and d(omega)/dt. The peer
    generates no code, so its time covers less work than ours. Same cache policy.

The general law of n points (written as TOML files into a temporary folder; parameters
m_s, I_s, d1, d2, Omega and, per point i, m_i, a_i, b_i, e_i, h_i, f_i, g_i; period
2*pi/Omega; no dimensionless form) moves point i on the trigonometric polynomial with two
harmonics of Omega

    rho1_i(t) = a_i + b_i*sin(Omega*t) + e_i*cos(2*Omega*t)
    rho2_i(t) = h_i + f_i*sin(2*Omega*t) + g_i*cos(Omega*t)

The harmonics case (full run only) is one point across the knife edge on a flat sum of 50
harmonics, rho = (a, sum_j b/j sin(j Omega t)): the size of a single position rather than the
number of points (the peer is not run for it).

Reported: the median wall time over 3 repetitions (1 when the first run took longer than
20 s; the peer is skipped for n = 8 when n = 4 took longer than 120 s), the ratio peer/ours,
the size of the generated code (bytes of all numpy + CasADi modules; for ``transverse`` this
includes its dimensionless form) and the count_ops of the cse'd dimensional right-hand side
(dP/dt, dM/dt; same cse options as the code generator), the count_ops of the peer's cse'd
accelerations (d(v1)/dt, d(omega)/dt, unsimplified), and the growth of our sizes with n.

Correctness, once per law: at 3 random points (parameters with their sign assumptions,
I_s > m_s |d|^2, random v1, omega, t) the accelerations of the peer are compared with ours,
obtained from our (P, M) system through the momenta: (P, M) = A(t) (v1, omega) + b(t)
(``model.momenta``), so A (v1', omega') = (P', M') - d(P, M)/dt at fixed (v1, omega).
Evaluated with mpmath at 30 digits; the deviation is max |a_peer - a_ours| / max |a_ours|
over both components and all points.

    .venv/bin/python benchmarks/bench_derive.py                # full run (many minutes)
    .venv/bin/python benchmarks/bench_derive.py --quick        # n = 1, 2; one repetition
    .venv/bin/python benchmarks/bench_derive.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

import mpmath
import sympy as sp
from sympy.core.cache import clear_cache
from sympy.physics import mechanics as me

import derive
from derive import pipeline
from derive.law.symbols import M, P, omega, t, v1

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_invariants import bench_laws, judge, load_text, print_table, selected  # noqa: E402
from bench_invariants import measure as measure_cli  # noqa: E402

SLOW_FIRST_RUN_S = 20.0   # above this, a measurement is not repeated
KANE_RATIO = 1.5          # target: ours <= 1.5 x KanesMethod
PEER_N8_GUARD_S = 120.0   # skip the peer at n = 8 when n = 4 took longer than this
SAMPLES = 3
HARMONICS = 50            # the harmonics case: one point on a sum of this many harmonics
DIGITS = 30


# --- the general law ------------------------------------------------------------------------

def general_law_toml(n: int) -> str:
    """TOML text of the general law with ``n`` points (see the module docstring)."""
    lines = [
        "[law]",
        f'name = "general_{n}"',
        f'summary = "{n} point(s) on trigonometric polynomials with two harmonics of Omega"',
        'period = "2*pi/Omega"',
        "",
        "[parameters]",
        'm_s   = { positive = true, doc = "platform mass" }',
        'I_s   = { positive = true, doc = "platform moment of inertia about R" }',
        'd1    = { real = true, doc = "platform centre of mass along the knife edge" }',
        'd2    = { real = true, doc = "platform centre of mass across the knife edge" }',
        'Omega = { positive = true, doc = "base angular frequency" }',
    ]
    for i in range(1, n + 1):
        lines.append(f'm_{i} = {{ positive = true, doc = "mass of point {i}" }}')
        for c in "abehfg":
            lines.append(f'{c}_{i} = {{ real = true, doc = "coefficient {c} of point {i}" }}')
    for i in range(1, n + 1):
        lines += [
            "",
            "[[points]]",
            f'mass = "m_{i}"',
            f'rho  = ["a_{i} + b_{i}*sin(Omega*t) + e_{i}*cos(2*Omega*t)",',
            f'        "h_{i} + f_{i}*sin(2*Omega*t) + g_{i}*cos(Omega*t)"]',
        ]
    return "\n".join(lines) + "\n"


def harmonics_law_toml(h: int) -> str:
    """TOML text of one point across the knife edge on a flat sum of ``h`` harmonics,
    rho2(t) = sum_j b/j sin(j Omega t) (see the module docstring)."""
    rho2 = " + ".join(f"b/{j}*sin({j}*Omega*t)" for j in range(1, h + 1))
    return "\n".join([
        "[law]", f'name = "harmonics_{h}"',
        f'summary = "one point across the knife edge on a sum of {h} harmonics"',
        'period = "2*pi/Omega"', "", "[parameters]",
        "m_s = { positive = true }", "I_s = { positive = true }", "d1 = { real = true }",
        "d2 = { real = true }", "m_p = { positive = true }", "a = { real = true }",
        "b = { positive = true }", "Omega = { positive = true }", "",
        "[[points]]", 'mass = "m_p"', f'rho = ["a", "{rho2}"]',
    ]) + "\n"


# --- ours -----------------------------------------------------------------------------------

def run_ours(source):
    """One cold run of load + derive + generate; (law, model, files, seconds per stage)."""
    clear_cache()
    t0 = time.perf_counter()
    law = derive.load_law(source)
    t1 = time.perf_counter()
    model = derive.derive(law)
    t2 = time.perf_counter()
    files, _ = pipeline.render_law(law, model)
    t3 = time.perf_counter()
    return law, model, files, {"load": t1 - t0, "derive": t2 - t1, "generate": t3 - t2,
                               "total": t3 - t0}


def cse_ops(exprs) -> int:
    """count_ops of the cse'd expressions (replacements and reduced outputs)."""
    subs, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"),
                           optimizations="basic", order="canonical")
    return int(sum(sp.count_ops(e) for _, e in subs) + sum(sp.count_ops(e) for e in reduced))


# --- the peer: sympy.physics.mechanics.KanesMethod -----------------------------------------

def run_peer(law):
    """One cold run of the KanesMethod derivation; (accelerations, symbols, seconds).

    The accelerations (d(v1)/dt, d(omega)/dt) are returned with u1, u3 and the time of
    ``dynamicsymbols`` replaced by plain symbols, for the numeric comparison (not timed).
    """
    clear_cache()
    t0 = time.perf_counter()
    tt = me.dynamicsymbols._t
    x, y, phi = me.dynamicsymbols("x y phi")
    u1, u2, u3 = me.dynamicsymbols("u1 u2 u3")
    N = me.ReferenceFrame("N")
    B = me.ReferenceFrame("B")
    B.orient_axis(N, N.z, phi)
    B.set_ang_vel(N, u3 * B.z)
    O = me.Point("O")
    O.set_vel(N, 0)
    R = O.locatenew("R", x * N.x + y * N.y)
    R.set_vel(N, u1 * B.x + u2 * B.y)
    kd = [
        u1 - (x.diff(tt) * sp.cos(phi) + y.diff(tt) * sp.sin(phi)),
        u2 - (-x.diff(tt) * sp.sin(phi) + y.diff(tt) * sp.cos(phi)),
        u3 - phi.diff(tt),
    ]
    d1, d2 = (e.xreplace({t: tt}) for e in law.platform_com)
    G = R.locatenew("G", d1 * B.x + d2 * B.y)
    G.v2pt_theory(R, N, B)
    bodies = [me.RigidBody("platform", G, B, law.platform_mass,
                           (me.inertia(B, 0, 0, law.platform_inertia), R))]
    for i, p in enumerate(law.points):
        r = p.rho[0].xreplace({t: tt}) * B.x + p.rho[1].xreplace({t: tt}) * B.y
        Q = R.locatenew(f"Q{i}", r)
        Q.set_vel(N, R.vel(N) + B.ang_vel_in(N).cross(r) + r.dt(B))
        bodies.append(me.Particle(f"point{i}", Q, p.mass))
    km = me.KanesMethod(N, q_ind=[x, y, phi], u_ind=[u1, u3], kd_eqs=kd,
                        u_dependent=[u2], velocity_constraints=[u2])
    km.kanes_equations(bodies, [])
    # speeds are ordered u_ind + u_dependent = (u1, u3, u2); the motion lies on u2 = 0
    on = {u2: 0}
    mm = km.mass_matrix.xreplace(on)
    forcing = km.forcing.xreplace(on)
    udot = mm.LUsolve(forcing)
    acc = (udot[0], udot[1])
    seconds = time.perf_counter() - t0
    s1, s3, st = sp.symbols("u1_ u3_ t_", real=True)
    plain = {u1: s1, u3: s3, x: 0, y: 0, phi: 0}
    acc = tuple(a.xreplace(plain).xreplace({tt: st}) for a in acc)
    return acc, (s1, s3, st), seconds


# --- correctness ----------------------------------------------------------------------------

def random_point(law, rng: random.Random) -> dict:
    """Values of the free parameters, respecting their sign assumptions, with
    I_s > m_s |d|^2 (a physical platform)."""
    vals = {}
    for s in law.symbols:
        v = rng.uniform(0.4, 1.6)
        if s.is_negative:
            v = -v
        elif not (s.is_positive or s.is_nonnegative) and rng.random() < 0.5:
            v = -v
        vals[s] = v
    d = [float(e.xreplace(vals)) for e in law.platform_com]
    ms = float(law.platform_mass.xreplace(vals))
    if law.platform_inertia.is_Symbol:
        vals[law.platform_inertia] = ms * (d[0] ** 2 + d[1] ** 2) + rng.uniform(0.5, 1.5)
    return vals


def deviation(law, model, peer, *, samples: int = SAMPLES, seed: int = 7) -> float:
    """max |a_peer - a_ours| / max |a_ours| over (v1', omega') at random points."""
    acc_peer, (s1, s3, st), _ = peer
    params = list(law.symbols)
    mom = sp.Matrix([model.momenta["P"], model.momenta["M"]])
    A = mom.jacobian([v1, omega])
    dmom = mom.diff(t)            # at fixed (v1, omega): A'(t) (v1, omega) + b'(t)
    rhs = sp.Matrix(model.dimensional.rhs)
    f_mom = sp.lambdify([v1, omega, t, *params], [list(mom), list(A), list(dmom)], "mpmath")
    f_rhs = sp.lambdify([P, M, t, *params], list(rhs), "mpmath")
    f_peer = sp.lambdify([s1, s3, st, *params], list(acc_peer), "mpmath")
    rng = random.Random(seed)
    worst = 0.0
    with mpmath.workdps(DIGITS):
        for _ in range(samples):
            vals = random_point(law, rng)
            pv = [mpmath.mpf(vals[s]) for s in params]
            w1, w3, tv = (mpmath.mpf(rng.uniform(-1.5, 1.5)) for _ in range(3))
            (pm, a, dmv) = f_mom(w1, w3, tv, *pv)
            dp = f_rhs(pm[0], pm[1], tv, *pv)
            amat = mpmath.matrix([[a[0], a[1]], [a[2], a[3]]])
            ours = mpmath.lu_solve(amat, mpmath.matrix([dp[0] - dmv[0], dp[1] - dmv[1]]))
            theirs = f_peer(w1, w3, tv, *pv)
            scale = max(abs(ours[0]), abs(ours[1]))
            diff = max(abs(theirs[0] - ours[0]), abs(theirs[1] - ours[1]))
            worst = max(worst, float(diff / scale))
    return worst


# --- the run --------------------------------------------------------------------------------

def measure(func, arg, reps: int, seconds):
    """Run ``func(arg)`` up to ``reps`` times (once when the first run is slow); the last
    result and the list of times (``seconds(result)``)."""
    times, result = [], None
    for k in range(reps):
        result = func(arg)
        times.append(seconds(result))
        if k == 0 and times[0] > SLOW_FIRST_RUN_S:
            break
    return result, times


def bench(cases, *, reps: int, log) -> list[dict]:
    rows = []
    peer_time = {}
    for label, n, source in cases:
        row = {"law": label, "n": n}
        log(f"[{label}] ours ...")
        (law, model, files, stages), times = measure(run_ours, source, reps,
                                                     lambda r: r[-1]["total"])
        row.update(ours_s=statistics.median(times), ours_runs=times, ours_stages=stages,
                   code_bytes=sum(len(v) for v in files.values()),
                   code_files=sorted(files),
                   rhs_cse_ops=cse_ops(model.dimensional.rhs))
        log(f"[{label}] ours {row['ours_s']:.2f} s; peer ...")
        if label.startswith("harmonics"):
            row.update(peer_s=None, peer_runs=[], deviation=None,
                       note="peer not run: this case measures the size of one law's positions")
        elif n == 8 and peer_time.get(4, 0.0) > PEER_N8_GUARD_S:
            row.update(peer_s=None, peer_runs=[], deviation=None,
                       note=f"peer skipped: n = 4 took {peer_time[4]:.0f} s "
                            f"(> {PEER_N8_GUARD_S:.0f} s)")
        else:
            peer, ptimes = measure(run_peer, law, reps, lambda r: r[-1])
            peer_time[n] = statistics.median(ptimes)
            row.update(peer_s=peer_time[n], peer_runs=ptimes)
            log(f"[{label}] peer {row['peer_s']:.2f} s; checking ...")
            row["deviation"] = deviation(law, model, peer)
            row["peer_acc_cse_ops"] = cse_ops(peer[0])
        rows.append(row)
    return rows


def table(rows) -> str:
    head = ("law", "n", "ours s", "peer s", "ours/peer", "mark", "code bytes", "rhs ops (cse)",
            "peer acc ops (cse)", "max rel dev")
    body = []
    for r in rows:
        peer = r.get("peer_s")
        body.append((
            r["law"], str(r["n"]), f"{r['ours_s']:.2f}",
            "skipped" if peer is None else f"{peer:.2f}",
            "-" if peer is None else f"{r['ours_s'] / peer:.2f}",
            "-" if peer is None or not r["law"].startswith("general") else
            ("pass" if r["ours_s"] <= KANE_RATIO * peer else "FAIL"),
            str(r["code_bytes"]), str(r["rhs_cse_ops"]),
            str(r.get("peer_acc_cse_ops", "-")),
            "-" if r.get("deviation") is None else f"{r['deviation']:.1e}",
        ))
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    fmt = "  ".join("{:<%d}" % w if i == 0 else "{:>%d}" % w for i, w in enumerate(widths))
    lines = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*b) for b in body]
    lines.append("")
    lines.append("ours: stages of the timed run (load / derive / generate, seconds)")
    for r in rows:
        s = r["ours_stages"]
        runs = ", ".join(f"{x:.2f}" for x in r["ours_runs"])
        pruns = ", ".join(f"{x:.2f}" for x in r.get("peer_runs", []))
        lines.append(f"  {r['law']:<12} {s['load']:.2f} / {s['derive']:.2f} / "
                     f"{s['generate']:.2f}   runs ours [{runs}]  peer [{pruns}]")
        if r.get("note"):
            lines.append(f"  {'':<12} {r['note']}")
    return "\n".join(lines)


def growth(rows) -> str:
    """Bytes and ops per point, the increment per added point and the local exponent
    log(size(n2) / size(n1)) / log(n2 / n1) (at most 1: at most linear growth)."""
    gen = [r for r in rows if r["law"].startswith("general")]  # the harmonics case is apart
    if not gen:
        return ""
    lines = ["growth of the generated code with n (general laws)",
             f"  {'n':>2}  {'bytes':>8}  {'bytes/pt':>8}  {'+bytes/added pt':>15}  {'exp':>5}"
             f"  {'ops':>6}  {'ops/pt':>6}  {'+ops/added pt':>13}  {'exp':>5}"]
    prev = None
    for r in gen:
        n, b, o = r["n"], r["code_bytes"], r["rhs_cse_ops"]
        if prev is None:
            inc_b = inc_o = exp_b = exp_o = "-"
        else:
            pn, pb, po = prev
            inc_b = f"{(b - pb) / (n - pn):.0f}"
            inc_o = f"{(o - po) / (n - pn):.0f}"
            exp_b = f"{math.log(b / pb) / math.log(n / pn):.2f}"
            exp_o = f"{math.log(o / po) / math.log(n / pn):.2f}"
        lines.append(f"  {n:>2}  {b:>8}  {b / n:>8.0f}  {inc_b:>15}  {exp_b:>5}"
                     f"  {o:>6}  {o / n:>6.0f}  {inc_o:>13}  {exp_o:>5}")
        prev = (n, b, o)
    return "\n".join(lines)


def bench_set(only: str, repeat: int, cap: float, log) -> list[dict]:
    """``sleigh derive LAW`` and ``sleigh generate LAW --out DIR`` on the benchmark set."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_set_") as tmp:
        for path in bench_laws():
            for label, cargs, target in (
                    (f"{path.stem}: derive", ["derive", str(path)], 10.0),
                    (f"{path.stem}: generate --out", ["generate", str(path), "--out", tmp], 20.0)):
                if not selected(label, only):
                    continue
                log(f"[{label}] ...")
                res = measure_cli(cargs, repeat, cap)
                rows.append({"label": label, "res": res, "target": target,
                             "mark": judge(res, target)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="one run per row; Kane for n = 1, 2 only")
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per set row (default 3)")
    ap.add_argument("--only", default="",
                    help="set rows: only those whose label holds this (or one of these, comma-separated)")
    ap.add_argument("--cap", type=float, default=300.0, help="stop a set run after this many seconds")
    ap.add_argument("--no-set", action="store_true", help="skip the benchmark set")
    ap.add_argument("--no-kane", action="store_true", help="skip the KanesMethod comparison")
    ap.add_argument("--sizes", default="", help="Kane: the numbers of points, e.g. 1,2,4,8")
    ap.add_argument("--no-harmonics", action="store_true", help="Kane: skip the 50-harmonic case")
    ap.add_argument("--json", metavar="FILE", help="write the results to FILE")
    args = ap.parse_args(argv)
    sizes = (1, 2) if args.quick else (1, 2, 4, 8)
    if args.sizes:
        sizes = tuple(int(x) for x in args.sizes.split(","))
    repeat = 1 if args.quick else args.repeat

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    start_load = load_text()
    set_rows = [] if args.no_set else bench_set(args.only, repeat, args.cap, log)
    rows = []
    if not args.no_kane:
        with tempfile.TemporaryDirectory(prefix="bench_derive_") as tmp:
            cases = [("transverse", 1, "transverse")]
            for n in sizes:
                path = Path(tmp) / f"general_{n}.toml"
                path.write_text(general_law_toml(n))
                cases.append((f"general_{n}", n, str(path)))
            if not (args.quick or args.no_harmonics):
                path = Path(tmp) / f"harmonics_{HARMONICS}.toml"
                path.write_text(harmonics_law_toml(HARMONICS))
                cases.append((f"harmonics_{HARMONICS}", 1, str(path)))
            rows = bench(cases, reps=min(repeat, SAMPLES), log=log)
    print(f"{start_load} at the start, {load_text()} at the end "
          f"(python {platform.python_version()}, sympy {sp.__version__})")
    if set_rows:
        print()
        print_table("sleigh derive / generate on benchmarks/laws", set_rows, repeat)
    if rows:
        print()
        print(f"derive + generate vs sympy.physics.mechanics KanesMethod, in one process "
              f"({'quick' if args.quick else 'full'} run; target ours/peer <= {KANE_RATIO:g} "
              f"for the general laws)")
        print()
        print(table(rows))
        print()
        print(growth(rows))
    if args.json:
        Path(args.json).write_text(json.dumps({"python": platform.python_version(),
                                               "sympy": sp.__version__, "quick": args.quick,
                                               "set": set_rows, "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
