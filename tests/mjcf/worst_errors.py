"""Worst relative errors (conformance scale) of lagdyn against MuJoCo and Pinocchio on the MJCF
arms of this folder and on `lagdyn export`'s MJCF of every bundled robot, each engine reading
the file itself. Run from the repository root:  python tests/mjcf/worst_errors.py [STATES]"""
from __future__ import annotations

import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import lagdyn  # noqa: E402
import reference  # noqa: E402
from lagdyn.export import to_mjcf  # noqa: E402
from lagdyn.mjcf import load_mjcf  # noqa: E402
from reference import conformance as cf  # noqa: E402
from test_mjcf import ARMS, pinocchio_variant, with_source, wrap_tree  # noqa: E402

QUANTITIES = ("M", "C", "G", "tau")


def worst(robot, eng, states):
    out = dict.fromkeys(QUANTITIES, 0.0)
    for q, qd, qdd in zip(*cf.sample_states(robot, states, 1)):
        for f in cf.compare(robot, eng, q, qd, qdd):
            if f.quantity in out:
                out[f.quantity] = max(out[f.quantity], f.error)
    return out


def line(label, w):
    return f"{label:<28}" + "  ".join(f"{k} {v:.1e}" for k, v in w.items())


def main(states=100):
    tmp = Path(tempfile.mkdtemp())
    for name in ARMS:
        robot = lagdyn.load(HERE / f"{name}.xml")
        variant = pinocchio_variant(HERE / f"{name}.xml", tmp / f"{name}.xml")
        print(line(f"{name} vs mujoco", worst(robot, reference.engine("mujoco", robot), states)))
        print(line(f"{name} vs pinocchio*", worst(robot, reference.engine("pinocchio", with_source(robot, variant)), states)))
    total = {e: dict.fromkeys(QUANTITIES, 0.0) for e in ("mujoco", "pinocchio")}
    for name in cf.suite_robots():
        p = tmp / f"export_{name}.xml"
        p.write_text(to_mjcf(lagdyn.load(name)))
        robot = load_mjcf(p)
        for e in total:
            r = robot
            if e == "pinocchio" and sum(j.parent < 0 for j in robot.joints) > 1:
                root = ET.parse(p).getroot()
                wrap_tree(root)
                ET.ElementTree(root).write(tmp / f"wrapped_{name}.xml")
                r = with_source(robot, tmp / f"wrapped_{name}.xml")
            w = worst(robot, reference.engine(e, r), max(3, states // 3))
            total[e] = {k: max(total[e][k], w[k]) for k in QUANTITIES}
    for e, w in total.items():
        print(line(f"exports vs {e}", w))
    print("* Pinocchio reads a rewritten copy without what its parser lacks (tests/test_mjcf.py)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100)
