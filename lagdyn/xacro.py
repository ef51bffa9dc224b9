"""xacro files (`.urdf.xacro`, `.xacro`): expanded to URDF with PyPI `xacro`, then read as URDF.

`$(arg name)` takes the values given as `args` (`--xacro-arg name:=value` on the command line);
`$(find pkg)` resolves to, in order, a folder given in `packages` (`--package pkg=PATH`), then
a package of example-robot-data (`<robots>/<pkg>`, and `example-robot-data` itself). xacro's
own lookup (ament_index, a ROS installation) is not used: lagdyn runs without ROS.

The engines read a URDF file, so the expansion is written to a cache file,
`<tmp>/lagdyn-xacro/<stem>-<hash>.urdf` (the hash covers the xacro text, the arguments and the
packages; written atomically), and `robot.source` is that URDF. The URDF starts with xacro's
comment naming the file it was generated from.

A xacro file is a program (it evaluates Python expressions in `${...}`): expand only files you
would run.
"""
from __future__ import annotations

import contextlib
import hashlib
import tempfile
from pathlib import Path

from .errors import RobotFileError
from .files import write_atomic

SUFFIXES = (".xacro",)           # .urdf.xacro ends in .xacro too
MAX_BYTES = 16 * 2 ** 20


def is_xacro(path) -> bool:
    return str(path).lower().endswith(SUFFIXES)


def parse_assignments(items, sep: str, what: str) -> dict[str, str]:
    """['a:=1', 'b:=2'] -> {'a': '1', 'b': '2'}; a malformed item is a one-line error."""
    out = {}
    for item in items or ():
        name, found, value = str(item).partition(sep)
        if not found or not name.strip():
            raise RobotFileError(what, "", f"expected NAME{sep}VALUE, got '{item}'")
        out[name.strip()] = value
    return out


def find_package(name: str, packages: dict[str, str]) -> str:
    """The folder `$(find name)` stands for."""
    if name in packages:
        return str(Path(packages[name]).resolve())
    from .catalog import robots_dir
    root = robots_dir()
    if root is not None:
        if name == "example-robot-data":
            return str(root.parent)
        if (root / name).is_dir():
            return str(root / name)
    raise RobotFileError("$(find " + name + ")", "", f"unknown package '{name}' (give its folder with "
                         f"--package {name}=PATH; example-robot-data's packages are found by name)")


@contextlib.contextmanager
def _find_from(packages):
    """xacro's $(find) resolved by `find_package` while expanding."""
    from xacro import substitution_args as sa
    previous = sa._eval_find
    sa._eval_find = lambda pkg: find_package(pkg, packages)
    try:
        yield
    finally:
        sa._eval_find = previous


def expand(path, args: dict | None = None, packages: dict | None = None) -> str:
    """The URDF text of a xacro file."""
    import xacro
    path = Path(path)
    args, packages = dict(args or {}), dict(packages or {})
    try:
        if path.stat().st_size > MAX_BYTES:
            raise RobotFileError(str(path), "", f"file larger than {MAX_BYTES // 2 ** 20} MiB")
    except OSError as e:
        raise RobotFileError(str(path), "", f"cannot read file ({e.strerror})") from None
    try:
        with _find_from(packages):
            doc = xacro.process_file(str(path), mappings=args, verbosity=0)
    except RobotFileError:
        raise
    except RecursionError:
        raise RobotFileError(str(path), "", "xacro: macros nested too deeply") from None
    except Exception as e:          # xacro raises XacroException, NameError, XML errors, ...
        message = " ".join(str(e).split()) or type(e).__name__
        raise RobotFileError(str(path), "", f"xacro: {message}") from None
    return doc.toprettyxml(indent="  ")


def expand_to_file(path, args: dict | None = None, packages: dict | None = None) -> Path:
    """Expand into the cache (see the module docstring) and return the URDF's path."""
    path = Path(path)
    text = expand(path, args, packages)
    key = hashlib.sha256(repr((str(path.resolve()), sorted((args or {}).items()),
                               sorted((packages or {}).items()), text)).encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "lagdyn-xacro"
    folder.mkdir(parents=True, exist_ok=True)
    stem = path.name[: -len(".xacro")].removesuffix(".urdf")
    out = folder / f"{stem}-{key}.urdf"
    if not out.exists() or out.read_text(encoding="utf-8") != text:
        write_atomic(out, text)
    return out


def load_xacro(path, args: dict | None = None, packages: dict | None = None):
    """A robot from a xacro file: its URDF expansion read by lagdyn.urdf (robot.source: the URDF)."""
    from .urdf import load_urdf
    return load_urdf(expand_to_file(path, args, packages))
