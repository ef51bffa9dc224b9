"""`lagdyn conformance [--samples N] [--out reports/conformance.md]`: regenerate the conformance
table, every robot × engine × quantity with the worst relative error and the sample count, and
every engine against every other. Exit 0 when every compared quantity is within the bar and
every expected discrepancy is there with its cause; 1 otherwise (each listed in the table)."""
from __future__ import annotations

import shlex
from pathlib import Path

from lagdyn.commands import seed, whole_number
from lagdyn.files import write_atomic


EXAMPLES = """examples:
  lagdyn conformance                          reports/conformance.md (the default), 200 states a robot
  lagdyn conformance --samples 50 --out /tmp/conformance.md"""


COMPUTES = True         # uses lagdyn's kernels: the command line compiles them in the background


def add_arguments(p):
    p.add_argument("--samples", type=whole_number(3), default=200,
                   help="states per robot for the lagdyn API (default 200; the literal L1–L10 path "
                        "uses fewer on large robots)")
    p.add_argument("--seed", type=seed, default=0, help="seed of the sampled states (default 0)")
    p.add_argument("--out", type=Path, default=Path("reports/conformance.md"),
                   help="output file (default reports/conformance.md)")


def run(args) -> int:
    from rich.console import Console

    from reference import conformance as cf
    console = Console(stderr=True)
    with console.status("conformance") as status:
        rows = cf.conformance(samples=args.samples, seed=args.seed,
                              progress=lambda text: status.update(f"conformance: {text}"))
    command = "lagdyn conformance" + (f" --samples {args.samples}" if args.samples != 200 else "") \
        + (f" --seed {args.seed}" if args.seed else "")
    if args.out != Path("reports/conformance.md"):
        command += f" --out {shlex.quote(str(args.out))}"
    text = cf.markdown(rows, args.samples, args.seed, command)
    write_atomic(args.out, text, make_folder=True)
    bad = [f for r in rows for f in r.findings.values() if not f.ok]
    problems = [r for r in rows if r.problem]
    single = [r for r in rows if not r.pair]
    worst = max((f.error for r in single for f in r.findings.values()), default=0.0)
    worst_pair = max((f.error for r in rows if r.pair for f in r.findings.values()), default=0.0)
    console.print(f"wrote {args.out}: {len(single)} robot × engine and {len(rows) - len(single)} "
                  f"engine × engine rows, worst relative error {worst:.1e} (engine vs engine "
                  f"{worst_pair:.1e})" + (f", [red]{len(bad)} above {cf.RTOL:.0e}[/]" if bad else ""))
    for r in problems:
        console.print(f"[red]not as expected[/]: {r.robot} × {r.engine}: {r.problem}", markup=True,
                      highlight=False)
    return 1 if bad or problems else 0


