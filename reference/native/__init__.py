"""Native peers for `lagdyn bench`: Pinocchio's C++ headers and MuJoCo's C API, built on demand.

Each program (pinocchio_bench.cpp, mujoco_bench.c beside this file) is compiled once with the
machine's compiler (g++ -O3 -march=native) against the headers the `pin`, `cmeel-eigen` and
`mujoco` wheels ship, and kept under the user's cache folder (LAGDYN_CACHE_DIR, else
XDG_CACHE_HOME or ~/.cache, else the temporary folder) keyed by a hash of the source, the flags
and the compiler. The model is written from Python (Pinocchio's Model as plain text, read
header-only by the C++ program; MuJoCo's MjModel as its MJB file), the states as float64, and
the program times each algorithm one sample at a time and writes the values of the first few
samples, which tests compare with Python Pinocchio and MuJoCo.

`NativeUnavailable` carries a one-line reason (no compiler, no headers, a failed build).
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
FLAGS = ["-O3", "-march=native", "-DNDEBUG", "-w"]
# what Pinocchio's CMake config asks of every program that includes its headers
PINOCCHIO_DEFINES = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
                     "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
PINOCCHIO_ROUTES = {"M": "crba", "C+G": "nonLinearEffects", "G": "computeGeneralizedGravity",
                    "tau": "rnea", "qdd": "aba", "Cmat": "computeCoriolisMatrix"}
MUJOCO_ROUTES = {"M": "mj_fullM", "C+G": "qfrc_bias", "G": "qfrc_bias_gravity",
                 "tau": "mj_inverse", "qdd": "mj_forward"}


class NativeUnavailable(RuntimeError):
    """This native route cannot run here; str() is a one-line reason."""


def cache_dir() -> Path:
    for base in (os.environ.get("LAGDYN_CACHE_DIR"),
                 os.environ.get("XDG_CACHE_HOME") and Path(os.environ["XDG_CACHE_HOME"]) / "lagdyn",
                 Path.home() / ".cache" / "lagdyn",
                 Path(tempfile.gettempdir()) / f"lagdyn-{os.getuid()}"):
        if not base:
            continue
        folder = Path(base) / "native"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=folder).close()
            return folder
        except OSError:
            continue
    raise NativeUnavailable("no writable cache folder for the native programs")


def _site() -> Path:
    return Path(sysconfig.get_paths()["purelib"])


def _compiler(cpp: bool) -> str:
    names = ("g++", "c++", "clang++") if cpp else ("gcc", "cc", "clang")
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    raise NativeUnavailable(f"no {'C++' if cpp else 'C'} compiler ({', '.join(names)}) on PATH")


def _command(kind: str) -> tuple[list[str], Path]:
    """The compiler command (without -o) and the source of `kind` ("pinocchio" | "mujoco")."""
    site = _site()
    if kind == "pinocchio":
        include = site / "cmeel.prefix" / "include"
        if not (include / "pinocchio" / "multibody.hpp").exists():
            raise NativeUnavailable(f"Pinocchio's headers not found under {include} (the pin wheel)")
        if not (include / "eigen3" / "Eigen").exists():
            raise NativeUnavailable(f"Eigen's headers not found under {include / 'eigen3'} (cmeel-eigen)")
        src = HERE / "pinocchio_bench.cpp"
        return ([_compiler(True), "-std=c++17", *FLAGS, *PINOCCHIO_DEFINES, "-isystem", str(include),
                 "-isystem", str(include / "eigen3"), str(src)], src)
    root = site / "mujoco"
    libs = sorted(root.glob("libmujoco.so*"))
    if not (root / "include" / "mujoco" / "mujoco.h").exists() or not libs:
        raise NativeUnavailable(f"MuJoCo's headers or libmujoco not found under {root} (the mujoco wheel)")
    src = HERE / "mujoco_bench.c"
    return ([_compiler(False), *FLAGS, "-I", str(root / "include"), str(src), str(libs[-1]),
             f"-Wl,-rpath,{root}", "-lm"], src)


def build(kind: str) -> Path:
    """The compiled program for `kind`, built on first use and cached."""
    cmd, src = _command(kind)
    try:
        version = subprocess.run([cmd[0], "--version"], capture_output=True, text=True).stdout
    except OSError as e:
        raise NativeUnavailable(f"{cmd[0]}: {e}") from None
    key = hashlib.sha256("\0".join([src.read_text(), *cmd, version]).encode()).hexdigest()[:16]
    exe = cache_dir() / f"{kind}_bench-{key}"
    if exe.exists():
        return exe
    tmp = exe.with_name(exe.name + f".{os.getpid()}.tmp")
    print(f"lagdyn bench: building the native {kind} program (once; about a minute)…", file=sys.stderr)
    res = subprocess.run([*cmd, "-o", str(tmp)], capture_output=True, text=True)
    if res.returncode != 0:
        tmp.unlink(missing_ok=True)
        first = next((l for l in res.stderr.splitlines() if "error" in l), res.stderr.strip()[:200])
        raise NativeUnavailable(f"building {src.name} failed: {first}")
    os.replace(tmp, exe)
    return exe


def write_pinocchio_model(model, path: Path) -> None:
    """Pinocchio's Model as the plain text pinocchio_bench.cpp reads."""
    lines = ["lagdyn-native-model 1 %d" % (model.njoints - 1),
             " ".join(repr(float(x)) for x in model.gravity.linear)]
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        axis = getattr(joint.extract(), "axis", np.zeros(3))
        X, I = model.jointPlacements[j], model.inertias[j]
        nums = [*np.asarray(axis, float), *np.asarray(X.rotation).ravel(), *np.asarray(X.translation),
                I.mass, *np.asarray(I.lever), *np.asarray(I.inertia).ravel()]
        name = "_".join(str(model.names[j]).split()) or f"joint{j}"
        lines.append(f"{kind} {name} {model.parents[j]} " + " ".join(repr(float(x)) for x in nums))
    path.write_text("\n".join(lines) + "\n")


def _states(eng, q, qd, qdd, tau) -> np.ndarray:
    Q, V = eng.to_engine_q(q), eng.to_engine_v(qd)
    A, T = eng.to_engine_v(qdd), eng.to_engine_v(tau)
    return np.ascontiguousarray(np.concatenate([Q, V, A, T], axis=1), dtype=np.float64)


def _run(exe: Path, model_file: Path, records: np.ndarray, repeats: int, check: int, folder: Path):
    states = folder / "states.bin"
    values = folder / "values.bin"
    records.tofile(states)
    res = subprocess.run([str(exe), str(model_file), str(states), str(len(records)), str(repeats),
                          str(values), str(check)], capture_output=True, text=True)
    if res.returncode != 0:
        raise NativeUnavailable(f"{exe.name} failed: {res.stderr.strip().splitlines()[-1:]}")
    times = {}
    for line in res.stdout.splitlines():
        name, ns = line.split()
        times[name] = float(ns) / 1e3                    # µs per sample
    return times, np.fromfile(values, dtype=np.float64)


def pinocchio(eng, q, qd, qdd, tau, repeats=5, check=0):
    """({algorithm: µs per sample}, {name: values (check, ...)}) of native Pinocchio."""
    exe = build("pinocchio")
    with tempfile.TemporaryDirectory(prefix="lagdyn-native-") as tmp:
        folder = Path(tmp)
        write_pinocchio_model(eng.model, folder / "model.txt")
        times, raw = _run(exe, folder / "model.txt", _states(eng, q, qd, qdd, tau), repeats, check, folder)
    nv = eng.model.nv
    sizes = {"M": nv * nv, "nle": nv, "G": nv, "tau": nv, "qdd": nv, "Cmat": nv * nv}
    return times, _split(raw, sizes, check, square=("M", "Cmat"), nv=nv, order="F")


def mujoco(eng, q, qd, qdd, tau, repeats=5, check=0):
    """({quantity: µs per sample}, {name: values (check, ...)}) of MuJoCo's C API."""
    import mujoco as mj
    exe = build("mujoco")
    with tempfile.TemporaryDirectory(prefix="lagdyn-native-") as tmp:
        folder = Path(tmp)
        mj.mj_saveModel(eng.model, str(folder / "model.mjb"), None)
        times, raw = _run(exe, folder / "model.mjb", _states(eng, q, qd, qdd, tau), repeats, check, folder)
    nv = eng.model.nv
    sizes = {"M": nv * nv, "bias": nv, "G": nv, "tau": nv, "qdd": nv}
    return times, _split(raw, sizes, check, square=("M",), nv=nv, order="C")


def _split(raw, sizes, check, square, nv, order):
    per = sum(sizes.values())
    raw = raw.reshape(check, per) if check else raw.reshape(0, per)
    out, at = {}, 0
    for name, size in sizes.items():
        x = raw[:, at:at + size]
        at += size
        if name in square:                               # Eigen stores column-major
            x = x.reshape(-1, nv, nv)
            x = x.transpose(0, 2, 1) if order == "F" else x
        out[name] = x
    return out
