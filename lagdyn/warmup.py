"""A first run that compiles the kernels while it does its other work.

`compile_in_background()` (called by the command line before a command that computes) starts,
when numba's cache holds no compiled kernels for this source and machine, one process per entry
kernel (ENTRIES: `kernels.evaluate` and `kernels.evaluate_derived`, compiled at once on two
cores). The command meanwhile reads its robot and loads the engines; the first robot compiled
in it waits (lagdyn.jit.wait) until each process says that its batch kernel is cached, then
loads the kernels from the cache. The processes go on with the one-state entries and are
stopped when the command ends (lagdyn.jit.stop); what they finished stays cached.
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

ENTRIES = ("model", "derived")     # kernels.evaluate (and its one-state entries), evaluate_derived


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
                [sys.executable, "-c", f"from lagdyn import warmup; warmup.compile_all({part!r})"],
                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL))
        except OSError:        # no process to spare: the kernels compile here when first used
            break
    if jit._warming:
        atexit.register(jit.stop)
        jit.say_compiling()


def compile_all(part: str = "") -> None:
    """Compile the entry kernels of `part` (one of ENTRIES; all by default) for the argument
    types the API passes: the batch kernel first, then, after a line on stdout saying it is
    cached, the one-state entries."""
    r = load("course_rp")
    if part in ("", "derived"):
        # the velocity pass (which `evaluate` needs too) and evaluate_derived's own kernels
        # first, with the argument types the entries pass: the "model" process finds the former
        # cached when it gets there, and has by then cached the kinematics for this one
        c = arrays.of(r)
        n, one, states = r.dof, np.ones(r.dof), np.zeros((1, r.dof))
        K._velocities(n, 0, 1, states, states, c.pack, c.work, False)
        K._coriolis_matrix_into(n, 1, c.pack, c.work, np.zeros((1, n, n)), 0)
        K._cholesky_solve(np.eye(n), one, one, np.zeros(n))
    for x in (np.zeros((2, r.dof)), np.zeros(r.dof)):
        if part in ("", "model"):
            r.forward_kinematics(x), r.mass_matrix(x), r.gravity(x), r.coriolis(x, x)
            r.inverse_dynamics(x, x, x)
            if x.ndim == 1:
                r.forward_dynamics(x, x, x)
        if part in ("", "derived") and x.ndim == 2:
            r.coriolis_matrix(x, x), r.forward_dynamics(x, x, x)
        print("compiled", x.ndim, flush=True)
