"""Saying what is wrong with a part: structural problems first (exceptions, shapes, NaN,
time, memory), then the mistaken model (`variants.py`) that reproduces the student's numbers,
else which entries differ. Scores are computed in `scoring.py`."""
from __future__ import annotations

import numpy as np

from . import codes, messages
from .assignment import Part
from .codes import STRUCTURAL
from .grades import Diagnosis

EXPLAINS = 0.9          # a mistake must reproduce this share of the failing and of all samples
PIECES = ("inertia_matrix", "coriolis", "gravity_vector")
BUILT_FROM_PIECES = ("inverse_dynamics", "forward_dynamics", "euler_step")


def shape_words(part: Part, n: int) -> str:
    return messages.text({"inertia_matrix": "shape.matrix", "euler_step": "shape.pair"}.get(
        part.key, "shape.vector"), n=n)


def _err(y, r) -> float:
    with np.errstate(over="ignore", invalid="ignore"):
        return float(np.max(np.abs(y - r))) if y.size else 0.0


def missing_function(part: Part, load_errors) -> Diagnosis:
    names = messages.text("diagnosis.or").join(f"`{f}`" for f in part.functions)
    msg = messages.text("diagnosis.no_function", names=names)
    if load_errors:
        e = load_errors[0]
        msg += messages.text("diagnosis.stopped_before", type=e["type"], message=e["message"],
                             where=" (" + e["where"] + ")" if e.get("where") else "")
    return Diagnosis(part.key, "missing_function", msg, codes.step("missing_function"))


def diagnose(part, robot, ev, expected, got, problems, failing, scale, tol, catalogue):
    """Every diagnosis of one part."""
    out = structural(part, robot.dof, problems)
    asym = not_symmetric(part, got, tol) if part.key == "inertia_matrix" else []
    out += asym
    if failing:
        found = explain(part, robot, ev, expected, got, failing, scale, tol, catalogue())
        if asym:                                 # not_symmetric says it already
            found = [d for d in found if d.code != "mismatch"]
        out += found
    return out


def structural(part: Part, n: int, problems) -> list[Diagnosis]:
    out = []
    B = part.samples
    for code in STRUCTURAL:
        if code in problems:
            items = problems[code]
            s, msg = items[0]
            count = messages.text("diagnosis.count", count=len(items), total=B) \
                if len(items) > 1 else ""
            msg = msg if msg.endswith((".", ")", "!", "?")) else msg + "."
            out.append(Diagnosis(part.key, code, messages.text(
                "diagnosis.structural", title=codes.title(code), count=count, message=msg)
                + _advice_suffix(code, part, n), codes.step(code)))
    return out


def not_symmetric(part: Part, got, tol) -> list[Diagnosis]:
    asym = [s for s, y in enumerate(got) if y is not None and _err(y, y.T) > tol[s]]
    if not asym:
        return []
    s = asym[0]
    return [Diagnosis(part.key, "not_symmetric", messages.text(
        "diagnosis.not_symmetric", title=codes.title("not_symmetric"), count=len(asym),
        total=part.samples, error=f"{_err(got[s], got[s].T):.3g}",
        advice=codes.advice("not_symmetric")), codes.step("not_symmetric"))]


def _advice_suffix(code, part, n):
    text = codes.advice(code, expected=shape_words(part, n))
    return f" {text[0].upper()}{text[1:]}" if text else ""


def _fit(part, ev, v, got, expected, numeric, failing, scale, tol):
    """(samples the mistaken model `v` reproduces, median error ratio on the failing ones),
    or None when it cannot be evaluated or does not show on the failing samples."""
    try:
        val = ev.value(v)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None                     # this mistaken model cannot be evaluated here
    if val is None or not np.all(np.isfinite(val[numeric])):
        return None
    tol_v = part.atol + part.rtol * np.maximum(scale, np.abs(val.reshape(len(val), -1)).max(axis=1))
    if not any(_err(val[s], expected[s]) > tol[s] for s in failing):
        return None                     # this mistake does not show on these samples
    ok = {s for s in numeric if _err(got[s], val[s]) <= tol_v[s]}
    return ok, float(np.median([_err(got[s], val[s]) / tol_v[s] for s in failing]))


def explain(part, robot, ev, expected, got, failing, scale, tol, catalogue) -> list[Diagnosis]:
    """The mistaken model that reproduces the failing samples, else where the values differ."""
    numeric = [s for s, y in enumerate(got) if y is not None]
    best, best_agree, closest, closest_err = None, -1, None, np.inf
    for v in catalogue:
        fit = _fit(part, ev, v, got, expected, numeric, failing, scale, tol)
        if fit is None:
            continue
        ok, med = fit
        covers = sum(s in ok for s in failing)
        if covers >= EXPLAINS * len(failing) and len(ok) >= EXPLAINS * len(numeric) \
                and len(ok) > best_agree:
            best, best_agree = v, len(ok)
        if med < closest_err:
            closest, closest_err = v, med
    if best is not None:
        return [_mistake(part, robot, code, best, best_agree) for code in best.codes]
    ref_err = float(np.median([_err(got[s], expected[s]) / tol[s] for s in failing]))
    return [_mismatch(part, robot, expected, got, failing, tol,
                      closest if closest_err < ref_err / 100 else None)]


def _mistake(part, robot, code, variant, agree) -> Diagnosis:
    fmt = {}
    if code == "dh_convention":
        std = robot.kind == "dh"
        fmt = {"convention": messages.text("dh.standard" if std else "dh.modified"),
               "formula": "Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)" if std else
               "Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)"}
    return Diagnosis(part.key, code, messages.text(
        "diagnosis.match", title=codes.title(code), label=messages.variant_label(variant, robot),
        agree=agree, total=part.samples, advice=codes.advice(code, **fmt)), codes.step(code))


def _mismatch(part, robot, expected, got, failing, tol, nearest) -> Diagnosis:
    where = localise(part, expected, got, failing, tol)
    msg = messages.text("diagnosis.mismatch", title=codes.title("mismatch"), count=len(failing),
                        total=part.samples, where=where, advice=codes.advice("mismatch"))
    if nearest is not None:
        msg += messages.text("diagnosis.nearest", label=messages.variant_label(nearest, robot),
                             codes=", ".join(nearest.codes))
    return Diagnosis(part.key, "mismatch", msg, codes.step("mismatch"))


def localise(part, expected, got, failing, tol) -> str:
    """Which entries differ in most failing samples, named by joint."""
    with np.errstate(over="ignore", invalid="ignore"):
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


def point_to_the_pieces(parts):
    """τ, q̈ and the Euler step are built from M, C and G: when they match no known mistake,
    say what the parts for M, C and G found."""
    found = [(messages.part_name(p.key, p.name), d.code) for p in parts if p.key in PIECES
             for d in p.diagnoses if d.code != "mismatch"]
    if not found:
        return
    hint = messages.text("diagnosis.fix_pieces", found="; ".join(
        messages.text("diagnosis.piece", part=name, code=code) for name, code in found))
    for p in parts:
        if p.key in BUILT_FROM_PIECES:
            for d in p.diagnoses:
                if d.code == "mismatch":
                    d.message += hint
