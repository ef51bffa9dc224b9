"""`lagdyn symbolic ROBOT`: the closed-form M, h, C, G, τ with SymPy, from the same robot file."""
from __future__ import annotations

from pathlib import Path

from rich.console import Console

from lagdyn.commands import load_robot, robot_file_options
from lagdyn.errors import UsageError, shown
from lagdyn.files import write_atomic


EXAMPLES = """examples:
  lagdyn symbolic course_rp                   M, h, C, G, τ with every parameter kept as a symbol
  lagdyn symbolic course_rp --steps --course-notation
  lagdyn symbolic puma560 --keep m2,m3 --latex puma.tex --python puma_model.py"""


def add_arguments(p):
    robot_file_options(p)
    p.add_argument("robot", help="robot file, URDF or bundled name")
    p.add_argument("--keep", metavar="m1,L1,...",
                   help="parameters of the robot file kept as symbols, comma-separated (default: all "
                        "of them; '' keeps none; 'g' keeps the gravity magnitude)")
    p.add_argument("--steps", action="store_true",
                   help="also print the intermediates A_i, U_ij, U_ijk, J_i of steps L2–L5")
    p.add_argument("--latex", metavar="FILE", help="write the model as a LaTeX document")
    p.add_argument("--python", metavar="FILE", help="write the model as a module of numpy functions")
    p.add_argument("--course-notation", action="store_true",
                   help="write sin θ1, cos(θ2 + θ3) as S1, C23")
    p.add_argument("--no-simplify", action="store_true",
                   help="leave each entry in its expanded normal form (quicker on 6-DoF arms)")


def run(args) -> int:
    from lagdyn.closed_form import symbolic

    robot = load_robot(args, args.robot)
    keep = None if args.keep is None else [k.strip() for k in args.keep.split(",") if k.strip()]
    out, err = Console(highlight=False), Console(stderr=True, highlight=False)
    for flag, path in (("--latex", args.latex), ("--python", args.python)):
        if path and not Path(path).resolve().parent.is_dir():
            raise UsageError(flag, f"the folder to write {shown(path)} into does not exist")
    with err.status(f"deriving the closed-form model of {robot.name} ({robot.dof} DoF)..."):
        model = symbolic(robot, keep=keep, simplify=not args.no_simplify)
        text = model.text(steps=args.steps, course_notation=args.course_notation,
                          width=max(60, out.width))
    out.print(text, markup=False, soft_wrap=True, end="")
    if args.latex:
        write_output(args.latex, "--latex",
                     model.latex(steps=args.steps, course_notation=args.course_notation))
        out.print(f"wrote {args.latex}", markup=False)
    if args.python:
        write_output(args.python, "--python", model.python())
        out.print(f"wrote {args.python}", markup=False)
    steps = ", ".join(f"{k} {v:.2f} s" for k, v in model.times.items())
    err.print(f"{model.name}: {steps}", markup=False)
    return 0


def write_output(path: str, flag: str, text: str) -> None:
    """Write `text` to `path` whole or not at all; a folder that cannot be written is a user error."""
    try:
        write_atomic(path, text)
    except OSError as e:
        raise UsageError(flag, f"cannot write {shown(path)} ({e.strerror})") from None
