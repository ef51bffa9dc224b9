"""The robot in Robotics Toolbox for Python (`roboticstoolbox`), built from the DH table itself.

This engine is independent of lagdyn's reading of a robot file: it reads the YAML file again
(`yaml.safe_load` of `robot.source`), and builds a `DHRobot` of `RevoluteDH`/`PrismaticDH` links
(`RevoluteMDH`/`PrismaticMDH` for `convention: mdh`) from the rows *as written*, converted to SI
here: angles in degrees times π/180, expressions evaluated over the file's parameters with
`lagdyn.expr.evaluate` (the expression language only; never lagdyn's `Joint.pre`/`post`, its
transforms or its loader). A mistake in how lagdyn turns a row into a transform, a centre of
mass or a unit is therefore not carried into this engine (tests/test_independence.py). What the
robot is in memory beyond its file (a `Robot` edited after loading) is not seen either.

Conventions, each checked by experiment against closed forms (tests/test_engines.py):
- Row → link: `RevoluteDH(d, a, alpha, offset=θ)`, `PrismaticDH(theta, a, alpha, offset=d)`:
  RTB adds q to `offset` (θ + q, d + q), as the file does. In MDH, RTB's link i holds a_{i-1},
  α_{i-1} with θ_i, d_i, exactly the file's row i.
- Link: `m`, `r` = centre of mass in frame i, `I` = 3×3 inertia about the centre of mass in
  frame-i axes, the file's tensor entries as they are (ixy = −∫xy dm, the tensor's own entry);
  a `pseudo_inertia` J is turned into (m, c, I_c) here: m = J₄₄, c = J[0:3, 3]/m,
  I_o = tr(Σ) 1 − Σ with Σ = J[0:3, 0:3], I_c = I_o − m(|c|² 1 − c cᵀ).
- Motor inertia `Jm`, gear ratio `G`, viscous `B` and Coulomb `Tc` friction are zero: they are
  not rigid-body data, and RTB's `rne` would add G² Jm q̈ and friction to τ.
- Gravity: `DHRobot.gravity` is the acceleration of gravity in the world frame (default
  [0, 0, −9.81], g pointing down), and RTB rotates it into the base frame: the file's `gravity`
  (frame 0) is given as it is, and its `base` (xyz, rpy with R = Rz(yaw) Ry(pitch) Rx(roll)) as
  `DHRobot.base`.
- `gravload(q)` returns +G(q) (the torque that holds the arm against gravity, not the force of
  gravity). `rne(q, q̇, q̈)` returns τ = M q̈ + C + G with the robot's gravity; with
  `gravity=[0, 0, 0]` and q̈ = 0 it is C(q, q̇). `inertia(q)` is M(q).
- `coriolis(q, q̇)` is a matrix, not the vector: the Christoffel-form matrix (measured: it equals
  lagdyn's Σ_m h_ikm q̇_m to 4e-16 on every bundled robot), offered as `coriolis_matrix`; the
  vector C(q, q̇) is taken from `rne` as above.
- `accel()` fails on a one-joint robot (NumPy LinAlgError: it inverts a 1-D array), so q̈ is
  M⁻¹(τ − C − G) from RTB's own `inertia`, `rne` and `gravload`, solved here (by least
  squares where M is singular, a joint that moves no inertia: q̈ is then not determined, and
  conformance compares q̈ only where cond(M) ≤ COND_MAX).
- RTB's compiled RNE (`rne`, and `inertia`, `coriolis`, `gravload` built on it) is wrong for a
  robot whose *first* joint is prismatic (measured, RTB 1.5, found by the drawn robot files of
  tests/test_engines.py: in modified DH M₁₁ = 0 for a prismatic first joint moving 3 kg, and M
  not symmetric; in standard DH G₁ = 28.45 N where the weight along the joint is 3 kg × 9.4 =
  28.2 N; `rne_python` gives 3 kg and 28.2 N, as lagdyn and Pinocchio do; a prismatic joint
  further down the chain is right). For such a robot the engine uses `rne_python` for every
  quantity (M column by column, M e_j = τ(q, 0, e_j) without gravity), offers no Coriolis
  matrix, and says so in `warnings`.
- URDF robots are refused (the registry, reference/engines/__init__.py): RTB's URDF reader gives
  wrong mass matrices (measured on panda and kinova). So is a robot with no robot file to read
  (one built in memory, like the bench's synthetic chains): the registry's `reads_file`.
"""
from __future__ import annotations

import math
from importlib import metadata
from pathlib import Path

import numpy as np
import roboticstoolbox as rtb
import yaml
from spatialmath import SE3

from .base import Engine, EngineError

LINKS = {("dh", "revolute"): rtb.RevoluteDH, ("dh", "prismatic"): rtb.PrismaticDH,
         ("mdh", "revolute"): rtb.RevoluteMDH, ("mdh", "prismatic"): rtb.PrismaticMDH}
NO_MOTOR = dict(Jm=0.0, G=0.0, B=0.0, Tc=[0.0, 0.0])     # rigid bodies only
NO_GRAVITY = [0.0, 0.0, 0.0]


class _Table:
    """The numbers of a robot file as written: parameters, units, rows. Raises ValueError
    with the field on a value it cannot read (lagdyn's loader has already checked the file;
    this reads it again, independently)."""

    def __init__(self, data: dict):
        from lagdyn.expr import evaluate
        self._evaluate = evaluate
        self.names: dict[str, float] = {}
        for k, v in (data.get("parameters") or {}).items():
            self.names[k] = self.number(v, f"parameters.{k}")
        self.deg = math.pi / 180 if data.get("angles", "rad") == "deg" else 1.0

    def number(self, v, where: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise ValueError(f"{where}: expected a number or an expression, got {v!r}")
        x = float(v) if not isinstance(v, str) else self._evaluate(v, self.names)
        if not math.isfinite(x):
            raise ValueError(f"{where}: not a finite number")
        return x

    def vector(self, v, where: str) -> np.ndarray:
        return np.array([self.number(x, f"{where}[{i}]") for i, x in enumerate(v)], float)

    def angle(self, v, where: str) -> float:
        return self.number(v, where) * self.deg


def _rotation_rpy(r: float, p: float, y: float) -> np.ndarray:
    """R = Rz(y) Ry(p) Rx(r), URDF's roll-pitch-yaw about fixed axes."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _inertial(t: _Table, link: dict, where: str):
    """(m, c, I_c) of a link as its file gives them."""
    if "pseudo_inertia" in link:
        J = np.array([t.vector(row, f"{where}.pseudo_inertia[{i}]") for i, row in enumerate(link["pseudo_inertia"])])
        m = J[3, 3]
        if m == 0:
            return 0.0, np.zeros(3), np.zeros((3, 3))
        c = J[:3, 3] / m
        S = J[:3, :3]
        I_o = np.trace(S) * np.eye(3) - S                  # Σ = ½ tr(I_o) 1 − I_o inverted
        return m, c, I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    m = t.number(link["mass"], f"{where}.mass")
    c = t.vector(link.get("com", [0, 0, 0]), f"{where}.com")
    I = link.get("inertia", None)
    if I is None:
        I = np.zeros((3, 3))
    elif isinstance(I, dict):
        x = {k: t.number(I.get(k, 0), f"{where}.inertia.{k}") for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        I = np.array([[x["ixx"], x["ixy"], x["ixz"]], [x["ixy"], x["iyy"], x["iyz"]], [x["ixz"], x["iyz"], x["izz"]]])
    else:
        I = np.array([t.vector(row, f"{where}.inertia[{i}]") for i, row in enumerate(I)])
    return m, c, I


def dh_robot(data: dict) -> tuple[rtb.DHRobot, list[str]]:
    """A DHRobot from a robot file's mapping, and the joint names (the file's, or joint1…)."""
    t = _Table(data)
    conv = data.get("convention", "dh")
    links, names = [], []
    for i, row in enumerate(data["joints"]):
        where = f"joints[{i}]"
        names.append(row.get("name", f"joint{i + 1}"))
        kind = row["type"]
        theta, d = t.angle(row.get("theta", 0), f"{where}.theta"), t.number(row.get("d", 0), f"{where}.d")
        a, alpha = t.number(row.get("a", 0), f"{where}.a"), t.angle(row.get("alpha", 0), f"{where}.alpha")
        m, c, I = _inertial(t, row["link"], f"{where}.link")
        rows = dict(a=a, alpha=alpha, m=m, r=c, I=I, **NO_MOTOR)
        if kind == "revolute":
            rows.update(d=d, offset=theta)                # θ_i + q_i
        else:
            rows.update(theta=theta, offset=d)            # d_i + q_i
        links.append(LINKS[(conv, kind)](**rows))
    robot = rtb.DHRobot(links, name=str(data.get("name", "robot")))
    robot.gravity = t.vector(data.get("gravity", [0, 0, -9.81]), "gravity")
    base = data.get("base") or {}
    T = np.eye(4)
    T[:3, :3] = _rotation_rpy(*(t.angle(x, "base.rpy") for x in base.get("rpy", [0, 0, 0])))
    T[:3, 3] = t.vector(base.get("xyz", [0, 0, 0]), "base.xyz")
    robot.base = SE3(T, check=False)
    return robot, names


class RtbEngine(Engine):
    name = "rtb"
    version = metadata.version("roboticstoolbox-python")

    def __init__(self, robot, exported: bool = False):
        super().__init__(robot)
        file = str(robot.source or robot.name)
        path = Path(str(robot.source)) if robot.source else None
        if path is None or not path.is_file():
            raise EngineError(self.name, file, "reads the robot file as written, and there is no such file")
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
            self.model, names = dh_robot(data)
        except (OSError, yaml.YAMLError, ValueError, KeyError, TypeError, AttributeError) as e:
            raise EngineError(self.name, file, f"cannot build the DH robot ({type(e).__name__}: {e})") from None
        self.source = (f"{data.get('convention', 'dh').upper()} rows of the robot file as written, "
                       "via roboticstoolbox.DHRobot")
        self._match_joints({n: (i, 1, i) for i, n in enumerate(names)}, len(names), file)
        # convention: RTB's compiled RNE is wrong when the first joint is prismatic
        self.compiled = not self.model.links[0].isprismatic
        if not self.compiled:
            self.warnings.append("RTB's Python RNE (rne_python) used throughout: its compiled RNE "
                                 "is wrong for a robot whose first joint is prismatic")

    def to_engine_q(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        out = np.zeros(q.shape[:-1] + (self.robot.dof,))
        out[..., self._iq] = q
        return out

    def _rne(self, q, qd, qdd, gravity=None):
        """τ by RTB's recursive Newton–Euler in engine order (the robot's gravity unless given)."""
        rne = self.model.rne if self.compiled else self.model.rne_python
        return np.asarray(rne(q, qd, qdd, gravity=gravity), float).reshape(-1)

    def _mass_matrix(self, q):
        qe, n = self.to_engine_q(q), self.robot.dof
        if self.compiled:
            M = self.model.inertia(qe)
        else:                              # M e_j = τ(q, 0, e_j) without gravity, column by column
            M = np.array([self._rne(qe, np.zeros(n), e, NO_GRAVITY) for e in np.eye(n)]).T
        return M[np.ix_(self._iv, self._iv)]

    def _coriolis(self, q, qd):
        n = self.robot.dof
        tau = self._rne(self.to_engine_q(q), self.to_engine_v(qd), np.zeros(n), NO_GRAVITY)
        return self.from_engine_v(tau)

    def _gravity(self, q):
        qe, n = self.to_engine_q(q), self.robot.dof
        G = self.model.gravload(qe) if self.compiled else self._rne(qe, np.zeros(n), np.zeros(n))
        return self.from_engine_v(G)

    def _inverse_dynamics(self, q, qd, qdd):
        return self.from_engine_v(self._rne(self.to_engine_q(q), self.to_engine_v(qd), self.to_engine_v(qdd)))

    def _coriolis_matrix(self, q, qd):
        if not self.compiled:
            raise NotImplementedError("rtb offers no Coriolis matrix for this robot (its compiled "
                                      "RNE is wrong for it, and coriolis() uses it)")
        C = self.model.coriolis(self.to_engine_q(q), self.to_engine_v(qd))
        return np.asarray(C)[np.ix_(self._iv, self._iv)]

    def _forward_dynamics(self, q, qd, tau):
        # RTB's accel() inverts a 1-D array on a one-joint robot: solve with its own M, C, G
        M, C, G = self._mass_matrix(q), self._coriolis(q, qd), self._gravity(q)
        try:
            return np.linalg.solve(M, np.asarray(tau, float) - C - G)
        except np.linalg.LinAlgError:      # M singular (a joint that moves no inertia): q̈ undetermined
            return np.linalg.lstsq(M, np.asarray(tau, float) - C - G, rcond=None)[0]

    def frame_pose(self, q, name: str) -> np.ndarray:
        """⁰T of link frame `name` (the link or the joint moving it) at configuration q, 4x4."""
        i = self.robot.link_index(name)
        return np.array(self.model.fkine_all(self.to_engine_q(q))[i + 1].A)
