"""partition's integer grid of the narrow groups, shared by the pure and joint sums."""

import numpy as np
import pytest

from tapcell.theory.partition import integer_grid
from tests.built_weights import Flat, Gaussian


def test_integer_grid_refuses_a_box_larger_than_its_limit():
    x_star, sigma = np.array([50.0, 50.0, 50.0]), np.array([10.0, 10.0, 10.0])
    # width 4.8: 50 +- 50 in each group, 101^3 points before the sum <= M cut
    grid = integer_grid(x_star, sigma, [0, 1, 2], 10_000, 4.8, max_points=101 ** 3)
    assert grid.shape == (101 ** 3, 3)
    with pytest.raises(ArithmeticError, match="more than 1000000 integer points"):
        integer_grid(x_star, sigma, [0, 1, 2], 10_000, 4.8, max_points=1_000_000)


def test_the_fast_sum_integrates_where_it_should_and_agrees_with_the_exact_sum():
    # M = 70 grains, rows of 20, X = 1.0: one free group is wide enough (sigma >= 4, far
    # from n = 0) to be integrated, the others summed over integers.  ln Z carries the
    # quadrature's cell volume (step^|C| det L): without it ln Z is off by about 1, the
    # means are not (a common factor), so both are compared.
    from tapcell.theory import partition
    from tapcell.theory.model import LogWeight
    weight = LogWeight(0.3, 1.0, M=70, L=20)
    fast, integrated = _fast_with_quadrature(weight)
    assert integrated and integrated[0], "the quadrature did not run: no test of it"
    exact = partition.exact_sum(weight)
    assert fast.ln_z == pytest.approx(exact.ln_z, abs=2e-3)       # measured: 2.3e-4
    np.testing.assert_allclose(fast.mean_n / 70, exact.mean_n / 70, atol=2e-4)  # 4.5e-5


# Fast against exact where the quadrature runs, at the sizes where exact is affordable
# (C(M+4, 4) compositions: 2.3e7 at M = 150, 7.1e7 at M = 200), against an independent
# sum over integers at M = 600 and 1000, and the window's truncation at M = 6000.

def _fast_with_quadrature(weight, **options):
    """fast_sum, and the free groups its quadrature integrated (none: not tested)."""
    from tapcell.theory import partition
    integrated, real = [], partition._hybrid_sum

    def spy(weight, coords, x_star, A, sigma, discrete, width, step):
        integrated.append([k for k in range(4) if k not in discrete])
        return real(weight, coords, x_star, A, sigma, discrete, width, step)
    partition._hybrid_sum = spy
    try:
        return partition.fast_sum(weight, **options), integrated
    finally:
        partition._hybrid_sum = real


def test_fast_against_exact_at_M150_X1_where_it_integrates_two_groups():
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import exact_sum
    weight = LogWeight(0.3, 1.0, M=150, L=69)
    fast, integrated = _fast_with_quadrature(weight)
    assert integrated and len(integrated[0]) >= 1
    exact = exact_sum(weight)
    assert fast.ln_z == pytest.approx(exact.ln_z, abs=2e-4)       # measured 5.6e-5
    np.testing.assert_allclose(fast.mean_n / 150, exact.mean_n / 150, atol=3e-5)  # 7.2e-6


def test_fast_against_exact_at_M200_X03_converges_as_its_window_widens():
    """At M = 200, X = 0.3 the summand has heavy tails along correlated directions: the
    default window (5.5 standard deviations) leaves out 0.5 % of Z, 3.8e-4 in rho; a
    wider window closes the gap, so it is the window, not the quadrature."""
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import exact_sum
    weight = LogWeight(0.3, 0.3, M=200, L=69)
    exact = exact_sum(weight)
    errors = []
    for width in (5.5, 9.0, 11.0):
        fast, integrated = _fast_with_quadrature(weight, width=width)
        # the default window integrates; the wider ones reach n = 0 and sum integers
        assert width > 5.5 or (integrated and integrated[0])
        errors.append((abs(fast.ln_z - exact.ln_z),
                       float(np.abs(fast.mean_n - exact.mean_n).max() / 200)))
    # measured: (4.8e-3, 3.8e-4), (1.7e-4, 1.9e-5), (1.6e-5, 2.1e-6)
    assert errors[0][0] < 1e-2 and errors[0][1] < 1e-3
    assert errors[2][0] < 1e-4 and errors[2][1] < 1e-5
    assert errors[0] > errors[1] > errors[2]


def _integer_sum(weight, width):
    """ln Z and <n> summed over every composition (integers) within width standard
    deviations of the peak in each free group: written apart from partition's sums."""
    import math
    from tapcell.theory.partition import CompositionCoordinates, saddle_point
    M = weight.M
    n_star, hess5 = saddle_point(weight)
    coords = CompositionCoordinates(M, int(np.argmax(n_star)))
    sigma = np.sqrt(np.diag(np.linalg.inv(-(coords.P.T @ hess5 @ coords.P))))
    x = n_star[coords.free]
    ranges = [np.arange(max(0, math.floor(x[k] - width * sigma[k])),
                        min(M, math.ceil(x[k] + width * sigma[k])) + 1) for k in range(4)]
    inner = np.stack(np.meshgrid(*ranges[1:], indexing="ij"), -1).reshape(-1, 3)
    ln_parts, means = [], []
    for first in ranges[0]:
        n = coords.full(np.hstack([np.full((len(inner), 1), first), inner]).astype(float))
        n = n[n[:, coords.dependent] >= 0]
        log_w = weight(n)
        w = np.exp(log_w - log_w.max())
        ln_parts.append(log_w.max() + math.log(w.sum()))
        means.append(w @ n / w.sum())
    ln_parts = np.array(ln_parts)
    ln_z = ln_parts.max() + math.log(np.exp(ln_parts - ln_parts.max()).sum())
    return ln_z, np.exp(ln_parts - ln_z) @ np.array(means)


@pytest.mark.parametrize("M", [600, 1000])
def test_fast_against_the_integer_sum_at_M600_and_M1000(M):
    from tapcell.theory.model import LogWeight
    weight = LogWeight(0.3, 0.3, M=M, L=69)
    fast, integrated = _fast_with_quadrature(weight)
    assert integrated and integrated[0]
    ln_z, mean = _integer_sum(weight, width=9.0)
    assert fast.ln_z == pytest.approx(ln_z, abs=5e-5)            # measured 8e-6, 3e-6
    np.testing.assert_allclose(fast.mean_n / M, mean / M, atol=5e-6)   # 5e-7, 2e-7


@pytest.mark.parametrize("X", [0.05, 0.2355, 1.0])
def test_the_window_is_converged_at_the_papers_M(X):
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import fast_sum
    weight = LogWeight(0.3, X, M=6000, L=69)
    default, wide = fast_sum(weight), fast_sum(weight, width=9.0)
    assert abs(default.ln_z - wide.ln_z) < 1e-5                   # measured <= 7e-7
    np.testing.assert_allclose(default.mean_n / 6000, wide.mean_n / 6000, atol=1e-7)  # 6e-9


def test_grand_canonical_mean_N_is_the_explicit_sum_over_N():
    """<N> = sum_N N Z(N) / sum_N Z(N), each Z(N) the exact sum of the cell with K = M/N
    rows of N grains (M = 60, L = 20 d_p)."""
    from tapcell.theory.edwards import grand_canonical
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import exact_sum
    rows = [16, 17, 18, 19]
    for X in (0.3, 5.0):
        grand = grand_canonical(0.3, X, M=60, L=20, rows=rows)
        ln_z = np.array([exact_sum(LogWeight(0.3, X, M=60, L=20, row_length=N)).ln_z
                         for N in rows])
        np.testing.assert_allclose(grand.ln_z, ln_z, atol=1e-2)      # measured 3.9e-3
        p = np.exp(ln_z - ln_z.max())
        assert grand.mean_N == pytest.approx(float(p @ rows / p.sum()), abs=1e-9)
        assert grand.most_probable_N == rows[int(np.argmax(ln_z))]


@pytest.mark.parametrize("parts", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("total", [0, 1, 4, 7])
def test_compositions_are_every_way_to_share_the_grains_once_in_lexicographic_order(total,
                                                                                     parts):
    import itertools
    import math

    from tapcell.theory.partition import compositions, compositions_of
    brute = [c for c in itertools.product(range(total + 1), repeat=parts) if sum(c) == total]
    assert len(brute) == math.comb(total + parts - 1, parts - 1)        # stars and bars
    for made in (compositions(total, parts), compositions_of(total, parts)):
        assert made.shape == (len(brute), parts) and made.dtype == np.int64
        assert [tuple(row) for row in made] == brute            # product's order is lexicographic


def test_integer_grid_keeps_every_point_of_its_box_with_at_most_M_grains():
    # x* = (1, 1), sigma 0.1, width 1: each group from 0 to 2 (M caps 1 + 0.1 + 2)
    grid = integer_grid(np.array([1.0, 1.0]), np.array([0.1, 0.1]), [0, 1], 2, 1.0)
    expected = {(a, b) for a in range(3) for b in range(3) if a + b <= 2}
    assert {tuple(int(v) for v in row) for row in grid} == expected     # (0, 2) ... kept
    assert len(grid) == len(expected) == 6
    assert integer_grid(np.array([1.0]), np.array([0.1]), [], 2, 1.0).shape == (1, 0)


def test_narrow_groups_are_the_narrow_ones_and_those_that_reach_zero():
    from tapcell.theory.partition import narrow_groups
    x_star = np.array([100.0, 100.0, 20.0, 100.0])
    sigma = np.array([2.0, 10.0, 5.0, 4.0])
    # 0: narrower than 4, far from 0; 2: reaches n = 0 within 5.5 sigma; 3: exactly 4 is wide
    assert narrow_groups(x_star, sigma, 5.5) == [0, 2]
    assert narrow_groups(x_star, sigma, 5.5, threshold=4.5) == [0, 2, 3]
    # wide, and its window reaches half a grain below n = 0 (21.5 - 5.5 * 4): summed
    assert narrow_groups(np.array([21.5, 100.0]), np.array([4.0, 10.0]), 5.5) == [0]


def test_integer_grid_within_its_limit_is_built():
    grid = integer_grid(np.array([1.0, 1.0]), np.array([0.1, 0.1]), [0, 1], 2, 1.0,
                        max_points=10)                         # 9 points in the box, 10 allowed
    assert len(grid) == 6


def test_the_refinement_change_is_the_largest_change_of_rho_at_half_the_step():
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import STEP, fast_sum
    weight = LogWeight(0.3, 0.2, M=6000)
    checked = fast_sum(weight, check=True)
    coarse, finer = fast_sum(weight), fast_sum(weight, step=STEP / 2)
    expected = np.abs(finer.mean_n - coarse.mean_n).max() / 6000
    assert 0 < checked.refinement_change == pytest.approx(expected, rel=1e-9)
    np.testing.assert_array_equal(checked.mean_n, coarse.mean_n)   # the result is the coarse sum


class _Lorentzians:
    """A built ln w = sum_i 1 / (1 + t_i^2), t_i = (n_i - c_i) / s: one peak at c, and
    convex in t_i beyond |t_i| > 1/sqrt(3), where Newton's step leads downhill."""

    def __init__(self, centre, s):
        self.centre, self.s = np.asarray(centre, float), s
        self.M = int(round(self.centre.sum()))

    def __call__(self, n):
        t = (np.atleast_2d(n) - self.centre) / self.s
        return (1.0 / (1.0 + t ** 2)).sum(axis=1)

    def continuous(self, n):
        t = (np.asarray(n, float) - self.centre) / self.s
        grad = -2.0 * t / (1.0 + t ** 2) ** 2 / self.s
        hess = np.diag((6.0 * t ** 2 - 2.0) / (1.0 + t ** 2) ** 3 / self.s ** 2)
        return float((1.0 / (1.0 + t ** 2)).sum()), grad, hess


def test_the_saddle_point_climbs_where_newtons_step_would_lead_downhill():
    from tapcell.theory.partition import compositions_of, saddle_point
    weight = _Lorentzians([9.3, 7.3, 6.7, 8.9, 7.8], s=0.2)      # M = 40
    # The start, the best point of the grid of step M/20 = 2, is (10, 8, 6, 8, 8): every
    # |t_i| >= 1 there, so the Hessian is positive definite and Newton's step descends.
    grid = compositions_of(20, 5) * 2.0
    start = grid[np.argmax(weight(grid))]
    np.testing.assert_array_equal(start, [10, 8, 6, 8, 8])
    value, grad, hess = weight.continuous(start)
    assert np.linalg.eigvalsh(hess).min() > 0
    n_star, _ = saddle_point(weight)
    np.testing.assert_allclose(n_star, weight.centre, atol=1e-6)


def test_the_exact_sum_counts_every_composition_once():
    # compositions of M grains into 5 groups: (M + 4 choose 4), 1001 at M = 10
    import math
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import exact_sum
    for M in (1, 10):
        assert exact_sum(LogWeight(0.3, 0.5, M=M, L=5)).points == math.comb(M + 4, 4)


def test_the_fast_sum_refines_its_step_only_when_asked():
    import math
    from tapcell.theory.model import LogWeight
    from tapcell.theory.partition import fast_sum
    weight = LogWeight(0.3, 0.5, M=600, L=69)
    plain, checked = fast_sum(weight), fast_sum(weight, check=True)
    assert math.isnan(plain.refinement_change) and checked.refinement_change >= 0
    assert checked.ln_z == plain.ln_z            # the result is the coarse sum's either way


def test_the_fast_sum_integrates_all_four_free_groups_of_a_built_gaussian():
    from tapcell.theory.partition import (CompositionCoordinates, fast_sum,
                                          narrow_groups, saddle_point)
    weight = Gaussian([260, 220, 200, 180, 140], s=10.0)         # M = 1000
    n_star, hess5 = saddle_point(weight)
    np.testing.assert_allclose(n_star, weight.centre, atol=1e-6)
    coords = CompositionCoordinates(1000, 0)                        # a is the largest
    sigma = np.sqrt(np.diag(np.linalg.inv(-(coords.P.T @ hess5 @ coords.P))))
    assert narrow_groups(n_star[coords.free], sigma, 5.5) == []     # every one integrated
    expected = weight.ln_z()
    # The window's tails beyond 5.5 sigma (about 1e-8 of Z) and the trapezoid rule at
    # step 0.9 (exp(-2 pi^2 / 0.81), 3e-11) bound the error: measured 8e-9 and 1.2e-7.
    result = fast_sum(weight)
    assert result.ln_z == pytest.approx(expected, abs=1e-7)
    np.testing.assert_allclose(result.mean_n, weight.centre, atol=1e-6)


def test_a_summand_without_a_peak_is_summed_exactly_up_to_the_fallbacks_M():
    """At the real EXACT_FALLBACK_M (200): a flat summand of 200 grains, with no
    Gaussian peak, is summed exactly (Z = C(204, 4), 7e7 compositions, seconds), one of
    201 is refused by the fast sum and by the exact sum alike."""
    import math
    from tapcell.theory import partition
    assert partition.fast_sum(Flat(200)).ln_z == pytest.approx(math.log(math.comb(204, 4)),
                                                               rel=1e-12)
    with pytest.raises(ArithmeticError, match="no Gaussian maximum at M = 201"):
        partition.fast_sum(Flat(201))
    with pytest.raises(ValueError, match=r"the exact sum is for small M \(<= 200\), got M = 201"):
        partition.exact_sum(Flat(201))
