"""Centres of mass in frame 0: ⁰r_k = ⁰A_k · ᵏr_k for every link k (the course's L5 position of
link k's centre of mass), the one place lagdyn computes them."""
from __future__ import annotations

import numpy as np


def centres_of_mass(robot, q) -> np.ndarray:
    """⁰r_k, the centre of mass of each link in frame 0: (n_links, 3) for q of shape (n,),
    (B, n_links, 3) for q of shape (B, n)."""
    A0 = robot.forward_kinematics(q)                                   # (..., n, 4, 4) = ⁰A_k
    com = np.array([link.com for link in robot.links], dtype=float).reshape(-1, 3)
    return np.einsum("...kxy,ky->...kx", A0[..., :3, :3], com) + A0[..., :3, 3]   # R_k r_k + p_k


def potential_energy(robot, q) -> np.ndarray:
    """U(q) = −Σ_k m_k gᵀ ⁰r_k: a float for q of shape (n,), (B,) for q of shape (B, n)."""
    m = np.array([link.mass for link in robot.links], dtype=float)
    return -np.einsum("k,...kx,x->...", m, centres_of_mass(robot, q), np.asarray(robot.g, float))
