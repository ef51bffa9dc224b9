"""lagdyn.mjcf: MJCF arms read by lagdyn give the dynamics MuJoCo and Pinocchio compute from the
same file, and `lagdyn export`'s MJCF reads back to the same model.

The hand-written arms (tests/mjcf/) are at full precision. Pinocchio's MJCF parser (4.x) lacks
some of what they use, so Pinocchio reads a rewritten copy (`pinocchio_variant`) whose meaning
in MuJoCo is the same; MuJoCo checks that too. What it lacks, found while writing these tests:
- <include> : a <default> in an included file fails ("unordered_map::at"); an included body
  is silently dropped (its joints are missing from the model);
- inertiagrouprange: every geom counts, whatever its group;
- <frame>: ignored, with the bodies it holds;
- eulerseq with upper-case (fixed) axes: read as lower-case (moving) ones; axisangle: its angle
  is not converted from degrees, its axis not normalised;
- a body with no <inertial> and no geom: refused ("Cannot get inertia from geom"), even under
  inertiafromgeom="false" (lagdyn's export writes a zero <inertial> there);
- several bodies directly under <worldbody>: only one tree is kept (baxter's export);
- the orientation of a welded body at the top of the tree is dropped (the variant wraps the
  tree in one more body);
- childclass="main" (the root default class by name): "unordered_map::at";
- several joints in one body become one composite joint (one name, nv > 1);
- joint armature is read into model.armature (the engine zeroes it, as MuJoCo's is zeroed).
The Pinocchio engine refuses a file with one of these (reference/engines/pinocchio_mjcf.py)
rather than judge lagdyn against a misread model.
"""
from __future__ import annotations

import dataclasses
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lagdyn
import reference
from lagdyn.errors import RobotFileError
from lagdyn.export import MJCF_MIN_INERTIA, MJCF_MIN_MASS, mjcf_inertial, to_mjcf
from lagdyn.mjcf import MAX_DEPTH, load_mjcf
from checks import assert_conforms
from reference import conformance as cf
from reference.engines.pinocchio_mjcf import gap as pinocchio_gap
from strategies import examples

HERE = Path(__file__).parent / "mjcf"
ARMS = ["geom_arm", "defaults_arm", "degrees_arm"]
EXPORTED = list(cf.suite_robots())
STATES = 12                      # sampled states per arm and engine (cf.sample_states: limits, specials)


def arm(name):
    return lagdyn.load(HERE / f"{name}.xml")


def with_source(robot, source):
    """The same robot read from another file (the constructor's keywords: robots are not mutated)."""
    return lagdyn.Robot(name=robot.name, joints=robot.joints, links=robot.links, g=robot.g, base=robot.base,
                        source=str(source), kind=robot.kind)


def worst(robot, eng, states=STATES, seed=0):
    """{quantity: worst relative error} of lagdyn vs the engine over sampled states (asserting)."""
    out = {}
    for q, qd, qdd in zip(*cf.sample_states(robot, states, seed)):
        for f in assert_conforms(robot, eng, q, qd, qdd):
            out[f.quantity] = max(out.get(f.quantity, 0.0), f.error)
    return out


# -- the rewrite Pinocchio needs ------------------------------------------------------------
def pinocchio_variant(path: Path, out: Path, split: bool = True) -> Path:
    """The MJCF at `path` rewritten without what Pinocchio's parser lacks (module docstring);
    the meaning in MuJoCo is unchanged (test_pinocchio_variant_means_the_same). `split` puts the
    second joint of a body in a nested body, which leaves the outer body massless: MuJoCo refuses
    that, so MuJoCo checks the variant without the split and lagdyn the split."""
    root = ET.parse(path).getroot()

    def inline(el):
        for i, child in enumerate(list(el)):
            if child.tag == "include":
                inc = ET.parse(path.parent / child.get("file")).getroot()
                el.remove(child)
                for k, sub in enumerate(list(inc)):
                    el.insert(i + k, sub)
                return inline(el)
            inline(child)
    inline(root)
    comp = root.find("compiler")
    degrees = comp is None or comp.get("angle", "degree") == "degree"
    seq = comp.get("eulerseq", "xyz") if comp is not None else "xyz"
    for el in root.iter():            # euler (any eulerseq) and axisangle as quat, by MuJoCo's functions
        quat = np.zeros(4)
        if el.get("euler") is not None:
            e = np.array(el.attrib.pop("euler").split(), float)
            mujoco.mju_euler2Quat(quat, np.radians(e) if degrees else e, seq)
        elif el.get("axisangle") is not None:
            a = np.array(el.attrib.pop("axisangle").split(), float)
            mujoco.mju_axisAngle2Quat(quat, a[:3] / np.linalg.norm(a[:3]), math.radians(a[3]) if degrees else a[3])
        else:
            continue
        el.set("quat", " ".join(repr(float(x)) for x in quat))
    if comp is not None:
        comp.attrib.pop("eulerseq", None)
    lo, hi = (int(x) for x in (comp.get("inertiagrouprange", "0 5") if comp is not None else "0 5").split())
    for parent in list(root.iter()):
        for child in list(parent):
            if child.tag == "geom" and not lo <= int(child.get("group", "0")) <= hi:
                parent.remove(child)
            if child.tag == "frame":
                child.tag = "body"             # a welded body placed like the frame
    for body in list(root.iter("body")):
        joints = body.findall("joint")
        if split and len(joints) > 1:          # j1 in the body, j2.. each in a nested body at its frame
            rest = [c for c in body if c.tag != "joint" or c is not joints[0]]
            for c in rest:
                body.remove(c)
            inner = ET.SubElement(body, "body", name=f"{body.get('name')}__{joints[1].get('name')}")
            inner.extend(rest)
    top = root.find("default")
    if top is not None and any(b.get("childclass") == "main" for b in root.iter("body")):
        ET.SubElement(top, "default", attrib={"class": "main_again"})     # inherits main, adds nothing
        for b in root.iter("body"):
            if b.get("childclass") == "main":
                b.set("childclass", "main_again")
    wrap_tree(root)
    ET.ElementTree(root).write(out)
    return out


def wrap_tree(root):
    """Every body under <worldbody> moved into one massless welded body at the identity
    (Pinocchio drops the pose of the top body and keeps one tree only)."""
    world = root.find("worldbody")
    wrap = ET.Element("body", name="variant_root")
    ET.SubElement(wrap, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")
    for b in world.findall("body"):
        world.remove(b)
        wrap.append(b)
    world.append(wrap)


# -- the hand-written arms against the engines -----------------------------------------------
@pytest.mark.parametrize("name", ARMS)
def test_arm_matches_mujoco(name):
    robot = arm(name)
    eng = reference.engine("mujoco", robot)
    assert eng.source.startswith("original MJCF")
    assert max(worst(robot, eng).values()) <= cf.RTOL


def test_mujocos_own_test_model_made_fixed_base(tmp_path):
    """MuJoCo's testdata/model.xml (shipped in its wheel: defaults, springs, armature, tendons,
    actuators, equality, sensors, gravcomp), with its free and ball joints made fixed/hinges, its
    mesh geom a sphere and its keyframe (sized for the free joints) removed."""
    import re
    src = Path(mujoco.__file__).parent / "testdata" / "model.xml"
    if not src.is_file():
        pytest.skip("this mujoco wheel ships no testdata/model.xml")
    text = re.sub(r"<freejoint[^>]*/>", "", src.read_text())
    text = re.sub(r"<keyframe>.*?</keyframe>", "", text, flags=re.S)
    text = text.replace('type="ball"', 'type="hinge"').replace('type="mesh" mesh="icosahedron"', 'type="sphere"')
    p = tmp_path / "model.xml"
    p.write_text(text)
    robot = lagdyn.load(p)
    assert robot.dof == 11 and any("armature=1 ignored" in w for w in robot.warnings)
    assert max(worst(robot, reference.engine("mujoco", robot), 6).values()) <= cf.RTOL


def test_armature_of_a_simple_body_is_zeroed_in_mujoco(tmp_path):
    """MuJoCo keeps a "simple" body's armature in dof_M0, which enters M: the engine derives the
    constants again after zeroing it (mj_setConst)."""
    p = tmp_path / "slider.xml"
    p.write_text('<mujoco><worldbody><body><joint type="slide" axis="0 0 1" armature="1"/>'
                 '<geom size="0.1"/></body></worldbody></mujoco>')
    robot = lagdyn.load(p)
    eng = reference.engine("mujoco", robot)
    assert eng.model.body_simple[1] != 0                # the case MuJoCo treats apart
    np.testing.assert_allclose(eng.mass_matrix(np.zeros(1)), [[4000 / 3 * math.pi * 1e-3]], rtol=1e-14)


@pytest.mark.parametrize("name", ARMS)
def test_pinocchio_variant_means_the_same(name, tmp_path):
    robot = arm(name)
    variant = pinocchio_variant(HERE / f"{name}.xml", tmp_path / f"{name}.xml", split=False)
    eng = reference.engine("mujoco", with_source(robot, str(variant)))
    assert max(worst(robot, eng, 4).values()) <= cf.RTOL
    split = load_mjcf(pinocchio_variant(HERE / f"{name}.xml", tmp_path / "split.xml"))
    assert split.joint_names == robot.joint_names
    for q, qd, qdd in zip(*cf.sample_states(robot, 4)):
        a, b = cf.lagdyn_values(robot, q, qd, qdd), cf.lagdyn_values(split, q, qd, qdd)
        s = cf.scales(robot, a, q, qd, qdd)
        assert all(np.abs(a[k] - b[k]).max() <= cf.RTOL * s[k] for k in ("M", "C", "G", "tau"))


@pytest.mark.parametrize("name", ARMS)
def test_arm_matches_pinocchio(name, tmp_path):
    robot = arm(name)
    variant = pinocchio_variant(HERE / f"{name}.xml", tmp_path / f"{name}.xml")
    eng = reference.engine("pinocchio", with_source(robot, str(variant)))
    assert eng.source.startswith("original MJCF via pinocchio")
    assert max(worst(robot, eng).values()) <= cf.RTOL


GAPS = {   # MJCF body text -> the reason the Pinocchio engine gives (reference/engines/pinocchio_mjcf.py)
    "eulerseq": ('<compiler angle="radian" eulerseq="zYx"/>', '<body name="a" euler="0.5 0.6 0.7">{j}</body>',
                 "reads fixed (upper-case) axes as moving ones"),
    "axisangle": ("", '<body name="a" axisangle="1 1 0 40">{j}</body>', "axisangle in degrees"),
    "axisangle axis": ('<compiler angle="radian"/>', '<body name="a" axisangle="2 0 0 0.7">'
                       '<joint name="j1" axis="1 0 0" pos="0 0 0.3"/><geom size="0.1"/></body>',
                       "Pinocchio does not normalise it"),
    "frame": ("", '<body name="a">{j}<frame euler="20 30 0"><body name="b">{j2}</body></frame></body>',
              "<frame>: Pinocchio ignores it"),
    "group": ('<compiler inertiagrouprange="0 2"/>', '<body name="a"><joint name="j1" axis="0 1 0"/>'
              '<geom type="box" size="0.1 0.2 0.3" pos="0.2 0 0"/><geom type="sphere" size="0.2" pos="0 0 0.3" group="3"/></body>',
              "Pinocchio counts every geom's inertia"),
    "top pose": ("", '<body name="b" euler="30 40 50"><inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>'
                 '<body name="a">{j}</body></body>', "drops its orientation"),
    "two trees": ("", '<body name="a">{j}</body><body name="b" pos="1 0 0">{j2}</body>', "keeps one tree"),
    "two joints": ("", '<body name="a"><joint name="j1" axis="0 1 0"/><joint name="j2" axis="1 0 0"/>'
                   '<inertial pos="0.1 0.2 0.3" mass="1" diaginertia="0.1 0.2 0.25"/></body>', "composite joint"),
}
JOINT = '<joint name="j1" axis="0 1 0"/><inertial pos="0.1 0.2 0.3" mass="1" diaginertia="0.1 0.2 0.25"/>'
JOINT2 = '<joint name="j2" axis="1 1 0"/><inertial pos="0.3 0.1 0" mass="2" diaginertia="0.1 0.2 0.25"/>'


@pytest.mark.parametrize("case", list(GAPS))
def test_pinocchio_engine_refuses_what_its_parser_misreads(case, tmp_path):
    """The Pinocchio engine refuses the file with the reason, and the reason is real: Pinocchio's
    own model of it disagrees with MuJoCo's (which agrees with lagdyn) or lacks joints."""
    import pinocchio as pin
    compiler, body, reason = GAPS[case]
    p = tmp_path / "gap.xml"
    p.write_text(f"<mujoco>{compiler}<worldbody>{body.format(j=JOINT, j2=JOINT2)}</worldbody></mujoco>")
    robot = lagdyn.load(p)
    with pytest.raises(reference.EngineError, match="not read as MuJoCo reads it") as info:
        reference.engine("pinocchio", robot)
    assert reason in str(info.value)
    worst(robot, reference.engine("mujoco", robot), 3)                    # lagdyn = MuJoCo
    model = pin.buildModelFromMJCF(str(p))
    names = [model.names[i] for i in range(1, model.njoints)]
    if names != robot.joint_names:
        return                                                            # joints lost or merged
    data, q = model.createData(), np.full(robot.dof, 0.3)
    model.gravity = pin.Motion(robot.g, np.zeros(3))
    diff = max(np.abs(pin.crba(model, data, q) - robot.mass_matrix(q)).max(),
               np.abs(pin.computeGeneralizedGravity(model, data, q) - robot.gravity(q)).max())
    assert diff > 1e-3


def test_arm_features_are_as_written():
    """Spot checks of what the arms exercise, each against numbers derived by hand."""
    geom = arm("geom_arm")
    assert geom.kind == "mjcf" and geom.source.endswith("geom_arm.xml")
    assert geom.joint_names == ["yaw", "shoulder", "extend", "roll"]
    assert [j.type for j in geom.joints] == ["revolute", "revolute", "prismatic", "revolute"]
    np.testing.assert_array_equal(geom.g, [0.3, -0.2, -9.80665])
    # slider: a steel cylinder r = 0.02, length 0.25 along x: m = ρ π r² L, I_xx = m r²/2
    slider = geom.links[2]
    m = 7850 * math.pi * 0.02 ** 2 * 0.25
    assert slider.mass == pytest.approx(m, rel=1e-14)
    assert slider.inertia[0, 0] == pytest.approx(m * 0.02 ** 2 / 2, rel=1e-13)
    np.testing.assert_allclose(slider.com, [0.125, 0, 0], atol=1e-16)
    deg = arm("degrees_arm")
    assert deg.limits[0] == pytest.approx(np.radians([-170, 170]), rel=1e-15)
    assert deg.limits[2].tolist() == [-0.1, 0.25]                 # slide range: metres
    dfl = arm("defaults_arm")
    assert dfl.joint_names == ["j1", "j2a", "j2b", "j3", "j4"]
    assert [j.parent for j in dfl.joints] == [-1, 0, 1, 2, 3]       # j2a, j2b: one body, in sequence
    assert dfl.limits[1].tolist() == [-1.2, 1.9]                   # class "wrist" inside "arm"
    assert dfl.joints[3].type == "prismatic"                       # class "rail"
    assert dfl.limits[4].tolist() == [-3.0, 3.0]                   # childclass="main" again
    assert any("armature=0.01 ignored" in w for w in dfl.warnings)


# -- MuJoCo's conventions, one at a time ------------------------------------------------------
def _mujoco_body(xml_body, compiler="", geom_default=""):
    text = (f'<mujoco><compiler {compiler}/><default><geom {geom_default}/></default><worldbody>'
            f'{xml_body}</worldbody></mujoco>')
    return text, mujoco.MjModel.from_xml_string(text)


def assert_is_mujocos_body(link, m, body=1):
    """lagdyn's link equals MuJoCo's compiled body `body`: mass, COM and inertia in the world."""
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    assert link.mass == pytest.approx(m.body_mass[body], rel=1e-14)
    np.testing.assert_allclose(link.com, d.xipos[body], rtol=0, atol=1e-16)
    R = d.ximat[body].reshape(3, 3)
    np.testing.assert_allclose(link.inertia, R @ np.diag(m.body_inertia[body]) @ R.T, rtol=0,
                               atol=1e-14 * np.abs(link.inertia).max())


def _lagdyn(text, tmp_path):
    p = tmp_path / "m.xml"
    p.write_text(text)
    return load_mjcf(p)


@pytest.mark.parametrize("compiler", ['angle="radian"', "", 'eulerseq="XYZ"', 'eulerseq="zyx"',
                                      'eulerseq="ZxY"', 'angle="radian" eulerseq="yzy"'])
@pytest.mark.parametrize("orientation", ['euler="0.4 -1.1 2.5"', 'axisangle="0.2 -0.5 0.7 1.3"',
                                         'quat="0.3 -0.2 0.5 0.8"', 'xyaxes="1 0.2 0.1 -0.3 1 0.4"',
                                         'zaxis="0.1 0.2 -0.9"', 'zaxis="0 0 -1"', 'zaxis="0 0 2"'])
def test_orientation_like_mujoco(compiler, orientation, tmp_path):
    text, m = _mujoco_body(f'<body pos="0.1 0.2 0.3" {orientation}><joint/>'
                           f'<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>', compiler)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    A = _lagdyn(text, tmp_path).forward_kinematics(np.zeros(1))[0]
    np.testing.assert_allclose(A[:3, :3], d.xmat[1].reshape(3, 3), rtol=0, atol=2e-15)
    np.testing.assert_allclose(A[:3, 3], d.xpos[1], rtol=0, atol=1e-16)


@pytest.mark.parametrize("geom, mass, diag", [
    # closed forms (m, principal moments about the centre), ρ = 1000 unless given
    ('type="sphere" size="0.1"', 4000 / 3 * math.pi * 1e-3, None),
    ('type="box" size="0.1 0.2 0.3"', 48.0, [48 * 0.13 / 3, 48 * 0.10 / 3, 48 * 0.05 / 3]),
    ('type="ellipsoid" size="0.1 0.2 0.3" density="500"', 500 * 4 / 3 * math.pi * 6e-3, None),
    ('type="cylinder" size="0.05 0.2"', 1000 * math.pi * 0.05 ** 2 * 0.4, None),
    ('type="capsule" size="0.05 0.2"', 1000 * math.pi * (0.05 ** 2 * 0.4 + 4 / 3 * 0.05 ** 3), None),
    ('type="capsule" fromto="0 0 0 0.3 0.1 0.2" size="0.04" mass="1.5"', 1.5, None),
    ('type="box" fromto="0 0 0 0.3 0.1 0.2" size="0.04 0.07 9"', None, None),
    ('type="ellipsoid" fromto="0.1 0 0 0.3 0.1 -0.2" size="0.04"', None, None),
    ('type="cylinder" pos="0.1 0.2 0.3" euler="0.3 0.2 0.1" size="0.03 0.1"', None, None),
])
def test_geom_inertia_like_mujoco(geom, mass, diag, tmp_path):
    """Mass and inertia from a primitive geom: the closed form where one is given, and MuJoCo's
    compiled body (mass, COM and inertia in the world frame) always."""
    text, m = _mujoco_body(f'<body><joint/><geom {geom}/><geom type="sphere" size="1" group="4"/></body>',
                           'angle="radian" inertiagrouprange="0 3"')
    link = _lagdyn(text, tmp_path).links[0]
    if mass is not None:
        assert link.mass == pytest.approx(mass, rel=1e-14)
    if diag is not None:
        np.testing.assert_allclose(np.diag(link.inertia), diag, rtol=1e-14)
    assert_is_mujocos_body(link, m)


@pytest.mark.parametrize("compiler, body", [
    # inertiafromgeom="true": the geoms, not the <inertial>
    ('angle="radian" inertiafromgeom="true"', '<body><joint/><inertial pos="0 0 0" mass="9" diaginertia="1 1 1"/>'
     '<geom type="box" size="0.1 0.2 0.3" pos="0.1 0 0"/></body>'),
    # geom defaults through class, childclass on a body and on a frame, nested classes
    ('angle="radian"', '<body childclass="heavy"><joint/><geom type="box" size="0.1 0.05 0.02"/>'
     '<frame pos="0.2 0 0" euler="0.3 0 0" childclass="light"><geom size="0.05"/><geom class="heavy" size="0.04"/></frame>'
     '<geom class="main" type="cylinder" size="0.02 0.1" pos="0 0 0.3"/></body>'),
    # a mesh geom is no matter when the body has an <inertial> (inertiafromgeom="auto")
    ('', '<body><joint/><inertial pos="0 0.1 0" mass="2" diaginertia="0.1 0.2 0.25"/><geom type="mesh" mesh="m"/></body>'),
])
def test_inertia_sources_like_mujoco(compiler, body, tmp_path):
    defaults = ('<default><geom density="800"/><default class="heavy"><geom density="7800"/>'
                '<default class="light"><geom density="50" type="ellipsoid" size="0.05 0.03 0.02"/></default></default></default>')
    mesh_free = body.replace('<geom type="mesh" mesh="m"/>', "")
    text = f"<mujoco><compiler {compiler}/>{defaults}<worldbody>{body}</worldbody></mujoco>"
    link = _lagdyn(text, tmp_path).links[0]
    m = mujoco.MjModel.from_xml_string(text.replace(body, mesh_free))      # MuJoCo needs the mesh file
    assert_is_mujocos_body(link, m)


def test_capsule_has_hemispherical_caps(tmp_path):
    """MuJoCo's capsule: a cylinder of length 2h and two hemispheres, each at its end
    (I_xx of a hemisphere about its own centre of mass, shifted by h + 3r/8)."""
    r, h, rho = 0.05, 0.2, 1000.0
    text, _ = _mujoco_body(f'<body><joint/><geom type="capsule" size="{r} {h}"/></body>')
    link = _lagdyn(text, tmp_path).links[0]
    mc, ms = rho * math.pi * r * r * 2 * h, rho * 4 / 3 * math.pi * r ** 3
    hemi_c = 83 / 320 * (ms / 2) * r * r               # hemisphere about its COM, transverse axis
    ixx = mc * (3 * r * r + 4 * h * h) / 12 + 2 * (hemi_c + ms / 2 * (h + 3 * r / 8) ** 2)
    assert link.inertia[0, 0] == pytest.approx(ixx, rel=1e-13)
    assert link.inertia[2, 2] == pytest.approx(mc * r * r / 2 + ms * 2 * r * r / 5, rel=1e-14)


def test_joint_ref_is_mujoco_qpos0(tmp_path):
    """ref: the body has its written pose at q = ref; q stays MuJoCo's qpos."""
    text, m = _mujoco_body('<body euler="10 0 0"><joint axis="0 1 0" ref="30" pos="0.1 0 0"/>'
                           '<inertial pos="0.3 0 0.1" mass="2" diaginertia="0.1 0.2 0.3"/>'
                           '<body pos="0 0 0.5"><joint type="slide" ref="0.2" axis="1 0 0"/>'
                           '<inertial pos="0 0 0" mass="1" diaginertia="0.1 0.1 0.1"/></body></body>')
    robot = _lagdyn(text, tmp_path)
    d = mujoco.MjData(m)
    for q in ([math.radians(30), 0.2], [0.3, -0.4]):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        A = robot.forward_kinematics(np.array(q))
        for i in range(2):
            np.testing.assert_allclose(A[i][:3, :3], d.xmat[i + 1].reshape(3, 3), atol=1e-15)
            np.testing.assert_allclose(A[i][:3, 3], d.xpos[i + 1], atol=1e-15)


# -- refusals: one line naming file, element and field -----------------------------------------
BODY = '<body name="b"><joint name="j"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>'


@pytest.mark.parametrize("text, needle", [
    (f'<mujoco><worldbody><body name="b"><joint name="j" type="ball"/></body></worldbody></mujoco>',
     "body 'b' <joint 'j'> type: 'ball' joints are not supported"),
    ('<mujoco><worldbody><body name="b"><freejoint/></body></worldbody></mujoco>',
     "body 'b' <freejoint>: free joints are not supported"),
    ('<mujoco><worldbody><body name="b"><joint/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>',
     "<geom (unnamed)>: inertia from a mesh geom is not supported"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0 0" mass="1"/></body></worldbody></mujoco>',
     "body 'b' <inertial>: expected one of diaginertia or fullinertia"),
    ('<mujoco><worldbody><body name="b"><joint/><inertial pos="0 0" mass="1" diaginertia="1 1 1"/>'
     '</body></worldbody></mujoco>', "body 'b' <inertial> pos: expected 3 numbers, got '0 0'"),
    ('<mujoco><worldbody><body name="b" euler="1 2 nan"><joint/></body></worldbody></mujoco>',
     "body 'b' euler: expected finite numbers"),
    ('<mujoco><worldbody><body name="b" euler="1 2 3" quat="1 0 0 0"><joint/></body></worldbody></mujoco>',
     "body 'b': orientation given twice (quat, euler)"),
    (f'<mujoco><worldbody><body name="b"><joint class="nope"/></body></worldbody></mujoco>',
     "class: no default class 'nope'"),
    ('<mujoco><compiler angle="gradian"/><worldbody/></mujoco>', "<compiler> angle: expected 'degree'"),
    ('<mujoco><compiler balanceinertia="true"/><worldbody/></mujoco>', "<compiler> balanceinertia"),
    ('<mujoco><worldbody><body><geom size="1"/></body></worldbody></mujoco>', "no hinge or slide joint"),
    ('<sdf version="1.9"/>', "<sdf>: expected a <mujoco> root element"),
    ('<mujoco><worldbody>', "not valid XML"),
    ('<!DOCTYPE m [<!ENTITY a "aaaa">]><mujoco/>', "DOCTYPE/ENTITY declarations are not MJCF"),
    ('<mujoco><worldbody><body name="b"><joint range="5 1"/><inertial pos="0 0 0" mass="1" '
     'diaginertia="1 1 1"/></body></worldbody></mujoco>', "range: expected lower < upper"),
])
def test_refusals_are_one_line(text, needle, tmp_path):
    p = tmp_path / "bad.xml"
    p.write_text(text)
    with pytest.raises(RobotFileError) as info:
        lagdyn.load(p)
    msg = str(info.value)
    assert msg.startswith(str(p)) and needle in msg and "\n" not in msg, msg


def test_include_loop_and_missing_include(tmp_path):
    (tmp_path / "a.xml").write_text('<mujoco><include file="b.xml"/></mujoco>')
    (tmp_path / "b.xml").write_text('<mujoco><include file="a.xml"/></mujoco>')
    with pytest.raises(RobotFileError, match="include loop"):
        lagdyn.load(tmp_path / "a.xml")
    (tmp_path / "c.xml").write_text('<mujoco><worldbody><include file="gone.xml"/></worldbody></mujoco>')
    with pytest.raises(RobotFileError) as info:
        lagdyn.load(tmp_path / "c.xml")
    assert "<include file='gone.xml'>: cannot read included file" in str(info.value)


@pytest.mark.parametrize("in_main_folder", [True, False])
def test_nested_include_is_found_like_mujoco(in_main_folder, tmp_path):
    """A relative include: the main file's folder first, then the including file's folder."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "main.xml").write_text('<mujoco><worldbody><include file="sub/a.xml"/></worldbody></mujoco>')
    (tmp_path / "sub/a.xml").write_text('<mujoco><include file="b.xml"/></mujoco>')
    body = '<mujoco><body name="{}"><joint/><geom size="0.1"/></body></mujoco>'
    (tmp_path / "sub/b.xml").write_text(body.format("beside"))
    if in_main_folder:
        (tmp_path / "b.xml").write_text(body.format("main"))
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "main.xml"))
    assert [l.name for l in lagdyn.load(tmp_path / "main.xml").links] == [m.body(1).name]
    assert m.body(1).name == ("main" if in_main_folder else "beside")


def test_an_error_in_an_included_file_names_that_file(tmp_path):
    (tmp_path / "main.xml").write_text('<mujoco><worldbody><include file="arm.xml"/></worldbody></mujoco>')
    (tmp_path / "arm.xml").write_text('<mujoco><body name="b"><joint axis="0 0 0"/></body></mujoco>')
    with pytest.raises(RobotFileError) as info:
        lagdyn.load(tmp_path / "main.xml")
    assert str(info.value).startswith(str(tmp_path / "arm.xml")) and "axis: expected a non-zero axis" in str(info.value)


def test_nesting_through_includes_is_bounded(tmp_path):
    """Each file shallow, the whole deep: refused by name, not by Python's recursion limit."""
    levels = MAX_DEPTH // 2
    chain = "<body><joint/>" * levels + "{}" + "</body>" * levels
    (tmp_path / "main.xml").write_text("<mujoco><worldbody>" + chain.format('<include file="f1.xml"/>')
                                       + "</worldbody></mujoco>")
    for k in range(1, 4):
        inner = f'<include file="f{k + 1}.xml"/>' if k < 3 else ""
        (tmp_path / f"f{k}.xml").write_text("<mujoco>" + chain.format(inner) + "</mujoco>")
    with pytest.raises(RobotFileError, match=f"nested deeper than {MAX_DEPTH}"):
        lagdyn.load(tmp_path / "main.xml")


def test_repeated_include_is_refused_as_mujoco_does(tmp_path):
    (tmp_path / "main.xml").write_text('<mujoco><worldbody><body name="a"><joint/><include file="g.xml"/>'
                                       '</body><body name="b"><joint/><include file="g.xml"/></body></worldbody></mujoco>')
    (tmp_path / "g.xml").write_text('<mujoco><geom size="0.1"/></mujoco>')
    with pytest.raises(ValueError, match="already included"):
        mujoco.MjModel.from_xml_path(str(tmp_path / "main.xml"))
    with pytest.raises(RobotFileError, match="is included twice"):
        lagdyn.load(tmp_path / "main.xml")


def test_hostile_nesting_and_size(tmp_path):
    deep = tmp_path / "deep.xml"
    deep.write_text("<mujoco><worldbody>" + "<body><joint/>" * (MAX_DEPTH + 5) + "</body>" * (MAX_DEPTH + 5)
                    + "</worldbody></mujoco>")
    with pytest.raises(RobotFileError, match="nested deeper than"):
        lagdyn.load(deep)
    huge = tmp_path / "huge.xml"
    with open(huge, "wb") as f:
        f.write(b"<mujoco>")
        f.truncate(17 * 2 ** 20)            # sparse: no 17 MiB written
    with pytest.raises(RobotFileError, match="larger than"):
        lagdyn.load(huge)


# -- generated arms: random trees against MuJoCo ------------------------------------------------
@st.composite
def generated_arms(draw):
    """A random MJCF tree at full precision: poses by every orientation kind, degrees or radians,
    any eulerseq, one or two hinge/slide joints per body with pos and ref, inertia from an
    <inertial> (diag or full) or from primitive geoms (pos, orientation or fromto), welded bodies."""
    # Links are not tiny: lagdyn's fast path (lagdyn.fast) loses about eps·m|p|²/I of a link of
    # inertia I at distance |p| from frame 0 (a 1 cm sphere 0.9 m away: 2.7e-12 in M; the literal
    # L1–L10 path: 5e-16).
    # No coordinate within (0, 1e-4): MuJoCo moves an inertial frame closer than 1e-6 m to its
    # body frame onto it (body_sameframe), which lagdyn does not (docs/formats.md)
    f = st.one_of(st.just(0.0), st.floats(1e-4, 1), st.floats(-1, -1e-4))
    num = lambda scale=1.0, shift=0.0: repr(draw(f) * scale + shift)
    vec = lambda n, scale=0.3, shift=0.0: " ".join(num(scale, shift) for _ in range(n))
    degrees = draw(st.booleans())
    big = 90 if degrees else 1.5

    def orientation():                   # never degenerate: a dominant entry keeps axes apart
        how = draw(st.sampled_from(["euler", "axisangle", "quat", "xyaxes", "zaxis", "none"]))
        d = lambda: num(1, 2.5)
        values = {"euler": lambda: vec(3, big), "axisangle": lambda: f"{d()} {vec(2, 1)} {num(big)}",
                  "quat": lambda: f"{d()} {vec(3, 1)}", "xyaxes": lambda: f"{d()} {vec(3, 1)} {d()} {num()}",
                  "zaxis": lambda: f"{vec(2, 1)} {d()}"}
        return f' {how}="{values[how]()}"' if how != "none" else ""

    def mass_of():
        if draw(st.booleans()):
            m = draw(st.floats(0.1, 5))
            x, y, z = (draw(st.floats(0.05, 0.3)) for _ in range(3))    # a box's moments: physical
            d = (m * (y * y + z * z), m * (x * x + z * z), m * (x * x + y * y))
            if draw(st.booleans()):
                return f'<inertial pos="{vec(3)}"{orientation()} mass="{m!r}" diaginertia="{d[0]!r} {d[1]!r} {d[2]!r}"/>'
            w = np.array([draw(f) + 1.5, draw(f), draw(f), draw(f)])     # a turned box: fullinertia
            q = w / np.linalg.norm(w)
            Rm = np.zeros(9)
            mujoco.mju_quat2Mat(Rm, q)
            I = Rm.reshape(3, 3) @ np.diag(d) @ Rm.reshape(3, 3).T
            full = " ".join(repr(float(v)) for v in (I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
            return f'<inertial pos="{vec(3)}" mass="{m!r}" fullinertia="{full}"/>'
        out = ""
        for _ in range(draw(st.integers(1, 2))):
            kind = draw(st.sampled_from(["sphere", "capsule", "cylinder", "box", "ellipsoid"]))
            n = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3, "ellipsoid": 3}[kind]
            size = " ".join(repr(draw(st.floats(0.03, 0.2))) for _ in range(n))
            place = (f' fromto="{vec(3)} {vec(3, 0.3, 0.5)}"' if kind != "sphere" and draw(st.booleans())
                     else f' pos="{vec(3)}"{orientation()}')
            dens = f' density="{draw(st.floats(100, 8000))!r}"' if draw(st.booleans()) else ""
            out += f'<geom type="{kind}" size="{size}"{place}{dens}/>'
        return out

    def body(depth, k=[0]):
        k[0] += 1
        i = k[0]
        joints = ""
        for j in range(draw(st.integers(0 if depth else 1, 2))):
            kind = draw(st.sampled_from(["hinge", "slide"]))
            ref = f' ref="{num(big / 3)}"' if draw(st.booleans()) else ""
            axis = [num(), num(), num()]
            axis[j] = num(1, 2.5)               # joint j of a body along mostly axis j: never parallel
            joints += (f'<joint name="j{i}_{j}" type="{kind}" axis="{" ".join(axis)}" '
                       f'pos="{vec(3)}"{ref}/>')
        kids = "".join(body(depth + 1) for _ in range(draw(st.integers(0, 2 if depth < 2 else 0))))
        pos = vec(3, 0.3, 0.5) if depth == 0 else vec(3)     # away from frame 0's origin: G has a scale
        return f'<body name="b{i}" pos="{pos}"{orientation()}>{joints}{mass_of()}{kids}</body>'

    seq = draw(st.sampled_from(["xyz", "ZYX", "zxz", "XyZ", "yzy"]))
    angle = "degree" if degrees else "radian"
    return f'<mujoco><compiler angle="{angle}" eulerseq="{seq}"/><worldbody>{body(0)}</worldbody></mujoco>'


@settings(max_examples=examples())
@given(generated_arms())
def test_generated_arms_match_mujoco(text):
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "gen.xml"
        p.write_text(text)
        robot = lagdyn.load(p)
        worst(robot, reference.engine("mujoco", robot), 3)
        if pinocchio_gap(p) is None:             # Pinocchio too, where it reads the file as MuJoCo does
            worst(robot, reference.engine("pinocchio", robot), 3)


# -- lagdyn export's MJCF ----------------------------------------------------------------------
def _floored(link):
    mass, inertia = mjcf_inertial(link)
    return mass, inertia


@pytest.mark.parametrize("name", EXPORTED + ARMS)
def test_export_reads_back_exactly(name, load, tmp_path):
    """The model's numbers (frames, axes, limits, inertials, gravity) as written, to rounding of
    the quaternion (pre/post within 1e-15), and M, C, G within 1e-12: every bundled robot, and
    the MJCF arms written back as MJCF."""
    robot = arm(name) if name in ARMS else load(name)
    p = tmp_path / f"{name}.xml"
    p.write_text(to_mjcf(robot))
    back = load_mjcf(p)
    assert back.kind == "mjcf" and back.joint_names == robot.joint_names
    assert [l.name for l in back.links] == [l.name for l in robot.links]
    assert back.parents == robot.parents
    np.testing.assert_array_equal(back.g, robot.g)
    np.testing.assert_allclose(back.base, robot.base, rtol=0, atol=1e-15)
    for a, b in zip(robot.joints, back.joints):
        assert a.type == b.type and a.limits == b.limits
        np.testing.assert_array_equal(a.axis, b.axis)
        np.testing.assert_allclose(b.pre, a.pre, rtol=0, atol=1e-15)
        np.testing.assert_allclose(b.post, a.post, rtol=0, atol=1e-15)
    for a, b in zip(robot.links, back.links):
        mass, inertia = _floored(a)                     # MuJoCo's minimum (lagdyn.export docstring)
        assert b.mass == mass
        np.testing.assert_array_equal(b.com, a.com)
        upper = np.triu(inertia) + np.triu(inertia, 1).T          # fullinertia holds the upper triangle
        np.testing.assert_array_equal(b.inertia, upper)
    written = [dataclasses.replace(l, mass=_floored(l)[0], inertia=np.triu(_floored(l)[1]) + np.triu(_floored(l)[1], 1).T)
               for l in robot.links]                   # the numbers the file holds
    exact = lagdyn.Robot(name=robot.name, joints=robot.joints, links=written, g=robot.g, base=robot.base,
                         source=robot.source, kind=robot.kind)
    for q, qd, qdd in zip(*cf.sample_states(robot, 4)):
        a, b = cf.lagdyn_values(exact, q, qd, qdd), cf.lagdyn_values(back, q, qd, qdd)
        s = cf.scales(exact, a, q, qd, qdd)
        for k in ("M", "C", "G", "tau"):
            assert np.abs(a[k] - b[k]).max() / s[k] <= cf.RTOL, (name, k)


@pytest.mark.parametrize("name", EXPORTED + ARMS)
def test_export_in_both_engines(name, load, tmp_path):
    """lagdyn reading the export vs MuJoCo and Pinocchio reading the same file."""
    p = tmp_path / f"{name}.xml"
    p.write_text(to_mjcf(arm(name) if name in ARMS else load(name)))
    robot = load_mjcf(p)
    for e in ("mujoco", "pinocchio"):
        if e == "pinocchio" and pinocchio_gap(p):       # several trees, or a turned base
            assert re.search("keeps one tree|drops its orientation", pinocchio_gap(p))
            with pytest.raises(reference.EngineError, match="not read as MuJoCo reads it"):
                reference.engine(e, robot)
            root = ET.parse(p).getroot()
            wrap_tree(root)
            ET.ElementTree(root).write(tmp_path / "wrapped.xml")
            robot = with_source(robot, str(tmp_path / "wrapped.xml"))
        eng = reference.engine(e, robot)
        assert eng.source.startswith("original MJCF")
        worst(robot, eng, 3)


def test_floors_are_what_export_documents():
    assert MJCF_MIN_MASS == MJCF_MIN_INERTIA == 1e-14


# -- hostile values: a RobotFileError or a robot, never another exception ------------------------
GARBAGE = ["", "nan", "inf", "-1", "0", "1e400", "1e-320", "a", "1 2", "1 2 3 4 5 6 7", "0 0 0 0",
           "hinge", "ball", "radian", "true", "main", "-5 5", "0 0 0 0 0 0", "1e308 1e308 1e308"]


@settings(max_examples=examples(2))
@given(st.data())
def test_hostile_attribute_values(data):
    import tempfile
    root = ET.parse(HERE / "geom_arm.xml").getroot()
    elements = [el for el in root.iter() if el.attrib]
    for _ in range(data.draw(st.integers(1, 3))):
        el = data.draw(st.sampled_from(elements))
        key = data.draw(st.sampled_from(sorted(el.attrib) + ["quat", "euler", "class", "childclass", "mass"]))
        el.set(key, data.draw(st.sampled_from(GARBAGE)))
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "arm.xml"
        ET.ElementTree(root).write(p)
        try:
            robot = lagdyn.load(p)
        except RobotFileError as e:
            assert "\n" not in str(e) and str(e).startswith(str(p))
            return
        assert all(np.all(np.isfinite(j.pre)) for j in robot.joints)
