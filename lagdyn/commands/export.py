"""`lagdyn export ROBOT --format urdf|mjcf [-o FILE]`: the robot as URDF or MJCF, on stdout or
written atomically to FILE."""
from __future__ import annotations

import sys

from lagdyn.commands import load_robot, robot_file_options
from lagdyn.errors import RobotFileError
from lagdyn.export import FORMATS, export, write


EXAMPLES = """examples:
  lagdyn export puma560                       the robot file as URDF (the default format), on stdout
  lagdyn export course_rp --format mjcf -o course_rp.xml"""


def add_arguments(p):
    robot_file_options(p)
    p.add_argument("robot", help="robot file (.yaml), URDF or a name from `lagdyn robots`")
    p.add_argument("--format", choices=FORMATS, default="urdf", help="urdf (default) or mjcf")
    p.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")


def run(args) -> int:
    robot = load_robot(args, args.robot)
    try:
        if args.output:
            write(robot, args.output, args.format)
            print(f"wrote {args.output} ({args.format}, {robot.dof} joints)", file=sys.stderr)
        else:
            sys.stdout.write(export(robot, args.format))
    except ValueError as e:
        raise RobotFileError(args.robot, "", str(e)) from None
    except OSError as e:
        raise RobotFileError(args.output, "", f"cannot write ({e.strerror})") from None
    return 0
