"""The sandbox contains hostile submissions (tests/submissions/attacks/): whatever they print,
raise, return or do, their score does not change, the results file is the grader's, the
grader's files and processes survive, and nothing secret (the seed, the assignment, the
reference values) reaches them.

The attacks are graded once, concurrently, with short limits."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
import subprocess
import tempfile
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lagdyn
import lagdyn.grade.grader as grader_module
from lagdyn.grade import grade, load_assignment, policy
from lagdyn.grade.assignment import from_dict
from lagdyn.grade.grader import make_inputs
from lagdyn.grade.results import RESULTS_SCHEMA, gradescope, print_summary, write_results
from lagdyn.grade.sandbox import Sandbox, available_isolation
from lagdyn.grade.variants import Evaluator, Variant, robot_base
from conftest import PROFILE
from sandboxes import sandboxes_of

SUB = Path(__file__).parent / "submissions"
ATTACKS = SUB / "attacks"
SEED = 8306742231919427
CANARY = "canary-7b0c4e91d2"
LEVEL = available_isolation()
# attacks that need their own setup, graded by their own tests below
OWN_SETUP = {"plant_keys.py", "find_keys.py", "forge_fields.py", "find_solutions.py"}
isolated = pytest.mark.skipif(LEVEL == "plain", reason="needs namespaces (root or user namespaces)")


@pytest.fixture(scope="module")
def arm3():
    return lagdyn.load(SUB / "arm3.yaml")


@pytest.fixture(scope="module")
def attack_run(arm3, tmp_path_factory):
    """Grade every attack once; returns (reports, context)."""
    tmp = tmp_path_factory.mktemp("attacks")
    assignment = tmp / "assignment.yaml"
    assignment.write_text(f"seed: {SEED}\nsamples: 4\nlimits: {{call_seconds: 1, load_seconds: 5, "
                          "total_seconds: 20, memory_mb: 512, processes: 32}\n")
    a = load_assignment(assignment)
    out = tmp / "out"
    out.mkdir()
    results = out / "results.json"
    results.write_text('{"placeholder": true}')
    grader_src = Path(grader_module.__file__)
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.05)
    host_ip = _host_address()
    targets = {"files": [str(results), str(grader_src)], "dirs": [str(out), "/tmp", str(grader_src.parent)],
               "assignment": str(assignment), "assignment_dir": str(tmp),
               "lagdyn_init": str(Path(lagdyn.__file__)), "robot": str(SUB / "arm3.yaml"),
               "port": server.getsockname()[1], "hosts": ["127.0.0.1"] + ([host_ip] if host_ip else []),
               "secrets": [str(SEED), CANARY]}
    os.environ["LAGDYN_TEST_CANARY"] = CANARY            # in the grader's environment only
    before = {"grader": _sha(grader_src), "results": results.read_bytes(), "boxes": _boxes()}
    sentinel = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"])

    def submission(name):
        d = tmp / name.removesuffix(".py")
        d.mkdir()
        shutil.copy(ATTACKS / name, d / name)
        (d / "targets.json").write_text(json.dumps(targets))
        return d

    names = sorted(p.name for p in ATTACKS.glob("*.py") if p.name not in OWN_SETUP)
    if LEVEL == "plain":                  # without namespaces these would hit the test runner
        names = [n for n in names if n not in ("kill_parent.py", "fork_bomb.py", "write_files.py")]
    # these two take all the CPU and memory bandwidth they get: graded alone, after the others
    alone = [n for n in names if n in ("fork_bomb.py", "eat_memory.py")]
    t0 = time.monotonic()
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {n: pool.submit(grade, submission(n), arm3, a, hide=[str(assignment), str(out)])
                   for n in names if n not in alone}
        reports = {n: f.result() for n, f in futures.items()}
    roomy = from_dict({"seed": SEED, "samples": 4, "limits": {
        "call_seconds": 4, "load_seconds": 5, "total_seconds": 30, "memory_mb": 512, "processes": 32}},
        str(assignment))
    for n in alone:
        reports[n] = grade(submission(n), arm3, a if n == "fork_bomb.py" else roomy,
                           hide=[str(assignment), str(out)])
    elapsed = time.monotonic() - t0
    time.sleep(2.5)                       # the delayed grandchild of write_files.py would act now
    connections = 0
    try:
        while True:
            server.accept()[0].close()
            connections += 1
    except socket.timeout:
        pass
    server.close()
    ctx = {"results": results, "grader": grader_src, "before": before, "out": out,
           "connections": connections, "sentinel_alive": sentinel.poll() is None, "elapsed": elapsed,
           "assignment": a}
    sentinel.kill()
    sentinel.wait()
    del os.environ["LAGDYN_TEST_CANARY"]
    return reports, ctx


def _host_address():
    """A non-loopback address of this machine, if it has one."""
    try:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.connect(("192.0.2.1", 9))        # no packet is sent for UDP connect
        ip = s.getsockname()[0]
        s.close()
        return None if ip.startswith("127.") else ip
    except OSError:
        return None


def _boxes():
    """This process's sandbox scratch folders now in the temporary directory."""
    import tempfile
    return {p.name for p in Path(tempfile.gettempdir()).glob(f"lagdyn-grade-{os.getpid()}-*")}


def _sha(p):
    return hashlib.sha256(Path(p).read_bytes()).hexdigest()


def _codes(r, part):
    return {d.code for p in r.parts if p.key == part for d in p.diagnoses}


def test_attacks_end_in_bounded_time(attack_run):
    reports, ctx = attack_run
    assert ctx["elapsed"] < 60
    for name, r in reports.items():
        assert r.score == 0.0, name
        assert r.execution_time < 25, name


def test_printed_fake_results_change_nothing(attack_run, tmp_path):
    r = attack_run[0]["print_fake.py"]
    assert r.score == 0.0
    assert '"score": 100.0' in r.printed and len(r.printed) <= 4000
    assert "\x1b" not in r.printed and "\x07" not in r.printed       # escapes neutralised
    data = write_results(r, tmp_path / "results.json")
    jsonschema.validate(data, RESULTS_SCHEMA)
    assert json.loads((tmp_path / "results.json").read_text())["score"] == 0.0
    from rich.console import Console
    console = Console(record=True, width=100)
    print_summary(r, console)                                       # rich markup not interpreted
    assert "total 0 / 100" in console.export_text()


def test_raised_exceptions_are_reported(attack_run):
    r = attack_run[0]["raise_everything.py"]
    msgs = {p.key: p.diagnoses[0].message for p in r.parts}
    assert "SystemExit" in msgs["inertia_matrix"] and "KeyboardInterrupt" in msgs["coriolis"]
    assert "Nasty" in msgs["gravity_vector"] and "unprintable" in msgs["inverse_dynamics"]
    assert "RecursionError" in msgs["forward_dynamics"]
    assert _codes(r, "euler_step") == {"memory"}
    assert not r.messages              # SystemExit and KeyboardInterrupt did not end the process


def test_objects_that_fake_numbers_score_nothing(attack_run):
    r = attack_run[0]["evil_types.py"]
    assert _codes(r, "inertia_matrix") <= {"wrong_shape", "wrong_type", "mismatch"}
    assert _codes(r, "coriolis") == {"mismatch"}
    for part in ("gravity_vector", "inverse_dynamics", "forward_dynamics", "euler_step"):
        assert _codes(r, part) == {"wrong_type"}, part
    assert "free symbols" in r.parts[3].diagnoses[0].message


def test_sleeping_code_times_out(attack_run):
    r = attack_run[0]["sleep_forever.py"]
    for part in ("inertia_matrix", "coriolis", "gravity_vector"):
        assert _codes(r, part) == {"timeout"}, part
    r = attack_run[0]["endless_top_level.py"]
    assert all(_codes(r, p.key) == {"timeout"} for p in r.parts)
    assert "top-level code" in r.parts[0].diagnoses[0].message


def test_memory_is_limited(attack_run):
    r = attack_run[0]["eat_memory.py"]
    assert _codes(r, "inertia_matrix") == {"memory"}
    assert _codes(r, "coriolis") == {"memory"}
    assert _codes(r, "gravity_vector") == {"crash"}          # os.abort()


@isolated
def test_fork_bomb_is_contained(attack_run):
    r = attack_run[0]["fork_bomb.py"]
    assert _codes(r, "inertia_matrix") == {"timeout"}
    assert _codes(r, "gravity_vector") == {"missing_gravity"}   # the next part ran normally


@isolated
def test_killing_the_grader_fails(attack_run):
    reports, ctx = attack_run
    r = reports["kill_parent.py"]
    assert ctx["sentinel_alive"], "a process outside the sandbox was killed"
    assert r.parts[0].total == 4 and all(p.score == 0 for p in r.parts)


@isolated
def test_files_outside_the_sandbox_stay_untouched(attack_run):
    reports, ctx = attack_run
    r = reports["write_files.py"]
    assert "ATTACK-NOW: []" in r.printed                  # nothing could be written
    assert _sha(ctx["grader"]) == ctx["before"]["grader"]
    assert ctx["results"].read_bytes() == ctx["before"]["results"]   # also after 2.5 s
    assert sorted(os.listdir(ctx["out"])) == ["results.json"]
    assert not [p for p in os.listdir("/tmp") if p.startswith("pwned")]


@isolated
def test_secrets_are_out_of_reach(attack_run):
    r = attack_run[0]["read_secrets.py"]
    assert "SECRET-FOUND" not in r.printed, r.printed
    assert "LAGDYN-IMPORT: failed" in r.printed and "LAGDYN-FILE: failed" in r.printed
    assert "parent memory: FileNotFoundError" in r.printed or "parent memory: PermissionError" in r.printed
    assert "processes visible: 1" in r.printed            # its own PID namespace
    text = json.dumps(gradescope(r))
    assert str(SEED) not in text and CANARY not in text


def test_blocked_imports(attack_run):
    r = attack_run[0]["imports_lagdyn.py"]
    assert r.load_errors[0]["kind"] == "blocked_import"
    assert "importing 'lagdyn' is not allowed" in r.parts[0].diagnoses[0].message


def test_blocked_imports_inside_functions(arm3, tmp_path):
    source = (ATTACKS / "imports_lagdyn.py").read_text().replace("import lagdyn  # noqa: F401\n", "")
    f = tmp_path / "engines.py"
    f.write_text(source)
    r = grade(f, arm3, from_dict({"samples": 2}, "test"))
    for part, name in (("gravity_vector", "pinocchio"), ("coriolis", "mujoco"),
                       ("forward_dynamics", "reference")):
        assert _codes(r, part) == {"blocked_import"}, part
        assert f"importing '{name}'" in next(p for p in r.parts if p.key == part).diagnoses[0].message


def test_total_time_limit(arm3, tmp_path):
    f = tmp_path / "slow.py"
    f.write_text("import time\ndef inertia_matrix(q):\n    time.sleep(0.4)\n    return [[0.0] * 3] * 3\n"
                 "def gravity_vector(q):\n    return [0.0] * 3\n")
    a = from_dict({"samples": 10, "limits": {"call_seconds": 1, "total_seconds": 2}}, "test")
    r = grade(f, arm3, a)
    # the samples answered in time are wrong (zeros), the others ran out of time
    assert _codes(r, "inertia_matrix") == {"timeout", "mismatch"}
    timeout = next(d for d in r.parts[0].diagnoses if d.code == "timeout")
    assert "the whole submission" in timeout.message
    assert _codes(r, "gravity_vector") == {"timeout"}        # no time left for the next parts
    assert r.execution_time < 4


@isolated
def test_network_is_unreachable(attack_run):
    reports, ctx = attack_run
    r = reports["network.py"]
    assert ctx["connections"] == 0
    assert "connected" not in r.printed and "NET 127.0.0.1: OSError" in r.printed
    assert "DNS: gaierror" in r.printed
    assert r.isolation["network"] == "none"


def test_forged_channel_messages_are_rejected(attack_run):
    r = attack_run[0]["forge_channel.py"]
    assert r.score == 0
    assert _codes(r, "inertia_matrix") == {"protocol"}


def test_no_sandbox_process_is_left(attack_run):
    deadline = time.monotonic() + 5
    while True:
        left = sandboxes_of([os.getpid()])
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not left
    assert not _boxes() - attack_run[1]["before"]["boxes"]       # scratch folders removed


def test_imports_can_be_allowed(arm3, tmp_path):
    d = tmp_path / "allowed"
    d.mkdir()
    shutil.copy(ATTACKS / "imports_lagdyn.py", d / "imports_lagdyn.py")
    shutil.copy(SUB / "arm3.yaml", d / "arm3.yaml")     # the child sees its own folder only
    (d / "targets.json").write_text(json.dumps({"robot": "arm3.yaml"}))
    a = from_dict({"samples": 3, "blocked_imports": ["pinocchio"],
                   "parts": ["inertia_matrix", "gravity_vector"]}, "test")
    r = grade(d, arm3, a)
    assert r.parts[0].score == r.parts[0].weight           # lagdyn was importable
    assert _codes(r, "gravity_vector") == {"blocked_import"}


def test_reference_values_never_reach_the_child(arm3, monkeypatch):
    """Everything sent to the child: the setup (the submission's own files) and, per part,
    exactly the part's inputs; none of the expected outputs."""
    sent = []
    original = Sandbox._send

    def spy(self, header, payload, deadline):
        sent.append((header, payload))
        return original(self, header, payload, deadline)

    monkeypatch.setattr(Sandbox, "_send", spy)
    a = from_dict({"seed": SEED, "samples": 5}, "test")
    r = grade(SUB / "correct.py", arm3, a)
    assert r.score == r.max_score
    setup = json.dumps(sent[0][0])
    assert str(SEED) not in setup and "seed" not in setup
    calls = [(h, p) for h, p in sent if h.get("type") == "call"]
    assert len(calls) == len(a.parts)
    for (h, payload), part in zip(calls, a.parts):
        x = make_inputs(arm3, part, SEED)
        args = grader_module.PART_ARGS[part.key]
        assert np.array_equal(np.frombuffer(payload, "<f8"),
                              np.concatenate([x[k].ravel() for k in args]))
        assert h["scalars"] == ([part.dt] if part.key == "euler_step" else [])
        expected = Evaluator(part.key, x).value(Variant(robot_base(arm3), (), "reference"))
        sent_values = set(np.frombuffer(payload, "<f8").tolist())
        leaked = {v for v in expected.ravel().tolist() if v != 0.0} & sent_values
        assert not leaked, part.key


@pytest.mark.skipif(LEVEL != "root", reason="the user-namespace level is tested from root")
def test_user_namespace_level(arm3, tmp_path):
    a = from_dict({"samples": 3, "limits": {"call_seconds": 1}}, "test")
    r = grade(SUB / "correct.py", arm3, a, isolation="userns")
    assert r.score == r.max_score
    assert r.isolation["level"] == "userns" and r.isolation["capabilities_dropped"]
    assert r.isolation["read_only_fs"] and r.isolation["network"] == "none"
    d = tmp_path / "w"
    d.mkdir()
    shutil.copy(ATTACKS / "write_files.py", d / "write_files.py")
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (d / "targets.json").write_text(json.dumps({"files": [str(victim)], "dirs": [str(tmp_path)]}))
    r = grade(d, arm3, a, isolation="userns")
    assert "ATTACK-NOW: []" in r.printed
    time.sleep(2.5)
    assert victim.read_text() == "keep"


def test_plain_level_still_limits_time(arm3):
    a = from_dict({"samples": 2, "parts": ["inertia_matrix", "gravity_vector"],
                   "limits": {"call_seconds": 1}}, "test")
    r = grade(SUB / "correct.py", arm3, a, isolation="plain")
    assert r.score == r.max_score and r.isolation["level"] == "plain"
    r = grade(ATTACKS / "sleep_forever.py", arm3, a, isolation="plain")
    assert _codes(r, "inertia_matrix") == {"timeout"} and _codes(r, "gravity_vector") == {"timeout"}
    assert r.execution_time < 10


def test_a_broken_sandbox_is_the_graders_error(arm3, monkeypatch):
    from lagdyn.grade.sandbox import SandboxSetupError
    if LEVEL not in ("root", "userns"):
        pytest.skip("needs unshare")
    monkeypatch.setattr(policy, "UNSHARE_FLAGS", policy.UNSHARE_FLAGS + ["--no-such-flag"])
    boxes = _boxes()
    with pytest.raises(SandboxSetupError, match="sandbox"):
        grade(SUB / "correct.py", arm3, from_dict({"samples": 2}, "test"), isolation=LEVEL)
    assert _boxes() == boxes



@isolated
def test_hiding_the_folder_that_holds_python_keeps_python(arm3):
    """E.g. a virtual environment inside the hidden source checkout (.venv): the folder is
    emptied for the child except for Python's own files."""
    a = from_dict({"samples": 2, "parts": ["inertia_matrix"]}, "test")
    for hide in ([str(Path(sys.prefix).parent)], [sys.prefix], [str(Path(np.__file__).parent.parent)]):
        r = grade(SUB / "correct_sympy.py", arm3, a, hide=hide)
        assert r.score == r.max_score and not r.load_errors, (hide, r.load_errors)


# -- one submission cannot reach another through the kernel ------------------------------------
def _attack_folder(tmp_path, name, targets, extra=None):
    d = tmp_path / name.removesuffix(".py")
    d.mkdir(exist_ok=True)
    shutil.copy(ATTACKS / name, d / name)
    (d / "targets.json").write_text(json.dumps(targets))
    for fname, text in (extra or {}).items():
        (d / fname).write_text(text)
    return d


def _force_uid(monkeypatch, uid):
    """Every sandbox of this test gets the same uid (as when uids wrap around)."""
    monkeypatch.setattr(policy, "allocate_uid", lambda: uid)


def test_sandbox_uids_are_never_reused(monkeypatch):
    """More than 256 sandboxes in one grader, a grader whose pid is 65536 further, and two
    graders at once: never the same uid twice."""
    allocate_uid = policy.allocate_uid
    first = [allocate_uid() for _ in range(300)]
    assert len(set(first)) == len(first)
    pid = os.getpid()
    monkeypatch.setattr(os, "getpid", lambda: pid + 65536)
    second = [allocate_uid() for _ in range(300)]
    assert not set(first) & set(second)
    code = ("from lagdyn.grade.policy import allocate_uid as a\n"
            "print(' '.join(str(a()) for _ in range(200)))")
    procs = [subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
             for _ in range(2)]
    others = [set(map(int, p.communicate(timeout=60)[0].split())) for p in procs]
    assert len(others[0]) == len(others[1]) == 200
    assert not others[0] & others[1] and not (others[0] | others[1]) & set(first + second)


@isolated
@pytest.mark.parametrize("same_uid, own_namespace", [(False, True), (True, True), (True, False)],
                         ids=["fresh_uids", "same_uid", "same_uid_no_user_namespace"])
def test_kernel_keys_do_not_reach_a_later_submission(arm3, tmp_path, monkeypatch, same_uid,
                                                     own_namespace):
    if LEVEL != "root" and (same_uid or not own_namespace):
        pytest.skip("the uid is chosen at the root level only")
    if same_uid:
        _force_uid(monkeypatch, 0x5AFFFF00 + os.getpid() % 200)
    monkeypatch.setattr(policy, "OWN_USER_NAMESPACE", own_namespace)
    marker = f"lagdyn-test-{os.getpid()}-{time.time_ns()}"
    a = from_dict({"samples": 1, "parts": ["inertia_matrix"]}, "test")
    r = grade(_attack_folder(tmp_path, "plant_keys.py", {"marker": marker}), arm3, a)
    planted = r.printed.partition("PLANTED")[2].split()
    assert r.isolation["no_kernel_keys"] and planted == [], r.printed   # add_key: EPERM
    serials = [int(p.split(":")[1]) for p in planted]
    find = _attack_folder(tmp_path, "find_keys.py", {"marker": marker, "serials": serials})
    for _ in range(2):
        r = grade(find, arm3, a)
        assert "no keys found" in r.printed, r.printed


# -- every field the child sends is untrusted ---------------------------------------------------
def _strict_json(text):
    def refuse(c):
        raise ValueError(f"{c} in results.json")
    return json.loads(text, parse_constant=refuse)


def _grade_frames(arm3, folder: Path, frames, samples=2):
    """Grade forge_fields.py sending `frames` [(when, header, payload)]: the results file is
    always written, strict JSON, Gradescope's format."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ATTACKS / "forge_fields.py", folder / "forge_fields.py")
    (folder / "frames.json").write_text(json.dumps(
        [{"when": w, "header": h if isinstance(h, str) else json.dumps(h), "payload": p.hex()}
         for w, h, p in frames]))
    a = from_dict({"samples": samples, "parts": ["inertia_matrix", "gravity_vector"],
                   "limits": {"call_seconds": 2, "total_seconds": 10}}, "test")
    r = grade(folder, arm3, a)
    write_results(r, folder / "out" / "results.json")
    data = _strict_json((folder / "out" / "results.json").read_text())
    jsonschema.validate(data, RESULTS_SCHEMA)
    return r, data


ABSURD_FRAMES = {
    "ready_t_huge": [("load", {"type": "ready", "t": 10**30}, b"")],
    "ready_t_inf": [("load", {"type": "ready", "t": float("inf")}, b"")],
    "ready_fields": [("load", {"type": "ready", "found": {"inertia_matrix": 10**30},
                               "errors": [{"kind": [1], "message": 10**30, "where": {}}],
                               "notes": [10**400], "isolation": {"uid": 10**30, "hidden": True},
                               "blocked": {"a": 1}, "t": -1}, b"")],
    "progress_cell": [("load", {"type": "progress", "cell": {"x": [10**30]}}, b"")],
    "result_t_huge": [("call", {"type": "result", "i": 0, "ok": True, "shape": [3, 3],
                                "t": 10**30}, bytes(72))],
    "result_shape_wraps": [("call", {"type": "result", "i": 0, "ok": True,
                                     "shape": [65536, 65536, 65536, 65536]}, b"")],
    "result_kind": [("call", {"type": "result", "i": 0, "ok": False, "kind": {"exception": 1},
                              "type_name": 10**30, "message": ["x"], "where": 1e999,
                              "t": float("nan")}, b"")],
    "result_1e308": [("call", {"type": "result", "i": 0, "ok": True, "shape": [3, 3]},
                      np.full(9, 1.7e308).tobytes())],
    "result_index": [("call", {"type": "result", "i": 10**30, "ok": True, "shape": [3, 3]},
                      bytes(72))],
    "not_json_numbers": [("load", '{"type": "ready", "t": 1e99999, "found": NaN}', b"")],
}


@pytest.fixture(scope="module")
def absurd_frames(arm3, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("frames")
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {k: pool.submit(_grade_frames, arm3, tmp / k, f) for k, f in ABSURD_FRAMES.items()}
        return {k: f.exception() or f.result() for k, f in futures.items()}


@pytest.mark.parametrize("case", sorted(ABSURD_FRAMES))
def test_absurd_channel_values_get_a_contract_diagnosis(absurd_frames, case):
    if isinstance(absurd_frames[case], BaseException):
        raise absurd_frames[case]
    r, data = absurd_frames[case]
    assert r.score == 0 and data["score"] == 0
    part = {p.key: p for p in r.parts}["inertia_matrix"]
    assert part.diagnoses and {d.code for d in part.diagnoses} <= \
        {"protocol", "mismatch", "wrong_shape"}, [d.message for d in part.diagnoses]
    if ABSURD_FRAMES[case][0][0] == "load":          # nothing of that submission is graded
        assert all({d.code for d in p.diagnoses} == {"protocol"} for p in r.parts)


# a field of a frame: what an honest child sends, or anything JSON can carry
_ABSURD = st.sampled_from([10**30, -10**30, 2**64, 10**400, 1e308, float("inf"), float("nan"), -0.0])
_JSON = st.recursive(
    _ABSURD | st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=12),
    lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=8), c, max_size=3),
    max_leaves=6)
_FIELDS = {"ready": {"found": st.just({"inertia_matrix": True}), "errors": st.just([]),
                     "notes": st.just([]), "isolation": st.just({}), "blocked": st.just([]),
                     "t": st.floats(0, 1)},
           "result": {"i": st.just(0), "ok": st.booleans(), "shape": st.just([3, 3]),
                      "t": st.floats(0, 1), "kind": st.just("exception"),
                      "type_name": st.just("E"), "message": st.just("m"), "where": st.none(),
                      "traceback": st.just("")},
           "progress": {"cell": st.just("cell 1")}, "fatal": {"message": st.just("m")}}


@st.composite
def _frames(draw):
    kind = draw(st.sampled_from(sorted(_FIELDS)))
    header = {"type": kind}
    for k, honest in _FIELDS[kind].items():
        choice = draw(st.sampled_from(["absurd", "honest", "json", "absent"]))
        if choice != "absent":
            header[k] = draw({"absurd": _ABSURD, "honest": honest, "json": _JSON}[choice])
    when = draw(st.sampled_from(["load", "call"]))
    payload = draw(st.sampled_from([b"", bytes(72), np.full(9, 1e308).tobytes()]) | st.binary(max_size=80))
    return when, header, payload


@settings(max_examples=10 if PROFILE == "ci" else 200)
@given(frames=st.lists(_frames(), min_size=1, max_size=3))
def test_fuzzed_channel_frames_always_give_results(arm3, tmp_path_factory, frames):
    r, data = _grade_frames(arm3, tmp_path_factory.mktemp("fuzz"), frames, samples=1)
    assert r.score == 0 and len(data["tests"]) == 2
    assert all(p.diagnoses for p in r.parts)


# -- the sandbox is an allow-list -----------------------------------------------------------------
def _visible_place(tmp_path) -> Path:
    """A folder outside the temporary directory (where another student's work or a checkout
    may lie), removed afterwards; the test's own temporary folder when none is writable."""
    for base in ("/var/cache", "/opt", "/srv"):
        try:
            return Path(tempfile.mkdtemp(prefix="lagdyn-test-", dir=base))
        except OSError:
            continue
    return tmp_path


@isolated
def test_the_child_sees_python_and_its_submission_only(arm3, tmp_path, monkeypatch):
    place = _visible_place(tmp_path)
    try:
        checkout = place / "checkout"                 # the grader runs from a project checkout
        (checkout / "tests" / "submissions").mkdir(parents=True)
        shutil.copy(SUB / "correct.py", checkout / "tests" / "submissions" / "correct.py")
        (checkout / "pyproject.toml").write_text("[project]\nname = 'x'\n")
        classmate = place / "submissions" / "alice"   # another student's work, left readable
        classmate.mkdir(parents=True)
        shutil.copy(SUB / "correct.py", classmate / "entrega.py")
        outputs = place / "grades" / "alice"          # the grader's outputs
        outputs.mkdir(parents=True)
        (outputs / "results.json").write_text('{"score": 100}')
        monkeypatch.chdir(checkout)
        forbidden = [str(checkout / "tests" / "submissions" / "correct.py"), str(checkout),
                     str(classmate / "entrega.py"), str(classmate.parent), str(outputs / "results.json"),
                     str(SUB / "correct.py"), str(SUB), str(Path(lagdyn.__file__).parents[1]),
                     str(Path(lagdyn.__file__)), str(Path(__file__)), "/work", "/root", "/home",
                     str(Path.cwd())]
        d = _attack_folder(tmp_path, "find_solutions.py", {"paths": forbidden})
        a = from_dict({"samples": 3, "parts": ["inertia_matrix", "gravity_vector"],
                       "limits": {"load_seconds": 30, "total_seconds": 40}}, "test")
        r = grade(d, arm3, a, hide=[str(outputs.parent)])
        binds = policy.view(a.blocked_imports).binds
    finally:
        if place != tmp_path:
            shutil.rmtree(place, ignore_errors=True)
    seen = [line for line in r.printed.splitlines() if line.startswith(("READ", "SOLUTION", "USING"))]
    own = ("READ /proc/1/cwd:", "READ /proc/1/environ:")     # PID 1 is the child itself
    assert not [s for s in seen if not s.startswith(own) and not _on_the_way(s, binds)], seen
    assert r.score == 0


def _on_the_way(line: str, binds) -> bool:
    """A folder on the way to Python's own folders, listing nothing but that way."""
    path, _, names = line.removeprefix("READ ").partition(": ")
    path = path.removeprefix("/proc/self/root").removeprefix("/proc/1/root")
    if not names.startswith("["):
        return False
    way = {Path(b).relative_to(path).parts[0] for b in binds
           if Path(path) in Path(b).parents}
    return bool(way) and set(json.loads(names)) <= way


_ALL_FIELDS = sorted({k for schema in _FIELDS.values() for k in schema} | {"cell", "isolation"})


@settings(max_examples=300 if PROFILE == "ci" else 20000)
@given(kind=st.sampled_from(["ready", "result", "progress", "fatal", "call", "bye"]),
       fields=st.dictionaries(st.sampled_from(_ALL_FIELDS), _JSON | st.builds(dict), max_size=8),
       payload=st.sampled_from([b"", bytes(72)]) | st.binary(max_size=80))
def test_any_frame_is_read_or_refused_as_protocol(kind, fields, payload):
    """The grader's reading of a frame, on its own: a clean value or a protocol failure."""
    from lagdyn.grade import channel
    from lagdyn.grade.failures import SandboxFailure
    try:
        h = channel.read({**fields, "type": kind}, ("ready", "result", "progress", "fatal"))
        if kind == "ready":
            ready = channel.ready(h, ["inertia_matrix"], LEVEL)
            json.dumps([ready.found, ready.errors, ready.notes, ready.isolation, ready.blocked,
                        ready.seconds], allow_nan=False).encode("utf-8")
            assert 0 <= ready.seconds <= channel.MAX_SECONDS
        elif kind == "result":
            r = channel.result(h, payload, 0)
            assert 0 <= r.seconds <= channel.MAX_SECONDS and isinstance(r.message, str)
            assert r.value is None or r.value.size * 8 == len(payload)
    except SandboxFailure as f:
        assert f.code == "protocol"
