"""The coupled cell's joint Edwards ensemble (paper, "Coupling of two jammed subsystems").

Two halves s = 1, 2 of widths 1 + delta_s, each of length L/2 with M/2 grains, one
compactivity X.  A microstate is a pair of compositions (n^1, n^2) with the product of
the two pure weights w_1(n^1) w_2(n^2) (model.LogWeight, same preset), so the volume
factor is e^{lambda (V_f^1 + V_f^2)/X}.  A coupling restricts the pairs; each is a
registered model of tapcell.theory.couplings (one module each):

- independent:  none (the baseline the paper argues against);
- equal-height: the same height on both sides (u_s = (A1 - A2)(delta_s) sum_i n^s_i c_i
  must agree);
- equal-c: the same sum_i n_i c_i on both sides;
- exchange: grains move between the halves at one X, the common surface held per
  microstate by a multiplier of H_1 - H_2 (a load on one half, a tension on the other)
  that makes the mean tops equal;
- own-x: each half at its own pure compactivity X_s; grains flow until mu_1 / X_1 =
  mu_2 / X_2 under the same common surface.  Without the surface the flow has no end:
  ln Z of a row-canonical half is linear in its grain number, so mu_s / X_s does not
  depend on it, and the split is either undetermined (equal mu/X, as for two pure X
  fitted to one rho_a) or empties a half (docs/methods.md).

"Agree" means: in the same bin of width one composition step, the largest change of
u when one grain of either half changes to a neighbouring group (1.5 (A1 - A2) of the
wider half with the paper's c_i).  The sums are in joint_partition; the exchanging
couplings' in joint_saddle (M_1 + M_2 = M, each half row-canonical in rows of L/2
grains).  Their fast sum is the saddle point (method "saddle"), which every coupling
also has: at M = 6000 it is the mean to O(1) grains, O(1/M) in rho.
"""

from __future__ import annotations

import numpy as np

from ..defaults import GRAINS, LENGTH
from ..results import HasResults, Results
from .couplings import (COUPLINGS, METHODS, FixedGrains, composition_step, coupling_named,
                        mean_compactivity)
from .edwards import FitError, fit_compactivity
from .joint_saddle import VISIBLE_SHARE, OpenWeight, pure_saddle, top_coefficients
from .model import (AREA_COEFFICIENTS, LogWeight, check_delta, convention, free_volume,
                    mean_areas, minimal_areas)

#: couplings in which grains move between the halves (M_1 + M_2 = M)
EXCHANGING = tuple(name for name, c in COUPLINGS.items() if c.exchanges_grains)
#: couplings of M/2 grains a half, summed by joint_partition
FIXED_GRAINS = tuple(name for name, c in COUPLINGS.items() if not c.exchanges_grains)
__all__ = ["COUPLINGS", "METHODS", "EXCHANGING", "FIXED_GRAINS", "CoupledEnsemble",
           "composition_step", "constraint_scales", "half_compactivities", "height_loss",
           "mean_compactivity", "joint_prediction", "joint_prediction_at", "paper_effect"]


def height_loss(n, delta: float, half_length: float, coefficients=AREA_COEFFICIENTS):
    """Height (d_p) a half of length half_length loses to its visible free volume,
    V_f / (1 + sqrt3/2) over the top area (1 + delta) half_length."""
    vf = free_volume(n, delta, coefficients)
    return VISIBLE_SHARE * vf / ((1.0 + delta) * half_length)


def constraint_scales(coupling: str, deltas) -> tuple[float, float]:
    """kappa_s of u_s = kappa_s sum_i n_i c_i of a constrained fixed-grain coupling."""
    found = coupling_named(coupling)
    scales = found.scales(deltas) if isinstance(found, FixedGrains) else None
    if scales is None:
        raise ValueError(f"coupling '{coupling}' has no constraint on sum_i n_i c_i")
    return scales


def half_compactivities(coupling: str, X=None, X1=None, X2=None) -> tuple[float, float]:
    """The X of each half under the coupling: own-x keeps the pure cells' X1 and X2;
    the others have one X, or the mean of X1 and X2."""
    return coupling_named(coupling).compactivities(X, X1, X2)


class CoupledEnsemble(HasResults):
    """Joint Edwards ensemble of the coupled cell: two halves of widths 1 + delta1 and
    1 + delta2, M/2 grains and length L/2 each, one compactivity, with the halves'
    compositions tied by a coupling (module docstring).

    Parameters
    ----------
    delta1, delta2 : float
        Widths of the halves (0 < delta < 0.45).
    M : int
        Grains of the whole cell (>= 2).
    L : float
        Length of the whole cell, d_p.
    model : str
        "paper" or "text" conventions (as EdwardsEnsemble).
    coupling : str
        A registered coupling (tapcell.theory.couplings.COUPLINGS): "independent",
        "equal-height", "equal-c" (M/2 grains a half), or "exchange", "own-x" (grains
        move between the halves; module docstring).
    method : str
        "fast", "exact" (small M) or "saddle" (the constrained maximum; the fast sum of
        exchange and own-x).

    Results (after ``compute(X)``, or ``compute(X1=, X2=)``: their mean, or for own-x
    each half's own)
    --------------------------------------------------------------------
    halves : dict
        "1" and "2": ``rho`` (<rho_a..rho_e>), ``mean_areas`` (d_p^2), ``height_loss``
        (d_p), ``free_volume`` (d_p^2), ``grains`` (<M_s>), ``grains_per_half_row``
        (L/2: the halves are row-canonical), ``top`` (d_p above the rows' base:
        joint_saddle.top_coefficients), ``X``.
    X (the mean of the halves'), coupling, deltas, ln_z (None for the saddle point),
    tension (exchange, own-x: the multiplier tau of e^{tau (H_1 - H_2)}), method (the
    sum taken: "saddle" for exchange and own-x unless "exact")

    Examples
    --------
    >>> ens = CoupledEnsemble(0.2, 0.3, coupling="equal-height").compute(X=0.3)
    >>> sorted(ens.results.halves), round(float(ens.results.halves["1"].rho.sum()), 12)
    (['1', '2'], 1.0)
    """

    def __init__(self, delta1: float, delta2: float, M: int = GRAINS, L: float = LENGTH,
                 model="paper", coupling: str = "equal-height", method: str = "fast"):
        self.deltas = (check_delta(delta1), check_delta(delta2))
        self.coupling_model = coupling_named(coupling)
        self.coupling_model.check_method(method)
        if int(M) != M or M < 2:
            raise ValueError(f"M must be an integer >= 2, got {M}")
        if not L > 0:
            raise ValueError(f"L must be > 0, got {L}")
        self.M, self.L = int(M), float(L)
        self.half_M, self.half_L = int(round(self.M / 2)), self.L / 2.0
        self.coupling, self.method = self.coupling_model.name, method
        self.convention = convention(model)
        self._weights = None          # built at the first X, then moved to each X
        self._results = None

    def weights(self, Xs) -> tuple[LogWeight, LogWeight]:
        """The halves' pure weights (M/2 grains, L/2), each at its X of Xs."""
        if self._weights is None:
            self._weights = tuple(LogWeight(d, x, M=self.half_M, L=self.half_L,
                                            model=self.convention)
                                  for d, x in zip(self.deltas, Xs))
            return self._weights
        return tuple(w.at(x) for w, x in zip(self._weights, Xs))

    def open_weights(self, Xs) -> tuple[OpenWeight, OpenWeight]:
        """The halves' weights with their grain numbers free, each at its own X."""
        return tuple(OpenWeight(d, x, self.half_L, model=self.convention)
                     for d, x in zip(self.deltas, Xs))

    def saddle_start(self, Xs, grains) -> np.ndarray:
        """Both halves' pure saddle points at the given grains, one vector of ten."""
        return np.concatenate([pure_saddle(d, x, m, self.half_L, model=self.convention)
                               for d, x, m in zip(self.deltas, Xs, grains)])

    def compute(self, X=None, X1=None, X2=None) -> "CoupledEnsemble":
        coupling = self.coupling_model
        Xs = coupling.compactivities(X, X1, X2)
        mean_n, ln_z, extra = coupling.solve(self, Xs, self.method)
        halves = {}
        for key, delta, n, x in zip(("1", "2"), self.deltas, mean_n, Xs):
            n = np.asarray(n, dtype=float)
            grains = float(n.sum())
            rho = n / grains
            halves[key] = Results(
                delta=delta, X=x, rho=rho, mean_areas=mean_areas(rho, delta),
                minimal_areas=minimal_areas(delta),
                free_volume=float(free_volume(n, delta)),
                height_loss=float(height_loss(n, delta, self.half_L)),
                grains=grains, grains_per_half_row=self.half_L,
                top=float(n @ top_coefficients(delta, self.half_L)))
        self._results = Results(X=0.5 * (Xs[0] + Xs[1]), deltas=self.deltas, M=self.M,
                                L=self.L, half_M=self.half_M, coupling=self.coupling,
                                method=coupling.method_taken(self.method),
                                model=self.convention.name,
                                halves=halves, ln_z=None if ln_z is None else float(ln_z),
                                **extra)
        return self


#: the numerical error of a half's rho_a in the couplings' sums: exact against fast
#: 2.5e-4 (equal-c), the saddle point against the histogram sums 8.4e-4 at M = 6003
#: (docs/methods.md); a change of rho_a within it says nothing
EFFECT_TOLERANCE = 1e-3


def effect_verdict(alone: dict, coupled: dict, narrow: str, wide: str,
                   tolerance: float = EFFECT_TOLERANCE) -> str:
    """'yes' when the narrow half orders more than alone and the wide half less, both by
    more than the tolerance; 'no' when either moves the other way by more; else 'within
    the numerical error'."""
    up = coupled[narrow] - alone[narrow]
    down = alone[wide] - coupled[wide]
    if up > tolerance and down > tolerance:
        return "yes"
    if up < -tolerance or down < -tolerance:
        return "no"
    return "within the numerical error"


def paper_effect(result, X1: float, X2: float, model="paper") -> Results:
    """The paper's qualitative result for one computed coupling: does the narrow half
    order more than it does alone, and the wide half less, beyond the numerical error
    (EFFECT_TOLERANCE)?  'Alone' is the pure ensemble of each half (M/2 grains, length
    L/2) at its own X_s."""
    from .edwards import EdwardsEnsemble
    deltas = result.deltas
    narrow, wide = ("1", "2") if deltas[0] < deltas[1] else ("2", "1")
    alone = {key: float(EdwardsEnsemble(d, M=result.half_M, L=result.L / 2, model=model)
                        .compute(x).rho[0])
             for key, d, x in (("1", deltas[0], X1), ("2", deltas[1], X2))}
    coupled = {key: float(result.halves[key].rho[0]) for key in ("1", "2")}
    verdict = effect_verdict(alone, coupled, narrow, wide)
    return Results(alone=alone, coupled=coupled, narrow=narrow, verdict=verdict,
                   tolerance=EFFECT_TOLERANCE, shows_effect=verdict == "yes")


def joint_prediction(delta1: float, rho_a1: float, delta2: float, rho_a2: float,
                     M: int = GRAINS, L: float = LENGTH, model: str = "paper",
                     couplings=None, method: str = "fast") -> Results:
    """The prediction for the coupled cell from its two pure cells: X fitted to each
    pure cell's rho_a, and every coupling at those X (joint_prediction_at).

    Parameters
    ----------
    delta1, delta2 : float
        Widths of the halves (narrow middle, wide outer), 0 < delta < 0.45.
    rho_a1, rho_a2 : float
        Measured rho_a of the pure cells of these widths.
    M, L : int, float
        Grains and cell length (d_p) of the coupled cell; each half has M/2 and L/2.
    model : str
        Model conventions ("paper": calibrated preset; "text": literal).
    couplings : sequence of str, optional
        Couplings to evaluate (default: all of COUPLINGS).
    method : str
        CoupledEnsemble's method ("saddle": every coupling in milliseconds).

    Returns
    -------
    Results
        ``X1``, ``X2`` (the pure fits), ``X`` (their mean) and ``couplings``: per
        coupling the CoupledEnsemble results (``halves["1"|"2"].rho``, ``.grains``,
        ``.top``, ...).

    Raises
    ------
    FitError
        When a pure rho_a is out of the model's reach; the message names the width.
    """
    X = {}
    for key, delta, rho_a in (("1", delta1, rho_a1), ("2", delta2, rho_a2)):
        try:
            X[key] = fit_compactivity(delta, float(rho_a), M=M, L=L, model=model)
        except FitError as err:
            raise FitError(f"pure delta = {delta}: {err}") from None
    return joint_prediction_at(delta1, X["1"], delta2, X["2"], M=M, L=L, model=model,
                               couplings=couplings, method=method)


def joint_prediction_at(delta1: float, X1: float, delta2: float, X2: float,
                        M: int = GRAINS, L: float = LENGTH, model: str = "paper",
                        couplings=None, method: str = "fast") -> Results:
    """Every coupling of the coupled cell at the pure cells' compactivities X1, X2: own-x
    at each half's own, the others at their mean (the paper's choice)."""
    out = Results(X1=float(X1), X2=float(X2), X=0.5 * (float(X1) + float(X2)), couplings={})
    for coupling in couplings or COUPLINGS:
        out.couplings[coupling] = CoupledEnsemble(
            delta1, delta2, M=M, L=L, model=model, coupling=coupling,
            method=method).compute(X1=X1, X2=X2).results
    return out
