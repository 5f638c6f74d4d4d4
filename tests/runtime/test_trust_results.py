"""Results that claim only what they show: a growth exponent is "converged" only when its
interval tells the growth laws apart; a law that is time-dependent without a period has no
period map, and every map-based analysis refuses it in one line; a region condition that is
not finite (inf at mu = 0) is not satisfied."""

from __future__ import annotations

import re

import numpy as np
import pytest

import sleigh
from sleigh.analysis import diffusion, growth, lyapunov, poincare, scattering
from sleigh.cli import main
from sleigh.core.errors import ParameterError

from ..runner import run

# ------------------------------------------------------------------ growth: converged
CHAOTIC = dict(alpha=0.5, delta=0.3, mu=0.64, J=0.25)     # fig. 5's chaotic orbit


def test_growth_is_not_converged_when_the_interval_holds_several_growth_laws():
    """The windows of a chaotic orbit 'agree' only because each has a huge interval: k's
    interval holds 0 (bounded), 1/3, 1/2 and 1 (linear) and the min exponent, so the fit
    cannot tell the regimes apart and must not say converged."""
    s = sleigh.load("transverse", **CHAOTIC)
    res = growth.fit_growth(s, [0.0, 0.3], periods=100)
    lo, hi = res.interval
    assert lo < 0 and hi > 1
    assert not res.converged
    assert res.convergence.startswith("not converged")
    assert f"[{lo:.4g}, {hi:.4g}]" in res.convergence and "--periods" in res.convergence
    assert "0 (bounded)" in res.convergence and "1 (linear)" in res.convergence
    assert res.summary()["converged"] is False


def test_a_narrow_interval_is_converged():
    """delta = 0: k = 1 in every window, an interval of width ~1e-6 holding one law."""
    s = sleigh.load("transverse", alpha=1 / 3, delta=0.0, mu=0.25, J=1 / 16)
    res = growth.fit_growth(s, [0.0, 0.1], periods=40)
    assert res.converged and res.convergence.startswith("converged")


def test_resolved_needs_one_side_of_the_min_exponent_and_one_growth_law():
    assert growth.resolved([0.33, 0.34], 0.1) == ""
    assert growth.resolved([0.999, 1.001], 0.1) == ""
    assert growth.resolved([-0.01, 0.01], 0.1) == ""         # bounded, below 0.1
    assert "1/3, 1/2" in growth.resolved([0.3, 0.6], 0.1)
    assert "min exponent 0.1" in growth.resolved([0.05, 0.2], 0.1)
    assert growth.resolved([-1.536, 1.344], 0.1).startswith("holds 0 (bounded), 1/3, 1/2")
    assert growth.resolved([np.nan, np.nan], 0.1) == "is not finite"


def test_growth_cli_says_not_converged_with_the_interval(capsys):
    rc, out, err = run(["growth", "transverse", *[f"-p{k}={v}" for k, v in CHAOTIC.items()],
                        "--periods", "100"], capsys)
    assert rc == 0, err
    line = next(x for x in out.splitlines() if "converged" in x and "slope" not in x)
    assert line.strip().startswith("not converged: the 95% interval")


# ------------------------------------------------------------------ no period map
DRIFT = '''[law]
name = "drift"
summary = "one point moving once along the platform: time-dependent, no period"

[parameters]
m_s = { positive = true }
I_s = { positive = true }
d1  = { real = true }
d2  = { value = 0 }
m_p = { positive = true }
a   = { real = true }
b   = { real = true }

[[points]]
mass = "m_p"
rho  = ["a", "b*t/(1+t**2)"]
'''
VALUES = dict(m_s=1.0, I_s=2.0, d1=0.1, m_p=0.3, a=0.2, b=0.5)
WHY = "drift (dimensional) is time-dependent without a period"


@pytest.fixture(scope="module")
def drift_folder(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("drift")
    law = tmp / "drift.toml"
    law.write_text(DRIFT)
    out = tmp / "gen"
    assert main(["generate", str(law), "--out", str(out)]) == 0
    return out


@pytest.fixture()
def drift(drift_folder):
    s = sleigh.load("drift", path=drift_folder, **VALUES)
    assert s.functions.AUTONOMOUS is False and s.functions.PERIOD is None and s.period is None
    return s


@pytest.mark.parametrize("name,call", [
    ("period_map", lambda s, T: poincare.period_map(s, [0.0, 0.3], period=T)),
    ("stroboscopic_map", lambda s, T: poincare.stroboscopic_map(s, [0.0, 0.3], periods=5,
                                                                period=T)),
    ("classify", lambda s, T: poincare.classify(s, [0.0, 0.3], periods=40, transient=0,
                                                period=T)),
    ("growth", lambda s, T: growth.fit_growth(s, [0.0, 0.3], periods=10, period=T)),
    ("lyapunov", lambda s, T: lyapunov.lyapunov_spectrum(s, [0.0, 0.3], periods=10,
                                                         transient=0, period=T)),
    ("diffusion", lambda s, T: diffusion.diffusion(s, [0.0, 0.3], period=T)),
    ("scattering", lambda s, T: scattering.scattering_map(s, [-1.0], period=T)),
])
@pytest.mark.parametrize("T", [None, 1.0])
def test_every_map_based_analysis_refuses_a_law_without_a_period(drift, name, call, T):
    with pytest.raises(ParameterError) as exc:
        call(drift, T)
    msg = str(exc.value)
    assert msg.startswith(WHY) and "\n" not in msg and "autonomous" not in msg


@pytest.mark.parametrize("command", [
    ["poincare"], ["poincare", "--period-length", "1", "--periods", "5"],
    ["growth", "--period-length", "1", "--periods", "10"],
    ["lyapunov", "--period-length", "1", "--periods", "10", "--transient", "0"],
    ["diffusion", "--period-length", "1"], ["scattering"],
])
def test_the_cli_refuses_it_in_one_line(drift_folder, command, capsys):
    params = [f"-p{k}={v}" for k, v in VALUES.items()]
    rc, out, err = run([command[0], "drift", "--path", str(drift_folder), *params,
                        *command[1:]], capsys)
    assert rc == 2 and not out
    assert err.count("\n") == 1 and WHY in err


def test_a_chart_refuses_it(drift_folder):
    from sleigh.charts import grid

    with pytest.raises(ParameterError, match=re.escape(WHY)):
        grid.make_spec("drift", x=("a", 0.0, 1.0, 2), y=("b", 0.0, 1.0, 2), path=drift_folder,
                       fixed={k: v for k, v in VALUES.items() if k not in ("a", "b")},
                       y0=[0.0, 0.3], periods=4, transient=0, steps=8)


def test_a_trajectory_of_it_still_counts_time_in_periods(drift_folder, capsys):
    params = [f"-p{k}={v}" for k, v in VALUES.items()]
    rc, out, err = run(["simulate", "drift", "--path", str(drift_folder), *params,
                        "--period-length", "1", "--periods", "2"], capsys)
    assert rc == 0, err
    assert "final state at t = 2" in out


def test_an_autonomous_law_keeps_its_time_t_map():
    """The free sleigh (AUTONOMOUS True, no period): the map over a given time is defined."""
    s = sleigh.load("classic", m_s=1.0, I_s=2.0, d1=0.1, d2=0.2)
    assert s.functions.AUTONOMOUS is True and s.period is None
    orbit = poincare.stroboscopic_map(s, [0.1, 0.2], periods=3, period=1.0)
    assert np.all(np.isfinite(orbit.points))


# ------------------------------------------------------------------ region check
def test_an_infinite_region_value_is_refused():
    """mu = 0: (1 - mu)/mu is inf, which is no positive number."""
    with pytest.raises(ParameterError) as exc:
        sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.0, J=0.25)
    msg = str(exc.value)
    assert "\n" not in msg and "parameter(s) mu of transverse" in msg
    assert "need (1 - mu)/mu > 0" in msg and "got inf (not a finite number)" in msg
    assert sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.0, J=0.25,
                       allow_unphysical=True).values["mu"] == 0.0


def test_a_batch_with_one_infinite_region_value_names_its_index():
    with pytest.raises(ParameterError, match=r"batch index \(1,\).*got inf"):
        sleigh.load("transverse", alpha=0.5, delta=0.3, mu=np.array([0.5, 0.0]), J=0.25)


def test_the_cli_refuses_mu_zero_in_one_line(capsys):
    rc, out, err = run(["simulate", "transverse", "-palpha=0.5", "-pdelta=0.3", "-pmu=0",
                        "-pJ=0.25", "--periods", "1"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "(1 - mu)/mu > 0" in err and "inf" in err
