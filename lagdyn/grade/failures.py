"""How running a submission can fail: the child's fault, or the grader's own."""


class SandboxFailure(Exception):
    """The child is gone or misbehaved: `code` is a diagnosis code (timeout, memory, crash,
    protocol), `message` says what happened in words."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code, self.message = code, message


class SandboxSetupError(RuntimeError):
    """The sandbox itself could not be set up (before any student code ran): the grader's
    problem, reported to the instructor, never blamed on the submission."""
