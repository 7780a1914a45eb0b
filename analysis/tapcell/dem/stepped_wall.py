"""The geometry of the coupled cell with its stepped rear wall.

The coupled cell (paper, "Coupling of two jammed subsystems") has width
(1+delta_mid) d_p for L/4 <= x < 3L/4 and (1+delta_out) d_p elsewhere, periodic in
x.  The narrow half sits in the middle so that no step is on the periodic boundary.
The DEM deck's wall mesh is written by lmp's `stepwall` command
(lmp_driver/stepped_wall.h).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CoupledCell:
    """Geometry of the coupled cell in SI units (lengths in metres)."""

    length: float      # L
    height: float      # H, box height
    dp: float          # grain diameter
    delta_mid: float   # middle (narrow) half
    delta_out: float   # outer (wide) half

    def __post_init__(self):
        for name in ("length", "height", "dp"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("delta_mid", "delta_out"):
            value = getattr(self, name)
            if not 0 < value < 0.45:
                raise ValueError(f"{name} must satisfy 0 < delta < 0.45, got {value}")
        if not self.delta_mid < self.delta_out:
            raise ValueError(
                f"delta_mid ({self.delta_mid}) must be smaller than delta_out "
                f"({self.delta_out}): the narrow half is the middle one")

    @property
    def x_steps(self) -> tuple[float, float]:
        return 0.25 * self.length, 0.75 * self.length

    @property
    def w_mid(self) -> float:
        return (1.0 + self.delta_mid) * self.dp

    @property
    def w_out(self) -> float:
        return (1.0 + self.delta_out) * self.dp

    def local_width(self, x):
        """Width W(x) of the cell at x (periodic in L)."""
        x = np.mod(np.asarray(x, dtype=float), self.length)
        lo, hi = self.x_steps
        return np.where((x >= lo) & (x < hi), self.w_mid, self.w_out)
