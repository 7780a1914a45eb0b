"""What a coupling of the coupled cell's joint ensemble is, and the registry of them.

A coupling (in the manner of LAMMPS GRANULAR's sub-model styles) is one class that
declares its name, its one-line meaning, the constraint rows it puts on the pair of
compositions (n^1, n^2) of the two halves, which methods it sums by, the compactivity
of each half, and its style on the pages' figures.  `register` enters one instance
under its name; tapcell.theory.couplings loads every module of the package, so a new
coupling is a module of its own (docs/methods.md, "Adding a coupling").

Two families:

- `FixedGrains`: M/2 grains a half and the constraint u_1 = u_2 with u_s = kappa_s
  sum_i n^s_i c_i (`scales` gives the kappa_s, None for no constraint); "fast" and
  "exact" are the histogram sums of joint_partition, "saddle" the constrained maximum;
- `Exchanging`: M_1 + M_2 = M with the common surface (equal tops) per microstate;
  "fast" is the saddle point, "exact" joint_saddle.exact_exchange (small cells).
"""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError
from ..joint_partition import exact_joint, fast_joint
from ..joint_saddle import exact_exchange, feasible_start, joint_saddle, top_coefficients
from ..model import AREA_COEFFICIENTS
from ..partition import exact_sum, fast_sum

METHODS = ("fast", "exact", "saddle")
#: every registered coupling by name, in the order of `Coupling.listed`
COUPLINGS: dict = {}


def register(cls):
    """Class decorator: enter one instance of a Coupling under its name."""
    coupling = cls()
    if not coupling.name or not coupling.meaning:
        raise TypeError(f"{cls.__name__}: a coupling declares a name and a meaning")
    if isinstance(coupling.listed, bool) or not isinstance(coupling.listed, int):
        raise TypeError(f"{cls.__name__}: a coupling declares its place in lists (listed, "
                        f"a whole number), got {coupling.listed!r}")
    if coupling.name in COUPLINGS:
        raise TypeError(f"{cls.__name__}: coupling '{coupling.name}' is registered already")
    ordered = sorted([*COUPLINGS.items(), (coupling.name, coupling)],
                     key=lambda item: item[1].listed)
    COUPLINGS.clear()
    COUPLINGS.update(ordered)
    return cls


def coupling_named(name: str) -> "Coupling":
    """The registered coupling of that name; ValueError naming the choices."""
    found = COUPLINGS.get(name) if isinstance(name, str) else None
    if found is None:
        raise ValueError(f"unknown coupling '{name}' (choose {', '.join(COUPLINGS)})")
    return found


def mean_compactivity(X=None, X1=None, X2=None) -> float:
    """X, or the mean of the halves' pure compactivities (the paper's choice)."""
    if X is not None:
        if X1 is not None or X2 is not None:
            raise ParameterError("give {X}, or {X1} and {X2}, not both", "X", "X1", "X2")
        return float(X)
    if X1 is None or X2 is None:
        raise ParameterError("give {X}, or both {X1} and {X2}", "X", "X1", "X2")
    return 0.5 * (float(X1) + float(X2))


def composition_step(kappas, coefficients=AREA_COEFFICIENTS) -> float:
    """One composition step of u: a grain of either half to a neighbouring group."""
    c = np.asarray(coefficients, dtype=float)
    return float(max(kappas) * np.abs(np.diff(c)).max())


class Coupling:
    """One coupling: declare the class attributes, and sum in `solve`.

    name, meaning : the name users give (`--coupling NAME`) and one line on what it holds
    listed : its place in lists, tables and the command line's choices (a whole number;
        register refuses a coupling without one)
    style : (marker, colour) of its points on the pages' figures
    methods : the methods it sums by (CoupledEnsemble's `method`)
    exchanges_grains : grains move between the halves (M_1 + M_2 = M)
    own_compactivity : each half at its own pure X (compute(X1=, X2=) only)
    """

    name = ""
    meaning = ""
    listed = None
    style = ("x", "#000000")
    methods = METHODS
    exchanges_grains = False
    own_compactivity = False

    def compactivities(self, X=None, X1=None, X2=None) -> tuple[float, float]:
        """The X of each half: one X, or the mean of X1 and X2."""
        x = mean_compactivity(X, X1, X2)
        return x, x

    def method_taken(self, method: str) -> str:
        """The sum `solve` takes for the method asked for."""
        return method

    def check_method(self, method) -> None:
        """ValueError unless the coupling sums by method (one of its `methods`)."""
        if method not in self.methods:
            raise ValueError(f"method must be one of {', '.join(self.methods)}, "
                             f"got '{method}'")

    def solve(self, ensemble, Xs, method: str):
        """(mean compositions of the two halves, ln Z or None, extra results) of a
        CoupledEnsemble at the halves' compactivities Xs."""
        raise NotImplementedError


class FixedGrains(Coupling):
    """M/2 grains a half; u_1 = u_2 with u_s = kappa_s sum_i n^s_i c_i, in the same bin
    of one composition step (joint_partition), or no constraint when `scales` is None."""

    def scales(self, deltas) -> tuple[float, float] | None:
        """kappa_s of u_s = kappa_s sum_i n^s_i c_i, or None (no constraint)."""
        return None

    def solve(self, ensemble, Xs, method):
        self.check_method(method)
        kappas = self.scales(ensemble.deltas)
        if method == "saddle":
            return self._saddle(ensemble, Xs, kappas)
        w1, w2 = ensemble.weights(Xs)
        if kappas is None:
            summed = [exact_sum(w) if method == "exact" else fast_sum(w) for w in (w1, w2)]
            return (tuple(s.mean_n for s in summed), summed[0].ln_z + summed[1].ln_z, {})
        step = composition_step(kappas)
        joint = (exact_joint if method == "exact" else fast_joint)(w1, kappas[0], w2,
                                                                  kappas[1], step)
        return joint.mean_n, joint.ln_z, dict(constraint_step=step, tilt=joint.tau)

    @staticmethod
    def _saddle(ensemble, Xs, kappas):
        zero, one = np.zeros(5), np.ones(5)
        rows = [np.concatenate([one, zero]), np.concatenate([zero, one])]
        values = [ensemble.half_M, ensemble.half_M]
        if kappas is not None:
            c = np.asarray(AREA_COEFFICIENTS, float)
            rows.append(np.concatenate([kappas[0] * c, -kappas[1] * c]))
            values.append(0.0)
        B, b = np.array(rows), np.array(values, float)
        start = feasible_start(B, b, ensemble.saddle_start(Xs, (ensemble.half_M,
                                                               ensemble.half_M)))
        return joint_saddle(ensemble.open_weights(Xs), B, b, start).n, None, {}


class Exchanging(Coupling):
    """Grains free to move between the halves (M_1 + M_2 = M), the common surface held
    per microstate by a multiplier of H_1 - H_2 that makes the mean tops equal."""

    exchanges_grains = True

    def method_taken(self, method):
        return "saddle" if method == "fast" else method

    def solve(self, ensemble, Xs, method):
        self.check_method(method)
        if method == "exact":
            found = exact_exchange(ensemble.deltas, Xs, ensemble.M, ensemble.L,
                                   model=ensemble.convention)
            return found.mean_n, found.ln_z, dict(tension=found.tension)
        tops = [top_coefficients(d, ensemble.half_L) for d in ensemble.deltas]
        B = np.array([np.ones(10), np.concatenate([tops[0], -tops[1]])])
        b = np.array([float(ensemble.M), 0.0])
        start = feasible_start(B, b, ensemble.saddle_start(
            Xs, (ensemble.half_M, ensemble.M - ensemble.half_M)))
        found = joint_saddle(ensemble.open_weights(Xs), B, b, start)
        # grad ln w = B^T mu: the tops' multiplier, as tau of e^{tau (H_1 - H_2)}, is -mu
        return found.n, None, dict(tension=float(-found.multipliers[1]))
