"""The layering of docs/architecture.md, enforced from the import statements (ast):

- derive -> generated -> sleigh, one way: derive uses sympy and the standard library only,
  generated numpy / casadi / math only, sleigh never sympy or derive outside the CLI's
  derive commands (and there only inside functions), with one exception: the chart's
  picture parses its curves with the law files' parser, importing ``derive.law.grammar`` (and
  ``derive.errors``, ``derive.algebra.functions``) inside functions of ``sleigh.plotting.chart`` (``LAZY_DERIVE``);
- inside sleigh the layers import only downwards, cli -> plotting -> optimize -> chart -> analysis ->
  tangent -> integrate -> core, and the package root imports the core only;
- only plotting imports matplotlib;
- no import cycle anywhere in derive/ or sleigh/ (imports inside functions count too).

Every rule is a function of an import graph, so the tests at the end feed it made-up graphs
and check that each kind of violation is reported.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STDLIB = set(sys.stdlib_module_names)
PACKAGES = ("derive", "sleigh")
#: the layers of sleigh, lowest first: a module may import its own layer and those below
LAYERS = ("core", "integrate", "tangent", "analysis", "charts", "optimize", "plotting", "paper",
          "cli")
#: the one use of derive by the runtime outside the CLI: module -> the derive modules it may
#: import, inside its functions only (the curves of a chart are parsed by the whitelisting
#: parser of law files, docs/architecture.md)
LAZY_DERIVE = {"sleigh.plotting.chart": ("derive.law.grammar", "derive.errors",
                                         "derive.algebra.functions")}


# ------------------------------------------------------------------ reading the imports
def _imports(path: Path):
    """(top-level module, inside a function?) for every absolute import in a file."""
    return [(name.split(".")[0], in_function) for name, in_function in _dotted_imports(path)
            if not name.startswith(".")]


def _dotted_imports(path: Path, module: str = ""):
    """(dotted name, inside a function?) for every import in a file; ``from X import Y``
    gives ``X.Y`` (the caller decides whether that is a module or a name in X). Relative
    imports are resolved against ``module`` (the file's dotted name)."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                      ast.Lambda))
            if isinstance(child, ast.Import):
                out.extend((a.name, in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    parts = package.split(".")[:len(package.split(".")) - child.level + 1]
                    base = ".".join(parts + ([child.module] if child.module else []))
                    if not package:  # unknown: keep it visibly relative
                        base = "." + (child.module or "")
                else:
                    base = child.module
                out.extend((f"{base}.{a.name}", in_function) for a in child.names)
            visit(child, inner)

    visit(tree, False)
    return out


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph(packages=PACKAGES) -> dict[str, list[tuple[str, bool]]]:
    """module -> [(imported module or outside top-level name, inside a function?)].

    Imports of the repository's own packages are resolved to the module they load
    (``from sleigh.integrate import flow`` -> ``sleigh.integrate.flow``, ``from
    sleigh.integrate import solve`` -> ``sleigh.integrate``); others to their top name."""
    files = {_module_name(f): f for pkg in packages for f in sorted((REPO / pkg).rglob("*.py"))}
    graph = {}
    for mod, path in files.items():
        edges = []
        for name, in_function in _dotted_imports(path, mod):
            if name.split(".")[0] not in packages:
                edges.append((name.split(".")[0], in_function))
                continue
            while name not in files and "." in name:
                name = name.rpartition(".")[0]
            edges.append((name, in_function))
        graph[mod] = edges
    return graph


# ------------------------------------------------------------------ the rules
def cycles(graph) -> list[list[str]]:
    """The import cycles of ``graph`` (each as a list of modules, first == last)."""
    found, state, stack = [], {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for dep, _ in graph.get(m, ()):
            if dep not in graph:
                continue
            if state.get(dep) == "open":
                found.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return found


def _layer(mod: str) -> str | None:
    parts = mod.split(".")
    if parts[0] != "sleigh":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "root"


def layer_violations(graph) -> list[str]:
    """Imports of sleigh that go upwards, or from the package root to anything but core."""
    bad = []
    for mod, edges in sorted(graph.items()):
        src = _layer(mod)
        if src is None:
            continue
        for dep, _ in edges:
            dst = _layer(dep)
            if dst is None or dst == src:
                continue
            if src == "root":
                ok = dst == "core"
            else:
                ok = dst != "root" and LAYERS.index(dst) <= LAYERS.index(src)
            if not ok:
                bad.append(f"{mod} ({src}) imports {dep} ({dst})")
    return bad


def matplotlib_violations(graph) -> list[str]:
    return [f"{mod} imports matplotlib" for mod, edges in sorted(graph.items())
            if _layer(mod) not in (None, "plotting") and any(d == "matplotlib" for d, _ in edges)]


def symbolic_violations(graph) -> list[str]:
    """sleigh importing sympy or derive outside functions of the CLI (and of the modules of
    ``LAZY_DERIVE``, those derive modules only)."""
    def allowed(mod, dep, in_function):
        return in_function and (_layer(mod) == "cli" or dep in LAZY_DERIVE.get(mod, ()))

    return [f"{mod} imports {dep}" + (" at module level" if not in_function else "")
            for mod, edges in sorted(graph.items()) if _layer(mod) is not None
            for dep, in_function in edges
            if dep.split(".")[0] in ("sympy", "derive") and not allowed(mod, dep, in_function)]


# ------------------------------------------------------------------ the repository
def _files(folder):
    return sorted((REPO / folder).rglob("*.py"))


def test_derive_uses_sympy_and_the_standard_library_only():
    for f in _files("derive"):
        for mod, _ in _imports(f):
            assert mod in STDLIB or mod in {"sympy", "mpmath", "derive"}, f"{f}: imports {mod}"


def test_generated_uses_numpy_casadi_math_only():
    files = _files("generated")
    assert files
    for f in files:
        for mod, _ in _imports(f):
            assert mod in {"numpy", "casadi", "math"}, f"{f}: imports {mod}"


def test_the_graph_sees_the_layers():
    graph = import_graph()
    assert {_layer(m) for m in graph} >= set(LAYERS) | {"root", None}
    assert ("sleigh.integrate.flow", False) in graph["sleigh.analysis.poincare"]
    assert ("sleigh.cli.commands", True) in graph["sleigh.cli.app"]
    assert any(d == "sympy" for m, e in graph.items() if m.startswith("derive") for d, _ in e)


def test_no_import_cycles_in_derive_or_sleigh():
    assert cycles(import_graph()) == []


def test_sleigh_imports_only_downwards():
    assert layer_violations(import_graph()) == []


def test_analysis_never_imports_cli_or_plotting():
    graph = import_graph()
    bad = [(m, d) for m, e in graph.items() if _layer(m) == "analysis" for d, _ in e
           if _layer(d) in ("cli", "plotting")]
    assert bad == []


def test_only_plotting_imports_matplotlib():
    assert matplotlib_violations(import_graph()) == []


def test_sleigh_never_imports_sympy_or_derive_outside_lazy_cli_code():
    assert symbolic_violations(import_graph()) == []


def test_the_one_exception_is_used_as_documented():
    graph = import_graph()
    for mod, allowed in LAZY_DERIVE.items():
        uses = {d for d, inside in graph[mod] if d.split(".")[0] == "derive"}
        assert uses and uses <= set(allowed), (mod, uses)
    text = (REPO / "docs" / "architecture.md").read_text()
    assert all(f"`{m}`" in text for m in LAZY_DERIVE)


def test_runtime_starts_without_sympy():
    code = ("import sys, sleigh\n"
            "s = sleigh.load('transverse', alpha=0.5, delta=0.3, mu=0.64, J=0.25)\n"
            "s.rhs(0.0, [0.0, 0.3]); s.casadi.rhs()\n"
            "import sleigh.cli, sleigh.cli.commands, sleigh.charts.panels, sleigh.plotting.chart\n"
            "assert 'sympy' not in sys.modules and 'derive' not in sys.modules, "
            "sorted(m for m in sys.modules if m.startswith(('sympy', 'derive')))\n"
            "assert 'matplotlib' not in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)


# ------------------------------------------------------------------ the rules can fail
def test_the_import_reader_sees_function_level_and_relative_imports(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import sympy\nfrom . import sibling\n\ndef f():\n    import derive\n")
    assert _imports(bad) == [("sympy", False), ("derive", True)]
    assert _dotted_imports(bad, "sleigh.analysis.bad") == [
        ("sympy", False), ("sleigh.analysis.sibling", False), ("derive", True)]


def test_a_cycle_is_reported_also_through_a_function_level_import():
    graph = {"sleigh.analysis.growth": [("sleigh.analysis.poincare", False)],
             "sleigh.analysis.poincare": [("sleigh.analysis.growth", True)],
             "sleigh.core.errors": []}
    assert cycles(graph) == [["sleigh.analysis.growth", "sleigh.analysis.poincare",
                              "sleigh.analysis.growth"]]
    assert cycles({"a": [("b", False)], "b": [("numpy", False)]}) == []


def test_an_upward_import_is_reported():
    graph = {"sleigh.analysis.contact": [("sleigh.plotting.base", True), ("sleigh.core.errors", False)],
             "sleigh.core.system": [("sleigh.integrate.base", False)],
             "sleigh.integrate.base": [("sleigh.core.errors", False)],
             "sleigh": [("sleigh.analysis.lyapunov", False)],
             "sleigh.cli.app": [("sleigh.plotting.base", False), ("sleigh.core.errors", False)]}
    assert layer_violations(graph) == [
        "sleigh (root) imports sleigh.analysis.lyapunov (analysis)",
        "sleigh.analysis.contact (analysis) imports sleigh.plotting.base (plotting)",
        "sleigh.core.system (core) imports sleigh.integrate.base (integrate)",
    ]


def test_matplotlib_and_sympy_outside_their_places_are_reported():
    graph = {"sleigh.analysis.diffusion": [("matplotlib", True)],
             "sleigh.plotting.base": [("matplotlib", True)],
             "sleigh.cli.app": [("derive", True), ("sympy", False)],
             "sleigh.integrate.flow": [("sympy", True)],
             "sleigh.plotting.chart": [("derive.law.grammar", True), ("derive.errors", True),
                                       ("derive.mechanics.model", True), ("sympy", True),
                                       ("derive.law.grammar", False)],
             "sleigh.plotting.analyses": [("derive.law.grammar", True)],
             "derive.mechanics.model": [("sympy", False)]}
    assert matplotlib_violations(graph) == ["sleigh.analysis.diffusion imports matplotlib"]
    assert symbolic_violations(graph) == ["sleigh.cli.app imports sympy at module level",
                                          "sleigh.integrate.flow imports sympy",
                                          "sleigh.plotting.analyses imports derive.law.grammar",
                                          "sleigh.plotting.chart imports derive.mechanics.model",
                                          "sleigh.plotting.chart imports sympy",
                                          "sleigh.plotting.chart imports derive.law.grammar at module level"]
