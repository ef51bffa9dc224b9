"""The assignment file (YAML): which parts are graded, their weights, function names,
tolerances, sample counts, the seed and the limits. Format in docs/grading.md.

Every mistake raises `RobotFileError(file, field, what was expected)`, one line.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from ..errors import RobotFileError
from .messages import LANGUAGES
from .policy import Limits

# part -> (default function name, default weight, what it computes, course step)
PARTS = {
    "inertia_matrix": ("inertia_matrix", 25, "M(q), the inertia matrix", "L6"),
    "coriolis": ("coriolis_vector", 20, "C(q, q̇), the Coriolis and centrifugal vector", "L7–L8"),
    "gravity_vector": ("gravity_vector", 20, "G(q), the gravity vector", "L9"),
    "inverse_dynamics": ("inverse_dynamics", 15, "τ = M(q) q̈ + C(q, q̇) + G(q)", "L10"),
    "forward_dynamics": ("forward_dynamics", 10, "q̈ = M⁻¹ (τ − C − G)", "L10, §6"),
    "euler_step": ("euler_step", 10, "one explicit Euler step (q, q̇) → (q, q̇)(t + Δt)", "§6"),
}
# lagdyn and the harness, and every engine of reference.engines' registry (its IMPORTS; written
# out here since lagdyn never imports reference: tests/test_grade_inputs.py checks they match)
DEFAULT_BLOCKED = ("lagdyn", "reference", "pinocchio", "mujoco", "pydrake", "roboticstoolbox")
VISIBILITY = ("visible", "hidden", "after_due_date", "after_published")
TOP_FIELDS = {"title", "robot", "student_robot", "seed", "record_seed", "show_expected",
              "visibility", "samples", "tolerance", "dt", "limits", "blocked_imports", "parts",
              "entry", "notes", "language"}
PART_FIELDS = {"weight", "function", "matrix_function", "samples", "tolerance", "dt", "name"}
LIMIT_FIELDS = {"call_seconds", "load_seconds", "total_seconds", "memory_mb", "output_kb",
                "processes"}


@dataclass
class Part:
    key: str                         # one of PARTS
    name: str                        # shown to the student
    weight: float
    function: str
    matrix_function: str | None      # coriolis only: C(q, q̇) as a matrix, graded as C q̇
    samples: int
    rtol: float
    atol: float
    dt: float

    @property
    def step(self) -> str:
        return PARTS[self.key][3]

    @property
    def what(self) -> str:
        return PARTS[self.key][2]

    @property
    def functions(self) -> list[str]:
        return [self.function] + ([self.matrix_function] if self.matrix_function else [])


@dataclass
class Assignment:
    title: str = "Dynamic model"
    robot: str | None = None          # path (relative to the assignment file) or bundled name
    student_robot: str | None = None  # a robot file a folder submission brings, e.g. robot.yaml
    seed: int | None = None           # None: a fresh random seed for every grading
    record_seed: bool = False
    show_expected: bool = True
    visibility: str = "visible"
    language: str = "en"              # of the feedback: en | es (lagdyn/grade/messages)
    limits: Limits = field(default_factory=Limits)
    blocked_imports: list[str] = field(default_factory=lambda: list(DEFAULT_BLOCKED))
    entry: list[str] = field(default_factory=list)
    parts: list[Part] = field(default_factory=list)
    source: str = ""

    @property
    def total(self) -> float:
        return sum(p.weight for p in self.parts)

    def fingerprint(self) -> str:
        """Hash of everything that changes a grade (the seed included, not the file path)."""
        d = asdict(self)
        d.pop("source")
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()

    def functions(self) -> list[str]:
        return [f for p in self.parts for f in p.functions]


def default_assignment() -> Assignment:
    return from_dict({}, "<default assignment>")


def load_assignment(path) -> Assignment:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise RobotFileError(str(path), "", f"cannot read file ({e.strerror})") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise RobotFileError(str(path), f"line {mark.line + 1}" if mark else "",
                             f"not valid YAML ({getattr(e, 'problem', e)})") from None
    a = from_dict({} if data is None else data, str(path))
    if a.robot and not Path(a.robot).is_absolute() and (path.parent / a.robot).exists():
        a.robot = str(path.parent / a.robot)
    return a


def from_dict(data, file: str) -> Assignment:
    r = _AssignmentReader(file)
    if not isinstance(data, dict):
        r.fail("", f"expected a mapping of settings, got {type(data).__name__}")
    r.fields(data, TOP_FIELDS, "")
    a = Assignment(source=file)
    a.title = r.string(data.get("title", a.title), "title")
    a.robot = r.string(data["robot"], "robot") if data.get("robot") is not None else None
    if data.get("student_robot") is not None:
        a.student_robot = r.filename(data["student_robot"], "student_robot")
    if data.get("seed") is not None:
        a.seed = r.integer(data["seed"], "seed", 0, 2**63 - 1)
    a.record_seed = r.boolean(data.get("record_seed", False), "record_seed")
    a.show_expected = r.boolean(data.get("show_expected", True), "show_expected")
    a.visibility = r.choice(data.get("visibility", "visible"), VISIBILITY, "visibility")
    a.language = r.choice(data.get("language", "en"), LANGUAGES, "language")
    samples = r.integer(data.get("samples", 20), "samples", 1, 10_000)
    rtol, atol = r.tolerance(data.get("tolerance"), "tolerance", (1e-6, 1e-8))
    dt = r.number(data.get("dt", 0.01), "dt", positive=True)
    a.limits = r.limits(data.get("limits"))
    if "blocked_imports" in data:
        b = data["blocked_imports"]
        if b is None:
            b = []
        if not isinstance(b, list) or not all(isinstance(x, str) and x.isidentifier() for x in b):
            r.fail("blocked_imports", f"expected a list of module names, got {b!r}")
        a.blocked_imports = list(b)
    if "entry" in data:
        e = data["entry"]
        e = [e] if isinstance(e, str) else e
        if not isinstance(e, list) or not e:
            r.fail("entry", f"expected a file name or a list of file names, got {data['entry']!r}")
        a.entry = [r.filename(x, f"entry[{k}]") for k, x in enumerate(e)]
    parts = data.get("parts")
    if parts is None:
        parts = {k: {} for k in PARTS}
    if isinstance(parts, list):                      # [inertia_matrix, gravity_vector]
        if not all(isinstance(p, str) for p in parts):
            r.fail("parts", "expected a mapping part: settings, or a list of part names")
        parts = {p: {} for p in parts}
    if not isinstance(parts, dict) or not parts:
        r.fail("parts", f"expected a mapping part: settings (parts: {', '.join(PARTS)})")
    for key, spec in parts.items():
        where = f"parts.{key}"
        if key not in PARTS:
            r.fail(where, f"unknown part (expected one of: {', '.join(PARTS)})")
        spec = {} if spec is None else spec
        r.fields(spec, PART_FIELDS, where)
        if key != "coriolis" and "matrix_function" in spec:
            r.fail(f"{where}.matrix_function", "only the part 'coriolis' has a matrix form")
        if key != "euler_step" and "dt" in spec:
            r.fail(f"{where}.dt", "only the part 'euler_step' takes a time step")
        fn, weight, _, _ = PARTS[key]
        p_rtol, p_atol = r.tolerance(spec.get("tolerance"), f"{where}.tolerance", (rtol, atol))
        a.parts.append(Part(
            key=key, name=r.string(spec.get("name", key), f"{where}.name"),
            weight=r.number(spec.get("weight", weight), f"{where}.weight", positive=False),
            function=r.identifier(spec.get("function", fn), f"{where}.function"),
            matrix_function=(r.identifier(spec.get("matrix_function", "coriolis_matrix"),
                                          f"{where}.matrix_function") if key == "coriolis" else None),
            samples=r.integer(spec.get("samples", samples), f"{where}.samples", 1, 10_000),
            rtol=p_rtol, atol=p_atol,
            dt=r.number(spec.get("dt", dt), f"{where}.dt", positive=True)))
    names = a.functions()
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        r.fail("parts", f"the function name '{sorted(dup)[0]}' is used by two parts")
    if a.total <= 0:
        r.fail("parts", "the weights add up to 0: give at least one part a positive weight")
    return a


class _AssignmentReader:
    def __init__(self, file):
        self.file = file

    def fail(self, where, message):
        raise RobotFileError(self.file, where, message)

    def fields(self, d, allowed, where):
        if not isinstance(d, dict):
            self.fail(where, f"expected a mapping, got {type(d).__name__}")
        for k in d:
            if k not in allowed:
                self.fail(f"{where}.{k}" if where else str(k),
                          f"unknown field (expected one of: {', '.join(sorted(allowed))})")

    def number(self, v, where, positive=False) -> float:
        if isinstance(v, str):                       # YAML 1.1 reads 1e-6 as a string
            try:
                v = float(v)
            except ValueError:
                pass
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(where, f"expected a number, got {v!r}")
        if (positive and v <= 0) or v < 0:
            self.fail(where, f"expected a {'positive' if positive else 'non-negative'} number, got {v!r}")
        return float(v)

    def integer(self, v, where, lo, hi) -> int:
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            self.fail(where, f"expected a whole number from {lo} to {hi}, got {v!r}")
        return int(v)

    def boolean(self, v, where) -> bool:
        if not isinstance(v, bool):
            self.fail(where, f"expected true or false, got {v!r}")
        return v

    def string(self, v, where) -> str:
        if not isinstance(v, str) or not v.strip():
            self.fail(where, f"expected a non-empty string, got {v!r}")
        return v.strip()

    def identifier(self, v, where) -> str:
        if not isinstance(v, str) or not v.isidentifier():
            self.fail(where, f"expected a Python function name, got {v!r}")
        return v

    def filename(self, v, where) -> str:
        if not isinstance(v, str) or not v or "/" in v or "\\" in v or v in (".", ".."):
            self.fail(where, f"expected a plain file name, got {v!r}")
        return v

    def choice(self, v, options, where):
        if v not in options:
            self.fail(where, f"expected one of {', '.join(options)}, got {v!r}")
        return v

    def tolerance(self, v, where, default):
        if v is None:
            return default
        self.fields(v, {"rtol", "atol"}, where)
        return (self.number(v.get("rtol", default[0]), f"{where}.rtol"),
                self.number(v.get("atol", default[1]), f"{where}.atol"))

    def limits(self, v) -> Limits:
        lim = Limits()
        if v is None:
            return lim
        self.fields(v, LIMIT_FIELDS, "limits")
        for k in ("call_seconds", "load_seconds", "total_seconds"):
            if k in v:
                setattr(lim, k, self.number(v[k], f"limits.{k}", positive=True))
        for k, lo, hi in (("memory_mb", 128, 1 << 20), ("output_kb", 1, 1 << 20),
                          ("processes", 1, 4096)):
            if k in v:
                setattr(lim, k, self.integer(v[k], f"limits.{k}", lo, hi))
        return lim
