"""Checking the states (q, q̇, q̈, τ) given to the public API: one clear ValueError for bad input.

Accepted (ACCEPTED below): real numbers, as a numpy array or a (nested) list of Python or numpy
ints and floats, of shape (n,) for one state or (B, n) for a batch; every entry finite. Refused:
NaN and ±inf, complex numbers (even with a zero imaginary part), booleans, None, strings and any
other object, and any other shape.

Cost: a float64 array of the right shape is taken as it is (a few attribute checks, ~0.2 µs);
anything else is converted once. Finiteness is checked in one pass over the entries: inside the
compiled kernel for lagdyn.fast (a vectorised loop, well under 1 % of a call), or here with
`np.isfinite(x).all()` (≈ 1 µs plus 0.1 ns per entry) for the numpy algorithms.
"""
from __future__ import annotations

import numpy as np

ACCEPTED = "real, finite numbers (ints or floats; not booleans, complex numbers, None or strings)"
_F64 = np.dtype(np.float64)


def _has_bool(x, depth=0) -> bool:
    if isinstance(x, (bool, np.bool_)):
        return True
    if isinstance(x, (list, tuple)) and depth < 3:
        return any(_has_bool(v, depth + 1) for v in x)
    return False


def _refuse(where: str, what: str, n: int, problem: str):
    raise ValueError(f"{where}: {what} must be {ACCEPTED}, of shape ({n},) or (B, {n}); got {problem}")


def as_array(x, n: int, what: str, where: str) -> np.ndarray:
    """x as a C-contiguous, writable float64 array of shape (n,) or (B, n); finiteness not checked."""
    if type(x) is np.ndarray and x.dtype is _F64:
        a = x
    else:
        if x is None:
            _refuse(where, what, n, "None")
        if isinstance(x, (str, bytes)):
            _refuse(where, what, n, "a string")
        if _has_bool(x):
            _refuse(where, what, n, "booleans")
        try:
            a = np.asarray(x)
        except (ValueError, TypeError) as e:           # ragged nested lists
            _refuse(where, what, n, f"an array numpy cannot read ({e})")
        kind = a.dtype.kind
        if kind == "b":
            _refuse(where, what, n, "booleans")
        if kind == "c":
            _refuse(where, what, n, "complex numbers")
        if kind not in "iuf":
            _refuse(where, what, n, f"values of type {a.dtype} (e.g. None or strings)")
        a = a.astype(np.float64)
    if a.ndim not in (1, 2) or a.shape[-1] != n:
        _refuse(where, what, n, f"shape {a.shape}")
    if not (a.flags.c_contiguous and a.flags.writeable):
        a = np.array(a, dtype=np.float64, order="C")    # one kernel signature: C order, writable
    return a


def not_finite(where: str, named: dict):
    """The ValueError for the first of `named` (name -> array) holding NaN or infinity."""
    for name, a in named.items():
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(np.atleast_2d(a)))[0]
            return ValueError(f"{where}: {name} must be {ACCEPTED}; entry {tuple(int(i) for i in bad)} "
                              f"is {np.atleast_2d(a)[tuple(bad)]}")
    return ValueError(f"{where}: the state must be finite")


def batch(robot, **named):
    """(single, [arrays as (B, n)]): each checked; the batch is their broadcast; single when
    every one has shape (n,). NaN or ±inf raise (np.isfinite pass)."""
    n = robot.dof
    arrays = {k: as_array(v, n, k, robot.name) for k, v in named.items()}
    for k, a in arrays.items():
        if not np.isfinite(a).all():
            raise not_finite(robot.name, {k: a})
    single = all(a.ndim == 1 for a in arrays.values())
    flat = [a.reshape(-1, n) for a in arrays.values()]
    B = max(a.shape[0] for a in flat)
    try:
        out = [np.ascontiguousarray(np.broadcast_to(a, (B, n))) for a in flat]
    except ValueError:
        raise ValueError(f"{robot.name}: batches of different sizes "
                         f"{', '.join(f'{k} {a.shape}' for k, a in arrays.items())}") from None
    return single, out
