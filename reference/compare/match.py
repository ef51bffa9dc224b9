"""Two descriptions of one arm, put side by side: which joint is which, the zero of each joint,
the sign of its rotation, and the rigid motion between the two bases.

Only what is physical is compared: a joint's axis is a LINE in space (a DH frame origin and a URDF
joint origin are different points on it), a link's frame is a convention. The features used:

    direction d_i and a point o_i of joint i's axis (world, frame 0)
    anchor_i   the foot on axis i of the common perpendicular with the parent's axis (for
               parallel axes the projection of the parent's anchor; for a root joint, of the
               world origin): a point every description of the arm agrees on

Procedure (after the joints are matched):
1. Base alignment, first guess: the rotation that takes B's first axis and B's gravity onto A's
   (Kabsch on the two directions), the translation that takes anchor to anchor.
2. Joint by joint from the base, with B's earlier joints already on A's zero: the sign of
   rotation s_i = sign(d_A · d_B), then the constant offset θ_i that turns (or slides) B's link i
   about the common axis until the axes it carries (its children's) lie on A's:
   φ = atan2(Σ a · (u_B × u_A), Σ u_B · u_A) over their perpendicular offsets and directions.
   When the directions alone fix φ (intersecting axes) a reversed child axis and a half turn
   look alike; the one whose next link then fits better is taken.
3. Base alignment refined by Kabsch/Umeyama (rotation and translation, no scale) on the anchors
   and anchor + L·d of the joints that agree, over sampled states; step 2 once more.

The result is `Match`: q_B = s ⊙ q_A + θ joint by joint, and `B1`, robot B with A's joint order,
the signs and offsets absorbed into its joints and its base moved by the alignment, so that
B1(q) is B(s ⊙ q + θ) seen in A's world.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

import lagdyn
from lagdyn import transforms as tf
from lagdyn.errors import RobotFileError

ANGLE_TOL = 1e-9          # rad: two directions agree
PARALLEL = 1e-9           # |d_A × d_B| below this: parallel lines
KABSCH_STATES = 8
FLIP_COST = 1e-6          # × L per reversed joint: with no other evidence, a zero offset beats a flip


@dataclass
class Match:
    perm: list[int]                    # perm[i] = index in B of A's joint i
    how: str                           # "order" | "map"
    sign: np.ndarray                   # (n,) ±1
    offset: np.ndarray                 # (n,) rad or m:  q_B = sign q_A + offset
    determined: list[bool]             # False: nothing on the link fixes its joint's zero
    align: np.ndarray                  # 4×4, A's world <- B's world
    B1: lagdyn.Robot                   # B in A's order, signs, offsets and alignment absorbed
    notes: list[str] = field(default_factory=list)

    def to_b(self, q):
        """A's q -> B's q (in B's own joint order)."""
        q = np.asarray(q, float)
        out = np.empty_like(q)
        out[..., self.perm] = self.sign * q + self.offset
        return out


# -- joints ---------------------------------------------------------------------------------

def topological(robot) -> list[int]:
    """Joints in depth-first order from the base, children in file order."""
    children = {i: [] for i in range(-1, robot.dof)}
    for i, j in enumerate(robot.joints):
        children[j.parent].append(i)
    out, stack = [], list(reversed(children[-1]))
    while stack:
        i = stack.pop()
        out.append(i)
        stack += reversed(children[i])
    return out


def parse_map(text: str) -> dict[str, str]:
    """--joints "a1=b1,a2=b2" -> {a1: b1, a2: b2}."""
    out = {}
    for item in (x.strip() for x in text.split(",")):
        if not item:
            continue
        if item.count("=") != 1 or not all(s.strip() for s in item.split("=")):
            raise ValueError(f"expected NAME_IN_A=NAME_IN_B, got {item!r}")
        a, b = (s.strip() for s in item.split("="))
        if a in out:
            raise ValueError(f"joint {a!r} is mapped twice")
        out[a] = b
    return out


def match_joints(A, B, joints: dict[str, str] | None = None) -> tuple[list[int], str]:
    """perm[i] = B's index of A's joint i: by an explicit map of names (the rest by order), else
    by the order along the chains. The two trees must have the same shape under the match."""
    if A.dof != B.dof:
        raise RobotFileError(str(B.source or B.name), "joints",
                             f"{B.dof} joints, but {A.name} has {A.dof} (compare needs the same number)")
    ta, tb = topological(A), topological(B)
    perm = [-1] * A.dof
    how = "order"
    if joints:
        how = "map"
        a_names, b_names = A.joint_names, B.joint_names
        for a, b in joints.items():
            if a not in a_names:
                raise RobotFileError(str(A.source or A.name), "--joints", f"no joint named {a!r}")
            if b not in b_names:
                raise RobotFileError(str(B.source or B.name), "--joints", f"no joint named {b!r}")
            perm[a_names.index(a)] = b_names.index(b)
        if len(set(p for p in perm if p >= 0)) != sum(p >= 0 for p in perm):
            raise RobotFileError(str(B.source or B.name), "--joints", "two joints of A map to one of B")
        rest_b = [j for j in tb if j not in perm]
        for i in ta:
            if perm[i] < 0:
                perm[i] = rest_b.pop(0)
    else:
        for i, j in zip(ta, tb):
            perm[i] = j
    inv = {b: a for a, b in enumerate(perm)}
    for i, joint in enumerate(A.joints):
        pb = B.joints[perm[i]].parent
        if (inv[pb] if pb >= 0 else -1) != joint.parent:
            raise RobotFileError(str(B.source or B.name), "joints",
                                 f"the chains differ in shape: joint '{A.joint_names[i]}' of {A.name} "
                                 f"and its match '{B.joint_names[perm[i]]}' hang from different joints")
        if joint.type != B.joints[perm[i]].type:
            raise RobotFileError(str(B.source or B.name), "joints",
                                 f"joint '{B.joint_names[perm[i]]}' is {B.joints[perm[i]].type}, its match "
                                 f"'{A.joint_names[i]}' in {A.name} is {joint.type}")
    return perm, how


# -- lines ----------------------------------------------------------------------------------

def lines(robot, q) -> tuple[np.ndarray, np.ndarray]:
    """A point on and the direction of every joint's axis in frame 0: (..., n, 3) each."""
    q = np.asarray(q, float)
    A0 = robot.forward_kinematics(q)
    pts, dirs = np.empty(q.shape + (3,)), np.empty(q.shape + (3,))
    for i, j in enumerate(robot.joints):
        P = (robot.base if j.parent < 0 else A0[..., j.parent, :, :]) @ j.pre
        pts[..., i, :] = P[..., :3, 3]
        dirs[..., i, :] = P[..., :3, :3] @ np.asarray(j.axis, float)
    return pts, dirs


def common_perpendicular(p1, d1, p2, d2):
    """Feet f1 on line 1 and f2 on line 2 of the shortest segment between them; for parallel
    lines f1 = p1 and f2 its projection on line 2. Works on stacks (..., 3)."""
    w = p2 - p1
    b = np.sum(d1 * d2, -1)
    den = 1.0 - b * b
    par = den < PARALLEL
    safe = np.where(par, 1.0, den)
    t1 = np.where(par, 0.0, (np.sum(w * d1, -1) - b * np.sum(w * d2, -1)) / safe)
    t2 = np.where(par, -np.sum(w * d2, -1), (b * np.sum(w * d1, -1) - np.sum(w * d2, -1)) / safe)
    return p1 + t1[..., None] * d1, p2 + t2[..., None] * d2


def project(p, o, d):
    """Projection of points p onto the line (o, d)."""
    return o + np.sum((p - o) * d, -1)[..., None] * d


def anchors(robot, pts, dirs) -> np.ndarray:
    """anchor_i (..., n, 3): see the module docstring."""
    out = np.empty_like(pts)
    children = [[c for c, j in enumerate(robot.joints) if j.parent == i] for i in range(robot.dof)]
    for i, j in enumerate(robot.joints):
        o, d = pts[..., i, :], dirs[..., i, :]
        if j.parent >= 0:
            p, dp = pts[..., j.parent, :], dirs[..., j.parent, :]
            f, _ = common_perpendicular(o, d, p, dp)
            par = 1.0 - np.sum(d * dp, -1) ** 2 < PARALLEL
            out[..., i, :] = np.where(par[..., None], project(out[..., j.parent, :], o, d), f)
        elif children[i]:
            c = children[i][0]
            f, _ = common_perpendicular(o, d, pts[..., c, :], dirs[..., c, :])
            par = 1.0 - np.sum(d * dirs[..., c, :], -1) ** 2 < PARALLEL
            out[..., i, :] = np.where(par[..., None], project(np.zeros(3), o, d), f)
        else:
            out[..., i, :] = project(np.zeros(3), o, d)
    return out


def line_distance(pa, da, pb, db):
    """Distance between two lines: the largest of each anchor's distance to the other line
    (for lines that should coincide)."""
    da_ = np.cross(pb - pa, da)
    db_ = np.cross(pa - pb, db)
    return np.maximum(np.linalg.norm(da_, axis=-1), np.linalg.norm(db_, axis=-1))


def angle_between(u, v):
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, -1))


def size(robot) -> float:
    """A length scale of the arm: the largest distance of an anchor from the first, at zero (≥ 0.1 m
    so that a tiny robot still has a sensible scale for directions)."""
    q0 = zero(robot)
    p, d = lines(robot, q0)
    a = anchors(robot, p, d)
    return float(max(np.linalg.norm(a - a[0], axis=-1).max(), 0.1))


def zero(robot) -> np.ndarray:
    return np.zeros(robot.dof)


# -- rigid fits -----------------------------------------------------------------------------

def kabsch(P, Q, w=None) -> np.ndarray:
    """The rigid T (4×4) minimising Σ w |T p − q|² (Umeyama without scale)."""
    w = np.ones(len(P)) if w is None else np.asarray(w, float)
    w = w / w.sum()
    cp, cq = w @ P, w @ Q
    H = ((P - cp) * w[:, None]).T @ (Q - cq)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    R = Vt.T @ D @ U.T
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, cq - R @ cp
    return T


def rotation_between(u, v) -> np.ndarray:
    """The smallest rotation (3×3) taking unit u to unit v."""
    c = float(np.dot(u, v))
    k = np.cross(u, v)
    s = np.linalg.norm(k)
    if s < PARALLEL:
        if c > 0:
            return np.eye(3)
        perp = np.cross(u, [1.0, 0, 0]) if abs(u[0]) < 0.9 else np.cross(u, [0, 1.0, 0])
        perp /= np.linalg.norm(perp)
        return 2 * np.outer(perp, perp) - np.eye(3)
    K = tf.skew(k / s)
    return np.eye(3) + s * K + (1 - c) * K @ K


def base_rotation(da, db, ga, gb) -> np.ndarray:
    """First guess of the base rotation: B's first axis onto A's (or onto its reverse, when that
    is what brings the gravities together), then turned about it to bring B's gravity nearest A's.
    The kinematics come first: a gravity that cannot be matched stays a difference."""
    best = None
    for target in (da, -da):
        R1 = rotation_between(db, target)
        g1 = R1 @ gb
        u, v = g1 - np.dot(g1, da) * da, ga - np.dot(ga, da) * da
        psi = float(np.arctan2(np.dot(np.cross(u, v), da), np.dot(u, v))) if (
            np.linalg.norm(u) > 1e-12 and np.linalg.norm(v) > 1e-12) else 0.0
        R = tf.motion("revolute", da, psi)[:3, :3] @ R1
        res = float(np.linalg.norm(R @ gb - ga))
        if best is None or res < best[0] - 1e-9 * max(np.linalg.norm(ga), 1.0):
            best = (res, R)
    return best[1]


# -- B in A's terms -------------------------------------------------------------------------

def absorbed(B, perm, sign, offset, align, name=None):
    """Robot B with A's joint order (perm), each joint's sign and offset absorbed
    (pre' = pre · exp(Q θ), axis' = s · axis) and its base and gravity moved by `align`."""
    inv = {b: a for a, b in enumerate(perm)}
    joints, links = [], []
    for i, b in enumerate(perm):
        j = B.joints[b]
        pre = j.pre @ tf.motion(j.type, j.axis, offset[i])
        lim = np.sort((np.asarray(j.limits, float) - offset[i]) * sign[i])
        joints.append(dataclasses.replace(j, pre=pre, axis=sign[i] * np.asarray(j.axis, float),
                                          parent=inv[j.parent] if j.parent >= 0 else -1,
                                          limits=(float(lim[0]), float(lim[1]))))
        links.append(B.links[b])
    return lagdyn.Robot(name=name or B.name, joints=joints, links=links,
                        g=align[:3, :3] @ np.asarray(B.g, float), base=align @ B.base,
                        source=B.source, kind=B.kind)


def _children(robot, i):
    return [c for c, j in enumerate(robot.joints) if j.parent == i]


def _features(robot, pts, dirs, anc, i, L, flip=False):
    """Vectors carried by link i, for the fit of joint i's zero: for each child axis, its
    perpendicular offset from axis i and L times its direction (negated if `flip`); and the
    positions along axis i of the children's anchors (for a prismatic joint)."""
    o, a = anc[i], dirs[i]
    vecs, along = [], []
    for c in _children(robot, i):
        f_i, f_c = common_perpendicular(o, a, pts[c], dirs[c])
        vecs.append(f_c - f_i)
        vecs.append(L * (-dirs[c] if flip else dirs[c]))
        if 1.0 - float(np.dot(a, dirs[c])) ** 2 >= PARALLEL:
            along.append(float(np.dot(f_i - o, a)))
    return vecs, along


def _angle_fit(a, vb, va):
    """φ about unit a taking the vectors vb onto va best, and the residual."""
    if not va:
        return 0.0, 0.0, 0.0
    ub = np.array(vb) - np.outer(np.array(vb) @ a, a)
    ua = np.array(va) - np.outer(np.array(va) @ a, a)
    y = float(np.sum(np.cross(ub, ua) @ a))
    x = float(np.sum(ub * ua))
    weight = float(np.sqrt(np.sum(ub * ub) * np.sum(ua * ua)))
    phi = float(np.arctan2(y, x)) if weight > 0 else 0.0
    R = tf.motion("revolute", a, phi)[:3, :3]
    res = float(np.sqrt(np.sum((np.array(vb) @ R.T - np.array(va)) ** 2)))
    return phi, res, weight


def match(A, B, joints: dict[str, str] | None = None, samples: int = KABSCH_STATES, seed: int = 0) -> Match:
    perm, how = match_joints(A, B, joints)
    n = A.dof
    L = size(A)
    sign, offset = np.ones(n), np.zeros(n)
    determined = [True] * n
    notes = []
    order = topological(A)

    # 1. first guess of the alignment: first axis and gravity
    pa, da = lines(A, zero(A))
    Bo = absorbed(B, perm, sign, offset, np.eye(4))
    pb, db = lines(Bo, zero(Bo))
    r = order[0]
    R0 = base_rotation(da[r], db[r], np.asarray(A.g, float), np.asarray(Bo.g, float))
    align = np.eye(4)
    align[:3, :3] = R0
    Bo = absorbed(B, perm, sign, offset, align)
    pb, db = lines(Bo, zero(Bo))
    align[:3, 3] = anchors(A, pa, da)[r] - anchors(Bo, pb, db)[r]

    for sweep in range(2):
        sign, offset, determined = _fit_zeros(A, B, perm, align, order, L, notes if sweep else [], seed)
        # 3. refine the alignment on the joints that agree
        rng = np.random.default_rng(seed)
        lim = A.limits
        qs = np.vstack([zero(A), rng.uniform(lim[:, 0], lim[:, 1], size=(samples, n))])
        B1 = absorbed(B, perm, sign, offset, align)
        pa, da = lines(A, qs)
        pb, db = lines(B1, qs)
        aa, ab = anchors(A, pa, da), anchors(B1, pb, db)
        dist = line_distance(aa, da, ab, db).max(axis=0)
        ang = angle_between(da, db).max(axis=0)
        agree = []
        for i in order:
            if dist[i] > 1e-6 * L or ang[i] > 1e-6:
                break
            agree.append(i)
        if agree:
            P = np.concatenate([ab[:, agree].reshape(-1, 3), (ab + L * db)[:, agree].reshape(-1, 3)])
            Q = np.concatenate([aa[:, agree].reshape(-1, 3), (aa + L * da)[:, agree].reshape(-1, 3)])
            if np.linalg.svd(P - P.mean(0), compute_uv=False)[1] > 1e-9 * L:
                align = kabsch(P, Q) @ align
    B1 = absorbed(B, perm, sign, offset, align)
    return Match(perm=perm, how=how, sign=sign, offset=offset, determined=determined, align=align,
                 B1=B1, notes=notes)


def _fit_zeros(A, B, perm, align, order, L, notes, seed=0):
    """Step 2 of the module docstring: sign and offset of each joint, from the base out."""
    n = A.dof
    lim = A.limits
    qs = np.vstack([zero(A), np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(KABSCH_STATES, n))])
    sign, offset, determined = _fit_from(A, B, perm, align, order, 0, np.ones(n), np.zeros(n), [True] * n,
                                         L, qs, branch=True)
    for i in order:
        if not determined[i]:
            notes.append(f"joint '{A.joint_names[i]}': no axis beyond it fixes its zero; taken as in the file.")
    return sign, offset, determined


def _fit_from(A, B, perm, align, order, start, sign, offset, determined, L, qs, branch):
    """Fit the joints order[start:], the earlier ones fixed. A tie (two zeros that fit the next
    axes equally) is settled by fitting the rest of the chain both ways and keeping the one that
    leaves the smaller mismatch (`_mismatch`); inside that look-ahead a tie keeps the first."""
    sign, offset, determined = sign.copy(), offset.copy(), list(determined)
    pa, da = lines(A, zero(A))
    aa = anchors(A, pa, da)
    for pos in range(start, len(order)):
        i = order[pos]
        B1 = absorbed(B, perm, sign, offset, align)
        pb, db = lines(B1, zero(B1))
        if float(np.dot(da[i], db[i])) < 0:
            sign[i] = -sign[i]
            B1 = absorbed(B, perm, sign, offset, align)
        delta, ok = _fit_one(A, B1, i, pa, da, aa, L)
        if ok is None:
            if not branch:
                delta, ok = delta[0], True
            else:
                best = None
                for d in delta:
                    off = offset.copy()
                    off[i] += sign[i] * d
                    s2, o2, _ = _fit_from(A, B, perm, align, order, pos + 1, sign, off, determined, L, qs, False)
                    score = _mismatch(A, absorbed(B, perm, s2, o2, align), qs, L) + FLIP_COST * L * np.sum(s2 < 0)
                    if best is None or score < best[0] - 1e-9 * L:
                        best = (score, d)
                delta, ok = best[1], True
        offset[i] += sign[i] * delta
        determined[i] = ok
    return sign, offset, determined


def _mismatch(A, B1, qs, L):
    """Σ over states and joints of the distance between the axes (plus L times their angle) and
    of the distance between the centres of mass: how far B1 is from A."""
    pa, da = lines(A, qs)
    pb, db = lines(B1, qs)
    aa, ab = anchors(A, pa, da), anchors(B1, pb, db)
    total = float(np.sum(line_distance(aa, da, ab, db)) + L * np.sum(angle_between(da, db)))
    Wa, Wb = A.forward_kinematics(qs), B1.forward_kinematics(qs)
    for i in range(A.dof):
        ca = np.einsum("bij,j->bi", Wa[:, i, :3, :3], A.links[i].com) + Wa[:, i, :3, 3]
        cb = np.einsum("bij,j->bi", Wb[:, i, :3, :3], B1.links[i].com) + Wb[:, i, :3, 3]
        total += float(np.sum(np.linalg.norm(ca - cb, axis=-1)))
    return total


def _fit_one(A, B1, i, pa, da, aa, L):
    """The correction of joint i's zero (rad or m), and whether it is determined (True),
    undetermined (False), or a tie between the candidates returned as a tuple (None)."""
    pb, db = lines(B1, zero(B1))
    ab = anchors(B1, pb, db)
    # move B's link i so that its axis i lies on A's (the fit is about the common axis)
    Rm = rotation_between(db[i], da[i])
    move = lambda p: (p - ab[i]) @ Rm.T + aa[i]
    pbm, dbm = move(pb), db @ Rm.T
    abm = move(ab)
    va, along_a = _features(A, pa, da, aa, i, L)
    if A.joints[i].type == "prismatic":
        vb, along_b = _features(B1, pbm, dbm, abm, i, L)
        if not along_a:
            return 0.0, False
        return float(np.mean(np.array(along_a) - np.array(along_b))), True
    vb, _ = _features(B1, pbm, dbm, abm, i, L)
    phi, res, w = _angle_fit(da[i], vb, va)
    if w < (1e-9 * L) ** 2:
        return 0.0, False
    vf, _ = _features(B1, pbm, dbm, abm, i, L, flip=True)
    phf, resf, wf = _angle_fit(da[i], vf, va)
    if resf < res - 1e-9 * L:
        return phf, True
    if abs(resf - res) <= 1e-9 * L and abs(np.angle(np.exp(1j * (phf - phi)))) > 1e-6:
        return (phi, phf), None
    return phi, True
