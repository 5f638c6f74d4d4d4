"""Dimensions of a law's parameters (docs/laws.md, "Dimensions"): a mistake is refused in
one line naming the file and the key; a consistent law with dimensions, and a law without
them, are read as before."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

import derive
from derive.errors import LawError
from derive.law import dimensions
from sleigh.cli.app import main

LAWS = Path(__file__).parent / "laws"

LAW = '''\
[law]
name = "dims"
summary = "One point across the knife edge, with dimensions"
period = "2*pi/Omega"

[parameters]
m_s   = { positive = true, dim = "M" }
I_s   = { positive = true, dim = "M L^2" }
d1    = { real = true, dim = "L" }
d2    = { value = 0, dim = "L" }
m_p   = { positive = true, dim = "M" }
a     = { real = true, dim = "L" }
b     = { positive = true, dim = "L" }
Omega = { positive = true, dim = "T^-1" }
c_s   = { nonnegative = true, dim = "M T^-1" }

[[points]]
mass = "m_p"
rho  = ["a", "b*sin(Omega*t)"]

[dissipation]
along = "c_s"

[dimensionless]
time       = { tau = "Omega*t" }
state      = { Z1 = "P/(m*b*Omega)", Z2 = "(c2*P + M)/(m*b**2*Omega)" }
parameters = { alpha = "a/b", delta = "c1/b", mu = "m_p/m", J = "(I_s + m_p*a**2)/(m*b**2)", gamma = "c_s/(m*Omega)" }
position   = { X = "x/b", Y = "y/b" }
'''


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "law.toml"
    p.write_text(text)
    return p


def edited(tmp_path: Path, old: str, new: str) -> Path:
    assert old in LAW
    return write(tmp_path, LAW.replace(old, new, 1))


def test_consistent_law_with_dimensions_is_read(tmp_path):
    law = derive.load_law(write(tmp_path, LAW))
    dims = {p.name: p.dim for p in law.parameters}
    assert dims["Omega"] == dimensions.dim(t=-1) and dims["I_s"] == dimensions.dim(m=1, l=2)
    assert dims["d2"] == dimensions.LENGTH


@pytest.mark.parametrize("old, new, key, words", [
    # a length plus a dimensionless sine
    ('"b*sin(Omega*t)"', '"a + sin(Omega*t)"', "[[points]][0] rho[1]",
     ["'a' is L", "'sin(Omega*t)' is 1", "one dimension"]),
    # a mass added to a length
    ('"b*sin(Omega*t)"', '"m_p + b*sin(Omega*t)"', "[[points]][0] rho[1]",
     ["'m_p' is M", "is L"]),
    # the argument of sin has a dimension
    ('"b*sin(Omega*t)"', '"b*sin(b*Omega*t)"', "[[points]][0] rho[1]",
     ["argument of sin must be dimensionless", "'b*Omega*t' is L"]),
    # a mass that is a length
    ('mass = "m_p"', 'mass = "b"', "[[points]][0] mass", ["expected a mass (M)", "'b' is L"]),
    # a dimensional exponent
    ('"b*sin(Omega*t)"', '"b*2**(Omega)"', "[[points]][0] rho[1]",
     ["exponent must be dimensionless", "'Omega' is T^-1"]),
    # the period is a time
    ('period = "2*pi/Omega"', 'period = "2*pi*Omega"', "[law] period",
     ["expected a time (T)", "is T^-1"]),
    # a friction coefficient along the edge is a mass per time (force -c_s v1)
    ('along = "c_s"', 'along = "c_s*b"', "[dissipation] along", ["expected M T^-1", "is M L T^-1"]),
    # a dimensionless parameter that is not
    ('alpha = "a/b"', 'alpha = "a"', "[dimensionless] parameters.alpha",
     ["expected dimensionless (1)", "'a' is L"]),
    # the default platform inertia is I_s: it must be M L^2
    ('I_s   = { positive = true, dim = "M L^2" }', 'I_s   = { positive = true, dim = "M L" }',
     "[platform] inertia (default I_s)", ["expected a moment of inertia (M L^2)"]),
])
def test_dimension_mistake_is_one_line_naming_the_key(tmp_path, old, new, key, words):
    p = edited(tmp_path, old, new)
    with pytest.raises(LawError) as exc:
        derive.load_law(p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}: {key}: "), msg
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_every_parameter_states_a_dimension_when_one_does(tmp_path):
    p = edited(tmp_path, 'a     = { real = true, dim = "L" }', 'a     = { real = true }')
    with pytest.raises(LawError, match=r"\[parameters\] a: missing key 'dim'"):
        derive.load_law(p)


@pytest.mark.parametrize("text", ["X", "L^x", "M/L/T", "", "L^"])
def test_malformed_dimension_names_the_parameter(tmp_path, text):
    p = edited(tmp_path, 'dim = "T^-1"', f'dim = "{text}"')
    with pytest.raises(LawError) as exc:
        derive.load_law(p)
    assert str(exc.value).startswith(f"{p}: [parameters] Omega dim: ")


def test_parse_dim():
    assert dimensions.parse_dim("M L^2 T^-1") == dimensions.dim(1, 2, -1)
    assert dimensions.parse_dim("M*L**2/T") == dimensions.dim(1, 2, -1)
    assert dimensions.parse_dim("1") == dimensions.ONE
    assert dimensions.show_dim(dimensions.parse_dim("L/T^2")) == "L T^-2"


def test_sqrt_and_powers_carry_dimensions():
    dims = {"a": dimensions.LENGTH, "m": dimensions.MASS}
    d = dimensions.dimension_of("sqrt(a**2 + a*a) * m**(1/2)", dims, "w")
    assert d == (Fraction(1, 2), Fraction(1), Fraction(0))
    with pytest.raises(LawError, match="rational number"):
        dimensions.dimension_of("a**pi", dims, "w")
    # zero has every dimension; atan2 wants two of the same
    assert dimensions.dimension_of("a + 0", dims, "w") == dimensions.LENGTH
    with pytest.raises(LawError, match="two arguments of atan2"):
        dimensions.dimension_of("atan2(a, m)", dims, "w")


def test_law_without_dimensions_is_unchanged(tmp_path):
    """Without any dim the same mistakes are not looked for (and the law reads as before)."""
    plain = LAW
    for line in LAW.splitlines():
        if ", dim = " in line:
            plain = plain.replace(line, line.split(", dim = ")[0] + " }")
    plain = plain.replace('"b*sin(Omega*t)"', '"a + sin(Omega*t)"')
    law = derive.load_law(write(tmp_path, plain))
    assert all(p.dim is None for p in law.parameters)


@pytest.mark.parametrize("name", derive.shipped_laws())
def test_shipped_laws_state_dimensions_and_are_checked(name, tmp_path):
    """Every shipped law states its dimensions and passes, and the check runs on it:
    declaring its platform mass (m_s, or the parameter its [platform] names) a length is
    refused."""
    law = derive.load_law(name)
    assert all(p.dim is not None for p in law.parameters)
    lines = derive.law_path(name).read_text().splitlines(keepends=True)
    mass = str(law.platform_mass)
    i = next(i for i, line in enumerate(lines) if line.startswith(f"{mass} "))
    assert 'dim = "M",' in lines[i]
    lines[i] = lines[i].replace('dim = "M",', 'dim = "L",')
    broken = "".join(lines)
    with pytest.raises(LawError, match=r"\[platform\] mass.*: expected a mass"):
        derive.load_law(write(tmp_path, broken))


def test_test_law_with_dimensions_is_read():
    assert all(p.dim is not None for p in derive.load_law(LAWS / "rotor_phase.toml").parameters)


def test_cli_refuses_a_dimension_mistake_with_status_2(tmp_path, capsys):
    p = edited(tmp_path, '"b*sin(Omega*t)"', '"a + sin(Omega*t)"')
    assert main(["derive", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "[[points]][0] rho[1]" in err and str(p) in err
