"""The coupled cell's halves in a jammed state: the narrow half's 30-degree triangles
next to the wide half, and the top of each half (the paper's equal-height premise)."""

from __future__ import annotations

import math

import numpy as np

TAN30 = math.tan(math.radians(30.0))
LAYER = math.sqrt(3.0) / 2.0          # row spacing of the triangular lattice, d_p


def in_triangles(x, z, xa, xb, top, dp):
    """The narrow half's two 30-degree triangles next to the wide half, below the top
    10 layers: a grain at height z above the floor sits on grains of the wide half
    through its lower neighbours (forces 30 degrees off vertical) when it is within
    z tan 30 of an interface.  Lengths in m."""
    inside = (x >= xa) & (x < xb)
    near = ((x - xa) <= z * TAN30) | ((xb - x) <= z * TAN30)
    below_top = z <= top - 10 * LAYER * dp
    return inside & near & below_top


def column_tops(x, z, lo, hi, dp) -> np.ndarray:
    """The highest grain centre (m) of each column one d_p wide in lo <= x < hi that
    holds a grain."""
    inside = (x >= lo) & (x < hi)
    columns = np.floor((x[inside] - lo) / dp).astype(int)
    tops = np.full(columns.max() + 1 if len(columns) else 0, -np.inf)
    np.maximum.at(tops, columns, z[inside])
    return tops[np.isfinite(tops)]


def top_height(x, z, lo, hi, dp) -> float:
    """Mean over columns one d_p wide in lo <= x < hi of the highest grain centre (m)."""
    tops = column_tops(x, z, lo, hi, dp)
    return float(tops.mean()) if len(tops) else math.nan


def top_roughness(x, z, lo, hi, dp) -> float:
    """Standard deviation over the columns (column_tops) of their tops, in d_p: how far
    the top of a jammed state departs from level."""
    tops = column_tops(x, z, lo, hi, dp)
    return float(tops.std(ddof=1) / dp) if len(tops) > 1 else math.nan


def half_tops(pos: np.ndarray, L: float, dp: float) -> tuple:
    """Grains and top (top_height, d_p) of the coupled cell's narrow middle half,
    L/4 <= x < 3L/4, and of its wide outer half; positions and lengths in m."""
    xa, xb = 0.25 * L, 0.75 * L
    x, z = pos[:, 0], pos[:, 2]
    narrow = (x >= xa) & (x < xb)
    x_wide = np.where(x < xa, x + L, x)              # the outer half as one piece
    return (int(narrow.sum()), int((~narrow).sum()),
            top_height(x, z, xa, xb, dp) / dp, top_height(x_wide, z, xb, xa + L, dp) / dp)
