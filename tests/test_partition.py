"""partition's integer grid of the narrow groups, shared by the pure and joint sums."""

import numpy as np
import pytest

from tapcell.theory.partition import integer_grid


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
    integrated = []
    real = partition._hybrid_sum

    def spy(weight, coords, x_star, A, sigma, discrete, width, step):
        integrated.append([k for k in range(4) if k not in discrete])
        return real(weight, coords, x_star, A, sigma, discrete, width, step)
    partition._hybrid_sum = spy
    try:
        fast = partition.fast_sum(weight)
    finally:
        partition._hybrid_sum = real
    assert integrated and integrated[0], "the quadrature did not run: no test of it"
    exact = partition.exact_sum(weight)
    assert fast.ln_z == pytest.approx(exact.ln_z, abs=2e-3)       # measured: 2.3e-4
    np.testing.assert_allclose(fast.mean_n / 70, exact.mean_n / 70, atol=2e-4)  # 4.5e-5
