"""lagdyn.one_state: the one-state kernel gives the batch kernels' numbers bit for bit, for any
robot, state and array kind; it refuses a state that is not finite; the path of a generator
given apart from the motion agrees with the along-z path; it compiles once per quantity."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lagdyn import arrays, fast, kernels as K, one_state as O
from lagdyn.robotfile import robot_from_dict
from reference.bench import chain

from strategies import examples, states

ROBOTS = ("course_rp", "pendulum", "puma560_mdh", "panda", "ur5", "baxter")


def _mixed_chain():
    """A chain with prismatic joints among the revolute ones (course_rp has one)."""
    rows = []
    for i, kind in enumerate(("revolute", "prismatic", "revolute", "prismatic", "revolute")):
        row = {"name": f"j{i}", "type": kind, "a": 0.1 * (i + 1), "alpha": [0.0, 1.5707963267948966][i % 2],
               "link": {"mass": 1.0 + i, "com": [0.02 * i, -0.01, 0.03],
                        "inertia": {"ixx": 0.02, "iyy": 0.03, "izz": 0.04, "ixy": 0.001}}}
        row["d" if kind == "revolute" else "theta"] = 0.05 * i
        rows.append(row)
    return robot_from_dict({"name": "mixed", "joints": rows}, "<mixed>")


def _each(r, q, qd, qdd):
    """Every quantity with a one-state kernel, for one state (n,) or a batch (B, n)."""
    return {"M": fast.mass_matrix(r, q), "G": fast.gravity(r, q), "C": fast.coriolis(r, q, qd),
            "tau": fast.inverse_dynamics(r, q, qd, qdd), "qdd": fast.forward_dynamics(r, q, qd, qdd)}


def _batch_row(r, q, qd, qdd):
    """Each quantity of the state (q, q̇, q̈) computed by the batch kernels: row 0 of a batch of
    two (a batch of one would take the one-state kernel too)."""
    other = [np.roll(x, 1) for x in (q, qd, qdd)]
    two = _each(r, *(np.vstack([x, y]) for x, y in zip((q, qd, qdd), other)))
    return {k: v[0] for k, v in two.items()}


def _same_as_the_batch_kernels(r, q, qd, qdd):
    one = _each(r, q, qd, qdd)
    batch = _batch_row(r, q, qd, qdd)
    for k in one:
        np.testing.assert_array_equal(one[k], batch[k], err_msg=k)
    return one


@pytest.mark.parametrize("name", ROBOTS)
def test_one_state_equals_the_batch_kernels_bit_for_bit(name, load):
    r = load(name)

    @settings(max_examples=examples(0.5))
    @given(states(r))
    def check(s):
        _same_as_the_batch_kernels(r, *s)
    check()


def test_prismatic_joints_and_long_chains():
    for r in (_mixed_chain(), chain(40, seed=3)):
        rng = np.random.default_rng(1)
        for _ in range(5):
            q, qd, qdd = rng.normal(size=(3, r.dof))
            _same_as_the_batch_kernels(r, q, qd, qdd)


@settings(max_examples=examples(0.5))
@given(t=st.floats(K.SINCOS_BOUND * 0.999, 1e15), negative=st.booleans())
def test_angles_beyond_the_exact_reduction(load, t, negative):
    """|q| past kernels.SINCOS_BOUND: libm's sin and cos, in both paths alike."""
    r = load("puma560")
    q = np.full(r.dof, -t if negative else t)
    one = _same_as_the_batch_kernels(r, q, np.ones(r.dof), np.ones(r.dof))
    assert all(np.isfinite(v).all() for v in one.values())


def test_any_strides_and_writability_give_the_same_numbers(load):
    r = load("panda")
    rng = np.random.default_rng(4)
    q, qd, qdd = r.sample(1, seed=4)[0], rng.normal(size=r.dof), rng.normal(size=r.dof)
    want = _each(r, q, qd, qdd)

    def kinds(x):
        frozen = x.copy()
        frozen.flags.writeable = False
        yield frozen
        yield np.repeat(x, 3)[::3]                          # strided
        yield x[::-1].copy()[::-1]                          # negative stride
        yield np.vstack([x, x]).T[:, 1]                     # a column
        yield np.broadcast_to(x, (2, x.size))[1]            # read-only view of a broadcast
        raw = np.zeros(8 * x.size + 1, np.uint8)[1:].view(np.float64)   # not 8-byte aligned
        raw[:] = x
        yield raw
        yield x.tolist()                                    # converted (lagdyn.states)

    for a, b, c in zip(kinds(q), kinds(qd), kinds(qdd)):
        got = _each(r, a, b, c)
        for k in want:
            np.testing.assert_array_equal(got[k], want[k], err_msg=k)
    assert len(O.evaluate.overloads) == len(O.SIGNATURES), O.evaluate.signatures    # no more


_READS = {                     # quantity: (its call on states s, how many states it reads)
    "M": (lambda r, s: fast.mass_matrix(r, s[0]), 1),
    "G": (lambda r, s: fast.gravity(r, s[0]), 1),
    "C": (lambda r, s: fast.coriolis(r, s[0], s[1]), 2),
    "tau": (lambda r, s: fast.inverse_dynamics(r, *s), 3),
    "qdd": (lambda r, s: fast.forward_dynamics(r, *s), 3),
}


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_state_that_is_not_finite_is_refused_and_the_next_call_is_right(bad, load):
    r = load("ur5")
    q, v = r.sample(1, seed=5)[0], np.full(r.dof, 0.3)
    want = _each(r, q, v, v)
    for name, (call, reads) in _READS.items():
        for k in range(reads):
            s = [q.copy(), v.copy(), v.copy()]
            s[k][2] = bad
            with pytest.raises(ValueError, match=r"entry \(0, 2\) is .*(nan|inf)"):
                call(r, s)
    got = _each(r, q, v, v)                      # the work array holds nothing from the refused calls
    for k in want:
        np.testing.assert_array_equal(got[k], want[k], err_msg=k)


@pytest.mark.parametrize("name", ["panda", "baxter", "course_rp"])
def test_a_generator_given_apart_from_the_motion_agrees_with_the_along_z_path(name, load):
    """Every joint of a DH or URDF robot moves about its frame's z axis (STANDARD); the path that
    carries the generator Ad(F_p) Q_i apart (taken where rounding makes the two differ) must give
    the same model."""
    r = load(name)
    rng = np.random.default_rng(6)
    q, qd, qdd = r.sample(1, seed=6)[0], rng.normal(size=r.dof), rng.normal(size=r.dof)
    want = _each(r, q, qd, qdd)
    twin = r.replace()
    c = arrays.Compiled(twin)
    pack = c.pack.copy()
    for i in range(twin.dof):
        pack[K.HEAD + i * K.RECORD + K.STANDARD] = 0.0
    pack.flags.writeable = False
    c.pack = pack
    twin.__dict__[arrays.CACHE_KEY] = c
    one, batch = _each(twin, q, qd, qdd), _batch_row(twin, q, qd, qdd)
    for k in want:
        s = max(1.0, np.abs(want[k]).max())
        np.testing.assert_allclose(one[k], want[k], rtol=0, atol=1e-12 * s, err_msg=k)
        np.testing.assert_array_equal(batch[k], one[k], err_msg=k)


def test_the_work_array_keeps_the_base_at_rest():
    n = 3
    w = O.work(n)
    base = w[n * O.RECORD_ONE:(n + 1) * O.RECORD_ONE]
    np.testing.assert_array_equal(base[O.F_[0]:O.F_[-1] + 1].reshape(3, 4), np.eye(3, 4))
    assert not base[O.OW[0]:O.DV[-1] + 1].any()
    assert w.size == (n + 1) * O.RECORD_ONE + 2 * n


def test_a_batch_of_one_takes_the_one_state_kernels_and_keeps_its_shape(load):
    r = load("baxter")
    rng = np.random.default_rng(8)
    q, qd, qdd = r.sample(1, seed=8), rng.normal(size=(1, r.dof)), rng.normal(size=(1, r.dof))
    one = _each(r, q[0], qd[0], qdd[0])
    batch = _each(r, q, qd, qdd)
    two = _each(r, np.vstack([q, q]), np.vstack([qd, qd]), np.vstack([qdd, qdd]))
    for k in one:
        assert batch[k].shape == (1,) + one[k].shape, k
        np.testing.assert_array_equal(batch[k][0], one[k], err_msg=k)
        np.testing.assert_array_equal(two[k][1], one[k], err_msg=k)      # the batch kernels
    assert fast.link_poses(r, q).shape == (1, r.dof, 4, 4)


def test_threads_share_a_robot_safely(load):
    """The kernels hold the GIL, so threads calling one robot (one work array) never overlap."""
    from concurrent.futures import ThreadPoolExecutor
    r = load("panda")
    rng = np.random.default_rng(9)
    Q, QD = r.sample(8, seed=9), rng.normal(size=(8, r.dof))
    want = [(fast.mass_matrix(r, q), fast.inverse_dynamics(r, q, v, v)) for q, v in zip(Q, QD)]

    def work(k):
        for _ in range(300):
            M, tau = fast.mass_matrix(r, Q[k]), fast.inverse_dynamics(r, Q[k], QD[k], QD[k])
            if not (np.array_equal(M, want[k][0]) and np.array_equal(tau, want[k][1])):
                return False
        return True

    with ThreadPoolExecutor(4) as pool:
        assert all(pool.map(work, range(8)))
