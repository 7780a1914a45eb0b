"""The readings of the paper's joint calculation (tapcell.theory.joint_readings): heights
built by hand, limits (equal widths, no tolerance, an infinite one), the swap of the
halves, exact against the saddle point, the multiplier against the constraint, the
splits, and `tapcell readings`."""

import json
import math

import numpy as np
import pytest

from tapcell.cli import main
from tapcell.theory import joint_readings as jr
from tapcell.theory import reading_comparison as rc
from tapcell.theory.edwards import EdwardsEnsemble
from tapcell.theory.joint_ensemble import CoupledEnsemble
from tapcell.theory.model import (AREA_COEFFICIENTS, VORONOI_SHARE, area_gap,
                                  area_isosceles)

K = jr.PAPER_M / jr.PAPER_L            # rows of the paper's cell
FIXED = [name for name, r in jr.READINGS.items() if r.split == "fixed"]


def _small(M):
    """A cell of M grains with the paper's rows: L = M / K, so heights and their
    tolerances mean what they mean at M = 6000."""
    return dict(M=M, L=M / K)


def _rho_a(result):
    return [float(result.halves[k].rho[0]) for k in "12"]


def test_an_all_a_half_has_the_heights_written_out_by_hand():
    delta, length, grains = 0.3, 34.5, 3000
    n = np.array([grains, 0, 0, 0, 0], float)
    a, b = jr.height_row("visible", delta, length, length, grains / length)
    # rows (sqrt3/2) K high, less V_f / (1 + sqrt3/2) over the top area (1 + delta) l
    vf = (1 + delta) * area_gap(delta) * 6 * grains
    expected = math.sqrt(3) / 2 * grains / length - vf / (1 + math.sqrt(3) / 2) / ((1 + delta) * length)
    assert n @ a + b == pytest.approx(expected, rel=1e-12)
    # whole areas: each grain 6 A2 (configuration a) plus the Voronoi share of its free space
    a, b = jr.height_row("area", delta, length, length, grains / length)
    per_grain = 6 * area_isosceles(delta) + VORONOI_SHARE * area_gap(delta) * 6
    assert n @ a + b == pytest.approx(grains * per_grain / length, rel=1e-12)


def test_a_row_with_fewer_grains_than_its_length_shows_part_of_its_gap_at_the_top():
    """Eq. (eq1): a half of K rows of N < l grains has the free area (sqrt3/2) K (l - N);
    its visible share lowers the visible height, its Voronoi share raises the area height."""
    delta, length, rows = 0.2, 34.5, 87.0
    canonical = jr.height_row("visible", delta, length, length, rows)
    gapped = jr.height_row("visible", delta, length, length - 1.0, rows)
    np.testing.assert_array_equal(canonical[0], gapped[0])
    gap_area = math.sqrt(3) / 2 * rows * 1.0
    assert canonical[1] - gapped[1] == pytest.approx(gap_area / (1 + math.sqrt(3) / 2) / length)
    area = jr.height_row("area", delta, length, length - 1.0, rows)
    assert area[1] == pytest.approx(VORONOI_SHARE * gap_area / length)


@pytest.mark.parametrize("name", FIXED)
def test_equal_widths_give_both_halves_one_composition(name):
    r = jr.reading_pair(name, (0.3, 0.3), 0.2, roughness=0.4)
    np.testing.assert_allclose(r.halves["1"].rho, r.halves["2"].rho, atol=1e-9)
    pure = EdwardsEnsemble(0.3, M=3000, L=34.5).compute(0.2).rho
    # at the saddle point a constraint both halves meet at the pure maximum changes nothing
    np.testing.assert_allclose(r.halves["1"].rho, pure, atol=2e-3)


@pytest.mark.parametrize("name", ["equal-height", "height-within-row", "row-split",
                                  "mean-height"])
def test_swapping_the_halves_swaps_the_results(name):
    one = jr.reading_pair(name, (0.2, 0.3), 0.1677)
    two = jr.reading_pair(name, (0.3, 0.2), 0.1677)
    for a, b in (("1", "2"), ("2", "1")):
        np.testing.assert_allclose(one.halves[a].rho, two.halves[b].rho, atol=1e-6)
        assert one.halves[a].grains == pytest.approx(two.halves[b].grains, abs=1)


def test_heights_from_the_papers_whole_areas_are_the_visible_heights_rescaled():
    """Both heights are the rows less a multiple of (A1 - A2) sum_i n_i c_i: with M/2
    grains a half the same pairs have equal heights, and the saddle points agree."""
    visible = jr.reading_pair("equal-height", (0.2, 0.3), 0.1677)
    area = jr.reading_pair("area-height", (0.2, 0.3), 0.1677)
    for k in "12":
        np.testing.assert_allclose(visible.halves[k].rho, area.halves[k].rho, atol=1e-9)
    assert visible.halves["1"].height == pytest.approx(visible.halves["2"].height, abs=1e-9)
    assert area.halves["1"].height == pytest.approx(area.halves["2"].height, abs=1e-9)


def test_the_equal_height_reading_is_the_equal_height_coupling():
    X = 0.1677
    reading = jr.reading_pair("equal-height", (0.2, 0.3), X)
    coupling = CoupledEnsemble(0.2, 0.3, coupling="equal-height", method="saddle").compute(X=X)
    for k in "12":
        np.testing.assert_allclose(reading.halves[k].rho, coupling.results.halves[k].rho,
                                   atol=1e-7)


def test_a_tolerance_wider_than_the_independent_gap_is_no_constraint_and_none_is_equality():
    X = 0.1677
    free = _rho_a(jr.reading_pair("independent", (0.2, 0.3), X))
    wide = jr.Reading("wide", "", "", tolerance=10.0)
    jr.READINGS["_wide"] = wide
    try:
        assert _rho_a(jr.reading_pair("_wide", (0.2, 0.3), X)) == pytest.approx(free, abs=1e-9)
        exact_free = _rho_a(jr.reading_pair("independent", (0.2, 0.3), X, method="exact",
                                            **_small(40)))
        assert _rho_a(jr.reading_pair("_wide", (0.2, 0.3), X, method="exact", **_small(40))) \
            == pytest.approx(exact_free, abs=1e-12)
    finally:
        del jr.READINGS["_wide"]
    # within one row the edge is taken: the heights differ by exactly one row
    row = jr.reading_pair("height-within-row", (0.2, 0.3), X)
    assert row.halves["1"].height - row.halves["2"].height == pytest.approx(
        math.sqrt(3) / 2, abs=1e-9)
    one, two = _rho_a(row)
    equal = _rho_a(jr.reading_pair("equal-height", (0.2, 0.3), X))
    assert free[0] < one < equal[0] and equal[1] < two < free[1]   # between the limits


@pytest.mark.parametrize("name", ["equal-height", "height-within-row", "mean-height"])
def test_the_exact_sum_approaches_the_saddle_point_as_the_cell_grows(name):
    """The saddle point is the mode, the exact sum the mean: they differ by O(1) grains,
    so by a fraction of rho_a that shrinks as M grows."""
    gaps = []
    for M in (40, 80):
        exact = np.array(_rho_a(jr.reading_pair(name, (0.2, 0.3), 0.1677, method="exact",
                                                **_small(M))))
        saddle = np.array(_rho_a(jr.reading_pair(name, (0.2, 0.3), 0.1677, **_small(M))))
        gaps.append(np.abs(exact - saddle).max())
    assert gaps[1] < gaps[0] or gaps[1] < 1e-3
    assert gaps[1] < 0.05


def test_equal_heights_on_average_are_equal_heights_per_microstate_in_a_large_cell():
    """The multiplier and the constraint agree at M = 6000 to O(1/M) (ensemble
    equivalence): the paper's insistence on every microstate changes no mean here."""
    average = _rho_a(jr.reading_pair("mean-height", (0.2, 0.3), 0.1677))
    each = _rho_a(jr.reading_pair("equal-height", (0.2, 0.3), 0.1677))
    assert average == pytest.approx(each, abs=2e-3)
    r = jr.reading_pair("mean-height", (0.2, 0.3), 0.1677)
    assert r.halves["1"].height == pytest.approx(r.halves["2"].height, abs=1e-6)


def test_a_row_split_keeps_the_whole_row_and_equal_heights():
    r = jr.reading_pair("row-split", (0.2, 0.3), 0.1677)
    one, two = r.halves["1"], r.halves["2"]
    assert one.grains + two.grains == pytest.approx(6000)
    assert one.grains_per_row + two.grains_per_row == pytest.approx(69.0)
    assert one.length == two.length == 34.5
    assert one.height == pytest.approx(two.height, abs=1e-9)
    assert one.grains < 3000            # the narrow half gives room to the wide one


def test_a_free_interface_runs_to_the_edge_of_the_cell():
    """Row-canonical halves have weights linear in their length: the maximum over the
    interface is at an end (the finding of docs/coupled_reading.md)."""
    r = jr.reading_pair("free-interface", (0.2, 0.3), 0.1677)
    assert min(r.halves["1"].grains, r.halves["2"].grains) < 0.01 * 6000


def test_the_effective_ratio_of_equal_c_is_one():
    X = 0.1677
    narrow = _rho_a(CoupledEnsemble(0.2, 0.3, coupling="equal-c", method="saddle")
                    .compute(X=X).results)[0]
    assert jr.effective_ratio((0.2, 0.3), X, narrow) == pytest.approx(1.0, abs=1e-4)


def test_the_points_file_is_read_and_a_bad_line_is_named(tmp_path):
    points = rc.read_coupled_points()
    assert [(p.deltas, p.S) for p in points][:2] == [((0.2, 0.3), 100), ((0.2, 0.3), 300)]
    assert points[0].rho_a == (0.582, 0.534) and points[2].rho_a is None
    bad = tmp_path / "points.txt"
    bad.write_text("0.2 0.3 100 0.1677 0.582\n")
    with pytest.raises(ValueError, match="points.txt:1: expected"):
        rc.read_coupled_points(bad)
    bad.write_text("# header\n0.2 0.3 100 x 0.5 0.5\n")
    with pytest.raises(ValueError, match="points.txt:2: not a number"):
        rc.read_coupled_points(bad)


def test_a_reading_needs_what_it_reads():
    with pytest.raises(ValueError, match="unknown reading 'nope'"):
        jr.reading_pair("nope", (0.2, 0.3), 0.2)
    with pytest.raises(ValueError, match="needs the top's roughness"):
        jr.reading_pair("height-within-roughness", (0.2, 0.3), 0.2)
    with pytest.raises(ValueError, match="at most 60 grains a half"):
        jr.reading_pair("equal-height", (0.2, 0.3), 0.2, method="exact")


def test_the_readings_command_prints_its_table_and_names_bad_input(capsys):
    assert main(["readings", "--S", "100", "--reading", "equal-height", "equal-c",
                 "--quiet", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = {(r["reading"], tuple(r["deltas"])): r for r in out["rows"]}
    assert rows["equal-c", (0.2, 0.3)]["rho_a"][0] == pytest.approx(
        rows["equal-c", (0.2, 0.3)]["rho_a"][1], abs=1e-6)
    assert rows["equal-height", (0.2, 0.3)]["paper"] == [0.582, 0.534]
    assert main(["readings", "--reading", "bogus"]) == 2
    assert "--reading: unknown 'bogus'" in capsys.readouterr().err
    assert main(["readings", "--S", "7"]) == 2
    assert "--S: no coupled cell at S = 7" in capsys.readouterr().err


def test_the_papers_pairs_lie_on_one_tilt_of_equal_c_each():
    """docs/coupled_reading.md: fitted to the narrow half, the tilt r of
    sum n^1 c = r sum n^2 c gives the wide half of each published pair within 0.003."""
    for point in rc.read_coupled_points()[:2]:
        r = jr.effective_ratio(point.deltas, point.X, point.rho_a[0])
        narrow, wide = jr.ratio_pair(point.deltas, point.X, r)
        assert narrow == pytest.approx(point.rho_a[0], abs=1e-5)
        assert wide == pytest.approx(point.rho_a[1], abs=3e-3)
        assert 1.0 < r < 1.03          # within 3 % of equal-c, far from equal height's 2.29


def test_the_readings_figure_is_written(tmp_path, capsys):
    png = tmp_path / "readings.png"
    assert main(["readings", "--S", "300", "--reading", "equal-c", "independent",
                 "--quiet", "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    assert f"plot: {png}" in capsys.readouterr().out
