"""The robot in Drake (`pydrake.multibody`).

Conventions handled here (each where it is handled, marked "convention" below):
- The plant is `MultibodyPlant(time_step=0.0)`, a continuous-time model, built without a
  SceneGraph: no geometry is registered, so visual and collision elements (and their meshes)
  play no part. The example-robot-data package is registered in the parser's package map
  (`package://example-robot-data/...`) so that its URDFs resolve as they do in ROS.
- A URDF robot is parsed by Drake's own parser from its original file; a DH robot file is first
  exported by `lagdyn.export.to_urdf` and parsed from that text. The one thing edited, in memory,
  is what Drake refuses and what plays no part in rigid-body dynamics (`prepare_urdf`): a
  `<mimic>` on a *fixed* joint (talos_arm's gripper: a joint without a degree of freedom moves
  nothing, lagdyn ignores it) and a `<transmission>` naming a joint the file does not have
  (talos_arm's arm_left_1_trans). Each removal is said in `warnings`. Drake's parser warnings
  (unsupported tags, friction, reductions) are captured into `warnings` too.
- Drake gives a URDF's root link a floating base (6 more degrees of freedom) unless the URDF
  joins a link named `world`; lagdyn's model has a fixed base, so the root link is welded to the
  world at the identity, unless the URDF already joins `world`.
- A mimic joint becomes a coupler constraint. M, C, G and τ ignore constraints; a continuous
  plant refuses to compute time derivatives with one, and lagdyn (like Pinocchio and MuJoCo
  here) takes mimic joints as independent, so the constraints are removed before `Finalize`.
- URDF joint damping becomes Drake joint damping, a force element: it is set to zero in the
  context, and inverse dynamics is given gravity alone (below), never the force elements.
  Drake ignores URDF friction, mechanical reductions and (in continuous time) joint limits.
- Gravity is the robot's, `robot.g`, in Drake's world frame = the URDF root = lagdyn's frame 0.
- Joints are matched by name (`position_start`, `velocity_start`); a continuous joint is a
  revolute joint with nq = 1 in Drake.
- M is `CalcMassMatrix`. C is `CalcBiasTerm`, which is lagdyn's C(q, q̇) (no gravity).
  `CalcGravityGeneralizedForces` returns the generalized force *of* gravity, −G: G is its
  negative. `CalcInverseDynamics(ctx, q̈, forces)` returns M q̈ + C − τ_applied: with empty
  `MultibodyForces` it leaves gravity out, and `CalcForceElementsContribution` would add the
  URDF's joint damping, so `forces` holds the gravity term alone, giving M q̈ + C + G.
  q̈ is Drake's `EvalTimeDerivatives` with τ on the applied-generalized-force input port.
  Drake's articulated-body solver refuses a joint whose outboard bodies have no mass or
  inertia (the `human` URDF's gimbal chains) at some states: there q̈ is M⁻¹(τ − C − G) from
  Drake's own M, C and G (least squares: M may be singular there), counted in
  `refused_forward` and said once in `warnings`.
- Drake's URDF parser replaces an inertia whose principal moments break the triangle inequality
  by an isotropic one, with a warning. As for MuJoCo (balanceinertia="false"), no inertia is
  taken changed: the engine refuses such a robot, naming the link.
- Drake offers no Christoffel-form Coriolis matrix.
"""
from __future__ import annotations

import logging
import re
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from .base import Engine, EngineError

WORLD = "world"        # the link name Drake's URDF parser takes for its world body


def _version() -> str:
    try:
        return metadata.version("drake")
    except metadata.PackageNotFoundError:          # a source build of pydrake
        return "unknown"


class _Captured(logging.Handler):
    """Drake's parser warnings (sent to the Python logger 'drake'), each message once with the
    number of places it was given for (`lines()`), instead of on stderr."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.counts: dict[str, int] = {}
        self.raw: list[str] = []

    def emit(self, record):
        text = " ".join(record.getMessage().split())
        self.raw.append(text)
        what = re.sub(r"^.*?:\d+: warning: ", "", text)
        self.counts[what] = self.counts.get(what, 0) + 1

    def lines(self) -> list[str]:
        return [f"Drake: {w}" + (f" (×{n})" if n > 1 else "") for w, n in self.counts.items()]


def prepare_urdf(text: bytes) -> tuple[str | None, list[str]]:
    """The URDF text without what Drake refuses and what plays no part in rigid-body dynamics:
    a <mimic> on a fixed joint (which moves nothing) and a <transmission> naming a joint the
    file does not have; and a name for a robot that has none (Drake names its model instance
    after it and ends the whole process on an empty one, an assertion no exception reports).
    None when there is nothing to change (the original file is parsed as it is)."""
    root = ET.fromstring(text)
    notes = []
    if not (root.get("name") or "").strip():
        root.set("name", "unnamed_robot")
        notes.append("the <robot> has no name: named 'unnamed_robot' (Drake needs a model name)")
    joints = {j.get("name") for j in root.findall("joint")}
    mimics = 0
    for joint in root.findall("joint"):
        if joint.get("type") == "fixed":
            for el in joint.findall("mimic"):
                joint.remove(el)
                mimics += 1
    if mimics:
        notes.append(f"{mimics} <mimic> elements on fixed joints removed (a fixed joint moves "
                     "nothing; Drake's parser refuses them)")
    for tr in root.findall("transmission"):
        absent = [j.get("name") for j in tr.findall("joint") if j.get("name") not in joints]
        if absent:
            root.remove(tr)
            notes.append(f"<transmission> {tr.get('name')!r} removed: it names joint {absent[0]!r}, "
                         "which the file does not have (Drake's parser refuses it)")
    return (ET.tostring(root, encoding="unicode") if notes else None), notes


def _refuse_changed_inertia(warnings: list[str], text: str):
    """ValueError naming the link if Drake's parser changed an inertia it found impossible
    (it warns, and puts an isotropic inertia in its place); no inertia is taken changed."""
    for w in warnings:
        if "CouldBePhysicallyValid" in w:
            m = re.search(r":(\d+): warning", w)
            lines = text.splitlines()[:int(m.group(1))] if m else []
            links = [x for line in lines for x in re.findall(r"<link\s+name=\"([^\"]+)\"", line)]
            what = f"link '{links[-1]}'" if links else "a link"
            raise ValueError(f"its URDF parser replaced the inertia of {what} by an isotropic one: "
                             "the principal moments break the triangle inequality")


def _root_bodies(plant, model) -> list:
    """The bodies of `model` that are no joint's child (before Finalize)."""
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices(model)}
    return [plant.get_body(b) for b in plant.GetBodyIndices(model) if b not in children]


class DrakeEngine(Engine):
    name = "drake"
    version = _version()

    def __init__(self, robot, exported: bool = False):
        super().__init__(robot)
        file = str(robot.source or robot.name)
        plant = MultibodyPlant(time_step=0.0)             # convention: continuous, no SceneGraph
        parser = Parser(plant)
        from lagdyn.catalog import robots_dir
        if robots_dir() is not None:                      # convention: package://example-robot-data
            parser.package_map().Add("example-robot-data", str(robots_dir().parent))
        log = logging.getLogger("drake")
        handler, propagate = _Captured(), log.propagate
        log.addHandler(handler)
        log.propagate = False
        try:
            if robot.kind == "urdf" and not exported:
                text, notes = prepare_urdf(Path(robot.source).read_bytes())
                if text is None:
                    text = Path(robot.source).read_text(encoding="utf-8", errors="replace")
                    models = parser.AddModels(str(robot.source))
                    self.source = "original URDF via Drake's Parser.AddModels"
                else:
                    self.warnings += notes
                    models = parser.AddModelsFromString(text, "urdf")
                    self.source = ("original URDF via Drake's Parser.AddModelsFromString "
                                   "(elements Drake refuses removed in memory)")
            else:
                from lagdyn.export import to_urdf
                text = to_urdf(robot)
                models = parser.AddModelsFromString(text, "urdf")
                self.source = "URDF exported by lagdyn.export.to_urdf via Drake's Parser"
                self.via_export = True
            if len(models) != 1:
                raise ValueError(f"expected one model, got {len(models)}")
            model = models[0]
            roots = _root_bodies(plant, model)       # none when the URDF joins `world`
            if len(roots) > 1:
                raise ValueError(f"expected one root link, got {[b.name() for b in roots]}")
            if roots:                                # convention: weld unless joined to world
                plant.WeldFrames(plant.world_frame(), roots[0].body_frame())
            couplers = plant.GetConstraintIds()
            for cid in couplers:                                 # convention: mimic couplers removed
                plant.RemoveConstraint(cid)
            if couplers:
                self.warnings.append(f"{len(couplers)} coupler constraints (URDF mimic joints) removed")
            plant.Finalize()
            _refuse_changed_inertia(handler.raw, text)
        except (RuntimeError, ValueError, ET.ParseError, OSError) as e:
            raise EngineError(self.name, file, f"cannot build the model ({e})") from None
        finally:
            log.removeHandler(handler)
            log.propagate = propagate
            self.warnings += handler.lines()
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(robot.g, float))
        self.model = plant
        self.data = self.context = plant.CreateDefaultContext()
        self._forces = MultibodyForces(plant)
        self._tau_port = plant.get_applied_generalized_force_input_port()
        self._tau_port.FixValue(self.context, np.zeros(plant.num_velocities()))
        joints, damped = {}, []
        for j in plant.GetJointIndices(model):
            joint = plant.get_joint(j)
            if joint.num_velocities() == 0:
                continue
            if joint.num_velocities() != 1:
                raise EngineError(self.name, file, f"joint {joint.name()!r} has {joint.num_velocities()} "
                                  "degrees of freedom (lagdyn models 1-dof joints)")
            damping = joint.GetDampingVector(self.context)
            if np.any(damping != 0):                          # convention: damping out of every term
                damped.append(float(np.abs(damping).max()))
                joint.SetDampingVector(self.context, np.zeros(1))
            joints[joint.name()] = (joint.position_start(), joint.num_positions(), joint.velocity_start())
        if damped:
            self.warnings.append(f"joint damping set to zero on {len(damped)} joints (was up to {max(damped):.6g})")
        self._match_joints(joints, plant.num_velocities(), file)
        self.refused_forward = 0          # states where EvalTimeDerivatives refused (see below)

    def to_engine_q(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        out = np.zeros(q.shape[:-1] + (self.model.num_positions(),))
        out[..., self._iq] = q
        return out

    def _set(self, q, qd=None):
        self.model.SetPositions(self.context, self.to_engine_q(q))
        self.model.SetVelocities(self.context, np.zeros(self.robot.dof) if qd is None else self.to_engine_v(qd))

    def _mass_matrix(self, q):
        self._set(q)
        return self.model.CalcMassMatrix(self.context)[np.ix_(self._iv, self._iv)]

    def _coriolis(self, q, qd):
        self._set(q, qd)
        return self.from_engine_v(self.model.CalcBiasTerm(self.context))

    def _gravity(self, q):
        self._set(q)
        return -self.from_engine_v(self.model.CalcGravityGeneralizedForces(self.context))   # −(−G)

    def _inverse_dynamics(self, q, qd, qdd):
        self._set(q, qd)
        self._forces.SetZero()
        self._forces.mutable_generalized_forces()[:] = self.model.CalcGravityGeneralizedForces(self.context)
        tau = self.model.CalcInverseDynamics(self.context, self.to_engine_v(qdd), self._forces)
        return self.from_engine_v(tau)

    def _forward_dynamics(self, q, qd, tau):
        self._set(q, qd)
        self._tau_port.FixValue(self.context, self.to_engine_v(tau))
        try:
            xdot = self.model.EvalTimeDerivatives(self.context).CopyToVector()
        except RuntimeError as e:          # convention: an articulated inertia not positive definite
            if "not positive-definite" not in str(e):
                raise
            if not self.refused_forward:
                self.warnings.append("forward dynamics by M⁻¹(τ − C − G) from Drake's own M, C, G "
                                     "where EvalTimeDerivatives refuses the state (massless moving "
                                     "bodies: " + " ".join(str(e).split())[:120] + "…)")
            self.refused_forward += 1
            M, C, G = self._mass_matrix(q), self._coriolis(q, qd), self._gravity(q)
            return np.linalg.lstsq(M, np.asarray(tau, float) - C - G, rcond=None)[0]
        return self.from_engine_v(xdot[self.model.num_positions():])

    def frame_pose(self, q, name: str) -> np.ndarray:
        """⁰T of the URDF link (Drake body) `name` at lagdyn configuration q, 4x4."""
        if not self.model.HasBodyNamed(name):
            raise KeyError(f"{self.name}: no body named {name!r}")
        self._set(q)
        body = self.model.GetBodyByName(name)
        return np.array(self.model.EvalBodyPoseInWorld(self.context, body).GetAsMatrix4())
