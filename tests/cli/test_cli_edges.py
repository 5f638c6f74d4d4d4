"""Rough edges of the command line: each mistake is one line on stderr, exit status 2, and
nothing written. Paths with ``~``; ``generate --check`` with laws and ``--out``; the manifest
of an ``--out`` folder; output files checked before any work; a closed pipe; counts."""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import sleigh
from sleigh import cli
from sleigh.cli import options
from sleigh.cli.app import build_parser

from ..runner import run

LAWS = Path(__file__).resolve().parents[2] / "derive" / "laws"
FIG22 = ["-p", "alpha=0.5", "-p", "delta=0.3", "-p", "mu=0.64", "-p", "J=0.25"]
BAL = ["-p", "alpha=0.3333", "-p", "delta=0", "-p", "mu=0.25", "-p", "J=0.0625"]
SCATT = ["-p", "alpha=0", "-p", "delta=0.3", "-p", "mu=0.6", "-p", "J=0.7"]
UNWRITABLE = "/proc/sleigh-test"  # /proc: nobody, root included, can create files there

needs_proc = pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")


def _one_line_exit_2(rc, err):
    assert rc == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err


def _tree(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file() and "__pycache__" not in p.parts}


# ---------------------------------------------------------------------- generate --out
@pytest.fixture(scope="module")
def two_laws(tmp_path_factory):
    """A folder with two laws generated into it, one after the other, and the laws' files."""
    root = tmp_path_factory.mktemp("gen")
    laws = root / "laws"
    laws.mkdir()
    classic = laws / "classic.toml"
    classic.write_text((LAWS / "classic.toml").read_text())
    mine = laws / "my_classic.toml"
    mine.write_text((LAWS / "classic.toml").read_text().replace('"classic"', '"my_classic"'))
    out = root / "out"
    assert cli.main(["generate", str(classic), "--out", str(out)]) == 0
    assert cli.main(["generate", str(mine), "--out", str(out)]) == 0
    return out, classic, mine


def test_manifest_lists_every_law_generated_into_the_folder(two_laws):
    out, _classic, _mine = two_laws
    manifest = json.loads((out / "MANIFEST.json").read_text())["files"]
    tree = _tree(out)
    for law in ("classic", "my_classic"):
        assert f"{law}/dimensional_numpy.py" in manifest and f"{law}/REPORT.md" in manifest
    # every file of the folder is listed with its hash, nothing else (but the folder's lock)
    assert set(manifest) == set(tree) - {"MANIFEST.json", ".lock"}
    for rel, digest in manifest.items():
        assert hashlib.sha256(tree[rel]).hexdigest() == digest, rel
    assert set(sleigh.laws(path=out)) >= {"classic", "my_classic"}


def test_regenerating_a_law_replaces_only_its_entry(two_laws, capsys):
    out, classic, _mine = two_laws
    before = _tree(out)
    assert cli.main(["generate", str(classic), "--out", str(out)]) == 0
    assert _tree(out) == before  # same inputs: same bytes, the other law kept
    capsys.readouterr()


def test_check_of_one_law_in_an_out_folder(two_laws, capsys):
    out, classic, mine = two_laws
    rc, stdout, err = run(["generate", str(mine), "--out", str(out), "--check"], capsys)
    assert rc == 0, stdout + err
    assert str(out) in stdout and "up to date" in stdout and "generated/" not in stdout
    target = out / "my_classic" / "dimensional_numpy.py"
    good = target.read_bytes()
    try:
        target.write_bytes(good + b"# edited\n")
        rc, stdout, err = run(["generate", str(mine), "--out", str(out), "--check"], capsys)
        assert rc == 1
        assert "my_classic/dimensional_numpy.py" in stdout and "# edited" in stdout
        assert len(err.strip().splitlines()) == 1 and str(out) in err and "stale" in err
        # the other law's check does not look at this file
        rc, stdout, err = run(["generate", str(classic), "--out", str(out), "--check"], capsys)
        assert rc == 0 and "up to date" in stdout
    finally:
        target.write_bytes(good)


@pytest.mark.parametrize("make", ["file", "under_a_file"])
def test_generate_out_naming_a_file(tmp_path, capsys, make):
    existing = tmp_path / "taken"
    existing.write_text("mine\n")
    out = existing if make == "file" else existing / "sub"
    rc, _out, err = run(["generate", "classic", "--out", str(out)], capsys)
    _one_line_exit_2(rc, err)
    assert "--out" in err and "folder" in err
    assert existing.read_text() == "mine\n" and sorted(os.listdir(tmp_path)) == ["taken"]


@pytest.mark.parametrize("check", [False, True])
def test_generate_out_missing_or_unwritable(tmp_path, capsys, check):
    argv = ["generate", "classic", "--out", str(tmp_path / "nope" if check else UNWRITABLE)]
    if check:
        argv.append("--check")
    elif not Path("/proc/self").is_dir():
        pytest.skip("needs Linux /proc")
    rc, _out, err = run(argv, capsys)
    _one_line_exit_2(rc, err)
    assert "--out" in err
    assert list(tmp_path.iterdir()) == []


def test_generate_out_expands_tilde(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path))
    rc, stdout, err = run(["generate", str(LAWS / "classic.toml"), "--out=~/gen"], capsys)
    assert rc == 0, err
    assert (tmp_path / "gen" / "registry.py").is_file() and not Path("~").exists()
    assert sleigh.load("classic", path="~/gen", m_s=1.0, I_s=2.0, d1=0.3, d2=0.1).entry.folder \
        == tmp_path / "gen"


# ---------------------------------------------------------------------- output files first
#: every command with --plot, and what it would compute first (replaced by a trap)
PLOTTING = [
    ["simulate", *FIG22, "--periods", "1"],
    ["lyapunov", *FIG22, "--periods", "10", "--transient", "0"],
    ["poincare", *FIG22, "--periods", "2"],
    ["growth", *BAL, "--periods", "3"],
    ["diffusion", *FIG22, "--segments", "3", "--periods", "1", "--transient", "0"],
    ["scattering", *SCATT, "--y0=-1,1e-7", "--periods", "2"],
]


@pytest.fixture
def no_work(monkeypatch):
    """Any attempt to make a System or draw a figure fails loudly: the checks come first."""
    def trap(*a, **kw):
        raise AssertionError("work started before the output paths were checked")

    monkeypatch.setattr(options, "system_from_args", trap)
    import sleigh.plotting.figures as figures
    monkeypatch.setattr(figures, "make_figure", trap)


@needs_proc
@pytest.mark.parametrize("argv", PLOTTING + [["figure", "fig22"]], ids=lambda a: a[0])
@pytest.mark.parametrize("option,name", [("--plot", "x.png"), ("--out", "x.csv")])
def test_unwritable_output_refused_before_any_work(argv, option, name, no_work, capsys,
                                                   tmp_path, monkeypatch):
    if argv[0] == "figure" and option == "--out":
        pytest.skip("figure has no --out")
    monkeypatch.chdir(tmp_path)
    rc, _out, err = run([*argv, option, f"/proc/{name}"], capsys)
    _one_line_exit_2(rc, err)
    assert option in err and "cannot write" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option,name", [("--plot", "x.png"), ("--out", "x.csv")])
def test_output_naming_a_folder_refused_first(option, name, no_work, capsys, tmp_path,
                                              monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).mkdir()
    rc, _out, err = run([*PLOTTING[0], option, name], capsys)
    _one_line_exit_2(rc, err)
    assert "is a folder" in err
    assert [p.name for p in tmp_path.iterdir()] == [name] and not any((tmp_path / name).iterdir())


def test_out_and_plot_expand_tilde(tmp_path, capsys, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    rc, _out, err = run([*PLOTTING[0], "--out=~/sim.csv", "--plot=~/sim.png"], capsys)
    assert rc == 0, err
    # (matplotlib may keep a font cache in ~/.cache)
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != ".cache") == \
        ["sim.csv", "sim.png"]
    assert (tmp_path / "sim.csv").read_text().startswith("tau,Z1,Z2,")


# ---------------------------------------------------------------------- a closed pipe
def test_closed_pipe_exits_quietly_in_process(monkeypatch, capsys):
    class Closed(io.StringIO):
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", Closed())
    rc = cli.main(["laws", "--json"])
    monkeypatch.undo()
    assert rc == 128 + 13
    assert capsys.readouterr().err == ""


def test_closed_pipe_exits_quietly(tmp_path):
    """`sleigh simulate --json | head`: the reader is gone before anything is written."""
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2]))
    proc = subprocess.Popen([sys.executable, "-m", "sleigh.cli", "simulate", *FIG22, "--json",
                             "--periods", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=tmp_path, env=env)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 128 + 13, err
    assert err == ""


# ---------------------------------------------------------------------- counts
COUNTS = [
    ("simulate", "--periods"), ("simulate", "--samples-per-period"),
    ("simulate", "--steps-per-period"), ("lyapunov", "--periods"), ("lyapunov", "--blocks"),
    ("lyapunov", "--steps-per-period"), ("poincare", "--periods"),
    ("poincare", "--max-period"), ("poincare", "--k"), ("growth", "--periods"),
    ("diffusion", "--periods"), ("diffusion", "--segments"), ("diffusion", "--trajectories"),
    ("diffusion", "--groups"), ("scattering", "--periods"), ("figure", "--periods"),
    ("figure", "--points"), ("invariants", "--max-terms"),
]
NON_NEGATIVE = [("lyapunov", "--transient"), ("poincare", "--transient"),
                ("diffusion", "--transient"), ("diffusion", "--seed"),
                ("invariants", "--depth")]


def _argv(command, option, value):
    law = {"figure": ["fig22"], "invariants": ["transverse"]}.get(command, [])
    return [command, *law, f"{option}={value}"]


@pytest.mark.parametrize("value", ["0", "-5", "2.5", "ten", "nan"])
@pytest.mark.parametrize("command,option", COUNTS, ids="{0[0]} {0[1]}".format)
def test_counts_need_a_positive_whole_number(command, option, value, capsys, tmp_path,
                                             monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _out, err = run(_argv(command, option, value), capsys)
    _one_line_exit_2(rc, err)
    assert option in err and "positive whole number" in err and repr(value) in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("value", ["-1", "2.5"])
@pytest.mark.parametrize("command,option", NON_NEGATIVE, ids="{0[0]} {0[1]}".format)
def test_transients_need_a_non_negative_whole_number(command, option, value, capsys):
    rc, _out, err = run(_argv(command, option, value), capsys)
    _one_line_exit_2(rc, err)
    assert option in err and "non-negative whole number" in err


@pytest.mark.parametrize("option,value,expected", [
    ("--degree", "0", "from 1 to 6"), ("--degree", "7", "from 1 to 6"),
    ("--trig-order", "-1", "from 0 to 6"), ("--trig-order", "1.5", "from 0 to 6"),
])
def test_invariants_bounds(option, value, expected, capsys):
    rc, _out, err = run(["invariants", "transverse", option, value], capsys)
    _one_line_exit_2(rc, err)
    assert option in err and expected in err


@pytest.mark.parametrize("option,value", [("--confidence", "1"), ("--confidence", "0"),
                                          ("--fit-fraction", "1.5")])
def test_growth_fractions_are_bounded(option, value, capsys):
    rc, _out, err = run(["growth", *BAL, option, value], capsys)
    _one_line_exit_2(rc, err)
    assert option in err and "(0, 1" in err


def test_whole_numbers_may_be_written_as_floats():
    parse = options.number_option("--periods", positive=True, whole=True)
    assert parse("1e3") == 1000 and isinstance(parse("20.0"), int)
    with pytest.raises(argparse.ArgumentTypeError, match="positive whole number"):
        parse("0.5")


def _subparsers(parser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices
    return {}


def test_help_says_what_each_count_takes():
    """Every option whose values are checked says in its --help what it takes."""
    subs = _subparsers(build_parser())
    seen = 0
    for name, sub in subs.items():
        for action in sub._actions:
            constraint = getattr(action.type, "constraint", None)
            if constraint:
                seen += 1
                assert constraint in (action.help or ""), (name, action.option_strings)
    assert seen >= len(COUNTS) + len(NON_NEGATIVE)
    text = subs["simulate"].format_help()
    assert "a positive whole number" in " ".join(text.split())
