"""The report's pictures, as PNG bytes: where people would rather look than read.

    heatmap_M      worst |ΔM_ij| over the samples, per entry, for each engine
    errors         distribution of the per-sample relative error of M, C, G, τ, per engine
    sweep          M (diagonal), C, G of lagdyn (lines) and each engine (markers) along one joint

Drawn with matplotlib's object API on the Agg canvas (no pyplot, no display needed).
"""
from __future__ import annotations

import io

import numpy as np
from matplotlib.ticker import LogFormatterSciNotation, LogLocator

from .run import QUANTITIES, RobotReport
from .tables import QUANTITY_NAMES

MARKERS = {"pinocchio": "o", "mujoco": "x", "drake": "s", "rtb": "^"}
COLORS = {"pinocchio": "tab:blue", "mujoco": "tab:orange", "drake": "tab:green", "rtb": "tab:purple"}
ZERO_COLOR = "#d9d9d9"      # heatmap entries where the two agree exactly


def figures(report: RobotReport) -> dict[str, tuple[bytes, str]]:
    """name -> (PNG bytes, caption)."""
    return {name: (_png(draw()), caption) for name, (draw, caption) in drawings(report).items()}


def drawings(report: RobotReport) -> dict:
    """name -> (a function drawing the matplotlib Figure, caption), for the figures the report has."""
    out = {}
    engines = [n for n, e in report.data["engines"].items() if e["loaded"]]
    rows = {n: report.rows.get(("lagdyn", "M", n)) for n in engines}
    rows = {n: r for n, r in rows.items() if r and "_entry_max" in r}
    if rows:
        out["heatmap_M"] = (lambda: _heatmap(rows, report.data["joint_names"]),
                            "Worst |ΔM_ij| over all samples, lagdyn vs each engine (log₁₀, kg·m² or kg); "
                            "grey: exactly equal on every sample")
    if any(("lagdyn", k, n) in report.rows for k in QUANTITIES for n in engines):
        out["errors"] = (lambda: _distributions(report, engines),
                         "Distribution over the samples of the relative error max_ij |Δ| / scale; "
                         "samples where lagdyn and the engine are exactly equal are counted in the legend")
    if report.sweep:
        out["sweep"] = (lambda: _sweep(report.sweep),
                        f"M (diagonal), C and G along joint '{report.sweep['name']}', the other joints "
                        "at 0 (or their nearest limit), q̇ fixed (report.json: sweep); lagdyn as lines, "
                        "one per joint, engines as markers; below, max_i |engine − lagdyn| (log scale, "
                        "exact zeros noted, not drawn)")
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
    # zlib level 3, not 6: the same pixels, a quarter less encoding time, files within a few %
    fig.savefig(buf, format="png", pil_kwargs={"compress_level": 3})
    return buf.getvalue()


SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")


class Powers(LogFormatterSciNotation):
    """LogFormatterSciNotation's labels (10⁻¹⁶, 2×10⁻¹⁶) written in Unicode instead of mathtext:
    the same text, without parsing TeX for each label (a sixth of the drawing time)."""

    def __call__(self, x, pos=None):
        return plain(super().__call__(x, pos))


def plain(label: str) -> str:
    """'$\\mathdefault{2\\times10^{-16}}$' -> '2×10⁻¹⁶'; other labels unchanged."""
    prefix, suffix = "$\\mathdefault{", "}$"
    if not (label.startswith(prefix) and label.endswith(suffix)):
        return label
    body = label[len(prefix):-len(suffix)].replace("\\times", "×")
    base, _, power = body.partition("^")
    out = base.replace("-", "−")
    if power:
        out += power.strip("{}").translate(SUPERSCRIPT)
    return out


def _log_axis(axis):
    """Decades labelled 10ⁿ (at most about six); where the data span less than two decades, the
    minor ticks between them labelled too, so that every log axis can be read."""
    axis.set_major_locator(LogLocator(base=10, numticks=7))
    axis.set_major_formatter(Powers(base=10))
    axis.set_minor_formatter(Powers(base=10, labelOnlyBase=False, minor_thresholds=(2, 1)))
    axis.set_tick_params(which="minor", labelsize=6.5)


def _heatmap(rows: dict, names: list[str]):
    import matplotlib
    n = len(names)
    fig = _figure(5.0 * len(rows) + 1.4, 4.0, left=0.11, right=0.86, bottom=0.13, top=0.88, wspace=0.5)
    axes = fig.subplots(1, len(rows), squeeze=False)[0]
    data = {k: np.ma.masked_equal(np.asarray(r["_entry_max"], float), 0.0) for k, r in rows.items()}
    nonzero = [d.compressed() for d in data.values() if d.count()]
    lo = min((float(x.min()) for x in nonzero), default=1e-17)
    hi = max((float(x.max()) for x in nonzero), default=1e-16)
    hi = max(hi, lo * 10)
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad=ZERO_COLOR)
    norm = matplotlib.colors.LogNorm(vmin=lo, vmax=hi)
    im = None
    for ax, (name, d) in zip(axes, data.items()):
        im = ax.imshow(d, cmap=cmap, norm=norm)
        zeros = int(d.size - d.count())
        ax.set_title(f"lagdyn vs {name}" + (f"\n({zeros} of {d.size} entries exactly equal)" if zeros else ""),
                     fontsize=9)
        ticks = range(n) if n <= 12 else range(0, n, max(1, n // 8))
        ax.set_xticks(list(ticks))
        ax.set_yticks(list(ticks))
        ax.set_xticklabels([str(i) for i in ticks], fontsize=7)
        ax.set_yticklabels([f"{i} {names[i]}" if n <= 12 else str(i) for i in ticks], fontsize=7)
        ax.set_xlabel("j (joint index)")
        ax.set_ylabel("i (joint)")
    bar = fig.colorbar(im, cax=fig.add_axes((0.89, 0.13, 0.02, 0.77)))
    bar.formatter = Powers(base=10, labelOnlyBase=False)     # the colorbar's own labels, in Unicode
    bar.minorformatter = Powers(base=10, labelOnlyBase=False)
    bar.set_label("max |ΔM_ij| over the samples (kg·m², kg)")
    return fig


def _distributions(report: RobotReport, engines: list[str]):
    fig = _figure(12, 3.2, left=0.06, right=0.98, bottom=0.2, top=0.88, wspace=0.25)
    axes = fig.subplots(1, len(QUANTITIES), squeeze=False)[0]
    tol = report.data["tolerance"]
    for ax, k in zip(axes, QUANTITIES):
        for name in engines:
            row = report.rows.get(("lagdyn", k, name))
            if not row or "_per_sample_rel" not in row:
                continue
            rel = np.asarray(row["_per_sample_rel"], float)
            zero = int(np.sum(rel == 0))
            x = rel[rel > 0]
            label = name + (f" ({zero} exactly 0)" if zero else "")
            if x.size:
                bins = np.logspace(np.log10(x.min()) - 0.1, np.log10(max(x.max(), x.min() * 1.01)) + 0.1, 40)
                ax.hist(x, bins=bins, histtype="step", color=COLORS.get(name), label=label)
            else:
                ax.plot([], [], color=COLORS.get(name), label=label)
        ax.axvline(tol, color="tab:red", linestyle="--", label="tolerance")
        ax.set_xscale("log")
        _log_axis(ax.xaxis)
        ax.set_title(QUANTITY_NAMES.get(k, k))
        ax.set_xlabel("relative error (max_ij |Δ| / scale)")
        ax.legend(fontsize=6.5, loc="upper left")
    axes[0].set_ylabel("samples")
    return fig


# the quantities drawn in the sweep, their units by the types of the joints in the entry
UNITS = {"M": {"revolute": "kg·m²", "prismatic": "kg"}, "C": {"revolute": "N·m", "prismatic": "N"},
         "G": {"revolute": "N·m", "prismatic": "N"}}
TITLES = {"M": "M_ii", "C": "C_i", "G": "G_i"}


def _unit(k: str, types: list[str]) -> str:
    """'kg·m²' if every joint is revolute, 'kg' if prismatic, 'kg·m² (revolute) / kg (prismatic)' if mixed."""
    kinds = list(dict.fromkeys(types))
    if len(kinds) == 1:
        return UNITS[k][kinds[0]]
    return " / ".join(f"{UNITS[k][t]} ({t})" for t in ("revolute", "prismatic"))


def _sweep(sw: dict):
    prismatic = sw["type"] == "prismatic"
    x = sw["x"] if prismatic else np.degrees(sw["x"])
    unit = "m" if prismatic else "deg"
    names = sw.get("joint_names") or [str(i) for i in range(len(sw["q"]))]
    types = sw.get("types") or ["revolute"] * len(names)
    fig = _figure(13, 7.0, left=0.07, right=0.87, bottom=0.08, top=0.95, wspace=0.32, hspace=0.14)
    axes = fig.subplots(2, 3, sharex=True)
    own = sw["curves"]["lagdyn"]
    pick = {"M": lambda v: np.diagonal(v, axis1=1, axis2=2), "C": lambda v: v, "G": lambda v: v}
    every = max(1, len(x) // 15)                 # markers sparse enough to see the lines
    for col, k in enumerate(("M", "C", "G")):
        top, bottom = axes[0, col], axes[1, col]
        mine = pick[k](own[k])
        for i in range(mine.shape[1]):
            top.plot(x, mine[:, i], linewidth=1, color=f"C{i % 10}", label=names[i])
        zero_notes = []
        for name, curves in sw["curves"].items():
            if name == "lagdyn":
                continue
            theirs = pick[k](curves[k])
            top.plot(x[::every], theirs[::every], MARKERS.get(name, "+"), markersize=4,
                     color="black", alpha=0.6, fillstyle="none")
            err = np.abs(theirs - mine).max(axis=1)
            shown = np.where(err > 0, err, np.nan)          # an exact zero has no place on a log axis
            if np.all(err == 0):
                zero_notes.append(f"{name}: exactly 0 everywhere")
            else:
                bottom.plot(x, shown, color=COLORS.get(name), label=name)
                if np.any(err == 0):
                    zero_notes.append(f"{name}: exactly 0 at {int(np.sum(err == 0))} of {len(err)} points")
        if any(np.any(np.isfinite(line.get_ydata())) for line in bottom.get_lines()):
            bottom.set_yscale("log")
            _log_axis(bottom.yaxis)
        else:
            bottom.set_yticks([])
        if zero_notes:
            bottom.text(0.02, 0.96, "\n".join(zero_notes), transform=bottom.transAxes, va="top", fontsize=7,
                        bbox={"facecolor": "white", "edgecolor": "#bbb", "alpha": 0.9})
        u = _unit(k, types)
        top.set_title(f"{TITLES[k]} along {sw['name']}")
        top.set_ylabel(f"{TITLES[k]} ({u})")
        bottom.set_xlabel(f"{sw['name']} ({unit})")
        bottom.set_ylabel(f"max_i |Δ{k}_i| ({u})")
        if bottom.get_lines():
            bottom.legend(fontsize=7, loc="lower right")
    # one legend for the joints (the lines) and the engines (the markers), right of the plots
    handles, labels = axes[0, 0].get_legend_handles_labels()
    for name, marker in MARKERS.items():
        if name in sw["curves"]:
            handles += axes[0, 2].plot([], [], marker, color="black", fillstyle="none")
            labels.append(f"{name} (markers)")
    fig.legend(handles, labels, loc="upper left", bbox_to_anchor=(0.875, 0.95), fontsize=7.5,
               title="lagdyn, joint i", title_fontsize=8, frameon=False)
    return fig
