"""Exchange: one X; the sum over M_1 makes the halves' chemical potentials equal, and
the common surface is held per microstate (a load on one half, a tension on the
other) so that the mean tops are equal."""

from .base import Exchanging, register


@register
class Exchange(Exchanging):
    name = "exchange"
    meaning = "grains move between the halves at one X, under a common surface"
    listed = 40
    style = ("P", "#ff7f0e")
