"""The C toolchain and the cache of compiled libraries of the compiled period map: which
compiler (``$CC``, default gcc), whether the backend is available, and where libraries live
(``$SLEIGH_CACHE_DIR``, else ``$XDG_CACHE_HOME/sleigh``, else ``~/.cache/sleigh``), named by
the sha256 of their source, the compiler, its flags and the CPU."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from sleigh.core.errors import SleighError

CFLAGS = ("-O3", "-march=native", "-fno-math-errno", "-fPIC", "-shared", "-std=gnu11")


def compiler() -> str:
    return os.environ.get("CC", "gcc")


def unavailable_reason() -> str | None:
    """None when the compiled backend can be used, else why not (one line)."""
    if os.environ.get("SLEIGH_NO_COMPILE"):
        return "SLEIGH_NO_COMPILE is set"
    if shutil.which(compiler()) is None:
        return f"no C compiler ({compiler()!r} not found; set CC)"
    try:
        import casadi  # noqa: F401
    except ImportError:
        return "casadi is not installed"
    return None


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


def build(source: str, *, lib: Path | None = None, name: str = "sleigh_period_map") -> Path:
    """Compile ``source`` into ``lib`` (default: named by the hash of the source and the
    toolchain) unless that file exists; returns the library's path. The library is written
    under a temporary name and renamed, so concurrent builds do not see half a file."""
    lib = library_path(source, name) if lib is None else lib
    if lib.is_file():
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
        os.replace(out, lib)
    return lib
