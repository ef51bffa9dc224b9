"""The recursive Newton–Euler algorithm: the second, independent in-house route to τ.

The course's one-link Newton–Euler (docs/course.md §1) applied link by link, with 3-vectors
expressed in the base frame 0:

Outward (base to tips), joint i on link p = parent(i), axis z_i through the point a_i:

    revolute   ω_i = ω_p + z_i q̇_i
               ω̇_i = ω̇_p + z_i q̈_i + ω_p × z_i q̇_i
               v̇_i = v̇_p + ω̇_p × (a_i − o_p) + ω_p × (ω_p × (a_i − o_p))       (a_i is fixed in
                     + ω̇_i × (o_i − a_i) + ω_i × (ω_i × (o_i − a_i))            both links)
    prismatic  ω_i = ω_p,  ω̇_i = ω̇_p,  r = o_i − o_p
               v̇_i = v̇_p + ω̇_p × r + ω_p × (ω_p × r) + 2 ω_p × z_i q̇_i + z_i q̈_i
    COM        v̇_ci = v̇_i + ω̇_i × (c_i − o_i) + ω_i × (ω_i × (c_i − o_i))
    base       ω_0 = ω̇_0 = 0,  v̇_0 = −g   (gravity as an upward acceleration of the base)

Inward (tips to base), the force f_i and moment n_i (about o_i) that link p exerts on link i:

    f_i = m_i v̇_ci + Σ_{c child of i} f_c
    n_i = I_i ω̇_i + ω_i × (I_i ω_i) + (c_i − o_i) × m_i v̇_ci + Σ_c [n_c + (o_c − o_i) × f_c]
    τ_i = z_iᵀ (n_i + (o_i − a_i) × f_i)   revolute (moment about the axis)
    τ_i = z_iᵀ f_i                          prismatic

o_i is the origin of link frame i, c_i its centre of mass, I_i its inertia about c_i in frame-0
axes. With standard DH the axis of joint i passes through o_p (a_i = o_p) and the outward step is
the textbook v̇_i = v̇_p + ω̇_i × r + ω_i × (ω_i × r). Trees need nothing more than the parent
index: children come after their parents in the joint list. Cost O(n) per configuration.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import states
from .description import Description as Robot


@dataclass
class Frames:
    """Where the joints are in frame 0 at q (arrays over a batch B)."""
    A0: np.ndarray     # (B, n, 4, 4)  ⁰A_i
    o: np.ndarray      # (B, n, 3)     origin of link frame i
    z: np.ndarray      # (B, n, 3)     unit axis of joint i
    a: np.ndarray      # (B, n, 3)     a point on the axis of joint i (fixed in link p and link i)
    o_base: np.ndarray  # (3,)         origin of the base frame (parent of the root joints)


@dataclass
class Motion:
    """Angular velocity and acceleration, and the classical acceleration of the frame origins."""
    w: np.ndarray      # (B, n, 3)  ω_i
    wd: np.ndarray     # (B, n, 3)  ω̇_i
    vd: np.ndarray     # (B, n, 3)  v̇_i, acceleration of o_i


def frames(robot: Robot, q: np.ndarray) -> Frames:
    """⁰A_i = ⁰A_p · pre_i · exp(Q_i q_i) · post_i, and the axis z_i and point a_i of each joint."""
    B, n = q.shape
    A0 = np.empty((B, n, 4, 4))
    z = np.empty((B, n, 3))
    a = np.empty((B, n, 3))
    for i, joint in enumerate(robot.joints):
        Ap = robot.base if joint.parent < 0 else A0[:, joint.parent]
        T = Ap @ joint.pre                              # the joint's frame before it moves
        z[:, i] = T[..., :3, :3] @ joint.axis
        a[:, i] = T[..., :3, 3]
        A0[:, i] = Ap @ joint.A(q[:, i])
    return Frames(A0=A0, o=A0[..., :3, 3], z=z, a=a, o_base=robot.base[:3, 3])


def outward(robot: Robot, fr: Frames, qd, qdd, vd_base) -> Motion:
    """ω_i, ω̇_i, v̇_i from the base to the tips (the recursions in the module docstring)."""
    B, n = qd.shape
    w = np.zeros((B, n, 3))
    wd = np.zeros((B, n, 3))
    vd = np.zeros((B, n, 3))
    zero = np.zeros((B, 3))
    for i, joint in enumerate(robot.joints):
        p = joint.parent
        if p < 0:
            w_p, wd_p, vd_p, o_p = zero, zero, np.broadcast_to(vd_base, (B, 3)), fr.o_base
        else:
            w_p, wd_p, vd_p, o_p = w[:, p], wd[:, p], vd[:, p], fr.o[:, p]
        z, o = fr.z[:, i], fr.o[:, i]
        zqd, zqdd = z * qd[:, i, None], z * qdd[:, i, None]
        if joint.type == "revolute":
            w[:, i] = w_p + zqd
            wd[:, i] = wd_p + zqdd + np.cross(w_p, zqd)
            r1, r2 = fr.a[:, i] - o_p, o - fr.a[:, i]
            vd_a = vd_p + np.cross(wd_p, r1) + np.cross(w_p, np.cross(w_p, r1))
            vd[:, i] = vd_a + np.cross(wd[:, i], r2) + np.cross(w[:, i], np.cross(w[:, i], r2))
        else:
            w[:, i], wd[:, i] = w_p, wd_p
            r = o - o_p
            vd[:, i] = (vd_p + np.cross(wd_p, r) + np.cross(w_p, np.cross(w_p, r))
                        + 2.0 * np.cross(w_p, zqd) + zqdd)
    return Motion(w=w, wd=wd, vd=vd)


def inward(robot: Robot, fr: Frames, mo: Motion) -> np.ndarray:
    """f_i, n_i from the tips to the base, and τ_i their component along joint i's axis."""
    B, n, _ = mo.w.shape
    f = np.empty((B, n, 3))
    nm = np.empty((B, n, 3))
    for i, link in enumerate(robot.links):
        R = fr.A0[:, i, :3, :3]
        rc = R @ link.com                                   # c_i − o_i
        I = R @ link.inertia @ np.swapaxes(R, -1, -2)       # I_i about c_i, frame-0 axes
        w, wd = mo.w[:, i], mo.wd[:, i]
        vd_c = mo.vd[:, i] + np.cross(wd, rc) + np.cross(w, np.cross(w, rc))
        F = link.mass * vd_c                                            # Newton
        N = (I @ wd[..., None])[..., 0] + np.cross(w, (I @ w[..., None])[..., 0])   # Euler
        f[:, i] = F
        nm[:, i] = N + np.cross(rc, F)
    tau = np.empty((B, n))
    for i in range(n - 1, -1, -1):
        joint = robot.joints[i]
        z = fr.z[:, i]
        if joint.type == "revolute":
            tau[:, i] = np.einsum("bx,bx->b", z, nm[:, i] + np.cross(fr.o[:, i] - fr.a[:, i], f[:, i]))
        else:
            tau[:, i] = np.einsum("bx,bx->b", z, f[:, i])
        p = joint.parent
        if p >= 0:                          # link i pushes back on its parent
            f[:, p] += f[:, i]
            nm[:, p] += nm[:, i] + np.cross(fr.o[:, i] - fr.o[:, p], f[:, i])
    return tau


def newton_euler(robot: Robot, q, qd, qdd, gravity: bool = True) -> np.ndarray:
    """τ = M(q) q̈ + C(q, q̇) + G(q) by recursive Newton–Euler; q of shape (n,) or (B, n).

    q, q̇, q̈: real, finite numbers (ints or floats) of shape (n,) or (B, n); NaN, ±inf, complex
    numbers, booleans, None or strings raise ValueError. With gravity=False the base does not
    accelerate and τ = M q̈ + C."""
    single, (q, qd, qdd) = states.batch(robot, q=q, qd=qd, qdd=qdd)
    fr = frames(robot, q)
    vd_base = -np.asarray(robot.g, float) if gravity else np.zeros(3)
    mo = outward(robot, fr, qd, qdd, vd_base)
    tau = inward(robot, fr, mo)
    return tau[0] if single else tau
