"""The Lagrange–Euler model restated without its redundancy, batched over configurations.

Every U_ij of the course is a generator times a pose: U_ij = Q̄_j ⁰A_i, where
Q̄_j = ⁰A_{j-1} Q_j ⁰A_{j-1}⁻¹ is joint j's generator in frame 0. The course's sums then collapse
onto sums over subtrees, accumulated once from the tips:

    J̄_k  = ⁰A_k J_k ⁰A_kᵀ                   pseudo-inertia of link k in frame 0
    J̃_i  = Σ_{k ∈ subtree(i)} J̄_k            composite pseudo-inertia
    m_ij = Tr(Q̄_j J̃_i Q̄_iᵀ)                  j on the path to i                 (L6, O(n²))
    Ω_i  = Ω_{p(i)} + Q̄_i q̇_i                ⁰Ȧ_i = Ω_i ⁰A_i
    Ω̇_i  = Ω̇_{p(i)} + [Ω_{p(i)}, Q̄_i] q̇_i + Q̄_i q̈_i
    (M q̈ + C)_i = Tr(F̃_i Q̄_iᵀ),  F̃_i = Σ_{k ∈ subtree(i)} (Ω̇_k + Ω_k²) J̄_k  (L7–L8 contracted with q̇ first, O(n))
    G_i  = −g · Q̄_i J̃_i e₄                   (L9: J̃_i e₄ = Σ_k m_k ⁰r̃_k, O(n))
    C_ik = Tr((Q̄̇_k J̃_l + Q̄_k K̃_l) Q̄_iᵀ),  K̃_l = Σ_{j ∈ subtree(l)} Ω_j J̄_j
           (Christoffel form Σ_m h_ikm q̇_m; l the deeper of i, k)

Q̄, Ω and Ω̇ are twist matrices [[ŵ, v], [0, 0]] and J̄ is [[Σ, h], [hᵀ, m]], so each is kept as
its few numbers (w, v; Σ, h, m); lagdyn.kernels writes those formulas out, one kernel per
quantity, vectorised over samples. Every function here takes states of shape (n,) or (B, n)
(see lagdyn.states for what is accepted) and returns the matching batch.
"""
from __future__ import annotations

import numpy as np

from . import arrays, kernels as K, states

_F64 = np.dtype(np.float64)


def _ready(x, n) -> bool:
    """x needs no conversion: a C-contiguous, writable float64 array of shape (n,) or (B, n)."""
    if type(x) is not np.ndarray or x.dtype is not _F64 or x.ndim > 2 or x.shape[-1] != n:
        return False
    f = x.flags                                    # one flags object, not one per test
    return f.c_contiguous and f.writeable


def _one(robot, x, what):
    """(compiled robot, x as (B, n), single) for one state argument: the per-call fast path."""
    c = robot.__dict__.get(arrays.CACHE_KEY) or arrays.of(robot)
    n = c.n
    if not _ready(x, n):
        x = states.as_array(x, n, what, robot.name)
    if x.ndim == 1:
        return c, x.reshape(1, n), True
    return c, x, False


def _many(robot, names, values):
    """(compiled robot, [arrays as (B, n)], single) for several state arguments, broadcast."""
    c = robot.__dict__.get(arrays.CACHE_KEY) or arrays.of(robot)
    n = c.n
    x0 = values[0]
    ready = True
    for x in values:
        if not (_ready(x, n) and x.shape == x0.shape):
            ready = False
            break
    if ready:                                          # the common case: nothing to convert
        if x0.ndim == 1:
            return c, [x.reshape(1, n) for x in values], True
        return c, values, False
    else:
        xs = [states.as_array(v, n, k, robot.name) for k, v in zip(names, values)]
    single = all(x.ndim == 1 for x in xs)
    xs = [x.reshape(-1, n) for x in xs]
    B = xs[0].shape[0]
    if any(x.shape[0] != B for x in xs):
        B = max(x.shape[0] for x in xs)
        try:
            xs = [np.ascontiguousarray(np.broadcast_to(x, (B, n))) for x in xs]
        except ValueError:
            raise ValueError(f"{robot.name}: batches of different sizes "
                             + ", ".join(f"{k} {np.shape(v)}" for k, v in zip(names, values))) from None
    return c, xs, single


def _bad(robot, **named):
    return states.not_finite(robot.name, named)


# -- the API ------------------------------------------------------------------------------
_NO_MAT = np.empty((0, 0, 0))
_NO_VEC = np.empty((0, 0, 0))


def _run(robot, flags, c, x, xd, xdd, mat, vec, names):
    if not K.evaluate(flags, x, xd, xdd, c.pack, mat, vec):
        raise _bad(robot, **dict(zip(names, (x, xd, xdd))))


def link_poses(robot, q):
    """⁰A_i for every link: (n, 4, 4) or (B, n, 4, 4)."""
    c, q2, single = _one(robot, q, "q")
    A = np.empty((q2.shape[0], c.n, 16))
    _run(robot, K.POSES, c, q2, q2, q2, A, _NO_VEC, _Q)
    A = A.reshape(-1, c.n, 4, 4)
    return A[0] if single else A


def mass_matrix(robot, q):
    """M(q): m_ij = Σ_k Tr(U_kj J_k U_kiᵀ) = Tr(Q̄_j J̃_i Q̄_iᵀ)."""
    c, q2, single = _one(robot, q, "q")
    M = np.empty((q2.shape[0], c.n, c.n))
    _run(robot, K.MASS, c, q2, q2, q2, M, _NO_VEC, _Q)
    return M[0] if single else M


def gravity(robot, q):
    """G(q): G_i = Σ_j −m_j g U_ji ʲr_j = −g · Q̄_i J̃_i e₄."""
    c, q2, single = _one(robot, q, "q")
    G = np.empty((1, q2.shape[0], c.n))
    _run(robot, K.GRAVITY, c, q2, q2, q2, _NO_MAT, G, _Q)
    return G[0, 0] if single else G[0]


_Q, _QQD, _QQDQDD, _QQDTAU = ("q",), ("q", "qd"), ("q", "qd", "qdd"), ("q", "qd", "tau")


def _vector(robot, flags, names, values):
    c, xs, single = _many(robot, names, values)
    q2, qd2 = xs[0], xs[1]
    third = xs[2] if len(xs) > 2 else qd2
    out = np.empty((1,) + q2.shape)
    _run(robot, flags, c, q2, qd2, third, _NO_MAT, out, names)
    return out[0, 0] if single else out[0]


_TAU = K.FORCES | K.WITH_ACCELERATION | K.WITH_GRAVITY


def coriolis(robot, q, qd):
    """C(q, q̇) = Σ_k Σ_m h_ikm q̇_k q̇_m."""
    return _vector(robot, K.FORCES, _QQD, (q, qd))


def inverse_dynamics(robot, q, qd, qdd):
    """τ = M(q) q̈ + C(q, q̇) + G(q), in one pass."""
    return _vector(robot, _TAU, _QQDQDD, (q, qd, qdd))


def forward_dynamics(robot, q, qd, tau):
    """q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q)) (Cholesky per sample; pivoting where M is not positive definite)."""
    return _vector(robot, K.FORWARD, _QQDTAU, (q, qd, tau))


def mcg(robot, q, qd):
    """(M, C, G) from one kinematics pass."""
    c, (q2, qd2), single = _many(robot, _QQD, (q, qd))
    M = np.empty((q2.shape[0], c.n, c.n))
    v = np.empty((2,) + q2.shape)
    _run(robot, K.MASS | K.FORCES | K.GRAVITY, c, q2, qd2, qd2, M, v, _QQD)
    return (M[0], v[0, 0], v[1, 0]) if single else (M, v[0], v[1])


def coriolis_matrix(robot, q, qd):
    """C_ik = Σ_m h_ikm q̇_m (Christoffel form): C(q, q̇) q̇ = coriolis(q, q̇), Ṁ − 2C skew."""
    c, (q2, qd2), single = _many(robot, _QQD, (q, qd))
    C = np.empty((q2.shape[0], c.n, c.n))
    _run(robot, K.CORIOLIS_MATRIX, c, q2, qd2, qd2, C, _NO_VEC, _QQD)
    return C[0] if single else C
