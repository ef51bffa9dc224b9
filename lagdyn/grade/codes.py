"""The grader's diagnosis codes: one registry.

Each code declares its kind, the course step it concerns, and the catalogue keys of its
messages (lagdyn/grade/messages/<language>.yaml: `code.<name>.title`, `code.<name>.advice`).
MODEL_CODES and STRUCTURAL are derived from the table, so they cannot disagree with it.

Kinds:
- "model": the numbers are wrong, and a mistake in the model explains them (a variant of
  lagdyn.grade.variants reproduces them), or none does (`mismatch`), or M is not symmetric.
- "structural": what the code did on a sample: it raised, took too long, ran out of memory,
  ended, returned something that is not the right numbers. Reported in the table's order.
- "contract": the submission as a whole cannot be graded (it cannot be read).
"""
from __future__ import annotations

from dataclasses import dataclass

from . import messages

MODEL, STRUCTURAL_KIND, CONTRACT = "model", "structural", "contract"
KINDS = (MODEL, STRUCTURAL_KIND, CONTRACT)


@dataclass(frozen=True)
class Code:
    name: str
    kind: str             # one of KINDS
    step: str             # the course step (L1–L10, §6), "contract", or "" when it may be any

    @property
    def title_key(self) -> str:
        return f"code.{self.name}.title"

    @property
    def advice_key(self) -> str:
        return f"code.{self.name}.advice"


_TABLE = (
    # the model: found by comparing the numbers with deliberately mistaken variants
    Code("gravity_sign", MODEL, "L9"),
    Code("gravity_magnitude", MODEL, "L9"),
    Code("missing_gravity", MODEL, "L9–L10"),
    Code("coriolis_factor", MODEL, "L8"),
    Code("missing_coriolis", MODEL, "L7–L8"),
    Code("missing_centrifugal", MODEL, "L7–L8"),
    Code("dh_convention", MODEL, "L1–L2"),
    Code("com_frame", MODEL, "L5, L9"),
    Code("parallel_axis", MODEL, "L5"),
    Code("degrees", MODEL, "L2"),
    Code("joint_order", MODEL, "L1, L3"),
    Code("integration_step", MODEL, "§6"),
    Code("not_symmetric", MODEL, "L6"),
    Code("mismatch", MODEL, ""),
    # what the code did, per sample, in the order the grader reports them
    Code("missing_function", STRUCTURAL_KIND, "contract"),
    Code("blocked_import", STRUCTURAL_KIND, "contract"),
    Code("exception", STRUCTURAL_KIND, "contract"),
    Code("timeout", STRUCTURAL_KIND, "contract"),
    Code("memory", STRUCTURAL_KIND, "contract"),
    Code("crash", STRUCTURAL_KIND, "contract"),
    Code("protocol", STRUCTURAL_KIND, "contract"),
    Code("wrong_type", STRUCTURAL_KIND, "contract"),
    Code("wrong_shape", STRUCTURAL_KIND, "contract"),
    Code("nan", STRUCTURAL_KIND, "contract"),
    # the submission as a whole
    Code("unreadable", CONTRACT, "contract"),
)

CODES: dict[str, Code] = {c.name: c for c in _TABLE}
# codes that come from comparing numbers (the others describe what the code did)
MODEL_CODES = frozenset(c.name for c in _TABLE if c.kind == MODEL)
# the structural problems of a part, in the order they are reported
STRUCTURAL = tuple(c.name for c in _TABLE if c.kind == STRUCTURAL_KIND)
# codes meaning the submission did not run as it should (the class summary lists them)
FAILED_TO_RUN = frozenset(c.name for c in _TABLE if c.kind in (STRUCTURAL_KIND, CONTRACT))


def step(code: str) -> str:
    c = CODES.get(code)
    return c.step if c else ""


def kind(code: str) -> str:
    c = CODES.get(code)
    return c.kind if c else ""


def title(code: str, language: str | None = None) -> str:
    c = CODES.get(code)
    return messages.text(c.title_key, language) if c else code


def advice(code: str, language: str | None = None, **fields) -> str:
    c = CODES.get(code)
    return messages.text(c.advice_key, language, **fields) if c else ""
