"""Grains per lattice row, the paper's N = L premise: in a cell of length L d_p a row
of same-wall neighbours holds L grains, but neighbours on opposite walls are only
sqrt(1 - delta^2) d_p apart in the x-z plane, so a row can take more (70 in 69 d_p
needs about 70 % opposite-wall pairs at delta = 0.2).  The Edwards model counts
configurations at N = L; a packing whose rows hold more is a different state."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

ROW_TOLERANCE = 0.4    # d_p: same-row neighbours differ by less in z, the next row by ~0.87


def in_row_spacing(x, z, length: float) -> np.ndarray:
    """Per grain, the x distance (d_p) to its nearest neighbour to the right in its own
    row (0.5 < dx < 1.5, |dz| < ROW_TOLERANCE, x periodic over length); NaN for a
    grain with none (the surface).  Lengths in d_p."""
    x = np.mod(np.asarray(x, dtype=float), length)
    z = np.asarray(z, dtype=float)
    if len(x) == 0:
        return np.empty(0)
    z = z - z.min()
    tree = cKDTree(np.column_stack([x, z]), boxsize=[length, 2.0 * z.max() + 10.0])
    # a grain has 6 lattice neighbours within 1.6 d_p; 12 leaves room for disorder
    k = min(12, len(x))
    _, idx = tree.query(np.column_stack([x, z]), k=k, distance_upper_bound=1.6)
    idx = idx.reshape(len(x), -1)             # k = 1 gives a flat array
    found = idx < len(x)
    idx = np.where(found, idx, 0)
    dx = np.mod(x[idx] - x[:, None], length)
    ok = found & (dx > 0.5) & (dx < 1.5) & (np.abs(z[idx] - z[:, None]) < ROW_TOLERANCE)
    spacing = np.where(ok, dx, np.inf).min(axis=1)
    spacing[~np.isfinite(spacing)] = np.nan
    return spacing


def row_grains(x, z, length: float, lo: float = 0.0, hi: float | None = None) -> float:
    """Grains per row of the part lo <= x < hi (d_p, periodic): its length over the
    mean in-row spacing of its grains; L for the whole cell at N = L."""
    hi = length if hi is None else hi
    spacing = in_row_spacing(x, z, length)
    xm = np.mod(np.asarray(x, dtype=float), length)
    inside = (xm >= lo) & (xm < hi) if lo < hi else (xm >= lo) | (xm < hi)
    part = (hi - lo) % length or length
    values = spacing[inside & np.isfinite(spacing)]
    return float(part / values.mean()) if len(values) else float("nan")
