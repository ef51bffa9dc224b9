"""One submission's sandbox across the parts of a grade."""
from __future__ import annotations

import time

from ..model import Robot
from . import messages
from .assignment import Assignment, Part
from .sandbox import Sandbox, SandboxFailure
from .scoring import PART_ARGS
from .submission import Submission


class Session:
    """The submission's sandbox across the parts: started once, started again after a
    failure that ended it (once the load itself failed, every part gets that failure)."""

    def __init__(self, sub: Submission, a: Assignment, hide, isolation, deadline):
        self.sub, self.a, self.hide, self.level, self.deadline = sub, a, hide, isolation, deadline
        self.sb: Sandbox | None = None
        self.fatal: SandboxFailure | None = None
        self.ready = None
        self.load_errors, self.notes, self.messages = [], [], []
        self.printed = ""
        self.isolation = {}
        self.starts = 0

    def _start(self) -> Sandbox:
        if self.fatal is not None:
            raise self.fatal
        if self.sb is None and time.monotonic() >= self.deadline:
            raise SandboxFailure("timeout", messages.text("diagnosis.not_run"))
        if self.sb is None:
            sb = Sandbox(self.sub.cells, self.sub.files, self.sub.entry, self.sub.kind,
                         self.a.functions(), self.a.limits, self.a.blocked_imports, self.hide,
                         self.level, self.deadline)
            self.starts += 1
            try:
                ready = sb.start()
            except SandboxFailure as f:
                self._finish(sb)
                self.fatal = f
                raise
            except BaseException:            # SandboxSetupError, KeyboardInterrupt: no leftovers
                self._finish(sb)
                raise
            if self.ready is None:
                self.ready = ready
                self.load_errors, self.notes = ready.errors, ready.notes
                self.isolation = ready.isolation
                self.messages += [messages.text("diagnosis.sandbox_note", error=e)
                                  for e in ready.isolation.get("errors", [])]
            self.sb = sb
        return self.sb

    def run(self, part: Part, robot: Robot, inputs: dict):
        """(results, failure, function used) for one part."""
        try:
            sb = self._start()
        except SandboxFailure as f:
            return [], f, None
        fn = next((f for f in part.functions if self.ready.found.get(f)), None)
        if fn is None:
            return [], None, None
        arrays = [inputs[k] for k in PART_ARGS[part.key]]
        scalars = [inputs["dt"]] if part.key == "euler_step" else []
        results = []
        try:
            for r in sb.call(fn, arrays, scalars):
                results.append(r)
        except SandboxFailure as f:
            self._finish(sb)
            self.sb = None
            if self.starts == 1:
                self.messages.append(messages.text("diagnosis.restarted", part=part.name,
                                                   message=f.message))
            return results, f, fn
        return results, None, fn

    def _finish(self, sb: Sandbox):
        if not self.printed:
            self.printed = sb.output()
        if not self.isolation:
            self.isolation = {"level": sb.level}
        sb.close()
        sb.cleanup()

    def close(self):
        if self.sb is not None:
            self._finish(self.sb)
            self.sb = None
