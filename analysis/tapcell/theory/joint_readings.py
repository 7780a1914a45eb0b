"""Readings of the paper's joint calculation of the coupled cell (docs/coupled_reading.md).

Paper, "Coupling of two jammed subsystems": "We prescribe the same height on both sides
for each microstate and do the same calculation as in Eq. (zustands), but now we use the
product of two partition functions Z_0.2(N/2) x Z_0.3(N/2), with the above mentioned
constraint."  The sentence leaves open what "the height" of a half is, how equal
"the same" is, and whether the halves keep their grains and their length.  Each reading
here is one answer, a sum over microstates (n^1, n^2) and, where the reading lets them
move, the grains or the row split between the halves:

    Z = sum_{split} sum_{n^1, n^2} w_1(n^1) w_2(n^2) [h_1(n^1) ~ h_2(n^2)],

with w_s the pure weight of half s (model.LogWeight of its grains, length and grains per
row), h_s its height, linear in its counts (h_s = n^s . a_s + b_s, d_p), and "~" equal
within the reading's tolerance: the same bin of one composition step (the largest change
of h when one grain of either half moves to a neighbouring group) or within t of each
other.  `mean-height` has no per-microstate constraint: each half is tilted by
e^{+-tau h_s}, with tau such that the mean heights agree.

Two methods, with the same bins: "exact" enumerates every composition of each half
(small cells), "saddle" is the constrained maximum of ln w_1 + ln w_2
(joint_saddle.joint_saddle), the means to O(1) grains, for M = 6000; `mean-height`'s
fast method tilts each half and sums it with partition.fast_sum.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar
from scipy.special import logsumexp

from ..results import Results
from .joint_partition import binned, bin_index
from .joint_saddle import (ROW_HEIGHT, VISIBLE_SHARE, SaddleError, doubling_root,
                           feasible_start, joint_saddle)
from .model import (AREA_COEFFICIENTS, VORONOI_SHARE, LogWeight, area_equilateral, area_gap,
                    check_delta)
from .partition import compositions, fast_sum, saddle_point

#: the cell as the paper sums it: 6000 grains, rows of 69 (paper, "Edwards volume ensemble")
PAPER_M, PAPER_L = 6000, 69.0
METHODS = ("exact", "saddle")
GRID_ROWS = 10                # the saddle's coarse scan of a split: grains per row either way
EXACT_HALF_MAX = 60           # grains per half of the exact sums (C(64, 4) = 635 376 compositions)


@dataclass(frozen=True)
class Reading:
    """One reading of "the same height on both sides for each microstate".

    height: "visible" (the height a half loses to the free volume that shows at the top,
    V_f / (1 + sqrt3/2) over its top area), "area" (the sum of its grains' configuration
    areas, minimal area plus the Voronoi share of the free space, over its length; the
    minimal areas the paper's, c_i A2 + (6 - c_i) A1) or "area-computed" (the minimal
    areas of tapcell.theory.minimal_areas); None: no constraint.
    tolerance: "step" (the same bin of one composition step), "row" (within one row
    height, sqrt3/2 d_p) or a number (d_p), None for no per-microstate constraint.
    split: "fixed" (M/2 grains and L/2 a half), "interface" (the interface free,
    l_1 + l_2 = L, each half N = l_s grains per row), "rows" (the interface at L/2, the
    rows' grains split N_1 + N_2 = L, a half with fewer than L/2 grains per row has the
    horizontal free space of Eq. (eq1)).
    average: True for the multiplier (mean heights equal) instead of a constraint."""

    name: str
    meaning: str
    quote: str
    height: str | None = "visible"
    tolerance: object = "step"
    split: str = "fixed"
    average: bool = False


QUOTE_SAME = ("We prescribe the same height on both sides for each microstate ... the "
              "product of two partition functions Z_0.2(N/2) x Z_0.3(N/2), with the above "
              "mentioned constraint")
READINGS = {r.name: r for r in (
    Reading("independent", "no constraint: the product of the two halves' sums",
            "(the baseline the paper argues against: 'one may try ... to apply "
            "independent subsystems')", height=None, tolerance=None),
    Reading("equal-height", "the same visible height, M/2 grains and L/2 a half, "
            "per microstate within one composition step", QUOTE_SAME),
    Reading("area-height", "the same height from the grains' whole configuration areas "
            "(the paper's minimal areas plus the Voronoi share of the free space)",
            "'<A_i> ... the average Voronoi area of configuration group i including the "
            "extra space around the central particle'", height="area"),
    Reading("area-height-computed", "as area-height, with the minimal areas computed "
            "per configuration (tapcell areas)", "Fig. 2's minimal areas",
            height="area-computed"),
    Reading("height-within-row", "the same visible height within one row, sqrt3/2 d_p",
            "'apart from local variations we should observe hydrostatic pressure'",
            tolerance="row"),
    Reading("area-height-within-row", "the same area height within one row",
            "'apart from local variations'", height="area", tolerance="row"),
    Reading("height-within-roughness", "the same visible height within the DEM top's "
            "roughness (tolerance given)", "'the top of the system is always horizontal "
            "with some small irregularities'", tolerance="roughness"),
    Reading("free-interface", "the same visible height; the interface free "
            "(l_1 + l_2 = L), each half N = l_s grains per row, M_s = K l_s",
            "'we assume and verified that the N = L condition still holds'",
            split="interface"),
    Reading("row-split", "the same visible height; the interface at L/2, the rows' "
            "grains split N_1 + N_2 = L, the horizontal gap in each half's free volume",
            "'Horizontally, however, one of the subsystems may gain volume on the "
            "expense of the other side'", split="rows"),
    Reading("mean-height", "the heights equal on average (a multiplier), not per "
            "microstate", "(the case the paper argues against: 'This stress equilibrium "
            "must hold for all admissible microstates')", tolerance=None, average=True),
)}


def minimal_area_coefficients(delta: float, computed: bool) -> np.ndarray:
    """c_i of a half's minimal areas A_i = 6 A1 - c_i (A1 - A2): the paper's, or from
    the computed minimal areas (cached by tapcell.theory.minimal_areas)."""
    if not computed:
        return AREA_COEFFICIENTS.copy()
    from .minimal_areas import group_area_coefficients
    return group_area_coefficients(delta)


def height_row(height: str, delta: float, length: float, grains_per_row: float,
               rows: float, coefficients=AREA_COEFFICIENTS):
    """(a, b) of a half's height h = n . a + b (d_p above the floor of its rows' base).

    visible: h = (sqrt3/2) K - V_g / ((1 + delta) l), V_g = V_f / (1 + sqrt3/2) and
    V_f / (1 + delta) = (sqrt3/2) K (l - N) + (A1 - A2) sum_i n_i c_i (Eq. Vf with the
    rows' horizontal gap l - N, zero in a row-canonical half).
    area, area-computed: h = sum_i n_i <A_i> / l with <A_i> the minimal area plus the
    Voronoi share of the free space (model.mean_areas), again with the gap's share."""
    gap = area_gap(delta)
    c = np.asarray(coefficients, float)
    horizontal = ROW_HEIGHT * rows * (length - grains_per_row)     # area of the rows' gap
    if height == "visible":
        a = -VISIBLE_SHARE * gap * c / length
        return a, ROW_HEIGHT * rows - VISIBLE_SHARE * horizontal / length
    if height in ("area", "area-computed"):
        minimal = minimal_area_coefficients(delta, height == "area-computed")
        a = (6.0 * area_equilateral() - gap * minimal + VORONOI_SHARE * gap * c) / length
        return a, VORONOI_SHARE * horizontal / length
    raise ValueError(f"unknown height '{height}' (visible, area or area-computed)")


def composition_step(a_rows) -> float:
    """Largest change of h when one grain of either half moves to a neighbouring group."""
    return float(max(np.abs(np.diff(np.asarray(a))).max() for a in a_rows))


def tolerance_value(reading: Reading, roughness: float | None) -> float | None:
    """The reading's tolerance in d_p: 0 for one composition step (the bins), one row
    height, or the roughness given; None for no constraint."""
    if reading.tolerance is None:
        return None
    if reading.tolerance == "step":
        return 0.0
    if reading.tolerance == "row":
        return ROW_HEIGHT
    if reading.tolerance == "roughness":
        if roughness is None or not roughness >= 0:
            raise ValueError(f"reading '{reading.name}' needs the top's roughness (d_p, >= 0)")
        return float(roughness)
    return float(reading.tolerance)


@dataclass
class Half:
    """One half of a split: its weight and its height row."""

    weight: LogWeight
    a: np.ndarray
    b: float


def halves(reading: Reading, deltas, X: float, M: int, L: float, M1: int, model) -> tuple:
    """The two Halfs of a split with M1 grains in half 1.  K = M / L rows throughout
    (N = L for the whole row); fixed and rows keep l_s = L/2, interface moves it to
    l_s = M_s / K."""
    K = M / L
    grains = (M1, M - M1)
    out = []
    for delta, m in zip(deltas, grains):
        if reading.split == "interface":
            length, per_row = m / K, None
        elif reading.split == "rows":
            length, per_row = L / 2.0, m / K
        else:
            length, per_row = L / 2.0, None
        w = LogWeight(delta, X, M=m, L=length, model=model, row_length=per_row)
        a, b = height_row(reading.height or "visible", delta, length,
                          length if per_row is None else per_row, K)
        out.append(Half(w, a, b))
    return tuple(out)


def _enumerated(half: Half):
    """ln w, h and the counts of every composition of a half."""
    n = compositions(half.weight.M, 5)
    return half.weight(n), n @ half.a + half.b, n


def _exact_pair(h1: Half, h2: Half, step: float, band: int):
    """ln Z and the mean counts of a pair of halves whose heights lie within `band` bins
    of one another (band 0: the same bin); None for no constraint (band < 0)."""
    e1, e2 = _enumerated(h1), _enumerated(h2)
    if not (np.isfinite(e1[0]).any() and np.isfinite(e2[0]).any()):
        raise ArithmeticError("a half has no composition with free volume")
    if band < 0:
        parts = []
        for ln_w, _, n in (e1, e2):
            z = logsumexp(ln_w)
            parts.append((z, np.exp(ln_w - z) @ n))
        return parts[0][0] + parts[1][0], (parts[0][1], parts[1][1])
    k1, k2 = bin_index(e1[1], step), bin_index(e2[1], step)
    first = int(min(k1.min(), k2.min())) - band
    count = int(max(k1.max(), k2.max())) + band - first + 1
    hist = [binned(ln_w, u, n.astype(float), step, 0.0, first, count)
            for ln_w, u, n in (e1, e2)]
    (ln1, mean1), (ln2, mean2) = hist
    # bins of half 2 within the band around each bin of half 1: a running log-sum
    window = np.full(count, -np.inf)
    window_n = np.zeros((count, 5))
    finite2 = np.isfinite(ln2)
    for shift in range(-band, band + 1):
        lo, hi = max(0, -shift), min(count, count - shift)
        src = slice(lo + shift, hi + shift)
        add = np.where(finite2[src], ln2[src], -np.inf)
        merged = np.logaddexp(window[lo:hi], add)
        with np.errstate(invalid="ignore"):
            share_old = np.where(np.isfinite(window[lo:hi]), np.exp(window[lo:hi] - merged), 0.0)
            share_new = np.where(np.isfinite(add), np.exp(add - merged), 0.0)
        window_n[lo:hi] = (share_old[:, None] * window_n[lo:hi]
                           + share_new[:, None] * np.nan_to_num(mean2[src]))
        window[lo:hi] = merged
    ln_pair = ln1 + window
    ok = np.isfinite(ln_pair)
    if not ok.any():
        raise ArithmeticError("the halves have no pair of compositions of the same height")
    ln_z = logsumexp(ln_pair[ok])
    p = np.exp(ln_pair[ok] - ln_z)
    return ln_z, (p @ mean1[ok], p @ window_n[ok])


class _Fixed:
    """LogWeight.continuous as a weight of joint_saddle (its grains fixed by a row)."""

    def __init__(self, weight):
        self.weight = weight

    def __call__(self, n):
        return self.weight.continuous(n)


def _saddle_pair(h1: Half, h2: Half, difference):
    """The maximum of ln w_1 + ln w_2 with h_1 - h_2 = difference (None: unconstrained)
    and its value."""
    zero, one = np.zeros(5), np.ones(5)
    rows = [np.r_[one, zero], np.r_[zero, one]]
    values = [h1.weight.M, h2.weight.M]
    if difference is not None:
        rows.append(np.r_[h1.a, -h2.a])
        values.append(difference - h1.b + h2.b)
    B, b = np.array(rows), np.array(values, float)
    guess = np.concatenate([saddle_point(h.weight)[0] for h in (h1, h2)])
    start = feasible_start(B, b, guess)
    found = joint_saddle([_Fixed(h1.weight), _Fixed(h2.weight)], B, b, start)
    value = sum(h.weight.continuous(n)[0] for h, n in zip((h1, h2), found.n))
    return value, found.n


def _saddle_fixed(h1: Half, h2: Half, tolerance):
    """The constrained maximum of a fixed split: unconstrained, or with the heights
    equal, or, for a tolerance t, unconstrained if that lies within t, else on the edge
    h_1 - h_2 = +-t nearer to it."""
    if tolerance is None:
        return _saddle_pair(h1, h2, None)
    if tolerance > 0:
        value, n = _saddle_pair(h1, h2, None)
        gap = float(n[0] @ h1.a + h1.b - n[1] @ h2.a - h2.b)
        if abs(gap) <= tolerance:
            return value, n
        return _saddle_pair(h1, h2, math.copysign(tolerance, gap))
    return _saddle_pair(h1, h2, 0.0)


def _mean_height(h1: Half, h2: Half, method: str):
    """Each half tilted by e^{+-tau h_s}, tau such that <h_1> = <h_2>: the tilted
    means."""
    def tilted_means(tau):
        out = []
        for h, sign in ((h1, 1.0), (h2, -1.0)):
            w = copy.copy(h.weight)
            w.linear = h.weight.linear + sign * tau * h.a
            if method == "exact":
                ln_w, _, n = _enumerated(Half(w, h.a, h.b))
                z = logsumexp(ln_w)
                out.append((np.exp(ln_w - z) @ n, z))
            else:
                s = fast_sum(w)
                out.append((s.mean_n, s.ln_z))
        return out

    def gap(tau):
        (n1, _), (n2, _) = tilted_means(tau)
        return float(n1 @ h1.a + h1.b - n2 @ h2.a - h2.b)

    tau = doubling_root(gap, 1e7, "no multiplier makes the mean heights equal")
    (n1, z1), (n2, z2) = tilted_means(tau)
    return z1 + z2, (n1, n2), tau


def reading_pair(name: str, deltas, X: float, M: int = PAPER_M, L: float = PAPER_L,
                 model="paper", method: str = "saddle", roughness=None) -> Results:
    """One reading's coupled cell at one X: rho_i of each half, the grains and length of
    each, the heights, and the seconds it took.

    Parameters
    ----------
    name : a key of READINGS.
    deltas : (delta1, delta2), the halves' widths.
    X : the compactivity of the joint system (the mean of the pure cells' in the paper).
    M, L : grains and length (d_p) of the whole cell.
    method : "exact" (every composition; M/2 <= EXACT_HALF_MAX) or "saddle".
    roughness : the top's roughness (d_p), for height-within-roughness."""
    if name not in READINGS:
        raise ValueError(f"unknown reading '{name}' (choose {', '.join(READINGS)})")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got '{method}'")
    reading = READINGS[name]
    deltas = tuple(check_delta(d) for d in deltas)
    M = int(M)
    if method == "exact" and M - M // 2 > EXACT_HALF_MAX:
        raise ValueError(f"the exact sums are for at most {EXACT_HALF_MAX} grains a half, "
                         f"got M = {M}")
    tol = tolerance_value(reading, roughness)
    start = time.perf_counter()
    extra = {}
    if reading.split == "fixed":
        h1, h2 = halves(reading, deltas, X, M, L, M // 2, model)
        if reading.average:
            ln_z, n, tau = _mean_height(h1, h2, "exact" if method == "exact" else "fast")
            extra["tension"] = float(tau)
        else:
            ln_z, n = _fixed(h1, h2, tol, method)
        chosen = (h1, h2)
    else:
        ln_z, n, chosen = _split(reading, deltas, X, M, L, model, tol, method)
    seconds = time.perf_counter() - start
    out = {}
    for key, h, counts in zip(("1", "2"), chosen, n):
        counts = np.asarray(counts, float)
        out[key] = Results(delta=h.weight.delta, rho=counts / counts.sum(),
                           grains=float(counts.sum()), length=float(h.weight.L),
                           grains_per_row=float(h.weight.N),
                           height=float(counts @ h.a + h.b))
    return Results(reading=name, X=float(X), M=M, L=float(L), method=method,
                   model=str(model), tolerance=tol, halves=out,
                   ln_z=None if ln_z is None else float(ln_z), seconds=seconds, **extra)


def _fixed(h1, h2, tol, method):
    if method == "exact":
        step = composition_step((h1.a, h2.a))
        band = -1 if tol is None else int(math.floor(tol / step + 1e-9))
        return _exact_pair(h1, h2, step, band)
    value, n = _saddle_fixed(h1, h2, tol)
    return None, n


def _split(reading, deltas, X, M, L, model, tol, method):
    """Sum (exact) or maximum (saddle) over the grains of half 1."""
    # one set of bins for every split: the composition step of the halves at L/2
    step = composition_step([h.a for h in halves(reading, deltas, X, M, L, M // 2, model)])

    def at(M1):
        h1, h2 = halves(reading, deltas, X, M, L, M1, model)
        if method == "exact":
            band = -1 if tol is None else int(math.floor(tol / step + 1e-9))
            try:
                ln_z, n = _exact_pair(h1, h2, step, band)
            except ArithmeticError:
                return -math.inf, None, (h1, h2)
            return ln_z, n, (h1, h2)
        try:
            value, n = _saddle_fixed(h1, h2, tol)
        except (SaddleError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            return -math.inf, None, (h1, h2)
        return value, n, (h1, h2)

    if method == "exact":
        results = [at(M1) for M1 in range(1, M)]
        ln = np.array([r[0] for r in results])
        ok = np.isfinite(ln)
        ln_z = logsumexp(ln[ok])
        p = np.exp(ln[ok] - ln_z)
        kept = [r for r, good in zip(results, ok) if good]
        # the mean counts over splits: a half's counts, weighted by its split's share
        n1 = sum(pi * np.asarray(r[1][0]) for pi, r in zip(p, kept))
        n2 = sum(pi * np.asarray(r[1][1]) for pi, r in zip(p, kept))
        mean_M1 = int(round(float(n1.sum())))
        return ln_z, (n1, n2), halves(reading, deltas, X, M, L, mean_M1, model)
    # saddle: the split of the largest constrained maximum (integer grains).  Most
    # splits of a row split have no pair of the same height, so a coarse scan (a
    # quarter grain per row, up to GRID_ROWS grains per row either way) comes first,
    # then a search between the best point's neighbours.
    K = M / L
    grid = sorted({int(round(M / 2 + K * j / 4)) for j in range(-4 * GRID_ROWS, 4 * GRID_ROWS + 1)}
                  & set(range(1, M)))
    if reading.split == "interface":          # the interface may go anywhere
        grid = sorted(set(np.linspace(1, M - 1, 4 * GRID_ROWS + 1).round().astype(int)))
    if M <= EXACT_HALF_MAX * 4:                # a small cell: every split
        grid = list(range(1, M))
    coarse = [(at(m)[0], m) for m in grid]
    best_value, best_m = max(coarse)
    if not math.isfinite(best_value):
        raise ArithmeticError(f"reading '{reading.name}': no split of the grains has a "
                              "pair of the same height")
    k = grid.index(best_m)
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    found = minimize_scalar(lambda m: -at(int(round(m)))[0], bounds=(lo, hi),
                            method="bounded", options={"xatol": 0.5})
    candidates = {int(round(found.x)) + d for d in (-1, 0, 1)} | {lo, hi, best_m}
    scored = [(at(m), m) for m in sorted(c for c in candidates if 1 <= c <= M - 1)]
    (value, n, chosen), M1 = max(scored, key=lambda s: s[0][0])
    if n is None:
        raise ArithmeticError(f"reading '{reading.name}': no split of the grains has a "
                              "pair of the same height")
    return None, n, chosen


def ratio_pair(deltas, X: float, r: float, model="paper", M=PAPER_M, L=PAPER_L) -> tuple:
    """rho_a of each half at the saddle point of the constraint
    sum_i n^1_i c_i = r sum_i n^2_i c_i, M/2 grains a half (equal-c for r = 1)."""
    h = halves(READINGS["equal-height"], deltas, X, M, L, M // 2, model)
    h1 = Half(h[0].weight, AREA_COEFFICIENTS.copy(), 0.0)
    h2 = Half(h[1].weight, r * AREA_COEFFICIENTS, 0.0)
    _, n = _saddle_pair(h1, h2, 0.0)
    return float(n[0][0] / n[0].sum()), float(n[1][0] / n[1].sum())


def effective_ratio(deltas, X: float, target, model="paper", M=PAPER_M, L=PAPER_L) -> float:
    """The r of ratio_pair whose narrow half has the target rho_a: how far from equal-c
    a constraint must be to give a published pair."""
    return float(brentq(lambda r: ratio_pair(deltas, X, r, model, M, L)[0] - target,
                        0.9, 1.3, xtol=1e-6))
