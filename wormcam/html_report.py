"""The main job's ``report.html``: one self-contained page (plots embedded as data URIs).

It renders the report that the stages filled in: the verdict first (the checks
that failed, or a green line), then design, settings, programs, link and dry
run as tables, then every PNG the stages wrote, with the figure's file name as
its caption.  No external assets, so the file can be mailed or archived alone.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from .design import SetDesign

#: report sections in reading order, with their headings; anything else follows under its own key
SECTIONS = (
    ("design", "Design"),
    ("wheel", "Worm-wheel"),
    ("settings", "Machine settings"),
    ("programs", "Programs"),
    ("link", "Controller link"),
    ("dry_run", "Dry run"),
    ("machine", "Machine definition"),
)
MAX_LIST_ROWS = 40

STYLE = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:75em;color:#222}
h1{margin-bottom:.2em} h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.4em 0;font-size:.9em}
td,th{border:1px solid #ddd;padding:.2em .5em;vertical-align:top;text-align:left}
th{background:#f4f4f4;font-weight:600}
.ok{background:#e6f4e6;border:1px solid #7a7;padding:.6em} .bad{background:#fbe9e9;border:1px solid #c66;padding:.6em}
figure{display:inline-block;margin:.6em;vertical-align:top} figcaption{font-size:.85em;color:#555}
img{max-width:36em;border:1px solid #ddd}
"""


def _cell(value) -> str:
    if isinstance(value, dict):
        return _table(value)
    if isinstance(value, list):
        if value and all(isinstance(v, dict) for v in value):
            return _list_table(value)
        shown = ", ".join(_scalar(v) for v in value[:MAX_LIST_ROWS])
        return shown + (f" … ({len(value)} items)" if len(value) > MAX_LIST_ROWS else "")
    return _scalar(value)


def _scalar(value) -> str:
    if isinstance(value, float):
        return html.escape("nan" if math.isnan(value) else f"{value:.6g}")
    return html.escape(str(value))


def _table(d: dict) -> str:
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{_cell(v)}</td></tr>" for k, v in d.items())
    return f"<table>{rows}</table>"


def _list_table(items: list[dict]) -> str:
    keys = list(dict.fromkeys(k for item in items for k in item))
    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in keys)
    body = "".join("<tr>" + "".join(f"<td>{_cell(item.get(k, ''))}</td>" for k in keys) + "</tr>"
                   for item in items[:MAX_LIST_ROWS])
    more = f"<p>… {len(items) - MAX_LIST_ROWS} more rows in report.json</p>" if len(items) > MAX_LIST_ROWS else ""
    return f"<table><tr>{head}</tr>{body}</table>{more}"


def _figures(out: Path) -> str:
    figs = []
    for png in sorted(out.rglob("*.png")):
        data = base64.b64encode(png.read_bytes()).decode("ascii")
        name = html.escape(str(png.relative_to(out)))
        figs.append(f'<figure><img alt="{name}" src="data:image/png;base64,{data}"><figcaption>{name}</figcaption></figure>')
    return "".join(figs)


def render_html(report: dict, out: Path) -> str:
    failed = report.get("checks_failed", [])
    verdict = (f'<div class="bad"><b>{len(failed)} check(s) failed:</b><ul>'
               + "".join(f"<li>{html.escape(str(c))}</li>" for c in failed) + "</ul></div>"
               if failed else '<div class="ok"><b>All checks passed.</b></div>')
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>wormcam: {html.escape(str(report.get('job')))}</title>",
             f"<style>{STYLE}</style></head><body>",
             f"<h1>wormcam report: {html.escape(str(report.get('job')))}</h1>",
             f"<p>Machine definition: <b>{html.escape(str((report.get('machine') or {}).get('name', '')))}</b> "
             "(ISO 841 frames; the programs were run on it by the machine simulator)</p>", verdict]
    known = {k for k, _ in SECTIONS}
    for key, title in SECTIONS + tuple((k, k) for k in report if k not in known):
        if key in ("job", "checks_failed", "outputs", "_shared") or key not in report:
            continue
        parts.append(f"<h2>{html.escape(title)}</h2>{_cell(report[key])}")
    figures = _figures(out)
    if figures:
        parts.append(f"<h2>Plots</h2>{figures}")
    parts.append(f"<h2>Files</h2><p>{_cell(report.get('outputs', []))}</p></body></html>")
    return "".join(parts)


def write_html(design: SetDesign, out: Path, report: dict) -> None:
    """Pipeline stage (last): write ``report.html`` from everything the stages reported."""
    report["outputs"].append("report.html")
    (out / "report.html").write_text(render_html(report, out))
