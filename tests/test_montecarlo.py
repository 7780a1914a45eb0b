"""The Monte Carlo spin model: lattice, energy bookkeeping, limits."""

import numpy as np
import pytest

from tapcell.configurations import CONFIG_OF_CODE, group_multiplicities
from tapcell.montecarlo import (SpinModel, neighbour_table, order_parameter_curve, relax,
                                reverse_slot, ring_codes)


def test_neighbour_table_is_a_periodic_triangular_lattice():
    table = neighbour_table(8)
    slot = reverse_slot(table)
    for i in range(64):
        assert len(set(table[i])) == 6 and i not in table[i]
        for k in range(6):
            assert table[table[i, k], slot[i, k]] == i   # i is in its neighbour's ring
    with pytest.raises(ValueError):
        neighbour_table(2)


def test_incremental_area_and_codes_match_a_recount():
    model = SpinModel(size=30, delta=0.3, seed=15485863)
    for dA in (2.0, 0.5, -0.5, 50.0):
        model.run(dA, 20)
        np.testing.assert_array_equal(model.codes, ring_codes(model.sides, model.table))
        assert model.area == pytest.approx(model.total_area(), rel=1e-12)
    assert model.accepted > 0


def test_huge_threshold_gives_random_sides():
    counts = np.zeros(5)
    for seed in (15485867, 32452867, 49979693):
        model = SpinModel(size=60, delta=0.3, seed=seed)
        model.run(1e6, 20)
        counts += model.group_fractions() * len(model.sides)
    expected = group_multiplicities() / 64
    measured = counts / counts.sum()
    sigma = np.sqrt(expected * (1 - expected) / counts.sum())
    assert np.all(np.abs(measured - expected) < 10 * sigma)


@pytest.mark.parametrize("dA", [0.0, -0.5, -3.0])
def test_stripe_ground_state_is_stable(dA):
    size = 20
    r = np.arange(size * size) % size
    model = SpinModel(size=size, delta=0.3, sides=r % 2)
    assert set(CONFIG_OF_CODE[model.codes]) == {5}
    assert model.run(dA, 20) == 0
    assert model.order_parameter() == 1.0


def test_order_rises_with_the_threshold_but_misses_the_ground_state():
    curve = order_parameter_curve(0.3, [-2.0, 0.0, 1.0], runs=2, size=48)
    low, zero, one = curve["rho_a"]
    assert low < zero < one
    assert zero < 0.95          # the ground state (rho_a = 1) is not reached at dA = 0
    assert relax(SpinModel(size=24, delta=0.2), -5.0)["reason"] == "frozen"


def test_per_configuration_areas_are_accepted_and_checked():
    areas = np.linspace(0.8, 0.87, 13)
    model = SpinModel(size=12, delta=0.3, per_configuration=areas)
    assert model.total_area() == pytest.approx(areas[CONFIG_OF_CODE[model.codes] - 1].sum())
    with pytest.raises(ValueError):
        SpinModel(size=12, per_configuration=areas[:5])
