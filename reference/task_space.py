"""Task-space quantities built from Pinocchio, to check `lagdyn.task_space` against.

    J        getFrameJacobian(LOCAL_WORLD_ALIGNED) of the frame Pinocchio has for lagdyn's link k
             (the URDF link of that name: from the original URDF, or from lagdyn.export.to_urdf,
             which gives link k exactly frame k)
    J̇ q̇      getFrameJacobianTimeVariation(LOCAL_WORLD_ALIGNED) · q̇, and independently the
             frame's classical acceleration with q̈ = 0 (getFrameClassicalAcceleration)
    M_x      Λ = (J M⁻¹ Jᵀ)⁻¹ with M⁻¹ from computeMinverse (ABA-based, never inverting crba's M)
    C_x      Λ (J M⁻¹ C − J̇ q̇),  C = RNEA(q, q̇, 0) without gravity
    G_x      Λ J M⁻¹ G,          G = computeGeneralizedGravity

These follow from ẍ = J q̈ + J̇ q̇ and q̈ = M⁻¹ (Jᵀ T − C − G); for a square J they are the
course's J⁻ᵀ M J⁻¹, J⁻ᵀ (C − M J⁻¹ J̇ q̇) and J⁻ᵀ G, which lagdyn evaluates literally.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from lagdyn.newton_euler import frames
from lagdyn.task_space import jacobian, resolve_frame, resolve_rows

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass
class PinocchioTaskSpace:
    A: np.ndarray          # oMf, the frame's pose
    J: np.ndarray          # (r, n), lagdyn's joint order
    Jdot_qd: np.ndarray    # J̇ q̇ from getFrameJacobianTimeVariation
    acc0: np.ndarray       # classical acceleration with q̈ = 0 (should equal J̇ q̇)
    Mx: np.ndarray
    Cx: np.ndarray
    Gx: np.ndarray


def frame_id(eng, k: int) -> int:
    name = eng.robot.links[k].name
    if not eng.model.existFrame(name):
        raise KeyError(f"pinocchio: no frame named {name!r} for lagdyn's link {k}")
    return eng.model.getFrameId(name)


def _frame_jacobian(get, m, d, fid):
    """A (6, nv) frame Jacobian (Pinocchio returns a flat (6,) array when nv = 1)."""
    return np.asarray(get(m, d, fid, LWA)).reshape(6, m.nv)


def _lagdyn_order(eng, X):
    """Rows and columns of an engine (nv, nv) matrix in lagdyn's joint order."""
    return eng.from_engine_v(eng.from_engine_v(X).T).T


def task_space(eng, q, qd, frame=None, rows=None) -> PinocchioTaskSpace:
    """Pinocchio's side of `lagdyn.task_space` at one state (q, q̇ of shape (n,))."""
    m, d = eng.model, eng.data
    k, rows = resolve_frame(eng.robot, frame), list(resolve_rows(rows))
    fid = frame_id(eng, k)
    qe, ve = eng.to_engine_q(q), eng.to_engine_v(qd)
    pin.computeJointJacobians(m, d, qe)
    pin.updateFramePlacements(m, d)
    A = np.array(d.oMf[fid].homogeneous)
    J = eng.from_engine_v(_frame_jacobian(pin.getFrameJacobian, m, d, fid))[rows]
    pin.computeJointJacobiansTimeVariation(m, d, qe, ve)
    Jdot_qd = (_frame_jacobian(pin.getFrameJacobianTimeVariation, m, d, fid) @ ve)[rows]
    pin.forwardKinematics(m, d, qe, ve, np.zeros(m.nv))
    acc0 = pin.getFrameClassicalAcceleration(m, d, fid, LWA).vector[rows]
    Minv = pin.computeMinverse(m, d, qe)
    Minv = np.asarray(Minv).reshape(m.nv, m.nv)
    Minv = _lagdyn_order(eng, np.triu(Minv) + np.triu(Minv, 1).T)
    C, G = eng.coriolis(q, qd), eng.gravity(q)
    Lam = np.linalg.inv(J @ Minv @ J.T)
    return PinocchioTaskSpace(A=A, J=J, Jdot_qd=Jdot_qd, acc0=acc0, Mx=Lam,
                              Cx=Lam @ (J @ Minv @ C - Jdot_qd), Gx=Lam @ J @ Minv @ G)


def jacobians(robot, eng, q, frame=None):
    """(lagdyn's J, Pinocchio's J), each (B, 6, n), of link `frame` (default the last) at q (B, n)."""
    q = np.atleast_2d(np.asarray(q, float))
    k = resolve_frame(robot, frame)
    mine = jacobian(robot, frames(robot, q), k)
    m, d = eng.model, eng.data
    fid = frame_id(eng, k)
    theirs = np.empty_like(mine)
    for b, qb in enumerate(q):
        pin.computeJointJacobians(m, d, eng.to_engine_q(qb))
        pin.updateFramePlacements(m, d)
        theirs[b] = eng.from_engine_v(_frame_jacobian(pin.getFrameJacobian, m, d, fid))
    return mine, theirs
