"""The engine contract (reference.engine) and the conventions each engine handles."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import lagdyn
import reference
from reference.engines.mujoco_engine import prepare_urdf


def test_engine_names():
    assert reference.ENGINES == ("pinocchio", "mujoco")
    with pytest.raises(ValueError, match="unknown engine 'drake'"):
        reference.engine("drake", lagdyn.load("pendulum"))


@pytest.mark.parametrize("engine_name", reference.ENGINES)
@pytest.mark.parametrize("name", ["course_rp", "panda"])
def test_contract(name, engine_name, load):
    robot, eng = load(name), load(name, engine_name)
    assert eng.name == engine_name and eng.robot is robot
    assert eng.version == {"pinocchio": pin.__version__, "mujoco": mujoco.__version__}[engine_name]
    assert isinstance(eng.source, str) and "\n" not in eng.source
    assert ("original URDF" in eng.source) == (robot.kind == "urdf")
    assert isinstance(eng.warnings, list) and all(isinstance(w, str) for w in eng.warnings)
    native = {"pinocchio": (pin.Model, pin.Data), "mujoco": (mujoco.MjModel, mujoco.MjData)}[engine_name]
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
    pe, me = load("baxter", "pinocchio"), load("baxter", "mujoco")
    v = np.arange(1.0, robot.dof + 1)
    for eng in (pe, me):
        np.testing.assert_array_equal(eng.from_engine_v(eng.to_engine_v(v)), v)
    for i, name in enumerate(robot.joint_names):
        jid = pe.model.getJointId(name)
        assert pe.to_engine_v(v)[pe.model.joints[jid].idx_v] == v[i]
        assert me.to_engine_v(v)[me.model.jnt_dofadr[me.model.joint(name).id]] == v[i]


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
    robot = lagdyn.load("pendulum")                     # g along −y of frame 0
    eng = reference.engine(engine_name, robot)
    theta = 0.4
    M, L = robot.parameters["M"], robot.parameters["L"]
    assert eng.gravity(np.array([theta]))[0] == pytest.approx(M * 9.81 * L * np.cos(theta), rel=1e-14)


def test_pinocchio_coriolis_matrix_and_mujoco_has_none(load):
    robot = load("panda")
    q, qd = robot.sample(1, seed=7)[0], np.linspace(-1, 1, robot.dof)
    C = load("panda", "pinocchio").coriolis_matrix(q, qd)
    np.testing.assert_allclose(C @ qd, robot.coriolis(q, qd), rtol=0, atol=1e-13)
    with pytest.raises(NotImplementedError):
        load("panda", "mujoco").coriolis_matrix(q, qd)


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
    missing = robot.replace(source=str(tmp_path / "gone.urdf"))
    for name in reference.ENGINES:
        with pytest.raises(reference.EngineError, match=f"^{name}: .*gone.urdf: "):
            reference.engine(name, missing)


def test_mujoco_warnings_are_captured(load, tmp_path, monkeypatch):
    """MuJoCo's compiler warnings go to eng.warnings, not to stdout or MUJOCO_LOG.TXT."""
    monkeypatch.chdir(tmp_path)
    eng = reference.engine("mujoco", lagdyn.load("double_pendulum"))
    assert any("equal lower and upper limits" in w for w in eng.warnings)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
