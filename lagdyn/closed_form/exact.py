"""A robot's data as exact SymPy values: the joint placements and link pseudo-inertias of the
robot file, with the kept parameters as symbols and every other value an exact number.

Built from the `RobotFileContent` that `lagdyn.robotfile` read the robot from (the one reader of
robot files, so a new field is read in one place): its decimals become exact rationals
(0.4318 → 2159/5000), angles in degrees exact multiples of π (−90 → −π/2, so cos and sin
evaluate exactly), expression trees SymPy expressions over the parameters, folded by the same
`lagdyn.expr.fold` as the floats with the exact arithmetic below. A URDF, or a robot built in
memory, has no parameters: its numbers are taken from the `Robot` as they are (floats), and
only the joint variables are symbols.
"""
from __future__ import annotations

import ast
import keyword
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import sympy as sp

from .. import transforms as tf
from ..errors import RobotFileError, UsageError
from ..expr import Arithmetic, ExprError, fold
from ..model import Robot, joint_path
from ..robotfile import RobotFileContent, Value, content_of, read_content

SMALL_POWER = 64            # exact powers up to this exponent; beyond, floats (see _power)


def _power(a, b):
    """a ** b, exactly unless both are numbers and the exponent is not a small rational
    (1.0001 ** 1e6 is a finite float and a rational of millions of digits)."""
    if a.is_number and b.is_number and not (b.is_Rational and abs(b.p) <= SMALL_POWER
                                            and b.q <= SMALL_POWER):
        return sp.Float(float(a) ** float(b))
    return a ** b


def exact_number(x):
    """A float as the exact decimal it prints as (0.1 → 1/10); ints stay ints."""
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return sp.Integer(int(x))
    return sp.Rational(repr(float(x)))


# the robot-file expression language (lagdyn/expr.py) in exact arithmetic
EXACT = Arithmetic(
    number=exact_number,
    functions={"sqrt": sp.sqrt, "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "abs": sp.Abs,
               "radians": lambda x: x * sp.pi / 180, "degrees": lambda x: x * 180 / sp.pi},
    constants={"pi": sp.pi, "e": sp.E},
    binary={ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
            ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b, ast.Pow: _power})


class Exact:
    """The exact arithmetic of lagdyn.transforms (its transforms with SymPy values)."""
    cos, sin = staticmethod(sp.cos), staticmethod(sp.sin)

    @staticmethod
    def matrix(rows):
        return sp.Matrix(rows)


# names a joint symbol may not take (they would clash in printed formulas or generated code)
_RESERVED = {"g", "pi", "e", "E", "I", "S", "N", "O", "Q", "np", "numpy", "math", "q", "qd", "qdd",
             "params", "out", "tau"}


@dataclass
class ExactJoint:
    name: str                   # of its symbol: the joint's name, or q1, q2, ... (joint_symbol_name)
    type: str                   # "revolute" | "prismatic"
    parent: int
    pre: sp.Matrix              # 4x4, as Joint.pre
    axis: sp.Matrix             # 3x1 unit axis, as Joint.axis
    post: sp.Matrix             # 4x4, as Joint.post


@dataclass
class ExactRobot:
    name: str
    kind: str
    joints: list[ExactJoint]
    J: list[sp.Matrix]          # pseudo-inertia of link i in frame i (course step L5)
    g: sp.Matrix                # gravity in frame 0, 3x1
    base: sp.Matrix             # 4x4
    params: dict[str, sp.Symbol]             # kept parameters, by name
    values: dict[sp.Symbol, float]           # their values in the file
    exact: bool                 # True: numbers exact (robot file); False: floats (URDF, memory)
    warnings: list[str] = field(default_factory=list)

    @property
    def dof(self) -> int:
        return len(self.joints)

    def path(self, i: int) -> list[int]:
        """Joints from the base to joint i, base first (as Robot.path)."""
        return joint_path(self.joints, i)


def exact_robot(robot: Robot, keep=None) -> ExactRobot:
    """The robot's placements and pseudo-inertias with the parameters in `keep` as symbols.

    keep=None keeps every parameter of the robot file; `g` may be kept too (unless the file has a
    parameter of that name): gravity is then g times the file's gravity direction. A robot that
    does not come from a robot file has no parameters to keep, only `g`."""
    content, problem = content_of(robot), ""
    source = Path(robot.source) if robot.source else None
    if content is None and robot.kind in ("dh", "mdh") and source is not None and source.is_file() \
            and source.suffix.lower() in (".yaml", ".yml"):
        try:                          # a robot made by a copy: its file, through the same reader
            content = read_content(source)
        except RobotFileError as e:
            problem = f"it cannot be read again ({e.message})"
    from_file = content is not None or bool(problem)
    explicit = keep is not None
    if keep is None:
        keep = list(robot.parameters) if from_file else []
    keep = [str(k).strip() for k in keep if str(k).strip()]
    known = (set(robot.parameters) if from_file else set()) | {"g"}
    for k in keep:
        if k not in known:
            expected = ", ".join([p for p in robot.parameters if p in known] + ["g"])
            raise UsageError("--keep", f"'{k}' is not a parameter of {robot.name} "
                             f"(expected some of: {expected})")
    if not from_file:
        return _from_numbers(robot, keep)
    if content is not None:
        try:
            ex = _from_content(content, robot, keep)
            problem = _mismatch(ex, robot)
        except (ExprError, KeyError, ValueError, TypeError) as e:
            problem = f"it cannot be read exactly ({e})"
    if not problem:
        return ex
    if explicit and [k for k in keep if k != "g"]:
        raise RobotFileError(str(source), "", f"the file no longer matches the loaded robot "
                             f"({problem}); load it again")
    ex = _from_numbers(robot, [k for k in keep if k == "g"])
    ex.warnings.append(f"{source}: {problem}; numbers taken from the loaded robot")
    return ex


# -- exact values ----------------------------------------------------------------------------

def pseudo_inertia(mass, com, inertia) -> sp.Matrix:
    """J = [[Σ, m c], [m cᵀ, m]], Σ = ½ tr(I_o) 1 − I_o, I_o = I_c + m(|c|² 1 − c cᵀ) (as model.py)."""
    c = sp.Matrix(com)
    I_o = sp.Matrix(inertia) + mass * ((c.T * c)[0] * sp.eye(3) - c * c.T)
    J = sp.zeros(4, 4)
    J[:3, :3] = (I_o.trace() / 2 * sp.eye(3) - I_o).applyfunc(sp.expand)
    J[:3, 3] = (mass * c).applyfunc(sp.expand)
    J[3, :3] = J[:3, 3].T
    J[3, 3] = mass
    return J


def joint_symbol_name(name: str, i: int, taken: set[str]) -> str:
    """The joint's own name if it is a plain identifier free of clashes, else q1, q2, ..."""
    if name.isidentifier() and not keyword.iskeyword(name) and name not in taken \
            and name not in _RESERVED and not name.startswith("_") \
            and not name.endswith(("_dot", "_ddot")):
        return name
    k = f"q{i + 1}"
    while k in taken:
        k += "_"
    return k


# -- robot files: from the reader's content ------------------------------------------------

def _from_content(content: RobotFileContent, robot: Robot, keep) -> ExactRobot:
    names: dict[str, sp.Expr] = {}
    params, values = {}, {}
    for k, v in content.parameters.items():          # in order: later ones may use earlier ones
        if k in keep:
            params[k] = names[k] = sp.Symbol(k)
            values[params[k]] = float(v.value)
        else:
            names[k] = fold(v.tree, names, EXACT)

    def val(v: Value):
        return fold(v.tree, names, EXACT)

    def vals(vs):
        return [val(v) if isinstance(v, Value) else vals(v) for v in vs]

    unit = sp.pi / 180 if content.degrees else sp.Integer(1)
    g = sp.Matrix(vals(content.gravity))
    if "g" in keep and "g" not in params:
        params["g"] = g_sym = sp.Symbol("g")
        values[g_sym] = float(np.linalg.norm(robot.g))
        norm = sp.sqrt(sum(x ** 2 for x in g))
        g = g / norm * g_sym if norm != 0 else g
    base = tf.pose(vals(content.base_xyz), [x * unit for x in vals(content.base_rpy)], lib=Exact)
    joints, Js, taken = [], [], set(names) | {"g"}
    for i, row in enumerate(content.joints):
        pre, post = tf.dh_placement(content.convention, val(row.theta) * unit, val(row.d), val(row.a),
                                    val(row.alpha) * unit, lib=Exact)
        sym = joint_symbol_name(row.name, i, taken)
        taken.add(sym)
        joints.append(ExactJoint(name=sym, type=row.type, parent=i - 1, pre=pre,
                                 axis=sp.Matrix([0, 0, 1]), post=post))
        link = row.link
        if link.pseudo_inertia is not None:
            Js.append(sp.Matrix(vals(link.pseudo_inertia)))
        else:
            Js.append(pseudo_inertia(val(link.mass), vals(link.com), sp.Matrix(vals(link.inertia))))
    return ExactRobot(name=robot.name, kind=content.convention, joints=joints, J=Js, g=g, base=base,
                      params=params, values=values, exact=True)


def _mismatch(ex: ExactRobot, robot: Robot) -> str:
    """'' if the exact data, at the file's parameter values, is the loaded robot; else what differs."""
    def num(M):
        return np.array(M.subs(ex.values).evalf(), dtype=float)

    def differ(a, b):
        return not np.allclose(a, b, rtol=1e-9, atol=1e-12)

    if ex.dof != robot.dof:
        return f"{ex.dof} joints instead of {robot.dof}"
    if differ(num(ex.g).ravel(), robot.g) or differ(num(ex.base), robot.base):
        return "gravity or base differ"
    for i, (ej, j, l) in enumerate(zip(ex.joints, robot.joints, robot.links)):
        if ej.type != j.type or differ(num(ej.pre), j.pre) or differ(num(ej.post), j.post):
            return f"joint {i + 1} differs"
        if differ(num(ex.J[i]), l.J):
            return f"link {i + 1} differs"
    return ""


# -- URDF and robots in memory: the Robot's own floats --------------------------------------------

def _from_numbers(robot: Robot, keep) -> ExactRobot:
    def mat(A):
        return sp.Matrix(np.asarray(A, float).shape[0], np.asarray(A, float).shape[1],
                         [_float(x) for x in np.asarray(A, float).ravel()])

    joints, taken = [], {"g"}
    for i, j in enumerate(robot.joints):
        sym = joint_symbol_name(j.name, i, taken)
        taken.add(sym)
        joints.append(ExactJoint(name=sym, type=j.type, parent=j.parent, pre=mat(j.pre),
                                 axis=mat(np.reshape(j.axis, (3, 1))), post=mat(j.post)))
    params, values = {}, {}
    g = mat(np.reshape(robot.g, (3, 1)))
    if "g" in keep:
        norm = float(np.linalg.norm(robot.g))
        params["g"] = g_sym = sp.Symbol("g")
        values[g_sym] = norm
        g = mat(np.reshape(robot.g / norm, (3, 1))) * g_sym if norm > 0 else g
    return ExactRobot(name=robot.name, kind=robot.kind, joints=joints,
                      J=[mat(link.J) for link in robot.links], g=g, base=mat(robot.base),
                      params=params, values=values, exact=False)


def _float(x: float):
    """Whole numbers (the 0 and ±1 of rotations) exact, so structural zeros vanish; other
    floats stay the same 53-bit floats."""
    x = float(x)
    return sp.Integer(int(x)) if x.is_integer() and abs(x) < 2 ** 53 else sp.Float(x)
