"""Figures of a batch run (matplotlib, Agg): pressure heatmaps and population plots.

* ``heatmap_figure``: lowest peak back pressure over the non-contact axes at each
  ``(d_b, d_t)`` cell; cells with no feasible combination hatched by the constraint failing most
  often there (one hatch per constraint, in the legend); the patient's optimum marked.
* ``population_figure``: the best feasible placement (back and thigh contact) and its peak back
  pressure against height and BMI, per sex.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from transfer_planner.io import pyplot, write_png_atomic

__all__ = ["heatmap_figure", "population_figure"]

HATCHES = ("//", "\\\\", "xx", "..", "++", "oo", "--", "||", "**")




def heatmap_figure(path: Path, description, summary, p: int) -> Path:
    """Write the heatmap of patient ``p`` to ``path`` (PNG)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Patch, Rectangle

    plt = pyplot()
    hm = summary.heatmaps[p]
    ab, at = description.axis("back"), description.axis("thigh")
    xb, xt = ab.values(), at.values()
    shown = np.where(np.isfinite(hm["min_feasible"]), hm["min_feasible"], hm["min_all"])
    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=110)
    extent = (_edges(xt), _edges(xb))
    mesh = ax.pcolormesh(*extent, shown, cmap="viridis", shading="flat")
    fig.colorbar(mesh, ax=ax, label="peak back pressure, kPa (lowest over the other axes)")
    infeasible = ~np.isfinite(hm["min_feasible"])
    dominant = np.argmax(hm["fails"], axis=0)
    handles = []
    for j, name in enumerate(summary.constraints):
        mask = infeasible & (dominant == j)
        if not mask.any():
            continue
        hatch = HATCHES[j % len(HATCHES)]
        eb, et = extent[1], extent[0]
        cells = [Rectangle((et[k], eb[i]), et[k + 1] - et[k], eb[i + 1] - eb[i]) for i, k in zip(*np.nonzero(mask))]
        # one collection per constraint: adding cells one by one as patches took 2.8 s for 447 cells
        ax.add_collection(PatchCollection(cells, facecolor="none", edgecolor="white", hatch=hatch, linewidths=0), autolim=False)
        handles.append(Patch(facecolor="none", edgecolor="black", hatch=hatch, label=f"infeasible: {name}"))
    if summary.best_row[p] >= 0:
        bx, by = summary.best["d_thigh_m"][p], summary.best["d_back_m"][p]
        if at.name.endswith("_frac"):
            bx = bx / description_link(description, p, "thigh")
        if ab.name.endswith("_frac"):
            by = by / description_link(description, p, "back")
        ax.plot([bx], [by], marker="*", ms=16, mfc="red", mec="white", ls="none")
        from transfer_planner.batch.summary import grid_edges

        edges = grid_edges(description, int(summary.best_row[p]))
        handles.append(plt.Line2D([], [], marker="*", ms=12, mfc="red", mec="black", ls="none",
                                  label=f"optimum {summary.best['peak_back_kPa'][p]:.1f} kPa"
                                  + (f" (grid edge: {', '.join(edges)})" if edges else "")))
    ax.set_xlabel(f"{at.name} ({at.unit})")
    ax.set_ylabel(f"{ab.name} ({ab.unit})")
    pat = description.patients[p]
    ax.set_title(f"patient {pat.patient_id}: {pat.sex}, {pat.height_m:.2f} m, {pat.mass_kg:.0f} kg", fontsize=10)
    if handles:
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=7, frameon=False)
    fig.tight_layout()
    return write_png_atomic(fig, path)


def description_link(description, p: int, slot: str) -> float:
    from transfer_planner.batch.evaluate import patient_context

    ctx = patient_context(description, p)
    return ctx.links_m[0 if slot == "back" else 1]


def _edges(v: np.ndarray) -> np.ndarray:
    if v.size == 1:
        return np.array([v[0] - 0.5e-2, v[0] + 0.5e-2])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def population_figure(path: Path, description, summary, *, title: str = "best feasible placement per patient (lowest peak back pressure)",
                      at_edge=None) -> Path:
    """Best placement and its peak back pressure against height and BMI, per sex (PNG).

    ``at_edge``: bool per patient, best row on an end of a gridded axis; those points get a black
    ring (the optimum may lie beyond the grid there)."""
    plt = pyplot()
    pats = description.patients
    height = np.array([p.height_m for p in pats])
    bmi = np.array([p.bmi for p in pats])
    sex = np.array([p.sex for p in pats])
    ys = (("d_back_m", "best back contact d_b, m"), ("d_thigh_m", "best thigh contact d_t, m"), ("peak_back_kPa", "peak back pressure, kPa"))
    fig, axes = plt.subplots(2, 3, figsize=(11, 6.5), dpi=100, sharey="col")
    for row, (x, xlabel) in enumerate(((height, "height, m"), (bmi, "BMI, kg/m²"))):
        for col, (name, ylabel) in enumerate(ys):
            ax = axes[row, col]
            for s, color in (("male", "tab:blue"), ("female", "tab:red")):
                m = (sex == s) & (summary.best_row >= 0)
                ax.scatter(x[m], summary.best[name][m], s=12, color=color, label=s, alpha=0.8)
                if at_edge is not None:
                    e = m & np.asarray(at_edge, dtype=bool)
                    if e.any():
                        ax.scatter(x[e], summary.best[name][e], s=60, facecolors="none", edgecolors="black", linewidths=0.9,
                                   label=f"{s}: best on a grid edge")
                miss = (sex == s) & (summary.best_row < 0)
                if miss.any():
                    ax.scatter(x[miss], np.zeros(miss.sum()), s=18, marker="x", color=color, label=f"{s}: none feasible")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    return write_png_atomic(fig, path)
