"""report.html: one self-contained page (inline CSS, PNGs as data URIs, no external resource),
readable offline."""
from __future__ import annotations

import base64
from html import escape

from . import tables

CSS = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.2em; margin-top: 1.8em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: .5em 0; font-size: 12.5px; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
td.PASS, span.PASS { color: #126b12; font-weight: 600; } td.FAIL, span.FAIL { color: #b00020; font-weight: 600; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #555; font-size: 12.5px; }
pre { background: #f6f6f6; padding: .6em; overflow-x: auto; }
ul.failures li { color: #b00020; }
"""


def table(header, rows, cls="") -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in header) if any(header) else ""
    body = []
    for row in rows:
        cells = []
        for c in row:
            c = str(c)
            mark = c.split(":")[0] if c.startswith(("PASS", "FAIL")) else ""
            cells.append(f'<td class="{mark}">{escape(c)}</td>' if mark else f"<td>{escape(c)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    thead = f"<thead><tr>{head}</tr></thead>" if head else ""
    return f'<table class="{cls}">{thead}<tbody>{"".join(body)}</tbody></table>'


def image(png: bytes, caption: str, name: str) -> str:
    uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    return (f'<figure id="{escape(name)}"><img alt="{escape(caption)}" src="{uri}">'
            f"<figcaption>{escape(caption)}</figcaption></figure>")


def render(data: dict, figures: dict[str, tuple[bytes, str]]) -> str:
    v = tables.verdict(data["pass"])
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>lagdyn report: {escape(data['robot'])} — {v}</title>",
           f"<style>{CSS}</style></head><body>",
           f'<h1>lagdyn report: {escape(data["robot"])} — <span class="{v}">{v}</span></h1>',
           table(["", ""], tables.summary(data), "summary")]
    if data["failures"]:
        out.append("<h2>Why it fails</h2><ul class=\"failures\">"
                   + "".join(f"<li>{escape(f)}</li>" for f in data["failures"]) + "</ul>")
    if data["model"]["warnings"]:
        out.append("<h2>Warnings from reading the file</h2><ul>"
                   + "".join(f"<li>{escape(w)}</li>" for w in data["model"]["warnings"]) + "</ul>")
    for section in tables.sections(data):
        header, rows = section.table
        out.append(f'<h2 id="{section.key}">{escape(section.heading)}</h2>')
        if section.text:
            out.append(f"<p>{escape(section.text)}</p>")
        out.append(table(header, rows, section.key) if rows else "<p>(none)</p>")
        if section.key == tables.FIGURES_AFTER and figures:
            out.append('<h2 id="pictures">Pictures</h2>')
            out += [image(png, caption, name) for name, (png, caption) in figures.items()]
    out.append(f"<h2>Reproduce</h2><pre>{escape(data['command'])}</pre>")
    out.append(table(*tables.versions(data)))
    out.append("</body></html>")
    return "\n".join(out)
