"""`lagdyn bench`: per-sample cost of M, C, G, τ, q̈ and the C matrix by every route (Python
and native peers), single-call latency, and a batch-size sweep with break-even batches."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

import lagdyn
from lagdyn.commands import subset_of, whole_number
from lagdyn.files import write_atomic
from reference import bench

DEFAULT_ROBOTS = ("panda", "ur5", "course_rp")


EXAMPLES = """examples:
  lagdyn bench                                panda, ur5 and course_rp (the default robots), every route
  lagdyn bench panda --routes fast,pinocchio,pinocchio_native --no-scaling
  lagdyn bench panda ur5 baxter --json bench.json"""


def add_arguments(p):
    p.add_argument("robots", nargs="*", metavar="ROBOT",
                   help=f"robot files or names (default: {' '.join(DEFAULT_ROBOTS)})")
    p.add_argument("--batch", type=whole_number(1), default=10000,
                   help="samples per measurement (default 10000)")
    p.add_argument("--repeats", type=whole_number(1), default=5,
                   help="interleaved repeats; the median is kept")
    p.add_argument("--literal-samples", type=whole_number(1), default=20,
                   help="samples for the literal L1–L10 route, which costs O(n⁴) in Python")
    p.add_argument("--routes", type=subset_of(bench.ROUTES), default=bench.ROUTES,
                   help=f"comma-separated routes (default {','.join(bench.ROUTES)})")
    p.add_argument("--no-scaling", action="store_true", help="skip the sweep over chains n = 2…64")
    p.add_argument("--no-sweep", action="store_true",
                   help="skip the single-call latency and the batch-size sweep (1 … 10 000)")
    p.add_argument("--json", metavar="FILE", help="write the results as JSON")


def run(args) -> int:
    console = Console() if sys.stdout.isatty() else Console(width=160)   # files get whole tables
    routes = args.routes
    robots = [lagdyn.load(r) for r in (args.robots or DEFAULT_ROBOTS)]
    out = {"batch": args.batch, "repeats": args.repeats, "robots": {}, "scaling": {}}
    skipped: dict = {}
    for robot in robots:
        with console.status(f"measuring {robot.name} ({robot.dof} DoF)…"):
            res = bench.measure(robot, batch=args.batch, repeats=args.repeats, routes=routes,
                                literal_samples=args.literal_samples, skipped=skipped)
        entry = out["robots"][robot.name] = {
            "dof": robot.dof,
            "us_per_sample": {r: parts["MCG"] for r, parts in res.items()},
            "us_per_sample_by_part": res,
        }
        console.print(_table(robot, res))
        if not args.no_sweep and "fast" in routes:
            with console.status(f"single calls and batch sweep on {robot.name}…"):
                entry["latency_us"] = bench.latency(robot)
                entry["sweep"] = bench.sweep(robot, repeats=args.repeats,
                                             native_times={r: res[r] for r in bench.NATIVE if r in res})
            console.print(_latency_table(robot, entry["latency_us"]))
            console.print(_sweep_table(robot, entry["sweep"]))
    for route, why in skipped.items():
        console.print(f"{route} skipped: {why}")
    out["native_skipped"] = skipped
    if not args.no_scaling:
        with console.status("scaling sweep over synthetic chains…") as status:
            costs, exps = bench.scaling(routes=routes, progress=lambda n: status.update(
                f"scaling sweep over synthetic chains… n = {n} done"))
        out["scaling"] = exps
        out["scaling_us_per_sample"] = {r: {str(n): c for n, c in by_n.items()} for r, by_n in costs.items()}
        t = Table(title="M+C+G µs per sample on synthetic chains, and the fitted exponent")
        t.add_column("route")
        sizes = sorted({n for by_n in costs.values() for n in by_n})
        for n in sizes:
            t.add_column(f"n={n}", justify="right")
        t.add_column("exponent", justify="right")
        for r, by_n in costs.items():
            t.add_row(r, *[f"{by_n[n]:.3g}" if n in by_n else "" for n in sizes],
                      f"{exps.get(r, float('nan')):.2f}")
        console.print(t)
    if args.json:
        _write_json(Path(args.json), out)
        console.print(f"wrote {args.json}")
    return 0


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
    write_atomic(path, json.dumps(data, indent=2), make_folder=True)
