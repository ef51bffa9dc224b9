"""lagdyn bench's native routes: the programs build, and their numbers are Pinocchio's and MuJoCo's.

No timing is asserted (speed is measured by `lagdyn bench`, not tested). The C++ program takes
about a minute to build the first time on a machine; it is cached (reference.native.cache_dir)
and built once per test session.
"""
from __future__ import annotations

import shutil

import mujoco
import numpy as np
import pinocchio as pin
import pytest

import reference
from reference import bench, native

needs_compiler = pytest.mark.skipif(shutil.which("g++") is None and shutil.which("c++") is None,
                                    reason="no C++ compiler on PATH: the native routes are skipped")
CHECK = 4


@pytest.fixture(scope="session")
def panda_states(load):
    robot = load("panda")
    return robot, bench.states(robot, 50, seed=3)


@needs_compiler
def test_native_pinocchio_agrees_with_python_pinocchio(panda_states):
    robot, (q, qd, qdd, tau) = panda_states
    eng = reference.engine("pinocchio", robot)
    times, got = native.pinocchio(eng, q, qd, qdd, tau, repeats=1, check=CHECK)
    assert set(times) == set(native.PINOCCHIO_ROUTES.values()) and all(t > 0 for t in times.values())
    m, d = eng.model, eng.data
    Q, V, A, T = (eng.to_engine_q(q), eng.to_engine_v(qd), eng.to_engine_v(qdd), eng.to_engine_v(tau))
    for b in range(CHECK):
        M = pin.crba(m, d, Q[b]).copy()
        M = np.triu(M) + np.triu(M, 1).T
        expected = {"M": M, "nle": pin.nonLinearEffects(m, d, Q[b], V[b]).copy(),
                    "G": pin.computeGeneralizedGravity(m, d, Q[b]).copy(),
                    "tau": pin.rnea(m, d, Q[b], V[b], A[b]).copy(),
                    "qdd": pin.aba(m, d, Q[b], V[b], T[b]).copy(),
                    "Cmat": pin.computeCoriolisMatrix(m, d, Q[b], V[b]).copy()}
        for name, want in expected.items():
            np.testing.assert_allclose(got[name][b], want, rtol=1e-10, atol=1e-10 * max(1, np.abs(want).max()),
                                       err_msg=f"native {name}, sample {b}")


@needs_compiler
def test_native_mujoco_agrees_with_python_mujoco(panda_states):
    robot, (q, qd, qdd, tau) = panda_states
    eng = reference.engine("mujoco", robot)
    times, got = native.mujoco(eng, q, qd, qdd, tau, repeats=1, check=CHECK)
    assert set(times) == set(native.MUJOCO_ROUTES.values())
    m = eng.model
    d = mujoco.MjData(m)
    Q, V, A, T = (eng.to_engine_q(q), eng.to_engine_v(qd), eng.to_engine_v(qdd), eng.to_engine_v(tau))
    for b in range(CHECK):
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = Q[b], V[b], T[b]
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        bias, qacc = d.qfrc_bias.copy(), d.qacc.copy()
        d.qacc[:] = A[b]
        mujoco.mj_inverse(m, d)
        for name, want in {"M": M, "bias": bias, "qdd": qacc, "tau": d.qfrc_inverse.copy()}.items():
            np.testing.assert_allclose(got[name][b], want, rtol=1e-9, atol=1e-9 * max(1, np.abs(want).max()),
                                       err_msg=f"native mujoco {name}, sample {b}")


def test_a_missing_compiler_is_one_line(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(native.NativeUnavailable) as info:
        native.build("pinocchio")
    assert "\n" not in str(info.value) and "compiler" in str(info.value)


def test_every_registered_engine_is_a_route():
    """bench takes its engines from the registry: a DH robot file is timed in all four, a URDF
    in those that take it (rtb refuses URDF robots)."""
    import lagdyn
    from reference import bench
    from reference.engines import ENGINES, engines_for
    assert set(ENGINES) <= set(bench.ROUTES)
    for name in ("course_rp", "double_pendulum"):
        robot = lagdyn.load(name)
        out = bench.measure(robot, batch=20, repeats=1, routes=ENGINES)
        assert sorted(out) == sorted(engines_for(robot))
        assert all(v > 0 and np.isfinite(v) for parts in out.values() for v in parts.values())
