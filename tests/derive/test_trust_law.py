"""What a law file can make derive emit (DESIGN.md, "Trust"; docs/laws.md, "Names" and
"Numbers"): a hostile law file either gives one LawError line naming the file and the key
(the CLI: exit 2, nothing written) or generates modules that pass derive.codegen.codecheck and run
nothing when they are loaded."""

from __future__ import annotations

import ast
import dataclasses
import runpy
import zlib
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import derive
from derive import LawError, pipeline
from derive.codegen import backends, codecheck
from derive.law import names
from derive.verify import decide as invariants
from sleigh import cli

SENTINEL = "pwned"
PAYLOAD = f'__import__("os").system("touch {SENTINEL}")'

TINY = """\
[law]
name = "tiny"
summary = "a tiny law"

[parameters]
m_s = { positive = true, doc = "platform mass" }
I_s = { positive = true }
d1  = { real = true }
d2  = { value = 0 }

[[claims]]
id = "sym-check"
kind = "equation"
form = "dimensional"
paper = "a label"
symbols = { K = 1.5 }
lhs = "dphi*K"
rhs = "omega*K"
"""

POINT = '\n[[points]]\nname = "p1"\nmass = "m_s"\nrho = ["d1", "d1*sin(t)"]\n'


def _with(old: str, new: str, text: str = TINY) -> str:
    assert old in text
    return text.replace(old, new, 1)


def _param(name: str) -> str:
    return _with("d1  = { real = true }", f"{name} = {{ real = true }}\nd1  = {{ real = true }}")


# (case, law text, fragments of the one-line message)
REFUSED = [
    # law names (a folder, LAW, the registry key)
    ("law-name-quote", _with('name = "tiny"', 'name = "a\\"b"'), ["[law] name", "not a valid name"]),
    ("law-name-dunder", _with('name = "tiny"', 'name = "__import__"'), ["[law] name", "underscore"]),
    ("law-name-float", _with('name = "tiny"', 'name = "float"'), ["[law] name", "builtin"]),
    ("law-name-numpy", _with('name = "tiny"', 'name = "numpy"'), ["[law] name", "generated code"]),
    ("law-name-registry", _with('name = "tiny"', 'name = "registry"'), ["[law] name", "generated code"]),
    ("law-name-keyword", _with('name = "tiny"', 'name = "lambda"'), ["[law] name", "keyword"]),
    ("law-name-soft-keyword", _with('name = "tiny"', 'name = "match"'), ["[law] name", "keyword"]),
    ("law-name-300", _with('name = "tiny"', f'name = "{"a" * 300}"'),
     ["[law] name", "at most 64 characters, got 300"]),
    ("law-name-unicode", _with('name = "tiny"', 'name = "t\u00e9"'), ["[law] name", "ASCII"]),
    # parameter names (locals of every generated function)
    ("param-float", _param("float"), ["[parameters]", "'float'", "builtin"]),
    ("param-numpy", _param("numpy"), ["[parameters]", "'numpy'", "generated code"]),
    ("param-casadi", _param("casadi"), ["[parameters]", "'casadi'"]),
    ("param-underscore", _param("_x"), ["[parameters]", "'_x'", "underscore"]),
    ("param-dunder", _param("__import__"), ["[parameters]", "underscore"]),
    ("param-keyword", _param("def"), ["[parameters]", "'def'", "keyword"]),
    ("param-print", _param("print"), ["[parameters]", "'print'", "builtin"]),
    ("param-constant-name", _param("CLAIMS"), ["[parameters]", "'CLAIMS'", "generated code"]),
    ("param-function-name", _param("rhs"), ["[parameters]", "'rhs'", "generated code"]),
    ("param-300", _param("b" * 300), ["[parameters]", "at most 64 characters"]),
    ("param-quoted-code", _param('"a=1;import os"'), ["[parameters]", "not a valid name"]),
    # part names and the dimensionless names
    ("part-name", TINY + _with('name = "p1"', 'name = "__class__"', POINT),
     ["[[points]][0] name", "underscore"]),
    ("part-keyword", TINY + _with('name = "p1"', 'name = "lambda"', POINT),
     ["[[points]][0] name", "keyword"]),
    # claim symbols: keyword arguments and statements of the claims modules
    ("claim-symbol-code", _with("symbols = { K = 1.5 }",
                                "symbols = { '_y[" + PAYLOAD + "]' = 1.5 }"),
     ["[[claims]][0] symbols", "not a valid name"]),
    ("claim-symbol-float", _with("symbols = { K = 1.5 }", "symbols = { float = 1.5 }"),
     ["[[claims]][0] symbols", "builtin"]),
    ("claim-symbol-default", _with("symbols = { K = 1.5 }", "symbols = { 'K=1): pass\\n#' = 1.5 }"),
     ["[[claims]][0] symbols", "not a valid name"]),
    ("claim-symbol-inf", _with("symbols = { K = 1.5 }", "symbols = { K = inf }"),
     ["[[claims]][0] symbols.K", "finite"]),
    ("claim-id-long", _with('id = "sym-check"', f'id = "{"x" * 100}"'),
     ["[[claims]][0] id", "at most 64"]),
    # numbers
    ("power-tower", _with('lhs = "dphi*K"', 'lhs = "d1*(((2**64)**64)**64)**64"'),
     ["lhs", "digits"]),
    ("huge-float-twice", _with('rhs = "omega*K"', 'rhs = "omega*1e308*1e308"'),
     ["out of range"]),
    ("long-literal", _with('lhs = "dphi*K"', f'lhs = "d1*1{"0" * 400}"'),
     ["401 digits", "at most 30"]),
    ("tiny-float", TINY + _with('"d1*sin(t)"', '"1e-300*d1*sin(t)"', POINT),
     ["[[points]][0] rho[1]", "out of range"]),
    ("folded-product", TINY + _with('"d1*sin(t)"', '"d1*1e30*1e30*sin(t)"', POINT),
     ["[[points]][0] rho[1]", "digits"]),
    ("value-huge", _with("d2  = { value = 0 }", "d2  = { value = 1e300 }"),
     ["[parameters] d2 value", "out of range"]),
    # assumptions
    ("contradictory", _with("d1  = { real = true }", "d1  = { positive = true, negative = true }"),
     ["[parameters] d1", "contradictory assumptions"]),
    ("value-against-assumption", _with("d2  = { value = 0 }", "d2  = { value = -1, positive = true }"),
     ["[parameters] d2", "not positive"]),
    # escape sequences in free text
    ("summary-ansi", _with('summary = "a tiny law"', 'summary = "a \\u001b[31mred\\u001b[0m law"'),
     ["[law] summary", "control"]),
    ("summary-osc", _with('summary = "a tiny law"', 'summary = "\\u001b]0;title\\u0007law"'),
     ["[law] summary", "control"]),
    ("summary-bidi", _with('summary = "a tiny law"', 'summary = "a \\u202etiny law"'),
     ["[law] summary", "control"]),
    ("doc-newline", _with('doc = "platform mass"', 'doc = "platform\\nmass"'),
     ["[parameters] m_s doc", "control"]),
    ("claim-note-escape", _with('paper = "a label"', 'paper = "a \\u001b[2Jlabel"'),
     ["[[claims]][0] paper", "control"]),
]

#: the cases that fail only when the claims are read (derive.derive / verify), not load_law
_AT_VERIFY = {"power-tower", "huge-float-twice", "long-literal"}


@pytest.mark.parametrize("case,text,fragments", REFUSED, ids=[c[0] for c in REFUSED])
def test_hostile_law_gives_one_line(tmp_path, monkeypatch, case, text, fragments):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "law.toml"
    path.write_text(text)
    with pytest.raises(LawError) as info:
        law = derive.load_law(path)
        if case in _AT_VERIFY:
            invariants.verify(derive.derive(law))
    message = str(info.value)
    assert "\n" not in message and str(path) in message, message
    assert not any(0x00 <= ord(c) < 0x20 or c == "\x7f" for c in message), message
    assert len(message) < 300 + len(str(path)), message
    for fragment in fragments:
        assert fragment in message, message
    assert not (tmp_path / SENTINEL).exists()


@pytest.mark.parametrize("case", ["law-name-300", "param-float", "claim-symbol-code",
                                  "contradictory", "summary-ansi", "tiny-float"])
def test_cli_refuses_with_exit_2_and_writes_nothing(tmp_path, monkeypatch, capsys, case):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "law.toml"
    path.write_text(dict((c[0], c[1]) for c in REFUSED)[case])
    out = tmp_path / "out"
    assert cli.main(["generate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(path) in err and "Traceback" not in err
    assert not out.exists() or not any(p.is_file() for p in out.rglob("*"))
    assert not (tmp_path / SENTINEL).exists()


def test_the_good_tiny_law_is_accepted(tmp_path):
    path = tmp_path / "law.toml"
    path.write_text(TINY + POINT)
    law = derive.load_law(path)
    assert [p.name for p in law.parameters] == ["m_s", "I_s", "d1", "d2"]


# ------------------------------------------------------------------ names that generate
HOSTILE_FILE_NAMES = [
    f'a""" and {PAYLOAD} or """b.toml',
    f"a''' and {PAYLOAD} or '''b.toml",
    'back\\slash\\".toml',
    "t\u00e9l\u00e9 x.toml",
    "tick`s.toml",
]


@pytest.mark.parametrize("file_name", ["new\nline.toml", "esc\x1b[31mape.toml",
                                       "osc\x1b]0;x\x07.toml", "sep\u2028x.toml"])
def test_a_file_name_with_control_characters_is_refused(tmp_path, file_name):
    path = tmp_path / file_name
    path.write_text(TINY)
    with pytest.raises(LawError) as info:
        derive.load_law(path)
    message = str(info.value)
    assert message.isprintable() and "file name" in message, message


def _modules(files: dict[str, bytes]) -> dict[str, str]:
    return {rel: data.decode() for rel, data in files.items() if rel.endswith(".py")}


def _run_all(modules: dict[str, str], folder: Path) -> None:
    """Execute every module (nothing in one may run code beyond the imports)."""
    for rel, text in modules.items():
        p = folder / rel.replace("/", "_")
        p.write_text(text)
        runpy.run_path(str(p))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny law, derived and verified once."""
    path = tmp_path_factory.mktemp("tiny") / "tiny.toml"
    path.write_text(TINY)
    law = derive.load_law(path)
    model = derive.derive(law)
    return law, model, invariants.verify(model)


@pytest.mark.parametrize("file_name", HOSTILE_FILE_NAMES, ids=range(len(HOSTILE_FILE_NAMES)))
def test_a_file_name_reaches_generated_code_only_escaped(tmp_path, monkeypatch, tiny,
                                                         file_name):
    monkeypatch.chdir(tmp_path)
    law, model, results = tiny
    weird = dataclasses.replace(law, path=tmp_path / file_name)
    files, entry = pipeline.render_law(weird, model, results=results)
    modules = _modules(files)
    for rel, text in modules.items():
        tree = ast.parse(text)
        doc = ast.get_docstring(tree, clean=False)
        assert file_name in doc, rel          # shown, unchanged once the string is read
        assert len(tree.body) > 2
    _run_all(modules, tmp_path)
    report = files["tiny/REPORT.md"].decode()
    assert "\x1b" not in report and "\n" not in pipeline.law_label(weird)
    assert not (tmp_path / SENTINEL).exists()


def test_a_plain_file_name_prints_as_before():
    law = derive.load_law("transverse")
    assert pipeline.law_label(law) == "derive/laws/transverse.toml"
    assert names.display_text("my_law-2.toml") == "my_law-2.toml"
    assert names.doc_text("plain text (1.4), eq2312-F+") == "plain text (1.4), eq2312-F+"


def test_generate_and_load_a_law_whose_file_name_is_code(tmp_path, monkeypatch):
    """The finding: a file named a\"\"\" and __import__(...) or \"\"\"b.toml generated with exit 0
    and sleigh.load ran the payload."""
    import sleigh

    monkeypatch.chdir(tmp_path)
    path = tmp_path / HOSTILE_FILE_NAMES[0]
    path.write_text(TINY)
    out = tmp_path / "out"
    assert cli.main(["generate", str(path), "--out", str(out)]) == 0
    system = sleigh.load("tiny", path=out, m_s=1.0, I_s=2.0, d1=0.1)
    assert system is not None
    modules = {p.relative_to(out).as_posix(): p.read_text() for p in out.rglob("*.py")}
    assert len(modules) >= 5
    for rel, text in modules.items():
        if rel.startswith("tiny/"):
            assert HOSTILE_FILE_NAMES[0] in ast.get_docstring(ast.parse(text), clean=False)
    _run_all(modules, tmp_path)
    assert not (tmp_path / SENTINEL).exists()


def test_free_text_of_claims_is_escaped_in_docstrings(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "law.toml"
    path.write_text(_with('paper = "a label"', f"paper = '\"\"\" + {PAYLOAD} + \"\"\"\\\\'"))
    law = derive.load_law(path)
    files, _ = pipeline.render_law(law)
    modules = _modules(files)
    text = modules["tiny/dimensional_claims_numpy.py"]
    assert PAYLOAD.replace('"', "\\x22") in text
    _run_all(modules, tmp_path)
    assert not (tmp_path / SENTINEL).exists()


# ------------------------------------------------------------------ the emitted-code check
_GOOD = '"""doc."""\nimport numpy\n\nLAW = "x"\n\n\ndef rhs(_t, _y, _p):\n    a = _p[..., 0]\n' \
        '    return numpy.sin(a)\n'


@pytest.mark.parametrize("text", [
    _GOOD + "__import__('os')\n",
    _GOOD.replace("numpy.sin(a)", "numpy.sin(a).__class__"),
    _GOOD.replace("numpy.sin(a)", "numpy.load('x')"),
    _GOOD.replace("numpy.sin(a)", "exec('1')"),
    _GOOD.replace("numpy.sin(a)", "(lambda: 1)()"),
    _GOOD.replace("numpy.sin(a)", "[c for c in ().__class__.__bases__]"),
    _GOOD.replace("numpy.sin(a)", "getattr(numpy, 'sin')"),
    _GOOD.replace("numpy.sin(a)", "b"),
    _GOOD.replace("import numpy", "import os"),
    _GOOD.replace("import numpy", "from numpy import sin"),
    _GOOD.replace('LAW = "x"', "LAW = open('x')"),
    _GOOD.replace('LAW = "x"', "LAW = inf"),
    _GOOD.replace('"""doc."""', '"""doc."""\n"""second"""'),
    _GOOD.replace("def rhs", "@numpy.vectorize\ndef rhs"),
    _GOOD + "\n\ndef f(_t=print()):\n    return 1\n",
    _GOOD + "\nfor v in []:\n    pass\n",
    _GOOD.replace("    a = _p[..., 0]\n", "    a = _p[..., 0]\n    import os\n"),
    _GOOD + "\nclass X:\n    pass\n",
    "def f(:\n",
], ids=lambda t: f"{zlib.crc32(t.encode()):08x}")  # stable across processes (xdist)
def test_codecheck_refuses_what_the_emitters_do_not_write(text):
    with pytest.raises(codecheck.EmitterError) as info:
        codecheck.check_module(text, "numpy", {"a"}, where="law/dimensional_numpy.py")
    assert "bug in the code emitter" in str(info.value) and "please report" in str(info.value)


def test_codecheck_accepts_the_template():
    codecheck.check_module(_GOOD, "numpy", {"a"}, where="x.py")


def test_an_emitter_bug_writes_nothing(tmp_path, monkeypatch):
    """A module that fails the check stops generate before anything is written."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "law.toml"
    path.write_text(TINY)
    monkeypatch.setattr(backends, "NUMPY_HELPERS", backends.NUMPY_HELPERS + ["import os", ""])
    out = tmp_path / "out"
    with pytest.raises(codecheck.EmitterError):
        pipeline.generate([str(path)], out)
    assert not out.exists() or not any(p.is_file() for p in out.rglob("*"))


def test_registry_check():
    codecheck.check_registry('"""r."""\n\nLAWS = {"a": {"b": ["c"]}}\n', where="registry.py")
    with pytest.raises(codecheck.EmitterError):
        codecheck.check_registry('"""r."""\n\nLAWS = {"a": print()}\n', where="registry.py")


def test_the_validator():
    assert names.name_problem("alpha") is None
    assert names.name_problem("m_s") is None
    for bad in ("float", "numpy", "_x", "__import__", "lambda", "match", "x" * 65, "1a", "a b",
                "\u00e9", "LAW", "CLAIM_STATUS", "jacobian", "", 3):
        assert names.name_problem(bad), bad
    assert names.name_problem("x" * 64) is None


# ------------------------------------------------------------------ property test
_WEIRD = st.sampled_from(['"""', "'''", "\\", "\n", "\x1b[31m", "\x00", "\u202e", "__import__",
                          "float", "numpy", "_x", "lambda", "print", "a" * 70, "tiny", "b2"])
_TEXT = st.one_of(st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,8}", fullmatch=True), _WEIRD,
                  st.text(max_size=20))


def _oracle(tmp_path: Path, law_name: str, param: str, file_name: str, summary: str,
            *, generate: bool) -> None:
    """One LawError line naming the file, or modules that pass the check and run nothing."""
    folder = tmp_path / "case"
    folder.mkdir(exist_ok=True)
    file_name = file_name.replace("/", "_").replace("\x00", "_")[:100] or "x"
    if file_name in (".", ".."):
        file_name = "x"
    path = folder / (file_name + ".toml")
    text = (TINY.replace('name = "tiny"', f"name = {_toml(law_name)}")
            .replace('summary = "a tiny law"', f"summary = {_toml(summary)}")
            .replace("d1  = { real = true }",
                     f"{_toml(param)} = {{ real = true }}\nd1  = {{ real = true }}")
            .replace('lhs = "dphi*K"', 'lhs = "dphi"').replace('rhs = "omega*K"', 'rhs = "omega"'))
    path.write_text(text)
    try:
        law = derive.load_law(path)
    except LawError as exc:
        message = str(exc)
        assert message.isprintable(), message
        assert str(path) in message or names.display_text(str(path)) in message, message
        return
    if not generate:
        return
    files, _ = pipeline.render_law(law)
    _run_all(_modules(files), folder)
    assert not (folder / SENTINEL).exists()


def _toml(s: str) -> str:
    """A TOML basic string of ``s``."""
    out = []
    for c in s:
        if c in '"\\' or ord(c) < 0x20 or ord(c) == 0x7f or 0xd800 <= ord(c) < 0xe000:
            out.append(f"\\u{ord(c):04x}" if not 0xd800 <= ord(c) < 0xe000 else "?")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(law_name=_TEXT, param=_TEXT, file_name=_TEXT, summary=_TEXT)
def test_property_random_names_and_text(tmp_path_factory, law_name, param, file_name, summary):
    _oracle(tmp_path_factory.mktemp("p"), law_name, param, file_name, summary, generate=False)


@settings(max_examples=3, deadline=None, suppress_health_check=list(HealthCheck))
@given(file_name=_TEXT, summary=st.sampled_from(["plain", 'quote """ here', "x \\ y", "\u00e9t\u00e9"]))
def test_property_generated_modules_run_nothing(tmp_path_factory, file_name, summary):
    _oracle(tmp_path_factory.mktemp("g"), "tiny", "d1", file_name, summary, generate=True)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(law_name=_TEXT, param=_TEXT, file_name=_TEXT, summary=_TEXT)
def test_property_random_laws_generate_safely_long(tmp_path_factory, law_name, param,
                                                  file_name, summary):
    _oracle(tmp_path_factory.mktemp("s"), law_name, param, file_name, summary, generate=True)


def test_docs_state_the_limits():
    from derive.law import grammar as expr

    text = (Path(__file__).resolve().parents[2] / "docs" / "laws.md").read_text()
    assert f"a literal integer has at most {expr.MAX_DIGITS} digits" in text
    assert f"at most {expr.MAX_FRACTION_DIGITS} digits" in text
    assert expr.MAX_MAGNITUDE == 10**30 and "between 1e-30 and 1e30" in text
    assert f"at most {names.MAX_NAME} characters" in text
    for name in sorted(names.CODE_NAMES):
        assert name in text, name


def test_presentation_skips_factoring_huge_numbers():
    import sympy as sp

    from derive.report import markdown as report

    x = sp.Symbol("x")
    big = 10**50 + 1
    assert report._tex(big * x + big) == sp.latex(big * x + big)     # not factored
    assert report._tex(2 * x + 2) == sp.latex(sp.factor(2 * x + 2))  # small: factored


VELOCITY_CLAIM = """
[[claims]]
id = "eq02"
kind = "equation"
form = "dimensional"
over = "velocities"
lhs = ["P", "M"]
rhs = ["m*(v1 - c2*omega + c1_t)", "I*omega - m*c2*v1 + k"]
"""


def test_unbound_names_finds_a_function_that_cannot_run():
    text = _GOOD.replace("numpy.sin(a)", "numpy.sin(a + b)")
    assert codecheck.unbound_names(text) == [("rhs", ["b"])]
    assert codecheck.unbound_names(_GOOD) == []
    with pytest.raises(codecheck.EmitterError, match="rhs reads b without binding"):
        codecheck.check_module(text, "numpy", {"a", "b"}, where="law/dimensional_numpy.py")


def test_claim_functions_over_the_velocities_run_and_agree(tmp_path):
    """A proved equation claim over the velocities (eq02 (1.6): P and M from v1, omega) gets
    functions of the state: v1 and omega are the generated velocities, and the printed
    right-hand sides give back (P, M) at any state."""
    import numpy as np

    import sleigh
    from sleigh.core.registry import find

    path = tmp_path / "law.toml"
    path.write_text(TINY + POINT + VELOCITY_CLAIM)
    files, entry = pipeline.render_law(derive.load_law(path))
    assert entry["claims"]["eq02"] == "proved"
    for rel, text in _modules(files).items():
        assert codecheck.unbound_names(text) == [], rel
    out = tmp_path / "gen"
    pipeline.generate([str(path)], out)
    law = derive.load_law(path)
    dim = derive.derive(law).dimensional
    params = {str(s): 0.3 + 0.1 * i for i, s in enumerate(dim.parameters)}
    sleigh.load(law.name, form="dimensional", path=out, allow_unphysical=True, **params)
    mod = find(law.name, path=out).module("dimensional", "claims_numpy")
    y = np.array([[0.7, -0.2], [1.1, 0.4]])
    p = np.array([params[n] for n in mod.PARAMETERS])
    got = mod.claim_eq02(0.37, y, p)
    assert np.allclose(got, y, rtol=1e-12, atol=1e-12), got


def test_the_validator_knows_every_module_level_name_the_emitters_write(tiny):
    """CODE_NAMES stays in step with the emitters: every name a generated module defines at
    module level (other than the helpers with an underscore and the claim_<id> functions,
    which no law name can shadow) is refused as a law name."""
    law, model, results = tiny
    files, _ = pipeline.render_law(law, model, results=results)
    defined = set()
    for text in _modules(files).values():
        for node in ast.parse(text).body:
            if isinstance(node, ast.FunctionDef):
                defined.add(node.name)
            elif isinstance(node, ast.Assign):
                defined |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    public = {n for n in defined if not n.startswith(("_", "claim_"))}
    assert public and public <= names.CODE_NAMES, public - names.CODE_NAMES


@pytest.mark.parametrize("declared, entry", [("real = true", True), ("nonnegative = true", False)])
def test_a_friction_coefficient_declared_real_gets_its_own_region_entry(tmp_path, declared, entry):
    """A coefficient of [dissipation] declared only real may be negative (a force that
    feeds the motion): the region must say c_s >= 0 itself; one declared nonnegative holds it
    by its own entry, so no second one is added."""
    text = _with("d1  = { real = true }", f"c_s = {{ {declared} }}\nd1  = {{ real = true }}",
                 TINY + POINT) + '\n[dissipation]\nalong = "c_s"\n'
    path = tmp_path / "law.toml"
    path.write_text(text)
    region = derive.derive(derive.load_law(path)).dimensional.region
    origins = [c.origin for c in region]
    assert ("[dissipation] along >= 0" in origins) is entry
    c_s = [c for c in region if "c_s" in str(c.expr)]
    assert c_s and all(not c.strict for c in c_s)


@pytest.mark.parametrize("file_name", ["\xa0", "a\u2028b", "tab\there"])
def test_a_file_name_that_is_not_printable_is_shown_escaped(tmp_path, file_name):
    """The one error line names the file escaped when its name holds a non-breaking space
    (found by the property test above: printable to TOML, not to a terminal), a line
    separator or a tab."""
    path = tmp_path / (file_name + ".toml")
    path.write_text(TINY.replace('name = "tiny"', 'name = "1bad"'))
    with pytest.raises(LawError) as exc:
        derive.load_law(path)
    message = str(exc.value)
    assert message.isprintable() and "\n" not in message
    assert names.display_text(str(path)) in message
