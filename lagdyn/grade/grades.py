"""What a grade is: per part the score, the diagnoses and the worst sample; per submission
the parts and what happened while its code ran. Plain data, written out by `results.py`."""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Diagnosis:
    part: str
    code: str
    message: str
    step: str = ""


@dataclass
class PartResult:
    key: str
    name: str
    weight: float
    score: float
    passed: int
    total: int
    function: str | None
    diagnoses: list[Diagnosis] = field(default_factory=list)
    worst: dict | None = None
    seconds: float = 0.0


@dataclass
class Report:
    title: str
    submission: str
    entry: str
    kind: str
    sha256: str
    robot: str
    grading_key: str
    parts: list[PartResult]
    load_errors: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    printed: str = ""
    isolation: dict = field(default_factory=dict)
    execution_time: float = 0.0
    seed: int | None = None
    messages: list[str] = field(default_factory=list)
    visibility: str = "visible"
    show_expected: bool = True
    language: str = "en"              # of the feedback's words (lagdyn/grade/messages)

    @property
    def score(self) -> float:
        return sum(p.score for p in self.parts)

    @property
    def max_score(self) -> float:
        return sum(p.weight for p in self.parts)

    @property
    def diagnoses(self) -> list[Diagnosis]:
        return [d for p in self.parts for d in p.diagnoses]
