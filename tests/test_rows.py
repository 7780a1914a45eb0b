"""Grains per row (tapcell.rows) on hand-built triangular lattices with known rows."""

import numpy as np
import pytest

from tapcell.dem.rows import in_row_spacing, row_grains

ROW_HEIGHT = np.sqrt(3.0) / 2.0


def lattice(per_row: int, length: float, rows: int = 12, jitter: float = 0.0, seed=15485863):
    """rows of per_row grains evenly spaced over a periodic length, every other row
    shifted by half a spacing (a triangular lattice, squeezed if per_row > length)."""
    rng = np.random.default_rng(seed)
    s = length / per_row
    x = np.concatenate([(np.arange(per_row) + 0.5 * (r % 2)) * s for r in range(rows)])
    z = np.repeat(np.arange(rows) * ROW_HEIGHT, per_row) + 0.5
    return x + jitter * rng.standard_normal(len(x)), z + jitter * rng.standard_normal(len(z))


@pytest.mark.parametrize("per_row", [69, 70, 71])
def test_rows_of_a_whole_cell(per_row):
    x, z = lattice(per_row, 69.0)
    assert row_grains(x, z, 69.0) == pytest.approx(per_row, rel=1e-9)


def test_jitter_and_offset_do_not_change_the_count():
    x, z = lattice(70, 69.0, jitter=0.03)
    assert row_grains(x + 12.3, z + 7.0, 69.0) == pytest.approx(70, abs=0.05)


def test_the_two_halves_of_a_coupled_row():
    """Middle half 35 grains in 34.5 d_p, outer half 34: each half's count."""
    length, half = 69.0, 34.5
    s1, s2 = half / 35, half / 34
    xs = np.concatenate([length / 4 + (np.arange(35) + 0.5) * s1,
                         3 * length / 4 + (np.arange(34) + 0.5) * s2])
    x = np.tile(xs, 10)       # rows stacked unshifted, so that no grain changes half
    z = np.repeat(np.arange(10) * ROW_HEIGHT, len(xs))
    # the last grain of each half reaches across the interface: (s1 + s2) / 2
    middle = half / ((34 * s1 + 0.5 * (s1 + s2)) / 35)
    outer = half / ((33 * s2 + 0.5 * (s1 + s2)) / 34)
    assert row_grains(x, z, length, length / 4, 3 * length / 4) == pytest.approx(middle)
    assert row_grains(x, z, length, 3 * length / 4, length / 4) == pytest.approx(outer)
    assert middle == pytest.approx(35, abs=0.02) and outer == pytest.approx(34, abs=0.02)


def test_next_row_neighbours_and_lonely_grains_are_not_in_row():
    # two grains one row apart (dx 0.5, dz 0.87) and a grain alone: no in-row neighbour
    x = np.array([0.0, 0.5, 30.0])
    z = np.array([0.0, ROW_HEIGHT, 0.0])
    assert np.isnan(in_row_spacing(x, z, 69.0)).all()
    assert np.isnan(row_grains(x, z, 69.0))


def test_a_single_grain_has_no_row():
    assert np.isnan(in_row_spacing([3.0], [1.0], 69.0)).all()
