"""The one-way rule of DESIGN.md, from the import statements: derive -> generated -> sleigh."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
STDLIB = set(sys.stdlib_module_names)
# CLI modules may import derive / sympy lazily, inside the functions of derive commands
CLI_MODULES = {"app.py", "invariants.py"}


def _imports(path: Path):
    """(top-level module, inside a function?) for every import in a file."""
    tree = ast.parse(path.read_text())
    out = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                out.extend((a.name.split(".")[0], in_function) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level == 0:
                    out.append((child.module.split(".")[0], in_function))
            visit(child, inner)

    visit(tree, False)
    return out


def _files(folder):
    return sorted((REPO / folder).rglob("*.py"))


def test_derive_uses_sympy_and_the_standard_library_only():
    for f in _files("derive"):
        for mod, _ in _imports(f):
            assert mod in STDLIB or mod in {"sympy", "mpmath"}, f"{f}: imports {mod}"


def test_generated_uses_numpy_casadi_math_only():
    files = _files("generated")
    assert files
    for f in files:
        for mod, _ in _imports(f):
            assert mod in {"numpy", "casadi", "math"}, f"{f}: imports {mod}"


def test_sleigh_never_imports_sympy_or_derive_outside_lazy_cli_code():
    for f in _files("sleigh"):
        for mod, in_function in _imports(f):
            if mod in {"sympy", "derive"}:
                assert f.parent.name == "cli" and f.name in CLI_MODULES and in_function, f"{f}: imports {mod}"


def test_the_import_rule_can_fail(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import sympy\n\ndef f():\n    import derive\n")
    assert _imports(bad) == [("sympy", False), ("derive", True)]


def test_runtime_starts_without_sympy():
    code = ("import sys, sleigh\n"
            "s = sleigh.load('transverse', alpha=0.5, delta=0.3, mu=0.64, J=0.25)\n"
            "s.rhs(0.0, [0.0, 0.3]); s.casadi.rhs()\n"
            "import sleigh.cli\n"
            "assert 'sympy' not in sys.modules and 'derive' not in sys.modules, "
            "sorted(m for m in sys.modules if m.startswith(('sympy', 'derive')))\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=REPO)
