"""C_ij from the enumeration of the 19-grain hexagon (SM Sec. III)."""

import numpy as np

from tapcell.theory.configurations import group_multiplicities
from tapcell.theory.pair_counts import hexagon_sites, pair_counts


def test_hexagon_has_19_sites_centre_first():
    sites = hexagon_sites(2)
    assert len(sites) == 19 and sites[0] == (0, 0)


def test_pair_counts_symmetric_with_the_right_total():
    C = pair_counts()
    assert C.shape == (5, 5) and C.dtype.kind == "i"
    np.testing.assert_array_equal(C, C.T)
    assert C.sum() == 6 * 2**19


def test_row_sums_follow_the_group_multiplicities():
    # Each group-i centre: multiplicity_i * 2 (centre side) * 2^12 (outer shell)
    # placements, each with 6 neighbours.
    C = pair_counts()
    np.testing.assert_array_equal(C.sum(axis=1), group_multiplicities() * 6 * 2**13)


def test_every_group_pair_occurs():
    assert (pair_counts() > 0).all()
