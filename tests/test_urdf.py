"""URDF loading: the example-robot-data arms, and small hand-written URDFs whose model is worked
out by hand (fixed joints lumped, rotated inertials, oblique axes, prismatic, continuous and mimic
joints), plus every malformed-file case."""
import math

import numpy as np
import pinocchio as pin
import pytest

import lagdyn
from lagdyn.catalog import ARMS, OTHERS, standard_arms
from lagdyn.errors import RobotFileError
from lagdyn.urdf import load_urdf

G = 9.81
INERTIA = '<inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/>'


def link(name, mass=None, xyz="0 0 0", rpy="0 0 0", diag=(0, 0, 0)):
    if mass is None:
        return f'<link name="{name}"/>'
    return (f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<mass value="{mass}"/>{INERTIA.format(*diag)}</inertial></link>')


def joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", limit="", extra=""):
    axis_el = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{axis_el}{limit}{extra}</joint>')


def write(tmp_path, *elements, name="robot.urdf"):
    path = tmp_path / name
    path.write_text('<?xml version="1.0"?>\n<robot name="test">\n  ' + "\n  ".join(elements)
                    + "\n</robot>\n", encoding="utf-8")
    return path


def error(path) -> RobotFileError:
    with pytest.raises(RobotFileError) as info:
        load_urdf(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    return info.value


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# -- the example-robot-data arms ------------------------------------------------------------------

@pytest.fixture(scope="module")
def pinocchio_models():
    return {name: pin.buildModelFromUrdf(str(path)) for name, path in standard_arms(True).items()}


@pytest.mark.parametrize("name", sorted(ARMS))
def test_arm_loads_like_pinocchio(name, pinocchio_models):
    """Same joints (by name), same parents, same velocity dimension and total mass as Pinocchio.
    On a chain the order is the same too; on a tree Pinocchio takes a link's child joints in
    alphabetical order, lagdyn (like MuJoCo) in file order."""
    r = lagdyn.load(name)
    model = pinocchio_models[name]
    assert r.kind == "urdf" and r.dof == model.nv
    names = list(model.names)[1:]
    assert sorted(r.joint_names) == sorted(names)
    pin_parent = {names[i - 1]: (model.names[model.parents[i]] if model.parents[i] > 0 else None)
                  for i in range(1, model.njoints)}
    ours = {j.name: (r.joints[j.parent].name if j.parent >= 0 else None) for j in r.joints}
    assert ours == pin_parent
    if r.is_chain():
        assert r.joint_names == names
    total = sum(model.inertias[i].mass for i in range(1, model.njoints))
    # Pinocchio keeps the links before the first moving joint in the fixed base (joint 0)
    assert sum(l.mass for l in r.links) == pytest.approx(total, rel=1e-12)


def test_arm_dofs():
    dofs = {name: lagdyn.load(name).dof for name in ARMS}
    assert dofs == {"ur3": 6, "ur5": 6, "ur10": 6, "panda": 9, "xarm7": 7, "z1": 7, "kinova": 6,
                    "talos_arm": 7, "so100": 6, "so101": 6, "double_pendulum": 2, "baxter": 19}


def test_baxter_is_a_tree():
    r = lagdyn.load("baxter")
    assert not r.is_chain()
    roots = [j.name for j in r.joints if j.parent < 0]
    assert roots == ["head_pan", "right_s0", "left_s0"]
    # each gripper's two fingers hang from the same wrist joint
    parent = {j.name: r.joints[j.parent].name for j in r.joints if j.parent >= 0}
    assert parent["l_gripper_l_finger_joint"] == parent["l_gripper_r_finger_joint"] == "left_w2"
    assert r.path(r.link_index("left_w2")) == [r.link_index(n) for n in
                                               ("left_s0", "left_s1", "left_e0", "left_e1",
                                                "left_w0", "left_w1", "left_w2")]


def test_romeo_small_loads_with_warnings():
    r = lagdyn.load("romeo_small")
    assert r.dof == 31
    assert len(r.warnings) == 2
    for w, link_name in zip(r.warnings, ("RShoulderYawLink", "RElbowYawLink")):
        assert f"link '{link_name}'" in w and "triangle inequality" in w


def test_human_loads():
    """The human model splits its spherical joints into revolute ones joined by massless,
    geometry-free 'virtual' links. That is a legitimate way to write a URDF, every joint still
    moves mass, and M stays positive definite, so there is nothing to warn about."""
    r = lagdyn.load("human")
    assert r.dof == 36 and set(OTHERS) == {"romeo_small", "human"}
    massless = [l.name for l in r.links if l.mass == 0]
    assert massless and all("virtual" in n for n in massless)
    assert r.warnings == []
    for q in r.sample(3, seed=0):
        assert np.linalg.eigvalsh(r.mass_matrix(q)).min() > 0


# -- hand-written URDFs, closed forms ------------------------------------------------------------

def test_fixed_joint_is_lumped_into_its_parent(tmp_path):
    """arm (m1, COM at a on x, diag(A1, B1, C1)) carries, through a fixed joint at (L, 0, 0)
    turned by 90° about z, a tool (m2, COM at (0, b, 0) in its frame, diag(A2, B2, C2)).
    In the arm frame the tool COM is at (L - b, 0, 0) and its inertia is diag(B2, A2, C2).
    Lumped: m = m1 + m2, c = (m1 a + m2 (L - b)) / m on x, and with r1 = a - c, r2 = L - b - c
    (parallel axes along x): I = diag(A1 + B2, B1 + A2 + m1 r1² + m2 r2², C1 + C2 + m1 r1² + m2 r2²).
    The joint turns about z through the arm origin: M = C1 + C2 + m1 a² + m2 (L - b)², G = 0."""
    m1, a, (A1, B1, C1) = 2.0, 0.3, (0.01, 0.04, 0.045)
    m2, b, (A2, B2, C2) = 0.5, 0.05, (0.002, 0.003, 0.004)
    L = 0.6
    path = write(tmp_path,
                 link("base"), link("arm", m1, f"{a} 0 0", diag=(A1, B1, C1)),
                 link("tool", m2, f"0 {b} 0", diag=(A2, B2, C2)),
                 joint("j1", "revolute", "base", "arm", xyz="0 0 0.1",
                       limit='<limit lower="-2" upper="2" effort="1" velocity="1"/>'),
                 joint("fix", "fixed", "arm", "tool", xyz=f"{L} 0 0", rpy=f"0 0 {math.pi / 2}"))
    r = load_urdf(path)
    assert r.dof == 1 and r.joint_names == ["j1"] and r.links[0].name == "arm"
    m = m1 + m2
    c = (m1 * a + m2 * (L - b)) / m
    r1, r2 = a - c, L - b - c
    lumped = r.links[0]
    assert lumped.mass == pytest.approx(m)
    np.testing.assert_allclose(lumped.com, [c, 0, 0], atol=1e-15)
    np.testing.assert_allclose(lumped.inertia, np.diag([A1 + B2, B1 + A2 + m1 * r1**2 + m2 * r2**2,
                                                        C1 + C2 + m1 * r1**2 + m2 * r2**2]),
                               atol=1e-15)
    for q in (-1.0, 0.4):
        np.testing.assert_allclose(r.mass_matrix([q]), [[C1 + C2 + m1 * a**2 + m2 * (L - b)**2]],
                                   rtol=1e-14)
        np.testing.assert_allclose(r.gravity([q]), [0.0], atol=1e-14)
    assert r.limits.tolist() == [[-2.0, 2.0]]


def test_fixed_joint_placement_is_folded_into_the_next_joint(tmp_path):
    """A moving joint j2 at (0, e, 0) in the tool frame of the previous test sits, in the arm
    frame, at Trans(L, 0, 0) Rz(90°) Trans(0, e, 0): its `pre`."""
    L, e = 0.6, 0.07
    path = write(tmp_path, link("base"), link("arm", 1.0, diag=(0.01, 0.01, 0.01)), link("tool"),
                 link("hand", 0.2, "0.1 0 0", diag=(0.001, 0.001, 0.001)),
                 joint("j1", "revolute", "base", "arm"),
                 joint("fix", "fixed", "arm", "tool", xyz=f"{L} 0 0", rpy=f"0 0 {math.pi / 2}"),
                 joint("j2", "revolute", "tool", "hand", xyz=f"0 {e} 0"))
    r = load_urdf(path)
    assert r.joint_names == ["j1", "j2"] and r.parents == [-1, 0]
    expected = np.eye(4)
    expected[:3, :3] = Rz(math.pi / 2)
    expected[:3, 3] = [L - e, 0, 0]
    np.testing.assert_allclose(r.joints[1].pre, expected, atol=1e-15)


@pytest.mark.parametrize("rpy", [(math.pi / 2, 0, 0), (0, math.pi / 2, 0), (0.3, -0.5, 0.8)])
def test_inertial_origin_rpy(tmp_path, rpy):
    """A box (sx, sy, sz) of mass m has I = m/12 diag(sy² + sz², sx² + sz², sx² + sy²) in its own
    axes; an inertial frame turned by rpy gives R I Rᵀ in the link frame, R = Rz(y) Ry(p) Rx(r).
    The joint turns about z and the COM is at (c, 0, 0): M = (R I Rᵀ)_zz + m c²."""
    m, (sx, sy, sz), c = 3.0, (0.4, 0.1, 0.05), 0.25
    I_box = m / 12 * np.diag([sy**2 + sz**2, sx**2 + sz**2, sx**2 + sy**2])
    path = write(tmp_path, link("base"),
                 link("box", m, f"{c} 0 0", " ".join(map(repr, rpy)), diag=np.diag(I_box)),
                 joint("j", "revolute", "base", "box"))
    r = load_urdf(path)
    R = Rz(rpy[2]) @ Ry(rpy[1]) @ Rx(rpy[0])
    I_link = R @ I_box @ R.T
    np.testing.assert_allclose(r.links[0].inertia, I_link, atol=1e-15)
    np.testing.assert_allclose(r.links[0].com, [c, 0, 0], atol=1e-15)
    np.testing.assert_allclose(r.mass_matrix([0.7]), [[I_link[2, 2] + m * c**2]], rtol=1e-13)
    if rpy == (math.pi / 2, 0, 0):              # box y -> z: the moment about z is sx² + sz²
        assert I_link[2, 2] == pytest.approx(m / 12 * (sx**2 + sz**2))


def test_axis_not_along_z(tmp_path):
    """Turning about y (axis given as 0 2 0: it is normalised) with the COM at (d, 0, 0):
    r(q) = (d cos q, 0, -d sin q), so M = B + m d² and U = -m g d sin q, G = -m g d cos q.
    About u = (1, 1, 0)/√2: M = uᵀ I u + m |u × r|² = (A + B)/2 + m d²/2."""
    m, d, (A, B, C) = 1.5, 0.4, (0.01, 0.02, 0.025)
    for axis, M_expected in (("0 2 0", B + m * d**2), ("1 1 0", (A + B) / 2 + m * d**2 / 2)):
        path = write(tmp_path, link("base"), link("bar", m, f"{d} 0 0", diag=(A, B, C)),
                     joint("j", "revolute", "base", "bar", axis=axis))
        r = load_urdf(path)
        np.testing.assert_allclose(np.linalg.norm(r.joints[0].axis), 1.0)
        for q in (-0.8, 0.0, 1.9):
            np.testing.assert_allclose(r.mass_matrix([q]), [[M_expected]], rtol=1e-13)
            if axis == "0 2 0":
                np.testing.assert_allclose(r.gravity([q]), [-m * G * d * math.cos(q)], atol=1e-13)


def test_prismatic_joints(tmp_path):
    """The course's worked example as a URDF: a revolute joint about z (link 1: m1 with its COM
    at (a, 0, 0), moment C1 about z) carrying a prismatic joint along x with a point mass m2.
    M = diag(C1 + m1 a² + m2 q2², m2), C = [2 m2 q2 q̇1 q̇2, -m2 q2 q̇1²], G = 0. A lone prismatic
    joint along z lifting m: M = m, G = m g."""
    m1, a, C1, m2 = 2.0, 0.2, 0.03, 0.7
    limit = '<limit lower="-0.2" upper="0.5" effort="1" velocity="1"/>'
    path = write(tmp_path, link("base"), link("l1", m1, f"{a} 0 0", diag=(0.001, C1, C1)),
                 link("l2", m2), joint("turn", "revolute", "base", "l1"),
                 joint("slide", "prismatic", "l1", "l2", axis="1 0 0", limit=limit))
    r = load_urdf(path)
    assert [j.type for j in r.joints] == ["revolute", "prismatic"]
    assert r.limits[1].tolist() == [-0.2, 0.5]
    q, qd, qdd = np.array([0.4, 0.3]), np.array([1.2, -0.5]), np.array([0.3, 0.9])
    M = np.diag([C1 + m1 * a**2 + m2 * q[1]**2, m2])
    C = np.array([2 * m2 * q[1] * qd[0] * qd[1], -m2 * q[1] * qd[0]**2])
    np.testing.assert_allclose(r.mass_matrix(q), M, atol=1e-14)
    np.testing.assert_allclose(r.coriolis(q, qd), C, atol=1e-14)
    np.testing.assert_allclose(r.gravity(q), [0, 0], atol=1e-14)
    np.testing.assert_allclose(r.inverse_dynamics(q, qd, qdd), M @ qdd + C, atol=1e-14)
    np.testing.assert_allclose(lagdyn.lagrange_euler(r, q, qd, qdd).tau, M @ qdd + C, atol=1e-14)

    lift = load_urdf(write(tmp_path, link("base"), link("load", m2),
                           joint("lift", "prismatic", "base", "load", limit=limit), name="lift.urdf"))
    np.testing.assert_allclose(lift.mass_matrix([0.1]), [[m2]])
    np.testing.assert_allclose(lift.gravity([0.1]), [m2 * G])


def test_limits_of_continuous_and_unlimited_joints(tmp_path):
    path = write(tmp_path, link("base"), link("a", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 link("b", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 link("c", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 joint("spin", "continuous", "base", "a",
                       limit='<limit lower="-1" upper="1" effort="1" velocity="1"/>'),
                 joint("free", "revolute", "a", "b", xyz="0.2 0 0",
                       limit='<limit lower="0" upper="0" effort="1" velocity="1"/>'),
                 joint("slide", "prismatic", "b", "c", axis="1 0 0"))
    r = load_urdf(path)
    assert r.joints[0].type == "revolute"
    assert r.limits.tolist() == [[-math.pi, math.pi], [-math.pi, math.pi], [-1.0, 1.0]]


def test_mimic_joint_loads_with_a_warning(tmp_path):
    path = write(tmp_path, link("base"), link("a", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 link("b", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 joint("leader", "revolute", "base", "a"),
                 joint("follower", "revolute", "a", "b", xyz="0.2 0 0",
                       extra='<mimic joint="leader" multiplier="-1" offset="0"/>'))
    r = load_urdf(path)
    assert r.dof == 2 and r.joint_names == ["leader", "follower"]
    assert len(r.warnings) == 1 and "joint 'follower'" in r.warnings[0] and "mimic" in r.warnings[0]


def test_joint_moving_nothing_warns(tmp_path):
    """A tip joint with a massless, inertia-free link makes M singular: warned at load time."""
    path = write(tmp_path, link("base"), link("a", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 link("tip"), joint("j1", "revolute", "base", "a"),
                 joint("j2", "revolute", "a", "tip", xyz="0.2 0 0"))
    r = load_urdf(path)
    assert len(r.warnings) == 1 and "joint 'j2'" in r.warnings[0] and "singular" in r.warnings[0]
    assert np.linalg.matrix_rank(r.mass_matrix([0.1, 0.2])) == 1


# -- refused and malformed files ----------------------------------------------------------------

@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_and_planar_joints_are_refused(tmp_path, kind):
    path = write(tmp_path, link("world"), link("body", 1.0, diag=(0.1, 0.1, 0.1)),
                 joint("free", kind, "world", "body"))
    e = error(path)
    assert e.where == "joint 'free'" and f"'{kind}'" in e.message and "fixed-base" in e.message


@pytest.mark.parametrize("elements, where, words", [
    ([link("base"), joint("j", "revolute", "base", "ghost")], "joint 'j'", ["'ghost'", "does not define"]),
    ([link("base"), '<link/>', joint("j", "revolute", "base", "base")], "<link>", ["without a name"]),
    ([link("base"), link("a", 1.0), link("a", 2.0), joint("j", "revolute", "base", "a")],
     "link 'a'", ["defined twice"]),
    ([link("base"), link("a", 1.0), link("b", 1.0), joint("j", "revolute", "base", "a"),
      joint("j", "revolute", "a", "b")], "joint 'j'", ["defined twice"]),
    ([link("base"), link("a", 1.0), '<joint type="revolute"><parent link="base"/><child link="a"/></joint>'],
     "<joint>", ["without a name"]),
    ([link("base"), link("a", 1.0), '<joint name="j" type="revolute"><parent link="base"/></joint>'],
     "joint 'j'", ["<parent", "<child"]),
    ([link("base"), link("a", 1.0), joint("j", "ball", "base", "a")], "joint 'j'", ["unknown joint type 'ball'"]),
    ([link("base"), link("a", 1.0), link("b", 1.0), joint("j1", "revolute", "base", "b"),
      joint("j2", "revolute", "a", "b")], "joint 'j2'", ["two parents"]),
    ([link("base"), link("a", 1.0), joint("j", "fixed", "base", "a")], "<robot>", ["nothing moves"]),
    ([link("base"), link("other"), link("a", 1.0), joint("j", "revolute", "base", "a")],
     "<robot>", ["one root link", "2"]),
])
def test_malformed_structure(tmp_path, elements, where, words):
    e = error(write(tmp_path, *elements))
    assert e.where == where, str(e)
    for w in words:
        assert w in e.message, str(e)


@pytest.mark.parametrize("elements, where, words", [
    ([joint("j", "revolute", "base", "a", xyz="1 two 3")], "joint 'j'<origin xyz>", ["3 numbers", "1 two 3"]),
    ([joint("j", "revolute", "base", "a", rpy="0 0")], "joint 'j'<origin rpy>", ["3 finite numbers"]),
    ([joint("j", "revolute", "base", "a", xyz="nan 0 0")], "joint 'j'<origin xyz>", ["finite"]),
    ([joint("j", "revolute", "base", "a", axis="0 0 0")], "joint 'j' <axis xyz>", ["non-zero"]),
    ([joint("j", "revolute", "base", "a", axis="0 0 inf")], "joint 'j' <axis xyz>", ["finite"]),
    ([joint("j", "revolute", "base", "a", limit='<limit lower="a" upper="1"/>')],
     "joint 'j' <limit lower>", ["a number", "'a'"]),
])
def test_bad_numbers_in_joints(tmp_path, elements, where, words):
    e = error(write(tmp_path, link("base"), link("a", 1.0, diag=(0.1, 0.1, 0.1)), *elements))
    assert e.where == where, str(e)
    for w in words:
        assert w in e.message, str(e)


@pytest.mark.parametrize("inertial, where, words", [
    ('<mass value="abc"/>', "link 'a' <inertial><mass value>", ["a number", "abc"]),
    ('<mass/>', "link 'a' <inertial><mass value>", ["missing", "a number"]),
    ('<inertia ixx="1"/>', "link 'a' <inertial><mass value>", ["missing"]),
    ('<mass value="-1"/>', "link 'a' <inertial><mass>", [">= 0", "-1"]),
    ('<mass value="1"/><inertia ixx="x" iyy="1" izz="1"/>', "link 'a' <inertial><inertia ixx>", ["a number"]),
    ('<mass value="1"/><origin xyz="0 0"/>', "link 'a' <inertial><origin xyz>", ["3 finite numbers"]),
])
def test_bad_numbers_in_inertials(tmp_path, inertial, where, words):
    e = error(write(tmp_path, link("base"), f'<link name="a"><inertial>{inertial}</inertial></link>',
                    joint("j", "revolute", "base", "a")))
    assert e.where == where, str(e)
    for w in words:
        assert w in e.message, str(e)


def test_not_xml_and_not_a_robot(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>", encoding="utf-8")
    e = error(bad)
    assert e.where.startswith("line ") and "not valid XML" in e.message
    other = tmp_path / "other.urdf"
    other.write_text("<sdf><model/></sdf>", encoding="utf-8")
    assert "<robot>" in error(other).message


@pytest.mark.parametrize("mass, diag, words", [(1.0, (0.01, 0.01, 0.05), "triangle"),
                                               (0.0, (0.01, 0.01, 0.01), "massless")])
def test_nonphysical_urdf_link_warns_but_loads(tmp_path, mass, diag, words):
    """Published URDFs are taken as they are (as Pinocchio and MuJoCo do), with a warning."""
    path = write(tmp_path, link("base"), link("a", mass, "0.1 0 0", diag=diag),
                 joint("j", "revolute", "base", "a"))
    r = load_urdf(path)
    assert len(r.warnings) == 1 and "link 'a'" in r.warnings[0] and words in r.warnings[0]


def test_load_by_path_and_suffix(tmp_path):
    path = write(tmp_path, link("base"), link("a", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
                 joint("j", "revolute", "base", "a"), name="arm.URDF")
    assert lagdyn.load(path).joint_names == ["j"]
    assert load_urdf(path, gravity=(0, 0, -1.62)).g.tolist() == [0, 0, -1.62]


# -- hostile and repeated parts: refused in one line (robots/README.md, Limits) ------------------

ARM = [link("base"), link("a", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
       link("b", 1.0, "0.1 0 0", diag=(0.01, 0.01, 0.01)),
       joint("j1", "revolute", "base", "a", limit='<limit lower="-1" upper="1"/>'),
       joint("j2", "revolute", "a", "b", xyz="0.2 0 0")]


@pytest.mark.parametrize("old, new, where, words", [
    ('<link name="a"><inertial>', '<link name="a"><inertial><mass value="9"/></inertial><inertial>',
     "link 'a'", ["<inertial> given 2 times"]),
    ('<mass value="1.0"/>', '<mass value="1.0"/><mass value="2.0"/>', "link 'a' <inertial>",
     ["<mass> given 2 times"]),
    ('<origin xyz="0.1 0 0" rpy="0 0 0"/><mass', '<origin xyz="0 0 0"/><origin xyz="0.1 0 0"/><mass',
     "link 'a' <inertial>", ["<origin> given 2 times"]),
    ('<parent link="a"/>', '<parent link="a"/><parent link="base"/>', "joint 'j2'",
     ["<parent> given 2 times"]),
    ('<child link="b"/>', '<child link="b"/><child link="b"/>', "joint 'j2'", ["<child> given 2"]),
    ('<limit lower="-1" upper="1"/>', '<limit lower="-1" upper="1"/><limit lower="-2" upper="2"/>',
     "joint 'j1'", ["<limit> given 2 times"]),
    ('<axis xyz="0 0 1"/><limit', '<axis xyz="0 0 1"/><axis xyz="1 0 0"/><limit', "joint 'j1'",
     ["<axis> given 2 times"]),
    ('xyz="0.2 0 0" rpy="0 0 0"/>', 'xyz="0.2 0 0" rpy="0 0 0"/><origin xyz="0 0 0"/>', "joint 'j2'",
     ["<origin> given 2 times"]),
    ('<mass value="1.0"/>', '<mass value="1e308"/>', "link 'a' <inertial><mass value>",
     ["exceeds 1e+12"]),
    ('<mass value="1.0"/>', '<mass value="1e200"/>', "link 'a' <inertial><mass value>", ["exceeds"]),
    ('<mass value="1.0"/>', '<mass value="1_0"/>', "link 'a' <inertial><mass value>",
     ["expected a number", "1_0"]),
    ('<mass value="1.0"/>', '<mass value="true"/>', "link 'a' <inertial><mass value>",
     ["expected a number"]),
    ('<mass value="1.0"/>', '<mass value="1+2j"/>', "link 'a' <inertial><mass value>",
     ["expected a number"]),
    ('<mass value="1.0"/>', '<mass value="Infinity"/>', "link 'a' <inertial><mass value>",
     ["finite"]),
    ('ixx="0.01"', 'ixx="1e308"', "link 'a' <inertial><inertia ixx>", ["exceeds"]),
    ('<origin xyz="0.2 0 0"', '<origin xyz="1e300 0 0"', "joint 'j2'<origin xyz>", ["exceeds"]),
    ('<mass value="1.0"/>', '<mass value="' + "9" * 5000 + '"/>', "link 'a' <inertial><mass value>",
     ["finite", "..."]),
    ('<robot name="test">', '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;'
     '&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">]><robot name="&c;">',
     "line 2", ["document type declaration"]),
    ('<robot name="test">', '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
     '<robot name="&x;">', "line 2", ["document type declaration"]),
    ('</robot>', '<x>' * 100_000 + '</x>' * 100_000 + '<link name="c"/><link name="d"/>'
     '<joint name="cd" type="fixed"><parent link="c"/><child link="d"/></joint>'
     '<joint name="dc" type="fixed"><parent link="d"/><child link="c"/></joint></robot>',
     "<robot>", ["2 links are not connected to the root link 'base'", "cycle"]),
])
def test_hostile_and_repeated_parts_are_refused_in_one_line(tmp_path, old, new, where, words):
    path = write(tmp_path, *ARM)
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    e = error(path)
    assert e.where == where, str(e)
    for w in words:
        assert w in e.message, str(e)
    assert len(str(e)) < 300 + len(str(path))


def test_prismatic_limits_beyond_the_bound_are_refused_revolute_ones_are_unlimited(tmp_path):
    wide = '<limit lower="-1e308" upper="1e308"/>'
    e = error(write(tmp_path, link("base"), link("a", 1.0, diag=(0.1, 0.1, 0.1)),
                    joint("s", "prismatic", "base", "a", limit=wide)))
    assert e.where == "joint 's' <limit>" and "exceeds" in e.message
    r = load_urdf(write(tmp_path, link("base"), link("a", 1.0, "0.1 0 0", diag=(0.1, 0.1, 0.1)),
                        joint("spin", "revolute", "base", "a",
                              limit='<limit lower="-1e16" upper="1e16"/>')))
    assert r.limits.tolist() == [[-math.pi, math.pi]] and "unlimited" in r.warnings[0]


def test_file_too_large(tmp_path):
    path = write(tmp_path, *ARM)
    path.write_text(path.read_text(encoding="utf-8") + "<!--" + "x" * (17 * 2 ** 20) + "-->")
    assert "larger than 16 MiB" in error(path).message


def test_long_chain_loads_in_order_without_recursion(tmp_path):
    """1500 joints (the recursive tree walk stopped near 900), numbered base to tip, with a fixed
    joint and a branch on the way: depth first, a link's child joints in file order."""
    n = 1500
    parts = [link("l0")] + [link(f"l{i}", 0.1, "0.05 0 0", diag=(1e-4, 1e-4, 1e-4))
                            for i in range(1, n + 1)]
    parts += [joint(f"j{i}", "fixed" if i == 700 else "revolute", f"l{i - 1}", f"l{i}",
                    xyz="0.1 0 0") for i in range(1, n + 1)]
    parts += [link("side", 0.2, diag=(1e-3, 1e-3, 1e-3)),
              joint("branch", "revolute", "l10", "side")]
    r = load_urdf(write(tmp_path, *parts))
    assert r.dof == n
    names = r.joint_names
    assert names[:10] == [f"j{i}" for i in range(1, 11)]
    assert names[10] == "j11" and "branch" in names and "j700" not in names
    assert r.joints[names.index("branch")].parent == names.index("j10")
    assert names.index("branch") > names.index(f"j{n}")      # after the whole subtree of j11
    parents = r.parents
    assert all(parents[i] < i for i in range(r.dof))
