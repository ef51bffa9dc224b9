"""`lagdyn.load`: a robot from a path (.yaml/.yml robot file, .urdf, .xml/.mjcf MJCF — an .xml
holding a <robot> is read as URDF —, .xacro) or a name that `lagdyn robots` lists."""
from __future__ import annotations

import difflib
from pathlib import Path

from .errors import RobotFileError
from .model import Robot

# An installed wheel carries the robot files inside the package; a source tree has them at the top.
_HERE = Path(__file__).resolve().parent
ROBOTS_DIR = _HERE / "robots" if (_HERE / "robots").is_dir() else _HERE.parent / "robots"
KINDS = ".yaml, .yml, .urdf, .xml, .mjcf, .urdf.xacro or .xacro"


def bundled() -> dict[str, Path]:
    """Robot files shipped with lagdyn, by name (file stem)."""
    return {p.stem: p for p in sorted(ROBOTS_DIR.glob("*.yaml"))}


def names() -> dict[str, Path]:
    """Every name `load` accepts -> its file: the bundled robot files, the example-robot-data
    arms, and the other example-robot-data robots (`lagdyn robots` marks those)."""
    from .catalog import standard_arms
    return {**bundled(), **standard_arms(include_others=True)}


def resolve_name(name: str) -> Path:
    """The file of a robot name: exact, else case-insensitive when that picks one name; an
    unknown name is a one-line error suggesting the closest names."""
    known = names()
    if name in known:
        return known[name]
    folded = [k for k in known if k.casefold() == name.casefold()]
    if len(folded) == 1:
        return known[folded[0]]
    if len(folded) > 1:
        raise RobotFileError(name, "", f"ambiguous name: {', '.join(sorted(folded))} differ only in case")
    key = name.casefold().replace("-", "_")
    lowered = {k.casefold().replace("-", "_"): k for k in known}
    close = difflib.get_close_matches(key, list(lowered), n=3, cutoff=0.6)
    hint = f"did you mean {' or '.join(repr(lowered[c]) for c in close)}? " if close else ""
    raise RobotFileError(name, "", f"no such file, nor a robot of that name ({hint}"
                         "`lagdyn robots` lists the names)")


def load(path, xacro_args: dict | None = None, packages: dict | None = None) -> Robot:
    """A robot from a robot file (.yaml/.yml), a URDF, an MJCF (.xml/.mjcf), a xacro file
    (expanded with `xacro_args` {name: value} and `$(find pkg)` from `packages` {pkg: folder}
    or example-robot-data), or a name from `lagdyn robots`."""
    p = Path(path)
    if not p.exists():
        p = resolve_name(str(path))
    from .xacro import is_xacro
    if is_xacro(p):
        from .xacro import load_xacro
        return load_xacro(p, xacro_args, packages)
    if xacro_args:
        raise RobotFileError(str(p), "", "xacro arguments given, but this is not a .xacro file")
    suffix = p.suffix.lower()
    if suffix in (".yaml", ".yml"):
        from .robotfile import load_robot_file
        return load_robot_file(p)
    if suffix == ".urdf":
        from .urdf import load_urdf
        return load_urdf(p)
    if suffix in (".xml", ".mjcf"):
        from .mjcf import load_mjcf
        try:
            return load_mjcf(p)
        except RobotFileError as e:
            if suffix == ".xml" and e.where == "<robot>":       # a URDF saved as .xml
                from .urdf import load_urdf
                return load_urdf(p)
            raise
    raise RobotFileError(str(p), "", f"unknown kind of file '{suffix}' (expected {KINDS})")
