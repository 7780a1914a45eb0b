"""Tops of the coupled cell's halves (tapcell.dem.halves.half_tops) on hand-built columns
with known heights: the paper's equal-height premise is measured with it per tap."""

import numpy as np
import pytest

from tapcell.dem.halves import LAYER, half_tops, in_triangles, top_height

DP = 0.002         # m
L = 20 * DP        # narrow half 5..15 d_p in the middle, wide half the rest, joined across x = 0


def columns(x_dp, top_dp):
    """A column of grains (centres 1 d_p apart, from 0.5 d_p up to top_dp) at each x."""
    pos = [(x, 0.0, z) for x, top in zip(x_dp, top_dp) for z in np.arange(0.5, top + 1e-9, 1.0)]
    return np.array(pos) * DP


def test_each_half_gets_its_own_columns_across_the_periodic_boundary():
    x = np.arange(20) + 0.5
    top = np.where(x < 5, 14.5, np.where(x < 15, 10.5, 10.5 - 2.0))   # wide: 14.5 and 8.5
    n_narrow, n_wide, top_narrow, top_wide = half_tops(columns(x, top), L, DP)
    assert top_narrow == pytest.approx(10.5)
    assert top_wide == pytest.approx(11.5)            # the mean of both of its pieces
    assert n_narrow == 10 * 11 and n_wide == 5 * 15 + 5 * 9


def test_a_grain_on_the_interface_belongs_to_the_narrow_half():
    pos = columns([4.999, 5.0, 14.999, 15.0], [3.5, 1.5, 1.5, 5.5])
    n_narrow, n_wide, top_narrow, top_wide = half_tops(pos, L, DP)
    assert (n_narrow, n_wide) == (4, 10)
    assert top_narrow == pytest.approx(1.5) and top_wide == pytest.approx(4.5)


def test_top_height_is_the_mean_column_top():
    x = np.array([0.5, 0.6, 1.5, 2.5])
    z = np.array([1.0, 2.0, 3.0, 9.0])
    assert top_height(x, z, 0.0, 2.0, 1.0) == pytest.approx(2.5)   # columns 0 and 1


def test_triangles_geometry():
    dp, xa, xb = 1.0, 10.0, 30.0
    top = 40.0
    x = np.array([9.9, 10.1, 15.0, 15.0, 20.0, 29.9, 29.0, 20.0])
    z = np.array([20.0, 1.0, 1.0, 9.0, 20.0, 1.0, 1.0, top - 5 * LAYER])
    inside = in_triangles(x, z, xa, xb, top, dp)
    # outside the half; at the interface; 5 d_p in at 1 d_p up (out) and at 9 d_p up
    # (5 < 9 tan 30 = 5.2: in); 10 d_p in at 20 up (10 < 11.5: in); next to xb;
    # 1 d_p from xb at 1 d_p up (out); within the top 10 layers (out)
    assert list(inside) == [False, True, False, True, True, True, False, False]
