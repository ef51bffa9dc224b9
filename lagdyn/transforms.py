"""Homogeneous 4x4 transforms and the joint generators Q_j of the course (step L3)."""
from __future__ import annotations

import numpy as np


class Numeric:
    """The arithmetic of the transforms below: floats and numpy arrays. `lagdyn.closed_form.exact`
    passes an exact one (SymPy's cos, sin and Matrix), so each transform is written once."""
    cos, sin = staticmethod(np.cos), staticmethod(np.sin)

    @staticmethod
    def matrix(rows):
        return np.array(rows, dtype=float)


def rot_x(a: float, lib=Numeric) -> np.ndarray:
    c, s = lib.cos(a), lib.sin(a)
    return lib.matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def rot_y(a: float, lib=Numeric) -> np.ndarray:
    c, s = lib.cos(a), lib.sin(a)
    return lib.matrix([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1]])


def rot_z(a: float, lib=Numeric) -> np.ndarray:
    c, s = lib.cos(a), lib.sin(a)
    return lib.matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0, lib=Numeric) -> np.ndarray:
    return lib.matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def identity(lib=Numeric) -> np.ndarray:
    return trans(lib=lib)


def rpy_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z)."""
    r, p, y = rpy
    return (rot_z(y) @ rot_y(p) @ rot_x(r))[:3, :3]


def pose(xyz, rpy, lib=Numeric) -> np.ndarray:
    """Translation xyz, then rotation Rz(yaw) Ry(pitch) Rx(roll) (URDF's <origin>, a base)."""
    r, p, y = rpy
    return trans(*xyz, lib=lib) @ rot_z(y, lib) @ rot_y(p, lib) @ rot_x(r, lib)


def dh_placement(convention: str, theta, d, a, alpha, lib=Numeric):
    """(pre, post) of a DH row (see model.py), in the arithmetic `lib`:
    standard DH  A_i = Rz(q) · Rz(θ) Tz(d) Tx(a) Rx(α)         (the joint moves first)
    modified DH  A_i = Rx(α) Tx(a) · Rz(q) · Rz(θ) Tz(d)     (Craig's)"""
    if convention == "dh":
        return identity(lib), (rot_z(theta, lib) @ trans(z=d, lib=lib) @ trans(x=a, lib=lib)
                               @ rot_x(alpha, lib))
    if convention == "mdh":
        return rot_x(alpha, lib) @ trans(x=a, lib=lib), rot_z(theta, lib) @ trans(z=d, lib=lib)
    raise ValueError(f"unknown DH convention {convention!r}")


def inv(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid transform (works on stacks [..., 4, 4])."""
    R = T[..., :3, :3]
    Ti = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    Ti[..., :3, :3] = Rt
    Ti[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    Ti[..., 3, 3] = 1.0
    return Ti


def skew(w) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0.0]])


def generator(kind: str, axis) -> np.ndarray:
    """Q for a joint moving about/along the unit `axis`: d/dq exp(Q q) = Q exp(Q q).

    For axis z this is the course's Q_j: revolute [[0,-1,0,0],[1,0,0,0],0,0],
    prismatic with a single 1 in row 3, column 4.
    """
    Q = np.zeros((4, 4))
    if kind == "revolute":
        Q[:3, :3] = skew(axis)
    else:
        Q[:3, 3] = axis
    return Q


def motion(kind: str, axis, q) -> np.ndarray:
    """exp(Q q): rotation by q about `axis` (Rodrigues) or translation q along it.

    `q` may be a scalar or an array of shape (B,); the result is (4, 4) or (B, 4, 4).
    """
    q = np.asarray(q, dtype=float)
    axis = np.asarray(axis, dtype=float)
    T = np.zeros(q.shape + (4, 4))
    T[..., 3, 3] = 1.0
    if kind == "revolute":
        K = skew(axis)
        s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
        T[..., :3, :3] = np.eye(3) + s * K + (1 - c) * (K @ K)
    else:
        T[..., :3, :3] = np.eye(3)
        T[..., :3, 3] = q[..., None] * axis
    return T
