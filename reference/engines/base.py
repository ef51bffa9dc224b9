"""What every reference engine offers: lagdyn's robot API, in lagdyn's joint order.

An engine keeps its own vectors (Pinocchio's q has two entries, cos and sin, for a continuous
joint; MuJoCo numbers its dofs in its own tree order). `to_engine_q`, `to_engine_v` and
`from_engine_v` translate, joints being matched by name. Each dynamics method takes q of
shape (n,) or (B, n) and returns the matching batch, like `lagdyn.Robot`.
"""
from __future__ import annotations

import numpy as np


class EngineError(RuntimeError):
    """An engine could not load a robot: one line naming the engine, the file and the cause."""

    def __init__(self, engine: str, file: str, message: str):
        self.engine, self.file, self.message = engine, file, " ".join(str(message).split())
        super().__init__(f"{engine}: {file}: {self.message}")


class Engine:
    name = ""
    version = ""

    def __init__(self, robot):
        self.robot = robot
        self.warnings: list[str] = []
        self.source = ""
        self.via_export = False           # True: the engine sees lagdyn's export, not the file
        self.model = self.data = None

    # -- joint order ---------------------------------------------------------------
    def _match_joints(self, engine_names: dict[str, tuple], nv: int, file: str):
        """engine_names: joint name -> (q index, nq, v index). Every lagdyn joint must be there
        and the engine must have no other degree of freedom."""
        missing = [n for n in self.robot.joint_names if n not in engine_names]
        if missing:
            raise EngineError(self.name, file, f"no joint named {missing[0]!r} in the engine's model "
                              f"(it has {sorted(engine_names)[:8]})")
        if nv != self.robot.dof:
            extra = sorted(set(engine_names) - set(self.robot.joint_names))
            raise EngineError(self.name, file, f"the engine's model has {nv} degrees of freedom, "
                              f"lagdyn's {self.robot.dof} (extra joints: {extra[:8]})")
        idx = [engine_names[n] for n in self.robot.joint_names]
        self._iq = np.array([i[0] for i in idx])
        self._nq = np.array([i[1] for i in idx])
        self._iv = np.array([i[2] for i in idx])

    def to_engine_v(self, v) -> np.ndarray:
        v = np.asarray(v, float)
        out = np.zeros(v.shape[:-1] + (self.robot.dof,))
        out[..., self._iv] = v
        return out

    def from_engine_v(self, v) -> np.ndarray:
        return np.asarray(v, float)[..., self._iv]

    def to_engine_q(self, q) -> np.ndarray:
        raise NotImplementedError

    # -- batching --------------------------------------------------------------------
    def _batched(self, f, *arrays):
        n = self.robot.dof
        arrs = [np.asarray(a, float) for a in arrays]
        for a in arrs:
            if a.ndim not in (1, 2) or a.shape[-1] != n:
                raise ValueError(f"{self.robot.name}: expected shape ({n},) or (B, {n}), got {a.shape}")
        single = arrs[0].ndim == 1
        B = max(a.reshape(-1, n).shape[0] for a in arrs)
        arrs = [np.broadcast_to(a.reshape(-1, n), (B, n)) for a in arrs]
        out = np.array([f(*(a[b] for a in arrs)) for b in range(B)])
        return out[0] if single else out

    # -- the robot API: subclasses provide the single-sample versions ------------------
    def mass_matrix(self, q):
        """M(q)."""
        return self._batched(self._mass_matrix, q)

    def coriolis(self, q, qd):
        """C(q, q̇): the bias force without gravity."""
        return self._batched(self._coriolis, q, qd)

    def gravity(self, q):
        """G(q)."""
        return self._batched(self._gravity, q)

    def inverse_dynamics(self, q, qd, qdd):
        """τ = M(q) q̈ + C(q, q̇) + G(q)."""
        return self._batched(self._inverse_dynamics, q, qd, qdd)

    def forward_dynamics(self, q, qd, tau):
        """q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q))."""
        return self._batched(self._forward_dynamics, q, qd, tau)

    def coriolis_matrix(self, q, qd):
        """C(q, q̇) as a matrix with C q̇ = coriolis(q, q̇) and Ṁ − 2C skew-symmetric."""
        return self._batched(self._coriolis_matrix, q, qd)

    def _coriolis_matrix(self, q, qd):
        raise NotImplementedError(f"{self.name} offers no Coriolis matrix")

    def __repr__(self) -> str:
        return f"<{self.name} {self.version} engine for {self.robot.name}: {self.source}>"
