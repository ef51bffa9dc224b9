"""Deliberately mistaken models: what a student's numbers look like after a typical mistake.

Every model is split into the pieces the course adds up in L10,

    τ = M(q) q̈ + a_cent · C_cent(q, q̇) + a_cross · C_cross(q, q̇) + s_g · G(q)

with C_cent_i = Σ_k h_ikk q̇_k² (centrifugal, k = m) and C_cross = C − C_cent (Coriolis, k ≠ m,
each unordered pair counted twice since h_ikm = h_imk). A `Variant` is a `Base` model (the robot
itself, or the robot read wrongly: other DH convention, COM in the wrong frame, no
parallel-axis term, ...) and coefficients (a_cent, a_cross, s_g) for the mistakes that only
scale a piece (h_ikm counted once, g = 10, the sign of g, ...). The grader evaluates the
variants on the hidden samples and reports the one that reproduces the student's numbers.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from .. import fast
from .. import transforms as tf
from ..model import Joint, Robot
from ..robotfile import robot_from_dict

STANDARD_G = (9.8, 9.81, 10.0, 9.80665)


@dataclass(frozen=True)
class Base:
    """M(q), C(q, q̇), G(q) of one model, batched over samples (q of shape (B, n))."""
    name: str
    codes: tuple[str, ...]
    label: str
    M: Callable
    C: Callable
    G: Callable


@dataclass(frozen=True)
class Variant:
    base: Base
    codes: tuple[str, ...]
    label: str
    cent: float = 1.0                 # a_cent
    cross: float = 1.0                # a_cross
    grav: float = 1.0                 # s_g
    step: str = "course"              # Euler update: course | semi_implicit | no_half_term


def robot_base(robot: Robot, name="reference", codes=(), label="the robot's model") -> Base:
    return Base(name, tuple(codes), label,
                M=lambda q: fast.mass_matrix(robot, q),
                C=lambda q, qd: fast.coriolis(robot, q, qd),
                G=lambda q: fast.gravity(robot, q))


# -- the robot read wrongly -------------------------------------------------------------------
def _robot_data(robot: Robot) -> dict | None:
    """The robot file's contents, for the variants that re-read its table."""
    src = Path(robot.source) if robot.source else None
    if robot.kind not in ("dh", "mdh") or not src or src.suffix.lower() not in (".yaml", ".yml") \
            or not src.is_file():
        return None
    try:
        data = yaml.safe_load(src.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return None
    return data if isinstance(data, dict) else None


def other_convention(robot: Robot, data) -> Robot | None:
    """The same DH rows read in the other convention (L2)."""
    d = copy.deepcopy(data)
    d["convention"] = "mdh" if robot.kind == "dh" else "dh"
    d["allow_nonphysical"] = True
    return robot_from_dict(d, robot.source)


@dataclass(eq=False)
class CourseQJoint(Joint):
    """A joint whose L3 generator Q_j sits at frame j-1, as the course writes it for standard
    DH, wherever the joint really turns (for modified DH: after Rx(α_{j-1}) Tx(a_{j-1}))."""

    @property
    def Q(self) -> np.ndarray:
        return tf.generator(self.type, np.array([0.0, 0.0, 1.0]))


def course_q(robot: Robot) -> Robot:
    """The robot's A matrices with U_ij = ⁰A_{j-1} Q_j ^{j-1}A_i taken literally (L3)."""
    return replace(robot, joints=[CourseQJoint(**{f.name: getattr(j, f.name) for f in fields(j)})
                                  for j in robot.joints])


def table_angles_as_radians(data) -> Robot | None:
    """A table written in degrees read as radians: α = −90 used as −90 rad."""
    if data.get("angles") != "deg":
        return None
    d = copy.deepcopy(data)
    d["angles"] = "rad"
    d["allow_nonphysical"] = True
    return robot_from_dict(d, "")


def com_in_frame(robot: Robot, inverse: bool) -> Robot:
    """Every centre of mass given in frame i-1 but used as if in frame i (inverse=False:
    c' = (^{i-1}A_i(0) c̃)₃, the numbers a student reads off the drawing at q = 0 from the joint),
    or converted the wrong way (inverse=True: c' = (^{i-1}A_i(0)⁻¹ c̃)₃)."""
    links = []
    for joint, link in zip(robot.joints, robot.links):
        A = joint.A(0.0)
        T = np.linalg.inv(A) if inverse else A
        c = (T @ np.append(link.com, 1.0))[:3]
        links.append(replace(link, com=c))
    return replace(robot, links=links)


def parallel_axis(robot: Robot, sign: int) -> Robot:
    """Inertia about the COM used as if about the frame origin (sign −1: I_o = I_c, the
    Steiner term m(|c|² 1 − c cᵀ) forgotten in L5), or shifted twice (sign +1)."""
    links = []
    for link in robot.links:
        c = np.asarray(link.com, float)
        S = link.mass * (c @ c * np.eye(3) - np.outer(c, c))
        links.append(replace(link, inertia=link.inertia + sign * S))
    return replace(robot, links=links)


# -- the right model called wrongly ---------------------------------------------------------
def permuted(base: Base, p: np.ndarray, outputs: bool, name: str, label: str) -> Base:
    """Joints renumbered by the involution p (p[p] = identity): the student's joint k is the
    robot's joint p[k]. outputs=False: only the inputs are read in that order."""
    def rows(x):
        return x[..., p] if outputs else x

    def mat(x):
        return x[..., p, :][..., :, p] if outputs else x

    return Base(name, ("joint_order",), label,
                M=lambda q: mat(base.M(q[..., p])),
                C=lambda q, qd: rows(base.C(q[..., p], qd[..., p])),
                G=lambda q: rows(base.G(q[..., p])))


def degrees_input(base: Base, revolute: np.ndarray) -> Base:
    """q converted from degrees to radians although it already is in radians."""
    scale = np.where(revolute, math.pi / 180, 1.0)
    return Base("q_in_degrees", ("degrees",), "q treated as degrees (np.radians(q) inside)",
                M=lambda q: base.M(q * scale), C=lambda q, qd: base.C(q * scale, qd),
                G=lambda q: base.G(q * scale))


# -- the catalogue ---------------------------------------------------------------------------
def variants(robot: Robot, data: dict | None = None) -> list[Variant]:
    """Every mistaken model the grader knows for this robot (the reference itself excluded).
    `data` is the robot file's contents, for re-reading its table (default: read robot.source)."""
    ref = robot_base(robot)
    out: list[Variant] = []

    # coefficient variants of the reference: Coriolis/centrifugal (L7-L8) and gravity (L9)
    cor = [(0.5, "coriolis_factor", "cross terms h_ikm q̇_k q̇_m (k ≠ m) counted once"),
           (2.0, "coriolis_factor", "cross terms counted four times")]
    c_vars = [dict(cross=a, codes=(code,), label=lab) for a, code, lab in cor]
    c_vars += [dict(cross=0.0, codes=("missing_coriolis",), label="only the k = m terms of C"),
               dict(cent=0.0, codes=("missing_centrifugal",), label="only the k ≠ m terms of C"),
               dict(cent=0.0, cross=0.0, codes=("missing_coriolis", "missing_centrifugal"),
                    label="no C(q, q̇) at all")]
    g = float(np.linalg.norm(robot.g))
    g_vars = []
    if g > 0:
        g_vars.append(dict(grav=-1.0, codes=("gravity_sign",), label="g with the wrong sign"))
        for value in STANDARD_G:
            if abs(value - g) > 1e-9 * g:
                g_vars.append(dict(grav=value / g, codes=("gravity_magnitude",),
                                   label=f"|g| = {value:g} m/s² instead of {g:g}"))
                g_vars.append(dict(grav=-value / g, codes=("gravity_sign", "gravity_magnitude"),
                                   label=f"g with the wrong sign and |g| = {value:g} m/s²"))
        g_vars.append(dict(grav=0.0, codes=("missing_gravity",), label="no G(q) at all"))
    for v in c_vars + g_vars:
        out.append(Variant(ref, **v))
    for cv in c_vars:                       # both pieces wrong (seen in τ, q̈ and the step)
        for gv in g_vars:
            out.append(Variant(ref, cent=cv.get("cent", 1.0), cross=cv.get("cross", 1.0),
                               grav=gv["grav"], codes=cv["codes"] + gv["codes"],
                               label=f"{cv['label']}; {gv['label']}"))

    # the robot read wrongly
    bases = []
    data = data if data is not None else _robot_data(robot)
    if data is not None and robot.kind in ("dh", "mdh"):
        other = "modified" if robot.kind == "dh" else "standard"
        # A student who reads a standard table as modified DH usually keeps L3 as written
        # (Q_j at frame j-1), which no longer is the derivative: both readings are candidates.
        # For a modified-DH robot, the L3 formula of standard DH is the mistake itself.
        for build, name, codes, label in (
                (lambda: other_convention(robot, data), "other_convention", ("dh_convention",),
                 f"the DH table read as {other} DH"),
                (lambda: course_q(other_convention(robot, data) if robot.kind == "dh" else robot),
                 "course_q", ("dh_convention",),
                 "modified-DH matrices with the standard-DH U_ij = ⁰A_(j-1) Q_j ^(j-1)A_i"),
                (lambda: table_angles_as_radians(data), "table_in_radians", ("degrees",),
                 "the table's angles (in degrees) used as radians")):
            try:
                r = build()
            except ValueError:                 # RobotFileError: this reading is impossible
                r = None
            if r is not None:
                bases.append(robot_base(r, name, codes, label))
    bases += [robot_base(com_in_frame(robot, False), "com_frame_prev", ("com_frame",),
                         "centres of mass given in frame i-1 used in frame i"),
              robot_base(com_in_frame(robot, True), "com_frame_next", ("com_frame",),
                         "centres of mass converted to frame i the wrong way"),
              robot_base(parallel_axis(robot, -1), "no_steiner", ("parallel_axis",),
                         "inertia about the COM used as the inertia about the frame origin"),
              robot_base(parallel_axis(robot, +1), "double_steiner", ("parallel_axis",),
                         "inertia about the frame origin used as the inertia about the COM")]
    revolute = np.array([j.type == "revolute" for j in robot.joints])
    if revolute.any():
        bases.append(degrees_input(ref, revolute))
    n = robot.dof
    perms = []
    if n >= 2:
        perms.append((np.arange(n)[::-1].copy(), "reversed"))
    if n >= 3:
        for i in range(n - 1):
            p = np.arange(n)
            p[[i, i + 1]] = p[[i + 1, i]]
            perms.append((p, f"joints {i + 1} and {i + 2} swapped"))
    for p, what in perms:
        bases.append(permuted(ref, p, True, f"order_{what}", f"joint order {what}"))
        bases.append(permuted(ref, p, False, f"input_order_{what}",
                              f"joint order {what} when reading q, q̇"))
    out += [Variant(b, b.codes, b.label) for b in bases]

    # the course's Euler step done differently (§6)
    out += [Variant(ref, ("integration_step",), "q(t+Δt) = q + q̇(t+Δt) Δt (semi-implicit Euler)",
                    step="semi_implicit"),
            Variant(ref, ("integration_step",), "q(t+Δt) = q + q̇ Δt without the ½ q̈ Δt² term",
                    step="no_half_term")]
    return out


# -- evaluating a variant on one part's samples -------------------------------------------------
class Evaluator:
    """Values of the reference and its variants for one part, each base model computed once."""

    def __init__(self, part: str, inputs: dict):
        self.part, self.inputs = part, inputs
        self.cache: dict[str, dict] = {}

    def pieces(self, base: Base) -> dict:
        if base.name not in self.cache:
            x = self.inputs
            p: dict = {}
            needs = {"inertia_matrix": "M", "coriolis": "C", "gravity_vector": "G"}.get(self.part, "MCG")
            with np.errstate(all="ignore"):
                if "M" in needs:
                    p["M"] = base.M(x["q"])
                if "G" in needs:
                    p["G"] = base.G(x["q"])
                if "C" in needs:
                    p["Cc"], p["Cx"] = _split_coriolis(base, x["q"], x["qd"])
            self.cache[base.name] = p
        return self.cache[base.name]

    def value(self, v: Variant) -> np.ndarray | None:
        """The part's output under variant v, shape (B, ...); None if it cannot be formed."""
        p, x = self.pieces(v.base), self.inputs
        part = self.part
        with np.errstate(all="ignore"):
            if part == "inertia_matrix":
                return p["M"]
            if part == "gravity_vector":
                return v.grav * p["G"]
            C = v.cent * p["Cc"] + v.cross * p["Cx"]
            if part == "coriolis":
                return C
            G = v.grav * p["G"]
            if part == "inverse_dynamics":
                return np.einsum("bij,bj->bi", p["M"], x["qdd"]) + C + G
            try:
                qdd = np.linalg.solve(p["M"], (x["tau"] - C - G)[..., None])[..., 0]
            except np.linalg.LinAlgError:
                return None
            if part == "forward_dynamics":
                return qdd
            dt, q, qd = x["dt"], x["q"], x["qd"]
            qd_next = qd + qdd * dt
            if v.step == "semi_implicit":
                q_next = q + qd_next * dt
            elif v.step == "no_half_term":          # q + q̇ Δt: the ½ q̈ Δt² term left out
                q_next = q + qd * dt
            else:
                q_next = q + qd * dt + 0.5 * qdd * dt**2
            return np.stack([q_next, qd_next], axis=1)


def _split_coriolis(base: Base, q, qd):
    """(C_cent, C_cross): C_cent_i = Σ_k h_ikk q̇_k² = Σ_k C_i(q, q̇_k e_k), C_cross = C − C_cent."""
    B, n = q.shape
    C = base.C(q, qd)
    qs = np.repeat(q, n, axis=0)
    qds = (qd[:, :, None] * np.eye(n)[None]).transpose(0, 2, 1).reshape(B * n, n)
    Cc = base.C(qs, qds).reshape(B, n, n).sum(axis=1)
    return Cc, C - Cc
