"""Reading the per-tap table that ``fix tap ... file`` writes.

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
