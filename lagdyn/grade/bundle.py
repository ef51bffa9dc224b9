"""A Gradescope autograder: `lagdyn grade-bundle --robot R [--assignment A] --out autograder.zip`.

The zip holds, at its top (Gradescope unpacks it into /autograder/source):

- `setup.sh`: installs Python ≥ 3.11 if the image lacks it, a virtual environment with the
  bundled lagdyn wheel and its dependencies, then grades a warm-up submission once, so that
  lagdyn's numba kernels are compiled (and cached beside the installed package) and no
  student's run pays the compile.
- `run_autograder`: grades /autograder/submission into /autograder/results/results.json
  (Gradescope's format) with `python -m lagdyn.grade.bundle run`, hiding /autograder/source
  (the assignment may hold the seed) and /autograder/results from the student's code. A
  results file is written whatever happens: if lagdyn cannot even start (setup failed), the
  script writes one itself.
- the robot file, the assignment file (if any), `bundle.json` (what the bundle holds), and
  `lagdyn-<version>-py3-none-any.whl`: a wheel of the very lagdyn that built the bundle, made
  from its files as they are (`build_wheel`), so the autograder runs that exact version.

LAGDYN_AUTOGRADER_ROOT moves /autograder (for tests); LAGDYN_AUTOGRADER_PYTHON names an
interpreter that already has lagdyn, and setup.sh then installs nothing (for tests).
"""
from __future__ import annotations

import base64
import hashlib
import io
import json
import os
import sys
import time
import zipfile
from pathlib import Path

from .. import __version__

ROOT_VARIABLE = "LAGDYN_AUTOGRADER_ROOT"
PYTHON_VARIABLE = "LAGDYN_AUTOGRADER_PYTHON"
SKIP = ("__pycache__",)
SKIP_SUFFIXES = (".pyc", ".pyo", ".nbi", ".nbc")

SETUP_SH = r"""#!/usr/bin/env bash
# Gradescope runs this once, as root, when the autograder image is built.
set -euo pipefail
ROOT="${LAGDYN_AUTOGRADER_ROOT:-/autograder}"
SRC="$ROOT/source"
if [ -n "${LAGDYN_AUTOGRADER_PYTHON:-}" ]; then
    PY="$LAGDYN_AUTOGRADER_PYTHON"            # an interpreter that already has lagdyn (tests)
else
    good() { "$1" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; }
    BASE=""
    for p in python3 python3.13 python3.12 python3.11; do
        if command -v "$p" >/dev/null && good "$p"; then BASE="$p"; break; fi
    done
    if [ -z "$BASE" ]; then
        apt-get update -q
        apt-get install -y -q python3.12 python3.12-venv || apt-get install -y -q python3.11 python3.11-venv
        BASE="$(command -v python3.12 || command -v python3.11)"
    fi
    apt-get install -y -q "$(basename "$BASE")-venv" >/dev/null 2>&1 || true
    "$BASE" -m venv "$ROOT/venv"
    "$ROOT/venv/bin/python" -m pip install -q --upgrade pip
    "$ROOT/venv/bin/python" -m pip install -q "$SRC"/__WHEEL__
    PY="$ROOT/venv/bin/python"
fi
printf '%s\n' "$PY" > "$SRC/python"
# compile lagdyn's kernels now, into their cache, by grading a warm-up submission once
"$PY" -m lagdyn.grade.bundle warm
"""

RUN_AUTOGRADER = r"""#!/usr/bin/env bash
# Gradescope runs this for every submission.
ROOT="${LAGDYN_AUTOGRADER_ROOT:-/autograder}"
SRC="$ROOT/source"
RES="$ROOT/results"
mkdir -p "$RES"
rm -f "$RES/results.json"
PY="$(head -n 1 "$SRC/python" 2>/dev/null || true)"
[ -x "$PY" ] || PY="$(command -v python3 || echo python3)"
LAGDYN_AUTOGRADER_ROOT="$ROOT" "$PY" -m lagdyn.grade.bundle run
if [ ! -s "$RES/results.json" ]; then
    # lagdyn could not start at all (setup failed?): a results file all the same
    cat > "$RES/results.json" <<'JSON'
__FALLBACK__
JSON
fi
exit 0
"""

FALLBACK = {"score": 0, "execution_time": 0, "output_format": "text", "visibility": "visible",
            "output": "The autograder could not start (its setup failed), so this submission was "
                      "not graded. This is not a mistake in your code: tell your instructor.",
            "tests": [], "extra_data": {"diagnoses": [], "error": "lagdyn did not start"}}

WARM_UP = '''import numpy as np

def _n(q):
    return len(q)

def inertia_matrix(q):
    return np.zeros((_n(q), _n(q)))

def coriolis_vector(q, qd):
    return np.zeros(_n(q))

def gravity_vector(q):
    return np.zeros(_n(q))

def inverse_dynamics(q, qd, qdd):
    return np.zeros(_n(q))

def forward_dynamics(q, qd, tau):
    return np.zeros(_n(q))

def euler_step(q, qd, tau, dt):
    return np.zeros(_n(q)), np.zeros(_n(q))
'''


# -- the wheel -----------------------------------------------------------------------------
def package_files() -> dict[str, Path]:
    """Archive name -> file of the lagdyn being run: the package as it is, and the bundled
    robots (inside the package when installed, beside it in a checkout)."""
    import lagdyn
    from ..io import ROBOTS_DIR
    pkg = Path(lagdyn.__file__).resolve().parent
    out = {}
    for base, prefix in ((pkg, "lagdyn"), (Path(ROBOTS_DIR).resolve(), "lagdyn/robots")):
        if not base.is_dir():
            continue
        for p in sorted(base.rglob("*")):
            rel = p.relative_to(base)
            if p.is_file() and not any(part in SKIP for part in rel.parts) and \
                    p.suffix not in SKIP_SUFFIXES:
                out.setdefault(f"{prefix}/{rel.as_posix()}", p)
    return out


def requirements() -> list[str]:
    """lagdyn's dependencies: from the checkout's pyproject.toml when running from one, else
    from the installed distribution's metadata (extras left out)."""
    import lagdyn
    pyproject = Path(lagdyn.__file__).resolve().parent.parent / "pyproject.toml"
    if pyproject.is_file():
        import tomllib
        data = tomllib.loads(pyproject.read_text(encoding="utf-8"))
        if data.get("project", {}).get("name") == "lagdyn":
            return list(data["project"].get("dependencies", []))
    from importlib import metadata
    return [r for r in (metadata.requires("lagdyn") or []) if "extra ==" not in r]


def tree_hash(files: dict[str, Path]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode() + b"\0" + hashlib.sha256(files[name].read_bytes()).digest())
    return h.hexdigest()


def _record_hash(data: bytes) -> str:
    return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def build_wheel() -> tuple[str, bytes, str]:
    """(file name, bytes, hash of the package files) of a pure-Python wheel of this lagdyn."""
    files = package_files()
    info = f"lagdyn-{__version__}.dist-info"
    meta = "Metadata-Version: 2.1\nName: lagdyn\nVersion: {v}\nRequires-Python: >=3.11\n{reqs}".format(
        v=__version__, reqs="".join(f"Requires-Dist: {r}\n" for r in requirements()))
    extra = {f"{info}/METADATA": meta.encode(),
             f"{info}/WHEEL": b"Wheel-Version: 1.0\nGenerator: lagdyn grade-bundle\n"
                              b"Root-Is-Purelib: true\nTag: py3-none-any\n",
             f"{info}/entry_points.txt": b"[console_scripts]\nlagdyn = lagdyn.cli:main\n"}
    buf = io.BytesIO()
    record = []
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, path in files.items():
            data = path.read_bytes()
            z.writestr(_entry(name, 0o644), data)
            record.append(f"{name},{_record_hash(data)},{len(data)}")
        for name, data in extra.items():
            z.writestr(_entry(name, 0o644), data)
            record.append(f"{name},{_record_hash(data)},{len(data)}")
        record.append(f"{info}/RECORD,,")
        z.writestr(_entry(f"{info}/RECORD", 0o644), "\n".join(record) + "\n")
    return f"lagdyn-{__version__}-py3-none-any.whl", buf.getvalue(), tree_hash(files)


def _entry(name: str, mode: int) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
    info.external_attr = (0o100000 | mode) << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


# -- the bundle ----------------------------------------------------------------------------
def write_bundle(out: Path, robot_path: Path, assignment_path: Path | None = None) -> list[str]:
    """The autograder zip at `out`; returns its file list."""
    from ..files import write_atomic
    wheel_name, wheel, digest = build_wheel()
    robot_name = "robot" + "".join(robot_path.suffixes[-1:]) if robot_path.suffix else "robot.yaml"
    meta = {"lagdyn_version": __version__, "wheel": wheel_name, "package_sha256": digest,
            "robot": robot_name, "assignment": "assignment.yaml" if assignment_path else None,
            "built": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    members = {
        "setup.sh": (SETUP_SH.replace("__WHEEL__", wheel_name).encode(), 0o755),
        "run_autograder": (RUN_AUTOGRADER.replace("__FALLBACK__", json.dumps(FALLBACK)).encode(), 0o755),
        robot_name: (robot_path.read_bytes(), 0o644),
        "bundle.json": (json.dumps(meta, indent=2).encode() + b"\n", 0o644),
        wheel_name: (wheel, 0o644),
    }
    if assignment_path:
        members["assignment.yaml"] = (assignment_path.read_bytes(), 0o644)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, (data, mode) in members.items():
            z.writestr(_entry(name, mode), data)
    write_atomic(out, buf.getvalue(), make_folder=True)
    return list(members)


# -- inside the autograder -----------------------------------------------------------------
def autograder_root() -> Path:
    return Path(os.environ.get(ROOT_VARIABLE) or "/autograder")


def _meta(src: Path) -> dict:
    return json.loads((src / "bundle.json").read_text(encoding="utf-8"))


def _assignment(src: Path, meta: dict):
    from .assignment import default_assignment, load_assignment
    return load_assignment(src / meta["assignment"]) if meta.get("assignment") else default_assignment()


def _setup(src: Path):
    import lagdyn
    meta = _meta(src)
    return meta, _assignment(src, meta), lagdyn.load(src / meta["robot"])


def warm(root: Path) -> int:
    """Grade a warm-up submission (all zeros, so every mistaken model is tried too): compiles
    and caches every kernel the grading uses."""
    import tempfile
    from .grader import grade
    src = root / "source"
    _, a, robot = _setup(src)
    with tempfile.TemporaryDirectory() as tmp:
        sub = Path(tmp) / "warm_up.py"
        sub.write_text(WARM_UP)
        t0 = time.monotonic()
        r = grade(sub, robot, a, hide=[str(src)])
    print(f"lagdyn {__version__}: warm-up graded in {time.monotonic() - t0:.1f} s "
          f"(isolation {r.isolation.get('level', '?')})")
    return 0


def run(root: Path) -> int:
    """Grade root/submission into root/results/results.json, whatever happens."""
    from .grader import grade
    from .results import print_summary, write_results
    src, res = root / "source", root / "results"
    results = res / "results.json"
    a = None
    t0 = time.monotonic()
    try:
        import lagdyn
        meta = _meta(src)
        a = _assignment(src, meta)
        robot = lagdyn.load(src / meta["robot"])
        report = grade(root / "submission", robot, a, hide=[str(src), str(res)])
        write_results(report, results, res / "feedback.md")
        print_summary(report)
        return 0
    except Exception as e:                    # the grader's own failure, never the student's
        from ..files import write_atomic
        from . import messages
        lang = getattr(a, "language", None) or messages.DEFAULT
        error = f"{type(e).__name__}: {str(e)[:300]}"
        data = {**FALLBACK, "execution_time": round(time.monotonic() - t0, 3),
                "output": messages.text("feedback.grader_failed", lang, error=error),
                "extra_data": {"diagnoses": [], "error": error, "lagdyn_version": __version__}}
        write_atomic(results, json.dumps(data, indent=2, ensure_ascii=False) + "\n", make_folder=True)
        print(f"lagdyn: the grader failed: {error}", file=sys.stderr)
        return 1


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    what = argv[0] if argv else ""
    if what not in ("warm", "run"):
        print("usage: python -m lagdyn.grade.bundle warm|run  (root: $LAGDYN_AUTOGRADER_ROOT "
              "or /autograder)", file=sys.stderr)
        return 2
    return (warm if what == "warm" else run)(autograder_root())


if __name__ == "__main__":
    sys.exit(main())
