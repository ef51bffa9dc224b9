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
    assert 1 <= len(done) < 6, done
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
