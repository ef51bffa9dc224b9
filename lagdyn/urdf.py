"""URDF arms: fixed-base chains and trees of revolute, continuous and prismatic joints.

Fixed joints are merged into their parent (their link's inertia lumped into it, their placement
folded into the next joint's `pre`). Joints are numbered depth first, a link's child joints in
file order. MuJoCo numbers them the same way; Pinocchio (through urdfdom) takes a link's child
joints in alphabetical order of their names, so on a tree (baxter) its joint order differs and
the two are compared joint by joint name. On a chain all three orders agree.
Floating and planar joints are refused: lagdyn models fixed-base arms.
"""
from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
import xml.parsers.expat
from pathlib import Path

import numpy as np

from . import transforms as tf
from .errors import RobotFileError, shown
from .model import Joint, Link, Robot
from .description import immobile_joints
from .robotfile import MAX_JOINTS, MAX_MAGNITUDE, physical_problem

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
MAX_FILE_BYTES = 16 * 2 ** 20       # the largest example-robot-data URDF is 0.2 MB
MAX_ELEMENTS = 20 * MAX_JOINTS       # a link or joint takes a handful of elements
_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")    # an XML Schema double, finite


def load_urdf(path, gravity=(0.0, 0.0, -9.81)) -> Robot:
    path = Path(path)
    file = str(path)
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)) or np.abs(g).max() > MAX_MAGNITUDE:
        raise RobotFileError(file, "gravity", f"expected 3 finite numbers of magnitude at most "
                             f"{MAX_MAGNITUDE:.0e}, got {shown(gravity)}")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise RobotFileError(file, "", f"cannot read file ({e.strerror})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise RobotFileError(file, "", f"file larger than {MAX_FILE_BYTES // 2 ** 20} MiB: "
                             "not a URDF of an arm")
    _check_xml(raw, file)
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as e:
        raise RobotFileError(file, f"line {e.position[0]}", f"not valid XML ({shown(str(e))})") from None
    if root.tag != "robot":
        raise RobotFileError(file, f"<{shown(root.tag)}>", "expected a <robot> root element")
    return _Builder(file, root, g).build()


class _Refused(Exception):
    pass


def _check_xml(raw: bytes, file: str) -> None:
    """Refuse what a URDF never needs and an attacker uses: a document type declaration (DTD),
    and with it every entity (internal ones are the billion-laughs bomb, external ones read other
    files), and more elements than any arm has. Checked by expat before the tree is built."""
    parser = xml.parsers.expat.ParserCreate()
    count = [0]

    def doctype(*_):
        raise _Refused("a document type declaration (<!DOCTYPE ...>): a URDF needs none, and "
                       "entities are not allowed")

    def element(*_):
        count[0] += 1
        if count[0] > MAX_ELEMENTS:
            raise _Refused(f"more than {MAX_ELEMENTS} XML elements")

    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = doctype
    parser.StartElementHandler = element
    try:
        parser.Parse(raw, True)
    except _Refused as e:
        raise RobotFileError(file, f"line {parser.CurrentLineNumber}", str(e)) from None
    except xml.parsers.expat.ExpatError as e:
        raise RobotFileError(file, f"line {e.lineno}", f"not valid XML ({shown(str(e))})") from None


def _floats(text, n, file, where, default=None, bound=MAX_MAGNITUDE):
    what = "a number" if n == 1 else f"{n} numbers"
    if text is None:
        if default is None:
            raise RobotFileError(file, where, f"missing (expected {what})")
        return np.array(default, dtype=float)
    words = text.split()
    if not all(_NUMBER.fullmatch(w) for w in words[:n + 1]):
        if any(w.lower().lstrip("+-") in ("nan", "inf", "infinity") for w in words[:n + 1]):
            finite = "a finite number" if n == 1 else f"{n} finite numbers"
            raise RobotFileError(file, where, f"expected {finite}, got '{shown(text)}'")
        raise RobotFileError(file, where, f"expected {what}, got '{shown(text)}'")
    v = np.array([float(x) for x in words[:n + 1]])
    if v.size != n or not np.all(np.isfinite(v)):
        finite = "a finite number" if n == 1 else f"{n} finite numbers"
        raise RobotFileError(file, where, f"expected {finite}, got '{shown(text)}'")
    if bound is not None and np.abs(v).max() > bound:
        raise RobotFileError(file, where, f"'{shown(text)}' exceeds {bound:.0e}, the largest "
                             "magnitude lagdyn accepts (robots/README.md, Limits)")
    return v


def _one(el, tag, file, where):
    """The <tag> child of `el`, or None; a second one is an error (URDF readers differ on which
    they take)."""
    found = el.findall(tag) if el is not None else []
    if len(found) > 1:
        raise RobotFileError(file, where, f"<{tag}> given {len(found)} times (expected at most once)")
    return found[0] if found else None


def _origin(el, file, where) -> np.ndarray:
    o = _one(el, "origin", file, where)
    if o is None:
        return np.eye(4)
    return tf.pose(_floats(o.get("xyz"), 3, file, f"{where}<origin xyz>", (0, 0, 0)),
                   _floats(o.get("rpy"), 3, file, f"{where}<origin rpy>", (0, 0, 0)))


class _Builder:
    def __init__(self, file, root, g):
        self.file, self.root, self.g = file, root, g
        self.warnings: list[str] = []

    def fail(self, where, msg):
        raise RobotFileError(self.file, where, msg)

    def one(self, el, tag, where):
        return _one(el, tag, self.file, where)

    def inertial(self, link_el):
        """(mass, com, inertia about COM) of a <link> in its own frame."""
        name = shown(link_el.get("name"))
        el = self.one(link_el, "inertial", f"link '{name}'")
        if el is None:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        where = f"link '{name}' <inertial>"
        m_el = self.one(el, "mass", where)
        mass = float(_floats(m_el.get("value") if m_el is not None else None, 1, self.file,
                             f"{where}<mass value>")[0])
        if mass < 0:
            self.fail(f"{where}<mass>", f"expected a mass >= 0, got {mass:g}")
        T = _origin(el, self.file, where)
        i_el = self.one(el, "inertia", where)
        I = np.zeros((3, 3))
        if i_el is not None:
            x = {k: float(_floats(i_el.get(k, "0"), 1, self.file, f"{where}<inertia {k}>")[0])
                 for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
            I = np.array([[x["ixx"], x["ixy"], x["ixz"]], [x["ixy"], x["iyy"], x["iyz"]],
                          [x["ixz"], x["iyz"], x["izz"]]])
        R = T[:3, :3]
        return mass, T[:3, 3], R @ I @ R.T

    def build(self) -> Robot:
        file, root = self.file, self.root
        links = {}
        for el in root.findall("link"):
            n = el.get("name")
            if not n:
                self.fail("<link>", "a link without a name")
            if n in links:
                self.fail(f"link '{shown(n)}'", "defined twice")
            links[n] = el
        children: dict[str, list] = {}
        child_of = {}
        joint_names = set()
        for el in root.findall("joint"):
            jn, jt = el.get("name"), el.get("type")
            if not jn:
                self.fail("<joint>", "a joint without a name")
            where = f"joint '{shown(jn)}'"
            if jn in joint_names:
                self.fail(where, "defined twice")
            joint_names.add(jn)
            p, c = self.one(el, "parent", where), self.one(el, "child", where)
            if p is None or c is None:
                self.fail(where, "expected <parent link=...> and <child link=...>")
            p, c = p.get("link"), c.get("link")
            for ln in (p, c):
                if ln not in links:
                    self.fail(where, f"names link '{shown(ln)}', which the file does not define")
            if jt in ("floating", "planar"):
                self.fail(where, f"type '{jt}' is not supported: lagdyn models fixed-base "
                          "arms (revolute, continuous, prismatic and fixed joints)")
            if jt not in MOVING and jt != "fixed":
                self.fail(where, f"unknown joint type '{shown(jt)}'")
            if c in child_of:
                self.fail(where, f"link '{shown(c)}' has two parents (a closed loop)")
            for tag in ("origin", "axis", "limit", "mimic"):
                self.one(el, tag, where)
            child_of[c] = el
            children.setdefault(p, []).append(el)
        roots = [n for n in links if n not in child_of]
        if len(roots) != 1:
            self.fail("<robot>", f"expected one root link, found {len(roots)}: "
                      f"{shown([shown(r) for r in roots[:5]])}")
        self.joints: list[Joint] = []
        self.body: list[list] = []           # per moving joint: list of (T in frame i, link el)
        seen = self.walk(roots[0], links, children)
        if len(seen) < len(links):           # every link has a parent, so these form a cycle
            lost = [n for n in links if n not in seen]
            self.fail("<robot>", f"{len(lost)} links are not connected to the root link "
                      f"'{shown(roots[0])}' (their joints form a cycle): "
                      f"{shown([shown(n) for n in lost[:5]])}")
        if not self.joints:
            self.fail("<robot>", "no revolute, continuous or prismatic joint: nothing moves")
        if len(self.joints) > MAX_JOINTS:
            self.fail("<robot>", f"{len(self.joints)} moving joints: at most {MAX_JOINTS}")
        out_links = [self.lump(i) for i in range(len(self.joints))]
        self.warnings += immobile_joints(self.joints, out_links)
        name = root.get("name") or Path(file).stem
        return Robot(name=name, joints=self.joints, links=out_links, g=self.g.copy(),
                     source=file, kind="urdf", warnings=self.warnings)

    def walk(self, root, links, children) -> set[str]:
        """Number the moving joints depth first, a link's child joints in file order (with an
        explicit stack: a chain of any length). Returns the links reached."""
        seen = set()
        stack = [(None, root, -1, np.eye(4))]   # (joint to number first, or None; link; ...)
        while stack:
            el, link, parent, T_parent = stack.pop()
            if el is not None:                # a joint is numbered when its turn comes
                link, parent, T_parent = self.joint(el, parent, T_parent)
            seen.add(link)
            if parent >= 0:
                self.body[parent].append((T_parent, links[link]))
            for j in reversed(children.get(link, [])):      # the first child joint on top
                stack.append((j, None, parent, T_parent))
        return seen

    def joint(self, el, parent, T_parent):
        """The stack entry for the child link of joint `el`; a moving joint is numbered now."""
        jn, jt = el.get("name"), el.get("type")
        where = f"joint '{shown(jn)}'"
        child = el.find("child").get("link")
        T = T_parent @ _origin(el, self.file, where)
        if jt == "fixed":
            return child, parent, T
        axis_el = el.find("axis")
        axis = _floats(axis_el.get("xyz") if axis_el is not None else None,
                       3, self.file, f"{where} <axis xyz>", (1, 0, 0))
        norm = np.linalg.norm(axis)
        if norm == 0:
            self.fail(f"{where} <axis xyz>", "expected a non-zero axis")
        if el.find("mimic") is not None:
            self.warnings.append(f"{where} mimics another joint: loaded as an "
                                 "independent joint, as Pinocchio and MuJoCo do by default")
        self.joints.append(Joint(name=jn, type=MOVING[jt], parent=parent, pre=T, axis=axis / norm,
                                 post=np.eye(4), limits=self.limits(el, jt), dh=None))
        self.body.append([])
        return child, len(self.joints) - 1, np.eye(4)

    def limits(self, el, jt):
        lim = el.find("limit")
        unlimited = (-math.pi, math.pi) if MOVING[jt] == "revolute" else (-1.0, 1.0)
        if jt == "continuous" or lim is None:
            return unlimited
        where = f"joint '{shown(el.get('name'))}' <limit"
        lo = float(_floats(lim.get("lower", "0"), 1, self.file, f"{where} lower>", bound=None)[0])
        hi = float(_floats(lim.get("upper", "0"), 1, self.file, f"{where} upper>", bound=None)[0])
        if not lo < hi:      # URDF leaves limits 0 0 for "not given"
            return unlimited
        if max(abs(lo), abs(hi)) > MAX_MAGNITUDE:
            if jt == "prismatic":
                self.fail(f"{where}>", f"[{lo:.3g}, {hi:.3g}] m exceeds ±{MAX_MAGNITUDE:.0e}, the "
                          "largest magnitude lagdyn accepts (robots/README.md, Limits)")
            self.warnings.append(f"{where}> [{lo:.3g}, {hi:.3g}] rad: taken as unlimited, "
                                 "sampled in [-pi, pi]")
            return unlimited
        return (lo, hi)

    def lump(self, i) -> Link:
        """One rigid body from the URDF links fused into moving joint i's frame."""
        m_tot, first, mc = 0.0, [], np.zeros(3)
        parts = []
        for T, el in self.body[i]:
            m, c, I = self.inertial(el)
            problem = physical_problem(m, c, I)
            if problem:
                self.warnings.append(f"link '{shown(el.get('name'))}': {problem}")
            if el.find("inertial") is None and el.find("visual") is not None:
                self.warnings.append(f"link '{shown(el.get('name'))}' has geometry but no <inertial>: "
                                     "lagdyn takes it as massless")
            R, p = T[:3, :3], T[:3, 3]
            parts.append((m, R @ c + p, R @ I @ R.T))
            first.append(el.get("name"))
            m_tot += m
            mc += m * (R @ c + p)
        com = mc / m_tot if m_tot > 0 else np.zeros(3)
        I = np.zeros((3, 3))
        for m, c, Ic in parts:       # parallel-axis theorem to the common COM
            r = c - com
            I += Ic + m * (r @ r * np.eye(3) - np.outer(r, r))
        return Link(name=first[0], mass=m_tot, com=com, inertia=I)

