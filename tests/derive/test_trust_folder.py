"""A generated folder is all old or all new (docs: README "Files on disk"; derive.codegen.folder):
two `sleigh generate --out G` at once keep both laws; a write killed at any file operation
leaves the old law, the new one, or a law that `sleigh.load` refuses in one line, never a
mixed law that loads; a full disk leaves the folder as it was, with no temporary file, and
is reported in one line; files get the umask's modes."""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import derive
import sleigh
from derive import pipeline
from sleigh.core.errors import SleighError

from ..runner import run

REPO = Path(__file__).resolve().parents[2]
VALUES = {"m_s": 1.0, "I_s": 1.0, "d1": 0.1, "d2": 0.2}
OLD = ("m_s", "I_s", "d1", "d2")
NEW = ("d2", "m_s", "I_s", "d1")
MODULES = ("numpy", "casadi", "claims_numpy", "claims_casadi")


def _law_file(folder: Path, name: str, *, reordered: bool = False) -> Path:
    """classic under another name; ``reordered``: its parameters in the order NEW."""
    text = derive.law_path("classic").read_text().replace('name = "classic"', f'name = "{name}"')
    if reordered:
        line = re.search(r"^d2 .*\n", text, re.MULTILINE).group(0)
        text = text.replace(line, "").replace("[parameters]\n", "[parameters]\n" + line)
    p = folder / f"{name}{'-2' if reordered else ''}.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def versions(tmp_path_factory):
    """A folder holding law ``a`` (parameters OLD) and the files that regenerating it with
    its parameters reordered (NEW) writes there (derived once)."""
    tmp = tmp_path_factory.mktemp("versions")
    base = tmp / "base"
    pipeline.generate([str(_law_file(tmp, "a"))], base)
    law2 = derive.load_law(str(_law_file(tmp, "a", reordered=True)))
    model2 = derive.derive(law2)
    existing = pipeline.read_registry(base)
    files2 = pipeline.render_all([law2], folder=base, existing=existing, models={"a": model2},
                                kept=pipeline.kept_files(base, existing, {"a"}))
    return base, files2, law2, model2


def _parameters(folder: Path) -> dict[str, tuple]:
    """The parameter order each of law a's modules and its registry entry state (as text)."""
    entry = pipeline.read_registry(folder)["a"]["forms"]["dimensional"]
    out = {"registry": tuple(entry["parameters"])}
    for b in MODULES:
        text = (folder / entry[b]).read_text()
        out[b] = tuple(re.findall(r"'(\w+)'", re.search(r"^PARAMETERS = (.*)$", text,
                                                          re.MULTILINE).group(1)))
    return out


def _temporaries(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if ".tmp" in p.name)


# ------------------------------------------------------------------ two generates at once
def test_two_generates_into_one_folder_at_once_keep_both_laws(tmp_path):
    out = tmp_path / "G"
    laws = [_law_file(tmp_path, "a"), _law_file(tmp_path, "b")]
    env = dict(os.environ, SLEIGH_JOBS="1")
    main = "import sys; from sleigh.cli import main; sys.exit(main(sys.argv[1:]))"
    procs = [subprocess.Popen([sys.executable, "-c", main, "generate", str(p), "--out",
                               str(out)], cwd=REPO, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for p in laws]
    results = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], results
    assert set(pipeline.read_registry(out)) == {"a", "b"}
    manifest = json.loads((out / "MANIFEST.json").read_text())["files"]
    for name in ("a", "b"):
        assert f"{name}/dimensional_numpy.py" in manifest
        system = sleigh.load(name, path=out, **VALUES)
        assert system.parameters == OLD and system.casadi.PARAMETERS == OLD
    assert not _temporaries(out)


# ------------------------------------------------------------------ killed half way
_COUNTED = ("write", "fsync", "replace", "rename", "unlink", "rmdir", "mkdir")


def _write_in_child(folder: Path, files: dict, crash_after: int, count_file: Path) -> int:
    """pipeline.write_files(folder, files) in a forked child that ends (os._exit, as a
    SIGKILL would) right after its ``crash_after``-th file operation (0: never); the child's
    exit status. The number of operations it made is written to ``count_file``."""
    pid = os.fork()
    if pid == 0:  # the child: never back into pytest
        status = 1
        try:
            done = [0]
            for name in _COUNTED:
                real = getattr(os, name)

                def counted(*a, _real=real, **k):
                    result = _real(*a, **k)
                    done[0] += 1
                    if crash_after and done[0] >= crash_after:
                        os._exit(97)
                    return result
                setattr(os, name, counted)
            pipeline.write_files(folder, files, prune=True)
            count_file.write_text(str(done[0]))
            status = 0
        finally:
            os._exit(status)
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def test_a_write_killed_at_any_point_leaves_the_old_or_the_new_law_or_a_refusal(
        versions, tmp_path):
    base, files2, _law2, _model2 = versions
    count = tmp_path / "count"
    dry = tmp_path / "dry"
    shutil.copytree(base, dry)
    assert _write_in_child(dry, files2, 0, count) == 0
    total = int(count.read_text())
    assert set(_parameters(dry).values()) == {NEW}
    seen = {"old": 0, "new": 0, "refused": 0}
    for n in range(1, total + 1):   # every file operation of the write phase, in turn
        folder = tmp_path / f"crash{n}"
        shutil.copytree(base, folder)
        assert _write_in_child(folder, files2, n, count) == 97
        orders = set(_parameters(folder).values())
        try:
            system = sleigh.load("a", path=folder, **VALUES)
            modules = [system.functions, system.casadi,
                       system.entry.module("dimensional", "claims_numpy"),
                       system.entry.module("dimensional", "claims_casadi")]
        except SleighError as exc:
            message = str(exc)
            assert "\n" not in message and "different generate runs" in message, message
            assert f"--out {folder}` again" in message, message
            assert len(orders) > 1, f"crash at {n}: a consistent law refused: {message}"
            seen["refused"] += 1
        else:
            assert len(orders) == 1, f"crash at {n}: a mixed law loads: {orders}"
            assert {tuple(m.PARAMETERS) for m in modules} == orders
            seen["old" if orders == {OLD} else "new"] += 1
        # the next run removes what the killed one left and writes the new law whole
        assert _write_in_child(folder, files2, 0, count) == 0
        assert set(_parameters(folder).values()) == {NEW}
        assert sleigh.load("a", path=folder, **VALUES).parameters == NEW
        assert not _temporaries(folder)
        shutil.rmtree(folder)
    assert seen["old"] and seen["new"] and seen["refused"], seen
    assert total >= 20  # the points crashed: staging, moving in, registry and manifest


def test_a_law_whose_modules_lack_or_differ_in_inputs_sha256_is_refused(versions, tmp_path):
    base, *_ = versions
    folder = tmp_path / "G"
    shutil.copytree(base, folder)
    casadi = folder / "a/dimensional_casadi.py"
    text = casadi.read_text()
    casadi.write_text(re.sub(r"^INPUTS_SHA256 = '[0-9a-f]{64}'$", "INPUTS_SHA256 = '" + "0" * 64
                             + "'", text, flags=re.MULTILINE))
    with pytest.raises(SleighError, match=r"^law a in .*: its generated modules come from "
                       r"different generate runs \(dimensional_casadi.py differs from "
                       r"registry.py.*\); run `sleigh generate a.toml --out .*` again$"):
        sleigh.load("a", path=folder, **VALUES)
    casadi.write_text(re.sub(r"^INPUTS_SHA256 = .*\n", "", text, flags=re.MULTILINE))
    with pytest.raises(SleighError, match=r"dimensional_casadi.py carries no INPUTS_SHA256 "
                       r"\(written by an older sleigh generate\); run `sleigh generate"):
        sleigh.load("a", path=folder, **VALUES)


# ------------------------------------------------------------------ disk full
def _full_after(monkeypatch, calls: int) -> None:
    """os.write fails with ENOSPC after ``calls`` writes (half of that one written)."""
    real = os.write
    done = [0]

    def write(fd, data):
        done[0] += 1
        if done[0] > calls:
            real(fd, bytes(data[: len(data) // 2]))
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)
    monkeypatch.setattr(os, "write", write)


@pytest.mark.parametrize("calls", [0, 3])
def test_a_full_disk_leaves_the_folder_as_it_was(versions, tmp_path, monkeypatch, calls):
    from derive.codegen.folder import WriteError

    base, files2, *_ = versions
    folder = tmp_path / "G"
    shutil.copytree(base, folder)
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    _full_after(monkeypatch, calls)
    with pytest.raises(WriteError) as caught:
        pipeline.write_files(folder, files2, prune=True)
    message = str(caught.value)
    assert "\n" not in message and "No space left on device" in message
    assert f"{folder}/" in message and "nothing in the folder was changed" in message
    monkeypatch.undo()
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before
    assert not _temporaries(folder)
    assert sleigh.load("a", path=folder, **VALUES).parameters == OLD


def test_generate_on_a_full_disk_says_so_in_one_line(versions, tmp_path, monkeypatch, capsys):
    base, _files2, law2, model2 = versions
    folder = tmp_path / "G"
    shutil.copytree(base, folder)
    monkeypatch.setattr(pipeline, "derive", lambda law: model2)  # derived once, in versions
    _full_after(monkeypatch, 2)
    rc, out, err = run(["generate", str(law2.path), "--out", str(folder)], capsys)
    monkeypatch.undo()
    assert rc == 2 and "Traceback" not in err
    assert err.count("\n") == 1 and err.startswith(f"sleigh: error: {folder}/")
    assert "cannot write (No space left on device)" in err
    assert not _temporaries(folder)
    assert sleigh.load("a", path=folder, **VALUES).parameters == OLD


def test_a_leftover_temporary_folder_is_removed_by_the_next_run(versions, tmp_path):
    base, files2, *_ = versions
    folder = tmp_path / "G"
    shutil.copytree(base, folder)
    (folder / ".tmp-killed" / "a").mkdir(parents=True)
    (folder / ".tmp-killed" / "a" / "dimensional_numpy.py").write_text("half")
    (folder / "a" / ".tmp-x1y2.py").write_text("half")  # an older writer's
    pipeline.write_files(folder, files2, prune=True)
    assert not _temporaries(folder)


# ------------------------------------------------------------------ modes
@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_generated_files_get_the_umask_modes(versions, tmp_path, mask):
    base, files2, *_ = versions
    folder = tmp_path / "G"
    shutil.copytree(base, folder)
    old = os.umask(mask)
    try:
        pipeline.write_files(folder, files2, prune=True)
    finally:
        os.umask(old)
    for rel in ("a/dimensional_numpy.py", "a/REPORT.md", "registry.py", "MANIFEST.json"):
        assert (folder / rel).stat().st_mode & 0o777 == 0o666 & ~mask, rel
