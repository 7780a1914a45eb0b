"""tapcell: statistics of tapped, jammed granular packings in a thin cell.

Lévay et al., "Interacting jammed granular systems" (``shared/paper``): identical
spheres in a cell of width (1+delta) d_p, tapped by LIGGGHTS with ``fix tap``; the
Edwards volume ensemble predicts the fractions of the five configuration groups.
"""

__version__ = "0.1.0"
