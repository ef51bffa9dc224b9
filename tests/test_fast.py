"""lagdyn.fast and its kernels: robots fixed once built, one compiled kernel per signature, named
flags that agree with each other and with the literal path, bad states refused at every public
entry, and a read-only install with an unwritable HOME."""
from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import os
import pickle
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

import lagdyn
from lagdyn import fast, kernels as K
from lagdyn.task_space import task_space

ROOT = Path(__file__).resolve().parents[1]


# -- robots are fixed once built ------------------------------------------------------------------
def test_assigning_an_attribute_a_robot_does_not_have_is_an_error(load):
    r = load("ur5")
    with pytest.raises(AttributeError, match=r"Robot has no attribute 'gravity' to set \(gravity is a method\)"):
        r.gravity = [0, 0, 0]
    with pytest.raises(AttributeError, match=r"no attribute 'mass_matrx'.*robot.replace"):
        r.mass_matrx = None
    with pytest.raises(AttributeError, match=r"Robot.g cannot be changed.*robot.replace\(g=...\)"):
        r.g = np.zeros(3)
    with pytest.raises(AttributeError, match=r"Link.mass cannot be changed.*dataclasses.replace"):
        r.links[0].mass = 2.0
    with pytest.raises(AttributeError, match=r"Joint.pre cannot be changed"):
        r.joints[1].pre = np.eye(4)
    with pytest.raises(TypeError):
        r.links[0] = r.links[1]
    for array in (r.g, r.base, r.links[2].com, r.links[2].inertia, r.joints[1].pre, r.joints[1].axis):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


def test_replace_makes_a_new_robot_and_leaves_the_old_one(load):
    r = load("ur5")
    q = r.sample(1, seed=2)[0]
    G = r.gravity(q)                                   # compiles and keeps r's model
    flipped = r.replace(g=-np.asarray(r.g))
    np.testing.assert_allclose(flipped.gravity(q), -G, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(r.gravity(q), G)
    heavier = r.replace(links=[dataclasses.replace(l, mass=2 * l.mass, inertia=2 * l.inertia) for l in r.links])
    np.testing.assert_allclose(heavier.mass_matrix(q), 2 * r.mass_matrix(q), rtol=1e-12)
    with pytest.raises(TypeError, match="no field gravity"):
        r.replace(gravity=np.zeros(3))


def test_copies_and_pickles_are_fixed_too(load):
    r = load("panda")
    q = r.sample(1, seed=1)[0]
    for twin in (copy.deepcopy(r), copy.copy(r), pickle.loads(pickle.dumps(r))):
        with pytest.raises(ValueError, match="read-only"):
            twin.links[0].com[0] = 1.0
        np.testing.assert_array_equal(twin.mass_matrix(q), r.mass_matrix(q))


# -- one kernel, one signature, named flags -------------------------------------------------------
def test_one_signature_whatever_the_input_arrays(load):
    r = load("panda")
    q = r.sample(4, seed=0)
    frozen = q.copy()
    frozen.flags.writeable = False
    inputs = [q, frozen, q[0], frozen[0], np.asfortranarray(q), q[:, ::1][::2], q[0].tolist(),
              q.astype(np.float32), np.arange(9)]
    for x in inputs:
        r.mass_matrix(x)
        r.inverse_dynamics(x, x, x)
    assert len(K.evaluate.signatures) == 1, K.evaluate.signatures


_KERNELS_REPORT = """
import json, re
from lagdyn import kernels as K, one_state as O, warmup
warmup.compile_all()
out = {}
for module in (K, O):
    for name, f in vars(module).items():
        if getattr(f, "__module__", "") == module.__name__ and getattr(f, "overloads", None):
            asm = next(iter(f.inspect_asm().values()))
            out[module.__name__.split(".")[1] + "." + name] = [
                len(f.overloads), len(re.findall(r"\\bv\\w+pd\\b", asm)),
                len(re.findall(r"\\bv\\w+sd\\b", asm))]
print(json.dumps(out))
"""


def test_each_kernel_compiles_once_and_joins_the_lanes(tmp_path):
    """From an empty cache, the API's batch and one-state calls compile each kernel for one
    argument type only (a literal argument would make a second), one_state.evaluate once per
    quantity; and the kernels that carry the arithmetic are mostly packed instructions
    (v...pd: four samples at once), not scalar ones (v...sd): a signed index or a runtime
    stride would silently lose that."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    res = subprocess.run([sys.executable, "-c", _KERNELS_REPORT], env=env, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    kernels = json.loads(res.stdout.splitlines()[-1])
    assert {"kernels.evaluate", "kernels.kinematics", "kernels._mass_into",
            "one_state.evaluate"} <= set(kernels)
    # one_state.evaluate: one signature per quantity (one_state.SIGNATURES), as the API needs
    assert {k: v[0] for k, v in kernels.items() if v[0] != 1} == {"one_state.evaluate": 5}
    for name in ("kinematics", "_mass_into", "_velocities", "_forces", "_gravity",
                 "_inertia_times_omega", "_qdot_times_composite", "_trace_into"):
        packed, scalar = kernels["kernels." + name][1:]
        assert packed > 2 * scalar, (name, packed, scalar)


def test_a_first_run_compiles_in_the_background_and_says_so_once(tmp_path):
    """`lagdyn show` on an empty cache: one 'compiling' line, the kernels cached for the next
    run, which says nothing; a command that fails before computing leaves no process behind."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    cli = [sys.executable, "-c", "from reference.cli import main; main()"]
    res, _ = _run([*cli, "show", "course_rp"], env)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stderr.count("compiling") == 1, res.stderr
    assert list((tmp_path / "cache").rglob("kernels.evaluate-*.nbi"))
    res, _ = _run([*cli, "show", "course_rp"], env)
    assert res.returncode == 0 and "compiling" not in res.stderr, res.stderr
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cold")
    res, _ = _run([*cli, "show", str(tmp_path / "missing.yaml")], env)
    assert res.returncode == 2 and "missing.yaml" in res.stderr
    assert not _processes_with(env["NUMBA_CACHE_DIR"].encode())


def test_the_kernels_run_as_plain_python_too():
    """NUMBA_DISABLE_JIT=1 (numba's debugging mode) runs the kernels' source as Python: the same
    numbers as the compiled kernels, for one state and a batch, every entry."""
    code = ("import json, numpy as np, lagdyn; r = lagdyn.load('course_rp'); "
            "q = np.array([[0.3, 0.2], [-1.1, 0.4]]); v = np.array([0.5, -0.7]); "
            "out = [r.mass_matrix(q[0]), r.gravity(q), r.inverse_dynamics(q[1], v, v), "
            "r.forward_dynamics(q, q, q), r.coriolis_matrix(q[0], v), r.forward_kinematics(q[1])]; "
            "print(json.dumps([x.tolist() for x in out]))")
    runs = []
    for jit_off in ("1", "0"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": jit_off}
        res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr[-2000:]
        runs.append(json.loads(res.stdout.splitlines()[-1]))
    for a, b in zip(*runs):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)


def _processes_with(text: bytes) -> list[int]:
    """Processes whose environment contains `text`."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if text in (proc / "environ").read_bytes():
                found.append(int(proc.name))
        except OSError:
            pass
    return found


@pytest.mark.parametrize("name", ["panda", "baxter", "course_rp"])
def test_flags_agree_with_each_other_and_with_the_literal_path(name, load):
    r = load(name)
    rng = np.random.default_rng(7)
    q = r.sample(70, seed=7)                       # more than one chunk of samples
    qd, qdd = rng.normal(size=q.shape), rng.normal(size=q.shape)
    M, C, G = fast.mcg(r, q, qd)
    np.testing.assert_array_equal(M, fast.mass_matrix(r, q))
    np.testing.assert_array_equal(C, fast.coriolis(r, q, qd))
    np.testing.assert_array_equal(G, fast.gravity(r, q))
    tau = fast.inverse_dynamics(r, q, qd, qdd)
    np.testing.assert_allclose(tau, np.einsum("bij,bj->bi", M, qdd) + C + G, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(fast.forward_dynamics(r, q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
    Cm = fast.coriolis_matrix(r, q, qd)
    np.testing.assert_allclose(np.einsum("bik,bk->bi", Cm, qd), C, rtol=1e-10, atol=1e-10)
    for b in (0, 69):
        le = lagdyn.lagrange_euler(r, q[b], qd[b], qdd[b])
        s = max(1.0, np.abs(le.M).max())
        np.testing.assert_allclose(M[b], le.M, atol=1e-11 * s)       # zeros across branches too
        np.testing.assert_allclose(Cm[b], np.einsum("ikm,m->ik", le.h, qd[b]), atol=1e-10 * s)
        np.testing.assert_allclose(tau[b], le.tau, atol=1e-10 * s)
        np.testing.assert_allclose(fast.link_poses(r, q[b]), le.A0, atol=1e-12)
        np.testing.assert_array_equal(fast.mass_matrix(r, q[b]), M[b])   # one state = a batch of one


def test_an_indefinite_mass_matrix_is_still_solved():
    """A non-physical model whose M is not positive definite: q̈ by pivoting, not NaN."""
    r = lagdyn.load("course_rp")
    neg = r.replace(links=[r.links[0], dataclasses.replace(r.links[1], mass=-5.0)])
    q, qd = np.array([0.3, 0.4]), np.array([0.1, -0.2])
    M = neg.mass_matrix(q)
    tau = np.array([1.0, 2.0])
    want = np.linalg.solve(M, tau - neg.coriolis(q, qd) - neg.gravity(q))
    np.testing.assert_allclose(neg.forward_dynamics(q, qd, tau), want, rtol=1e-10)


# -- bad states: one ValueError at every public entry ---------------------------------------------
BAD = {"NaN": lambda q: np.where(np.arange(q.size) == 1, np.nan, q),
       "inf": lambda q: np.where(np.arange(q.size) == 0, -np.inf, q),
       "complex": lambda q: q + 0j,
       "None": lambda q: None,
       "string": lambda q: "0.1 0.2",
       "strings": lambda q: [str(x) for x in q],
       "booleans": lambda q: np.ones(q.size, bool),
       "a boolean among floats": lambda q: [True] + list(q[1:]),
       "None among floats": lambda q: [None] + list(q[1:]),
       "wrong shape": lambda q: q[:-1]}


def _entries(r):
    z = np.zeros(r.dof)
    return {"mass_matrix": lambda x: r.mass_matrix(x), "gravity": lambda x: r.gravity(x),
            "coriolis": lambda x: r.coriolis(z, x), "coriolis_matrix": lambda x: r.coriolis_matrix(x, z),
            "inverse_dynamics": lambda x: r.inverse_dynamics(z, z, x),
            "forward_dynamics": lambda x: r.forward_dynamics(z, z, x),
            "forward_kinematics": lambda x: r.forward_kinematics(x),
            "task_space": lambda x: task_space(r, x, z, rows="linear"),
            "robot.task_space": lambda x: r.task_space(z, x, rows="linear"),
            "lagrange_euler": lambda x: lagdyn.lagrange_euler(r, x, z),
            "newton_euler": lambda x: lagdyn.newton_euler(r, z, x, z),
            "simulate": lambda x: lagdyn.simulate(r, x, z, lambda t, q, qd: 0 * q, 0.01, 0.02)}


@pytest.mark.parametrize("bad", BAD)
def test_bad_states_raise_one_clear_value_error(bad, load):
    r = load("course_rp")
    x = BAD[bad](np.array([0.3, 0.2]))
    for entry, f in _entries(r).items():
        with pytest.raises(ValueError) as info:
            f(x)
        msg = str(info.value)
        assert "\n" not in msg, (entry, msg)
        assert r.name in msg or entry == "simulate", (entry, msg)      # simulate names the argument
        assert ("finite" in msg or "shape" in msg or "real" in msg), (entry, msg)


def test_the_batch_api_refuses_a_nan_anywhere_in_the_batch(load):
    r = load("panda")
    q = r.sample(200, seed=0)
    q[137, 4] = np.nan
    with pytest.raises(ValueError, match=r"q must be real, finite.*entry \(137, 4\) is nan"):
        r.mass_matrix(q)


# -- compilation: --help compiles nothing; a read-only install with an unwritable HOME works ------
def _run(cmd, env, timeout=300, cwd=None):
    t = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, cwd=cwd)
    return res, time.perf_counter() - t


def _read_only_site(tmp_path) -> Path:
    site = tmp_path / "site"
    tmp_path.chmod(0o755)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "lagdyn", site / "lagdyn", ignore=ignore)
    shutil.copytree(ROOT / "robots", site / "lagdyn" / "robots", ignore=ignore)
    shutil.copytree(ROOT / "reference", site / "reference", ignore=ignore)
    for path in [site, *site.rglob("*")]:
        mode = path.stat().st_mode
        path.chmod((mode | stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH) & ~0o222
                   | (0o111 if path.is_dir() else 0))
    return site


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                    reason="runs the CLI as the user nobody, which needs root and setpriv")
def test_a_read_only_install_with_an_unwritable_home_works():
    """As nobody, HOME and the package folder unwritable: kernels cached in /tmp/lagdyn-numba-<uid>
    with one warning line. The copy of the package sits at a path named by a hash of its sources,
    so that later runs find the kernels compiled by the first (about 15 s of CPU)."""
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted((ROOT / "lagdyn").rglob("*.py")))
                            + b"".join(p.read_bytes() for p in sorted((ROOT / "reference").rglob("*.py"))))
    tmp_path = Path("/tmp") / f"lagdyn-readonly-{digest.hexdigest()[:12]}"      # reachable by nobody
    for old in Path("/tmp").glob("lagdyn-readonly-*"):          # copies of older sources
        if old != tmp_path and old.is_dir():
            for path in [old, *old.rglob("*")]:
                if path.is_dir() and not path.is_symlink():
                    path.chmod(0o755)
            shutil.rmtree(old, ignore_errors=True)
    if not (tmp_path / "site").exists():
        staging = Path(tempfile.mkdtemp(prefix="lagdyn-readonly-", dir="/tmp"))
        _read_only_site(staging)
        staging.chmod(0o755)
        try:
            staging.rename(tmp_path)
        except OSError:                         # another session made it first
            pass
    home = Path(tempfile.mkdtemp(prefix="lagdyn-home-", dir="/tmp"))
    home.chmod(0o555)                           # exists, not writable by nobody
    work = Path(tempfile.mkdtemp(prefix="lagdyn-work-", dir="/tmp"))
    work.chmod(0o777)
    try:
        _read_only_install(tmp_path / "site", home, work)
    finally:
        shutil.rmtree(home, ignore_errors=True)
        shutil.rmtree(work, ignore_errors=True)


def _read_only_install(site, home, work):
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("NUMBA_", "XDG_", "PYTHON", "LAGDYN_", "TMP"))}
    env.update(PYTHONPATH=str(site), HOME=str(home), MPLCONFIGDIR=str(work / "mpl"),
               PYTHONDONTWRITEBYTECODE="1")
    nobody = ["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups"]
    cli = [*nobody, sys.executable, "-c", "import sys; from reference.cli import main; main()"]
    for args in (["--help"], ["--version"]):
        res, _ = _run([*cli, *args], env)
        assert res.returncode == 0, res.stderr
        assert "compiling" not in res.stderr and "warning" not in res.stderr, res.stderr
    res, seconds = _run([*cli, "show", "course_rp"], env, cwd=work)
    print(f"lagdyn show course_rp, read-only install: {seconds:.1f} s")
    assert res.returncode == 0, res.stderr[-2000:]
    warnings = [l for l in res.stderr.splitlines() if l.startswith("lagdyn: warning:")]
    assert len(warnings) == 1 and "writable" in warnings[0], res.stderr
    assert "Traceback" not in res.stderr
    cache = Path(warnings[0].split(" cached in ")[1].split(" (")[0])
    assert cache.parent == Path("/tmp") and list(cache.rglob("*.nbi")), "kernels not cached in /tmp"
    res, seconds = _run([*cli, "report", "course_rp", "--samples", "50", "--out", str(work / "reports")],
                        env, cwd=work)
    print(f"lagdyn report course_rp, read-only install: {seconds:.1f} s")
    # exit 1 is a finding the report states (e.g. an engine that cannot start as this user: MuJoCo's
    # glfw import spawns the interpreter, which nobody may not run where it lives under /root)
    assert res.returncode in (0, 1) and "Traceback" not in res.stderr, res.stderr[-2000:]
    assert (work / "reports" / "course_rp" / "report.json").exists()
