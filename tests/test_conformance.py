"""lagdyn against every reference engine (reference.ENGINES) that takes the robot, on every
bundled robot file and example-robot-data arm: M, C (vector and matrix), G, τ and q̈, by lagdyn's
API and by the literal steps L1–L10, within reference.conformance.RTOL of each quantity's scale;
and the engines against each other (docs/conformance.md)."""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import reference
import lagdyn
from reference import conformance as cf
from checks import assert_conforms
from strategies import examples, states

SUITE = list(cf.suite_robots())
OTHERS = list(cf.other_robots())
REPO = Path(__file__).resolve().parent.parent


def _pairs(names):
    """(robot, engine) for every engine that takes the robot's kind and is not excused."""
    return [(n, e) for n in names for e in reference.ENGINES
            if cf.expected(n, e) is None and reference.refusal(e, _robot(n)) is None]


def _robot(name):
    from conftest import robot
    return robot(name)


@pytest.mark.parametrize("name, engine_name", _pairs(SUITE))
def test_api_agrees_with_engine(name, engine_name, load):
    robot, eng = load(name), load(name, engine_name)

    @settings(max_examples=examples())
    @given(states(robot))
    def check(state):
        assert_conforms(robot, eng, *state, path="api")

    check()


@pytest.mark.parametrize("name", SUITE)
def test_literal_L1_L10_agrees_with_every_engine(name, load):
    """The O(n⁴) teaching path, with fewer examples on large robots (literal_samples)."""
    robot = load(name)
    engines = [load(name, e) for n, e in _pairs([name])]

    @settings(max_examples=cf.literal_samples(robot.dof, examples(0.6)))
    @given(states(robot))
    def check(state):
        ours = cf.lagdyn_values(robot, *state, path="literal")
        for eng in engines:
            bad = [f for f in cf.compare(robot, eng, *state, "literal", ours) if not f.ok]
            assert not bad, "\n".join(f.message() for f in bad)

    check()


@pytest.mark.parametrize("name, engine_name", _pairs(OTHERS))
def test_other_robots_agree_with_the_engines_that_load_them(name, engine_name, load):
    """The humanoids outside the suite agree with Pinocchio (and human with Drake); MuJoCo and
    Drake refuse some of them (expected discrepancies, below)."""
    robot, eng = load(name), load(name, engine_name)

    @settings(max_examples=examples(0.2))
    @given(states(robot))
    def check(state):
        assert_conforms(robot, eng, *state, path="api")

    check()


@pytest.mark.parametrize("exp", cf.EXPECTED, ids=lambda e: f"{e.robot}-{e.engine}")
def test_expected_discrepancy_is_there_and_has_its_cause(exp, load):
    evidence, problem = cf.check_expected(exp, load(exp.robot))
    assert problem == "" and exp.error in evidence


def test_an_expected_discrepancy_that_is_not_there_is_a_finding(load):
    """check_expected reports, it does not raise: a wrong error, a missing cause, a robot that
    loads after all each come back as a problem (and `lagdyn conformance` exits 1)."""
    real = cf.expected("romeo_small", "mujoco")
    robot = load("romeo_small")
    wrong_error = dataclasses.replace(real, error="no such message")
    assert "expected the error 'no such message'" in cf.check_expected(wrong_error, robot)[1]
    no_cause = dataclasses.replace(real, confirm=lambda robot, element: "")
    assert "named cause is not found" in cf.check_expected(no_cause, robot)[1]
    loads = dataclasses.replace(real, robot="panda")
    assert "but it loads" in cf.check_expected(loads, load("panda"))[1]
    rows = cf.conformance(samples=3, robots={"romeo_small": "humanoid"})
    assert all(not r.problem for r in rows)


def test_no_robot_of_the_suite_is_left_out(load):
    """Every suite robot is compared with every engine that takes its kind: none is excused by
    EXPECTED, and every engine takes every robot file (rtb refuses URDF robots, saying why)."""
    excused = [(e.robot, e.engine) for e in cf.EXPECTED if e.robot in SUITE]
    assert excused == []
    assert len(SUITE) >= 14 and {"course_rp", "pendulum", "baxter", "panda"} <= set(SUITE)
    for name in SUITE:
        robot = load(name)
        expected = set(reference.ENGINES) if robot.kind in ("dh", "mdh") else {"pinocchio", "mujoco", "drake"}
        assert set(reference.engines_for(robot)) == expected


@pytest.mark.parametrize("name", SUITE)
def test_engines_agree_with_each_other(name, load):
    """Every pair of engines on the same states, the first in the place of lagdyn."""
    robot = load(name)
    loaded = {e: load(name, e) for n, e in _pairs([name])}
    Q, QD, QDD = cf.sample_states(robot, 4, seed=11)
    rows = cf.pairs(robot, name, "", loaded, Q, QD, QDD)
    assert len(rows) == len(loaded) * (len(loaded) - 1) // 2 >= 3
    for row in rows:
        bad = [cf.pair_message(f, row.pair) for f in row.findings.values() if not f.ok]
        assert not bad, "\n".join(bad)
        assert {k for k, _ in row.findings} >= {"M", "C", "G", "tau", "qdd"}


# -- the comparison can fail, and says where ---------------------------------------------------
def copy_of(robot, links=None, g=None):
    """A new Robot like `robot`, with other links or gravity (robots are not edited in place)."""
    return lagdyn.Robot(name=robot.name, joints=list(robot.joints), links=list(links or robot.links),
                        g=robot.g if g is None else g, base=robot.base, source=robot.source, kind=robot.kind)


def _moved_com(robot, link: int, offset):
    """A copy of `robot` whose link `link` has its COM moved by `offset` (frame-i coordinates)."""
    links = list(robot.links)
    links[link] = dataclasses.replace(links[link], com=links[link].com + np.asarray(offset, float))
    return copy_of(robot, links)


def _takes_ur5(engine_name):
    return "ur5" if engine_name != "rtb" else "puma560"          # rtb takes robot files only


@pytest.mark.parametrize("engine_name", reference.ENGINES)
def test_a_one_micrometre_com_error_is_caught(engine_name, load):
    name = _takes_ur5(engine_name)
    robot, eng = load(name), load(name, engine_name)
    wrong = _moved_com(robot, 3, [1e-6, 0, 0])
    q, qd, qdd = robot.sample(1, seed=3)[0], np.full(6, 0.5), np.full(6, -0.3)
    found = {f.quantity: f for f in cf.compare(wrong, eng, q, qd, qdd)}
    assert found["G"].error > 1e3 * cf.RTOL and found["M"].error > 1e3 * cf.RTOL
    with pytest.raises(AssertionError) as info:
        assert_conforms(wrong, eng, q, qd, qdd)
    msg = str(info.value)
    # the robot, the quantity, the entry, both values and the state
    assert msg.startswith(f"robot {robot.name}: M(q) by lagdyn API vs {engine_name}, entry (")
    f = found["M"]
    assert f"lagdyn {f.ours!r}, {engine_name} {f.theirs!r}" in msg
    assert re.search(r"at q=\[.*\], qd=\[.*\], qdd=\[.*\]", msg)
    printed = ast.literal_eval(re.search(r"q=(\[[^\]]*\])", msg).group(1))
    np.testing.assert_array_equal(printed, q)          # to the last digit


@pytest.mark.parametrize("engine_name", reference.ENGINES)
def test_gravity_from_the_robot_is_what_the_engines_use(engine_name, load):
    """Tilted gravity in lagdyn only: G must disagree; with the engine rebuilt, agree, except
    for rtb, which takes gravity from the file as written and so still disagrees."""
    name = "panda" if engine_name != "rtb" else "puma560"
    robot = load(name)
    tilted = copy_of(robot, g=np.array([3.0, -1.0, -9.0]))
    q = robot.sample(1, seed=5)[0]
    stale = {f.quantity: f for f in cf.compare(tilted, load(name, engine_name), q, 0 * q, 0 * q)}
    assert stale["G"].error > 1e-3
    fresh = reference.engine(engine_name, tilted)
    if engine_name == "rtb":
        assert {f.quantity: f for f in cf.compare(tilted, fresh, q, 0 * q, 0 * q)}["G"].error > 1e-3
    else:
        assert_conforms(tilted, fresh, q, 0 * q, 0 * q)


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
            assert cf.expected(robot, engine) is not None or reference.refusal(engine, _robot(robot))
            continue
        for cell in (c[4], c[6]):
            m = re.match(r"\s*([0-9.e+-]+) at", cell)
            if m:
                assert float(m.group(1)) <= 1e-10, f"{robot} × {engine} × {quantity}: {cell}"
    for n, e in _pairs(SUITE):
        qs = {c[3].strip() for c in rows if (c[0].strip(), c[2].strip()) == (n, e)}
        assert qs == set(cf.LABELS.values()), f"{n} × {e}: {qs}"
    # engine vs engine: every pair of engines that take a suite robot, each quantity within the bar
    section = text.split("## Engine vs engine × quantity")[1].split("\n## ")[0]
    rows = [r.split("|")[1:-1] for r in section.splitlines() if r.startswith("| ") and "---" not in r][1:]
    seen = {(c[0].strip(), c[1].strip()) for c in rows}
    for n in SUITE:
        takes = [e for _, e in _pairs([n])]
        assert {(n, f"{a} vs {b}") for k, a in enumerate(takes) for b in takes[k + 1:]} <= seen
    for c in rows:
        assert float(c[3].split(" at ")[0]) <= 1e-10, c


def test_the_command_reports_an_unexpected_discrepancy_instead_of_failing(tmp_path, monkeypatch):
    """`lagdyn conformance` with an expected discrepancy that is not there: the table is written,
    the finding is in it, the exit status is 1, and nothing raises."""
    import argparse

    from reference.commands import conformance as command
    monkeypatch.setattr(cf, "suite_robots", lambda: {"pendulum": "robot file"})
    monkeypatch.setattr(cf, "other_robots", lambda: {})
    wrong = cf.Expected("pendulum", "mujoco", "no such error", "a cause that is not there",
                        lambda robot, element: "")
    monkeypatch.setattr(cf, "EXPECTED", [*cf.EXPECTED, wrong])
    out = tmp_path / "table.md"
    status = command.run(argparse.Namespace(samples=3, seed=0, out=out))
    text = out.read_text(encoding="utf-8")
    assert status == 1
    assert "## Not as expected" in text and "expected to fail (no such error), but it loads" in text
    assert "| pendulum | 1 | drake | M(q) |" in text and "| pendulum | rtb vs" not in text
    assert "| pendulum | pinocchio vs rtb | M(q) |" in text
