"""report.md: the report as Markdown text (the pictures are in report.html). Every piece of text
from the model or an engine is escaped, so that a Markdown renderer shows `<visual>` as written
instead of taking it for an HTML tag."""
from __future__ import annotations

from . import tables

# characters a Markdown renderer would read as HTML or as table syntax
_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", "|": "\\|", "\n": " "}


def text(s) -> str:
    """s as literal Markdown text: HTML-like markup shown, not interpreted."""
    return "".join(_ESCAPES.get(c, c) for c in str(s))


def table(header, rows) -> str:
    lines = ["| " + " | ".join(text(h) for h in header) + " |",
             "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(text(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def render(data: dict) -> str:
    out = [f"# lagdyn report: {text(data['robot'])} — {tables.verdict(data['pass'])}", ""]
    out += [f"- **{k}**: {text(v)}" for k, v in tables.summary(data)]
    out.append("")
    if data["failures"]:
        out += ["## Why it fails", ""] + [f"- {text(f)}" for f in data["failures"]] + [""]
    if data["model"]["warnings"]:
        out += ["## Warnings from reading the file", ""] + [f"- {text(w)}" for w in data["model"]["warnings"]] + [""]
    for section in tables.sections(data):
        header, rows = section.table
        out += [f"## {text(section.heading)}", ""]
        if section.text:
            out += [text(section.text), ""]
        out += [table(header, rows) if rows else "(none)", ""]
    out += ["## Pictures", "",
            "The heatmap of M's errors, the error distributions and the sweep of joint "
            f"'{text(data['sweep']['joint'])}' are in report.html beside this file.", ""]
    out += ["## Reproduce", "", "```bash", data["command"], "```", ""]
    header, rows = tables.versions(data)
    out += [table(header, rows), ""]
    return "\n".join(out)
