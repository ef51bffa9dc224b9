"""One submission of a batch as data (`Job`), and the task that grades it (`grade_job`): the
same function on a local worker process and on a Dask worker (lagdyn.grade.batch,
lagdyn.grade.cluster). The worker unpacks the files into a private staging folder, grades
them in the sandbox and returns the rendered results; the batch writes them."""
from __future__ import annotations

import os
import shutil
import socket
import tempfile
from dataclasses import dataclass
from pathlib import Path

from .assignment import Assignment
from .grader import grade
from .results import display_name, render
from .submission import read_submission

IN_FLIGHT_PER_SLOT = 4           # submissions packed and queued per worker slot at a time


class SchedulerLost(RuntimeError):
    """The Dask scheduler went away mid-batch; what finished is written."""


# -- one submission, packed and graded -----------------------------------------------------
@dataclass
class Job:
    """One submission as data: graded the same way on any machine."""
    name: str                          # its results folder (output_names)
    display: str                       # its name in the folder, as text
    path: str                          # where it was read (for the report)
    entry_name: str                    # the file or folder name the grade sees
    is_folder: bool
    files: dict[str, bytes]            # relative path -> content (the whole folder, or the file)


def pack(path: Path, name: str, a: Assignment) -> Job:
    """Read the submission's files once, with the submission reader's limits (SubmissionError
    when it cannot be read)."""
    sub = read_submission(path, a.entry, a.functions())
    return Job(name=name, display=display_name(path.name), path=str(path), entry_name=path.name,
               is_folder=path.is_dir(), files=sub.files)


def grade_job(job: Job, robot, a: Assignment, isolation: str, hide=()) -> dict:
    """Grade one packed submission in its own sandbox: the task a local worker process or a
    Dask worker runs. Returns the rendered results.json data and feedback.md text."""
    _sweep_stale_stages()
    stage = Path(tempfile.mkdtemp(prefix=f"lagdyn-stage-{os.getpid()}-"))
    try:
        os.chmod(stage, 0o700)
        target = stage / job.entry_name
        for rel, data in job.files.items():
            p = target / rel if job.is_folder else target
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        if job.is_folder:
            target.mkdir(exist_ok=True)
        # the student's code sees neither the staging folder nor the batch's folders
        report = grade(target, robot, a, isolation=isolation, hide=[str(stage), *hide])
        report.submission = job.path
        data, feedback = render(report)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return {"results": data, "feedback": feedback, "worker": f"{socket.gethostname()}:{os.getpid()}"}


_swept: list = []


def _sweep_stale_stages():
    """Remove the staging folders of worker processes that were killed (named after a pid
    that is gone)."""
    if _swept:
        return
    _swept.append(True)
    for p in Path(tempfile.gettempdir()).glob("lagdyn-stage-*-*"):
        pid = p.name.split("-")[2]
        if pid.isdigit() and int(pid) != os.getpid() and not os.path.exists(f"/proc/{pid}"):
            shutil.rmtree(p, ignore_errors=True)


def grade_unreadable(path: Path, robot, a: Assignment) -> dict:
    """A submission that cannot be packed: graded here (no code of it runs)."""
    data, feedback = render(grade(path, robot, a, isolation="plain"))
    return {"results": data, "feedback": feedback, "worker": f"{socket.gethostname()}:{os.getpid()}"}
