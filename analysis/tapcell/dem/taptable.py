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
    return {name: data[:, k] for k, name in enumerate(names)}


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
