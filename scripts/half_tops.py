"""Top of each half of a coupled cell per tap, from its jammed.dump: the paper's premise
that both halves stand equally high.

    python3 scripts/half_tops.py RUN_FOLDER LAST_TAP

prints per tap with a dump frame: tap, grains in the narrow (middle) and the wide (outer)
half, each half's top (mean highest grain centre over 1 d_p columns, d_p, as in the
experiment's tables) and wide minus narrow.
"""
import sys
from pathlib import Path

import numpy as np

from tapcell.experiment import _window_frames, top_height
from tapcell.report import read_cell


def main(folder: str, last_tap: int) -> None:
    if read_cell(Path(folder))["cell"] != "coupled":          # before reading the whole dump
        sys.exit(f"half_tops: {folder} is not a coupled cell")
    cell, frames = _window_frames(folder, last_tap, last_tap + 1, complete=False)
    dp, length = cell["dp"], cell["length"] * cell["dp"]
    xa, xb = 0.25 * length, 0.75 * length
    print("# tap grains_narrow grains_wide top_narrow top_wide wide_minus_narrow (d_p)")
    for tap, pos, _ in frames:
        x, z = pos[:, 0], pos[:, 2]
        narrow = (x >= xa) & (x < xb)
        x_wide = np.where(x < xa, x + length, x)     # the outer half as one piece
        top1 = top_height(x, z, xa, xb, dp) / dp
        top2 = top_height(x_wide, z, xb, xa + length, dp) / dp
        print(f"{tap} {narrow.sum()} {(~narrow).sum()} {top1:.3f} {top2:.3f} {top2 - top1:.3f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    try:
        main(sys.argv[1], int(sys.argv[2]))
    except (OSError, ValueError) as err:        # no run folder, no dump, LAST_TAP not a number
        sys.exit(f"half_tops: {err}")
