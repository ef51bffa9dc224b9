"""A robot compiled once for the kernels: one flat, read-only array of its constants.

The kernels (lagdyn.kernels) move every joint about (along) the z axis of its own frame F_i:

    ⁰A_i = ⁰A_{p(i)} · pre_i · exp(Q_i q_i) · post_i = F_i · D_i,
    F_i  = F_{p(i)} · C_i · exp(q_i e_z),   C_i = D_{p(i)} · pre_i · R_i,   D_i = R_iᵀ · post_i

with R_i a fixed rotation taking z onto joint i's axis (for roots D_{p} is the base placement).
Link i's pseudo-inertia is stored in F_i: D_i J_i D_iᵀ, and joint i's generator Q_i in
F_{p(i)}'s coordinates, Ad(D_{p(i)}) Q_i (it is F_i's z axis for every joint built from a DH
row or a URDF; a generator that differs is used as given).

Built lazily on first use and kept on the robot, which is fixed once built (lagdyn.description):
the constants never need re-checking. Like Pinocchio's Model, it holds no per-call state.
"""
from __future__ import annotations

import numpy as np

from . import jit, kernels as K, one_state
from . import transforms as tf

CACHE_KEY = "_compiled"


def _rotation_to(axis) -> np.ndarray:
    """R with R e_z = axis (unit): the identity for z itself, a half turn about x for −z."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    z = np.array([0.0, 0.0, 1.0])
    if np.allclose(k, z, rtol=0, atol=1e-15):
        return np.eye(3)
    if np.allclose(k, -z, rtol=0, atol=1e-15):
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, k)
    s, c = np.linalg.norm(v), k @ z
    vx = tf.skew(v)
    return np.eye(3) + vx + vx @ vx * ((1 - c) / s**2)


def _h(R) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def _twist(Q) -> np.ndarray:
    """(w, v) of a 4x4 twist matrix [[ŵ, v], [0, 0]]."""
    return np.array([Q[2, 1], Q[0, 2], Q[1, 0], Q[0, 3], Q[1, 3], Q[2, 3]])


def build(robot) -> np.ndarray:
    """The flat constants array (layout: the offsets named in lagdyn.kernels)."""
    n = robot.dof
    pack = np.zeros(K.HEAD + n * K.RECORD)
    pack[0] = n
    pack[1:4] = robot.g
    D = []
    msub = np.array([l.mass for l in robot.links], dtype=float)
    for i in range(n - 1, -1, -1):
        p = robot.joints[i].parent
        if p >= 0:
            msub[p] += msub[i]
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links)):
        r = K.HEAD + i * K.RECORD
        p = joint.parent
        Dp = np.asarray(robot.base, float) if p < 0 else D[p]
        Rk = _h(_rotation_to(joint.axis))
        C = Dp @ joint.pre @ Rk
        Di = Rk.T @ joint.post
        D.append(Di)
        revolute = joint.type == "revolute"
        twist = _twist(Dp @ joint.Q @ tf.inv(Dp))          # Q_i in F_p's (or frame 0's) coordinates
        along_z = _twist(C @ tf.generator(joint.type, np.array([0.0, 0.0, 1.0])) @ tf.inv(C))
        pack[r + K.PARENT] = p
        pack[r + K.REVOLUTE] = 1.0 if revolute else 0.0
        pack[r + K.STANDARD] = 1.0 if np.allclose(twist, along_z, rtol=0, atol=1e-14) else 0.0
        pack[r + K.C_:r + K.C_ + 12] = C[:3].ravel()
        pack[r + K.TWIST:r + K.TWIST + 6] = twist
        pack[r + K.D_:r + K.D_ + 12] = Di[:3].ravel()
        JF = Di @ link.J @ Di.T                             # link i's pseudo-inertia in F_i
        pack[r + K.LM] = JF[3, 3]
        pack[r + K.LH:r + K.LH + 3] = JF[:3, 3]
        S = JF[:3, :3]
        pack[r + K.LS:r + K.LS + 6] = (S[0, 0], S[1, 1], S[2, 2], S[0, 1], S[0, 2], S[1, 2])
        pack[r + K.MSUB] = msub[i]
    pack.flags.writeable = False
    return pack


class Compiled:
    """What the kernels read of one robot: its size and result shapes, its constants,
    and the work arrays they compute in (kernels.work for batches, one_state.work for one
    state), so that a call allocates only its result."""
    __slots__ = ("n", "one", "row", "square", "pack", "work", "work_one", "scratch")

    def __init__(self, robot):
        n = self.n = robot.dof
        self.one, self.row, self.square = (n,), (1, n), (n, n)     # shapes of one state's results
        self.pack = build(robot)
        self.work = K.work(robot.dof)
        self.work_one = one_state.work(robot.dof)
        self.scratch = np.empty(self.square)            # one state's M, factored for q̈


def of(robot) -> Compiled:
    """The robot compiled, on first use, and kept on it (it is fixed once built)."""
    c = robot.__dict__.get(CACHE_KEY)
    if c is None:
        jit.wait()
        jit.announce()
        c = robot.__dict__[CACHE_KEY] = Compiled(robot)
    return c
