"""`lagdyn robots`: every name `lagdyn.load` and the commands accept, with its file.

On a terminal the table fits the screen; written to a pipe or a file (a CI log), every path is
printed whole: the table is as wide as its content."""
from __future__ import annotations

import sys

from rich.console import Console
from rich.table import Table

import lagdyn
from lagdyn.catalog import ARMS, standard_arms


EXAMPLES = """examples:
  lagdyn robots                               every name lagdyn.load and the commands accept
  lagdyn robots | grep ur                     with full paths when not printed to a terminal"""


def add_arguments(p):
    pass


def rows():
    """(name, what it is, file) for every name `load` accepts, in the order listed."""
    for name, path in lagdyn.bundled().items():
        yield name, "bundled robot file", str(path)
    for name, path in standard_arms(include_others=True).items():
        what = ("example-robot-data arm" if name in ARMS else
                "example-robot-data, not in the conformance suite")
        yield name, what, str(path) if path.exists() else "(not installed)"


def run(args) -> int:
    terminal = sys.stdout.isatty()
    t = Table(title="robots lagdyn knows by name (names match case-insensitively)")
    t.add_column("name", no_wrap=True)
    t.add_column("kind", no_wrap=not terminal)
    t.add_column("file", no_wrap=not terminal, overflow="fold")
    for row in rows():
        t.add_row(*row)
    if terminal:
        Console().print(t)
    else:
        console = Console(width=100_000, force_terminal=False)
        with console.capture() as cap:
            console.print(t)
        sys.stdout.write("\n".join(line.rstrip() for line in cap.get().splitlines()) + "\n")
    return 0
