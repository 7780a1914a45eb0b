"""The Python twin of `compute configgroups`: configurations, groups and in-plane
Voronoi areas of the grains of a jammed state, from positions alone.

It shares no code with the C++ compute: the tessellation is scipy's (Qhull), with
the periodic x direction handled by images.  The rules are the compute's:

- side: a grain is on the rear wall (1) when its y is beyond the mid-plane of the
  local gap between the front wall and the (possibly stepped) rear wall;
- a grain is classified when its Voronoi cell in the x-z plane is bounded, lies
  within reach/2 of the grain (so no grain farther than `reach` could change it),
  and has exactly 6 neighbours (edges shorter than `min_edge` do not count);
- the ring of the 6 neighbours in angular order gives the configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..theory.configurations import CONFIG_OF_CODE, GROUP_OF_CONFIG
from .runfolder import row_parts


def in_xrange(x, lo, hi):
    """x in [lo, hi); lo > hi means the range wraps through the periodic boundary."""
    return (x >= lo) & (x < hi) if lo <= hi else (x >= lo) | (x < hi)


def check_xranges(xranges, xlo: float, xhi: float, name: str = "xranges") -> None:
    """Each x-range (m) selects something inside the box's x extent [xlo, xhi]: not
    empty (its ends equal) and not outside the box; ValueError naming the range (as
    `name`, the argument that gave it)."""
    for k, r in enumerate(xranges, start=1):
        if len(r) != 2:
            raise ValueError(f"{name}: range {k} is {r}, not (xlo, xhi)")
        a, b = map(float, r)
        if a == b:
            raise ValueError(f"{name}: range {k} ({a:g}, {b:g}) m is empty: its ends are "
                             "equal (xlo > xhi wraps through the periodic boundary)")
        for end in (a, b):
            if not xlo <= end <= xhi:
                raise ValueError(f"{name}: range {k} ({a:g}, {b:g}) m reaches outside the "
                                 f"box's x from {xlo:g} to {xhi:g} m")


def wrap_x(x, length, xlo=0.0):
    """x folded into the periodic cell [xlo, xlo + length)."""
    return xlo + np.mod(np.asarray(x, dtype=float) - xlo, length)


@dataclass
class CellWalls:
    """Where the walls are (SI units): the front plane, the rear plane, and rear
    steps (xlo, xhi, yrear) that override it in x-ranges (xlo > xhi wraps)."""

    yfront: float
    yrear: float
    rear_steps: list = field(default_factory=list)

    def rear_at(self, x, length, xlo=0.0):
        x = wrap_x(x, length, xlo)
        rear = np.full(x.shape, self.yrear)
        for lo, hi, y in self.rear_steps:
            rear[in_xrange(x, lo, hi)] = y
        return rear

    def sides(self, x, y, length, xlo=0.0):
        return (np.asarray(y) > 0.5 * (self.yfront + self.rear_at(x, length, xlo))).astype(int)


def cell_walls(cell) -> CellWalls:
    """The walls of a run's cell (its cell.txt, runfolder.read_cell), in metres: the
    front at y = 0, the rear at (1 + delta) d_p, or for the coupled cell at
    (1 + delta2) d_p with the narrow middle half L/4 <= x < 3L/4 at (1 + delta1) d_p."""
    dp = cell["dp"]
    if cell.kind == "pure":
        return CellWalls(0.0, (1 + cell["delta"]) * dp)
    L = cell["length"] * dp
    return CellWalls(0.0, (1 + cell["delta2"]) * dp,
                     [(0.25 * L, 0.75 * L, (1 + cell["delta1"]) * dp)])


def cell_halves(cell) -> list:
    """The x-ranges (m) of a coupled cell's halves, narrow (middle) then wide (wrapping);
    none for a pure cell."""
    if cell.kind == "pure":
        return []
    return [(lo * cell["dp"], hi * cell["dp"]) for lo, hi in row_parts(cell).values()]


@dataclass
class Classification:
    config: np.ndarray      # 0..13 per grain
    group: np.ndarray       # 0 (none), 1..5 = a..e
    side: np.ndarray        # 0 front, 1 rear
    area: np.ndarray        # Voronoi area in d_p^2 (0 where the cell is open)
    neighbours: np.ndarray  # number of Voronoi neighbours (0 where open)


def classify_state(positions, walls: CellWalls, length: float, dp: float, xlo: float = 0.0,
                   reach: float = 2.5, min_edge: float = 1e-6) -> Classification:
    """Classifies every grain of one state; positions (n, 3) in m, x periodic in
    [xlo, xlo + length)."""
    from scipy.spatial import Voronoi

    positions = np.asarray(positions, dtype=float)
    n = len(positions)
    side = walls.sides(positions[:, 0], positions[:, 1], length, xlo)
    # In-plane coordinates in units of d_p, x wrapped into the cell.
    xz = np.column_stack([np.mod(positions[:, 0] - xlo, length), positions[:, 2]]) / dp
    L = length / dp
    near_lo, near_hi = xz[:, 0] < reach, xz[:, 0] > L - reach
    images = np.vstack([xz, xz[near_lo] + [L, 0.0], xz[near_hi] - [L, 0.0]])
    owner = np.concatenate([np.arange(n), np.flatnonzero(near_lo), np.flatnonzero(near_hi)])
    vor = Voronoi(images)

    neighbours = [[] for _ in range(n)]
    for (p, q), ridge in zip(vor.ridge_points, vor.ridge_vertices):
        if -1 in ridge:
            edge = np.inf
        else:
            a, b = vor.vertices[ridge[0]], vor.vertices[ridge[1]]
            edge = float(np.hypot(*(a - b)))
        if edge <= min_edge:
            continue
        if p < n:
            neighbours[p].append(q)
        if q < n:
            neighbours[q].append(p)

    config = np.zeros(n, dtype=int)
    area = np.zeros(n)
    count = np.zeros(n, dtype=int)
    for i in range(n):
        region = vor.regions[vor.point_region[i]]
        if not region or -1 in region:
            continue
        vertices = vor.vertices[region] - xz[i]
        if 2.0 * np.hypot(vertices[:, 0], vertices[:, 1]).max() > reach:
            continue
        order = np.argsort(np.arctan2(vertices[:, 1], vertices[:, 0]))
        v = vertices[order]
        area[i] = 0.5 * abs(np.dot(v[:, 0], np.roll(v[:, 1], -1)) -
                            np.dot(v[:, 1], np.roll(v[:, 0], -1)))
        nbs = neighbours[i]
        count[i] = len(nbs)
        if len(nbs) != 6:
            continue
        rel = images[nbs] - xz[i]
        ring = [owner[nbs[k]] for k in np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))]
        same = (side[ring] == side[i]).astype(int)
        config[i] = CONFIG_OF_CODE[int(np.sum(same << np.arange(6)))]
    group = GROUP_OF_CONFIG[config].astype(int)
    return Classification(config, group, side, area, count)
