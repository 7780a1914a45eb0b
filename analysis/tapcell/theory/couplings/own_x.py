"""Own X: each half at its own pure compactivity X_s (compactivity need not equalise
between unlike subsystems); grains flow until mu_1 / X_1 = mu_2 / X_2 under the same
common surface.  Without the surface the flow has no end (docs/methods.md)."""

from ...errors import ParameterError
from .base import Exchanging, register


@register
class OwnX(Exchanging):
    name = "own-x"
    meaning = "grains move between the halves, each half at its own pure X"
    listed = 50
    style = ("X", "#9467bd")
    own_compactivity = True

    def compactivities(self, X=None, X1=None, X2=None):
        if X is not None or X1 is None or X2 is None:
            raise ParameterError("coupling own-x takes each half's own compactivity: "
                                 "give {X1} and {X2}, not {X}", "X1", "X2", "X")
        return float(X1), float(X2)
