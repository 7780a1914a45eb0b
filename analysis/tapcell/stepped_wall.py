"""The stepped rear wall of the coupled cell, as an STL mesh for LIGGGHTS.

The coupled cell (paper, "Coupling of two jammed subsystems") has width
(1+delta_mid) d_p for L/4 <= x < 3L/4 and (1+delta_out) d_p elsewhere, periodic in
x.  The narrow half sits in the middle so that no step is on the periodic boundary.
The wide part's rear wall is a primitive plane at y = W_out (cheaper than a mesh);
this mesh is the narrow part's rear face plus the two step faces.

LIGGGHTS 3.8 aborts on elements with a tiny angle, so the long thin step faces are
split along z, and the narrow face uses the same z nodes so that the mesh is
conforming along the step edges.
"""

from __future__ import annotations

import math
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


def stepped_wall_triangles(cell: CoupledCell, max_aspect: float = 10.0) -> np.ndarray:
    """Triangles (n, 3, 3) of the narrow rear face and the two step faces.

    The z spacing keeps every step-face triangle's aspect ratio below max_aspect
    (smallest angle about atan(1/max_aspect)) and is at most one diameter."""
    step = cell.w_out - cell.w_mid
    dz_target = min(cell.dp, max_aspect * step)
    nz = max(1, math.ceil(cell.height / dz_target))
    z = np.linspace(0.0, cell.height, nz + 1)
    x0, x1 = cell.x_steps
    # Columns of the narrow face about as wide as they are tall (times a few).
    nx = max(1, math.ceil((x1 - x0) / (4.0 * cell.height / nz)))
    x = np.linspace(x0, x1, nx + 1)
    # Node coordinates as given, never recomputed, so shared edges match exactly.
    tris = []

    def quad(p00, p10, p11, p01):
        tris.append((p00, p10, p11))
        tris.append((p00, p11, p01))

    y_mid, y_out = cell.w_mid, cell.w_out
    for k in range(nz):
        za, zb = z[k], z[k + 1]
        for i in range(nx):
            quad((x[i], y_mid, za), (x[i + 1], y_mid, za), (x[i + 1], y_mid, zb),
                 (x[i], y_mid, zb))
        for xs in (x0, x1):
            quad((xs, y_mid, za), (xs, y_out, za), (xs, y_out, zb), (xs, y_mid, zb))
    return np.asarray(tris, dtype=float)


def write_ascii_stl(path, triangles: np.ndarray, name: str = "stepped_wall") -> None:
    """Writes triangles as ASCII STL at full double precision."""
    with open(path, "w") as out:
        out.write(f"solid {name}\n")
        for tri in triangles:
            normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            norm = np.linalg.norm(normal)
            normal = normal / norm if norm > 0 else normal
            out.write("  facet normal {:.17g} {:.17g} {:.17g}\n".format(*normal))
            out.write("    outer loop\n")
            for vertex in tri:
                out.write("      vertex {:.17g} {:.17g} {:.17g}\n".format(*vertex))
            out.write("    endloop\n  endfacet\n")
        out.write(f"endsolid {name}\n")


def smallest_angle_degrees(triangles: np.ndarray) -> float:
    """The smallest interior angle over all triangles, in degrees."""
    smallest = 180.0
    for tri in triangles:
        for i in range(3):
            a = tri[(i + 1) % 3] - tri[i]
            b = tri[(i + 2) % 3] - tri[i]
            cos = np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))
            smallest = min(smallest, math.degrees(math.acos(max(-1.0, min(1.0, cos)))))
    return smallest
