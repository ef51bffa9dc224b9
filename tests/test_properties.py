"""Properties of the dynamic model that need no engine (docs/course.md §2), on every robot of the suite:

- K = ½ q̇ᵀ M q̇ equals Σ_i ½ (m_i v_ciᵀ v_ci + ω_iᵀ I_ci ω_i), the Jacobians built from the
  joint axes and link frames of the forward kinematics alone;
- G = ∂U/∂q, U = −Σ m_i gᵀ ⁰r_i (numerical derivative);
- C = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q and Ṁ − 2 C_matrix skew-symmetric (numerical derivatives);
- forward_dynamics(inverse_dynamics(q̈)) = q̈, and the converse;
- the joint-space model is unchanged when the base is moved and gravity rotated with it;
- the course's closed forms (worked example §4, one link §1).

Exact identities are held to reference.conformance.RTOL of the quantity's scale; identities
through a numerical derivative (4-point central stencil, O(h⁴)) to NUM_TOL.
"""
from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import lagdyn
from reference import conformance as cf
from strategies import examples, rotations, states

SUITE = list(cf.suite_robots())
NUM_TOL = 1e-8
H = 1e-3


def values(robot, q, qd, qdd):
    return cf.lagdyn_values(robot, q, qd, qdd, "api")


def close(robot, name, a, b, scale, tol, state):
    err = np.abs(np.asarray(a) - np.asarray(b))
    i = np.unravel_index(int(np.argmax(err)), err.shape)
    assert err[i] <= tol * scale, (
        f"robot {robot.name}: {name}, entry {tuple(int(x) for x in i)}: {np.asarray(a)[i]!r} vs "
        f"{np.asarray(b)[i]!r}, relative error {err[i] / scale:.3e} > {tol:.0e} at "
        f"q={state[0].tolist()}, qd={state[1].tolist()}, qdd={state[2].tolist()}")


def derivative(f, x, direction, h):
    """d/dt f(x + t·direction) at t = 0, 4-point central stencil, f batched over its first axis."""
    t = np.array([2, 1, -1, -2]) * h
    fx = f(x[None, :] + t[:, None] * direction[None, :])
    return (-fx[0] + 8 * fx[1] - 8 * fx[2] + fx[3]) / (12 * h)


def run(robot, prop, scale=1.0):
    @settings(max_examples=examples(scale))
    @given(states(robot))
    def check(state):
        prop(robot, *state)
    check()


# -- energies ------------------------------------------------------------------------------------
def link_jacobians(robot, q):
    """(J_v, J_ω) of every link's COM, (n, 3, n) each, from the frames and joint axes alone."""
    A0 = robot.forward_kinematics(q)
    n = robot.dof
    z, o = np.zeros((n, 3)), np.zeros((n, 3))
    for j, joint in enumerate(robot.joints):
        F = (robot.base if joint.parent < 0 else A0[joint.parent]) @ joint.pre   # before the motion
        z[j], o[j] = F[:3, :3] @ joint.axis, F[:3, 3]
    Jv, Jw = np.zeros((n, 3, n)), np.zeros((n, 3, n))
    for i, link in enumerate(robot.links):
        r = A0[i, :3, :3] @ link.com + A0[i, :3, 3]
        for j in robot.path(i):
            if robot.joints[j].type == "revolute":
                Jv[i, :, j], Jw[i, :, j] = np.cross(z[j], r - o[j]), z[j]
            else:
                Jv[i, :, j] = z[j]
    return Jv, Jw, A0


def kinetic_energy_of_links(robot, q, qd):
    Jv, Jw, A0 = link_jacobians(robot, q)
    K = 0.0
    for i, link in enumerate(robot.links):
        v, w = Jv[i] @ qd, Jw[i] @ qd
        I0 = A0[i, :3, :3] @ link.inertia @ A0[i, :3, :3].T
        K += 0.5 * (link.mass * v @ v + w @ I0 @ w)
    return K


def prop_kinetic_energy(robot, q, qd, qdd):
    M = robot.mass_matrix(q)
    K = 0.5 * qd @ M @ qd
    scale = max(0.5 * np.abs(M).max() * np.abs(qd).max(initial=0) ** 2 * robot.dof, 1e-300)
    close(robot, "K = ½ q̇ᵀ M q̇ vs Σ link energies", K, kinetic_energy_of_links(robot, q, qd),
          scale, cf.RTOL, (q, qd, qdd))


def prop_mass_matrix_symmetric_positive(robot, q, qd, qdd):
    M = robot.mass_matrix(q)
    np.testing.assert_array_equal(M, M.T)
    # positive definite unless some joint moves no mass (a massless leaf); semidefinite always
    assert np.linalg.eigvalsh(M).min() >= -1e-12 * np.abs(M).max()


# -- potential energy and Lagrange's equations -----------------------------------------------------
def potential(robot, Q):
    A0 = robot.forward_kinematics(Q)                                   # (B, n, 4, 4)
    com = np.array([l.com for l in robot.links])
    r = np.einsum("bkxy,ky->bkx", A0[..., :3, :3], com) + A0[..., :3, 3]
    m = np.array([l.mass for l in robot.links])
    return -np.einsum("k,bkx,x->b", m, r, robot.g)


def prop_gravity_is_gradient(robot, q, qd, qdd):
    n = robot.dof
    dU = np.array([derivative(lambda Q: potential(robot, Q), q, np.eye(n)[k], H) for k in range(n)])
    v = values(robot, q, qd, qdd)
    s = cf.scales(robot, v, q, qd, qdd)["G"]
    close(robot, "G vs ∂U/∂q", v["G"], dU, s, NUM_TOL, (q, qd, qdd))


def prop_lagrange_equations(robot, q, qd, qdd):
    """C = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q, and Ṁ − 2 C_matrix is skew-symmetric."""
    speed = np.abs(qd).max(initial=0.0)
    if speed == 0:
        return
    n = robot.dof
    Mdot = derivative(robot.mass_matrix, q, qd, H / speed)
    dK = np.array([derivative(lambda Q: np.einsum("i,bij,j->b", qd, robot.mass_matrix(Q), qd),
                              q, np.eye(n)[k], H) for k in range(n)])
    v = values(robot, q, qd, qdd)
    s = cf.scales(robot, v, q, qd, qdd)
    close(robot, "C vs Ṁq̇ − ½∂(q̇ᵀMq̇)/∂q", v["C"], Mdot @ qd - 0.5 * dK, s["C"], NUM_TOL, (q, qd, qdd))
    N = Mdot - 2 * v["Cmat"]
    close(robot, "Ṁ − 2C skew", N, -N.T, s["Cmat"], NUM_TOL, (q, qd, qdd))
    close(robot, "C_matrix q̇ vs C", v["Cmat"] @ qd, v["C"], s["C"], cf.RTOL, (q, qd, qdd))


# -- forward and inverse dynamics -------------------------------------------------------------------
def prop_round_trip(robot, q, qd, qdd):
    v = values(robot, q, qd, qdd)
    s = cf.scales(robot, v, q, qd, qdd)["tau"]
    M = v["M"]
    if np.linalg.cond(M) > cf.COND_MAX:
        return
    back = robot.forward_dynamics(q, qd, v["tau"])
    close(robot, "M·FD(ID(q̈)) vs M·q̈", M @ back, M @ qdd, s, cf.RTOL, (q, qd, qdd))
    tau = v["tau"] + qdd                                          # any torque
    again = robot.inverse_dynamics(q, qd, robot.forward_dynamics(q, qd, tau))
    close(robot, "ID(FD(τ)) vs τ", again, tau, max(s, np.abs(tau).max()), cf.RTOL, (q, qd, qdd))


# -- the base -------------------------------------------------------------------------------------------
def moved(robot, R, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return robot.replace(base=T @ robot.base, g=R @ robot.g)


def prop_base_invariance(path):
    def prop(robot, state, R, p):
        q, qd, qdd = state
        a = cf.lagdyn_values(robot, q, qd, qdd, path)
        b = cf.lagdyn_values(moved(robot, R, p), q, qd, qdd, path)
        s = cf.scales(robot, a, q, qd, qdd)
        for k in ("M", "C", "Cmat", "G", "tau"):
            close(robot, f"{k} ({path}) after moving the base", b[k], a[k], s[k], cf.RTOL, state)
    return prop


# -- the tests -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SUITE)
@pytest.mark.parametrize("prop", [prop_kinetic_energy, prop_mass_matrix_symmetric_positive,
                                  prop_gravity_is_gradient, prop_lagrange_equations, prop_round_trip],
                         ids=lambda f: f.__name__[5:])
def test_property(prop, name, load):
    run(load(name), prop, 0.6)


@pytest.mark.parametrize("name", SUITE)
@pytest.mark.parametrize("path", cf.PATHS)
def test_base_moved_gravity_rotated(path, name, load):
    robot = load(name)
    n_ex = examples(0.6) if path == "api" else cf.literal_samples(robot.dof, examples(0.2))

    @settings(max_examples=n_ex)
    @given(states(robot), rotations(), st.tuples(*[st.floats(-2, 2)] * 3).map(np.array))
    def check(state, R, p):
        prop_base_invariance(path)(robot, state, R, p)
    check()


def test_the_base_matters_without_rotating_gravity(load):
    """The property above can fail: rotate the base but not gravity and G changes."""
    robot = load("ur5")
    q = robot.sample(1, seed=1)[0]
    R = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    wrong = moved(robot, R, np.zeros(3)).replace(g=robot.g.copy())
    assert np.abs(wrong.gravity(q) - robot.gravity(q)).max() > 1.0


# -- the course's closed forms ----------------------------------------------------------------------
@given(st.floats(-np.pi, np.pi), st.floats(0.1, 1.0), st.floats(-5, 5), st.floats(-5, 5),
       st.floats(-5, 5), st.floats(-5, 5))
@settings(max_examples=examples())
def test_course_worked_example(t1, d2, w1, v2, a1, a2):
    """docs/course.md §4: M = diag(m1 L1² + m2 d2², m2), C = (2 m2 d2 θ̇1 ḋ2, −m2 d2 θ̇1²), G = 0."""
    robot = lagdyn.load("course_rp")
    p = robot.parameters
    m1, L1, m2 = p["m1"], p["L1"], p["m2"]
    q, qd, qdd = np.array([t1, d2]), np.array([w1, v2]), np.array([a1, a2])
    M = np.diag([m1 * L1 ** 2 + m2 * d2 ** 2, m2])
    C = np.array([2 * m2 * d2 * w1 * v2, -m2 * d2 * w1 ** 2])
    for path in cf.PATHS:
        v = cf.lagdyn_values(robot, q, qd, qdd, path)
        s = cf.scales(robot, v, q, qd, qdd)
        close(robot, f"M ({path})", v["M"], M, s["M"], cf.RTOL, (q, qd, qdd))
        close(robot, f"C ({path})", v["C"], C, s["C"], cf.RTOL, (q, qd, qdd))
        close(robot, f"G ({path})", v["G"], np.zeros(2), s["G"], cf.RTOL, (q, qd, qdd))
        close(robot, f"τ ({path})", v["tau"], M @ qdd + C, s["tau"], cf.RTOL, (q, qd, qdd))
    h = lagdyn.lagrange_euler(robot, q, qd).h
    expected_h = np.zeros((2, 2, 2))
    expected_h[0, 0, 1] = expected_h[0, 1, 0] = d2 * m2
    expected_h[1, 0, 0] = -d2 * m2
    close(robot, "h_ikm", h, expected_h, max(m2, 1.0), cf.RTOL, (q, qd, qdd))


@given(st.floats(-np.pi, np.pi), st.floats(-10, 10), st.floats(-10, 10))
@settings(max_examples=examples())
def test_one_link_warm_up(theta, w, a):
    """docs/course.md §1: τ = M L² θ̈ + M g L cos θ (C = 0 for a single link)."""
    robot = lagdyn.load("pendulum")
    M, L = robot.parameters["M"], robot.parameters["L"]
    q, qd, qdd = np.array([theta]), np.array([w]), np.array([a])
    expected = M * L ** 2 * a + M * 9.81 * L * np.cos(theta)
    for path in cf.PATHS:
        v = cf.lagdyn_values(robot, q, qd, qdd, path)
        s = cf.scales(robot, v, q, qd, qdd)["tau"]
        close(robot, f"τ ({path})", v["tau"], [expected], s, cf.RTOL, (q, qd, qdd))
