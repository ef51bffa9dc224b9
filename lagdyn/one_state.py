"""The compiled kernels for one state (numba): lagdyn.fast's formulas, scalar, one joint at a time.

lagdyn.kernels runs chunks of LANES samples: one state costs there what four do. Here one
state's numbers stay in scalar registers through each joint: the forward pass computes, joint
by joint, the frame F_i, the generator Q̄_i, the pseudo-inertia J̄_i and (with velocities) Ω_i,
Ω̇_i and the force block (Ω̇_i + Ω_i²) J̄_i, each written once into the joint's record of a flat
work array (`work`); the backward pass sums them over subtrees; a last pass writes M, G or τ.
The formulas, symbols and constants (lagdyn.arrays) are those of lagdyn.kernels, written in
the same order of operations, with the same sin and cos (kernels.sincos): one state gives the
batch kernels' numbers bit for bit (tests/test_one_state.py).

States are 1-D float64 arrays of any strides, alignment and writability (one compiled
signature for all of them: lagdyn.fast passes the user's array as it is); results are written
into arrays the caller allocates. Indices are unsigned, so that no load carries numba's
negative-index fix-up.
"""
from __future__ import annotations

import numpy as np
from numba import types

from .jit import kernel
from .kernels import (C_, FORCES, FORWARD, GRAVITY, HEAD, LH, LM, LS, MASS, MSUB, PARENT,
                      RECORD, REVOLUTE, SINCOS_BOUND, STANDARD, TWIST, WITH_ACCELERATION,
                      WITH_GRAVITY, _cholesky_solve, sincos)

_U = np.uint64


def _slots(first: int, count: int):
    return tuple(_U(first + k) for k in range(count))


# -- a joint's record in the work array: offsets of its numbers, unsigned (module-level
# constants: numba compiles a constant where a call such as np.uint64(12) would be typed) ----
F_ = _slots(0, 12)         # F_i: 3x4 row-major (R row a at 4a, origin o_a at 4a + 3)
W_, V_ = _slots(12, 3), _slots(15, 3)     # Q̄_i = (W, V) in frame 0
S_, H_ = _slots(18, 6), _slots(24, 3)     # J̄_i, then (backward pass) J̃_i: Σ (xx yy zz xy xz yz), h
OW, OV = _slots(27, 3), _slots(30, 3)     # Ω_i = (w, v)
DW, DV = _slots(33, 3), _slots(36, 3)     # Ω̇_i = (w, v)
FF = _slots(39, 12)        # (Ω̇_i + Ω_i²) J̄_i, then F̃_i: top 3x4 block, row-major
COS_U, SIN_U = _U(51), _U(52)             # cos q_i, sin q_i (revolute); 1, 0 (prismatic)
RECORD_ONE = 56            # numbers per joint record (the last record is the base's)
RECORD_ONE_U = _U(RECORD_ONE)
N9, N12 = _U(9), _U(12)
# -- lagdyn.arrays' constants: the same offsets (lagdyn.kernels), unsigned --------------------
HEAD_U, RECORD_U = _U(HEAD), _U(RECORD)
PARENT_U, REVOLUTE_U, STANDARD_U, LM_U, MSUB_U = (_U(PARENT), _U(REVOLUTE), _U(STANDARD),
                                                  _U(LM), _U(MSUB))
C_U, TWIST_U, LH_U, LS_U = _slots(C_, 12), _slots(TWIST, 6), _slots(LH, 3), _slots(LS, 6)
GRAVITIES = GRAVITY | WITH_GRAVITY | FORWARD             # what adds G


# -- the one compiled signature of each quantity (lagdyn.fast compiles it on first use): the
# flags a literal, and None for each argument the quantity does not use -------------------------
STATE = types.Array(types.float64, 1, "A", readonly=True, aligned=False)   # q, q̇, q̈, τ: any 1-D float64
_PACK = types.Array(types.float64, 1, "C", readonly=True)      # lagdyn.arrays' constants
_VEC, _MAT, _NONE = types.float64[::1], types.float64[:, ::1], types.none


def _signature(flags, qd, qdd, M, v):
    return (types.IntegerLiteral(flags), STATE, qd, qdd, _PACK, _VEC, M, v)


TAU = FORCES | WITH_ACCELERATION | WITH_GRAVITY
SIGNATURES = {                 # of evaluate(flags, q, qd, qdd, pack, w, M, v), by quantity
    "mass": _signature(MASS, _NONE, _NONE, _MAT, _NONE),
    "gravity": _signature(GRAVITY, _NONE, _NONE, _NONE, _VEC),
    "coriolis": _signature(FORCES, STATE, _NONE, _NONE, _VEC),
    "inverse_dynamics": _signature(TAU, STATE, STATE, _NONE, _VEC),
    "forward_dynamics": _signature(FORWARD, STATE, STATE, _MAT, _VEC),     # M: a scratch matrix
}


def work(n: int) -> np.ndarray:
    """A work array for one state of a robot of n joints: n joint records, the base's (F = 1,
    Ω = Ω̇ = 0), which a root reads as its parent's, then room for forward_dynamics' C + G and τ
    (its M goes to a scratch matrix the caller passes: lagdyn.arrays.Compiled.scratch)."""
    w = np.zeros((n + 1) * RECORD_ONE + 2 * n)
    w[n * RECORD_ONE + np.array([0, 5, 10])] = 1.0      # the base's F
    return w


@kernel
def evaluate(flags, q, qd, qdd, pack, w, M, v):
    """One state's quantity named by `flags`, for the states q (and q̇, q̈ or τ): M(q) into M
    (MASS); into v: G(q) (GRAVITY), M q̈ + C (FORCES, WITH_ACCELERATION) plus G (WITH_GRAVITY),
    or q̈ = M⁻¹ (τ − C − G) (FORWARD, τ the third state, M a scratch matrix: kernels' Cholesky
    solve, C + G in the room `work` keeps). Returns False if a state it reads is not finite.

    One pass: forward over the joints (F, Q̄, J̄, Ω, Ω̇, force block), subtree sums, then
    (M q̈ + C)_i = Tr(F̃_i Q̄_iᵀ), G_i = −g · Q̄_i J̃_i e₄ and m_ij (`_mass`). Compiled once per
    quantity (SIGNATURES): an argument the quantity does not use is None, and numba drops the
    branches that test it (`is None`) before it types them; `flags` is a literal, so LLVM drops
    the others. On panda a call of `robot.mass_matrix(q)` took 1.2 µs, of τ 1.3 µs
    (`lagdyn bench`)."""
    n = q.shape[0]
    accel = (flags & WITH_ACCELERATION) != 0
    gravities = (flags & GRAVITIES) != 0
    forward = (flags & FORWARD) != 0
    ok = True
    for i in range(n):                           # cos q, sin q of every joint first: independent
        x = _U(i) * RECORD_ONE_U                 # chains the processor overlaps
        t = q[i]
        ok &= (t - t) == 0.0                     # finite: t − t is 0 exactly then
        if pack[HEAD_U + _U(i) * RECORD_U + REVOLUTE_U] > 0.5:
            if abs(t) <= SINCOS_BOUND:           # as the batch kernels compute them
                w[x + SIN_U], w[x + COS_U] = sincos(t)
            else:
                w[x + SIN_U], w[x + COS_U] = np.sin(t), np.cos(t)
        else:
            w[x + COS_U], w[x + SIN_U] = 1.0, 0.0
    if qd is not None:
        for i in range(n):
            t = qd[i]
            ok &= (t - t) == 0.0
    if qdd is not None:
        for i in range(n):
            t = qdd[i]
            ok &= (t - t) == 0.0
    for i in range(n):                           # joint i's record from its parent's
        r = HEAD_U + _U(i) * RECORD_U
        p = int(pack[r + PARENT_U])
        x = _U(i) * RECORD_ONE_U
        y = _U(p if p >= 0 else n) * RECORD_ONE_U
        rv = pack[r + REVOLUTE_U]
        pv = 1.0 - rv
        cq, sq = w[x + COS_U], w[x + SIN_U]
        dq = pv * q[i]                           # the slide of a prismatic joint, else 0
        c00, c01, c02, c03 = pack[r + C_U[0]], pack[r + C_U[1]], pack[r + C_U[2]], pack[r + C_U[3]]
        c10, c11, c12, c13 = pack[r + C_U[4]], pack[r + C_U[5]], pack[r + C_U[6]], pack[r + C_U[7]]
        c20, c21, c22, c23 = pack[r + C_U[8]], pack[r + C_U[9]], pack[r + C_U[10]], pack[r + C_U[11]]
        f00, f01, f02, f03 = w[y + F_[0]], w[y + F_[1]], w[y + F_[2]], w[y + F_[3]]
        f10, f11, f12, f13 = w[y + F_[4]], w[y + F_[5]], w[y + F_[6]], w[y + F_[7]]
        f20, f21, f22, f23 = w[y + F_[8]], w[y + F_[9]], w[y + F_[10]], w[y + F_[11]]
        # P = F_p · C_i (in the batch kernels' order of operations: the same numbers, bit for bit)
        p00 = f00 * c00 + f01 * c10 + f02 * c20
        p01 = f00 * c01 + f01 * c11 + f02 * c21
        r02 = f00 * c02 + f01 * c12 + f02 * c22
        o0 = f00 * c03 + f01 * c13 + f02 * c23 + f03
        p10 = f10 * c00 + f11 * c10 + f12 * c20
        p11 = f10 * c01 + f11 * c11 + f12 * c21
        r12 = f10 * c02 + f11 * c12 + f12 * c22
        o1 = f10 * c03 + f11 * c13 + f12 * c23 + f13
        p20 = f20 * c00 + f21 * c10 + f22 * c20
        p21 = f20 * c01 + f21 * c11 + f22 * c21
        r22 = f20 * c02 + f21 * c12 + f22 * c22
        o2 = f20 * c03 + f21 * c13 + f22 * c23 + f23
        # F_i = P · exp(q e_z): Rz(q) turns columns 0 and 1, Tz(q) moves the origin along column 2
        r00, r01 = cq * p00 + sq * p01, cq * p01 - sq * p00
        r10, r11 = cq * p10 + sq * p11, cq * p11 - sq * p10
        r20, r21 = cq * p20 + sq * p21, cq * p21 - sq * p20
        o0, o1, o2 = o0 + dq * r02, o1 + dq * r12, o2 + dq * r22
        w[x + F_[0]], w[x + F_[1]], w[x + F_[2]], w[x + F_[3]] = r00, r01, r02, o0
        w[x + F_[4]], w[x + F_[5]], w[x + F_[6]], w[x + F_[7]] = r10, r11, r12, o1
        w[x + F_[8]], w[x + F_[9]], w[x + F_[10]], w[x + F_[11]] = r20, r21, r22, o2
        if pack[r + STANDARD_U] > 0.5:           # Q̄_i along F_i's z: (z, o × z) revolute, (0, z) prismatic
            W0, W1, W2 = rv * r02, rv * r12, rv * r22
            V0 = rv * (o1 * r22 - o2 * r12) + pv * r02
            V1 = rv * (o2 * r02 - o0 * r22) + pv * r12
            V2 = rv * (o0 * r12 - o1 * r02) + pv * r22
        else:                                    # Q̄_i = Ad(F_p) Q_i: W = R_p w', V = R_p v' + o_p × W
            t0, t1, t2 = pack[r + TWIST_U[0]], pack[r + TWIST_U[1]], pack[r + TWIST_U[2]]
            u0, u1, u2 = pack[r + TWIST_U[3]], pack[r + TWIST_U[4]], pack[r + TWIST_U[5]]
            W0 = f00 * t0 + f01 * t1 + f02 * t2
            W1 = f10 * t0 + f11 * t1 + f12 * t2
            W2 = f20 * t0 + f21 * t1 + f22 * t2
            V0 = f00 * u0 + f01 * u1 + f02 * u2 + f13 * W2 - f23 * W1
            V1 = f10 * u0 + f11 * u1 + f12 * u2 + f23 * W0 - f03 * W2
            V2 = f20 * u0 + f21 * u1 + f22 * u2 + f03 * W1 - f13 * W0
        w[x + W_[0]], w[x + W_[1]], w[x + W_[2]] = W0, W1, W2
        w[x + V_[0]], w[x + V_[1]], w[x + V_[2]] = V0, V1, V2
        # J̄_i: h̄ = R h + m o; Σ̄ = R Σ Rᵀ + o (R h)ᵀ + (R h) oᵀ + m o oᵀ
        m = pack[r + LM_U]
        h0, h1, h2 = pack[r + LH_U[0]], pack[r + LH_U[1]], pack[r + LH_U[2]]
        k0 = r00 * h0 + r01 * h1 + r02 * h2 + m * o0
        k1 = r10 * h0 + r11 * h1 + r12 * h2 + m * o1
        k2 = r20 * h0 + r21 * h1 + r22 * h2 + m * o2
        w[x + H_[0]], w[x + H_[1]], w[x + H_[2]] = k0, k1, k2
        if M is not None or qd is not None:      # Σ̄ = R Σ Rᵀ + o (R h)ᵀ + (R h) oᵀ + m o oᵀ
            e0, e1, e2 = k0 - m * o0, k1 - m * o1, k2 - m * o2      # R h, as the batch kernels have it
            sxx, syy, szz = pack[r + LS_U[0]], pack[r + LS_U[1]], pack[r + LS_U[2]]
            sxy, sxz, syz = pack[r + LS_U[3]], pack[r + LS_U[4]], pack[r + LS_U[5]]
            t00 = r00 * sxx + r01 * sxy + r02 * sxz      # T = R Σ (rows a), Σ̄_ac = T_a · R_c + ...
            t01 = r00 * sxy + r01 * syy + r02 * syz
            t02 = r00 * sxz + r01 * syz + r02 * szz
            t10 = r10 * sxx + r11 * sxy + r12 * sxz
            t11 = r10 * sxy + r11 * syy + r12 * syz
            t12 = r10 * sxz + r11 * syz + r12 * szz
            t20 = r20 * sxx + r21 * sxy + r22 * sxz
            t21 = r20 * sxy + r21 * syy + r22 * syz
            t22 = r20 * sxz + r21 * syz + r22 * szz
            sxx = t00 * r00 + t01 * r01 + t02 * r02 + 2.0 * o0 * e0 + m * o0 * o0
            syy = t10 * r10 + t11 * r11 + t12 * r12 + 2.0 * o1 * e1 + m * o1 * o1
            szz = t20 * r20 + t21 * r21 + t22 * r22 + 2.0 * o2 * e2 + m * o2 * o2
            sxy = t00 * r10 + t01 * r11 + t02 * r12 + o0 * e1 + e0 * o1 + m * o0 * o1
            sxz = t00 * r20 + t01 * r21 + t02 * r22 + o0 * e2 + e0 * o2 + m * o0 * o2
            syz = t10 * r20 + t11 * r21 + t12 * r22 + o1 * e2 + e1 * o2 + m * o1 * o2
            w[x + S_[0]], w[x + S_[1]], w[x + S_[2]] = sxx, syy, szz
            w[x + S_[3]], w[x + S_[4]], w[x + S_[5]] = sxy, sxz, syz
            if qd is not None:
                s, a = qd[i], 0.0
                if qdd is not None:
                    if accel:
                        a = qdd[i]
                a0, a1, a2 = w[y + OW[0]], w[y + OW[1]], w[y + OW[2]]        # Ω_p
                b0, b1, b2 = w[y + OV[0]], w[y + OV[1]], w[y + OV[2]]
                qw0 = a1 * W2 - a2 * W1                      # Q̄̇_i = [Ω_p, Q̄_i]
                qw1 = a2 * W0 - a0 * W2
                qw2 = a0 * W1 - a1 * W0
                qv0 = a1 * V2 - a2 * V1 - (W1 * b2 - W2 * b1)
                qv1 = a2 * V0 - a0 * V2 - (W2 * b0 - W0 * b2)
                qv2 = a0 * V1 - a1 * V0 - (W0 * b1 - W1 * b0)
                w0, w1, w2 = a0 + W0 * s, a1 + W1 * s, a2 + W2 * s                      # Ω_i
                v0, v1, v2 = b0 + V0 * s, b1 + V1 * s, b2 + V2 * s
                d0 = w[y + DW[0]] + qw0 * s + W0 * a                                   # Ω̇_i
                d1 = w[y + DW[1]] + qw1 * s + W1 * a
                d2 = w[y + DW[2]] + qw2 * s + W2 * a
                u0 = w[y + DV[0]] + qv0 * s + V0 * a
                u1 = w[y + DV[1]] + qv1 * s + V1 * a
                u2 = w[y + DV[2]] + qv2 * s + V2 * a
                w[x + OW[0]], w[x + OW[1]], w[x + OW[2]] = w0, w1, w2
                w[x + OV[0]], w[x + OV[1]], w[x + OV[2]] = v0, v1, v2
                w[x + DW[0]], w[x + DW[1]], w[x + DW[2]] = d0, d1, d2
                w[x + DV[0]], w[x + DV[1]], w[x + DV[2]] = u0, u1, u2
                ww = w0 * w0 + w1 * w1 + w2 * w2             # Z = ŵ_d + w wᵀ − |w|² 1
                Z00, Z11, Z22 = w0 * w0 - ww, w1 * w1 - ww, w2 * w2 - ww
                Z01, Z10 = w0 * w1 - d2, w0 * w1 + d2
                Z02, Z20 = w0 * w2 + d1, w0 * w2 - d1
                Z12, Z21 = w1 * w2 - d0, w1 * w2 + d0
                z0 = u0 + w1 * v2 - w2 * v1                  # z = v_d + w × v
                z1 = u1 + w2 * v0 - w0 * v2
                z2 = u2 + w0 * v1 - w1 * v0
                w[x + FF[0]] = Z00 * sxx + Z01 * sxy + Z02 * sxz + z0 * k0
                w[x + FF[1]] = Z00 * sxy + Z01 * syy + Z02 * syz + z0 * k1
                w[x + FF[2]] = Z00 * sxz + Z01 * syz + Z02 * szz + z0 * k2
                w[x + FF[3]] = Z00 * k0 + Z01 * k1 + Z02 * k2 + z0 * m
                w[x + FF[4]] = Z10 * sxx + Z11 * sxy + Z12 * sxz + z1 * k0
                w[x + FF[5]] = Z10 * sxy + Z11 * syy + Z12 * syz + z1 * k1
                w[x + FF[6]] = Z10 * sxz + Z11 * syz + Z12 * szz + z1 * k2
                w[x + FF[7]] = Z10 * k0 + Z11 * k1 + Z12 * k2 + z1 * m
                w[x + FF[8]] = Z20 * sxx + Z21 * sxy + Z22 * sxz + z2 * k0
                w[x + FF[9]] = Z20 * sxy + Z21 * syy + Z22 * syz + z2 * k1
                w[x + FF[10]] = Z20 * sxz + Z21 * syz + Z22 * szz + z2 * k2
                w[x + FF[11]] = Z20 * k0 + Z21 * k1 + Z22 * k2 + z2 * m
    for i in range(n - 1, -1, -1):               # J̃, F̃: subtree sums from the tips
        p = int(pack[HEAD_U + _U(i) * RECORD_U + PARENT_U])
        if p >= 0:
            x, y = _U(i) * RECORD_ONE_U, _U(p) * RECORD_ONE_U
            for k in range(N9):                  # Σ̃, h̃: adjacent
                w[y + S_[0] + k] += w[x + S_[0] + k]
            if qd is not None:
                for k in range(N12):
                    w[y + FF[0] + k] += w[x + FF[0] + k]
    if M is not None:
        _mass(n, pack, w, M)
    if v is not None:
        g0, g1, g2 = pack[1], pack[2], pack[3]
        for i in range(n):
            x = _U(i) * RECORD_ONE_U
            t = 0.0
            if qd is not None:
                # (M q̈ + C)_i = Tr(F̃ Q̄ᵀ) = W · (F̃₂₁ − F̃₁₂, F̃₀₂ − F̃₂₀, F̃₁₀ − F̃₀₁) + V · F̃_{:,3}
                t = (w[x + W_[0]] * (w[x + FF[9]] - w[x + FF[6]])
                     + w[x + W_[1]] * (w[x + FF[2]] - w[x + FF[8]])
                     + w[x + W_[2]] * (w[x + FF[4]] - w[x + FF[1]])
                     + w[x + FF[3]] * w[x + V_[0]] + w[x + FF[7]] * w[x + V_[1]]
                     + w[x + FF[11]] * w[x + V_[2]])
            if gravities:                        # G_i = −g · (W × h̃ + m̃ V)
                mi = pack[HEAD_U + _U(i) * RECORD_U + MSUB_U]
                w0, w1, w2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
                h0, h1, h2 = w[x + H_[0]], w[x + H_[1]], w[x + H_[2]]
                t -= (g0 * (w1 * h2 - w2 * h1 + mi * w[x + V_[0]])
                      + g1 * (w2 * h0 - w0 * h2 + mi * w[x + V_[1]])
                      + g2 * (w0 * h1 - w1 * h0 + mi * w[x + V_[2]]))
            v[i] = t
        if M is not None:
            if qdd is not None:
                if forward:                      # q̈ = M⁻¹ (τ − v)
                    x0 = (n + 1) * RECORD_ONE    # the room `work` keeps: C + G, τ
                    bias, tau = w[x0:x0 + n], w[x0 + n:x0 + 2 * n]
                    for i in range(n):           # copies: the solve's types are the batch's
                        bias[i], tau[i] = v[i], qdd[i]
                    _cholesky_solve(M, tau, bias, v)
    return ok


@kernel(inline=True)
def _mass(n, pack, w, M):
    """m_ij = W_j·a_i + V_j·b_i for j on the path to i (and m_ji = m_ij), a_i = tr(Σ̃) W_i − Σ̃ W_i
    + h̃ × V_i, b_i = m̃ V_i − h̃ × W_i; 0 for i, j on different branches."""
    for i in range(n):                           # a branching robot: entries off the paths are 0
        if int(pack[HEAD_U + _U(i) * RECORD_U + PARENT_U]) != i - 1:
            M[:, :] = 0.0
            break
    for i in range(n):
        x = _U(i) * RECORD_ONE_U
        mi = pack[HEAD_U + _U(i) * RECORD_U + MSUB_U]
        w0, w1, w2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
        v0, v1, v2 = w[x + V_[0]], w[x + V_[1]], w[x + V_[2]]
        sxx, syy, szz = w[x + S_[0]], w[x + S_[1]], w[x + S_[2]]
        sxy, sxz, syz = w[x + S_[3]], w[x + S_[4]], w[x + S_[5]]
        h0, h1, h2 = w[x + H_[0]], w[x + H_[1]], w[x + H_[2]]
        tr = sxx + syy + szz
        a0 = tr * w0 - (sxx * w0 + sxy * w1 + sxz * w2) + h1 * v2 - h2 * v1
        a1 = tr * w1 - (sxy * w0 + syy * w1 + syz * w2) + h2 * v0 - h0 * v2
        a2 = tr * w2 - (sxz * w0 + syz * w1 + szz * w2) + h0 * v1 - h1 * v0
        b0 = mi * v0 - (h1 * w2 - h2 * w1)
        b1 = mi * v1 - (h2 * w0 - h0 * w2)
        b2 = mi * v2 - (h0 * w1 - h1 * w0)
        j = i
        while j >= 0:
            y = _U(j) * RECORD_ONE_U
            m = (w[y + W_[0]] * a0 + w[y + W_[1]] * a1 + w[y + W_[2]] * a2
                 + w[y + V_[0]] * b0 + w[y + V_[1]] * b1 + w[y + V_[2]] * b2)
            M[i, j] = m
            M[j, i] = m
            j = int(pack[HEAD_U + _U(j) * RECORD_U + PARENT_U])
