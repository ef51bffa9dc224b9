"""The picture of compare.html: both chains at a few states, overlaid, one panel per state.
matplotlib's object API on the Agg canvas (no pyplot, no display)."""
from __future__ import annotations

import io

import numpy as np

from . import match as mt

STATES = 3


def chains(comparison) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    A, B1, qs = comparison.A, comparison.B1, comparison.states[:STATES]
    L = mt.size(A)
    fig = Figure(figsize=(4.2 * len(qs), 4.4))
    FigureCanvasAgg(fig)
    for k, q in enumerate(qs):
        ax = fig.add_subplot(1, len(qs), k + 1, projection="3d")
        for robot, style, color, label in ((A, "-", "tab:blue", "A"), (B1, "--", "tab:orange", "B")):
            p, d = mt.lines(robot, q)
            a = mt.anchors(robot, p, d)
            W = robot.forward_kinematics(q)
            for i, j in enumerate(robot.joints):
                start = robot.base[:3, 3] if j.parent < 0 else a[j.parent]
                ax.plot(*np.c_[start, a[i]], style, color=color, lw=2, label=label if i == 0 else None)
                seg = np.c_[a[i] - 0.08 * L * d[i], a[i] + 0.08 * L * d[i]]
                ax.plot(*seg, "-", color=color, lw=4, alpha=0.5)
                c = W[i, :3, :3] @ robot.links[i].com + W[i, :3, 3]
                ax.scatter(*c, color=color, s=12 + 30 * min(robot.links[i].mass, 10) / 10)
        ax.set_title("q = 0" if k == 0 else f"state {k}", fontsize=10)
        ax.set_box_aspect((1, 1, 1))
        pts = np.vstack([mt.anchors(A, *mt.lines(A, q)), A.base[:3, 3][None]])
        mid, half = pts.mean(0), max(np.ptp(pts, axis=0).max() / 2, 0.1 * L) * 1.15
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return buf.getvalue()
