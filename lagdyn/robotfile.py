"""Robot files (`robots/*.yaml`): a DH or modified-DH table with link inertias, written by hand.

The format is documented in robots/README.md. Every mistake raises `RobotFileError` naming the
file, the joint and the field.

This is the one reader of robot files. `parse_content` checks a parsed file and returns its
`RobotFileContent`: the rows as written, every numeric field kept as its expression tree (a
number is a one-node tree) next to its floating-point value, angles flagged by the file's unit.
Both models are built from it: `build_robot` makes the numeric `Robot` (floats), and
`lagdyn.closed_form.exact` the exact SymPy model (rationals, π, symbols). A new field is read
in `parse_content` (`_RobotFileReader`) into the content, and used by the two builders.

Hostile files are refused in one line, never with a traceback or a hang (robots/README.md,
*Limits*): the file's size, the YAML nesting depth, the size of the document once aliases are
expanded, the digits of an integer, and the magnitude of every value are bounded before any of
them is used, and no message echoes more than a few dozen characters of a value.
"""
from __future__ import annotations

import ast
import keyword
import math
import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from . import transforms as tf
from .errors import RobotFileError, shown
from .expr import RESERVED, ExprError, fold, parse
from .model import Joint, Link, Robot, from_pseudo_inertia, pseudo_inertia

TOP_FIELDS = {"name", "convention", "angles", "gravity", "base", "parameters", "joints",
              "allow_nonphysical", "description", "source", "notes"}
JOINT_FIELDS = {"name", "type", "theta", "d", "a", "alpha", "limits", "link", "notes"}
LINK_FIELDS = {"name", "mass", "com", "inertia", "pseudo_inertia", "notes"}
INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
DEFAULT_LIMITS = {"revolute": (-math.pi, math.pi), "prismatic": (0.0, 1.0)}

# Limits on what a robot file may hold (robots/README.md, "Limits")
MAX_FILE_BYTES = 4 * 2 ** 20       # a 10 000-joint table is about 1.5 MB
MAX_DEPTH = 64                     # YAML nesting; a robot file needs 6 (libyaml stops at 1000)
MAX_NODES = 1_000_000              # YAML nodes once aliases are expanded (10 000 joints: ~300 000)
MAX_INT_DIGITS = 30                # a longer integer is no SI quantity of a robot
MAX_MAGNITUDE = 1e12               # |value| of every numeric field, SI (see the README)
MAX_JOINTS = 10_000


# -- YAML, read with limits ------------------------------------------------------------------

class _Loader(yaml.CSafeLoader if yaml.__with_libyaml__ else yaml.SafeLoader):
    """Safe YAML that refuses a key given twice in one mapping (plain YAML keeps the last
    silently) and integers too long to be a quantity (Python refuses > 4300 digits itself)."""


def _mapping_without_duplicates(loader, node, deep=False):
    seen = set()
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key '{shown(key)}'",
                                                    key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep)


def _bounded_int(loader, node):
    digits = sum(c.isalnum() for c in str(node.value))
    if digits > MAX_INT_DIGITS:
        raise yaml.constructor.ConstructorError(
            None, None, f"an integer of {digits} digits (at most {MAX_INT_DIGITS})", node.start_mark)
    return yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_duplicates)
_Loader.add_constructor("tag:yaml.org,2002:int", _bounded_int)


class _TooBig(Exception):
    def __init__(self, where: str, message: str):
        self.where, self.message = where, message


def _check_events(text: str) -> None:
    """Nesting depth from the event stream (no recursion, so no depth is too deep to check).
    libyaml refuses more than 1000 levels itself, and PyYAML builds objects without recursion
    from its nodes; the pure-Python composer recurses, so without libyaml it is checked first."""
    if yaml.__with_libyaml__:
        return
    depth = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, (yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise _TooBig(f"line {event.start_mark.line + 1}",
                              f"nested more than {MAX_DEPTH} levels deep")
        elif isinstance(event, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1


def _check_expansion(root) -> None:
    """The number of nodes of the document with every alias expanded (an alias bomb of a
    kilobyte expands to 10⁹), counted once per distinct node; a recursive alias is refused."""
    size: dict[int, int] = {}
    stack = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in size and not done:
            if size[id(node)] < 0:
                raise _TooBig(f"line {node.start_mark.line + 1}", "a recursive alias (a value "
                              "that contains itself)")
            continue
        kids = ([x for kv in node.value for x in kv] if isinstance(node, yaml.MappingNode)
                else node.value if isinstance(node, yaml.SequenceNode) else [])
        if not done:
            size[id(node)] = -1                       # in progress
            stack.append((node, True))
            stack.extend((k, False) for k in kids)
        else:
            size[id(node)] = 1 + sum(size[id(k)] for k in kids)
            if size[id(node)] > MAX_NODES:
                raise _TooBig(f"line {node.start_mark.line + 1}", f"more than {MAX_NODES} values "
                              "once its aliases are expanded (an alias bomb?)")


def read_yaml(path, max_bytes: int = MAX_FILE_BYTES):
    """The YAML document of `path`, read within the limits above; RobotFileError otherwise."""
    path = Path(path)
    file = str(path)
    try:
        with path.open("rb") as f:
            raw = f.read(max_bytes + 1)
    except OSError as e:
        raise RobotFileError(file, "", f"cannot read file ({e.strerror})") from None
    if len(raw) > max_bytes:
        raise RobotFileError(file, "", f"file larger than {max_bytes // 2 ** 20} MiB: "
                             "not a robot file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise RobotFileError(file, "", f"not UTF-8 text (byte {e.start})") from None
    try:
        _check_events(text)
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            if "&" in text:                 # no anchor, no alias: nothing expands
                _check_expansion(node)
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except _TooBig as e:
        raise RobotFileError(file, e.where, e.message) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else ""
        problem = "; ".join(x for x in (getattr(e, "context", None), getattr(e, "problem", None))
                            if x) or str(e)
        raise RobotFileError(file, where, f"not valid YAML ({shown(problem)})") from None
    except (ValueError, OverflowError, RecursionError, MemoryError) as e:   # inside PyYAML
        raise RobotFileError(file, "", f"cannot read the YAML ({shown(type(e).__name__)}: "
                             f"{shown(str(e))})") from None


# -- the content: what the file says, exactly -------------------------------------------------

@dataclass(frozen=True)
class Value:
    """One numeric field as written: its expression tree (a number is an `ast.Constant`) and its
    value in floating point, before any unit (an angle in degrees is still in degrees)."""
    tree: ast.expr
    value: float

    @staticmethod
    def of(x: float) -> "Value":
        return Value(ast.Constant(x), float(x))


ZERO = Value.of(0)


@dataclass(frozen=True)
class LinkRow:
    name: str
    mass: Value | None = None                       # with com and inertia, or
    com: tuple[Value, ...] = (ZERO, ZERO, ZERO)     # frame i
    inertia: tuple[tuple[Value, ...], ...] = ((ZERO,) * 3,) * 3    # about the COM, 3x3
    pseudo_inertia: tuple[tuple[Value, ...], ...] | None = None    # 4x4, instead of the above


@dataclass(frozen=True)
class JointRow:
    name: str
    type: str                                       # "revolute" | "prismatic"
    theta: Value                                    # angle
    d: Value
    a: Value
    alpha: Value                                    # angle
    limits: tuple[Value, Value] | None              # angles for a revolute joint
    link: LinkRow


@dataclass(frozen=True)
class RobotFileContent:
    """A robot file's content, checked: numbers as exact as the file wrote them."""
    file: str
    name: str
    convention: str                                 # "dh" | "mdh"
    degrees: bool                                   # angles: deg
    parameters: dict                                # name -> Value, in the file's order
    gravity: tuple[Value, Value, Value]
    base_xyz: tuple[Value, Value, Value]
    base_rpy: tuple[Value, Value, Value]            # angles
    allow_nonphysical: bool
    joints: tuple[JointRow, ...]


_CONTENTS: dict[int, RobotFileContent] = {}


def content_of(robot: Robot) -> RobotFileContent | None:
    """The content a robot was built from by `load_robot_file`, if it still is that robot."""
    return _CONTENTS.get(id(robot))


def load_robot_file(path) -> Robot:
    content = parse_content(read_yaml(path), str(path))
    robot = build_robot(content)
    try:                                    # remember what it was built from, while it lives
        weakref.finalize(robot, _CONTENTS.pop, id(robot), None)
        _CONTENTS[id(robot)] = content
    except TypeError:                       # a Robot that takes no weak references
        pass
    return robot


def robot_from_dict(data, file: str = "<robot>") -> Robot:
    return build_robot(parse_content(data, file))


def read_content(path) -> RobotFileContent:
    return parse_content(read_yaml(path), str(path))


def parse_content(data, file: str = "<robot>") -> RobotFileContent:
    """The checked content of a robot file (parsed YAML): RobotFileError on any mistake."""
    return _RobotFileReader(file).content(data)


class _RobotFileReader:
    def __init__(self, file: str):
        self.file = file
        self.names: dict[str, float] = {}

    def fail(self, where: str, message: str):
        raise RobotFileError(self.file, where, message)

    # -- generic fields ------------------------------------------------------------
    def check_fields(self, d, allowed, where, required=()):
        if not isinstance(d, dict):
            self.fail(where, f"expected a mapping, got {type(d).__name__}")
        for k in d:
            if k not in allowed:
                self.fail(f"{where}.{shown(k)}" if where else shown(k),
                          f"unknown field (expected one of: {', '.join(sorted(allowed))})")
        for k in required:
            if k not in d:
                self.fail(where, f"missing required field '{k}'")

    def string(self, v, where) -> str:
        if not isinstance(v, str) or not v.strip():
            self.fail(where, f"expected a non-empty string, got {shown(v)}")
        return v

    def value(self, v, where, bound: float | None = MAX_MAGNITUDE) -> Value:
        """A numeric field: a number, a parameter name or an expression; finite, |x| ≤ bound."""
        if isinstance(v, bool) or v is None:
            self.fail(where, f"expected a number, parameter name or expression, got {shown(v)}")
        if isinstance(v, int):
            tree = ast.Constant(v)
        elif isinstance(v, float):
            tree = ast.Constant(float(v))
        elif isinstance(v, str):
            try:
                tree = parse(v)
            except ExprError as e:
                self.fail(where, str(e))
        else:
            self.fail(where, f"expected a number, got {type(v).__name__}")
        try:
            x = float(fold(tree, self.names, text=v if isinstance(v, str) else repr(v)))
        except ExprError as e:
            self.fail(where, str(e))
        except OverflowError:
            self.fail(where, f"{shown(v)} is too large for a floating-point number")
        if not math.isfinite(x):
            self.fail(where, f"expected a finite number, got {shown(v)}")
        if bound is not None and abs(x) > bound:
            self.fail(where, f"|{x:.3g}| exceeds {bound:.0e}, the largest magnitude a robot file "
                      "may hold (robots/README.md, Limits)")
        return Value(tree, x)

    def vector(self, v, n, where) -> tuple[Value, ...]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            self.fail(where, f"expected a list of {n} numbers, got {shown(v)}")
        return tuple(self.value(x, f"{where}[{k}]") for k, x in enumerate(v))

    def matrix(self, v, n, where) -> tuple[tuple[Value, ...], ...]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            self.fail(where, f"expected a {n}x{n} matrix (a list of {n} rows)")
        return tuple(self.vector(r, n, f"{where}[{k}]") for k, r in enumerate(v))

    # -- the file ------------------------------------------------------------------
    def content(self, data) -> RobotFileContent:
        if data is None:
            self.fail("", "file is empty")
        self.check_fields(data, TOP_FIELDS, "", required=("name", "joints"))
        name = self.string(data["name"], "name").strip()
        conv = data.get("convention", "dh")
        if conv not in ("dh", "mdh"):
            self.fail("convention", f"expected 'dh' or 'mdh', got {shown(conv)}")
        angles = data.get("angles", "rad")
        if angles not in ("deg", "rad"):
            self.fail("angles", f"expected 'deg' or 'rad', got {shown(angles)}")
        params = data.get("parameters") or {}
        if not isinstance(params, dict):
            self.fail("parameters", "expected a mapping of name: value")
        values = {}
        for k, v in params.items():          # later parameters may use earlier ones
            if not isinstance(k, str) or not k.isidentifier() or keyword.iskeyword(k):
                self.fail(f"parameters.{shown(k)}", "expected an identifier as parameter name")
            if k in RESERVED:
                self.fail(f"parameters.{k}", f"'{k}' is a built-in constant or function of "
                          "expressions; choose another name")
            values[k] = self.value(v, f"parameters.{shown(k)}", bound=None)
            self.names[k] = values[k].value
        gravity = self.vector(data.get("gravity", [0, 0, -9.81]), 3, "gravity")
        xyz, rpy = (ZERO,) * 3, (ZERO,) * 3
        if "base" in data:
            b = data["base"]
            self.check_fields(b, {"xyz", "rpy"}, "base")
            xyz = self.vector(b.get("xyz", [0, 0, 0]), 3, "base.xyz")
            rpy = self.vector(b.get("rpy", [0, 0, 0]), 3, "base.rpy")
        allow = data.get("allow_nonphysical", False)
        if not isinstance(allow, bool):
            self.fail("allow_nonphysical", f"expected true or false, got {shown(allow)}")
        rows = data["joints"]
        if not isinstance(rows, list) or not rows:
            self.fail("joints", "expected a non-empty list of joints")
        if len(rows) > MAX_JOINTS:
            self.fail("joints", f"{len(rows)} joints: at most {MAX_JOINTS}")
        joints, names = [], set()
        for i, row in enumerate(rows):
            j = self.joint(row, i)
            if j.name in names:
                self.fail(f"joints[{i}].name", f"duplicate joint name '{shown(j.name)}'")
            names.add(j.name)
            joints.append(j)
        return RobotFileContent(file=self.file, name=name, convention=conv, degrees=angles == "deg",
                           parameters=values, gravity=gravity, base_xyz=xyz, base_rpy=rpy,
                           allow_nonphysical=allow, joints=tuple(joints))

    def joint(self, row, i) -> JointRow:
        where = f"joints[{i}]"
        if isinstance(row, dict) and isinstance(row.get("name"), str) and row["name"]:
            where = f"joint '{shown(row['name'])}'"      # name the joint as soon as we can
        self.check_fields(row, JOINT_FIELDS, where, required=("type", "link"))
        name = self.string(row.get("name", f"joint{i + 1}"), f"{where}.name")
        kind = row["type"]
        if kind not in ("revolute", "prismatic"):
            self.fail(f"{where}.type", f"expected 'revolute' or 'prismatic', got {shown(kind)}")
        lim = None
        if "limits" in row:
            lim = self.vector(row["limits"], 2, f"{where}.limits")
            if not lim[0].value < lim[1].value:
                self.fail(f"{where}.limits", "expected [lower, upper] with lower < upper, got "
                          f"[{lim[0].value:g}, {lim[1].value:g}]")
        return JointRow(name=name, type=kind,
                        theta=self.value(row.get("theta", 0), f"{where}.theta"),
                        d=self.value(row.get("d", 0), f"{where}.d"),
                        a=self.value(row.get("a", 0), f"{where}.a"),
                        alpha=self.value(row.get("alpha", 0), f"{where}.alpha"),
                        limits=lim, link=self.link(row["link"], f"{where}.link", name))

    def link(self, d, where, joint_name) -> LinkRow:
        self.check_fields(d, LINK_FIELDS, where)
        name = self.string(d.get("name", f"link_{joint_name}"), f"{where}.name")
        if "pseudo_inertia" in d:
            if any(k in d for k in ("mass", "com", "inertia")):
                self.fail(where, "give either pseudo_inertia or mass/com/inertia, not both")
            return LinkRow(name=name, pseudo_inertia=self.matrix(d["pseudo_inertia"], 4,
                                                                 f"{where}.pseudo_inertia"))
        if "mass" not in d:
            self.fail(where, "missing required field 'mass' (or give pseudo_inertia)")
        mass = self.value(d["mass"], f"{where}.mass")
        if mass.value < 0:
            self.fail(f"{where}.mass", f"expected a mass >= 0, got {mass.value:g}")
        com = self.vector(d.get("com", [0, 0, 0]), 3, f"{where}.com")
        return LinkRow(name=name, mass=mass, com=com,
                       inertia=self.inertia(d.get("inertia"), f"{where}.inertia"))

    def inertia(self, v, where):
        if v is None:
            return ((ZERO,) * 3,) * 3
        if isinstance(v, dict):
            for k in v:
                if k not in INERTIA_KEYS:
                    self.fail(f"{where}.{shown(k)}", f"unknown field (expected {', '.join(INERTIA_KEYS)})")
            x = {k: self.value(v.get(k, 0), f"{where}.{k}") for k in INERTIA_KEYS}
            return ((x["ixx"], x["ixy"], x["ixz"]),
                    (x["ixy"], x["iyy"], x["iyz"]),
                    (x["ixz"], x["iyz"], x["izz"]))
        I = self.matrix(v, 3, where)
        if not _symmetric(floats(I)):
            self.fail(where, "expected a symmetric 3x3 matrix")
        return I


# -- the numeric robot ----------------------------------------------------------------------

def floats(values) -> np.ndarray:
    """The floating-point values of a Value, or a vector or matrix of them."""
    if isinstance(values, Value):
        return np.float64(values.value)
    return np.array([[x.value for x in r] if isinstance(r, tuple) else r.value for r in values],
                    dtype=float)


def build_robot(content: RobotFileContent) -> Robot:
    """The numeric Robot of a robot file's content (floats, SI, radians)."""
    unit = math.pi / 180 if content.degrees else 1.0
    fail = _RobotFileReader(content.file).fail
    g = floats(content.gravity)
    base = tf.pose(floats(content.base_xyz), floats(content.base_rpy) * unit)
    joints, links, warnings = [], [], []
    for i, row in enumerate(content.joints):
        where = f"joint '{shown(row.name)}'"
        theta, alpha = row.theta.value * unit, row.alpha.value * unit
        d, a = row.d.value, row.a.value
        pre, post = tf.dh_placement(content.convention, theta, d, a, alpha)
        if row.limits is None:
            lim = DEFAULT_LIMITS[row.type]
        else:
            lim = tuple(floats(row.limits) * (unit if row.type == "revolute" else 1.0))
        joints.append(Joint(name=row.name, type=row.type, parent=i - 1, pre=pre,
                            axis=np.array([0, 0, 1.0]), post=post,
                            limits=(float(lim[0]), float(lim[1])),
                            dh={"theta": theta, "d": d, "a": a, "alpha": alpha}))
        links.append(_link(row.link, f"{where}.link", content.allow_nonphysical, warnings, fail))
    return Robot(name=content.name, joints=joints, links=links, g=g, base=base, source=content.file,
                 kind=content.convention, parameters={k: v.value for k, v in content.parameters.items()},
                 warnings=warnings)


def _link(row: LinkRow, where, allow, warnings, fail) -> Link:
    problem = ""
    if row.pseudo_inertia is not None:
        J = floats(row.pseudo_inertia)
        if not _symmetric(J):
            fail(f"{where}.pseudo_inertia", "expected a symmetric 4x4 matrix")
        if J[3, 3] < 0:
            fail(f"{where}.pseudo_inertia", f"J[4][4] is the mass: expected >= 0, got {J[3, 3]:g}")
        if J[3, 3] == 0 and abs(J).max() > 0:
            fail(f"{where}.pseudo_inertia", "a link with zero mass must have J = 0")
        eig = np.linalg.eigvalsh(J)
        if eig.min() < -1e-9 * max(1e-12, abs(eig).max()):
            problem = f"pseudo_inertia is not positive semidefinite (eigenvalues {_fmt(eig)})"
        mass, com, inertia = from_pseudo_inertia(J)
    else:
        mass, com, inertia = row.mass.value, floats(row.com), floats(row.inertia)
    problem = problem or physical_problem(mass, com, inertia)
    if problem:
        if not allow:
            fail(where, f"{problem} (set allow_nonphysical: true to accept it)")
        warnings.append(f"{where}: {problem}")
    return Link(name=str(row.name), mass=float(mass), com=com, inertia=inertia)


def _symmetric(A) -> bool:
    return bool(np.allclose(A, A.T, rtol=0, atol=1e-12 * max(1.0, abs(A).max())))


def physical_problem(mass, com, inertia) -> str:
    """'' if (mass, com, inertia) is a physically possible rigid body, else what is wrong.
    The values must be finite and at most MAX_MAGNITUDE-sized (the loaders see to it)."""
    if mass < 0:
        return f"mass {mass:g} < 0"
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    scale = max(1e-12, abs(eig).max())
    if eig.min() < -1e-9 * scale:
        return f"inertia is not positive semidefinite (principal moments {_fmt(eig)})"
    a, b, c = eig
    if a + b < c - 1e-9 * scale:
        return (f"principal moments {_fmt(eig)} break the triangle inequality "
                f"({a:.6g} + {b:.6g} < {c:.6g})")
    if mass == 0 and scale > 1e-12:
        return "a massless link has a non-zero inertia"
    J = pseudo_inertia(mass, com, inertia)
    if np.linalg.eigvalsh(J).min() < -1e-9 * max(1e-12, abs(J).max()):
        return "pseudo-inertia J is not positive semidefinite"
    return ""


def _fmt(v) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"
