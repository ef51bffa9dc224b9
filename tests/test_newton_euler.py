"""lagdyn.newton_euler: the recursive Newton–Euler τ against the course's closed forms, the
literal Lagrange–Euler path, random chains and trees, Pinocchio's RNEA and MuJoCo's mj_inverse."""
from __future__ import annotations

import numpy as np
import pytest

import lagdyn
from lagdyn import transforms as tf
from lagdyn.catalog import ARMS, standard_arms
from lagdyn.model import Joint, Link, Robot
from lagdyn.newton_euler import newton_euler

BUNDLED = sorted(lagdyn.bundled())
ARM_NAMES = sorted(ARMS)


def load_arm(name):
    path = standard_arms().get(name)
    if path is not None and not path.exists():
        pytest.skip(f"example-robot-data does not provide {name}")
    return lagdyn.load(name)


def states(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    q = robot.sample(n, seed)
    return q, rng.normal(size=q.shape), rng.normal(size=q.shape)


def random_robot(seed: int, n: int = 6, tree: bool = True) -> Robot:
    """Revolute and prismatic joints with arbitrary pre/post placements, axes, COMs, inertias and
    gravity direction; a tree when `tree` (each joint's parent any earlier joint or the base)."""
    rng = np.random.default_rng(seed)
    joints, links = [], []
    for i in range(n):
        parent = int(rng.integers(-1, i)) if tree else i - 1
        axis = rng.normal(size=3)
        joints.append(Joint(name=f"j{i}", type=str(rng.choice(["revolute", "prismatic"])),
                            parent=parent, pre=tf.pose(rng.normal(size=3) * 0.3, rng.uniform(-3, 3, 3)),
                            axis=axis / np.linalg.norm(axis),
                            post=tf.pose(rng.normal(size=3) * 0.3, rng.uniform(-3, 3, 3)),
                            limits=(-1.0, 1.0)))
        x = rng.uniform(0.01, 0.2, 3)               # second moments -> a physical inertia
        R = tf.pose((0, 0, 0), rng.uniform(-3, 3, 3))[:3, :3]
        links.append(Link(name=f"l{i}", mass=float(rng.uniform(0.2, 3.0)), com=rng.normal(size=3) * 0.2,
                          inertia=R @ np.diag([x[1] + x[2], x[0] + x[2], x[0] + x[1]]) @ R.T))
    g = rng.normal(size=3)
    return Robot(name=f"random{seed}", joints=joints, links=links, g=9.81 * g / np.linalg.norm(g),
                 base=tf.pose(rng.normal(size=3), rng.uniform(-3, 3, 3)))


# -- the course's closed forms ----------------------------------------------------------------

def test_one_link_of_the_course():
    """docs/course.md §1: τ = M L² θ̈ + M g L cos θ."""
    robot = lagdyn.load("pendulum")
    M, L, g = robot.parameters["M"], robot.parameters["L"], 9.81
    q, qd, qdd = states(robot, 50)
    expected = M * L**2 * qdd[:, 0] + M * g * L * np.cos(q[:, 0])
    np.testing.assert_allclose(newton_euler(robot, q, qd, qdd)[:, 0], expected, rtol=1e-13, atol=1e-13)


def test_worked_example_of_the_course():
    """docs/course.md §4: τ1 = (m1 L1² + m2 d2²) θ̈1 + 2 m2 d2 θ̇1 ḋ2, F2 = m2 d̈2 − m2 d2 θ̇1²."""
    robot = lagdyn.load("course_rp")
    m1, L1, m2 = (robot.parameters[k] for k in ("m1", "L1", "m2"))
    q, qd, qdd = states(robot, 50)
    d2 = q[:, 1]
    tau1 = (m1 * L1**2 + m2 * d2**2) * qdd[:, 0] + 2 * m2 * d2 * qd[:, 0] * qd[:, 1]
    f2 = m2 * qdd[:, 1] - m2 * d2 * qd[:, 0] ** 2
    np.testing.assert_allclose(newton_euler(robot, q, qd, qdd), np.column_stack([tau1, f2]),
                               rtol=1e-13, atol=1e-13)


# -- against the in-house Lagrange–Euler paths ---------------------------------------------------

@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tree", [False, True], ids=["chain", "tree"])
def test_random_robots_match_literal_lagrange_euler(seed, tree):
    robot = random_robot(seed, n=5, tree=tree)
    q, qd, qdd = states(robot, 3, seed)
    for b in range(3):
        le = lagdyn.lagrange_euler(robot, q[b], qd[b], qdd[b]).tau
        np.testing.assert_allclose(newton_euler(robot, q[b], qd[b], qdd[b]), le,
                                   rtol=1e-11, atol=1e-11 * max(1.0, np.abs(le).max()))


@pytest.mark.parametrize("name", BUNDLED + ARM_NAMES)
def test_matches_lagrange_euler_on_every_robot(name):
    robot = lagdyn.load(name) if name in BUNDLED else load_arm(name)
    q, qd, qdd = states(robot, 200)
    ne = newton_euler(robot, q, qd, qdd)
    fast = robot.inverse_dynamics(q, qd, qdd)
    scale = np.abs(fast).max()
    assert np.abs(ne - fast).max() <= 1e-12 * scale
    if robot.dof <= 9:                        # the literal L1–L10 costs O(n⁴) per sample
        le = lagdyn.lagrange_euler(robot, q[0], qd[0], qdd[0]).tau
        assert np.abs(ne[0] - le).max() <= 1e-12 * scale


def test_without_gravity_is_tau_minus_G():
    robot = load_arm("panda")
    q, qd, qdd = states(robot, 20)
    np.testing.assert_allclose(newton_euler(robot, q, qd, qdd, gravity=False),
                               newton_euler(robot, q, qd, qdd) - robot.gravity(q), atol=1e-12)
    np.testing.assert_allclose(newton_euler(robot, q, 0 * qd, 0 * qdd), robot.gravity(q), atol=1e-12)


def test_batched_equals_one_by_one():
    robot = random_robot(11, n=7)
    q, qd, qdd = states(robot, 8)
    batch = newton_euler(robot, q, qd, qdd)
    assert batch.shape == (8, 7)
    for b in range(8):
        single = newton_euler(robot, q[b], qd[b], qdd[b])
        assert single.shape == (7,)
        np.testing.assert_array_equal(single, batch[b])
    # one configuration broadcast against several accelerations
    np.testing.assert_allclose(newton_euler(robot, q[0], qd[0], qdd), newton_euler(robot, q[[0] * 8], qd[[0] * 8], qdd))


def test_package_function_survives_importing_the_module():
    """`lagdyn.newton_euler` stays the function after `import lagdyn.newton_euler` (a package
    that imported its submodule lazily would see the name rebound to the module)."""
    import lagdyn.newton_euler  # noqa: F401
    import lagdyn.task_space  # noqa: F401  (imports lagdyn.newton_euler too)
    robot = lagdyn.load("pendulum")
    for _ in range(2):
        np.testing.assert_allclose(lagdyn.newton_euler(robot, [0.3], [0.0], [0.0]),
                                   robot.gravity([0.3]), rtol=1e-14)


def test_bad_shape_is_a_clear_error():
    robot = lagdyn.load("course_rp")
    with pytest.raises(ValueError, match=r"shape \(2,\) or \(B, 2\)"):
        newton_euler(robot, np.zeros(3), np.zeros(3), np.zeros(3))


# -- against the engines --------------------------------------------------------------------------

@pytest.mark.parametrize("engine_name", ["pinocchio", "mujoco"])
@pytest.mark.parametrize("name", BUNDLED + ARM_NAMES)
def test_matches_the_engines(name, engine_name):
    """Pinocchio's RNEA (pinocchio.rnea) and MuJoCo's mj_inverse, 200 states per robot."""
    reference = pytest.importorskip("reference")
    robot = lagdyn.load(name) if name in BUNDLED else load_arm(name)
    eng = reference.engine(engine_name, robot)
    q, qd, qdd = states(robot, 200, seed=3)
    theirs = eng.inverse_dynamics(q, qd, qdd)
    err = np.abs(newton_euler(robot, q, qd, qdd) - theirs).max()
    assert err <= 1e-9 * np.abs(theirs).max(), f"{name} vs {engine_name}: {err:.3g}"
