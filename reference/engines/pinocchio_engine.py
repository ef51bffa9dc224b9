"""The robot in Pinocchio.

Conventions handled here:
- A URDF robot is parsed from its original file by `pinocchio.buildModelFromUrdf` (Pinocchio's
  own parser, fixed base, mimic joints independent, as lagdyn loads them); a DH robot file is
  first exported by `lagdyn.export.to_urdf` and parsed with `pinocchio.buildModelFromXML`.
  An MJCF robot is parsed from its original file by `pinocchio.buildModelFromMJCF`; the joint
  armature it reads into `model.armature` is zeroed (docs/formats.md lists what it reads otherwise).
- A continuous joint is a JointModelRUB*: nq = 2 with q = (cos θ, sin θ), nv = 1.
- `crba` fills only the upper triangle of M; the lower one is mirrored here.
- Gravity is the robot's, `robot.g`, in the model's root frame (lagdyn's frame 0).
- C(q, q̇) is RNEA with q̈ = 0 on a copy of the model without gravity; G(q) is
  `computeGeneralizedGravity`; the Coriolis matrix is `computeCoriolisMatrix`.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from .base import Engine, EngineError


class PinocchioEngine(Engine):
    name = "pinocchio"
    version = pin.__version__

    def __init__(self, robot, exported: bool = False):
        super().__init__(robot)
        file = str(robot.source or robot.name)
        if robot.kind == "mjcf" and not exported:
            from .pinocchio_mjcf import gap
            if gap(robot.source):                         # a file Pinocchio would misread
                raise EngineError(self.name, file, f"not read as MuJoCo reads it: {gap(robot.source)}")
        try:
            if robot.kind == "urdf" and not exported:
                self.model = pin.buildModelFromUrdf(str(robot.source))
                self.source = "original URDF via pinocchio.buildModelFromUrdf"
            elif robot.kind == "mjcf" and not exported:
                self.model = pin.buildModelFromMJCF(str(robot.source))
                self.source = "original MJCF via pinocchio.buildModelFromMJCF"
                if np.any(self.model.armature != 0):      # read from <joint armature>: not rigid-body
                    self.warnings.append(f"joint armature set to zero (was up to {np.abs(self.model.armature).max():.6g})")
                    self.model.armature[:] = 0
            else:
                from lagdyn.export import to_urdf
                self.model = pin.buildModelFromXML(to_urdf(robot))
                self.source = "URDF exported by lagdyn.export.to_urdf via pinocchio.buildModelFromXML"
                self.via_export = True
        except (RuntimeError, ValueError) as e:
            raise EngineError(self.name, file, f"cannot build the model ({e})") from None
        self.model.gravity = pin.Motion(np.asarray(robot.g, float), np.zeros(3))
        self.model_no_gravity = self.model.copy()
        self.model_no_gravity.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        self.data_no_gravity = self.model_no_gravity.createData()
        joints = {}
        for jid in range(1, self.model.njoints):
            jm = self.model.joints[jid]
            joints[self.model.names[jid]] = (jm.idx_q, jm.nq, jm.idx_v)
            if jm.nv != 1:
                raise EngineError(self.name, file, f"joint {self.model.names[jid]!r} has {jm.nv} "
                                  "degrees of freedom (lagdyn models 1-dof joints)")
        self._match_joints(joints, self.model.nv, file)

    def to_engine_q(self, q) -> np.ndarray:
        """lagdyn q -> Pinocchio q: one entry per 1-dof joint, (cos q, sin q) for a continuous one."""
        q = np.asarray(q, float)
        out = np.zeros(q.shape[:-1] + (self.model.nq,))
        for i, (iq, nq) in enumerate(zip(self._iq, self._nq)):
            if nq == 2:
                out[..., iq], out[..., iq + 1] = np.cos(q[..., i]), np.sin(q[..., i])
            else:
                out[..., iq] = q[..., i]
        return out

    def _mass_matrix(self, q):
        M = pin.crba(self.model, self.data, self.to_engine_q(q))
        M = np.triu(M) + np.triu(M, 1).T          # crba fills the upper triangle only
        return M[np.ix_(self._iv, self._iv)]

    def _coriolis(self, q, qd):
        nv = self.model.nv
        tau = pin.rnea(self.model_no_gravity, self.data_no_gravity, self.to_engine_q(q),
                       self.to_engine_v(qd), np.zeros(nv))
        return self.from_engine_v(tau)

    def _gravity(self, q):
        return self.from_engine_v(pin.computeGeneralizedGravity(self.model, self.data, self.to_engine_q(q)))

    def _inverse_dynamics(self, q, qd, qdd):
        tau = pin.rnea(self.model, self.data, self.to_engine_q(q), self.to_engine_v(qd),
                       self.to_engine_v(qdd))
        return self.from_engine_v(tau)

    def _forward_dynamics(self, q, qd, tau):
        qdd = pin.aba(self.model, self.data, self.to_engine_q(q), self.to_engine_v(qd),
                      self.to_engine_v(tau))
        return self.from_engine_v(qdd)

    def _coriolis_matrix(self, q, qd):
        C = pin.computeCoriolisMatrix(self.model, self.data, self.to_engine_q(q), self.to_engine_v(qd))
        return np.array(C)[np.ix_(self._iv, self._iv)]

    def frame_pose(self, q, name: str) -> np.ndarray:
        """⁰T of the URDF link (Pinocchio frame) `name` at lagdyn configuration q, 4x4."""
        if not self.model.existFrame(name):
            raise KeyError(f"{self.name}: no frame named {name!r}")
        pin.framesForwardKinematics(self.model, self.data, self.to_engine_q(q))
        return np.array(self.data.oMf[self.model.getFrameId(name)].homogeneous)
