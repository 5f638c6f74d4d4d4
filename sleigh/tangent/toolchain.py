"""The C toolchain and the cache of compiled libraries of the compiled period map: which
compiler (``$CC``, default gcc), whether the backend is available, and where libraries live
(``$SLEIGH_CACHE_DIR``, else ``$XDG_CACHE_HOME/sleigh``, else ``~/.cache/sleigh``), named by
the sha256 of their source, the compiler, its flags and the CPU. Each library's own sha256
is recorded beside it when it is built (``NAME.so.sha256``); a library is loaded only when
its bytes match that record, else it is rebuilt (a truncated or altered shared library can
kill the process that loads it: a bus error, an illegal instruction)."""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from sleigh.core.errors import SleighError

#: -O3 without the two global common-subexpression passes: the emitted C is one long basic
#: block whose common subexpressions CasADi has already shared, so GCSE and load-CSE after
#: reload find nothing left to do and took half of gcc's time (``-ftime-report``). Without
#: them a law compiled about twice as fast when its kernel was inlined twice (two groups of
#: lanes); with one group the builds take the same time either way. The run time and the
#: bits are the same (measured in docs/performance.md, "Compile flags").
CFLAGS = ("-O3", "-fno-gcse", "-fno-gcse-after-reload", "-march=native", "-fno-math-errno",
          "-fPIC", "-shared", "-std=gnu11")


def compiler() -> str:
    return os.environ.get("CC", "gcc")


def unavailable_reason() -> str | None:
    """None when the compiled backend can be used, else why not (one line)."""
    if os.environ.get("SLEIGH_NO_COMPILE"):
        return "SLEIGH_NO_COMPILE is set"
    if _which(compiler(), os.environ.get("PATH", "")) is None:
        return f"no C compiler ({compiler()!r} not found; set CC)"
    try:
        import casadi  # noqa: F401
    except ImportError:
        return "casadi is not installed"
    return None


@functools.lru_cache(maxsize=8)
def _which(name: str, path: str) -> str | None:
    """``shutil.which``, once per compiler and PATH (a Newton iteration builds a period map
    per step: looking the compiler up on disk each time cost more than its kernel)."""
    return shutil.which(name, path=path)


def cache_dir() -> Path:
    env = os.environ.get("SLEIGH_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sleigh"


def _cpu_tag() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features", "model name")):
                return line
    except OSError:
        pass
    import platform

    return platform.processor() or platform.machine()


def _toolchain() -> list[str]:
    """What a compiled library depends on besides its source: compiler, flags, CPU."""
    cmd = [compiler(), *CFLAGS]
    try:
        version = subprocess.run([compiler(), "--version"], capture_output=True, text=True,
                                 timeout=30).stdout.splitlines()[:1]
    except (OSError, subprocess.SubprocessError) as exc:
        raise SleighError(f"compiled backend: cannot run {compiler()}: {exc}") from None
    return [" ".join(cmd), *version, _cpu_tag()]


def library_path(key_text: str, name: str = "sleigh_period_map") -> Path:
    key = hashlib.sha256("\n".join([key_text, *_toolchain()]).encode()).hexdigest()[:24]
    return cache_dir() / f"{name}-{key}.so"


def _sidecar(lib: Path) -> Path:
    """Where the sha256 of ``lib`` is recorded when it is built."""
    return lib.with_name(lib.name + ".sha256")


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def verified(lib: Path) -> bool:
    """True when ``lib`` exists and its sha256 is the one recorded when it was built (a
    truncated, altered or empty library, or one without a record, is not loaded: loading
    it can crash the process with a bus error or an illegal instruction)."""
    try:
        recorded = _sidecar(lib).read_text().strip()
        return bool(recorded) and lib.is_file() and _sha256(lib) == recorded
    except OSError:
        return False


def ensure(lib: Path, source, *, name: str = "sleigh_period_map") -> Path:
    """``lib`` if it is :func:`verified`, else built from ``source()`` (a callable, so the
    C is only written when needed); a library that exists but fails its check is rebuilt
    with one line on stderr."""
    if verified(lib):
        return lib
    if lib.exists():
        import sys

        why = ("does not match its recorded sha256" if _sidecar(lib).is_file()
               else "has no recorded sha256")
        print(f"compiled backend: cached {lib.name} {why}; rebuilding", file=sys.stderr)
    return build(source(), lib=lib, name=name)


def build(source: str, *, lib: Path | None = None, name: str = "sleigh_period_map") -> Path:
    """Compile ``source`` into ``lib`` (default: named by the hash of the source and the
    toolchain) unless that file exists and is :func:`verified`; returns the library's path.
    The library is written under a temporary name and renamed, so concurrent builds do not
    see half a file; its sha256 is then recorded beside it (``NAME.so.sha256``, written the
    same way), so a library is believed only once it is whole."""
    lib = library_path(source, name) if lib is None else lib
    if verified(lib):
        return lib
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix=".build-") as tmp:
        src = Path(tmp) / f"{name}.c"
        src.write_text(source)
        out = Path(tmp) / lib.name
        r = subprocess.run([compiler(), *CFLAGS, "-o", str(out), str(src), "-lm"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            first = (r.stderr.strip().splitlines() or ["unknown error"])[0]
            raise SleighError(f"compiled backend: {compiler()} failed: {first}")
        digest = _sha256(out)
        os.replace(out, lib)
        side = Path(tmp) / (lib.name + ".sha256")
        side.write_text(digest + "\n")
        os.replace(side, _sidecar(lib))
    return lib
