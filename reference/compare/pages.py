"""compare.md and compare.html: the verdict first, then the tables it rests on."""
from __future__ import annotations

import base64
from html import escape

import numpy as np

from reference.report.render_html import CSS


def _g(x, digits=4):
    return f"{x:.{digits}g}"


def sections(data: dict) -> list[tuple[str, tuple[list, list], str]]:
    """(heading, (header, rows), text) of every table, shared by Markdown and HTML."""
    m, k = data["match"], data["kinematics"]
    out = []
    out.append(("Differences, ranked", (
        ["rank", "what", "changes τ", "regressor sees it", "effect on M", "C", "G", "τ"],
        [[d["rank"], d["text"], "yes" if d["changes_tau"] else "no",
          {True: "yes", False: "no", None: "—"}[d["regressor_visible"]],
          *(f"{d['effect'][q]:.2e}" for q in ("M", "C", "G", "tau"))] for d in data["differences"]]),
        "Each difference alone, applied to A: the largest change it makes to M, C, G and τ over the "
        "sampled states, relative to the largest entry of A's. 'Regressor sees it': whether the change "
        "of the ten inertial parameters has a component on the identifiable (base) parameters "
        f"({data['dynamics']['base_parameters']} of {data['dynamics']['parameters']} for A)."))
    fd = k["first_difference"]
    first = ("none: every axis agrees at every sampled state" if fd is None else
             f"'{fd['joint']}' ({', '.join(fd['kinds'])}): up to {_g(np.degrees(fd['angle']))}° and "
             f"{_g(fd['distance'] * 1e3)} mm away over the states")
    out.append(("Joints and axes", (
        ["A", "B", "type", "sign", "offset (q_B − q_A)", "world: max angle °", "world: max distance mm",
         "on its parent: angle °", "on its parent: distance mm", "differs"],
        [[j["joint"], j["joint_b"], j["type"], "+" if j["sign"] > 0 else "−",
          (_g(j["offset"] if abs(j["offset"]) > 1e-12 else 0.0, 6) + (" rad" if j["type"] == "revolute" else " m")
           + ("" if j["offset_determined"] else " (not fixed)")),
          _g(np.degrees(j["world_angle"]), 3), _g(j["world_distance"] * 1e3, 3),
          _g(np.degrees(j["local_angle"]), 3), _g(j["local_distance"] * 1e3, 3),
          ", ".join(j["differs"]) or "—"] for j in k["joints"]]),
        f"Joints matched {m['how']}. Axes compared as lines in A's base frame at {k['states']} states "
        f"(B at q_B = sign·q_A + offset), after aligning B's base on A's (a turn of "
        f"{_g(np.degrees(m['alignment']['rotation_rad']))}°, a shift of "
        f"{_g(m['alignment']['translation_m'] * 1e3)} mm). First joint whose axis differs: {first}."
        + (" " + " ".join(m["notes"]) if m["notes"] else "")))
    out.append(("Links, in the world at the matched zero", (
        ["link A", "link B", "mass A kg", "mass B kg", "COM A m", "COM B m", "Δ COM on the link mm",
         "max |ΔI_c| kg·m²"],
        [[l["link"], l["link_b"], _g(l["mass"][0], 6), _g(l["mass"][1], 6),
          " ".join(_g(x, 5) for x in l["com"][0]), " ".join(_g(x, 5) for x in l["com"][1]),
          _g(l["d_com"] * 1e3, 3), _g(l["d_inertia"], 3)] for l in data["links"]]),
        f"{m['link_frames_differ']} of {data['dof']} link frames differ between the two files (a DH frame and a "
        "URDF link frame of one body, say): each link is compared in a frame placed alike on both, and shown "
        "in the world at q = 0 of A."))
    o = data["dynamics"]["overall"]
    out.append(("All differences together", (
        ["", "M", "C", "G", "τ"],
        [["max |B − A| / max |A|", *(f"{o[q]:.2e}" for q in ("M", "C", "G", "tau"))]]),
        f"A and B (joints matched, zeros and signs absorbed) over {data['samples']} states: q uniform in "
        f"A's limits, q̇ and q̈ standard normal, seed {data['seed']}; tolerance {data['tolerance']:g}."))
    return out


def summary(data: dict) -> list[tuple[str, str]]:
    a, b = data["a"], data["b"]
    return [("A", f"{a['name']} ({a['kind']}, {a['file']})"), ("B", f"{b['name']} ({b['kind']}, {b['file']})"),
            ("joints", str(data["dof"])), ("samples", str(data["samples"])),
            ("elapsed", f"{data['elapsed_s']:.2f} s")]


def _cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def markdown(data: dict) -> str:
    v = data["verdict"]
    out = [f"# lagdyn compare: {data['a']['name']} vs {data['b']['name']} — {v['status']}", "", v["text"], ""]
    out += [f"- **{k}**: {val}" for k, val in summary(data)] + [""]
    for heading, (header, rows), text in sections(data):
        out += [f"## {heading}", "", text, ""]
        if rows:
            out += ["| " + " | ".join(_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
            out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
        else:
            out.append("(none)")
        out.append("")
    out += ["## Reproduce", "", "```bash", data["command"], "```", "",
            "The picture of both chains is in compare.html beside this file.", ""]
    return "\n".join(out)


def _table(header, rows) -> str:
    head = "".join(f"<th>{escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def html(data: dict, png: bytes | None) -> str:
    v = data["verdict"]
    cls = "FAIL" if v["status"] == "different" else "PASS"
    title = f"lagdyn compare: {data['a']['name']} vs {data['b']['name']}"
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{escape(title)} — {escape(v['status'])}</title>", f"<style>{CSS}</style></head><body>",
           f'<h1>{escape(title)} — <span class="{cls}">{escape(v["status"])}</span></h1>',
           f"<p>{escape(v['text'])}</p>", _table(["", ""], summary(data))]
    if png:
        uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        cap = ("Both chains at a few states (A solid, B dashed, after matching the joints and aligning "
               "the bases): joint axes as short segments, centres of mass as dots.")
        out.append(f'<figure><img alt="{escape(cap)}" src="{uri}"><figcaption>{escape(cap)}</figcaption></figure>')
    for heading, (header, rows), text in sections(data):
        out += [f"<h2>{escape(heading)}</h2>", f"<p>{escape(text)}</p>", _table(header, rows) if rows else "<p>(none)</p>"]
    out += [f"<h2>Reproduce</h2><pre>{escape(data['command'])}</pre>", "</body></html>"]
    return "\n".join(out)
