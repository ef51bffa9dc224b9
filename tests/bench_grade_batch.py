"""Throughput of grade-batch: local worker processes (--jobs) against a Dask LocalCluster of
process workers, on the same batch. A benchmark to run, not a test:

    PYTHONPATH=$PWD python tests/bench_grade_batch.py [--count 120] [--workers 2]
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import lagdyn
from lagdyn.grade.assignment import default_assignment
from lagdyn.grade.batch import grade_batch

SUB = Path(__file__).parent / "submissions"
KINDS = ["correct.py", "wrong_gravity_sign.py", "wrong_coriolis_factor.py", "wrong_joint_order.py",
         "wrong_missing_coriolis.py", "wrong_exception.py"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--count", type=int, default=120)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    from distributed import LocalCluster
    robot, a = lagdyn.load(SUB / "arm3.yaml"), default_assignment()
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "subs"
        d.mkdir()
        for k in range(args.count):
            src = (SUB / KINDS[k % len(KINDS)]).read_text()
            (d / f"student{k:04d}.py").write_text(src + f"\n# student {k}\n")
        t = time.monotonic()
        s = grade_batch(d, robot, a, Path(tmp) / "local", jobs=args.workers, summary=False)
        local = time.monotonic() - t
        print(f"local --jobs {args.workers}: {args.count} submissions in {local:.1f} s "
              f"({args.count / local:.2f}/s), {s['graded']} graded, {s['failed']} failed")
        t = time.monotonic()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        start = time.monotonic() - t
        t = time.monotonic()
        s = grade_batch(d, robot, a, Path(tmp) / "cluster", scheduler=cluster.scheduler_address,
                        summary=False)
        dask = time.monotonic() - t
        cluster.close()
        print(f"Dask LocalCluster {args.workers} workers: {args.count} submissions in {dask:.1f} s "
              f"({args.count / dask:.2f}/s; cluster start {start:.1f} s not included), "
              f"{s['graded']} graded, {s['failed']} failed")
        shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    main()
