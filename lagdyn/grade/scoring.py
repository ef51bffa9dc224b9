"""Scoring one part: the student's values read into the expected shape, compared with the
reference sample by sample; the part scores weight × passed / samples.

A sample passes when max|y − r| ≤ atol + rtol · s, with s = max(max|r|, median over the part's
samples of max|r|), so a sample where the reference is nearly zero is not judged on rounding.
What is wrong is said by `diagnosis.py`.
"""
from __future__ import annotations

import sys

import numpy as np

from . import codes, diagnosis, messages
from .assignment import Part
from .grades import PartResult

PART_ARGS = {"inertia_matrix": ("q",), "coriolis": ("q", "qd"), "gravity_vector": ("q",),
             "inverse_dynamics": ("q", "qd", "qdd"), "forward_dynamics": ("q", "qd", "tau"),
             "euler_step": ("q", "qd", "tau")}
ROUND_DIGITS = 6                   # decimals of the values shown in the worst sample


def expected_shape(part: Part, n: int) -> tuple:
    return {"inertia_matrix": (n, n), "euler_step": (2, n)}.get(part.key, (n,))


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


def tolerances(expected: np.ndarray, part: Part):
    """(s, atol + rtol · s) per sample."""
    mags = np.abs(expected.reshape(len(expected), -1)).max(axis=1)
    typical = float(np.median(mags)) if len(mags) else 0.0
    scale = np.maximum(mags, typical)
    return scale, part.atol + part.rtol * scale


def max_error(y, r) -> float:
    """max |y − r| (finite: values near the float limit do not overflow to ∞)."""
    with np.errstate(over="ignore", invalid="ignore"):
        e = float(np.max(np.abs(y - r))) if y.size else 0.0
    return min(e, sys.float_info.max)


def collect(part: Part, n: int, inputs, results, failure, fn):
    """Student values per sample (None where not usable) and the structural problems
    {code: [(sample, message)]}."""
    shape = expected_shape(part, n)
    got: list = [None] * part.samples
    problems: dict[str, list] = {}
    for r in results:
        code, value = _read_answer(part, n, inputs, r, fn, shape)
        if code:
            problems.setdefault(code, []).append((r.index, value))
        else:
            got[r.index] = value
    if failure is not None:
        for s in range(len(results), part.samples):
            problems.setdefault(failure.code, []).append((s, failure.message))
    return got, problems


def _read_answer(part, n, inputs, r, fn, shape):
    """(None, value) for a usable answer, else (problem code, message)."""
    if not r.ok:
        return r.kind, f"{r.message}{f' ({r.where})' if r.where else ''}"
    y = r.value
    if part.key == "coriolis" and fn == part.matrix_function:
        y2 = conform(y, (n, n))
        if y2 is None:
            return "wrong_shape", messages.text("diagnosis.matrix_shape", function=fn,
                                                shape=tuple(y.shape), n=n)
        with np.errstate(all="ignore"):
            y = y2 @ inputs["qd"][r.index]
    y2 = conform(y, shape, flat=part.key == "euler_step")
    if y2 is None:
        return "wrong_shape", messages.text("diagnosis.wrong_shape", shape=tuple(y.shape),
                                            words=diagnosis.shape_words(part, n), expected=shape)
    if not np.all(np.isfinite(y2)):
        return "nan", messages.text("diagnosis.nan", count=int(np.sum(~np.isfinite(y2))),
                                    size=y2.size)
    return None, y2


def score_part(part: Part, robot, inputs, ev, expected, results, failure, fn, catalogue,
               load_errors, show_expected) -> PartResult:
    """The part's score, diagnoses and worst sample."""
    B = part.samples
    pr = PartResult(key=part.key, name=part.name, weight=part.weight, score=0.0, passed=0,
                    total=B, function=fn)
    if fn is None and failure is None:
        pr.diagnoses.append(diagnosis.missing_function(part, load_errors))
        return pr
    got, problems = collect(part, robot.dof, inputs, results, failure, fn)
    scale, tol = tolerances(expected, part)
    ratio = np.array([np.inf if y is None else max_error(y, expected[s]) / tol[s]
                      for s, y in enumerate(got)])
    passed = ratio <= 1.0
    pr.passed = int(passed.sum())
    pr.score = part.weight * pr.passed / B
    failing = [s for s in range(B) if got[s] is not None and not passed[s]]
    pr.diagnoses = diagnosis.diagnose(part, robot, ev, expected, got, problems, failing,
                                      scale, tol, catalogue)
    pr.worst = worst_sample(part, inputs, expected, got, ratio, failing, problems, show_expected)
    return pr


def _shown(x) -> list:
    """Values as shown to the student: rounded, never rounded up to ∞."""
    x = np.asarray(x, float)
    with np.errstate(over="ignore", invalid="ignore"):
        r = np.round(x, ROUND_DIGITS)
    return np.where(np.isfinite(r), r, x).tolist()


def worst_sample(part, inputs, expected, got, ratio, failing, problems, show_expected):
    """The failing sample farthest from the reference, else the first structural problem."""
    args = PART_ARGS[part.key]
    if failing:
        s = max(failing, key=lambda k: ratio[k])
        with np.errstate(over="ignore", invalid="ignore"):
            diff = np.abs(got[s] - expected[s])
        at = np.unravel_index(int(np.argmax(diff)), diff.shape)
        w = {"sample": s + 1, "inputs": {k: _shown(inputs[k][s]) for k in args},
             "got": _shown(got[s]), "max_error": max_error(got[s], expected[s]),
             "at": "[" + ",".join(str(i + 1) for i in at) + "]"}
        if part.key == "euler_step":
            w["inputs"]["dt"] = inputs["dt"]
        if show_expected:
            w["expected"] = _shown(expected[s])
        return w
    for code in codes.STRUCTURAL:
        if code in problems:
            s, msg = problems[code][0]
            return {"sample": s + 1, "inputs": {k: _shown(inputs[k][s]) for k in args},
                    "problem": msg}
    return None
