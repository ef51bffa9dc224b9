"""What a grade becomes: Gradescope's results.json, a Markdown feedback file for the student and
a terminal summary. Files are written whole or not at all (temporary file + os.replace).

Every sentence comes from the catalogue of the report's language (lagdyn/grade/messages).
Text that came from the submission (exception messages, what it printed) is already cut to
length and stripped of control characters by the sandbox; here it is escaped for Markdown and
never interpreted as rich markup.
"""
from __future__ import annotations

import json
import os
import re
from pathlib import Path

from rich.console import Console
from rich.table import Table
from rich.text import Text

from .. import __version__
from ..files import write_atomic
from . import messages
from .assignment import PARTS, Assignment
from .grader import PartResult, Report
from .messages import number, text

DEFAULT_TITLE = Assignment.title

# Gradescope's autograder format (https://gradescope-autograders.readthedocs.io), the part used here
RESULTS_SCHEMA = {
    "type": "object",
    "required": ["score", "execution_time", "output", "tests", "extra_data"],
    "properties": {
        "score": {"type": "number", "minimum": 0},
        "execution_time": {"type": "number", "minimum": 0},
        "output": {"type": "string"},
        "output_format": {"enum": ["text", "html", "simple_format", "md", "ansi"]},
        "visibility": {"enum": ["visible", "hidden", "after_due_date", "after_published"]},
        "stdout_visibility": {"enum": ["visible", "hidden", "after_due_date", "after_published"]},
        "tests": {"type": "array", "items": {
            "type": "object",
            "required": ["name", "score", "max_score", "status", "output", "visibility"],
            "properties": {
                "name": {"type": "string"}, "number": {"type": "string"},
                "score": {"type": "number", "minimum": 0},
                "max_score": {"type": "number", "minimum": 0},
                "status": {"enum": ["passed", "failed"]},
                "output": {"type": "string"},
                "visibility": {"enum": ["visible", "hidden", "after_due_date", "after_published"]},
            }}},
        "extra_data": {"type": "object", "required": ["diagnoses"], "properties": {
            "diagnoses": {"type": "array", "items": {
                "type": "object", "required": ["part", "code", "message"],
                "properties": {"part": {"type": "string"}, "code": {"type": "string"},
                               "message": {"type": "string"}}}}}},
    },
}


def display_name(name) -> str:
    """A file name as text that can be written anywhere: bytes that are not UTF-8 (a Linux
    file name can hold any) shown as backslash escapes, control characters as '?'."""
    raw = os.fsencode(str(name))
    s = raw.decode("utf-8", "backslashreplace")
    return "".join(c if c.isprintable() else "?" for c in s)


def part_title(p: PartResult) -> str:
    step = PARTS[p.key][3]
    return f"{messages.part_name(p.key, p.name)}: {text(f'part.{p.key}.what')} ({step})"


def _fmt(x) -> str:
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return f"{x:.6g}" if isinstance(x, float) else str(x)


def part_text(p: PartResult, show_expected: bool = True) -> str:
    lines = [text("feedback.samples_within", passed=p.passed, total=p.total, score=number(p.score),
                  weight=f"{p.weight:g}")]
    if p.function:
        lines[0] += text("feedback.graded_function", function=p.function)
    for d in p.diagnoses:
        step = f", {d.step}" if d.step else ""
        lines.append(f"[{d.code}{step}] {d.message}")
    w = p.worst
    if w:
        lines.append(text("feedback.worst_sample", sample=w["sample"],
                          inputs=", ".join(f"{k} = {_fmt(v)}" for k, v in w["inputs"].items())))
        if "problem" in w:
            lines.append(f"  {w['problem']}")
        else:
            if show_expected and "expected" in w:
                lines.append("  " + text("feedback.expected", value=_fmt(w["expected"])))
            lines.append("  " + text("feedback.got", value=_fmt(w["got"])))
            lines.append("  " + text("feedback.largest_difference", error=f"{w['max_error']:.3g}",
                                     at=w["at"]))
    return "\n".join(lines)


def general_lines(r: Report) -> list[str]:
    """What happened while loading and running the code, beyond the parts."""
    lines = []
    for e in r.load_errors:
        where = f" ({e['where']})" if e.get("where") else ""
        more = text("feedback.next_cells_ran") if e.get("cell") else ""
        lines.append(text("feedback.load_error", type=e["type"], message=e["message"], where=where,
                          more=more))
    for n in r.notes:
        lines.append(text("feedback.notebook", note=n))
    lines += r.messages
    if r.isolation.get("level") == "plain":
        lines.append(text("feedback.no_isolation"))
    return lines


def overall_text(r: Report) -> str:
    lines = [text("feedback.overall", title=report_title(r), score=number(r.score),
                  max_score=f"{r.max_score:g}", robot=r.robot,
                  seconds=f"{r.execution_time:.1f}")] + general_lines(r)
    if r.printed.strip():
        lines.append(text("feedback.printed") + "\n" + r.printed)
    return "\n".join(lines)


def report_title(r: Report) -> str:
    """The assignment's title, or the catalogue's when the assignment kept the default."""
    return text("feedback.default_title") if r.title == DEFAULT_TITLE else r.title


def _language(r: Report) -> str:
    return getattr(r, "language", None) or messages.DEFAULT


def gradescope(r: Report) -> dict:
    """results.json in Gradescope's format, in the report's language."""
    with messages.speaking(_language(r)):
        tests = [{"name": part_title(p), "number": str(k), "score": round(p.score, 6),
                  "max_score": p.weight, "status": "passed" if p.passed == p.total else "failed",
                  "output": part_text(p, r.show_expected), "visibility": r.visibility}
                 for k, p in enumerate(r.parts, start=1)]
        output = overall_text(r)
    extra = {"diagnoses": [{"part": d.part, "code": d.code, "message": d.message}
                           for d in r.diagnoses],
             "submission": display_name(r.submission), "entry": display_name(r.entry),
             "submission_sha256": r.sha256, "grading_key": r.grading_key, "robot": r.robot,
             "isolation": r.isolation, "lagdyn_version": __version__, "language": _language(r),
             "parts": {p.key: {"score": p.score, "max_score": p.weight, "passed": p.passed,
                               "samples": p.total, "function": p.function, "worst": p.worst,
                               "seconds": round(p.seconds, 3)} for p in r.parts}}
    if r.seed is not None:
        extra["seed"] = r.seed
    return {"score": round(r.score, 6), "execution_time": round(r.execution_time, 3),
            "output": output, "output_format": "text", "visibility": r.visibility,
            "stdout_visibility": "hidden", "tests": tests, "extra_data": extra}


# -- Markdown ---------------------------------------------------------------------------------
_MD_SPECIAL = re.compile(r"([\\`*_{}\[\]<>#|~])")


def md(s: str) -> str:
    """Text as literal Markdown: punctuation that could format or link is backslash-escaped."""
    return _MD_SPECIAL.sub(r"\\\1", s).replace("\n", "  \n")


def md_block(s: str) -> str:
    run = max((len(m) for m in re.findall(r"`+", s)), default=0)
    fence = "`" * max(3, run + 1)
    return f"{fence}text\n{s}\n{fence}"


def feedback_markdown(r: Report) -> str:
    with messages.speaking(_language(r)):
        return _feedback_markdown(r)


def _feedback_markdown(r: Report) -> str:
    out = [f"# {md(text('feedback.heading', title=report_title(r)))}", "",
           text("feedback.score_line", score=number(r.score), max_score=f"{r.max_score:g}",
                robot=r.robot, file=md(display_name(Path(r.submission).name)),
                seconds=f"{r.execution_time:.1f}"), "",
           text("feedback.table_header"), "|---|---:|---:|---|"]
    for p in r.parts:
        codes = ", ".join(f"`{d.code}`" for d in p.diagnoses) or text("feedback.correct")
        out.append(f"| {md(part_title(p))} | {number(p.score)} / {p.weight:g} | {p.passed}/{p.total} | {codes} |")
    out.append("")
    for p in r.parts:
        if not p.diagnoses:
            continue
        out += [f"## {md(part_title(p))}", ""]
        for d in p.diagnoses:
            step = md(text("feedback.course_step", step=d.step)) if d.step else ""
            out += [f"- **`{d.code}`**{step}: {md(d.message)}"]
        w = p.worst
        if w:
            rows = [text("feedback.sample", sample=w["sample"])] + \
                [f"{k} = {_fmt(v)}" for k, v in w["inputs"].items()]
            if "problem" in w:
                rows.append(w["problem"])
            else:
                if r.show_expected and "expected" in w:
                    rows.append(text("feedback.expected", value=_fmt(w["expected"])))
                rows += [text("feedback.got", value=_fmt(w["got"])),
                         text("feedback.largest_difference", error=f"{w['max_error']:.3g}", at=w["at"])]
            out += ["", text("feedback.worst_heading"), "", md_block("\n".join(rows))]
        out.append("")
    general = general_lines(r)
    if general:
        out += [f"## {text('feedback.while_running')}", ""] + [f"- {md(line)}" for line in general] + [""]
    if r.printed.strip():
        out += [f"## {text('feedback.printed_heading')}", "", md_block(r.printed), ""]
    return "\n".join(out)


# -- terminal ---------------------------------------------------------------------------------
def print_summary(r: Report, console: Console | None = None):
    with messages.speaking(_language(r)):
        _print_summary(r, console or Console())


def _print_summary(r: Report, console: Console):
    t = Table(title=Text(text("feedback.term_title", title=report_title(r),
                              file=display_name(Path(r.submission).name), robot=r.robot)),
              show_lines=False)
    t.add_column(text("feedback.term_part"))
    t.add_column(text("feedback.term_score"), justify="right")
    t.add_column(text("feedback.term_samples"), justify="right")
    t.add_column(text("feedback.term_diagnosis"))
    for p in r.parts:
        style = "green" if p.passed == p.total else ("yellow" if p.score > 0 else "red")
        diag = Text(", ".join(d.code for d in p.diagnoses) or text("feedback.correct"))
        t.add_row(Text(messages.part_name(p.key, p.name)),
                  Text(f"{number(p.score)} / {p.weight:g}", style=style), f"{p.passed}/{p.total}", diag)
    console.print(t)
    console.print(Text(text("feedback.term_total", score=number(r.score), max_score=f"{r.max_score:g}",
                            seconds=f"{r.execution_time:.1f}", level=r.isolation.get("level", "?")),
                       style="bold"))
    seen: dict[tuple, list] = {}                  # the same finding in several parts, once
    for p in r.parts:
        for d in p.diagnoses:
            seen.setdefault((d.code, d.message), []).append(messages.part_name(p.key, p.name))
    for (code, message), names in seen.items():
        console.print(Text(f"  {', '.join(names)} [{code}] ", style="bold"), Text(message))
    for m in general_lines(r):
        console.print(Text("  " + m, style="dim"))


# -- files ------------------------------------------------------------------------------------
def render(r: Report) -> tuple[dict, str]:
    """(results.json data, validated against RESULTS_SCHEMA; the Markdown feedback)."""
    import jsonschema
    data = gradescope(r)
    jsonschema.validate(data, RESULTS_SCHEMA)
    return data, feedback_markdown(r)


def write_rendered(data: dict, feedback: str, results_path, feedback_path) -> None:
    """The feedback, then results.json (whose presence marks a finished grade), each atomic."""
    write_atomic(feedback_path, feedback, make_folder=True)
    write_atomic(results_path, json.dumps(data, indent=2, ensure_ascii=False) + "\n", make_folder=True)


def write_results(r: Report, results_path, feedback_path=None) -> dict:
    """results.json (validated against RESULTS_SCHEMA) and the Markdown feedback beside it."""
    data, feedback = render(r)
    write_rendered(data, feedback, results_path, feedback_path or Path(results_path).with_suffix(".md"))
    return data
