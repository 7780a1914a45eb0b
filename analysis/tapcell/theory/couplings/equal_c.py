"""Equal c: the same sum_i n_i c_i on both sides (height counted in each half's own
A1 - A2).  On u_1 = u_2 the product's volume factor is that of the mean coefficient
(1 + delta) (A1 - A2) of the halves."""

from .base import FixedGrains, register


@register
class EqualC(FixedGrains):
    name = "equal-c"
    meaning = "the same sum of n_i c_i on both sides"
    listed = 30
    style = ("D", "#2ca02c")

    def scales(self, deltas):
        return (1.0, 1.0)
