"""`lagdyn simulate ROBOT`: integrate the dynamics and write a CSV and two plots.

Files, in --out (each written to a temporary file and renamed, so none is ever half written):
    <robot>_<integrator>.csv          t, q_<joint>..., qd_<joint>..., tau_<joint>..., energy
    <robot>_<integrator>_joints.png   q(t) and q̇(t)
    <robot>_<integrator>_energy.png   total energy E(t) = ½ q̇ᵀ M q̇ − Σ m_i g·⁰r_ci

The rows are streamed to the CSV as they are computed, so memory stays constant however long the
run; the plots draw at most PLOT_POINTS rows of it. Before running, the number of steps and the
size of the CSV are estimated, and a run whose CSV would not fit on the disk (or exceed
MAX_CSV_BYTES) is refused. Long runs show a progress bar on stderr.
"""
from __future__ import annotations

import csv
import io
import math
import os
import re
import shutil
import signal
import tempfile
import threading
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from lagdyn.commands import load_robot, robot_file_options
from lagdyn.errors import RobotFileError, UsageError, shown
from lagdyn.files import write_atomic
from lagdyn.simulation import INTEGRATORS, MAX_STEPS, SimulationError, energy, integrate, n_steps

CHUNK = 4096                 # rows computed, given their energy and written at a time
PLOT_POINTS = 20_000         # rows drawn in the plots, at most (evenly spaced, the last included)
PROGRESS_STEPS = 20_000      # runs of more steps show a progress bar
CSV_BYTES_PER_VALUE = 24     # "-0.12345678901234567," and the like
MAX_CSV_BYTES = 16 * 2 ** 30


EXAMPLES = """examples:
  lagdyn simulate                             pendulum (the default robot), the course's Euler, 2 s
  lagdyn simulate course_rp --q0 0 0.5 --qd0 1 0 --integrator rk4 --t-final 5
  lagdyn simulate puma560 --tau torques.csv --dt 5e-4 --out runs/puma"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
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
    for name, v in (("--dt", args.dt), ("--t-final", args.t_final)):
        if not (math.isfinite(v) and v > 0):
            raise UsageError(name, f"expected a time > 0 s, got {v}")
    steps = args.t_final / args.dt
    if not steps <= MAX_STEPS:
        raise UsageError("--t-final", f"{steps:.3g} steps of --dt {args.dt:g} s: at most "
                         f"{MAX_STEPS:.0e}; use a larger --dt or a shorter --t-final")
    robot = load_robot(args, args.robot)
    n = robot.dof
    q0 = _vector("--q0", args.q0, n, np.clip(np.zeros(n), *robot.limits.T))
    qd0 = _vector("--qd0", args.qd0, n, np.zeros(n))
    steps = n_steps(args.dt, args.t_final)
    out = Path(args.out)
    csv_bytes = (steps + 1) * (3 * n + 2) * CSV_BYTES_PER_VALUE
    free = shutil.disk_usage(_existing(out)).free
    if csv_bytes > min(MAX_CSV_BYTES, free):
        raise UsageError("--t-final", f"{steps} steps of {args.dt:g} s would write a CSV of about "
                         f"{csv_bytes / 2 ** 30:.3g} GiB ({'at most' if free > MAX_CSV_BYTES else 'free on disk:'} "
                         f"{min(MAX_CSV_BYTES, free) / 2 ** 30:.3g} GiB); use a larger --dt or a "
                         "shorter --t-final")
    tau = _torque(args, robot, steps)
    try:
        rows = integrate(robot, q0, qd0, tau, args.dt, args.t_final, integrator=args.integrator)
    except SimulationError as e:
        raise UsageError("--" + e.where.replace("_", "-"), e.message) from None
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError("--out", f"cannot create the directory {out} ({e.strerror})") from None
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", robot.name) + "_" + args.integrator
    files = [out / f"{stem}.csv", out / f"{stem}_joints.png", out / f"{stem}_energy.png"]
    try:
        run_ = stream(robot, rows, steps, files[0], args.integrator, args.dt)
    except SimulationError as e:
        raise UsageError("--" + e.where.replace("_", "-"), e.message) from None
    write_atomic(files[1], _png(joints_figure(robot, run_)))
    write_atomic(files[2], _png(energy_figure(robot, run_)))
    _summary(robot, run_, files)
    return 0


class Run:
    """What the plots and the summary need of a streamed run: every `stride`-th row (and the
    last), the first and last rows, and the largest energy drift over every row."""

    def __init__(self, integrator, dt, steps):
        self.integrator, self.dt, self.steps = integrator, float(dt), steps
        self.t, self.q, self.qd, self.energy = [], [], [], []
        self.drift = 0.0

    def arrays(self):
        self.t, self.energy = np.asarray(self.t), np.asarray(self.energy)
        self.q, self.qd = np.asarray(self.q), np.asarray(self.qd)
        return self


def stream(robot, rows, steps, path: Path, integrator, dt) -> Run:
    """Write the rows to `path` as CSV, whole or not at all, CHUNK rows at a time; return the
    decimated run for the plots."""
    names = robot.joint_names
    header = (["t"] + [f"q_{j}" for j in names] + [f"qd_{j}" for j in names]
              + [f"tau_{j}" for j in names] + ["energy"])
    stride = max(1, math.ceil((steps + 1) / PLOT_POINTS))
    run = Run(integrator, dt, steps)
    progress = Progress(TextColumn(f"simulating {robot.name}"), BarColumn(),
                        TextColumn("{task.completed:,}/{task.total:,} steps"),
                        TimeElapsedColumn(), TimeRemainingColumn(),
                        console=Console(stderr=True), transient=True,
                        disable=steps < PROGRESS_STEPS)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    previous = None
    if threading.current_thread() is threading.main_thread():    # `kill` cleans up as Ctrl-C does
        previous = signal.signal(signal.SIGTERM, _terminated)
    try:
        with os.fdopen(fd, "w", newline="") as f, progress:
            task = progress.add_task("simulate", total=steps + 1)
            w = csv.writer(f, lineterminator="\n")
            w.writerow(header)
            chunk, k = [], 0
            for row in rows:
                chunk.append(row)
                if len(chunk) == CHUNK:
                    k = _write_chunk(robot, chunk, k, w, run, stride, steps)
                    progress.advance(task, len(chunk))
                    chunk = []
            if chunk:
                _write_chunk(robot, chunk, k, w, run, stride, steps)
            f.flush()
            os.fsync(f.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return run.arrays()


def _terminated(signum, frame):
    raise SystemExit(128 + signum)


def _write_chunk(robot, chunk, k, w, run, stride, steps) -> int:
    t = np.array([r[0] for r in chunk])
    Q, QD = np.array([r[1] for r in chunk]), np.array([r[2] for r in chunk])
    TAU = np.array([r[3] for r in chunk])
    K, U = energy(robot, Q, QD)
    E = K + U
    if k == 0:
        run.q0, run.e0 = Q[0], E[0]
    run.drift = max(run.drift, float(np.abs(E - run.e0).max()))
    w.writerows([[repr(float(x)) for x in row] for row in np.column_stack([t, Q, QD, TAU, E])])
    for i in range(len(chunk)):
        if (k + i) % stride == 0 or k + i == steps:
            run.t.append(t[i])
            run.q.append(Q[i])
            run.qd.append(QD[i])
            run.energy.append(E[i])
    run.q_end, run.qd_end, run.e_end = Q[-1], QD[-1], E[-1]
    return k + len(chunk)


def _existing(path: Path) -> Path:
    """The nearest folder of `path` that exists (where its files would go)."""
    path = path.resolve()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path if path.is_dir() else path.parent


def _vector(name, values, n, default):
    if values is None:
        return default
    v = np.asarray(values, float)
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise UsageError(name, f"expected {n} finite values (one per joint), got {v.size}")
    return v


def _torque(args, robot, steps):
    n = robot.dof
    if args.tau is None:
        return np.zeros(n)
    if len(args.tau) == 1 and not _is_number(args.tau[0]):
        return read_torque_csv(args.tau[0], robot, steps)
    if not all(_is_number(x) for x in args.tau):
        raise UsageError("--tau", f"expected {n} numbers or one CSV file, got "
                         f"{shown(' '.join(args.tau))}")
    return _vector("--tau", [float(x) for x in args.tau], n, None)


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
    drift = getattr(sim, "drift", None)
    drift = np.abs(sim.energy - sim.energy[0]).max() if drift is None else drift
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
    t = Table(title=f"{robot.name}: {sim.integrator}, {sim.steps} steps of {sim.dt:g} s")
    t.add_column("joint")
    t.add_column("q(0)")
    t.add_column("q(t_f)")
    t.add_column("q̇(t_f)")
    for i, name in enumerate(robot.joint_names):
        t.add_row(name, f"{sim.q[0, i]:.6g}", f"{sim.q[-1, i]:.6g}", f"{sim.qd[-1, i]:.6g}")
    console = Console()
    console.print(t)
    console.print(f"energy: E(0) = {sim.energy[0]:.6g} J, E(t_f) = {sim.energy[-1]:.6g} J, "
                  f"max |E − E(0)| = {sim.drift:.3g} J")
    for f in files:
        console.print(f"wrote {f}")
