"""The discrepancy report: does a robot's dynamic model agree with Pinocchio and MuJoCo, where
not, and by how much. `build` computes it (run.py), `write` writes report.md, report.html and
report.json into one folder, atomically; `schema()` is the JSON Schema of report.json."""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from functools import lru_cache
from importlib import resources
from pathlib import Path

from lagdyn.files import write_atomic as write_one

from .run import DEFAULT_TOLERANCE, QUANTITIES, RobotReport, build

FORMATS = ("md", "html", "json")
__all__ = ["DEFAULT_TOLERANCE", "FORMATS", "QUANTITIES", "RobotReport", "build", "render", "schema",
           "validate", "write", "write_folder", "write_file"]


@lru_cache(maxsize=1)
def schema() -> dict:
    """The JSON Schema of report.json, shipped in this package."""
    return json.loads(resources.files(__package__).joinpath("schema.json").read_text("utf-8"))


def validate(data: dict) -> None:
    """Raise jsonschema.ValidationError unless `data` is a valid report.json (the most relevant
    error, as jsonschema.validate raises it)."""
    import jsonschema
    error = jsonschema.exceptions.best_match(_validator().iter_errors(data))
    if error is not None:
        raise error


@lru_cache(maxsize=1)
def _validator():
    """The validator of the schema's own draft. Unlike jsonschema.validate it does not check the
    schema against its meta-schema on every call (two thirds of the time): the shipped schema is
    checked once, by the tests."""
    import jsonschema
    return jsonschema.validators.validator_for(schema())(schema())


def to_json(data: dict) -> str:
    # allow_nan=False: a NaN or inf slipping through would make the file invalid JSON
    return json.dumps(data, indent=2, ensure_ascii=False, allow_nan=False) + "\n"


def render(report: RobotReport, formats=FORMATS) -> dict[str, bytes]:
    """file name -> content, all rendered in memory before anything is written."""
    out = {}
    if "json" in formats:
        validate(report.data)
        out["report.json"] = to_json(report.data).encode()
    if "md" in formats:
        from .render_md import render as md
        out["report.md"] = md(report.data).encode()
    if "html" in formats:
        from .plots import figures
        from .render_html import render as html
        out["report.html"] = html(report.data, figures(report)).encode()
    return out


def write(report: RobotReport, folder, formats=FORMATS) -> list[Path]:
    """Render and write the report's files into `folder`; returns their paths."""
    return write_folder(Path(folder), render(report, formats))


def write_folder(folder: Path, files: dict[str, bytes]) -> list[Path]:
    """Write every file into a temporary folder beside `folder`, then move each into place with
    os.replace (atomic on one file system): an interruption leaves each file either as it was
    or complete, never half-written."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        for name, content in files.items():
            with open(tmp / name, "wb") as f:
                f.write(content)
                f.flush()
                os.fsync(f.fileno())
        folder.mkdir(exist_ok=True)
        for name in files:
            os.replace(tmp / name, folder / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [folder / name for name in files]


def write_file(path: Path, content: bytes) -> Path:
    """One file, whole or not at all."""
    return write_one(path, content, make_folder=True)
