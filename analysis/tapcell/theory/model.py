"""The Edwards volume ensemble of the pure cell: conventions, areas, log weights.

Paper, "Edwards volume ensemble" and "Calculations according to the canonical
ensemble".  Lengths are in units of d_p.  For a composition n = (n_a..n_e) of M
grains (n_i = M rho_i) in a row-canonical cell (N = L grains per row):

    ln w(n) = ln M! - sum_i ln n_i!                      g_c
            + p * sum_ij (n_i n_j / M) ln C_ij           pair factor (3M pairs: p = 3)
            - p * s * sum_i n_i ln R_i                   R_i = row sums of C
            + G * ln(V_f / V_f(all a))                   g_s
            + lambda * V_f / X                           Boltzmann-like factor (+ sign)

with V_f = M (1 + delta)(A1 - A2) sum_i rho_i c_i (from Eq. Vf with K = M/L rows).
The four conventions (p, s, G, lambda) are named; see PRESETS.

delta and X are checked where they enter (check_delta, check_compactivity: the CLI
and the public classes LogWeight, EdwardsEnsemble, CoupledEnsemble, SpinModel); the
formulas below take them as checked.
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from ..defaults import GRAINS, LENGTH
from .pair_counts import pair_counts

#: c_i of the minimal areas A_i = c_i A2 + (6 - c_i) A1, groups a..e (paper,
#: "Introduction of configuration groups": A_a = 6 A2, A_b = 4.5 A2 + 1.5 A1,
#: A_c = 3.8 A2 + 2.2 A1, A_d = 3 A2 + 3 A1, A_e = 1.5 A2 + 4.5 A1)
AREA_COEFFICIENTS = np.array([6.0, 4.5, 3.8, 3.0, 1.5])

#: Voronoi share of the free space around a grain (paper, "Edwards volume
#: ensemble": the Voronoi cell is larger than its minimum by V_f (sqrt3 - 1/3)/(1 + sqrt3/2))
VORONOI_SHARE = (math.sqrt(3.0) - 1.0 / 3.0) / (1.0 + math.sqrt(3.0) / 2.0)

DELTA_MAX = 0.45   # the thin-cell regime 0 < delta < 0.45 (paper, Introduction)


def check_delta(delta: float) -> float:
    if not (0.0 < delta < DELTA_MAX):
        raise ValueError(f"delta must satisfy 0 < delta < {DELTA_MAX}, got {delta}")
    return float(delta)


def check_compactivity(X: float) -> float:
    if not (X > 0 and math.isfinite(X)):
        raise ValueError(f"X must be > 0, got {X}")
    return float(X)


def area_equilateral() -> float:
    """A1 = sqrt(3)/12: a third of the equilateral triangle of same-wall grains."""
    return math.sqrt(3.0) / 12.0


def area_gap(delta: float) -> float:
    """A1 - A2 = (sqrt3 - sqrt(3 - 4 delta^2))/12, the area a grain gains by crossing to
    the other wall, as delta^2 / (3 (sqrt3 + sqrt(3 - 4 delta^2))): the difference of
    the two areas cancels to nothing for delta below about 1e-8, this form never."""
    return delta * delta / (3.0 * (math.sqrt(3.0) + math.sqrt(3.0 - 4.0 * delta * delta)))


def area_isosceles(delta: float) -> float:
    """A2 = sqrt(3 - 4 delta^2)/12: one grain of the triangle on the other wall."""
    return math.sqrt(3.0 - 4.0 * delta * delta) / 12.0


def minimal_areas(delta: float, coefficients=AREA_COEFFICIENTS) -> np.ndarray:
    """Minimal Voronoi areas A_a..A_e of the groups: the paper's approximations, or
    from other coefficients c_i (A_i = c_i A2 + (6 - c_i) A1)."""
    a1, a2 = area_equilateral(), area_isosceles(delta)
    c = np.asarray(coefficients, dtype=float)
    return c * a2 + (6.0 - c) * a1


def free_volume(n, delta: float, coefficients=AREA_COEFFICIENTS) -> np.ndarray:
    """V_f = (1 + delta)(A1 - A2) sum_i n_i c_i of compositions n (..., 5)."""
    gap = area_gap(delta)
    return (1.0 + delta) * gap * (np.asarray(n, dtype=float) @ np.asarray(coefficients, float))


def mean_areas(rho, delta: float, coefficients=AREA_COEFFICIENTS) -> np.ndarray:
    """<A_i>: minimal area plus the Voronoi share of the mean free space per grain.

    The free space per grain is <V_f>/M, as a volume; divided by the width
    (1 + delta) it is an area in the x-z plane, the same for every group."""
    extra = free_volume(rho, delta, coefficients) / (1.0 + delta) * VORONOI_SHARE
    return minimal_areas(delta, coefficients) + extra


@dataclass(frozen=True)
class Convention:
    """The four conventions of ln w(n) (see the module docstring).

    gs_exponent is a number, or "L" (the text's exponent N, the grains per row, which
    is L in the canonical cell) or "M" (the grain count)."""

    name: str
    pair_power: float          # p
    row_sum_power: float       # s
    gs_exponent: object        # G: float, "L" or "M"
    volume_factor: float       # lambda
    source: str = ""

    def gs_value(self, M: int, L: float) -> float:
        if self.gs_exponent == "L":
            return float(L)
        if self.gs_exponent == "M":
            return float(M)
        return float(self.gs_exponent)


#: The paper's text read literally: 3M pairs, no row-sum normalisation,
#: g_s = (V_f/V_f(a))^N with N = L, and e^{V_f/X}.
TEXT = Convention("text", 3.0, 0.0, "L", 1.0,
                  source="paper, Eqs. for g_s, g_c, the pair factor and Z, read literally")

PRESET_FILE = "paper_preset.json"


@lru_cache(maxsize=1)
def paper_convention() -> Convention:
    """The convention calibrated on the paper's DEM triples (tapcell calibrate)."""
    text = resources.files("tapcell").joinpath("data", PRESET_FILE).read_text()
    data = json.loads(text)
    return Convention("paper", data["p"], data["s"], data["G"], data["lambda"],
                      source=data["source"])


def convention(name) -> Convention:
    """A convention by preset name ("paper", the default, or "text"), or itself."""
    if isinstance(name, Convention):
        return name
    if name == "text":
        return TEXT
    if name == "paper":
        return paper_convention()
    raise ValueError(f"unknown model '{name}' (choose paper or text)")


class LogWeight:
    """ln w(n) for one (delta, M, L, convention, X), evaluated on many compositions.

    ln n! is scipy's gammaln(n + 1), so the same formula serves the integer sums
    and the continuous forms of the saddle point and the quadrature."""

    def __init__(self, delta, X, M=GRAINS, L=LENGTH, model="paper", row_length=None,
                 coefficients=None):
        self.delta = check_delta(delta)
        X = check_compactivity(X)
        if int(M) != M or M < 1:
            raise ValueError(f"M must be a positive integer, got {M}")
        if not L > 0:
            raise ValueError(f"L must be > 0, got {L}")
        self.X, self.M, self.L = float(X), int(M), float(L)
        # c_i of the group areas: the paper's (6, 4.5, 3.8, 3, 1.5), or computed ones.
        self.c = AREA_COEFFICIENTS if coefficients is None else np.asarray(coefficients, float)
        if self.c.shape != (5,) or not np.all(self.c > 0):
            raise ValueError("coefficients must be 5 positive numbers (groups a..e)")
        self.convention = convention(model)
        conv = self.convention
        C = pair_counts().astype(float)
        self.pair_matrix = conv.pair_power / self.M * np.log(C)          # (p/M) ln C
        row_sums = C.sum(axis=1)
        # N grains per row (K = M/N rows): N = L is the canonical cell.  Eq. Vf then
        # has the extra free volume (sqrt3/2)(1 + delta) M (L/N - 1), counted here in
        # units of vf_per_c as an offset of sum_i n_i c_i.
        N = self.L if row_length is None else float(row_length)
        if not N > 0:
            raise ValueError(f"row_length must be > 0, got {row_length}")
        self.N = N
        self.G = float(N) if conv.gs_exponent == "L" else conv.gs_value(self.M, self.L)
        self.vf_per_c = (1.0 + self.delta) * area_gap(self.delta)
        self.c_offset = (math.sqrt(3.0) / 2.0 * (1.0 + self.delta) * self.M
                         * (self.L / N - 1.0) / self.vf_per_c)
        self._row_term = -conv.pair_power * conv.row_sum_power * np.log(row_sums)
        self._set_compactivity(self.X)

    def _set_compactivity(self, X: float) -> None:
        volume = self.convention.volume_factor * self.vf_per_c
        self.X = X
        self.linear = self._row_term + volume * self.c / X
        self.constant = volume * self.c_offset / X

    def at(self, X: float) -> "LogWeight":
        """The same weight at compactivity X (checked); the rest as built, so that a
        scan over X checks and builds the X-independent parts once."""
        other = copy.copy(self)
        other._set_compactivity(check_compactivity(X))
        return other

    def __call__(self, n: np.ndarray) -> np.ndarray:
        """ln w for compositions n (K, 5), each summing to M; integer or not (ln n!
        is ln Gamma(n + 1))."""
        from scipy.special import gammaln
        nf = np.asarray(n, dtype=float)
        value = gammaln(self.M + 1.0) - gammaln(nf + 1.0).sum(axis=1)
        value += np.einsum("ki,ij,kj->k", nf, self.pair_matrix, nf)
        value += nf @ self.linear + self.constant
        with np.errstate(invalid="ignore", divide="ignore"):
            # V_f <= 0 (too many grains per row) has no weight.
            u = nf @ self.c + self.c_offset
            value += np.where(u > 0, self.G * np.log(np.maximum(u, 1e-300) / (self.c[0] * self.M)),
                              -np.inf)
        return value

    def continuous(self, n: np.ndarray):
        """ln w, its gradient and Hessian (5-D) at a continuous composition n (5,)."""
        from scipy.special import gammaln, polygamma
        n = np.asarray(n, dtype=float)
        nc = n @ self.c + self.c_offset
        if nc <= 0:   # no free volume: no weight
            return -math.inf, np.full(5, np.nan), np.full((5, 5), np.nan)
        value = (gammaln(self.M + 1.0) - gammaln(n + 1.0).sum() + n @ self.pair_matrix @ n
                 + n @ self.linear + self.constant + self.G * math.log(nc / (self.c[0] * self.M)))
        grad = (-polygamma(0, n + 1.0) + 2.0 * self.pair_matrix @ n + self.linear
                + self.G * self.c / nc)
        hess = (np.diag(-polygamma(1, n + 1.0)) + 2.0 * self.pair_matrix
                - self.G * np.outer(self.c, self.c) / nc**2)
        return value, grad, hess
