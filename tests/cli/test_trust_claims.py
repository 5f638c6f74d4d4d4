"""A claim that does not get the status its law file expects stops `sleigh generate` (one
line per mismatch, exit 1, nothing written) unless --allow-mismatch, which says so and
whose REPORT.md lists it as a mismatch, never as refuted on purpose; `make` verifies every
shipped law found in derive/laws/, not a fixed list."""

from __future__ import annotations

import re
from pathlib import Path

import derive.law.format

from ..runner import run

REPO = Path(__file__).resolve().parents[2]

# the free sleigh: its energy is conserved (proved as expected); the constant density is
# no invariant measure (refuted), but this file deliberately expects "proved"
WRONG = '''[law]
name = "wrong"
summary = "the free sleigh with a claim whose expected status is wrong"

[parameters]
m_s = { positive = true }
I_s = { positive = true }
d1  = { real = true }
d2  = { real = true }

[[claims]]
id = "energy"
kind = "first_integral"
form = "dimensional"
paper = "Introduction, item 1"
expr = "T"

[[claims]]
id = "no-measure"
kind = "invariant_measure"
form = "dimensional"
paper = "Introduction, item 3"
note = "deliberately wrong: the constant density is no invariant measure"
expr = "1"
'''

MISMATCH = "wrong: claim no-measure: expected proved, got refuted"


def _law(tmp_path) -> Path:
    p = tmp_path / "wrong.toml"
    p.write_text(WRONG)
    return p


def test_generate_refuses_a_claim_without_its_expected_status(tmp_path, capsys):
    out = tmp_path / "gen"
    rc, msg, err = run(["generate", str(_law(tmp_path)), "--out", str(out)], capsys)
    assert rc == 1, (msg, err)
    lines = err.strip().splitlines()
    assert lines[0] == MISMATCH
    assert "--allow-mismatch" in lines[-1] and "nothing written" in lines[-1]
    assert "energy" not in err                      # only the mismatch is named
    assert not out.exists() and "generated" not in msg


def test_allow_mismatch_writes_and_says_so_and_the_report_lists_it(tmp_path, capsys):
    out = tmp_path / "gen"
    rc, msg, err = run(["generate", str(_law(tmp_path)), "--out", str(out),
                        "--allow-mismatch"], capsys)
    assert rc == 0, err
    assert "generated wrong" in msg
    assert f"{MISMATCH} (allowed by --allow-mismatch)" in err
    report = (out / "wrong" / "REPORT.md").read_text()
    section = report.split("## Claims without the expected status", 1)[1].split("\n## ")[0]
    assert "`no-measure`" in section and "expected proved, got **refuted**" in section
    assert "`energy`" not in section
    # a refutation the law file does not expect is no purpose
    assert "Refuted on purpose" not in report


def test_a_refutation_the_law_expects_is_not_a_mismatch(tmp_path, capsys):
    law = tmp_path / "right.toml"
    law.write_text(WRONG.replace('name = "wrong"', 'name = "right"')
                   .replace('expr = "1"\n', 'expr = "1"\nexpected = "refuted"\n'))
    out = tmp_path / "gen"
    rc, _, err = run(["generate", str(law), "--out", str(out)], capsys)
    assert rc == 0, err
    report = (out / "right" / "REPORT.md").read_text()
    assert "Claims without the expected status" not in report
    assert "## Refuted on purpose" in report and "`no-measure`" in report


def test_verify_without_a_law_verifies_every_shipped_law(monkeypatch, capsys):
    """No law named: the laws of derive/laws/ (derive.law.format.shipped_laws), here cut to one
    to keep the test short."""
    seen = []

    def shipped():
        seen.append(True)
        return ["classic"]

    monkeypatch.setattr(derive.law.format, "shipped_laws", shipped)
    rc, out, err = run(["verify", "--summary"], capsys)
    assert rc == 0, err
    assert seen and out.startswith("classic: ") and "every status as the law file expects" in out


def test_make_verifies_every_shipped_law_not_a_fixed_list():
    text = (REPO / "Makefile").read_text()
    body = re.search(r"^all:.*?\n((?:\t.*\n)+)", text, re.M).group(1)
    verify = [line.split() for line in body.splitlines() if "verify --summary" in line]
    assert verify, body
    for words in verify:
        named = words[words.index("--summary") + 1:]
        assert not named, f"make verifies a fixed list of laws: {named}"
