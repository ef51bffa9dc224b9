"""reference.comparison: the one comparison of report, conformance and bench. The verdict on
constructed agreement tables; errors defined for zero-valued quantities; NaN and inf never agreed;
the scales of one state and of a batch the same; the floors derived from the robot."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lagdyn
import reference
from lagdyn.com import centres_of_mass, potential_energy
from reference import comparison as cmp
from reference import conformance
from strategies import examples

L = cmp.LAGDYN


def table(*pairs):
    """[("lagdyn", "pinocchio", True), ...] -> {(a, b): ok}"""
    return {(a, b): ok for a, b, ok in pairs}


# -- verdict ---------------------------------------------------------------------------------

def test_every_pair_agrees():
    v = cmp.verdict(table((L, "pinocchio", True), (L, "mujoco", True), ("pinocchio", "mujoco", True)))
    assert (v.kind, v.odd) == ("agree", None)
    assert v.text == "lagdyn, pinocchio and mujoco agree"


def test_lagdyn_is_the_odd_one_out_of_three():
    v = cmp.verdict(table((L, "pinocchio", False), (L, "mujoco", False), ("pinocchio", "mujoco", True)))
    assert (v.kind, v.odd, v.text) == ("lagdyn", "lagdyn", "lagdyn disagrees with every engine")


def test_an_engine_is_the_odd_one_out_and_its_cause_is_named():
    agree = table((L, "pinocchio", True), (L, "mujoco", False), ("pinocchio", "mujoco", False))
    v = cmp.verdict(agree, {"mujoco": "inertia raised by 1e-14"})
    assert (v.kind, v.odd, v.cause) == ("engine", "mujoco", "inertia raised by 1e-14")
    assert v.text == ("engine mujoco disagrees with lagdyn and the other engines "
                      "(known cause: inertia raised by 1e-14)")
    assert cmp.verdict(agree).text == "engine mujoco disagrees with lagdyn and the other engines"


def test_four_parties():
    engines = ("pinocchio", "mujoco", "drake", "rtb")

    def tab(bad):
        """every pair agrees unless it involves `bad`"""
        parties = (L, *engines)
        return {(a, b): bad not in (a, b) for i, a in enumerate(parties) for b in parties[i + 1:]}
    assert cmp.verdict(tab(L)).odd == "lagdyn"
    for e in engines:
        assert cmp.verdict(tab(e)).text.startswith(f"engine {e} disagrees")
    # lagdyn agrees with rtb alone (the DH-native engine), the three exports with each other:
    # camps of two and three, no single odd one out
    camps = ({L, "rtb"}, {"pinocchio", "mujoco", "drake"})
    parties = (L, *engines)
    split = {(a, b): any({a, b} <= c for c in camps) for i, a in enumerate(parties) for b in parties[i + 1:]}
    assert cmp.verdict(split).kind == "no_majority"


def test_engines_fed_by_the_export_do_not_outvote_the_engine_that_reads_the_file():
    """A DH robot: pinocchio, mujoco and drake see lagdyn's export, rtb the file. When only rtb
    disagrees, the reading is what differs, and lagdyn is named; without via_export the plain
    majority would name rtb."""
    engines = ("pinocchio", "mujoco", "drake", "rtb")
    parties = (L, *engines)
    only_rtb = {(a, b): "rtb" not in (a, b) for i, a in enumerate(parties) for b in parties[i + 1:]}
    fed = ("pinocchio", "mujoco", "drake")
    v = cmp.verdict(only_rtb, via_export=fed)
    assert (v.kind, v.odd) == ("lagdyn", "lagdyn")
    assert v.text == ("lagdyn's reading of the file disagrees with rtb, the engine that reads the "
                      "file itself; pinocchio, mujoco and drake read lagdyn's export and agree with lagdyn")
    assert cmp.verdict(only_rtb).odd == "rtb"
    # an export-fed engine that disagrees with lagdyn breaks the bloc: an ordinary majority
    mujoco_too = {p: ok and "mujoco" not in p for p, ok in only_rtb.items()}
    mujoco_too[("mujoco", "rtb")] = True
    assert cmp.verdict(mujoco_too, via_export=fed).kind == "no_majority"
    # lagdyn odd against everyone is still lagdyn, whatever the readers
    lag = {(a, b): L not in (a, b) for i, a in enumerate(parties) for b in parties[i + 1:]}
    assert cmp.verdict(lag, via_export=fed).text == "lagdyn disagrees with every engine"


def test_no_majority():
    everyone = table((L, "pinocchio", False), (L, "mujoco", False), ("pinocchio", "mujoco", False))
    v = cmp.verdict(everyone)
    assert v.kind == "no_majority" and v.odd is None
    assert "lagdyn vs pinocchio" in v.text and "pinocchio vs mujoco" in v.text
    # a non-transitive table (x agrees with y and z, which disagree): nobody is singled out
    assert cmp.verdict(table((L, "pinocchio", True), (L, "mujoco", True),
                             ("pinocchio", "mujoco", False))).kind == "no_majority"


def test_two_parties_never_name_anyone():
    v = cmp.verdict(table((L, "pinocchio", False)))
    assert v.kind == "no_majority" and "no third" in v.text


def test_a_pair_not_compared_is_no_evidence():
    """mujoco could not compute the quantity: lagdyn vs pinocchio alone cannot name anyone; with a
    pair missing among the others, nobody is named either."""
    assert cmp.verdict(table((L, "pinocchio", False))).odd is None
    partial = table((L, "pinocchio", False), (L, "mujoco", False), (L, "drake", False),
                    ("pinocchio", "mujoco", True))                      # drake vs the others unknown
    assert cmp.verdict(partial).kind == "no_majority"


@settings(max_examples=examples(1.0))
@given(st.lists(st.booleans(), min_size=6, max_size=6))
def test_a_named_odd_one_disagrees_with_all_and_the_rest_agree(bits):
    parties = (L, "pinocchio", "mujoco", "drake")
    pairs = [(a, b) for i, a in enumerate(parties) for b in parties[i + 1:]]
    agree = dict(zip(pairs, bits))
    v = cmp.verdict(agree)
    if v.odd is not None:
        assert not any(ok for (a, b), ok in agree.items() if v.odd in (a, b))
        assert all(ok for (a, b), ok in agree.items() if v.odd not in (a, b))
    assert (v.kind == "agree") == all(bits)


# -- errors ------------------------------------------------------------------------------------

def test_nan_and_inf_are_never_agreed():
    a = np.array([[1.0, 2.0], [3.0, np.nan]])
    for b in (a.copy(), np.array([[1.0, 2.0], [3.0, np.inf]])):
        d = cmp.difference("M", a, b)
        assert d[1, 1] == math.inf and d[0, 0] == 0.0
        assert cmp.relative_error("M", a, b, 1.0) == math.inf
        c = cmp.compare("M", a[None], b[None], np.ones(1))
        assert not c.finite and not c.agrees(1e300)
    inf = np.array([np.inf, 1.0])
    assert cmp.relative_error("G", inf, inf, 1.0) == math.inf          # inf == inf is not agreement


def test_a_zero_valued_quantity_has_a_defined_error():
    """A point mass on its joint's axis: M = 0 exactly. Its scale is the robot's floor, not
    1e-300, so that MuJoCo's 1e-14 inertia floor reads as a small error, not 1e286."""
    robot = point_mass()
    q = np.zeros(1)
    ref = {"M": robot.mass_matrix(q), "C": robot.coriolis(q, q), "G": robot.gravity(q),
           "tau": robot.inverse_dynamics(q, q, q)}
    assert not np.any(ref["M"])
    s = cmp.scales(robot, ref, q, q, q)
    floors = cmp.robot_floors(robot)
    assert all(math.isfinite(v) and v > 0 for v in s.values())
    assert s["M"] == floors["M"] == pytest.approx(cmp.FLOOR_FRACTION * 1.0)    # m* = 1 kg, ℓ* = 1 m
    err = cmp.relative_error("M", ref["M"], ref["M"] + 1e-14, s["M"])
    assert err == pytest.approx(1e-8)


def test_floors_of_a_robot_without_mass_or_gravity():
    robot = point_mass(mass=0.0, g=(0.0, 0.0, 0.0))
    f = cmp.robot_floors(robot)
    assert f["M"] == pytest.approx(cmp.FLOOR_FRACTION)                         # 1 kg · (1 m)²
    assert f["G"] == pytest.approx(cmp.FLOOR_FRACTION * cmp.STANDARD_GRAVITY)


@pytest.mark.parametrize("name", ["puma560", "panda", "course_rp", "pelican"])
def test_floors_never_act_on_sound_robots(name):
    """On the bundled robots and an arm, every state's own scale is above its floor."""
    robot = lagdyn.load(name)
    Q, QD, QDD = conformance.sample_states(robot, 100, seed=1)
    own = cmp.lagdyn_values(robot, Q, QD, QDD, quantities=cmp.DYNAMICS)
    s = cmp.scales(robot, own, Q, QD, QDD)
    f = cmp.robot_floors(robot)
    assert np.all(s["M"] > 100 * f["M"])
    assert np.all(s["G"] > 100 * f["G"]) or not np.any(robot.g)


def test_scales_of_a_batch_are_those_of_each_state():
    robot = lagdyn.load("puma560")
    Q, QD, QDD = conformance.sample_states(robot, 7, seed=2)
    own = cmp.lagdyn_values(robot, Q, QD, QDD)
    batch = cmp.scales(robot, own, Q, QD, QDD)
    for b in range(7):
        one = cmp.scales(robot, {k: v[b] for k, v in own.items()}, Q[b], QD[b], QDD[b])
        for k in cmp.QUANTITIES:
            assert one[k] == pytest.approx(batch[k][b], rel=1e-15)


def test_literal_and_api_values_of_a_batch():
    robot = lagdyn.load("course_rp")
    Q, QD, QDD = conformance.sample_states(robot, 4, seed=0)
    api = cmp.lagdyn_values(robot, Q, QD, QDD)
    literal = cmp.lagdyn_values(robot, Q, QD, QDD, path="literal")
    assert set(api) == set(cmp.QUANTITIES) and set(literal) == set(cmp.QUANTITIES) - {"qdd"}
    s = cmp.scales(robot, api, Q, QD, QDD)
    for k in literal:
        assert np.all(cmp.relative_error(k, literal[k], api[k], s[k]) < 1e-12)
    with pytest.raises(ValueError, match="path"):
        cmp.lagdyn_values(robot, Q, QD, QDD, path="fast")


def test_engine_values_keep_a_failing_call():
    eng = reference.engine("pinocchio", lagdyn.load("course_rp"))
    bad = np.zeros((2, 3))                                   # 3 joints for a 2-DoF robot
    out = cmp.engine_values(eng, bad, bad, bad, quantities=("M", "G"), errors="keep")
    assert all(isinstance(v, ValueError) for v in out.values())
    with pytest.raises(ValueError):
        cmp.engine_values(eng, bad, bad, bad, quantities=("M",))


def test_conformance_uses_this_module():
    for name in ("lagdyn_values", "engine_values", "scales", "QUANTITIES", "LABELS"):
        assert getattr(conformance, name) is getattr(cmp, name)


# -- centres of mass ------------------------------------------------------------------------------

def test_centres_of_mass_of_the_course_example():
    """docs/course.md §4: link 1's COM at L1 along z1 (turning with θ1), link 2's at the origin of
    frame 2, d2 along z1."""
    robot = lagdyn.load("course_rp")
    q = np.array([0.4, 0.7])
    r = centres_of_mass(robot, q)
    A0 = robot.forward_kinematics(q)
    assert r.shape == (2, 3)
    assert np.allclose(r[0], A0[0, :3, :3] @ [0, 0, 0.5] + A0[0, :3, 3], atol=1e-15)
    assert np.allclose(r[1], A0[1, :3, 3], atol=1e-15)
    assert centres_of_mass(robot, np.stack([q, q])).shape == (2, 2, 3)
    U = potential_energy(robot, q)
    assert U == pytest.approx(-(2.0 * robot.g @ r[0] + 1.5 * robot.g @ r[1]))


# -- robots ------------------------------------------------------------------------------------------

def point_mass(mass: float = 1.0, g=(0.0, 0.0, -9.81)):
    """One revolute joint about z with a point mass on its axis: M = 0, C = 0, G = 0."""
    robot = lagdyn.load("pendulum")
    joint = dataclasses.replace(robot.joints[0], pre=np.eye(4), post=np.eye(4), axis=np.array([0.0, 0.0, 1.0]))
    link = dataclasses.replace(robot.links[0], mass=mass, com=np.zeros(3), inertia=np.zeros((3, 3)))
    return lagdyn.Robot(name="point", joints=[joint], links=[link], g=np.array(g), base=np.eye(4),
                        source=robot.source, kind=robot.kind)
