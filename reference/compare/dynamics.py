"""What the differences between two matched descriptions do to τ = M q̈ + C + G.

`common_frames(A, B1)` re-expresses B (already in A's joint order, zero and world: `Match.B1`)
in link frames placed like A's: frame i of the result, B2, sits on B's link i where A's frame i
sits on A's link i, judged from the joint's axis line (the rigid motion H_i taking A's axis i onto
B's, at the matched zero). A DH frame and a URDF link frame of one body thus become one frame, and
what is left between A and B2 is physical, joint by joint and link by link:

    joint i   its axis line relative to the parent link (direction: "axis", position: "placement")
    link i    mass, centre of mass, inertia about the centre of mass (shown in the world at zero)

Each difference is measured alone: a copy of A with that one thing taken from B2 (`hybrid`),
its M, C, G, τ against A's over the sampled states, relative to the size of A's. An inertial
difference δπ is also projected on the identifiable subspace of A's regressor
(`lagdyn.regressor.base_parameters`): a zero projection means no state can show it.
"""
from __future__ import annotations

import dataclasses

import numpy as np

import lagdyn
from lagdyn import regressor as reg
from lagdyn import transforms as tf

from . import match as mt

QUANTITIES = ("M", "C", "G", "tau")
SCALE_FLOOR = 1e-3


def common_frames(A, B1):
    """(B2, H): B1 with every link frame moved onto A's convention (module docstring), and the
    world motions H_i (n, 4, 4) taking A's axis i onto B1's at zero."""
    n = A.dof
    WA, WB = A.forward_kinematics(mt.zero(A)), B1.forward_kinematics(mt.zero(B1))
    pa, da = mt.lines(A, mt.zero(A))
    pb, db = mt.lines(B1, mt.zero(B1))
    aa, ab = mt.anchors(A, pa, da), mt.anchors(B1, pb, db)
    H = np.empty((n, 4, 4))
    G = np.empty((n, 4, 4))
    for i in range(n):
        Rm = mt.rotation_between(da[i], db[i])
        H[i] = np.eye(4)
        H[i, :3, :3] = Rm
        H[i, :3, 3] = ab[i] - Rm @ aa[i]                    # x -> Rm (x − anchor_A) + anchor_B
        G[i] = tf.inv(WB[i]) @ H[i] @ WA[i]                  # B2's frame i, in B1's frame i
    joints, links = [], []
    for i, (j, l) in enumerate(zip(B1.joints, B1.links)):
        Gp = np.eye(4) if j.parent < 0 else G[j.parent]
        joints.append(dataclasses.replace(j, pre=tf.inv(Gp) @ j.pre, post=j.post @ G[i]))
        m, c, I = reg.physical(reg.transform_parameters(reg.link_parameters(l), G[i]))
        links.append(dataclasses.replace(l, mass=m, com=c, inertia=_sym(I)))
    B2 = lagdyn.Robot(name=B1.name, joints=joints, links=links, g=np.asarray(B1.g, float),
                      base=B1.base, source=B1.source, kind=B1.kind)
    return B2, H


def _sym(I):
    return 0.5 * (I + I.T)


def robot_with(A, joints=None, links=None, g=None):
    """A copy of A with some joints ({i: Joint}), links ({i: Link}) or the gravity replaced."""
    js = [joints.get(i, j) if joints else j for i, j in enumerate(A.joints)]
    ls = [links.get(i, l) if links else l for i, l in enumerate(A.links)]
    return lagdyn.Robot(name=A.name, joints=js, links=ls, g=np.asarray(A.g if g is None else g, float),
                        base=A.base, source=A.source, kind=A.kind)


def joint_on(A, B2, i):
    """B2's joint i, to be mounted on A: a root joint keeps its placement in the world
    (pre relative to A's base instead of B2's)."""
    j = B2.joints[i]
    if j.parent >= 0:
        return j
    return dataclasses.replace(j, pre=tf.inv(A.base) @ B2.base @ j.pre)


def values(robot, states) -> dict[str, np.ndarray]:
    q, qd, qdd = states
    return {"M": robot.mass_matrix(q), "C": robot.coriolis(q, qd), "G": robot.gravity(q),
            "tau": robot.inverse_dynamics(q, qd, qdd)}


def scales(ref: dict) -> dict[str, float]:
    """The size of each quantity over the samples: its largest entry, but at least SCALE_FLOOR of
    the largest of the four (M, C, G, τ share the units of a torque at unit q̇ and q̈): a G that
    is zero up to rounding, as for a planar arm in a horizontal plane, is not divided by 1e-16."""
    s = {k: float(np.abs(v).max()) if v.size else 0.0 for k, v in ref.items()}
    top = max(s.values()) or 1.0
    return {k: max(v, SCALE_FLOOR * top) for k, v in s.items()}


def effect(ref: dict, other: dict, sc: dict) -> dict[str, float]:
    """max over samples and entries |X_other − X_ref| / scale_X, for M, C, G, τ."""
    return {k: float(np.abs(other[k] - ref[k]).max() / sc[k]) if ref[k].size else 0.0 for k in QUANTITIES}


def joint_line_local(A, B2, H, i):
    """Joint i's axis line in B2 against A's, relative to the parent link: (angle rad, distance m,
    the displacement of B's line from A's across A's axis, a world vector at zero)."""
    pa, da = mt.lines(A, mt.zero(A))
    pb, db = mt.lines(B2, mt.zero(B2))
    aa, ab = mt.anchors(A, pa, da), mt.anchors(B2, pb, db)
    p = A.joints[i].parent
    Hp = np.eye(4) if p < 0 else H[p]
    back = tf.inv(Hp)                                        # B's parent link back onto A's
    ob = back[:3, :3] @ ab[i] + back[:3, 3]
    dbl = back[:3, :3] @ db[i]
    w = ob - aa[i]
    return (float(mt.angle_between(da[i], dbl)), float(mt.line_distance(aa[i], da[i], ob, dbl)),
            w - np.dot(w, da[i]) * da[i])


def world_inertia(robot, i, W):
    """Mass, centre of mass and inertia about it of link i in the world, the link frame at W."""
    l = robot.links[i]
    R, p = W[:3, :3], W[:3, 3]
    return float(l.mass), R @ l.com + p, _sym(R @ l.inertia @ R.T)
