"""``sleigh reproduce`` on a few cheap items under --quick: the page links every figure it
names, every number has a status, results.json parses, the cache skips unchanged items and
redoes a changed one, a failing item is reported failed with exit status 1, a bad label is
one line with exit status 2; and, where Chromium is installed, a headless browser loads the
page and finds every image and formula rendered."""

from __future__ import annotations

import dataclasses
import html.parser
import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from sleigh.paper import catalogue
from sleigh.paper.catalogue import number, parse_errata
from tests.runner import run

CHEAP = "fig20,spectrum,errata"
STATUSES = {"agrees", "differs", "none", "failed"}


class _Images(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.src = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs).get("src", ""))


def _images(page: str) -> list[str]:
    p = _Images()
    p.feed(page)
    return p.src


def _results(out: Path) -> dict:
    return json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """One quick run of the cheap items, shared by the tests that only read it."""
    import sleigh

    out = tmp_path_factory.mktemp("paper")
    rep = sleigh.reproduce(out, quick=True, only=CHEAP.split(","), progress=None)
    return out, rep


def test_subset_writes_page_markdown_and_json(report):
    out, rep = report
    assert rep.failed == []
    assert rep.math_unrendered == []
    data = _results(out)
    assert [r["label"] for r in data["items"]] == CHEAP.split(",")
    page = (out / "index.html").read_text()
    md = (out / "REPORT.md").read_text()
    named = [f["file"] for r in data["items"] for f in r["figures"]]
    assert "fig20.png" in named
    for name in named:  # every figure named is on disk and linked from both reports
        assert (out / name).is_file() and (out / name).stat().st_size > 1000
        assert f"src='{name}'" in page
        assert f"]({name})" in md
    files = [s for s in _images(page) if not s.startswith("data:")]
    assert files and all((out / s).is_file() for s in files)
    assert all(s.startswith("data:image/svg+xml;base64,") for s in _images(page)
               if s not in files)  # the rest are the formulas, embedded
    assert "http://" not in page.replace("http://www.w3.org", "")  # nothing from the network
    assert "$$" in md


def test_every_number_has_a_status_and_an_uncertainty(report):
    out, _ = report
    numbers = [n for r in _results(out)["items"] for n in r["numbers"]]
    assert len(numbers) >= 6
    for n in numbers:
        assert n["status"] in {"agrees", "differs", "none"}
        assert "uncertainty" in n and "paper_text" in n
    spectrum = next(r for r in _results(out)["items"] if r["label"] == "spectrum")
    lam = {n["tex"]: n for n in spectrum["numbers"]}
    # the paper's lambda1 ~ 0.11 and lambda3 ~ -0.26 with their measured standard errors
    assert lam[r"\lambda_1"]["paper"] == 0.11 and lam[r"\lambda_1"]["uncertainty"] > 0
    assert lam[r"\lambda_3"]["paper"] == -0.26


def test_errata_list_every_refuted_claim_with_its_forms(report):
    out, _ = report
    errata = next(r for r in _results(out)["items"] if r["label"] == "errata")
    ids = {e["id"] for e in errata["errata"]}
    assert {"eq0044-v1", "eq2312-F-", "sec3.1-Phi", "sec4-delta-sign"} <= ids
    v1 = next(e for e in errata["errata"] if e["id"] == "eq0044-v1")
    assert [m["label"] for m in v1["math"]] == ["Derived", "Printed"]
    assert "numeric check" in v1["check"] and v1["consequence"] != "not assessed"


def test_second_run_is_cached_and_a_changed_setting_redoes_one(tmp_path, capsys):
    args = ["reproduce", "--quick", "--only", "spectrum,averages", "--out", str(tmp_path)]
    rc, _out, err = run(args, capsys)
    assert rc == 0, err
    assert "spectrum: agrees" in err
    rc, out, err = run(args, capsys)
    assert rc == 0
    assert [r["cached"] for r in _results(tmp_path)["items"]] == [True, True]
    assert "spectrum: cached" in err and "2 cached" in out
    rc, _out, err = run(args + ["--set", "spectrum.periods=1500"], capsys)
    assert rc == 0
    cached = {r["label"]: r["cached"] for r in _results(tmp_path)["items"]}
    assert cached == {"spectrum": False, "averages": True}
    assert _results(tmp_path)["items"][0]["settings"]["periods"] == 1500


def _boom(settings, out):
    raise RuntimeError("injected failure")


def test_a_failing_item_is_marked_failed_and_the_others_still_appear(tmp_path, capsys,
                                                                     monkeypatch):
    item = catalogue.BY_LABEL["averages"]
    monkeypatch.setitem(catalogue.BY_LABEL, "averages", dataclasses.replace(item, compute=_boom))
    rc, _out, err = run(["reproduce", "--quick", "--only", "averages,spectrum", "--out",
                         str(tmp_path)], capsys)
    assert rc == 1
    assert "averages: failed" in err and "injected failure" in err
    items = {r["label"]: r for r in _results(tmp_path)["items"]}
    assert items["averages"]["status"] == "failed"
    assert "RuntimeError: injected failure" in items["averages"]["error"]
    assert items["spectrum"]["status"] == "agrees"
    assert "injected failure" in (tmp_path / "index.html").read_text()
    assert "**failed**" in (tmp_path / "REPORT.md").read_text()
    # a failure is not cached: the next run tries again
    monkeypatch.setitem(catalogue.BY_LABEL, "averages", item)
    rc, _out, err = run(["reproduce", "--quick", "--only", "averages,spectrum", "--out",
                         str(tmp_path)], capsys)
    assert rc == 0 and "averages: agrees" in err and "spectrum: cached" in err


@pytest.mark.parametrize("args, words", [
    (["--only", "fig20,nosuch"], ["--only", "nosuch", "expected some of"]),
    (["--set", "fig20.nosuch=3", "--only", "fig20"], ["--set", "nosuch", "fig20"]),
    (["--set", "fig20", "--only", "fig20"], ["--set", "LABEL.NAME=VALUE"]),
    (["--jobs", "0"], ["--jobs"]),
])
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, args, words):
    out = tmp_path / "paper"
    rc, _out, err = run(["reproduce", "--quick", "--out", str(out), *args], capsys)
    assert rc == 2
    assert len(err.strip().splitlines()) <= 3  # argparse adds its usage line for --jobs
    for w in words:
        assert w in err
    assert not (out / "index.html").exists()


def test_chart_item_runs_the_chart(tmp_path, capsys):
    """The chart item under --quick: sleigh.chart on the paper's plane, its picture, and
    numbers that each carry a status (the accelerating share is an independent check of
    eq33 (4.4) on the computed regimes)."""
    rc, _out, err = run(["reproduce", "--quick", "--only", "chart", "--out", str(tmp_path)],
                        capsys)
    assert rc == 0, err
    item = _results(tmp_path)["items"][0]
    assert item["figures"][0]["file"] == "chart.png" and (tmp_path / "chart.png").is_file()
    assert item["outside"] is True
    statuses = {n["name"]: n["status"] for n in item["numbers"]}
    assert len(statuses) == 3 and all(v in ("agrees", "differs", "none")
                                      for v in statuses.values())
    assert any("panel (c)" in note for note in item["notes"])


def test_number_statuses():
    assert number("x", "x", 0.112, 0.003, paper=0.11, tol=0.005 + 0.009)["status"] == "agrees"
    assert number("x", "x", 0.2, 0.003, paper=0.11, tol=0.014)["status"] == "differs"
    assert number("x", "x", 0.2, 0.003)["status"] == "none"
    assert number("x", "x", float("nan"), None, paper=0.0, tol=1)["status"] == "differs"


def test_parse_errata_reads_forms_and_check():
    text = ("| `a` | eqA (1.1) | equation | **refuted** | refuted | r |\n"
            "| `b` | eqB (1.2) | equation | **proved** | proved | r |\n\n"
            "## Refuted on purpose\n\nStatements:\n\n- `c` (section 2): not a density\n\n"
            "## Where the printed paper and the derivation disagree\n\nEach claim...\n\n"
            "### `a` (eqA (1.1))\n\nmisprint: a factor\n\nDerived:\n\n```math\nx = 1\n```\n\n"
            "Printed:\n\n```math\nx = 2\n```\n\n\nat x=1: derived = 1, printed = 2\n\n"
            "## Derivation\n")
    errata, on_purpose, statuses = parse_errata(text)
    assert statuses == {"a": "refuted", "b": "proved"}
    assert on_purpose == [{"id": "c", "paper": "section 2", "note": "not a density"}]
    assert errata == [{"id": "a", "paper": "eqA (1.1)", "note": "misprint: a factor",
                       "math": [{"label": "Derived", "tex": "x = 1"},
                                {"label": "Printed", "tex": "x = 2"}],
                       "check": "at x=1: derived = 1, printed = 2"}]


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not found; install it to run "
                    "this test: apt-get install chromium (Debian/Ubuntu)")
def test_headless_chromium_loads_every_image_and_formula(report, tmp_path):
    out, _ = report
    url = (out / "index.html").resolve().as_uri()
    flags = ["--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run([CHROMIUM, *flags, "--virtual-time-budget=10000", "--dump-dom", url],
                         capture_output=True, text=True, timeout=120).stdout
    body = re.search(r"<body([^>]*)>", dom)
    assert body, dom[:500]
    attrs = dict(re.findall(r'([\w-]+)="([^"]*)"', body.group(1)))
    n_img = len(_images((out / "index.html").read_text()))
    assert attrs.get("data-ready") == "ok", attrs
    assert attrs["data-broken"] == ""
    assert int(attrs["data-images"]) == n_img > 10
    assert int(attrs["data-math"]) > 10 and attrs["data-math-broken"] == "0"
    shot = tmp_path / "shot.png"
    subprocess.run([CHROMIUM, *flags, "--window-size=1280,1600", f"--screenshot={shot}", url],
                   capture_output=True, timeout=120)
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20000
