"""`lagdyn bench`: per-sample cost of M, C, G, τ, q̈ and the C matrix by every route (Python
and native peers), single-call latency, and a batch-size sweep with break-even batches."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from lagdyn.commands import load_robot, robot_file_options, subset_of, whole_number
from lagdyn.errors import UsageError
from lagdyn.files import write_atomic
from reference import bench
from reference.engines import EngineError

DEFAULT_ROBOTS = ("panda", "ur5", "course_rp")


EXAMPLES = """A route that cannot run on a robot is not a row of its table: a line below the table
names it and says why (an engine that does not take the robot's kind: rtb and a URDF robot;
rtb and the synthetic chains of the scaling sweep, built in memory with no robot file for rtb
to read), a line after the last robot for a native route that cannot build (no compiler); in
--json, under the robot's "skipped", under "scaling_skipped" and under "native_skipped".

examples:
  lagdyn bench                                panda, ur5 and course_rp (the default robots), every route
  lagdyn bench panda --routes fast,pinocchio,pinocchio_native --no-scaling
  lagdyn bench panda ur5 baxter --json bench.json"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help=f"robot files or names (default: {' '.join(DEFAULT_ROBOTS)})")
    p.add_argument("--batch", type=whole_number(1), default=10000,
                   help="samples per measurement (default 10000; at most "
                        f"{bench.SCALING_BATCH} on the chains of the scaling sweep)")
    p.add_argument("--repeats", type=whole_number(1), default=5,
                   help="interleaved repeats; the median is kept (default 5)")
    p.add_argument("--literal-samples", type=whole_number(1), default=20,
                   help="samples for the literal L1–L10 route, which costs O(n⁴) in Python")
    p.add_argument("--routes", type=subset_of(bench.ROUTES), default=bench.ROUTES,
                   help=f"comma-separated routes (default {','.join(bench.ROUTES)})")
    p.add_argument("--no-scaling", action="store_true", help="skip the sweep over chains n = 2…64")
    p.add_argument("--no-sweep", action="store_true",
                   help="skip the single-call latency and the batch-size sweep (1 … 10 000)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")
    robot_file_options(p)


def run(args) -> int:
    console = Console() if sys.stdout.isatty() else Console(width=160)   # files get whole tables
    routes = args.routes
    if args.json and Path(args.json).is_dir():               # before minutes of measuring
        raise UsageError("--json", f"{args.json} is a folder, not a file")
    robots = [load_robot(args, r) for r in (args.robots or DEFAULT_ROBOTS)]
    out = {"batch": args.batch, "repeats": args.repeats, "robots": {}, "scaling": {}}
    native_skipped: dict = {}
    for robot in robots:
        entry = out["robots"][robot.name] = _robot(console, robot, args)
        native_skipped.update({r: why for r, why in entry["skipped"].items() if r in bench.NATIVE})
    for route, why in native_skipped.items():
        console.print(f"{route} skipped: {why}", highlight=False, soft_wrap=True)
    out["native_skipped"] = native_skipped
    if not args.no_scaling:
        out.update(_scaling(console, routes, min(args.batch, bench.SCALING_BATCH), args.repeats))
    if args.json:
        _write_json(Path(args.json), out)
        console.print(f"wrote {args.json}")
    return 0


def _robot(console, robot, args) -> dict:
    """One robot's tables, printed, and its JSON entry. An engine route that cannot take the
    robot is named below its table with the reason (native routes: once, after every robot)."""
    routes, skipped = args.routes, {}
    with console.status(f"measuring {robot.name} ({robot.dof} DoF)…"):
        res = bench.measure(robot, batch=args.batch, repeats=args.repeats, routes=routes,
                            literal_samples=args.literal_samples, skipped=skipped)
    entry = {"dof": robot.dof, "us_per_sample": {r: parts["MCG"] for r, parts in res.items()},
             "us_per_sample_by_part": res, "skipped": skipped}
    console.print(_table(robot, res))
    for route, why in skipped.items():
        if route not in bench.NATIVE:
            console.print(f"{route} skipped on {robot.name}: {why}", highlight=False, soft_wrap=True)
    if not args.no_sweep and "fast" in routes:
        try:
            with console.status(f"single calls and batch sweep on {robot.name}…"):
                entry["latency_us"] = bench.latency(robot)
                entry["sweep"] = bench.sweep(robot, repeats=args.repeats,
                                             native_times={r: res[r] for r in bench.NATIVE if r in res})
        except EngineError as e:               # both are measured against Pinocchio
            entry["sweep_skipped"] = str(e)
            console.print(f"single calls and batch sweep skipped on {robot.name}: {e}",
                          highlight=False, soft_wrap=True)
        else:
            console.print(_latency_table(robot, entry["latency_us"]))
            console.print(_sweep_table(robot, entry["sweep"]))
    return entry


def _scaling(console, routes, batch, repeats) -> dict:
    """The sweep over synthetic chains: its table, printed, and its JSON entries. A route that
    cannot run on the chains (rtb: they are built in memory, with no robot file for it to read)
    is not a row; it is named below the table with the reason, and in "scaling_skipped"."""
    skipped: dict = {}
    also: dict = {"Cmat": {}}
    with console.status("scaling sweep over synthetic chains…") as status:
        costs, exps = bench.scaling(batch=batch, repeats=repeats, routes=routes, skipped=skipped, also=also,
                                    progress=lambda n: status.update(
                                        f"scaling sweep over synthetic chains… n = {n} done"))
    cmat_costs, cmat_exps = also["Cmat"]
    if costs:
        console.print(_scaling_table(costs, exps, "M+C+G"))
    if cmat_costs:
        console.print(_scaling_table(cmat_costs, cmat_exps, "Christoffel C matrix"))
    for route, why in skipped.items():
        console.print(f"{route} skipped on the synthetic chains: {why}", highlight=False, soft_wrap=True)
    return {"scaling": exps, "scaling_skipped": skipped,
            "scaling_us_per_sample": {r: {str(n): c for n, c in by_n.items()} for r, by_n in costs.items()},
            "scaling_cmat": cmat_exps,
            "scaling_cmat_us_per_sample": {r: {str(n): c for n, c in by_n.items()}
                                           for r, by_n in cmat_costs.items()}}


def _scaling_table(costs, exps, what) -> Table:
    t = Table(title=f"{what} µs per sample on synthetic chains, and the fitted exponent")
    t.add_column("route")
    sizes = sorted({n for by_n in costs.values() for n in by_n})
    for n in sizes:
        t.add_column(f"n={n}", justify="right")
    t.add_column("exponent", justify="right")
    for r, by_n in costs.items():
        t.add_row(r, *[f"{by_n[n]:.3g}" if n in by_n else "" for n in sizes],
                  f"{exps[r]:.2f}" if r in exps else "—")
    return t


def _table(robot, res) -> Table:
    t = Table(title=f"{robot.name} ({robot.dof} DoF): µs per sample (median)")
    t.add_column("route")
    for p in bench.PARTS:
        t.add_column("M+C+G" if p == "MCG" else p, justify="right")
    t.add_column("M+C+G / pinocchio", justify="right")
    pin = res.get("pinocchio", {}).get("MCG")
    for r, parts in res.items():
        ratio = f"{parts['MCG'] / pin:.2f}" if pin else ""
        t.add_row(r, *[f"{parts[p]:.3g}" if p in parts else "—" for p in bench.PARTS], ratio)
    return t


def _latency_table(robot, lat) -> Table:
    t = Table(title=f"{robot.name}: one call with one state, µs (median)")
    for c in ("quantity", "lagdyn (robot method)", "pinocchio from Python", "ratio"):
        t.add_column(c, justify="right" if c != "quantity" else "left")
    for p, v in lat.items():
        t.add_row(p, f"{v['lagdyn']:.3g}", f"{v['pinocchio']:.3g}", f"{v['lagdyn'] / v['pinocchio']:.2f}")
    return t


def _sweep_table(robot, sw) -> Table:
    cost, even = sw["us_per_sample"], sw["break_even"]
    sizes = list(next(iter(cost.values())))
    t = Table(title=f"{robot.name}: fast, µs per sample by batch size; break-even batch per peer")
    t.add_column("quantity")
    for B in sizes:
        t.add_column(f"B={B}", justify="right")
    for peer in even:
        t.add_column(f"≤ {peer} from B", justify="right")
    for p, by in cost.items():
        t.add_row(p, *[f"{by[B]:.3g}" for B in sizes],
                  *[str(even[peer].get(p)) if even[peer].get(p) is not None else "never" for peer in even])
    return t


def _write_json(path: Path, data) -> None:
    try:
        write_atomic(path, json.dumps(data, indent=2), make_folder=True)
    except OSError as e:                       # a path the user gave: one line, exit 2
        raise UsageError("--json", f"cannot write {path} ({e.strerror or e})") from None
