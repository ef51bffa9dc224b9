"""The computational Lagrange–Euler algorithm, steps L1–L10, literally as the course states it.

This is the teaching path: every intermediate is kept and named as on the slides, and the loops
read like the sums. It costs O(n⁴) per configuration; `lagdyn.fast` restates the same
mathematics for speed and the test suite checks that the two agree.

Trees: ^{j-1}A_i is the product of the A_k on the path from joint j to link i, and U_ij = 0
unless joint j is on the path from the base to link i. Frame "j-1" is the frame of the link
joint j is mounted on (its parent); ^0A_{-1} is the base placement.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import states
from .description import Description as Robot


@dataclass
class LagrangeEuler:
    A: np.ndarray      # (n, 4, 4)   ^{i-1}A_i                              (L2)
    A0: np.ndarray     # (n, 4, 4)   ^0A_i
    Q: np.ndarray      # (n, 4, 4)   Q_j, joint j's generator in frame j-1   (L3)
    U: np.ndarray      # (n, n, 4, 4)     U_ij  = ∂ ^0A_i / ∂q_j            (L3)
    U3: np.ndarray     # (n, n, n, 4, 4)  U_ijk = ∂U_ij / ∂q_k              (L4)
    J: np.ndarray      # (n, 4, 4)   pseudo-inertia of link i in frame i    (L5)
    M: np.ndarray      # (n, n)      m_ij = Σ_k Tr(U_kj J_k U_kiᵀ)          (L6)
    h: np.ndarray      # (n, n, n)   h_ikm = Σ_j Tr(U_jkm J_j U_jiᵀ)        (L7)
    C: np.ndarray      # (n,)        C_i = Σ_k Σ_m h_ikm q̇_k q̇_m           (L8)
    G: np.ndarray      # (n,)        G_i = Σ_j −m_j g U_ji ʲr_j            (L9)
    tau: np.ndarray    # (n,)        τ = M q̈ + C + G                        (L10)


def lagrange_euler(robot: Robot, q, qd, qdd=None) -> LagrangeEuler:
    """Steps L1–L10 for one configuration (q, q̇, q̈); q̈ = 0 when not given.

    q, q̇, q̈: real, finite numbers (ints or floats) of shape (n,); NaN, ±inf, complex numbers,
    booleans, None or strings raise ValueError."""
    n = robot.dof
    named = {"q": q, "qd": qd} if qdd is None else {"q": q, "qd": qd, "qdd": qdd}
    single, arrays = states.batch(robot, **named)
    if arrays[0].shape[0] != 1:
        raise ValueError(f"{robot.name}: lagrange_euler takes one state, q of shape ({n},)")
    q, qd = arrays[0][0], arrays[1][0]
    qdd = np.zeros(n) if qdd is None else arrays[2][0]
    anc = [set(robot.path(i)) for i in range(n)]          # joints that move link i

    # L1-L2: one homogeneous matrix per joint, ^{i-1}A_i(q_i)
    A = np.array([joint.A(q[i]) for i, joint in enumerate(robot.joints)])

    def A_between(j: int, i: int) -> np.ndarray:
        """^{j-1}A_i: the product of A_k for k on the path from joint j to link i."""
        path = robot.path(i)
        T = np.eye(4)
        for k in path[path.index(j):]:
            T = T @ A[k]
        return T

    def A0_before(j: int) -> np.ndarray:
        """^0A_{j-1}: base placement times the A_k of the joints before joint j."""
        T = robot.base.copy()
        for k in robot.path(j)[:-1]:
            T = T @ A[k]
        return T

    A0 = np.array([A0_before(i) @ A[i] for i in range(n)])
    Q = np.array([joint.Q for joint in robot.joints])

    # L3: U_ij = ^0A_{j-1} Q_j ^{j-1}A_i if j moves link i, else 0
    U = np.zeros((n, n, 4, 4))
    for i in range(n):
        for j in range(n):
            if j in anc[i]:
                U[i, j] = A0_before(j) @ Q[j] @ A_between(j, i)

    # L4: U_ijk = ∂U_ij/∂q_k; the joint nearer the base comes first in the product
    U3 = np.zeros((n, n, n, 4, 4))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                if j not in anc[i] or k not in anc[i]:
                    continue
                if k in anc[j]:        # k between base and j:  i >= j >= k
                    U3[i, j, k] = (A0_before(k) @ Q[k] @ _between_exclusive(robot, A, k, j)
                                   @ Q[j] @ A_between(j, i))
                else:                  # j between base and k:  i >= k >= j
                    U3[i, j, k] = (A0_before(j) @ Q[j] @ _between_exclusive(robot, A, j, k)
                                   @ Q[k] @ A_between(k, i))

    # L5: pseudo-inertias
    J = np.array([link.J for link in robot.links])

    # L6: inertia matrix
    M = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            for k in range(max(i, j), n):
                M[i, j] += np.trace(U[k, j] @ J[k] @ U[k, i].T)

    # L7: h_ikm
    h = np.zeros((n, n, n))
    for i in range(n):
        for k in range(n):
            for m in range(n):
                for j in range(max(i, k, m), n):
                    h[i, k, m] += np.trace(U3[j, k, m] @ J[j] @ U[j, i].T)

    # L8: Coriolis and centrifugal vector
    C = np.array([sum(h[i, k, m] * qd[k] * qd[m] for k in range(n) for m in range(n))
                  for i in range(n)])

    # L9: gravity vector, g as the row [g_x, g_y, g_z, 0], ʲr_j the homogeneous COM
    g = np.append(robot.g, 0.0)
    G = np.zeros(n)
    for i in range(n):
        for j in range(i, n):
            link = robot.links[j]
            r = np.append(link.com, 1.0)
            G[i] += -link.mass * g @ U[j, i] @ r

    # L10
    tau = M @ qdd + C + G
    return LagrangeEuler(A=A, A0=A0, Q=Q, U=U, U3=U3, J=J, M=M, h=h, C=C, G=G, tau=tau)


def _between_exclusive(robot: Robot, A, j: int, k: int) -> np.ndarray:
    """^{j-1}A_{k-1}: the A's from joint j up to, not including, joint k on the path to k."""
    path = robot.path(k)
    T = np.eye(4)
    for m in path[path.index(j):-1]:
        T = T @ A[m]
    return T
