"""The study page's table against the paper (tapcell.pipeline.paper_study_compare): the
paper's published numbers beside ours, and the difference counted in our errors."""

import math

import pytest

from tapcell.pipeline.paper_study_compare import comparison_lines, comparisons, sigmas


def _result():
    """Pure 0.2 at S = 100 and 300 (the paper has both), pure 0.25 at 100 (the paper has
    none), one realisation of pure 0.3 at 100, and the coupled 0.2 | 0.3 at 100 (the
    paper's joint calculation: 0.582 | 0.534 at X = 0.1677)."""
    def pure(R, rho_a, err, X, X_err):
        return {"realisations": R, "rho": {"a": rho_a}, "rho_err": {"a": err}, "X": X,
                "X_err": X_err}
    return {"pure": {"0.2": {100: pure(4, 0.555, 0.005, 0.1, 0.002),
                             300: pure(3, 0.540, 0.020, 0.1007, 0.0034)},
                     "0.25": {100: pure(4, 0.539, 0.006, 0.1657, 0.0022)},
                     "0.3": {100: pure(1, 0.560, math.nan, 0.24, math.nan)}},
            "coupled": {"0.2|0.3": {100: {
                "realisations": 3, "measured": {"1": {"a": 0.587}, "2": {"a": 0.547}},
                "measured_err": {"1": {"a": 0.007}, "2": {"a": 0.006}}, "X": 0.1725,
                "X_err": 0.0011}}}}


def test_each_cell_and_half_at_each_S_beside_the_papers_numbers():
    rows = {(r.cell, r.S): r for r in comparisons(_result())}
    assert list(rows) == [("pure 0.2", 100), ("pure 0.2", 300), ("pure 0.25", 100),
                          ("pure 0.3", 100), ("0.2|0.3 narrow", 100), ("0.2|0.3 wide", 100)]
    # data/paper_dem_triples.txt: delta 0.2 at S = 100 has X 0.0996, rho_a 0.545
    r = rows["pure 0.2", 100]
    assert (r.paper_rho_a, r.paper_X) == (0.545, 0.0996)
    assert r.rho_a_sigmas == pytest.approx((0.555 - 0.545) / 0.005)
    assert r.X_sigmas == pytest.approx((0.1 - 0.0996) / 0.002)
    assert rows["pure 0.2", 300].paper_rho_a == 0.550
    assert rows["pure 0.25", 100].paper_rho_a is None and rows["pure 0.25", 100].rho_a_sigmas is None
    # one realisation: no error to count the difference in
    assert rows["pure 0.3", 100].paper_rho_a == 0.565 and rows["pure 0.3", 100].rho_a_sigmas is None
    narrow, wide = rows["0.2|0.3 narrow", 100], rows["0.2|0.3 wide", 100]
    assert (narrow.paper_rho_a, wide.paper_rho_a) == (0.582, 0.534)
    assert narrow.paper_X == wide.paper_X == 0.1677
    assert narrow.paper_source == "joint calculation"
    assert wide.rho_a_sigmas == pytest.approx((0.547 - 0.534) / 0.006)


def test_the_experiments_coupled_cell_has_no_paper_dem_numbers():
    """data/paper_coupled.txt gives X = 0.1749 for 0.25 | 0.35 at S = 100: the paper's
    experiment, not its DEM."""
    result = _result()
    result["coupled"]["0.25|0.35"] = result["coupled"].pop("0.2|0.3")
    rows = comparisons(result)
    assert [r.cell for r in rows[-2:]] == ["0.25|0.35 narrow", "0.25|0.35 wide"]
    assert all(r.paper_X is None and r.paper_rho_a is None for r in rows[-2:])


def test_the_table_marks_what_the_paper_does_not_give():
    lines = comparison_lines(comparisons(_result()))
    text = "\n".join(lines)
    assert "| pure 0.2 | 100 | 4 | 0.545 | 0.555 ± 0.005 | +2.0 | 0.0996 | 0.1000 ± 0.0020 " \
           "| +0.2 |" in text
    assert "| pure 0.25 | 100 | 4 | — | 0.539 ± 0.006 | — | — |" in text
    assert "| pure 0.3 | 100 | 1 | 0.565 | 0.560 | — | 0.2355 | 0.2400 | — |" in text
    # the coupled halves' paper values are its calculation, marked as such
    assert "| 0.2|0.3 narrow | 100 | 3 | 0.582* | 0.587 ± 0.007 | +0.7 |" in text
    assert "joint calculation" in lines[-1]


@pytest.mark.parametrize("ours, err, paper, expected", [
    (0.6, 0.01, 0.55, 5.0), (0.5, 0.01, 0.55, -5.0), (0.6, 0.0, 0.55, None),
    (0.6, math.nan, 0.55, None), (math.nan, 0.01, 0.55, None), (0.6, 0.01, None, None)])
def test_a_difference_in_errors_needs_a_paper_value_and_an_error(ours, err, paper, expected):
    got = sigmas(ours, err, paper)
    assert got == (pytest.approx(expected) if expected is not None else None)


def test_the_papers_published_points_by_cell():
    from tapcell.pipeline.paper_study_compare import paper_rho_a
    points = paper_rho_a()
    assert points["pure 0.3"] == [(100, 0.565), (300, 0.628), (600, 0.674)]
    assert points["0.2|0.3 narrow"] == [(100, 0.582), (300, 0.614)]
    assert points["0.2|0.3 wide"] == [(100, 0.534), (300, 0.592)]
    assert not any(cell.startswith("0.25|0.35") for cell in points)    # the experiment's
