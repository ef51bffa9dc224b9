"""`lagdyn grade-batch --scheduler`: grading on a real Dask cluster (process workers), with a
worker killed mid-batch and a scheduler killed mid-batch; the same gradebook, resume and
"nothing finished is lost" as locally."""
from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import jsonschema
import pytest

import lagdyn
from lagdyn.grade.assignment import from_dict
from lagdyn.grade.batch import SchedulerLost, grade_batch
from lagdyn.grade.results import RESULTS_SCHEMA
from sandboxes import sandboxes_of

distributed = pytest.importorskip("distributed")
SUB = Path(__file__).parent / "submissions"
ASSIGNMENT = {"samples": 3, "parts": ["inertia_matrix", "gravity_vector"]}


def _folder(tmp_path, count, slow=0.0) -> Path:
    d = tmp_path / "submissions"
    d.mkdir()
    for k in range(count):
        src = (SUB / ("wrong_gravity_sign.py" if k % 2 else "correct.py")).read_text()
        if slow:
            src = src.replace('    """L6: m_ij = sum_{k=max(i,j)} Tr(U_kj J_k U_ki^T)."""',
                              f'    """L6."""\n    import time\n    time.sleep({slow})')
        (d / f"student{k:02d}.py").write_text(src + f"\n# student {k}\n")
    return d


def _gradebook(out):
    with open(out / "gradebook.csv", newline="") as f:
        return list(csv.DictReader(f))


def _check_complete(out, count):
    book = _gradebook(out)
    assert sorted(r["submission"] for r in book) == [f"student{k:02d}.py" for k in range(count)]
    for r in book:                                     # graded once each, the right grade
        assert float(r["score"]) == (25 + 0 if int(r["submission"][7:9]) % 2 else 45), r
        data = json.loads(Path(r["results"]).read_text())
        jsonschema.validate(data, RESULTS_SCHEMA)
        assert data["extra_data"]["isolation"]["level"] == _local_level()
    return book


def _local_level():
    from lagdyn.grade.sandbox import available_isolation
    return available_isolation()


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None, silence_logs=50)
    yield c
    c.close()


def test_a_worker_killed_mid_batch_loses_nothing(cluster, tmp_path):
    count = 6
    d = _folder(tmp_path, count, slow=0.15)
    robot = lagdyn.load(SUB / "arm3.yaml")
    a = from_dict(ASSIGNMENT, "test")
    out = tmp_path / "out"
    client = distributed.Client(cluster.scheduler_address, set_as_default=False)
    pids = client.run(os.getpid)
    result = {}

    def run():
        try:
            result["summary"] = grade_batch(d, robot, a, out, scheduler=cluster.scheduler_address)
        except BaseException as e:           # reported by the assertion below
            result["error"] = e

    t = threading.Thread(target=run)
    t.start()
    deadline = time.monotonic() + 60
    busy = []
    while time.monotonic() < deadline and not (busy and list(out.glob("results/*/results.json"))):
        busy = [w for w, keys in client.processing().items() if keys and w in pids]
        time.sleep(0.05)
    assert busy, "no worker was ever busy"
    victim = pids[busy[0]]
    children = _children(victim)
    os.kill(victim, signal.SIGKILL)               # mid-task: its submission is being graded
    t.join(timeout=120)
    client.close()
    assert not t.is_alive() and "error" not in result, result
    s = result["summary"]
    assert (s["graded"], s["failed"]) == (count, 0)
    _check_complete(out, count)
    workers = {r["worker"] for r in s["rows"].values()}
    assert len(workers) >= 2 and all(w.split(":")[1] != str(os.getpid()) for w in workers)
    # a rerun on the cluster resumes: nothing left to grade
    s = grade_batch(d, robot, a, out, scheduler=cluster.scheduler_address)
    assert (s["graded"], s["skipped"]) == (0, count)
    time.sleep(0.5)
    assert not sandboxes_of(children), "a sandbox outlived its killed worker"


def _children(pid) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_killed_scheduler_leaves_what_finished_and_one_line(tmp_path):
    """The documented commands (`dask scheduler`, `dask worker`) as separate processes; the
    scheduler is SIGKILLed mid-batch."""
    count = 6
    d = _folder(tmp_path, count, slow=0.15)
    out = tmp_path / "out"
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", str(port),
                                         "--dashboard-address", ":0"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 start_new_session=True)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        client = distributed.Client(address, timeout="30s", set_as_default=False)
        client.wait_for_workers(1, timeout=60)
        client.close()
        assignment = tmp_path / "a.yaml"
        assignment.write_text("samples: 3\nparts: [inertia_matrix, gravity_vector]\n")
        cmd = [sys.executable, "-m", "lagdyn", "grade-batch", str(d), "--robot", str(SUB / "arm3.yaml"),
               "--assignment", str(assignment), "--out", str(out), "--scheduler", address, "--quiet"]
        batch = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 60
        while len(list(out.glob("results/*/results.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(scheduler.pid, signal.SIGKILL)
        stdout, stderr = batch.communicate(timeout=90)
        assert batch.returncode == 1, stderr
        lines = [l for l in stderr.splitlines() if l.startswith("lagdyn:")]
        assert len(lines) == 1 and "lost the Dask scheduler" in lines[0], stderr
        assert "Traceback" not in stderr, stderr
        done = list(out.glob("results/*/results.json"))
        book = _gradebook(out)
        assert 2 <= len(book) == len(done) < count, (len(book), len(done))
        for r in book:
            jsonschema.validate(json.loads(Path(r["results"]).read_text()), RESULTS_SCHEMA)
        # a rerun on this machine grades only the rest
        s = grade_batch(d, lagdyn.load(SUB / "arm3.yaml"), from_dict(ASSIGNMENT, "t"), out, jobs=2)
        assert (s["graded"], s["skipped"], s["failed"]) == (count - len(book), len(book), 0)
        _check_complete(out, count)
    finally:
        for p in (worker, scheduler):
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except OSError:
                pass
            p.wait()


def test_no_scheduler_is_one_line(tmp_path):
    import dask
    d = _folder(tmp_path, 1)
    address = f"tcp://127.0.0.1:{_free_port()}"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(lagdyn.RobotFileError) as e:
            grade_batch(d, lagdyn.load(SUB / "arm3.yaml"), from_dict(ASSIGNMENT, "t"),
                        tmp_path / "out", scheduler=address)
    assert "cannot reach a Dask scheduler at " + address in str(e.value)
    assert "\n" not in str(e.value)
