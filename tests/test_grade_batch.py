"""`lagdyn grade-batch`: a folder of submissions graded in parallel into a gradebook; finished
grades survive a kill, and a rerun resumes where it stopped."""
from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest

import lagdyn
from lagdyn.grade.assignment import from_dict
from lagdyn.grade.batch import grade_batch
from lagdyn.grade.results import RESULTS_SCHEMA
from sandboxes import sandboxes_of

SUB = Path(__file__).parent / "submissions"


@pytest.fixture
def arm3():
    return lagdyn.load(SUB / "arm3.yaml")


def _folder(tmp_path, copies, slow=0.0):
    d = tmp_path / "submissions"
    d.mkdir()
    correct = (SUB / "correct.py").read_text()
    if slow:
        correct = correct.replace('    """L6: m_ij = sum_{k=max(i,j)} Tr(U_kj J_k U_ki^T)."""',
                                  f'    """L6."""\n    import time\n    time.sleep({slow})')
    for k in range(copies):
        (d / f"student{k:02d}.py").write_text(correct + f"\n# student {k}\n")
    return d


def _gradebook(out):
    with open(out / "gradebook.csv", newline="") as f:
        return {row["submission"]: row for row in csv.DictReader(f)}


def test_batch_grades_resumes_and_regrades(arm3, tmp_path):
    d = _folder(tmp_path, 3)
    shutil.copy(SUB / "wrong_gravity_sign.py", d / "=wrong.py")        # a hostile file name
    shutil.copy(SUB / "correct_colab.ipynb", d / "notebook.ipynb")
    shutil.copytree(SUB / "own_robot", d / "folder")
    (d / "notes.txt").write_text("not a submission")
    a = from_dict({"samples": 3}, "test")
    out = tmp_path / "out"
    s = grade_batch(d, arm3, a, out, jobs=2)
    assert (s["graded"], s["skipped"], s["failed"]) == (6, 0, 0)
    book = _gradebook(out)
    assert set(book) == {"student00.py", "student01.py", "student02.py", "'=wrong.py",
                         "notebook.ipynb", "folder"}
    assert float(book["student00.py"]["score"]) == 100 and book["student00.py"]["diagnoses"] == ""
    assert float(book["'=wrong.py"]["score"]) == 45
    assert book["'=wrong.py"]["diagnoses"] == "gravity_sign"
    assert float(book["notebook.ipynb"]["inertia_matrix"]) == 25
    for row in book.values():
        data = json.loads(Path(row["results"]).read_text())
        jsonschema.validate(data, RESULTS_SCHEMA)
        assert (Path(row["results"]).parent / "feedback.md").exists()
    assert len({r["worker"] for r in s["rows"].values()}) == 2     # both workers graded
    # a rerun grades nothing; a changed submission is graded again
    s = grade_batch(d, arm3, a, out, jobs=2)
    assert (s["graded"], s["skipped"]) == (0, 6)
    (d / "student01.py").write_text((SUB / "wrong_gravity_magnitude.py").read_text())
    s = grade_batch(d, arm3, a, out, jobs=2)
    assert (s["graded"], s["skipped"]) == (1, 5)
    assert _gradebook(out)["student01.py"]["diagnoses"] == "gravity_magnitude"
    # a changed assignment changes every grading key
    s = grade_batch(d, arm3, from_dict({"samples": 2}, "test"), out, jobs=2)
    assert s["graded"] == 6


def test_a_killed_batch_loses_no_finished_grade(tmp_path):
    d = _folder(tmp_path, 6, slow=0.1)
    out = tmp_path / "out"
    assignment = tmp_path / "a.yaml"
    assignment.write_text("samples: 4\nparts: [inertia_matrix, gravity_vector]\n")
    cmd = [sys.executable, "-m", "lagdyn", "grade-batch", str(d), "--robot", str(SUB / "arm3.yaml"),
           "--assignment", str(assignment), "--out", str(out), "--jobs", "2", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    while not list(out.glob("results/*/results.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    workers = _children(proc.pid)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(p.parent.name for p in out.glob("results/*/results.json"))
    assert 1 <= len(done) < 6, (done, proc.stderr.read().decode(errors="replace")[-2000:])
    for p in out.glob("results/*/results.json"):          # every file there is whole
        jsonschema.validate(json.loads(p.read_text()), RESULTS_SCHEMA)
    time.sleep(0.5)
    assert workers and not sandboxes_of(workers), "a sandbox outlived the killed batch"
    before = len(list(out.glob("results/*/results.json")))
    r = subprocess.run(cmd[:-1], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"{6 - before} graded, {before} already graded, 0 failed" in r.stdout
    book = _gradebook(out)
    assert len(book) == 6 and all(float(row["score"]) == 45 for row in book.values())


def _children(pid) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def test_stale_scratch_folders_are_swept(monkeypatch):
    """A killed grader's scratch folder goes at the next start; a live grader's stays."""
    import tempfile
    import lagdyn.grade.sandbox as sandbox
    dead = subprocess.Popen(["true"])
    dead.wait()
    tmp = Path(tempfile.gettempdir())
    stale = Path(tempfile.mkdtemp(prefix=f"lagdyn-grade-{dead.pid}-", dir=tmp))
    fresh = Path(tempfile.mkdtemp(prefix=f"lagdyn-grade-{dead.pid}-", dir=tmp))
    live = Path(tempfile.mkdtemp(prefix=f"lagdyn-grade-{os.getpid()}-", dir=tmp))
    old = time.time() - 2 * sandbox.STALE_SECONDS
    for p in (stale, live):
        os.utime(p, (old, old))
    monkeypatch.setattr(sandbox, "_swept", [])
    sandbox._sweep_stale_boxes()
    assert not stale.exists() and fresh.exists() and live.exists()
    fresh.rmdir()
    live.rmdir()


# -- outputs never meet inputs, whatever the names ----------------------------------------------
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from lagdyn.grade.batch import OUTPUTS, check_layout, list_submissions, output_names  # noqa: E402

_LIKE_OUTPUTS = st.sampled_from(["grades", "gradebook.csv", "summary.md", "summary.html", "results", "Results",
                                 "GRADEBOOK.CSV", "a b.py", "a_b.py", "a~b.py", "x..y.py", "..",
                                 "ñandú.py", "con", "a" * 250 + ".py"])
_ANY_NAME = st.one_of(
    _LIKE_OUTPUTS,
    st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="/\0"), min_size=1, max_size=40),
    st.binary(min_size=1, max_size=30).filter(lambda b: b"/" not in b and b"\0" not in b).map(os.fsdecode))


def _component_ok(name: str) -> bool:
    raw = os.fsencode(name)
    return name not in ("", ".", "..") and b"/" not in raw and b"\0" not in raw and len(raw) <= 255


@given(st.lists(_ANY_NAME, max_size=12, unique=True))
def test_output_names_are_safe_and_injective(names):
    out = output_names(names)
    assert set(out) == set(names)
    folders = list(out.values())
    assert len({f.casefold() for f in folders}) == len(folders)      # also on case-blind disks
    for name, f in out.items():
        assert _component_ok(f) and f.isascii(), (name, f)


@given(names=st.lists(_ANY_NAME.filter(lambda n: _component_ok(n) and not n.startswith((".", "_"))),
                      min_size=1, max_size=8, unique=True),
       where=st.sampled_from(["beside", "inside_input", "input_inside_output"]))
@settings(suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
def test_no_submission_name_or_placement_makes_outputs_meet_inputs(tmp_path_factory, names, where):
    base = tmp_path_factory.mktemp("layout")
    folder = base / "out" / "subs" if where == "input_inside_output" else base / "subs"
    folder.mkdir(parents=True)
    out = folder / "grades" if where == "inside_input" else base / "out"
    for k, n in enumerate(names):
        p = folder / n
        try:
            (p.mkdir() if k % 2 else p.write_text("x = 1\n"))
        except OSError:                                              # a name the disk refuses
            continue
    if where == "inside_input" and (folder / "grades").exists() and \
            not (out.is_dir() and not any(out.iterdir())):
        with pytest.raises(lagdyn.RobotFileError):   # a submission named like --out is not taken for it
            check_layout(folder, out)
        return
    check_layout(folder, out)
    out.mkdir(parents=True, exist_ok=True)
    subs = list_submissions(folder, out)
    assert out.resolve() not in {s.resolve() for s in subs}
    folders = output_names([s.name for s in subs])
    written = [out / o for o in OUTPUTS] + [out / "results" / folders[s.name] for s in subs]
    for s in subs:
        for w in written:
            assert s.resolve() != w.resolve() and s.resolve() not in w.resolve().parents
            assert w.resolve() not in s.resolve().parents


def test_layouts_that_would_mix_inputs_and_outputs_are_one_line(tmp_path):
    d = tmp_path / "subs"
    (d / "alice").mkdir(parents=True)
    for folder, out in ((d, d), (tmp_path / "o" / "results" / "x", tmp_path / "o"),
                        (d, d / "alice" / "grades")):
        folder.mkdir(parents=True, exist_ok=True)
        with pytest.raises(lagdyn.RobotFileError) as e:
            check_layout(folder, out)
        assert "\n" not in str(e.value) and "--out" in str(e.value)
    (tmp_path / "o2" / "gradebook.csv").mkdir(parents=True)          # a folder where a file goes
    with pytest.raises(lagdyn.RobotFileError):
        check_layout(d, tmp_path / "o2")


def test_submissions_named_like_outputs_are_graded(arm3, tmp_path):
    """A folder named gradebook.csv graded first (issue 13), and its relatives."""
    d = tmp_path / "submissions"
    d.mkdir()
    correct = (SUB / "correct.py").read_text()
    names = ["gradebook.csv", "summary.md", "summary.html", "results", "a b.py", "a_b.py", "A.py",
             "a.py", "ñandú.py", "x..y.py", os.fsdecode(b"\xff\xfe.py")]
    for n in names:
        if n.endswith(".py"):
            (d / n).write_text(correct)
        else:
            (d / n).mkdir()
            (d / n / "entrega.py").write_text(correct)
    a = from_dict({"samples": 2, "parts": ["gravity_vector"]}, "test")
    out = d / "grades"                                # the output folder inside the input folder
    s = grade_batch(d, arm3, a, out, jobs=2)
    assert (s["graded"], s["failed"]) == (len(names), 0), s["rows"]
    book = _gradebook(out)
    assert len(book) == len(names) and all(float(r["score"]) == 20 for r in book.values())
    assert len({r["results"] for r in book.values()}) == len(names)
    assert "\\xff\\xfe.py" in book and "ñandú.py" in book
    assert all((out / f).is_file() for f in ("gradebook.csv", "summary.md", "summary.html"))
    s = grade_batch(d, arm3, a, out, jobs=2)           # the outputs are not taken for submissions
    assert (s["graded"], s["skipped"]) == (0, len(names))


# -- the class summary ---------------------------------------------------------------------------
def test_the_class_summary_says_what_the_class_got_wrong(arm3, tmp_path):
    import base64
    import re
    from lagdyn.grade.summary import write_summary
    d = tmp_path / "submissions"
    d.mkdir()
    picks = {"ana.py": "correct.py", "ben.py": "correct.py", "carla.py": "wrong_gravity_sign.py",
             "dani.py": "wrong_gravity_sign.py", "eva.py": "wrong_coriolis_factor.py",
             "fer.py": "wrong_exception.py", "gil.py": "wrong_nan.py"}
    for name, src in picks.items():
        shutil.copy(SUB / src, d / name)
    (d / "hugo.py").write_bytes(b"\0\0 not python")                 # cannot be read
    a = from_dict({"samples": 2}, "test")
    out = tmp_path / "out"
    s = grade_batch(d, arm3, a, out, jobs=2)
    assert s["graded"] == 8
    summary = (out / "summary.md").read_text()
    assert "8 submissions, robot arm3" in summary
    row = next(l for l in summary.splitlines() if l.startswith("| gravity\\_sign |"))
    assert row.split("|")[3].strip() == "2" and "G has the wrong sign" in row
    assert re.search(r"\| coriolis\\_factor \| L8 \| 1 \|", summary)
    failed = summary.split("## Submissions that failed to run")[1]
    for name in ("fer.py", "gil.py", "hugo.py"):
        assert name in failed
    for name in ("ana.py", "carla.py", "eva.py"):
        assert name not in failed
    assert "| gravity\\_vector | " in summary                      # the per-part table
    html = (out / "summary.html").read_text()
    pngs = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(pngs) == 2 and all(base64.b64decode(p).startswith(b"\x89PNG") for p in pngs)
    assert "<script" not in html
    # the same class in Spanish
    rows = s["rows"]
    data = {n: json.loads(Path(r["results"]).read_text()) for n, r in rows.items()}
    es = from_dict({"samples": 2, "language": "es"}, "test")
    write_summary(tmp_path / "es", rows, data, es, "arm3") if (tmp_path / "es").mkdir() is None else None
    text = (tmp_path / "es" / "summary.md").read_text()
    assert "Qué ha fallado en la clase" in text and "G tiene el signo cambiado" in text
    assert "Entregas que no llegaron a ejecutarse bien" in text
