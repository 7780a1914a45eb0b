"""Means with standard errors and bootstrap resampling: the statistics shared by the
windows of one run and the realisations of a study."""

from __future__ import annotations

import math
import zlib

import numpy as np


def mean_and_error(values) -> tuple[np.ndarray, np.ndarray]:
    """Mean over axis 0 (realisations, or the taps of a window) and its standard error
    std/sqrt(R), NaNs left out (a group absent in a tap has no area); the error is NaN
    with fewer than two values."""
    values = np.asarray(values, dtype=float)
    count = np.isfinite(values).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.nansum(values, axis=0) / count
        dev = np.where(np.isfinite(values), values - mean, 0.0)
        err = np.sqrt((dev**2).sum(axis=0) / (count - 1) / count)
    return (np.where(count > 0, mean, np.nan), np.where(count > 1, err, np.nan))


def summary(values) -> dict:
    """Mean, standard error and count of values over axis 0, as plain JSON numbers."""
    mean, err = mean_and_error(values)
    return {"mean": np.atleast_1d(mean).tolist() if np.ndim(mean) else float(mean),
            "stderr": np.atleast_1d(err).tolist() if np.ndim(err) else float(err),
            "realisations": int(np.asarray(values).shape[0])}


def resampling_stream(seed: int, *keys) -> np.random.Generator:
    """The random stream of one resampling, named by its keys (a cell's name, a window):
    its own for each, so that the draws of one cell's bootstrap do not move when another
    cell gets a realisation.  A key is read as its text, so the window 100 and "100"
    (JSON's key) are one stream."""
    words = [zlib.crc32(str(key).encode()) for key in keys]
    return np.random.default_rng(np.random.SeedSequence([int(seed), *words]))


def bootstrap_means(values, resamples: int, rng) -> np.ndarray:
    """Means over realisations (axis 0) of `resamples` resamplings with replacement."""
    values = np.asarray(values, dtype=float)
    picks = rng.integers(0, len(values), size=(resamples, len(values)))
    return np.nanmean(values[picks], axis=1)


def spread(samples) -> dict:
    """Standard deviation and 16-84 % percentiles of bootstrap samples (axis 0), those
    with a NaN left out; NaN with fewer than two."""
    samples = np.asarray(samples, dtype=float)
    ok = samples[np.all(np.isfinite(samples.reshape(len(samples), -1)), axis=1)] \
        if samples.ndim > 1 else samples[np.isfinite(samples)]
    if len(ok) < 2:
        return {"stderr": float("nan"), "p16": float("nan"), "p84": float("nan"),
                "resamples": int(len(ok))}
    return {"stderr": np.std(ok, axis=0, ddof=1).tolist(),
            "p16": np.percentile(ok, 16, axis=0).tolist(),
            "p84": np.percentile(ok, 84, axis=0).tolist(), "resamples": int(len(ok))}


def slope(x, y) -> float:
    """The least-squares slope dy/dx of the points (x, y)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) < 2 or np.ptp(x) == 0:
        raise ValueError("a slope needs at least two distinct x")
    dx = x - x.mean()
    return float(dx @ (y - y.mean()) / (dx @ dx))


# The number keys of stats.summary and stats.spread, and of the fits and predictions:
# a null there is a NaN written as strict JSON has it.
NUMBER_KEYS = frozenset({"mean", "p16", "p84", "X", "top_difference",
                         "top_difference_stderr"})


def nan_for_null(value):
    """A study JSON as the package made it: strict JSON writes NaN as null
    (files.strict_json), read back as NaN in every list of numbers and under the
    number keys; "stderr" too where it sits beside a mean or percentiles (in a
    prediction, a null "stderr" is a prediction without errors, and stays None)."""
    if isinstance(value, list):
        return [math.nan if v is None else nan_for_null(v) for v in value]
    if isinstance(value, dict):
        numbers = NUMBER_KEYS | ({"stderr"} if {"mean", "p16"} & set(value) else set())
        return {k: math.nan if v is None and k in numbers else nan_for_null(v)
                for k, v in value.items()}
    return value
