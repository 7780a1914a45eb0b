"""The Edwards volume ensemble of the pure cell, as a compute object, and the
compactivity fit (paper, "Calculations according to the canonical ensemble")."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..defaults import GRAINS, LENGTH
from .configurations import GROUPS
from .model import (AREA_COEFFICIENTS, LogWeight, area_gap, check_delta, convention, free_volume,
                    mean_areas, minimal_areas)
from .partition import exact_sum, fast_sum
from ..results import HasResults, Results

#: The paper fits X "by interval halving ... until precision +-0.005 is reached on
#: the order parameter" (paper, "Calculations according to the canonical ensemble").
PAPER_FIT_TOLERANCE = 0.005

#: Compactivity standing in for X -> infinity (lambda V_f / X below 1e-3 for M = 6000).
X_INFINITE = 1.0e9


class EdwardsEnsemble(HasResults):
    """Canonical Edwards volume ensemble of one pure cell (paper, "Edwards volume
    ensemble"): M grains in rows of L, each in one of the five groups a..e, weighted by
    their multiplicities and exp(-lambda V_f / X).

    Parameters
    ----------
    delta : float
        Cell width W = (1 + delta) d_p, 0 < delta < 0.45.
    M : int
        Number of grains (6000).
    L : float
        Cell length in d_p (69); the model has N = L grains per row.
    model : str
        "paper" (the calibrated preset) or "text" (the paper's text taken literally).
    method : str
        "fast" (saddle point and quadrature) or "exact" (the full sum, small M).
    areas : str
        "paper" (the paper's group areas) or "computed" (minimal areas per
        configuration, tapcell.theory.minimal_areas).
    row_length : float, optional
        Grains per row N (default N = L); a packing with more grains per row than L
        has the extra free volume (sqrt3/2)(1 + delta) M (L/N - 1) (model.LogWeight).

    Results (after ``compute(X)``)
    ------------------------------
    rho : ndarray (5,)
        <rho_a..rho_e>.
    mean_areas, minimal_areas : ndarray (5,)
        <A_i> and the minimal area of each group, d_p^2.
    free_volume, free_volume_per_grain : float
        <V_f> (d_p^2) of the cell and per grain.
    ln_z : float
        ln Z of the sum.

    Examples
    --------
    >>> ens = EdwardsEnsemble(delta=0.3).compute(X=0.2)
    >>> ens.results.rho.shape, round(float(ens.results.rho.sum()), 12)   # rho_a .. rho_e
    ((5,), 1.0)
    """

    def __init__(self, delta: float, M: int = GRAINS, L: float = LENGTH, model="paper",
                 method: str = "fast", areas: str = "paper", row_length: float | None = None):
        self.delta = check_delta(delta)
        if method not in ("fast", "exact"):
            raise ValueError(f"method must be fast or exact, got '{method}'")
        if areas == "paper":
            self.coefficients = AREA_COEFFICIENTS
        elif areas == "computed":   # minimal areas per configuration (minimal_areas.py)
            from .minimal_areas import group_area_coefficients
            self.coefficients = group_area_coefficients(self.delta)
        else:
            raise ValueError(f"areas must be paper or computed, got '{areas}'")
        self.M, self.L, self.method = int(M), float(L), method
        self.row_length = None if row_length is None else float(row_length)
        self.convention = convention(model)
        self._weight = None           # built at the first X, then moved to each X
        self._minimal_areas = minimal_areas(self.delta, self.coefficients)
        self._results = None

    def weight(self, X: float) -> LogWeight:
        if self._weight is None:
            self._weight = LogWeight(self.delta, X, M=self.M, L=self.L, model=self.convention,
                                     coefficients=self.coefficients,
                                     row_length=self.row_length)
            return self._weight
        return self._weight.at(X)

    def compute(self, X: float, check: bool = False) -> "EdwardsEnsemble":
        weight = self.weight(X)
        summed = exact_sum(weight) if self.method == "exact" else fast_sum(weight, check=check)
        rho = summed.mean_n / self.M
        vf = float(free_volume(summed.mean_n, self.delta, self.coefficients))
        self._results = Results(
            X=float(X), delta=self.delta, M=self.M, L=self.L, model=self.convention.name,
            row_length=self.L if self.row_length is None else self.row_length,
            method=self.method, rho=rho,
            mean_areas=mean_areas(rho, self.delta, self.coefficients),
            minimal_areas=self._minimal_areas.copy(), free_volume=vf,
            free_volume_per_grain=vf / self.M, ln_z=summed.ln_z, points=summed.points,
            refinement_change=summed.refinement_change)
        return self

    @property
    def rho(self) -> np.ndarray:
        return self.results.rho


def rho_a(delta: float, X: float, **kwargs) -> float:
    return float(EdwardsEnsemble(delta, **kwargs).compute(X).rho[0])


class FitError(ValueError):
    """The measured order parameter is outside the model's range."""


HALVING_CAP = 200    # steps of fit_compactivity's halving (log X) before it gives up


def order_parameter_range(delta: float, **kwargs) -> tuple[float, float]:
    """rho_a at X -> infinity (the smallest the model gives) and the largest, 1."""
    return rho_a(delta, X_INFINITE, **kwargs), 1.0


def _bracket(rho_at, delta, target):
    """(lo, hi) in X with rho_at(lo) > target > rho_at(hi)."""
    low_limit = rho_at(X_INFINITE)
    if not (low_limit < target < 1.0):
        raise FitError(f"rho_a = {target} is outside the model's range "
                       f"({low_limit:.4f}, 1) at delta = {delta}")
    lo, hi = 1e-3, 1.0
    while rho_at(lo) <= target:
        lo /= 4.0
        if lo < 1e-12:
            raise FitError(f"no compactivity gives rho_a = {target} at delta = {delta}")
    while rho_at(hi) >= target:
        hi *= 4.0
        if hi > X_INFINITE:
            raise FitError(f"no compactivity gives rho_a = {target} at delta = {delta}")
    return lo, hi


def fit_compactivity(delta: float, target_rho_a: float, tolerance: float | None = None,
                     **kwargs) -> float:
    """The compactivity X at which the pure cell's <rho_a>(X) is the measured value.

    Parameters
    ----------
    delta : float
        Cell width (1 + delta) d_p.
    target_rho_a : float
        Measured rho_a, in (0, 1).
    tolerance : float, optional
        None solves to full precision (brentq); a number > 0 halves the interval in log X
        until |rho_a - target| <= tolerance, as the paper does (PAPER_FIT_TOLERANCE).
    **kwargs
        M, L, model, areas of EdwardsEnsemble.

    Returns
    -------
    float
        X, in the model's units of volume (d_p^2 with lambda of the preset).

    Raises
    ------
    FitError
        When no X > 0 reaches target_rho_a (a ValueError).
    """
    ensemble = EdwardsEnsemble(delta, **kwargs)    # checks delta; built once for every X
    if not (0.0 < target_rho_a < 1.0):
        raise FitError(f"rho_a must be in (0, 1), got {target_rho_a}")
    # a tolerance <= 0 (or NaN) is never met: the halving would end in FitError after its cap
    if tolerance is not None and not (0.0 < tolerance < math.inf):
        raise ValueError(f"tolerance must be a number > 0, or None for full precision, "
                         f"got {tolerance}")

    def rho_at(X):
        return float(ensemble.compute(X).rho[0])
    lo, hi = _bracket(rho_at, delta, target_rho_a)
    if tolerance is None:
        return float(math.exp(brentq(lambda t: rho_at(math.exp(t)) - target_rho_a,
                                     math.log(lo), math.log(hi), xtol=1e-12, rtol=1e-10)))
    # rho_a falls with X: halving in log X narrows the bracket to a factor 1 + 1e-15
    # long before HALVING_CAP steps, unless the bracket is wrong or tolerance cannot be met
    for _ in range(HALVING_CAP):
        mid = math.sqrt(lo * hi)
        value = rho_at(mid)
        if abs(value - target_rho_a) <= tolerance:
            return mid
        if value > target_rho_a:
            lo = mid
        else:
            hi = mid
    raise FitError(f"the halving fit of rho_a = {target_rho_a} at delta = {delta} did not "
                   f"come within {tolerance} in {HALVING_CAP} steps (X between {lo:.6g} "
                   f"and {hi:.6g})")


def rho_dict(rho) -> dict:
    return {g: float(v) for g, v in zip(GROUPS, rho)}


def grand_canonical(delta: float, X: float, M: int = GRAINS, L: float = LENGTH, model="paper",
                    rows=None) -> Results:
    """<N> = sum_N N Z(N) / sum_N Z(N) (paper, Eq. for <N>) over grains per row N.

    Z(N) is the canonical sum with K = M/N rows: Eq. Vf gains the free volume
    (sqrt3/2)(1 + delta) M (L/N - 1), which enters g_s and e^{V_f/X}.  By default N
    runs from L/2 to the largest N with any positive free volume."""
    check_delta(delta)
    conv = convention(model)
    if rows is None:
        gap = area_gap(delta)
        n_max = int(math.floor(L / (1.0 - 12.0 * gap / math.sqrt(3.0)) - 1e-9))
        rows = np.arange(max(1, int(math.ceil(L / 2))), n_max + 1)
    rows = np.asarray(rows, dtype=float)
    ln_z = []
    for N in rows:
        weight = LogWeight(delta, X, M=M, L=L, model=conv, row_length=N)
        try:
            ln_z.append(fast_sum(weight).ln_z)
        except ArithmeticError:
            ln_z.append(-np.inf)
    ln_z = np.array(ln_z)
    share = np.exp(ln_z - ln_z.max())
    share /= share.sum()
    return Results(rows=rows, ln_z=ln_z, mean_N=float(share @ rows),
                   most_probable_N=float(rows[np.argmax(ln_z)]), L=float(L),
                   X=float(X), delta=float(delta), model=conv.name)
