"""Summary of a tapping run from its per-tap table: compaction and cost."""

from __future__ import annotations

import numpy as np


def summarize_taps(table: dict[str, np.ndarray]) -> dict:
    """Counts, heights (d_p) and cost of a per-tap table (see read_tap_table)."""
    taps = table["tap"].astype(int)
    height = table["height"]
    tapped = taps > 0
    return {
        "states": int(len(taps)),
        "taps": int(taps.max()) if len(taps) else 0,
        "not_jammed": int(np.sum(table["jammed"] == 0)),
        "height_settled": float(height[taps == 0][0]) if np.any(taps == 0) else None,
        "height_last": float(height[-1]) if len(height) else None,
        "steps_per_tap": float(np.mean(table["steps"][tapped])) if tapped.any() else None,
        "wall_seconds_per_tap": float(np.mean(table["wall"][tapped])) if tapped.any() else None,
        "max_ke_trans": float(np.max(table["ke_trans"])) if len(taps) else None,
    }


def plot_height(table: dict[str, np.ndarray], path) -> None:
    """Packing height against tap number, as PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    ax.plot(table["tap"], table["height"], "o-", ms=3)
    ax.set_xlabel("tap")
    ax.set_ylabel(r"height $2\langle z\rangle$ / $d_p$")
    ax.set_title("compaction by tapping")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)

