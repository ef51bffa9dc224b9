"""The report's pictures, as PNG bytes: where people would rather look than read.

    heatmap_M      worst |ΔM_ij| over the samples, per entry, for each engine
    errors         distribution of the per-sample relative error of M, C, G, τ, per engine
    sweep          M (diagonal), C, G of lagdyn (lines) and each engine (markers) along one joint

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no display needed).
"""
from __future__ import annotations

import io

import numpy as np
from matplotlib.ticker import NullFormatter

from .run import QUANTITIES, RobotReport

FLOOR = 1e-18          # below double rounding of any SI quantity: where exact zeros are drawn
MARKERS = {"pinocchio": "o", "mujoco": "x"}
COLORS = {"pinocchio": "tab:blue", "mujoco": "tab:orange"}


def figures(report: RobotReport) -> dict[str, tuple[bytes, str]]:
    """name -> (PNG bytes, caption)."""
    out = {}
    engines = [n for n, e in report.data["engines"].items() if e["loaded"]]
    rows = {n: report.rows.get(("lagdyn", "M", n)) for n in engines}
    rows = {n: r for n, r in rows.items() if r and "_entry_max" in r}
    if rows:
        out["heatmap_M"] = (_png(_heatmap(rows, report.data["joint_names"])),
                            "Worst |ΔM_ij| over all samples, lagdyn vs each engine (log₁₀, N·m·s²)")
    if any(("lagdyn", k, n) in report.rows for k in QUANTITIES for n in engines):
        out["errors"] = (_png(_distributions(report, engines)),
                         "Distribution over the samples of the relative error max_ij |Δ| / scale")
    if report.sweep:
        out["sweep"] = (_png(_sweep(report.sweep)),
                        f"M (diagonal), C and G along joint '{report.sweep['name']}', the other joints "
                        "at 0 (or their nearest limit), q̇ fixed (report.json: sweep); lagdyn as lines, "
                        "engines as markers; below, max_i |engine − lagdyn|")
    return out


def _figure(w, h, **margins):
    """A figure with fixed margins: matplotlib's automatic layouts would triple the drawing time."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=100)
    fig.subplots_adjust(**{"left": 0.07, "right": 0.97, "bottom": 0.15, "top": 0.88, "wspace": 0.3,
                           **margins})
    return fig


def _png(fig) -> bytes:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def _heatmap(rows: dict, names: list[str]):
    n = len(names)
    fig = _figure(4.2 * len(rows) + 1.2, 4.0, left=0.08, right=0.86, bottom=0.13, top=0.9)
    axes = fig.subplots(1, len(rows), squeeze=False)[0]
    data = {k: np.log10(np.maximum(r["_entry_max"], FLOOR)) for k, r in rows.items()}
    lo = min(float(d.min()) for d in data.values())
    hi = max(float(d.max()) for d in data.values())
    hi = max(hi, lo + 1)
    im = None
    for ax, (name, d) in zip(axes, data.items()):
        im = ax.imshow(d, cmap="viridis", vmin=lo, vmax=hi)
        ax.set_title(f"lagdyn vs {name}")
        ax.set_xticks(range(n))
        ax.set_yticks(range(n))
        labels = [str(i) for i in range(n)]
        ax.set_xticklabels(labels, fontsize=7)
        ax.set_yticklabels(labels, fontsize=7)
        ax.set_xlabel("j")
        ax.set_ylabel("i")
    fig.colorbar(im, cax=fig.add_axes((0.89, 0.13, 0.02, 0.77)), label="log₁₀ max |ΔM_ij|")
    return fig


def _distributions(report: RobotReport, engines: list[str]):
    fig = _figure(12, 3.0, left=0.06, right=0.98, bottom=0.18, top=0.88, wspace=0.25)
    axes = fig.subplots(1, len(QUANTITIES), squeeze=False)[0]
    tol = report.data["tolerance"]
    for ax, k in zip(axes, QUANTITIES):
        for name in engines:
            row = report.rows.get(("lagdyn", k, name))
            if not row or "_per_sample_rel" not in row:
                continue
            x = np.log10(np.maximum(row["_per_sample_rel"], FLOOR))
            ax.hist(x, bins=40, histtype="step", color=COLORS.get(name), label=name)
        ax.axvline(np.log10(tol), color="tab:red", linestyle="--", label="tolerance")
        ax.set_title(k)
        ax.set_xlabel("log₁₀ relative error")
    axes[0].set_ylabel("samples")
    axes[0].legend(fontsize=7)
    return fig


def _sweep(sw: dict):
    x = sw["x"] if sw["type"] == "prismatic" else np.degrees(sw["x"])
    unit = "m" if sw["type"] == "prismatic" else "deg"
    fig = _figure(12, 6.5, left=0.07, right=0.98, bottom=0.09, top=0.95, wspace=0.28, hspace=0.12)
    axes = fig.subplots(2, 3, sharex=True)
    own = sw["curves"]["lagdyn"]
    pick = {"M": lambda v: np.diagonal(v, axis1=1, axis2=2), "C": lambda v: v, "G": lambda v: v}
    titles = {"M": "M_ii", "C": "C_i", "G": "G_i"}
    every = max(1, len(x) // 15)                 # markers sparse enough to see the lines
    for col, k in enumerate(("M", "C", "G")):
        top, bottom = axes[0, col], axes[1, col]
        mine = pick[k](own[k])
        for i in range(mine.shape[1]):
            top.plot(x, mine[:, i], linewidth=1, label=f"{k}{i}" if col == 0 else None)
        for name, curves in sw["curves"].items():
            if name == "lagdyn":
                continue
            theirs = pick[k](curves[k])
            top.plot(x[::every], theirs[::every], MARKERS.get(name, "+"), markersize=4,
                     color="black", alpha=0.6, fillstyle="none")
            err = np.abs(theirs - mine).max(axis=1)
            bottom.semilogy(x, np.maximum(err, FLOOR), color=COLORS.get(name), label=name)
        bottom.yaxis.set_minor_formatter(NullFormatter())     # keeps the labels off the axis title
        top.set_title(f"{titles[k]} along {sw['name']}")
        bottom.set_xlabel(f"{sw['name']} ({unit})")
        bottom.set_ylabel(f"max_i |Δ{k}|")
    handles = [axes[1, c].get_legend_handles_labels() for c in range(3)]
    if handles[0][0]:
        axes[1, 0].legend(fontsize=7)
    for name, marker in MARKERS.items():
        if name in sw["curves"]:
            axes[0, 2].plot([], [], marker, color="black", fillstyle="none", label=name)
    axes[0, 2].legend(fontsize=7)
    return fig
