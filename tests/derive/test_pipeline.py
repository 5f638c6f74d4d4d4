"""The steps of `sleigh generate` and the explicit search step: generation never runs the
search, `sleigh invariants --report` stores it, REPORT.md shows it while it is current;
the report's presentation (math blocks, abbreviations, the reasons of the claims)."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest
import sympy as sp

import derive
from derive import pipeline, search
from derive.report import markdown as report
from derive.search import store as search_store

from ..runner import run

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def no_search(monkeypatch):
    """Any call of the search fails the test."""
    def refuse(*a, **k):
        raise AssertionError("the search ran")
    monkeypatch.setattr(search, "search", refuse)


def _law(tmp_path) -> Path:
    p = tmp_path / "mine.toml"
    p.write_text(derive.law_path("classic").read_text().replace('name = "classic"',
                                                                  'name = "mine"'))
    return p


def test_generate_never_runs_the_search(tmp_path, no_search):
    out = tmp_path / "gen"
    law = _law(tmp_path)
    pipeline.generate([str(law)], out)
    text = (out / "mine/REPORT.md").read_text()
    assert "has not been run for this law" in text
    # a law outside derive/laws/: the command with its own path, run in the --out folder
    assert f"sleigh invariants {shlex.quote(str(law.resolve()))} --out . --report" in text
    assert not (out / "mine" / search_store.SEARCH_FILE).exists()
    manifest = json.loads((out / "MANIFEST.json").read_text())["files"]
    assert "mine/dimensional_claims_numpy.py" in manifest and "mine/REPORT.md" in manifest


def test_search_step_stores_the_result_and_the_report_shows_it(tmp_path, capsys):
    law = _law(tmp_path)
    out = tmp_path / "gen"
    rc, _, err = run(["invariants", str(law), "--report", "--out", str(out)], capsys)
    assert rc == 2 and "not generated here" in err and "sleigh generate" in err
    pipeline.generate([str(law)], out)
    rc, msg, _ = run(["invariants", str(law), "--report", "--out", str(out), "--degree", "1"],
                     capsys)
    assert rc == 0, msg
    stored = json.loads((out / "mine" / search_store.SEARCH_FILE).read_text())
    assert stored["settings"]["degree"] == 1 and stored["findings"]
    text = (out / "mine/REPORT.md").read_text()
    section = text.split("## What the search finds")[1]
    assert "| first integral |" in section and "degree <= 1" in section
    manifest = json.loads((out / "MANIFEST.json").read_text())["files"]
    assert f"mine/{search_store.SEARCH_FILE}" in manifest
    # regeneration keeps the stored result and is byte-identical, without searching
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    pipeline.generate([str(law)], out)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_a_stale_search_result_is_not_shown(tmp_path):
    law = derive.load_law(str(_law(tmp_path)))
    model = derive.derive(law)
    settings = dict(pipeline.search_settings(model), degree=1)
    data = search_store.run(model, settings)
    assert search_store.is_current(model, data)
    results = pipeline.invariants.verify(model)
    digest = pipeline.inputs_digest(law)
    fresh = pipeline.law_report(law, model, results, digest, data)
    assert "| first integral |" in fresh
    stale = dict(data, digest="0" * 64)   # as a search of other inputs stored it: sealed
    stale[search_store.SEAL] = search_store.content_digest(stale)
    assert not search_store.is_current(model, stale)
    text = pipeline.law_report(law, model, results, digest, stale)
    assert "(stale)" in text and "| first integral |" not in text
    # the digest follows the derived system: another law's system is another digest
    other = derive.derive(derive.load_law("transverse"))
    assert search_store.digest(other, dict(settings, forms=["dimensionless"])) != data["digest"]


def test_shipped_search_results_are_current(capsys):
    rc, out, err = run(["invariants", "--report", "--check"], capsys)
    assert rc == 0, out + err
    assert "up to date" in out


def test_report_uses_math_blocks_and_puts_the_system_first():
    text = (REPO / "generated/transverse/REPORT.md").read_text()
    assert "$$" not in text and "```math" in text
    first = text.index("## The derived system (dimensionless form)")
    assert first < text.index("## Claims") < text.index("## Derivation")
    assert "\\frac{dZ_{1}}{d\\tau}" in text[first:text.index("## Claims")]


def test_long_expressions_are_abbreviated_with_the_full_form_collapsible():
    text = (REPO / "generated/rotor/REPORT.md").read_text()
    blocks = re.findall(r"```math\n(.*?)\n```", text, flags=re.S)
    assert blocks
    details = text.count("<details>")
    assert details and details == text.count("</details>")
    # outside <details>, no formula is much longer than the limit
    outside = re.sub(r"<details>.*?</details>", "", text, flags=re.S)
    for b in re.findall(r"```math\n(.*?)\n```", outside, flags=re.S):
        assert len(b) < 2 * report.LONG, b[:200]
    assert "more terms)" in outside


def test_abbreviate_keeps_short_expressions_and_counts_what_it_leaves_out():
    x = sp.Symbol("x")
    assert report.abbreviate(x + 1, 100) == sp.latex(x + 1)
    long = sum(sp.Symbol(f"a{i}") * x**i for i in range(60))
    short = report.abbreviate(long, 200)
    assert len(short) < 300
    shown = short.count("a_{")
    assert f"({60 - shown} more terms)" in short


def test_claims_table_gives_the_reason_of_the_verdict():
    text = (REPO / "generated/classic/REPORT.md").read_text()
    row = next(line for line in text.splitlines() if line.startswith("| `intro-no-measure`"))
    law = derive.load_law("classic")
    result = next(r for r in pipeline.invariants.verify(derive.derive(law))
                  if r.id == "intro-no-measure")
    assert result.claim.note and result.detail
    reason = row.rstrip(" |").rsplit(" | ", 1)[1]
    assert reason == report._cell(result.detail)
    assert result.claim.note not in row


def test_verify_table_gives_the_reason_not_the_note(capsys):
    rc, out, _ = run(["verify", "classic"], capsys)
    assert rc == 0
    law = derive.load_law("classic")
    result = next(r for r in pipeline.invariants.verify(derive.derive(law))
                  if r.id == "intro-no-measure")
    line = next(x for x in out.splitlines() if x.startswith("intro-no-measure"))
    assert result.detail[:40] in line and result.claim.note[:40] not in line


SWING = '''[law]
name = "swing"
summary = "Two equal masses on a diameter, swinging at the angle A*sin(Omega*t)"
period = "2*pi/Omega"

[parameters]
m_s   = { positive = true }
I_s   = { positive = true }
d1    = { real = true }
d2    = { value = 0 }
m_p   = { positive = true }
r     = { positive = true }
A     = { positive = true }
Omega = { positive = true }

[[points]]
mass = "m_p"
rho  = ["d1 + r*cos(A*sin(Omega*t))", "r*sin(A*sin(Omega*t))"]

[[points]]
mass = "m_p"
rho  = ["d1 - r*cos(A*sin(Omega*t))", "-r*sin(A*sin(Omega*t))"]
'''


def test_a_law_with_a_compound_angle_generates_and_runs(tmp_path, no_search):
    """The search cannot be asked of a law whose angle is A*sin(Omega*t) next to Omega*t;
    generating it does not ask, and the generated code runs."""
    import numpy as np

    import sleigh

    law = tmp_path / "swing.toml"
    law.write_text(SWING)
    out = tmp_path / "gen"
    pipeline.generate([str(law)], out)
    s = sleigh.load("swing", path=out, m_s=1.0, I_s=2.0, d1=0.1, m_p=0.3, r=0.5, A=0.7,
                    Omega=2.0)
    f = s.rhs(0.1, [0.2, 0.3])
    assert f.shape == (2,) and np.all(np.isfinite(f))
    ca = np.array(s.casadi.rhs()(0.1, [0.2, 0.3], s.p)).ravel()
    np.testing.assert_allclose(ca, f, rtol=1e-12)
