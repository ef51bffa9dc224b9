"""The compiled kernels of the fast path (numba): short passes, over chunks of LANES samples.

Layout: a robot's constants are one flat float64 array (`lagdyn.arrays`, fields at the named
offsets below). The per-sample intermediates of one chunk live in one flat work array: a row of
SLOTS slots per joint, plus a last row for the base (frame 0 at rest), each slot holding LANES
numbers, one per sample. Every statement below runs over the lanes (`for b in range(LANE)`,
a constant trip count), and the indices are unsigned multiples of the row and slot sizes, so
LLVM can prove that the slots written and read are distinct memory and joins the lanes into
one vector instruction (SIMD over samples). A 3-D work array, whose strides are only known at
run time, or signed indices, which numba wraps around when negative, both defeat that.
One sample runs the same code; its other lanes compute with q = q̇ = 0 and are never written out.

A pass that reads another row (a parent's frame or velocity) and writes its own first copies
those numbers into its own row's PA slots and reads them there: LLVM cannot tell two rows
apart when it joins the lanes, but it can tell the slots of one row apart. The short loops are
written out inside each kernel rather than called: numba's kernels are not inlined into one
another, and a call per joint costs more than the joint's arithmetic.

Frames: F_i = ⁰A_{p(i)} · pre_i · R_k · exp(q_i e_z) · (R_kᵀ post_i), with R_k turning z onto the
joint axis, is the frame in which joint i moves about (along) z; every constant of link i
(its pseudo-inertia J_i) is stored in F_i, so ⁰A_i never needs to be formed (`poses` forms it).
A root's parent is the base row (F = 1, Ω = Ω̇ = 0), so roots need no code of their own.

Symbols are those of lagdyn.fast: Q̄_i = (W, V) joint i's generator in frame 0, J̄_i = (Σ, h, m)
link i's pseudo-inertia in frame 0, J̃_i the composite over the subtree of i.

Numba compiles a kernel once per argument type, and a literal argument (0, True) is a type of
its own: every call below passes variables, so that each kernel compiles once.
"""
from __future__ import annotations

import numpy as np

from .jit import kernel

LANES = 4                  # samples per chunk: one 256-bit vector of float64
_U = np.uint64

# -- the robot's constants: head, then one record of RECORD numbers per joint ----------------
HEAD = 4                   # n, g (3)
PARENT, REVOLUTE, STANDARD = 0, 1, 2      # parent index; 1 revolute / 0 prismatic; 1 if Q_i is F_i's z
C_ = 3                     # 3x4 placement F_{p(i)} (or frame 0) -> frame before motion
TWIST = 15                 # Q_i as (w, v) in F_{p(i)} (or frame 0) coordinates
D_ = 21                    # 3x4 F_i -> link frame i
LM, LH, LS = 33, 34, 37    # link i's J_i in F_i: m, h = m c (3), Σ (xx yy zz xy xz yz)
MSUB = 43                  # composite mass of the subtree of i
RECORD = 44


# -- slots of a work-array row: offsets (slot number × LANES) of each number's first lane ----
def _slot(first: int, count: int):
    return tuple(_U((first + k) * LANES) for k in range(count))


FR = _slot(0, 12)          # F_i: R (9, row-major), p (3)
W_, V_ = _slot(12, 3), _slot(15, 3)        # Q̄_i = (W, V) in frame 0
SL, HL = _slot(18, 6), _slot(24, 3)        # J̄_i: Σ̄ (6), h̄ (3)
S_, H_ = _slot(27, 6), _slot(33, 3)        # J̃_i: Σ̃ (6), h̃ (3)
COS, SIN, DQ = _U(36 * LANES), _U(37 * LANES), _U(38 * LANES)   # cos q, sin q, q (prismatic)
OW, OV, ODW, ODV = _slot(39, 3), _slot(42, 3), _slot(45, 3), _slot(48, 3)   # Ω_i, Ω̇_i
QDW, QDV = _slot(51, 3), _slot(54, 3)      # Q̄̇_i = [Ω_{p(i)}, Q̄_i]
FF, FV = _slot(57, 9), _slot(66, 3)        # F̃_i = Σ_subtree (Ω̇ + Ω²) J̄: 3x3 (9), 3 (top block)
KK, KV = _slot(69, 9), _slot(78, 3)        # K̃_i = Σ_subtree Ω J̄: 3x3 (9), 3
QD, QDD = _U(81 * LANES), _U(82 * LANES)   # q̇_i, q̈_i of the chunk (0 past the batch)
FO, GO, OUT = _U(83 * LANES), _U(84 * LANES), _U(85 * LANES)   # (M q̈ + C)_i, G_i, scratch
PA = _slot(86, 18)         # numbers of another row (the parent's, ...) copied in: see below
SLOTS = 104
LANE = _U(LANES)
ROW = _U(SLOTS * LANES)
N3, N6, N9, N12 = _U(3 * LANES), _U(6 * LANES), _U(9 * LANES), _U(12 * LANES)   # k slots' numbers
JBAR, JSUM = SL[0], S_[0]      # J̄ and J̃: 9 adjacent slots each (Σ then h; h̄, h̃ the last 3)
FSUM, KSUM = FF[0], KK[0]      # F̃ and K̃: 12 adjacent slots each
BASE_ZERO = OW[0]              # Ω, Ω̇ of the base: 12 adjacent slots, 0

# -- sin q, cos q of a revolute joint, over the lanes (`kinematics`) ------------------------
SINCOS = """sin q and cos q as fdlibm computes them, in arithmetic LLVM can join over the lanes.

k = the integer nearest q·2/π (adding and removing 1.5·2^52 rounds to nearest); r = q − k·π/2
as hi + lo by a 3-part Cody–Waite reduction: π/2 = P1 + P2 + P3 + P3t, P1..P3 of 33 bits, so
k·P1, k·P2, k·P3 are exact for |k| ≤ 2^20, q − k·P1 is exact (Sterbenz), and the two further
subtractions keep their rounding errors (two-sum); r is then good to far more than 53 bits.
sin r, cos r: fdlibm's __kernel_sin and __kernel_cos (degree 13 and 14 minimax polynomials on
[−π/4, π/4], error < 2^-58, the tail lo folded in), then swapped and negated by k mod 4;
sin q = q for |q| < 2^-27 (correctly rounded, and sin(−0) = −0). Error < 1 ulp (as fdlibm's
sin and cos; 0.76 ulp the largest found), so within 1 ulp of libm's, for |q| ≤ SINCOS_BOUND =
2^20·π/2, where the reduction is exact (|k| ≤ 2^20); beyond it a second, rarely taken pass over
the lanes calls libm (np.cos, np.sin), so that any finite q is as exact as libm makes it.
The arithmetic is written in the order that keeps it exact: fastmath stays off."""
_INV_PIO2 = 6.36619772367581382433e-01      # 2/π, 53 bits
_RINT = 6755399441055744.0                  # 1.5·2^52: x + _RINT − _RINT = x rounded to an integer
_PIO2_1 = 1.57079632673412561417e+00        # first 33 bits of π/2
_PIO2_2 = 6.07710050630396597660e-11        # second 33 bits
_PIO2_3 = 2.02226624871116645580e-21        # third 33 bits
_PIO2_3T = 8.47842766036889956997e-32       # π/2 − (P1 + P2 + P3), rounded
SINCOS_BOUND = 1647099.3291652855           # 2^20·π/2, rounded down
_TINY = 2.0 ** -27
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11

# -- what the entries compute (named flags, combined with |) -------------------------------
# `evaluate`:
POSES = 1                  # ⁰A_i into mat (B, n, 16)
MASS = 2                   # M into mat (B, n, n)
FORCES = 4                 # C into vec[0] ...
WITH_ACCELERATION = 8      # ... plus M q̈ (q̈ from the third state argument)
WITH_GRAVITY = 16          # ... plus G
GRAVITY = 32               # G into vec[1] (vec[0] if FORCES is not asked)
# `evaluate_derived`:
CORIOLIS_MATRIX = 64       # Christoffel C into mat (B, n, n)
FORWARD = 128              # q̈ = M⁻¹ (τ − C − G) into vec[0], τ the third state argument
INERTIA = MASS | FORCES | CORIOLIS_MATRIX | FORWARD     # what needs the Σ̄ of each link


@kernel(inline=True)
def sincos(t):
    """(sin t, cos t) for |t| ≤ SINCOS_BOUND (see SINCOS): inlined where it is called, so that
    the batch kernels join it over the lanes and the one-state kernels (lagdyn.one_state) give
    the same numbers, bit for bit."""
    k = (t * _INV_PIO2 + _RINT) - _RINT              # nearest integer to q·2/π
    a = t - k * _PIO2_1                              # exact, |k| ≤ 2^20
    u = k * _PIO2_2
    s = a - u                                        # s + e1 = a − u exactly
    v = s - a
    e1 = (a - (s - v)) - (u + v)
    u = k * _PIO2_3
    y = s - u                                        # y + e2 = s − u exactly
    v = y - s
    e2 = (s - (y - v)) - (u + v)
    lo = (e1 + e2) - k * _PIO2_3T
    hi = y + lo                                      # r = hi + lo, |r| ≲ π/4
    lo = lo - (hi - y)
    z = hi * hi
    zz = z * z
    pr = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    v = z * hi
    sr = hi - ((z * (0.5 * lo - v * pr) - lo) - v * _S1)       # sin r
    pr = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    c = 1.0 - hz
    cr = c + (((1.0 - c) - hz) + (z * pr - hi * lo))           # cos r
    sr = t if abs(t) < _TINY else sr                 # sin q = q rounded; sin(−0) = −0
    j = k - 4.0 * np.floor(0.25 * k)                 # k mod 4
    odd = (j == 1.0) | (j == 3.0)
    ps = cr if odd else sr
    pc = sr if odd else cr
    return (-ps if j >= 2.0 else ps), (-pc if (j == 1.0) | (j == 2.0) else pc)


def work(n: int) -> np.ndarray:
    """A work array for a robot of n joints, its base row set (`_base`).

    lagdyn.arrays keeps one per robot, so that a call allocates nothing. One array per robot
    is safe with threads: the kernels hold the GIL (no `nogil`), so two calls never overlap."""
    w = np.empty((n + 1) * SLOTS * LANES)
    _base(n, w)
    return w


@kernel
def _base(n, w):
    """The base row: F = 1 (R = 1, p = 0), Ω = Ω̇ = 0."""
    x = _U(n) * ROW
    for s in range(N12):                         # F = 0, then its diagonal 1
        w[x + s] = 0.0
    for b in range(LANE):
        w[x + b + FR[0]] = w[x + b + FR[4]] = w[x + b + FR[8]] = 1.0
    for s in range(N12):
        w[x + BASE_ZERO + s] = 0.0


@kernel
def kinematics(q, c0, bc, pack, w, inertia):
    """F_i, Q̄_i and (inertia: J̄_i and J̃_i; else only h̄, h̃) for samples c0..c0+bc of q (B, n).

    F_i = F_p · C_i · exp(q_i e_z); Q̄_i = F_i's z axis through its origin (or Ad(F_p) Q_i);
    J̄_i = F_i J_i F_iᵀ: Σ̄ = R Σ Rᵀ + p h̄ᵀ + h̄ pᵀ − m p pᵀ with h̄ = R h + m p; J̃ by subtree sums."""
    n = int(pack[0])
    for i in range(n):                           # q (0 past the batch), in a pass of its own: a
        for b in range(LANES):                   # vector read just after scalar stores waits
            w[_U(i) * ROW + _U(b) + DQ] = q[c0 + b, i] if b < bc else 0.0
    for i in range(n):                           # every joint's cos q, sin q, before the joints'
        xi = _U(i) * ROW                         # frames: these chains are independent, and
        rv = pack[HEAD + i * RECORD + REVOLUTE]  # overlap in the processor
        if rv > 0.5:                             # cos q, sin q, 0 (see SINCOS)
            for b in range(LANE):
                x = xi + b
                t = w[x + DQ]
                w[x + SIN], w[x + COS] = sincos(t)
                w[x + DQ] = 0.0
            for b in range(LANES):               # rare: |q| beyond the exact reduction (apart:
                if b < bc:                       # a branch above would keep the lanes apart)
                    t = q[c0 + b, i]
                    if abs(t) > SINCOS_BOUND:
                        u = xi + _U(b)
                        w[u + COS], w[u + SIN] = np.cos(t), np.sin(t)
        else:                                    # 1, 0, q
            for b in range(LANE):
                w[xi + b + COS], w[xi + b + SIN] = 1.0, 0.0
    for i in range(n):
        r = HEAD + i * RECORD
        p = int(pack[r + PARENT])
        xi = _U(i) * ROW
        rv = pack[r + REVOLUTE]
        pv = 1.0 - rv
        src, dst = _U(p if p >= 0 else n) * ROW + FR[0], xi + PA[0]
        for s in range(N12):                     # PA = F_p
            w[dst + s] = w[src + s]
        c00, c01, c02, c03 = pack[r + C_], pack[r + C_ + 1], pack[r + C_ + 2], pack[r + C_ + 3]
        c10, c11, c12, c13 = pack[r + C_ + 4], pack[r + C_ + 5], pack[r + C_ + 6], pack[r + C_ + 7]
        c20, c21, c22, c23 = pack[r + C_ + 8], pack[r + C_ + 9], pack[r + C_ + 10], pack[r + C_ + 11]
        for b in range(LANE):
            x = xi + b
            f00, f01, f02 = w[x + PA[0]], w[x + PA[1]], w[x + PA[2]]
            f10, f11, f12 = w[x + PA[3]], w[x + PA[4]], w[x + PA[5]]
            f20, f21, f22 = w[x + PA[6]], w[x + PA[7]], w[x + PA[8]]
            # P = F_p · C_i
            p00 = f00 * c00 + f01 * c10 + f02 * c20
            p01 = f00 * c01 + f01 * c11 + f02 * c21
            p02 = f00 * c02 + f01 * c12 + f02 * c22
            t0 = f00 * c03 + f01 * c13 + f02 * c23 + w[x + PA[9]]
            p10 = f10 * c00 + f11 * c10 + f12 * c20
            p11 = f10 * c01 + f11 * c11 + f12 * c21
            p12 = f10 * c02 + f11 * c12 + f12 * c22
            t1 = f10 * c03 + f11 * c13 + f12 * c23 + w[x + PA[10]]
            p20 = f20 * c00 + f21 * c10 + f22 * c20
            p21 = f20 * c01 + f21 * c11 + f22 * c21
            p22 = f20 * c02 + f21 * c12 + f22 * c22
            t2 = f20 * c03 + f21 * c13 + f22 * c23 + w[x + PA[11]]
            cq, sq, dq = w[x + COS], w[x + SIN], w[x + DQ]
            # · exp(q e_z): Rz(q) turns columns 0 and 1 (cq, sq = cos, sin), Tz(q) moves the
            # origin along column 2 (dq = q); the other is the identity (cq, sq, dq = 1, 0, 0)
            w[x + FR[0]], w[x + FR[1]], w[x + FR[2]] = cq * p00 + sq * p01, cq * p01 - sq * p00, p02
            w[x + FR[3]], w[x + FR[4]], w[x + FR[5]] = cq * p10 + sq * p11, cq * p11 - sq * p10, p12
            w[x + FR[6]], w[x + FR[7]], w[x + FR[8]] = cq * p20 + sq * p21, cq * p21 - sq * p20, p22
            t0, t1, t2 = t0 + dq * p02, t1 + dq * p12, t2 + dq * p22
            w[x + FR[9]], w[x + FR[10]], w[x + FR[11]] = t0, t1, t2
            # Q̄_i along F_i's z axis: (z, o × z) revolute, (0, z) prismatic
            w[x + W_[0]], w[x + W_[1]], w[x + W_[2]] = rv * p02, rv * p12, rv * p22
            w[x + V_[0]] = rv * (t1 * p22 - t2 * p12) + pv * p02
            w[x + V_[1]] = rv * (t2 * p02 - t0 * p22) + pv * p12
            w[x + V_[2]] = rv * (t0 * p12 - t1 * p02) + pv * p22
        if pack[r + STANDARD] < 0.5:             # a generator given apart from the motion
            _generator(i, r, pack, w)
        # J̄_i = F_i J_i F_iᵀ: h̄ = R h + m o; (inertia) Σ̄ = R Σ Rᵀ + o (R h)ᵀ + (R h) oᵀ + m o oᵀ
        m = pack[r + LM]
        h0, h1, h2 = pack[r + LH], pack[r + LH + 1], pack[r + LH + 2]
        for b in range(LANE):
            x = xi + b
            o0, o1, o2 = w[x + FR[9]], w[x + FR[10]], w[x + FR[11]]
            w[x + HL[0]] = w[x + FR[0]] * h0 + w[x + FR[1]] * h1 + w[x + FR[2]] * h2 + m * o0
            w[x + HL[1]] = w[x + FR[3]] * h0 + w[x + FR[4]] * h1 + w[x + FR[5]] * h2 + m * o1
            w[x + HL[2]] = w[x + FR[6]] * h0 + w[x + FR[7]] * h1 + w[x + FR[8]] * h2 + m * o2
        if inertia:
            sxx, syy, szz = pack[r + LS], pack[r + LS + 1], pack[r + LS + 2]
            sxy, sxz, syz = pack[r + LS + 3], pack[r + LS + 4], pack[r + LS + 5]
            for b in range(LANE):
                x = xi + b
                r00, r01, r02 = w[x + FR[0]], w[x + FR[1]], w[x + FR[2]]
                r10, r11, r12 = w[x + FR[3]], w[x + FR[4]], w[x + FR[5]]
                r20, r21, r22 = w[x + FR[6]], w[x + FR[7]], w[x + FR[8]]
                o0, o1, o2 = w[x + FR[9]], w[x + FR[10]], w[x + FR[11]]
                e0 = w[x + HL[0]] - m * o0                       # R h
                e1 = w[x + HL[1]] - m * o1
                e2 = w[x + HL[2]] - m * o2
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
                w[x + SL[0]] = t00 * r00 + t01 * r01 + t02 * r02 + 2.0 * o0 * e0 + m * o0 * o0
                w[x + SL[1]] = t10 * r10 + t11 * r11 + t12 * r12 + 2.0 * o1 * e1 + m * o1 * o1
                w[x + SL[2]] = t20 * r20 + t21 * r21 + t22 * r22 + 2.0 * o2 * e2 + m * o2 * o2
                w[x + SL[3]] = t00 * r10 + t01 * r11 + t02 * r12 + o0 * e1 + e0 * o1 + m * o0 * o1
                w[x + SL[4]] = t00 * r20 + t01 * r21 + t02 * r22 + o0 * e2 + e0 * o2 + m * o0 * o2
                w[x + SL[5]] = t10 * r20 + t11 * r21 + t12 * r22 + o1 * e2 + e1 * o2 + m * o1 * o2
    _composite(n, pack, w, inertia)


@kernel
def _generator(i, r, pack, w):
    """Q̄_i = Ad(F_p) Q_i for a generator Q_i that is not F_i's z axis: w = R w', v = R v' + o × w
    (F_p in PA)."""
    t0, t1, t2 = pack[r + TWIST], pack[r + TWIST + 1], pack[r + TWIST + 2]
    u0, u1, u2 = pack[r + TWIST + 3], pack[r + TWIST + 4], pack[r + TWIST + 5]
    xi = _U(i) * ROW
    for b in range(LANE):
        x = xi + b
        r00, r01, r02 = w[x + PA[0]], w[x + PA[1]], w[x + PA[2]]
        r10, r11, r12 = w[x + PA[3]], w[x + PA[4]], w[x + PA[5]]
        r20, r21, r22 = w[x + PA[6]], w[x + PA[7]], w[x + PA[8]]
        o0, o1, o2 = w[x + PA[9]], w[x + PA[10]], w[x + PA[11]]
        a0 = r00 * t0 + r01 * t1 + r02 * t2                  # R w'
        a1 = r10 * t0 + r11 * t1 + r12 * t2
        a2 = r20 * t0 + r21 * t1 + r22 * t2
        w[x + W_[0]], w[x + W_[1]], w[x + W_[2]] = a0, a1, a2
        w[x + V_[0]] = r00 * u0 + r01 * u1 + r02 * u2 + o1 * a2 - o2 * a1     # R v' + o × w
        w[x + V_[1]] = r10 * u0 + r11 * u1 + r12 * u2 + o2 * a0 - o0 * a2
        w[x + V_[2]] = r20 * u0 + r21 * u1 + r22 * u2 + o0 * a1 - o1 * a0


@kernel
def _composite(n, pack, w, inertia):
    """J̃_i = Σ_{k ∈ subtree(i)} J̄_k, accumulated from the tips (children follow parents);
    Σ̄, h̄ (and Σ̃, h̃) are adjacent slots, so number s of J̄ goes to number s of J̃."""
    for i in range(n):
        xi = _U(i) * ROW
        if inertia:
            for s in range(N9):
                w[xi + JSUM + s] = w[xi + JBAR + s]
        else:                                    # h̄ alone
            for s in range(N3):
                w[xi + H_[0] + s] = w[xi + HL[0] + s]
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            xi, xp = _U(i) * ROW, _U(p) * ROW
            if inertia:
                for s in range(N9):
                    w[xp + JSUM + s] += w[xi + JSUM + s]
            else:
                for s in range(N3):
                    w[xp + H_[0] + s] += w[xi + H_[0] + s]


@kernel
def _mass_into(n, bc, pack, w, M, o):
    """M[o + b]: m_ij = W_j·a_i + V_j·b_i for j on the path to i, with
    a_i = tr(Σ̃) W_i − Σ̃ W_i + h̃ × V_i and b_i = m̃ V_i − h̃ × W_i; 0 for i, j on different branches."""
    _zero_if_tree(n, bc, pack, M, o)
    for i in range(n):
        xi = _U(i) * ROW
        mi = pack[HEAD + i * RECORD + MSUB]
        for b in range(LANE):
            x = xi + b
            w0, w1, w2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
            v0, v1, v2 = w[x + V_[0]], w[x + V_[1]], w[x + V_[2]]
            sxx, syy, szz = w[x + S_[0]], w[x + S_[1]], w[x + S_[2]]
            sxy, sxz, syz = w[x + S_[3]], w[x + S_[4]], w[x + S_[5]]
            h0, h1, h2 = w[x + H_[0]], w[x + H_[1]], w[x + H_[2]]
            tr = sxx + syy + szz
            # a and b kept in the slots of Q̄̇ (free in this pass)
            w[x + QDW[0]] = tr * w0 - (sxx * w0 + sxy * w1 + sxz * w2) + h1 * v2 - h2 * v1
            w[x + QDW[1]] = tr * w1 - (sxy * w0 + syy * w1 + syz * w2) + h2 * v0 - h0 * v2
            w[x + QDW[2]] = tr * w2 - (sxz * w0 + syz * w1 + szz * w2) + h0 * v1 - h1 * v0
            w[x + QDV[0]] = mi * v0 - (h1 * w2 - h2 * w1)
            w[x + QDV[1]] = mi * v1 - (h2 * w0 - h0 * w2)
            w[x + QDV[2]] = mi * v2 - (h0 * w1 - h1 * w0)
        j = i
        while j >= 0:
            xj = _U(j) * ROW
            for b in range(LANE):                # m_ij = W_j · a_i + V_j · b_i
                x, y = xi + b, xj + b
                w[x + OUT] = (w[y + W_[0]] * w[x + QDW[0]] + w[y + W_[1]] * w[x + QDW[1]]
                              + w[y + W_[2]] * w[x + QDW[2]] + w[y + V_[0]] * w[x + QDV[0]]
                              + w[y + V_[1]] * w[x + QDV[1]] + w[y + V_[2]] * w[x + QDV[2]])
            for b in range(bc):
                m = w[xi + _U(b) + OUT]
                M[o + b, i, j] = m
                M[o + b, j, i] = m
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
    for i in range(x.shape[0]):                  # x is 2-D; ravel() would allocate
        for j in range(x.shape[1]):
            ok &= (x[i, j] - x[i, j]) == 0.0
    return ok


@kernel
def _gravity(n, pack, w):
    """G_i = −g · Q̄_i J̃_i e₄ = −g · (W_i × h̃_i + m̃_i V_i), into slot GO."""
    g0, g1, g2 = pack[1], pack[2], pack[3]
    for i in range(n):
        xi = _U(i) * ROW
        mi = pack[HEAD + i * RECORD + MSUB]
        for b in range(LANE):
            x = xi + b
            w0, w1, w2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
            h0, h1, h2 = w[x + H_[0]], w[x + H_[1]], w[x + H_[2]]
            t0 = w1 * h2 - w2 * h1 + mi * w[x + V_[0]]
            t1 = w2 * h0 - w0 * h2 + mi * w[x + V_[1]]
            t2 = w0 * h1 - w1 * h0 + mi * w[x + V_[2]]
            w[x + GO] = -(g0 * t0 + g1 * t1 + g2 * t2)


@kernel
def _velocities(n, c0, bc, qd, qdd, pack, w, accel):
    """Ω_i = Ω_p + Q̄_i q̇_i;  Q̄̇_i = [Ω_p, Q̄_i];  Ω̇_i = Ω̇_p + Q̄̇_i q̇_i (+ Q̄_i q̈_i with accel);
    [(w1, v1), (w2, v2)] = (w1 × w2, w1 × v2 − w2 × v1)."""
    for i in range(n):
        xi = _U(i) * ROW
        for b in range(LANES):                   # this chunk's q̇_i, q̈_i; 0 past the batch
            w[xi + _U(b) + QD] = qd[c0 + b, i] if b < bc else 0.0
            w[xi + _U(b) + QDD] = qdd[c0 + b, i] if b < bc and accel else 0.0
    for i in range(n):
        p = int(pack[HEAD + i * RECORD + PARENT])
        xi = _U(i) * ROW
        src, dst = _U(p if p >= 0 else n) * ROW + OW[0], xi + PA[0]
        for s in range(N12):                     # PA = Ω_p, Ω̇_p
            w[dst + s] = w[src + s]
        for b in range(LANE):
            x = xi + b
            s, a = w[x + QD], w[x + QDD]
            W0, W1, W2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
            V0, V1, V2 = w[x + V_[0]], w[x + V_[1]], w[x + V_[2]]
            o0, o1, o2 = w[x + PA[0]], w[x + PA[1]], w[x + PA[2]]
            u0, u1, u2 = w[x + PA[3]], w[x + PA[4]], w[x + PA[5]]
            qw0 = o1 * W2 - o2 * W1
            qw1 = o2 * W0 - o0 * W2
            qw2 = o0 * W1 - o1 * W0
            qv0 = o1 * V2 - o2 * V1 - (W1 * u2 - W2 * u1)
            qv1 = o2 * V0 - o0 * V2 - (W2 * u0 - W0 * u2)
            qv2 = o0 * V1 - o1 * V0 - (W0 * u1 - W1 * u0)
            w[x + QDW[0]], w[x + QDW[1]], w[x + QDW[2]] = qw0, qw1, qw2
            w[x + QDV[0]], w[x + QDV[1]], w[x + QDV[2]] = qv0, qv1, qv2
            w[x + OW[0]], w[x + OW[1]], w[x + OW[2]] = o0 + W0 * s, o1 + W1 * s, o2 + W2 * s
            w[x + OV[0]], w[x + OV[1]], w[x + OV[2]] = u0 + V0 * s, u1 + V1 * s, u2 + V2 * s
            w[x + ODW[0]] = w[x + PA[6]] + qw0 * s + W0 * a
            w[x + ODW[1]] = w[x + PA[7]] + qw1 * s + W1 * a
            w[x + ODW[2]] = w[x + PA[8]] + qw2 * s + W2 * a
            w[x + ODV[0]] = w[x + PA[9]] + qv0 * s + V0 * a
            w[x + ODV[1]] = w[x + PA[10]] + qv1 * s + V1 * a
            w[x + ODV[2]] = w[x + PA[11]] + qv2 * s + V2 * a


@kernel
def _forces(n, pack, w):
    """(M q̈ + C)_i = Tr(F̃_i Q̄_iᵀ) into slot FO, F = (Ω̇ + Ω²) J̄ = [Z Σ̄ + z h̄ᵀ | Z h̄ + m z],
    Z = ŵ_d + ŵ ŵ (ŵŵ = w wᵀ − |w|² 1), z = v_d + w × v."""
    for k in range(n):
        xk = _U(k) * ROW
        m = pack[HEAD + k * RECORD + LM]
        for b in range(LANE):
            x = xk + b
            w0, w1, w2 = w[x + OW[0]], w[x + OW[1]], w[x + OW[2]]
            d0, d1, d2 = w[x + ODW[0]], w[x + ODW[1]], w[x + ODW[2]]
            ww = w0 * w0 + w1 * w1 + w2 * w2
            Z00, Z11, Z22 = w0 * w0 - ww, w1 * w1 - ww, w2 * w2 - ww
            Z01, Z10 = w0 * w1 - d2, w0 * w1 + d2
            Z02, Z20 = w0 * w2 + d1, w0 * w2 - d1
            Z12, Z21 = w1 * w2 - d0, w1 * w2 + d0
            z0 = w[x + ODV[0]] + w1 * w[x + OV[2]] - w2 * w[x + OV[1]]
            z1 = w[x + ODV[1]] + w2 * w[x + OV[0]] - w0 * w[x + OV[2]]
            z2 = w[x + ODV[2]] + w0 * w[x + OV[1]] - w1 * w[x + OV[0]]
            sxx, syy, szz = w[x + SL[0]], w[x + SL[1]], w[x + SL[2]]
            sxy, sxz, syz = w[x + SL[3]], w[x + SL[4]], w[x + SL[5]]
            h0, h1, h2 = w[x + HL[0]], w[x + HL[1]], w[x + HL[2]]
            w[x + FF[0]] = Z00 * sxx + Z01 * sxy + Z02 * sxz + z0 * h0
            w[x + FF[1]] = Z00 * sxy + Z01 * syy + Z02 * syz + z0 * h1
            w[x + FF[2]] = Z00 * sxz + Z01 * syz + Z02 * szz + z0 * h2
            w[x + FF[3]] = Z10 * sxx + Z11 * sxy + Z12 * sxz + z1 * h0
            w[x + FF[4]] = Z10 * sxy + Z11 * syy + Z12 * syz + z1 * h1
            w[x + FF[5]] = Z10 * sxz + Z11 * syz + Z12 * szz + z1 * h2
            w[x + FF[6]] = Z20 * sxx + Z21 * sxy + Z22 * sxz + z2 * h0
            w[x + FF[7]] = Z20 * sxy + Z21 * syy + Z22 * syz + z2 * h1
            w[x + FF[8]] = Z20 * sxz + Z21 * syz + Z22 * szz + z2 * h2
            w[x + FV[0]] = Z00 * h0 + Z01 * h1 + Z02 * h2 + z0 * m
            w[x + FV[1]] = Z10 * h0 + Z11 * h1 + Z12 * h2 + z1 * m
            w[x + FV[2]] = Z20 * h0 + Z21 * h1 + Z22 * h2 + z2 * m
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            xi, xp = _U(i) * ROW, _U(p) * ROW
            for s in range(N12):
                w[xp + FSUM + s] += w[xi + FSUM + s]
    for i in range(n):
        xi = _U(i) * ROW
        for b in range(LANE):
            x = xi + b
            w[x + FO] = (w[x + W_[0]] * (w[x + FF[7]] - w[x + FF[5]])
                         + w[x + W_[1]] * (w[x + FF[2]] - w[x + FF[6]])
                         + w[x + W_[2]] * (w[x + FF[3]] - w[x + FF[1]])
                         + w[x + FV[0]] * w[x + V_[0]] + w[x + FV[1]] * w[x + V_[1]]
                         + w[x + FV[2]] * w[x + V_[2]])


@kernel
def _put_forces(n, bc, w, out, o, gravity):
    """out[o + b, i] = (M q̈ + C)_i (+ G_i with gravity) of lane b."""
    for i in range(n):
        xi = _U(i) * ROW
        for b in range(bc):
            x = xi + _U(b)
            out[o + b, i] = w[x + FO] + w[x + GO] if gravity else w[x + FO]


@kernel
def _put_gravity(n, bc, w, out, o):
    """out[o + b, i] = G_i of lane b."""
    for i in range(n):
        xi = _U(i) * ROW
        for b in range(bc):
            out[o + b, i] = w[xi + _U(b) + GO]


@kernel
def _inertia_times_omega(n, pack, w):
    """K_j = Ω_j J̄_j (top 3x4 block), then K̃_j = Σ_subtree K: [ŵ Σ̄ + v h̄ᵀ | ŵ h̄ + m v]."""
    for j in range(n):
        xj = _U(j) * ROW
        m = pack[HEAD + j * RECORD + LM]
        for b in range(LANE):
            x = xj + b
            w0, w1, w2 = w[x + OW[0]], w[x + OW[1]], w[x + OW[2]]
            v0, v1, v2 = w[x + OV[0]], w[x + OV[1]], w[x + OV[2]]
            sxx, syy, szz = w[x + SL[0]], w[x + SL[1]], w[x + SL[2]]
            sxy, sxz, syz = w[x + SL[3]], w[x + SL[4]], w[x + SL[5]]
            h0, h1, h2 = w[x + HL[0]], w[x + HL[1]], w[x + HL[2]]
            w[x + KK[0]] = w1 * sxz - w2 * sxy + v0 * h0
            w[x + KK[1]] = w1 * syz - w2 * syy + v0 * h1
            w[x + KK[2]] = w1 * szz - w2 * syz + v0 * h2
            w[x + KK[3]] = w2 * sxx - w0 * sxz + v1 * h0
            w[x + KK[4]] = w2 * sxy - w0 * syz + v1 * h1
            w[x + KK[5]] = w2 * sxz - w0 * szz + v1 * h2
            w[x + KK[6]] = w0 * sxy - w1 * sxx + v2 * h0
            w[x + KK[7]] = w0 * syy - w1 * sxy + v2 * h1
            w[x + KK[8]] = w0 * syz - w1 * sxz + v2 * h2
            w[x + KV[0]] = w1 * h2 - w2 * h1 + m * v0
            w[x + KV[1]] = w2 * h0 - w0 * h2 + m * v1
            w[x + KV[2]] = w0 * h1 - w1 * h0 + m * v2
    for i in range(n - 1, -1, -1):
        p = int(pack[HEAD + i * RECORD + PARENT])
        if p >= 0:
            xi, xp = _U(i) * ROW, _U(p) * ROW
            for s in range(N12):
                w[xp + KSUM + s] += w[xi + KSUM + s]


@kernel
def _qdot_times_composite(w, a, l, m):
    """Row a's F̃ slots = top 3x4 block of Q̄̇_a J̃_l = [ŵ Σ̃ + v h̃ᵀ | ŵ h̃ + m̃ v], (w, v) = Q̄̇_a.

    The arithmetic of `_inertia_times_omega` on other slots, written twice on purpose: slots
    passed as arguments would be offsets LLVM cannot tell apart (no vector instructions) and,
    as literals, a numba specialisation per call site."""
    xa = _U(a) * ROW
    src, dst = _U(l) * ROW + S_[0], xa + PA[0]
    for s in range(N9):                          # PA = J̃_l
        w[dst + s] = w[src + s]
    for b in range(LANE):
        x = xa + b
        w0, w1, w2 = w[x + QDW[0]], w[x + QDW[1]], w[x + QDW[2]]
        v0, v1, v2 = w[x + QDV[0]], w[x + QDV[1]], w[x + QDV[2]]
        sxx, syy, szz = w[x + PA[0]], w[x + PA[1]], w[x + PA[2]]
        sxy, sxz, syz = w[x + PA[3]], w[x + PA[4]], w[x + PA[5]]
        h0, h1, h2 = w[x + PA[6]], w[x + PA[7]], w[x + PA[8]]
        w[x + FF[0]] = w1 * sxz - w2 * sxy + v0 * h0
        w[x + FF[1]] = w1 * syz - w2 * syy + v0 * h1
        w[x + FF[2]] = w1 * szz - w2 * syz + v0 * h2
        w[x + FF[3]] = w2 * sxx - w0 * sxz + v1 * h0
        w[x + FF[4]] = w2 * sxy - w0 * syz + v1 * h1
        w[x + FF[5]] = w2 * sxz - w0 * szz + v1 * h2
        w[x + FF[6]] = w0 * sxy - w1 * sxx + v2 * h0
        w[x + FF[7]] = w0 * syy - w1 * sxy + v2 * h1
        w[x + FF[8]] = w0 * syz - w1 * sxz + v2 * h2
        w[x + FV[0]] = w1 * h2 - w2 * h1 + m * v0
        w[x + FV[1]] = w2 * h0 - w0 * h2 + m * v1
        w[x + FV[2]] = w0 * h1 - w1 * h0 + m * v2


@kernel
def _trace_into(w, a, l, i, C, o, bc, row, col):
    """C[o + b, row, col] = Tr(([X | x]_a + ŵ_a K̃_l) Q̄_iᵀ) with [X | x]_a in row a's F̃ slots."""
    xa = _U(a) * ROW
    src, dst = _U(l) * ROW + KK[0], xa + PA[0]
    for s in range(N12):                         # PA[0:12] = K̃_l
        w[dst + s] = w[src + s]
    src, dst = _U(i) * ROW + W_[0], xa + PA[12]
    for s in range(N6):                          # PA[12:18] = Q̄_i
        w[dst + s] = w[src + s]
    for b in range(LANE):
        x = xa + b
        w0, w1, w2 = w[x + W_[0]], w[x + W_[1]], w[x + W_[2]]
        # [X | x] += ŵ_a [K | k]_l
        x01 = w[x + FF[1]] + w1 * w[x + PA[7]] - w2 * w[x + PA[4]]
        x02 = w[x + FF[2]] + w1 * w[x + PA[8]] - w2 * w[x + PA[5]]
        x10 = w[x + FF[3]] + w2 * w[x + PA[0]] - w0 * w[x + PA[6]]
        x12 = w[x + FF[5]] + w2 * w[x + PA[2]] - w0 * w[x + PA[8]]
        x20 = w[x + FF[6]] + w0 * w[x + PA[3]] - w1 * w[x + PA[0]]
        x21 = w[x + FF[7]] + w0 * w[x + PA[4]] - w1 * w[x + PA[1]]
        y0 = w[x + FV[0]] + w1 * w[x + PA[11]] - w2 * w[x + PA[10]]
        y1 = w[x + FV[1]] + w2 * w[x + PA[9]] - w0 * w[x + PA[11]]
        y2 = w[x + FV[2]] + w0 * w[x + PA[10]] - w1 * w[x + PA[9]]
        w[x + OUT] = (w[x + PA[12]] * (x21 - x12) + w[x + PA[13]] * (x02 - x20)
                      + w[x + PA[14]] * (x10 - x01)
                      + y0 * w[x + PA[15]] + y1 * w[x + PA[16]] + y2 * w[x + PA[17]])
    for b in range(bc):
        C[o + b, row, col] = w[xa + _U(b) + OUT]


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
def evaluate(flags, q, qd, qdd, pack, w, mat, vec):
    """The quantities of the model named by `flags` (POSES, MASS, FORCES with or without
    WITH_ACCELERATION and WITH_GRAVITY, GRAVITY) for the B states (q, q̇, q̈), LANES at a time,
    with the work array w (`work`); one kinematics pass per chunk serves them all. Returns
    False if an input entry it reads is not finite."""
    B, n = q.shape
    inertia = (flags & INERTIA) != 0
    velocities = (flags & FORCES) != 0
    accel = (flags & WITH_ACCELERATION) != 0
    gravities = (flags & (GRAVITY | WITH_GRAVITY)) != 0
    with_gravity = (flags & WITH_GRAVITY) != 0
    gslot = 1 if flags & FORCES else 0
    for c0 in range(0, B, LANES):
        bc = min(LANES, B - c0)
        kinematics(q, c0, bc, pack, w, inertia)
        if flags & POSES:
            _poses_into(n, bc, pack, w, mat, c0)
        if flags & MASS:
            _mass_into(n, bc, pack, w, mat, c0)
        if gravities:
            _gravity(n, pack, w)
        if velocities:
            _velocities(n, c0, bc, qd, qdd, pack, w, accel)
            _forces(n, pack, w)
            _put_forces(n, bc, w, vec[0], c0, with_gravity)
        if flags & GRAVITY:
            _put_gravity(n, bc, w, vec[gslot], c0)
    if not velocities:                           # q̇ and q̈ are q again
        return _finite(q)
    return _finite(q) and _finite(qd) and (not accel or _finite(qdd))


@kernel
def evaluate_derived(flags, q, qd, tau, pack, w, mat, vec):
    """The quantities derived from the model: the Christoffel C matrix (CORIOLIS_MATRIX, into
    mat) or q̈ = M⁻¹ (τ − C − G) (FORWARD, into vec[0]), for the B states (q, q̇, τ).

    An entry of its own, compiled apart from `evaluate`: a first run compiles the two at once
    (lagdyn.warmup), and a program that needs neither never compiles it."""
    B, n = q.shape
    inertia = (flags & INERTIA) != 0
    accel = (flags & WITH_ACCELERATION) != 0     # False (the third state is τ), as a variable
    forward = (flags & FORWARD) != 0
    Mc = np.empty((LANES if forward else 0, n, n))
    bias = np.empty((LANES if forward else 0, n))
    lane0 = B - B                                     # 0, typed like c0 (see the module's help)
    for c0 in range(0, B, LANES):
        bc = min(LANES, B - c0)
        kinematics(q, c0, bc, pack, w, inertia)
        _velocities(n, c0, bc, qd, tau, pack, w, accel)
        if flags & CORIOLIS_MATRIX:
            _coriolis_matrix_into(n, bc, pack, w, mat, c0)
        if forward:
            _gravity(n, pack, w)
            _forces(n, pack, w)
            _mass_into(n, bc, pack, w, Mc, lane0)
            _put_forces(n, bc, w, bias, lane0, forward)
            for b in range(bc):
                _cholesky_solve(Mc[b], tau[c0 + b], bias[b], vec[0, c0 + b])
    return _finite(q) and _finite(qd) and (not forward or _finite(tau))


@kernel
def _poses_into(n, bc, pack, w, A, o):
    """A[o + b, i] = ⁰A_i = F_i · D_i, row-major 4x4 (16 numbers)."""
    for i in range(n):
        xi = _U(i) * ROW
        r = HEAD + i * RECORD + D_
        for b in range(bc):
            x = xi + _U(b)
            for a in range(3):
                f0, f1, f2 = w[x + FR[3 * a]], w[x + FR[3 * a + 1]], w[x + FR[3 * a + 2]]
                for c in range(4):
                    A[o + b, i, 4 * a + c] = f0 * pack[r + c] + f1 * pack[r + 4 + c] + f2 * pack[r + 8 + c]
                A[o + b, i, 4 * a + 3] += w[x + FR[9 + a]]
            A[o + b, i, 12] = A[o + b, i, 13] = A[o + b, i, 14] = 0.0
            A[o + b, i, 15] = 1.0


@kernel
def _coriolis_matrix_into(n, bc, pack, w, C, o):
    """C[o + b]: C_ik = Tr((Q̄̇_k J̃_l + Q̄_k K̃_l) Q̄_iᵀ), l the deeper of i and k, K̃_l = Σ_subtree Ω J̄;
    0 for i, k on different branches."""
    _zero_if_tree(n, bc, pack, C, o)
    _inertia_times_omega(n, pack, w)
    for l in range(n):
        ml = pack[HEAD + l * RECORD + MSUB]
        a = l
        while a >= 0:
            # (i, k) = (l, a): [X | x] = Q̄̇_a J̃_l + Q̄_a K̃_l, traced with Q̄_l; the first pass
            # (a = l) leaves Q̄̇_l J̃_l in row l, which the later ones do not overwrite
            _qdot_times_composite(w, a, l, ml)
            _trace_into(w, a, l, l, C, o, bc, l, a)
            if a != l:
                # (i, k) = (a, l): [X | x] = Q̄̇_l J̃_l + Q̄_l K̃_l, traced with Q̄_a
                _trace_into(w, l, l, a, C, o, bc, a, l)
            a = int(pack[HEAD + a * RECORD + PARENT])
