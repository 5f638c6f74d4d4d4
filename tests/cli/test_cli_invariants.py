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
    assert {tuple(sorted(r)) for r in rows} == {("detail", "id", "kind", "status")}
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
