"""`lagdyn.load`: a robot from a path (.yaml/.yml robot file or .urdf) or a bundled name."""
from __future__ import annotations

from pathlib import Path

from .errors import RobotFileError
from .model import Robot

# An installed wheel carries the robot files inside the package; a source tree has them at the top.
_HERE = Path(__file__).resolve().parent
ROBOTS_DIR = _HERE / "robots" if (_HERE / "robots").is_dir() else _HERE.parent / "robots"


def bundled() -> dict[str, Path]:
    """Robot files shipped with lagdyn, by name (file stem)."""
    return {p.stem: p for p in sorted(ROBOTS_DIR.glob("*.yaml"))}


def load(path) -> Robot:
    """A robot from a .yaml/.yml robot file, a .urdf, or a name from `lagdyn robots`."""
    p = Path(path)
    if not p.exists():
        from .catalog import standard_arms
        named = {**bundled(), **standard_arms(include_others=True)}
        if str(path) not in named:
            raise RobotFileError(str(path), "", "no such file, nor a robot of that name "
                                 "(`lagdyn robots` lists the names)")
        p = named[str(path)]
    suffix = p.suffix.lower()
    if suffix in (".yaml", ".yml"):
        from .robotfile import load_robot_file
        return load_robot_file(p)
    if suffix == ".urdf":
        from .urdf import load_urdf
        return load_urdf(p)
    if suffix in (".xml", ".mjcf"):
        from .mjcf import load_mjcf
        return load_mjcf(p)
    raise RobotFileError(str(p), "", f"unknown kind of file '{suffix}' "
                         "(expected .yaml, .yml, .urdf, .xml or .mjcf)")
