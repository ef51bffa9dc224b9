"""Reading a submission: a .py file, an .ipynb notebook, or a folder holding one of them.

Only plain data leaves this module: the cells' source text and the folder's regular files as
bytes. Symbolic links and special files are never followed (a student's link to the
grader's files must not be copied into the sandbox); nothing is compiled or run here.
"""
from __future__ import annotations

import hashlib
import json
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path

from . import messages

MAX_BYTES = 20 * 2**20
MAX_FILES = 200
SKIP_DIRS = {"__pycache__", ".git", ".ipynb_checkpoints", "__MACOSX"}


class SubmissionError(Exception):
    """The submission cannot be read at all (one line, for the student)."""


@dataclass
class Submission:
    path: Path
    kind: str                              # "py" | "ipynb"
    entry: str                             # file name of the graded file
    cells: list[dict]                      # {"source", "label"}; label "cell 3" for notebooks
    files: dict[str, bytes] = field(default_factory=dict)   # placed in the working directory
    sha256: str = ""
    skipped: list[str] = field(default_factory=list)         # links and special files left out


def read_submission(path, entry_names=(), functions=()) -> Submission:
    path = Path(path)
    try:
        st = os.lstat(path)
    except OSError as e:
        raise SubmissionError(messages.text("submission.cannot_read",
                                            file=path, error=e.strerror)) from None
    if stat.S_ISLNK(st.st_mode):
        raise SubmissionError(messages.text("submission.symlink", file=path))
    if stat.S_ISDIR(st.st_mode):
        files, skipped = _read_folder(path)
        entry = _pick_entry(path, files, entry_names, functions)
    elif stat.S_ISREG(st.st_mode):
        files, skipped = {path.name: _read_file(path)}, []
        entry = path.name
    else:
        raise SubmissionError(messages.text("submission.not_file", file=path))
    kind = _kind(entry)
    if kind is None:
        raise SubmissionError(messages.text("submission.not_source", file=path, entry=entry))
    data = files[entry]
    cells = _notebook_cells(data, entry) if kind == "ipynb" else [{"source": _text(data, entry), "label": None}]
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(name.encode("utf-8", "surrogateescape") + b"\0" + hashlib.sha256(files[name]).digest())
    return Submission(path=path, kind=kind, entry=entry, cells=cells, files=files,
                      sha256=h.hexdigest(), skipped=skipped)


def _kind(name: str):
    suffix = Path(name).suffix.lower()
    return {".py": "py", ".ipynb": "ipynb"}.get(suffix)


def _read_file(path: Path) -> bytes:
    # O_NOFOLLOW: the file may have been swapped for a link after it was listed
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as f:
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:
        raise SubmissionError(messages.text("submission.too_large",
                                            file=path.name, mb=MAX_BYTES // 2**20))
    return data


def _read_folder(root: Path):
    files, skipped, total = {}, [], 0
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and
                             not os.path.islink(os.path.join(dirpath, d)))
        for name in sorted(filenames):
            p = Path(dirpath, name)
            rel = p.relative_to(root).as_posix()
            st = os.lstat(p)
            if not stat.S_ISREG(st.st_mode):
                skipped.append(rel)
                continue
            if len(files) >= MAX_FILES:
                raise SubmissionError(messages.text("submission.too_many_files",
                                                    file=root.name, count=MAX_FILES))
            files[rel] = _read_file(p)
            total += len(files[rel])
            if total > MAX_BYTES:
                raise SubmissionError(messages.text("submission.too_large_total",
                                                    file=root.name, mb=MAX_BYTES // 2**20))
        for d in os.listdir(dirpath):
            if os.path.islink(os.path.join(dirpath, d)) and os.path.isdir(os.path.join(dirpath, d)):
                skipped.append(Path(dirpath, d).relative_to(root).as_posix())
    return files, skipped


def _pick_entry(root: Path, files, entry_names, functions) -> str:
    """The graded file of a folder: one the assignment names, the only .py/.ipynb at the top,
    or the only one that defines a graded function."""
    for name in entry_names:
        if name in files:
            return name
    top = sorted(n for n in files if "/" not in n and _kind(n))
    if len(top) == 1:
        return top[0]
    if not top:
        raise SubmissionError(messages.text("submission.no_source", file=root.name))
    defining = [n for n in top if any(f"def {f}(".encode() in files[n] for f in functions)]
    if len(defining) == 1:
        return defining[0]
    raise SubmissionError(messages.text("submission.several", file=root.name, names=', '.join(top)))


def _text(data: bytes, name: str) -> str:
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise SubmissionError(messages.text("submission.not_utf8", file=name)) from None
    if "\0" in text:
        raise SubmissionError(messages.text("submission.nul_bytes", file=name))
    return text


def _notebook_cells(data: bytes, name: str) -> list[dict]:
    import nbformat
    text = _text(data, name)
    try:
        nb = nbformat.reads(text, as_version=4)
    except (ValueError, KeyError, TypeError, RecursionError, json.JSONDecodeError) as e:
        raise SubmissionError(messages.text("submission.not_notebook",
                                            file=name, error=str(e)[:200])) from None
    except Exception as e:                     # nbformat's own validation and reader errors
        raise SubmissionError(messages.text("submission.not_notebook",
                                            file=name, error=type(e).__name__)) from None
    cells = []
    for k, cell in enumerate(nb.get("cells", []), start=1):
        if cell.get("cell_type") != "code":
            continue
        src = cell.get("source", "")
        src = "".join(src) if isinstance(src, list) else src
        if not isinstance(src, str):
            continue
        cells.append({"source": src, "label": f"cell {k}"})
    return cells
