"""Conventions shared by the analysis commands of the CLI (docs/architecture.md, "Runtime conventions"):
``-p NAME=VALUE`` (repeatable), ``--form``, ``--path``, ``--allow-unphysical``,
``--y0 Z1,Z2``, ``--periods N``, ``--json``, ``--out FILE`` (CSV or NPZ), ``--plot FILE.png``,
and a progress bar on a terminal."""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from sleigh.core.errors import SleighError
from sleigh.core.plain import to_jsonable  # noqa: F401  (options.to_jsonable: API)
from sleigh.core.progress import Reporter


def add_system_args(p, *, default_law: str = "transverse", y0: bool = True,
                    periods: int | None = 100) -> None:
    """Arguments every analysis command takes."""
    p.add_argument("law", nargs="?", default=default_law, help=f"law name (default {default_law})")
    p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter value (repeatable)")
    p.add_argument("--form", choices=("dimensional", "dimensionless"))
    p.add_argument("--path", action="append", help="extra folder written by sleigh generate --out")
    p.add_argument("--allow-unphysical", action="store_true",
                   help="accept parameters outside the physical region")
    if y0:
        p.add_argument("--y0", help="initial state, comma-separated (e.g. 0,0.3)")
    if periods is not None:
        p.add_argument("--periods", type=number_option("--periods", positive=True, whole=True),
                       default=periods,
                       help=f"number of excitation periods (default {periods})")
    p.add_argument("--json", action="store_true", help="machine-readable result on stdout")
    p.add_argument("--out", metavar="FILE", help="write data to FILE.csv or FILE.npz (its "
                   "folder must exist and be writable; checked before the run)")
    p.add_argument("--plot", metavar="FILE", help="write a picture to FILE.png (checked "
                   "before the run)")


class OptionError(SleighError, argparse.ArgumentTypeError):
    """A bad option value: argparse prints it as ``argument --NAME: <message>``, one line."""


def number_option(name: str, *, positive: bool = False, whole: bool = False,
                  zero: bool = False, below: float | None = None, closed: bool = False,
                  most: int | None = None):
    """An argparse ``type`` for the option ``name``: a finite number (``whole``: a whole
    number; ``1e3`` counts, ``2.5`` does not), ``positive`` (with ``zero``: non-negative),
    less than ``below`` (``closed``: at most ``below``), a whole number at most ``most``.
    Bad text raises one line saying what is expected; the parser names the option. The
    returned function's ``constraint`` is that expectation, which the parser adds to the
    option's help."""
    kind = "whole number" if whole else "number"
    sign = ("non-negative " if zero else "positive ") if positive else ""
    lo = (0 if zero else 1) if (positive and whole) else None
    if whole and most is not None:
        expected = (f"a whole number from {lo} to {most}" if lo is not None
                    else f"a whole number at most {most}")
    elif below is not None:
        op = "<=" if closed else "<"
        expected = (f"a number in {'[' if zero else '('}0, {below:g}{']' if closed else ')'}"
                    if positive else f"a number {op} {below:g}")
    else:
        expected = f"a {sign or ('finite ' if not whole else '')}{kind}"

    def parse(text: str):
        try:
            v = float(text)
            if whole:
                if not (math.isfinite(v) and v.is_integer()):
                    raise ValueError
                v = int(v)
        except ValueError:
            raise OptionError(f"expected {expected}, got {text!r}") from None
        bad = not math.isfinite(v) or (positive and (v < 0 if zero else v <= 0))
        if below is not None:
            bad = bad or (v > below if closed else v >= below)
        if most is not None:
            bad = bad or v > most
        if bad:
            raise OptionError(f"expected {expected}, got {text!r}")
        return v

    parse.__name__ = name.lstrip("-").replace("-", "_")
    parse.constraint = expected
    return parse


def add_period_option(p) -> None:
    """``--period-length T``: the time unit (one period of the map, of the Lyapunov sums) of a
    law without an excitation period."""
    p.add_argument("--period-length", type=number_option("--period-length", positive=True),
                   help="time unit for a law without an excitation period")


def parse_params(items: list[str], option: str = "-p", hint: str = "") -> dict[str, float]:
    """``NAME=VALUE`` items of the option ``option`` as ``{name: float}``: finite numbers,
    each name once; ``hint`` (e.g. the names it takes) joins the message of a bad item."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise SleighError(f"{option} {item!r}: expected NAME=VALUE"
                              + (f" ({hint})" if hint else ""))
        try:
            v = float(value)
        except ValueError:
            raise SleighError(f"{option} {name}: expected a number, got {value!r}") from None
        if not math.isfinite(v):
            raise SleighError(f"{option} {name}: expected a finite number, got {value!r}")
        if name in out:
            raise SleighError(f"{option} {name}: given twice")
        out[name] = v
    return out


def parse_vector(text: str | None, n: int, option: str = "--y0") -> np.ndarray | None:
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise SleighError(f"{option} {text!r}: expected {n} comma-separated numbers") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise SleighError(f"{option} {text!r}: expected {n} comma-separated finite numbers")
    return np.array(vals)


def system_from_args(args):
    from sleigh.core.system import load

    return load(args.law, form=args.form, path=args.path,
                allow_unphysical=args.allow_unphysical, **parse_params(args.param))


def y0_from_args(args, system, default) -> np.ndarray:
    y0 = parse_vector(getattr(args, "y0", None), system.dimension)
    return np.asarray(default, dtype=float) if y0 is None else y0


def print_json(result: dict) -> None:
    print(json.dumps(to_jsonable(result), indent=2))


def check_writable(option: str, path: str | os.PathLike) -> Path:
    """Refuse, before anything is computed, an output file that cannot be written: its
    folder missing, not a folder or not writable (tried with a temporary file, removed at
    once), or the name itself a folder. ``~`` is the home folder. The path to write."""
    target = Path(path).expanduser()
    folder = target.parent
    if target.is_dir():
        raise SleighError(f"{option} {path}: is a folder; expected a file name")
    if not folder.exists():
        raise SleighError(f"{option} {path}: folder {folder} does not exist")
    if not folder.is_dir():
        raise SleighError(f"{option} {path}: {folder} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".tmp-probe-")
    except OSError as exc:
        raise SleighError(f"{option} {path}: cannot write into {folder} "
                          f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return target


def check_out_folder(option: str, path: str | os.PathLike) -> Path:
    """Refuse, before anything is derived, an output folder that is a file or cannot be
    created or written (its nearest existing parent is checked). ``~`` is the home folder.
    The folder to write."""
    target = Path(path).expanduser()
    if target.exists() and not target.is_dir():
        raise SleighError(f"{option} {path}: is a file; expected a folder")
    existing = target
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise SleighError(f"{option} {path}: {existing} is a file; expected a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=existing, prefix=".tmp-probe-")
    except OSError as exc:
        raise SleighError(f"{option} {path}: cannot write into {existing} "
                          f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return target


def check_out_path(path: str | None) -> None:
    """Refuse a bad ``--out`` before anything is computed."""
    if path is None:
        return
    if Path(path).suffix.lower() not in (".csv", ".npz"):
        raise SleighError(f"--out {path}: expected a file name ending in .csv or .npz")
    check_writable("--out", path)


def write_data(path: str, columns: dict[str, np.ndarray]) -> None:
    """Columns to CSV (1-D, same length) or NPZ (any shapes), atomically."""
    from sleigh.core import files

    check_out_path(path)
    target = Path(path).expanduser()
    suffix = target.suffix.lower()

    def write(tmp: Path) -> None:
        if suffix == ".npz":
            np.savez(tmp, **{k: np.asarray(v) for k, v in columns.items()})
        else:
            arrays = [np.asarray(v, dtype=float).reshape(-1) for v in columns.values()]
            n = {a.size for a in arrays}
            if len(n) != 1:
                raise SleighError(f"--out {path}: these columns differ in length; use .npz")
            np.savetxt(tmp, np.column_stack(arrays), delimiter=",",
                       header=",".join(columns), comments="")

    files.write_with(target, write, suffix=suffix)


def check_plot_path(path: str | None) -> None:
    """Refuse a bad ``--plot`` before anything is computed."""
    if path is None:
        return
    if Path(path).suffix.lower() != ".png":
        raise SleighError(f"--plot {path}: expected a file name ending in .png")
    check_writable("--plot", path)


#: the CLI's progress: sleigh.core.progress.Reporter (``Progress(total, label)``,
#: ``update(done)``, ``close()``): a tqdm bar on a terminal, a plain line every 10 s otherwise
Progress = Reporter
