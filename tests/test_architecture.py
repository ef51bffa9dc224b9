"""The layers: imports go downward only, and lagdyn never imports the harness or an engine.

Every import statement counts, those inside functions included: a cycle dodged by importing
inside a function is still a cycle of meaning (docs/architecture.md).
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("lagdyn", "reference")
ENGINE_MODULES = ("pinocchio", "mujoco", "pydrake", "roboticstoolbox", "spatialmath")


def module_files() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def imported(name: str, f: Path, modules: dict[str, Path]) -> set[str]:
    """The modules that file f (module `name`) imports anywhere, resolved to dotted names."""
    is_pkg = f.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"), str(f))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for a in node.names:          # `from pkg import submodule` imports the submodule
                sub = f"{target}.{a.name}"
                found.add(sub if sub in modules else target)
    return found


def graph() -> dict[str, set[str]]:
    modules = module_files()
    return {m: imported(m, f, modules) for m, f in modules.items()}


def internal_cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), and self-imports."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in g:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in g[v]:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_is_found():
    g = graph()
    assert "lagdyn.model" in g and "reference.engines" in g
    assert "lagdyn.model" in g["lagdyn.fast"] or any(m.startswith("lagdyn") for m in g["lagdyn.fast"])


def test_no_import_cycles():
    cycles = internal_cycles(graph())
    assert not cycles, "import cycles (function-level imports included): " + "; ".join(
        " <-> ".join(c) for c in cycles)


@pytest.mark.parametrize("forbidden", ("reference",) + ENGINE_MODULES)
def test_lagdyn_imports_no_engine_and_not_the_harness(forbidden):
    g = graph()
    bad = sorted(m for m, deps in g.items() if m.startswith("lagdyn")
                 for d in deps if d == forbidden or d.startswith(forbidden + "."))
    assert not bad, f"lagdyn modules importing {forbidden}: {bad}"


def test_the_cycle_finder_finds_a_cycle():
    assert internal_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert internal_cycles({"a": {"b"}, "b": set()}) == []


def test_every_command_help_ends_with_examples():
    """Each command's --help ends with two or more examples (`lagdyn NAME ...` lines)."""
    from reference.cli import ENGINE_COMMANDS
    from lagdyn.cli import COMMANDS, build_parser
    parser = build_parser({**COMMANDS, **ENGINE_COMMANDS})
    sub = next(a for a in parser._actions if a.dest == "command")
    for name, p in sub.choices.items():
        text = p.format_help()
        tail = text[text.rindex("examples:"):] if "examples:" in text else ""
        assert sum(line.startswith(f"  lagdyn {name}") for line in tail.splitlines()) >= 2, name
