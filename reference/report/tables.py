"""The report's tables as (title, header, rows of strings), built once from report.json's
content and written out by render_md and render_html alike."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

QUANTITY_NAMES = {"M": "M(q)", "C": "C(q, q̇)", "G": "G(q)", "tau": "τ", "J": "J(q)"}


def num(x, fmt=".3g") -> str:
    return "—" if x is None else format(x, fmt)


def vec(v, fmt=".4g") -> str:
    return "—" if v is None else "[" + ", ".join(format(float(x), fmt) for x in v) + "]"


def verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def summary(data: dict) -> list[tuple[str, str]]:
    return [("robot", data["robot"]), ("file", data["file"]), ("degrees of freedom", str(data["dof"])),
            ("samples", str(data["samples"])), ("seed", str(data["seed"])),
            ("tolerance", f"{data['tolerance']:g} (relative to the quantity's scale)"),
            ("verdict", verdict(data["pass"]))]


def engines(data: dict):
    header = ["engine", "version", "loaded", "what it parsed", "warnings / error"]
    rows = []
    for name, e in data["engines"].items():
        notes = "; ".join(e["warnings"]) or "—"
        if not e["loaded"]:
            notes = e["error"]
        rows.append([name, e["version"] or "—", "yes" if e["loaded"] else "no", e["source"] or "—", notes])
    return header, rows


def verdicts(data: dict):
    """One row per route and quantity of lagdyn: who is the odd one out, and the pairs behind it."""
    header = ["route", "quantity", "verdict", "pairs that agree", "pairs that disagree"]
    rows = []
    for route, per in data["verdicts"].items():
        for k, v in per.items():
            yes = [p for p, ok in v["agree"].items() if ok]
            no = [p for p, ok in v["agree"].items() if not ok]
            rows.append([ROUTE_NAMES.get(route, route), QUANTITY_NAMES.get(k, k),
                         ("PASS: " if v["kind"] == "agree" else "FAIL: ") + _verdict_text(v, data["notes"]),
                         ", ".join(yes) or "—", ", ".join(no) or "—"])
    return header, rows


ROUTE_NAMES = {"lagdyn": "fast path", "lagrange_euler": "literal L1–L10", "newton_euler": "Newton–Euler"}


def _verdict_text(v: dict, notes: list[dict]) -> str:
    """The verdict in words, its cause replaced by the number of the note that gives it."""
    for i, note in enumerate(notes, 1):
        if v.get("cause") and note["text"].endswith(v["cause"]):
            return v["text"].replace(v["cause"], f"note {i}")
    return v["text"]


def notes(data: dict):
    header = ["#", "note", "rows it concerns"]
    return header, [[str(i), n["text"], "; ".join(n["rows"])] for i, n in enumerate(data["notes"], 1)]


def comparisons(quantities: dict, joint_names: list[str], notes_: list[dict] = ()):
    """One row per quantity and engine; a failing row's note by its number in Notes."""
    header = ["quantity", "engine", "max abs", "max rel", "median rel", "worst entry", "worst sample", "result"]
    numbers = {n["text"]: i for i, n in enumerate(notes_, 1)}
    rows = []
    for k, per_engine in quantities.items():
        for name, r in per_engine.items():
            w = r.get("worst") or {}
            note = r["note"]
            if note.startswith(f"{name} could not load the robot"):
                note = f"{name} could not load the robot (see Engines)"
            elif note in numbers:
                note = f"note {numbers[note]}"
            rows.append([QUANTITY_NAMES.get(k, k), name, num(r["max_abs"]), num(r["max_rel"]),
                         num(r["median_rel"]), _entry(k, w.get("index"), joint_names),
                         "—" if w.get("sample") is None else str(w["sample"]),
                         verdict(r["pass"]) + (f": {note}" if not r["pass"] and note else "")])
    return header, rows


def _entry(k, index, names) -> str:
    if index is None:
        return "—"
    if k == "J":
        return f"({index[0]}, {index[1]})"
    return "(" + ", ".join(f"{i} {names[i]}" for i in index) + ")"


def worst_states(quantities: dict):
    """Where the worst case of each row is: the state that reproduces it."""
    header = ["quantity", "engine", "q", "q̇", "q̈", "lagdyn", "engine value"]
    rows = []
    for k, per_engine in quantities.items():
        for name, r in per_engine.items():
            w = r.get("worst")
            if not w or w.get("index") is None:
                continue
            rows.append([QUANTITY_NAMES.get(k, k), name, vec(w["q"]), vec(w["qd"]), vec(w["qdd"]),
                         num(w.get("value"), ".17g"), num(w.get("reference"), ".17g")])
    return header, rows


def checks(data: dict):
    header = ["check", "samples", "measured", "bound", "result"]
    rows = [[c["what"], str(c["samples"]), c["detail"], num(c["bound"]), verdict(c["pass"])]
            for c in data["checks"].values()]
    return header, rows


def joints(data: dict):
    m = data["model"]
    has_dh = any(j["dh"] for j in m["joints"])
    header = ["#", "joint", "type", "parent", "limits", "axis"] + (["DH row (SI)"] if has_dh else [])
    rows = []
    for i, j in enumerate(m["joints"]):
        row = [str(i), j["name"], j["type"], j["parent"], vec(j["limits"]), vec(j["axis"], ".3g")]
        if has_dh:
            row.append(", ".join(f"{k}={_short(v)}" for k, v in (j["dh"] or {}).items()))
        rows.append(row)
    return header, rows


def _short(v):
    return format(v, ".4g") if isinstance(v, float) else str(v)


def inertias(data: dict):
    header = ["#", "link", "mass (kg)", "COM in frame i (m)", "inertia about COM: ixx iyy izz ixy ixz iyz (kg·m²)"]
    rows = []
    for i, l in enumerate(data["model"]["links"]):
        I = np.asarray(l["inertia"])
        six = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        rows.append([str(i), l["name"], num(l["mass"], ".5g"), vec(l["com"]), vec(six, ".4g")])
    return header, rows


def versions(data: dict):
    return ["package", "version"], [[k, v or "not installed"] for k, v in data["versions"].items()]


class Section(NamedTuple):
    """One section of the report: `key` names it (the pictures go after FIGURES_AFTER)."""
    key: str
    heading: str
    table: tuple
    text: str


FIGURES_AFTER = "lagdyn"            # the pictures right after lagdyn's fast path vs the engines


def sections(data: dict) -> list[Section]:
    """The report's sections with a table, in reading order."""
    out = [Section("engine_list", "Engines", engines(data), "")]
    if data["verdicts"]:
        out.append(Section("verdicts", "Verdicts: who is the odd one out", verdicts(data),
                           "From lagdyn's row against each engine and the engines' rows against each other: "
                           "the one that disagrees with all the others, which agree among themselves."))
    if data["notes"]:
        out.append(Section("notes", "Notes", notes(data), "What an engine changed in the model: the likely "
                           "cause of the failing rows named, each said once."))
    out.append(Section("lagdyn", "lagdyn vs the engines",
                       comparisons(data["quantities"], data["joint_names"], data["notes"]),
                       "The fast batched path of lagdyn on every sample."))
    for name, route in data["routes"].items():
        out.append(Section(name, route["label"],
                           comparisons(route["quantities"], data["joint_names"], data["notes"]),
                           f"{route['samples']} samples."))
    out.append(Section("worst", "Where the worst cases are", worst_states(data["quantities"]),
                       "Entry (i, j) and state of the largest error of each lagdyn row (the state rounded "
                       "here; in full in report.json, `worst`)."))
    out.append(Section("checks", "Physical checks", checks(data), "On lagdyn's model."))
    out.append(Section("joints", "The model as read: joints", joints(data), ""))
    out.append(Section("inertias", "The model as read: inertial parameters", inertias(data), ""))
    if data["nonfinite"]:
        out.append(Section("nonfinite", "Values that were not finite", nonfinite(data),
                           "Written as null in report.json."))
    return out


def nonfinite(data: dict):
    return ["where in report.json", "value"], [[x["path"], x["value"]] for x in data["nonfinite"]]
