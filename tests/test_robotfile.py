"""Robot files (robots/*.yaml, format in robots/README.md): what they mean, and that every mistake
is one clear line naming the file, the joint and the field."""
import builtins
import copy
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import lagdyn
from lagdyn import transforms as tf
from lagdyn.errors import RobotFileError
from lagdyn.io import ROBOTS_DIR, bundled
from lagdyn.robotfile import load_robot_file, robot_from_dict

README = ROBOTS_DIR / "README.md"

GOOD = {
    "name": "test-arm",
    "convention": "dh",
    "angles": "deg",
    "parameters": {"L1": 0.4, "m1": 1.5},
    "joints": [
        {"name": "shoulder", "type": "revolute", "theta": 0, "d": 0.1, "a": "L1", "alpha": -90,
         "limits": [-170, 170],
         "link": {"name": "upper", "mass": "2*m1", "com": ["-L1/2", 0, 0],
                  "inertia": {"ixx": 0.01, "iyy": 0.05, "izz": 0.05}}},
        {"name": "slider", "type": "prismatic", "theta": 0, "d": 0, "a": 0, "alpha": 0,
         "limits": [0, 0.5],
         "link": {"name": "rod", "mass": 0.5, "com": [0, 0, -0.1],
                  "inertia": [[0.002, 0, 0], [0, 0.002, 0], [0, 0, 0.0001]]}},
    ],
}


def good():
    return copy.deepcopy(GOOD)


def write(tmp_path, doc, name="robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc, sort_keys=False),
                    encoding="utf-8")
    return path


def error(tmp_path, doc) -> RobotFileError:
    """The RobotFileError of loading `doc`; it must name the file and fit on one line."""
    path = write(tmp_path, doc)
    with pytest.raises(RobotFileError) as info:
        load_robot_file(path)
    e = info.value
    assert e.file == str(path) and str(path) in str(e)
    assert "\n" not in str(e)
    return e


def check(e: RobotFileError, where: str, *words: str):
    assert e.where == where, str(e)
    for w in words:
        assert w in e.message, str(e)


def test_good_file_loads(tmp_path):
    r = load_robot_file(write(tmp_path, good()))
    assert r.name == "test-arm" and r.dof == 2 and r.kind == "dh"
    assert r.joint_names == ["shoulder", "slider"]
    assert [l.name for l in r.links] == ["upper", "rod"]
    assert r.warnings == []


# -- unknown, missing and mistyped fields ----------------------------------------------------

@pytest.mark.parametrize("edit, where", [
    (lambda d: d.update(colour="red"), "colour"),
    (lambda d: d["joints"][0].update(lenght=1), "joint 'shoulder'.lenght"),
    (lambda d: d["joints"][1]["link"].update(mas=1), "joint 'slider'.link.mas"),
    (lambda d: d["joints"][0]["link"]["inertia"].update(iyx=0), "joint 'shoulder'.link.inertia.iyx"),
    (lambda d: d.update(base={"xyz": [0, 0, 0], "rot": [0, 0, 0]}), "base.rot"),
])
def test_unknown_field(tmp_path, edit, where):
    doc = good()
    edit(doc)
    check(error(tmp_path, doc), where, "unknown field", "expected one of" if "inertia" not in where
          else "expected ixx")


def test_unknown_field_of_an_unnamed_joint_names_its_index(tmp_path):
    doc = good()
    del doc["joints"][1]["name"]
    doc["joints"][1]["offset"] = 0
    check(error(tmp_path, doc), "joints[1].offset", "unknown field")


@pytest.mark.parametrize("edit, where, field", [
    (lambda d: d.pop("name"), "", "'name'"),
    (lambda d: d.pop("joints"), "", "'joints'"),
    (lambda d: d["joints"][0].pop("type"), "joint 'shoulder'", "'type'"),
    (lambda d: d["joints"][1].pop("link"), "joint 'slider'", "'link'"),
    (lambda d: d["joints"][1]["link"].pop("mass"), "joint 'slider'.link", "'mass'"),
])
def test_missing_required_field(tmp_path, edit, where, field):
    doc = good()
    edit(doc)
    check(error(tmp_path, doc), where, "missing required field", field)


@pytest.mark.parametrize("edit, where, words", [
    (lambda d: d["joints"][0]["link"].update(mass=[1]), "joint 'shoulder'.link.mass", ["number", "list"]),
    (lambda d: d["joints"][0]["link"].update(mass=True), "joint 'shoulder'.link.mass", ["number", "True"]),
    (lambda d: d["joints"][0]["link"].update(mass=None), "joint 'shoulder'.link.mass", ["number", "None"]),
    (lambda d: d["joints"][0]["link"].update(mass="heavy"), "joint 'shoulder'.link.mass", ["unknown name 'heavy'"]),
    (lambda d: d["joints"][0]["link"].update(com=3), "joint 'shoulder'.link.com", ["list of 3 numbers"]),
    (lambda d: d["joints"][0]["link"].update(com=[1, 2]), "joint 'shoulder'.link.com", ["list of 3 numbers"]),
    (lambda d: d["joints"][0]["link"].update(com=[1, "x", 3]), "joint 'shoulder'.link.com[1]", ["unknown name 'x'"]),
    (lambda d: d["joints"][0]["link"].update(inertia="big"), "joint 'shoulder'.link.inertia", ["3x3 matrix"]),
    (lambda d: d["joints"][1]["link"].update(inertia=[[1, 0], [0, 1]]), "joint 'slider'.link.inertia", ["3x3 matrix"]),
    (lambda d: d["joints"][1]["link"].update(inertia=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]),
     "joint 'slider'.link.inertia", ["symmetric"]),
    (lambda d: d["joints"][0].update(link=5), "joint 'shoulder'.link", ["mapping", "int"]),
    (lambda d: d["joints"][0]["link"].update(name=7), "joint 'shoulder'.link.name", ["non-empty string"]),
    (lambda d: d["joints"][0].update(type="spherical"), "joint 'shoulder'.type", ["'revolute' or 'prismatic'"]),
    (lambda d: d["joints"][0].update(limits=1), "joint 'shoulder'.limits", ["list of 2 numbers"]),
    (lambda d: d["joints"][0].update(limits=[-1, 0, 1]), "joint 'shoulder'.limits", ["list of 2 numbers"]),
    (lambda d: d["joints"][0].update(name=5), "joints[0].name", ["non-empty string", "5"]),
    (lambda d: d["joints"][0].update(name=""), "joints[0].name", ["non-empty string"]),
    (lambda d: d.update(joints={"a": 1}), "joints", ["non-empty list"]),
    (lambda d: d.update(joints=[]), "joints", ["non-empty list"]),
    (lambda d: d["joints"].append("elbow"), "joints[2]", ["mapping", "str"]),
    (lambda d: d.update(name=5), "name", ["non-empty string"]),
    (lambda d: d.update(gravity=[0, -9.81]), "gravity", ["list of 3 numbers"]),
    (lambda d: d.update(base=5), "base", ["mapping"]),
    (lambda d: d.update(base={"xyz": [0, 0]}), "base.xyz", ["list of 3 numbers"]),
    (lambda d: d.update(parameters=[1, 2]), "parameters", ["mapping"]),
    (lambda d: d.update(parameters={"2x": 1}), "parameters.2x", ["identifier"]),
    (lambda d: d.update(parameters={"lambda": 1}), "parameters.lambda", ["identifier"]),
    (lambda d: d.update(parameters={"pi": 3}), "parameters.pi", ["built-in"]),
    (lambda d: d.update(parameters={"sqrt": 3}), "parameters.sqrt", ["built-in"]),
    (lambda d: d.update(allow_nonphysical="maybe"), "allow_nonphysical", ["true or false"]),
])
def test_wrong_type(tmp_path, edit, where, words):
    doc = good()
    edit(doc)
    check(error(tmp_path, doc), where, *words)


def test_top_level_must_be_a_mapping(tmp_path):
    check(error(tmp_path, "- 1\n- 2\n"), "", "mapping", "list")


# -- physical consistency -------------------------------------------------------------------------

def test_negative_mass(tmp_path):
    doc = good()
    doc["joints"][1]["link"]["mass"] = -0.5
    check(error(tmp_path, doc), "joint 'slider'.link.mass", ">= 0", "-0.5")


def test_negative_mass_in_pseudo_inertia(tmp_path):
    doc = good()
    doc["joints"][1]["link"] = {"pseudo_inertia": np.diag([0.1, 0.1, 0.1, -1.0]).tolist()}
    check(error(tmp_path, doc), "joint 'slider'.link.pseudo_inertia", "mass", ">= 0")


def test_inertia_not_positive_semidefinite(tmp_path):
    doc = good()
    doc["joints"][0]["link"]["inertia"] = {"ixx": 0.05, "iyy": 0.05, "izz": -0.01}
    check(error(tmp_path, doc), "joint 'shoulder'.link", "inertia is not positive semidefinite",
          "allow_nonphysical")


def test_inertia_breaks_triangle_inequality(tmp_path):
    doc = good()
    doc["joints"][0]["link"]["inertia"] = {"ixx": 0.01, "iyy": 0.02, "izz": 0.05}
    check(error(tmp_path, doc), "joint 'shoulder'.link", "triangle inequality", "allow_nonphysical")


def test_inertia_off_diagonal_breaks_positivity(tmp_path):
    """Principal moments, not the diagonal: diag (1, 1, 1) with ixy = 1.5 has a moment -0.5."""
    doc = good()
    doc["joints"][0]["link"]["inertia"] = {"ixx": 1, "iyy": 1, "izz": 1, "ixy": 1.5}
    check(error(tmp_path, doc), "joint 'shoulder'.link", "not positive semidefinite")


def test_massless_link_with_inertia(tmp_path):
    doc = good()
    doc["joints"][0]["link"]["mass"] = 0
    check(error(tmp_path, doc), "joint 'shoulder'.link", "massless")


def test_pseudo_inertia_not_positive_semidefinite(tmp_path):
    doc = good()
    # ∫x² dm = -0.01 is impossible; the mass (J44) is fine
    doc["joints"][1]["link"] = {"pseudo_inertia": np.diag([-0.01, 0.02, 0.02, 1.0]).tolist()}
    check(error(tmp_path, doc), "joint 'slider'.link", "pseudo_inertia is not positive semidefinite")


def test_pseudo_inertia_not_symmetric(tmp_path):
    doc = good()
    J = np.diag([0.01, 0.02, 0.02, 1.0])
    J[0, 3] = 0.1
    doc["joints"][1]["link"] = {"pseudo_inertia": J.tolist()}
    check(error(tmp_path, doc), "joint 'slider'.link.pseudo_inertia", "symmetric")


def test_pseudo_inertia_and_mass_together(tmp_path):
    doc = good()
    doc["joints"][1]["link"]["pseudo_inertia"] = np.eye(4).tolist()
    check(error(tmp_path, doc), "joint 'slider'.link", "either pseudo_inertia or mass")


def test_allow_nonphysical_accepts_and_warns(tmp_path):
    doc = good()
    doc["allow_nonphysical"] = True
    doc["joints"][0]["link"]["inertia"] = {"ixx": 0.01, "iyy": 0.02, "izz": 0.05}
    doc["joints"][1]["link"] = {"pseudo_inertia": np.diag([-0.01, 0.02, 0.02, 1.0]).tolist()}
    r = load_robot_file(write(tmp_path, doc))
    assert len(r.warnings) == 2
    assert "joint 'shoulder'.link" in r.warnings[0] and "triangle inequality" in r.warnings[0]
    assert "joint 'slider'.link" in r.warnings[1] and "pseudo_inertia" in r.warnings[1]
    np.testing.assert_allclose(r.links[0].inertia, np.diag([0.01, 0.02, 0.05]))


def test_pseudo_inertia_is_the_same_body_as_mass_com_inertia(tmp_path):
    """J = [[½ tr(I_o) 1 - I_o, m c], [m cᵀ, m]] (course L5), I_o = I_c + m (|c|² 1 - c cᵀ)."""
    m, c = 0.5, np.array([0.02, -0.01, -0.1])
    I_c = np.array([[0.002, 0.0001, 0], [0.0001, 0.002, 0], [0, 0, 0.0005]])
    I_o = I_c + m * (c @ c * np.eye(3) - np.outer(c, c))
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(I_o) * np.eye(3) - I_o
    J[:3, 3] = J[3, :3] = m * c
    J[3, 3] = m
    a, b = good(), good()
    a["joints"][1]["link"] = {"mass": m, "com": c.tolist(), "inertia": I_c.tolist()}
    b["joints"][1]["link"] = {"pseudo_inertia": J.tolist()}
    ra, rb = robot_from_dict(a), robot_from_dict(b)
    np.testing.assert_allclose(rb.links[1].mass, m)
    np.testing.assert_allclose(rb.links[1].com, c, atol=1e-15)
    np.testing.assert_allclose(rb.links[1].inertia, I_c, atol=1e-15)
    np.testing.assert_allclose(ra.links[1].J, J, atol=1e-15)
    q = [0.3, 0.2]
    np.testing.assert_allclose(ra.mass_matrix(q), rb.mass_matrix(q), atol=1e-14)


# -- numbers and expressions ----------------------------------------------------------------------

@pytest.mark.parametrize("text, where", [
    ("    mass: .nan\n", "joint 'shoulder'.link.mass"),
    ("    mass: .inf\n", "joint 'shoulder'.link.mass"),
    ("    mass: -.inf\n", "joint 'shoulder'.link.mass"),
    ("    mass: '1e400'\n", "joint 'shoulder'.link.mass"),
    ("    mass: 1.0e400\n", "joint 'shoulder'.link.mass"),
])
def test_not_finite(tmp_path, text, where):
    doc = ("name: x\njoints:\n- name: shoulder\n  type: revolute\n  link:\n" + text)
    check(error(tmp_path, doc), where, "finite")


def test_not_finite_in_a_list(tmp_path):
    doc = good()
    doc["gravity"] = [0, 0, float("-inf")]
    check(error(tmp_path, doc), "gravity[2]", "finite")


@pytest.mark.parametrize("expr, words", [
    ("L2 / 2", ["unknown name 'L2'"]),
    ("__import__('os').getcwd()", ["not an allowed function"]),
    ("__import__('os')", ["'__import__' is not an allowed function"]),
    ("math.pi", ["attribute access"]),
    ("().__class__", ["attribute access"]),
    ("open('x')", ["'open' is not an allowed function"]),
    ("exp(1)", ["'exp' is not an allowed function", "sqrt"]),
    ("sqrt(2, 3)", ["exactly one argument"]),
    ("[1, 2][0]", ["other than numbers"]),
    ("1 if L1 else 2", ["other than numbers"]),
    ("lambda: 1", ["other than numbers"]),
    ("'a' * 3", ["not a number"]),
    ("L1 +", ["not an arithmetic expression"]),
    ("1 / 0", ["division by zero"]),
    ("10 ** 400", ["overflows"]),
    ("(10 ** 99) ** 100", ["overflows"]),
    ("(-8) ** (1/3)", ["no real value"]),
    ("sqrt(-1)", ["cannot evaluate", "domain"]),
    ("1" + " + 1" * 300, ["too long"]),
])
def test_bad_expression(tmp_path, expr, words):
    doc = good()
    doc["joints"][0]["link"]["com"][0] = expr
    check(error(tmp_path, doc), "joint 'shoulder'.link.com[0]", *words)


def test_expressions_evaluate_right(tmp_path):
    doc = good()
    doc["angles"] = "rad"
    doc["joints"][0]["alpha"] = "-pi/2"
    doc["joints"][0]["limits"] = ["-pi", "pi/2"]
    r = load_robot_file(write(tmp_path, doc))
    assert r.links[0].mass == 2 * 1.5                       # 2*m1
    assert r.links[0].com[0] == -0.4 / 2                    # -L1/2
    assert r.joints[0].dh["a"] == 0.4                       # L1
    assert r.joints[0].dh["alpha"] == -math.pi / 2          # -pi/2
    assert r.joints[0].limits == (-math.pi, math.pi / 2)
    np.testing.assert_allclose(r.joints[0].post, tf.trans(z=0.1) @ tf.trans(x=0.4) @ tf.rot_x(-math.pi / 2))


def test_parameters_may_use_earlier_ones_only(tmp_path):
    doc = good()
    doc["parameters"] = {"L1": 0.4, "m1": 1.5, "half": "L1/2", "rod": "sqrt(half**2 + 0.3**2)"}
    r = load_robot_file(write(tmp_path, doc))
    assert r.parameters["half"] == 0.2 and r.parameters["rod"] == pytest.approx(math.hypot(0.2, 0.3))
    doc["parameters"] = {"half": "L1/2", "L1": 0.4, "m1": 1.5}
    check(error(tmp_path, doc), "parameters.half", "unknown name 'L1'")


def test_eval_is_never_used(tmp_path, monkeypatch):
    """Expressions are walked with `ast`: loading works with eval and exec gone, and a hostile
    expression is refused before anything runs."""
    def forbidden(*args, **kwargs):
        raise AssertionError("eval/exec called")
    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    assert load_robot_file(write(tmp_path, good())).links[0].mass == 3.0
    marker = tmp_path / "pwned"
    doc = good()
    doc["joints"][0]["link"]["mass"] = f"__import__('pathlib').Path({str(marker)!r}).touch()"
    check(error(tmp_path, doc), "joint 'shoulder'.link.mass", "not an allowed function")
    assert not marker.exists()


# -- YAML, files, names ---------------------------------------------------------------------------

def test_bad_yaml(tmp_path):
    e = error(tmp_path, "name: x\njoints: [\n  {type: revolute\n")
    assert e.where.startswith("line ") and "not valid YAML" in e.message


def test_duplicate_yaml_key(tmp_path):
    text = yaml.safe_dump(good(), sort_keys=False).replace("  link:\n    name: upper\n    mass: 2*m1\n",
                                                           "  link:\n    name: upper\n    mass: 2*m1\n    mass: 9\n")
    assert "mass: 9" in text
    e = error(tmp_path, text)
    assert e.where.startswith("line ") and "duplicate key 'mass'" in e.message


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n"])
def test_empty_file(tmp_path, text):
    check(error(tmp_path, text), "", "empty")


def test_not_utf8(tmp_path):
    path = tmp_path / "robot.yaml"
    path.write_bytes(b"name: caf\xe9\njoints: []\n")
    with pytest.raises(RobotFileError) as e:
        load_robot_file(path)
    assert str(path) in str(e.value) and "UTF-8" in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(RobotFileError) as e:
        load_robot_file(tmp_path / "nothere.yaml")
    assert "nothere.yaml" in str(e.value) and "cannot read" in str(e.value)


def test_duplicate_joint_names(tmp_path):
    doc = good()
    doc["joints"][1]["name"] = "shoulder"
    check(error(tmp_path, doc), "joints[1].name", "duplicate joint name 'shoulder'")


@pytest.mark.parametrize("joint, limits", [(0, [90, 90]), (0, [90, -90]), (1, [0.5, 0.1])])
def test_limits_lower_not_below_upper(tmp_path, joint, limits):
    doc = good()
    doc["joints"][joint]["limits"] = limits
    name = doc["joints"][joint]["name"]
    check(error(tmp_path, doc), f"joint '{name}'.limits", "lower < upper")


@pytest.mark.parametrize("field, value, words", [
    ("convention", "craig", ["'dh' or 'mdh'", "craig"]),
    ("convention", "DH", ["'dh' or 'mdh'"]),
    ("angles", "degrees", ["'deg' or 'rad'", "degrees"]),
    ("angles", "grad", ["'deg' or 'rad'"]),
])
def test_unknown_convention_or_angles(tmp_path, field, value, words):
    doc = good()
    doc[field] = value
    check(error(tmp_path, doc), field, *words)


# -- meaning of the fields ------------------------------------------------------------------------

def test_degrees_and_radians_give_the_same_robot(tmp_path):
    deg = good()
    deg["base"] = {"xyz": [0.1, 0, 0.2], "rpy": [10, -20, 30]}
    deg["joints"][0]["theta"] = 15
    rad = copy.deepcopy(deg)
    rad["angles"] = "rad"
    rad["base"]["rpy"] = ["radians(10)", "radians(-20)", "radians(30)"]
    rad["joints"][0].update(theta="15*pi/180", alpha="-pi/2", limits=["-170*pi/180", "170*pi/180"])
    rad["joints"][1]["limits"] = [0, 0.5]            # prismatic limits are metres in both
    rd, rr = robot_from_dict(deg), robot_from_dict(rad)
    np.testing.assert_allclose(rd.limits, rr.limits, atol=1e-15)
    np.testing.assert_allclose(rd.base, rr.base, atol=1e-15)
    for q in rd.sample(3, seed=0):
        np.testing.assert_allclose(rd.forward_kinematics(q), rr.forward_kinematics(q), atol=1e-15)
        np.testing.assert_allclose(rd.mass_matrix(q), rr.mass_matrix(q), atol=1e-14)
        np.testing.assert_allclose(rd.gravity(q), rr.gravity(q), atol=1e-13)


def test_defaults(tmp_path):
    doc = {"name": "bare", "joints": [{"type": "revolute", "link": {"mass": 1.0}},
                                      {"type": "prismatic", "link": {"mass": 1.0}}]}
    r = robot_from_dict(doc)
    assert r.kind == "dh" and r.joint_names == ["joint1", "joint2"]
    assert [l.name for l in r.links] == ["link_joint1", "link_joint2"]
    assert r.limits.tolist() == [[-math.pi, math.pi], [0.0, 1.0]]
    assert r.g.tolist() == [0, 0, -9.81]
    np.testing.assert_array_equal(r.base, np.eye(4))
    np.testing.assert_array_equal(r.links[0].com, np.zeros(3))
    np.testing.assert_array_equal(r.links[0].inertia, np.zeros((3, 3)))


def _readme_A(convention, kind, q, theta, d, a, alpha):
    """^{i-1}A_i as written in robots/README.md (q adds to θ for revolute, to d for prismatic)."""
    th, dd = (theta + q, d) if kind == "revolute" else (theta, d + q)
    ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
    if convention == "dh":
        return np.array([[ct, -ca * st, sa * st, a * ct], [st, ca * ct, -sa * ct, a * st],
                         [0, sa, ca, dd], [0, 0, 0, 1]])
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * dd],
                     [st * sa, ct * sa, ca, ca * dd], [0, 0, 0, 1]])


@pytest.mark.parametrize("convention", ["dh", "mdh"])
@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_joint_transform_is_the_documented_formula(convention, kind):
    theta, d, a, alpha = 0.3, 0.25, -0.4, 1.1
    doc = {"name": "one", "convention": convention,
           "joints": [{"type": kind, "theta": theta, "d": d, "a": a, "alpha": alpha,
                       "limits": [-2, 2], "link": {"mass": 1.0}}]}
    joint = robot_from_dict(doc).joints[0]
    for q in (-1.3, 0.0, 0.7):
        np.testing.assert_allclose(joint.A(q), _readme_A(convention, kind, q, theta, d, a, alpha),
                                   atol=1e-15)


def test_gravity_is_in_frame_0_and_base_places_the_first_frame():
    """Turning the base and gravity together changes nothing; turning only the base does."""
    pend = yaml.safe_load(bundled()["pendulum"].read_text(encoding="utf-8"))
    R = tf.rot_x(0.7) @ tf.rot_z(-0.4)
    turned = copy.deepcopy(pend)
    turned["base"] = {"xyz": [0.3, -0.2, 1.0], "rpy": rpy_of(R[:3, :3])}
    turned["gravity"] = (R[:3, :3] @ np.array([0, -9.81, 0])).tolist()
    only_base = copy.deepcopy(turned)
    only_base["gravity"] = [0, -9.81, 0]
    a, b, c = robot_from_dict(pend), robot_from_dict(turned), robot_from_dict(only_base)
    for th in (-1.0, 0.2, 2.0):
        np.testing.assert_allclose(b.gravity([th]), a.gravity([th]), atol=1e-12)
        np.testing.assert_allclose(b.forward_kinematics([th])[0], b.base @ a.forward_kinematics([th])[0],
                                   atol=1e-12)
    assert abs(c.gravity([0.2])[0] - a.gravity([0.2])[0]) > 0.1


def rpy_of(R):
    """Roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return [math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0])]


# -- robots/README.md ---------------------------------------------------------------------------

def test_readme_example_loads(tmp_path):
    blocks = re.findall(r"```yaml\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "robots/README.md has no yaml example"
    r = load_robot_file(write(tmp_path, blocks[0]))
    assert r.dof >= 2 and r.warnings == []


def test_readme_lists_every_bundled_robot():
    text = README.read_text(encoding="utf-8")
    for name, path in bundled().items():
        assert f"`{name}`" in text, f"robots/README.md does not list {name}"
        kind = yaml.safe_load(path.read_text(encoding="utf-8")).get("convention", "dh")
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}`"))
        assert f"| {kind} |" in row and f"| {lagdyn.load(name).dof} |" in row, row


# -- the command line -----------------------------------------------------------------------------

@pytest.mark.parametrize("doc, words", [
    ("name: x\njoints: [\n", ["not valid YAML"]),
    ("name: x\ncolour: red\njoints: []\n", ["colour", "unknown field"]),
    ("name: x\njoints:\n- {name: j, type: revolute, link: {mass: 'm1*2'}}\n",
     ["joint 'j'.link.mass", "unknown name 'm1'"]),
])
def test_cli_show_bad_file_is_one_line_and_exit_2(tmp_path, doc, words):
    path = write(tmp_path, doc, "bad.yaml")
    p = subprocess.run([sys.executable, "-m", "lagdyn", "show", str(path)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr and str(path) in lines[0]
    for w in words:
        assert w in lines[0]
    assert p.stdout == ""


@pytest.mark.parametrize("argv, words", [
    (["show", "--seed", "-1"], ["--seed", "at least 0"]),
    (["show", "--seed", "1" * 40], ["--seed", "whole number"]),
    (["show", "--q", "nan", "0"], ["--q", "finite"]),
    (["show", "course_rp", "--q", "1", "2", "3"], ["--q: expected 2 values"]),
])
def test_cli_bad_options_are_one_line_and_exit_2(argv, words):
    p = subprocess.run([sys.executable, "-m", "lagdyn", *argv], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    for w in words:
        assert w in lines[0], p.stderr


# -- hostile files: refused in one line, never a traceback or a hang (robots/README.md, Limits) ---

def _bomb(levels=9, width=10):
    return "[" + ", ".join(f"&b{i} [" + ", ".join([f"*b{i - 1}" if i else "lol"] * width) + "]"
                           for i in range(levels)) + "]"


PENDULUM = (ROBOTS_DIR / "pendulum.yaml").read_text(encoding="utf-8")


@pytest.mark.parametrize("text, where, words", [
    (PENDULUM.replace("M: 1.2", "M: " + "9" * 400), "line 8", ["integer of 400 digits"]),
    (PENDULUM.replace("M: 1.2", "M: " + "9" * 5000), "line 8", ["integer of 5000 digits"]),
    (PENDULUM.replace("M: 1.2", "M: 0x" + "f" * 5000), "line 8", ["digits"]),
    (PENDULUM.replace("M: 1.2", "M: '" + "9" * 400 + "'"), "parameters.M", ["overflows"]),
    (PENDULUM.replace("M: 1.2", "M: 1" + "0" * 29), "joint 'theta'.link.mass", ["exceeds 1e+12"]),
    (PENDULUM + "notes: " + "[" * 5000 + "]" * 5000 + "\n", "line 17", ["nesting depth"]),
    (PENDULUM.replace("name: pendulum", "name: " + _bomb()), "line 4", ["aliases are expanded"]),
    (PENDULUM.replace("mass: M", "mass: " + _bomb()), "line 16", ["aliases are expanded"]),
    (PENDULUM.replace("mass: M", "mass: " + _bomb(5, 4)), "joint 'theta'.link.mass",
     ["expected a number, got list"]),
    (PENDULUM.replace("mass: M", "mass: &r [*r]"), "line 16", ["recursive alias"]),
    (PENDULUM.replace("mass: M", "mass: 1.0e+200"), "joint 'theta'.link.mass", ["1e+200", "Limits"]),
    (PENDULUM.replace("mass: M", "mass: 1.0e+308"), "joint 'theta'.link.mass", ["exceeds"]),
    (PENDULUM.replace("[L, 0, 0]", "[1.0e+308, 0, 0]"), "joint 'theta'.link.com[0]", ["exceeds"]),
    (PENDULUM.replace("[0, -9.81, 0]", "[0, -1.0e+308, 0]"), "gravity[1]", ["exceeds"]),
    (PENDULUM.replace("M: 1.2", "M: 1.0e+300").replace("mass: M", "mass: M/1e290"), "", []),
    (PENDULUM.replace("type: revolute", "type: prismatic\n    limits: [-1.0e+308, 1.0e+308]"),
     "joint 'theta'.limits[0]", ["exceeds"]),
    (PENDULUM.replace("mass: M", "mass: true"), "joint 'theta'.link.mass", ["got True"]),
    (PENDULUM.replace("mass: M", "mass: null"), "joint 'theta'.link.mass", ["got None"]),
    (PENDULUM.replace("mass: M", "mass: '1+2j'"), "joint 'theta'.link.mass", ["1+2j"]),
    (PENDULUM.replace("d: 0", "d: [0]"), "joint 'theta'.d", ["got list"]),
    (PENDULUM.replace("mass: M", "mass: 2001-12-14"), "joint 'theta'.link.mass", ["got date"]),
    (PENDULUM.replace("name: pendulum", "name: " + "x" * 100_000 + "\n" + "y" * 1000 + ": 1"),
     "y" * 77 + "...", ["unknown field"]),
    ("name: x\njoints: &j [{type: revolute, link: {mass: 1}}, *j]\n", "line 2", ["recursive"]),
])
def test_hostile_values_are_refused_in_one_bounded_line(tmp_path, text, where, words):
    if not where:                       # a parameter may be large; the fields made of it are bounded
        r = load_robot_file(write(tmp_path, text))
        assert r.links[0].mass == pytest.approx(1e10)
        return
    e = error(tmp_path, text)
    check(e, where, *words)
    assert len(str(e)) < 300 + len(str(tmp_path))


def test_file_too_large(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(PENDULUM + "# " + "x" * (5 * 2 ** 20) + "\n", encoding="utf-8")
    e = error(tmp_path, path.read_text())
    assert "larger than 4 MiB" in e.message


def test_ten_thousand_joints_are_refused_beyond_the_bound(tmp_path):
    row = "  - {type: revolute, link: {mass: 1}}\n"
    e = error(tmp_path, "name: x\njoints:\n" + row * 10_001)
    check(e, "joints", "at most 10000")


# -- the one reader: the content both models are built from -------------------------------------

def test_content_keeps_exact_expressions(tmp_path):
    from lagdyn.robotfile import content_of
    robot = load_robot_file(write(tmp_path, good()))
    content = content_of(robot)
    assert content is not None and content.degrees and content.convention == "dh"
    row = content.joints[0]
    assert ast_text(row.a.tree) == "L1" and row.a.value == 0.4
    assert ast_text(row.link.com[0].tree) == "-L1 / 2" and row.link.com[0].value == -0.2
    assert row.alpha.value == -90                 # as written; the unit is applied when built
    assert row.link.inertia[0][1].value == 0 and content.joints[1].link.inertia[2][2].value == 1e-4
    assert robot_from_dict(good()).parameters == {k: v.value for k, v in content.parameters.items()}


def ast_text(tree):
    import ast
    return ast.unparse(tree)
