"""What a robot is: joints, their placement, and the inertial parameters of the links they move.

Every joint i, from a DH table or a URDF, is stored the same way (frame i is the frame of the
link that joint i moves, frame parent(i) that of the link it is mounted on):

    ^{p}A_i(q_i) = pre_i · exp(Q_i q_i) · post_i

Standard DH:  pre = I,              exp(Q q) = Rz(q) | Tz(q),  post = Rz(θ) Tz(d) Tx(a) Rx(α)
Modified DH:  pre = Rx(α) Tx(a),    exp(Q q) = Rz(q) | Tz(q),  post = Rz(θ) Tz(d)
URDF:         pre = <origin>,       exp(Q q) about/along <axis>, post = I

A description is fixed once built: its arrays are read-only copies, its joints and links are
tuples, and assigning any attribute raises (the loader's `warnings` and the file's `parameters`
are plain copies: messages and names for display, read by no algorithm). A variant is a new object (`dataclasses.replace(link, mass=...)`,
`robot.replace(g=...)`), so what is computed from a robot once (lagdyn.arrays) never goes stale
and nothing has to be re-checked per call. This module is the bottom layer: it imports no
algorithm; `lagdyn.model.Robot` adds the methods.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields

import numpy as np

from . import transforms as tf


def _frozen_array(x, shape=None) -> np.ndarray:
    a = np.array(x, dtype=float)            # a private copy
    if shape is not None and a.shape != shape:
        raise ValueError(f"expected an array of shape {shape}, got {a.shape}")
    a.flags.writeable = False
    return a


def _rebuild(cls, values: dict):
    return cls(**values)


class Fixed:
    """Dataclass mix-in: fields are set once, by the constructor; no other attribute is ever set."""

    def __setattr__(self, name, value):
        names = [f.name for f in fields(self)]
        kind = type(self).__name__
        if name in names and name not in self.__dict__:      # the constructor setting a field
            object.__setattr__(self, name, value)
            return
        if name in names:
            raise dataclasses.FrozenInstanceError(
                f"{kind}.{name} cannot be changed: a {kind} is fixed once built; "
                f"make a modified copy with dataclasses.replace(x, {name}=...)"
                + (f" or robot.replace({name}=...)" if kind == "Robot" else ""))
        what = "a method" if callable(getattr(type(self), name, None)) else "not a field"
        raise dataclasses.FrozenInstanceError(
            f"{kind} has no attribute '{name}' to set ({name} is {what}); its fields are "
            f"{', '.join(names)}, and a {kind} is fixed once built: make a modified copy with "
            + ("robot.replace(field=...)" if kind == "Robot" else "dataclasses.replace(x, field=...)"))

    def __delattr__(self, name):
        raise dataclasses.FrozenInstanceError(f"{type(self).__name__}.{name} cannot be deleted")

    def __reduce__(self):
        """Copies and pickles are rebuilt by the constructor: read-only again, no caches carried."""
        return _rebuild, (type(self), {f.name: getattr(self, f.name) for f in fields(self)})


@dataclass(eq=False)
class Link(Fixed):
    """Inertial parameters of a link in its own frame i (SI)."""
    name: str
    mass: float
    com: np.ndarray                       # centre of mass in frame i
    inertia: np.ndarray                   # 3x3 about the COM, frame-i axes

    def __post_init__(self):
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _frozen_array(self.com, (3,)))
        object.__setattr__(self, "inertia", _frozen_array(self.inertia, (3, 3)))

    @property
    def J(self) -> np.ndarray:
        """Pseudo-inertia J_i = ∫ r rᵀ dm with r = [x, y, z, 1] in frame i (course step L5)."""
        return pseudo_inertia(self.mass, self.com, self.inertia)


@dataclass(eq=False)
class Joint(Fixed):
    name: str
    type: str                             # "revolute" | "prismatic"
    parent: int                           # index of the parent joint, -1 for the base
    pre: np.ndarray                       # 4x4, parent frame -> joint frame before motion
    axis: np.ndarray                      # unit vector, in the frame after `pre`
    post: np.ndarray                      # 4x4, after the motion -> link frame i
    limits: tuple[float, float]           # SI (rad or m)
    dh: dict | None = None                # the row as read (SI), for display

    def __post_init__(self):
        object.__setattr__(self, "parent", int(self.parent))
        object.__setattr__(self, "pre", _frozen_array(self.pre, (4, 4)))
        object.__setattr__(self, "axis", _frozen_array(self.axis, (3,)))
        object.__setattr__(self, "post", _frozen_array(self.post, (4, 4)))
        object.__setattr__(self, "limits", tuple(float(x) for x in self.limits))

    @property
    def Q(self) -> np.ndarray:
        """Generator of this joint's motion, in the parent frame: pre · Q · pre⁻¹ (L3's Q_j)."""
        return self.pre @ tf.generator(self.type, self.axis) @ tf.inv(self.pre)

    def A(self, q):
        """^{p}A_i(q) for a scalar q, or a stack (B, 4, 4) for q of shape (B,)."""
        return self.pre @ tf.motion(self.type, self.axis, q) @ self.post


@dataclass(eq=False)
class Description(Fixed):
    """The robot as data; `lagdyn.model.Robot` is this plus the dynamics methods."""
    name: str
    joints: tuple[Joint, ...]
    links: tuple[Link, ...]                # links[i] is moved by joints[i]
    g: np.ndarray                          # gravity acceleration in frame 0, m/s²
    base: np.ndarray = field(default_factory=lambda: np.eye(4))   # frame 0 <- root frame
    source: str = ""                       # file it came from
    kind: str = "dh"                       # "dh" | "mdh" | "urdf" | "mjcf"
    parameters: dict = field(default_factory=dict)   # named numbers of the file (for display)
    warnings: list[str] = field(default_factory=list)  # what the loader noticed (for display)

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "links", tuple(self.links))
        if len(self.joints) != len(self.links):
            raise ValueError(f"{self.name}: {len(self.joints)} joints but {len(self.links)} links")
        object.__setattr__(self, "g", _frozen_array(self.g, (3,)))
        object.__setattr__(self, "base", _frozen_array(self.base, (4, 4)))
        object.__setattr__(self, "parameters", dict(self.parameters))
        object.__setattr__(self, "warnings", list(self.warnings))   # messages, not model data

    def replace(self, **changes):
        """A new robot with some fields changed (name, joints, links, g, base, source, kind,
        parameters, warnings); this one is left as it is."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise TypeError(f"{type(self).__name__}.replace: no field {', '.join(unknown)} "
                            f"(fields: {', '.join(f.name for f in fields(self))})")
        return dataclasses.replace(self, **changes)

    # -- structure ---------------------------------------------------------------
    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def parents(self) -> list[int]:
        return [j.parent for j in self.joints]

    def path(self, i: int) -> list[int]:
        """Joints from the base to joint i, base first (for a chain: 0..i)."""
        return joint_path(self.joints, i)

    def is_chain(self) -> bool:
        return all(j.parent == i - 1 for i, j in enumerate(self.joints))

    @property
    def limits(self) -> np.ndarray:
        return np.array([j.limits for j in self.joints], dtype=float)

    def sample(self, n: int, seed: int | None = None) -> np.ndarray:
        """n configurations drawn uniformly within the joint limits, shape (n, dof)."""
        lim = self.limits
        rng = np.random.default_rng(seed)
        return rng.uniform(lim[:, 0], lim[:, 1], size=(n, self.dof))

    def link_index(self, name: str) -> int:
        for i, (j, l) in enumerate(zip(self.joints, self.links)):
            if name in (j.name, l.name):
                return i
        raise KeyError(f"{self.name}: no link or joint named '{name}'")

    def __repr__(self) -> str:
        return f"<Robot {self.name}: {self.dof} DoF from {self.source or 'memory'}>"


def joint_path(joints, i: int) -> list[int]:
    """Indices of the joints from the base to joint i, base first, following `.parent`."""
    out = []
    while i >= 0:
        out.append(i)
        i = joints[i].parent
    return out[::-1]


def pseudo_inertia(mass: float, com, inertia) -> np.ndarray:
    """J = [[Σ, m c], [m cᵀ, m]] with Σ = ∫ r rᵀ dm = ½ tr(I_o) 1 − I_o, I_o = I_c + m(|c|² 1 − c cᵀ)."""
    c = np.asarray(com, dtype=float)
    I_o = np.asarray(inertia, dtype=float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I_o) * np.eye(3) - I_o
    J[:3, 3] = J[3, :3] = mass * c
    J[3, 3] = mass
    return J


def from_pseudo_inertia(J) -> tuple[float, np.ndarray, np.ndarray]:
    """Inverse of `pseudo_inertia`: (mass, com, inertia about the COM)."""
    J = np.asarray(J, dtype=float)
    m = J[3, 3]
    c = J[:3, 3] / m if m > 0 else np.zeros(3)
    Sigma = J[:3, :3]
    I_o = np.trace(Sigma) * np.eye(3) - Sigma
    I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    return float(m), c, I_c


def immobile_joints(joints, links) -> list[str]:
    """A warning for each joint that moves no mass and no inertia (its subtree is massless):
    M(q) is then singular, which a reader says at load time. Joints come after their parents."""
    massive = [l.mass > 0 or np.abs(l.inertia).max() > 0 for l in links]
    for i in range(len(joints) - 1, -1, -1):           # a massive child makes its parent move mass
        p = joints[i].parent
        if p >= 0 and massive[i]:
            massive[p] = True
    return [f"joint '{joint.name}' moves no mass and no inertia: M(q) is singular "
            "(forward dynamics is undefined)" for joint, moves in zip(joints, massive) if not moves]
