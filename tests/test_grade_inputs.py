"""`lagdyn grade`'s inputs: the assignment file (one-line errors), reading submissions (links are
never followed, unreadable files are graded zero with a reason), Colab/IPython syntax in
notebooks, output shapes, and the command line."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import lagdyn
from lagdyn.errors import RobotFileError
from lagdyn.grade import default_assignment, grade, load_assignment
from lagdyn.grade.assignment import from_dict
from lagdyn.grade.batch import _csv_cell
from lagdyn.grade.child import neutralise, to_array
from lagdyn.grade.grader import conform
from lagdyn.grade.results import RESULTS_SCHEMA
from lagdyn.grade.submission import SubmissionError, read_submission

SUB = Path(__file__).parent / "submissions"


# -- the assignment file ------------------------------------------------------------------------
def test_default_assignment():
    a = default_assignment()
    assert [p.key for p in a.parts] == ["inertia_matrix", "coriolis", "gravity_vector",
                                         "inverse_dynamics", "forward_dynamics", "euler_step"]
    assert a.total == 100 and a.seed is None and not a.record_seed
    assert a.blocked_imports == ["lagdyn", "reference", "pinocchio", "mujoco", "pydrake", "roboticstoolbox"]
    assert {p.samples for p in a.parts} == {20}


def test_every_engine_of_the_registry_is_blocked_by_default():
    """A student may not import an engine (it would compute the answer): the grader's default
    blocked imports hold every engine's modules from reference.IMPORTS."""
    import reference
    from lagdyn.grade.assignment import DEFAULT_BLOCKED
    engines = {m for mods in reference.IMPORTS.values() for m in mods}
    assert engines and engines <= set(DEFAULT_BLOCKED)
    assert {"lagdyn", "reference"} <= set(default_assignment().blocked_imports)


def test_assignment_file_settings():
    a = load_assignment(SUB / "assignment_es.yaml")
    assert a.robot == str(SUB / "arm3.yaml")                # relative to the assignment file
    p = {p.key: p for p in a.parts}
    assert p["gravity_vector"].rtol == 1e-6 and p["gravity_vector"].atol == 1e-9   # 1e-6 read as a number
    assert p["coriolis"].functions == ["vector_de_coriolis", "matriz_de_coriolis"]
    assert p["euler_step"].dt == 0.002 and p["inertia_matrix"].samples == 12
    assert a.limits.call_seconds == 5


@pytest.mark.parametrize("data, where, words", [
    ({"colour": 1}, "colour", "unknown field"),
    ({"parts": {"mass_matrix": {}}}, "parts.mass_matrix", "unknown part"),
    ({"parts": {"inertia_matrix": {"weight": -1}}}, "parts.inertia_matrix.weight", "non-negative"),
    ({"parts": {"gravity_vector": {"matrix_function": "x"}}}, "parts.gravity_vector.matrix_function",
     "only the part 'coriolis'"),
    ({"parts": {"inertia_matrix": {"function": "M(q)"}}}, "parts.inertia_matrix.function",
     "Python function name"),
    ({"parts": {"inertia_matrix": {"function": "f"}, "gravity_vector": {"function": "f"}}},
     "parts", "used by two parts"),
    ({"tolerance": {"rtol": "tight"}}, "tolerance.rtol", "expected a number"),
    ({"samples": 0}, "samples", "whole number"),
    ({"seed": "abc"}, "seed", "whole number"),
    ({"limits": {"memory_mb": 10}}, "limits.memory_mb", "from 128"),
    ({"visibility": "public"}, "visibility", "expected one of"),
    ({"blocked_imports": "lagdyn"}, "blocked_imports", "list of module names"),
    ({"parts": {"inertia_matrix": {"weight": 0}}}, "parts", "add up to 0"),
    ({"student_robot": "../robot.yaml"}, "student_robot", "plain file name"),
])
def test_assignment_errors_are_one_line(data, where, words):
    with pytest.raises(RobotFileError) as e:
        from_dict(data, "a.yaml")
    assert e.value.file == "a.yaml" and e.value.where == where and words in e.value.message
    assert "\n" not in str(e.value)


def test_assignment_yaml_error(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("parts: [inertia_matrix\n")
    with pytest.raises(RobotFileError) as e:
        load_assignment(f)
    assert "not valid YAML" in str(e.value) and "line" in e.value.where


# -- reading submissions -------------------------------------------------------------------------
def test_links_in_a_folder_are_not_followed(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("the hidden seed")
    d = tmp_path / "student"
    d.mkdir()
    (d / "main.py").write_text("def inertia_matrix(q):\n    return q\n")
    os.symlink(secret, d / "data.txt")
    os.symlink(tmp_path, d / "everything")
    s = read_submission(d)
    assert set(s.files) == {"main.py"} and sorted(s.skipped) == ["data.txt", "everything"]
    os.symlink(d / "main.py", tmp_path / "link.py")
    with pytest.raises(SubmissionError, match="symbolic link"):
        read_submission(tmp_path / "link.py")


def test_folder_entry(tmp_path):
    d = tmp_path / "student"
    d.mkdir()
    (d / "utils.py").write_text("def helper(): pass\n")
    (d / "model.py").write_text("from utils import helper\ndef gravity_vector(q):\n    return q\n")
    assert read_submission(d, functions=["gravity_vector"]).entry == "model.py"
    (d / "other.py").write_text("def gravity_vector(q):\n    return q\n")
    with pytest.raises(SubmissionError, match="several candidate files"):
        read_submission(d, functions=["gravity_vector"])
    assert read_submission(d, entry_names=["other.py"], functions=["gravity_vector"]).entry == "other.py"


@pytest.mark.parametrize("name, data, words", [
    ("broken.ipynb", b"{not json", "not a readable notebook"),
    ("latin1.py", "x = 'é'\n".encode("latin-1"), "not UTF-8"),
    ("notes.txt", b"hello", "expected a .py file"),
])
def test_unreadable_submission_gets_zero_with_a_reason(tmp_path, name, data, words):
    f = tmp_path / name
    f.write_bytes(data)
    r = grade(f, lagdyn.load(SUB / "arm3.yaml"), from_dict({"samples": 2}, "t"))
    assert r.score == 0 and {d.code for d in r.diagnoses} == {"unreadable"}
    assert words in r.diagnoses[0].message


def test_missing_function_points_at_the_load_error(tmp_path):
    f = tmp_path / "s.py"
    f.write_text("import numpy as np\nx = undefined_name\ndef gravity_vector(q):\n    return q\n")
    r = grade(f, lagdyn.load(SUB / "arm3.yaml"), from_dict({"samples": 2}, "t"))
    d = {p.key: p.diagnoses[0] for p in r.parts}
    assert d["inertia_matrix"].code == "missing_function"
    assert "NameError" in d["inertia_matrix"].message and "line 2" in d["inertia_matrix"].message


# -- Colab and IPython syntax ----------------------------------------------------------------------
@pytest.mark.parametrize("cell, source, files", [
    ("!pip install sympy\nimport numpy as np", "pass\nimport numpy as np", {}),
    ("%matplotlib inline\nx = 1", "pass\nx = 1", {}),
    ("%%capture\n!pip install roboticstoolbox-python\ny = 2", "pass\ny = 2", {}),
    ("%%bash\nls -la", "", {}),
    ("%%writefile params.py\nm = 1.5\n", "", {"params.py": "m = 1.5\n"}),
    ("%%writefile ../../etc/evil.py\nx = 1", "", {}),
    ("files = !ls\nprint(files)", "files = []\nprint(files)", {}),
    ("np.linalg.solve?\nz = 3", "pass\nz = 3", {}),
    ("%time t = 1 + 1", "t = 1 + 1", {}),
    ("if True:\n    !nvidia-smi\n    a = 1", "if True:\n    pass\n    a = 1", {}),
    ('s = """\n!not a magic\n"""', 's = """\n!not a magic\n"""', {}),   # valid Python stays as is
])
def test_notebook_syntax_is_neutralised(cell, source, files):
    out, written, _ = neutralise(cell)
    assert out == source and written == files
    compile(out, "cell", "exec")


# -- reading outputs -------------------------------------------------------------------------------
def test_outputs_are_read_as_float_arrays():
    import sympy as sp
    assert to_array(sp.Matrix([[1, 2], [3, sp.Rational(1, 2)]])).tolist() == [[1, 2], [3, 0.5]]
    assert to_array((np.float32(1), 2, 3.5)).dtype == np.float64
    assert to_array([np.zeros(2), np.zeros((2, 1))]).shape == (2, 2)
    assert to_array(sp.sqrt(2)) == pytest.approx(2**0.5)
    for bad in ([True, False], [1, [2, 3]], [sp.Symbol("x")], "1.0", {"a": 1}, [1 + 2j]):
        with pytest.raises(TypeError):
            to_array(bad)


@pytest.mark.parametrize("shape, target, ok", [
    ((3, 1), (3,), True), ((1, 3), (3,), True), ((3,), (3,), True), ((4,), (3,), False),
    ((9,), (3, 3), False), ((3, 3, 1), (3, 3), True), ((3, 2), (2, 3), False),
])
def test_output_shapes(shape, target, ok):
    y = conform(np.zeros(shape), target)
    assert (y is not None) == ok and (y is None or y.shape == target)


@pytest.mark.parametrize("shape, ok", [((2, 3), True), ((6,), True), ((2, 3, 1), True),
                                       ((3, 2), False), ((7,), False)])
def test_euler_step_shapes(shape, ok):
    y = conform(np.arange(float(np.prod(shape))).reshape(shape), (2, 3), flat=True)
    assert (y is not None) == ok
    if ok:                                 # row 0 is q(t+Δt), row 1 is q̇(t+Δt)
        assert y.tolist() == [[0, 1, 2], [3, 4, 5]]


def test_gradebook_cells_are_not_formulas():
    assert _csv_cell("=HYPERLINK(1)") == "'=HYPERLINK(1)" and _csv_cell("-3.5") == "-3.5"
    assert _csv_cell("@x") == "'@x" and _csv_cell("ok") == "ok"


# -- the command line ------------------------------------------------------------------------------
def _lagdyn(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lagdyn", *args], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_cli_grade_writes_results(tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text("samples: 3\nparts: [inertia_matrix, gravity_vector]\n")
    r = _lagdyn("grade", str(SUB / "wrong_gravity_sign.py"), "--robot", str(SUB / "arm3.yaml"),
                "--assignment", str(a), "--results", str(tmp_path / "out" / "results.json"))
    assert r.returncode == 0, r.stderr
    assert "gravity_sign" in r.stdout and "total 25 / 45" in r.stdout
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    assert (tmp_path / "out" / "results.md").exists()
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]   # no temp files


@pytest.mark.parametrize("args, words", [
    (["grade", "missing.py", "--robot", "course_rp"], "missing.py: no such file or folder"),
    (["grade", str(SUB / "correct.py")], "no robot"),
    (["grade", str(SUB / "correct.py"), "--robot", "nosuchrobot"], "nosuchrobot: no such file"),
    (["grade-batch", str(SUB / "correct.py"), "--robot", "course_rp", "--out", "x"],
     "expected a folder of submissions"),
])
def test_cli_errors_are_one_line(args, words, tmp_path):
    r = _lagdyn(*args, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_cli_bad_assignment_is_one_line(tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text("parts: {inertia_matrix: {weight: heavy}}\n")
    r = _lagdyn("grade", str(SUB / "correct.py"), "--robot", "course_rp", "--assignment", str(a))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "parts.inertia_matrix.weight: expected a number" in r.stderr


# -- robot files that come from students ---------------------------------------------------------
OWN = SUB / "own_robot"


def _own_robot_folder(parent: Path, name: str, robot_text: str | None = None) -> Path:
    d = parent / name
    d.mkdir(parents=True)
    for f in OWN.iterdir():
        (d / f.name).write_bytes(f.read_bytes())
    if robot_text is not None:
        (d / "robot.yaml").write_text(robot_text)
    return d


def _alias_bomb(levels=9) -> str:
    """A robot file of about 1 kB whose gravity expands to 9**9 entries when printed."""
    lines = ['notes: [&a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"],']
    prev = "a"
    for k in "bcdefghijk"[:levels - 1]:
        lines.append(f"  &{k} [" + ",".join([f"*{prev}"] * 9) + "],")
        prev = k
    lines[-1] = lines[-1].rstrip(",") + "]"
    robot = (OWN / "robot.yaml").read_text().replace("gravity: [0, -9.81, 0]", f"gravity: *{prev}")
    return "\n".join(lines) + "\n" + robot


BAD_ROBOTS = {
    "huge_int": (OWN / "robot.yaml").read_text().replace("m1: 2.0", "m1: " + "9" * 400),
    "huge_int_4301": (OWN / "robot.yaml").read_text().replace("m1: 2.0", "m1: " + "7" * 4301),
    "not_yaml": "joints: [\n",
    "deep": "joints: " + "[" * 5000 + "]" * 5000 + "\n",
}


def test_a_bad_student_robot_costs_only_its_row(tmp_path):
    from lagdyn.grade.batch import grade_batch
    subs = tmp_path / "subs"
    _own_robot_folder(subs, "good")
    for name, text in BAD_ROBOTS.items():
        _own_robot_folder(subs, name, text)
    a = load_assignment(SUB / "assignment_own_robot.yaml")
    out = tmp_path / "out"
    summary = grade_batch(subs, None, a, out, jobs=2)
    rows = summary["rows"]
    assert rows["good"]["percent"] == 100.0
    for name in BAD_ROBOTS:
        data = json.loads((out / "results" / name / "results.json").read_text())
        jsonschema.validate(data, RESULTS_SCHEMA)
        assert data["score"] == 0 and rows[name]["diagnoses"] == "unreadable", name
        message = data["extra_data"]["diagnoses"][0]["message"]
        assert "robot.yaml" in message and "\n" not in message and len(message) < 400, message


def test_a_student_robot_alias_bomb_stays_out_of_the_grader(tmp_path):
    """The grader's own process stays small: the file is read in a limited child."""
    d = _own_robot_folder(tmp_path, "bomb", _alias_bomb())
    assert len((d / "robot.yaml").read_bytes()) < 1500
    code = (
        "import json, resource, sys\n"
        "resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30))\n"
        "from lagdyn.grade import grade, load_assignment\n"
        f"r = grade({str(d)!r}, None, load_assignment({str(SUB / 'assignment_own_robot.yaml')!r}))\n"
        "hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0].split()[1]\n"
        "print(json.dumps({'codes': sorted({x.code for x in r.diagnoses}), 'message': r.messages,\n"
        "                  'rss_mb': int(hwm) / 1024}))\n")     # ru_maxrss would count the parent
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["codes"] == ["unreadable"] and "robot.yaml" in out["message"][0]
    assert out["rss_mb"] < 600, out


def test_a_notebook_with_many_failing_cells_is_graded(tmp_path):
    """More load errors and notes than the channel carries: the first ones are reported."""
    import nbformat
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(f"%%bash\necho {k}") for k in range(60)]
    nb.cells += [nbformat.v4.new_code_cell(f"raise ValueError({k})") for k in range(30)]
    nb.cells.append(nbformat.v4.new_code_cell((SUB / "correct.py").read_text()))
    f = tmp_path / "many.ipynb"
    f.write_text(nbformat.writes(nb))
    r = grade(f, lagdyn.load(SUB / "arm3.yaml"), from_dict({"samples": 2}, "t"))
    assert r.score == r.max_score, [d.message for d in r.diagnoses]
    assert len(r.load_errors) == 20 and len(r.notes) == 50
