"""The grader's words, one catalogue per language (en.yaml, es.yaml beside this file).

    text("code.gravity_sign.title")                 # in the language being graded in
    text("feedback.samples_within", "es", passed=3, total=4, score="75", weight="100")

`grade()` speaks the assignment's `language` (decorated with `speaking_assignment`); the
results writers pass the report's language explicitly. A key missing from a catalogue is a
programming error (KeyError), caught by tests/test_grade_messages.py, which checks that every
catalogue holds the same keys with the same placeholders.
"""
from __future__ import annotations

import contextlib
import contextvars
import functools
from pathlib import Path

import yaml

LANGUAGES = ("en", "es")
DEFAULT = "en"
_FOLDER = Path(__file__).parent
_current: contextvars.ContextVar[str] = contextvars.ContextVar("lagdyn_grade_language", default=DEFAULT)


@functools.cache
def catalogue(language: str) -> dict[str, str]:
    """The flat catalogue {"code.gravity_sign.title": "...", ...} of one language."""
    if language not in LANGUAGES:
        raise ValueError(f"no catalogue for language {language!r} (expected one of {', '.join(LANGUAGES)})")
    data = yaml.safe_load((_FOLDER / f"{language}.yaml").read_text(encoding="utf-8"))
    flat: dict[str, str] = {}

    def walk(prefix, node):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        else:
            flat[prefix] = "" if node is None else str(node)

    walk("", data)
    return flat


def current() -> str:
    return _current.get()


def text(key: str, language: str | None = None, **fields) -> str:
    """The message `key` in `language` (default: the current one), its {fields} filled in."""
    return catalogue(language or _current.get())[key].format(**fields)


@contextlib.contextmanager
def speaking(language: str | None):
    """Within the block, text() without a language speaks `language`."""
    token = _current.set(language or DEFAULT)
    try:
        yield
    finally:
        _current.reset(token)


def speaking_assignment(grade_function):
    """Decorates grade(submission, robot, assignment, ...): it speaks the assignment's language."""
    @functools.wraps(grade_function)
    def wrapper(submission, robot, assignment=None, *args, **kwargs):
        with speaking(getattr(assignment, "language", None)):
            return grade_function(submission, robot, assignment, *args, **kwargs)
    return wrapper


def part_name(key: str, name: str, language: str | None = None) -> str:
    """A part's display name: the assignment's, or the catalogue's when it kept the default."""
    return text(f"part.{key}.name", language) if name == key else name


def number(x, digits: int = 4) -> str:
    """A score or a count as the text shows it (4 significant digits, no trailing zeros)."""
    return f"{x:.{digits}g}"


_C_LABELS = {(1.0, 0.5): "cross_once", (1.0, 2.0): "cross_four", (1.0, 0.0): "no_cross",
             (0.0, 1.0): "no_centrifugal", (0.0, 0.0): "no_coriolis"}
_BASE_LABELS = {"course_q", "table_in_radians", "com_frame_prev", "com_frame_next", "no_steiner",
                "double_steiner", "q_in_degrees", "order_reversed", "input_order_reversed"}


def variant_label(v, robot, language: str | None = None) -> str:
    """What a mistaken model of lagdyn.grade.variants is, in words ("the model with ..."); the
    variant's own English label for one this catalogue does not know."""
    import re
    say = functools.partial(text, language=language)
    name = v.base.name
    if name == "reference":
        g = float(sum(x * x for x in robot.g)) ** 0.5
        pieces = []
        if (v.cent, v.cross) != (1.0, 1.0):
            key = _C_LABELS.get((v.cent, v.cross))
            if key is None:
                return v.label
            pieces.append(say(f"variant.{key}"))
        if v.grav != 1.0:
            if v.grav == -1.0:
                pieces.append(say("variant.gravity_flipped"))
            elif v.grav == 0.0:
                pieces.append(say("variant.no_gravity"))
            elif v.grav > 0:
                pieces.append(say("variant.gravity_value", value=f"{v.grav * g:g}", robot=f"{g:g}"))
            else:
                pieces.append(say("variant.gravity_flipped_value", value=f"{-v.grav * g:g}"))
        if v.step != "course":
            pieces.append(say({"semi_implicit": "variant.semi_implicit",
                               "no_half_term": "variant.no_half_step"}[v.step]))
        if len(pieces) == 2 and v.step == "course":
            return say("variant.both", coriolis=pieces[0], gravity=pieces[1])
        return pieces[0] if len(pieces) == 1 else v.label
    if name == "other_convention":
        other = "modified" if robot.kind == "dh" else "standard"
        return say("variant.other_convention", convention=say(f"dh.{other}"))
    if name in _BASE_LABELS:
        return say(f"variant.{name}")
    m = re.fullmatch(r"(input_)?order_joints (\d+) and (\d+) swapped", name)
    if m:
        return say(f"variant.{m[1] or ''}order_swapped", a=m[2], b=m[3])
    return v.label
