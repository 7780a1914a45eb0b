"""The couplings in which grains move between the halves (exchange, own-x) and the
saddle point that sums them: against exact enumeration on small cells, against the
histogram sums of the fixed-grain couplings at M = 6003, limits and symmetries."""

import math

import numpy as np
import pytest

from tapcell.errors import ParameterError
from tapcell.theory.joint_ensemble import COUPLINGS, CoupledEnsemble
from tapcell.theory.joint_saddle import (OpenWeight, SaddleError, feasible_start, joint_saddle,
                                         top_coefficients, VISIBLE_SHARE)
from tapcell.theory.model import LogWeight, area_gap
from tapcell.theory.partition import exact_sum, fast_sum


@pytest.mark.parametrize("model", ["paper", "text"])
def test_the_open_weight_is_the_pure_weight_at_its_grain_number(model):
    n = np.array([1500.0, 700.0, 500.0, 200.0, 100.0])
    open_value = OpenWeight(0.3, 0.2, 34.5, model=model)(n)[0]
    fixed = LogWeight(0.3, 0.2, M=3000, L=34.5, model=model)(n[None])[0]
    assert open_value == pytest.approx(fixed, rel=1e-13)


@pytest.mark.parametrize("model", ["paper", "text"])     # g_s's exponent M, or fixed
def test_the_open_weights_derivatives_are_its_finite_differences(model):
    weight = OpenWeight(0.2, 0.12, 34.5, model=model)
    n = np.array([1500.0, 700.0, 500.0, 200.0, 100.3])     # M not an integer
    _, grad, hess = weight(n)
    eps = 1e-3
    steps = np.eye(5) * eps
    grad_fd = np.array([(weight(n + e)[0] - weight(n - e)[0]) / (2 * eps) for e in steps])
    hess_fd = np.array([(weight(n + e)[1] - weight(n - e)[1]) / (2 * eps) for e in steps])
    assert np.abs(grad - grad_fd).max() < 1e-6
    assert np.abs(hess - hess_fd).max() < 1e-9 and np.abs(hess).max() > 1e-3


def test_a_top_is_the_rows_height_less_the_visible_free_volume():
    # 3000 grains in rows of 34.5: 86.96 rows of sqrt3/2; the all-a half's free volume
    # (1 + delta)(A1 - A2) 6 M shows at the top as its visible share over (1 + delta) l
    delta, half, M = 0.3, 34.5, 3000
    n = np.array([M, 0, 0, 0, 0], dtype=float)
    rows = math.sqrt(3) / 2 * M / half
    gap = (math.sqrt(3) - math.sqrt(3 - 4 * delta**2)) / 12          # A1 - A2
    sink = gap * 6 * M / (1 + math.sqrt(3) / 2) / half
    assert VISIBLE_SHARE == pytest.approx(1 / 1.8660254037844386, rel=1e-15)
    assert n @ top_coefficients(delta, half) == pytest.approx(rows - sink, rel=1e-14)


def _exact_and_saddle(coupling, M, L, **X):
    kw = dict(M=M, L=L, coupling=coupling)
    exact = CoupledEnsemble(0.2, 0.3, method="exact", **kw).compute(**X).results
    saddle = CoupledEnsemble(0.2, 0.3, method="saddle", **kw).compute(**X).results
    return exact, saddle


@pytest.mark.parametrize("coupling, X", [("exchange", {"X": 0.18}),
                                         ("own-x", {"X1": 0.12, "X2": 0.25})])
def test_the_saddle_point_comes_to_the_exact_sum_as_one_over_m(coupling, X):
    """Every grain split and every composition of both halves, summed; the saddle
    point's rho is off by O(1) grains (the mode is not the mean), so its error falls as
    1/M, while the grain split, the tops and the tension agree already."""
    errors = {}
    for M, L in ((16, 4.0), (32, 6.0)):
        exact, saddle = _exact_and_saddle(coupling, M, L, **X)
        errors[M] = max(np.abs(exact.halves[k].rho - saddle.halves[k].rho).max()
                        for k in ("1", "2"))
        for k in ("1", "2"):
            assert saddle.halves[k].grains == pytest.approx(exact.halves[k].grains, abs=0.02)
            assert saddle.halves[k].top == pytest.approx(exact.halves[k].top, abs=0.01)
        assert saddle.halves["1"].top == pytest.approx(saddle.halves["2"].top, abs=1e-9)
        assert exact.halves["1"].top == pytest.approx(exact.halves["2"].top, abs=1e-9)
        assert saddle.tension == pytest.approx(exact.tension, rel=0.03)
        assert exact.halves["1"].grains + exact.halves["2"].grains == pytest.approx(M)
    assert 0.4 < errors[32] / errors[16] < 0.6         # halves with M doubled


@pytest.mark.parametrize("coupling", ["independent", "equal-height", "equal-c"])
def test_the_saddle_point_is_the_histogram_sum_to_a_grain_at_full_size(coupling):
    X = dict(X1=0.0991, X2=0.2460)       # the pure 0.2 and 0.3 cells' fits to rho_a 0.547
    fast = CoupledEnsemble(0.2, 0.3, M=6003, coupling=coupling).compute(**X).results
    saddle = CoupledEnsemble(0.2, 0.3, M=6003, coupling=coupling,
                             method="saddle").compute(**X).results
    for k in ("1", "2"):
        # 1e-3 of 3002 grains: the mode and the mean of a half differ by about 2 grains
        assert np.abs(fast.halves[k].rho - saddle.halves[k].rho).max() < 1e-3
        assert saddle.halves[k].grains == pytest.approx(3002, abs=1e-6)


@pytest.mark.parametrize("coupling", ["exchange", "own-x"])
def test_two_halves_of_one_width_split_evenly_as_the_pure_cell(coupling):
    """The even split already has equal tops: each half is the pure half of M/2 grains
    (the independent halves' maximum, and within a mode-to-mean offset the pure sum)."""
    res = CoupledEnsemble(0.3, 0.3, M=6000, coupling=coupling).compute(X1=0.2, X2=0.2).results
    alone = CoupledEnsemble(0.3, 0.3, M=6000, coupling="independent",
                            method="saddle").compute(X=0.2).results
    pure = fast_sum(LogWeight(0.3, 0.2, M=3000, L=34.5)).mean_n / 3000
    for k in ("1", "2"):
        assert res.halves[k].grains == pytest.approx(3000, abs=1e-6)
        assert np.abs(res.halves[k].rho - alone.halves[k].rho).max() < 1e-9
        assert np.abs(res.halves[k].rho - pure).max() < 2e-3
    assert abs(res.tension) < 1e-9


@pytest.mark.parametrize("coupling", ["exchange", "own-x"])
def test_swapping_the_halves_swaps_the_results(coupling):
    X = dict(X1=0.10, X2=0.25)
    ab = CoupledEnsemble(0.2, 0.3, M=6000, coupling=coupling).compute(**X).results
    ba = CoupledEnsemble(0.3, 0.2, M=6000, coupling=coupling).compute(X1=0.25, X2=0.10).results
    for k, other in (("1", "2"), ("2", "1")):
        assert np.abs(ab.halves[k].rho - ba.halves[other].rho).max() < 1e-9
        assert ab.halves[k].grains == pytest.approx(ba.halves[other].grains, abs=1e-6)
    assert ab.tension == pytest.approx(-ba.tension, abs=1e-9)


def test_the_wide_half_takes_grains_to_hold_the_common_surface():
    """With one X, the narrow half alone would stand higher (its smaller A1 - A2 shows
    less free volume at the top): grains move to the wide half until the tops meet, and
    the compositions stay near the independent halves'."""
    X = dict(X1=0.0991, X2=0.2460)
    res = CoupledEnsemble(0.2, 0.3, M=6003, coupling="exchange").compute(**X).results
    alone = CoupledEnsemble(0.2, 0.3, M=6003, coupling="independent",
                            method="saddle").compute(**X).results
    assert alone.halves["1"].top > alone.halves["2"].top
    assert res.halves["2"].grains > res.halves["1"].grains + 30
    assert res.halves["1"].top == pytest.approx(res.halves["2"].top, abs=1e-9)
    for k in ("1", "2"):
        assert np.abs(res.halves[k].rho - alone.halves[k].rho).max() < 0.01


def test_a_row_canonical_halfs_ln_z_is_linear_in_its_grains():
    """Why own-x needs the common surface: mu / X = -d ln Z / dM hardly depends on M
    (the exact sum's increments change by under 1e-3 of themselves from M = 5 to 25),
    so nothing but the surface fixes the split."""
    z = np.array([exact_sum(LogWeight(0.3, 0.25, M=m, L=6.0)).ln_z for m in range(5, 26)])
    steps = np.diff(z)
    assert np.ptp(steps) < 1e-3 * abs(steps.mean())


def test_own_x_takes_each_halfs_compactivity_and_refuses_one():
    with pytest.raises(ParameterError, match="X1"):
        CoupledEnsemble(0.2, 0.3, coupling="own-x").compute(X=0.2)
    for coupling in COUPLINGS:
        with pytest.raises(ValueError, match="method"):
            CoupledEnsemble(0.2, 0.3, coupling=coupling, method="mean-field")


def test_the_saddle_refuses_an_infeasible_start():
    weights = (OpenWeight(0.2, 0.1, 34.5), OpenWeight(0.3, 0.2, 34.5))
    B, b = np.ones((1, 10)), np.array([100.0])
    with pytest.raises(SaddleError, match="feasible"):
        joint_saddle(weights, B, b, np.full(10, 5.0))          # sums to 50
    with pytest.raises(SaddleError, match="no composition"):
        feasible_start(np.vstack([B, np.eye(10)[:1]]), np.array([100.0, -5.0]), np.ones(10))


def test_a_repeated_constraint_changes_nothing():
    """The null space is taken of the constraints' rank: the sum of grains written twice
    is one constraint, not two."""
    weights = (OpenWeight(0.2, 0.1, 34.5), OpenWeight(0.3, 0.25, 34.5))
    tops = np.concatenate([top_coefficients(0.2, 34.5), -top_coefficients(0.3, 34.5)])
    B = np.array([np.ones(10), tops])
    b = np.array([6000.0, 0.0])
    start = feasible_start(B, b, np.full(10, 600.0))
    once = joint_saddle(weights, B, b, start)
    twice = joint_saddle(weights, np.vstack([B, B[:1]]), np.append(b, 6000.0), start)
    for one, two in zip(once.n, twice.n):
        assert np.abs(one - two).max() < 1e-6


@pytest.mark.parametrize("M", [1, 49])
def test_the_exact_exchange_sum_is_for_small_cells_of_two_grains_or_more(M):
    from tapcell.theory.joint_saddle import exact_exchange
    with pytest.raises(ValueError, match="small cells"):
        exact_exchange((0.2, 0.3), (0.1, 0.2), M, 4.0)


def test_an_empty_half_has_no_weight():
    value, grad, hess = OpenWeight(0.3, 0.2, 34.5)(np.zeros(5))
    assert value == -math.inf and grad.shape == (5,) and hess.shape == (5, 5)
    assert np.isnan(grad).all() and np.isnan(hess).all()


def test_the_maximum_is_the_same_from_far_away_starts():
    """Far from the peak the pair factor can outweigh the curvature of ln n! (the
    constrained Hessian has directions of positive curvature): the search takes gradient
    steps there and ends at the one maximum from any feasible start."""
    weights = (OpenWeight(0.2, 0.1, 34.5), OpenWeight(0.3, 0.25, 34.5))
    tops = np.concatenate([top_coefficients(0.2, 34.5), -top_coefficients(0.3, 34.5)])
    B, b = np.array([np.ones(10), tops]), np.array([6000.0, 0.0])
    guesses = [np.full(10, 600.0),
               np.array([3.4, 3063.5, 0.0, 10.8, 2863.0, 4.8, 2.1, 5.1, 22.6, 24.6]),
               np.array([2900, 40, 30, 20, 10, 50, 50, 50, 1000, 1850], dtype=float)]
    starts = [feasible_start(B, b, g) for g in guesses]
    found = [joint_saddle(weights, B, b, x) for x in starts]
    hess = np.zeros((10, 10))
    x = starts[1]                      # half 1 in b and e, half 2 nearly empty
    hess[:5, :5], hess[5:, 5:] = weights[0](x[:5])[2], weights[1](x[5:])[2]
    _, sv, vt = np.linalg.svd(B)
    Z = vt[2:].T
    assert np.linalg.eigvalsh(Z.T @ hess @ Z).max() > 0       # a far start is not concave
    for other in found[1:]:
        for one, two in zip(found[0].n, other.n):
            assert np.abs(one - two).max() < 1e-3      # grains: the decrement stops at 1e-10


def test_a_disordered_cell_fills_every_group_and_the_maximum_is_interior():
    """At X = 1 every group holds grains (e about 0.05 of a grain at the maximum): no
    count at 0, the search ends inside, and the fixed-grain saddle point lies within a
    mode-to-mean offset of the histogram sum."""
    X = dict(X1=1.0, X2=1.0)
    saddle = CoupledEnsemble(0.2, 0.3, M=6000, coupling="equal-c",
                             method="saddle").compute(**X).results
    fast = CoupledEnsemble(0.2, 0.3, M=6000, coupling="equal-c").compute(**X).results
    for k in ("1", "2"):
        assert saddle.halves[k].rho.min() > 0
        assert np.abs(saddle.halves[k].rho - fast.halves[k].rho).max() < 1e-3
    res = CoupledEnsemble(0.2, 0.3, M=6000, coupling="exchange").compute(X=1.0).results
    assert min(res.halves[k].rho.min() for k in ("1", "2")) > 0


def _tops_constraints():
    tops = np.concatenate([top_coefficients(0.2, 34.5), -top_coefficients(0.3, 34.5)])
    return np.array([np.ones(10), tops]), np.array([6000.0, 0.0])


def test_a_start_is_never_below_zero_however_little():
    """A guess whose projection onto the constraints dips just below 0 (found by
    bisection between one that stays above and one that does not) gets the linear
    programme's point instead: every count >= 0, the constraints met."""
    B, b = _tops_constraints()
    above = np.array([3, 3, 3, 3, 3, 3, 3, 3, 3, 5970], dtype=float)
    below = np.array([5000, 900, 50, 30, 15, 1, 1, 1, 1, 1], dtype=float)

    def projected_min(t):
        g = (1 - t) * above + t * below
        D = np.diag(g)
        return (g + D @ B.T @ np.linalg.solve(B @ D @ B.T, b - B @ g)).min()
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if projected_min(mid) > -0.5 else (lo, mid)
    assert -1.0 < projected_min(hi) < 0.0
    x = feasible_start(B, b, (1 - hi) * above + hi * below)
    assert x.min() >= 0 and np.allclose(B @ x, b)


def test_constraints_written_twice_still_give_a_start():
    """B D B^T is singular then: the linear programme gives the start."""
    B, b = _tops_constraints()
    x = feasible_start(np.vstack([B, B]), np.concatenate([b, b]), np.full(10, 600.0))
    assert x.min() >= 0 and np.allclose(B @ x, b)


def test_a_fixed_gs_exponent_is_the_pure_weight_too():
    """A convention whose g_s exponent is a number (neither the text's L nor the
    paper's M)."""
    from tapcell.theory.model import Convention
    conv = Convention("fixed", 3.0, 0.8, 69.0, 8.0)
    n = np.array([1500.0, 700.0, 500.0, 200.0, 100.0])
    fixed = LogWeight(0.3, 0.2, M=3000, L=34.5, model=conv)(n[None])[0]
    assert OpenWeight(0.3, 0.2, 34.5, model=conv)(n)[0] == pytest.approx(fixed, rel=1e-13)


def test_the_smallest_exact_exchange_cell_has_one_grain_a_half():
    from tapcell.theory.joint_saddle import exact_exchange
    res = exact_exchange((0.2, 0.3), (0.1, 0.2), 2, 4.0)
    assert [n.sum() for n in res.mean_n] == pytest.approx([1.0, 1.0])
