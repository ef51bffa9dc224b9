"""`lagdyn grade-batch DIR --robot ROBOT --out DIR`: grade a folder of submissions in parallel
into a CSV gradebook and one results file per submission; a rerun resumes."""
from __future__ import annotations

import os
from pathlib import Path

from lagdyn.commands import whole_number
from lagdyn.errors import RobotFileError


def add_arguments(p):
    p.add_argument("folder", help="one submission per entry: a .py or .ipynb file, or a folder")
    p.add_argument("--robot", help="robot file, URDF or bundled name (default: the assignment's 'robot')")
    p.add_argument("--assignment", help="assignment file (YAML)")
    p.add_argument("--out", required=True, help="output folder: gradebook.csv and <submission>/results.json")
    p.add_argument("--jobs", type=whole_number(1, 1024), default=os.cpu_count() or 1,
                   help="submissions graded at once (default: one per core)")
    p.add_argument("--isolation", choices=("auto", "root", "userns", "plain"), default="auto")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def run(args) -> int:
    from lagdyn.commands.grade import load_setup
    from lagdyn.grade.batch import grade_batch
    a, robot = load_setup(args)
    folder = Path(args.folder)
    if not folder.is_dir():
        raise RobotFileError(args.folder, "", "expected a folder of submissions")
    if args.jobs < 1:
        raise RobotFileError("--jobs", "", f"expected at least 1, got {args.jobs}")
    summary = grade_batch(folder, robot, a, Path(args.out), jobs=args.jobs,
                          isolation=args.isolation, assignment_path=args.assignment,
                          robot_name=args.robot or a.robot, progress=not args.quiet)
    if not args.quiet:
        print(f"{summary['graded']} graded, {summary['skipped']} already graded, "
              f"{summary['failed']} failed; gradebook: {summary['gradebook']} "
              f"(wall {summary['wall']:.1f} s, CPU {summary['cpu']:.1f} s)")
    return 0 if summary["failed"] == 0 else 1
