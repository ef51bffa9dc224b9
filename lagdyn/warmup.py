"""A first run that compiles the kernels while it does its other work.

`compile_in_background()` (called by the command line before a command that computes) starts,
when numba's cache holds no compiled kernels for this source and machine, one process per entry
kernel (ENTRIES: `kernels.evaluate` and `kernels.evaluate_derived`, compiled at once on two
cores). The command meanwhile reads its robot and loads the engines; the first robot compiled
in it waits (lagdyn.jit.wait) until each process says that its batch kernel is cached, then
loads the kernels from the cache. The processes go on, at the lowest priority, with the
one-state kernels (lagdyn.one_state) and are stopped when the command ends (lagdyn.jit.stop);
what they finished stays cached.
"""
from __future__ import annotations

import atexit
import os
import subprocess
import sys

import numba
import numpy as np

from . import arrays, jit, kernels as K
from .io import load

ENTRIES = ("model", "derived")     # kernels.evaluate, kernels.evaluate_derived


def cached() -> bool:
    """Whether the kernels' compiled code is in numba's cache for this source and machine."""
    try:
        return bool(K.evaluate._cache._cache_file._load_index())
    except Exception:          # noqa: BLE001 - numba's cache internals moved: compile in-process
        return True


def compile_in_background() -> None:
    """Start the compiling processes when the kernels are not cached (else: one file read)."""
    if jit._warming or cached():
        return
    env = dict(os.environ)
    if numba.config.CACHE_DIR:
        env["NUMBA_CACHE_DIR"] = str(numba.config.CACHE_DIR)
    for part in ENTRIES:
        try:
            jit._warming.append(subprocess.Popen(
                [sys.executable, "-c", f"from lagdyn import warmup; warmup.compile_all({part!r}, True)"],
                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL))
        except OSError:        # no process to spare: the kernels compile here when first used
            break
    if jit._warming:
        atexit.register(jit.stop)
        jit.say_compiling()


# the one-state kernels each part compiles once its batch kernel is cached (lagdyn.one_state:
# about 3 s each, so they are shared between the two processes)
ONE_STATE = {"model": ("mass", "gravity", "coriolis"), "derived": ("inverse_dynamics", "forward_dynamics")}


def compile_all(part: str = "", background: bool = False) -> None:
    """Compile the entry kernels of `part` (one of ENTRIES; all by default) for the argument
    types the API passes: the batch kernel first, then, after a line on stdout saying it is
    cached, its share of the one-state kernels (ONE_STATE), at the lowest priority when in the
    background, so that the command that started it keeps the processor."""
    r = load("course_rp")
    n, zero = r.dof, np.zeros(r.dof)
    if part in ("", "derived"):
        # the velocity pass (which `evaluate` needs too) and evaluate_derived's own kernels
        # first, with the argument types the entries pass: the "model" process finds the former
        # cached when it gets there, and has by then cached the kinematics for this one
        c = arrays.of(r)
        states = np.zeros((1, n))
        K._velocities(n, 0, 1, states, states, c.pack, c.work, False)
        K._coriolis_matrix_into(n, 1, c.pack, c.work, np.zeros((1, n, n)), 0)
        K._cholesky_solve(np.eye(n), np.ones(n), np.ones(n), np.zeros(n))
    x = np.zeros((2, n))
    if part in ("", "model"):
        r.forward_kinematics(x), r.mass_matrix(x), r.gravity(x), r.coriolis(x, x)
        r.inverse_dynamics(x, x, x)
    if part in ("", "derived"):
        r.coriolis_matrix(x, x), r.forward_dynamics(x, x, x)
    print("cached: the batch kernels", flush=True)
    if background and hasattr(os, "nice"):
        os.nice(19)
    one = {"mass": lambda: r.mass_matrix(zero), "gravity": lambda: r.gravity(zero),
           "coriolis": lambda: r.coriolis(zero, zero),
           "inverse_dynamics": lambda: r.inverse_dynamics(zero, zero, zero),
           "forward_dynamics": lambda: r.forward_dynamics(zero, zero, zero)}
    for name in (ONE_STATE[part] if part else one):
        one[name]()
    print("cached: the one-state kernels", flush=True)
