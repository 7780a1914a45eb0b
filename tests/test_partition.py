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
