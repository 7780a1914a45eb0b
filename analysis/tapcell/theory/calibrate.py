"""Calibration of the model conventions on measured (delta, X, rho_a) triples.

The paper's text read literally (preset `text`) does not give its own published
compactivities; `calibrate` fits the row-sum power s and the volume factor lambda
(with p = 3 and G = M) by least squares to triples, and `paper` is the result for
the paper's DEM triples (data/paper_dem_triples.txt)."""

from __future__ import annotations

import json

import numpy as np
from scipy.optimize import least_squares

from ..defaults import GRAINS, LENGTH
from ..files import write_text_atomic
from .edwards import EdwardsEnsemble
from .model import Convention, check_delta


class DataFileError(ValueError):
    """A triples file that cannot be read."""


def paper_dem_values() -> dict:
    """The paper's published DEM values of the pure cells (data/paper_dem_triples.txt):
    {delta: {S: (X, rho_a)}}, delta written as in '0.2', S an int."""
    from importlib import resources
    with resources.as_file(resources.files("tapcell").joinpath(
            "data", "paper_dem_triples.txt")) as path:
        rows = read_triples(path, with_taps=True)
    values = {}
    for delta, X, rho, S in rows:
        values.setdefault(f"{delta:g}", {})[int(S)] = (float(X), float(rho))
    return values


def read_triples(path, with_taps: bool = False) -> np.ndarray:
    """(delta, X, rho_a) rows of a whitespace table; '#' starts a comment; a fourth
    column (the tap count S) is allowed, and returned as a fourth column with
    with_taps (NaN where a row has none)."""
    rows = []
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            text = line.split("#", 1)[0].strip()
            if not text:
                continue
            words = text.split()
            if len(words) not in (3, 4):
                raise DataFileError(f"{path}:{number}: expected 'delta X rho_a [S]', "
                                    f"got '{text}'")
            try:
                delta, X, rho = (float(w) for w in words[:3])
            except ValueError:
                raise DataFileError(f"{path}:{number}: not a number in '{text}'") from None
            try:
                check_delta(delta)
            except ValueError as err:
                raise DataFileError(f"{path}:{number}: {err}") from None
            if not X > 0:
                raise DataFileError(f"{path}:{number}: X must be > 0, got {X}")
            if not 0 < rho < 1:
                raise DataFileError(f"{path}:{number}: rho_a must be in (0, 1), got {rho}")
            if with_taps:
                try:
                    S = float(words[3]) if len(words) == 4 else float("nan")
                except ValueError:
                    raise DataFileError(f"{path}:{number}: not a tap count in '{text}'") from None
                rows.append((delta, X, rho, S))
            else:
                rows.append((delta, X, rho))
    if not rows:
        raise DataFileError(f"{path}: no data rows")
    return np.array(rows)


def convention_for(s: float, lam: float, name: str = "calibrated") -> Convention:
    return Convention(name, 3.0, float(s), "M", float(lam))


def model_rho_a(triples: np.ndarray, s: float, lam: float, M: int, L: float) -> np.ndarray:
    conv = convention_for(s, lam)
    return np.array([EdwardsEnsemble(d, M=M, L=L, model=conv).compute(X).rho[0]
                     for d, X, _ in triples])


START_S = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
START_LAMBDA = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)


def calibrate(triples: np.ndarray, M: int = GRAINS, L: float = LENGTH, start=None,
              progress=None) -> dict:
    """Least-squares (s, lambda) for the triples; returns the fit and its residuals.

    Without a start, the best point of a coarse (s, lambda) grid starts the fit.
    progress(text), when given, hears of every evaluation of the model."""
    triples = np.asarray(triples, dtype=float)
    distinct = len({tuple(row[:3]) for row in triples})
    if distinct < 2:
        # two parameters: fewer data than that fit anything exactly, and say nothing
        raise ValueError(f"calibrate fits 2 parameters (s, lambda) and needs at least 2 "
                         f"distinct 'delta X rho_a' triples, got {distinct}")

    evaluations = [0]

    def residuals(params):
        r = model_rho_a(triples, params[0], params[1], M, L) - triples[:, 2]
        evaluations[0] += 1
        if progress:
            progress(f"evaluation {evaluations[0]}: s = {params[0]:.5f}, lambda = "
                     f"{params[1]:.4f}, rms(rho_a) = {float(np.sqrt(np.mean(r**2))):.2e}")
        return r

    if start is None:
        grid = [(s, lam) for s in START_S for lam in START_LAMBDA]
        start = min(grid, key=lambda p: float(np.sum(residuals(p) ** 2)))

    fit = least_squares(residuals, x0=np.asarray(start, dtype=float),
                        x_scale=[1.0, 1.0], diff_step=1e-4, xtol=1e-10, ftol=1e-12)
    s, lam = fit.x
    final = residuals(fit.x)
    return {"p": 3.0, "s": float(s), "lambda": float(lam), "G": "M", "M": M, "L": L,
            "residuals": [float(r) for r in final],
            "rms": float(np.sqrt(np.mean(final**2))), "success": bool(fit.success)}


def write_preset(result: dict, path, source: str) -> None:
    data = {k: result[k] for k in ("p", "s", "G", "lambda")}
    data.update({"source": source, "rms_rho_a": result["rms"], "M": result["M"],
                 "L": result["L"]})
    # The model reads this preset: a half-written one would break every fit.
    write_text_atomic(path, json.dumps(data, indent=1) + "\n")
