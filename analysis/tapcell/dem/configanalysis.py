"""Per-tap configuration statistics of a dump of jammed states, in the shape of
MDAnalysis's AnalysisBase: one frame is one jammed state.

    ana = ConfigGroupAnalysis("out/pure/jammed.dump", walls=CellWalls(0, 0.0026),
                              dp=0.002).run()
    ana.results.rho        # (frames, 5): rho_a..rho_e per tap
"""

from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from .classify import CellWalls, check_xranges, classify_state, in_xrange, wrap_x
from .dump import dump_box_bounds, open_dump


class ConfigGroupAnalysis(AnalysisBase):
    """Group fractions, per-group mean Voronoi areas, per-stripe fractions and the
    front/rear balance of every jammed state in a per-tap dump: the Python twin of
    compute configgroups, in the shape of MDAnalysis's AnalysisBase.

    Parameters
    ----------
    dump : path
        A LAMMPS dump with one frame per jammed state (the decks' jammed.dump).
    walls : CellWalls
        Front and rear wall positions (m), and stepped rear walls per x-range.
    dp : float
        Grain diameter, m.
    stripes : int
        Horizontal stripes for the per-stripe fractions (9).
    xranges : sequence of (xlo, xhi)
        x-ranges in m (xlo > xhi wraps), each measured on its own.
    reach : float
        Voronoi neighbours are looked for within reach * dp.

    Results (after ``run()``), one row per frame
    --------------------------------------------
    step, classified : ndarray of int
    rho, area : ndarray (frames, 5)
        Group fractions and mean Voronoi areas (d_p^2).
    rear_fraction : ndarray
    stripe_rho, range_rho : per stripe and per x-range fractions

    Examples
    --------
    >>> ana = ConfigGroupAnalysis("out/pure/jammed.dump", CellWalls(0, 0.0026), 0.002).run()
    ... # doctest: +SKIP
    >>> ana.results.rho[-1]    # doctest: +SKIP
    """

    def __init__(self, dump, walls: CellWalls, dp: float, stripes: int = 9, xranges=(),
                 reach: float = 2.5, min_edge: float = 1e-6, **kwargs):
        self.path = str(dump)
        universe = open_dump(self.path)
        super().__init__(universe.trajectory, **kwargs)
        self.universe = universe
        self.walls, self.dp, self.stripes = walls, float(dp), int(stripes)
        self.xranges = [tuple(r) for r in xranges]
        self.reach, self.min_edge = reach, min_edge
        self._bounds = dump_box_bounds(self.path)
        if stripes < 1:
            raise ValueError(f"stripes must be >= 1, got {stripes}")
        check_xranges(self.xranges, *self._bounds[0][0])

    def _prepare(self):
        n = self.n_frames
        self.results.step = np.zeros(n, dtype=int)
        self.results.classified = np.zeros(n, dtype=int)
        self.results.rho = np.zeros((n, 5))
        self.results.area = np.zeros((n, 5))
        self.results.rear_fraction = np.zeros(n)
        self.results.stripe_rho = np.zeros((n, self.stripes, 5))
        self.results.range_rho = np.zeros((n, len(self.xranges), 5))
        self.results.range_area = np.zeros((n, len(self.xranges), 5))
        self.results.config = []

    def _single_frame(self):
        frame = self._frame_index
        bounds = self._bounds[self._ts.frame]
        lo, hi = bounds[:, 0], bounds[:, 1]
        positions = self._ts.positions.astype(float) + lo   # undo MDAnalysis's shift
        length = hi[0] - lo[0]
        c = classify_state(positions, self.walls, length, self.dp, xlo=lo[0],
                           reach=self.reach, min_edge=self.min_edge)
        self.results.step[frame] = int(self._ts.data["step"])
        self.results.config.append(c.config)
        self.results.rear_fraction[frame] = c.side.mean()
        ok = c.group > 0
        self.results.classified[frame] = ok.sum()
        self.results.rho[frame], self.results.area[frame] = _fractions(c.group[ok], c.area[ok])
        z = positions[:, 2]
        edges = np.linspace(z.min(), z.max(), self.stripes + 1)
        stripe = np.clip(np.searchsorted(edges, z, side="right") - 1, 0, self.stripes - 1)
        for s in range(self.stripes):
            sel = ok & (stripe == s)
            self.results.stripe_rho[frame, s] = _fractions(c.group[sel], c.area[sel])[0]
        x = wrap_x(positions[:, 0], length, lo[0])
        for r, (xa, xb) in enumerate(self.xranges):
            sel = ok & in_xrange(x, xa, xb)
            self.results.range_rho[frame, r], self.results.range_area[frame, r] = \
                _fractions(c.group[sel], c.area[sel])

    def _conclude(self):
        self.results.config = np.array(self.results.config)


def _fractions(groups, areas):
    """rho_a..rho_e and the mean area per group of classified grains (groups 1..5)."""
    counts = np.bincount(groups, minlength=6)[1:6].astype(float)
    sums = np.bincount(groups, weights=areas, minlength=6)[1:6]
    total = counts.sum()
    rho = counts / total if total else np.zeros(5)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_area = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    return rho, mean_area
