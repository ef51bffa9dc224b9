"""The grader's words: one catalogue per language holding the same keys and placeholders, one
registry of diagnosis codes that the grader, the catalogues and the docs agree with, and
feedback entirely in the students' language."""
from __future__ import annotations

import json
import re
import string
import subprocess
import sys
from pathlib import Path

import pytest

import lagdyn
from lagdyn.grade import codes, messages
from lagdyn.grade.assignment import from_dict
from lagdyn.grade.grader import grade
from lagdyn.grade.results import feedback_markdown, gradescope
from lagdyn.grade.variants import variants

ROOT = Path(__file__).parent.parent
SUB = Path(__file__).parent / "submissions"


def _fields(s: str) -> set[str]:
    return {f for _, f, _, _ in string.Formatter().parse(s) if f is not None}


def test_catalogues_hold_the_same_keys_and_placeholders():
    en = messages.catalogue("en")
    for lang in messages.LANGUAGES:
        cat = messages.catalogue(lang)
        assert set(cat) == set(en), (lang, set(cat) ^ set(en))
        for key, s in cat.items():
            assert _fields(s) == _fields(en[key]), (lang, key)
            s.format(**{f: "x" for f in _fields(s)})             # a valid format string


def test_every_key_the_code_asks_for_is_in_the_catalogues():
    used = set()
    for f in [*(ROOT / "lagdyn" / "grade").rglob("*.py"), *(ROOT / "lagdyn" / "commands").glob("grade*.py")]:
        used |= set(re.findall(r"""\btext\(\s*["']([a-z_]+\.[a-z_.]+)["']""", f.read_text(encoding="utf-8")))
    assert len(used) > 40
    for lang in messages.LANGUAGES:
        assert used <= set(messages.catalogue(lang)), (lang, used - set(messages.catalogue(lang)))


def test_every_code_has_its_words_and_the_registries_agree():
    for lang in messages.LANGUAGES:
        cat = messages.catalogue(lang)
        for c in codes.CODES.values():
            assert c.title_key in cat and c.advice_key in cat, (lang, c.name)
            assert c.kind in codes.KINDS
    assert codes.MODEL_CODES == {c for c, v in codes.CODES.items() if v.kind == "model"}
    assert set(codes.STRUCTURAL) == {c for c, v in codes.CODES.items() if v.kind == "structural"}
    from lagdyn.grade import diagnosis, grader
    assert grader.STRUCTURAL is codes.STRUCTURAL and diagnosis.STRUCTURAL is codes.STRUCTURAL
    # every mistake the variants can report is a model code, for DH, modified DH and URDF robots
    for robot in (lagdyn.load(SUB / "arm3.yaml"), lagdyn.load("puma560_mdh")):
        for v in variants(robot):
            assert set(v.codes) <= codes.MODEL_CODES, v.codes


def test_the_docs_table_lists_exactly_the_registry():
    text = (ROOT / "docs" / "grading.md").read_text(encoding="utf-8")
    table = text.split("| code | course step | what it means |")[1].split("\n\n")[0]
    documented = set(re.findall(r"`([a-z_]+)`", "\n".join(
        line.split("|")[1] for line in table.splitlines() if line.startswith("| `"))))
    assert documented == set(codes.CODES)


@pytest.mark.parametrize("robot_name", ["arm3", "puma560_mdh"])
def test_every_mistaken_model_is_named_in_each_language(robot_name):
    robot = lagdyn.load(SUB / "arm3.yaml") if robot_name == "arm3" else lagdyn.load(robot_name)
    for v in variants(robot):
        # the English catalogue says exactly what the variant says of itself ...
        assert messages.variant_label(v, robot, "en") == v.label
        # ... and the Spanish one says it in Spanish
        assert messages.variant_label(v, robot, "es") != v.label, v.label


def _english_sentences() -> list[str]:
    """The English texts long enough to be recognised, split at their placeholders."""
    es = set(messages.catalogue("es").values())
    out = []
    for s in messages.catalogue("en").values():
        for piece in re.split(r"\{[^{}]*\}", s):
            piece = piece.strip(" .:;()")
            if len(piece) >= 16 and " " in piece and not any(piece in t for t in es):
                out.append(piece)
    return out


def test_spanish_feedback_speaks_spanish_everywhere():
    robot = lagdyn.load(SUB / "arm3.yaml")
    a = from_dict({"samples": 4, "language": "es"}, "test")
    r = grade(SUB / "wrong_gravity_sign.py", robot, a, isolation="auto")
    data, md = gradescope(r), feedback_markdown(r)
    assert data["extra_data"]["language"] == "es"
    names = [t["name"] for t in data["tests"]]
    assert names[0].startswith("matriz de inercia") and "vector de gravedad" in names[2]
    assert "el par τ" in names[3] and names[5].startswith("paso de Euler")
    assert "Coriolis y centrífugos" in names[1]
    gravity = next(d for d in r.diagnoses if d.part == "gravity_vector")
    assert gravity.code == "gravity_sign" and gravity.message.startswith("G tiene el signo cambiado")
    everything = json.dumps(data, ensure_ascii=False) + md
    leaked = [s for s in _english_sentences() if s in everything]
    assert not leaked, leaked
    # English stays the default
    r = grade(SUB / "wrong_gravity_sign.py", robot, from_dict({"samples": 4}, "test"))
    assert gradescope(r)["tests"][2]["name"].startswith("gravity_vector: G(q), the gravity vector")


def test_spanish_names_the_dh_convention_and_the_contract_mistakes():
    robot = lagdyn.load(SUB / "arm3.yaml")
    a = from_dict({"samples": 3, "language": "es", "parts": ["inertia_matrix", "gravity_vector"]}, "t")
    d = grade(SUB / "wrong_dh_convention.py", robot, a).diagnoses[0]
    assert d.code == "dh_convention" and "convenio de Denavit–Hartenberg estándar" in d.message
    d = [x for x in grade(SUB / "wrong_shape.py", robot, a).diagnoses if x.code == "wrong_shape"][0]
    assert "se esperaba un vector de 3 valores" in d.message


def test_lang_option_overrides_the_assignment(tmp_path):
    assignment = tmp_path / "a.yaml"
    assignment.write_text("samples: 3\nlanguage: en\nparts: [gravity_vector]\n")
    cmd = [sys.executable, "-m", "lagdyn", "grade", str(SUB / "wrong_gravity_sign.py"),
           "--robot", str(SUB / "arm3.yaml"), "--assignment", str(assignment),
           "--results", str(tmp_path / "r.json"), "--lang", "es"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "vector de gravedad" in r.stdout and "G tiene el signo cambiado" in r.stdout
    assert "Nota: 0 / 20" in (tmp_path / "r.md").read_text()


def test_a_language_the_assignment_cannot_have_is_one_line():
    with pytest.raises(lagdyn.RobotFileError) as e:
        from_dict({"language": "fr"}, "a.yaml")
    assert e.value.where == "language" and "en, es" in str(e.value)


def test_the_sandbox_and_the_readers_speak_the_assignment_language(tmp_path):
    """What the sandbox (a call that took too long, a malformed frame), the submission reader
    and the reader of a student's robot file say reaches the student: in the feedback's
    language too."""
    from lagdyn.grade import channel
    from lagdyn.grade.failures import SandboxFailure
    with messages.speaking("es"), pytest.raises(SandboxFailure) as e:
        channel.read({"type": "result", "i": "x", "ok": True, "t": 0.0}, ("result",))
    assert e.value.code == "protocol" and "mensaje 'result' mal formado" in e.value.message
    arm3 = lagdyn.load(SUB / "arm3.yaml")
    es = {"samples": 1, "language": "es", "parts": ["coriolis"],
          "limits": {"call_seconds": 1.5, "load_seconds": 20, "total_seconds": 60}}
    d = grade(SUB / "wrong_timeout.py", arm3, from_dict(es, "t")).diagnoses[0]
    assert d.code == "timeout" and "sin respuesta en 1.5 s en coriolis_vector (muestra 1)" in d.message
    latin = tmp_path / "latin1.py"
    latin.write_bytes("x = 'é'\n".encode("latin-1"))
    d = grade(latin, arm3, from_dict(es, "t")).diagnoses[0]
    assert d.code == "unreadable" and d.message == "latin1.py: no es texto UTF-8"
    folder = tmp_path / "own"
    folder.mkdir()
    for f in (SUB / "own_robot").iterdir():
        (folder / f.name).write_bytes(f.read_bytes())
    (folder / "robot.yaml").write_text("joints: [\n")
    d = grade(folder, None, from_dict({**es, "student_robot": "robot.yaml"}, "t")).diagnoses[0]
    assert d.code == "unreadable" and "own/robot.yaml" in d.message and "no es YAML válido" in d.message
    leaked = [s for s in _english_sentences() if s in d.message]
    assert not leaked, leaked
