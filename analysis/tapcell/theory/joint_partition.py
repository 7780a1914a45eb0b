"""Sums of the coupled cell's joint ensemble over both halves' compositions.

Half s (s = 1, 2) has its pure weight w_s(n^s) (a LogWeight of M/2 grains) and a
constraint variable u_s = kappa_s * sum_i n^s_i c_i, linear in the composition.  A
coupling keeps the pairs (n^1, n^2) whose u_1 and u_2 fall in the same bin of width
`step` (bins k = floor(u / step), common to both halves).  Then

    Z = sum_k H_1(k) H_2(k),     H_s(k) = sum of w_s over the compositions in bin k,

so each half is summed once, into a histogram over bins (with the mean composition
in each bin), and the pairs never are.

exact_histogram enumerates every composition (small M).  fast_histogram integrates
the density of u_s: the weight is tilted by e^{tau u_s} (a change of LogWeight's
linear coefficients) so that its saddle point sits at the joint peak, the free
coordinates are whitened as in partition.fast_sum and rotated so that one axis runs
along u_s, and the slices u_s = const are integrated on the other axes.  The slice
density is smooth on the scale of its width, so it is sampled coarsely, interpolated
(cubic in ln), and integrated over each bin; the bins' edges are modelled exactly, so
that the fast sum is the exact one up to the integer-versus-integral error of each
slab.  The tilt cancels in H_1 H_2 (e^{tau u_1} e^{-tau u_2} = 1 on u_1 = u_2) and is
divided out bin by bin.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from .model import LogWeight
from .partition import (EXACT_FALLBACK_M, STEP, WIDTH, CompositionCoordinates, compositions,
                        integer_grid, narrow_groups, saddle_point)

BIN_EPSILON = 1e-9       # u exactly on a bin edge (rational c_i) goes to the upper bin
SLICE_STEP = 0.25        # coarse u-sampling step, in joint standard deviations
SUBBINS = 8              # midpoint rule per bin on the interpolated density
# Narrower groups are summed over integers.  The integral replaces the integer sum up
# to exp(-2 pi^2 sigma^2) (Poisson summation): 5e-35 at sigma = 2.
SIGMA_DISCRETE = 2.0
MAX_INTEGER_POINTS = 2_000_000   # integer values of the narrow groups summed at most


@dataclass
class Histogram:
    """ln H(k) and the mean composition per bin, for bins first, first + 1, ..."""

    first: int
    ln_h: np.ndarray       # (K,)
    mean_n: np.ndarray     # (K, 5)
    points: int = 0


def constraint_values(n, weight: LogWeight, kappa: float) -> np.ndarray:
    """u = kappa * sum_i n_i c_i of compositions n (..., 5)."""
    return kappa * (np.asarray(n, dtype=float) @ weight.c)


def bin_index(u, step: float) -> np.ndarray:
    return np.floor(np.asarray(u) / step + BIN_EPSILON).astype(np.int64)


def _merge(ln_a, mean_a, ln_b, mean_b):
    """Log-sum of two weighted bins and the combined mean (arrays over bins)."""
    ln = np.logaddexp(ln_a, ln_b)
    with np.errstate(invalid="ignore"):
        share_a = np.where(np.isfinite(ln_a), np.exp(ln_a - ln), 0.0)
        share_b = np.where(np.isfinite(ln_b), np.exp(ln_b - ln), 0.0)
    mean = share_a[:, None] * np.nan_to_num(mean_a) + share_b[:, None] * np.nan_to_num(mean_b)
    return ln, mean


def binned(ln_w, u, n, step, tau, first, count):
    """Per-bin ln of the summed weight and the mean composition.

    Bin k is referred to max(ln w + tau u) - tau k step: within a bin the summand then
    stays below e^{|tau| step}, and the bins of the joint peak, far down the untilted
    tail but at the top of the tilted weight, do not underflow."""
    k = bin_index(u, step)
    top = float((ln_w + tau * u).max())
    w = np.exp(ln_w + tau * k * step - top)
    idx = k - first
    total = np.bincount(idx, weights=w, minlength=count)
    moments = np.stack([np.bincount(idx, weights=w * n[:, i], minlength=count)
                        for i in range(5)], axis=1)
    bins = first + np.arange(count)
    with np.errstate(divide="ignore", invalid="ignore"):
        ln_h = np.where(total > 0, top + np.log(total) - tau * bins * step, -np.inf)
        mean = moments / total[:, None]
    return ln_h, mean


def exact_histogram(weight: LogWeight, kappa: float, step: float,
                    tau: float = 0.0) -> Histogram:
    """Every composition of weight.M grains, summed per bin of u.  tau only sets the
    reference against underflow: any tau gives the same sums for the bins within e^-700
    of the maximum of w e^{tau u} (the others underflow), and the joint tilt puts that
    maximum at the joint peak."""
    M = weight.M
    if M > EXACT_FALLBACK_M:
        raise ValueError(f"the exact sum is for small M (<= {EXACT_FALLBACK_M} per half), "
                         f"got M = {M}")
    c = weight.c
    first = int(bin_index(kappa * c.min() * M, step)) - 1
    count = int(bin_index(kappa * c.max() * M, step)) - first + 2
    ln_h = np.full(count, -np.inf)
    mean_n = np.zeros((count, 5))
    points = 0
    for n_a in range(M + 1):          # one block per n_a keeps memory small
        rest = compositions(M - n_a, 4)
        n = np.hstack([np.full((len(rest), 1), n_a, dtype=np.int64), rest])
        block = binned(weight(n), constraint_values(n, weight, kappa), n, step, tau,
                        first, count)
        ln_h, mean_n = _merge(ln_h, mean_n, *block)
        points += len(n)
    return Histogram(first, ln_h, mean_n, points)


def tilted(weight: LogWeight, kappa: float, tau: float) -> LogWeight:
    """The weight times e^{tau u}, u = kappa sum_i n_i c_i."""
    out = copy.copy(weight)
    out.linear = weight.linear + tau * kappa * weight.c
    return out


@dataclass
class _Peak:
    n: np.ndarray          # saddle point of the tilted weight
    u: float               # u at the saddle point
    sigma_u: float         # Gaussian width of u


def tilted_peak(weight: LogWeight, kappa: float, tau: float) -> _Peak:
    w = tilted(weight, kappa, tau)
    n, hess5 = saddle_point(w)
    coords = CompositionCoordinates(w.M, int(np.argmax(n)))
    A = -(coords.P.T @ hess5 @ coords.P)
    g = kappa * (coords.P.T @ w.c)          # du/dx over the free coordinates
    try:
        var = float(g @ np.linalg.solve(A, g))
    except np.linalg.LinAlgError:
        var = float("nan")
    return _Peak(n, float(kappa * n @ w.c), math.sqrt(max(var, 0.0)))


def joint_tilt(w1: LogWeight, k1: float, w2: LogWeight, k2: float) -> float:
    """tau with u_1 at the saddle of w_1 e^{tau u_1} equal to u_2 at that of w_2 e^{-tau u_2}."""
    def mismatch(tau):
        return tilted_peak(w1, k1, tau).u - tilted_peak(w2, k2, -tau).u

    f0 = mismatch(0.0)
    if f0 == 0.0:
        return 0.0
    # The mismatch rises with tau; search away from 0 against its sign.
    scale = 1.0 / max(k1, k2)
    direction = -1.0 if f0 > 0 else 1.0
    hi = direction * scale * 1e-2
    for _ in range(80):
        if np.sign(mismatch(hi)) != np.sign(f0):
            break
        hi *= 2.0
    else:
        raise ArithmeticError("no tilt brings both halves to the same constraint value")
    lo = 0.0 if abs(hi) <= scale * 1e-2 else hi / 2.0
    return float(brentq(mismatch, min(lo, hi), max(lo, hi), xtol=1e-14 * scale, rtol=1e-12))


def _frame(weight: LogWeight, width: float):
    """Saddle point, free coordinates, precision and the integer values of the narrow
    groups (partition's narrow_groups and integer_grid, with this SIGMA_DISCRETE)."""
    M = weight.M
    n_star, hess5 = saddle_point(weight)
    coords = CompositionCoordinates(M, int(np.argmax(n_star)))
    x_star = n_star[coords.free]
    A = -(coords.P.T @ hess5 @ coords.P)
    if not np.all(np.isfinite(A)) or np.linalg.eigvalsh(A).min() <= 0:
        raise ArithmeticError(f"ln w has no Gaussian maximum at M = {M}")
    sigma = np.sqrt(np.diag(np.linalg.inv(A)))
    D = narrow_groups(x_star, sigma, width, SIGMA_DISCRETE)
    return coords, x_star, A, D, integer_grid(x_star, sigma, D, M, width, MAX_INTEGER_POINTS)


def _slice_density(w: LogWeight, kappa: float, frame, u_grid: np.ndarray, width: float,
                   step: float):
    """ln of the density of u under the (tilted) weight w on u_grid, and the mean
    composition there: integer sums over the narrow groups, and for each of their
    values the slab u = const of the wide groups, on a grid in whitened coordinates
    rotated so that the first axis runs along u."""
    coords, x_star, A, D, d_grid = frame
    C = [k for k in range(4) if k not in D]
    g_free = kappa * (coords.P.T @ w.c)      # u = u_base + g_free . x
    u_base = kappa * w.c[coords.dependent] * w.M
    cov_cc = np.linalg.inv(A[np.ix_(C, C)])
    Lc = np.linalg.cholesky(cov_cc)
    shift = -cov_cc @ A[np.ix_(C, D)] if D else np.zeros((len(C), 0))
    g_t = Lc.T @ g_free[C]                    # du/dt in the whitened coordinates
    g_norm = float(np.linalg.norm(g_t))
    Q, _ = np.linalg.qr(np.column_stack([g_t, np.eye(len(C))]))
    Q = Q[:, :len(C)] * np.sign(Q[:, 0] @ g_t)   # first axis along +g_t
    ticks = np.arange(-width, width + step / 2, step)
    rest = (np.array(list(itertools.product(ticks, repeat=len(C) - 1)))
            if len(C) > 1 else np.zeros((1, 0)))
    # (slab volume per unit u) = step^(|C|-1) det L / |g_t|
    ln_cell = ((len(C) - 1) * math.log(step) + float(np.log(np.diag(Lc)).sum())
               - math.log(g_norm))

    x_c0 = x_star[C] + (d_grid - x_star[D]) @ shift.T          # conditional maxima
    u0 = u_base + x_c0 @ g_free[C] + d_grid @ g_free[D]
    s1 = (u_grid[None, :] - u0[:, None]) / g_norm               # (D, U)
    d_idx, j_idx = np.nonzero(np.abs(s1) <= width + step)
    ln_s = np.full(len(u_grid), -np.inf)
    mean = np.zeros((len(u_grid), 5))
    points = 0
    chunk = max(1, 400000 // len(rest))
    rotate = Q.T @ Lc.T
    for start in range(0, len(d_idx), chunk):
        di, ji = d_idx[start:start + chunk], j_idx[start:start + chunk]
        s = np.empty((len(di), len(rest), len(C)))
        s[:, :, 0] = s1[di, ji][:, None]
        s[:, :, 1:] = rest[None, :, :]
        x = np.empty((len(di), len(rest), 4))
        x[:, :, D] = d_grid[di][:, None, :]
        x[:, :, C] = x_c0[di][:, None, :] + s @ rotate
        n = coords.full(x.reshape(-1, 4))
        ln_w = w(n)
        ln_w[(n < 0).any(axis=1)] = -np.inf
        points += len(n)
        # Sum over the slab points and the narrow groups' values of each u_j.
        ln_w = ln_w.reshape(len(di), len(rest))
        n = n.reshape(len(di), len(rest), 5)
        top = ln_w.max(axis=1)
        ok = np.isfinite(top)
        if not ok.any():
            continue
        di, ji, ln_w, n, top = di[ok], ji[ok], ln_w[ok], n[ok], top[ok]
        e = np.exp(ln_w - top[:, None])
        total = e.sum(axis=1)
        ln_row = top + np.log(total) + ln_cell
        mean_row = np.einsum("rk,rki->ri", e, n) / total[:, None]
        # Rows with the same u_j: log-sum-exp through a per-j reference.
        ref = np.full(len(u_grid), -np.inf)
        np.maximum.at(ref, ji, ln_row)
        ref = np.maximum(ref, ln_s)
        safe = np.where(np.isfinite(ref), ref, 0.0)
        share = np.exp(ln_row - safe[ji])
        tot = np.bincount(ji, weights=share, minlength=len(u_grid))
        mom = np.stack([np.bincount(ji, weights=share * mean_row[:, i], minlength=len(u_grid))
                        for i in range(5)], axis=1)
        old = np.where(np.isfinite(ln_s), np.exp(ln_s - safe), 0.0)
        tot_all = tot + old
        with np.errstate(divide="ignore", invalid="ignore"):
            mean = np.where(tot_all[:, None] > 0,
                            (mom + old[:, None] * mean) / tot_all[:, None], mean)
            ln_s = np.where(tot_all > 0, safe + np.log(tot_all), -np.inf)
    return ln_s, mean, points


def fast_histogram(weight: LogWeight, kappa: float, step: float, tau: float,
                   u_lo: float, u_hi: float, sigma_joint: float,
                   width: float = WIDTH, quad_step: float = STEP,
                   slice_step: float = SLICE_STEP) -> Histogram:
    """H(k) for the bins that cover [u_lo, u_hi], from the density of u under the
    weight tilted by e^{tau u} (module docstring).  When every group is narrow, the
    integer box around the tilted saddle point is binned directly."""
    w = tilted(weight, kappa, tau)
    try:
        frame = _frame(w, width)
    except ArithmeticError:
        # Small M: the pair factor can outweigh the curvature of ln n! (as in
        # partition.fast_sum), or the peak is too flat for a sum over its box of
        # integers; then the exact histogram is affordable.
        if weight.M <= EXACT_FALLBACK_M:
            return exact_histogram(weight, kappa, step, tau)
        raise
    first = int(bin_index(u_lo, step))
    last = int(bin_index(u_hi, step))
    count = last - first + 1
    coords, _, _, D, d_grid = frame
    if len(D) == 4:
        ln_h, mean_n, points = np.full(count, -np.inf), np.zeros((count, 5)), 0
        for start in range(0, len(d_grid), 200_000):     # in blocks: bounded memory
            n = coords.full(d_grid[start:start + 200_000])
            n = n[n[:, coords.dependent] >= 0]
            u = constraint_values(n, weight, kappa)
            keep = (u >= first * step) & (u < (last + 1) * step)
            if keep.any():
                block = binned(weight(n[keep]), u[keep], n[keep], step, tau, first, count)
                ln_h, mean_n = _merge(ln_h, mean_n, *block)
                points += int(keep.sum())
        return Histogram(first, ln_h, np.nan_to_num(mean_n), points)

    h = slice_step * sigma_joint
    u_grid = np.arange(u_lo - 2 * h, u_hi + 2.5 * h, h)
    ln_s, mean, points = _slice_density(w, kappa, frame, u_grid, width, quad_step)
    ok = np.isfinite(ln_s)
    if ok.sum() < 4:
        raise ArithmeticError("the slice density has too few points")
    lo_u, hi_u = u_grid[ok][0], u_grid[ok][-1]
    spline_ln = CubicSpline(u_grid[ok], ln_s[ok])
    spline_mean = CubicSpline(u_grid[ok], mean[ok], axis=0)
    k = np.arange(first, last + 1)
    # Midpoints of SUBBINS sub-bins of every bin; the tilt e^{tau u} is divided out.
    frac = (np.arange(SUBBINS) + 0.5) / SUBBINS
    u = (k[:, None] + frac[None, :]) * step
    inside = (u >= lo_u) & (u <= hi_u)
    ln_d = np.where(inside, spline_ln(np.clip(u, lo_u, hi_u)) - tau * u, -np.inf)
    top = ln_d.max(axis=1)
    safe = np.where(np.isfinite(top), top, 0.0)
    e = np.where(np.isfinite(ln_d), np.exp(ln_d - safe[:, None]), 0.0)
    total = e.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ln_h = np.where(total > 0, safe + np.log(total) + math.log(step / SUBBINS), -np.inf)
        means = spline_mean(np.clip(u, lo_u, hi_u))          # (K, SUBBINS, 5)
        mean_n = np.einsum("ks,ksi->ki", e, means) / total[:, None]
    return Histogram(first, ln_h, np.nan_to_num(mean_n), points)


@dataclass
class JointSum:
    ln_z: float
    mean_n: tuple          # (<n^1>, <n^2>)
    points: int
    tau: float = 0.0


def combine(h1: Histogram, h2: Histogram) -> JointSum:
    """Z = sum_k H_1(k) H_2(k) and each half's mean composition."""
    first = max(h1.first, h2.first)
    last = min(h1.first + len(h1.ln_h), h2.first + len(h2.ln_h))
    if last <= first:
        raise ArithmeticError("the halves share no bin of the constraint variable")
    s1 = slice(first - h1.first, last - h1.first)
    s2 = slice(first - h2.first, last - h2.first)
    ln_pair = h1.ln_h[s1] + h2.ln_h[s2]
    top = ln_pair.max()
    if not np.isfinite(top):
        raise ArithmeticError("the halves share no bin of the constraint variable")
    p = np.exp(ln_pair - top)
    total = p.sum()
    p /= total
    return JointSum(top + math.log(total), (p @ h1.mean_n[s1], p @ h2.mean_n[s2]),
                    h1.points + h2.points)


def exact_joint(w1: LogWeight, k1: float, w2: LogWeight, k2: float, step: float) -> JointSum:
    try:   # the tilt only guards against underflow (exact_histogram)
        tau = joint_tilt(w1, k1, w2, k2)
    except (ArithmeticError, ValueError):
        tau = 0.0
    result = combine(exact_histogram(w1, k1, step, tau), exact_histogram(w2, k2, step, -tau))
    result.tau = tau
    return result


def fast_joint(w1: LogWeight, k1: float, w2: LogWeight, k2: float, step: float,
               width: float = WIDTH, quad_step: float = STEP,
               slice_step: float = SLICE_STEP) -> JointSum:
    """The joint sum around its peak: tilt, then per-half histograms (module docstring)."""
    tau = joint_tilt(w1, k1, w2, k2)
    p1, p2 = tilted_peak(w1, k1, tau), tilted_peak(w2, k2, -tau)
    # Width of u_1 = u_2 under the product; a half pressed against n_i = 0 can have no
    # Gaussian width in u, and then the other half's sets it.
    widths = [p.sigma_u for p in (p1, p2) if p.sigma_u > 0 and math.isfinite(p.sigma_u)]
    if not widths:
        raise ArithmeticError("neither half has a Gaussian width in the constraint variable")
    sigma_joint = 1.0 / math.sqrt(sum(1.0 / s**2 for s in widths))
    u_mid = 0.5 * (p1.u + p2.u)
    u_lo, u_hi = u_mid - width * sigma_joint, u_mid + width * sigma_joint
    h1 = fast_histogram(w1, k1, step, tau, u_lo, u_hi, sigma_joint, width, quad_step,
                        slice_step)
    h2 = fast_histogram(w2, k2, step, -tau, u_lo, u_hi, sigma_joint, width, quad_step,
                        slice_step)
    result = combine(h1, h2)
    result.tau = tau
    return result
