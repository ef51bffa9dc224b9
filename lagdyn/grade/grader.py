"""Grading one submission.

1. Draw hidden samples (q, q̇, q̈, τ) per part from the seed, in the grader.
2. Compute the reference with lagdyn (the fast path) — it never leaves this process.
3. Send only the inputs to the sandboxed child and read its answers back as float64 arrays.
4. Score each part: the fraction of samples within tolerance, times the part's weight.
5. Diagnose the failures: structural problems (exceptions, shapes, NaN, time, memory) first,
   then the mistaken model (`variants`) that reproduces the student's numbers.

A sample passes when max|y − r| ≤ atol + rtol · s, with s = max(max|r|, median over the part's
samples of max|r|), so a sample where the reference is nearly zero is not judged on rounding.
"""
from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass, field

import numpy as np
import yaml

from .. import __version__, fast
from ..errors import RobotFileError
from ..model import Robot
from ..robotfile import robot_from_dict
from . import codes, messages
from .codes import STRUCTURAL
from .assignment import Assignment, Part, default_assignment
from .sandbox import Sandbox, SandboxFailure
from .submission import Submission, SubmissionError, read_submission
from .variants import Evaluator, Variant, robot_base, variants

PART_ARGS = {"inertia_matrix": ("q",), "coriolis": ("q", "qd"), "gravity_vector": ("q",),
             "inverse_dynamics": ("q", "qd", "qdd"), "forward_dynamics": ("q", "qd", "tau"),
             "euler_step": ("q", "qd", "tau")}
PART_INDEX = {k: i for i, k in enumerate(PART_ARGS)}
MAX_STUDENT_DOF = 12


@dataclass
class Diagnosis:
    part: str
    code: str
    message: str
    step: str = ""


@dataclass
class PartResult:
    key: str
    name: str
    weight: float
    score: float
    passed: int
    total: int
    function: str | None
    diagnoses: list[Diagnosis] = field(default_factory=list)
    worst: dict | None = None
    seconds: float = 0.0


@dataclass
class Report:
    title: str
    submission: str
    entry: str
    kind: str
    sha256: str
    robot: str
    grading_key: str
    parts: list[PartResult]
    load_errors: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    printed: str = ""
    isolation: dict = field(default_factory=dict)
    execution_time: float = 0.0
    seed: int | None = None
    messages: list[str] = field(default_factory=list)
    visibility: str = "visible"
    show_expected: bool = True
    language: str = "en"

    @property
    def score(self) -> float:
        return sum(p.score for p in self.parts)

    @property
    def max_score(self) -> float:
        return sum(p.weight for p in self.parts)

    @property
    def diagnoses(self) -> list[Diagnosis]:
        return [d for p in self.parts for d in p.diagnoses]


# -- entry point ---------------------------------------------------------------------------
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
    key = grading_key(sub.sha256, a, robot)
    parts = []
    notes = [messages.text("diagnosis.left_out", count=len(sub.skipped), names=", ".join(sub.skipped[:5]))] \
        if sub.skipped else []
    session = _Session(sub, a, hide, isolation, t0 + a.limits.total_seconds)
    cache = []

    def catalogue():
        if not cache:
            cache.append(variants(robot, robot_data))
        return cache[0]

    try:
        for part in a.parts:
            inputs = make_inputs(robot, part, seed)
            ev = Evaluator(part.key, inputs)
            ref = Variant(robot_base(robot), (), "reference")
            expected = ev.value(ref)
            t_part = time.monotonic()
            results, failure, fn = session.run(part, robot, inputs)
            pr = score_part(part, robot, inputs, ev, expected, results, failure, fn,
                            catalogue, session, a.show_expected)
            pr.seconds = time.monotonic() - t_part
            parts.append(pr)
    finally:
        session.close()
    _point_to_the_pieces(parts)
    return Report(title=a.title, submission=str(submission), entry=sub.entry, kind=sub.kind,
                  sha256=sub.sha256, robot=robot.name, grading_key=key, parts=parts,
                  load_errors=session.load_errors, notes=session.notes, printed=session.printed,
                  isolation=session.isolation, execution_time=time.monotonic() - t0,
                  seed=seed if a.record_seed else None, messages=notes + session.messages,
                  visibility=a.visibility, show_expected=a.show_expected, language=a.language)


def _robot_for(sub: Submission, robot, a: Assignment):
    """The instructor's robot, or the one the submission folder brings (assignment:
    student_robot: robot.yaml)."""
    if a.student_robot and a.student_robot in sub.files:
        name = f"{sub.path.name}/{a.student_robot}"
        raw = sub.files[a.student_robot]
        if len(raw) > 2**20:
            raise RobotFileError(name, "", "larger than 1 MB")
        try:
            data = yaml.safe_load(raw.decode("utf-8"))
        except (UnicodeDecodeError, yaml.YAMLError) as e:
            raise RobotFileError(name, "", f"not valid YAML ({getattr(e, 'problem', e)})") from None
        joints = data.get("joints") if isinstance(data, dict) else None
        if isinstance(joints, list) and len(joints) > MAX_STUDENT_DOF:
            raise RobotFileError(name, "joints", f"at most {MAX_STUDENT_DOF} joints can be graded, "
                                 f"got {len(joints)}")
        return robot_from_dict(data, name), data
    if robot is None:
        where = f"the submission has no {a.student_robot} and " if a.student_robot else ""
        raise RobotFileError(a.source or "assignment", "robot", f"{where}no robot was given")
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


# -- the sandbox, started once and restarted after a fatal failure ----------------------------
class _Session:
    def __init__(self, sub: Submission, a: Assignment, hide, isolation, deadline):
        self.sub, self.a, self.hide, self.level, self.deadline = sub, a, hide, isolation, deadline
        self.sb: Sandbox | None = None
        self.fatal: SandboxFailure | None = None
        self.ready = None
        self.load_errors, self.notes, self.messages = [], [], []
        self.printed = ""
        self.isolation = {}
        self.starts = 0

    def _start(self) -> Sandbox:
        if self.fatal is not None:
            raise self.fatal
        if self.sb is None and time.monotonic() >= self.deadline:
            raise SandboxFailure("timeout", messages.text("diagnosis.not_run"))
        if self.sb is None:
            sb = Sandbox(self.sub.cells, self.sub.files, self.sub.entry, self.sub.kind,
                         self.a.functions(), self.a.limits, self.a.blocked_imports, self.hide,
                         self.level, self.deadline)
            self.starts += 1
            try:
                ready = sb.start()
            except SandboxFailure as f:
                self._finish(sb)
                self.fatal = f
                raise
            except BaseException:            # SandboxSetupError, KeyboardInterrupt: no leftovers
                self._finish(sb)
                raise
            if self.ready is None:
                self.ready = ready
                self.load_errors, self.notes = ready.errors, ready.notes
                self.isolation = ready.isolation
                self.messages += [messages.text("diagnosis.sandbox_note", error=e)
                                  for e in ready.isolation.get("errors", [])]
            self.sb = sb
        return self.sb

    def run(self, part: Part, robot: Robot, inputs: dict):
        """(results, failure, function used) for one part."""
        try:
            sb = self._start()
        except SandboxFailure as f:
            return [], f, None
        fn = next((f for f in part.functions if self.ready.found.get(f)), None)
        if fn is None:
            return [], None, None
        arrays = [inputs[k] for k in PART_ARGS[part.key]]
        scalars = [inputs["dt"]] if part.key == "euler_step" else []
        results = []
        try:
            for r in sb.call(fn, arrays, scalars):
                results.append(r)
        except SandboxFailure as f:
            self._finish(sb)
            self.sb = None
            if self.starts == 1:
                self.messages.append(messages.text("diagnosis.restarted", part=part.name,
                                                   message=f.message))
            return results, f, fn
        return results, None, fn

    def _finish(self, sb: Sandbox):
        if not self.printed:
            self.printed = sb.output()
        if not self.isolation:
            self.isolation = {"level": sb.level}
        sb.close()
        sb.cleanup()

    def close(self):
        if self.sb is not None:
            self._finish(self.sb)
            self.sb = None


# -- scoring and diagnosis ------------------------------------------------------------------
def expected_shape(part: Part, n: int) -> tuple:
    return {"inertia_matrix": (n, n), "euler_step": (2, n)}.get(part.key, (n,))


def shape_words(part: Part, n: int) -> str:
    return messages.text({"inertia_matrix": "shape.matrix", "euler_step": "shape.pair"}.get(
        part.key, "shape.vector"), n=n)


def conform(y: np.ndarray, shape: tuple, flat: bool = False) -> np.ndarray | None:
    """y reshaped to `shape` when it only differs by axes of length 1 ((n, 1) for (n,), a SymPy
    column) or, with flat=True (the Euler step), is the 2n values q_next, qd_next in a row."""
    if y.shape == shape:
        return y
    if y.size != int(np.prod(shape)):
        return None
    squeezed = tuple(d for d in y.shape if d != 1)
    if squeezed == tuple(d for d in shape if d != 1) or (flat and y.ndim == 1):
        return y.reshape(shape)
    return None


def _tolerances(expected: np.ndarray, part: Part):
    mags = np.abs(expected.reshape(len(expected), -1)).max(axis=1)
    typical = float(np.median(mags)) if len(mags) else 0.0
    scale = np.maximum(mags, typical)
    return scale, part.atol + part.rtol * scale


def _err(y, r):
    return float(np.max(np.abs(y - r))) if y.size else 0.0


def _collect(part, robot, inputs, results, failure, fn):
    """Student values per sample (None where not usable) and the structural problems."""
    n, B = robot.dof, part.samples
    shape = expected_shape(part, n)
    got: list = [None] * B
    problems: dict[str, list] = {}

    def problem(code, s, message):
        problems.setdefault(code, []).append((s, message))

    for r in results:
        if not r.ok:
            where = f" ({r.where})" if r.where else ""
            problem(r.kind, r.index, f"{r.message}{where}")
            continue
        y = r.value
        if part.key == "coriolis" and fn == part.matrix_function:
            y2 = conform(y, (n, n))
            if y2 is None:
                problem("wrong_shape", r.index, messages.text(
                    "diagnosis.matrix_shape", function=fn, shape=tuple(y.shape), n=n))
                continue
            with np.errstate(all="ignore"):
                y = y2 @ inputs["qd"][r.index]
        y2 = conform(y, shape, flat=part.key == "euler_step")
        if y2 is None:
            problem("wrong_shape", r.index, messages.text(
                "diagnosis.wrong_shape", shape=tuple(y.shape), words=shape_words(part, n), expected=shape))
        elif not np.all(np.isfinite(y2)):
            problem("nan", r.index, messages.text("diagnosis.nan", count=int(np.sum(~np.isfinite(y2))),
                                                  size=y2.size))
        else:
            got[r.index] = y2
    if failure is not None:
        for s in range(len(results), B):
            problem(failure.code, s, failure.message)
    return got, problems


def score_part(part: Part, robot: Robot, inputs, ev: Evaluator, expected, results, failure,
               fn, catalogue, session, show_expected) -> PartResult:
    n, B = robot.dof, part.samples
    pr = PartResult(key=part.key, name=part.name, weight=part.weight, score=0.0, passed=0,
                    total=B, function=fn)
    if fn is None and failure is None:
        names = messages.text("diagnosis.or").join(f"`{f}`" for f in part.functions)
        msg = messages.text("diagnosis.no_function", names=names)
        if session.load_errors:
            e = session.load_errors[0]
            msg += messages.text("diagnosis.stopped_before", type=e['type'], message=e['message'],
                                 where=' (' + e['where'] + ')' if e.get('where') else '')
        pr.diagnoses.append(Diagnosis(part.key, "missing_function", msg, codes.step("missing_function")))
        return pr
    got, problems = _collect(part, robot, inputs, results, failure, fn)
    scale, tol = _tolerances(expected, part)
    ratio = np.full(B, np.inf)
    for s, y in enumerate(got):
        if y is not None:
            ratio[s] = _err(y, expected[s]) / tol[s]
    passed = ratio <= 1.0
    pr.passed = int(passed.sum())
    pr.score = part.weight * pr.passed / B

    for code in STRUCTURAL:
        if code in problems:
            items = problems[code]
            s, msg = items[0]
            count = messages.text("diagnosis.count", count=len(items), total=B) if len(items) > 1 else ""
            msg = msg if msg.endswith((".", ")", "!", "?")) else msg + "."
            pr.diagnoses.append(Diagnosis(part.key, code, messages.text(
                "diagnosis.structural", title=codes.title(code), count=count, message=msg)
                + _advice_suffix(code, part, n), codes.step(code)))
    if part.key == "inertia_matrix":
        asym = [s for s, y in enumerate(got) if y is not None and
                _err(y, y.T) > tol[s]]
        if asym:
            s = asym[0]
            pr.diagnoses.append(Diagnosis(part.key, "not_symmetric", messages.text(
                "diagnosis.not_symmetric", title=codes.title("not_symmetric"), count=len(asym),
                total=B, error=f"{_err(got[s], got[s].T):.3g}", advice=codes.advice("not_symmetric")),
                codes.step("not_symmetric")))
    failing = [s for s in range(B) if got[s] is not None and not passed[s]]
    if failing:
        found = _explain(part, robot, ev, expected, got, failing, scale, tol, catalogue())
        if part.key == "inertia_matrix" and asym:       # not_symmetric says it already
            found = [d for d in found if d.code != "mismatch"]
        pr.diagnoses += found
    pr.worst = _worst(part, inputs, expected, got, ratio, failing, problems, show_expected)
    return pr


def _point_to_the_pieces(parts):
    """τ, q̈ and the Euler step are built from M, C and G: when they match no known mistake,
    say what the parts for M, C and G found."""
    found = [(messages.part_name(p.key, p.name), d.code) for p in parts if p.key in ("inertia_matrix", "coriolis", "gravity_vector")
             for d in p.diagnoses if d.code != "mismatch"]
    if not found:
        return
    hint = messages.text("diagnosis.fix_pieces", found="; ".join(
        messages.text("diagnosis.piece", part=name, code=code) for name, code in found))
    for p in parts:
        if p.key in ("inverse_dynamics", "forward_dynamics", "euler_step"):
            for d in p.diagnoses:
                if d.code == "mismatch":
                    d.message += hint


def _advice_suffix(code, part, n):
    text = codes.advice(code, expected=shape_words(part, n))
    return f" {text[0].upper()}{text[1:]}" if text else ""


def _explain(part, robot, ev, expected, got, failing, scale, tol, catalogue) -> list[Diagnosis]:
    """The mistaken model that reproduces the failing samples, else where the values differ."""
    numeric = [s for s, y in enumerate(got) if y is not None]
    best, best_agree = None, -1
    closest, closest_err = None, np.inf
    ref_err = float(np.median([_err(got[s], expected[s]) / tol[s] for s in failing]))
    for v in catalogue:
        try:
            val = ev.value(v)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            continue                    # this mistaken model cannot be evaluated here
        if val is None or not np.all(np.isfinite(val[numeric])):
            continue
        tol_v = part.atol + part.rtol * np.maximum(scale, np.abs(val.reshape(len(val), -1)).max(axis=1))
        ok = {s for s in numeric if _err(got[s], val[s]) <= tol_v[s]}
        if not any(_err(val[s], expected[s]) > tol[s] for s in failing):
            continue                    # this mistake does not show on these samples
        covers = sum(s in ok for s in failing)
        if covers >= 0.9 * len(failing) and len(ok) >= 0.9 * len(numeric) and len(ok) > best_agree:
            best, best_agree = v, len(ok)
        med = float(np.median([_err(got[s], val[s]) / tol_v[s] for s in failing]))
        if med < closest_err:
            closest, closest_err = v, med
    B = part.samples
    if best is not None:
        out = []
        for code in best.codes:
            fmt = {}
            if code == "dh_convention":
                std = robot.kind == "dh"
                fmt = {"convention": messages.text("dh.standard" if std else "dh.modified"),
                       "formula": "Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)" if std else
                       "Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)"}
            out.append(Diagnosis(part.key, code, messages.text(
                "diagnosis.match", title=codes.title(code), label=messages.variant_label(best, robot),
                agree=best_agree, total=B, advice=codes.advice(code, **fmt)), codes.step(code)))
        return out
    where = _localise(part, robot, expected, got, failing, tol)
    msg = messages.text("diagnosis.mismatch", title=codes.title("mismatch"), count=len(failing),
                        total=B, where=where, advice=codes.advice("mismatch"))
    if closest is not None and closest_err < ref_err / 100:
        msg += messages.text("diagnosis.nearest", label=messages.variant_label(closest, robot),
                             codes=", ".join(closest.codes))
    return [Diagnosis(part.key, "mismatch", msg, codes.step("mismatch"))]


def _localise(part, robot, expected, got, failing, tol) -> str:
    """Which entries differ in most failing samples, named by joint."""
    bad = np.mean([np.abs(got[s] - expected[s]) > tol[s] for s in failing], axis=0) >= 0.5
    if not bad.any():
        return ""
    idx = np.argwhere(bad)
    if part.key == "inertia_matrix":
        names = [f"M[{i + 1},{j + 1}]" for i, j in idx if i <= j]
    elif part.key == "euler_step":
        names = [f"{'q' if r == 0 else 'q̇'}{j + 1}(t+Δt)" for r, j in idx]
    else:
        names = [messages.text("diagnosis.joint", i=i[0] + 1) for i in idx]
    more = messages.text("diagnosis.more", count=len(names) - 8) if len(names) > 8 else ""
    return messages.text("diagnosis.entries", names=", ".join(names[:8]), more=more)


def _worst(part, inputs, expected, got, ratio, failing, problems, show_expected):
    def vec(x):
        return np.round(np.asarray(x, float), 6).tolist()

    if failing:
        s = max(failing, key=lambda k: ratio[k])
        diff = np.abs(got[s] - expected[s])
        at = np.unravel_index(int(np.argmax(diff)), diff.shape)
        w = {"sample": s + 1, "inputs": {k: vec(inputs[k][s]) for k in PART_ARGS[part.key]},
             "got": vec(got[s]), "max_error": float(diff.max()),
             "at": "[" + ",".join(str(i + 1) for i in at) + "]"}
        if part.key == "euler_step":
            w["inputs"]["dt"] = inputs["dt"]
        if show_expected:
            w["expected"] = vec(expected[s])
        return w
    for code in STRUCTURAL:
        if code in problems:
            s, msg = problems[code][0]
            return {"sample": s + 1, "inputs": {k: vec(inputs[k][s]) for k in PART_ARGS[part.key]},
                    "problem": msg}
    return None


def _unreadable(path, robot, a: Assignment, message: str, t0) -> Report:
    parts = [PartResult(key=p.key, name=p.name, weight=p.weight, score=0.0, passed=0,
                        total=p.samples, function=None,
                        diagnoses=[Diagnosis(p.key, "unreadable", message, codes.step("unreadable"))])
             for p in a.parts]
    return Report(title=a.title, submission=path, entry="", kind="", sha256="",
                  robot=getattr(robot, "name", ""), grading_key="", parts=parts,
                  execution_time=time.monotonic() - t0, messages=[message],
                  visibility=a.visibility, show_expected=a.show_expected, language=a.language)
