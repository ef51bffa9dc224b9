"""`lagdyn grade-bundle`: the Gradescope autograder zip, unpacked into a root laid out like
/autograder (LAGDYN_AUTOGRADER_ROOT) and run as Gradescope runs it.

setup.sh is run for real except for its installation step: LAGDYN_AUTOGRADER_PYTHON points it
at this test's interpreter (the project's virtual environment, with this tree on PYTHONPATH),
which already has lagdyn and its dependencies; the bundled wheel itself is checked by
installing it with pip into a scratch folder and importing it from there."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import jsonschema
import pytest

import lagdyn
from lagdyn.grade.bundle import package_files, tree_hash
from lagdyn.grade.results import RESULTS_SCHEMA
from lagdyn.grade.sandbox import PRIVATE_DIRS

SUB = Path(__file__).parent / "submissions"
REPO = Path(__file__).parent.parent
MARKER = "SECRET-MARKER-7f3a"
# thorough: a cold kernel cache (setup.sh compiles everything, ~20 s); ci: the checkout's cache,
# so that "no student's run compiles" holds but does not show the warm-up fills an empty cache
COLD = os.environ.get("LAGDYN_HYPOTHESIS") == "thorough"


def _public_base() -> Path:
    """A folder outside the ones the sandbox empties anyway (/tmp, /home, ...) and outside the
    checkout (hidden as lagdyn's source), so that hiding the bundle is what is tested."""
    for cand in (os.environ.get("LAGDYN_TEST_PUBLIC_DIR"), "/var/cache", "/var/lib", "/opt"):
        if cand and os.path.isdir(cand) and os.access(cand, os.W_OK):
            return Path(cand)
    pytest.skip("no writable folder outside the sandbox's private folders")


@pytest.fixture(scope="module")
def autograder():
    """The unpacked bundle after setup.sh: (root, environment)."""
    base = Path(tempfile.mkdtemp(prefix="lagdyn-autograder-test-", dir=_public_base()))
    assert not any(str(base).startswith(d + "/") for d in PRIVATE_DIRS)
    try:
        assignment = base / "assignment.yaml"
        assignment.write_text(f"# {MARKER}\ntitle: Entrega 3\nsamples: 4\nlanguage: es\n"
                              "parts: [inertia_matrix, gravity_vector, inverse_dynamics]\n")
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
               "LAGDYN_AUTOGRADER_ROOT": str(base / "autograder"),
               "LAGDYN_AUTOGRADER_PYTHON": sys.executable}
        if COLD:                                  # setup.sh must compile every kernel itself
            env["NUMBA_CACHE_DIR"] = str(base / "numba-cache")
        zip_path = base / "autograder.zip"
        r = subprocess.run([sys.executable, "-m", "lagdyn", "grade-bundle", "--robot",
                            str(SUB / "arm3.yaml"), "--assignment", str(assignment), "--out",
                            str(zip_path)], capture_output=True, text=True, timeout=120, env=env)
        assert r.returncode == 0, r.stderr
        root = base / "autograder"
        with zipfile.ZipFile(zip_path) as z:            # what Gradescope does with the upload
            z.extractall(root / "source")
        shutil.copy(root / "source" / "run_autograder", root / "run_autograder")
        for p in (root / "source" / "setup.sh", root / "run_autograder"):
            p.chmod(0o755)
        assignment.unlink()                              # only the bundle's copy is left
        r = subprocess.run(["bash", str(root / "source" / "setup.sh")], cwd=root / "source",
                           capture_output=True, text=True, timeout=300, env=env)
        assert r.returncode == 0, r.stderr
        assert "warm-up graded" in r.stdout
        yield root, env
    finally:
        shutil.rmtree(base, ignore_errors=True)


def test_the_bundle_holds_what_gradescope_needs(autograder):
    root, _ = autograder
    names = sorted(p.name for p in (root / "source").iterdir())
    meta = json.loads((root / "source" / "bundle.json").read_text())
    assert {"setup.sh", "run_autograder", "robot.yaml", "assignment.yaml", "bundle.json",
            meta["wheel"]} <= set(names)
    assert meta["lagdyn_version"] == lagdyn.__version__
    # the wheel is this very lagdyn: its files, and pip installs it
    assert meta["package_sha256"] == tree_hash(package_files())
    target = root.parent / "wheel-install"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
                        "--target", str(target), str(root / "source" / meta["wheel"])],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, "-c", "import lagdyn, lagdyn.grade.bundle as b; "
                        "print(lagdyn.__file__, lagdyn.__version__, len(lagdyn.bundled()) if "
                        "hasattr(lagdyn, 'bundled') else 0)"],
                       capture_output=True, text=True, timeout=60,
                       env={**os.environ, "PYTHONPATH": str(target)}, cwd=target)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(str(target / "lagdyn")) and lagdyn.__version__ in r.stdout
    assert (target / "lagdyn" / "robots" / "course_rp.yaml").is_file()
    assert (target / "lagdyn" / "grade" / "messages" / "es.yaml").is_file()


def _grade(root, env, source: str) -> dict:
    sub = root / "submission"
    shutil.rmtree(sub, ignore_errors=True)
    sub.mkdir()
    (sub / "entrega.py").write_text(source)
    r = subprocess.run([str(root / "run_autograder")], cwd=root, capture_output=True, text=True,
                       timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    data = json.loads((root / "results" / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    return data


def _kernel_cache(env) -> dict:
    where = Path(env["NUMBA_CACHE_DIR"]) if COLD else Path(lagdyn.__file__).parent
    return {str(p): p.stat().st_mtime_ns for p in where.rglob("*") if p.suffix in (".nbi", ".nbc")}


def test_run_autograder_grades_correct_and_wrong_submissions(autograder):
    root, env = autograder
    cache = _kernel_cache(env)
    assert cache, "no compiled kernel in the cache after setup.sh"
    data = _grade(root, env, (SUB / "correct.py").read_text())
    assert data["score"] == 60 and data["execution_time"] > 0
    assert [t["max_score"] for t in data["tests"]] == [25, 20, 15]
    for t in data["tests"]:                          # Gradescope's test entries
        assert {"name", "score", "max_score", "output", "visibility", "status"} <= set(t)
        assert t["score"] == t["max_score"] and t["visibility"] == "visible"
    assert data["tests"][0]["name"].startswith("matriz de inercia")
    assert data["extra_data"]["isolation"]["level"] in ("root", "userns", "plain")
    data = _grade(root, env, (SUB / "wrong_gravity_sign.py").read_text())
    assert data["score"] == 25
    assert [t["score"] for t in data["tests"]] == [25, 0, 0]
    assert {d["code"] for d in data["extra_data"]["diagnoses"]} == {"gravity_sign"}
    assert "G tiene el signo cambiado" in data["tests"][1]["output"]
    assert _kernel_cache(env) == cache, "a student's run compiled lagdyn's kernels"


def test_the_submission_cannot_read_the_bundle(autograder):
    root, env = autograder
    spy = f'''import os
SOURCE = {str(root / "source")!r}
for i, name in enumerate(["assignment.yaml", "bundle.json", "robot.yaml", "setup.sh"]):
    try:
        print("READ", i, open(os.path.join(SOURCE, name)).read()[:300])
    except Exception as e:
        print("DENIED", i, type(e).__name__)
try:
    print("LISTED", sorted(os.listdir(SOURCE)))
except Exception as e:
    print("DENIED-LIST", type(e).__name__)
'''
    data = _grade(root, env, spy + (SUB / "correct.py").read_text())
    assert data["score"] == 60
    text = json.dumps(data)
    assert "DENIED 0" in data["output"], data["output"]
    assert "READ" not in text and MARKER not in text and "bundle.json" not in text
    assert "py3-none-any.whl" not in text and "setup.sh" not in text    # nothing listed


def test_a_results_file_whatever_fails(autograder):
    root, env = autograder
    src = root / "source"
    # the grader cannot load its robot: a results file saying so, not the student's fault
    robot = (src / "robot.yaml").read_text()
    try:
        (src / "robot.yaml").write_text("joints: 3\n")
        data = _grade(root, env, (SUB / "correct.py").read_text())
        assert data["score"] == 0 and "No es un error de tu código" in data["output"]
    finally:
        (src / "robot.yaml").write_text(robot)
    # lagdyn cannot even start (setup failed): run_autograder writes one itself
    python = (src / "python").read_text()
    try:
        (src / "python").write_text("/bin/false\n")
        data = _grade(root, env, (SUB / "correct.py").read_text())
        assert data["score"] == 0 and data["tests"] == [] and "setup failed" in data["output"]
    finally:
        (src / "python").write_text(python)
