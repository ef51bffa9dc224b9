"""lagdyn.xacro: a xacro arm expands to the URDF it stands for; arguments, packages and errors."""
from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import lagdyn
import reference
from lagdyn.catalog import robots_dir
from lagdyn.errors import RobotFileError
from lagdyn.xacro import expand, expand_to_file
from checks import assert_conforms
from reference import conformance as cf

HERE = Path(__file__).parent / "xacro"
PACKAGES = {"arm3_description": str(HERE)}


def _same_model(a, b):
    assert a.joint_names == b.joint_names and a.parents == b.parents
    assert [l.name for l in a.links] == [l.name for l in b.links]
    for x, y in zip(a.joints, b.joints):
        assert x.type == y.type and x.limits == y.limits
        np.testing.assert_array_equal(x.axis, y.axis)
        np.testing.assert_array_equal(x.pre, y.pre)
    for x, y in zip(a.links, b.links):
        assert x.mass == y.mass
        np.testing.assert_array_equal(x.com, y.com)
        np.testing.assert_array_equal(x.inertia, y.inertia)


def test_expansion_equals_the_urdf_written_by_hand():
    """Same parsed model, number for number, so the same M, C, G (checked too, at sampled states)."""
    robot = lagdyn.load(HERE / "arm3.urdf.xacro", packages=PACKAGES)
    urdf = lagdyn.load(HERE / "arm3.urdf")
    assert robot.kind == "urdf" and robot.source.endswith(".urdf") and Path(robot.source).is_file()
    _same_model(robot, urdf)
    for q, qd, qdd in zip(*cf.sample_states(robot, 6)):
        a, b = cf.lagdyn_values(robot, q, qd, qdd), cf.lagdyn_values(urdf, q, qd, qdd)
        for k in ("M", "C", "G", "tau"):
            np.testing.assert_array_equal(a[k], b[k])


def test_engines_read_the_expanded_urdf():
    robot = lagdyn.load(HERE / "arm3.urdf.xacro", packages=PACKAGES)
    for name in ("pinocchio", "mujoco"):
        eng = reference.engine(name, robot)
        for q, qd, qdd in zip(*cf.sample_states(robot, 4)):
            assert_conforms(robot, eng, q, qd, qdd)


def test_xacro_arguments_change_the_model():
    short = lagdyn.load(HERE / "arm3.urdf.xacro", {"upper_length": "0.5"}, PACKAGES)
    m = 2700 * np.pi * 0.03 ** 2 * 0.5
    assert short.links[0].mass == pytest.approx(m, rel=1e-15)
    assert short.joints[1].pre[2, 3] == 0.5
    assert expand_to_file(HERE / "arm3.urdf.xacro", {"upper_length": "0.5"}, PACKAGES) != \
        expand_to_file(HERE / "arm3.urdf.xacro", {}, PACKAGES)      # one cache file per argument set


@pytest.mark.skipif(robots_dir() is None, reason="example-robot-data not installed")
def test_find_resolves_example_robot_data(tmp_path):
    """example-robot-data's one xacro macro (hector's quadrotor base), called through
    $(find hector_description), gives the link of the URDF shipped beside it."""
    wrapper = tmp_path / "hector.urdf.xacro"
    wrapper.write_text('<robot name="hector" xmlns:xacro="http://www.ros.org/wiki/xacro">'
                       '<xacro:include filename="$(find hector_description)/robots/quadrotor_base.urdf.xacro"/>'
                       '<xacro:quadrotor_base_macro/></robot>')
    ours = ET.fromstring(expand(wrapper)).find("link")
    shipped = ET.parse(robots_dir() / "hector_description/robots/quadrotor_base.urdf").getroot().find("link")
    canon = lambda el: [(e.tag, sorted(e.attrib.items())) for e in el.iter()]
    assert canon(ours) == canon(shipped)


@pytest.mark.parametrize("text, needle", [
    ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:include filename="$(find nopkg)/x.xacro"/></robot>',
     "unknown package 'nopkg' (give its folder with --package nopkg=PATH"),
    ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="${undefined_name}"/></robot>', "xacro:"),
    ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="$(arg missing)"/></robot>', "xacro:"),
    ('<robot><link', "xacro:"),
])
def test_errors_are_one_line(text, needle, tmp_path):
    p = tmp_path / "bad.urdf.xacro"
    p.write_text(text)
    with pytest.raises(RobotFileError) as info:
        lagdyn.load(p)
    assert needle in str(info.value) and "\n" not in str(info.value), str(info.value)


def _cli(*argv):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    return subprocess.run([sys.executable, "-m", "lagdyn", *argv], capture_output=True, text=True, env=env)


def test_commands_take_xacro_options():
    out = _cli("show", str(HERE / "arm3.urdf.xacro"), "--package", f"arm3_description={HERE}",
               "--xacro-arg", "upper_length:=0.4")
    assert out.returncode == 0, out.stderr
    assert "arm3 (3 DoF, urdf" in out.stdout.replace("\n", " ") or "arm3" in out.stdout
    bad = _cli("export", str(HERE / "arm3.urdf.xacro"), "--xacro-arg", "upper_length=0.4")
    assert bad.returncode == 2 and "expected NAME:=VALUE" in bad.stderr and bad.stderr.count("\n") == 1
    nopkg = _cli("export", str(HERE / "arm3.urdf.xacro"))
    assert nopkg.returncode == 2 and "--package arm3_description=PATH" in nopkg.stderr
