"""`lagdyn grade-bundle --robot ROBOT [--assignment A] --out autograder.zip`: a Gradescope
autograder that grades with this very lagdyn (see docs/grading.md, "On Gradescope")."""
from __future__ import annotations

from pathlib import Path

import lagdyn
from lagdyn.errors import RobotFileError


EXAMPLES = """examples:
  lagdyn grade-bundle --robot robot.yaml                  autograder.zip (the default name) to upload
  lagdyn grade-bundle --assignment assignment.yaml --out entrega3.zip"""


def add_arguments(p):
    p.add_argument("--robot", help="robot file, URDF or bundled name (default: the assignment's 'robot')")
    p.add_argument("--assignment", help="assignment file (YAML), bundled as the autograder's")
    p.add_argument("--out", default="autograder.zip", help="the zip to upload (default: autograder.zip)")


def run(args) -> int:
    from lagdyn.grade.bundle import write_bundle
    from lagdyn.grade import default_assignment, load_assignment
    a = load_assignment(args.assignment) if args.assignment else default_assignment()
    name = args.robot or a.robot
    if name is None:
        raise RobotFileError(args.assignment or "lagdyn grade-bundle", "robot",
                             "no robot: give --robot or set 'robot' in the assignment file")
    robot = lagdyn.load(name)                 # a mistake in the robot file is found now, here
    source = Path(robot.source) if robot.source else None
    if source is None or not source.is_file():
        raise RobotFileError(str(name), "", "the bundle needs the robot as a file (a robot file or a URDF)")
    members = write_bundle(Path(args.out), source, Path(args.assignment) if args.assignment else None)
    print(f"wrote {args.out}: {', '.join(members)}")
    return 0
