"""The 13 configurations and 5 groups: counts and symmetries."""

import itertools

import numpy as np
import pytest

from tapcell.theory.configurations import (CONFIG_OF_CODE, CONFIGURATIONS, GROUPS, classify_ring,
                                    group_multiplicities, ring_code)


def test_thirteen_bracelets_cover_all_64_rings():
    assert sorted(set(CONFIG_OF_CODE.tolist())) == list(range(1, 14))


def test_group_multiplicities_of_random_placement():
    # Out of 64 ring patterns (paper's groups a..e).
    assert group_multiplicities().tolist() == [9, 14, 18, 15, 8]


@pytest.mark.parametrize("number", sorted(CONFIGURATIONS))
def test_rotations_mirrors_and_wall_exchange_keep_the_configuration(number):
    ring, _ = CONFIGURATIONS[number]
    sides = np.array([0 if letter == "S" else 1 for letter in ring])
    for shift, mirror, swap in itertools.product(range(6), (False, True), (False, True)):
        s = np.roll(sides, shift)
        s = s[::-1] if mirror else s
        center = 0
        if swap:   # every grain changes wall: S and O stay what they are
            s, center = 1 - s, 1
        assert classify_ring(center, s) == number


def test_stripe_and_zigzag_are_group_a():
    assert classify_ring(0, [0, 1, 1, 0, 1, 1]) == 5   # straight stripe: SOOSOO
    assert classify_ring(0, [0, 1, 0, 1, 1, 1]) == 4   # zigzag: SOSOOO
    assert GROUPS[int(np.argmax([1, 0, 0, 0, 0]))] == "a"


def test_ring_code_rejects_bad_rings():
    with pytest.raises(ValueError):
        ring_code("SSX000")
    with pytest.raises(ValueError):
        classify_ring(0, [0, 1])
