"""sleigh verify and sleigh invariants."""

import ast
import json
from pathlib import Path

import sympy as sp

import derive

from ..runner import run


def test_verify_json(capsys):
    rc, out, _ = run(["verify", "classic", "--json"], capsys)
    assert rc == 0
    rows = json.loads(out)
    for r in rows:     # a claim refuted by a witness also shows it (point and value)
        keys = ("detail", "id", "kind", "status") + (("witness",) if "witness" in r else ())
        assert tuple(sorted(r)) == keys
        assert "witness" not in r or (r["status"] == "refuted" and r["witness"]["point"]
                                      and len(r["witness"]["value"]) == 2)
    assert {r["id"]: r["status"] for r in rows}["intro-energy"] == "proved"


def test_verify_table_and_numeric(capsys):
    rc, out, _ = run(["verify", "balanced", "--numeric"], capsys)
    assert rc == 0
    assert "eqL" in out and "numeric passed" in out
    assert "every status as the law file expects" in out


def law_file(tmp_path: Path, claims: str) -> Path:
    src = derive.law_path("classic").read_text().split("# ----")[0] + claims
    p = tmp_path / "mine.toml"
    p.write_text(src)
    return p


def test_verify_exit_1_when_a_status_differs(tmp_path, capsys):
    p = law_file(tmp_path, '[[claims]]\nid = "wrong"\nkind = "first_integral"\n'
                 'form = "dimensional"\nexpr = "P"\n')
    rc, out, _ = run(["verify", str(p)], capsys)
    assert rc == 1 and "NOT as expected" in out
    p = law_file(tmp_path, '[[claims]]\nid = "wrong"\nkind = "first_integral"\n'
                 'form = "dimensional"\nexpr = "P"\nexpected = "refuted"\n')
    rc, out, _ = run(["verify", str(p), "--json"], capsys)
    assert rc == 0 and json.loads(out)[0]["status"] == "refuted"


def test_malformed_claim_is_one_line_exit_2(tmp_path, capsys):
    p = law_file(tmp_path, '[[claims]]\nid = "bad"\nkind = "lyapunov"\nform = "dimensional"\n'
                 'expr = "P"\nderivative = 3j\n')
    rc, out, err = run(["verify", str(p)], capsys)
    assert rc == 2
    p2 = law_file(tmp_path, '[[claims]]\nid = "bad"\nkind = "lyapunov"\nform = "dimensional"\n'
                  'expr = "P"\nregions = "Z1 > 0"\n')
    rc, out, err = run(["verify", str(p2)], capsys)
    assert rc == 2 and err.count("\n") == 1
    assert str(p2) in err and "[[claims]][0] (bad) regions" in err


def test_invariants_json(capsys):
    rc, out, _ = run(["invariants", "classic", "--degree", "2", "--json"], capsys)
    assert rc == 0
    found = json.loads(out)
    kinds = {f["kind"] for f in found}
    assert {"first_integral", "invariant_density", "symmetry"} <= kinds
    for f in found:
        if f["expression"] is not None:
            sp.sympify(f["expression"])
        for c in f["conditions"]:
            sp.sympify(c)
    rc, out, err = run(["invariants", "classic", "--degree", "9"], capsys)
    assert rc == 2 and "--degree" in err


def test_cli_module_imports_derive_lazily():
    src = Path(__file__).resolve().parents[2] / "sleigh" / "cli" / "invariants.py"
    tree = ast.parse(src.read_text())
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    names = {(n.module or "") if isinstance(n, ast.ImportFrom) else n.names[0].name for n in top}
    assert not any(x.startswith(("derive", "sympy")) for x in names)
    src = Path(__file__).resolve().parents[2] / "sleigh" / "analysis" / "crosscheck.py"
    tree = ast.parse(src.read_text())
    mods = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    mods |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert not any(m.startswith(("derive", "sympy")) for m in mods)


def test_invariants_failure_inside_the_search_is_one_line_exit_2(capsys, monkeypatch):
    """Whatever goes wrong inside the search reaches the user as one line naming the law,
    never as a traceback."""
    from derive import search

    def broken(*a, **k):
        raise ValueError("several angles")

    monkeypatch.setattr(search, "first_integrals", broken)
    rc, out, err = run(["invariants", "classic", "--degree", "1"], capsys)
    assert rc == 2
    assert err.count("\n") == 1 and "classic" in err and "Traceback" not in err


def test_invariants_on_a_law_with_a_compound_angle(capsys):
    rc, out, _ = run(["invariants", "swinging_rotor", "--degree", "1", "--json"], capsys)
    assert rc == 0
    found = {(f["kind"], f["expression"], tuple(f["conditions"])) for f in json.loads(out)}
    assert ("first_integral", "Z2", ("Eq(delta, 0)",)) in found


ROD = Path(__file__).resolve().parents[1] / "derive" / "laws" / "spinning_rod_friction.toml"


def test_verify_timeout_prints_unknown_within_the_budget_exit_3(capsys):
    rc, out, _ = run(["verify", str(ROD), "--timeout", "0.01"], capsys)
    assert rc == 3
    rows = [line for line in out.splitlines() if "unknown within the budget (0.01 s)" in line]
    assert len(rows) == 5            # one per claim, and the summary
    assert "4 unknown within the budget" in out and "NOT as expected" not in out
    rc, out, _ = run(["verify", str(ROD), "--timeout", "0.01", "--json"], capsys)
    assert rc == 3 and {r["status"] for r in json.loads(out)} == {"unknown"}
    rc, _, err = run(["verify", str(ROD), "--timeout", "-1"], capsys)
    assert rc == 2 and "--timeout" in err


def test_verify_timeout_keeps_the_verdicts_it_reached(capsys):
    rc, out, _ = run(["verify", str(ROD), "--timeout", "300", "--json"], capsys)
    assert rc == 0
    rows = {r["id"]: r for r in json.loads(out)}
    assert rows["divergence-wrong"]["status"] == "refuted" and rows["divergence-wrong"]["witness"]
    assert rows["divergence"]["status"] == "proved" and "witness" not in rows["divergence"]


def test_invariants_timeout_prints_each_unfinished_stage_exit_3(capsys):
    rc, out, _ = run(["invariants", "classic", "--degree", "1", "--timeout", "0.01"], capsys)
    assert rc == 3
    lines = [line for line in out.splitlines() if "unknown within the budget (0.01 s)" in line]
    assert [line.split(":")[1].strip() for line in lines] == [
        "first integrals", "invariant relations and densities", "symmetries"]


def test_a_skipped_search_says_so_and_is_stored_as_skipped(tmp_path, capsys, monkeypatch):
    """`invariants --report` (every stale law) on a law whose forms are all too large: it
    says the law is not searched and why, and stores a result marked skipped."""
    from derive import pipeline, search

    p = tmp_path / "mine.toml"
    p.write_text(derive.law_path("classic").read_text().replace('name = "classic"',
                                                                  'name = "mine"'))
    out = tmp_path / "gen"
    pipeline.generate([str(p)], out)
    load = derive.load_law
    monkeypatch.setattr(search, "REPORT_SIZE_LIMIT", 0)
    monkeypatch.setattr(pipeline, "GENERATED_DIR", out)
    monkeypatch.setattr(pipeline, "stale_searches", lambda folder: [("mine", "no stored result")])
    monkeypatch.setattr(derive, "load_law", lambda name: load(str(p) if name == "mine" else name))
    rc, text, _ = run(["invariants", "--report"], capsys)
    assert rc == 0
    assert "mine: no stored result; not searched" in text and "searching" not in text
    assert "mine: dimensional form skipped (large: its right-hand side has" in text
    data = json.loads((out / "mine" / "search.json").read_text())
    assert data["findings"] == [] and data["settings"]["forms"] == []
    assert [d["form"] for d in data["skipped"]] == ["dimensional"]
    assert data["skipped"][0]["reason"].startswith("large")
