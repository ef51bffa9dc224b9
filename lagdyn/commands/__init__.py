"""One module per `lagdyn` command: `add_arguments(parser)` and `run(args) -> exit status`.
The argument types below are shared by the commands; a bad value is argparse's one-line error
and exit status 2. A check that needs the robot (one value per joint, a time budget) raises
`lagdyn.errors.UsageError`, which the command line prints as one line with exit status 2."""
from __future__ import annotations

import argparse
import math

MAX_COUNT = 1_000_000        # samples, batches, repeats: more would not end in reasonable time
MAX_SEED = 2 ** 63 - 1       # seeds are numpy SeedSequence entropy: any whole number 0 … 2⁶³ − 1
MAX_TEXT = 40                # characters of a bad value echoed in a message


def _echo(text: str) -> str:
    return text if len(text) <= MAX_TEXT else text[:MAX_TEXT - 3] + "..."


def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{_echo(text)}'") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got '{_echo(text)}'")
    return v


def whole_number(minimum: int, maximum: int = MAX_COUNT):
    """An argparse type: a whole number, minimum ≤ v ≤ maximum."""
    def parse(text):
        text = text.strip()
        if len(text) > 30:
            raise argparse.ArgumentTypeError(f"expected a whole number, got '{_echo(text)}'")
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got '{_echo(text)}'") from None
        if v < minimum:
            raise argparse.ArgumentTypeError(f"expected at least {minimum}, got {v}")
        if v > maximum:
            raise argparse.ArgumentTypeError(f"expected at most {maximum}, got {v}")
        return v
    return parse


seed = whole_number(0, MAX_SEED)
seed.__doc__ = "An argparse type: a random seed, a whole number 0 … 2⁶³ − 1."


def finite_number(text):
    """An argparse type: any finite number (not nan, not inf)."""
    return _float(text)


def positive_number(text):
    """An argparse type: a finite number > 0."""
    v = _float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {_echo(text)}")
    return v


def number_in(low: float, high: float, low_open: bool = True):
    """An argparse type: a finite number in (low, high] (or [low, high] with low_open=False)."""
    def parse(text):
        v = _float(text)
        if (v <= low if low_open else v < low) or v > high:
            left = "(" if low_open else "["
            raise argparse.ArgumentTypeError(f"expected a number in {left}{low:g}, {high:g}], "
                                             f"got {_echo(text)}")
        return v
    return parse


def subset_of(allowed):
    """An argparse type: a comma-separated, non-empty subset of `allowed`, in the order given."""
    def parse(text):
        items = [x.strip() for x in text.split(",") if x.strip()]
        bad = [x for x in items if x not in allowed]
        if bad or not items:
            raise argparse.ArgumentTypeError(
                f"expected a comma-separated subset of {','.join(allowed)}, got '{_echo(text)}'")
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
