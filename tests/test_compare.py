"""reference.compare and `lagdyn compare`: two descriptions of one robot, and where they differ.

Every expectation comes from what was planted or from the robot files' own notes, never from a
stored run: a planted difference must be found, named, and ranked first."""
from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, given, settings, strategies as st

import lagdyn
from lagdyn import regressor as reg
from lagdyn import transforms as tf
from lagdyn.errors import RobotFileError
from lagdyn.export import to_urdf
from reference.compare import DIFFERENT, SAME_DYNAMICS, SAME_ROBOT, compare, validate

from conftest import robot

SAMPLES = 60
ROOT = Path(__file__).resolve().parents[1]


def variant(r, joints=None, links=None, **fields):
    """A modified copy (robots are not mutated in place)."""
    js = [dataclasses.replace(j, **(joints or {}).get(i, {})) for i, j in enumerate(r.joints)]
    ls = [dataclasses.replace(l, **(links or {}).get(i, {})) for i, l in enumerate(r.links)]
    kw = dict(name=r.name + "-variant", joints=js, links=ls, g=r.g, base=r.base, source=r.source, kind=r.kind)
    kw.update(fields)
    return lagdyn.Robot(**kw)


def run(a, b, **kw):
    c = compare(a, b, samples=kw.pop("samples", SAMPLES), **kw)
    validate(c.data)
    return c


def changing(c):
    return [d for d in c.data["differences"] if d["changes_tau"]]


# -- PUMA 560: standard DH (Corke) vs modified DH (Armstrong, Khatib & Burdick) --------------

def test_puma_dh_vs_mdh_finds_the_four_numbers_the_sources_disagree_on():
    """The files' headers: same arm at q_mdh = q_dh + (π, π, π, 0, 0, 0), but the sources differ in
    d3, d4, the link-3 centre of mass and the side of the link-4 centre of mass. Those four, and
    nothing else, must come out, the 19 mm + 19 mm of link 4 first."""
    c = run("puma560", "puma560_mdh")
    d = c.data
    assert d["verdict"]["status"] == DIFFERENT and not c.same_dynamics
    np.testing.assert_allclose(np.abs(d["match"]["offset"]), [np.pi, np.pi, np.pi, 0, 0, 0], atol=1e-9)
    assert d["match"]["sign"] == [1] * 6
    found = {(x["kind"], x["name"]) for x in changing(c)}
    assert found == {("com", "link4"), ("placement", "wrist_pitch"),       # link-4 COM side; d4 moves axis 5
                     ("com", "link3"), ("placement", "wrist_roll")}        # link-3 COM; d3 moves axis 4
    top = changing(c)[0]
    assert (top["kind"], top["name"], top["rank"]) == ("com", "link4", 1)
    byname = {x["name"]: x for x in changing(c)}
    assert byname["wrist_pitch"]["delta"] == pytest.approx(0.4331 - 0.4318, abs=1e-9)   # d4
    assert byname["wrist_roll"]["delta"] == pytest.approx(0.1501 - 0.15005, abs=1e-9)   # d2 + d3 vs d3
    assert d["kinematics"]["first_difference"]["joint"] == "wrist_roll"


def test_puma_dh_with_akb_numbers_has_the_same_dynamics(tmp_path):
    """puma560.yaml with the four numbers set to AKB's: the same dynamics, described differently
    (three joints' zeros half a turn apart; DH and MDH link frames)."""
    text = (ROOT / "robots" / "puma560.yaml").read_text()
    for old, new in (("d3: 0.15005", "d3: 0.1501"), ("d4: 0.4318 ", "d4: 0.4331 "),
                     ("com: [-0.0203, -0.0141, 0.070]", "com: [-0.0203, -0.014, 0.070]"),
                     ("com: [0, 0.019, 0]", "com: [0, -0.019, 0]")):
        assert old in text
        text = text.replace(old, new)
    f = tmp_path / "puma560_akb_numbers.yaml"
    f.write_text(text)
    c = run(str(f), "puma560_mdh")
    assert c.data["verdict"]["status"] == SAME_DYNAMICS and c.same_dynamics
    assert changing(c) == []
    offsets = [x for x in c.data["differences"] if x["kind"] == "offset"]
    assert sorted(x["name"] for x in offsets) == ["elbow", "shoulder", "waist"]
    assert c.data["dynamics"]["overall"]["tau"] < 1e-12


# -- a robot against its own exports ---------------------------------------------------------

@pytest.mark.parametrize("name", ["puma560", "course_rp", "pelican", "panda", "ur5"])
def test_robot_against_its_own_urdf_export_is_the_same_robot(name, tmp_path):
    from lagdyn.urdf import load_urdf
    r = robot(name)
    f = tmp_path / f"{name}.urdf"
    f.write_text(to_urdf(r))
    c = run(r, load_urdf(f, gravity=r.g))        # a URDF carries no gravity: give it the file's
    assert c.data["verdict"]["status"] == SAME_ROBOT, c.data["verdict"]["text"]
    assert c.data["differences"] == []


def test_a_urdf_export_read_with_the_default_gravity_differs_in_gravity(tmp_path):
    """pelican.yaml's gravity is +x (its frame 0 is turned); URDF has no gravity, a reader assumes
    −z: the comparison must say so, and not blame an axis or a link."""
    r = robot("pelican")
    f = tmp_path / "pelican.urdf"
    f.write_text(to_urdf(r))
    c = run(r, str(f))
    top = c.data["differences"][0]
    assert c.data["verdict"]["status"] == DIFFERENT
    assert (top["kind"], top["rank"]) == ("gravity", 1)
    assert [d["kind"] for d in changing(c)] == ["gravity"]


@pytest.mark.parametrize("name", ["puma560", "panda"])
def test_robot_against_its_own_mjcf_export_is_the_same_robot(name, tmp_path):
    from lagdyn.export import to_mjcf
    r = robot(name)
    f = tmp_path / f"{name}.xml"
    f.write_text(to_mjcf(r))
    try:
        b = lagdyn.load(str(f))
    except RobotFileError as e:
        pytest.skip(f"this tree has no MJCF reader yet ({e})")
    c = run(r, b)
    assert c.data["verdict"]["status"] == SAME_ROBOT, c.data["verdict"]["text"]


# -- planted differences: found, named, ranked first ------------------------------------------

def _perpendicular(axis):
    p = np.cross(axis, [1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.cross(axis, [0, 1.0, 0])
    return p / np.linalg.norm(p)


def plant(r, what, k=2):
    j, l = r.joints, r.links
    c, m = l[k].com, l[k].mass
    if what == "theta offset":              # a DH θ (a URDF zero): frame k turned by 0.3 rad
        if r.kind == "urdf":
            return variant(r, joints={k: {"pre": j[k].pre @ tf.motion("revolute", j[k].axis, 0.3)}})
        return variant(r, joints={k: {"post": tf.rot_z(0.3) @ j[k].post}})
    if what == "flipped axis":
        return variant(r, joints={k: {"axis": -np.asarray(j[k].axis)}})
    if what == "link length":               # 5 cm more between axis k and axis k+1
        if r.kind == "urdf":
            t = 0.05 * _perpendicular(j[k + 1].axis)
            return variant(r, joints={k + 1: {"pre": j[k + 1].pre @ tf.trans(*t)}})
        return variant(r, joints={k: {"post": j[k].post @ tf.trans(0.05, 0, 0)}})   # DH a_k
    if what == "com in the wrong frame":    # written in the parent's frame, read in its own
        return variant(r, links={k: {"com": (j[k].A(0.0) @ np.r_[c, 1.0])[:3]}})
    if what == "inertia about the wrong point":     # about the frame origin, read as about the COM
        return variant(r, links={k: {"inertia": l[k].inertia + m * (c @ c * np.eye(3) - np.outer(c, c))}})
    if what == "swapped masses":
        return variant(r, links={k - 1: {"mass": l[k].mass}, k: {"mass": l[k - 1].mass}})
    raise ValueError(what)


EXPECTED = {   # what -> (kind of the first difference, its name: joint or link k)
    "flipped axis": ("sign", "joint"),
    "com in the wrong frame": ("com", "link"),
    "inertia about the wrong point": ("inertia", "link"),
}


@pytest.mark.parametrize("name", ["puma560", "panda"])
@pytest.mark.parametrize("what", ["theta offset", "flipped axis", "link length", "com in the wrong frame",
                                  "inertia about the wrong point", "swapped masses"])
def test_planted_difference_is_found_named_and_first(name, what):
    r = robot(name)
    k = 2
    B = plant(r, what, k)
    c = run(r, B)
    d = c.data
    top = d["differences"][0]
    assert top["rank"] == 1
    joint, link = r.joint_names, [x.name for x in r.links]
    if what == "theta offset":              # allowed and reported: same dynamics, the zero differs
        assert d["verdict"]["status"] == SAME_DYNAMICS
        assert (top["kind"], top["name"]) == ("offset", joint[k])
        assert top["delta"] == pytest.approx(-0.3, abs=1e-9)          # q_B = q_A − 0.3
        assert changing(c) == []
        return
    assert d["verdict"]["status"] == DIFFERENT and not c.same_dynamics
    assert top["changes_tau"]
    if what == "link length":
        if r.kind == "urdf":                # the next joint's origin moved
            assert (top["kind"], top["name"]) == ("placement", joint[k + 1])
        else:                               # a DH a_k moves frame k: axis k+1 and link k's COM together
            assert (top["kind"], top["name"]) == ("link length", link[k])
        assert top["delta"] == pytest.approx(0.05, abs=1e-9)
    elif what == "swapped masses":
        assert top["kind"] == "mass swap" and top["name"] == f"{link[k - 1]}, {link[k]}"
    else:
        kind, where = EXPECTED[what]
        assert (top["kind"], top["name"]) == (kind, joint[k] if where == "joint" else link[k])
    assert top["text"] in d["verdict"]["text"] and d["verdict"]["names"][0] == top["text"]
    assert len(changing(c)) <= 2            # the planted cause, not a cascade of symptoms


@pytest.mark.parametrize("name, change", [
    ("puma560", {"mass": 7.0}),                                   # m1: link 1 turns about its COM
    ("puma560", {"inertia": np.diag([0.9, 0.35, 0.02])}),          # I about x1, z1 (axis is y1)
    ("panda", "inertia about x"),                                  # I_xx of the first link (axis z)
])
def test_a_difference_the_dynamics_cannot_see_is_reported_as_such(name, change):
    r = robot(name)
    if change == "inertia about x":
        I = r.links[0].inertia.copy()
        I[0, 0] += 0.05
        change = {"inertia": I}
    c = run(r, variant(r, links={0: change}))
    d = c.data
    assert d["verdict"]["status"] == SAME_DYNAMICS and c.same_dynamics
    (item,) = d["differences"]
    assert item["name"] == r.links[0].name and item["kind"] in ("mass", "inertia")
    assert item["changes_tau"] is False and item["regressor_visible"] is False
    assert "cannot change τ" in item["text"] and item["text"] in d["verdict"]["text"]


def test_base_moved_and_turned_about_gravity_is_the_same_dynamics():
    r = robot("panda")
    B = variant(r, base=tf.trans(0.3, -0.2, 0.1) @ tf.rot_z(0.7) @ r.base)
    c = run(r, B)
    assert c.same_dynamics and not changing(c)


def test_gravity_turned_with_the_base_is_told_apart_from_a_tilted_base():
    r = robot("ur5")
    tilted = variant(r, base=tf.rot_x(0.4) @ r.base)      # gravity stays −z: a different installation
    c = run(r, tilted)
    assert not c.same_dynamics


# -- joint matching -------------------------------------------------------------------------

def test_explicit_joint_map_is_used_and_said():
    r = robot("puma560")
    renamed = variant(r, joints={i: {"name": f"j{i + 1}"} for i in range(r.dof)})
    c = run(r, renamed, joints={"waist": "j1", "shoulder": "j2"})
    assert c.data["match"]["how"] == "by the names given"
    assert c.data["match"]["pairs"][:3] == [["waist", "j1"], ["shoulder", "j2"], ["elbow", "j3"]]
    assert c.data["verdict"]["status"] == SAME_ROBOT
    assert run(r, renamed).data["match"]["how"] == "by order along the chains"


@pytest.mark.parametrize("joints, message", [
    ({"waist": "nosuch"}, "no joint named 'nosuch'"),
    ({"waist": "elbow", "shoulder": "elbow"}, "two joints of A map to one of B"),
    ({"waist": "shoulder"}, "chains differ in shape"),
])
def test_bad_joint_maps_are_one_clear_error(joints, message):
    with pytest.raises(RobotFileError, match=message):
        compare("puma560", "puma560", joints=joints, samples=5)


@settings(max_examples=settings.default.max_examples * 4)
@given(st.text(alphabet=st.sampled_from("ab=, \t\n=é\x00"), max_size=30))
def test_joint_map_text_parses_or_is_one_clear_error(text):
    from reference.compare.match import parse_map
    try:
        out = parse_map(text)
    except ValueError as e:
        assert str(e) and "\n" not in str(e).strip()
    else:
        assert all(k and v and "=" not in k + v and "," not in k + v for k, v in out.items())


@pytest.mark.parametrize("bad", [dict(samples=0), dict(samples=2.5), dict(tolerance=0.0), dict(tolerance=float("nan")),
                                 dict(joints=["waist"]), dict(joints={"waist": 3})])
def test_compare_checks_its_arguments(bad):
    kw = dict(samples=5, **{k: v for k, v in bad.items() if k != "samples"})
    if "samples" in bad:
        kw["samples"] = bad["samples"]
    with pytest.raises(ValueError):
        compare("course_rp", "course_rp", **kw)


def test_different_numbers_of_joints_is_bad_input():
    with pytest.raises(RobotFileError, match="same number"):
        compare("puma560", "course_rp", samples=5)


# -- the command ----------------------------------------------------------------------------

def lagdyn_cli(*args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-m", "reference.commands.compare", *args], capture_output=True,
                          text=True, env=env, cwd=cwd or ROOT, timeout=300)


def test_cli_writes_three_valid_files_and_exits_1_when_dynamics_differ(tmp_path):
    p = lagdyn_cli("puma560", "puma560_mdh", "--samples", "50", "--out", str(tmp_path))
    assert p.returncode == 1, p.stderr
    folder = tmp_path / "puma560_vs_puma560_mdh"
    data = json.loads((folder / "compare.json").read_text())
    validate(data)
    assert data["verdict"]["status"] == DIFFERENT
    md = (folder / "compare.md").read_text()
    assert md.startswith("# lagdyn compare: puma560 vs puma560-akb — different")
    assert data["verdict"]["text"] in md
    html = (folder / "compare.html").read_text()
    assert "data:image/png;base64," in html and "http://" not in html and "https://" not in html
    assert sorted(x.name for x in folder.iterdir()) == ["compare.html", "compare.json", "compare.md"]


def test_cli_exits_0_for_the_same_robot(tmp_path):
    f = tmp_path / "rp.urdf"
    f.write_text(to_urdf(robot("course_rp")))
    p = lagdyn_cli("course_rp", str(f), "--samples", "20", "--out", str(tmp_path), "--format", "json")
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "course_rp_vs_rp" / "compare.json").read_text())["verdict"]["status"] == SAME_ROBOT


@pytest.mark.parametrize("args, needle", [
    (["puma560", "nosuch"], "nosuch"),
    (["puma560", "course_rp"], "same number"),
    (["puma560", "puma560", "--joints", "waist"], "--joints"),
    (["puma560", "puma560", "--out", "/proc/forbidden"], "cannot write"),
])
def test_cli_bad_input_is_one_line_and_exit_2(args, needle):
    p = lagdyn_cli(*args, "--samples", "5")
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in p.stderr


def test_cli_help_ends_with_examples():
    p = lagdyn_cli("--help")
    assert p.returncode == 0
    tail = p.stdout.strip().splitlines()[-4:]
    assert tail[0] == "examples:" and all(line.strip().startswith("lagdyn compare") for line in tail[1:])


def test_compare_is_registered_in_the_command_line():
    from reference.cli import ENGINE_COMMANDS
    assert ENGINE_COMMANDS["compare"][0] == "reference.commands.compare"


# -- variants not seen before: random plants ------------------------------------------------


FEW = max(4, settings.default.max_examples // 12)     # each example is a whole comparison


@settings(max_examples=FEW, phases=(Phase.explicit, Phase.reuse, Phase.generate))  # no shrinking: slow
@given(name=st.sampled_from(["puma560", "ur5", "panda"]), k=st.integers(1, 4),
       kind=st.sampled_from(["mass", "com", "offset", "sign"]),
       size=st.floats(0.05, 1.0), direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(
           lambda v: np.linalg.norm(v) > 0.2))
def test_random_plant_is_found_first(name, k, kind, size, direction):
    r = robot(name)
    if kind == "mass":
        B = variant(r, links={k: {"mass": r.links[k].mass * (1 + size)}})
    elif kind == "com":
        shift = 0.1 * size * np.asarray(direction) / np.linalg.norm(direction)
        B = variant(r, links={k: {"com": r.links[k].com + shift}})
    elif kind == "offset":                  # (k ≤ 4: not the last joint, whose zero nothing shows)
        j = r.joints[k]
        B = variant(r, joints={k: {"post": tf.rot_z(3 * size) @ j.post} if r.kind != "urdf" else
                               {"pre": j.pre @ tf.motion("revolute", j.axis, 3 * size)}})
    else:
        B = variant(r, joints={k: {"axis": -np.asarray(r.joints[k].axis)}})
    c = run(r, B, samples=30)
    top = c.data["differences"][0]
    name = r.links[k].name if kind in ("mass", "com") else r.joint_names[k]
    if c.same_dynamics:
        # a claim of the same dynamics is checked directly: τ_A(q) = s ⊙ τ_B(s ⊙ q + θ)
        s, theta = np.array(c.data["match"]["sign"]), np.array(c.data["match"]["offset"])
        q, qd, qdd = reg.random_states(r, 20, 5)
        tau = r.inverse_dynamics(q, qd, qdd)
        tau_b = s * B.inverse_dynamics(s * q + theta, s * qd, s * qdd)
        assert np.abs(tau_b - tau).max() <= 1e-9 * np.abs(tau).max()
        # a reversed axis can BE a half turn of the joint before, as on the PUMA's wrist (link 4's
        # centre of mass on that joint's axis, its inertia symmetric about it): checked above
        assert kind == "offset" or (kind == "sign" and top["kind"] == "offset")
        if kind == "offset":
            assert (top["kind"], top["name"], top["rank"]) == (kind, name, 1)
            assert top["delta"] == pytest.approx(-3 * size, abs=1e-9)
        return
    assert (top["kind"], top["name"], top["rank"]) == (kind, name, 1), c.data["verdict"]["text"]
    assert len(changing(c)) == 1
