"""The symbolic benchmark set: ``sleigh verify`` and ``sleigh invariants LAW --degree 1, 2``
on the laws of ``benchmarks/laws/`` (written for the benchmark, not shipped), and a few
rows on shipped laws. Every run is a separate process (``python -m sleigh.cli``), so each
derives from scratch with cold sympy caches; a row shows the median of its runs, its target
and a pass/fail mark. The load average (``os.getloadavg``) is printed with the table: the
figures are only comparable on a quiet machine.

Targets (per law of the set):

* ``sleigh verify LAW`` (4 claims, true and false) < 30 s, and every claim with the status
  its file expects (exit status 0);
* ``sleigh invariants LAW --degree 1`` < 60 s;
* ``sleigh invariants LAW --degree 2`` < 300 s, or a one-line "unknown within the budget".

A run is stopped after ``--cap`` seconds (default 300) and shown as "> S s (stopped)". When
``sleigh verify`` / ``sleigh invariants`` accept ``--timeout S`` (``--help`` says so), the
row passes the target to it; otherwise only the process cap applies.

    .venv/bin/python benchmarks/bench_invariants.py                 # the whole set, 3 runs
    .venv/bin/python benchmarks/bench_invariants.py --repeat 1 --only rotor_point
    .venv/bin/python benchmarks/bench_invariants.py --only 'degree 1' --cap 120
    .venv/bin/python benchmarks/bench_invariants.py --shipped        # the shipped-law rows too

The "cpu" column is the median CPU time (user + system) of the runs: on a loaded machine
it moves far less than the wall time the targets are stated in. The before/after figures
are in benchmarks/results_symbolic.md.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

LAWS_DIR = Path(__file__).resolve().parent / "laws"
DEFAULT_CAP_S = 300.0

#: the rows on shipped laws: (label, arguments, target s or None)
SHIPPED = [
    ("transverse: verify", ["verify", "transverse"], None),
    ("transverse: invariants --degree 3", ["invariants", "transverse", "--degree", "3"], 3.0),
    ("rotor: invariants --degree 1", ["invariants", "rotor", "--degree", "1"], None),
    ("three_points: invariants --degree 1", ["invariants", "three_points", "--degree", "1"], 60.0),
]


def bench_laws(only: str = "") -> list[Path]:
    """The law files of the benchmark set (``benchmarks/laws/*.toml``), sorted by name."""
    return sorted(p for p in LAWS_DIR.glob("*.toml") if only in p.stem or not only)


def selected(label: str, only: str) -> bool:
    """Whether a row's label holds one of the comma-separated parts of ``only``."""
    return not only or any(part in label for part in only.split(","))


def cli(args: list[str]) -> list[str]:
    return [sys.executable, "-m", "sleigh.cli", *args]


def has_flag(command: str, flag: str) -> bool:
    """Whether ``sleigh COMMAND --help`` lists ``flag``."""
    out = subprocess.run(cli([command, "--help"]), capture_output=True, text=True)
    return flag in out.stdout


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run_once(args: list[str], cap: float) -> dict:
    """One fresh process; its wall time, CPU time (user + system: less sensitive than the
    wall time to other work on the machine), exit status (None when stopped), last line."""
    t0, c0 = time.perf_counter(), _children_cpu()
    try:
        out = subprocess.run(cli(args), capture_output=True, text=True, timeout=cap)
    except subprocess.TimeoutExpired:
        return {"s": time.perf_counter() - t0, "cpu": _children_cpu() - c0, "rc": None,
                "last": ""}
    lines = [ln for ln in (out.stdout + out.stderr).splitlines() if ln.strip()]
    return {"s": time.perf_counter() - t0, "cpu": _children_cpu() - c0, "rc": out.returncode,
            "last": lines[-1].strip() if lines else ""}


def measure(args: list[str], repeat: int, cap: float) -> dict:
    """``repeat`` fresh runs (one only when the first was stopped at the cap)."""
    runs = []
    for _ in range(repeat):
        runs.append(run_once(args, cap))
        if runs[-1]["rc"] is None:
            break
    stopped = any(r["rc"] is None for r in runs)
    return {"args": args, "runs": runs, "stopped": stopped, "cap": cap,
            "median": None if stopped else statistics.median(r["s"] for r in runs),
            "cpu": None if stopped else statistics.median(r["cpu"] for r in runs),
            "rc": [r["rc"] for r in runs], "last": runs[-1]["last"]}


def judge(res: dict, target: float | None, *, unknown_ok: bool = False) -> str:
    """'pass', 'FAIL' or '-' (no target) for a measured row."""
    if target is None:
        return "-"
    if unknown_ok and "unknown within the budget" in res["last"]:
        return "pass"
    if res["stopped"] or any(rc != 0 for rc in res["rc"]):
        return "FAIL"
    return "pass" if res["median"] < target else "FAIL"


def seconds_text(res: dict) -> str:
    if res["stopped"]:
        return f"> {res['cap']:g} s (stopped)"
    bad = [rc for rc in res["rc"] if rc != 0]
    text = f"{res['median']:.1f}"
    return text + (f" (exit {bad[0]})" if bad else "")


def load_text() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def print_table(title: str, rows: list[dict], repeat: int) -> None:
    """rows: {label, res, target, mark}; the load average before and after."""
    print(f"{title} (median of {repeat} fresh process(es), seconds)")
    width = max([len(r["label"]) for r in rows] + [20])
    print(f"{'row':<{width}}  {'median':>22}  {'cpu':>6}  {'runs':<24}  {'target':>9}  mark")
    for r in rows:
        res = r["res"]
        runs = ", ".join(f"{x['s']:.1f}" for x in res["runs"])
        target = f"< {r['target']:g}" if r["target"] is not None else "-"
        cpu = "-" if res.get("cpu") is None else f"{res['cpu']:.1f}"
        print(f"{r['label']:<{width}}  {seconds_text(res):>22}  {cpu:>6}  {runs:<24}  {target:>9}  "
              f"{r['mark']}")
        if r.get("note"):
            print(f"{'':<{width}}  {r['note']}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="fresh processes per row (default 3)")
    ap.add_argument("--only", default="",
                    help="run only the rows whose label holds this (or one of these, comma-separated)")
    ap.add_argument("--quick", action="store_true", help="one run per row (--repeat 1)")
    ap.add_argument("--cap", type=float, default=DEFAULT_CAP_S,
                    help="stop a run after this many seconds (default 300)")
    ap.add_argument("--shipped", action="store_true", help="also the rows on shipped laws")
    ap.add_argument("--json", metavar="FILE", help="write the results to FILE")
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    verify_timeout = has_flag("verify", "--timeout")
    inv_timeout = has_flag("invariants", "--timeout")
    cases = []
    for path in bench_laws():
        name = path.stem
        vargs = ["verify", str(path)] + (["--timeout", "30"] if verify_timeout else [])
        cases.append((f"{name}: verify", vargs, 30.0, False))
        for degree, target in ((1, 60.0), (2, 300.0)):
            iargs = ["invariants", str(path), "--degree", str(degree)]
            if inv_timeout:
                iargs += ["--timeout", f"{target:g}"]
            cases.append((f"{name}: invariants --degree {degree}", iargs, target, degree == 2))
    if args.shipped:
        cases += [(label, a, target, False) for label, a, target in SHIPPED]
    start_load = load_text()
    rows = []
    for label, cargs, target, unknown_ok in cases:
        if not selected(label, args.only):
            continue
        print(f"[{label}] ...", file=sys.stderr, flush=True)
        res = measure(cargs, repeat, args.cap)
        row = {"label": label, "res": res, "target": target,
               "mark": judge(res, target, unknown_ok=unknown_ok)}
        if "unknown within the budget" in res["last"]:
            row["note"] = res["last"]
        rows.append(row)
    print(f"{start_load} at the start, {load_text()} at the end; "
          f"verify --timeout: {'yes' if verify_timeout else 'no'}, "
          f"invariants --timeout: {'yes' if inv_timeout else 'no'}")
    print_table("sleigh verify / invariants on benchmarks/laws", rows, repeat)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
