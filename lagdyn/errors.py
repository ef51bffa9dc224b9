"""The two errors a user mistake raises, each one line: `RobotFileError` for a bad robot file (it
names the file, the field and what was expected) and `UsageError` for a bad command-line value
(it names the option). The command line prints either as one line and exits with status 2."""
from __future__ import annotations

import reprlib

MAX_SHOWN = 80          # characters of a user's value echoed in a message, at most


class RobotFileError(ValueError):
    def __init__(self, file: str, where: str, message: str):
        self.file, self.where, self.message = file, where, message
        loc = f"{file}: {where}: " if where else f"{file}: "
        super().__init__(_one_line(loc + message))


class UsageError(ValueError):
    """A command-line option with a value the command cannot use."""

    def __init__(self, option: str, message: str):
        self.option, self.message = option, message
        super().__init__(_one_line(f"{option}: {message}" if option else message))


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxtuple = 2, 4, 4, 4
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = MAX_SHOWN, MAX_SHOWN, 40


def shown(value) -> str:
    """A user's value as it may appear in a message: bounded in length and in the work it takes,
    whatever the value (a huge string, a 10⁹-element alias bomb, a 5000-digit integer)."""
    if isinstance(value, str):
        text = value
    else:
        try:
            text = _REPR.repr(value)
        except Exception:                     # noqa: BLE001 - a value that cannot be shown
            text = f"<{type(value).__name__}>"
    text = " ".join(text.split())
    return text if len(text) <= MAX_SHOWN else text[:MAX_SHOWN - 3] + "..."


def _one_line(text: str) -> str:
    return " ".join(text.splitlines())
