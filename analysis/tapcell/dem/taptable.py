"""Reading the per-tap table that ``fix tap ... file`` writes, and its summary.

Lines starting with '#' are comments; the first other line names the columns
(``tap step time jammed steps height top ke_trans ke_rot wall`` and then one column
per compute value, ``c_ID`` or ``c_ID[k]``); every further line is one jammed state.
"""

from __future__ import annotations

import numpy as np


class TapTableError(ValueError):
    """The file is not a per-tap table."""


def read_tap_table(path) -> dict[str, np.ndarray]:
    """Columns of a per-tap table as a dict of float arrays, keyed by column name."""
    names = None
    rows = []
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            words = text.split()
            if names is None:
                names = words
                if names[:2] != ["tap", "step"]:
                    raise TapTableError(f"{path}:{number}: expected a header starting "
                                        f"'tap step', got '{text[:40]}'")
                continue
            if len(words) != len(names):
                raise TapTableError(f"{path}:{number}: {len(words)} values, "
                                    f"header has {len(names)}")
            try:
                rows.append([float(w) for w in words])
            except ValueError:
                raise TapTableError(f"{path}:{number}: not a number in '{text[:60]}'") from None
    if names is None:
        raise TapTableError(f"{path}: no header line")
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    check_tap_sequence(data[:, 0], path)
    return {name: data[:, k] for k, name in enumerate(names)}


def check_tap_sequence(taps: np.ndarray, path) -> None:
    """A run's table has every tap once, in order, from its first (0, the settled
    filling, or the tap after the restart a branched run started from) to its last:
    a repeated, missing or non-integer tap is a damaged table (two runs written into
    one folder, an edited or spliced file)."""
    if not len(taps):
        return
    if not np.all(np.isfinite(taps)) or np.any(taps != np.round(taps)) or taps[0] < 0:
        raise TapTableError(f"{path}: the tap column holds values that are not taps")
    steps = np.diff(taps)
    bad = np.flatnonzero(steps != 1)
    if len(bad):
        k = bad[0]
        what = "repeated" if steps[k] <= 0 else "missing"
        raise TapTableError(f"{path}: taps {what} after tap {int(taps[k])} (next row: tap "
                            f"{int(taps[k + 1])}); the table is damaged")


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
