"""The core model τ = M(q) q̈ + C(q, q̇) + G(q) against closed forms derived by hand, and the
properties every model must have, on every bundled robot and every example-robot-data arm.

Each closed form is worked out in the comment above it (no engine involved). Both paths are
checked: the literal course algorithm `lagdyn.lagrange_euler` (L1-L10) and the Robot API
(`lagdyn.fast`).
"""
from functools import lru_cache

import numpy as np
import pytest
import yaml

import lagdyn
from lagdyn.catalog import ARMS
from lagdyn.io import bundled
from lagdyn.robotfile import robot_from_dict

BUNDLED = sorted(bundled())
ALL_ROBOTS = BUNDLED + sorted(ARMS)
LITERAL_MAX_DOF = 9            # lagrange_euler is O(n⁴) Python; baxter (19, a tree) gets one sample


@lru_cache(maxsize=None)
def robot(name):
    return lagdyn.load(name)


def variant(name, joints=None, **params):
    """A bundled robot file with some `parameters:` (and optionally joint rows) replaced."""
    data = yaml.safe_load(bundled()[name].read_text(encoding="utf-8"))
    data["parameters"].update(params)
    for i, change in (joints or {}).items():
        data["joints"][i]["link"].update(change)
    return robot_from_dict(data, f"{name} (variant)")


def states(r, n, seed):
    """n configurations within the limits, with velocities and accelerations of order 1."""
    rng = np.random.default_rng(seed)
    return [(q, rng.normal(size=r.dof), rng.normal(size=r.dof)) for q in r.sample(n, seed)]


def close(a, b, rel=1e-12):
    """|a - b| <= rel * (1 + max |b|), elementwise."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    np.testing.assert_allclose(a, b, rtol=0, atol=rel * (1.0 + np.abs(b).max(initial=0.0)))


# -- the course's worked example (docs/course.md §4) ------------------------------------------------
# Joint 1 turns about the vertical z0 and carries a point mass m1 at distance L1 along z1, which
# lies in the horizontal plane (alpha1 = -90°); joint 2 slides along z1 and carries m2 at the
# origin of frame 2, at distance d2 from the axis. So the kinetic energy is
#   K = ½ (m1 L1² + m2 d2²) θ̇1² + ½ m2 ḋ2²,  U = const (both masses stay at height 0),
# giving M = diag(m1 L1² + m2 d2², m2) and G = 0. The only non-zero derivative of M is
# ∂m11/∂d2 = 2 m2 d2, so the Christoffel symbols h_ikm = ½(∂m_ik/∂q_m + ∂m_im/∂q_k - ∂m_km/∂q_i)
# are h112 = h121 = m2 d2 and h211 = -m2 d2 (all others 0), and
#   C = [2 m2 d2 θ̇1 ḋ2, -m2 d2 θ̇1²],  τ1 = (m1 L1² + m2 d2²) θ̈1 + 2 m2 d2 θ̇1 ḋ2,
#   F2 = m2 d̈2 - m2 d2 θ̇1²,  and C_ik = Σ_m h_ikm q̇_m = [[m2 d2 ḋ2, m2 d2 θ̇1], [-m2 d2 θ̇1, 0]].

COURSE_PARAMS = [dict(m1=2.0, L1=0.5, m2=1.5), dict(m1=0.3, L1=1.7, m2=4.0),
                 dict(m1=10.0, L1=0.05, m2=0.2)]
COURSE_STATES = [((0.3, 0.5), (1.0, 2.0), (0.0, 0.0)),
                 ((-2.1, 0.12), (-0.7, 0.4), (1.5, -3.0)),
                 ((1.0, 0.93), (3.0, -1.2), (-0.4, 0.8))]


def course_closed_form(m1, L1, m2, q, qd, qdd):
    (_, d2), (t1d, d2d), qdd = q, qd, np.asarray(qdd, float)
    M = np.array([[m1 * L1**2 + m2 * d2**2, 0.0], [0.0, m2]])
    h = np.zeros((2, 2, 2))
    h[0, 0, 1] = h[0, 1, 0] = d2 * m2          # h112 = h121
    h[1, 0, 0] = -d2 * m2                      # h211
    C = np.array([2 * d2 * m2 * t1d * d2d, -d2 * m2 * t1d**2])
    Cmat = np.array([[d2 * m2 * d2d, d2 * m2 * t1d], [-d2 * m2 * t1d, 0.0]])
    return M, h, C, Cmat, np.zeros(2), M @ qdd + C


@pytest.mark.parametrize("params", COURSE_PARAMS)
@pytest.mark.parametrize("q, qd, qdd", COURSE_STATES)
def test_course_example_literal(params, q, qd, qdd):
    r = variant("course_rp", **params)
    M, h, C, _, G, tau = course_closed_form(**params, q=q, qd=qd, qdd=qdd)
    le = lagdyn.lagrange_euler(r, q, qd, qdd)
    close(le.M, M)
    close(le.h, h)            # every h_ikm, the zero ones included
    close(le.C, C)
    close(le.G, G)
    close(le.tau, tau)
    # L5 as on the slide: J1 = m1 diag(0, 0, L1², 1) plus ∫z dm = m1 L1; J2 = m2 e4 e4ᵀ
    m1, L1, m2 = params["m1"], params["L1"], params["m2"]
    J1 = np.zeros((4, 4))
    J1[2, 2], J1[2, 3], J1[3, 2], J1[3, 3] = m1 * L1**2, m1 * L1, m1 * L1, m1
    J2 = np.zeros((4, 4))
    J2[3, 3] = m2
    close(le.J, np.array([J1, J2]))


@pytest.mark.parametrize("params", COURSE_PARAMS)
@pytest.mark.parametrize("q, qd, qdd", COURSE_STATES)
def test_course_example_robot_api(params, q, qd, qdd):
    r = variant("course_rp", **params)
    M, _, C, Cmat, G, tau = course_closed_form(**params, q=q, qd=qd, qdd=qdd)
    close(r.mass_matrix(q), M)
    close(r.coriolis(q, qd), C)
    close(r.coriolis_matrix(q, qd), Cmat)
    close(r.gravity(q), G)
    close(r.inverse_dynamics(q, qd, qdd), tau)


def test_course_file_is_the_course_example():
    """The shipped file itself, with its parameters m1 = 2, L1 = 0.5, m2 = 1.5."""
    r = robot("course_rp")
    assert r.parameters == {"m1": 2.0, "L1": 0.5, "m2": 1.5}
    q, qd, qdd = (0.4, 0.7), (1.1, -0.6), (0.3, 2.0)
    M, _, C, _, G, tau = course_closed_form(2.0, 0.5, 1.5, q, qd, qdd)
    close(r.mass_matrix(q), M)
    close(r.inverse_dynamics(q, qd, qdd), tau)


# -- the one-link warm-up (docs/course.md §1) -------------------------------------------------------
# K = ½ M L² θ̇², U = M g L sin θ (θ from the horizontal)  ⇒  τ = M L² θ̈ + M g L cos θ.

@pytest.mark.parametrize("M, L", [(1.2, 0.8), (0.05, 2.5), (30.0, 0.1)])
@pytest.mark.parametrize("theta, thd, thdd", [(0.0, 0.0, 1.0), (0.7, -2.0, 0.3),
                                              (-2.5, 4.0, -1.7), (np.pi / 2, 1.0, 0.0)])
def test_pendulum(M, L, theta, thd, thdd):
    g = 9.81                                   # the file's gravity: [0, -9.81, 0]
    r = variant("pendulum", M=M, L=L)
    tau = M * L**2 * thdd + M * g * L * np.cos(theta)
    le = lagdyn.lagrange_euler(r, [theta], [thd], [thdd])
    close(le.tau, [tau])
    close(le.M, [[M * L**2]])
    close(le.G, [M * g * L * np.cos(theta)])
    close(r.inverse_dynamics([theta], [thd], [thdd]), [tau])
    close(r.mass_matrix([theta]), [[M * L**2]])
    close(r.gravity([theta]), [M * g * L * np.cos(theta)])
    close(r.coriolis([theta], [thd]), [0.0])


# -- the Pelican (robots/pelican.yaml; Kelly, Santibáñez & Loría 2005, ch. 5) -------------------
# Two links in a vertical plane, angles from the downward vertical. With the centres of mass at
# p1 = lc1 (s1, -c1), p2 = l1 (s1, -c1) + lc2 (s12, -c12) (y up), K = ½ Σ (m_i |ṗ_i|² + I_i ω_i²)
# with ω1 = q̇1, ω2 = q̇1 + q̇2 and U = Σ m_i g y_i give (c2 = cos q2, s2 = sin q2)
#   M = [[m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 c2) + I1 + I2, m2 (lc2² + l1 lc2 c2) + I2],
#        [m2 (lc2² + l1 lc2 c2) + I2,                         m2 lc2² + I2]]
#   Christoffel matrix, with k = m2 l1 lc2 s2: [[-k q̇2, -k (q̇1 + q̇2)], [k q̇1, 0]]
#   G = [(m1 lc1 + m2 l1) g s1 + m2 lc2 g s12, m2 lc2 g s12].

PELICAN = dict(l1=0.26, l2=0.26, lc1=0.0983, lc2=0.0229, m1=6.5225, m2=2.0458, I1=0.1213, I2=0.0116)


@pytest.mark.parametrize("params", [PELICAN, dict(PELICAN, lc2=0.2, m2=5.0, I2=0.3, l1=0.7)])
def test_pelican_closed_form(params):
    r = variant("pelican", **params)
    l1, lc1, lc2, m1, m2, I1, I2 = (params[k] for k in ("l1", "lc1", "lc2", "m1", "m2", "I1", "I2"))
    g = 9.81
    for q, qd, qdd in states(r, 4, seed=3):
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
        M = np.array([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2,
                       m2 * (lc2**2 + l1 * lc2 * c2) + I2],
                      [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
        k = m2 * l1 * lc2 * s2
        Cmat = np.array([[-k * qd[1], -k * (qd[0] + qd[1])], [k * qd[0], 0.0]])
        G = np.array([(m1 * lc1 + m2 * l1) * g * s1 + m2 * lc2 * g * s12, m2 * lc2 * g * s12])
        close(r.mass_matrix(q), M)
        close(r.coriolis_matrix(q, qd), Cmat)
        close(r.gravity(q), G)
        close(r.inverse_dynamics(q, qd, qdd), M @ qdd + Cmat @ qd + G)
        close(lagdyn.lagrange_euler(r, q, qd, qdd).tau, M @ qdd + Cmat @ qd + G)


# -- the PUMA 560 in its two tables -------------------------------------------------------------
# robots/puma560.yaml (Corke's standard DH) and robots/puma560_mdh.yaml (AKB's modified DH) are
# the same arm at q_mdh = q_dh + (π, π, π, 0, 0, 0) once the four numbers their sources disagree
# on are set equal (see the file headers). Then M, C, G must agree to rounding.

PUMA_OFFSET = np.radians([180, 180, 180, 0, 0, 0])


def puma_dh_with_akb_numbers():
    return variant("puma560", d3=0.2435 - 0.0934, d4=0.4331,
                   joints={2: {"com": [-0.0203, -0.014, 0.070]}, 3: {"com": [0, -0.019, 0]}})


def test_puma_dh_and_mdh_are_the_same_arm():
    dh, mdh = puma_dh_with_akb_numbers(), robot("puma560_mdh")
    for q, qd, qdd in states(dh, 5, seed=11):
        close(dh.mass_matrix(q), mdh.mass_matrix(q + PUMA_OFFSET))
        close(dh.coriolis(q, qd), mdh.coriolis(q + PUMA_OFFSET, qd))
        close(dh.gravity(q), mdh.gravity(q + PUMA_OFFSET))
        close(dh.inverse_dynamics(q, qd, qdd), mdh.inverse_dynamics(q + PUMA_OFFSET, qd, qdd))


def test_puma_files_differ_only_by_the_documented_numbers():
    """Without the alignment the shipped files must differ (else the note in them is wrong), but
    only a little: the sources disagree by millimetres."""
    dh, mdh = robot("puma560"), robot("puma560_mdh")
    q = dh.sample(1, seed=2)[0]
    M_dh, M_mdh = dh.mass_matrix(q), mdh.mass_matrix(q + PUMA_OFFSET)
    assert np.abs(M_dh - M_mdh).max() > 1e-4
    assert np.abs(M_dh - M_mdh).max() < 0.05 * np.abs(M_mdh).max()


@pytest.mark.parametrize("name", ["puma560", "puma560_mdh"])
def test_puma_link1_completion_does_not_enter_tau(name):
    """m1 and the two inertias we added to link 1 (see the file) must not change τ."""
    base = robot(name)
    axis_moment = {"iyy": 0.35} if name == "puma560" else {"izz": 0.35}
    other = {"ixx": 0.3, "izz": 0.05} if name == "puma560" else {"ixx": 0.3, "iyy": 0.05}
    changed = variant(name, m1=25.0, joints={0: {"inertia": {**axis_moment, **other}}})
    for q, qd, qdd in states(base, 3, seed=5):
        close(changed.inverse_dynamics(q, qd, qdd), base.inverse_dynamics(q, qd, qdd))
        close(changed.mass_matrix(q), base.mass_matrix(q))


# -- properties of every model --------------------------------------------------------------------

@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_mass_matrix_symmetric_positive_definite(name):
    r = robot(name)
    for q in r.sample(6, seed=0):
        M = r.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0, f"{name}: M is not positive definite at {q}"


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_mdot_minus_2c_is_skew_symmetric(name):
    """Ṁ = dM/dt along q̇ by central differences; N = Ṁ - 2 C(q, q̇) must satisfy N + Nᵀ = 0."""
    r = robot(name)
    eps = 1e-6
    for q, qd, _ in states(r, 4, seed=1):
        Mdot = (r.mass_matrix(q + eps * qd) - r.mass_matrix(q - eps * qd)) / (2 * eps)
        N = Mdot - 2 * r.coriolis_matrix(q, qd)
        scale = np.abs(Mdot).max()
        roundoff = 1e-8 * np.abs(r.mass_matrix(q)).max()      # ~ 1e-16 |M| / eps, with margin
        assert np.abs(N + N.T).max() <= 1e-6 * scale + roundoff, name
        if r.dof > 1:
            # The check discriminates: another factorization with the same product C q̇,
            # C'_ik = Σ_m (∂m_ik/∂q_m - ½ ∂m_km/∂q_i) q̇_m, is not skew-symmetric.
            dM = np.array([(r.mass_matrix(q + eps * e) - r.mass_matrix(q - eps * e)) / (2 * eps)
                           for e in np.eye(r.dof)])                     # dM[m] = ∂M/∂q_m
            C_alt = np.einsum("mik,m->ik", dM, qd) - 0.5 * np.einsum("ikm,m->ik", dM, qd)
            close(C_alt @ qd, r.coriolis(q, qd), rel=1e-6)
            N_alt = Mdot - 2 * C_alt
            assert np.abs(N_alt + N_alt.T).max() > 1e-3 * scale, name


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_coriolis_matrix_times_qd_is_coriolis(name):
    r = robot(name)
    for q, qd, _ in states(r, 4, seed=2):
        close(r.coriolis_matrix(q, qd) @ qd, r.coriolis(q, qd), rel=1e-11)


def _literal_cases():
    for name in ALL_ROBOTS:
        dof = robot(name).dof
        if dof <= LITERAL_MAX_DOF:
            yield pytest.param(name, 3, id=name)
        elif name == "baxter":
            yield pytest.param(name, 1, id=name)


@pytest.mark.parametrize("name, n", list(_literal_cases()))
def test_fast_equals_literal(name, n):
    r = robot(name)
    for q, qd, qdd in states(r, n, seed=4):
        le = lagdyn.lagrange_euler(r, q, qd, qdd)
        M, C, G = r.mass_matrix(q), r.coriolis(q, qd), r.gravity(q)
        close(M, le.M, rel=1e-11)
        close(C, le.C, rel=1e-11)
        close(G, le.G, rel=1e-11)
        close(r.inverse_dynamics(q, qd, qdd), le.tau, rel=1e-11)
        close(r.forward_kinematics(q), le.A0, rel=1e-12)
        # h by L7, contracted with q̇: C_ik = Σ_m h_ikm q̇_m
        close(r.coriolis_matrix(q, qd), np.einsum("ikm,m->ik", le.h, qd), rel=1e-11)


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_forward_dynamics_inverts_inverse_dynamics(name):
    r = robot(name)
    for q, qd, qdd in states(r, 4, seed=6):
        tau = r.inverse_dynamics(q, qd, qdd)
        qdd2 = r.forward_dynamics(q, qd, tau)
        # accuracy of a linear solve: a few ulps times the condition number of M
        tol = 1e-13 * np.linalg.cond(r.mass_matrix(q)) * (1 + np.abs(qdd).max())
        np.testing.assert_allclose(qdd2, qdd, rtol=0, atol=tol)


@pytest.mark.parametrize("name", ALL_ROBOTS)
def test_batched_equals_per_sample(name):
    r = robot(name)
    rng = np.random.default_rng(7)
    Q = r.sample(5, seed=7)
    QD, QDD = rng.normal(size=Q.shape), rng.normal(size=Q.shape)
    TAU = rng.normal(size=Q.shape)
    batched = {
        "forward_kinematics": r.forward_kinematics(Q),
        "mass_matrix": r.mass_matrix(Q),
        "coriolis": r.coriolis(Q, QD),
        "coriolis_matrix": r.coriolis_matrix(Q, QD),
        "gravity": r.gravity(Q),
        "inverse_dynamics": r.inverse_dynamics(Q, QD, QDD),
        "forward_dynamics": r.forward_dynamics(Q, QD, TAU),
    }
    for b in range(len(Q)):
        single = {
            "forward_kinematics": r.forward_kinematics(Q[b]),
            "mass_matrix": r.mass_matrix(Q[b]),
            "coriolis": r.coriolis(Q[b], QD[b]),
            "coriolis_matrix": r.coriolis_matrix(Q[b], QD[b]),
            "gravity": r.gravity(Q[b]),
            "inverse_dynamics": r.inverse_dynamics(Q[b], QD[b], QDD[b]),
            "forward_dynamics": r.forward_dynamics(Q[b], QD[b], TAU[b]),
        }
        for key, value in single.items():
            assert batched[key][b].shape == value.shape, key
            close(batched[key][b], value, rel=1e-12)


def test_every_bundled_robot_is_physical():
    """Bundled robot files load without allow_nonphysical and without warnings."""
    for name in BUNDLED:
        r = robot(name)
        assert not r.warnings, (name, r.warnings)
        data = yaml.safe_load(bundled()[name].read_text(encoding="utf-8"))
        assert not data.get("allow_nonphysical", False), name
