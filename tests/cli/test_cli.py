"""The CLI over the API: laws, derive, generate (including a user's own law)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import sleigh
from derive.algebra.zero import is_zero
from sleigh import cli

LAWS = Path(__file__).resolve().parents[2] / "derive" / "laws"


def test_laws_lists_name_and_summary(capsys):
    assert cli.main(["laws"]) == 0
    out = capsys.readouterr().out
    assert "transverse" in out and "paper section 3" in out
    assert len(out.strip().splitlines()) >= 6


@pytest.mark.parametrize("name", ["transverse", "classic"])
def test_derive_json_parses_back(models, capsys, name):
    assert cli.main(["derive", name, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    system = models(name).dimensionless or models(name).dimensional
    assert data["state"] == [str(s) for s in system.state]
    assert data["time"] == str(system.time)
    assert data["parameters"] == [str(s) for s in system.parameters]
    assert set(data) >= {"state", "time", "parameters", "rhs", "velocities", "configuration",
                         "divergence"}
    names = {str(s): s for s in (*system.state, system.time, *system.parameters,
                                 *system.configuration_state)}
    parse = lambda e: sp.sympify(e, locals=names)  # noqa: E731
    for text, expr in zip(data["rhs"], system.rhs, strict=True):
        assert is_zero(parse(text) - expr)
    assert is_zero(parse(data["divergence"]) - system.divergence)
    assert is_zero(parse(data["velocities"]["omega"]) - system.velocities["omega"])
    assert len(data["configuration"]) == 3


def test_derive_dimensional_form_and_latex(capsys):
    assert cli.main(["derive", "transverse", "--form", "dimensional", "--latex"]) == 0
    out = capsys.readouterr().out
    assert r"\frac{dP}{dt}" in out and r"\sin{\left(\Omega t \right)}" in out


def test_derive_unknown_law_exit_2(capsys):
    assert cli.main(["derive", "no_such_law"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no_such_law" in err


def test_user_law_outside_the_repository(tmp_path, capsys, monkeypatch):
    """A law file of the user's own goes through `sleigh generate --out` and sleigh.load."""
    text = (LAWS / "transverse.toml").read_text().replace('name = "transverse"',
                                                          'name = "my_sleigh"')
    law = tmp_path / "laws" / "my_sleigh.toml"
    law.parent.mkdir()
    law.write_text(text)
    out = tmp_path / "gen"
    assert cli.main(["generate", str(law), "--out", str(out)]) == 0
    assert (out / "my_sleigh" / "dimensionless_numpy.py").is_file()
    assert (out / "registry.py").is_file() and (out / "MANIFEST.json").is_file()
    capsys.readouterr()
    mine = sleigh.load("my_sleigh", path=out, alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    ref = sleigh.load("transverse", alpha=0.5, delta=0.3, mu=0.64, J=0.25)
    y = np.array([[0.1, 0.3], [-0.4, 0.2]])
    np.testing.assert_array_equal(mine.rhs(1.0, y), ref.rhs(1.0, y))
    # through the environment variable too, and `sleigh laws` lists it
    monkeypatch.setenv("SLEIGH_PATH", str(out))
    assert "my_sleigh" in sleigh.laws()
    assert cli.main(["laws"]) == 0
    assert "my_sleigh" in capsys.readouterr().out
    # a second law merges into the same folder's registry
    law2 = tmp_path / "laws" / "my_classic.toml"
    law2.write_text((LAWS / "classic.toml").read_text().replace('"classic"', '"my_classic"'))
    assert cli.main(["generate", str(law2), "--out", str(out)]) == 0
    assert {"my_sleigh", "my_classic"} <= set(sleigh.laws(path=out))


def test_generate_into_missing_registry_folder_is_a_clear_error(tmp_path):
    with pytest.raises(sleigh.SleighError, match="no registry.py"):
        sleigh.load("transverse", path=tmp_path, alpha=0.5, delta=0.3, mu=0.64, J=0.25)
