"""Summation of the Edwards partition sum over compositions: exact and fast.

exact_sum: every composition of M grains into the 5 groups, log-sum-exp; the
reference for small M (M up to about 150).

fast_sum: the summand is sharply peaked for large M.  Newton's method finds its
maximum (the saddle point) and the Hessian there.  The group with the largest mean
is the dependent one (n = M - the others), so that it is never near zero.  Of the
four free groups, those whose distribution is narrow or close to n = 0 are summed
exactly over integers ("discrete"); the others ("continuous") are integrated with
the trapezoidal rule on a grid in the whitened coordinates of the conditional
Gaussian, around the conditional maximum for each discrete value.  Replacing the
integer sum by the integral is exact up to exp(-2 pi^2 sigma^2) (Poisson summation)
for sigma >= 4 in every continuous direction; the trapezoidal rule of a smooth peak
with step tau is exact up to about exp(-2 pi^2 / tau^2).  check=True repeats the sum
with half the step and reports the largest change of <rho_i> (step refinement).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .model import LogWeight

SIGMA_DISCRETE = 4.0   # narrower than this (in compositions): summed over integers
WIDTH = 5.5            # the sums reach +-WIDTH standard deviations
STEP = 0.9             # trapezoidal step in standard deviations
EXACT_FALLBACK_M = 200  # below this, a summand without a Gaussian peak is summed exactly


@dataclass
class SumResult:
    """Moments of the composition under the normalised weight."""

    ln_z: float                 # ln of the sum over compositions
    mean_n: np.ndarray          # <n_i>, i = a..e
    points: int                 # summand evaluations
    refinement_change: float = float("nan")   # max |d<rho>| when the step is halved


def _log_sum_and_mean(log_w: np.ndarray, n: np.ndarray, cell: float = 0.0):
    top = log_w.max()
    weights = np.exp(log_w - top)
    total = weights.sum()
    return top + math.log(total) + cell, (weights @ n) / total


@lru_cache(maxsize=64)
def compositions_of(total: int, parts: int) -> np.ndarray:
    """All compositions of `total` into `parts` non-negative integers, (K, parts), in
    lexicographic order; cached (the saddle point's start grid, small joint sums)."""
    return compositions(total, parts)


def compositions(total: int, parts: int) -> np.ndarray:
    """compositions_of, uncached: the exact sums build one block per n_a, hundreds of
    distinct blocks that a cache would only hold in memory."""
    if parts == 1:
        return np.array([[total]], dtype=np.int64)
    if parts == 3:        # the inner loop of every exact sum, in one pass of numpy
        first = np.repeat(np.arange(total + 1), np.arange(total + 1, 0, -1))
        starts = np.concatenate(([0], np.cumsum(np.arange(total + 1, 0, -1))[:-1]))
        second = np.arange(len(first)) - starts[first]
        return np.column_stack([first, second, total - first - second]).astype(np.int64)
    blocks = []
    for first in range(total + 1):
        rest = compositions(total - first, parts - 1)
        blocks.append(np.hstack([np.full((len(rest), 1), first, dtype=np.int64), rest]))
    return np.vstack(blocks)


def exact_sum(weight: LogWeight) -> SumResult:
    """Direct sum over all compositions of weight.M grains."""
    M = weight.M
    if M > EXACT_FALLBACK_M:
        raise ValueError(f"the exact sum is for small M (<= {EXACT_FALLBACK_M}), got M = {M}")
    parts = []
    count = 0
    # One block per n_a keeps memory small: compositions of the rest into 4 groups.
    for n_a in range(M + 1):
        rest = compositions(M - n_a, 4)
        n = np.hstack([np.full((len(rest), 1), n_a, dtype=np.int64), rest])
        parts.append(_log_sum_and_mean(weight(n), n))
        count += len(n)
    ln_parts = np.array([p[0] for p in parts])
    ln_z = ln_parts.max() + math.log(np.exp(ln_parts - ln_parts.max()).sum())
    share = np.exp(ln_parts - ln_z)
    return SumResult(ln_z, share @ np.array([p[1] for p in parts]), count)


class CompositionCoordinates:
    """A composition n of M grains in 4 free coordinates x, the dependent group being
    M - sum(x): the variables of the saddle-point sums here and in joint_partition."""

    def __init__(self, M: int, dependent: int):
        self.M, self.dependent = M, dependent
        self.free = [i for i in range(5) if i != dependent]
        self.P = np.zeros((5, 4))
        self.P[dependent, :] = -1.0
        for k, i in enumerate(self.free):
            self.P[i, k] = 1.0

    def full(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        n = np.empty((len(x), 5))
        n[:, self.free] = x
        n[:, self.dependent] = self.M - x.sum(axis=1)
        return n


def saddle_point(weight: LogWeight, max_iter: int = 200):
    """Maximum of the continuous ln w over the simplex: (n*, Hessian in 5-D)."""
    M = weight.M
    # Start from the best point of a coarse simplex grid (step 1/20).
    grid = compositions_of(20, 5) * (M / 20.0)   # cached
    n = grid[np.argmax(weight(grid))].astype(float)
    n = np.clip(n, 1e-3 * M / 20.0, None)
    n *= M / n.sum()
    coords = CompositionCoordinates(M, int(np.argmax(n)))
    x = n[coords.free]

    def evaluate(x):
        value, grad, hess = weight.continuous(coords.full(x)[0])
        return value, coords.P.T @ grad, coords.P.T @ hess @ coords.P

    value, grad, hess = evaluate(x)
    for _ in range(max_iter):
        try:
            step = -np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            step = grad
        if not np.all(np.isfinite(step)) or grad @ step <= 0:
            step = grad / max(1.0, np.abs(grad).max())   # plain ascent
        scale, accepted = 1.0, False
        while scale > 1e-14:
            trial = np.clip(x + scale * step, 0.0, None)
            if trial.sum() <= M:
                t_value, t_grad, t_hess = evaluate(trial)
                if t_value >= value - 1e-12 * abs(value):
                    accepted = True
                    break
            scale *= 0.5
        if not accepted:
            break
        moved = np.abs(trial - x).max()
        x, value, grad, hess = trial, t_value, t_grad, t_hess
        if moved < 1e-10 * M:
            break
    n_star = coords.full(x)[0]
    _, _, hess5 = weight.continuous(n_star)
    return n_star, hess5


def narrow_groups(x_star, sigma, width, threshold=SIGMA_DISCRETE) -> list[int]:
    """Free coordinates summed over integers: narrower than threshold, or reaching
    n = 0 within width standard deviations."""
    return [k for k in range(len(x_star))
            if sigma[k] < threshold or x_star[k] - width * sigma[k] < 0]


def integer_grid(x_star, sigma, groups, M, width, max_points=None) -> np.ndarray:
    """Every integer combination of the given free coordinates within width standard
    deviations (+-2) of x_star and at most M in all, (K, len(groups)); ArithmeticError
    if the box holds more than max_points (None: no limit)."""
    values = []
    for k in groups:
        lo = max(0, int(math.floor(x_star[k] - width * sigma[k] - 2)))
        hi = min(M, int(math.ceil(x_star[k] + width * sigma[k] + 2)))
        values.append(np.arange(lo, hi + 1, dtype=float))
    if max_points is not None and math.prod(len(v) for v in values) > max_points:
        raise ArithmeticError(f"the narrow groups span more than {max_points} "
                              f"integer points at M = {M}")
    if not groups:
        return np.zeros((1, 0))
    grid = np.stack(np.meshgrid(*values, indexing="ij"), axis=-1).reshape(-1, len(groups))
    return grid[grid.sum(axis=1) <= M]


def fast_sum(weight: LogWeight, check: bool = False, width: float = WIDTH,
             step: float = STEP) -> SumResult:
    """Hybrid integer sum and quadrature around the saddle point (module docstring)."""
    M = weight.M
    n_star, hess5 = saddle_point(weight)
    coords = CompositionCoordinates(M, int(np.argmax(n_star)))
    x_star = n_star[coords.free]
    A = -(coords.P.T @ hess5 @ coords.P)       # precision matrix of the free groups
    try:
        if np.linalg.eigvalsh(A).min() <= 0:
            raise np.linalg.LinAlgError
        cov = np.linalg.inv(A)
        sigma = np.sqrt(np.diag(cov))
    except np.linalg.LinAlgError:
        # For small M the pair factor can outweigh the curvature of ln n!: no
        # Gaussian peak, but then the exact sum is cheap.
        if M <= EXACT_FALLBACK_M:
            return exact_sum(weight)
        raise ArithmeticError(f"ln w has no Gaussian maximum at M = {M}") from None
    discrete = narrow_groups(x_star, sigma, width)
    result = _hybrid_sum(weight, coords, x_star, A, sigma, discrete, width, step)
    if check:
        finer = _hybrid_sum(weight, coords, x_star, A, sigma, discrete, width, step / 2)
        result.refinement_change = float(np.abs(finer.mean_n - result.mean_n).max() / M)
    return result


def _hybrid_sum(weight, coords, x_star, A, sigma, discrete, width, step) -> SumResult:
    M = weight.M
    continuous = [k for k in range(4) if k not in discrete]
    d_grid = integer_grid(x_star, sigma, discrete, M, width)

    if not continuous:
        x = np.zeros((len(d_grid), 4))
        x[:, discrete] = d_grid
        n = coords.full(x)
        n = n[n[:, coords.dependent] >= 0]
        ln_z, mean = _log_sum_and_mean(weight(n), n)
        return SumResult(ln_z, mean, len(n))

    C, D = continuous, discrete
    A_cc = A[np.ix_(C, C)]
    cov_cc = np.linalg.inv(A_cc)
    # Whitening: x_C = x_C*(d) + L t with L L^T = cov_cc.
    L = np.linalg.cholesky(cov_cc)
    shift = -cov_cc @ A[np.ix_(C, D)] if D else np.zeros((len(C), 0))
    ticks = np.arange(-width, width + step / 2, step)
    t = np.array(list(itertools.product(ticks, repeat=len(C))))
    offsets = t @ L.T                                   # (T, |C|)
    points = []
    for d in d_grid:
        x = np.empty((len(t), 4))
        x[:, D] = d
        x[:, C] = x_star[C] + shift @ (d - x_star[D]) + offsets
        points.append(x)
    x = np.vstack(points)
    n = coords.full(x)
    keep = (n >= 0).all(axis=1)
    n = n[keep]
    # Each quadrature point stands for the volume step^|C| det L of compositions.
    cell = len(C) * math.log(step) + float(np.log(np.diag(L)).sum())
    ln_z, mean = _log_sum_and_mean(weight(n), n, cell)
    return SumResult(ln_z, mean, len(n))
