"""Robot files that come from students (`student_robot:` in the assignment), read with limits.

A student's file may be hostile: a YAML alias bomb, integers of thousands of digits, nesting
thousands deep. It is never parsed in the grader's own process, which has no limits: a child
process (`python -I`, `_child_main`) parses it with a time limit, RLIMIT_AS and
RLIMIT_CPU, builds the robot to check it, and sends back the file's contents as plain JSON
(a tree: no aliases; bounded in size), from which the grader builds the same robot. Whatever
goes wrong costs only this submission: a one-line RobotFileError naming the file.
"""
from __future__ import annotations

import copy
import hashlib
import json
import os
import resource
import subprocess
import sys

from ..errors import RobotFileError
from ..model import Robot
from ..robotfile import robot_from_dict

MAX_BYTES = 2**20                  # the file
MAX_JSON = 4 * 2**20               # its contents as the child sends them back
MEMORY_BYTES = 1 << 30             # RLIMIT_AS of the reading child
SECONDS = 5                        # wall time of the reading child (CPU: the same)
MAX_DOF = 12
RECURSION = 600                    # a robot file nests a few levels; YAML's reader recurses
# the child loads this file alone (not the grader around it), under its package's name
CHILD = ("import importlib.util, json, sys\nsys.path[:] = json.loads(sys.argv[1])\n"
         "spec = importlib.util.spec_from_file_location('lagdyn.grade.student_robot', sys.argv[2])\n"
         "module = importlib.util.module_from_spec(spec)\nspec.loader.exec_module(module)\n"
         "module._child_main()\n")


_read: dict[tuple, tuple[Robot, dict]] = {}      # a batch reads each file twice


def read_student_robot(name: str, raw: bytes, max_dof: int = MAX_DOF) -> tuple[Robot, dict]:
    """(robot, the file's contents) of the robot file `raw` named `name` (for messages)."""
    key = (name, hashlib.sha256(raw).hexdigest(), max_dof)
    if key not in _read:
        if len(_read) > 64:
            _read.clear()
        _read[key] = _read_once(name, raw, max_dof)
    robot, data = _read[key]
    return robot, copy.deepcopy(data)


def _read_once(name: str, raw: bytes, max_dof: int) -> tuple[Robot, dict]:
    if len(raw) > MAX_BYTES:
        raise RobotFileError(name, "", f"larger than {MAX_BYTES // 2**20} MB")
    data = _parse_in_child(name, raw, max_dof)
    try:
        return robot_from_dict(data, name), data
    except RobotFileError:
        raise
    except Exception as e:               # the child built it: this is not expected to happen
        raise RobotFileError(name, "", f"cannot be read ({type(e).__name__})") from None


def _parse_in_child(name: str, raw: bytes, max_dof: int) -> dict:
    request = json.dumps({"name": name, "max_dof": max_dof}).encode()
    try:
        p = subprocess.run([sys.executable, "-I", "-B", "-c", CHILD, json.dumps(sys.path), __file__],
                           input=request + b"\n" + raw,
                           capture_output=True, timeout=SECONDS, preexec_fn=_limits,
                           env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                                "PATH": os.environ.get("PATH", "/usr/bin:/bin")})
    except subprocess.TimeoutExpired:
        raise RobotFileError(name, "", f"took longer than {SECONDS} s to read (too large or "
                             "too deeply nested)") from None
    answer = _answer(p.stdout)
    if answer is None:
        how = "it needs too much memory" if p.returncode in (-9, 1) or b"MemoryError" in p.stderr \
            else f"the reader ended with status {p.returncode}"
        raise RobotFileError(name, "", f"cannot be read within the grader's limits ({how}: "
                             "e.g. YAML aliases that expand to a huge document)")
    if not answer.get("ok"):
        raise RobotFileError(name, str(answer.get("where", ""))[:100],
                             str(answer.get("message", "cannot be read"))[:300])
    return answer["data"]


def _answer(out: bytes):
    if len(out) > MAX_JSON:
        return None
    try:
        answer = json.loads(out)
    except (ValueError, RecursionError):
        return None
    return answer if isinstance(answer, dict) else None


def _limits():
    """In the reading child before exec."""
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (SECONDS, SECONDS + 1))
    resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


# -- the reading child --------------------------------------------------------------------
def _child_main():
    line, _, raw = sys.stdin.buffer.read(MAX_BYTES + 65536).partition(b"\n")
    request = json.loads(line)
    sys.setrecursionlimit(RECURSION)
    try:
        data = _child_read(request["name"], raw, request["max_dof"])
        text = json.dumps({"ok": True, "data": data}, default=str)
        if len(text) > MAX_JSON:
            raise _Refused("", f"its contents expand to more than {MAX_JSON // 2**20} MB "
                           "(YAML aliases?)")
    except _Refused as e:
        text = json.dumps({"ok": False, "where": e.where, "message": e.message})
    sys.stdout.write(text)


class _Refused(Exception):
    def __init__(self, where, message):
        super().__init__(message)
        self.where, self.message = where, message


def _child_read(name, raw, max_dof):
    import yaml

    from lagdyn.errors import RobotFileError as FileError
    from lagdyn.robotfile import robot_from_dict as build
    try:
        data = yaml.safe_load(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise _Refused("", "not UTF-8 text") from None
    except yaml.YAMLError as e:
        raise _Refused("", f"not valid YAML ({str(getattr(e, 'problem', '') or 'syntax')[:100]})") from None
    except (RecursionError, ValueError, OverflowError) as e:
        raise _Refused("", f"not readable YAML ({type(e).__name__}: nested too deeply or a "
                       "number too long)") from None
    joints = data.get("joints") if isinstance(data, dict) else None
    if isinstance(joints, list) and len(joints) > max_dof:
        raise _Refused("joints", f"at most {max_dof} joints can be graded, got {len(joints)}")
    try:
        build(data, name)
    except FileError as e:
        raise _Refused(e.where, e.message[:300]) from None
    except (RecursionError, ValueError, OverflowError, ArithmeticError, TypeError) as e:
        raise _Refused("", f"cannot be read ({type(e).__name__}: a value out of range or "
                       "nested too deeply)") from None
    return data

