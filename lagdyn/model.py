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

    # -- kinematics and dynamics: τ = M(q) q̈ + C(q, q̇) + G(q) ------------------------------
    # The methods are lagdyn.fast's functions themselves (robot as the first argument): one
    # Python call less on a path that costs about a microsecond.
    forward_kinematics = fast.link_poses
    mass_matrix = fast.mass_matrix
    coriolis = fast.coriolis
    coriolis_matrix = fast.coriolis_matrix
    gravity = fast.gravity
    inverse_dynamics = fast.inverse_dynamics
    forward_dynamics = fast.forward_dynamics

    def task_space(self, q, qd, frame=None, rows=None):
        """Mx, Cx, Gx and J of the link `frame` (default: the last), docs/course.md §5."""
        return _task_space(self, q, qd, frame, rows)

    __repr__ = Description.__repr__
