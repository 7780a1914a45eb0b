"""tapcell.stats: means and errors over realisations against hand-worked values, and the
NaN that strict JSON writes as null, read back."""

import math

import numpy as np
import pytest

from tapcell.files import strict_json
from tapcell.stats import (bootstrap_means, mean_and_error, nan_for_null, resampling_stream,
                           slope, spread, summary)


def test_mean_and_error_leave_out_nan_and_need_two_values():
    mean, err = mean_and_error([[1.0, 2.0], [3.0, math.nan], [5.0, math.nan]])
    assert mean.tolist() == [3.0, 2.0]
    assert err[0] == pytest.approx(2.0 / math.sqrt(3))     # sd 2 over 3 values
    assert math.isnan(err[1])                               # one value: no error
    assert summary([7.0])["realisations"] == 1 and math.isnan(summary([7.0])["stderr"])
    # a NaN beside two or more values: left out of the deviations too
    mean, err = mean_and_error([[1.0, 2.0], [3.0, math.nan], [5.0, 4.0]])
    assert mean.tolist() == [3.0, 3.0]
    assert err[1] == pytest.approx(1.0)                     # sd sqrt(2) over 2 values
    assert math.isnan(mean_and_error([math.nan, math.nan])[0])


def test_a_slope_is_the_least_squares_one_and_needs_two_distinct_x():
    assert slope([1, 2, 4], [3, 5, 9]) == pytest.approx(2.0)
    assert slope([0, 1], [7, 4]) == pytest.approx(-3.0)     # two points are enough
    x = np.array([0.0, 1.0, 2.0, 3.0, 5.0])
    y = np.array([1.0, 2.5, 2.0, 4.5, 7.0])
    assert slope(x, y) == pytest.approx(np.polyfit(x, y, 1)[0])
    assert slope(x, y) == pytest.approx(17.6 / 14.8)                 # by hand, not whole
    assert slope(x + 10.0, y - 3.0) == pytest.approx(slope(x, y))   # offsets do not count
    for bad_x, bad_y in (([2, 2], [1, 3]), ([1], [1]), ([], [])):
        with pytest.raises(ValueError, match="two distinct x"):
            slope(bad_x, bad_y)


def test_bootstrap_resamples_the_realisations_uniformly():
    values = np.array([1.0, 0.0, 0.0, 0.0])
    means = bootstrap_means(values, 40000, np.random.default_rng(15485863))
    assert means.shape == (40000,)
    # each pick is one of the 4 values with probability 1/4: mean 0.25, sd 0.2165 / 200
    assert means.mean() == pytest.approx(0.25, abs=0.005)
    assert set(np.round(means * 4).astype(int)) <= {0, 1, 2, 3, 4}


def test_each_cell_and_window_resamples_from_its_own_stream():
    """The same seed and keys give the same draws (a window as a number or as JSON's text);
    another cell, window or seed gives others, and the draws of one stream do not depend
    on how many were drawn from another."""
    def draws(seed, *keys):
        return resampling_stream(seed, *keys).integers(0, 2**62, size=4).tolist()
    one = draws(15485863, "pure_0.2", 100)
    assert draws(15485863, "pure_0.2", "100") == one
    assert len({tuple(d) for d in (one, draws(15485863, "pure_0.3", 100),
                                   draws(15485863, "pure_0.2", 300),
                                   draws(32452843, "pure_0.2", 100))}) == 4
    other = resampling_stream(15485863, "pure_0.3", 100)
    other.integers(0, 10, size=1000)
    assert draws(15485863, "pure_0.2", 100) == one


def test_a_spread_of_fewer_than_two_resamples_is_nan():
    assert math.isnan(spread([0.3])["stderr"]) and spread([0.3])["resamples"] == 1
    one = spread([0.3, math.nan])
    assert one["resamples"] == 1 and math.isnan(one["p16"]) and math.isnan(one["p84"])
    s = spread([[1.0, 2.0], [3.0, 4.0], [math.nan, 0.0]])      # the NaN row left out
    assert s["resamples"] == 2 and s["stderr"] == pytest.approx([math.sqrt(2)] * 2)


def test_nulls_come_back_as_nan_where_numbers_are():
    data = {"rho": {"mean": [0.5, None], "stderr": None, "realisations": 1},
            "fit": {"X": None, "stderr": None, "p16": None, "p84": 0.2},
            "prediction": {"rho": [[None, 0.1]], "stderr": None},
            "status": {"taps_done": None, "error": None},
            "top_difference": None, "top_difference_stderr": None}
    back = nan_for_null(data)
    assert math.isnan(back["rho"]["mean"][1]) and math.isnan(back["rho"]["stderr"])
    assert all(math.isnan(back["fit"][k]) for k in ("X", "stderr", "p16"))
    assert back["fit"]["p84"] == 0.2
    assert math.isnan(back["prediction"]["rho"][0][0])
    # a prediction without errors, a status without taps: None, as written
    assert back["prediction"]["stderr"] is None and back["status"]["taps_done"] is None
    assert back["status"]["error"] is None
    assert math.isnan(back["top_difference"]) and math.isnan(back["top_difference_stderr"])
    assert back["rho"]["realisations"] == 1


def test_strict_json_and_back_is_the_same_numbers():
    data = {"mean": np.array([0.25, np.nan]), "stderr": np.float64("nan"),
            "n": np.int64(3), "p16": [np.inf]}
    text = strict_json(data)
    assert "NaN" not in text and "Infinity" not in text
    back = nan_for_null(__import__("json").loads(text))
    assert back["mean"][0] == 0.25 and math.isnan(back["mean"][1])
    assert math.isnan(back["stderr"]) and back["n"] == 3 and math.isnan(back["p16"][0])


def test_a_spreads_percentiles_are_the_16th_and_84th_per_column():
    samples = np.arange(101.0)
    s = spread(samples)
    assert s["p16"] == 16.0 and s["p84"] == 84.0
    assert s["stderr"] == pytest.approx(np.std(samples, ddof=1))
    columns = np.column_stack([samples, 2.0 * samples, samples + 1.0])
    s = spread(columns)
    assert s["p16"] == [16.0, 32.0, 17.0] and s["p84"] == [84.0, 168.0, 85.0]
