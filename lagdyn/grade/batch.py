"""Grading a folder of submissions: one per file or folder, in parallel over the cores or on a
Dask cluster (`scheduler=`, lagdyn.grade.cluster).

The output folder holds `gradebook.csv`, `summary.md`, `summary.html` and `results/<name>/`
(results.json and feedback.md of one submission). Submissions live in their own namespace
below `results/`, under a name that is a safe, injective function of the submission's name
(`output_names`), so no submission name, however chosen, can collide with an output or with
another submission; the layout checks (`check_layout`) refuse folders that would nest outputs
in inputs or inputs in outputs.

Each submission is packed (its files read once, `jobs.Job`) and graded by `jobs.grade_job`,
the same function on a local worker process and on a Dask worker: it unpacks the files into a
private staging folder, grades them in the sandbox and returns the rendered results. This process
writes each one as it arrives (atomically) and rewrites the gradebook, so killing the batch,
the scheduler or a worker loses only the grades in progress. A rerun skips every submission
whose results.json carries the same grading key (submission content, assignment settings,
robot, lagdyn version) and grades the rest.
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import resource
import time
from collections import Counter
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

from .. import __version__
from ..errors import RobotFileError
from ..files import write_atomic
from .assignment import Assignment
from .grader import _robot_for, grading_key
from .jobs import IN_FLIGHT_PER_SLOT, SchedulerLost, grade_job, grade_unreadable, pack
from .results import display_name, write_rendered
from .submission import SubmissionError, read_submission
from .summary import SUMMARY_HTML, SUMMARY_MD, write_summary

__all__ = ["OUTPUTS", "SchedulerLost", "check_layout", "grade_batch", "list_submissions",
           "output_names"]

GRADEBOOK, RESULTS = "gradebook.csv", "results"
OUTPUTS = (GRADEBOOK, SUMMARY_MD, SUMMARY_HTML, RESULTS)     # everything the batch writes in --out
KEPT_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")   # a submission name used as it is
GRADEBOOK_SECONDS = 0.5          # the gradebook is rewritten at most this often (and at the end)


# -- the layout: inputs and outputs never meet ---------------------------------------------
def check_layout(folder: Path, out: Path) -> None:
    """One-line errors for an output folder that would mix with the submissions."""
    f, o = folder.resolve(), out.resolve()
    if o.exists() and not o.is_dir():
        raise RobotFileError(str(out), "", "expected an output folder, found a file")
    if f == o:
        raise RobotFileError(str(out), "", "the output folder is the submissions folder: give --out "
                             "another folder (a new subfolder is fine)")
    for name in OUTPUTS:
        p = o / name
        if f == p or p in f.parents:
            raise RobotFileError(str(folder), "", f"the submissions folder lies inside the output "
                                 f"'{name}' of {out}: give --out another folder")
        if name != RESULTS and (p.is_dir() or (p.exists() and not p.is_file())):
            raise RobotFileError(str(p), "", "expected a file the batch writes, found a folder or "
                                 "special file: move it away or give --out another folder")
    if (o / RESULTS).exists() and not (o / RESULTS).is_dir():
        raise RobotFileError(str(o / RESULTS), "", "expected the folder of per-submission results, "
                             "found a file: move it away or give --out another folder")
    if f in o.parents:
        top = f / o.relative_to(f).parts[0]           # the entry of `folder` holding the outputs
        if top == o and o.is_dir() and any(o.iterdir()) and not (o / GRADEBOOK).exists() \
                and not (o / RESULTS).exists() and not o.name.startswith((".", "_")):
            raise RobotFileError(str(out), "", "the output folder is an entry of the submissions "
                                 "folder that holds files but no earlier grades (a submission?): "
                                 "give --out a new or an earlier output folder")
        if top != o and not top.name.startswith((".", "_")):     # ... and it is a submission
            raise RobotFileError(str(out), "", f"the output folder lies inside the submission "
                                 f"'{display_name(top.name)}': give --out another folder")


def list_submissions(folder: Path, out: Path | None = None) -> list[Path]:
    """Entries of `folder` that are submissions: .py/.ipynb files and folders (not hidden
    ones, not the output folder)."""
    out_resolved = out.resolve() if out else None
    subs = []
    for p in sorted(folder.iterdir()):
        if p.name.startswith((".", "_")):
            continue
        if out_resolved is not None and p.resolve() == out_resolved:
            continue
        if p.is_dir() or p.suffix.lower() in (".py", ".ipynb") or p.is_symlink():
            subs.append(p)
    return subs


def output_names(names) -> dict[str, str]:
    """Submission name -> the name of its results folder: the name itself when it is plain
    ASCII (letters, digits, . _ -, up to 100 characters) and no other submission has it in
    another case; otherwise its plain characters and a hash of the whole name after a '~'
    (a character no kept name holds), so two different names never share a folder."""
    names = list(names)
    kept = [n for n in names if KEPT_NAME.fullmatch(n)]
    folded = Counter(n.casefold() for n in kept)
    out = {}
    for n in names:
        if KEPT_NAME.fullmatch(n) and folded[n.casefold()] == 1:
            out[n] = n
        else:
            stem = re.sub(r"[^A-Za-z0-9._-]+", "_", n).strip("._-")[:60] or "submission"
            out[n] = f"{stem}~{hashlib.sha256(os.fsencode(n)).hexdigest()[:16]}"
    return out


# -- the gradebook -------------------------------------------------------------------------
def _row(name: str, data: dict, results_path: Path) -> dict:
    extra = data.get("extra_data", {})
    parts = extra.get("parts", {})
    total = sum(p.get("max_score", 0) for p in parts.values())
    row = {"submission": name, "score": data.get("score", 0), "max_score": total,
           "percent": round(100 * data.get("score", 0) / total, 2) if total else 0.0}
    for key, p in parts.items():
        row[key] = round(p.get("score", 0), 4)
    row["diagnoses"] = ";".join(sorted({d["code"] for d in extra.get("diagnoses", [])}))
    row["sha256"] = extra.get("submission_sha256", "")
    row["results"] = display_name(results_path)
    return row


def _csv_cell(v):
    """Spreadsheet-safe: a cell starting with = + - @ is not read as a formula."""
    s = str(v)
    return "'" + s if s[:1] in ("=", "+", "-", "@") and not _is_number(s) else s


def _is_number(s):
    try:
        float(s)
        return True
    except ValueError:
        return False


def write_gradebook(path: Path, rows: dict, part_keys):
    fields = ["submission", "score", "max_score", "percent", *part_keys, "diagnoses", "status",
              "sha256", "results"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, extrasaction="ignore")
    w.writeheader()
    for name in sorted(rows):
        w.writerow({k: _csv_cell(v) for k, v in rows[name].items()})
    write_atomic(path, buf.getvalue(), make_folder=True)


def expected_key(path: Path, robot, a: Assignment) -> str | None:
    try:
        sub = read_submission(path, a.entry, a.functions())
        r, _ = _robot_for(sub, robot, a)
    except (SubmissionError, ValueError):
        return None
    return grading_key(sub.sha256, a, r)


# -- the batch -----------------------------------------------------------------------------
def grade_batch(folder: Path, robot, a: Assignment, out: Path, jobs: int = 1,
                isolation: str = "auto", assignment_path=None, robot_name=None,
                progress: bool = False, scheduler: str | None = None, retries: int = 1,
                summary: bool = True) -> dict:
    """Grade every submission of `folder` into `out`; locally with `jobs` processes, or on the
    Dask cluster whose scheduler is at `scheduler` (tcp://host:port)."""
    t0 = time.monotonic()
    cpu0 = _cpu()
    folder, out = Path(folder), Path(out)
    check_layout(folder, out)
    out.mkdir(parents=True, exist_ok=True)
    subs = list_submissions(folder, out)
    names = output_names([s.name for s in subs])
    gradebook = out / GRADEBOOK
    part_keys = [p.key for p in a.parts]
    rows, data_of, todo = {}, {}, []
    for s in subs:
        name = names[s.name]
        res = out / RESULTS / name / "results.json"
        key = expected_key(s, robot, a)
        old = _read_json(res)
        if key and old and old.get("extra_data", {}).get("grading_key") == key:
            rows[name] = {**_row(display_name(s.name), old, res), "status": "graded earlier"}
            data_of[name] = old
        else:
            todo.append((s, name))
    # the students' code sees neither the other submissions nor the results nor the assignment
    hide = [str(folder.resolve()), str(out.resolve())] + ([str(assignment_path)] if assignment_path else [])
    counts = {"graded": 0, "failed": 0}
    bar = _progress(progress, len(todo))
    last_write = [0.0]

    def finished(s: Path, name: str, outcome):
        res = out / RESULTS / name / "results.json"
        if isinstance(outcome, dict) and outcome["results"].get("extra_data", {}).get(
                "lagdyn_version") not in (None, __version__):
            outcome = RuntimeError(f"the worker runs lagdyn {outcome['results']['extra_data']['lagdyn_version']}, "
                                   f"this grader {__version__}: install the same version everywhere")
        if isinstance(outcome, dict):
            write_rendered(outcome["results"], outcome["feedback"], res, res.with_name("feedback.md"))
            rows[name] = {**_row(display_name(s.name), outcome["results"], res), "status": "graded",
                          "worker": outcome["worker"]}
            data_of[name] = outcome["results"]
            counts["graded"] += 1
        else:                                  # the grader's own failure: recorded, not fatal
            rows[name] = {"submission": display_name(s.name), "score": 0,
                          "status": f"error: {type(outcome).__name__}: {outcome}"[:300]}
            counts["failed"] += 1
        if time.monotonic() - last_write[0] >= GRADEBOOK_SECONDS:
            write_gradebook(gradebook, rows, part_keys)
            last_write[0] = time.monotonic()
        if bar:
            bar[0].advance(bar[1])

    packed = _packed(todo, robot, a, finished)
    lost = None
    try:
        if scheduler:
            from .cluster import run_on_cluster
            run_on_cluster(scheduler, packed, robot, a, isolation, hide, finished, retries)
        else:
            _run_local(packed, robot, a, isolation, hide, finished, max(1, jobs))
    except SchedulerLost as e:
        lost = e
    finally:
        if bar:
            bar[0].stop()
        write_gradebook(gradebook, rows, part_keys)
    result = {"graded": counts["graded"], "skipped": len(subs) - len(todo), "failed": counts["failed"],
              "gradebook": str(gradebook), "wall": time.monotonic() - t0, "cpu": _cpu() - cpu0,
              "rows": rows, "not_graded": len(todo) - counts["graded"] - counts["failed"]}
    if summary:
        result["summary"] = [str(p) for p in write_summary(
            out, rows, data_of, a, getattr(robot, "name", None) or robot_name or "")]
    if lost is not None:
        raise SchedulerLost(f"{lost}: {result['graded']} graded in this run and written to "
                            f"{gradebook}, {result['not_graded']} not graded; run the same "
                            f"command again to grade the rest") from None
    return result


def _packed(todo, robot, a, finished):
    """(path, name, job) for each submission to grade; one that cannot be packed is graded
    at once here (its report says why) and left out."""
    for s, name in todo:
        try:
            job = pack(s, name, a)
        except SubmissionError:
            try:
                finished(s, name, grade_unreadable(s, robot, a))
            except Exception as e:             # the grader's own failure
                finished(s, name, e)
            continue
        except Exception as e:                 # the grader's own failure: this row only
            finished(s, name, e)
            continue
        yield s, name, job


def _run_local(packed, robot, a, isolation, hide, finished, jobs: int):
    """At most jobs × IN_FLIGHT_PER_SLOT packed submissions in the pool at a time."""
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        pending = {}
        for s, name, job in packed:
            pending[pool.submit(grade_job, job, robot, a, isolation, hide)] = (s, name)
            while len(pending) >= jobs * IN_FLIGHT_PER_SLOT:
                _drain(pending, finished, FIRST_COMPLETED)
        while pending:
            _drain(pending, finished, FIRST_COMPLETED)


def _drain(pending: dict, finished, how):
    done, _ = wait(list(pending), return_when=how)
    for f in done:
        s, name = pending.pop(f)
        try:
            outcome = f.result()
        except Exception as e:
            outcome = e
        finished(s, name, outcome)


def _cpu() -> float:
    """CPU seconds of this process and of its finished children (workers and sandboxes)."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def _read_json(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _progress(enabled: bool, total: int):
    if not enabled or total == 0:
        return None
    from rich.progress import Progress
    p = Progress()
    p.start()
    return p, p.add_task("grading", total=total)
