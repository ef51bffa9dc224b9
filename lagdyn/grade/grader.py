"""Grading one submission.

1. Draw hidden samples (q, q̇, q̈, τ) per part from the seed, in the grader.
2. Compute the reference with lagdyn (the fast path) — it never leaves this process.
3. Send only the inputs to the sandboxed child (`session.py`, `sandbox.py`) and read its
   answers back as float64 arrays.
4. Score each part (`scoring.py`): the fraction of samples within tolerance, times the part's
   weight.
5. Diagnose the failures (`diagnosis.py`): structural problems (exceptions, shapes, NaN, time,
   memory) first, then the mistaken model (`variants.py`) that reproduces the student's numbers.
"""
from __future__ import annotations

import hashlib
import os
import time

import numpy as np

from .. import __version__, fast
from ..errors import RobotFileError
from ..model import Robot
from . import codes, messages
from .assignment import Assignment, Part, default_assignment
from .codes import STRUCTURAL
from .diagnosis import point_to_the_pieces
from .grades import Diagnosis, PartResult, Report
from .scoring import PART_ARGS, conform, expected_shape, score_part
from .session import Session
from .student_robot import read_student_robot
from .submission import Submission, SubmissionError, read_submission
from .variants import Evaluator, Variant, robot_base, variants

__all__ = ["Diagnosis", "PART_ARGS", "PartResult", "Report", "STRUCTURAL", "conform",
           "expected_shape", "grade", "grading_key", "make_inputs", "robot_fingerprint",
           "score_part"]

PART_INDEX = {k: i for i, k in enumerate(PART_ARGS)}
MAX_STUDENT_DOF = 12


@messages.speaking_assignment
def grade(submission, robot: Robot | None, assignment: Assignment | None = None, *,
          isolation: str = "auto", seed: int | None = None, hide=()) -> Report:
    """Grade the .py/.ipynb file or folder `submission` against `robot`'s model."""
    a = assignment or default_assignment()
    t0 = time.monotonic()
    if seed is None:
        seed = a.seed if a.seed is not None else int.from_bytes(os.urandom(8), "big") >> 1
    try:
        sub = read_submission(submission, a.entry, a.functions())
        robot, robot_data = _robot_for(sub, robot, a)
    except (SubmissionError, RobotFileError) as e:
        return _unreadable(str(submission), robot, a, str(e), t0)
    session = Session(sub, a, hide, isolation, t0 + a.limits.total_seconds)
    catalogue = _Catalogue(robot, robot_data)
    try:
        parts = [_grade_part(part, robot, seed, session, catalogue, a) for part in a.parts]
    finally:
        session.close()
    point_to_the_pieces(parts)
    notes = [messages.text("diagnosis.left_out", count=len(sub.skipped),
                           names=", ".join(sub.skipped[:5]))] if sub.skipped else []
    return Report(title=a.title, submission=str(submission), entry=sub.entry, kind=sub.kind,
                  sha256=sub.sha256, robot=robot.name, grading_key=grading_key(sub.sha256, a, robot),
                  parts=parts, load_errors=session.load_errors, notes=session.notes,
                  printed=session.printed, isolation=session.isolation,
                  execution_time=time.monotonic() - t0, seed=seed if a.record_seed else None,
                  messages=notes + session.messages, visibility=a.visibility,
                  show_expected=a.show_expected, language=a.language)


def _grade_part(part: Part, robot: Robot, seed: int, session: Session, catalogue, a) -> PartResult:
    inputs = make_inputs(robot, part, seed)
    ev = Evaluator(part.key, inputs)
    expected = ev.value(Variant(robot_base(robot), (), "reference"))
    t0 = time.monotonic()
    results, failure, fn = session.run(part, robot, inputs)
    pr = score_part(part, robot, inputs, ev, expected, results, failure, fn, catalogue,
                    session.load_errors, a.show_expected)
    pr.seconds = time.monotonic() - t0
    return pr


class _Catalogue:
    """The robot's mistaken models, built when a part first needs them (once per grade)."""

    def __init__(self, robot, data):
        self.robot, self.data, self.models = robot, data, None

    def __call__(self):
        if self.models is None:
            try:
                self.models = variants(self.robot, self.data)
            except Exception:            # a robot whose variants cannot be built: no guesses
                self.models = []
        return self.models


def _robot_for(sub: Submission, robot, a: Assignment):
    """The instructor's robot, or the one the submission folder brings (assignment:
    student_robot: robot.yaml), read in a limited child process."""
    if a.student_robot and a.student_robot in sub.files:
        return read_student_robot(f"{sub.path.name}/{a.student_robot}",
                                  sub.files[a.student_robot], MAX_STUDENT_DOF)
    if robot is None:
        why = messages.text("student_robot.no_file", file=a.student_robot) if a.student_robot \
            else messages.text("student_robot.no_robot")
        raise RobotFileError(a.source or "assignment", "robot", why)
    return robot, None


def grading_key(sub_sha: str, a: Assignment, robot: Robot) -> str:
    """Identifies a grade: the submission's content, the assignment's settings, the robot's
    numbers and the lagdyn version. A batch rerun skips results carrying the same key."""
    h = hashlib.sha256()
    for x in (sub_sha, a.fingerprint(), robot_fingerprint(robot), __version__):
        h.update(x.encode() + b"\0")
    return h.hexdigest()


def robot_fingerprint(robot: Robot) -> str:
    h = hashlib.sha256(robot.name.encode())
    arrays = [robot.g, robot.base]
    for j, l in zip(robot.joints, robot.links):
        h.update(f"{j.type}|{j.parent}".encode())
        arrays += [j.pre, j.axis, j.post, np.array(j.limits), np.array([l.mass]), l.com, l.inertia]
    for x in arrays:
        h.update(np.ascontiguousarray(x, dtype=float).tobytes())
    return h.hexdigest()


def make_inputs(robot: Robot, part: Part, seed: int) -> dict:
    """The hidden samples of one part: q within the joint limits, q̇ and q̈ standard normal,
    τ = τ_ref(q, q̇, q̈) for the parts that take a torque (so q̈_ref is the drawn q̈)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, PART_INDEX[part.key]]))
    B, n = part.samples, robot.dof
    q = robot.sample(B, seed=int(rng.integers(2**63)))
    x = {"q": q, "qd": rng.normal(size=(B, n)), "qdd": rng.normal(size=(B, n)), "dt": part.dt}
    if part.key in ("forward_dynamics", "euler_step"):
        x["tau"] = fast.inverse_dynamics(robot, q, x["qd"], x["qdd"])
    return x


def _unreadable(path, robot, a: Assignment, message: str, t0) -> Report:
    parts = [PartResult(key=p.key, name=p.name, weight=p.weight, score=0.0, passed=0,
                        total=p.samples, function=None,
                        diagnoses=[Diagnosis(p.key, "unreadable", message, codes.step("unreadable"))])
             for p in a.parts]
    return Report(title=a.title, submission=path, entry="", kind="", sha256="",
                  robot=getattr(robot, "name", ""), grading_key="", parts=parts,
                  execution_time=time.monotonic() - t0, messages=[message],
                  visibility=a.visibility, show_expected=a.show_expected, language=a.language)
