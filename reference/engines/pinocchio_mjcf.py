"""What Pinocchio's MJCF parser (`pinocchio.buildModelFromMJCF`, 4.1) reads differently from
MuJoCo, so that the Pinocchio engine refuses such a file with the reason instead of judging lagdyn
against a model it misread. Each entry was found comparing Pinocchio, MuJoCo and lagdyn on the
same file; tests/test_mjcf.py shows every one (Pinocchio disagrees with both, or drops joints).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")


def gap(path) -> str | None:
    """None if Pinocchio reads the MJCF file as MuJoCo does (as far as is known), else why not."""
    try:
        root = ET.parse(Path(path)).getroot()
    except (OSError, ET.ParseError):
        return None                                  # Pinocchio's own error says it
    comp = {}
    for c in root.iter("compiler"):
        comp.update(c.attrib)
    if root.find(".//include") is not None:
        return "<include>: Pinocchio drops an included body and fails on an included <default>"
    if root.find(".//frame") is not None:
        return "<frame>: Pinocchio ignores it, with the bodies it holds"
    seq = comp.get("eulerseq", "xyz")
    if seq != seq.lower() and any(el.get("euler") for el in root.iter()):
        return f"eulerseq=\"{seq}\": Pinocchio reads fixed (upper-case) axes as moving ones"
    if comp.get("angle", "degree") == "degree" and any(el.get("axisangle") for el in root.iter()):
        return "axisangle in degrees: Pinocchio takes the angle as radians"
    for el in root.iter():
        if el.get("axisangle"):
            axis = [float(x) for x in el.get("axisangle").split()[:3]]
            if abs(sum(a * a for a in axis) - 1) > 1e-12:
                return "axisangle with an axis of length ≠ 1: Pinocchio does not normalise it"
    lo, hi = (float(x) for x in comp.get("inertiagrouprange", "0 5").split()[:2])
    if any(not lo <= float(g.get("group", "0")) <= hi for g in root.iter("geom")):
        return "a geom outside inertiagrouprange: Pinocchio counts every geom's inertia"
    if any(el.get("childclass") == "main" or el.get("class") == "main" for el in root.iter()):
        return "class \"main\" named: Pinocchio's parser fails on it"
    for body in root.iter("body"):
        if len(body.findall("joint")) > 1:
            return f"body '{body.get('name', '(unnamed)')}' has several joints: Pinocchio makes one composite joint"
    world = root.find("worldbody")
    tops = world.findall("body") if world is not None else []
    if len(tops) > 1:
        return "several bodies under <worldbody>: Pinocchio keeps one tree"
    if tops and not tops[0].findall("joint") and any(tops[0].get(k) for k in ORIENTATIONS):
        return "the welded top body is turned: Pinocchio drops its orientation"
    return None
