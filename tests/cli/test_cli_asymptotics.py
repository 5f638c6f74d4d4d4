"""``sleigh asymptotics``: the steps, --json, the one-line refusal (exit 1) and the user
errors (exit 2); ``sleigh chart --curve asymptotic`` (docs/asymptotics.md)."""

import json

import pytest

from ..runner import run


def test_transverse_text_and_json(capsys):
    rc, out, err = run(["asymptotics", "transverse"], capsys)
    assert rc == 0, err
    for words in ("slow manifold", "averaged equation", "growth law", "exponent k = 1/3",
                  "alpha < 0 or alpha > (4*J - 3*mu**2 + 3*mu)/(4*delta)",
                  "assumed so that the slow manifold attracts: delta > 0"):
        assert words in out, out
    rc, out, err = run(["asymptotics", "transverse", "--json"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["applies"] and d["m"] == 2 and d["exponent"] == "1/3"
    assert d["region"]["parameter"] == "alpha"


def test_latex_and_assume(capsys):
    rc, out, _ = run(["asymptotics", "transverse", "--latex", "--assume", "delta < 0"], capsys)
    assert rc == 0
    assert "\\frac" in out and "Z_{1} -> -oo" in out


def test_reaction_wheel_drag_gives_the_mean_speed(capsys):
    rc, out, _ = run(["asymptotics", "reaction_wheel"], capsys)
    assert rc == 0
    assert "balance at the leading-order mean" in out


def test_the_cli_knows_the_highest_order():
    from derive.asymptotics import MAX_ORDER
    from sleigh.cli.asymptotics import MAX_ORDER as CLI_MAX
    assert CLI_MAX == MAX_ORDER


def test_refusal_is_one_line_with_exit_1(capsys):
    rc, out, err = run(["asymptotics", "classic"], capsys)
    assert rc == 1
    assert out.strip() == "classic (dimensional): does not apply: the law has no period to " \
                          "average over"
    rc, out, _ = run(["asymptotics", "classic", "--json"], capsys)
    assert rc == 1 and json.loads(out)["applies"] is False


@pytest.mark.parametrize("argv", [
    ["asymptotics", "transverse", "--order", "0"],
    ["asymptotics", "transverse", "--order", "9"],
    ["asymptotics", "transverse", "--assume", "zeta > 0"],
    ["asymptotics", "transverse", "--assume", "delta"],
    ["asymptotics", "transverse", "--form", "sideways"],
    ["asymptotics", "no_such_law"],
])
def test_user_errors_exit_2_with_one_line(argv, capsys):
    rc, out, err = run(argv, capsys)
    assert rc == 2, (out, err)
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


def test_chart_curve_asymptotic(capsys, tmp_path):
    from types import SimpleNamespace

    from sleigh.cli.chart import _asymptotic_curves

    spec = SimpleNamespace(law="transverse", form=None)
    curves = _asymptotic_curves(spec, SimpleNamespace(path=None))
    assert curves == ["alpha = 0", "alpha = (4*J - 3*mu**2 + 3*mu)/(4*delta)"]
    # a law whose coefficient is positive everywhere has no boundary to draw
    rc, out, err = run(["chart", "reaction_wheel", "--x", "beta:0.2:0.8:3", "--y",
                        "epsilon:0.5:1.5:3", "-p", "gamma_s=0.02", "-p", "gamma_w=0.4",
                        "--plot", str(tmp_path / "c.png"),
                        "--curve", "asymptotic"], capsys)
    assert rc == 2 and "no boundary" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
