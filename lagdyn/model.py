"""The robot of the public API: its description (lagdyn.description) plus the dynamics methods.

Layers, each importing only those below it:

    transforms → description (Joint, Link: what a robot is, fixed once built)
               → arrays (the robot compiled once for the kernels) → kernels (numba)
               → states (checking q, q̇, q̈, τ) → fast, newton_euler, lagrange_euler, task_space
               → model.Robot (this facade: the methods call the algorithms)

`Robot(name=..., joints=..., links=..., g=..., base=..., source=..., kind=...)` builds one;
`robot.replace(g=...)` makes a modified copy; assigning an attribute raises.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import arrays, fast
from .description import Description, Joint, Link, from_pseudo_inertia, joint_path, pseudo_inertia
from .task_space import task_space as _task_space

__all__ = ["Joint", "Link", "Robot", "from_pseudo_inertia", "joint_path", "pseudo_inertia"]

_STATES = ("q, q̇, q̈ and τ: arrays of shape (n,) for one state or (B, n) for a batch of real, "
           "finite numbers (ints or floats); NaN, ±inf, complex numbers, booleans, None and "
           "strings raise ValueError")


@dataclass(eq=False, repr=False)
class Robot(Description):
    """A robot and its dynamic model τ = M(q) q̈ + C(q, q̇) + G(q).

    Every method takes q, q̇, q̈, τ as arrays of shape (n,) for one state or (B, n) for a batch
    of real, finite numbers (ints or floats); NaN, ±inf, complex numbers, booleans, None and
    strings raise one ValueError naming the argument."""

    @property
    def model(self) -> arrays.Compiled:
        """The robot compiled for the kernels, built once on first use (like Pinocchio's Model)."""
        return arrays.of(self)

    # -- kinematics ---------------------------------------------------------------
    def forward_kinematics(self, q):
        """^0A_i for every link i: (n, 4, 4), or (B, n, 4, 4) for q of shape (B, n)."""
        return fast.link_poses(self, q)

    # -- dynamics: τ = M(q) q̈ + C(q, q̇) + G(q) ---------------------------------------
    def mass_matrix(self, q):
        """M(q), (n, n), or (B, n, n) for q of shape (B, n)."""
        return fast.mass_matrix(self, q)

    def coriolis(self, q, qd):
        """C(q, q̇) = Σ_k Σ_m h_ikm q̇_k q̇_m, the Coriolis and centrifugal vector."""
        return fast.coriolis(self, q, qd)

    def coriolis_matrix(self, q, qd):
        """Christoffel-form matrix C_ik = Σ_m h_ikm q̇_m, so C(q,q̇) q̇ = coriolis(q, q̇)
        and Ṁ − 2 C is skew-symmetric."""
        return fast.coriolis_matrix(self, q, qd)

    def gravity(self, q):
        """G(q) = ∂U/∂q."""
        return fast.gravity(self, q)

    def inverse_dynamics(self, q, qd, qdd):
        """τ = M(q) q̈ + C(q, q̇) + G(q)."""
        return fast.inverse_dynamics(self, q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        """q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q))."""
        return fast.forward_dynamics(self, q, qd, tau)

    def task_space(self, q, qd, frame=None, rows=None):
        """Mx, Cx, Gx and J of the link `frame` (default: the last), docs/course.md §5."""
        return _task_space(self, q, qd, frame, rows)

    __repr__ = Description.__repr__
