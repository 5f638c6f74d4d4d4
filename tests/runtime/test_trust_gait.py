"""An optimum is checked to second order (docs/optimize.md, "What the point is").

The law: a rod spinning at the rate Omega on the platform, its centre on a circle of radius
|h| about the spin axis, with viscous resistance. The mean speed of its limit cycle is even
in h (h -> -h is half a period of phase) and vanishes at h = 0, where nothing moves the
mass distribution: the middle of the box h in [-0.1, 0.1] is a stationary point and the
*worst* point of the box (about 0.0393 at either bound). From that start alone IPOPT
reports "solve succeeded" there; the result must say that it is a minimum, and the several
starts of the default must find the bounds.

Also: mean-speed is accepted for a law whose [dissipation] coefficients are declared
``real = true`` (the generated DISSIPATIVE, not a guess from REGION), and for a law without
[dissipation] whose orbit settles on a stable cycle (the paper's fig55 parameters of
transverse); it is refused, in true words, where the speed grows or meets a saddle."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sleigh
from sleigh import cli
from sleigh.analysis.poincare import stroboscopic_map
from sleigh.core.errors import ParameterError
from sleigh.optimize import optimize_gait, simulate_objective

from ..runner import run

LAW = """
[law]
name = "NAME"
summary = "A rod spinning at the rate Omega on the platform, its centre offset by h from the axis"
period = "2*pi/Omega"

[parameters]
m_s   = { positive = true, doc = "platform mass" }
I_s   = { positive = true, doc = "platform moment of inertia about R" }
d1    = { real = true,     doc = "platform centre of mass along the knife edge" }
d2    = { value = 0,       doc = "platform centre of mass across the knife edge" }
m_r   = { positive = true, doc = "mass of the rod" }
I_r   = { positive = true, doc = "moment of inertia of the rod about its centre" }
a     = { real = true,     doc = "position of the spin axis along the knife edge" }
h     = { real = true,     doc = "offset of the rod's centre from the spin axis" }
Omega = { positive = true, doc = "spin rate" }
c_s   = { FRICTION = true, doc = "viscous resistance along the knife edge" }
c_w   = { FRICTION = true, doc = "viscous resistance in turning" }

[[bodies]]
name     = "rod"
mass     = "m_r"
inertia  = "I_r"
position = ["a + h*cos(Omega*t)", "h*sin(Omega*t)"]
angle    = "Omega*t"

[dissipation]
along   = "c_s"
turning = "c_w"
"""
FIXED = dict(m_s=1.0, I_s=0.05, d1=0.1, m_r=0.2, I_r=0.002, a=-0.05, Omega=10.0, c_s=0.5,
             c_w=0.05)
VARY = {"h": (-0.1, 0.1)}
CLI_FIXED = [a for k, v in FIXED.items() for a in ("-p", f"{k}={v!r}")]


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    """spinning_rod (c_s, c_w nonnegative) and spinning_rod_real (declared real = true)."""
    root = tmp_path_factory.mktemp("spinning")
    files = []
    for name, friction in (("spinning_rod", "nonnegative"), ("spinning_rod_real", "real")):
        f = root / f"{name}.toml"
        f.write_text(LAW.replace("NAME", name).replace("FRICTION", friction))
        files.append(str(f))
    out = root / "gen"
    assert cli.main(["generate", *files, "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def from_the_middle(gen):
    return optimize_gait("spinning_rod", vary=VARY, fixed=FIXED, path=gen, starts=1)


def test_the_symmetric_start_is_reported_as_a_minimum(from_the_middle):
    r = from_the_middle
    assert r.status == "solve succeeded"           # IPOPT's word for it
    assert abs(r.optimum["h"]) < 1e-9 and abs(r.value) < 1e-12
    assert not r.optimal
    assert r.optimality.startswith("stationary point, not a maximum: a minimum in h")
    assert r.to_dict()["optimality"] == r.optimality and r.to_dict()["optimal"] is False
    assert r.second_order["free"] == ["h"] and r.second_order["eigenvalues"][0] > 0


def test_the_reduced_hessian_matches_finite_differences_of_the_simulator(from_the_middle, gen):
    """d2<v1>/dh2 at h = 0 from CasADi's Hessian of the Lagrangian against the central
    second difference of the adaptive re-simulation (the quartic term's error is about
    (dh/h_box)**2 relative); the eigenvalue is that curvature times the box width squared."""
    dh = 0.004
    J = [simulate_objective("spinning_rod", dict(FIXED, h=h), path=gen)[0]
         for h in (-dh, 0.0, dh)]
    fd = (J[0] - 2 * J[1] + J[2]) / dh ** 2
    hess = from_the_middle.second_order["hessian"][0][0]
    assert hess == pytest.approx(fd, rel=2e-3)
    assert from_the_middle.second_order["eigenvalues"][0] == pytest.approx(hess * 0.2 ** 2,
                                                                          rel=1e-9)


def test_several_starts_find_the_bounds(gen):
    r = optimize_gait("spinning_rod", vary=VARY, fixed=FIXED, path=gen)   # default starts
    assert len(r.values) == len(r.starts) >= 3
    assert r.starts[0] == {"h": 0.0}
    assert abs(r.optimum["h"]) == pytest.approx(0.1, abs=1e-7)
    side = "lower" if r.optimum["h"] < 0 else "upper"
    assert r.optimality == f"on the bounds: h at its {side} bound" and r.optimal
    # at least as good as the middle and the bounds, re-simulated
    for h in (-0.1, 0.0, 0.1):
        assert r.value >= simulate_objective("spinning_rod", dict(FIXED, h=h), path=gen)[0] - 1e-9
    assert r.value > 0.03 and r.resimulated == pytest.approx(r.value, rel=1e-6)
    assert max(r.multipliers) < 1                  # a cycle the sleigh settles on


def test_cli_reports_what_the_point_is_and_exits_0(gen, capsys):
    base = ["optimize", "gait", "spinning_rod", "--path", str(gen), "--vary", "h:-0.1:0.1",
            *CLI_FIXED, "--starts", "1"]
    rc, stdout, err = run(base, capsys)
    assert rc == 0, err
    assert "best gait found, not shown optimal" in stdout
    assert "stationary point, not a maximum: a minimum in h" in stdout
    rc, stdout, err = run(base[:-1] + ["2", "--seed", "1", "--json"], capsys)
    assert rc == 0, err
    r = json.loads(stdout)
    assert r["optimal"] is True and r["optimality"].startswith("on the bounds: h at its")
    assert len(r["values"]) == 2 and r["second_order"]["dimension"] == 0


def test_mean_speed_on_friction_declared_real(gen):
    """The generated DISSIPATIVE / DISSIPATION say it, whatever the region allows."""
    s = sleigh.load("spinning_rod_real", path=gen, h=0.05, **FIXED)
    assert s.casadi.DISSIPATIVE and tuple(s.casadi.DISSIPATION) == ("c_s", "c_w")
    r = optimize_gait("spinning_rod_real", vary=VARY, fixed=FIXED, path=gen)
    assert r.value == pytest.approx(0.0393227, rel=1e-4)
    with pytest.raises(ParameterError, match="c_s = c_w = 0 has no resistance"):
        optimize_gait("spinning_rod_real", vary=VARY, fixed=dict(FIXED, c_s=0.0, c_w=0.0),
                      path=gen)


def test_mean_speed_on_a_stable_cycle_without_dissipation():
    """transverse at the paper's fig55 parameters has no [dissipation], but its period map
    has a stable fixed point (|multipliers| 0.9936, 0.0071 at alpha = 0.95), which the
    orbit from (0, 1) approaches: mean-speed is that cycle's mean speed."""
    fixed = dict(delta=0.3, mu=0.1, J=0.25)
    r = optimize_gait("transverse", vary={"alpha": (0.9, 1.0)}, fixed=fixed, y0=[0.0, 1.0])
    assert r.status == "solve succeeded"
    assert r.resimulated == pytest.approx(r.value, rel=1e-6)
    assert r.periodicity_defect < 1e-6
    assert max(r.multipliers) < 1
    # the cycle is where the orbit from (0, 1) goes: the compiled RK8 period map at the
    # optimum, 20000 periods (its slow multiplier, about 0.998, to the power 20000 is 1e-14)
    s = sleigh.load("transverse", **fixed, **r.optimum)
    pts = np.asarray(stroboscopic_map(s, [0.0, 1.0], periods=20000).points)
    assert np.max(np.abs(pts[-1] - r.y0)) < 1e-7


@pytest.mark.parametrize("law, kw, words", [
    ("transverse", dict(vary={"alpha": (0.2, 0.8)}, fixed=dict(delta=0.3, mu=0.64, J=0.25)),
     r"transverse has no \[dissipation\], and from rest at the middle of the box \(alpha = "
     r"0.5\) its speed does not settle within 2000 periods \(the fixed point of the period "
     r"map nearest its iterates is a saddle"),
    ("reaction_wheel", dict(vary={"epsilon": (1.0, 2.0)}, form="dimensionless",
                            fixed=dict(beta=0.775862, gamma_s=0.0, gamma_w=0.0)),
     r"reaction_wheel with gamma_s = gamma_w = 0 has no resistance, and from rest at the "
     r"middle of the box \(epsilon = 1.5\) its speed does not settle within \d+ periods "
     r"\(it grows"),
])
def test_mean_speed_refusals_say_what_was_seen(law, kw, words):
    with pytest.raises(ParameterError, match="mean-speed needs a stable limit cycle of the "
                       "speed: " + words) as exc:
        optimize_gait(law, objective="mean-speed", **kw)
    assert "\n" not in str(exc.value) and "use --objective displacement" in str(exc.value)


@pytest.mark.parametrize("eig, words, shown", [
    ([-2.0, -0.5], "optimal (second-order condition holds)", True),
    ([-2.0, 0.5], "saddle point", False),
    ([0.3], "stationary point, not a maximum: a minimum in h", False),
    ([-2.0, 1e-12], "stationary point, second-order condition undecided", False),
    ([], "on the bounds: h at its upper bound", True),
])
def test_second_order_words(eig, words, shown):
    from sleigh.optimize.gait import second_order_status

    so = {"dimension": len(eig), "eigenvalues": eig, "weak": 0, "free": ["h"] if eig else [],
          "at_bound": [] if eig else ["h"], "determined": True}
    text, ok = second_order_status(so, value=1.0, bounds={"h": "upper"})
    assert text.startswith(words) and ok is shown
    if not eig:      # a vertex with a zero marginal value is not shown optimal
        text, ok = second_order_status(dict(so, weak=1), value=1.0, bounds={"h": "upper"})
        assert "not shown optimal" in text and not ok
