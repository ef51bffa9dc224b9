"""Two descriptions of one robot, and exactly where they differ (`lagdyn compare A B`).

    from reference.compare import compare
    c = compare("puma560", "puma560_mdh")          # Robots, paths or names
    c.data["verdict"]["text"], c.same_dynamics
    write(c, "reports/compare")                    # compare.md, compare.html, compare.json

The numeric regressor the verdict relies on is lagdyn.regressor (pure lagdyn math).
"""
from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .run import DEFAULT_TOLERANCE, DIFFERENT, SAME_DYNAMICS, SAME_ROBOT, Comparison, compare

FORMATS = ("md", "html", "json")
__all__ = ["DEFAULT_TOLERANCE", "DIFFERENT", "FORMATS", "SAME_DYNAMICS", "SAME_ROBOT", "Comparison",
           "compare", "render", "schema", "validate", "write"]


@lru_cache(maxsize=1)
def schema() -> dict:
    """The JSON Schema of compare.json, shipped in this package."""
    return json.loads(resources.files(__package__).joinpath("schema.json").read_text("utf-8"))


def validate(data: dict) -> None:
    """Raise jsonschema.ValidationError unless `data` is a valid compare.json."""
    import jsonschema
    jsonschema.validate(data, schema())


def render(c: Comparison, formats=FORMATS) -> dict[str, bytes]:
    """file name -> content, all rendered in memory before anything is written."""
    from . import pages as r
    out = {}
    if "json" in formats:
        validate(c.data)
        out["compare.json"] = (json.dumps(c.data, indent=2, ensure_ascii=False, allow_nan=False) + "\n").encode()
    if "md" in formats:
        out["compare.md"] = r.markdown(c.data).encode()
    if "html" in formats:
        from .plots import chains
        out["compare.html"] = r.html(c.data, chains(c)).encode()
    return out


def write(c: Comparison, folder, formats=FORMATS) -> list[Path]:
    """Render, then write the files into `folder` as `lagdyn report` does
    (reference.report.write_folder: each file as it was or complete, never half-written)."""
    from reference.report import write_folder
    return write_folder(Path(folder), render(c, formats))

