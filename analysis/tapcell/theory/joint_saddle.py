"""The saddle point of the coupled cell's joint ensemble, with grains free to move
between the halves.

A half s of length l_s = L/2 in rows of l_s grains (the row-canonical cell of
model.LogWeight) holds M_s = sum_i n^s_i grains in K_s = M_s / l_s rows.  Its log weight
as a function of the five counts n^s alone (M_s not fixed) is `OpenWeight`: the pure
weight of LogWeight with M = sum_i n_i in every place it enters (ln M!, the pair
factor's 1/M, g_s's exponent G = M and its normalisation V_f(all a) = c_a M).

The top of a half (d_p, above the rows' common base) is its rows' triangular height
minus the part of its free volume that shows at the top (paper, "Edwards volume
ensemble": V_g = V_f / (1 + sqrt3/2) over the top area (1 + delta) l_s):

    H_s = (sqrt3/2) K_s - V_g^s / ((1 + delta_s) l_s)
        = sum_i n^s_i [sqrt3/2 - (A1 - A2)(delta_s) c_i / (1 + sqrt3/2)] / l_s,

linear in the counts (`top_coefficients`).

For M = 6000 the joint summand is sharply peaked: its means are the maximiser of
ln w_1(n^1) + ln w_2(n^2) under the coupling's linear constraints, to O(1) grains
(O(1/M) in rho).  `joint_saddle` finds it by Newton's method on the constrained
problem (the KKT system); a hard linear constraint and a Lagrange multiplier that
holds its mean are the same at the saddle point, and the multiplier of the tops'
equality is the load (on one half) and tension (on the other) that holds the common
surface.  `exact_exchange` is the reference for small cells: every grain number M_1 and
every composition of both halves, with the tops' multiplier solved so that the mean
tops agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import gammaln, polygamma

from .model import AREA_COEFFICIENTS, LogWeight, area_gap, check_compactivity, convention
from .pair_counts import pair_counts
from .partition import compositions, saddle_point

#: visible share of the free volume: V_g = V_f / (1 + sqrt3/2) (paper, "Edwards volume ensemble")
VISIBLE_SHARE = 1.0 / (1.0 + math.sqrt(3.0) / 2.0)
ROW_HEIGHT = math.sqrt(3.0) / 2.0
NEWTON_CAP = 200          # Newton steps of joint_saddle before it gives up
EXACT_EXCHANGE_M = 48     # exact_exchange: C(M + 4, 5) compositions per half, 2.6e6 at 48


class SaddleError(ArithmeticError):
    """The constrained maximum was not found (no feasible start, or no convergence)."""


def top_coefficients(delta: float, half_length: float, coefficients=AREA_COEFFICIENTS):
    """t_i of a half's top H = sum_i t_i n_i (d_p; module docstring)."""
    c = np.asarray(coefficients, dtype=float)
    return (ROW_HEIGHT - VISIBLE_SHARE * area_gap(delta) * c) / half_length


class OpenWeight:
    """ln w(n) of one row-canonical half with M = sum_i n_i free: value, gradient and
    Hessian in the five counts (module docstring).  At a fixed M it is LogWeight's
    ln w (a test holds the two equal)."""

    def __init__(self, delta: float, X: float, half_length: float, model="paper",
                 coefficients=None):
        self.delta, self.X = float(delta), check_compactivity(X)
        self.half_length = float(half_length)
        self.c = AREA_COEFFICIENTS if coefficients is None else np.asarray(coefficients, float)
        conv = convention(model)
        if conv.gs_exponent == "L":
            # the text's exponent N = L: the grains per row, l_s in a row-canonical half
            self.G_is_M, self.G = False, self.half_length
        else:
            self.G_is_M = conv.gs_exponent == "M"
            self.G = None if self.G_is_M else float(conv.gs_exponent)
        C = pair_counts().astype(float)
        self.Q = conv.pair_power * np.log(C)                   # p ln C (symmetric)
        self.linear = (-conv.pair_power * conv.row_sum_power * np.log(C.sum(axis=1))
                       + conv.volume_factor * (1.0 + self.delta) * area_gap(self.delta)
                       * self.c / self.X)

    def __call__(self, n):
        """(value, gradient (5,), Hessian (5, 5)) at counts n (5,), all > -1."""
        n = np.asarray(n, dtype=float)
        M = n.sum()
        u = n @ self.c
        if not (M > 0 and u > 0):
            return -math.inf, np.full(5, np.nan), np.full((5, 5), np.nan)
        one = np.ones(5)
        Qn = self.Q @ n
        q = n @ Qn
        value = gammaln(M + 1.0) - gammaln(n + 1.0).sum() + q / M + n @ self.linear
        grad = polygamma(0, M + 1.0) * one - polygamma(0, n + 1.0) + 2.0 * Qn / M \
            - q / M**2 * one + self.linear
        hess = (polygamma(1, M + 1.0) * np.outer(one, one) - np.diag(polygamma(1, n + 1.0))
                + 2.0 * self.Q / M - 2.0 * (np.outer(Qn, one) + np.outer(one, Qn)) / M**2
                + 2.0 * q / M**3 * np.outer(one, one))
        log_ratio = math.log(u / (self.c[0] * M))
        if self.G_is_M:                      # M ln(u / (c_a M))
            value += M * log_ratio
            grad = grad + log_ratio * one + M * self.c / u - one
            hess = hess + (np.outer(self.c, one) + np.outer(one, self.c)) / u \
                - np.outer(one, one) / M - M * np.outer(self.c, self.c) / u**2
        else:                                # G ln(u / (c_a M)), G fixed
            value += self.G * log_ratio
            grad = grad + self.G * (self.c / u - one / M)
            hess = hess + self.G * (np.outer(one, one) / M**2 - np.outer(self.c, self.c) / u**2)
        return value, grad, hess


@dataclass
class Saddle:
    n: tuple                    # (n^1, n^2), the maximiser
    multipliers: np.ndarray     # Lagrange multipliers of the constraints, in their order
    steps: int


def joint_saddle(weights, B, b, start) -> Saddle:
    """Maximum of ln w_1(n^1) + ln w_2(n^2) over x = (n^1, n^2) >= 0 (10,) under B x = b.

    Newton's method in the null space of the constraints from a feasible start
    (x >= 0, B x = b), with the counts at 0 as an active set (a group the maximum
    empties, as it empties e in an ordered half): a step is cut where a count reaches 0,
    which joins the set; a count leaves it when the gradient pulls it up.  Steps are
    halved until the objective rises; the search ends when the Newton decrement is
    below 1e-10 and no count at 0 is pulled up."""
    B, b = np.atleast_2d(np.asarray(B, float)), np.atleast_1d(np.asarray(b, float))
    x = np.asarray(start, dtype=float).copy()
    if not (np.all(x >= 0) and np.allclose(B @ x, b, rtol=1e-9, atol=1e-9 * max(1.0, abs(b).max()))):
        raise SaddleError("the start is not a feasible point with every count >= 0")
    at_zero = x <= 0
    x[at_zero] = 0.0

    def evaluate(x):
        parts = [w(x[5 * s:5 * s + 5]) for s, w in enumerate(weights)]
        value = sum(p[0] for p in parts)
        grad = np.concatenate([p[1] for p in parts])
        hess = np.zeros((10, 10))
        hess[:5, :5], hess[5:, 5:] = parts[0][2], parts[1][2]
        return value, grad, hess

    def null_space(active):
        rows = np.vstack([B, np.eye(10)[active]]) if active.any() else B
        _, sv, vt = np.linalg.svd(rows)
        return vt[int(np.sum(sv > 1e-12 * sv.max())):].T, rows

    value, grad, hess = evaluate(x)
    if not math.isfinite(value):
        raise SaddleError("the start has no weight (no free volume)")
    Z, rows = null_space(at_zero)
    for steps in range(1, NEWTON_CAP + 1):
        g, H = Z.T @ grad, Z.T @ hess @ Z
        eig, vec = np.linalg.eigh(H)
        # Newton on the concave part; a direction of positive curvature (far from the
        # peak) gets a gradient step of the largest curvature's size
        curvature = np.where(eig < -1e-12, -eig, np.abs(eig).max() + 1e-12)
        dy = vec @ ((vec.T @ g) / curvature)
        if float(g @ dy) < 1e-10:
            # converged on this active set: free a count at 0 that the gradient pulls up
            if not at_zero.any():
                break
            mu = np.linalg.lstsq(rows.T, grad, rcond=None)[0]
            pull = mu[len(b):]                  # d(value)/d(count) beyond the constraints'
            if pull.max() <= 1e-9:
                break
            freed = np.flatnonzero(at_zero)[int(np.argmax(pull))]
            at_zero[freed] = False
            Z, rows = null_space(at_zero)
            continue
        dx = Z @ dy
        shrink = (dx < 0) & ~at_zero
        alpha, blocking = 1.0, None
        if shrink.any():
            limits = -x[shrink] / dx[shrink]
            if limits.min() < 1.0:
                alpha, blocking = float(limits.min()), np.flatnonzero(shrink)[int(np.argmin(limits))]
        while alpha > 1e-16:
            trial = np.maximum(x + alpha * dx, 0.0)
            t_value, t_grad, t_hess = evaluate(trial)
            if t_value >= value:
                break
            alpha *= 0.5
            blocking = None
        else:
            raise SaddleError("no step raises the joint weight")
        x, value, grad, hess = trial, t_value, t_grad, t_hess
        if blocking is not None:                # a count reached 0: it joins the set
            x[blocking] = 0.0
            at_zero[blocking] = True
            Z, rows = null_space(at_zero)
    else:
        raise SaddleError(f"Newton's method did not converge in {NEWTON_CAP} steps")
    # grad = B^T mu (+ the pull of the counts at 0) at the maximum
    multipliers = np.linalg.lstsq(rows.T, grad, rcond=None)[0][:len(b)]
    return Saddle((x[:5].copy(), x[5:].copy()), multipliers, steps)


def pure_saddle(delta: float, X: float, M: int, half_length: float, model="paper"):
    """The maximiser of one half's weight at M grains (partition.saddle_point), a start."""
    return saddle_point(LogWeight(delta, X, M=M, L=half_length, model=model))[0]


@dataclass
class ExactExchange:
    mean_n: tuple           # (<n^1>, <n^2>)
    mean_tops: tuple        # (<H_1>, <H_2>)
    tension: float          # the tops' multiplier tau of e^{tau (H_1 - H_2)} (0: none)
    ln_z: float


def _half_tables(delta, X, M, half_length, model):
    """Per grain number m = 1..M-1 of a half: its compositions, ln w and tops."""
    tops = top_coefficients(delta, half_length)
    tables = {}
    for m in range(1, M):
        n = compositions(m, 5)
        weight = LogWeight(delta, X, M=m, L=half_length, model=model)
        tables[m] = (n, weight(n), n @ tops)
    return tables


def exact_exchange(deltas, Xs, M: int, L: float, model="paper",
                   equal_tops: bool = True) -> ExactExchange:
    """Every M_1 = 1..M-1 and every composition of both halves (M_2 = M - M_1), each
    half at its own X; with equal_tops the weight carries e^{tau (H_1 - H_2)}, tau such
    that <H_1> = <H_2> (without, the grain split of two halves of equal mu/X is
    uniform: the reference of that degeneracy).  For small cells (M <=
    EXACT_EXCHANGE_M)."""
    if not 2 <= M <= EXACT_EXCHANGE_M:
        raise ValueError(f"the exact exchange sum is for small cells (2 <= M <= "
                         f"{EXACT_EXCHANGE_M}), got M = {M}")
    half = L / 2.0
    t1 = _half_tables(deltas[0], Xs[0], M, half, model)
    t2 = _half_tables(deltas[1], Xs[1], M, half, model)

    def moments(tau):
        ln_parts, means1, means2, tops = [], [], [], []
        for m in range(1, M):
            n1, w1, h1 = t1[m]
            n2, w2, h2 = t2[M - m]
            a, b = w1 + tau * h1, w2 - tau * h2
            ta, tb = a.max(), b.max()
            ea, eb = np.exp(a - ta), np.exp(b - tb)
            za, zb = ea.sum(), eb.sum()
            ln_parts.append(ta + tb + math.log(za) + math.log(zb))
            means1.append(ea @ n1 / za)
            means2.append(eb @ n2 / zb)
            tops.append((ea @ h1 / za, eb @ h2 / zb))
        ln_parts = np.array(ln_parts)
        ln_z = ln_parts.max() + math.log(np.exp(ln_parts - ln_parts.max()).sum())
        share = np.exp(ln_parts - ln_z)
        return (ln_z, (share @ np.array(means1), share @ np.array(means2)),
                tuple(share @ np.array(tops)))

    tau = 0.0
    if equal_tops:
        def gap(tau):
            tops = moments(tau)[2]
            return tops[0] - tops[1]
        tau = doubling_root(gap, 1e6, "no tension brings the two mean tops together")
    ln_z, mean_n, tops = moments(tau)
    return ExactExchange(mean_n, tops, float(tau), float(ln_z))


def doubling_root(gap, cap: float, message: str) -> float:
    """The root of gap(tau), bracketed from [-1, 1] by doubling until gap changes sign;
    SaddleError(message) when |tau| would pass cap."""
    lo, hi = -1.0, 1.0
    while gap(lo) * gap(hi) > 0:
        lo, hi = 2 * lo, 2 * hi
        if hi > cap:
            raise SaddleError(message)
    return brentq(gap, lo, hi, xtol=1e-12, rtol=1e-12)


def feasible_start(B, b, guess) -> np.ndarray:
    """A point with every count >= 0 and B x = b, near guess (>= 0): the correction in
    the metric of guess (small counts move little), else a linear programme's point."""
    B, b = np.atleast_2d(np.asarray(B, float)), np.atleast_1d(np.asarray(b, float))
    guess = np.asarray(guess, dtype=float)
    D = np.diag(guess)
    try:
        x = guess + D @ B.T @ np.linalg.solve(B @ D @ B.T, b - B @ guess)
        if np.all(x >= 0):
            return x
    except np.linalg.LinAlgError:
        pass
    from scipy.optimize import linprog
    floor = 1e-3 * max(1.0, float(np.abs(b).max())) / len(guess)
    # closest to the guess in sum |x - guess|: x = guess + p - q, p, q >= 0
    size = len(guess)
    cost = np.ones(2 * size)
    A_eq = np.hstack([B, -B])
    bounds = [(0, None)] * size + [(0, None)] * size
    A_ub = np.hstack([-np.eye(size), np.eye(size)])       # guess + p - q >= floor
    res = linprog(cost, A_ub=A_ub, b_ub=guess - floor, A_eq=A_eq, b_eq=b - B @ guess,
                  bounds=bounds, method="highs")
    if not res.success:
        raise SaddleError("the coupling's constraints leave no composition with every "
                          "count > 0")
    return guess + res.x[:size] - res.x[size:]
