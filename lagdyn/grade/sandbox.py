"""Running untrusted student code in a separate process: spawning it, talking to it, limiting
its time, and ending it. What the child may see and do is decided in `policy.py`; what the
grader accepts from it in `channel.py`; the child's own side is `child.py`.

The grader sends inputs (q, q̇, ...) to the child and reads back raw float64 bytes with a length
check; reference values and the sample seed never leave the grader. Per-call and total
deadlines end the child (at the namespace levels the whole PID namespace dies with it).
"""
from __future__ import annotations

import base64
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import channel, messages, policy
from .channel import CallResult, Ready
from .failures import SandboxFailure, SandboxSetupError
from .policy import Limits, available_isolation

__all__ = ["CallResult", "Limits", "Ready", "Sandbox", "SandboxFailure", "SandboxSetupError",
           "available_isolation"]

CHILD = Path(__file__).with_name("child.py")
# Where other people's and scratch files live. The child sees none of them (the allow-list
# shows only Python's own folders, wherever they lie); kept for callers that check placement.
PRIVATE_DIRS = ("/tmp", "/var/tmp", "/home", "/root", "/run", "/mnt", "/media", "/srv")
STALE_SECONDS = 600
CHILD_ENV = {"PATH": "/usr/local/bin:/usr/bin:/bin", "LANG": "C.UTF-8", "MPLBACKEND": "Agg",
             "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


class Sandbox:
    """One child process running one submission. Use as a context manager."""

    def __init__(self, cells, files: dict[str, bytes], filename: str, kind: str, functions,
                 limits: Limits, blocked=(), hide=(), isolation: str = "auto",
                 deadline: float | None = None):
        self.cells, self.files, self.filename, self.kind = cells, files, filename, kind
        self.functions = list(functions)
        self.limits, self.blocked, self.hide = limits, list(blocked), list(hide)
        self.level = available_isolation() if isolation == "auto" else isolation
        self.deadline = deadline if deadline is not None else time.monotonic() + limits.total_seconds
        self.proc = None
        self.buffer = b""
        self.progress = None                 # the cell running when the load was cut short
        self.ready: Ready | None = None

    # -- life cycle ----------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        self.cleanup()

    def start(self) -> Ready:
        """Start the child, send it the submission, wait until its top-level code has run."""
        _sweep_stale_boxes()
        self.box = tempfile.mkdtemp(prefix=f"lagdyn-grade-{os.getpid()}-")
        os.chmod(self.box, 0o711)
        workdir = os.path.join(self.box, "work")
        root = os.path.join(self.box, "root")      # the child's own file system is built here
        os.makedirs(workdir)
        os.makedirs(root)
        self._spawn(workdir)
        setup = self._setup(root, workdir)
        load_deadline = min(self.deadline, time.monotonic() + self.limits.load_seconds)
        try:
            self._send({"type": "setup", "setup": setup}, b"", load_deadline)
            header = self._await_ready(load_deadline)
        except SandboxFailure as f:
            out_of_time = f.code == "timeout" and time.monotonic() >= self.deadline
            if self.progress is None and not out_of_time:   # no student code has run yet
                tail = self.output(20000).strip().splitlines()[-1:] or [""]
                raise SandboxSetupError(f"{self.level} sandbox: {f.message}; {tail[0][:300]}") from None
            raise
        self.ready = channel.ready(header, self.functions, self.level)
        return self.ready

    def _spawn(self, workdir):
        self.capture = tempfile.TemporaryFile(dir=self.box)   # stdout and stderr of the child
        req_r, self.req_w = os.pipe()
        self.resp_r, resp_w = os.pipe()
        cmd = [*policy.launcher(self.level), sys.executable, "-I", "-B", "-u", str(CHILD),
               str(req_r), str(resp_w)]
        env = {**CHILD_ENV, "TMPDIR": workdir, "HOME": workdir,
               "MPLCONFIGDIR": os.path.join(workdir, ".matplotlib")}
        linux = sys.platform.startswith("linux")
        self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=self.capture,
                                     stderr=self.capture, pass_fds=(req_r, resp_w), env=env,
                                     cwd=self.box, start_new_session=True,
                                     preexec_fn=_die_with_parent if linux else None)
        os.close(req_r)
        os.close(resp_w)

    def _setup(self, root, workdir) -> dict:
        """The setup message: isolation steps, limits, the submission's cells and files."""
        files = {**_matplotlib_cache(), **self.files}
        isolation = policy.isolation_setup(self.level, self.blocked, self.hide, root, workdir)
        self.uid = isolation["uid"]
        return {
            "isolation": isolation,
            "limits": policy.rlimits(self.limits, self.level),
            "workdir": workdir, "filename": self.filename, "kind": self.kind,
            "module_name": "submission" if self.kind == "py" else "__main__",
            "cells": self.cells, "magics": True,
            "files": {k: base64.b64encode(v).decode() for k, v in files.items()},
            "functions": self.functions, "blocked": self.blocked,
        }

    def _await_ready(self, deadline) -> dict:
        """The child's `ready` header, after any `progress` ones (cells starting)."""
        while True:
            header, _ = self._recv(deadline, messages.text("sandbox.while_loading"))
            if header.get("type") == "fatal" and self.progress is None:
                h = channel.read(header, ("fatal",))
                raise SandboxSetupError(f"{self.level} sandbox: {h['message']}")
            h = channel.read(header, ("progress", "ready"))
            if h["type"] == "ready":
                return h
            self.progress = h["cell"]

    def call(self, function: str, arrays, scalars=()):
        """Call `function` on each sample: arrays are (B, ...) stacks, one row per call.
        Yields a CallResult per sample; raises SandboxFailure when the child dies, misbehaves
        or a call exceeds its time."""
        arrays = [np.ascontiguousarray(a, dtype="<f8") for a in arrays]
        B = arrays[0].shape[0]
        header = {"type": "call", "function": function, "count": B,
                  "shapes": [list(a.shape) for a in arrays], "scalars": [float(s) for s in scalars]}
        self._send(header, b"".join(a.tobytes() for a in arrays), self.deadline)
        for s in range(B):
            deadline = min(self.deadline, time.monotonic() + self.limits.call_seconds)
            what = messages.text("sandbox.in_call", function=function, sample=s + 1)
            h, payload = self._recv(deadline, what,
                                    per_call=deadline < self.deadline)
            yield channel.result(channel.read(h, ("result",)), payload, s)

    def output(self, limit: int = 4000) -> str:
        """What the submission printed (stdout and stderr), at most `limit` characters."""
        try:
            self.capture.seek(0)
            data = self.capture.read(limit * 4 + 1)
        except (AttributeError, OSError, ValueError):
            return ""
        return channel.text(data.decode("utf-8", "replace"), limit, keep_newlines=True)

    def close(self):
        if self.proc is None:
            return
        if self.proc.poll() is None:
            try:                             # a clean exit lets the launcher account its CPU time
                self._send({"type": "bye"}, b"", time.monotonic() + 0.2)
                self.proc.wait(timeout=0.5)
            except (SandboxFailure, subprocess.TimeoutExpired):
                pass
        self._kill()
        self._clear_keys()
        for fd in (self.req_w, self.resp_r):
            try:
                os.close(fd)
            except OSError:
                pass
        self.proc = None

    def _clear_keys(self):
        """A sandbox uid whose keyrings were not its own namespace's: emptied once it is gone."""
        uid = getattr(self, "uid", None)
        own = self.ready is not None and self.ready.isolation.get("own_user_namespace")
        if uid is not None and not own:
            policy.clear_keys(uid)

    def cleanup(self):
        """Remove the scratch box (after `output()` has been read)."""
        try:
            self.capture.close()
        except (AttributeError, OSError):
            pass
        shutil.rmtree(getattr(self, "box", ""), ignore_errors=True)

    def exit_description(self) -> str:
        rc = self.proc.poll() if self.proc else None
        if rc is None:
            return messages.text("sandbox.still_running")
        if rc < 0:
            return messages.text("sandbox.killed_by", signal=signal.Signals(-rc).name)
        if rc > 128 and self.level in ("root", "userns"):      # unshare reports child signals so
            try:
                return messages.text("sandbox.killed_by", signal=signal.Signals(rc - 128).name)
            except ValueError:
                pass
        return messages.text("sandbox.exited", status=rc)

    # -- internals -----------------------------------------------------------------------
    def _kill(self):
        """SIGKILL the namespace's init (every process in the PID namespace dies with it), then
        the process group of the launcher."""
        pid = self.proc.pid
        try:
            with open(f"/proc/{pid}/task/{pid}/children") as f:
                children = [int(c) for c in f.read().split()]
        except OSError:
            children = []
        if self.level in ("root", "userns"):
            for c in children:
                _signal(c)
        try:
            os.killpg(pid, signal.SIGKILL)
        except OSError:
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            pass

    def _send(self, header, payload, deadline):
        data = memoryview(channel.encode(header, payload))
        while data:
            left = deadline - time.monotonic()
            if left <= 0:
                self._fail_timeout(messages.text("sandbox.while_sending"))
            try:
                _, w, _ = select.select([], [self.req_w], [], min(left, 0.2))
                if w:
                    data = data[os.write(self.req_w, data[:65536]):]
            except (BrokenPipeError, OSError):
                raise self._dead(messages.text("sandbox.while_receiving")) from None

    def _recv(self, deadline, what, per_call=False):
        hlen, plen = channel.lengths(self._read(12, deadline, what, per_call))
        raw = self._read(hlen, deadline, what, per_call)
        payload = self._read(plen, deadline, what, per_call)
        return channel.decode(raw), payload

    def _read(self, n, deadline, what, per_call):
        while len(self.buffer) < n:
            left = deadline - time.monotonic()
            if left <= 0:
                self._fail_timeout(what, per_call)
            r, _, _ = select.select([self.resp_r], [], [], min(left, 0.2))
            if r:
                chunk = os.read(self.resp_r, 1 << 20)
                if not chunk:
                    raise self._dead(what)
                self.buffer += chunk
            elif self.proc.poll() is not None and not select.select([self.resp_r], [], [], 0)[0]:
                raise self._dead(what)
        out, self.buffer = self.buffer[:n], self.buffer[n:]
        return out

    def _fail_timeout(self, what, per_call=False):
        self._kill()
        if per_call:
            raise SandboxFailure("timeout", messages.text(
                "sandbox.no_answer", seconds=f"{self.limits.call_seconds:g}", what=what))
        if self.progress is not None and self.ready is None:
            cell = messages.text("sandbox.running_cell", cell=self.progress) \
                if self.progress.startswith("cell") else ""
            raise SandboxFailure("timeout", messages.text("sandbox.load_too_long", cell=cell))
        raise SandboxFailure("timeout", messages.text("sandbox.total_time", what=what))

    def _dead(self, what) -> SandboxFailure:
        try:                                 # let the launcher report how the child ended
            self.proc.wait(timeout=1)
        except subprocess.TimeoutExpired:
            pass
        self._kill()
        how = self.exit_description()
        tail = self.output(20000)[-3000:]
        if any(w in tail for w in ("MemoryError", "Cannot allocate memory", "bad_alloc")):
            return SandboxFailure("memory", messages.text("sandbox.out_of_memory", what=what,
                                                          how=how))
        if "SIGXCPU" in how:
            return SandboxFailure("timeout", messages.text("sandbox.cpu_time", what=what, how=how))
        return SandboxFailure("crash", messages.text("sandbox.ended", what=what, how=how))


_swept = []


def _sweep_stale_boxes():
    """Remove the scratch folders left by killed graders: named after a pid that is gone, and
    older than STALE_SECONDS (a pid may be reused, or belong to another PID namespace)."""
    if _swept or not sys.platform.startswith("linux"):
        return
    _swept.append(True)
    now = time.time()
    for p in Path(tempfile.gettempdir()).glob("lagdyn-grade-*-*"):
        pid = p.name.split("-")[2]
        try:
            old = now - p.stat().st_mtime > STALE_SECONDS
        except OSError:
            continue
        if pid.isdigit() and old and not os.path.exists(f"/proc/{pid}"):
            shutil.rmtree(p, ignore_errors=True)


def _matplotlib_cache() -> dict[str, bytes]:
    """The grader's matplotlib font list, so that a notebook importing matplotlib in the fresh
    sandbox does not spend seconds rebuilding it (found without importing matplotlib)."""
    base = os.environ.get("MPLCONFIGDIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "matplotlib")
    out = {}
    for p in sorted(Path(base).glob("fontlist-v*.json"))[-1:]:
        try:
            if p.stat().st_size < 4 * 2**20:
                out[f".matplotlib/{p.name}"] = p.read_bytes()
        except OSError:
            pass
    return out


def _die_with_parent():
    """In the forked child before exec: SIGKILL when the grader dies (PR_SET_PDEATHSIG), so a
    killed grader leaves no sandbox behind."""
    import ctypes
    ctypes.CDLL(None).prctl(1, signal.SIGKILL, 0, 0, 0)


def _signal(pid):
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
