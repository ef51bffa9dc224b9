"""lagdyn.simulate and `lagdyn simulate`: the three integrators against closed forms, their
energy drift orders, explicit Euler's instability on the pendulum, Pinocchio's ABA integrated the
same way, and MuJoCo's own Euler and RK4."""
from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

import lagdyn
from lagdyn.catalog import standard_arms
from lagdyn.model import Joint, Link, Robot
from lagdyn.simulation import SimulationError, energy, integrate, simulate

INTEGRATORS = ("euler", "semi_implicit", "rk4")
PENDULUM_OMEGA = np.sqrt(9.81 / 0.8)          # √(g/L) of robots/pendulum.yaml (a point mass)


def load(name):
    path = standard_arms().get(name)
    if path is not None and not path.exists():
        pytest.skip(f"example-robot-data does not provide {name}")
    return lagdyn.load(name)


def falling_slider(mass=2.0, g=9.81) -> Robot:
    """One prismatic joint along the vertical: q̈ = −g whatever the state."""
    joint = Joint(name="z", type="prismatic", parent=-1, pre=np.eye(4), axis=np.array([0, 0, 1.0]),
                  post=np.eye(4), limits=(-10.0, 10.0))
    link = Link(name="block", mass=mass, com=np.zeros(3), inertia=np.eye(3) * 1e-3)
    return Robot(name="slider", joints=[joint], links=[link], g=np.array([0, 0, -g]))


# -- the steps, exactly ---------------------------------------------------------------------------

def test_constant_acceleration_closed_forms():
    """q̈ = −g: the course's Euler (a Taylor step exact to second order) and RK4 are exact;
    semi-implicit Euler lands ½ g T Δt low."""
    robot, g, q0, v0, dt, T = falling_slider(), 9.81, 1.0, 2.0, 0.01, 1.0
    exact = lambda t: q0 + v0 * t - 0.5 * g * t**2
    for integrator in ("euler", "rk4"):
        s = simulate(robot, [q0], [v0], 0.0, dt, T, integrator)
        np.testing.assert_allclose(s.q[:, 0], exact(s.t), atol=1e-12)
        np.testing.assert_allclose(s.qd[:, 0], v0 - g * s.t, atol=1e-12)
    s = simulate(robot, [q0], [v0], 0.0, dt, T, "semi_implicit")
    np.testing.assert_allclose(s.q[:, 0], exact(s.t) - 0.5 * g * s.t * dt, atol=1e-12)
    # a force balancing gravity holds the block still
    s = simulate(robot, [q0], [0.0], [2.0 * g], dt, T, "euler")
    np.testing.assert_allclose(s.q[:, 0], q0, atol=1e-13)


def test_one_step_of_each_integrator():
    robot = lagdyn.load("pelican")
    q, qd, tau, h = np.array([0.3, -0.4]), np.array([1.0, 0.5]), np.array([2.0, -1.0]), 0.01
    f = lambda q, qd: robot.forward_dynamics(q, qd, tau)
    a = f(q, qd)
    s = simulate(robot, q, qd, tau, h, h, "euler")            # docs/course.md §6
    np.testing.assert_allclose(s.qd[1], qd + a * h, rtol=1e-15)
    np.testing.assert_allclose(s.q[1], q + qd * h + 0.5 * a * h * h, rtol=1e-15)
    s = simulate(robot, q, qd, tau, h, h, "semi_implicit")
    np.testing.assert_allclose(s.qd[1], qd + a * h, rtol=1e-15)
    np.testing.assert_allclose(s.q[1], q + (qd + a * h) * h, rtol=1e-15)
    # RK4: the error of one step is O(h⁵), so halving h divides it by about 2⁵ = 32 (against RK4
    # with 64 substeps, whose own error is some 10⁹ times smaller)
    def one_step_error(h):
        exact = simulate(robot, q, qd, tau, h / 64, h, "rk4")
        return np.abs(simulate(robot, q, qd, tau, h, h, "rk4").q[1] - exact.q[-1]).max()
    assert one_step_error(0.02) / one_step_error(0.01) == pytest.approx(32, rel=0.25)


def test_result_layout_and_time_grid():
    robot = lagdyn.load("pelican")
    s = simulate(robot, [0.1, 0.2], [0.0, 1.0], 0.0, 0.01, 0.105, "rk4")     # until t >= t_f
    assert s.t.shape == (12,) and s.q.shape == s.qd.shape == s.tau.shape == (12, 2)
    assert s.t[0] == 0 and s.t[-1] == pytest.approx(0.11) and s.energy.shape == (12,)
    np.testing.assert_array_equal(s.q[0], [0.1, 0.2])
    np.testing.assert_array_equal(s.qd[0], [0.0, 1.0])
    assert len(simulate(robot, [0, 0], [0, 0], 0.0, 0.1, 1.0).t) == 11       # 1.0/0.1 is 10 steps


def test_energy_is_the_course_one():
    """Pendulum: K = ½ M L² θ̇², U = M g L sin θ (gravity −y, θ from the horizontal)."""
    robot = lagdyn.load("pendulum")
    M, L = robot.parameters["M"], robot.parameters["L"]
    q, qd = np.array([[0.3], [-1.0]]), np.array([[2.0], [0.5]])
    K, U = energy(robot, q, qd)
    np.testing.assert_allclose(K, 0.5 * M * L**2 * qd[:, 0] ** 2, rtol=1e-14)
    np.testing.assert_allclose(U, M * 9.81 * L * np.sin(q[:, 0]), rtol=1e-14)


def test_torque_as_constant_rows_or_function_agree():
    robot = lagdyn.load("puma560")
    q0, qd0, dt, T = robot.sample(1, 0)[0], np.zeros(6), 0.01, 0.2
    tau = np.linspace(-1, 1, 6)
    ref = simulate(robot, q0, qd0, tau, dt, T, "rk4")
    for form in (np.tile(tau, (20, 1)), np.tile(tau, (21, 1)), lambda t, q, qd: tau):
        s = simulate(robot, q0, qd0, form, dt, T, "rk4")
        np.testing.assert_array_equal(s.q, ref.q)
    np.testing.assert_array_equal(ref.tau, np.tile(tau, (21, 1)))
    # rows change the torque from one step to the next; a function sees the state
    rows = np.zeros((20, 6))
    rows[10:] = tau
    s = simulate(robot, q0, qd0, rows, dt, T, "euler")
    np.testing.assert_array_equal(s.q[:11], simulate(robot, q0, qd0, 0.0, dt, 0.1, "euler").q)
    pelican = lagdyn.load("pelican")
    damped = simulate(pelican, [0.5, 0.5], [0, 0], lambda t, q, qd: -0.5 * qd, dt, 2.0, "rk4")
    free = simulate(pelican, [0.5, 0.5], [0, 0], 0.0, dt, 2.0, "rk4")
    assert np.abs(damped.energy - damped.energy[0]).max() > 100 * np.abs(free.energy - free.energy[0]).max()
    assert np.all(np.diff(damped.energy) <= 1e-8)     # damping only takes energy out (RK4 errs ~1e-10)
    np.testing.assert_allclose(damped.tau, -0.5 * damped.qd, rtol=1e-15)


@pytest.mark.parametrize("kwargs,message", [
    (dict(tau=np.zeros((7, 2))), r"tau: expected a constant, shape \(2,\), \(10, 2\) or \(11, 2\)"),
    (dict(tau=lambda t, q, qd: np.zeros(3)), r"tau: the function returned shape \(3,\), expected \(2,\)"),
    (dict(q0=[0.0]), r"q0: expected 2 finite values"),
    (dict(qd0=[0.0, np.nan]), r"qd0: expected 2 finite values"),
    (dict(dt=0.0), r"dt: expected a time step > 0 s"),
    (dict(integrator="midpoint"), r"integrator: expected one of euler, semi_implicit, rk4"),
])
def test_bad_input_is_a_clear_error(kwargs, message):
    args = dict(q0=[0.1, 0.2], qd0=[0.0, 0.0], tau=0.0, dt=0.1, t_final=1.0, integrator="euler")
    args.update(kwargs)
    with pytest.raises(SimulationError, match=message):
        simulate(lagdyn.load("pelican"), **args)


def test_divergence_is_reported():
    """A stiff damper, q̈ ≈ −130 q̇, makes explicit Euler multiply q̇ by 1 − 130 Δt = −12 per step."""
    with pytest.raises(SimulationError, match=r"dt: the state of pendulum stopped being finite at "
                                              r"t = .* \(euler, dt = 0.1 s\)"):
        simulate(lagdyn.load("pendulum"), [-1.5], [0.1], lambda t, q, qd: -100 * qd, 0.1, 100.0, "euler")


# -- energy drift orders ---------------------------------------------------------------------------

DRIFT_CASES = {          # robot: (q0, q̇0, horizon, Δt for euler and semi_implicit, Δt for rk4)
    "pendulum": ([0.0], [0.0], 2.0, (2e-3, 1e-3, 5e-4), (4e-3, 2e-3, 1e-3)),
    "pelican": ([0.5, 0.5], [0.0, 0.0], 1.0, (2e-3, 1e-3, 5e-4), (4e-3, 2e-3, 1e-3)),
    "course_rp": ([0.0, 0.5], [1.0, 0.3], 2.0, (4e-3, 2e-3, 1e-3), (2e-2, 1e-2, 5e-3)),
    "double_pendulum": ([0.5, -0.3], [0.0, 0.0], 1.0, (2e-3, 1e-3, 5e-4), (4e-3, 2e-3, 1e-3)),
}
ORDER = {"euler": (0.9, 1.15), "semi_implicit": (0.9, 1.15), "rk4": (3.5, 4.5)}


def drift_order(robot, q0, qd0, T, dts, integrator):
    """Fitted exponent p of max_t |E(t) − E(0)| ∝ Δt^p, τ = 0."""
    err = [np.abs((s := simulate(robot, q0, qd0, 0.0, dt, T, integrator)).energy - s.energy[0]).max()
           for dt in dts]
    return np.polyfit(np.log(dts), np.log(err), 1)[0]


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", sorted(DRIFT_CASES))
def test_energy_drift_order(name, integrator):
    q0, qd0, T, dts, dts_rk4 = DRIFT_CASES[name]
    p = drift_order(load(name), q0, qd0, T, dts_rk4 if integrator == "rk4" else dts, integrator)
    lo, hi = ORDER[integrator]
    assert lo <= p <= hi, f"{name} {integrator}: energy drift ∝ Δt^{p:.3f}"


def test_semi_implicit_error_stays_bounded_while_euler_drifts():
    robot, dt = lagdyn.load("pendulum"), 1e-2
    err = {i: np.abs((s := simulate(robot, [0.0], [0.0], 0.0, dt, 20.0, i)).energy - s.energy[0])
           for i in ("euler", "semi_implicit")}
    quarter = len(err["euler"]) // 4
    semi_first, semi_last = err["semi_implicit"][:quarter].max(), err["semi_implicit"][-quarter:].max()
    assert semi_last < 1.2 * semi_first                           # oscillates, does not grow
    assert err["euler"][-quarter:].max() > 3 * err["euler"][:quarter].max()    # grows secularly


# -- explicit Euler on the pendulum: unstable at every Δt ------------------------------------------

def small_oscillation_growth(integrator, omega_dt, steps, amplitude=1e-4):
    """(E_N − E_min)/(E_0 − E_min) for the pendulum released `amplitude` from hanging straight down."""
    robot = lagdyn.load("pendulum")
    M, L = robot.parameters["M"], robot.parameters["L"]
    dt = omega_dt / PENDULUM_OMEGA
    s = simulate(robot, [-np.pi / 2 + amplitude], [0.0], 0.0, dt, steps * dt, integrator)
    e = s.energy + M * 9.81 * L
    return e / e[0]


@pytest.mark.parametrize("omega_dt", [0.05, 0.1, 0.2234])
def test_course_euler_energy_grows_by_the_predicted_factor(omega_dt):
    """Linearised, the course's step maps (θ, θ̇) by [[1 − ½ω²Δt², Δt], [−ω²Δt, 1]], whose
    determinant 1 + ½ω²Δt² > 1 is the energy's growth per step: after N steps (1 + ½ω²Δt²)^N."""
    steps = int(round(6 * np.pi / omega_dt))                     # three periods
    growth = small_oscillation_growth("euler", omega_dt, steps)[-1]
    assert np.log(growth) == pytest.approx(steps * np.log1p(0.5 * omega_dt**2), rel=0.02)


def test_doubling_step_of_the_pendulum():
    """Δt = 0.0638 s (ωΔt = 0.2234) doubles the energy of small oscillations every period."""
    omega_dt = 0.2234
    assert (2 * np.pi / omega_dt) * np.log1p(0.5 * omega_dt**2) == pytest.approx(np.log(2), rel=1e-3)
    assert omega_dt / PENDULUM_OMEGA == pytest.approx(0.0638, abs=1e-4)
    period_steps = int(round(2 * np.pi / omega_dt))
    growth = small_oscillation_growth("euler", omega_dt, 4 * period_steps)
    per_period = (growth[4 * period_steps] / growth[period_steps]) ** (1 / 3)
    assert per_period == pytest.approx(2.0, rel=0.05)


def test_stability_limits_of_semi_implicit_and_rk4():
    """Symplectic Euler keeps v² + ω²θ² − ω²Δt θ v constant (θ from the bottom, linearised), so
    released at rest its energy oscillates up to 1/(1 − ωΔt/2) times the initial one, and no
    further, for ωΔt < 2; beyond, it grows by |λ|² per step (λ = −1.877 at ωΔt = 2.1).
    RK4 is stable for ωΔt < 2√2; its energy changes by |R(iωΔt)|² = 1 − (ωΔt)⁶/72 + (ωΔt)⁸/576
    per step."""
    for x in (0.5, 1.5, 1.9):
        growth = small_oscillation_growth("semi_implicit", x, 300)
        assert growth.max() == pytest.approx(1 / (1 - x / 2), rel=1e-2)
        assert growth.max() <= (1 + 1e-3) / (1 - x / 2)
    assert small_oscillation_growth("semi_implicit", 2.1, 10)[-1] > 1e5
    for x in (1.0, 2.7, 2.9):
        factor = 1 - x**6 / 72 + x**8 / 576
        growth = small_oscillation_growth("rk4", x, 20, amplitude=1e-3)[-1]
        assert np.log(growth) == pytest.approx(20 * np.log(factor), rel=0.02, abs=1e-6)


# -- against the engines ----------------------------------------------------------------------------

FREE = ["pendulum", "course_rp", "pelican", "puma560", "double_pendulum", "ur5", "panda", "baxter"]
DAMPED = ["z1", "xarm7", "talos_arm", "kinova"]


def initial_state(robot):
    if robot.name == "pendulum":
        return np.array([0.0]), np.zeros(1)
    return robot.sample(1, 0)[0], np.zeros(robot.dof)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", FREE + DAMPED)
def test_matches_pinocchio_aba_over_1000_steps(name, integrator):
    """lagdyn vs Pinocchio's ABA, same integrator, Δt = 1 ms, 1000 steps. The light arms in DAMPED
    tumble chaotically when they fall freely (a 1e-14 change of q0 moves them by ~1e-10 after 1 s),
    so they run with a joint damping τ = −0.05 q̇, given as a function of the state."""
    reference = pytest.importorskip("reference")
    from reference.simulation import pinocchio_simulate
    robot = load(name)
    eng = reference.engine("pinocchio", robot)
    q0, qd0 = initial_state(robot)
    tau = (lambda t, q, qd: -0.05 * qd) if name in DAMPED else 0.0
    s = simulate(robot, q0, qd0, tau, 1e-3, 1.0, integrator)
    t, q, qd = pinocchio_simulate(eng, q0, qd0, tau, 1e-3, 1.0, integrator)
    assert len(t) == 1001
    np.testing.assert_array_equal(s.t, t)
    assert np.abs(s.q - q).max() < 1e-9 and np.abs(s.qd - qd).max() < 1e-9 * max(1, np.abs(qd).max())


def test_matches_pinocchio_with_torque_rows():
    reference = pytest.importorskip("reference")
    from reference.simulation import pinocchio_simulate
    robot = load("ur5")
    eng = reference.engine("pinocchio", robot)
    rows = np.sin(np.outer(np.arange(1000) * 1e-3, np.arange(1, 7))) * 5
    q0, qd0 = initial_state(robot)
    s = simulate(robot, q0, qd0, rows, 1e-3, 1.0, "rk4")
    _, q, qd = pinocchio_simulate(eng, q0, qd0, rows, 1e-3, 1.0, "rk4")
    assert np.abs(s.q - q).max() < 1e-9 and np.abs(s.qd - qd).max() < 1e-9


@pytest.mark.parametrize("integrator", ["semi_implicit", "rk4"])
@pytest.mark.parametrize("name", ["pendulum", "course_rp", "pelican", "puma560", "double_pendulum",
                                  "ur5", "panda"])
def test_matches_mujoco_integrators_over_1s(name, integrator):
    """lagdyn semi_implicit vs MuJoCo's Euler, lagdyn rk4 vs MuJoCo's RK4 (mj_step, Δt = 1 ms,
    damping, armature, limits and contacts off), with a constant torque, half the one that would
    hold q0 against gravity (a torque of fixed size would spin the light wrists up to ~800 rad/s)."""
    reference = pytest.importorskip("reference")
    from reference.simulation import mujoco_simulate
    robot = load(name)
    eng = reference.engine("mujoco", robot)
    q0, qd0 = initial_state(robot)
    tau = 0.5 * robot.gravity(q0)
    s = simulate(robot, q0, qd0, tau, 1e-3, 1.0, integrator)
    _, q, qd = mujoco_simulate(eng, q0, qd0, tau, 1e-3, 1.0, integrator)
    assert np.abs(s.q - q).max() < 1e-9 and np.abs(s.qd - qd).max() < 1e-9 * max(1, np.abs(qd).max())


# -- the command line ------------------------------------------------------------------------------

def lagdyn_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "lagdyn", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


def test_command_writes_csv_and_plots(tmp_path):
    out = tmp_path / "out"
    r = lagdyn_cli("simulate", "pelican", "--q0", "0.5", "0.5", "--tau", "1", "-0.5", "--dt", "0.01",
                   "--t-final", "0.5", "--integrator", "rk4", "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    files = sorted(p.name for p in out.iterdir())
    assert files == ["pelican_rk4.csv", "pelican_rk4_energy.png", "pelican_rk4_joints.png"]
    for png in ("pelican_rk4_energy.png", "pelican_rk4_joints.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.reader((out / "pelican_rk4.csv").open()))
    robot = lagdyn.load("pelican")
    names = robot.joint_names
    assert rows[0] == (["t"] + [f"q_{j}" for j in names] + [f"qd_{j}" for j in names]
                       + [f"tau_{j}" for j in names] + ["energy"])
    data = np.array(rows[1:], float)
    s = simulate(robot, [0.5, 0.5], [0, 0], [1, -0.5], 0.01, 0.5, "rk4")
    np.testing.assert_array_equal(data, np.column_stack([s.t, s.q, s.qd, s.tau, s.energy]))
    # the CSV's torque columns drive a second run to the same trajectory
    r = lagdyn_cli("simulate", "pelican", "--q0", "0.5", "0.5", "--tau", str(out / "pelican_rk4.csv"),
                   "--dt", "0.01", "--t-final", "0.5", "--integrator", "rk4", "--out", str(tmp_path / "again"),
                   cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "again" / "pelican_rk4.csv").read_text() == (out / "pelican_rk4.csv").read_text()


@pytest.mark.parametrize("args,message", [
    (["--q0", "1", "2", "3"], "lagdyn: --q0: expected 2 finite values (one per joint), got 3"),
    (["--tau", "1"], "lagdyn: --tau: expected 2 finite values (one per joint), got 1"),
    (["--dt", "-1"], "lagdyn: --dt: expected a time > 0 s, got -1.0"),
    (["--dt", "nan"], "lagdyn: --dt: expected a time > 0 s, got nan"),
    (["--t-final", "inf"], "lagdyn: --t-final: expected a time > 0 s, got inf"),
    (["--t-final", "1e9"], "lagdyn: --t-final: 1e+12 steps of --dt 0.001 s: at most 1e+09"),
    (["--t-final", "1e6"], "lagdyn: --t-final: 1000000000 steps of 0.001 s would write a CSV of about"),
    (["--q0", "nan", "0"], "lagdyn: --q0: expected 2 finite values"),
    (["--tau", "missing.csv"], "missing.csv: cannot read the torque file (No such file or directory)"),
    (["--dt", "2", "--t-final", "3000", "--q0", "2", "2"], "lagdyn: --dt: the state of pelican stopped being finite"),
])
def test_command_bad_input_is_one_line_and_writes_nothing(tmp_path, args, message):
    robot = str(lagdyn.bundled()["pelican"]) if args[0] in ("--q0", "--tau") else "pelican"
    r = lagdyn_cli("simulate", robot, *args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_integrate_streams_the_same_rows_as_simulate():
    robot = lagdyn.load("pelican")
    s = simulate(robot, [0.5, 0.5], [0, 0], lambda t, q, qd: -0.5 * qd, 0.01, 0.3, "rk4")
    rows = list(integrate(robot, [0.5, 0.5], [0, 0], lambda t, q, qd: -0.5 * qd, 0.01, 0.3, "rk4"))
    np.testing.assert_array_equal(np.array([r[0] for r in rows]), s.t)
    np.testing.assert_array_equal(np.array([r[1] for r in rows]), s.q)
    np.testing.assert_array_equal(np.array([r[3] for r in rows]), s.tau)


def test_runs_too_large_to_hold_are_refused_before_running():
    robot = lagdyn.load("pendulum")
    with pytest.raises(SimulationError, match=r"t_final: .* steps of 0.001 s would hold .* GiB"):
        simulate(robot, [0.0], [0.0], 0.0, 1e-3, 1e5)
    with pytest.raises(SimulationError, match=r"t_final: t_final / dt = 1e\+12 steps"):
        integrate(robot, [0.0], [0.0], 0.0, 1e-3, 1e9)
    with pytest.raises(SimulationError, match=r"t_final: t_final / dt = inf steps"):
        simulate(robot, [0.0], [0.0], 0.0, 1e-300, 1e300)


def test_command_streams_a_long_run(tmp_path):
    """More rows than one chunk and than the plots draw: the CSV still holds every row, equal to
    the in-memory simulation."""
    from lagdyn.commands.simulate import CHUNK, PLOT_POINTS
    dt, t_final = 1e-4, 2.5
    assert t_final / dt > max(CHUNK, PLOT_POINTS)
    out = tmp_path / "out"
    r = lagdyn_cli("simulate", "pendulum", "--q0", "0.3", "--dt", str(dt), "--t-final", str(t_final),
                   "--out", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = np.loadtxt(out / "pendulum_euler.csv", delimiter=",", skiprows=1)
    s = simulate(lagdyn.load("pendulum"), [0.3], [0.0], 0.0, dt, t_final)
    np.testing.assert_array_equal(data, np.column_stack([s.t, s.q, s.qd, s.tau, s.energy]))
    assert f"max |E − E(0)| = {np.abs(s.energy - s.energy[0]).max():.3g} J" in r.stdout
