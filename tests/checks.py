"""Assertions the tests share (test-only: the library reports findings, it does not assert)."""
from __future__ import annotations

from reference import conformance as cf


def assert_conforms(robot, eng, q, qd, qdd, path: str = "api") -> list:
    """cf.compare(), raising AssertionError with every failing finding's message."""
    found = cf.compare(robot, eng, q, qd, qdd, path)
    bad = [f for f in found if not f.ok]
    if bad:
        raise AssertionError("\n".join(f.message() for f in bad))
    return found
