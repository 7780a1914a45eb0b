"""Figures: a jammed state in two shades (the paper's snapshots, SM Fig. S2) and
coloured by configuration group, the group fractions and the packing height against
tap number."""

from __future__ import annotations

import numpy as np

from ..files import save_figure
from ..theory.configurations import GROUPS

GROUP_COLOURS = ["#d62728", "#ff7f0e", "#2ca02c", "#1f77b4", "#9467bd"]


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_state(positions, radii, side, group, path, dp=0.002, title="jammed state"):
    """Grains in the x-z plane: front and rear in two shades (left), and by group
    (right; unclassified grains white)."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle
    plt = pyplot()
    xz = positions[:, [0, 2]] / dp
    r = radii / dp
    width = np.ptp(xz[:, 0]) + 1
    height = np.ptp(xz[:, 1]) + 1
    fig, axes = plt.subplots(1, 2, figsize=(2 * 0.09 * width + 1.5,
                                            max(3.0, 0.09 * height + 1.6)), dpi=110)
    shades = np.where(np.asarray(side) == 1, "#bbbbbb", "#333333")
    colours = np.array(["#ffffff"] + GROUP_COLOURS)[np.asarray(group, dtype=int)]
    for ax, faces, label in ((axes[0], shades, "front (dark) / rear (light)"),
                             (axes[1], colours, "groups a b c d e")):
        patches = [Circle((x, z), rr) for (x, z), rr in zip(xz, r)]
        ax.add_collection(PatchCollection(patches, facecolors=faces, edgecolors="#555555",
                                          linewidths=0.2))
        ax.set_xlim(xz[:, 0].min() - 1, xz[:, 0].max() + 1)
        ax.set_ylim(xz[:, 1].min() - 1, xz[:, 1].max() + 1)
        ax.set_aspect("equal")
        ax.set_xlabel(r"$x/d_p$")
        ax.set_title(label, fontsize=9)
    axes[0].set_ylabel(r"$z/d_p$")
    handles = [plt.Line2D([], [], marker="o", ls="", color=c, label=g)
               for g, c in zip(GROUPS, GROUP_COLOURS)]
    fig.legend(handles=handles, loc="lower center", fontsize=8, ncol=5, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save_figure(fig, path)
    plt.close(fig)


def plot_fractions(taps, rho, path, title="configuration groups"):
    """rho_a..rho_e against tap number."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    for k, g in enumerate(GROUPS):
        ax.plot(taps, rho[:, k], "o-", ms=3, color=GROUP_COLOURS[k], label=rf"$\rho_{g}$")
    ax.set_xlabel("tap")
    ax.set_ylabel("fraction")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, ncol=5, loc="upper center", bbox_to_anchor=(0.5, -0.22))
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_height(table: dict[str, np.ndarray], path) -> None:
    """Packing height against tap number, as PNG."""
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    ax.plot(table["tap"], table["height"], "o-", ms=3)
    ax.set_xlabel("tap")
    ax.set_ylabel(r"height $2\langle z\rangle$ / $d_p$")
    ax.set_title("compaction by tapping")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_readings(result: dict, path, family=None) -> None:
    """The readings of the joint calculation (theory.reading_comparison.compare_readings) in
    the plane of the halves' rho_a, one panel per cell and S that has the paper's pair;
    family: optional {S: [(narrow, wide), ...]} of a one-parameter curve to draw."""
    plt = pyplot()
    points = sorted({(tuple(r["deltas"]), r["S"]) for r in result["rows"]
                     if r["paper"] is not None})
    if not points:
        raise ValueError("no row has the paper's pair to draw against")
    names = list(dict.fromkeys(r["reading"] for r in result["rows"]))
    markers = "osD^v<>phX*P+x"
    fig, axes = plt.subplots(1, len(points), figsize=(4.2 * len(points) + 1.8, 4.2), dpi=120,
                             squeeze=False)
    for ax, (deltas, S) in zip(axes[0], points):
        rows = [r for r in result["rows"] if tuple(r["deltas"]) == deltas and r["S"] == S]
        ax.plot([0, 1], [0, 1], color="#cccccc", lw=0.8, zorder=0)
        for k, name in enumerate(names):
            for r in rows:
                if r["reading"] == name:
                    ax.plot(*r["rho_a"], markers[k % len(markers)], ms=6, ls="",
                            color=f"C{k % 10}", label=name, alpha=0.85)
        if family and S in family:
            f = np.array(family[S])
            ax.plot(f[:, 0], f[:, 1], "-", color="#888888", lw=1,
                    label=r"$\sum n^1 c = r \sum n^2 c$")
        paper = rows[0]["paper"]
        ax.plot(*paper, "*", ms=16, color="k", label="paper", zorder=5)
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_aspect("equal")
        ax.set_xlabel(rf"narrow half ($\delta$ = {deltas[0]:g}) $\rho_a$")
        ax.set_ylabel(rf"wide half ($\delta$ = {deltas[1]:g}) $\rho_a$")
        ax.set_title(f"S = {S}, X = {rows[0]['X']:.4g} " + r"$d_p^3$", fontsize=10)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center right", fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0, 1 - 1.8 / (4.2 * len(points) + 1.8), 1))
    save_figure(fig, path)
    plt.close(fig)
