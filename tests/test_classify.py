"""The Python classifier on hand-built lattices with known answers."""

import numpy as np
import pytest

from tapcell.dem.classify import CellWalls, classify_state
from tapcell.theory.configurations import group_multiplicities

WALLS = CellWalls(yfront=0.0, yrear=1.3)   # delta = 0.3, lengths in d_p (dp = 1)


def lattice(columns, rows, side_of, spacing=1.0):
    """A triangular lattice in the x-z plane, periodic in x over columns*spacing;
    side_of(i, j) puts grain (i, j) on the front (0) or rear (1) wall."""
    points = []
    for j in range(rows):
        for i in range(columns):
            x = spacing * (i + 0.5 * (j % 2))
            z = spacing * (0.5 + j * np.sqrt(3) / 2)
            points.append((x, 0.5 if side_of(i, j) == 0 else 0.8, z))
    return np.array(points)


def classified(points, columns, spacing=1.0):
    c = classify_state(points, WALLS, columns * spacing, 1.0)
    return c, c.config[c.config > 0]


def test_horizontal_stripes_are_configuration_5():
    c, inner = classified(lattice(12, 10, lambda i, j: j % 2), 12)
    assert len(inner) == 12 * 8          # all but the floor row and the top row
    assert set(inner) == {5}


def test_zigzag_is_configuration_4():
    _, inner = classified(lattice(12, 10, lambda i, j: i % 2), 12)
    assert len(inner) == 12 * 8 and set(inner) == {4}


def test_one_wall_is_configuration_13():
    _, inner = classified(lattice(12, 10, lambda i, j: 1), 12)
    assert set(inner) == {13}


def test_unit_triangular_lattice_has_area_sqrt3_over_2():
    c, _ = classified(lattice(12, 10, lambda i, j: 0), 12)
    inner = c.config > 0
    np.testing.assert_allclose(c.area[inner], np.sqrt(3) / 2, rtol=1e-10)
    assert np.all(c.neighbours[inner] == 6)
    assert np.all(c.area[~inner] == 0)    # open cells of the floor and the top


def test_scaled_lattice_scales_the_area():
    c, _ = classified(lattice(12, 10, lambda i, j: 0, spacing=1.1), 12, spacing=1.1)
    np.testing.assert_allclose(c.area[c.config > 0], 1.21 * np.sqrt(3) / 2, rtol=1e-10)


def test_random_sides_give_the_random_placement_multiplicities():
    rng = np.random.default_rng(15485863)
    counts = np.zeros(5)
    for _ in range(4):
        sides = rng.integers(0, 2, size=(40, 40))
        c, _ = classified(lattice(40, 40, lambda i, j: sides[j, i]), 40)
        counts += np.bincount(c.group[c.group > 0], minlength=6)[1:]
    expected = group_multiplicities() / 64
    total = counts.sum()
    # Neighbouring rings are correlated; allow 4 binomial standard errors, doubled.
    sigma = np.sqrt(expected * (1 - expected) / total)
    assert np.all(np.abs(counts / total - expected) < 8 * sigma)


@pytest.mark.parametrize("transform", ["mirror_x", "flip_walls", "shift"])
def test_symmetries_keep_the_configurations(transform):
    rng = np.random.default_rng(32452843)
    sides = rng.integers(0, 2, size=(10, 12))
    points = lattice(12, 10, lambda i, j: sides[j, i])
    base, _ = classified(points, 12)
    moved = points.copy()
    if transform == "mirror_x":
        moved[:, 0] = 12.0 - moved[:, 0]
    elif transform == "flip_walls":       # front/rear exchange
        moved[:, 1] = 1.3 - moved[:, 1]
    else:                                 # through the periodic boundary
        moved[:, 0] += 3.7
    c, _ = classified(moved, 12)
    np.testing.assert_array_equal(c.config, base.config)
    np.testing.assert_allclose(c.area, base.area, atol=1e-9)


def test_rotation_by_60_degrees_keeps_the_configurations():
    rng = np.random.default_rng(49979687)
    # A hexagonal patch of the lattice, far from any periodic image.
    patch = []
    for i in range(-8, 9):
        for j in range(-8, 9):
            x, z = i + 0.5 * j, j * np.sqrt(3) / 2
            if np.hypot(x, z) < 6.5:
                patch.append((x, z))
    patch = np.array(patch)
    side = rng.integers(0, 2, size=len(patch))
    def state(xz):
        return np.column_stack([xz[:, 0] + 500.0, np.where(side == 0, 0.5, 0.8), xz[:, 1] + 50.0])
    c60, s60 = np.cos(np.pi / 3), np.sin(np.pi / 3)
    rotated = patch @ np.array([[c60, s60], [-s60, c60]])
    a = classify_state(state(patch), WALLS, 1000.0, 1.0)
    b = classify_state(state(rotated), WALLS, 1000.0, 1.0)
    both = (a.config > 0) & (b.config > 0)
    assert both.sum() > 50
    np.testing.assert_array_equal(a.config[both], b.config[both])
