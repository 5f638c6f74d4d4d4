"""Malformed law files: each gives one clear error naming the file and the key, nothing in
the file is executed, and nothing is written."""

from __future__ import annotations

import pytest
import sympy as sp

import derive
from derive import LawError
from derive.algebra.zero import is_zero
from sleigh import cli

GOOD = """\
[law]
name = "mylaw"
summary = "a test law"
period = "2*pi/Omega"

[parameters]
m_s   = { positive = true }
I_s   = { positive = true }
d1    = { real = true }
d2    = { value = 0 }
m_p   = { positive = true }
a     = { real = true }
b     = { positive = true }
Omega = { positive = true }

[[points]]
mass = "m_p"
rho  = ["a", "b*sin(Omega*t)"]

[dimensionless]
time       = { tau = "Omega*t" }
state      = { Z1 = "P/(m*b*Omega)", Z2 = "(c2*P + M)/(m*b**2*Omega)" }
parameters = { alpha = "a/b", delta = "c1/b", mu = "m_p/m", J = "(I_s + m_p*a**2)/(m*b**2)" }
"""

RHO = 'rho  = ["a", "b*sin(Omega*t)"]'


def harmonics(n: int) -> str:
    """A flat sum of n harmonics of Omega (about 12 syntax nodes each)."""
    return " + ".join(f"b/{i}*sin({i}*Omega*t)" for i in range(1, n + 1))


HUGE = harmonics(160)
CANARY = "sleigh_canary_file"


def _bad(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


# (case, law text, fragments the message must contain)
CASES = [
    ("toml-syntax", GOOD.replace("[law]", "[law", 1), ["TOML syntax error"]),
    ("missing-table", _bad("[parameters]\n", "[params]\n"), ["unknown table", "params"]),
    ("missing-parameters", GOOD.split("[parameters]")[0], ["missing table [parameters]"]),
    ("undeclared-symbol", _bad(RHO, 'rho = ["a", "q*sin(Omega*t)"]'),
     ["[[points]][0] rho[1]", "undeclared symbol 'q'"]),
    ("unknown-function", _bad(RHO, 'rho = ["a", "b*sinc(Omega*t)"]'),
     ["rho[1]", "unknown function 'sinc'"]),
    ("attribute", _bad(RHO, 'rho = ["a.real", "b*sin(Omega*t)"]'),
     ["rho[0]", "attribute access"]),
    ("dunder-call", _bad(RHO, 'rho = ["a", "__import__(\'os\').system(\'touch ' + CANARY + '\')"]'),
     ["rho[1]", "attribute access"]),
    ("dunder-name", _bad(RHO, 'rho = ["__builtins__", "b"]'), ["rho[0]", "forbidden name"]),
    ("lambda", _bad(RHO, 'rho = ["(lambda: 1)()", "b"]'), ["rho[0]", "lambda"]),
    ("would-run-code", _bad(RHO, f'rho = ["a", "open(\'{CANARY}\', \'w\')"]'),
     ["rho[1]", "unknown function 'open'"]),
    ("comprehension", _bad(RHO, 'rho = ["[c for c in ().__class__.__bases__][0]", "b"]'),
     ["rho[0]", "not allowed"]),
    ("string-constant", _bad(RHO, 'rho = ["a", "\'b\'"]'), ["rho[1]", "only numbers"]),
    ("non-numeric-value", _bad("d2    = { value = 0 }", 'd2    = { value = "zero" }'),
     ["[parameters] d2 value", "expected a number"]),
    ("non-numeric-expr", _bad(RHO, 'rho = ["a", true]'), ["rho[1]", "expected an expression"]),
    ("not-periodic", _bad('period = "2*pi/Omega"', 'period = "pi/Omega"'),
     ["[[points]][0] rho[1]", "not periodic"]),
    ("dimensional-survivor", _bad(', J = "(I_s + m_p*a**2)/(m*b**2)"', ""),
     ["[dimensionless]", "still depends on", "I_s"]),
    ("duplicated-name", _bad('alpha = "a/b"', 'a = "a/b"'),
     ["[dimensionless] parameters", "duplicated name 'a'"]),
    ("toml-duplicate-key", _bad("m_p   = { positive = true }", "m_p = { positive = true }\nm_p = { real = true }"),
     ["TOML syntax error"]),
    ("reserved-name", _bad("a     = { real = true }", "t = { real = true }\na = { real = true }"),
     ["[parameters]", "'t' is a reserved name"]),
    ("keyword-name", _bad("a     = { real = true }", "lambda = { real = true }\na = { real = true }"),
     ["[parameters]", "'lambda' is not a valid name"]),
    ("no-assumption", _bad("a     = { real = true }", 'a     = { doc = "x" }'),
     ["[parameters] a", "state an assumption"]),
    ("rho-length", _bad(RHO, 'rho = ["a"]'), ["[[points]][0] rho", "two expressions"]),
    ("huge-power", _bad(RHO, 'rho = ["a", "2**10**10"]'), ["rho[1]", "too large"]),
    ("time-in-mass", _bad('mass = "m_p"', 'mass = "m_p*t"'), ["[[points]][0] mass", "depend on t"]),
    ("missing-summary", _bad('summary = "a test law"\n', ""), ["[law]", "'summary'"]),
    ("negative-mass", _bad('mass = "m_p"', 'mass = "-m_p"'),
     ["[[points]][0] mass", "must be positive", "-m_p"]),
    ("zero-mass", _bad('mass = "m_p"', 'mass = "m_p - m_p"'), ["[[points]][0] mass", "must be positive"]),
    ("negative-platform-value", _bad("m_s   = { positive = true }", "m_s   = { value = -0.5 }"),
     ["[platform] mass (default m_s)", "must be positive", "-1/2"]),
    ("nonpositive-inertia", _bad("I_s   = { positive = true }", "I_s   = { value = 0 }"),
     ["[platform] inertia (default I_s)", "must be positive"]),
    ("too-many-nodes", _bad(RHO, 'rho = ["a", "' + HUGE + '"]'),
     ["[[points]][0] rho[1]", "syntax nodes is too large", "at most 1500"]),
    ("too-deep", _bad(RHO, 'rho = ["a", "b*' + "sin(" * 40 + "Omega*t" + ")" * 40 + '"]'),
     ["[[points]][0] rho[1]", "nested more than 32 levels"]),
]


ROTOR = '\n[[rotors]]\ninertia = "m_p*b**2/4"\nangle = "sin(Omega*t)"\n'
BODY = ('\n[[bodies]]\nmass = "m_p"\ninertia = "m_p*b**2/4"\nposition = ["a", "b*sin(Omega*t)"]\n'
        'angle = "sin(Omega*t)"\n')
FRICTION = '\n[dissipation]\nalong = "m_p*Omega"\nturning = "m_p*b**2*Omega"\n'


def _extra(block: str, old: str, new: str) -> str:
    """GOOD with a rotor, body or dissipation table, one of its lines changed."""
    assert old in block
    return GOOD + block.replace(old, new, 1)


CASES += [
    ("rotors-not-tables", "rotors = 1\n" + GOOD, ["[[rotors]]", "expected an array of tables"]),
    ("rotor-missing-inertia", _extra(ROTOR, 'inertia = "m_p*b**2/4"\n', ""),
     ["[[rotors]][0]", "missing key 'inertia'"]),
    ("rotor-unknown-key", _extra(ROTOR, 'angle', 'position = ["a", "0"]\nangle'),
     ["[[rotors]][0]", "unknown key(s) position"]),
    ("rotor-negative-inertia", _extra(ROTOR, '"m_p*b**2/4"', '"-m_p"'),
     ["[[rotors]][0] inertia", "must be positive"]),
    ("rotor-inertia-in-time", _extra(ROTOR, '"m_p*b**2/4"', '"m_p*t"'),
     ["[[rotors]][0] inertia", "must not depend on t"]),
    ("rotor-negative-mass", _extra(ROTOR, 'angle', 'mass = "-m_p"\nangle'),
     ["[[rotors]][0] mass", "must not be negative"]),
    ("rotor-center-length", _extra(ROTOR, 'angle', 'center = ["a"]\nangle'),
     ["[[rotors]][0] center", "two expressions"]),
    ("rotor-angle-undeclared", _extra(ROTOR, '"sin(Omega*t)"', '"q*sin(Omega*t)"'),
     ["[[rotors]][0] angle", "undeclared symbol 'q'"]),
    ("rotor-rate-not-periodic", _extra(ROTOR, '"sin(Omega*t)"', '"Omega**2*t**2"'),
     ["[[rotors]][0] angle (its rate)", "not periodic"]),
    ("body-missing-position", _extra(BODY, 'position = ["a", "b*sin(Omega*t)"]\n', ""),
     ["[[bodies]][0]", "missing key 'position'"]),
    ("body-negative-mass", _extra(BODY, 'mass = "m_p"', 'mass = "-m_p"'),
     ["[[bodies]][0] mass", "must be positive"]),
    ("body-negative-inertia", _extra(BODY, '"m_p*b**2/4"', '"-m_p"'),
     ["[[bodies]][0] inertia", "must not be negative"]),
    ("body-not-periodic", _extra(BODY, '["a", ', '["a*sin(Omega*t/3)", '),
     ["[[bodies]][0] position[0]", "not periodic"]),
    ("dissipation-unknown-key", _extra(FRICTION, "along", "along_edge"),
     ["[dissipation]", "unknown key(s) along_edge"]),
    ("dissipation-negative", _extra(FRICTION, '"m_p*Omega"', '"-m_p"'),
     ["[dissipation] along", "must not be negative"]),
    ("dissipation-in-time", _extra(FRICTION, '"m_p*b**2*Omega"', '"m_p*t"'),
     ["[dissipation] turning", "must not depend on t"]),
]


@pytest.mark.parametrize("case,text,fragments", CASES, ids=[c[0] for c in CASES])
def test_malformed_law_gives_one_clear_error(tmp_path, monkeypatch, case, text, fragments):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "mylaw.toml"
    path.write_text(text)
    with pytest.raises(LawError) as info:
        derive.derive(derive.load_law(path))
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message, message
    assert not (tmp_path / CANARY).exists()


def test_enough_distinct_malformed_cases():
    assert len({c[0] for c in CASES}) >= 12


@pytest.mark.parametrize("case", ["undeclared-symbol", "would-run-code", "dimensional-survivor"])
def test_cli_refuses_with_exit_2_and_writes_nothing(tmp_path, monkeypatch, capsys, case):
    monkeypatch.chdir(tmp_path)
    text = dict((c[0], c[1]) for c in CASES)[case]
    path = tmp_path / "mylaw.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["generate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(path) in err
    assert not out.exists()
    assert cli.main(["derive", str(path)]) == 2
    assert not (tmp_path / CANARY).exists()


def test_size_errors_do_not_echo_the_expression(tmp_path):
    path = tmp_path / "mylaw.toml"
    path.write_text(_bad(RHO, 'rho = ["a", "' + HUGE + '"]'))
    with pytest.raises(LawError) as info:
        derive.load_law(path)
    assert "sin(" not in str(info.value) and len(str(info.value)) < 200 + len(str(path))


def test_a_flat_sum_of_60_harmonics_is_within_the_limit(tmp_path):
    """Size, not the depth of the parse tree, is what is limited: a sum of 60 terms is a
    chain of 60 left-nested additions but one level of nesting."""
    path = tmp_path / "mylaw.toml"
    path.write_text(_bad(RHO, 'rho = ["a", "' + harmonics(60) + '"]'))
    law = derive.load_law(path)
    rho2 = law.points[0].rho[1]
    assert len(rho2.args) == 60
    assert sp.diff(rho2, sp.Symbol("t", real=True)).subs(sp.Symbol("t", real=True), 0) != 0


def test_nesting_within_the_depth_limit_is_accepted(tmp_path):
    path = tmp_path / "mylaw.toml"
    path.write_text(_bad(RHO, 'rho = ["a", "b*' + "sin(" * 20 + "Omega*t" + ")" * 20 + '"]'))
    e = derive.load_law(path).points[0].rho[1]
    depth = 0
    while e.atoms(sp.sin):
        e = max(e.atoms(sp.sin), key=lambda f: sp.count_ops(f)).args[0]
        depth += 1
    assert depth == 20


def test_the_good_law_with_a_rotor_a_body_and_friction_is_accepted(tmp_path):
    """The blocks the error cases above start from are valid, and each one changes the
    derived system (the rotor's k, the body's mass, the friction's forces)."""
    path = tmp_path / "mylaw.toml"
    path.write_text(GOOD)
    plain = derive.derive(derive.load_law(path)).dimensional
    for block in (ROTOR, BODY, FRICTION):
        path.write_text(GOOD + block)
        law = derive.load_law(path)
        model = derive.derive(law)
        assert len(law.rotors) + len(law.bodies) + law.dissipation.active == 1
        assert not all(is_zero(a - b)
                       for a, b in zip(model.dimensional.rhs, plain.rhs, strict=True))


def test_the_good_law_is_accepted(tmp_path):
    path = tmp_path / "mylaw.toml"
    path.write_text(GOOD)
    model = derive.derive(derive.load_law(path))
    assert [str(s) for s in model.dimensionless.state] == ["Z1", "Z2"]
