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
its few numbers (w, v; Σ, h, m); lagdyn.kernels writes those formulas out in short passes,
vectorised over samples, and lagdyn.one_state once more for one state, scalar (the same
numbers, bit for bit). Every function here takes states of shape (n,) or (B, n) (see
lagdyn.states for what is accepted) and returns the matching batch.
"""
from __future__ import annotations

import numpy as np

from . import arrays, kernels as K, one_state as O, states

_F64 = np.dtype(np.float64)
_KEY = arrays.CACHE_KEY


def _one(robot, x, what):
    """(compiled robot, x) for one state argument: x of shape (n,) or (B, n).

    The per-call path: a C-contiguous, writable float64 array is used as it is (numba compiles
    one signature for such arrays); anything else goes through lagdyn.states, which converts
    it or raises one ValueError."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if type(x) is np.ndarray and x.dtype is _F64:
        f = x.flags
        if f.c_contiguous and f.writeable and (x.shape == c.one or x.ndim == 2 and x.shape[1] == c.n):
            return c, x
    return c, states.as_array(x, c.n, what, robot.name)


def _many(robot, names, values):
    """(compiled robot, arrays, single) for several state arguments: each (n,) when single,
    else (B, n), broadcast to one B."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    x0 = values[0]
    if type(x0) is np.ndarray and x0.dtype is _F64:       # the common case: nothing to convert
        s = x0.shape
        if s == c.one or len(s) == 2 and s[1] == c.n:
            for x in values:
                if type(x) is not np.ndarray or x.dtype is not _F64 or x.shape != s:
                    break
                f = x.flags
                if not (f.c_contiguous and f.writeable):
                    break
            else:
                return c, values, len(s) == 1
    n = c.n
    xs = [states.as_array(v, n, k, robot.name) for k, v in zip(names, values)]
    if all(x.ndim == 1 for x in xs):
        return c, xs, True
    xs = [x.reshape(-1, n) for x in xs]
    B = xs[0].shape[0]
    if any(x.shape[0] != B for x in xs):
        B = max(x.shape[0] for x in xs)
        try:
            xs = [np.ascontiguousarray(np.broadcast_to(x, (B, n))) for x in xs]
        except ValueError:
            raise ValueError(f"{robot.name}: batches of different sizes "
                             + ", ".join(f"{k} {np.shape(v)}" for k, v in zip(names, values))) from None
    return c, xs, False


def _bad(robot, names, values):
    return states.not_finite(robot.name, dict(zip(names, values)))


# -- the API ------------------------------------------------------------------------------
_NO_MAT = np.empty((0, 0, 0))
_NO_VEC = np.empty((0, 0, 0))


class _Entry:
    """A one-state quantity: one_state.evaluate compiled for its one signature (its literal
    flags, None where it takes no argument: one_state.SIGNATURES) on the first call, or loaded
    from numba's cache, then called through that compiled function directly.

    numba's dispatcher types every argument on each call (about 0.2 µs for five arrays); here
    each state has been checked to be a float64 ndarray of the robot's shape (the signature
    takes any strides, alignment and writability) and the other arguments are lagdyn's own."""
    __slots__ = ("signature", "call")

    def __init__(self, quantity):
        self.signature = O.SIGNATURES[quantity]
        self.call = self._first

    def _first(self, *args):
        compile_ = getattr(O.evaluate, "compile", None)        # none under NUMBA_DISABLE_JIT
        self.call = O.evaluate if compile_ is None else compile_(self.signature)
        return self.call(*args)


_evaluate = K.evaluate
_one_mass, _one_gravity, _one_coriolis, _one_tau, _one_qdd = (
    _Entry(k) for k in ("mass", "gravity", "coriolis", "inverse_dynamics", "forward_dynamics"))


def _of_q(robot, flags, q, entry, shape):
    """The quantity of q named by `flags` (POSES, MASS or GRAVITY), `shape` per state, for q of
    shape (n,) or (B, n) or anything lagdyn.states converts: one state or a batch of one through
    `entry` (a one-state kernel, None for POSES), a batch through kernels.evaluate."""
    c, x = _one(robot, q, "q")
    B = 1 if x.ndim == 1 else x.shape[0]
    out = np.empty((B,) + shape)
    if entry is not None and B == 1:
        M, v = (out[0], None) if flags == K.MASS else (None, out[0])
        ok = entry.call(flags, x.reshape(c.one), None, None, c.pack, c.work_one, M, v)
    elif flags == K.GRAVITY:                     # vec (1, B, n)
        x2 = x.reshape(B, c.n)
        ok = _evaluate(flags, x2, x2, x2, c.pack, c.work, _NO_MAT, out.reshape((1, B, c.n)))
    else:
        x2 = x.reshape(B, c.n)
        ok = _evaluate(flags, x2, x2, x2, c.pack, c.work, out, _NO_VEC)
    if not ok:
        raise _bad(robot, _Q, (x,))
    return out[0] if x.ndim == 1 else out


# The public functions test first for the common call, states that are float64 ndarrays of
# shape (n,) (any strides: the one-state kernels take them as they are), written out in each:
# a helper would add a call's cost to calls that take about 1 µs. A batch of one goes to the
# one-state kernels too (its numbers are the same, bit for bit).

def link_poses(robot, q):
    """⁰A_i for every link: (n, 4, 4), or (B, n, 4, 4) for q of shape (B, n)."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    A = _of_q(robot, K.POSES, q, None, (c.n, 16))
    return A.reshape(A.shape[:-2] + (c.n, 4, 4))


def mass_matrix(robot, q):
    """M(q), (n, n) or (B, n, n): m_ij = Σ_k Tr(U_kj J_k U_kiᵀ) = Tr(Q̄_j J̃_i Q̄_iᵀ)."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if type(q) is np.ndarray and q.dtype is _F64 and q.shape == c.one:
        M = np.empty(c.square)
        if _one_mass.call(K.MASS, q, None, None, c.pack, c.work_one, M, None):
            return M
        raise _bad(robot, _Q, (q,))
    return _of_q(robot, K.MASS, q, _one_mass, c.square)


def gravity(robot, q):
    """G(q) = ∂U/∂q, (n,) or (B, n): G_i = Σ_j −m_j g U_ji ʲr_j = −g · Q̄_i J̃_i e₄."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if type(q) is np.ndarray and q.dtype is _F64 and q.shape == c.one:
        G = np.empty(c.one)
        if _one_gravity.call(K.GRAVITY, q, None, None, c.pack, c.work_one, None, G):
            return G
        raise _bad(robot, _Q, (q,))
    return _of_q(robot, K.GRAVITY, q, _one_gravity, c.one)


_Q, _QQD, _QQDQDD, _QQDTAU = ("q",), ("q", "qd"), ("q", "qd", "qdd"), ("q", "qd", "tau")


def _vector(robot, flags, names, values, entry):
    """A vector quantity of two or three states (kernels' flags; `entry` its one-state
    signature), each (n,) or (B, n), or anything lagdyn.states converts."""
    c, xs, single = _many(robot, names, values)
    q2, qd2 = xs[0], xs[1]
    third = xs[2] if len(xs) > 2 else qd2
    if single or len(q2) == 1:                   # one state, or a batch of one: one_state
        out = np.empty(q2.shape)
        one = [x.reshape(c.one) for x in xs] + [None] * (3 - len(xs))     # q, q̇, q̈ or τ
        scratch = c.scratch if flags == K.FORWARD else None
        if not entry.call(flags, *one, c.pack, c.work_one, scratch, out.reshape(c.one)):
            raise _bad(robot, names, xs)
        return out
    out = np.empty((1,) + q2.shape)
    entry_point = K.evaluate_derived if flags == K.FORWARD else _evaluate
    ok = entry_point(flags, q2, qd2, third, c.pack, c.work, _NO_MAT, out)
    if not ok:
        raise _bad(robot, names, xs)
    return out[0]


_TAU = O.TAU


def coriolis(robot, q, qd):
    """C(q, q̇) = Σ_k Σ_m h_ikm q̇_k q̇_m, the Coriolis and centrifugal vector, (n,) or (B, n)."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if (type(q) is type(qd) is np.ndarray and q.dtype is qd.dtype is _F64
            and q.shape == qd.shape == c.one):
        out = np.empty(c.one)
        if _one_coriolis.call(K.FORCES, q, qd, None, c.pack, c.work_one, None, out):
            return out
        raise _bad(robot, _QQD, (q, qd))
    return _vector(robot, K.FORCES, _QQD, (q, qd), _one_coriolis)


def inverse_dynamics(robot, q, qd, qdd):
    """τ = M(q) q̈ + C(q, q̇) + G(q), (n,) or (B, n), in one pass."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if (type(q) is type(qd) is type(qdd) is np.ndarray and q.dtype is qd.dtype is qdd.dtype is _F64
            and q.shape == qd.shape == qdd.shape == c.one):
        out = np.empty(c.one)
        if _one_tau.call(_TAU, q, qd, qdd, c.pack, c.work_one, None, out):
            return out
        raise _bad(robot, _QQDQDD, (q, qd, qdd))
    return _vector(robot, _TAU, _QQDQDD, (q, qd, qdd), _one_tau)


def forward_dynamics(robot, q, qd, tau):
    """q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q)), (n,) or (B, n) (Cholesky per sample; pivoting where M is
    not positive definite)."""
    c = robot.__dict__.get(_KEY) or arrays.of(robot)
    if (type(q) is type(qd) is type(tau) is np.ndarray and q.dtype is qd.dtype is tau.dtype is _F64
            and q.shape == qd.shape == tau.shape == c.one):
        out = np.empty(c.one)
        if _one_qdd.call(K.FORWARD, q, qd, tau, c.pack, c.work_one, c.scratch, out):
            return out
        raise _bad(robot, _QQDTAU, (q, qd, tau))
    return _vector(robot, K.FORWARD, _QQDTAU, (q, qd, tau), _one_qdd)


def mcg(robot, q, qd):
    """(M, C, G) from one kinematics pass."""
    c, (q2, qd2), single = _many(robot, _QQD, (q, qd))
    if single:
        q2, qd2 = q2[None], qd2[None]
    M = np.empty((q2.shape[0], c.n, c.n))
    v = np.empty((2,) + q2.shape)
    if not _evaluate(K.MASS | K.FORCES | K.GRAVITY, q2, qd2, qd2, c.pack, c.work, M, v):
        raise _bad(robot, _QQD, (q2, qd2))
    return (M[0], v[0, 0], v[1, 0]) if single else (M, v[0], v[1])


def coriolis_matrix(robot, q, qd):
    """C_ik = Σ_m h_ikm q̇_m (Christoffel form), (n, n) or (B, n, n): C(q, q̇) q̇ = coriolis(q, q̇),
    and Ṁ − 2C is skew-symmetric."""
    c, (q2, qd2), single = _many(robot, _QQD, (q, qd))
    if single:
        q2, qd2 = q2[None], qd2[None]
    C = np.empty((q2.shape[0], c.n, c.n))
    if not K.evaluate_derived(K.CORIOLIS_MATRIX, q2, qd2, qd2, c.pack, c.work, C, _NO_VEC):
        raise _bad(robot, _QQD, (q2, qd2))
    return C[0] if single else C
