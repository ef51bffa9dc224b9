"""Dynamics in task space (docs/course.md §5): T = M_x ẍ + C_x + G_x for one link frame.

x stacks the origin of link frame k and its orientation, in base frame 0, linear rows first:
ẋ = J q̇ = [v_k; ω_k] (Pinocchio's LOCAL_WORLD_ALIGNED), ẍ = J q̈ + J̇ q̇. Column j of J, for
joint j on the path from the base to link k (zero otherwise):

    revolute   [z_j × (o_k − a_j); z_j]         prismatic   [z_j; 0]

with z_j the axis of joint j and a_j a point on it (lagdyn.newton_euler.frames). J̇ q̇ is the
acceleration [v̇_k; ω̇_k] of the frame when q̈ = 0 and there is no gravity: the outward pass of
Newton–Euler.

J square and invertible (the course's form, τ = Jᵀ T):

    M_x = J⁻ᵀ M J⁻¹,   C_x = J⁻ᵀ (C − M J⁻¹ J̇ q̇),   G_x = J⁻ᵀ G

J with fewer rows than joints (a redundant robot, or `rows` picking fewer than 6 directions):
the dynamically consistent operational-space form, which equals the above when J is square,

    M_x = Λ = (J M⁻¹ Jᵀ)⁻¹,   J̄ = M⁻¹ Jᵀ Λ,   C_x = J̄ᵀ C − Λ J̇ q̇,   G_x = J̄ᵀ G

Either way a joint torque τ = Jᵀ T gives the frame the acceleration ẍ that solves T = M_x ẍ + C_x + G_x.
J must have full row rank; otherwise (a singular configuration, or more rows than joints) the
model does not exist and `TaskSpaceError` says so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fast, states
from .description import Description as Robot
from .newton_euler import frames, outward

ROW_NAMES = ("x", "y", "z", "wx", "wy", "wz")
ROW_SETS = {"all": (0, 1, 2, 3, 4, 5), "linear": (0, 1, 2), "angular": (3, 4, 5)}
SINGULAR = 1e-10          # σ_min / σ_max of J below which J counts as rank deficient


class TaskSpaceError(ValueError):
    """The task-space model does not exist at this state (one line: robot, frame, why)."""


@dataclass
class TaskSpace:
    frame: str            # the link whose frame origin x follows
    link: int             # its index
    rows: tuple           # which of (x, y, z, wx, wy, wz) x keeps
    form: str             # "J⁻ᵀ M J⁻¹" (square J) or "(J M⁻¹ Jᵀ)⁻¹" (fewer rows than joints)
    A: np.ndarray         # ⁰A_k, the frame's pose                     (4, 4)       or (B, 4, 4)
    J: np.ndarray         # ẋ = J q̇                                    (r, n)       or (B, r, n)
    Jdot_qd: np.ndarray   # J̇ q̇                                        (r,)
    Mx: np.ndarray        # (r, r)
    Cx: np.ndarray        # (r,)
    Gx: np.ndarray        # (r,)


def resolve_rows(rows) -> tuple:
    """None | 'all' | 'linear' | 'angular' | a sequence of indices 0..5 or names x y z wx wy wz."""
    if rows is None:
        return ROW_SETS["all"]
    if isinstance(rows, str):
        if rows in ROW_SETS:
            return ROW_SETS[rows]
        rows = rows.replace(",", " ").split()
    out = []
    for r in rows:
        if isinstance(r, str) and r in ROW_NAMES:
            out.append(ROW_NAMES.index(r))
        elif isinstance(r, (int, np.integer)) and 0 <= r < 6:
            out.append(int(r))
        else:
            raise TaskSpaceError(f"rows: expected 'all', 'linear', 'angular' or indices 0-5 / names "
                                 f"{', '.join(ROW_NAMES)}, got {r!r}")
    if len(set(out)) != len(out) or not out:
        raise TaskSpaceError(f"rows: expected distinct rows, got {rows!r}")
    return tuple(out)


def resolve_frame(robot: Robot, frame) -> int:
    """None -> the last link; an index; or a link or joint name."""
    if frame is None:
        return robot.dof - 1
    if isinstance(frame, (int, np.integer)):
        if not 0 <= frame < robot.dof:
            raise TaskSpaceError(f"{robot.name}: frame index {frame} out of range 0..{robot.dof - 1}")
        return int(frame)
    try:
        return robot.link_index(str(frame))
    except KeyError:
        raise TaskSpaceError(f"{robot.name}: no link or joint named '{frame}' (links: "
                             f"{', '.join(l.name for l in robot.links)})") from None


def jacobian(robot: Robot, fr, k: int) -> np.ndarray:
    """J (B, 6, n) of the origin of link frame k, base-frame axes, linear rows first."""
    B, n, _ = fr.o.shape
    J = np.zeros((B, 6, n))
    for j in robot.path(k):
        z = fr.z[:, j]
        if robot.joints[j].type == "revolute":
            J[:, :3, j] = np.cross(z, fr.o[:, k] - fr.a[:, j])
            J[:, 3:, j] = z
        else:
            J[:, :3, j] = z
    return J


def task_space(robot: Robot, q, qd, frame=None, rows=None) -> TaskSpace:
    """M_x, C_x, G_x, J and J̇ q̇ of link `frame` (default: the last link) at (q, q̇).

    q of shape (n,) or (B, n). `rows` keeps some of the six task directions (e.g. 'linear'
    for the position of the frame origin only, so that a 3-DoF arm has a square J). q, q̇: real,
    finite numbers (ints or floats); NaN, ±inf, complex numbers, booleans, None or strings raise
    ValueError."""
    single, (q, qd) = states.batch(robot, q=q, qd=qd)
    k, rows = resolve_frame(robot, frame), resolve_rows(rows)
    fr = frames(robot, q)
    mo = outward(robot, fr, qd, np.zeros_like(qd), np.zeros(3))
    keep = list(rows)
    J = jacobian(robot, fr, k)[:, keep]
    Jdqd = np.concatenate([mo.vd[:, k], mo.wd[:, k]], axis=-1)[:, keep]
    r, n = J.shape[1:]
    where = f"{robot.name}: frame '{robot.links[k].name}', rows {[ROW_NAMES[i] for i in rows]}"
    if r > n:
        raise TaskSpaceError(f"{where}: J is {r}×{n}, the robot cannot move the frame in {r} "
                             f"independent directions; choose at most {n} rows (rows=...)")
    s = np.linalg.svd(J, compute_uv=False)
    ratio = s[:, -1] / np.maximum(s[:, 0], np.finfo(float).tiny)
    if np.any(ratio < SINGULAR):
        b = int(np.argmin(ratio))
        raise TaskSpaceError(f"{where}: J is singular at q = {np.array2string(q[b], precision=4)} "
                             f"(σ_min/σ_max = {ratio[b]:.1e}); the task-space model does not exist there")
    M, C, G = fast.mcg(robot, q, qd)
    Jt = np.swapaxes(J, -1, -2)
    if r == n:
        form = "J⁻ᵀ M J⁻¹"
        Jinv = np.linalg.inv(J)
        JinvT = np.swapaxes(Jinv, -1, -2)
        Mx = JinvT @ M @ Jinv
        Cx = _mv(JinvT, C - _mv(M @ Jinv, Jdqd))
        Gx = _mv(JinvT, G)
    else:
        form = "(J M⁻¹ Jᵀ)⁻¹"
        Minv_Jt = np.linalg.solve(M, Jt)
        Mx = np.linalg.inv(J @ Minv_Jt)
        JbarT = Mx @ np.swapaxes(Minv_Jt, -1, -2)               # J̄ᵀ = Λ J M⁻¹
        Cx = _mv(JbarT, C) - _mv(Mx, Jdqd)
        Gx = _mv(JbarT, G)
    Mx = 0.5 * (Mx + np.swapaxes(Mx, -1, -2))                 # symmetric up to rounding
    return TaskSpace(frame=robot.links[k].name, link=k, rows=rows, form=form,
                     **{name: x[0] if single else x for name, x in
                        dict(A=fr.A0[:, k], J=J, Jdot_qd=Jdqd, Mx=Mx, Cx=Cx, Gx=Gx).items()})


def _mv(A, x):
    return (A @ x[..., None])[..., 0]
