"""`lagdyn grade SUBMISSION --robot ROBOT`: grade one student's dynamic model (.py or .ipynb)."""
from __future__ import annotations

from pathlib import Path

import lagdyn
from lagdyn.errors import RobotFileError


EXAMPLES = """examples:
  lagdyn grade entrega3.ipynb --robot robot.yaml
  lagdyn grade solution.py --robot arm3.yaml --assignment assignment.yaml --lang es
  lagdyn grade folder/ --results out/results.json --feedback out/feedback.md"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    p.add_argument("submission", help="the student's .py file, .ipynb notebook, or a folder holding one")
    p.add_argument("--robot", help="robot file, URDF or bundled name (default: the assignment's 'robot')")
    p.add_argument("--assignment", help="assignment file (YAML): parts, weights, names, tolerances, seed")
    p.add_argument("--results", default="results.json",
                   help="where to write the Gradescope results (default: results.json)")
    p.add_argument("--feedback", help="Markdown feedback for the student (default: beside the results, .md)")
    p.add_argument("--isolation", choices=("auto", "root", "userns", "plain"), default="auto",
                   help="sandbox for the student's code (default: the strongest available)")
    add_language(p)
    p.add_argument("--quiet", action="store_true", help="no terminal summary")


def add_language(p):
    from lagdyn.grade.messages import LANGUAGES
    p.add_argument("--lang", choices=LANGUAGES, help="language of the feedback, the results and the "
                   "terminal (default: the assignment's 'language', else en)")


def load_setup(args):
    """(assignment, robot) from --assignment and --robot; one-line errors for mistakes."""
    from lagdyn.grade import default_assignment, load_assignment
    a = load_assignment(args.assignment) if args.assignment else default_assignment()
    if getattr(args, "lang", None):
        a.language = args.lang
    robot_name = args.robot or a.robot
    if robot_name is None and not a.student_robot:
        raise RobotFileError(args.assignment or "lagdyn grade", "robot",
                             "no robot: give --robot or set 'robot' in the assignment file")
    robot = lagdyn.load(robot_name) if robot_name else None
    return a, robot


def sandbox_error(e) -> RobotFileError:
    return RobotFileError("sandbox", "", f"{e} (lagdyn grade --isolation plain grades without "
                          "operating-system isolation, for trusted code only)")


def run(args) -> int:
    from lagdyn.grade import grade
    from lagdyn.grade.results import print_summary, write_results
    from lagdyn.grade.sandbox import SandboxSetupError
    a, robot = load_setup(args)
    results = Path(args.results)
    feedback = Path(args.feedback) if args.feedback else results.with_suffix(".md")
    if not Path(args.submission).exists():
        raise RobotFileError(args.submission, "", "no such file or folder")
    # the sandbox must not see the assignment (it may hold the seed) nor the output folders
    hide = [args.assignment, str(results.resolve().parent), str(feedback.resolve().parent)]
    try:
        report = grade(args.submission, robot, a, isolation=args.isolation, hide=hide)
    except SandboxSetupError as e:
        raise sandbox_error(e) from None
    write_results(report, results, feedback)
    if not args.quiet:
        print_summary(report)
        from lagdyn.grade.messages import text
        print(text("feedback.wrote", a.language, results=results, feedback=feedback))
    return 0
