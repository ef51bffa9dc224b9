"""`lagdyn report [ROBOT ...]`: compare each robot's model with Pinocchio and MuJoCo and write
DIR/<name>/report.{md,html,json}. Exit 0 when everything agrees, 1 when something does not,
2 for bad input (cli.py turns a RobotFileError into one line and exit 2)."""
from __future__ import annotations

import shlex
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from lagdyn.commands import positive_number, seed, subset_of, whole_number

DEFAULT_ROBOTS = ("course_rp", "panda")       # the course's worked example and one standard arm
ENGINES = ("pinocchio", "mujoco")              # == reference.ENGINES, without importing the engines
FORMATS = ("md", "html", "json")


def add_arguments(p):
    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help="robot file (.yaml), URDF or a name from `lagdyn robots`; "
                        f"default: {' and '.join(DEFAULT_ROBOTS)}")
    p.add_argument("--samples", type=whole_number(1), default=1000, help="states to compare (default 1000)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the sampled states (default 0)")
    p.add_argument("--engines", type=subset_of(ENGINES), default=ENGINES,
                   help="comma-separated engines to compare with (default pinocchio,mujoco)")
    p.add_argument("--out", type=Path, default=Path("reports"), help="output folder (default reports/)")
    p.add_argument("--format", type=subset_of(FORMATS), default=FORMATS, dest="formats",
                   help="comma-separated files to write (default md,html,json)")
    p.add_argument("--tolerance", type=positive_number, default=None,
                   help="relative tolerance, against each quantity's scale (default 1e-9)")
    p.add_argument("--junit", type=Path, metavar="FILE",
                   help="also write a JUnit XML with one testcase per robot, quantity and engine")


def folder_name(arg: str) -> str:
    """reports/<name>: the robot's name as typed, or its file's stem."""
    return Path(arg).stem if Path(arg).suffix.lower() in (".yaml", ".yml", ".urdf") else Path(arg).name


def reproduce(arg: str, args, tolerance: float) -> str:
    return shlex.join(["lagdyn", "report", arg, "--samples", str(args.samples), "--seed", str(args.seed),
                       "--engines", ",".join(args.engines), "--tolerance", f"{tolerance:g}"])


def run(args) -> int:
    import lagdyn
    from rich.console import Console
    from rich.markup import escape

    from reference.report import DEFAULT_TOLERANCE, build, write

    tolerance = args.tolerance or DEFAULT_TOLERANCE
    names = list(dict.fromkeys(args.robots or DEFAULT_ROBOTS))
    robots = [(arg, lagdyn.load(arg)) for arg in names]     # bad input: exit 2 before any work
    console, err = Console(), Console(stderr=True)
    results, folders = [], set()
    for arg, robot in robots:
        folder = args.out / folder_name(arg)
        while folder in folders:                  # two files of one name: keep both reports
            folder = folder.with_name(folder.name + "_")
        folders.add(folder)
        with _progress(err, robot.name) as progress:
            report = build(robot, samples=args.samples, seed=args.seed, engines=args.engines,
                           tolerance=tolerance, command=reproduce(arg, args, tolerance), progress=progress)
            progress("drawing and writing the report")
            paths = _writing(folder, lambda: write(report, folder, args.formats))
        console.print(summary_table(report.data))
        for line in report.data["failures"]:
            console.print(f"[red]✗[/] {escape(line)}", highlight=False)
        console.print(f"  written: {', '.join(str(p) for p in paths)}", highlight=False)
        results.append(report.data)
    if args.junit:
        _writing(args.junit, lambda: write_junit(args.junit, results))
    ok = all(d["pass"] for d in results)
    return 0 if ok else 1


def _writing(path, write):
    """Run `write`; an output that cannot be written is a user error (exit 2), not a traceback."""
    from lagdyn.errors import RobotFileError
    try:
        return write()
    except OSError as e:
        raise RobotFileError(str(path), "", f"cannot write the report ({e.strerror or e})") from None


class _progress:
    """A rich progress bar through the stages of one robot's report, shown only on a terminal."""

    def __init__(self, console, name):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
        self.name = name
        self.bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), console=console, transient=True,
                            disable=not console.is_terminal)
        self.task = self.bar.add_task(name, total=None)

    def __enter__(self):
        self.bar.start()
        return self

    def __call__(self, stage, total=None):
        self.bar.reset(self.task, description=f"{self.name}: {stage}", total=total)
        return lambda k=1: self.bar.advance(self.task, k)

    def __exit__(self, *exc):
        self.bar.stop()


ROUTE_SHORT = {"lagdyn": "fast path", "lagrange_euler": "L1–L10", "newton_euler": "Newton–Euler",
               "task_space": "task space"}
CHECK_SHORT = {"M_symmetric": "M = Mᵀ", "M_positive_definite": "M ≻ 0", "Mdot_minus_2C_skew": "Ṁ − 2C skew",
               "energy_kinetic": "dK/dt = q̇ᵀ(τ−G)", "energy_potential": "G = ∂U/∂q"}


def summary_table(data: dict):
    """Max relative error per route, quantity and engine, and the physical checks."""
    from rich.table import Table

    from reference.report.tables import QUANTITY_NAMES
    engines = list(data["engines"])
    cross = "engines" in data["routes"]
    verdict = "[green]PASS[/]" if data["pass"] else "[red]FAIL[/]"
    t = Table(title=f"{data['robot']}: {data['dof']} DoF, {data['samples']} samples, "
                    f"tolerance {data['tolerance']:g} — {verdict}", title_justify="left",
              caption="max relative error (conformance scale)", caption_justify="left")
    t.add_column("lagdyn")
    t.add_column("")
    for e in engines:
        t.add_column(f"vs {e}", justify="right")
    if cross:
        t.add_column("mujoco vs pinocchio", justify="right")
    routes = {"lagdyn": data["quantities"],
              **{r: v["quantities"] for r, v in data["routes"].items() if r != "engines"}}
    cross_rows = data["routes"].get("engines", {}).get("quantities", {})
    for route, quantities in routes.items():
        for k, rows in quantities.items():
            cells = [_cell(rows.get(e)) for e in engines]
            if cross:
                cells.append(_cell(cross_rows.get(k, {}).get("mujoco")) if route == "lagdyn" else "")
            t.add_row(ROUTE_SHORT.get(route, route), QUANTITY_NAMES.get(k, k), *cells)
    for key, c in data["checks"].items():
        mark = "[green]PASS[/]" if c["pass"] else "[red]FAIL[/]"
        t.add_row("check", CHECK_SHORT.get(key, key), f"{mark} {c['value']:.1e}",
                  *[""] * (len(t.columns) - 3))
    return t


def _cell(row) -> str:
    if row is None:
        return ""
    if row["max_rel"] is None:
        return "[red]n/a[/]"
    colour = "green" if row["pass"] else "red"
    return f"[{colour}]{row['max_rel']:.1e}[/]"


def write_junit(path: Path, results: list[dict]) -> None:
    """JUnit XML: a testsuite per robot, a testcase per route, quantity and engine, and one per
    physical check; written atomically."""
    from reference.report import write_file
    from reference.report.run import ROUTE_LABELS
    root = ET.Element("testsuites", name="lagdyn report")
    for d in results:
        suite = ET.SubElement(root, "testsuite", name=d["robot"])
        cases = []
        routes = {"lagdyn": d["quantities"], **{r: v["quantities"] for r, v in d["routes"].items()}}
        for route, quantities in routes.items():
            for k, rows in quantities.items():
                for engine, row in rows.items():
                    label = ROUTE_LABELS[route].replace("engine", engine)
                    msg = None if row["pass"] else (
                        f"max_rel {row['max_rel']:.3g} > {d['tolerance']:g}" if row["max_rel"] is not None
                        else row["note"])
                    if msg and row["note"] and row["max_rel"] is not None:
                        msg += f" — {row['note']}"
                    cases.append((f"{route}.{k}.{engine}", f"{k}: {label}", msg))
        for key, c in d["checks"].items():
            cases.append((f"check.{key}", c["what"], None if c["pass"] else c["detail"]))
        for name, what, msg in cases:
            case = ET.SubElement(suite, "testcase", classname=f"lagdyn.report.{d['robot']}", name=name)
            ET.SubElement(case, "system-out").text = what
            if msg:
                ET.SubElement(case, "failure", message=msg).text = msg
        suite.set("tests", str(len(cases)))
        suite.set("failures", str(sum(1 for c in cases if c[2])))
        suite.set("errors", "0")
    ET.indent(root)
    xml = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    write_file(Path(path), xml)


if __name__ == "__main__":              # python -m reference.commands.report
    from reference.cli import main
    main(["report", *sys.argv[1:]])
