"""The independent halves: no constraint, the baseline the paper argues against."""

from .base import FixedGrains, register


@register
class Independent(FixedGrains):
    name = "independent"
    meaning = "no constraint: the product of the two pure halves"
    listed = 10
    style = ("^", "#7f7f7f")
