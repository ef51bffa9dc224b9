"""Dynamic simulation (docs/course.md §6): integrate q̈ = M(q)⁻¹ (τ − C(q, q̇) − G(q)) in time.

One step from (t, q, q̇) to t + Δt, with q̈ = f(t, q, q̇) the forward dynamics:

    euler          the course's explicit Euler, from the Taylor expansion:
                   q̇' = q̇ + q̈ Δt,   q' = q + q̇ Δt + ½ q̈ Δt²
    semi_implicit  symplectic Euler, velocity first, then position with the new velocity:
                   q̇' = q̇ + q̈ Δt,   q' = q + q̇' Δt         (what MuJoCo calls "Euler")
    rk4            classical fourth-order Runge–Kutta on the state (q, q̇)

The steps repeat, t ← t + Δt, until t ≥ t_f. τ is a constant (n,), an array over time with one
row per step (held over the step, as a controller's output would be; a final (T-th) row is
allowed and unused), or a function τ(t, q, q̇) (which RK4 evaluates at its intermediate stages).
With τ = 0 the total energy E = ½ q̇ᵀ M q̇ − Σ m_i g·⁰r_ci is a constant of the exact motion, so
its drift measures the integrator: it shrinks like Δt, Δt and Δt⁴ for the three (docs/dynamics.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from . import states
from .com import potential_energy
from .model import Robot

INTEGRATORS = ("euler", "semi_implicit", "rk4")
MAX_STEPS = 10 ** 9                    # steps of one run (days of computing at ~10 µs a step)
MAX_SIMULATION_BYTES = 2 * 2 ** 30     # what `simulate` may hold; longer runs stream (`integrate`)


class SimulationError(ValueError):
    """Bad simulation input, or a state that stopped being finite: one line naming the argument."""

    def __init__(self, where: str, message: str):
        self.where, self.message = where, message
        super().__init__(f"{where}: {message}")


@dataclass
class Simulation:
    t: np.ndarray          # (T,)     times, t[0] = 0
    q: np.ndarray          # (T, n)   q[0] = q0
    qd: np.ndarray         # (T, n)   qd[0] = qd0
    tau: np.ndarray        # (T, n)   τ at t[k] (held over the step, or τ(t_k, q_k, q̇_k))
    energy: np.ndarray     # (T,)     kinetic + potential
    integrator: str
    dt: float


def energy(robot: Robot, q, qd):
    """(kinetic ½ q̇ᵀ M q̇, potential −Σ m_i g·⁰r_ci) for q of shape (n,) or (T, n)."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    M = robot.mass_matrix(q)
    K = 0.5 * np.einsum("...i,...ij,...j->...", qd, M, qd)
    return K, potential_energy(robot, q)


def step(f: Callable, t: float, q, qd, dt: float, integrator: str):
    """One step of `integrator` for q̈ = f(t, q, q̇); returns (q', q̇')."""
    if integrator == "euler":
        qdd = f(t, q, qd)
        return q + qd * dt + 0.5 * qdd * dt * dt, qd + qdd * dt
    if integrator == "semi_implicit":
        qd_new = qd + f(t, q, qd) * dt
        return q + qd_new * dt, qd_new
    if integrator == "rk4":
        h = 0.5 * dt
        k1q, k1v = qd, f(t, q, qd)
        k2q, k2v = qd + h * k1v, f(t + h, q + h * k1q, qd + h * k1v)
        k3q, k3v = qd + h * k2v, f(t + h, q + h * k2q, qd + h * k2v)
        k4q, k4v = qd + dt * k3v, f(t + dt, q + dt * k3q, qd + dt * k3v)
        return (q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
                qd + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))
    raise SimulationError("integrator", f"expected one of {', '.join(INTEGRATORS)}, got {integrator!r}")


def n_steps(dt: float, t_final: float) -> int:
    """Steps until t ≥ t_f; a t_f that is a whole number of steps up to rounding takes exactly that many."""
    if not (np.isfinite(dt) and dt > 0):
        raise SimulationError("dt", f"expected a time step > 0 s, got {dt}")
    if not (np.isfinite(t_final) and t_final >= 0):
        raise SimulationError("t_final", f"expected a duration >= 0 s, got {t_final}")
    ratio = t_final / dt
    if not ratio <= MAX_STEPS:
        raise SimulationError("t_final", f"t_final / dt = {ratio:.3g} steps (at most {MAX_STEPS:.0e})")
    return int(np.ceil(ratio - 1e-9))


def torque_rows(tau, n: int, steps: int):
    """τ as one row per time, (steps + 1, n), for a constant or an array over time; None for a function."""
    if callable(tau):
        return None
    arr = np.asarray(tau, float)
    if arr.ndim == 0 or arr.shape == (n,):
        arr = np.broadcast_to(arr, (steps + 1, n))
    elif arr.ndim == 2 and arr.shape[1] == n and arr.shape[0] == steps and steps > 0:
        arr = np.vstack([arr, arr[-1:]])
    elif not (arr.ndim == 2 and arr.shape[1] == n and arr.shape[0] == steps + 1):
        raise SimulationError("tau", f"expected a constant, shape ({n},), ({steps}, {n}) or "
                              f"({steps + 1}, {n}) for {steps} steps, or a function of (t, q, qd); "
                              f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise SimulationError("tau", "expected finite values")
    return arr


def simulation_bytes(n: int, steps: int) -> int:
    """Memory a Simulation of `steps` steps of an n-joint robot holds: t, q, q̇, τ, E per row."""
    return (steps + 1) * (3 * n + 2) * 8


def integrate(robot: Robot, q0, qd0, tau, dt: float, t_final: float,
              integrator: str = "euler") -> Iterator[tuple[float, np.ndarray, np.ndarray, np.ndarray]]:
    """The same motion as `simulate`, one row (t_k, q_k, q̇_k, τ_k) at a time, k = 0 … N, in
    constant memory: for runs too long to hold. Arguments are checked before the first row."""
    n = robot.dof
    for name, v in (("q0", q0), ("qd0", qd0)):          # real numbers only (lagdyn.states)
        try:
            states.as_array(v, n, name, robot.name)
        except ValueError as e:
            raise SimulationError(name, f"expected {n} finite values ({states.ACCEPTED}), "
                                        f"got {str(e).split('; got ')[-1]}") from None
    q, qd = np.asarray(q0, float), np.asarray(qd0, float)
    for name, v in (("q0", q), ("qd0", qd)):
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise SimulationError(name, f"expected {n} finite values, got shape {v.shape}")
    if integrator not in INTEGRATORS:
        raise SimulationError("integrator", f"expected one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    N = n_steps(dt, t_final)
    rows = torque_rows(tau, n, N)

    def torque(t, q, qd):
        out = np.asarray(tau(t, q, qd), float)
        if out.shape != (n,):
            raise SimulationError("tau", f"the function returned shape {out.shape}, expected ({n},)")
        return out

    def closed_loop(t, q, qd):           # τ(t, q, q̇) wherever the integrator needs q̈
        return robot.forward_dynamics(q, qd, torque(t, q, qd))

    def held(tau_k):                      # τ constant over the step
        return lambda t, q, qd: robot.forward_dynamics(q, qd, tau_k)

    def rows_of_motion():
        q_k, qd_k = q, qd
        for k in range(N + 1):
            t = k * dt
            yield t, q_k, qd_k, (torque(t, q_k, qd_k) if rows is None else rows[k])
            if k == N:
                return
            f = closed_loop if rows is None else held(rows[k])
            q_k, qd_k = step(f, t, q_k, qd_k, dt, integrator)
            if not (np.all(np.isfinite(q_k)) and np.all(np.isfinite(qd_k))):
                raise SimulationError("dt", f"the state of {robot.name} stopped being finite at "
                                      f"t = {(k + 1) * dt:.6g} s ({integrator}, dt = {dt:g} s); "
                                      "try a smaller dt or another integrator")
    return rows_of_motion()


def simulate(robot: Robot, q0, qd0, tau, dt: float, t_final: float,
             integrator: str = "euler") -> Simulation:
    """Integrate the dynamics from (q0, q̇0) over [0, t_final] with steps of dt (see module
    docstring). Runs that would hold more than MAX_SIMULATION_BYTES are refused: `integrate`
    gives them row by row."""
    N = n_steps(dt, t_final)
    size = simulation_bytes(robot.dof, N)
    if size > MAX_SIMULATION_BYTES:
        raise SimulationError("t_final", f"{N} steps of {dt:g} s would hold {size / 2 ** 30:.3g} GiB "
                              f"(at most {MAX_SIMULATION_BYTES / 2 ** 30:g}); use a larger dt, a "
                              "shorter t_final, or lagdyn.simulation.integrate to stream the rows")
    rows = integrate(robot, q0, qd0, tau, dt, t_final, integrator)
    n = robot.dof
    t = np.arange(N + 1) * dt
    Q, QD, TAU = np.empty((N + 1, n)), np.empty((N + 1, n)), np.empty((N + 1, n))
    for k, (_, q, qd, tau_k) in enumerate(rows):
        Q[k], QD[k], TAU[k] = q, qd, tau_k
    K, U = energy(robot, Q, QD)
    return Simulation(t=t, q=Q, qd=QD, tau=TAU, energy=K + U, integrator=integrator,
                      dt=float(dt))
