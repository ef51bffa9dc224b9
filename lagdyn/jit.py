"""How lagdyn's kernels are compiled: numba, cached on disk where a cache can be written.

Kernels compile on first use (importing lagdyn compiles nothing, so `lagdyn --help` is instant).
numba caches them next to the package (`__pycache__`) or under the user's cache folder; where
neither can be written (a read-only install with an unwritable HOME) they are cached in a
private temporary folder instead (/tmp/lagdyn-numba-<uid>), and the first robot used in a
process says so in one warning line. The first compilation in a process says, once, that it is
compiling; `compile_times()` reports the seconds spent per kernel (own time, callees excluded).
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numba
from numba.core import event

_notes: list[str] = []
_said = False
_times: dict[str, float] = {}
_stack: list[list] = []
_saved: list = []


def _writable(folder: Path) -> bool:
    """As numba tests a cache folder: it can be created and a file made in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
        return True
    except OSError:
        return False


def _private_temp() -> Path:
    """/tmp/lagdyn-numba-<uid>, ours alone (0700); a fresh folder if that one is not ours."""
    folder = Path(tempfile.gettempdir()) / f"lagdyn-numba-{os.getuid()}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        st = folder.stat()
        if st.st_uid == os.getuid() and not st.st_mode & 0o022 and _writable(folder):
            return folder
    except OSError:
        pass
    return Path(tempfile.mkdtemp(prefix="lagdyn-numba-"))


def _choose_cache() -> None:
    """Point numba at a temporary cache when none of its own places is writable."""
    if numba.config.CACHE_DIR and _writable(Path(numba.config.CACHE_DIR)):
        return
    if _writable(Path(__file__).parent / "__pycache__"):
        return
    from numba.misc.appdirs import AppDirs
    if _writable(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)):
        return
    folder = _private_temp()
    numba.config.CACHE_DIR = str(folder)
    _notes.append(f"lagdyn: warning: neither the package folder nor the user's cache folder is "
                  f"writable; compiled kernels are cached in {folder} (set NUMBA_CACHE_DIR to choose)")


def announce() -> None:
    """Print the cache warning, if any, once per process (called when a robot is first compiled)."""
    while _notes:
        print(_notes.pop(0), file=sys.stderr)


_COMPILING = "lagdyn: compiling the numeric kernels (first run only; cached afterwards)…"


def say_compiling() -> None:
    """Say once per process that the kernels are being compiled."""
    global _said
    if not _said:
        _said = True
        announce()
        print(_COMPILING, file=sys.stderr, flush=True)


class _Listener(event.Listener):
    """Says once that lagdyn compiles, and times each kernel's compilation."""

    def on_start(self, ev):
        d = ev.data["dispatcher"]
        if getattr(d.py_func, "__module__", "").startswith("lagdyn."):
            say_compiling()
            if not _stack:
                _saved[:] = [numba.config.OPT, numba.config.SLP_VECTORIZE]
                _settings()
            name = d.py_func.__module__.rsplit(".", 1)[-1] + "." + d.py_func.__name__
            _stack.append([name, time.perf_counter(), 0.0])

    def on_end(self, ev):
        d = ev.data["dispatcher"]
        if _stack and getattr(d.py_func, "__module__", "").startswith("lagdyn."):
            name, t0, inner = _stack.pop()
            spent = time.perf_counter() - t0
            _times[name] = _times.get(name, 0.0) + spent - inner
            if _stack:
                _stack[-1][2] += spent
            else:
                numba.config.OPT, numba.config.SLP_VECTORIZE = _saved


def compile_times() -> dict[str, float]:
    """Seconds spent compiling each lagdyn kernel in this process, by module.kernel (no entry:
    loaded from the cache); a kernel compiled for several signatures sums them."""
    return dict(_times)


def _settings() -> None:
    """LLVM settings while a lagdyn kernel compiles (other numba code in the process keeps its own):
    -O1 unless NUMBA_OPT says otherwise (on these kernels it compiled in about 3/4 of the time of
    numba's default -O3 and ran no slower, measured by `lagdyn bench`), and the SLP vectoriser on
    (numba leaves it off): it is what joins the LANES samples of each statement into one vector
    instruction (lagdyn.kernels)."""
    if "NUMBA_OPT" not in os.environ:
        numba.config.OPT = type(numba.config.OPT)(1)
    if "NUMBA_SLP_VECTORIZE" not in os.environ:
        numba.config.SLP_VECTORIZE = 1


# -- a compilation in the background (lagdyn.warmup starts it) ------------------------------
_warming: list = []          # the compiling processes, while they run


def wait() -> None:
    """Wait until the background compilation has cached the batch kernels (each process says so
    in one line, then goes on with the one-state entries); called before a robot's first kernel
    call. "" (a process that ended without saying so) leaves the compile to this process."""
    for p in _warming:
        if p.stdout is not None:
            p.stdout.readline()
            p.stdout.close()
            p.stdout = None


def stop() -> None:
    """At exit, stop the compilation if it still runs (its finished kernels stay cached)."""
    while _warming:
        p = _warming.pop()
        p.kill()
        p.wait()


def kernel(f=None, *, inline: bool = False):
    """numba.njit(cache=True) without fastmath: results must equal the literal path's.
    inline: numba inlines the function into each caller, at the IR level: kernels.sincos into
    the lanes of the batch kernels and into one_state.evaluate, one_state._mass into the pass
    (a call, with its array arguments reference-counted, costs more than their arithmetic)."""
    if f is None:
        return lambda g: kernel(g, inline=inline)
    return numba.njit(cache=True, fastmath=False, error_model="numpy",
                      inline="always" if inline else "never")(f)


_choose_cache()
event.register("numba:compile", _Listener())
