"""`lagdyn show ROBOT`: the model as read and its M, C, G at one state."""
from __future__ import annotations

import numpy as np
from rich.console import Console
from rich.table import Table

from lagdyn.commands import finite_number, load_robot, robot_file_options, seed
from lagdyn.errors import UsageError


EXAMPLES = """examples:
  lagdyn show                                 course_rp (the default robot) at a sampled state
  lagdyn show puma560 --q 0 0.5 -0.3 0 0 0    M, C, G of the PUMA at that q (rad)
  lagdyn show robot.urdf.xacro --xacro-arg prefix:=left_"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    robot_file_options(p)
    p.add_argument("robot", nargs="?", default="course_rp", help="robot file, URDF or bundled name")
    p.add_argument("--q", type=finite_number, nargs="+", help="configuration (SI); default: a sample")
    p.add_argument("--qd", type=finite_number, nargs="+", help="joint velocities; default: a sample")
    p.add_argument("--seed", type=seed, default=0, help="seed of the sampled state (default 0)")


def run(args) -> int:
    robot = load_robot(args, args.robot)
    rng = np.random.default_rng(args.seed)
    q = np.array(args.q) if args.q else robot.sample(1, args.seed)[0]
    qd = np.array(args.qd) if args.qd else rng.normal(size=robot.dof)
    for name, v in (("--q", q), ("--qd", qd)):
        if v.shape != (robot.dof,):
            raise UsageError(name, f"expected {robot.dof} values (one per joint of {robot.name}), "
                             f"got {v.size}")
    console = Console()
    console.print(joint_table(robot))
    np.set_printoptions(precision=6, suppress=True, linewidth=120)
    console.print(f"q  = {q}\nq̇  = {qd}")
    console.print(f"M(q) =\n{robot.mass_matrix(q)}")
    console.print(f"C(q, q̇) = {robot.coriolis(q, qd)}")
    console.print(f"G(q) = {robot.gravity(q)}")
    for w in robot.warnings:
        console.print(f"[yellow]warning:[/] {w}")
    return 0


def joint_table(robot) -> Table:
    t = Table(title=f"{robot.name} ({robot.dof} DoF, {robot.kind}, from {robot.source})")
    for col in ("joint", "type", "parent", "limits", "mass", "com", "inertia diag"):
        t.add_column(col)
    for j, l in zip(robot.joints, robot.links):
        parent = "base" if j.parent < 0 else robot.joints[j.parent].name
        t.add_row(j.name, j.type, parent, f"[{j.limits[0]:.4g}, {j.limits[1]:.4g}]",
                  f"{l.mass:.4g}", np.array2string(l.com, precision=4),
                  np.array2string(np.diag(l.inertia), precision=4))
    return t
