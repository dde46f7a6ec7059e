"""The report's figures (bpy-free, matplotlib's Agg backend), after the paper's Figs. 2 and 4.

proximity(): a sensor's distance to each tag over time, its acceleration zero-crossings and
the detected constraints (Fig. 2). trajectory(): the target's sensor path with a naive copy
and after Mimic, with the constraint locations (Fig. 4). Both write PNG atomically.
"""

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path):
    tmp = f"{path}.tmp-{os.getpid()}.png"
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def proximity(path, fps, sensor, distances, zero_crossings, constraints, epsilons, title=None):
    """distances: {tag name: (F,) metres}; zero_crossings: frame indices of the sensor's
    acceleration zero-crossings; constraints: dicts with frame, hold [start, end], tag;
    epsilons: {tag name: metres}."""
    fig, ax = plt.subplots(figsize=(10, 4.2))
    frames = None
    for tag, d in distances.items():
        d = np.asarray(d)
        frames = np.arange(len(d))
        line, = ax.plot(frames / fps, d, lw=1.4, label=f"distance to {tag}")
        if tag in epsilons:
            ax.axhline(epsilons[tag], color=line.get_color(), lw=0.8, ls=":", alpha=0.8)
    zc = np.asarray(list(zero_crossings), dtype=int)
    if frames is not None and len(zc):
        ymax = max(float(np.max(d)) for d in distances.values())
        ax.vlines(zc / fps, 0, ymax, colors="0.6", lw=0.6, label="acceleration zero-crossings")
    for c in constraints:
        start, end = c.get("hold", [c["frame"], c["frame"]])
        ax.axvspan(start / fps, max(end, start + 1) / fps, color="tab:red", alpha=0.18)
        ax.plot([c["frame"] / fps], [distances[c["tag"]][c["frame"]]] if c["tag"] in distances else [0],
                "v", color="tab:red", ms=8)
    ax.plot([], [], "v", color="tab:red", label="spatial constraint (hold shaded)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance (m)")
    ax.set_ylim(bottom=0)
    ax.set_title(title or f"{sensor}: proximity to tag sites and zero-crossings")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def trajectory(path, sensor, before, after, constraint_points, source=None, title=None):
    """before/after: (F, 3) world metres of the target's sensor (naive copy vs Mimic);
    source: optional (F, 3) of the source's sensor; constraint_points: [(xyz, label)]."""
    before, after = np.asarray(before), np.asarray(after)
    fig = plt.figure(figsize=(11, 4.6))
    views = [("x (m)", 0, "y (m)", 1, "top"), ("y (m)", 1, "z (m)", 2, "side"), ("x (m)", 0, "z (m)", 2, "front")]
    for k, (xl, xi, yl, yi, name) in enumerate(views):
        ax = fig.add_subplot(1, 3, k + 1)
        if source is not None:
            src = np.asarray(source)
            ax.plot(src[:, xi], src[:, yi], color="0.75", lw=1, label="source (adult)")
        ax.plot(before[:, xi], before[:, yi], color="tab:orange", lw=1.3, ls="--", label="before: joint-angle copy")
        ax.plot(after[:, xi], after[:, yi], color="tab:blue", lw=1.6, label="after: Mimic")
        for n, (point, label) in enumerate(constraint_points):
            ax.plot(point[xi], point[yi], "o", mfc="none", mec="tab:red", ms=9, mew=1.6)
            if k == 1:  # stagger labels so nearby constraints stay readable
                ax.annotate(label, (point[xi], point[yi]), textcoords="offset points", xytext=(8, 6 + 11 * (n % 3)),
                            fontsize=7, arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.6})
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(name, fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    ax.plot([], [], "o", mfc="none", mec="tab:red", label="constraint location")
    fig.legend(*fig.axes[-1].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(title or f"{sensor} on the target: before and after abstraction")
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))
    _save(fig, path)
