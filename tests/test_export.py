"""lagdyn.export and `lagdyn export`: the exported URDF and MJCF describe the same robot.

Forward kinematics of every link agrees in lagdyn, in Pinocchio (exported URDF) and in MuJoCo
(exported MJCF); lagdyn reads its own URDF back to the same dynamics; the conversions of
rotations are exact to rounding, including at gimbal lock.
"""
from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings

import lagdyn
import reference
from lagdyn import transforms as tf
from lagdyn.cli import COMMANDS, run as cli_run
from lagdyn.export import (MJCF_MIN_INERTIA, mjcf_floors, quat_from_matrix, rpy_from_matrix, to_mjcf,
                           to_urdf, write)
from lagdyn.urdf import load_urdf
from reference import conformance as cf
from reference.cli import ENGINE_COMMANDS
from checks import assert_conforms
from strategies import configurations, examples, rotations, states

DH = [n for n, kind in cf.suite_robots().items() if kind == "robot file"]
TREES = ["panda", "kinova"]          # URDF robots exported too: a tree, and continuous joints
FK_TOL = 1e-12                        # metres and rotation-matrix entries


def _fk_engines(robot):
    """Pinocchio on the exported URDF and MuJoCo on the exported MJCF, for URDF robots too."""
    pm = pin.buildModelFromXML(to_urdf(robot))
    mm = mujoco.MjModel.from_xml_string(to_mjcf(robot))
    return pm, pm.createData(), mm, mujoco.MjData(mm)


@pytest.mark.parametrize("name", DH + TREES)
def test_forward_kinematics_same_in_all_three(name, load):
    robot = load(name)
    pm, pd, mm, md = _fk_engines(robot)
    qmap = {pm.names[j]: (pm.joints[j].idx_q, pm.joints[j].nq) for j in range(1, pm.njoints)}

    @settings(max_examples=examples())
    @given(configurations(robot))
    def check(q):
        A0 = robot.forward_kinematics(q)
        qp = np.zeros(pm.nq)
        for i, jn in enumerate(robot.joint_names):
            iq, nq = qmap[jn]
            qp[iq:iq + nq] = q[i] if nq == 1 else (np.cos(q[i]), np.sin(q[i]))
        pin.framesForwardKinematics(pm, pd, qp)
        for i, jn in enumerate(robot.joint_names):
            md.qpos[mm.jnt_qposadr[mm.joint(jn).id]] = q[i]
        mujoco.mj_kinematics(mm, md)
        for i, link in enumerate(robot.links):
            Tp = pd.oMf[pm.getFrameId(link.name)].homogeneous
            b = mm.body(link.name).id
            Tm = np.eye(4)
            Tm[:3, :3], Tm[:3, 3] = md.xmat[b].reshape(3, 3), md.xpos[b]
            for engine, T in (("pinocchio", Tp), ("mujoco", Tm)):
                err = np.abs(T - A0[i]).max()
                assert err <= FK_TOL, (f"robot {robot.name}: ⁰A of link '{link.name}' in {engine} differs "
                                       f"by {err:.3e} at q={q.tolist()}\nlagdyn\n{A0[i]}\n{engine}\n{T}")
    check()


@pytest.mark.parametrize("name", DH + TREES)
def test_lagdyn_reads_its_urdf_back(name, load, tmp_path):
    robot = load(name)
    path = write(robot, tmp_path / f"{name}.urdf", "urdf")
    back = load_urdf(path, gravity=robot.g)
    assert back.joint_names == robot.joint_names       # (links are named after "<joint>_frame"
    #                                                      where DH places frame i after the motion)

    @settings(max_examples=examples(0.4))
    @given(states(robot))
    def check(state):
        a, b = cf.lagdyn_values(robot, *state), cf.lagdyn_values(back, *state)
        s = cf.scales(robot, a, *state)
        for k in ("M", "C", "G", "tau"):
            err = np.abs(a[k] - b[k]).max() / s[k]
            assert err <= cf.RTOL, f"robot {robot.name}: {k} of the re-read URDF differs by {err:.3e} at {state}"
    check()


@pytest.mark.parametrize("name", TREES)
def test_engines_on_exported_urdf_robot_agree(name, load):
    """An exported URDF arm in the engines gives the dynamics of the original file."""
    robot = load(name)
    engines = [reference.engine(e, robot, exported=True) for e in reference.engines_for(robot)]
    assert all("exported by lagdyn" in e.source for e in engines)

    @settings(max_examples=examples(0.4))
    @given(states(robot))
    def check(state):
        for eng in engines:
            assert_conforms(robot, eng, *state)
    check()


@settings(max_examples=examples(4))
@given(rotations())
def test_rotation_conversions_are_exact(R):
    """Exact to rounding: 3e-15 is about 13 units in the last place of an entry of size 1
    (a product of three rotations; 1e5 random rotations give at most 1.3e-15)."""
    np.testing.assert_allclose(tf.rpy_matrix(rpy_from_matrix(R)), R, rtol=0, atol=3e-15)
    w, x, y, z = quat_from_matrix(R)
    Rq = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                   [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                   [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    np.testing.assert_allclose(Rq, R, rtol=0, atol=3e-15)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2 + 1e-7, 1.3])
def test_rpy_at_and_near_gimbal_lock(pitch):
    R = (tf.rot_z(0.3) @ tf.rot_y(pitch) @ tf.rot_x(1.1))[:3, :3]
    np.testing.assert_allclose(tf.rpy_matrix(rpy_from_matrix(R)), R, rtol=0, atol=3e-15)


def test_urdf_is_exact_and_mjcf_floors_point_masses(load):
    robot = load("course_rp")                    # two point masses (docs/course.md §4)
    urdf = ET.fromstring(to_urdf(robot))
    link1 = urdf.find("link[@name='link1']/inertial")
    assert link1.find("mass").get("value") == "2.0"
    assert all(v == "0" for k, v in link1.find("inertia").attrib.items())
    floors = mjcf_floors(robot)
    assert len(floors) == 2 and all("raised by 1e-14" in f for f in floors)
    mj = ET.fromstring(to_mjcf(robot))
    full = mj.find(".//body[@name='link1']/inertial").get("fullinertia").split()
    assert [float(x) for x in full] == [MJCF_MIN_INERTIA] * 3 + [0.0] * 3
    assert not mjcf_floors(load("puma560"))      # real inertias are written unchanged


def test_base_and_gravity_are_exported(load):
    robot = load("pendulum")
    moved = lagdyn.load("pendulum").replace(base=tf.pose([0.1, 0.2, 0.3], [0.4, -0.5, 0.6]))
    urdf, mjcf = ET.fromstring(to_urdf(moved)), ET.fromstring(to_mjcf(moved))
    assert urdf.find("joint[@name='base_joint']/parent").get("link") == "world"
    assert mjcf.find("option").get("gravity") == "0 -9.81 0"
    assert ET.fromstring(to_urdf(robot)).find("joint[@name='base_joint']") is None
    eng = reference.engine("pinocchio", moved)
    q = np.array([0.7])
    np.testing.assert_allclose(eng.frame_pose(q, "bar"), moved.forward_kinematics(q)[0], rtol=0, atol=3e-15)


# -- the command ------------------------------------------------------------------------------
def _cli(argv):
    return cli_run({**COMMANDS, **ENGINE_COMMANDS}, argv)


def test_command_prints_to_stdout(capsys):
    assert _cli(["export", "course_rp", "--format", "mjcf"]) == 0
    out = capsys.readouterr().out
    assert ET.fromstring(out).tag == "mujoco"
    assert _cli(["export", "course_rp"]) == 0
    assert ET.fromstring(capsys.readouterr().out).tag == "robot"


def test_command_writes_a_file_atomically(tmp_path, capsys):
    out = tmp_path / "rp.urdf"
    assert _cli(["export", "course_rp", "--format", "urdf", "-o", str(out)]) == 0
    assert ET.parse(out).getroot().tag == "robot"
    assert sorted(os.listdir(tmp_path)) == ["rp.urdf"]           # no temporary file left
    assert capsys.readouterr().out == ""


@pytest.mark.parametrize("argv, needle", [
    (["export", "no_such_robot"], "no_such_robot: no such file"),
    (["export", "course_rp", "-o", "/nonexistent/dir/x.urdf"], "/nonexistent/dir/x.urdf: cannot write"),
])
def test_command_errors_are_one_line(argv, needle, capsys, tmp_path):
    assert _cli(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err


def test_bad_format_is_refused(capsys):
    with pytest.raises(SystemExit) as info:
        _cli(["export", "course_rp", "--format", "sdf"])
    assert info.value.code == 2
    assert "invalid choice: 'sdf'" in capsys.readouterr().err
