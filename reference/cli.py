"""The `lagdyn` command line: lagdyn's own commands plus those that ask Pinocchio and MuJoCo."""
from __future__ import annotations

import sys

from lagdyn.cli import COMMANDS, run

ENGINE_COMMANDS = {
    "report": ("reference.commands.report", "compare a robot's model with Pinocchio and MuJoCo; write reports"),
    "bench": ("reference.commands.bench", "per-sample cost of M, C, G: lagdyn vs Pinocchio vs MuJoCo"),
    "conformance": ("reference.commands.conformance", "regenerate reports/conformance.md"),
    "compare": ("reference.commands.compare", "two descriptions of one robot: the same dynamics? where they differ"),
}


def main(argv=None) -> int:
    sys.exit(run({**COMMANDS, **ENGINE_COMMANDS}, argv))
