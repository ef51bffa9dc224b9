"""`lagdyn compare A B`: do two descriptions (robot file, URDF, a bundled or example-robot-data
name) describe the same robot, and if not, where do they differ. Writes
DIR/<A>_vs_<B>/compare.{md,html,json}. Exit 0 when the dynamics agree ("same robot" or "same
dynamics, different descriptions"), 1 when they differ, 2 for bad input (one line)."""
from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from lagdyn.commands import positive_number, subset_of, whole_number

FORMATS = ("md", "html", "json")

EXAMPLES = """examples:
  lagdyn compare puma560 puma560_mdh                 # standard vs modified DH of one arm
  lagdyn compare robots/arm.yaml vendor/arm.urdf --joints j1=shoulder_pan,j2=shoulder_lift
  lagdyn compare panda panda_export.urdf --samples 200 --out /tmp/cmp --format md,json
"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = EXAMPLES
    p.add_argument("a", metavar="A", help="the reference: robot file (.yaml), URDF or a name from `lagdyn robots`")
    p.add_argument("b", metavar="B", help="the description to compare with it, of any kind lagdyn reads")
    p.add_argument("--joints", default="", metavar="a1=b1,...",
                   help="match joints by name (A's name = B's name); the rest, and by default all, "
                        "by order along the chains")
    p.add_argument("--samples", type=whole_number(1), default=1000, help="states to compare (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled states (default 0)")
    p.add_argument("--tolerance", type=positive_number, default=None,
                   help="relative tolerance below which two numbers agree (default 1e-9)")
    p.add_argument("--out", type=Path, default=Path("reports") / "compare",
                   help="output folder; files go in OUT/<A>_vs_<B>/ (default reports/compare)")
    p.add_argument("--format", type=subset_of(FORMATS), default=FORMATS, dest="formats",
                   help="comma-separated files to write (default md,html,json)")


def _stem(arg: str) -> str:
    p = Path(arg)
    return p.stem if p.suffix.lower() in (".yaml", ".yml", ".urdf", ".xml") else p.name


def run(args) -> int:
    import lagdyn
    from lagdyn.errors import RobotFileError
    from rich.console import Console
    from rich.markup import escape

    from reference.compare import DEFAULT_TOLERANCE, compare, write
    from reference.compare.match import parse_map

    try:
        joints = parse_map(args.joints)
    except ValueError as e:
        raise RobotFileError("--joints", "", str(e)) from None
    tolerance = args.tolerance or DEFAULT_TOLERANCE
    A, B = lagdyn.load(args.a), lagdyn.load(args.b)          # bad input: exit 2 before any work
    folder = args.out / f"{_stem(args.a)}_vs_{_stem(args.b)}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise RobotFileError(str(folder), "", f"cannot write the comparison ({e.strerror or e})") from None
    command = shlex.join(["lagdyn", "compare", args.a, args.b, *(["--joints", args.joints] if args.joints else []),
                          "--samples", str(args.samples), "--seed", str(args.seed),
                          "--tolerance", f"{tolerance:g}"])
    c = compare(A, B, joints=joints, samples=args.samples, seed=args.seed, tolerance=tolerance, command=command)
    try:
        paths = write(c, folder, args.formats)
    except OSError as e:
        raise RobotFileError(str(folder), "", f"cannot write the comparison ({e.strerror or e})") from None
    console = Console()
    v = c.data["verdict"]
    colour = "red" if v["status"] == "different" else "green"
    console.print(f"[{colour}]{escape(v['status'])}[/]: {escape(v['text'])}", highlight=False)
    console.print(f"  written: {', '.join(str(p) for p in paths)}", highlight=False)
    return 0 if c.same_dynamics else 1


if __name__ == "__main__":              # python -m reference.commands.compare
    from reference.cli import main
    main(["compare", *sys.argv[1:]])
