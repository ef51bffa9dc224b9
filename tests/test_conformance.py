"""lagdyn against Pinocchio and MuJoCo on every bundled robot file and example-robot-data arm:
M, C (vector and matrix), G, τ and q̈, by lagdyn's API and by the literal steps L1–L10, within
reference.conformance.RTOL of each quantity's scale (docs/conformance.md)."""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import reference
from reference import conformance as cf
from strategies import examples, states

SUITE = list(cf.suite_robots())
OTHERS = list(cf.other_robots())
REPO = Path(__file__).resolve().parent.parent


def _pairs(names):
    return [(n, e) for n in names for e in reference.ENGINES if cf.expected(n, e) is None]


@pytest.mark.parametrize("name, engine_name", _pairs(SUITE))
def test_api_agrees_with_engine(name, engine_name, load):
    robot, eng = load(name), load(name, engine_name)

    @settings(max_examples=examples())
    @given(states(robot))
    def check(state):
        cf.assert_conforms(robot, eng, *state, path="api")

    check()


@pytest.mark.parametrize("name", SUITE)
def test_literal_L1_L10_agrees_with_both_engines(name, load):
    """The O(n⁴) teaching path, with fewer examples on large robots (literal_samples)."""
    robot = load(name)
    engines = [load(name, e) for e in reference.ENGINES if cf.expected(name, e) is None]

    @settings(max_examples=cf.literal_samples(robot.dof, examples(0.6)))
    @given(states(robot))
    def check(state):
        ours = cf.lagdyn_values(robot, *state, path="literal")
        for eng in engines:
            bad = [f for f in cf.compare(robot, eng, *state, "literal", ours) if not f.ok]
            assert not bad, "\n".join(f.message() for f in bad)

    check()


@pytest.mark.parametrize("name", OTHERS)
def test_other_robots_agree_with_pinocchio(name, load):
    """The humanoids outside the suite agree with Pinocchio; MuJoCo refuses them (below)."""
    robot, eng = load(name), load(name, "pinocchio")

    @settings(max_examples=examples(0.2))
    @given(states(robot))
    def check(state):
        cf.assert_conforms(robot, eng, *state, path="api")

    check()


@pytest.mark.parametrize("exp", cf.EXPECTED, ids=lambda e: f"{e.robot}-{e.engine}")
def test_expected_discrepancy_is_there_and_has_its_cause(exp, load):
    evidence = cf.check_expected(exp, load(exp.robot))
    assert exp.error in evidence


def test_no_robot_of_the_suite_is_left_out():
    """Every suite robot is compared with both engines: none is excused by EXPECTED."""
    excused = [(e.robot, e.engine) for e in cf.EXPECTED if e.robot in SUITE]
    assert excused == []
    assert len(SUITE) >= 14 and {"course_rp", "pendulum", "baxter", "panda"} <= set(SUITE)


# -- the comparison can fail, and says where ---------------------------------------------------
def _moved_com(robot, link: int, offset):
    """A copy of `robot` whose link `link` has its COM moved by `offset` (frame-i coordinates)."""
    links = list(robot.links)
    links[link] = dataclasses.replace(links[link], com=links[link].com + np.asarray(offset, float))
    return robot.replace(links=links)


@pytest.mark.parametrize("engine_name", reference.ENGINES)
def test_a_one_micrometre_com_error_is_caught(engine_name, load):
    robot, eng = load("ur5"), load("ur5", engine_name)
    wrong = _moved_com(robot, 3, [1e-6, 0, 0])
    q, qd, qdd = robot.sample(1, seed=3)[0], np.full(6, 0.5), np.full(6, -0.3)
    found = {f.quantity: f for f in cf.compare(wrong, eng, q, qd, qdd)}
    assert found["G"].error > 1e3 * cf.RTOL and found["M"].error > 1e3 * cf.RTOL
    with pytest.raises(AssertionError) as info:
        cf.assert_conforms(wrong, eng, q, qd, qdd)
    msg = str(info.value)
    # the robot, the quantity, the entry, both values and the state
    assert msg.startswith(f"robot {robot.name}: M(q) by lagdyn API vs {engine_name}, entry (")
    f = found["M"]
    assert f"lagdyn {f.ours!r}, {engine_name} {f.theirs!r}" in msg
    assert re.search(r"at q=\[.*\], qd=\[.*\], qdd=\[.*\]", msg)
    printed = ast.literal_eval(re.search(r"q=(\[[^\]]*\])", msg).group(1))
    np.testing.assert_array_equal(printed, q)          # to the last digit


def test_gravity_from_the_robot_is_what_the_engines_use(load):
    """Tilted gravity in lagdyn only: G must disagree; with the engines rebuilt, agree."""
    robot = load("panda")
    tilted = robot.replace(g=np.array([3.0, -1.0, -9.0]))
    q = robot.sample(1, seed=5)[0]
    for name in reference.ENGINES:
        stale = {f.quantity: f for f in cf.compare(tilted, load("panda", name), q, 0 * q, 0 * q)}
        assert stale["G"].error > 1e-3
        fresh = reference.engine(name, tilted)
        cf.assert_conforms(tilted, fresh, q, 0 * q, 0 * q)


def test_tolerance_scale_floors():
    """A quantity zero by symmetry is measured against the size of its terms, not its noise."""
    import lagdyn
    robot = lagdyn.load("course_rp")                      # G = 0: joint 1 turns about the vertical
    q, qd, qdd = np.array([0.3, 0.5]), np.array([1.0, 2.0]), np.zeros(2)
    ref = cf.engine_values(reference.engine("pinocchio", robot), q, qd, qdd)
    s = cf.scales(robot, ref, q, qd, qdd)
    assert np.abs(ref["G"]).max() < 1e-14
    m1, L1, m2 = 2.0, 0.5, 1.5                             # course_rp.yaml
    assert s["G"] == pytest.approx(9.81 * (m1 * L1 + m2 * 0.5))
    assert s["M"] == pytest.approx(max(m1 * L1 ** 2 + m2 * 0.5 ** 2, m2))      # M = diag(.., m2)
    assert s["C"] == pytest.approx(max(abs(2 * m2 * 0.5 * 1 * 2), s["M"] * 4))


# -- the committed table -----------------------------------------------------------------------
def test_conformance_table_is_current_and_within_the_bar():
    """reports/conformance.md lists every robot × engine × quantity, each ≤ 1e-10 or explained."""
    text = (REPO / "reports" / "conformance.md").read_text(encoding="utf-8")
    section = text.split("## Every robot × engine × quantity")[1].split("\n## ")[0]
    rows = [r.split("|")[1:-1] for r in section.splitlines() if r.startswith("| ") and "---" not in r][1:]
    seen = {(c[0].strip(), c[2].strip()) for c in rows}
    assert seen == {(n, e) for n in SUITE + OTHERS for e in reference.ENGINES}
    for c in rows:
        robot, engine, quantity = (c[i].strip() for i in (0, 2, 3))
        if quantity == "—":
            assert cf.expected(robot, engine) is not None
            continue
        for cell in (c[4], c[6]):
            m = re.match(r"\s*([0-9.e+-]+) at", cell)
            if m:
                assert float(m.group(1)) <= 1e-10, f"{robot} × {engine} × {quantity}: {cell}"
    for n in SUITE:
        for e in reference.ENGINES:
            qs = {c[3].strip() for c in rows if (c[0].strip(), c[2].strip()) == (n, e)}
            assert qs == set(cf.LABELS.values()), f"{n} × {e}: {qs}"
