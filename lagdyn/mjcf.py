"""MJCF (MuJoCo's XML) arms: the subset fixed-base arms use, read without MuJoCo.

What is read, with MuJoCo's meaning (docs/formats.md lists it, and what is refused):
- `<worldbody>`'s body tree; `<frame>` elements (pose and childclass for what they hold).
- `hinge` and `slide` joints: `axis`, `pos`, `range`, `ref`; several joints in one body move in
  sequence, each relative to the previous (MuJoCo's mj_kinematics). `free` and `ball` joints are
  refused, as floating URDF joints are.
- Poses by `pos` and one of `quat`, `axisangle`, `euler`, `xyaxes`, `zaxis`, with the compiler's
  `angle` (degrees unless `angle="radian"`: MuJoCo's default) and `eulerseq`.
- `<inertial>` (`pos`, orientation, `mass`, `diaginertia` or `fullinertia`); where a body has
  none (or `inertiafromgeom="true"`), the inertia of its primitive geoms (sphere, capsule,
  cylinder, box, ellipsoid; `density` or `mass`; `pos`, orientation, `fromto`; groups within
  `inertiagrouprange`) with MuJoCo's formulas. Mesh-derived inertia is refused.
- `<default>` classes (nested), `class` and `childclass`; `<include>` (a path relative to the
  main file's folder, else to the including file's, as MuJoCo 4 resolves it); `<option gravity>`
  and `<flag gravity="disable">`.

Bodies without a joint are welded to their parent and lumped into it, as the URDF loader
lumps fixed joints. Two placements are kept as written so that `lagdyn export`'s MJCF reads
back to the same numbers: a single jointless body at the top of the world body becomes
`robot.base`, and a moving body holding nothing but one welded body gets that body's frame as
its link frame (the exporter's "<joint>_frame" pattern).

Joint `ref` (the joint value at which the body has its written pose, MuJoCo's qpos0) is folded
into the joint's placement: q stays MuJoCo's qpos. `springref`, `stiffness`, `damping`,
`armature` and `frictionloss` are passive or actuator terms, not part of M, C, G: they are
ignored, with a warning where they are non-zero.
Hostile input (huge files, deep nesting, entity declarations, include loops) is refused with
one line, like every other mistake (`RobotFileError` naming file, element and field).
"""
from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from . import transforms as tf
from .errors import RobotFileError
from .model import Joint, Link, Robot
from .description import immobile_joints
from .robotfile import physical_problem

MAX_FILE_BYTES = 16 * 2 ** 20          # one file
MAX_TOTAL_BYTES = 64 * 2 ** 20         # the model with all its includes
MAX_DEPTH = 200                        # element nesting (a 200-body chain is far beyond any arm)
MAX_INCLUDE_DEPTH = 16
MAX_FILES = 256
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
DEFAULT_DENSITY = 1000.0               # kg/m³, MuJoCo's geom density
DEFAULT_LIMITS = {"hinge": (-math.pi, math.pi), "slide": (-1.0, 1.0)}
PRIMITIVES = ("sphere", "capsule", "cylinder", "box", "ellipsoid")
ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
# compiler attributes that change the inertias MuJoCo uses: refused unless left at their default
REFUSED_COMPILER = {"balanceinertia": ("false",), "boundmass": ("0",), "boundinertia": ("0",),
                    "settotalmass": ("-1",), "coordinate": ("local",), "exactmeshinertia": None}
UNSUPPORTED_IN_BODY = ("composite", "flexcomp", "replicate", "attach", "plugin")


def load_mjcf(path) -> Robot:
    """A fixed-base arm from an MJCF file (kind "mjcf", source the file)."""
    with np.errstate(over="ignore", invalid="ignore"):    # an overflow is refused, by name, below
        return _MjcfReader(Path(path)).robot()


# -- numbers and rotations ------------------------------------------------------------------
def _quat_matrix(q) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _axis_angle_quat(axis, angle) -> np.ndarray:
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * np.asarray(axis, float)])


def _quat_mul(a, b) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _transform(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


class _MjcfReader:
    def __init__(self, path: Path):
        self.main = path
        self.files_read: list[Path] = []
        self.total = 0
        self.origin: dict[int, str] = {}        # id(element) -> the file it was read from
        self.warnings: list[str] = []

    # -- errors ---------------------------------------------------------------------------
    def fail(self, el, where, msg):
        file = self.origin.get(id(el), str(self.main)) if el is not None else str(self.main)
        raise RobotFileError(file, where, msg)

    # -- reading the XML, includes expanded -------------------------------------------------
    def parse(self, path: Path, stack: tuple, el_for_error=None, where="") -> ET.Element:
        file = str(path)
        resolved = path.resolve()
        if resolved in stack:
            self.fail(el_for_error, where, f"include loop: '{path}' includes itself "
                      f"(through {' -> '.join(p.name for p in stack)})")
        if resolved in self.files_read:
            self.fail(el_for_error, where, f"'{path}' is included twice (MuJoCo refuses a repeated include)")
        if len(stack) > MAX_INCLUDE_DEPTH:
            self.fail(el_for_error, where, f"includes nested deeper than {MAX_INCLUDE_DEPTH} files")
        if len(self.files_read) >= MAX_FILES:
            self.fail(el_for_error, where, f"more than {MAX_FILES} included files")
        try:
            size = path.stat().st_size
            if size > MAX_FILE_BYTES:
                raise RobotFileError(file, "", f"file of {size} bytes is larger than the "
                                     f"{MAX_FILE_BYTES // 2 ** 20} MiB an MJCF arm needs")
            data = path.read_bytes()
        except OSError as e:
            if el_for_error is not None:
                self.fail(el_for_error, where, f"cannot read included file '{path}' ({e.strerror})")
            raise RobotFileError(file, "", f"cannot read file ({e.strerror})") from None
        self.total += len(data)
        if self.total > MAX_TOTAL_BYTES:
            raise RobotFileError(file, "", f"the model with its includes exceeds {MAX_TOTAL_BYTES // 2 ** 20} MiB")
        if b"<!ENTITY" in data or b"<!DOCTYPE" in data:
            raise RobotFileError(file, "", "DOCTYPE/ENTITY declarations are not MJCF (refused)")
        try:
            root = ET.fromstring(data)
        except ET.ParseError as e:
            raise RobotFileError(file, f"line {e.position[0]}", f"not valid XML ({e})") from None
        self.files_read.append(resolved)
        self.check_depth(root, file)
        if root.tag != "mujoco":
            raise RobotFileError(file, f"<{root.tag}>", "expected a <mujoco> root element")
        for el in root.iter():
            self.origin[id(el)] = file
        self.expand(root, stack + (resolved,))
        return root

    @staticmethod
    def check_depth(root, file):
        todo = [(root, 1)]
        while todo:
            el, d = todo.pop()
            if d > MAX_DEPTH:
                raise RobotFileError(file, f"<{el.tag}>", f"elements nested deeper than {MAX_DEPTH} levels")
            todo.extend((c, d + 1) for c in el)

    def expand(self, root, stack):
        """Replace every <include file=...> by the children of the included <mujoco>."""
        todo = [root]
        while todo:
            parent = todo.pop()
            i = 0
            while i < len(parent):
                child = parent[i]
                if child.tag != "include":
                    todo.append(child)
                    i += 1
                    continue
                name = child.get("file")
                if not name:
                    self.fail(child, "<include>", "missing attribute 'file'")
                path = Path(name)
                if not path.is_absolute():      # MuJoCo: the main file's folder, else the includer's
                    path = self.main.parent / name
                    beside = Path(self.origin.get(id(child), str(self.main))).parent / name
                    if not path.exists() and beside.exists():
                        path = beside
                inc = self.parse(path, stack, child, f"<include file='{name}'>")
                parent.remove(child)
                for k, el in enumerate(list(inc)):
                    parent.insert(i + k, el)
                # the inserted elements are visited (their includes were expanded in parse)
                i += len(inc)

    # -- attributes ---------------------------------------------------------------------------
    def floats(self, el, attrs, key, n, where, default=None, at_least=None):
        """Attribute `key` of the element's resolved attributes `attrs` as n finite numbers."""
        text = attrs.get(key)
        if text is None:
            return None if default is None else np.array(default, float)
        try:
            v = np.array([float(x) for x in text.split()])
        except ValueError:
            self.fail(el, f"{where} {key}", f"expected {n} numbers, got '{text}'")
        if not (v.size == n or (at_least is not None and at_least <= v.size <= n)):
            self.fail(el, f"{where} {key}", f"expected {n} numbers, got '{text}'")
        if not np.all(np.isfinite(v)):
            self.fail(el, f"{where} {key}", f"expected finite numbers, got '{text}'")
        return v

    def angle(self, x):
        return x * (math.pi / 180.0) if self.degrees else x

    def rotation(self, el, attrs, where) -> np.ndarray:
        """The orientation given by one of quat, axisangle, euler, xyaxes, zaxis (3x3)."""
        given = [k for k in ORIENTATIONS if attrs.get(k) is not None]
        if len(given) > 1:
            self.fail(el, where, f"orientation given twice ({', '.join(given)}): MuJoCo allows one")
        if not given:
            return np.eye(3)
        k = given[0]
        if k == "quat":
            q = self.floats(el, attrs, k, 4, where)
            n = np.linalg.norm(q)
            if n < 1e-14:
                self.fail(el, f"{where} quat", "expected a non-zero quaternion")
            return _quat_matrix(q / n)
        if k == "axisangle":
            v = self.floats(el, attrs, k, 4, where)
            n = np.linalg.norm(v[:3])
            if n < 1e-14:
                self.fail(el, f"{where} axisangle", "expected a non-zero axis")
            return _quat_matrix(_axis_angle_quat(v[:3] / n, self.angle(v[3])))
        if k == "euler":
            v = self.floats(el, attrs, k, 3, where)
            q = np.array([1.0, 0, 0, 0])
            for axis, a in zip(self.eulerseq, v):
                e = np.zeros(3)
                e["xyz".index(axis.lower())] = 1.0
                dq = _axis_angle_quat(e, self.angle(a))
                q = _quat_mul(q, dq) if axis.islower() else _quat_mul(dq, q)   # moving / fixed axes
            return _quat_matrix(q)
        if k == "xyaxes":
            v = self.floats(el, attrs, k, 6, where)
            x, y = v[:3], v[3:]
            if np.linalg.norm(x) < 1e-14:
                self.fail(el, f"{where} xyaxes", "expected a non-zero x axis")
            x = x / np.linalg.norm(x)
            y = y - x * (x @ y)                        # Gram–Schmidt, as MuJoCo does
            if np.linalg.norm(y) < 1e-14:
                self.fail(el, f"{where} xyaxes", "the y axis is parallel to the x axis")
            y = y / np.linalg.norm(y)
            return np.column_stack([x, y, np.cross(x, y)])
        v = self.floats(el, attrs, k, 3, where)        # zaxis: least rotation taking z to v
        return self.z_to(el, v, f"{where} zaxis")

    def z_to(self, el, v, where) -> np.ndarray:
        n = np.linalg.norm(v)
        if n < 1e-14:
            self.fail(el, where, "expected a non-zero vector")
        v = v / n
        axis = np.cross([0.0, 0.0, 1.0], v)
        s = np.linalg.norm(axis)
        axis = np.array([1.0, 0, 0]) if s < 1e-10 else axis / s      # mjuu_z2quat
        return _quat_matrix(_axis_angle_quat(axis, math.atan2(s, v[2])))

    def pose(self, el, attrs, where) -> np.ndarray:
        return _transform(self.rotation(el, attrs, where), self.floats(el, attrs, "pos", 3, where, (0, 0, 0)))

    # -- defaults -------------------------------------------------------------------------------
    def read_defaults(self, root):
        """class name -> tag -> attributes, each class holding its parents' defaults."""
        self.defaults: dict[str, dict[str, dict]] = {"main": {}}
        self.default_parent: dict[str, str | None] = {"main": None}

        def visit(el, name, inherited):
            own = {t: dict(a) for t, a in inherited.items()}
            for child in el:
                if child.tag == "default":
                    continue
                own.setdefault(child.tag, {}).update(child.attrib)
            if name in self.defaults and name != "main":
                self.fail(el, f"<default class='{name}'>", "class defined twice")
            if name == "main":
                for t, a in own.items():
                    self.defaults["main"].setdefault(t, {}).update(a)
                own = self.defaults["main"]
            else:
                self.defaults[name] = own
            for child in el:
                if child.tag == "default":
                    cname = child.get("class")
                    if not cname:
                        self.fail(child, "<default>", "a nested default needs a 'class'")
                    visit(child, cname, own)

        for top in root.findall("default"):
            name = top.get("class", "main")
            if name != "main":
                self.fail(top, f"<default class='{name}'>", "the top-level default class must be 'main'")
            visit(top, "main", {})

    def attrs(self, el, childclass) -> dict:
        """An element's attributes over its class's defaults (class, else the childclass)."""
        cls = el.get("class") or childclass
        if cls not in self.defaults:
            self.fail(el, f"<{el.tag} {self.label(el)}> class", f"no default class '{cls}'")
        return {**self.defaults[cls].get(el.tag, {}), **el.attrib}

    @staticmethod
    def label(el) -> str:
        return f"'{el.get('name')}'" if el.get("name") else "(unnamed)"

    # -- the model ----------------------------------------------------------------------------------
    def robot(self) -> Robot:
        root = self.parse(self.main, ())
        self.check_depth(root, str(self.main))        # the whole model, includes in place
        comp = {}
        for c in root.findall("compiler"):
            comp.update(c.attrib)
        self.compiler_el = root.find("compiler")
        self.read_compiler(comp)
        self.read_defaults(root)
        g = np.array(DEFAULT_GRAVITY)
        for opt in root.findall("option"):
            g = self.floats(opt, opt.attrib, "gravity", 3, "<option>", g)
            for flag in opt.findall("flag"):
                if flag.get("gravity") == "disable":
                    g = np.zeros(3)
        worlds = root.findall("worldbody")
        if not worlds:
            self.fail(root, "<mujoco>", "no <worldbody>")
        self.joints: list[Joint] = []
        self.parts: list[list] = []             # per joint: (T in frame i, mass, com, inertia, name)
        self.link_names: list[str] = []
        self.body_count = 0
        self.names_seen: set[str] = set()
        base = np.eye(4)
        top = [el for w in worlds for el in w]
        bodies = [el for el in top if el.tag == "body"]
        if (len(bodies) == 1 and all(el.tag != "frame" for el in top)
                and not bodies[0].findall("joint") and not bodies[0].findall("freejoint")):
            b = bodies[0]           # a single welded body on top: the robot's base
            self.body_count += 1
            base = self.pose(b, b.attrib, f"body {self.label(b)}")
            cc = b.get("childclass", "main")
            self.check_class(b, cc)
            self.children(b, -1, np.eye(4), cc)
        else:
            for w in worlds:
                self.children(w, -1, np.eye(4), "main")
        if not self.joints:
            self.fail(root, "<worldbody>", "no hinge or slide joint: nothing moves")
        for j in self.joints:
            if not (np.all(np.isfinite(j.pre)) and np.all(np.isfinite(j.post))):
                raise RobotFileError(str(self.main), f"joint '{j.name}'",
                                     "placement out of range (not finite once computed)")
        if not np.all(np.isfinite(base)):
            raise RobotFileError(str(self.main), "<worldbody>", "base placement out of range")
        links = [self.lump(i) for i in range(len(self.joints))]
        self.warnings += immobile_joints(self.joints, links)
        return Robot(name=root.get("model") or self.main.stem, joints=self.joints, links=links,
                     g=g, base=base, source=str(self.main), kind="mjcf", warnings=self.warnings)

    def read_compiler(self, comp):
        el = self.compiler_el
        angle = comp.get("angle", "degree")
        if angle not in ("degree", "radian"):
            self.fail(el, "<compiler> angle", f"expected 'degree' or 'radian', got '{angle}'")
        self.degrees = angle == "degree"
        seq = comp.get("eulerseq", "xyz")
        if len(seq) != 3 or any(c not in "xyzXYZ" for c in seq):
            self.fail(el, "<compiler> eulerseq", f"expected three of x, y, z, X, Y, Z, got '{seq}'")
        self.eulerseq = seq
        ifg = comp.get("inertiafromgeom", "auto")
        if ifg not in ("auto", "true", "false"):
            self.fail(el, "<compiler> inertiafromgeom", f"expected auto, true or false, got '{ifg}'")
        self.inertiafromgeom = ifg
        gr = self.floats(el, comp, "inertiagrouprange", 2, "<compiler>", (0, 5))
        self.group_range = (int(gr[0]), int(gr[1]))
        for key, allowed in REFUSED_COMPILER.items():
            v = comp.get(key)
            if v is None:
                continue
            if allowed is None:
                continue        # only matters for meshes, which are refused anyway
            try:
                same = v in allowed or (allowed[0] not in ("false", "local") and float(v) == float(allowed[0]))
            except ValueError:
                same = False
            if not same:
                self.fail(el, f"<compiler> {key}", f"'{v}' changes the model's inertias or frames; "
                          f"lagdyn reads them as written (expected {allowed[0]})")

    def check_class(self, el, cls):
        if cls not in self.defaults:
            self.fail(el, f"<{el.tag} {self.label(el)}> childclass", f"no default class '{cls}'")

    def children(self, el, parent, T, childclass):
        """Visit the bodies under `el` (a body or frame placed at T in the frame of joint `parent`)."""
        for child in el:
            if child.tag == "body":
                self.body(child, parent, T, childclass)
            elif child.tag == "frame":
                cc = child.get("childclass", childclass)
                self.check_class(child, cc)
                Tf = T @ self.pose(child, child.attrib, "<frame>")
                for sub in child:
                    if sub.tag in ("joint", "freejoint"):
                        self.fail(sub, "<frame>", "a joint inside a <frame> (MuJoCo places joints in bodies)")
                self.children(child, parent, Tf, cc)

    def body(self, el, parent, T_parent, childclass):
        """A body placed at T_parent · pose in the frame of joint `parent` (-1: frame 0)."""
        self.body_count += 1
        name = el.get("name") or f"body{self.body_count}"
        where = f"body '{name}'"
        if el.get("name"):
            if name in self.names_seen:
                self.fail(el, where, "two bodies have this name")
            self.names_seen.add(name)
        cc = el.get("childclass", childclass)
        self.check_class(el, cc)
        for tag in UNSUPPORTED_IN_BODY:
            if el.find(tag) is not None:
                self.fail(el.find(tag), f"{where} <{tag}>", "not supported by lagdyn's MJCF reader")
        if el.find("freejoint") is not None:
            self.fail(el.find("freejoint"), f"{where} <freejoint>", "free joints are not supported: "
                      "lagdyn models fixed-base arms (hinge and slide joints)")
        gc = float(self.floats(el, el.attrib, "gravcomp", 1, where, (0,))[0])
        if gc != 0:
            self.warnings.append(f"{where}: gravcomp={gc:g} ignored (a passive force, not part of G)")
        T = T_parent @ self.pose(el, el.attrib, where)
        joints = el.findall("joint")
        if not joints:                       # welded to its parent: lumped into it
            if parent >= 0:
                self.own_parts(el, parent, T, cc, name)
            self.children(el, parent, T, cc)
            return
        pre = T
        for k, jel in enumerate(joints):
            a = self.attrs(jel, cc)
            jname = a.get("name") or f"joint{len(self.joints)}"
            jw = f"{where} <joint '{jname}'>"
            jtype = a.get("type", "hinge")
            if jtype in ("free", "ball"):
                self.fail(jel, f"{jw} type", f"'{jtype}' joints are not supported: lagdyn models "
                          "fixed-base arms (hinge and slide joints)")
            if jtype not in ("hinge", "slide"):
                self.fail(jel, f"{jw} type", f"expected hinge or slide, got '{jtype}'")
            if jname in (j.name for j in self.joints):
                self.fail(jel, jw, "two joints have this name")
            axis = self.floats(jel, a, "axis", 3, jw, (0, 0, 1))
            n = np.linalg.norm(axis)
            if n < 1e-14:
                self.fail(jel, f"{jw} axis", "expected a non-zero axis")
            if abs(n - 1) > 4e-16:                # a unit axis as written (export) stays as written
                axis = axis / n
            p = self.floats(jel, a, "pos", 3, jw, (0, 0, 0))
            unit = self.angle if jtype == "hinge" else (lambda x: x)
            ref = unit(float(self.floats(jel, a, "ref", 1, jw, (0,))[0]))
            kind = "revolute" if jtype == "hinge" else "prismatic"
            # MuJoCo moves the body by q − ref about the axis through p: Tr(p) exp(Q (q − ref)) Tr(−p)
            joint_pre = pre @ _transform(p=p) @ tf.motion(kind, axis, -ref)
            post = _transform(p=-p)
            self.joints.append(Joint(name=jname, type=kind, parent=parent, pre=joint_pre, axis=axis,
                                     post=post, limits=self.limits(jel, a, jw, jtype), dh=None))
            for key in ("stiffness", "damping", "armature", "frictionloss"):
                v = self.floats(jel, a, key, 1, jw, (0,))
                if float(v[0]) != 0:
                    self.warnings.append(f"{jw}: {key}={float(v[0]):g} ignored (not part of M, C, G)")
            self.parts.append([])
            self.link_names.append(name if k == len(joints) - 1 else f"{name}_{jname}")
            parent, pre = len(self.joints) - 1, np.eye(4)
        i = parent
        subs = [c for c in el if c.tag in ("body", "frame")]
        if (len(subs) == 1 and subs[0].tag == "body" and not subs[0].findall("joint")
                and not self.has_mass(el, cc)):
            # a moving body holding only one welded body: that body's frame is the link frame
            sub = subs[0]
            self.body_count += 1
            sname = sub.get("name") or f"body{self.body_count}"
            scc = sub.get("childclass", cc)
            self.check_class(sub, scc)
            j = self.joints[i]
            self.joints[i] = dataclasses.replace(j, post=j.post @ self.pose(sub, sub.attrib, f"body '{sname}'"))
            self.link_names[i] = sname
            self.own_parts(sub, i, np.eye(4), scc, sname)
            self.children(sub, i, np.eye(4), scc)
            return
        self.own_parts(el, i, np.eye(4), cc, name)
        self.children(el, i, np.eye(4), cc)

    def limits(self, el, a, where, jtype):
        r = self.floats(el, a, "range", 2, where)
        if r is None or a.get("limited") == "false":
            return DEFAULT_LIMITS[jtype]
        lo, hi = (self.angle(x) for x in r) if jtype == "hinge" else r
        if not lo < hi:
            if lo == hi == 0:          # MuJoCo's "no range"
                return DEFAULT_LIMITS[jtype]
            self.fail(el, f"{where} range", f"expected lower < upper, got '{a.get('range')}'")
        return (float(lo), float(hi))

    # -- inertia ----------------------------------------------------------------------------------
    def from_geoms(self, el) -> bool:
        return self.inertiafromgeom == "true" or (self.inertiafromgeom == "auto" and el.find("inertial") is None)

    def has_mass(self, el, cc) -> bool:
        if not self.from_geoms(el):
            inertial = el.find("inertial")
            if inertial is None:
                return False
            a = inertial.attrib
            numbers = " ".join(a.get(k, "0") for k in ("mass", "diaginertia", "fullinertia")).split()
            try:
                return any(float(x) != 0 for x in numbers)
            except ValueError:
                return True             # own_parts names the bad number
        return any(self.geom_in_range(g, cc) for g in self.geoms(el))

    @staticmethod
    def geoms(el):
        out, todo = [], [el]
        while todo:
            e = todo.pop()
            for c in e:
                if c.tag == "geom":
                    out.append(c)
                elif c.tag == "frame":
                    todo.append(c)
        return out

    def geom_in_range(self, g, cc):
        a = self.attrs(g, cc)
        group = float(self.floats(g, a, "group", 1, f"<geom {self.label(g)}>", (0,))[0])
        return self.group_range[0] <= group <= self.group_range[1]

    def own_parts(self, el, i, T, cc, name):
        """The body's own mass (inertial or geoms; not its children's) into link i, at T in frame i."""
        where = f"body '{name}'"
        if self.from_geoms(el):
            self.geom_parts(el, i, T, cc)
            return
        inertial = el.find("inertial")
        if inertial is None:
            return
        w = f"{where} <inertial>"
        a = inertial.attrib
        mass = self.floats(inertial, a, "mass", 1, w)
        if mass is None:
            self.fail(inertial, f"{w} mass", "missing (expected a number)")
        mass = float(mass[0])
        if mass < 0:
            self.fail(inertial, f"{w} mass", f"expected a mass >= 0, got {mass}")
        diag = self.floats(inertial, a, "diaginertia", 3, w)
        full = self.floats(inertial, a, "fullinertia", 6, w)
        if (diag is None) == (full is None):
            self.fail(inertial, w, "expected one of diaginertia or fullinertia")
        if full is not None:
            if any(a.get(k) is not None for k in ORIENTATIONS):
                self.fail(inertial, w, "fullinertia with an orientation (MuJoCo refuses the pair)")
            I = np.array([[full[0], full[3], full[4]], [full[3], full[1], full[5]], [full[4], full[5], full[2]]])
        else:
            I = np.diag(diag)
        P = self.pose(inertial, a, w)
        R = P[:3, :3]
        self.add(i, T, mass, P[:3, 3], R @ I @ R.T, f"{name}")

    def geom_parts(self, el, i, T, cc):
        """Mass and inertia of the primitive geoms of body `el` (in it or in its frames)."""
        for g in el:
            if g.tag == "frame":
                fcc = g.get("childclass", cc)
                self.check_class(g, fcc)
                self.geom_parts(g, i, T @ self.pose(g, g.attrib, "<frame>"), fcc)
                continue
            if g.tag != "geom":
                continue
            if self.geom_in_range(g, cc):
                self.geom(g, self.attrs(g, cc), i, T, cc)

    def geom(self, g, a, i, T, cc):
        where = f"<geom {self.label(g)}>"
        kind = a.get("type", "sphere")
        if a.get("mesh") is not None or kind == "mesh":
            self.fail(g, where, "inertia from a mesh geom is not supported: give its body an <inertial>")
        if kind not in PRIMITIVES:
            self.fail(g, f"{where} type", f"a '{kind}' geom in a moving body has no volume lagdyn "
                      f"can integrate (expected one of {', '.join(PRIMITIVES)}, or an <inertial>)")
        if a.get("shellinertia", "false") == "true":
            self.fail(g, f"{where} shellinertia", "shell inertia is not supported")
        size = self.floats(g, a, "size", 3, where, (0, 0, 0), at_least=1)
        # fewer than 3 sizes replace the first ones only: the rest stay the class's (MuJoCo)
        inherited = self.floats(g, self.defaults[g.get("class") or cc].get("geom", {}),
                                "size", 3, f"{where} (from its class)", (0, 0, 0), at_least=1)
        inherited = np.concatenate([inherited, np.zeros(3 - inherited.size)])
        size = np.concatenate([size, inherited[size.size:]])
        fromto = self.floats(g, a, "fromto", 6, where)
        if fromto is not None:
            if kind == "sphere":
                self.fail(g, f"{where} fromto", "fromto needs a capsule, cylinder, box or ellipsoid")
            a0, b0 = fromto[:3], fromto[3:]
            length = np.linalg.norm(b0 - a0)
            if kind in ("capsule", "cylinder"):
                size[1] = length / 2
            else:                       # box, ellipsoid: MuJoCo makes the cross-section square
                size[1], size[2] = size[0], length / 2
            if length < 1e-10:
                self.fail(g, f"{where} fromto", "the two points are too close (MuJoCo refuses it too)")
            P = _transform(self.z_to(g, b0 - a0, f"{where} fromto"), (a0 + b0) / 2)
        else:
            P = self.pose(g, a, where)
        need = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "ellipsoid": 3}[kind]
        if np.any(size[:need] <= 0):
            self.fail(g, f"{where} size", f"a {kind} needs {need} sizes > 0, got '{a.get('size')}'")
        V, unit = self.shape(kind, size)
        m = self.floats(g, a, "mass", 1, where)
        if m is not None:
            mass = float(m[0])
        else:
            rho = float(self.floats(g, a, "density", 1, where, (DEFAULT_DENSITY,))[0])
            mass = rho * V
        if mass < 0:
            self.fail(g, f"{where} mass", f"expected a mass >= 0, got {mass}")
        R = P[:3, :3]
        self.add(i, T, mass, P[:3, 3], R @ (mass * unit) @ R.T, self.link_names[i])

    @staticmethod
    def shape(kind, s):
        """(volume, inertia per unit mass about the centre, shape axes) — MuJoCo's formulas."""
        r = s[0]
        if kind == "sphere":
            return 4 / 3 * math.pi * r ** 3, np.eye(3) * (2 / 5 * r * r)
        if kind == "box":
            x, y, z = s
            return 8 * x * y * z, np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) / 3
        if kind == "ellipsoid":
            x, y, z = s
            return 4 / 3 * math.pi * x * y * z, np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) / 5
        H = 2 * s[1]                                   # cylinder length
        if kind == "cylinder":
            V = math.pi * r * r * H
            return V, np.diag([(3 * r * r + H * H) / 12, (3 * r * r + H * H) / 12, r * r / 2])
        # capsule: a cylinder and two hemispheres at its ends (MuJoCo's mjCGeom inertia)
        vc, vs = math.pi * r * r * H, 4 / 3 * math.pi * r ** 3
        ixx = vc * (3 * r * r + H * H) / 12 + vs * (2 * r * r / 5 + H * H / 4 + 3 * H * r / 8)
        izz = vc * r * r / 2 + vs * 2 * r * r / 5
        V = vc + vs
        return V, np.diag([ixx, ixx, izz]) / V

    def add(self, i, T, mass, com, inertia, name):
        R = T[:3, :3]
        self.parts[i].append((mass, R @ com + T[:3, 3], R @ inertia @ R.T, name))

    def lump(self, i) -> Link:
        """One rigid body from the parts fused into joint i's frame (parallel-axis theorem)."""
        parts = self.parts[i]
        m_tot = sum(p[0] for p in parts)
        com = sum((p[0] * p[1] for p in parts), np.zeros(3)) / m_tot if m_tot > 0 else np.zeros(3)
        I = np.zeros((3, 3))
        for m, c, Ic, _ in parts:
            r = c - com
            I += Ic + m * (r @ r * np.eye(3) - np.outer(r, r))
        if len(parts) == 1:
            com, I = parts[0][1], parts[0][2]        # one part: its numbers as read
        if not (math.isfinite(m_tot) and np.all(np.isfinite(com)) and np.all(np.isfinite(I))):
            raise RobotFileError(str(self.main), f"body '{self.link_names[i]}'",
                                 "mass or inertia out of range (not finite once computed)")
        problem = physical_problem(m_tot, com, I)
        if problem:
            self.warnings.append(f"body '{self.link_names[i]}': {problem}")
        return Link(name=self.link_names[i], mass=float(m_tot), com=com, inertia=I)

