"""The joint-torque regressor: τ = Y(q, q̇, q̈) π, linear in the ten inertial parameters of each link.

Parameters of link i, in Pinocchio's order and in lagdyn's link frame i (the frame of `Link`),
the inertia taken about the ORIGIN of frame i, not about the centre of mass:

    π_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz],   I = I_c + m (|c|² 1 − c cᵀ)

π = [π_0, π_1, ...] in lagdyn's joint order, Y has n rows and 10 n columns.

Derivation (the course's Newton–Euler with the inertia kept as unknowns). With spatial vectors
[ω; v] of link i in its own frame (v the velocity of the frame's origin), the outward recursion

    v_i = ^iX_p v_p + S_i q̇_i,    a_i = ^iX_p a_p + S_i q̈_i + v_i ×ₘ S_i q̇_i,    a_base = [0; −g]

gives the force the link needs, f_i = I_i a_i + v_i ×_f I_i v_i. With h = m c and Ī the inertia
about the origin, its moment n and force f are

    f = m (v̇ + ω × v) + (ω̇× + ω×ω×) h
    n = Ī ω̇ + ω × Ī ω + h × (v̇ + ω × v)        (ω × (h × v) + v × (ω × h) = h × (ω × v))

so f_i = A_i π_i with A_i (6×10) built from (ω, v, ω̇, v̇) only. The inward sum
τ_k = S_kᵀ Σ_{j in subtree(k)} ^kX_j^* f_j then puts S_kᵀ ^kX_j^* A_j in row k, block j of Y.
The same linearity is the course's: the pseudo-inertia J_i of L5 enters M, h and G linearly
and holds exactly these ten numbers (`lagdyn.model.pseudo_inertia`).

Base parameters (`base_parameters`): the columns of Y stacked over random states span the
identifiable combinations; an SVD gives their number (the rank) and the projector onto them.
A change δπ of the parameters changes τ at some state iff its projection is non-zero.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import Link, Robot

PARAMETERS = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
N_PARAMETERS = len(PARAMETERS)
RANK_TOLERANCE = 1e-9          # singular values below this fraction of the largest are zero


def _skew(w):
    """[w]× for a stack (..., 3) -> (..., 3, 3)."""
    Z = np.zeros(w.shape[:-1] + (3, 3))
    Z[..., 0, 1], Z[..., 0, 2] = -w[..., 2], w[..., 1]
    Z[..., 1, 0], Z[..., 1, 2] = w[..., 2], -w[..., 0]
    Z[..., 2, 0], Z[..., 2, 1] = -w[..., 1], w[..., 0]
    return Z


def link_parameters(link: Link) -> np.ndarray:
    """π_i of one link (10,), in frame i, inertia about the frame's origin (parallel axis)."""
    return parameters_of(link.mass, link.com, link.inertia)


def parameters_of(mass, com, inertia) -> np.ndarray:
    """[m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] with I = I_c + m(|c|² 1 − c cᵀ)."""
    c = np.asarray(com, float)
    I = np.asarray(inertia, float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def physical(pi) -> tuple[float, np.ndarray, np.ndarray]:
    """Inverse of `parameters_of`: (mass, com, inertia about the com)."""
    m = float(pi[0])
    c = np.asarray(pi[1:4], float) / m if m > 0 else np.zeros(3)
    I = inertia_matrix(pi)
    return m, c, I - m * (c @ c * np.eye(3) - np.outer(c, c))


def inertia_matrix(pi) -> np.ndarray:
    """The 3×3 inertia about the frame origin held in π_i[4:]."""
    xx, xy, yy, xz, yz, zz = pi[4:10]
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]], float)


def transform_parameters(pi, T) -> np.ndarray:
    """π of the same body in another frame F, given T = ^{i}T_F (the pose of F in frame i):
    c_F = Rᵀ (c_i − p), I_c,F = Rᵀ I_c,i R."""
    m, c, Ic = physical(pi)
    R, p = np.asarray(T)[:3, :3], np.asarray(T)[:3, 3]
    return parameters_of(m, R.T @ (c - p), R.T @ Ic @ R)


def parameters(robot: Robot) -> np.ndarray:
    """π = [π_0, ..., π_{n-1}], (10 n,)."""
    return np.concatenate([link_parameters(l) for l in robot.links])


def _joint_subspace(joint) -> np.ndarray:
    """S_i (6,) in frame i: [a; r × a] for a revolute joint about the line through r along a,
    [0; a] for a prismatic one; the axis is held in the frame after `pre`, frame i is after `post`."""
    R, p = joint.post[:3, :3], joint.post[:3, 3]
    a = R.T @ np.asarray(joint.axis, float)
    if joint.type == "revolute":
        r = -R.T @ p
        return np.concatenate([a, np.cross(r, a)])
    return np.concatenate([np.zeros(3), a])


def _motion_transform(T):
    """^iX_p (B, 6, 6) for T = ^pA_i (B, 4, 4): ω_i = Rᵀ ω_p, v_i = Rᵀ (v_p − p × ω_p)."""
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    X = np.zeros(T.shape[:-2] + (6, 6))
    X[..., :3, :3] = Rt
    X[..., 3:, 3:] = Rt
    X[..., 3:, :3] = -Rt @ _skew(T[..., :3, 3])
    return X


def _cross_motion(v, m):
    """v ×ₘ m for spatial motion vectors (B, 6)."""
    w, u = v[..., :3], v[..., 3:]
    return np.concatenate([np.cross(w, m[..., :3]), np.cross(w, m[..., 3:]) + np.cross(u, m[..., :3])], -1)


def _force_basis(v, a) -> np.ndarray:
    """A (B, 6, 10) with [n; f] = A π for a body of spatial velocity v and acceleration a."""
    w, u, wd, ud = v[..., :3], v[..., 3:], a[..., :3], a[..., 3:]
    B = v.shape[0]
    A = np.zeros((B, 6, 10))
    acc = ud + np.cross(w, u)                                  # v̇ + ω × v
    A[:, 3:, 0] = acc                                          # f ∋ m (v̇ + ω × v)
    W = _skew(w)
    A[:, 3:, 1:4] = _skew(wd) + W @ W                          # f ∋ (ω̇× + ω×ω×) h
    A[:, :3, 1:4] = -_skew(acc)                                # n ∋ h × (v̇ + ω × v)
    L = lambda x: np.stack([                                   # Ī x = L(x) [xx, xy, yy, xz, yz, zz]
        np.stack([x[:, 0], x[:, 1], 0 * x[:, 0], x[:, 2], 0 * x[:, 0], 0 * x[:, 0]], -1),
        np.stack([0 * x[:, 0], x[:, 0], x[:, 1], 0 * x[:, 0], x[:, 2], 0 * x[:, 0]], -1),
        np.stack([0 * x[:, 0], 0 * x[:, 0], 0 * x[:, 0], x[:, 0], x[:, 1], x[:, 2]], -1)], 1)
    A[:, :3, 4:] = L(wd) + W @ L(w)                            # n ∋ Ī ω̇ + ω × Ī ω
    return A


def regressor(robot: Robot, q, qd, qdd, gravity: bool = True) -> np.ndarray:
    """Y(q, q̇, q̈) with τ = Y π: (n, 10 n) for one state, (B, n, 10 n) for a batch (B, n)."""
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    single = q.ndim == 1
    q, qd, qdd = (np.atleast_2d(x) for x in (q, qd, qdd))
    n = robot.dof
    for name, x in (("q", q), ("qd", qd), ("qdd", qdd)):
        if x.ndim != 2 or x.shape[1] != n:
            raise ValueError(f"{robot.name}: {name} must have {n} entries per state, got shape {x.shape}")
    if not (q.shape == qd.shape == qdd.shape):
        raise ValueError(f"{robot.name}: q, qd, qdd must have the same shape")
    B = q.shape[0]
    g = np.asarray(robot.g, float) if gravity else np.zeros(3)
    X, S, v, a, A = [], [], [], [], []
    for i, joint in enumerate(robot.joints):
        T = joint.A(q[:, i])                                   # ^pA_i (B, 4, 4)
        if joint.parent < 0:
            T = robot.base @ T
        Xi = _motion_transform(T)
        Si = _joint_subspace(joint)
        if joint.parent < 0:
            vp = np.zeros((B, 6))
            ap = np.tile(np.concatenate([np.zeros(3), -g]), (B, 1))   # gravity: base accelerates up
        else:
            vp, ap = v[joint.parent], a[joint.parent]
        vJ = Si[None] * qd[:, i:i + 1]
        vi = np.einsum("bij,bj->bi", Xi, vp) + vJ              # v_i = X v_p + S q̇
        ai = np.einsum("bij,bj->bi", Xi, ap) + Si[None] * qdd[:, i:i + 1] + _cross_motion(vi, vJ)
        X.append(Xi), S.append(Si), v.append(vi), a.append(ai)
        A.append(_force_basis(vi, ai))                         # f_i = A_i π_i
    Y = np.zeros((B, n, N_PARAMETERS * n))
    for j in range(n):
        F = A[j]                                               # force basis of link j, in frame k
        k = j
        while k >= 0:
            Y[:, k, 10 * j:10 * j + 10] = np.einsum("i,bij->bj", S[k], F)     # τ_k ∋ S_kᵀ F
            F = np.einsum("bji,bjk->bik", X[k], F)             # to the parent: ^pX_k^* = (^kX_p)ᵀ
            k = robot.joints[k].parent
    return Y[0] if single else Y


@dataclass
class BaseParameters:
    """The identifiable combinations of π, from Y stacked over random states."""
    rank: int                     # number of base parameters
    basis: np.ndarray             # (10 n, rank): orthonormal basis of the identifiable subspace
    singular_values: np.ndarray
    scale: float                  # ‖Y‖ per state (largest singular value / √states)

    def project(self, dpi) -> np.ndarray:
        """The part of δπ that can change τ."""
        return self.basis @ (self.basis.T @ dpi)

    def visible(self, dpi, tol: float = 1e-9) -> bool:
        return bool(np.linalg.norm(self.project(dpi)) > tol * max(np.linalg.norm(dpi), 1e-300))


def random_states(robot: Robot, samples: int, seed: int = 0):
    """(q, q̇, q̈): q uniform within the limits, q̇ and q̈ standard normal."""
    rng = np.random.default_rng(seed)
    q = robot.sample(samples, seed=seed)
    return q, rng.standard_normal(q.shape), rng.standard_normal(q.shape)


def base_parameters(robot: Robot, samples: int = 40, seed: int = 0) -> BaseParameters:
    """Identifiable subspace of π: SVD of Y(q, q̇, q̈) stacked over `samples` random states.
    Columns are scaled to unit norm before the SVD so that a small link is not lost in rounding."""
    if samples < 1:
        raise ValueError("samples must be at least 1")
    Y = regressor(robot, *random_states(robot, samples, seed)).reshape(-1, N_PARAMETERS * robot.dof)
    col = np.linalg.norm(Y, axis=0)
    live = col > RANK_TOLERANCE * max(col.max(), 1e-300)
    Ys = np.where(live, Y / np.where(live, col, 1.0), 0.0)
    _, s, Vt = np.linalg.svd(Ys, full_matrices=False)
    rank = int(np.sum(s > RANK_TOLERANCE * s[0])) if s.size and s[0] > 0 else 0
    # Y = Ys D with D = diag(col): the row space of Y is D (row space of Ys), orthonormalised
    V = Vt[:rank].T * np.where(live, col, 0.0)[:, None]
    basis = np.linalg.qr(V)[0] if rank else np.zeros((Y.shape[1], 0))
    sv = np.linalg.svd(Y, compute_uv=False)
    return BaseParameters(rank=rank, basis=basis, singular_values=s,
                          scale=float(sv[0] / np.sqrt(samples)) if sv.size else 0.0)
