"""The in-house commands of `lagdyn` (no engine involved). `reference.cli` adds the ones that
compare with Pinocchio and MuJoCo. Each command lives in its own module under lagdyn/commands/
with `add_arguments(parser)` and `run(args) -> exit status`."""
from __future__ import annotations

import argparse
import importlib
import sys

from .errors import RobotFileError, UsageError

# name -> (module, one-line help)
COMMANDS = {
    "show": ("lagdyn.commands.show", "print a robot's joint table and its M, C, G at a state"),
    "robots": ("lagdyn.commands.robots", "list the bundled robots and the example-robot-data arms"),
    "export": ("lagdyn.commands.export", "write a robot as URDF or MJCF"),
    "symbolic": ("lagdyn.commands.symbolic", "closed-form M, h, C, G, τ with SymPy"),
    "simulate": ("lagdyn.commands.simulate", "integrate the dynamics; write a CSV and plots"),
    "grade": ("lagdyn.commands.grade", "grade a student's dynamic model (.py or .ipynb)"),
    "grade-batch": ("lagdyn.commands.grade_batch", "grade a folder of submissions into a gradebook"),
    "grade-bundle": ("lagdyn.commands.grade_bundle", "write a Gradescope autograder zip for an assignment"),
}


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad option reported in one line (no usage block), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser(commands: dict) -> argparse.ArgumentParser:
    from . import __version__
    parser = _Parser(prog="lagdyn", description=(
        "Dynamic models τ = M(q) q̈ + C(q, q̇) + G(q) of robots, by the course's Lagrange–Euler "
        "algorithm, checked against Pinocchio and MuJoCo."))
    parser.add_argument("--version", action="version", version=f"lagdyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in commands.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        command = importlib.import_module(module)
        command.add_arguments(p)
        if getattr(command, "EXAMPLES", None) and not p.epilog:      # --help ends with examples
            p.epilog, p.formatter_class = command.EXAMPLES, argparse.RawDescriptionHelpFormatter
    return parser


def run(commands: dict, argv=None) -> int:
    parser = build_parser(commands)
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        command = importlib.import_module(args._module)
        if getattr(command, "COMPUTES", False):      # compile the kernels while it starts up
            from . import warmup
            warmup.compile_in_background()
        return int(command.run(args) or 0)
    except (RobotFileError, UsageError) as e:       # a user mistake: one line, exit 2
        print(f"lagdyn: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("lagdyn: interrupted", file=sys.stderr)
        return 130


def main(argv=None) -> int:
    sys.exit(run(COMMANDS, argv))
