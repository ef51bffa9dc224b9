"""Proof of independence: a mistake in lagdyn's reading of a DH row is carried by its export into
Pinocchio, MuJoCo and Drake, which then agree with the mistaken lagdyn, and is caught by the
DH-native engine, Robotics Toolbox, which reads the rows of the file itself
(reference/engines/rtb_engine.py, docs/conformance.md "Independence").

Each planted mistake is a modified copy of a robot as lagdyn loaded it (never an edit in place):
what lagdyn would hold had its reader got one thing wrong. Every engine is real; nothing is
compared with stored numbers: the mistaken lagdyn against each engine, live, on a few states.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import lagdyn
import reference
from lagdyn import transforms as tf
from reference import conformance as cf

EXPORT_FED = ("pinocchio", "mujoco", "drake")     # see the robot through lagdyn.export
DH_NATIVE = "rtb"                                 # reads the file's rows itself
STATES = 6
CAUGHT = 1e-6          # far above rounding (RTOL = 1e-12): a mistake, not noise

# A robot file with θ offsets on revolute and prismatic joints, an MDH twin is not needed:
# puma560_mdh is one. Written by the test, read by both lagdyn and rtb.
OFFSETS = """\
name: offsets
convention: dh
angles: deg
gravity: [0, 0, -9.81]
parameters: {L: 0.4}
joints:
  - {name: j1, type: revolute, theta: 0, d: 0.3, a: 0, alpha: 90,
     link: {mass: 2.0, com: [0, -0.1, 0], inertia: {ixx: 0.02, iyy: 0.01, izz: 0.02}}}
  - {name: j2, type: revolute, theta: 30, d: 0, a: L, alpha: 0,
     link: {mass: 1.5, com: [-0.2, 0, 0.01], inertia: {ixx: 0.002, iyy: 0.02, izz: 0.02, ixy: 0.001}}}
  - {name: j3, type: revolute, theta: -45, d: 0, a: 0.3, alpha: -90,
     link: {mass: 1.0, com: [-0.15, 0.02, 0], inertia: {ixx: 0.001, iyy: 0.01, izz: 0.01}}}
  - {name: j4, type: prismatic, theta: 60, d: 0.05, a: 0.02, alpha: 0, limits: [0, 0.2],
     link: {mass: 0.5, com: [0, 0, -0.05], inertia: {ixx: 0.001, iyy: 0.001, izz: 0.0002}}}
"""


def rebuilt(robot, joints=None, links=None):
    """A new Robot from `robot` with other joints or links (the robot itself is not changed)."""
    return lagdyn.Robot(name=robot.name, joints=list(joints or robot.joints), links=list(links or robot.links),
                        g=robot.g, base=robot.base, source=robot.source, kind=robot.kind)


def dh_post(theta, d, a, alpha):
    """Standard DH after the motion: Rz(θ) Tz(d) Tx(a) Rx(α)."""
    return tf.rot_z(theta) @ tf.trans(z=d) @ tf.trans(x=a) @ tf.rot_x(alpha)


# -- the planted mistakes: robot as loaded -> robot as a faulty reader would hold it -------------
def joint_moved_5cm(robot):
    """One joint's transform moved by 5 cm (along y of the frame after it)."""
    k = min(2, robot.dof - 1)
    joints = list(robot.joints)
    joints[k] = dataclasses.replace(joints[k], post=joints[k].post @ tf.trans(y=0.05))
    return rebuilt(robot, joints)


def theta_offset_dropped(robot):
    """The θ offsets of the rows ignored: Rz(θ) left out of every joint's transform."""
    joints = [dataclasses.replace(j, post=tf.rot_z(-j.dh["theta"]) @ j.post) for j in robot.joints]
    return rebuilt(robot, joints)


def mdh_read_as_dh(robot):
    """A modified-DH file read as standard DH: each row's (θ, d, a, α) taken as A = Rz Tz Tx Rx."""
    joints = [dataclasses.replace(j, pre=np.eye(4), post=dh_post(j.dh["theta"], j.dh["d"], j.dh["a"], j.dh["alpha"]))
              for j in robot.joints]
    return rebuilt(robot, joints)


def com_in_wrong_frame(robot):
    """Each centre of mass taken in the frame after the joint's motion, before the DH step."""
    links = []
    for j, link in zip(robot.joints, robot.links):
        c = tf.inv(j.post) @ np.append(link.com, 1.0)
        links.append(dataclasses.replace(link, com=c[:3]))
    return rebuilt(robot, links=links)


def degrees_as_radians(robot):
    """A file in degrees read as radians: θ and α taken as their written numbers, in radians."""
    joints = [dataclasses.replace(j, post=dh_post(math.degrees(j.dh["theta"]), j.dh["d"], j.dh["a"],
                                                  math.degrees(j.dh["alpha"]))) for j in robot.joints]
    return rebuilt(robot, joints)


# mistake -> the robot it is planted in (a standard-DH one unless the mistake needs another)
MISTAKES = {
    "joint transform moved 5 cm": (joint_moved_5cm, "puma560"),
    "θ offset dropped": (theta_offset_dropped, "offsets"),
    "modified DH read as standard DH": (mdh_read_as_dh, "puma560_mdh"),
    "centre of mass in the wrong frame": (com_in_wrong_frame, "puma560"),
    "degrees read as radians": (degrees_as_radians, "puma560"),
}


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "offsets.yaml"
    path.write_text(OFFSETS, encoding="utf-8")
    return {"offsets": lagdyn.load(path), "puma560": lagdyn.load("puma560"),
            "puma560_mdh": lagdyn.load("puma560_mdh")}


def worst(robot, eng, seed=0) -> float:
    """The worst relative error of any quantity, lagdyn's `robot` against `eng`, over STATES."""
    Q, QD, QDD = cf.sample_states(robot, STATES, seed)
    return max(f.error for i in range(STATES) for f in cf.compare(robot, eng, Q[i], QD[i], QDD[i]))


@pytest.fixture(scope="module")
def verdicts(robots):
    """mistake -> engine -> worst error of the mistaken lagdyn against that engine (fed by the
    mistaken robot: the export-fed engines see the mistake, rtb reads the file)."""
    out = {}
    for what, (plant, name) in MISTAKES.items():
        right = robots[name]
        wrong = plant(right)
        assert wrong is not right and wrong.joints is not right.joints      # a copy, not an edit
        out[what] = {e: worst(wrong, reference.engine(e, wrong)) for e in (*EXPORT_FED, DH_NATIVE)}
        out[what]["(the mistake's size)"] = _size(right, wrong)
    return out


def _size(right, wrong) -> float:
    """How much the mistake changes lagdyn's own M and G (relative): the mistake is real."""
    q = right.sample(STATES, seed=1)
    M, W = right.mass_matrix(q), wrong.mass_matrix(q)
    G, H = right.gravity(q), wrong.gravity(q)
    return max(np.abs(M - W).max() / np.abs(M).max(), np.abs(G - H).max() / np.abs(G).max())


@pytest.mark.parametrize("what", MISTAKES)
def test_the_mistake_changes_the_model(what, verdicts):
    assert verdicts[what]["(the mistake's size)"] > 1e-3


@pytest.mark.parametrize("engine_name", EXPORT_FED)
@pytest.mark.parametrize("what", MISTAKES)
def test_export_fed_engine_agrees_with_the_mistaken_lagdyn(what, engine_name, verdicts):
    """Pinocchio, MuJoCo and Drake cannot see a reading mistake: the export carries it."""
    assert verdicts[what][engine_name] <= cf.RTOL, verdicts[what]


@pytest.mark.parametrize("what", MISTAKES)
def test_dh_native_engine_flags_the_mistake(what, verdicts):
    """Robotics Toolbox, built from the rows of the file, disagrees with the mistaken lagdyn."""
    assert verdicts[what][DH_NATIVE] > CAUGHT, verdicts[what]


@pytest.mark.parametrize("name", ["offsets", "puma560", "puma560_mdh"])
def test_dh_native_engine_agrees_with_lagdyn_as_loaded(name, robots):
    """...and agrees with lagdyn as it really reads the file: the flag is the mistake's."""
    robot = robots[name]
    assert worst(robot, reference.engine(DH_NATIVE, robot)) <= cf.RTOL
    assert worst(robot, reference.engine("pinocchio", robot)) <= cf.RTOL


def test_every_export_fed_engine_reads_lagdyn_and_rtb_the_file(robots):
    """Where each engine's model comes from, as the engines say it."""
    robot = robots["puma560"]
    for name in EXPORT_FED:
        assert "exported by lagdyn.export" in reference.engine(name, robot).source
    assert "as written" in reference.engine(DH_NATIVE, robot).source
    assert all(reference.engine(name, robot).via_export for name in EXPORT_FED)
    assert not reference.engine(DH_NATIVE, robot).via_export


@pytest.mark.parametrize("what", ["joint transform moved 5 cm", "modified DH read as standard DH"])
def test_the_reports_verdict_names_lagdyn(what, robots):
    """The report, with all four engines, blames lagdyn's reading of the file: the engines fed by
    the export agree with the mistaken lagdyn, the one that reads the file disagrees, and votes
    that share lagdyn's reading do not outvote it (reference.comparison.verdict, via_export)."""
    from reference.report.run import build
    plant, name = MISTAKES[what]
    data = build(plant(robots[name]), samples=8, seed=0).data
    for k, v in data["verdicts"]["lagdyn"].items():      # every quantity the mistake changes
        if data["quantities"][k][DH_NATIVE]["pass"]:
            assert v["kind"] == "agree", (k, v)
            continue
        assert v["kind"] == "lagdyn" and v["odd"] == "lagdyn", (k, v)
        assert v["text"].startswith("lagdyn's reading of the file disagrees with rtb"), v["text"]
    assert data["verdicts"]["lagdyn"]["M"]["kind"] == data["verdicts"]["lagdyn"]["tau"]["kind"] == "lagdyn"
    right = build(robots[name], samples=8, seed=0).data          # the file as lagdyn reads it
    assert all(v["kind"] == "agree" for v in right["verdicts"]["lagdyn"].values())
