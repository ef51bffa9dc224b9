"""`lagdyn report [ROBOT ...]`: compare each robot's model with every engine that accepts it (and
the engines with each other) and write DIR/<name>/report.{md,html,json}. Exit 0 when everything
agrees, 1 when something does not, 2 for bad input (cli.py turns a RobotFileError into one line
and exit 2)."""
from __future__ import annotations

import io
import shlex
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from lagdyn.commands import load_robot, positive_number, robot_file_options, seed, subset_of, whole_number

import argparse

from reference.engines import ENGINES          # the registry's names; no engine is imported

DEFAULT_ROBOTS = ("course_rp", "panda")       # the course's worked example and one standard arm
FORMATS = ("md", "html", "json")
EXAMPLES = """examples:
  lagdyn report                               course_rp and panda, every engine, into reports/
  lagdyn report puma560_mdh --engines pinocchio,mujoco --samples 200
  lagdyn report robot.urdf --out build/reports --format json --junit report.xml"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    p.epilog = EXAMPLES
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    robot_file_options(p)
    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help="robot file (.yaml), URDF or a name from `lagdyn robots`; "
                        f"default: {' and '.join(DEFAULT_ROBOTS)}")
    p.add_argument("--samples", type=whole_number(1), default=1000, help="states to compare (default 1000)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the sampled states (default 0)")
    p.add_argument("--engines", type=subset_of(ENGINES), default=None,
                   help=f"comma-separated engines to compare with, of {','.join(ENGINES)} "
                        "(default: every engine that accepts the robot)")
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


def reproduce(arg: str, args, engines, tolerance: float) -> str:
    return shlex.join(["lagdyn", "report", arg, "--samples", str(args.samples), "--seed", str(args.seed),
                       "--engines", ",".join(engines), "--tolerance", f"{tolerance:g}"])


def run(args) -> int:
    from rich.console import Console

    from reference.engines import engines_for
    from reference.report import DEFAULT_TOLERANCE, build, write

    tolerance = args.tolerance or DEFAULT_TOLERANCE
    names = list(dict.fromkeys(args.robots or DEFAULT_ROBOTS))
    robots = [(arg, load_robot(args, arg)) for arg in names]     # bad input: exit 2 before any work
    console, err = Console(), Console(stderr=True)
    results, folders, written = [], set(), []
    for arg, robot in robots:
        folder = args.out / folder_name(arg)
        while folder in folders:                  # two files of one name: keep both reports
            folder = folder.with_name(folder.name + "_")
        folders.add(folder)
        engines = list(args.engines) if args.engines is not None else engines_for(robot)
        with _progress(err, robot.name) as progress, _no_full_collections():
            report = build(robot, samples=args.samples, seed=args.seed, engines=engines, tolerance=tolerance,
                           command=reproduce(arg, args, engines, tolerance), progress=progress)
            progress("drawing and writing the report")
            paths = _writing(folder, lambda: write(report, folder, args.formats))
        print_summary(console, report.data)
        written.append(folder)
        results.append(report.data)
    if args.junit:
        _writing(args.junit, lambda: write_junit(args.junit, results))
    files = ", ".join(p.name for p in paths)
    where = ", ".join(f"{f}/" for f in written) + (f"; JUnit: {args.junit}" if args.junit else "")
    console.print(f"written: {files} into {where}", highlight=False, soft_wrap=True)
    ok = all(d["pass"] for d in results)
    return 0 if ok else 1


def print_summary(console, data: dict) -> None:
    """The tables and the failures, grouped by verdict; in a CI log (no terminal) at the full
    width of their content instead of 80 columns."""
    from rich.console import Console
    from rich.markup import escape
    tables = [summary_table(data), checks_table(data)]
    if not console.is_terminal:
        wide = Console(width=10_000, file=io.StringIO())
        width = max(wide.measure(t).maximum for t in tables)
        console = Console(file=console.file, width=max(width, 80), force_terminal=False)
    for t in tables:
        console.print(t)
    for line in failure_lines(data):
        console.print(escape(line), highlight=False, soft_wrap=True)


def failure_lines(data: dict) -> list[str]:
    """✗ lines: engines that did not load; each failing quantity of a lagdyn route with its
    verdict and its failing rows (the engine pairs of that quantity under the first); the rest
    (checks, task space); then each note once."""
    from reference.report.run import ROUTE_LABELS, row_label
    failures = data["failures"]
    out = [f"✗ {f}" for f in failures if f.split(":", 1)[0].endswith("could not load the robot")]
    shown = {f for f in failures if f"✗ {f}" in out}
    for route, per in data["verdicts"].items():
        for k, v in per.items():
            if v["kind"] == "agree":
                continue
            out.append(f"✗ {k} ({ROUTE_LABELS[route].replace(' vs engine', '')}): {_short_cause(v, data['notes'])}")
            names = list(data["verdicts"][route][k]["agree"])
            labels = [row_label(route, k, n.split(" vs ")[1]) for n in names if n.startswith("lagdyn vs ")]
            labels += [row_label("engines", k, n) for n in names if not n.startswith("lagdyn vs ")]
            for f in failures:
                if f not in shown and any(f.startswith(what + ":") for what in labels):
                    out.append(f"    {f}")
                    shown.add(f)
    out += [f"✗ {f}" for f in failures if f not in shown]
    for i, note in enumerate(data["notes"], 1):
        rows = len(note["rows"])
        out.append(f"  note {i}, on {rows} row{'s' * (rows > 1)}: {note['text']}")
    return out


def _short_cause(v: dict, notes: list[dict]) -> str:
    """The verdict's text, its cause replaced by the number of the note that says it."""
    for i, note in enumerate(notes, 1):
        if v["cause"] and note["text"].endswith(v["cause"]):
            return v["text"].replace(v["cause"], f"note {i} below")
    return v["text"]


class _no_full_collections:
    """Python's cyclic garbage collector paused while one robot's report is computed and drawn.
    Once the engines are imported there are ~300 000 objects to scan, and the report's arrays
    and figures trigger a full scan every few hundred milliseconds: 0.4 s of a 3.5 s report.
    Its garbage, a few figures, is collected once the collector runs again (at most one report's
    worth is held at a time)."""

    def __enter__(self):
        import gc
        self.was = gc.isenabled()
        gc.disable()

    def __exit__(self, *exc):
        import gc
        if self.was:
            gc.enable()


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


VERDICT_SHORT = {"agree": "[green]agree[/]", "lagdyn": "[red]lagdyn is off[/]", "no_majority": "[red]no majority[/]"}


def summary_table(data: dict):
    """Max relative error per route, quantity and engine, each engine pair, and the verdict."""
    from rich.table import Table

    from reference.report.tables import QUANTITY_NAMES
    engines = list(data["engines"])
    pairs = list(dict.fromkeys(n for rows in data["routes"].get("engines", {}).get("quantities", {}).values()
                               for n in rows))
    verdict = "[green]PASS[/]" if data["pass"] else "[red]FAIL[/]"
    t = Table(title=f"{data['robot']}: {data['dof']} DoF, {data['samples']} samples, "
                    f"tolerance {data['tolerance']:g} — {verdict}", title_justify="left",
              caption="max relative error (reference.comparison scales)", caption_justify="left")
    t.add_column("lagdyn")
    t.add_column("")
    for e in engines:
        t.add_column(f"vs {e}", justify="right")
    for pair in pairs:
        t.add_column(pair, justify="right")
    t.add_column("verdict")
    routes = {"lagdyn": data["quantities"],
              **{r: v["quantities"] for r, v in data["routes"].items() if r != "engines"}}
    cross_rows = data["routes"].get("engines", {}).get("quantities", {})
    for route, quantities in routes.items():
        for k, rows in quantities.items():
            cells = [_cell(rows.get(e)) for e in engines]
            cells += [_cell(cross_rows.get(k, {}).get(p)) if route == "lagdyn" else "" for p in pairs]
            v = data["verdicts"].get(route, {}).get(k)
            cells.append("" if v is None else VERDICT_SHORT.get(v["kind"], f"[red]{v['odd']} is off[/]"))
            t.add_row(ROUTE_SHORT.get(route, route), QUANTITY_NAMES.get(k, k), *cells)
    return t


def checks_table(data: dict):
    """The physical checks of lagdyn's model: measured value against its bound."""
    from rich.table import Table
    t = Table(title="physical checks of lagdyn's model", title_justify="left")
    for name, justify in (("check", "left"), ("result", "left"), ("measured", "right"), ("bound", "right")):
        t.add_column(name, justify=justify)
    for key, c in data["checks"].items():
        mark = "[green]PASS[/]" if c["pass"] else "[red]FAIL[/]"
        value = "n/a" if c["value"] is None else f"{c['value']:.1e}"
        bound = "" if c["bound"] is None else (f"> {c['bound']:.0e}" if key == "M_positive_definite"
                                               else f"≤ {c['bound']:.0e}")
        t.add_row(CHECK_SHORT.get(key, key), mark, value, bound)
    return t


def _cell(row) -> str:
    if row is None:
        return ""
    if row["max_rel"] is None:
        return "[red]n/a[/]"
    colour = "green" if row["pass"] else "red"
    return f"[{colour}]{row['max_rel']:.1e}[/]"


def junit_cases(d: dict) -> list[dict]:
    """The testcases of one robot: one per route, quantity and engine (or engine pair), one per check."""
    from reference.report.run import row_label
    cases = []
    routes = {"lagdyn": d["quantities"], **{r: v["quantities"] for r, v in d["routes"].items()}}
    for route, quantities in routes.items():
        for k, rows in quantities.items():
            v = d["verdicts"].get(route, {}).get(k)
            for engine, row in rows.items():
                msg = None if row["pass"] else (
                    f"max_rel {row['max_rel']:.3g} > {d['tolerance']:g}" if row["max_rel"] is not None
                    else row["note"])
                if msg and v and v["kind"] != "agree":
                    msg += f" — {v['text']}"
                props = {"max_rel": row["max_rel"], "max_abs": row["max_abs"], "scale": row["scale"],
                         "tolerance": d["tolerance"], "samples": row["samples"]}
                if v:
                    props["verdict"] = v["text"]
                if row["note"] and not row["pass"]:
                    props["note"] = row["note"]
                cases.append({"name": f"{route}.{k}.{engine.replace(' vs ', '_vs_')}",
                              "what": row_label(route, k, engine), "failure": msg, "time": row["time_s"],
                              "properties": props})
    for key, c in d["checks"].items():
        cases.append({"name": f"check.{key}", "what": c["what"], "failure": None if c["pass"] else c["detail"],
                      "time": 0.0, "properties": {"value": c["value"], "bound": c["bound"], "samples": c["samples"]}})
    return cases


def write_junit(path: Path, results: list[dict]) -> None:
    """JUnit XML: a testsuite per robot, a testcase per route, quantity and engine, and one per
    physical check, each with its time and its measured value and tolerance as properties;
    written atomically."""
    from reference.report import write_file
    root = ET.Element("testsuites", name="lagdyn report")
    for d in results:
        suite = ET.SubElement(root, "testsuite", name=d["robot"])
        cases = junit_cases(d)
        for c in cases:
            case = ET.SubElement(suite, "testcase", classname=f"lagdyn.report.{d['robot']}", name=c["name"],
                                 time=f"{c['time']:.6f}")
            props = ET.SubElement(case, "properties")
            for k, v in c["properties"].items():
                ET.SubElement(props, "property", name=k, value="" if v is None else str(v))
            ET.SubElement(case, "system-out").text = c["what"]
            if c["failure"]:
                ET.SubElement(case, "failure", message=c["failure"]).text = c["failure"]
        suite.set("tests", str(len(cases)))
        suite.set("failures", str(sum(1 for c in cases if c["failure"])))
        suite.set("errors", "0")
        suite.set("time", f"{d.get('elapsed_s', 0.0):.3f}")
    ET.indent(root)
    xml = ET.tostring(root, encoding="utf-8", xml_declaration=True)
    write_file(Path(path), xml)


if __name__ == "__main__":              # python -m reference.commands.report
    from reference.cli import main
    main(["report", *sys.argv[1:]])
