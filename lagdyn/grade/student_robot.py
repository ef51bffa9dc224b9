"""Robot files that come from students (`student_robot:` in the assignment), read with limits.

A student's file may be hostile: a YAML alias bomb, integers of thousands of digits, nesting
thousands deep. It is never parsed in the grader's own process, which has no limits: a child
process (`python -I`, `_child_main`) parses it with a time limit, RLIMIT_AS and
RLIMIT_CPU, builds the robot to check it, and sends back the file's contents as plain JSON
(a tree: no aliases; bounded in size), from which the grader builds the same robot. Whatever
goes wrong costs only this submission: a one-line RobotFileError naming the file, in the
language being graded in (the child names its refusals by catalogue key; the grader words them).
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
    from . import messages            # here, not at the top: the reading child loads this file
    if len(raw) > MAX_BYTES:
        raise RobotFileError(name, "", messages.text("student_robot.too_large",
                                                     mb=MAX_BYTES // 2**20))
    data = _parse_in_child(name, raw, max_dof)
    try:
        return robot_from_dict(data, name), data
    except RobotFileError:
        raise
    except Exception as e:               # the child built it: this is not expected to happen
        raise RobotFileError(name, "", messages.text("student_robot.not_built",
                                                     error=type(e).__name__)) from None


def _parse_in_child(name: str, raw: bytes, max_dof: int) -> dict:
    from . import messages
    request = json.dumps({"name": name, "max_dof": max_dof}).encode()
    try:
        p = subprocess.run([sys.executable, "-I", "-B", "-c", CHILD, json.dumps(sys.path), __file__],
                           input=request + b"\n" + raw,
                           capture_output=True, timeout=SECONDS, preexec_fn=_limits,
                           env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
                                "PATH": os.environ.get("PATH", "/usr/bin:/bin")})
    except subprocess.TimeoutExpired:
        raise RobotFileError(name, "", messages.text("student_robot.too_slow",
                                                     seconds=SECONDS)) from None
    answer = _answer(p.stdout)
    if answer is None:
        memory = p.returncode in (-9, 1) or b"MemoryError" in p.stderr
        how = messages.text("student_robot.needs_memory") if memory \
            else messages.text("student_robot.reader_status", status=p.returncode)
        raise RobotFileError(name, "", messages.text("student_robot.limits", how=how))
    if not answer.get("ok"):
        raise RobotFileError(name, str(answer.get("where", ""))[:100], _refusal(answer)[:300])
    return answer["data"]


def _refusal(answer: dict) -> str:
    """The child's refusal in words: a catalogue key and its fields, or the robot file reader's
    own message (lagdyn.robotfile speaks English)."""
    from . import messages
    key, fields = answer.get("key"), answer.get("fields")
    if isinstance(key, str) and isinstance(fields, dict) and key in REFUSALS \
            and set(fields) == set(REFUSALS[key]):
        return messages.text(f"student_robot.{key}",
                             **{k: str(v)[:100] for k, v in fields.items()})
    return str(answer.get("message", "") or messages.text("student_robot.not_built", error="?"))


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
            raise _Refused("", "expands", mb=MAX_JSON // 2**20)
    except _Refused as e:
        text = json.dumps({"ok": False, "where": e.where, "message": e.message, "key": e.key,
                           "fields": e.fields})
    sys.stdout.write(text)


# what the reading child may refuse a file for: catalogue key (student_robot.KEY) -> its fields
REFUSALS = {"expands": ("mb",), "not_utf8": (), "not_yaml": ("problem",),
            "unreadable_yaml": ("error",), "too_many_joints": ("max_dof", "count"),
            "out_of_range": ("error",)}


class _Refused(Exception):
    """A refusal by catalogue key and fields (`key`), or in the robot file reader's own words
    (`message`, key None)."""

    def __init__(self, where, key=None, message="", **fields):
        super().__init__(message or key)
        self.where, self.key, self.message, self.fields = where, key, message, fields


def _child_read(name, raw, max_dof):
    import yaml

    from lagdyn.errors import RobotFileError as FileError
    from lagdyn.robotfile import robot_from_dict as build
    try:
        data = yaml.safe_load(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise _Refused("", "not_utf8") from None
    except yaml.YAMLError as e:
        problem = str(getattr(e, "problem", "") or "syntax")[:100]
        raise _Refused("", "not_yaml", problem=problem) from None
    except (RecursionError, ValueError, OverflowError) as e:
        raise _Refused("", "unreadable_yaml", error=type(e).__name__) from None
    joints = data.get("joints") if isinstance(data, dict) else None
    if isinstance(joints, list) and len(joints) > max_dof:
        raise _Refused("joints", "too_many_joints", max_dof=max_dof, count=len(joints))
    try:
        build(data, name)
    except FileError as e:
        raise _Refused(e.where, message=e.message[:300]) from None
    except (RecursionError, ValueError, OverflowError, ArithmeticError, TypeError) as e:
        raise _Refused("", "out_of_range", error=type(e).__name__) from None
    return data

