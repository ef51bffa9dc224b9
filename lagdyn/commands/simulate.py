"""`lagdyn simulate ROBOT`: integrate the dynamics and write a CSV and two plots.

Files, in --out (each written to a temporary file and renamed, so none is ever half written):
    <robot>_<integrator>.csv          t, q_<joint>..., qd_<joint>..., tau_<joint>..., energy
    <robot>_<integrator>_joints.png   q(t) and q̇(t)
    <robot>_<integrator>_energy.png   total energy E(t) = ½ q̇ᵀ M q̇ − Σ m_i g·⁰r_ci
"""
from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

import lagdyn
from lagdyn.errors import RobotFileError
from lagdyn.files import write_atomic
from lagdyn.simulation import INTEGRATORS, SimulationError, n_steps, simulate


def add_arguments(p):
    from lagdyn.commands import robot_file_options
    robot_file_options(p)
    p.add_argument("robot", nargs="?", default="pendulum", help="robot file, URDF or bundled name")
    p.add_argument("--q0", type=float, nargs="+", help="initial configuration (SI); default: 0 "
                   "(moved into the joint limits)")
    p.add_argument("--qd0", type=float, nargs="+", help="initial joint velocities; default: 0")
    p.add_argument("--tau", nargs="+", metavar="TAU", help="constant joint torques/forces, one per "
                   "joint, or a CSV file with one row per step (columns tau_<joint>, or one column "
                   "per joint); default: 0")
    p.add_argument("--dt", type=float, default=1e-3, help="time step, s (default 1e-3)")
    p.add_argument("--t-final", type=float, default=2.0, help="duration, s (default 2)")
    p.add_argument("--integrator", choices=INTEGRATORS, default="euler",
                   help="euler: the course's explicit Euler (default); semi_implicit: symplectic "
                   "Euler; rk4: fourth-order Runge–Kutta")
    p.add_argument("--out", default="simulation", help="output directory (default ./simulation)")


def run(args) -> int:
    from lagdyn.commands import load_robot
    robot = load_robot(args, args.robot)
    n = robot.dof
    q0 = _vector(args.robot, "--q0", args.q0, n, np.clip(np.zeros(n), *robot.limits.T))
    qd0 = _vector(args.robot, "--qd0", args.qd0, n, np.zeros(n))
    for name, v, ok, want in (("--dt", args.dt, args.dt > 0, "> 0"),
                              ("--t-final", args.t_final, args.t_final > 0, "> 0")):
        if not (np.isfinite(v) and ok):
            raise RobotFileError(args.robot, name, f"expected a time {want} s, got {v}")
    tau = _torque(args, robot, n_steps(args.dt, args.t_final))
    try:
        sim = simulate(robot, q0, qd0, tau, args.dt, args.t_final, integrator=args.integrator)
    except SimulationError as e:
        raise RobotFileError(args.robot, "--" + e.where.replace("_", "-"), e.message) from None
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RobotFileError(str(out), "--out", f"cannot create the directory ({e.strerror})") from None
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", robot.name) + "_" + args.integrator
    files = [out / f"{stem}.csv", out / f"{stem}_joints.png", out / f"{stem}_energy.png"]
    write_atomic(files[0], trajectory_csv(robot, sim))
    write_atomic(files[1], _png(joints_figure(robot, sim)))
    write_atomic(files[2], _png(energy_figure(robot, sim)))
    _summary(robot, sim, files)
    return 0


def _vector(file, name, values, n, default):
    if values is None:
        return default
    v = np.asarray(values, float)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise RobotFileError(file, name, f"expected {n} finite values (one per joint), got {v.size}")
    return v


def _torque(args, robot, steps):
    n = robot.dof
    if args.tau is None:
        return np.zeros(n)
    if len(args.tau) == 1 and not _is_number(args.tau[0]):
        return read_torque_csv(args.tau[0], robot, steps)
    if not all(_is_number(x) for x in args.tau):
        raise RobotFileError(args.robot, "--tau", f"expected {n} numbers or one CSV file, got {' '.join(args.tau)}")
    return _vector(args.robot, "--tau", [float(x) for x in args.tau], n, None)


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def read_torque_csv(path, robot, steps) -> np.ndarray:
    """τ over time from a CSV: columns tau_<joint> (as this command writes them) or one per joint."""
    n, file = robot.dof, str(path)
    try:
        rows = list(csv.reader(io.StringIO(Path(path).read_text())))
    except OSError as e:
        raise RobotFileError(file, "", f"cannot read the torque file ({e.strerror})") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise RobotFileError(file, "", "empty torque file")
    header = None if all(_is_number(c) for c in rows[0]) else [c.strip() for c in rows.pop(0)]
    cols = list(range(n))
    if header is not None:
        wanted = [f"tau_{j}" for j in robot.joint_names]
        if all(w in header for w in wanted):
            cols = [header.index(w) for w in wanted]
        elif len(header) != n:
            raise RobotFileError(file, "header", f"expected columns {', '.join(wanted)} or {n} columns, "
                                 f"got {', '.join(header)}")
    data = np.empty((len(rows), n))
    for k, r in enumerate(rows):
        if (header is None and len(r) != n) or max(cols) >= len(r):
            raise RobotFileError(file, f"row {k + 1 + (header is not None)}", f"expected {n} values, got {len(r)}")
        try:
            data[k] = [float(r[c]) for c in cols]
        except ValueError:
            raise RobotFileError(file, f"row {k + 1 + (header is not None)}", "expected numbers") from None
    if data.shape[0] not in (steps, steps + 1) or not np.all(np.isfinite(data)):
        raise RobotFileError(file, "rows", f"expected {steps} or {steps + 1} rows of finite values "
                             f"(one per step of --dt over --t-final), got {data.shape[0]}")
    return data


def trajectory_csv(robot, sim) -> str:
    names = robot.joint_names
    header = (["t"] + [f"q_{j}" for j in names] + [f"qd_{j}" for j in names]
              + [f"tau_{j}" for j in names] + ["energy"])
    table = np.column_stack([sim.t, sim.q, sim.qd, sim.tau, sim.energy])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows([[repr(float(x)) for x in row] for row in table])
    return buf.getvalue()


def joints_figure(robot, sim):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(8, 6), layout="constrained")
    ax_q, ax_qd = fig.subplots(2, 1, sharex=True)
    for i, name in enumerate(robot.joint_names):
        ax_q.plot(sim.t, sim.q[:, i], label=name)
        ax_qd.plot(sim.t, sim.qd[:, i], label=name)
    unit = {"revolute": "rad", "prismatic": "m"}
    kinds = {j.type for j in robot.joints}
    u = unit[kinds.pop()] if len(kinds) == 1 else "rad | m"
    ax_q.set_ylabel(f"q ({u})")
    ax_qd.set_ylabel(f"q̇ ({u}/s)")
    ax_qd.set_xlabel("t (s)")
    ax_q.set_title(f"{robot.name}: joint trajectories ({sim.integrator}, Δt = {sim.dt:g} s)")
    if robot.dof <= 12:
        ax_q.legend(fontsize="small", ncol=min(robot.dof, 4))
    for ax in (ax_q, ax_qd):
        ax.grid(True, alpha=0.3)
    return fig


def energy_figure(robot, sim):
    from matplotlib.figure import Figure
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot(sim.t, sim.energy)
    drift = np.abs(sim.energy - sim.energy[0]).max()
    ax.set_title(f"{robot.name}: total energy ({sim.integrator}, Δt = {sim.dt:g} s; "
                 f"max |E − E(0)| = {drift:.3g} J)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("E = K + U (J)")
    ax.ticklabel_format(useOffset=False)
    ax.grid(True, alpha=0.3)
    return fig


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _summary(robot, sim, files):
    t = Table(title=f"{robot.name}: {sim.integrator}, {len(sim.t) - 1} steps of {sim.dt:g} s")
    t.add_column("joint")
    t.add_column("q(0)")
    t.add_column("q(t_f)")
    t.add_column("q̇(t_f)")
    for i, name in enumerate(robot.joint_names):
        t.add_row(name, f"{sim.q[0, i]:.6g}", f"{sim.q[-1, i]:.6g}", f"{sim.qd[-1, i]:.6g}")
    console = Console()
    console.print(t)
    console.print(f"energy: E(0) = {sim.energy[0]:.6g} J, E(t_f) = {sim.energy[-1]:.6g} J, "
                  f"max |E − E(0)| = {np.abs(sim.energy - sim.energy[0]).max():.3g} J")
    for f in files:
        console.print(f"wrote {f}")
