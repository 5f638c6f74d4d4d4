"""A stored search result is believed only when its findings match the digest stored with
them: a finding edited by hand in search.json (its ``digest`` of the inputs kept) is not
shown in REPORT.md, and `generate`, `generate --check` and `invariants --report --check`
say so instead of "up to date"; a file without that digest (written before results were
sealed) is searched again by `invariants --report`, never blessed as it is."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import derive
from derive import pipeline
from derive.search import store as search_store

from ..runner import run

REPO = Path(__file__).resolve().parents[2]
EDITED = "I_s*P**2 + 10*M**2*m_s"


def _law(tmp_path) -> Path:
    p = tmp_path / "mine.toml"
    p.write_text(derive.law_path("classic").read_text().replace('name = "classic"',
                                                                  'name = "mine"'))
    return p


def _edit_a_finding(path: Path) -> None:
    data = json.loads(path.read_text())
    assert data["findings"]
    data["findings"][0]["expression"] = EDITED
    data["findings"][0]["expression_latex"] = "I_{s} P^{2} + 10 M^{2} m_{s}"
    path.write_bytes(search_store.encode(data))   # digest and seal kept as they were


def test_a_result_is_sealed_and_reads_back_current(tmp_path):
    model = derive.derive(derive.load_law(str(_law(tmp_path))))
    settings = dict(pipeline.search_settings(model), degree=1)
    data = search_store.run(model, settings)
    assert search_store.problem(data) is None and search_store.is_current(model, data)
    back = json.loads(search_store.encode(data))
    assert search_store.problem(back) is None and search_store.is_current(model, back)
    edited = json.loads(search_store.encode(data))
    edited["findings"][0]["expression"] = EDITED
    assert "do not match their digest" in search_store.problem(edited)
    assert not search_store.is_current(model, edited)
    unsealed = {k: v for k, v in back.items() if k != search_store.SEAL}
    assert "no digest" in search_store.problem(unsealed)
    assert not search_store.is_current(model, unsealed)


def test_an_edited_finding_is_reported_by_generate_and_both_checks(tmp_path, capsys):
    law = _law(tmp_path)
    out = tmp_path / "gen"
    pipeline.generate([str(law)], out)
    rc, msg, err = run(["invariants", str(law), "--report", "--out", str(out), "--degree", "1"],
                       capsys)
    assert rc == 0, msg + err
    rc, msg, err = run(["generate", str(law), "--out", str(out), "--check"], capsys)
    assert rc == 0 and "up to date" in msg, msg + err
    stored = out / "mine" / search_store.SEARCH_FILE
    _edit_a_finding(stored)
    want = "search.json of mine: its findings do not match their digest"
    # the check sees it before any regeneration ...
    rc, msg, err = run(["generate", str(law), "--out", str(out), "--check"], capsys)
    assert rc == 1 and want in msg, msg + err
    # ... generating says so, and REPORT.md shows no finding of the edited file
    rc, msg, err = run(["generate", str(law), "--out", str(out)], capsys)
    assert rc == 0 and want in err, msg + err
    text = (out / "mine" / "REPORT.md").read_text()
    assert "10 M^{2}" not in text and "10*M**2" not in text
    assert "do not match their digest" in text and "| first integral |" not in text
    # ... and after that regeneration the check still does not say "up to date"
    rc, msg, err = run(["generate", str(law), "--out", str(out), "--check"], capsys)
    assert rc == 1 and want in msg and "up to date" not in msg, msg + err
    # the search run again stores a sealed result, and everything is current again
    rc, msg, err = run(["invariants", str(law), "--report", "--out", str(out), "--degree", "1"],
                       capsys)
    assert rc == 0, msg + err
    assert search_store.problem(json.loads(stored.read_text())) is None
    assert "| first integral |" in (out / "mine" / "REPORT.md").read_text()
    rc, msg, err = run(["generate", str(law), "--out", str(out), "--check"], capsys)
    assert rc == 0 and "up to date" in msg, msg + err


@pytest.fixture
def generated_copy(tmp_path, monkeypatch):
    """A copy of generated/ in which classic's search.json is a sealed degree-1 result (so it
    is current), as `invariants --report --check` sees it in place of generated/."""
    copy = tmp_path / "generated"
    shutil.copytree(pipeline.GENERATED_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    model = derive.derive(derive.load_law("classic"))
    data = search_store.run(model, dict(pipeline.search_settings(model), degree=1))
    search_store.path(copy, "classic").write_bytes(search_store.encode(data))
    monkeypatch.setattr(pipeline, "GENERATED_DIR", copy)
    return copy


def test_invariants_report_check_reports_an_edited_finding(generated_copy, capsys):
    stale = dict(pipeline.stale_searches(generated_copy))
    assert "classic" not in stale   # sealed and current
    _edit_a_finding(search_store.path(generated_copy, "classic"))
    rc, msg, err = run(["invariants", "--report", "--check"], capsys)
    assert rc == 1 and "up to date" not in msg, msg + err
    line = [x for x in msg.splitlines() if x.startswith("classic:")]
    assert line and "search.json of classic: its findings do not match their digest" in line[0]
    assert "sleigh invariants classic --report" in line[0]
    # and `invariants --report` (make search) would search it again
    assert "classic" in dict(pipeline.stale_searches(generated_copy))
