"""The kernels' own sin q and cos q (lagdyn.kernels.SINCOS) against libm's (np.sin, np.cos):
within 1 ulp where the kernels reduce q themselves (|q| ≤ SINCOS_BOUND), and within 1 ulp of
the exact value (mpmath), equal beyond, where they call libm; seen through the public API (a
one-joint robot's pose) and in the work array."""
from __future__ import annotations

import mpmath
import numpy as np
import pytest
from hypothesis import given, strategies as st
from hypothesis.extra import numpy as hnp

import lagdyn
from lagdyn import arrays, kernels as K

BOUND = K.SINCOS_BOUND
HUGE = np.finfo(float).max
PIO2 = (1.57079632673412561417e+00, 6.07710050630396597660e-11, 2.02226624871116645580e-21)


@pytest.fixture(scope="module")
def pendulum():
    return lagdyn.load("pendulum")      # one revolute joint about z0, no offsets: ⁰A_1 = Rz(q)


def _cos_sin(robot, q):
    """cos q and sin q as the fast path computes them: the pose of the pendulum's link
    (in batches of 2^16, so that the poses of millions of arguments are never all held)."""
    q = np.asarray(q, float)
    c, s = np.empty_like(q), np.empty_like(q)
    for i in range(0, len(q), 2 ** 16):
        A = robot.forward_kinematics(q[i:i + 2 ** 16, None])
        c[i:i + 2 ** 16], s[i:i + 2 ** 16] = A[:, 0, 0, 0], A[:, 0, 1, 0]
    return c, s


def _within_one_ulp(robot, q):
    c, s = _cos_sin(robot, q)
    for ours, libm in ((c, np.cos(q)), (s, np.sin(q))):
        ulps = np.abs(ours - libm) / np.spacing(np.abs(libm))
        assert ulps.max() <= 1.0, (q[np.argmax(ulps)], ulps.max())


def _near_multiples_of_half_pi(k):
    """The doubles nearest k·π/2 (the reduction's hardest arguments) and their neighbours."""
    k = np.asarray(k, float)
    x = k * PIO2[0] + (k * PIO2[1] + k * PIO2[2])
    return np.concatenate([x, np.nextafter(x, -np.inf), np.nextafter(x, np.inf)])


def test_the_bound_is_where_the_reduction_is_exact():
    """|q| ≤ SINCOS_BOUND gives |k| ≤ 2^20, so that k times each 33-bit part of π/2 is exact."""
    assert BOUND <= 2.0 ** 20 * np.pi / 2
    k = np.rint(np.array([BOUND, -BOUND]) * K._INV_PIO2)
    assert np.abs(k).max() <= 2.0 ** 20
    for part in PIO2:
        mantissa, _ = np.frexp(part)
        assert (mantissa * 2.0 ** 33) % 1 == 0       # at most 33 significant bits


def test_within_one_ulp_of_libm_near_every_multiple_of_half_pi_in_range(pendulum):
    k = np.arange(-2 ** 20, 2 ** 20 + 1)
    _within_one_ulp(pendulum, _near_multiples_of_half_pi(k))


def test_within_one_ulp_of_libm_on_a_million_arguments(pendulum):
    rng = np.random.default_rng(3)
    q = np.concatenate([rng.uniform(-BOUND, BOUND, 300_000), rng.uniform(-7, 7, 300_000),
                        np.exp(rng.uniform(-745, np.log(BOUND), 400_000)) * rng.choice([-1, 1], 400_000),
                        [BOUND, -BOUND, np.pi / 4, -np.pi / 4, 2.0 ** -27, 2.0 ** -26, 5e-324]])
    _within_one_ulp(pendulum, q)


def test_within_one_ulp_of_the_exact_value_where_it_differs_from_libm(pendulum):
    """Where ours and libm's differ (by 1 ulp), ours is still less than 1 ulp from the exact
    value, as fdlibm's bound says: the tail of the reduction (lo) is what keeps it so."""
    rng = np.random.default_rng(5)
    q = np.concatenate([rng.uniform(-BOUND, BOUND, 100_000), rng.uniform(-7, 7, 100_000),
                        _near_multiples_of_half_pi(rng.integers(-2 ** 20, 2 ** 20, 20_000))])
    c, s = _cos_sin(pendulum, q)
    mpmath.mp.prec = 160
    for ours, libm, exact in ((c, np.cos(q), mpmath.cos), (s, np.sin(q), mpmath.sin)):
        differ = np.flatnonzero(ours != libm)[:1500]
        assert len(differ) > 100                      # the two are not one function
        for i in differ:
            e = exact(mpmath.mpf(q[i]))
            assert abs(mpmath.mpf(ours[i]) - e) < np.spacing(abs(float(e))), q[i]


@given(hnp.arrays(np.float64, st.integers(1, 64),
                  elements=st.floats(-BOUND, BOUND, allow_subnormal=True)))
def test_within_one_ulp_of_libm_up_to_the_bound(q):
    _within_one_ulp(lagdyn.load("pendulum"), q)


@given(st.lists(st.tuples(st.integers(-2 ** 20, 2 ** 20), st.integers(-3, 3)), min_size=1, max_size=32))
def test_within_one_ulp_of_libm_a_few_ulps_from_multiples_of_half_pi(ks):
    k, d = np.array(ks).T
    x = _near_multiples_of_half_pi(k)[:len(k)]
    for step in range(3):
        x = np.where(np.abs(d) > step, np.nextafter(x, np.where(d > 0, np.inf, -np.inf)), x)
    _within_one_ulp(lagdyn.load("pendulum"), x[np.abs(x) <= BOUND])


@given(hnp.arrays(np.float64, st.integers(1, 64),
                  elements=st.floats(np.nextafter(BOUND, np.inf), HUGE)),
       hnp.arrays(np.bool_, 64))
def test_equal_to_libm_beyond_the_bound(mag, negative):
    q = np.where(negative[:len(mag)], -mag, mag)
    c, s = _cos_sin(lagdyn.load("pendulum"), q)
    np.testing.assert_array_equal(c, np.cos(q))
    np.testing.assert_array_equal(s, np.sin(q))


def test_equal_to_libm_at_the_edges(pendulum):
    q = np.array([np.nextafter(BOUND, np.inf), -np.nextafter(BOUND, np.inf), 2e6, 1e22, 1e300,
                  -1e300, HUGE, -HUGE, 0.0, 5e-324, -5e-324, 1e-310, 2.0 ** -28, -1e-20])
    c, s = _cos_sin(pendulum, q)
    np.testing.assert_array_equal(c, np.cos(q))
    np.testing.assert_array_equal(s, np.sin(q))


def test_the_work_array_slots_of_revolute_prismatic_and_lanes_past_the_batch():
    """course_rp: joint 0 revolute (cos, sin, 0), joint 1 prismatic (1, 0, q); in a chunk of
    3 samples the fourth lane holds q = 0; sin(−0) = −0 as libm has it."""
    r = lagdyn.load("course_rp")
    c = arrays.of(r)
    q = np.array([[-0.0, 0.25], [2.5, -1.0], [3e6, 7.0], [9.0, 9.0]])
    r.mass_matrix(q)
    K.kinematics(q, 0, 3, c.pack, c.work, True)
    w = c.work.reshape(r.dof + 1, K.SLOTS, K.LANES)
    cos, sin, dq = (int(s) // K.LANES for s in (K.COS, K.SIN, K.DQ))
    np.testing.assert_array_equal(w[0, cos, [0, 2, 3]], [1.0, np.cos(3e6), 1.0])
    np.testing.assert_array_equal(w[0, sin, [0, 2, 3]], [-0.0, np.sin(3e6), 0.0])
    assert np.signbit(w[0, sin, 0]) and not np.signbit(w[0, sin, 3])
    assert abs(w[0, cos, 1] - np.cos(2.5)) <= np.spacing(abs(np.cos(2.5)))
    assert abs(w[0, sin, 1] - np.sin(2.5)) <= np.spacing(abs(np.sin(2.5)))
    np.testing.assert_array_equal(w[0, dq], 0.0)
    np.testing.assert_array_equal(w[1, cos], 1.0)
    np.testing.assert_array_equal(w[1, sin], 0.0)
    np.testing.assert_array_equal(w[1, dq], [0.25, -1.0, 7.0, 0.0])
