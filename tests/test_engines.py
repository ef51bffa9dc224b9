"""The engine contract (reference.engine), the registry, and the conventions each engine handles."""
from __future__ import annotations

import os
import subprocess
import sys
import re
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
import roboticstoolbox as rtb
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context

import lagdyn
import reference
from reference.engines import REGISTRY
from reference.engines.mujoco_engine import prepare_urdf

VERSIONS = {"pinocchio": pin.__version__, "mujoco": mujoco.__version__, "drake": metadata.version("drake"),
            "rtb": metadata.version("roboticstoolbox-python")}
NATIVE = {"pinocchio": (pin.Model, pin.Data), "mujoco": (mujoco.MjModel, mujoco.MjData),
          "drake": (MultibodyPlant, Context), "rtb": (rtb.DHRobot, type(None))}


# -- the registry ------------------------------------------------------------------------------
def test_engine_names():
    assert reference.ENGINES == ("pinocchio", "mujoco", "drake", "rtb")
    assert set(reference.IMPORTS) == set(reference.ENGINES)
    assert reference.IMPORTS["drake"] == ("pydrake",) and reference.IMPORTS["rtb"] == ("roboticstoolbox",)
    with pytest.raises(ValueError, match="unknown engine 'bullet'"):
        reference.engine("bullet", lagdyn.load("pendulum"))
    with pytest.raises(ValueError, match="unknown engine 'bullet'"):
        reference.refusal("bullet", lagdyn.load("pendulum"))


def test_each_engine_states_the_kinds_it_takes(load):
    """refusal() and engines_for() follow each engine's kinds; a refusal is one line saying why,
    and engine() raises it as an EngineError naming the file."""
    dh, urdf = load("puma560"), load("panda")
    assert reference.engines_for(dh) == list(reference.ENGINES)
    assert reference.engines_for(urdf) == ["pinocchio", "mujoco", "drake"]
    assert all(reference.refusal(e, dh) is None for e in reference.ENGINES)
    why = reference.refusal("rtb", urdf)
    assert "\n" not in why and "URDF reader is not used" in why
    with pytest.raises(reference.EngineError, match=f"^rtb: {urdf.source}: rtb does not take urdf robots"):
        reference.engine("rtb", urdf)
    for spec in REGISTRY:
        assert set(spec.kinds) <= {"dh", "mdh", "urdf", "mjcf"} and spec.imports


def test_an_engine_that_reads_the_file_refuses_a_robot_without_one(tmp_path):
    """rtb reads the robot file itself (the registry's `reads_file`): a robot built in memory (the
    bench's synthetic chains) or whose file is gone is refused in one line, by refusal(),
    engines_for() and engine() alike; the same rows in a file are taken."""
    from reference.bench import chain
    assert [s.name for s in REGISTRY if s.reads_file] == ["rtb"]
    in_memory = chain(3)
    why = reference.refusal("rtb", in_memory)
    assert why is not None and "\n" not in why and "reads the robot file as written" in why and "<chain 3>" in why
    assert reference.engines_for(in_memory) == ["pinocchio", "mujoco", "drake"]
    assert all(reference.refusal(e, in_memory) is None for e in ("pinocchio", "mujoco", "drake"))
    with pytest.raises(reference.EngineError, match="^rtb: <chain 3>: rtb reads the robot file as written"):
        reference.engine("rtb", in_memory)
    file = tmp_path / "rp.yaml"
    file.write_text(Path(lagdyn.load("course_rp").source).read_text(encoding="utf-8"), encoding="utf-8")
    robot = lagdyn.load(str(file))
    assert reference.refusal("rtb", robot) is None and "rtb" in reference.engines_for(robot)
    file.unlink()
    assert "is no file" in reference.refusal("rtb", robot) and "rtb" not in reference.engines_for(robot)


def test_the_registry_imports_no_engine():
    """Reading the registry (the CLI, the grader, the report at start-up) loads no engine."""
    code = ("import sys, reference; reference.ENGINES, reference.IMPORTS; "
            "print(sorted(m for m in ('pinocchio', 'mujoco', 'pydrake', 'roboticstoolbox') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)})
    assert out.stdout.strip() == "[]"


def _contract_cases():
    return [(n, e) for n in ("course_rp", "panda") for e in reference.ENGINES
            if reference.refusal(e, lagdyn.load(n)) is None]


@pytest.mark.parametrize("name, engine_name", _contract_cases())
def test_contract(name, engine_name, load):
    robot, eng = load(name), load(name, engine_name)
    assert eng.name == engine_name and eng.robot is robot
    assert eng.version == VERSIONS[engine_name]
    assert isinstance(eng.source, str) and "\n" not in eng.source
    assert ("original URDF" in eng.source) == (robot.kind == "urdf")
    assert isinstance(eng.warnings, list) and all(isinstance(w, str) for w in eng.warnings)
    native = NATIVE[engine_name]
    assert isinstance(eng.model, native[0]) and isinstance(eng.data, native[1])
    n = robot.dof
    Q = robot.sample(4, seed=1)
    QD = np.random.default_rng(2).normal(size=(4, n))
    # batched results have the batch shape and equal the per-sample ones
    for f, args, shape in ((eng.mass_matrix, (Q,), (4, n, n)), (eng.gravity, (Q,), (4, n)),
                           (eng.coriolis, (Q, QD), (4, n)), (eng.inverse_dynamics, (Q, QD, QD), (4, n)),
                           (eng.forward_dynamics, (Q, QD, QD), (4, n))):
        out = f(*args)
        assert out.shape == shape
        np.testing.assert_array_equal(out[2], f(*(a[2] for a in args)))
    M = eng.mass_matrix(Q[0])
    np.testing.assert_array_equal(M, M.T)


def test_joints_are_matched_by_name(load):
    """baxter is a tree whose engine order differs from the file's; match through the names."""
    robot = load("baxter")
    pe, me, de = load("baxter", "pinocchio"), load("baxter", "mujoco"), load("baxter", "drake")
    v = np.arange(1.0, robot.dof + 1)
    for eng in (pe, me, de):
        np.testing.assert_array_equal(eng.from_engine_v(eng.to_engine_v(v)), v)
    for i, name in enumerate(robot.joint_names):
        jid = pe.model.getJointId(name)
        assert pe.to_engine_v(v)[pe.model.joints[jid].idx_v] == v[i]
        assert me.to_engine_v(v)[me.model.jnt_dofadr[me.model.joint(name).id]] == v[i]
        assert de.to_engine_v(v)[de.model.GetJointByName(name).velocity_start()] == v[i]


def test_pinocchio_continuous_joint_is_cos_sin(load):
    """kinova's continuous joints have nq = 2 in Pinocchio: q = (cos θ, sin θ)."""
    robot, eng = load("kinova"), load("kinova", "pinocchio")
    assert eng.model.nq == robot.dof + 3 and eng.model.nv == robot.dof
    q = np.linspace(-3.0, 3.0, robot.dof)
    qe = eng.to_engine_q(q)
    jid = eng.model.getJointId("j2s6s200_joint_1")
    iq = eng.model.joints[jid].idx_q
    assert eng.model.joints[jid].nq == 2
    np.testing.assert_allclose(qe[iq:iq + 2], [np.cos(q[0]), np.sin(q[0])], rtol=0, atol=0)


def test_pinocchio_mass_matrix_is_full(load):
    """crba fills the upper triangle only; the engine returns the whole symmetric M."""
    robot, eng = load("ur5"), load("ur5", "pinocchio")
    q = robot.sample(1, seed=4)[0]
    raw = pin.crba(eng.model, eng.data, eng.to_engine_q(q)).copy()
    M = eng.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    np.testing.assert_array_equal(np.triu(M), np.triu(raw))


def test_mujoco_drops_armature_damping_and_friction(load):
    """xarm7's URDF has damping 10 and friction 1: zeroed, said in warnings, absent from τ."""
    robot, eng = load("xarm7"), load("xarm7", "mujoco")
    m = eng.model
    assert not np.any(m.dof_damping) and not np.any(m.dof_armature) and not np.any(m.dof_frictionloss)
    assert any("damping set to zero" in w for w in eng.warnings)
    q, qd = robot.sample(1, seed=2)[0], np.full(robot.dof, 2.0)
    tau = eng.inverse_dynamics(q, qd, np.zeros(robot.dof))
    np.testing.assert_allclose(tau, robot.coriolis(q, qd) + robot.gravity(q), rtol=1e-12, atol=1e-12)


def test_mujoco_compiler_options_and_untouched_dynamics():
    """The URDF MuJoCo compiles keeps every dynamic element of the original, byte for byte."""
    from lagdyn.catalog import standard_arms
    path = standard_arms()["panda"]
    text, notes = prepare_urdf(path)
    new, old = ET.fromstring(text), ET.parse(path).getroot()
    comp = new.find("mujoco/compiler")
    assert {k: comp.get(k) for k in ("fusestatic", "balanceinertia", "inertiafromgeom", "discardvisual")} \
        == {"fusestatic": "false", "balanceinertia": "false", "inertiafromgeom": "false", "discardvisual": "true"}
    dyn = lambda root: [ET.tostring(e) for e in root.iter() if e.tag in ("inertial", "joint")]
    assert dyn(new) == dyn(old)
    assert any("removed" in n for n in notes)            # panda's .dae meshes MuJoCo cannot read


def test_mujoco_fusestatic_off_keeps_every_link(load):
    eng = load("panda", "mujoco")
    from lagdyn.catalog import standard_arms
    links = [l.get("name") for l in ET.parse(standard_arms()["panda"]).getroot().findall("link")]
    bodies = {eng.model.body(i).name for i in range(eng.model.nbody)}
    assert set(links) <= bodies


@pytest.mark.parametrize("engine_name", reference.ENGINES)
def test_gravity_comes_from_the_robot(engine_name):
    """pendulum.yaml: g along −y of frame 0, the closed form of docs/course.md §1 (rtb reads the
    same gravity from the file itself)."""
    robot = lagdyn.load("pendulum")                     # g along −y of frame 0
    eng = reference.engine(engine_name, robot)
    theta = 0.4
    M, L = robot.parameters["M"], robot.parameters["L"]
    assert eng.gravity(np.array([theta]))[0] == pytest.approx(M * 9.81 * L * np.cos(theta), rel=1e-14)


def test_pinocchio_coriolis_matrix_and_mujoco_and_drake_have_none(load):
    robot = load("panda")
    q, qd = robot.sample(1, seed=7)[0], np.linspace(-1, 1, robot.dof)
    C = load("panda", "pinocchio").coriolis_matrix(q, qd)
    np.testing.assert_allclose(C @ qd, robot.coriolis(q, qd), rtol=0, atol=1e-13)
    for name in ("mujoco", "drake"):
        with pytest.raises(NotImplementedError):
            load("panda", name).coriolis_matrix(q, qd)


def _bad_inertia_urdf(tmp_path) -> Path:
    p = tmp_path / "bad.urdf"
    p.write_text("""<robot name="bad"><link name="base"/>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="arm"><inertial><mass value="1"/>
        <inertia ixx="0.1" iyy="0.1" izz="0.5" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>""")
    return p


def test_engine_error_is_one_line(tmp_path):
    robot = lagdyn.load(_bad_inertia_urdf(tmp_path))
    with pytest.raises(reference.EngineError) as info:
        reference.engine("mujoco", robot)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"mujoco: {tmp_path / 'bad.urdf'}: ")
    assert "A + B >= C" in msg
    # the same robot in Pinocchio loads: a parser difference, recorded by the error, not hidden
    reference.engine("pinocchio", robot)
    # Drake would put an isotropic inertia in its place: refused, naming the link
    with pytest.raises(reference.EngineError, match="replaced the inertia of link 'arm'"):
        reference.engine("drake", robot)
    missing = lagdyn.Robot(name=robot.name, joints=robot.joints, links=robot.links, g=robot.g,
                           base=robot.base, source=str(tmp_path / "gone.urdf"), kind=robot.kind)
    for name in ("pinocchio", "mujoco", "drake", "rtb"):
        with pytest.raises(reference.EngineError, match=f"^{name}: .*gone.urdf: "):
            reference.engine(name, missing)


def test_mujoco_warnings_are_captured(load, tmp_path, monkeypatch):
    """MuJoCo's compiler warnings go to eng.warnings, not to stdout or MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    eng = reference.engine("mujoco", lagdyn.load("double_pendulum"))
    assert any("equal lower and upper limits" in w for w in eng.warnings)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# -- Drake --------------------------------------------------------------------------------------
def test_drake_welds_the_root_unless_the_urdf_joins_world(load):
    """panda's URDF has no `world` link (Drake would float it: 7 more positions), ur5's has."""
    for name in ("panda", "ur5"):
        eng, robot = load(name, "drake"), load(name)
        assert eng.model.num_positions() == eng.model.num_velocities() == robot.dof
    text = Path(load("ur5").source).read_text()
    assert '<link name="world"' in text and '<link name="world"' not in Path(load("panda").source).read_text()


def test_drake_sign_conventions(load):
    """CalcGravityGeneralizedForces = −G; CalcBiasTerm = C; CalcInverseDynamics with empty forces
    leaves gravity out (checked on pendulum.yaml's closed form, docs/course.md §1)."""
    from pydrake.multibody.tree import MultibodyForces
    robot, eng = load("pendulum"), load("pendulum", "drake")
    M, L, g = robot.parameters["M"], robot.parameters["L"], 9.81
    theta, w, a = 0.4, 1.3, -0.7
    plant, ctx = eng.model, eng.context
    plant.SetPositions(ctx, [theta])
    plant.SetVelocities(ctx, [w])
    assert plant.CalcGravityGeneralizedForces(ctx)[0] == pytest.approx(-M * g * L * np.cos(theta), rel=1e-14)
    assert plant.CalcBiasTerm(ctx)[0] == pytest.approx(0.0, abs=1e-15)          # one link: C = 0
    empty = MultibodyForces(plant)
    assert plant.CalcInverseDynamics(ctx, [a], empty)[0] == pytest.approx(M * L ** 2 * a, rel=1e-14)
    tau = eng.inverse_dynamics(np.array([theta]), np.array([w]), np.array([a]))[0]
    assert tau == pytest.approx(M * L ** 2 * a + M * g * L * np.cos(theta), rel=1e-14)


def test_drake_drops_damping_and_mimic_couplers(load):
    """xarm7's URDF has damping 10, panda's a mimic finger: τ and q̈ are rigid-body dynamics."""
    robot, eng = load("xarm7"), load("xarm7", "drake")
    assert any("damping set to zero" in w for w in eng.warnings)
    q, qd = robot.sample(1, seed=2)[0], np.full(robot.dof, 2.0)
    tau = eng.inverse_dynamics(q, qd, np.zeros(robot.dof))
    np.testing.assert_allclose(tau, robot.coriolis(q, qd) + robot.gravity(q), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(eng.forward_dynamics(q, qd, tau), np.zeros(robot.dof), atol=1e-10)
    panda = load("panda", "drake")
    assert panda.model.num_constraints() == 0 and any("coupler" in w for w in panda.warnings)
    q = load("panda").sample(1, seed=1)[0]
    assert np.all(np.isfinite(panda.forward_dynamics(q, 0 * q, 0 * q)))


def test_drake_removes_only_what_it_refuses(load):
    """talos_arm: a <mimic> on fixed joints and a <transmission> of an absent joint are removed
    (Drake refuses the file over them); every <inertial>, <origin> and <axis> is untouched."""
    from reference.engines.drake_engine import prepare_urdf as drake_prepare
    path = Path(load("talos_arm").source)
    text, notes = drake_prepare(path.read_bytes())
    assert any("<mimic>" in n for n in notes) and any("arm_left_1_trans" in n for n in notes)
    new, old = ET.fromstring(text), ET.parse(path).getroot()
    dyn = lambda root: [ET.tostring(e) for e in root.iter() if e.tag in ("inertial", "origin", "axis", "link")]
    assert dyn(new) == dyn(old)
    assert drake_prepare(Path(load("ur5").source).read_bytes()) == (None, [])
    assert "Parser.AddModels" in load("ur5", "drake").source


def test_drake_warnings_are_captured(load, capfd):
    eng = reference.engine("drake", load("panda"))
    assert any("safety_controller" in w for w in eng.warnings)
    assert "safety_controller" not in capfd.readouterr().err


# -- Robotics Toolbox (DH-native) -------------------------------------------------------------------
def test_rtb_conventions_on_closed_forms(load):
    """gravload = +G, rne = τ with gravity, inertia = M; zero motor inertia, gear and friction;
    its accel() fails on one joint, the engine's forward dynamics does not."""
    robot, eng = load("pendulum"), load("pendulum", "rtb")
    M, L, g = robot.parameters["M"], robot.parameters["L"], 9.81
    q, qd, qdd = np.array([0.4]), np.array([1.3]), np.array([-0.7])
    assert eng.model.gravload(q)[0] == pytest.approx(M * g * L * np.cos(0.4), rel=1e-14)
    assert eng.model.rne(q, qd, qdd)[0] == pytest.approx(M * L ** 2 * -0.7 + M * g * L * np.cos(0.4), rel=1e-14)
    assert eng.model.inertia(q)[0, 0] == pytest.approx(M * L ** 2, rel=1e-14)
    assert all(l.Jm == 0 and l.G == 0 and l.B == 0 and not np.any(l.Tc) for l in eng.model.links)
    with pytest.raises(np.linalg.LinAlgError):
        eng.model.accel(q, qd, np.array([1.0]))
    tau = eng.inverse_dynamics(q, qd, qdd)
    assert eng.forward_dynamics(q, qd, tau)[0] == pytest.approx(-0.7, rel=1e-13)


def test_rtb_coriolis_matrix_is_the_christoffel_form(load):
    """RTB's coriolis() is a matrix (not the vector), equal to Pinocchio's Christoffel form."""
    robot = load("puma560")
    q, qd = robot.sample(1, seed=3)[0], np.linspace(-2, 2, robot.dof)
    C = load("puma560", "rtb").coriolis_matrix(q, qd)
    assert C.shape == (6, 6)
    np.testing.assert_allclose(C, load("puma560", "pinocchio").coriolis_matrix(q, qd), rtol=0, atol=1e-13)


RICH = """name: rich
convention: {convention}
angles: deg
gravity: [1.0, -2.0, -9.0]
base: {{xyz: [0.1, -0.2, 0.3], rpy: [10, -20, 30]}}
parameters: {{L: 0.35, m: 1.2, h: L/2}}
joints:
  - {{name: a, type: revolute, theta: 15, d: 0.2, a: 0.05, alpha: 90, limits: [-90, 90],
     link: {{mass: 2*m, com: [0.01, -h, 0.02], inertia: {{ixx: 0.03, iyy: 0.02, izz: 0.025, ixy: 0.001, ixz: -0.002, iyz: 0.003}}}}}}
  - {{name: b, type: prismatic, theta: -30, d: 0.1, a: L, alpha: -45, limits: [0, 0.3],
     link: {{mass: m, com: [-0.1, 0, 0.05], inertia: [[0.01, 0, 0.001], [0, 0.012, 0], [0.001, 0, 0.005]]}}}}
  - {{name: c, type: revolute, theta: 0, d: 0, a: 0.2, alpha: 0,
     link: {{pseudo_inertia: [[0.02, 0.001, 0, 0.05], [0.001, 0.01, 0, 0.01], [0, 0, 0.005, 0], [0.05, 0.01, 0, 0.8]]}}}}
"""


@pytest.mark.parametrize("convention", ["dh", "mdh"])
def test_rtb_reads_every_field_of_a_robot_file(convention, tmp_path):
    """Base, tilted gravity, degrees, expressions, θ and d offsets, products of inertia, a 3x3
    inertia and a pseudo-inertia: rtb, reading the file itself, agrees with Pinocchio fed by
    lagdyn's export, quantity by quantity."""
    from reference import conformance as cf
    path = tmp_path / f"rich_{convention}.yaml"
    path.write_text(RICH.format(convention=convention), encoding="utf-8")
    robot = lagdyn.load(path)
    rt, pe = reference.engine("rtb", robot), reference.engine("pinocchio", robot)
    assert f"{convention.upper()} rows" in rt.source
    Q, QD, QDD = cf.sample_states(robot, 8, seed=4)
    for i in range(8):
        ours = cf.engine_values(pe, Q[i], QD[i], QDD[i])
        ours["qdd"] = pe.forward_dynamics(Q[i], QD[i], ours["tau"])
        bad = [f for f in cf.compare(robot, rt, Q[i], QD[i], QDD[i], "api", ours) if not f.ok]
        assert not bad, [cf.pair_message(f, ("pinocchio", "rtb")) for f in bad]
    T = rt.frame_pose(Q[3], "c")
    np.testing.assert_allclose(T, robot.forward_kinematics(Q[3])[2], atol=1e-14)


def test_rtb_needs_the_robot_file(load):
    robot = load("course_rp")
    memory = lagdyn.Robot(name=robot.name, joints=robot.joints, links=robot.links, g=robot.g,
                          base=robot.base, source="", kind=robot.kind)
    with pytest.raises(reference.EngineError, match="reads the robot file as written"):
        reference.engine("rtb", memory)


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_drake_frame_poses_are_lagdyn_frames(name, load):
    robot, eng = load(name), load(name, "drake")
    q = robot.sample(1, seed=6)[0]
    A0 = robot.forward_kinematics(q)
    for i, link in enumerate(robot.links):
        np.testing.assert_allclose(eng.frame_pose(q, link.name), A0[i], atol=1e-12)
    with pytest.raises(KeyError):
        eng.frame_pose(q, "no_such_link")


# any robot file, read twice: by lagdyn's loader and by rtb's own reading of the rows
def _robot_files():
    from hypothesis import strategies as st
    from strategies import rotations
    real = lambda lo, hi: st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    moments = st.tuples(*[real(1e-4, 0.05)] * 3).map(                     # M positive definite, and
        lambda t: np.array([t[1] + t[2], t[0] + t[2], t[0] + t[1]]))       # the triangle inequality holds
    link = st.tuples(real(0.1, 5.0), st.tuples(*[real(-0.3, 0.3)] * 3), moments, rotations())
    row = st.tuples(st.sampled_from(["revolute", "prismatic"]), real(-180, 180), real(-0.5, 0.5),
                    real(-0.5, 0.5), real(-180, 180), link)
    return st.tuples(st.sampled_from(["dh", "mdh"]), st.sampled_from(["deg", "rad"]),
                     st.lists(row, min_size=1, max_size=4), st.tuples(*[real(-10, 10)] * 3),
                     st.tuples(*[real(-1, 1)] * 3), st.tuples(*[real(-180, 180)] * 3))


def _yaml(convention, angles, rows, g, xyz, rpy) -> str:
    unit = 1.0 if angles == "deg" else np.pi / 180          # the strategy draws degrees
    num = lambda x: repr(float(x))
    out = [f"name: drawn", f"convention: {convention}", f"angles: {angles}",
           f"gravity: [{', '.join(map(num, g))}]",
           f"base: {{xyz: [{', '.join(map(num, xyz))}], rpy: [{', '.join(num(x * unit) for x in rpy)}]}}", "joints:"]
    for i, (kind, theta, d, a, alpha, (m, c, p, R)) in enumerate(rows):
        I = R @ np.diag(p) @ R.T
        out += [f"  - name: j{i}", f"    type: {kind}", f"    theta: {num(theta * unit)}", f"    d: {num(d)}",
                f"    a: {num(a)}", f"    alpha: {num(alpha * unit)}",
                "    limits: [-1.0, 1.0]" if kind == "revolute" else "    limits: [0.0, 0.5]",
                f"    link: {{mass: {num(m)}, com: [{', '.join(map(num, c))}], "
                f"inertia: [{', '.join('[' + ', '.join(map(num, r)) + ']' for r in I)}]}}"]
    return "\n".join(out) + "\n"


def test_rtb_reads_any_robot_file_as_lagdyn_does(tmp_path_factory):
    """Drawn robot files (dh/mdh, deg/rad, θ and d offsets, base, gravity, full inertia tensors):
    lagdyn's model and rtb's, built from the rows independently, agree quantity by quantity."""
    from hypothesis import given, settings
    from reference import conformance as cf
    from strategies import examples
    folder = tmp_path_factory.mktemp("drawn")

    @settings(max_examples=examples(0.2))
    @given(_robot_files())
    def check(drawn):
        path = folder / "drawn.yaml"
        path.write_text(_yaml(*drawn), encoding="utf-8")
        robot = lagdyn.load(path)
        eng = reference.engine("rtb", robot)
        Q, QD, QDD = cf.sample_states(robot, 3, seed=2)
        for i in range(3):
            bad = [f.message() for f in cf.compare(robot, eng, Q[i], QD[i], QDD[i]) if f.error > DRAWN_BAR]
            assert not bad, "\n".join(bad) + "\n" + path.read_text()
    check()


# Drawn robots put centres of mass near joint axes, where an entry of M is a small difference of
# m r² terms (measured: M₁₁ = 5.3e-4 kg·m² from terms of 7.7e-2, relative rounding 1.1e-12 of
# |M|). The acceptance bar, 1e-10, is above that rounding and far below any misreading (≥ 1e-3).
DRAWN_BAR = 1e-10


@pytest.mark.parametrize("convention", ["dh", "mdh"])
def test_rtb_compiled_rne_is_wrong_for_a_prismatic_first_joint(convention, tmp_path):
    """RTB 1.5's compiled RNE mis-handles a prismatic first joint (the drawn files above found
    it); the engine uses rne_python there and agrees with the closed form. Should RTB fix it,
    this test fails, and the workaround in rtb_engine.py can go."""
    path = tmp_path / "slide.yaml"
    path.write_text(f"""name: slide
convention: {convention}
gravity: [0.3, 1.0, -9.4]
joints:
  - {{name: s, type: prismatic, theta: 0.3, a: 0.2, alpha: 0.5, d: 0.1, limits: [0, 1],
     link: {{mass: 2.0, com: [0.1, 0.2, 0.1], inertia: {{ixx: 0.01, iyy: 0.01, izz: 0.01}}}}}}
  - {{name: r, type: revolute, d: 0.1, a: 0.2, alpha: 0.5, theta: 0.2,
     link: {{mass: 1.0, com: [0.1, 0, 0.1], inertia: {{ixx: 0.01, iyy: 0.01, izz: 0.01}}}}}}
""", encoding="utf-8")
    robot = lagdyn.load(path)
    eng = reference.engine("rtb", robot)
    assert not eng.compiled and any("rne_python" in w for w in eng.warnings)
    q, z = np.array([0.2, 0.3]), np.zeros(2)
    M = np.array([eng.model.rne(q, z, e, gravity=[0, 0, 0]) for e in np.eye(2)]).T
    G = eng.model.rne(q, z, z)
    right = eng.mass_matrix(q), eng.gravity(q)
    assert np.abs(M - right[0]).max() > 1e-3 or np.abs(G - right[1]).max() > 1e-3     # compiled: wrong
    assert eng.mass_matrix(q)[0, 0] == pytest.approx(3.0, rel=1e-14)           # both masses slide
    axis = [0, 0, 1] if convention == "dh" else [0, -np.sin(0.5), np.cos(0.5)]   # joint 1's, frame 0
    assert eng.gravity(q)[0] == pytest.approx(-3.0 * np.dot([0.3, 1.0, -9.4], axis), rel=1e-14)
    np.testing.assert_allclose(eng.mass_matrix(q), robot.mass_matrix(q), rtol=0, atol=1e-14)
    with pytest.raises(NotImplementedError):
        eng.coriolis_matrix(q, q)


def test_drake_takes_a_urdf_whose_robot_has_no_name(tmp_path):
    """Drake names its model instance after <robot name>, and an empty one ends the process
    (an assertion, no exception): the engine names it in memory and says so. Found by the fuzz
    suite (tests/test_fuzz.py)."""
    from lagdyn.catalog import standard_arms
    src = standard_arms()["double_pendulum"].read_text()
    path = tmp_path / "noname.urdf"
    path.write_text(re.sub(r'(<robot\b[^>]*?)\bname="[^"]*"', r'\1name=""', src, count=1))
    robot = lagdyn.load(path)
    eng = reference.engine("drake", robot)
    assert any("has no name" in w for w in eng.warnings)
    q = robot.sample(3, seed=0)
    np.testing.assert_allclose(eng.mass_matrix(q), robot.mass_matrix(q), rtol=1e-12, atol=1e-14)
