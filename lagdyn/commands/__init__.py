"""One module per `lagdyn` command: `add_arguments(parser)` and `run(args) -> exit status`.
The argument types below are shared by the commands; a bad value is argparse's one-line error
and exit status 2."""
from __future__ import annotations

import argparse


def whole_number(minimum: int):
    """An argparse type: a whole number ≥ minimum."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got '{text}'") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected at least {minimum}, got {v}")
        return v
    return parse


def positive_number(text):
    """An argparse type: a number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text}")
    return v


def subset_of(allowed):
    """An argparse type: a comma-separated, non-empty subset of `allowed`, in the order given."""
    def parse(text):
        items = [x.strip() for x in text.split(",") if x.strip()]
        bad = [x for x in items if x not in allowed]
        if bad or not items:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated subset of {','.join(allowed)}, got '{text}'")
        return tuple(dict.fromkeys(items))
    return parse


def robot_file_options(p):
    """--xacro-arg NAME:=VALUE and --package NAME=PATH (repeatable), for commands taking a ROBOT;
    `load_robot` reads them."""
    p.add_argument("--xacro-arg", action="append", default=[], metavar="NAME:=VALUE",
                   help="a xacro argument, for a .xacro robot file (repeatable)")
    p.add_argument("--package", action="append", default=[], metavar="NAME=PATH",
                   help="the folder $(find NAME) stands for in a .xacro file (repeatable; "
                        "example-robot-data's packages are found without it)")


def load_robot(args, name):
    """lagdyn.load(name) with the --xacro-arg and --package values of `args`."""
    import lagdyn
    from lagdyn.xacro import parse_assignments
    return lagdyn.load(name, parse_assignments(getattr(args, "xacro_arg", []), ":=", "--xacro-arg"),
                       parse_assignments(getattr(args, "package", []), "=", "--package"))
