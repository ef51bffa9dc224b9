"""lagdyn.task_space: J, J̇ q̇, M_x, C_x, G_x (docs/course.md §5) against finite differences, the
course's closed forms, the task-space equation itself and quantities built from Pinocchio."""
from __future__ import annotations

import numpy as np
import pytest

import lagdyn
from lagdyn.catalog import standard_arms
from lagdyn.task_space import TaskSpaceError, task_space

# robot, rows of x: square J (course form), or fewer rows than joints (Λ = (J M⁻¹ Jᵀ)⁻¹)
CASES = [("pendulum", ["wz"]), ("course_rp", "x y"), ("pelican", "x y"), ("puma560", None),
         ("puma560_mdh", None), ("double_pendulum", ["z", "wx"]), ("ur5", None), ("kinova", None), ("so100", None), ("panda", None), ("z1", None),
         ("xarm7", None), ("baxter", None), ("ur3", "linear")]
MAX_COND = 1e3          # states with a worse-conditioned J are left out (near a singularity)


def load(name):
    path = standard_arms().get(name)
    if path is not None and not path.exists():
        pytest.skip(f"example-robot-data does not provide {name}")
    return lagdyn.load(name)


def regular_states(robot, rows, n, seed=0):
    """n states (q, q̇) at which J is well conditioned."""
    rng = np.random.default_rng(seed)
    out = []
    for q in robot.sample(20 * n, seed):
        qd = rng.normal(size=robot.dof)
        try:
            ts = task_space(robot, q, qd, rows=rows)
        except TaskSpaceError:
            continue
        if np.linalg.cond(ts.J) < MAX_COND:
            out.append((q, qd, ts))
        if len(out) == n:
            return out
    pytest.fail(f"{robot.name}: fewer than {n} regular states")


def rotation_rate(R_plus, R_minus, R, h):
    """ω from the central difference of a rotation: (Ṙ Rᵀ)^∨."""
    W = (R_plus - R_minus) / (2 * h) @ R.T
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


@pytest.mark.parametrize("name,rows", CASES)
def test_jacobian_and_its_rate_match_finite_differences(name, rows):
    robot = load(name)
    h = 1e-6
    for q, qd, ts in regular_states(robot, rows, 3):
        k, keep = ts.link, list(ts.rows)
        J = np.zeros((6, robot.dof))
        for j in range(robot.dof):
            e = np.zeros(robot.dof)
            e[j] = h
            Ap, Am = robot.forward_kinematics(q + e)[k], robot.forward_kinematics(q - e)[k]
            J[:3, j] = (Ap[:3, 3] - Am[:3, 3]) / (2 * h)
            J[3:, j] = rotation_rate(Ap[:3, :3], Am[:3, :3], ts.A[:3, :3], h)
        np.testing.assert_allclose(ts.J, J[keep], atol=1e-8)
        # J̇ q̇ = d/dt (J q̇) along q(t) = q + t q̇ with q̇ held
        Jp = task_space(robot, q + h * qd, qd, rows=rows).J
        Jm = task_space(robot, q - h * qd, qd, rows=rows).J
        np.testing.assert_allclose(ts.Jdot_qd, (Jp - Jm) / (2 * h) @ qd, atol=1e-7)


@pytest.mark.parametrize("name,rows", CASES)
def test_task_space_equation_holds(name, rows):
    """τ = Jᵀ T with T = M_x ẍ + C_x + G_x makes the frame accelerate by ẍ = J q̈ + J̇ q̇."""
    robot = load(name)
    rng = np.random.default_rng(1)
    for q, qd, ts in regular_states(robot, rows, 3, seed=1):
        xdd = rng.normal(size=len(ts.rows))
        T = ts.Mx @ xdd + ts.Cx + ts.Gx
        qdd = robot.forward_dynamics(q, qd, ts.J.T @ T)
        np.testing.assert_allclose(ts.J @ qdd + ts.Jdot_qd, xdd, atol=1e-9 * max(1, np.abs(T).max()))
        assert ts.form == ("J⁻ᵀ M J⁻¹" if len(ts.rows) == robot.dof else "(J M⁻¹ Jᵀ)⁻¹")
        assert np.all(np.linalg.eigvalsh(ts.Mx) > 0)


def test_one_link_closed_form():
    """x = θ (rows wz): M_x = M L², C_x = 0, G_x = M g L cos θ."""
    robot = lagdyn.load("pendulum")
    M, L = robot.parameters["M"], robot.parameters["L"]
    q, qd = np.array([[0.3], [-1.2], [2.0]]), np.array([[0.5], [-2.0], [1.0]])
    ts = task_space(robot, q, qd, rows=["wz"])
    np.testing.assert_allclose(ts.J, np.ones((3, 1, 1)), atol=1e-15)
    np.testing.assert_allclose(ts.Mx[:, 0, 0], M * L**2, rtol=1e-14)
    np.testing.assert_allclose(ts.Cx, 0, atol=1e-14)
    np.testing.assert_allclose(ts.Gx[:, 0], M * 9.81 * L * np.cos(q[:, 0]), rtol=1e-13)


def test_worked_example_closed_form():
    """course_rp, x the horizontal position of frame 2's origin, at radius d2 and angle θ1 in the
    plane: K = ½ m2 |ẋ|² + ½ m1 L1² θ̇1², so M_x = m2 1 + (m1 L1² / d2²) t tᵀ, t the unit tangent;
    G_x = 0 (joint 1 turns about the vertical)."""
    robot = lagdyn.load("course_rp")
    m1, L1, m2 = (robot.parameters[k] for k in ("m1", "L1", "m2"))
    for q in ([0.7, 0.4], [-2.0, 0.9], [3.0, 0.15]):
        ts = task_space(robot, np.array(q), np.array([0.3, -0.2]), rows="x y")
        p = ts.A[:2, 3]
        assert np.linalg.norm(p) == pytest.approx(q[1], rel=1e-14)
        t = np.array([-p[1], p[0]]) / np.linalg.norm(p)
        np.testing.assert_allclose(ts.Mx, m2 * np.eye(2) + m1 * L1**2 / q[1] ** 2 * np.outer(t, t), rtol=1e-13)
        np.testing.assert_allclose(ts.Gx, 0, atol=1e-13)


def test_batched_equals_one_by_one_and_frames_by_name():
    robot = load("ur5")
    states = regular_states(robot, None, 4, seed=2)
    q = np.array([s[0] for s in states])
    qd = np.array([s[1] for s in states])
    ts = task_space(robot, q, qd)
    assert ts.J.shape == (4, 6, 6) and ts.Mx.shape == (4, 6, 6) and ts.Cx.shape == (4, 6)
    for b, (_, _, single) in enumerate(states):
        for k in ("A", "J", "Jdot_qd", "Mx", "Cx", "Gx"):
            np.testing.assert_allclose(getattr(ts, k)[b], getattr(single, k), rtol=1e-12, atol=1e-12)
    by_name = robot.task_space(q[0], qd[0], frame=robot.links[-1].name)
    by_joint = task_space(robot, q[0], qd[0], frame=robot.joint_names[-1])
    np.testing.assert_array_equal(by_name.J, states[0][2].J)
    np.testing.assert_array_equal(by_joint.Mx, states[0][2].Mx)
    wrist = task_space(robot, q[0], qd[0], frame=3, rows="linear")
    assert wrist.frame == robot.links[3].name and np.all(wrist.J[:, 4:] == 0)


def test_clear_errors():
    ur5 = load("ur5")
    with pytest.raises(TaskSpaceError, match=r"J is singular at q = \[0\. 0\. 0\. 0\. 0\. 0\.\]"):
        task_space(ur5, np.zeros(6), np.zeros(6))                 # shoulder and wrist aligned
    pend = lagdyn.load("pendulum")
    with pytest.raises(TaskSpaceError, match=r"J is 6×1, the robot cannot move the frame in 6 "
                                             r"independent directions; choose at most 1 rows"):
        task_space(pend, [0.1], [0.0])
    with pytest.raises(TaskSpaceError, match="singular"):         # the hinge's origin does not move
        task_space(pend, [0.1], [0.0], rows=["x"])
    with pytest.raises(TaskSpaceError, match="no link or joint named 'hand'"):
        task_space(ur5, np.ones(6), np.zeros(6), frame="hand")
    with pytest.raises(TaskSpaceError, match="rows: expected"):
        task_space(ur5, np.ones(6), np.zeros(6), rows=["q"])
    with pytest.raises(TaskSpaceError, match="frame index 9 out of range"):
        task_space(ur5, np.ones(6), np.zeros(6), frame=9)


# -- against Pinocchio ---------------------------------------------------------------------------

@pytest.mark.parametrize("name,rows", CASES)
def test_matches_pinocchio(name, rows):
    """J and J̇ q̇ against getFrameJacobian / getFrameJacobianTimeVariation (LOCAL_WORLD_ALIGNED)
    and the frame's classical acceleration at q̈ = 0; M_x, C_x, G_x against Λ = (J M⁻¹ Jᵀ)⁻¹
    built from Pinocchio's computeMinverse, RNEA and computeGeneralizedGravity."""
    reference = pytest.importorskip("reference")
    from reference.task_space import task_space as pinocchio_task_space
    robot = load(name)
    eng = reference.engine("pinocchio", robot)
    for q, qd, ts in regular_states(robot, rows, 5, seed=3):
        ref = pinocchio_task_space(eng, q, qd, rows=rows)
        np.testing.assert_allclose(ts.A, ref.A, atol=1e-12)
        np.testing.assert_allclose(ts.J, ref.J, atol=1e-12)
        np.testing.assert_allclose(ts.Jdot_qd, ref.Jdot_qd, atol=1e-12 * max(1, np.abs(qd).max() ** 2))
        np.testing.assert_allclose(ref.acc0, ref.Jdot_qd, atol=1e-12 * max(1, np.abs(qd).max() ** 2))
        for k in ("Mx", "Cx", "Gx"):
            a, b = getattr(ts, k), getattr(ref, k)
            assert np.abs(a - b).max() <= 1e-9 * max(1e-300, np.abs(b).max()) + 1e-13, \
                f"{name} {k}: {np.abs(a - b).max():.3g}"


def test_report_jacobians_of_the_last_link():
    reference = pytest.importorskip("reference")
    from reference.task_space import jacobians
    robot = load("baxter")
    eng = reference.engine("pinocchio", robot)
    mine, theirs = jacobians(robot, eng, robot.sample(10, 4))
    assert mine.shape == theirs.shape == (10, 6, robot.dof)
    np.testing.assert_allclose(mine, theirs, atol=1e-12)
