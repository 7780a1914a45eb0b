"""Minimal Voronoi areas of the 13 configurations by constrained optimisation."""

import numpy as np
import pytest

from tapcell.theory.minimal_areas import cell_area, edge_lengths, minimal_area, minimal_area_table
from tapcell.theory.model import area_equilateral, area_isosceles


def hexagon(radius=1.0):
    angles = np.arange(6) * np.pi / 3
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def test_cell_of_a_regular_hexagon():
    assert cell_area(hexagon()) == pytest.approx(np.sqrt(3) / 2)
    assert cell_area(hexagon(1.2)) == pytest.approx(1.44 * np.sqrt(3) / 2)
    np.testing.assert_allclose(edge_lengths(hexagon()), 1 / np.sqrt(3))


def test_one_wall_gives_six_A1():
    area, points = minimal_area(13, 0.3, starts=10)
    assert area == pytest.approx(6 * area_equilateral(), abs=1e-7)
    assert np.hypot(points[:, 0], points[:, 1]).min() >= 1 - 1e-6


@pytest.mark.parametrize("configuration", [4, 5])
@pytest.mark.parametrize("delta", [0.2, 0.3])
def test_ground_state_configurations_give_six_A2(configuration, delta):
    area, _ = minimal_area(configuration, delta, starts=10)
    assert area == pytest.approx(6 * area_isosceles(delta), abs=1e-7)


def test_results_do_not_depend_on_the_seed():
    a = minimal_area_table(0.3, starts=30, seed=15485863)
    b = minimal_area_table(0.3, starts=30, seed=32452843)
    # Configuration 1 (OOOOOO) has local minima within 2e-4 d_p^2 of each other.
    np.testing.assert_allclose(a, b, atol=2e-4)
    np.testing.assert_allclose(np.delete(a, 0), np.delete(b, 0), atol=1e-6)
    # Every configuration lies between the ground state and the flat lattice.
    assert np.all(a >= 6 * area_isosceles(0.3) - 1e-9)
    assert np.all(a <= 6 * area_equilateral() + 1e-9)


def test_tables_are_kept_on_disk_and_a_bad_cache_is_recomputed(tmp_path, monkeypatch):
    import json
    from tapcell.theory import minimal_areas as ma
    monkeypatch.setenv("TAPCELL_CACHE", str(tmp_path / "cache"))
    calls = []

    def fake(configuration, delta, starts, seed):
        calls.append(configuration)
        return 0.8 + configuration / 1000, None
    monkeypatch.setattr(ma, "minimal_area", fake)
    ma._table.cache_clear()
    first = ma.minimal_area_table(0.27, starts=3, seed=10007)
    assert len(calls) == 13
    ma._table.cache_clear()
    assert list(ma.minimal_area_table(0.27, starts=3, seed=10007)) == list(first)
    assert len(calls) == 13                                  # read back, not recomputed
    (path,) = (tmp_path / "cache").glob("minimal_areas_0.27_3_10007.json")
    assert json.loads(path.read_text())["areas"] == list(first)
    path.write_text("{not json")                              # a damaged cache file
    ma._table.cache_clear()
    assert list(ma.minimal_area_table(0.27, starts=3, seed=10007)) == list(first)
    assert len(calls) == 26
    # JSON that parses, with an area that is none (NaN, negative): recomputed too
    for bad in ("NaN", "-0.5"):
        path.write_text('{"areas": [' + ", ".join([bad] + ["0.8"] * 12) + "]}")
        ma._table.cache_clear()
        assert list(ma.minimal_area_table(0.27, starts=3, seed=10007)) == list(first)
    assert len(calls) == 52
    ma._table.cache_clear()


def test_an_unwritable_cache_is_only_a_warning(tmp_path, monkeypatch):
    import pytest
    from tapcell.theory import minimal_areas as ma
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("TAPCELL_CACHE", str(blocker / "cache"))   # under a file: fails
    monkeypatch.setattr(ma, "minimal_area", lambda c, d, s, r: (0.8, None))
    ma._table.cache_clear()
    with pytest.warns(UserWarning, match="not cached"):
        assert len(ma.minimal_area_table(0.21, starts=2, seed=10009)) == 13
    ma._table.cache_clear()


@pytest.mark.parametrize("delta", [0.1, 0.3])
def test_the_free_volume_is_the_width_times_what_the_minimal_areas_lack_of_the_flat_lattice(delta):
    """V_f = (1 + delta) sum_i n_i (6 A1 - A_i): a grain's minimal area falls short of the
    six equilateral triangles of the one-wall lattice by c_i (A1 - A2)."""
    from tapcell.theory.model import AREA_COEFFICIENTS, free_volume
    a1 = np.sqrt(3.0) / 12.0                        # a third of the equilateral triangle
    a2 = np.sqrt(3.0 - 4.0 * delta ** 2) / 12.0     # its isosceles twin across the cell
    areas = AREA_COEFFICIENTS * a2 + (6.0 - AREA_COEFFICIENTS) * a1
    n = np.array([[100.0, 40.0, 20.0, 10.0, 5.0], [1.0, 0.0, 0.0, 0.0, 0.0]])
    expected = (1.0 + delta) * (n @ (6.0 * a1 - areas))
    np.testing.assert_allclose(free_volume(n, delta), expected, rtol=1e-12)
    # one a grain at delta = 0.3: 6 (A1 - A2) 1.3 = 0.0697 d_p^3
    if delta == 0.3:
        assert free_volume([1, 0, 0, 0, 0], delta) == pytest.approx(0.069708, abs=1e-6)
