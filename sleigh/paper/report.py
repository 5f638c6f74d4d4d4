"""The reproduction's report: ``index.html`` (self-contained: the PNGs next to it, every
formula pre-rendered to SVG by matplotlib's mathtext and embedded, no network),
``REPORT.md`` (GitHub-renderable, ``$$`` math blocks) and ``results.json`` (every number
with its uncertainty). See docs/reproduce.md."""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path

from sleigh.core.errors import SleighError

TITLE = ("The Chaplygin sleigh with parametric excitation: chaotic dynamics and nonholonomic "
         "acceleration — reproduced")
STATUS_TEXT = {"agrees": "agrees", "differs": "differs", "none": "paper gives none",
               "failed": "failed"}
REGION_TEX = r"(1 - \mu)(J - \delta^2) - \mu(\alpha - \delta)^2 > 0"


def _fmt(v, digits: int = 4) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        if v == 0:
            return "0"
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.{digits}e}"
        return f"{v:.{digits}g}" if abs(v) >= 1 else f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return str(v)


def measured_text(n: dict) -> str:
    """``measured ± uncertainty``, the uncertainty to two significant digits and the value
    to the same decimal place (at most 10 decimals; small numbers in exponent form)."""
    v, u = n.get("measured"), n.get("uncertainty")
    if v is None:
        return "—"
    if u is None:
        return _fmt(v, 5)
    if u == 0:
        return f"{_fmt(v, 6)} (exact)"
    if abs(u) < 1e-6 or abs(v) >= 1e5:
        return f"{v:.6g} ± {u:.2g}"
    decimals = min(10, max(0, 1 - math.floor(math.log10(abs(u)))))
    return f"{v:.{decimals}f} ± {u:.2g}"


def _how(n: dict) -> str:
    """A number's "how compared": its rule and its note, either of which may be empty."""
    return "; ".join(x for x in (n.get("rule", ""), n.get("note", "")) if x)


def _write(path: Path, text: str) -> None:
    from sleigh.core import files

    files.write_text(path, text)


# ------------------------------------------------------------------ results.json
def results_json(records, meta) -> str:
    return json.dumps({"meta": meta, "items": records}, indent=1, ensure_ascii=False)


# ------------------------------------------------------------------ Markdown
def _md_cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _md_tex(tex: str) -> str:
    """Inline math for a table cell: no bare ``|``, which would end the cell."""
    return "$" + tex.replace("|", r"\vert ") + "$"


def markdown(records, meta) -> str:
    out = [f"# {TITLE}", "",
           f"`{meta['command']}` — {meta['mode']} run, {meta['items']} items, "
           f"{meta['seconds']:.0f} s, sleigh {meta['sleigh_version']}.", "",
           "Parameters outside the physical region eqN (3.4),", "", "$$", REGION_TEX, "$$",
           "", "are drawn and marked *outside*.", "", "## Summary", "",
           "| item | what | status | time |", "|---|---|---|---|"]
    for r in records:
        flag = " (outside eqN)" if r.get("outside") else ""
        t = "cached" if r.get("cached") else f"{r.get('seconds', 0):.1f} s"
        out.append(f"| [{r['label']}](#{r['label'].lower()}) | {_md_cell(r['title'])} | "
                   f"**{STATUS_TEXT[r['status']]}**{flag} | {t} |")
    out += ["", "## Numbers", "",
            "| item | quantity | paper | measured ± uncertainty | status |",
            "|---|---|---|---|---|"]
    for r in records:
        for n in r.get("numbers", []):
            out.append(f"| {r['label']} | {_md_tex(n['tex'])}: {_md_cell(n['name'])} | "
                       f"{_md_cell(n['paper_text'])} | {measured_text(n)} | "
                       f"**{STATUS_TEXT[n['status']]}** |")
    for r in records:
        out += ["", f"## {r['label']}", "", f"**{r['title']}** — status: "
                f"**{STATUS_TEXT[r['status']]}**"
                + (" — *parameters outside the physical region eqN (3.4)*"
                   if r.get("outside") else ""), ""]
        if r.get("params"):
            out.append("Parameters: " + ", ".join(f"{k} = {v}" for k, v in r["params"].items())
                       + "  ")
        out += [f"Initial conditions: {r['initial']}  ", f"Redraw alone: `{r['command']}`", "",
                r["description"], ""]
        if r.get("error"):
            out += [f"**Failed:** `{r['error']}`", ""]
        for f in r.get("figures", []):
            out += [f"![{f['caption']}]({f['file']})", ""]
        if r.get("numbers"):
            out += ["| quantity | paper | measured | status | how compared |",
                    "|---|---|---|---|---|"]
            for n in r["numbers"]:
                rule = _how(n)
                out.append(f"| {_md_tex(n['tex'])} {_md_cell(n['name'])} | {_md_cell(n['paper_text'])}"
                           f" | {measured_text(n)} | {STATUS_TEXT[n['status']]} | "
                           f"{_md_cell(rule)} |")
            out.append("")
        for note in r.get("notes", []) or []:
            out += [f"- {note}"]
        for e in r.get("errata", []) or []:
            out += ["", f"### Erratum `{e['id']}` ({e['law']}: {e['paper']})", "", e["note"], ""]
            for m in e["math"]:
                if m["label"]:
                    out.append(f"{m['label']}:")
                out += ["", "$$", m["tex"], "$$", ""]
            out += [f"Check: {e['check']}", "", f"Consequence: {e['consequence']}", ""]
        if r.get("refuted_on_purpose"):
            out += ["", "Refuted on purpose (the paper's conditions are necessary; these "
                    "confirm it):", ""]
            out += [f"- `{x['id']}` ({x['law']}: {x['paper']}): {x['note']}"
                    for x in r["refuted_on_purpose"]]
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------ HTML
class _Math:
    """Formulas rendered once each to SVG, embedded as data: images."""

    def __init__(self):
        self.cache: dict = {}
        self.failed: list = []

    def __call__(self, tex: str, *, display: bool = False) -> str:
        from sleigh.plotting.mathsvg import math_svg

        key = (tex, display)
        if key not in self.cache:
            try:
                svg = math_svg(tex, fontsize=13 if display else 11)
                data = base64.b64encode(svg.encode()).decode()
                self.cache[key] = (f'<img class="math{" display" if display else ""}" '
                                   f'alt="{html.escape(tex)}" '
                                   f'src="data:image/svg+xml;base64,{data}">')
            except SleighError:
                self.failed.append(tex)
                self.cache[key] = f'<code class="math-fallback">{html.escape(tex)}</code>'
        out = self.cache[key]
        return f'<div class="display-math">{out}</div>' if display else out


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:2em auto;
max-width:1200px;padding:0 1em;color:#222;line-height:1.4}
h1{font-size:1.5em} h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0;font-size:.92em}
td,th{border:1px solid #ccc;padding:.25em .5em;vertical-align:middle;text-align:left}
th{background:#f3f3f3}
.st{font-weight:bold;padding:.1em .4em;border-radius:.3em;white-space:nowrap}
.agrees{background:#d9f2d9} .differs{background:#f9e0b0} .none{background:#e6e6f2}
.failed{background:#f5c2c2}
.outside{background:#fde2e2;color:#900;font-weight:bold;padding:.1em .4em;border-radius:.3em}
.figure img{max-width:100%;border:1px solid #ddd}
img.math{vertical-align:middle;max-width:none}
.display-math{overflow-x:auto;margin:.4em 0 .4em 1em}
code{background:#f6f6f6;padding:0 .2em} .error{color:#900}
.card{margin-bottom:2.5em} .meta{color:#555;font-size:.92em}
"""

_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var math = document.querySelectorAll('img.math');
  var mathBad = Array.prototype.filter.call(math, function (i) { return !(i.naturalWidth > 0); });
  var b = document.body;
  b.setAttribute('data-images', imgs.length);
  b.setAttribute('data-broken', broken.map(function (i) {
    return (i.getAttribute('src') || '').slice(0, 60); }).join(' '));
  b.setAttribute('data-math', math.length);
  b.setAttribute('data-math-broken', mathBad.length +
                 document.querySelectorAll('.math-fallback').length);
  b.setAttribute('data-ready', broken.length === 0 ? 'ok' : 'broken');
});
"""


def _badge(status: str) -> str:
    return f'<span class="st {status}">{STATUS_TEXT[status]}</span>'


def page(records, meta) -> tuple[str, list]:
    """The HTML page and the formulas mathtext could not render."""
    m = _Math()
    e = html.escape
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<title>{e(TITLE)}</title><style>{_CSS}</style><script>{_SCRIPT}</script>"
             f"</head><body data-ready='pending'>",
             f"<h1>{e(TITLE)}</h1>",
             f"<p class='meta'><code>{e(meta['command'])}</code> — {e(meta['mode'])} run, "
             f"{meta['items']} items, {meta['seconds']:.0f} s, sleigh "
             f"{e(meta['sleigh_version'])}. Parameters outside the physical region eqN (3.4) "
             f"{m(REGION_TEX)} are drawn and marked <span class='outside'>outside</span>.</p>",
             "<h2>Summary</h2><table><tr><th>item</th><th>what</th><th>status</th>"
             "<th>time</th></tr>"]
    for r in records:
        flag = " <span class='outside'>outside eqN</span>" if r.get("outside") else ""
        t = "cached" if r.get("cached") else f"{r.get('seconds', 0):.1f} s"
        parts.append(f"<tr><td><a href='#{e(r['label'])}'>{e(r['label'])}</a></td>"
                     f"<td>{e(r['title'])}</td><td>{_badge(r['status'])}{flag}</td>"
                     f"<td>{t}</td></tr>")
    parts.append("</table><h2>Numbers</h2><table><tr><th>item</th><th>quantity</th>"
                 "<th>paper</th><th>measured ± uncertainty</th><th>status</th></tr>")
    for r in records:
        for n in r.get("numbers", []):
            parts.append(f"<tr><td>{e(r['label'])}</td><td>{m(n['tex'])} {e(n['name'])}</td>"
                         f"<td>{e(n['paper_text'])}</td><td>{e(measured_text(n))}</td>"
                         f"<td>{_badge(n['status'])}</td></tr>")
    parts.append("</table>")
    for r in records:
        flag = (" <span class='outside'>parameters outside the physical region eqN (3.4)"
                "</span>" if r.get("outside") else "")
        parts.append(f"<div class='card' id='{e(r['label'])}'><h2>{e(r['label'])}: "
                     f"{e(r['title'])}</h2><p>{_badge(r['status'])}{flag}</p>")
        if r.get("params"):
            parts.append("<p class='meta'>Parameters: " + ", ".join(
                f"{e(str(k))} = {e(str(v))}" for k, v in r["params"].items()) + "<br>")
        else:
            parts.append("<p class='meta'>")
        parts.append(f"Initial conditions: {e(r['initial'])}<br>Redraw alone: "
                     f"<code>{e(r['command'])}</code></p><p>{e(r['description'])}</p>")
        if r.get("error"):
            parts.append(f"<p class='error'><b>Failed:</b> <code>{e(r['error'])}</code></p>")
        for f in r.get("figures", []):
            parts.append(f"<div class='figure'><img src='{e(f['file'])}' "
                         f"alt='{e(f['caption'])}'></div>")
        if r.get("numbers"):
            parts.append("<table><tr><th>quantity</th><th>paper</th><th>measured</th>"
                         "<th>status</th><th>how compared</th></tr>")
            for n in r["numbers"]:
                rule = _how(n)
                parts.append(f"<tr><td>{m(n['tex'])} {e(n['name'])}</td>"
                             f"<td>{e(n['paper_text'])}</td><td>{e(measured_text(n))}</td>"
                             f"<td>{_badge(n['status'])}</td><td>{e(rule)}</td></tr>")
            parts.append("</table>")
        if r.get("notes"):
            parts.append("<ul>" + "".join(f"<li>{e(x)}</li>" for x in r["notes"]) + "</ul>")
        for x in r.get("errata", []) or []:
            parts.append(f"<h3>Erratum <code>{e(x['id'])}</code> ({e(x['law'])}: "
                         f"{e(x['paper'])})</h3><p>{e(x['note'])}</p>")
            for blk in x["math"]:
                if blk["label"]:
                    parts.append(f"<p>{e(blk['label'])}:</p>")
                parts.append(m(blk["tex"], display=True))
            parts.append(f"<p><b>Check:</b> {e(x['check'])}</p>"
                         f"<p><b>Consequence:</b> {e(x['consequence'])}</p>")
        if r.get("refuted_on_purpose"):
            parts.append("<p>Refuted on purpose (the paper's conditions are necessary; these "
                         "confirm it):</p><ul>" + "".join(
                             f"<li><code>{e(x['id'])}</code> ({e(x['law'])}: {e(x['paper'])}): "
                             f"{e(x['note'])}</li>" for x in r["refuted_on_purpose"]) + "</ul>")
        parts.append("</div>")
    parts.append("</body></html>")
    return "\n".join(parts), m.failed


def write(out: Path, records, meta) -> list:
    """Write index.html, REPORT.md and results.json into ``out``; the formulas that could
    not be rendered (shown as code on the page)."""
    text, failed = page(records, meta)
    meta = dict(meta, math_unrendered=failed)
    _write(out / "results.json", results_json(records, meta))
    _write(out / "REPORT.md", markdown(records, meta))
    _write(out / "index.html", text)
    return failed
