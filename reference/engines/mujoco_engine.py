"""The robot in MuJoCo.

Conventions handled here:
- A URDF robot is compiled from its original file by MuJoCo's own URDF importer. Only two things
  are done to the XML text, in memory, before: (1) a `<mujoco><compiler .../></mujoco>` element
  is added (or completed) with
      fusestatic="false"        keep every URDF link a body (static links fused by MuJoCo would
                                carry the same mass, but would lose their names)
      balanceinertia="false"    never change an inertia; an impossible one is an error, recorded
      inertiafromgeom="false"   a link without <inertial> is massless, as for lagdyn and Pinocchio
      discardvisual="true"      visual geometry plays no part in dynamics
      strippath="false"         mesh paths are made absolute (see 2)
  (2) geometry (<visual>/<collision>) whose mesh file cannot be found, or is of a kind MuJoCo
  cannot read, is removed and the count recorded in `warnings`. Geometry has no mass or inertia
  under inertiafromgeom="false". Every <inertial>, <joint>, <origin> and <axis> is left untouched.
- An MJCF robot is compiled from its original file (`MjModel.from_xml_path`, includes resolved
  by MuJoCo); a DH robot file from the MJCF written by `lagdyn.export.to_mjcf`.
- Joints are matched by name; MuJoCo's qpos/qvel order is its own body-tree order.
- Armature, damping, friction loss and joint stiffness are zeroed after compiling, and
  constraints (limits, equalities such as URDF mimic joints, contacts), springs, dampers and
  actuation are disabled, so nothing but rigid-body dynamics enters M, qfrc_bias or mj_inverse.
- Gravity is the robot's, `robot.g` (MuJoCo's world frame is the URDF root = lagdyn's frame 0).
- M from `mj_fullM(m, d, dst)` (MuJoCo ≥ 3.10 signature, which takes d); C = qfrc_bias with
  gravity disabled; G = qfrc_bias with q̇ = 0; τ from `mj_inverse`; q̈ from `mj_forward` with
  qfrc_applied = τ. MuJoCo offers no Coriolis matrix.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from .base import Engine, EngineError

COMPILER = {"fusestatic": "false", "balanceinertia": "false", "inertiafromgeom": "false",
            "discardvisual": "true", "strippath": "false"}
MESH_KINDS = {".stl", ".obj", ".msh"}
_D = mujoco.mjtDisableBit
DISABLED = (_D.mjDSBL_CONSTRAINT | _D.mjDSBL_EQUALITY | _D.mjDSBL_LIMIT | _D.mjDSBL_CONTACT
            | _D.mjDSBL_FRICTIONLOSS | _D.mjDSBL_SPRING | _D.mjDSBL_DAMPER | _D.mjDSBL_ACTUATION)


def prepare_urdf(path: Path) -> tuple[str, list[str]]:
    """The URDF text MuJoCo compiles: the compiler element added, unloadable geometry removed."""
    root = ET.fromstring(Path(path).read_bytes())
    notes = []
    mj = root.find("mujoco")
    if mj is None:
        mj = ET.SubElement(root, "mujoco")
    comp = mj.find("compiler")
    if comp is None:
        comp = ET.SubElement(mj, "compiler")
    for k, v in COMPILER.items():
        if comp.get(k) not in (None, v):
            notes.append(f"the URDF's <mujoco><compiler {k}=\"{comp.get(k)}\"> was set to \"{v}\"")
        comp.set(k, v)
    dropped = 0
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                mesh = el.find("geometry/mesh")
                if mesh is None:
                    continue
                found = resolve_mesh(mesh.get("filename", ""), Path(path).parent)
                if found is None or found.suffix.lower() not in MESH_KINDS:
                    link.remove(el)
                    dropped += 1
                else:
                    mesh.set("filename", str(found))
    if dropped:
        notes.append(f"{dropped} <visual>/<collision> elements removed: mesh file not found or "
                     "not readable by MuJoCo (no effect on dynamics: inertiafromgeom=\"false\")")
    return ET.tostring(root, encoding="unicode"), notes


def resolve_mesh(uri: str, urdf_dir: Path) -> Path | None:
    """A mesh file named by 'package://pkg/rel', 'file://abs' or a relative path, if it exists.
    A package is looked up as a directory named pkg beside the URDF's ancestors."""
    if uri.startswith("file://"):
        p = Path(uri[len("file://"):])
        return p if p.is_file() else None
    if uri.startswith("package://"):
        pkg, _, rel = uri[len("package://"):].partition("/")
        for d in (urdf_dir, *urdf_dir.parents):
            if d.name == pkg and (d / rel).is_file():
                return d / rel
            if (d / pkg / rel).is_file():
                return d / pkg / rel
        return None
    p = urdf_dir / uri
    return p if uri and p.is_file() else None


def _compile(text: str | None, warnings: list[str], path=None):
    """MjModel from XML text; MuJoCo's compiler warnings go to `warnings` (not to stdout and
    MUJOCO_LOG.TXT)."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: warnings.append("MuJoCo: " + " ".join(str(msg).split())))
    try:
        return mujoco.MjModel.from_xml_path(str(path)) if path else mujoco.MjModel.from_xml_string(text)
    finally:
        mujoco.set_mju_user_warning(previous)


class MujocoEngine(Engine):
    name = "mujoco"
    version = mujoco.__version__

    def __init__(self, robot, exported: bool = False):
        super().__init__(robot)
        file = str(robot.source or robot.name)
        try:
            if robot.kind == "urdf" and not exported:
                text, notes = prepare_urdf(Path(robot.source))
                self.warnings += notes
                self.source = "original URDF via MuJoCo's URDF importer (compiler options added in memory)"
            elif robot.kind == "mjcf" and not exported:     # the original file, by MuJoCo's compiler
                self.model = _compile(None, self.warnings, path=robot.source)
                self.source = "original MJCF via mujoco.MjModel.from_xml_path"
            else:
                from lagdyn.export import to_mjcf
                text = to_mjcf(robot)
                self.source = "MJCF exported by lagdyn.export.to_mjcf"
                self.via_export = True
            if self.model is None:
                self.model = _compile(text, self.warnings)
        except (ValueError, ET.ParseError, OSError) as e:
            raise EngineError(self.name, file, f"cannot compile the model ({e})") from None
        if robot.kind not in ("urdf", "mjcf") or exported:
            from lagdyn.export import mjcf_floors
            self.warnings += mjcf_floors(robot)
        m = self.model
        for field, what in (("dof_armature", "armature"), ("dof_damping", "damping"),
                            ("dof_frictionloss", "friction loss"), ("jnt_stiffness", "stiffness")):
            arr = getattr(m, field)
            if np.any(arr != 0):
                self.warnings.append(f"joint {what} set to zero (was up to {np.abs(arr).max():.6g})")
                arr[:] = 0
        if m.neq:
            self.warnings.append(f"{m.neq} equality constraints (e.g. URDF mimic joints) disabled")
        m.opt.disableflags |= int(DISABLED)
        m.opt.gravity[:] = np.asarray(robot.g, float)
        self.data = mujoco.MjData(m)
        # constants derived at compile time keep the old armature (dof_M0 of a "simple" body
        # enters M directly): derive them again from the zeroed model
        mujoco.mj_setConst(m, self.data)
        joints = {}
        for j in range(m.njnt):
            if int(m.jnt_type[j]) not in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise EngineError(self.name, file, f"joint {m.joint(j).name!r} is not a hinge or slide")
            joints[m.joint(j).name or f"joint{j}"] = (m.jnt_qposadr[j], 1, m.jnt_dofadr[j])  # lagdyn's name of an unnamed joint
        self._match_joints(joints, m.nv, file)
        self._M = np.zeros((m.nv, m.nv))

    def to_engine_q(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        out = np.zeros(q.shape[:-1] + (self.model.nq,))
        out[..., self._iq] = q
        return out

    def _state(self, q, qd=None, gravity=True):
        m, d = self.model, self.data
        d.qpos[:] = self.to_engine_q(q)
        d.qvel[:] = 0 if qd is None else self.to_engine_v(qd)
        d.qacc[:] = 0
        d.qfrc_applied[:] = 0
        if gravity:
            m.opt.disableflags &= ~int(_D.mjDSBL_GRAVITY)
        else:
            m.opt.disableflags |= int(_D.mjDSBL_GRAVITY)
        return m, d

    def _mass_matrix(self, q):
        m, d = self._state(q)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, self._M)
        return self._M[np.ix_(self._iv, self._iv)].copy()

    def _coriolis(self, q, qd):
        m, d = self._state(q, qd, gravity=False)
        mujoco.mj_forward(m, d)
        out = self.from_engine_v(d.qfrc_bias)
        m.opt.disableflags &= ~int(_D.mjDSBL_GRAVITY)
        return out

    def _gravity(self, q):
        m, d = self._state(q)
        mujoco.mj_forward(m, d)
        return self.from_engine_v(d.qfrc_bias)

    def _inverse_dynamics(self, q, qd, qdd):
        m, d = self._state(q, qd)
        d.qacc[:] = self.to_engine_v(qdd)
        mujoco.mj_inverse(m, d)
        return self.from_engine_v(d.qfrc_inverse)

    def _forward_dynamics(self, q, qd, tau):
        m, d = self._state(q, qd)
        d.qfrc_applied[:] = self.to_engine_v(tau)
        mujoco.mj_forward(m, d)
        out = self.from_engine_v(d.qacc)
        d.qfrc_applied[:] = 0
        return out

    def frame_pose(self, q, name: str) -> np.ndarray:
        """⁰T of the body `name` at lagdyn configuration q, 4x4."""
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise KeyError(f"{self.name}: no body named {name!r}")
        m, d = self._state(q)
        mujoco.mj_kinematics(m, d)
        T = np.eye(4)
        T[:3, :3] = d.xmat[bid].reshape(3, 3)
        T[:3, 3] = d.xpos[bid]
        return T
