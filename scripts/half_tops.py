"""Top of each half of a coupled cell per tap, from its jammed.dump: the paper's premise
that both halves stand equally high.

    python3 scripts/half_tops.py RUN_FOLDER LAST_TAP

prints per tap with a dump frame: tap, grains in the narrow (middle) and the wide (outer)
half, each half's top (mean highest grain centre over 1 d_p columns, d_p, as in the
experiment's tables) and wide minus narrow.
"""
import sys
from pathlib import Path

from tapcell.experiment import _window_frames, half_tops
from tapcell.report import read_cell


def main(folder: str, last_tap: int) -> None:
    if read_cell(Path(folder))["cell"] != "coupled":          # before reading the whole dump
        sys.exit(f"half_tops: {folder} is not a coupled cell")
    cell, frames = _window_frames(folder, last_tap, last_tap + 1, complete=False)
    dp, length = cell["dp"], cell["length"] * cell["dp"]
    print("# tap grains_narrow grains_wide top_narrow top_wide wide_minus_narrow (d_p)")
    for tap, pos, _ in frames:
        n1, n2, top1, top2 = half_tops(pos, length, dp)
        print(f"{tap} {n1} {n2} {top1:.3f} {top2:.3f} {top2 - top1:.3f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    try:
        main(sys.argv[1], int(sys.argv[2]))
    except (OSError, ValueError) as err:        # no run folder, no dump, LAST_TAP not a number
        sys.exit(f"half_tops: {err}")
