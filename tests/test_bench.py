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


# -- routes that cannot run on a robot are skipped, with their reason ----------------------------
def test_a_chain_built_in_memory_is_not_timed_in_rtb():
    """rtb reads the robot file itself; a synthetic chain has none. measure() leaves rtb out and
    says why, the other engines time it."""
    from reference.engines import ENGINES
    skipped: dict = {}
    out = bench.measure(bench.chain(3), batch=20, repeats=1, routes=ENGINES, skipped=skipped)
    assert sorted(out) == ["drake", "mujoco", "pinocchio"]
    assert list(skipped) == ["rtb"] and "reads the robot file as written" in skipped["rtb"]


def test_no_route_left_is_an_empty_result_not_an_error(load):
    skipped: dict = {}
    assert bench.measure(load("panda"), batch=20, repeats=1, routes=("rtb",), skipped=skipped) == {}
    assert "does not take urdf robots" in skipped["rtb"]


def test_scaling_with_every_route_skips_rtb_on_the_chains():
    skipped: dict = {}
    costs, exponents = bench.scaling(sizes=(2, 4), literal_sizes=(2,), batch=50, repeats=1, skipped=skipped)
    assert "rtb" not in costs and "rtb" not in exponents
    assert "reads the robot file as written" in skipped["rtb"]
    assert set(costs) | set(skipped) == set(bench.ROUTES) and not set(costs) & set(skipped)
    assert costs["literal"].keys() == {2} and all(costs[r].keys() == {2, 4} for r in costs if r != "literal")
    assert all(v > 0 and np.isfinite(v) for by_n in costs.values() for v in by_n.values())
    assert set(exponents) == set(costs) - {"literal"}     # one size: no slope


def test_scaling_of_the_christoffel_matrix_comes_from_the_same_runs():
    """`also={"Cmat": {}}`: the C matrix's costs and exponents, for the routes that compute it
    (fast, Pinocchio from Python and native), beside M+C+G's."""
    also: dict = {"Cmat": {}}
    costs, _ = bench.scaling(sizes=(2, 4), literal_sizes=(), batch=50, repeats=1,
                             routes=("fast", "pinocchio", "mujoco"), also=also)
    cmat, exponents = also["Cmat"]
    assert set(cmat) == {"fast", "pinocchio"} and set(costs) == {"fast", "pinocchio", "mujoco"}
    assert all(by_n.keys() == {2, 4} and all(v > 0 for v in by_n.values()) for by_n in cmat.values())
    assert set(exponents) == {"fast", "pinocchio"}


def test_bench_command_runs_to_the_end(tmp_path, capsys):
    """`lagdyn bench` over the default robots, every route, the scaling sweep included: exit 0,
    and the JSON names rtb as skipped on URDF robots and on the chains, timed on course_rp."""
    import json

    from lagdyn.cli import COMMANDS, run
    from reference.cli import ENGINE_COMMANDS
    out = tmp_path / "bench.json"
    argv = ["bench", "--batch", "20", "--repeats", "1", "--literal-samples", "1", "--no-sweep", "--json", out]
    assert run({**COMMANDS, **ENGINE_COMMANDS}, list(map(str, argv))) == 0
    data = json.loads(out.read_text())
    assert "rtb" in data["robots"]["course-rp"]["us_per_sample"]
    assert "urdf" in data["robots"]["panda"]["skipped"]["rtb"] and "rtb" not in data["robots"]["panda"]["us_per_sample"]
    assert "reads the robot file as written" in data["scaling_skipped"]["rtb"]
    assert "rtb" not in data["scaling_us_per_sample"] and "fast" in data["scaling"]
    assert "fast" in data["scaling_cmat"] and "mujoco" not in data["scaling_cmat_us_per_sample"]
    text = capsys.readouterr().out
    assert "rtb skipped on panda: rtb does not take urdf robots" in text
    assert "rtb skipped on the synthetic chains: rtb reads the robot file as written" in text


@pytest.mark.parametrize("argv, needle", [
    (["some/missing.yaml"], "some/missing.yaml: no such file"),
    (["panda", "--routes", "nonsense"], "--routes"),
    (["course_rp", "--json", "."], "--json: . is a folder"),
])
def test_bench_usage_errors_exit_2_in_one_line(argv, needle, capsys):
    from lagdyn.cli import COMMANDS, run
    from reference.cli import ENGINE_COMMANDS
    try:
        code = run({**COMMANDS, **ENGINE_COMMANDS}, ["bench", *argv])
    except SystemExit as e:                    # argparse's own errors
        code = e.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err
