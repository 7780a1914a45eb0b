"""Equal height: the same height on both sides per microstate (the paper's sentence).

The height a half loses is its visible free volume over its top area, V_f^s / ((1 +
sqrt3/2)(1 + delta_s) L/2) = (A1 - A2)(delta_s) sum_i n^s_i c_i / ((1 + sqrt3/2) L/2),
so u_s = (A1 - A2)(delta_s) sum_i n^s_i c_i must agree."""

from ..model import area_gap
from .base import FixedGrains, register


@register
class EqualHeight(FixedGrains):
    name = "equal-height"
    meaning = "the same height lost to the visible free volume on both sides"
    listed = 20
    style = ("s", "#d62728")

    def scales(self, deltas):
        return tuple(area_gap(d) for d in deltas)
