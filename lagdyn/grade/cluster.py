"""Grading a batch on a running Dask cluster (PyPI `distributed`): `lagdyn grade-batch DIR ...
--scheduler tcp://HOST:PORT`.

One task per submission: `jobs.grade_job` with the packed submission (its files, not a
path: workers need not share a file system with the grader), the robot and the assignment.
The worker unpacks it into a private staging folder and grades it in its own sandbox, as a
local worker process does; the rendered results come back here and are written as they arrive.

- A worker that dies mid-task: the scheduler runs the task again on another worker (up to
  Dask's `distributed.scheduler.allowed-failures`, then the row records the failure); a task
  that raises is retried `retries` times. Every submission gets exactly one row.
- The scheduler that dies: the grades received so far are written, the gradebook with them,
  and the batch stops with one line (`SchedulerLost`); a rerun grades only what is missing.
- The sandbox needs on each worker what it needs locally (docs/grading.md): a worker running as
  root, or with unprivileged user namespaces, gets the same isolation; the level used is
  recorded in every results.json.
"""
from __future__ import annotations

import contextlib
import itertools
import logging
import uuid

from .jobs import IN_FLIGHT_PER_SLOT, SchedulerLost, grade_job
from ..errors import RobotFileError

def connect(address: str):
    """A Client of the scheduler at `address`; a one-line error when there is none (after
    Dask's `distributed.comm.timeouts.connect`, 30 s unless configured, e.g. with the
    environment variable DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=5s)."""
    from distributed import Client
    try:
        return Client(address, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise RobotFileError("--scheduler", "", f"cannot reach a Dask scheduler at {address} "
                             f"({type(e).__name__}: {str(e)[:200]})") from None


def slots(client) -> int:
    """Worker threads in the cluster now (at least 1)."""
    try:
        return max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))
    except Exception:
        return 1


def run_on_cluster(address: str, packed, robot, a, isolation, hide, finished, retries: int = 1):
    """Send each packed submission to the cluster; call finished(path, name, outcome) as each
    result arrives (outcome: the rendered results, or the exception)."""
    with _quiet_dask():
        _run(address, packed, robot, a, isolation, hide, finished, retries)


@contextlib.contextmanager
def _quiet_dask():
    """Dask logs every reconnection attempt with a traceback; the batch reports a lost
    scheduler in one line of its own."""
    import distributed  # noqa: F401  (its loggers exist once it is imported)
    names = ["distributed"] + [n for n in logging.root.manager.loggerDict if n.startswith("distributed.")]
    logs = [logging.getLogger(n) for n in names]
    levels = [log.level for log in logs]
    for log in logs:
        log.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for log, level in zip(logs, levels):
            log.setLevel(level)


def _run(address, packed, robot, a, isolation, hide, finished, retries):
    from distributed import as_completed
    client = connect(address)
    batch = uuid.uuid4().hex[:8]
    try:
        robot_f, a_f = client.scatter([robot, a], broadcast=True, hash=False)
        pending = {}
        window = as_completed([], with_results=False, loop=client.loop)
        todo = iter(packed)
        number = itertools.count()

        def top_up():
            limit = slots(client) * IN_FLIGHT_PER_SLOT
            while len(pending) < limit:
                try:
                    s, name, job = next(todo)
                except StopIteration:
                    return
                f = client.submit(grade_job, job, robot_f, a_f, isolation, hide, pure=False,
                                  retries=retries, key=f"lagdyn-grade-{batch}-{next(number)}")
                pending[f.key] = (s, name)
                window.add(f)

        top_up()
        for f in window:
            s, name = pending.pop(f.key)
            outcome = _outcome(f, address)
            finished(s, name, outcome)
            top_up()
    finally:
        try:
            client.close(timeout=2)
        except Exception:
            pass


def _outcome(f, address):
    """The task's result, or the exception it ended with; SchedulerLost when the scheduler
    went away (Dask cancels every future it held)."""
    from distributed.client import FutureCancelledError
    try:
        return f.result()
    except FutureCancelledError as e:
        if e.reason == "scheduler-connection-lost" or f.client.status in ("closed", "connecting"):
            raise SchedulerLost(f"lost the Dask scheduler at {address}") from None
        return e
    except Exception as e:
        return e
