"""The compiled kernels of the fast path (numba), one per quantity, over a chunk of samples.

Layout: a robot's constants are one flat float64 array (`lagdyn.arrays`, fields at the named
offsets below); the per-sample intermediates of a chunk of at most CHUNK samples live in one
work array w[i, slot, b] (joint i, a named slot, sample b innermost), so every statement below
is a loop over b that the compiler turns into SIMD over samples. One sample (B = 1) runs the
same code with a chunk of one.

Frames: F_i = ⁰A_{p(i)} · pre_i · R_k · exp(q_i e_z) · (R_kᵀ post_i), with R_k turning z onto the
joint axis, is the frame in which joint i moves about (along) z; every constant of link i
(its pseudo-inertia J_i) is stored in F_i, so ⁰A_i never needs to be formed (`poses` forms it).

Symbols are those of lagdyn.fast: Q̄_i = (W, V) joint i's generator in frame 0, J̄_i = (Σ, h, m)
link i's pseudo-inertia in frame 0, J̃_i the composite over the subtree of i.
"""
from __future__ import annotations

import numpy as np

from .jit import kernel

CHUNK = 64                 # samples per chunk: the work array stays in cache

# -- the robot's constants: head, then one record of RECORD numbers per joint ----------------
HEAD = 4                   # n, g (3)
PARENT, REVOLUTE, STANDARD = 0, 1, 2      # parent index; 1 revolute / 0 prismatic; 1 if Q_i is F_i's z
C_ = 3                     # 3x4 placement F_{p(i)} (or frame 0) -> frame before motion
TWIST = 15                 # Q_i as (w, v) in F_{p(i)} (or frame 0) coordinates
D_ = 21                    # 3x4 F_i -> link frame i
LM, LH, LS = 33, 34, 37    # link i's J_i in F_i: m, h = m c (3), Σ (xx yy zz xy xz yz)
MSUB = 43                  # composite mass of the subtree of i
RECORD = 44

# -- slots of the work array ----------------------------------------------------------------
FR = 0                     # F_i: R (9, row-major), p (3)
W_, V_ = 12, 15            # Q̄_i = (W, V) in frame 0
SL, HL = 18, 24            # J̄_i: Σ̄ (6), h̄ (3)
S_, H_ = 27, 33            # J̃_i: Σ̃ (6), h̃ (3)
COS, SIN = 36, 37          # cos q, sin q (revolute) or 1, 0 (prismatic)
OW, OV, ODW, ODV = 38, 41, 44, 47          # Ω_i, Ω̇_i
QDW, QDV = 50, 53          # Q̄̇_i = [Ω_{p(i)}, Q̄_i]
FF, FV = 56, 65            # F̃_i = Σ_subtree (Ω̇ + Ω²) J̄: 3x3 (9), 3 (top block)
KK, KV = 68, 77            # K̃_i = Σ_subtree Ω J̄: 3x3 (9), 3
DQ = 80                    # q (prismatic) or 0 (revolute)
SLOTS = 81

# -- what `evaluate` computes (named flags, combined with |) --------------------------------
POSES = 1                  # ⁰A_i into mat (B, n, 16)
MASS = 2                   # M into mat (B, n, n)
FORCES = 4                 # C into vec[0] ...
WITH_ACCELERATION = 8      # ... plus M q̈ (q̈ from the third state argument)
WITH_GRAVITY = 16          # ... plus G
GRAVITY = 32               # G into vec[1] (vec[0] if FORCES is not asked)
CORIOLIS_MATRIX = 64       # Christoffel C into mat (B, n, n)
FORWARD = 128              # q̈ = M⁻¹ (τ − C − G) into vec[0], τ the third state argument
INERTIA = MASS | FORCES | CORIOLIS_MATRIX | FORWARD     # what needs the Σ̄ of each link

# six symmetric entries (xx yy zz xy xz yz) by (row, column)
_SYM = ((0, 3, 4), (3, 1, 5), (4, 5, 2))


@kernel
def kinematics(q, c0, bc, pack, w, inertia):
    """F_i, Q̄_i and (inertia: J̄_i and J̃_i; else only h̄, h̃) for samples c0..c0+bc of q (B, n).

    F_i = F_p · C_i · exp(q_i e_z); Q̄_i = F_i's z axis through its origin (or Ad(F_p) Q_i);
    J̄_i = F_i J_i F_iᵀ: Σ̄ = R Σ Rᵀ + p h̄ᵀ + h̄ pᵀ − m p pᵀ with h̄ = R h + m p; J̃ by subtree sums."""
    n = int(pack[0])
    for i in range(n):
        r = HEAD + i * RECORD
        p = int(pack[r + PARENT])
        rev = pack[r + REVOLUTE] > 0.5
        rv = 1.0 if rev else 0.0
        pv = 1.0 - rv
        if rev:
            for b in range(bc):
                w[i, COS, b] = np.cos(q[c0 + b, i])
                w[i, SIN, b] = np.sin(q[c0 + b, i])
                w[i, DQ, b] = 0.0
        else:
            for b in range(bc):
                w[i, COS, b] = 1.0
                w[i, SIN, b] = 0.0
                w[i, DQ, b] = q[c0 + b, i]
        c00, c01, c02, c03 = pack[r + C_], pack[r + C_ + 1], pack[r + C_ + 2], pack[r + C_ + 3]
        c10, c11, c12, c13 = pack[r + C_ + 4], pack[r + C_ + 5], pack[r + C_ + 6], pack[r + C_ + 7]
        c20, c21, c22, c23 = pack[r + C_ + 8], pack[r + C_ + 9], pack[r + C_ + 10], pack[r + C_ + 11]
        if p < 0:                                # P = C_i (frame 0 already folded in)
            for b in range(bc):
                p00, p01, p02, t0 = c00, c01, c02, c03
                p10, p11, p12, t1 = c10, c11, c12, c13
                p20, p21, p22, t2 = c20, c21, c22, c23
                cq, sq, dq = w[i, COS, b], w[i, SIN, b], w[i, DQ, b]
                # · exp(q e_z): Rz(q) turns columns 0 and 1 (cq, sq = cos, sin), Tz(q) moves the
                # origin along column 2 (dq = q); the other is the identity (cq, sq, dq = 1, 0, 0)
                w[i, FR, b], w[i, FR + 1, b], w[i, FR + 2, b] = cq * p00 + sq * p01, cq * p01 - sq * p00, p02
                w[i, FR + 3, b], w[i, FR + 4, b], w[i, FR + 5, b] = cq * p10 + sq * p11, cq * p11 - sq * p10, p12
                w[i, FR + 6, b], w[i, FR + 7, b], w[i, FR + 8, b] = cq * p20 + sq * p21, cq * p21 - sq * p20, p22
                t0, t1, t2 = t0 + dq * p02, t1 + dq * p12, t2 + dq * p22
                w[i, FR + 9, b], w[i, FR + 10, b], w[i, FR + 11, b] = t0, t1, t2
                # Q̄_i along F_i's z axis: (z, o × z) revolute, (0, z) prismatic
                w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b] = rv * p02, rv * p12, rv * p22
                w[i, V_, b] = rv * (t1 * p22 - t2 * p12) + pv * p02
                w[i, V_ + 1, b] = rv * (t2 * p02 - t0 * p22) + pv * p12
                w[i, V_ + 2, b] = rv * (t0 * p12 - t1 * p02) + pv * p22
        else:                                    # P = F_p · C_i
            for b in range(bc):
                f00, f01, f02 = w[p, FR, b], w[p, FR + 1, b], w[p, FR + 2, b]
                f10, f11, f12 = w[p, FR + 3, b], w[p, FR + 4, b], w[p, FR + 5, b]
                f20, f21, f22 = w[p, FR + 6, b], w[p, FR + 7, b], w[p, FR + 8, b]
                p00 = f00 * c00 + f01 * c10 + f02 * c20
                p01 = f00 * c01 + f01 * c11 + f02 * c21
                p02 = f00 * c02 + f01 * c12 + f02 * c22
                t0 = f00 * c03 + f01 * c13 + f02 * c23 + w[p, FR + 9, b]
                p10 = f10 * c00 + f11 * c10 + f12 * c20
                p11 = f10 * c01 + f11 * c11 + f12 * c21
                p12 = f10 * c02 + f11 * c12 + f12 * c22
                t1 = f10 * c03 + f11 * c13 + f12 * c23 + w[p, FR + 10, b]
                p20 = f20 * c00 + f21 * c10 + f22 * c20
                p21 = f20 * c01 + f21 * c11 + f22 * c21
                p22 = f20 * c02 + f21 * c12 + f22 * c22
                t2 = f20 * c03 + f21 * c13 + f22 * c23 + w[p, FR + 11, b]
                cq, sq, dq = w[i, COS, b], w[i, SIN, b], w[i, DQ, b]
                # · exp(q e_z): Rz(q) turns columns 0 and 1 (cq, sq = cos, sin), Tz(q) moves the
                # origin along column 2 (dq = q); the other is the identity (cq, sq, dq = 1, 0, 0)
                w[i, FR, b], w[i, FR + 1, b], w[i, FR + 2, b] = cq * p00 + sq * p01, cq * p01 - sq * p00, p02
                w[i, FR + 3, b], w[i, FR + 4, b], w[i, FR + 5, b] = cq * p10 + sq * p11, cq * p11 - sq * p10, p12
                w[i, FR + 6, b], w[i, FR + 7, b], w[i, FR + 8, b] = cq * p20 + sq * p21, cq * p21 - sq * p20, p22
                t0, t1, t2 = t0 + dq * p02, t1 + dq * p12, t2 + dq * p22
                w[i, FR + 9, b], w[i, FR + 10, b], w[i, FR + 11, b] = t0, t1, t2
                # Q̄_i along F_i's z axis: (z, o × z) revolute, (0, z) prismatic
                w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b] = rv * p02, rv * p12, rv * p22
                w[i, V_, b] = rv * (t1 * p22 - t2 * p12) + pv * p02
                w[i, V_ + 1, b] = rv * (t2 * p02 - t0 * p22) + pv * p12
                w[i, V_ + 2, b] = rv * (t0 * p12 - t1 * p02) + pv * p22
        if pack[r + STANDARD] < 0.5:             # a generator given apart from the motion
            _generator(i, p, r, bc, pack, w)
        _link_inertia(i, r, bc, pack, w, inertia)
    _composite(n, bc, pack, w, inertia)


@kernel
def _generator(i, p, r, bc, pack, w):
    """Q̄_i = Ad(F_p) Q_i for a generator Q_i that is not F_i's z axis: w = R w', v = R v' + o × w."""
    t0, t1, t2 = pack[r + TWIST], pack[r + TWIST + 1], pack[r + TWIST + 2]
    u0, u1, u2 = pack[r + TWIST + 3], pack[r + TWIST + 4], pack[r + TWIST + 5]
    if p < 0:
        for b in range(bc):
            w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b] = t0, t1, t2
            w[i, V_, b], w[i, V_ + 1, b], w[i, V_ + 2, b] = u0, u1, u2
        return
    for b in range(bc):                          # w = R w', v = R v' + o × w
        for a in range(3):
            x, y, z = w[p, FR + 3 * a, b], w[p, FR + 3 * a + 1, b], w[p, FR + 3 * a + 2, b]
            w[i, W_ + a, b] = x * t0 + y * t1 + z * t2
            w[i, V_ + a, b] = x * u0 + y * u1 + z * u2
        o0, o1, o2 = w[p, FR + 9, b], w[p, FR + 10, b], w[p, FR + 11, b]
        x, y, z = w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b]
        w[i, V_, b] += o1 * z - o2 * y
        w[i, V_ + 1, b] += o2 * x - o0 * z
        w[i, V_ + 2, b] += o0 * y - o1 * x


@kernel
def _link_inertia(i, r, bc, pack, w, inertia):
    """J̄_i = F_i J_i F_iᵀ: h̄ = R h + m o; (inertia) Σ̄ = R Σ Rᵀ + o (R h)ᵀ + (R h) oᵀ + m o oᵀ."""
    m = pack[r + LM]
    h0, h1, h2 = pack[r + LH], pack[r + LH + 1], pack[r + LH + 2]
    sxx, syy, szz = pack[r + LS], pack[r + LS + 1], pack[r + LS + 2]
    sxy, sxz, syz = pack[r + LS + 3], pack[r + LS + 4], pack[r + LS + 5]
    for b in range(bc):
        r00, r01, r02 = w[i, FR, b], w[i, FR + 1, b], w[i, FR + 2, b]
        r10, r11, r12 = w[i, FR + 3, b], w[i, FR + 4, b], w[i, FR + 5, b]
        r20, r21, r22 = w[i, FR + 6, b], w[i, FR + 7, b], w[i, FR + 8, b]
        o0, o1, o2 = w[i, FR + 9, b], w[i, FR + 10, b], w[i, FR + 11, b]
        e0 = r00 * h0 + r01 * h1 + r02 * h2                  # R h
        e1 = r10 * h0 + r11 * h1 + r12 * h2
        e2 = r20 * h0 + r21 * h1 + r22 * h2
        w[i, HL, b] = e0 + m * o0
        w[i, HL + 1, b] = e1 + m * o1
        w[i, HL + 2, b] = e2 + m * o2
        if inertia:
            # T = R Σ (rows a), then Σ̄_ac = T_a · R_c + o_a e_c + e_a o_c + m o_a o_c
            t00 = r00 * sxx + r01 * sxy + r02 * sxz
            t01 = r00 * sxy + r01 * syy + r02 * syz
            t02 = r00 * sxz + r01 * syz + r02 * szz
            t10 = r10 * sxx + r11 * sxy + r12 * sxz
            t11 = r10 * sxy + r11 * syy + r12 * syz
            t12 = r10 * sxz + r11 * syz + r12 * szz
            t20 = r20 * sxx + r21 * sxy + r22 * sxz
            t21 = r20 * sxy + r21 * syy + r22 * syz
            t22 = r20 * sxz + r21 * syz + r22 * szz
            w[i, SL, b] = t00 * r00 + t01 * r01 + t02 * r02 + 2.0 * o0 * e0 + m * o0 * o0
            w[i, SL + 1, b] = t10 * r10 + t11 * r11 + t12 * r12 + 2.0 * o1 * e1 + m * o1 * o1
            w[i, SL + 2, b] = t20 * r20 + t21 * r21 + t22 * r22 + 2.0 * o2 * e2 + m * o2 * o2
            w[i, SL + 3, b] = t00 * r10 + t01 * r11 + t02 * r12 + o0 * e1 + e0 * o1 + m * o0 * o1
            w[i, SL + 4, b] = t00 * r20 + t01 * r21 + t02 * r22 + o0 * e2 + e0 * o2 + m * o0 * o2
            w[i, SL + 5, b] = t10 * r20 + t11 * r21 + t12 * r22 + o1 * e2 + e1 * o2 + m * o1 * o2


@kernel
def _composite(n, bc, pack, w, inertia):
    """J̃_i = Σ_{k ∈ subtree(i)} J̄_k, accumulated from the tips (children follow parents);
    Σ̄, h̄ (and Σ̃, h̃) are adjacent slots, so slot k of J̄ goes to slot k of J̃."""
    for i in range(n):
        if inertia:
            for b in range(bc):
                w[i, S_ + 0, b] = w[i, SL + 0, b]
                w[i, S_ + 1, b] = w[i, SL + 1, b]
                w[i, S_ + 2, b] = w[i, SL + 2, b]
                w[i, S_ + 3, b] = w[i, SL + 3, b]
                w[i, S_ + 4, b] = w[i, SL + 4, b]
                w[i, S_ + 5, b] = w[i, SL + 5, b]
                w[i, S_ + 6, b] = w[i, SL + 6, b]
                w[i, S_ + 7, b] = w[i, SL + 7, b]
                w[i, S_ + 8, b] = w[i, SL + 8, b]
        else:
            for b in range(bc):
                w[i, H_ + 0, b] = w[i, HL + 0, b]
                w[i, H_ + 1, b] = w[i, HL + 1, b]
                w[i, H_ + 2, b] = w[i, HL + 2, b]
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            if inertia:
                for b in range(bc):
                    w[p, S_ + 0, b] += w[i, S_ + 0, b]
                    w[p, S_ + 1, b] += w[i, S_ + 1, b]
                    w[p, S_ + 2, b] += w[i, S_ + 2, b]
                    w[p, S_ + 3, b] += w[i, S_ + 3, b]
                    w[p, S_ + 4, b] += w[i, S_ + 4, b]
                    w[p, S_ + 5, b] += w[i, S_ + 5, b]
                    w[p, S_ + 6, b] += w[i, S_ + 6, b]
                    w[p, S_ + 7, b] += w[i, S_ + 7, b]
                    w[p, S_ + 8, b] += w[i, S_ + 8, b]
            else:
                for b in range(bc):
                    w[p, H_ + 0, b] += w[i, H_ + 0, b]
                    w[p, H_ + 1, b] += w[i, H_ + 1, b]
                    w[p, H_ + 2, b] += w[i, H_ + 2, b]


@kernel
def _mass_into(n, bc, pack, w, M, o):
    """M[o + b]: m_ij = W_j·a_i + V_j·b_i for j on the path to i, with
    a_i = tr(Σ̃) W_i − Σ̃ W_i + h̃ × V_i and b_i = m̃ V_i − h̃ × W_i; 0 for i, j on different branches."""
    _zero_if_tree(n, bc, pack, M, o)
    for i in range(n):
        mi = pack[HEAD + i * RECORD + MSUB]
        for b in range(bc):
            w0, w1, w2 = w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b]
            v0, v1, v2 = w[i, V_, b], w[i, V_ + 1, b], w[i, V_ + 2, b]
            sxx, syy, szz = w[i, S_, b], w[i, S_ + 1, b], w[i, S_ + 2, b]
            sxy, sxz, syz = w[i, S_ + 3, b], w[i, S_ + 4, b], w[i, S_ + 5, b]
            h0, h1, h2 = w[i, H_, b], w[i, H_ + 1, b], w[i, H_ + 2, b]
            tr = sxx + syy + szz
            # a and b kept in the slots of Q̄̇ (free in this pass)
            w[i, QDW, b] = tr * w0 - (sxx * w0 + sxy * w1 + sxz * w2) + h1 * v2 - h2 * v1
            w[i, QDW + 1, b] = tr * w1 - (sxy * w0 + syy * w1 + syz * w2) + h2 * v0 - h0 * v2
            w[i, QDW + 2, b] = tr * w2 - (sxz * w0 + syz * w1 + szz * w2) + h0 * v1 - h1 * v0
            w[i, QDV, b] = mi * v0 - (h1 * w2 - h2 * w1)
            w[i, QDV + 1, b] = mi * v1 - (h2 * w0 - h0 * w2)
            w[i, QDV + 2, b] = mi * v2 - (h0 * w1 - h1 * w0)
        j = i
        while j >= 0:
            for b in range(bc):
                x = (w[j, W_, b] * w[i, QDW, b] + w[j, W_ + 1, b] * w[i, QDW + 1, b]
                     + w[j, W_ + 2, b] * w[i, QDW + 2, b] + w[j, V_, b] * w[i, QDV, b]
                     + w[j, V_ + 1, b] * w[i, QDV + 1, b] + w[j, V_ + 2, b] * w[i, QDV + 2, b])
                M[o + b, i, j] = x
                M[o + b, j, i] = x
            j = int(pack[HEAD + j * RECORD + PARENT])


@kernel
def _zero_if_tree(n, bc, pack, M, o):
    """M[o : o + bc] = 0 when the robot branches (entries of joints on different branches stay 0)."""
    for i in range(n):
        if int(pack[HEAD + i * RECORD + PARENT]) != i - 1:
            for b in range(bc):
                for a in range(n):
                    for c in range(n):
                        M[o + b, a, c] = 0.0
            return


@kernel
def _finite(x):
    """True when every entry of x is finite (x − x is 0 exactly then; NaN for ±inf and NaN)."""
    ok = True
    for v in x.ravel():
        ok &= (v - v) == 0.0
    return ok


@kernel
def _gravity_into(n, bc, pack, w, g0, g1, g2, out, o, add):
    """G_i = −g · Q̄_i J̃_i e₄ = −g · (W_i × h̃_i + m̃_i V_i), written into (or added to) out[o + b]."""
    for i in range(n):
        mi = pack[HEAD + i * RECORD + MSUB]
        for b in range(bc):
            w0, w1, w2 = w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b]
            h0, h1, h2 = w[i, H_, b], w[i, H_ + 1, b], w[i, H_ + 2, b]
            t0 = w1 * h2 - w2 * h1 + mi * w[i, V_, b]
            t1 = w2 * h0 - w0 * h2 + mi * w[i, V_ + 1, b]
            t2 = w0 * h1 - w1 * h0 + mi * w[i, V_ + 2, b]
            G = -(g0 * t0 + g1 * t1 + g2 * t2)
            if add:
                out[o + b, i] += G
            else:
                out[o + b, i] = G


@kernel
def _velocities(n, c0, bc, qd, qdd, pack, w, accel):
    """Ω_i = Ω_p + Q̄_i q̇_i;  Q̄̇_i = [Ω_p, Q̄_i];  Ω̇_i = Ω̇_p + Q̄̇_i q̇_i (+ Q̄_i q̈_i with accel);
    [(w1, v1), (w2, v2)] = (w1 × w2, w1 × v2 − w2 × v1)."""
    for i in range(n):
        p = int(pack[HEAD + i * RECORD + PARENT])
        for b in range(bc):
            x = qd[c0 + b, i]
            a = qdd[c0 + b, i] if accel else 0.0
            W0, W1, W2 = w[i, W_, b], w[i, W_ + 1, b], w[i, W_ + 2, b]
            V0, V1, V2 = w[i, V_, b], w[i, V_ + 1, b], w[i, V_ + 2, b]
            if p < 0:
                for s in range(3):
                    w[i, QDW + s, b] = 0.0
                    w[i, QDV + s, b] = 0.0
                w[i, OW, b], w[i, OW + 1, b], w[i, OW + 2, b] = W0 * x, W1 * x, W2 * x
                w[i, OV, b], w[i, OV + 1, b], w[i, OV + 2, b] = V0 * x, V1 * x, V2 * x
                w[i, ODW, b], w[i, ODW + 1, b], w[i, ODW + 2, b] = W0 * a, W1 * a, W2 * a
                w[i, ODV, b], w[i, ODV + 1, b], w[i, ODV + 2, b] = V0 * a, V1 * a, V2 * a
            else:
                o0, o1, o2 = w[p, OW, b], w[p, OW + 1, b], w[p, OW + 2, b]
                u0, u1, u2 = w[p, OV, b], w[p, OV + 1, b], w[p, OV + 2, b]
                qw0 = o1 * W2 - o2 * W1
                qw1 = o2 * W0 - o0 * W2
                qw2 = o0 * W1 - o1 * W0
                qv0 = o1 * V2 - o2 * V1 - (W1 * u2 - W2 * u1)
                qv1 = o2 * V0 - o0 * V2 - (W2 * u0 - W0 * u2)
                qv2 = o0 * V1 - o1 * V0 - (W0 * u1 - W1 * u0)
                w[i, QDW, b], w[i, QDW + 1, b], w[i, QDW + 2, b] = qw0, qw1, qw2
                w[i, QDV, b], w[i, QDV + 1, b], w[i, QDV + 2, b] = qv0, qv1, qv2
                w[i, OW, b], w[i, OW + 1, b], w[i, OW + 2, b] = o0 + W0 * x, o1 + W1 * x, o2 + W2 * x
                w[i, OV, b], w[i, OV + 1, b], w[i, OV + 2, b] = u0 + V0 * x, u1 + V1 * x, u2 + V2 * x
                w[i, ODW, b] = w[p, ODW, b] + qw0 * x + W0 * a
                w[i, ODW + 1, b] = w[p, ODW + 1, b] + qw1 * x + W1 * a
                w[i, ODW + 2, b] = w[p, ODW + 2, b] + qw2 * x + W2 * a
                w[i, ODV, b] = w[p, ODV, b] + qv0 * x + V0 * a
                w[i, ODV + 1, b] = w[p, ODV + 1, b] + qv1 * x + V1 * a
                w[i, ODV + 2, b] = w[p, ODV + 2, b] + qv2 * x + V2 * a


@kernel
def _force_into(n, bc, pack, w, out, o):
    """(M q̈ + C)_i = Tr(F̃_i Q̄_iᵀ), F = (Ω̇ + Ω²) J̄ = [Z Σ̄ + z h̄ᵀ | Z h̄ + m z],
    Z = ŵ_d + ŵ ŵ (ŵŵ = w wᵀ − |w|² 1), z = v_d + w × v."""
    for k in range(n):
        m = pack[HEAD + k * RECORD + LM]
        for b in range(bc):
            w0, w1, w2 = w[k, OW, b], w[k, OW + 1, b], w[k, OW + 2, b]
            d0, d1, d2 = w[k, ODW, b], w[k, ODW + 1, b], w[k, ODW + 2, b]
            ww = w0 * w0 + w1 * w1 + w2 * w2
            Z00, Z11, Z22 = w0 * w0 - ww, w1 * w1 - ww, w2 * w2 - ww
            Z01, Z10 = w0 * w1 - d2, w0 * w1 + d2
            Z02, Z20 = w0 * w2 + d1, w0 * w2 - d1
            Z12, Z21 = w1 * w2 - d0, w1 * w2 + d0
            z0 = w[k, ODV, b] + w1 * w[k, OV + 2, b] - w2 * w[k, OV + 1, b]
            z1 = w[k, ODV + 1, b] + w2 * w[k, OV, b] - w0 * w[k, OV + 2, b]
            z2 = w[k, ODV + 2, b] + w0 * w[k, OV + 1, b] - w1 * w[k, OV, b]
            sxx, syy, szz = w[k, SL, b], w[k, SL + 1, b], w[k, SL + 2, b]
            sxy, sxz, syz = w[k, SL + 3, b], w[k, SL + 4, b], w[k, SL + 5, b]
            h0, h1, h2 = w[k, HL, b], w[k, HL + 1, b], w[k, HL + 2, b]
            w[k, FF, b] = Z00 * sxx + Z01 * sxy + Z02 * sxz + z0 * h0
            w[k, FF + 1, b] = Z00 * sxy + Z01 * syy + Z02 * syz + z0 * h1
            w[k, FF + 2, b] = Z00 * sxz + Z01 * syz + Z02 * szz + z0 * h2
            w[k, FF + 3, b] = Z10 * sxx + Z11 * sxy + Z12 * sxz + z1 * h0
            w[k, FF + 4, b] = Z10 * sxy + Z11 * syy + Z12 * syz + z1 * h1
            w[k, FF + 5, b] = Z10 * sxz + Z11 * syz + Z12 * szz + z1 * h2
            w[k, FF + 6, b] = Z20 * sxx + Z21 * sxy + Z22 * sxz + z2 * h0
            w[k, FF + 7, b] = Z20 * sxy + Z21 * syy + Z22 * syz + z2 * h1
            w[k, FF + 8, b] = Z20 * sxz + Z21 * syz + Z22 * szz + z2 * h2
            w[k, FV, b] = Z00 * h0 + Z01 * h1 + Z02 * h2 + z0 * m
            w[k, FV + 1, b] = Z10 * h0 + Z11 * h1 + Z12 * h2 + z1 * m
            w[k, FV + 2, b] = Z20 * h0 + Z21 * h1 + Z22 * h2 + z2 * m
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            for s in range(12):
                for b in range(bc):
                    w[p, FF + s, b] += w[i, FF + s, b]
    for i in range(n):
        for b in range(bc):
            out[o + b, i] = (w[i, W_, b] * (w[i, FF + 7, b] - w[i, FF + 5, b])
                              + w[i, W_ + 1, b] * (w[i, FF + 2, b] - w[i, FF + 6, b])
                              + w[i, W_ + 2, b] * (w[i, FF + 3, b] - w[i, FF + 1, b])
                              + w[i, FV, b] * w[i, V_, b] + w[i, FV + 1, b] * w[i, V_ + 1, b]
                              + w[i, FV + 2, b] * w[i, V_ + 2, b])


@kernel
def _twist_times(w, j, TW, TV, i, SS, HH, m, XX, XV, bc):
    """Row j's slots (XX, XV) = top 3x4 block of T_j J_i for the twist T_j = (w, v) in row j's
    slots (TW, TV) and J_i = (Σ in row i's SS, h in HH, m): [ŵ Σ + v hᵀ | ŵ h + m v]."""
    for b in range(bc):
        w0, w1, w2 = w[j, TW, b], w[j, TW + 1, b], w[j, TW + 2, b]
        v0, v1, v2 = w[j, TV, b], w[j, TV + 1, b], w[j, TV + 2, b]
        sxx, syy, szz = w[i, SS, b], w[i, SS + 1, b], w[i, SS + 2, b]
        sxy, sxz, syz = w[i, SS + 3, b], w[i, SS + 4, b], w[i, SS + 5, b]
        h0, h1, h2 = w[i, HH, b], w[i, HH + 1, b], w[i, HH + 2, b]
        w[j, XX, b] = w1 * sxz - w2 * sxy + v0 * h0
        w[j, XX + 1, b] = w1 * syz - w2 * syy + v0 * h1
        w[j, XX + 2, b] = w1 * szz - w2 * syz + v0 * h2
        w[j, XX + 3, b] = w2 * sxx - w0 * sxz + v1 * h0
        w[j, XX + 4, b] = w2 * sxy - w0 * syz + v1 * h1
        w[j, XX + 5, b] = w2 * sxz - w0 * szz + v1 * h2
        w[j, XX + 6, b] = w0 * sxy - w1 * sxx + v2 * h0
        w[j, XX + 7, b] = w0 * syy - w1 * sxy + v2 * h1
        w[j, XX + 8, b] = w0 * syz - w1 * sxz + v2 * h2
        w[j, XV, b] = w1 * h2 - w2 * h1 + m * v0
        w[j, XV + 1, b] = w2 * h0 - w0 * h2 + m * v1
        w[j, XV + 2, b] = w0 * h1 - w1 * h0 + m * v2


@kernel
def _trace_into(w, a, l, i, C, c0, bc, row, col):
    """C[row, col] = Tr(([X | x]_a + ŵ_a K̃_l) Q̄_iᵀ) with [X | x]_a in row a's FF, FV slots."""
    for b in range(bc):
        w0, w1, w2 = w[a, W_, b], w[a, W_ + 1, b], w[a, W_ + 2, b]
        # [X | x] += ŵ_a [K | k]_l
        x01 = w[a, FF + 1, b] + w1 * w[l, KK + 7, b] - w2 * w[l, KK + 4, b]
        x02 = w[a, FF + 2, b] + w1 * w[l, KK + 8, b] - w2 * w[l, KK + 5, b]
        x10 = w[a, FF + 3, b] + w2 * w[l, KK, b] - w0 * w[l, KK + 6, b]
        x12 = w[a, FF + 5, b] + w2 * w[l, KK + 2, b] - w0 * w[l, KK + 8, b]
        x20 = w[a, FF + 6, b] + w0 * w[l, KK + 3, b] - w1 * w[l, KK, b]
        x21 = w[a, FF + 7, b] + w0 * w[l, KK + 4, b] - w1 * w[l, KK + 1, b]
        y0 = w[a, FV, b] + w1 * w[l, KV + 2, b] - w2 * w[l, KV + 1, b]
        y1 = w[a, FV + 1, b] + w2 * w[l, KV, b] - w0 * w[l, KV + 2, b]
        y2 = w[a, FV + 2, b] + w0 * w[l, KV + 1, b] - w1 * w[l, KV, b]
        C[c0 + b, row, col] = (w[i, W_, b] * (x21 - x12) + w[i, W_ + 1, b] * (x02 - x20)
                               + w[i, W_ + 2, b] * (x10 - x01)
                               + y0 * w[i, V_, b] + y1 * w[i, V_ + 1, b] + y2 * w[i, V_ + 2, b])


@kernel
def _cholesky_solve(M, tau, bias, x):
    """x = M⁻¹ (τ − bias) with M = L Lᵀ (L overwrites M's lower triangle); an M that is not
    positive definite (a non-physical model) is solved by elimination with partial pivoting."""
    n = M.shape[0]
    for j in range(n):                           # x keeps M's diagonal until the solve
        x[j] = M[j, j]
    for j in range(n):
        s = x[j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        if not s > 0.0:
            _pivoting_solve(M, tau, bias, x)
            return
        d = np.sqrt(s)
        M[j, j] = d
        for i in range(j + 1, n):
            t = M[i, j]
            for k in range(j):
                t -= M[i, k] * M[j, k]
            M[i, j] = t / d
    for i in range(n):                           # L y = τ − bias
        t = tau[i] - bias[i]
        for k in range(i):
            t -= M[i, k] * x[k]
        x[i] = t / M[i, i]
    for i in range(n - 1, -1, -1):               # Lᵀ x = y
        t = x[i]
        for k in range(i + 1, n):
            t -= M[k, i] * x[k]
        x[i] = t / M[i, i]


@kernel
def _pivoting_solve(M, tau, bias, x):
    """x = M⁻¹ (τ − bias) by Gaussian elimination with partial pivoting, from M's upper triangle
    and x holding its diagonal (the lower triangle may hold a partial Cholesky factor). NaN if singular."""
    n = M.shape[0]
    A = np.empty((n, n + 1))
    for i in range(n):
        for j in range(n):
            A[i, j] = M[i, j] if j > i else M[j, i]
        A[i, i] = x[i]
        A[i, n] = tau[i] - bias[i]
    for j in range(n):
        piv = j
        for i in range(j + 1, n):
            if abs(A[i, j]) > abs(A[piv, j]):
                piv = i
        if A[piv, j] == 0.0:
            for i in range(n):
                x[i] = np.nan
            return
        if piv != j:
            for c in range(n + 1):
                A[j, c], A[piv, c] = A[piv, c], A[j, c]
        for i in range(j + 1, n):
            f = A[i, j] / A[j, j]
            for c in range(j, n + 1):
                A[i, c] -= f * A[j, c]
    for i in range(n - 1, -1, -1):
        t = A[i, n]
        for k in range(i + 1, n):
            t -= A[i, k] * x[k]
        x[i] = t / A[i, i]


@kernel
def evaluate(flags, q, qd, qdd, pack, mat, vec):
    """The quantities named by `flags` for the B states (q, q̇, q̈ or τ), chunk by chunk; one
    kinematics pass per chunk serves them all. Returns False if any input entry is not finite."""
    B, n = q.shape
    bcmax = min(B, CHUNK)
    w = np.empty((n, SLOTS, bcmax))
    forward = (flags & FORWARD) != 0
    Mc = np.empty((bcmax if forward else 0, n, n))
    bias = np.empty((bcmax if forward else 0, n))
    inertia = (flags & INERTIA) != 0
    gslot = 1 if flags & FORCES else 0
    for c0 in range(0, B, CHUNK):
        bc = min(CHUNK, B - c0)
        kinematics(q, c0, bc, pack, w, inertia)
        if flags & POSES:
            _poses_into(n, bc, pack, w, mat, c0)
        if flags & MASS:
            _mass_into(n, bc, pack, w, mat, c0)
        if flags & CORIOLIS_MATRIX:
            _velocities(n, c0, bc, qd, qdd, pack, w, False)
            _coriolis_matrix_into(n, bc, pack, w, mat, c0)
        if flags & FORCES:
            _velocities(n, c0, bc, qd, qdd, pack, w, (flags & WITH_ACCELERATION) != 0)
            _force_into(n, bc, pack, w, vec[0], c0)
            if flags & WITH_GRAVITY:
                _gravity_into(n, bc, pack, w, pack[1], pack[2], pack[3], vec[0], c0, True)
        if flags & GRAVITY:
            _gravity_into(n, bc, pack, w, pack[1], pack[2], pack[3], vec[gslot], c0, False)
        if forward:
            _mass_into(n, bc, pack, w, Mc, 0)
            _velocities(n, c0, bc, qd, qdd, pack, w, False)
            _force_into(n, bc, pack, w, bias, 0)
            _gravity_into(n, bc, pack, w, pack[1], pack[2], pack[3], bias, 0, True)
            for b in range(bc):
                _cholesky_solve(Mc[b], qdd[c0 + b], bias[b], vec[0, c0 + b])
    return _finite(q) and _finite(qd) and _finite(qdd)


@kernel
def _poses_into(n, bc, pack, w, A, o):
    """A[o + b, i] = ⁰A_i = F_i · D_i, row-major 4x4 (16 numbers)."""
    for i in range(n):
        r = HEAD + i * RECORD + D_
        for a in range(3):
            for c in range(4):
                d0, d1, d2 = pack[r + c], pack[r + 4 + c], pack[r + 8 + c]
                for b in range(bc):
                    A[o + b, i, 4 * a + c] = (w[i, FR + 3 * a, b] * d0 + w[i, FR + 3 * a + 1, b] * d1
                                              + w[i, FR + 3 * a + 2, b] * d2)
            for b in range(bc):
                A[o + b, i, 4 * a + 3] += w[i, FR + 9 + a, b]
        for b in range(bc):
            A[o + b, i, 12] = A[o + b, i, 13] = A[o + b, i, 14] = 0.0
            A[o + b, i, 15] = 1.0


@kernel
def _coriolis_matrix_into(n, bc, pack, w, C, o):
    """C[o + b]: C_ik = Tr((Q̄̇_k J̃_l + Q̄_k K̃_l) Q̄_iᵀ), l the deeper of i and k, K̃_l = Σ_subtree Ω J̄;
    0 for i, k on different branches."""
    _zero_if_tree(n, bc, pack, C, o)
    for j in range(n):                           # K_j = Ω_j J̄_j (top 3x4 block)
        _twist_times(w, j, OW, OV, j, SL, HL, pack[HEAD + j * RECORD + LM], KK, KV, bc)
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            for s in range(12):
                for b in range(bc):
                    w[p, KK + s, b] += w[i, KK + s, b]
    for l in range(n):
        ml = pack[HEAD + l * RECORD + MSUB]
        a = l
        while a >= 0:
            # (i, k) = (l, a): [X | x] = Q̄̇_a J̃_l + Q̄_a K̃_l, traced with Q̄_l
            _twist_times(w, a, QDW, QDV, l, S_, H_, ml, FF, FV, bc)
            _trace_into(w, a, l, l, C, o, bc, l, a)
            if a != l:
                # (i, k) = (a, l): [X | x] = Q̄̇_l J̃_l + Q̄_l K̃_l, traced with Q̄_a
                _twist_times(w, l, QDW, QDV, l, S_, H_, ml, FF, FV, bc)
                _trace_into(w, l, l, a, C, o, bc, a, l)
            a = int(pack[HEAD + a * RECORD + PARENT])
