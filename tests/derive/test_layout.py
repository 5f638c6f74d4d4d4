"""derive/ laid out as its stages (docs/architecture.md, "derive/ as its stages"), enforced
from the import statements, and the digests narrowed to the sources of each product.

Layers, lowest first: the base (errors, budget, progress, sources), algebra, law, mechanics,
asymptotics, verify, search, report, codegen, the pipeline that runs them, and the package root (the API).
A module imports its own layer and those below, never upwards (imports inside functions
count too). The rule is a function of an import graph, so the tests at the end feed it
made-up graphs and check that a violation is reported.
"""

from __future__ import annotations

from derive import sources
from tests.runtime.test_layers import REPO, cycles, import_graph

LAYERS = ("base", "algebra", "law", "mechanics", "asymptotics", "verify", "search", "report",
          "codegen", "pipeline", "api")
BASE = ("errors", "budget", "progress", "sources")
STAGES = ("algebra", "law", "mechanics", "asymptotics", "verify", "search", "report", "codegen")


def derive_layer(mod: str) -> str | None:
    parts = mod.split(".")
    if parts[0] != "derive":
        return None
    if len(parts) == 1:
        return "api"
    if parts[1] in BASE:
        return "base"
    if parts[1] in STAGES or parts[1] == "pipeline":
        return parts[1]
    return "unplaced"


def derive_violations(graph) -> list[str]:
    """Imports of derive that go upwards, and modules of derive outside every layer."""
    bad = []
    for mod, edges in sorted(graph.items()):
        src = derive_layer(mod)
        if src is None:
            continue
        if src == "unplaced":
            bad.append(f"{mod} is in no stage of derive/")
            continue
        for dep, _ in edges:
            dst = derive_layer(dep)
            if dst is None or dst == "unplaced":
                continue
            if LAYERS.index(dst) > LAYERS.index(src):
                bad.append(f"{mod} ({src}) imports {dep} ({dst})")
    return bad


# ------------------------------------------------------------------ the repository
def test_derive_imports_only_downwards_through_its_stages():
    graph = import_graph(("derive",))
    assert derive_violations(graph) == []
    assert cycles(graph) == []


def test_every_stage_is_a_package_and_every_module_is_in_one():
    flat = sorted(p.stem for p in (REPO / "derive").glob("*.py") if p.stem != "__init__")
    assert flat == sorted(BASE + ("pipeline",)), flat
    for stage in STAGES:
        assert (REPO / "derive" / stage / "__init__.py").is_file(), stage


def test_every_source_is_an_input_of_some_product():
    """A source named by no digest could change a product without making it stale."""
    covered = set(sources.files_of(sources.CODE + sources.REPORT + sources.SEARCH))
    every = set((REPO / "derive").rglob("*.py"))
    assert every - covered == set()


def test_the_code_digest_leaves_out_the_report_writer_and_the_search():
    code = {p.relative_to(sources.DERIVE_DIR).as_posix() for p in sources.files_of(sources.CODE)}
    assert not {p for p in code if p.startswith(("report/", "search/"))}
    assert "report/markdown.py" in {p.relative_to(sources.DERIVE_DIR).as_posix()
                                    for p in sources.files_of(sources.REPORT)}
    search = {p.relative_to(sources.DERIVE_DIR).as_posix() for p in sources.files_of(sources.SEARCH)}
    assert not {p for p in search if p.startswith(("report/", "codegen/", "verify/"))}
    assert "search/darboux.py" in search and "algebra/zero.py" in search


def test_a_change_to_the_report_writer_changes_only_the_report_digest(tmp_path, monkeypatch):
    import shutil

    from derive import pipeline

    law = __import__("derive").load_law("transverse")
    before = pipeline.inputs_digest(law), pipeline.report_digest(law)
    copy = tmp_path / "derive"
    shutil.copytree(sources.DERIVE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__", "laws"))
    (copy / "report" / "markdown.py").write_text((copy / "report" / "markdown.py").read_text() + "\n# x\n")
    monkeypatch.setattr(sources, "DERIVE_DIR", copy)
    after = pipeline.inputs_digest(law), pipeline.report_digest(law)
    assert after[0] == before[0] and after[1] != before[1]
    (copy / "codegen" / "printers.py").write_text((copy / "codegen" / "printers.py").read_text() + "\n# x\n")
    assert pipeline.inputs_digest(law) != before[0]


# ------------------------------------------------------------------ the rule, on made-up graphs
def test_an_upward_import_in_derive_is_reported():
    graph = {"derive.algebra.zero": [("derive.mechanics.model", True)],
             "derive.mechanics.model": [("derive.algebra.zero", False)],
             "derive.law.format": [("derive.errors", False), ("sympy", False)]}
    assert derive_violations(graph) == [
        "derive.algebra.zero (algebra) imports derive.mechanics.model (mechanics)"]


def test_a_module_outside_the_stages_is_reported():
    assert derive_violations({"derive.helpers": []}) == ["derive.helpers is in no stage of derive/"]
    assert derive_violations({"derive.errors": [], "derive.pipeline": [("derive.codegen.modules", False)]}) == []
