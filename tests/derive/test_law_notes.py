"""What helps the author of a law catch a mistake (docs/laws.md, "Notes"): a parameter that
enters no derived equation and a period that is not the smallest are named in a note; a
claim's error names the claim and key and the fix; the REPORT.md of a law generated with
``--out`` gives the commands that work for it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import sympy as sp

import derive
from derive.errors import LawError
from derive.mechanics import notes
from derive.verify.decide import verify_law
from sleigh.cli.app import main

LAWS = Path(__file__).parent / "laws"
ROTOR_PHASE = LAWS / "rotor_phase.toml"
LONG_PERIOD = LAWS / "long_period.toml"


@pytest.fixture(scope="module")
def rotor_phase():
    law = derive.load_law(ROTOR_PHASE)
    return law, derive.derive(law)


# ---------------------------------------------------------------- unused parameters
def test_unused_parameter_is_named(rotor_phase):
    law, model = rotor_phase
    assert notes.unused_parameters(model) == ["phase"]
    lines = notes.law_notes(law, model)
    assert len(lines) == 1 and lines[0].startswith(f"{ROTOR_PHASE}: [parameters] phase: ")


def test_a_law_using_every_parameter_has_no_note():
    law = derive.load_law("transverse")
    model = derive.derive(law)
    assert notes.unused_parameters(model) == []
    assert notes.law_notes(law, model) == []


def test_an_inertia_that_only_sets_a_motor_torque_is_not_named():
    """reaction_wheel's J_r drops out of the motion (compensated in the platform's inertia)
    but sets the wheel's motor torque: it is used, and no note names it."""
    law = derive.load_law("reaction_wheel")
    model = derive.derive(law)
    torque = dict(model.dimensional.actuators)["wheel.torque"]
    assert sp.Symbol("J_r", positive=True) in torque.free_symbols
    assert all(sp.Symbol("J_r", positive=True) not in sp.sympify(e).free_symbols
               for e in model.dimensional.rhs)
    assert "J_r" not in notes.unused_parameters(model)


def test_derive_prints_the_note_on_stderr(capsys):
    assert main(["derive", str(ROTOR_PHASE)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("sleigh: note: ") and "phase" in err[0]


# ---------------------------------------------------------------- the period
def test_non_minimal_period_is_named():
    law = derive.load_law(LONG_PERIOD)
    Omega = next(p.symbol for p in law.parameters if p.name == "Omega")
    shorter, smallest = notes.smaller_period(law)
    assert smallest and sp.simplify(shorter - 2 * sp.pi / Omega) == 0
    lines = notes.law_notes(law)
    assert len(lines) == 1 and lines[0].startswith(f"{LONG_PERIOD}: [law] period: 4*pi/Omega")
    assert "2*pi/Omega is the smallest period" in lines[0]


@pytest.mark.parametrize("name", derive.shipped_laws())
def test_shipped_periods_are_the_smallest(name):
    assert notes.smaller_period(derive.load_law(name)) is None


@pytest.mark.parametrize("rho, declared, smallest", [
    ('"b*sin(Omega*t)**2"', "2*pi/Omega", "pi/Omega"),              # sin^2: half
    ('"b/(2 + cos(3*Omega*t))"', "2*pi/Omega", "2*pi/(3*Omega)"),   # rational in exp(i t)
    ('"b*sin(Omega*t)*cos(Omega*t + a)"', "2*pi/Omega", "pi/Omega"),
    ('"b*sin(Omega*t) + b*cos(2*Omega*t)"', "2*pi/Omega", None),     # minimal
    ('"b*sin(sin(2*Omega*t))"', "2*pi/Omega", "pi/Omega"),           # not rational: tested
])
def test_smallest_period_of_one_point(tmp_path, rho, declared, smallest):
    text = LONG_PERIOD.read_text().replace('"4*pi/Omega"', f'"{declared}"')
    text = text.replace('["a + b*cos(2*Omega*t)**2", "b*sin(Omega*t)"]', f'["a", {rho}]')
    p = tmp_path / "law.toml"
    p.write_text(text)
    law = derive.load_law(p)
    found = notes.smaller_period(law)
    if smallest is None:
        assert found is None
    else:
        Omega = next(q.symbol for q in law.parameters if q.name == "Omega")
        want = sp.sympify(smallest, locals={"Omega": Omega})
        assert found is not None and sp.simplify(found[0] - want) == 0


# ---------------------------------------------------------------- claim errors
def _law_with_claim(tmp_path, base: str, claim: str) -> Path:
    src = derive.law_path(base).read_text().split("[[claims]]")[0]
    p = tmp_path / "claimed.toml"
    p.write_text(src + claim)
    return p


@pytest.mark.parametrize("base, claim, key, fix", [
    # a dimensional parameter in a (default) dimensionless claim
    ("transverse", 'expr = "a*Z1"', "expr", 'add form = "dimensional"'),
    ("transverse", 'when = { a = "0" }\nexpr = "Z1"', "when.a", 'add form = "dimensional"'),
    # a dimensionless name in a dimensional claim
    ("transverse", 'form = "dimensional"\nexpr = "Z1 + P"', "expr", 'remove form = "dimensional"'),
    # a constant the claim does not declare
    ("transverse", 'expr = "q*Z1"', "expr", "symbols = { q = 1.5 }"),
    # the default form of a law without [dimensionless]
    ("classic", 'expr = "T"', "form", 'add form = "dimensional"'),
])
def test_claim_error_names_claim_key_and_fix(tmp_path, base, claim, key, fix):
    p = _law_with_claim(tmp_path, base, f'[[claims]]\nid = "mine"\nkind = "first_integral"\n{claim}\n')
    with pytest.raises(LawError) as exc:
        verify_law(str(p))
    msg = str(exc.value)
    assert msg.startswith(f"{p}: [[claims]][0] (mine) {key}: "), msg
    assert fix in msg and "\n" not in msg
    assert "declare it in [parameters]" not in msg and "[dimensionless]:" not in msg


# ---------------------------------------------------------------- REPORT.md of an --out law
def test_report_of_an_out_law_gives_its_commands(tmp_path, capsys, monkeypatch):
    out = tmp_path / "gen"
    assert main(["generate", str(ROTOR_PHASE), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "sleigh: note: " in captured.err and "phase" in captured.err
    assert "sleigh.load('rotor_phase'" in captured.out
    text = (out / "rotor_phase" / "REPORT.md").read_text()
    law_file = str(ROTOR_PHASE.resolve())
    for command in (f"sleigh generate {law_file} --out .", f"sleigh verify {law_file}",
                    f"sleigh invariants {law_file} --out . --report"):
        assert command in text
    assert "make generate" not in text and "make search" not in text and "TODO" not in text
    assert "regenerate it with the commands below" in text
    modules = sorted((out / "rotor_phase").glob("*.py"))
    assert modules
    for module in modules:
        source = module.read_text()
        assert "make generate" not in source, module
        assert f"sleigh generate {law_file} --out ." in " ".join(source.split()), module
    # no placeholder: the only angle brackets are the HTML of the collapsible blocks
    tags = set(re.findall(r"<[^>]*>", text))
    assert tags <= {"<details>", "</details>", "<summary>", "</summary>"}, tags
    # the commands work where the report says to run them (generate checked, not rewritten)
    monkeypatch.chdir(out)
    block = text.split("```sh\n")[1].split("```")[0].splitlines()
    assert main(block[0].split()[1:] + ["--check"]) == 0
    assert main(block[1].split()[1:]) == 0


def test_report_of_a_shipped_law_keeps_make_generate():
    from derive.law.commands import own_law_commands

    assert own_law_commands(derive.load_law("transverse")) == []
    assert own_law_commands(derive.load_law(ROTOR_PHASE))


def test_report_note_gives_the_reasons_a_form_is_not_searched(monkeypatch):
    """A stored search that searched no form says why (its ``skipped`` reasons), not a fixed
    phrase."""
    from derive import pipeline
    from derive.search import store as search_store

    law = derive.load_law("classic")
    model = derive.derive(law)
    monkeypatch.setattr(search_store, "problem", lambda data, name: None)
    monkeypatch.setattr(search_store, "is_current", lambda model, data: True)
    data = {"settings": {"forms": []},
            "skipped": [{"form": "dimensional", "reason": "large: 999 operations"},
                        {"form": "dimensionless", "reason": "large: 777 operations"}]}
    text = pipeline.law_report(law, model, [], "0" * 64, data)
    assert "(dimensional form: large: 999 operations; dimensionless form: large: 777 operations)" in text
    assert "its system is large" not in text
    data.pop("skipped")
    assert "its system is large" in pipeline.law_report(law, model, [], "0" * 64, data)
