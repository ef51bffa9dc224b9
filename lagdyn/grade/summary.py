"""What the class got wrong: summary.md and summary.html of a graded batch, for the instructor.

The score distribution per part, how many submissions got each diagnosis (and in which parts),
and the submissions that failed to run (a structural or contract code: they raised, timed out,
ran out of memory, crashed, returned no numbers, or could not be read). Plots are PNGs inline
(base64), so each file stands alone. Written in the assignment's language, atomically.
"""
from __future__ import annotations

import base64
import html
import io
import statistics
from collections import Counter, defaultdict
from pathlib import Path

from ..files import write_atomic
from . import codes, messages
from .assignment import Assignment
from .messages import number, text
from .results import md

SUMMARY_MD, SUMMARY_HTML = "summary.md", "summary.html"      # in the batch's --out

MESSAGE_CHARS = 160


def class_figures(a: Assignment, data_of: dict) -> dict:
    """The numbers of the summary: per part the scores, per code the submissions and parts,
    the submissions that failed to run."""
    scores = {p.key: [] for p in a.parts}
    totals, by_code, parts_of_code, failed = [], Counter(), defaultdict(Counter), []
    for name in sorted(data_of):
        data = data_of[name]
        extra = data.get("extra_data", {})
        for key, p in extra.get("parts", {}).items():
            if key in scores:
                scores[key].append(float(p.get("score", 0)))
        totals.append(float(data.get("score", 0)))
        diagnoses = extra.get("diagnoses", [])
        for code in {d["code"] for d in diagnoses}:
            by_code[code] += 1
        for d in diagnoses:
            parts_of_code[d["code"]][d["part"]] += 1
        bad = [d for d in diagnoses if d["code"] in codes.FAILED_TO_RUN]
        if bad:
            failed.append({"name": name, "submission": Path(extra.get("submission", name)).name,
                           "score": float(data.get("score", 0)),
                           "codes": sorted({d["code"] for d in bad}),
                           "message": bad[0]["message"][:MESSAGE_CHARS]})
    return {"scores": scores, "totals": totals, "by_code": by_code,
            "parts_of_code": parts_of_code, "failed": failed}


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    return base64.b64encode(buf.getvalue()).decode("ascii")


def score_plot(a: Assignment, scores: dict) -> str:
    """One histogram per part: how many submissions got how many points."""
    from matplotlib.figure import Figure
    n = len(a.parts)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(3.2 * cols, 2.4 * rows))
    for k, p in enumerate(a.parts):
        ax = fig.add_subplot(rows, cols, k + 1)
        values = scores[p.key]
        ax.hist(values, bins=min(10, max(1, len(values))), range=(0, max(p.weight, 1e-9)),
                color="#4472c4", edgecolor="white")
        ax.set_title(messages.part_name(p.key, p.name), fontsize=9)
        ax.set_xlabel(text("summary.axis_points"), fontsize=8)
        ax.set_ylabel(text("summary.axis_submissions"), fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle(text("summary.plot_scores"), fontsize=10)
    fig.tight_layout()
    return _png(fig)


def code_plot(by_code: Counter) -> str:
    from matplotlib.figure import Figure
    items = sorted(by_code.items(), key=lambda kv: (-kv[1], kv[0]))
    fig = Figure(figsize=(6.4, 0.35 * len(items) + 1.0))
    ax = fig.add_subplot(1, 1, 1)
    ax.barh([c for c, _ in items][::-1], [v for _, v in items][::-1], color="#c0504d")
    ax.set_xlabel(text("summary.axis_submissions"), fontsize=8)
    ax.set_title(text("summary.plot_codes"), fontsize=10)
    ax.tick_params(labelsize=8)
    fig.tight_layout()
    return _png(fig)


def _median(values):
    return statistics.median(values) if values else 0.0


def _mean(values):
    return statistics.fmean(values) if values else 0.0


def summary_sections(a: Assignment, rows: dict, data_of: dict, robot: str) -> list[tuple]:
    """The summary as (kind, content) blocks, rendered to Markdown and HTML alike:
    ("h1"|"h2"|"p", text), ("table", (header, rows)), ("img", base64 PNG)."""
    fig = class_figures(a, data_of)
    total = a.total
    out = [("h1", text("summary.title", title=a.title if a.title != Assignment.title
                       else text("feedback.default_title"))),
           ("p", text("summary.overview", count=len(rows), robot=robot, mean=number(_mean(fig["totals"])),
                      max_score=f"{total:g}", median=number(_median(fig["totals"])),
                      full=sum(1 for t in fig["totals"] if t >= total - 1e-9)))]
    out.append(("h2", text("summary.parts_heading")))
    table = []
    for p in a.parts:
        v = fig["scores"][p.key]
        table.append([messages.part_name(p.key, p.name), f"{number(_mean(v))} / {p.weight:g}",
                      number(_median(v)), str(sum(1 for x in v if x >= p.weight - 1e-9)),
                      str(sum(1 for x in v if x <= 1e-9))])
    out.append(("table", (_header("summary.part_table_header"), table)))
    if data_of:
        out.append(("img", score_plot(a, fig["scores"])))
    out.append(("h2", text("summary.codes_heading")))
    if fig["by_code"]:
        out.append(("p", text("summary.codes_intro")))
        table = []
        for code, count in sorted(fig["by_code"].items(), key=lambda kv: (-kv[1], kv[0])):
            parts = ", ".join(f"{messages.part_name(k, _name(a, k))} {n}"
                              for k, n in fig["parts_of_code"][code].most_common())
            table.append([code, codes.step(code), str(count), parts, codes.title(code)])
        out.append(("table", (_header("summary.code_table_header"), table)))
        out.append(("img", code_plot(fig["by_code"])))
    else:
        out.append(("p", text("summary.no_codes")))
    out.append(("h2", text("summary.failed_heading")))
    if fig["failed"]:
        out.append(("p", text("summary.failed_intro")))
        out.append(("table", (_header("summary.failed_table_header"),
                              [[f["submission"], number(f["score"]), ", ".join(f["codes"]), f["message"]]
                               for f in fig["failed"]])))
    else:
        out.append(("p", text("summary.no_failed")))
    errors = [r for r in rows.values() if str(r.get("status", "")).startswith("error")]
    if errors:
        out.append(("p", text("summary.grader_errors", count=len(errors))))
    return out


def _name(a: Assignment, key: str) -> str:
    return next((p.name for p in a.parts if p.key == key), key)


def _header(key: str) -> list[str]:
    return [c.strip() for c in text(key).strip("|").split("|")]


def to_markdown(sections) -> str:
    out = []
    for kind, content in sections:
        if kind == "h1":
            out += [f"# {md(content)}", ""]
        elif kind == "h2":
            out += [f"## {md(content)}", ""]
        elif kind == "p":
            out += [md(content), ""]
        elif kind == "table":
            header, rows = content
            out.append("| " + " | ".join(md(h) for h in header) + " |")
            out.append("|" + "---|" * len(header))
            out += ["| " + " | ".join(md(c) for c in row) + " |" for row in rows]
            out.append("")
        elif kind == "img":
            out += [f"![](data:image/png;base64,{content})", ""]
    return "\n".join(out)


def to_html(sections, language: str) -> str:
    e = html.escape
    body = []
    for kind, content in sections:
        if kind in ("h1", "h2", "p"):
            body.append(f"<{kind}>{e(content)}</{kind}>")
        elif kind == "table":
            header, rows = content
            body.append("<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in header) +
                        "</tr></thead><tbody>" +
                        "".join("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in rows) +
                        "</tbody></table>")
        elif kind == "img":
            body.append(f'<p><img alt="" src="data:image/png;base64,{content}"></p>')
    title = next((c for k, c in sections if k == "h1"), "")
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
             "padding:.3em .6em;text-align:left;vertical-align:top}img{max-width:100%}")
    return (f'<!DOCTYPE html>\n<html lang="{e(language)}"><head><meta charset="utf-8">'
            f"<title>{e(title)}</title><style>{style}</style></head><body>\n" +
            "\n".join(body) + "\n</body></html>\n")


def write_summary(out: Path, rows: dict, data_of: dict, a: Assignment, robot: str) -> list[Path]:
    """summary.md and summary.html in `out`, in the assignment's language."""
    with messages.speaking(a.language):
        sections = summary_sections(a, rows, data_of, robot)
        md_text, html_text = to_markdown(sections), to_html(sections, a.language)
    paths = [write_atomic(out / SUMMARY_MD, md_text), write_atomic(out / SUMMARY_HTML, html_text)]
    return paths
