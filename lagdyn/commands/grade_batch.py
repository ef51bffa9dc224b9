"""`lagdyn grade-batch DIR --robot ROBOT --out DIR`: grade a folder of submissions in parallel
(on this machine, or on a Dask cluster with --scheduler) into a CSV gradebook, one results file
per submission and a class summary; a rerun resumes."""
from __future__ import annotations

import os
import sys
from pathlib import Path

from lagdyn.commands import whole_number
from lagdyn.errors import RobotFileError


EXAMPLES = """examples:
  lagdyn grade-batch submissions/ --robot robot.yaml --out grades/
  lagdyn grade-batch submissions/ --assignment assignment.yaml --out grades/ --jobs 2 --lang es
  lagdyn grade-batch submissions/ --robot robot.yaml --out grades/ --scheduler tcp://10.0.0.5:8786"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    from lagdyn.commands.grade import add_language
    p.add_argument("folder", help="one submission per entry: a .py or .ipynb file, or a folder")
    p.add_argument("--robot", help="robot file, URDF or bundled name (default: the assignment's 'robot')")
    p.add_argument("--assignment", help="assignment file (YAML)")
    p.add_argument("--out", required=True, help="output folder: gradebook.csv, summary.md, summary.html "
                   "and results/<submission>/results.json + feedback.md")
    p.add_argument("--jobs", type=whole_number(1, 1024), default=os.cpu_count() or 1,
                   help="submissions graded at once on this machine (default: one per core)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="grade on the Dask cluster of this scheduler instead (one task per submission)")
    p.add_argument("--retries", type=whole_number(0, 100), default=1,
                   help="with --scheduler: times a task that raised is tried again (default: 1)")
    p.add_argument("--isolation", choices=("auto", "root", "userns", "plain"), default="auto")
    add_language(p)
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")


def run(args) -> int:
    from lagdyn.commands.grade import load_setup
    from lagdyn.grade.batch import SchedulerLost, grade_batch
    a, robot = load_setup(args)
    folder = Path(args.folder)
    if not folder.is_dir():
        raise RobotFileError(args.folder, "", "expected a folder of submissions")
    if args.jobs < 1:
        raise RobotFileError("--jobs", "", f"expected at least 1, got {args.jobs}")
    if args.retries < 0:
        raise RobotFileError("--retries", "", f"expected 0 or more, got {args.retries}")
    try:
        summary = grade_batch(folder, robot, a, Path(args.out), jobs=args.jobs,
                              isolation=args.isolation, assignment_path=args.assignment,
                              robot_name=args.robot or a.robot, progress=not args.quiet,
                              scheduler=args.scheduler, retries=args.retries)
    except SchedulerLost as e:
        print(f"lagdyn: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        from lagdyn.grade.messages import text
        print(text("feedback.batch_done", a.language, graded=summary["graded"],
                   skipped=summary["skipped"], failed=summary["failed"], gradebook=summary["gradebook"],
                   wall=f"{summary['wall']:.1f}", cpu=f"{summary['cpu']:.1f}"))
    return 0 if summary["failed"] == 0 else 1
