"""A study's predictions: X of each pure cell fitted to the realisation mean of rho_a
with a bootstrap over realisations, and every coupling of each coupled cell at the X of
its pure cells, with the same resamples carried through (predictions)."""

from __future__ import annotations

import math

import numpy as np

from ..defaults import GRAINS, LENGTH, SEED
from ..dem.cell import Cell
from ..stats import bootstrap_means, resampling_stream, spread
from ..theory.edwards import fit_compactivity
from ..theory.joint_ensemble import COUPLINGS, joint_prediction_at
from .study_statistics import windows_of


def fit_or_nan(delta: float, rho_a: float, **model) -> float:
    """fit_compactivity, NaN where rho_a is out of the model's reach."""
    try:
        return fit_compactivity(delta, float(rho_a), **model)
    except ValueError:        # FitError is one
        return float("nan")


def fit_each(delta: float, values, jobs: int = 1, **model) -> np.ndarray:
    """fit_or_nan of every value.  A bootstrap over a few realisations draws the same
    means again and again (2 realisations give 3 distinct ones): each distinct mean is
    fitted once (once_each), in jobs worker processes when jobs > 1."""
    def compute_all(distinct):
        return map_jobs(_fit_of, [(delta, float(v), model) for v in distinct], jobs)
    return np.array(once_each(values, compute_all), dtype=float)


def _fit_of(job):
    delta, rho_a, model = job
    return fit_or_nan(delta, rho_a, **model)


def map_jobs(function, todo: list, jobs: int = 1) -> list:
    """[function(job) for job in todo], in jobs worker processes when jobs > 1 and there
    is more than one job: the same results in the same order for any jobs."""
    if jobs > 1 and len(todo) > 1:
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(max_workers=min(jobs, len(todo))) as pool:
            return list(pool.map(function, todo))
    return [function(job) for job in todo]


def once_each(items, compute_all) -> list:
    """compute_all(distinct items) -> their results, spread back over items: each
    distinct item (a number or a tuple of numbers, to 1e-12) is computed once."""
    def key(item):
        return tuple(round(float(v), 12) for v in np.atleast_1d(item))
    distinct = {}
    for item in items:
        distinct.setdefault(key(item), item)
    result = dict(zip(distinct, compute_all(list(distinct.values()))))
    return [result[key(item)] for item in items]


def predictions(runs: list[dict], pure: list[float], coupled: list, resamples: int = 50,
                seed: int = SEED, M: int = GRAINS, L: float = LENGTH, model: str = "paper",
                couplings=None, jobs: int = 1, method: str = "fast",
                resample_method: str = "saddle") -> dict:
    """Per window: X of each pure cell fitted to the realisation mean of rho_a, with a
    bootstrap over realisations; for each coupled cell every coupling at the X of its
    pure cells (joint_prediction_at), with the same bootstrap resamples carried
    through: each distinct pair of X once, in jobs processes (the same numbers for any
    jobs).  The central prediction uses `method`, the resamples `resample_method`
    (CoupledEnsemble's; the saddle point is milliseconds, and its offset from the
    histogram sums, under 1e-3 in rho at M = 6000, cancels in the spread)."""
    couplings = list(couplings or COUPLINGS)
    ok = [r for r in runs if r.get("status") == "ok"]
    rho_a = {}           # delta -> window -> per-realisation rho_a
    for delta in pure:
        name = Cell.pure(delta).name
        per_run = [r["stats"] for r in ok if r["cell"] == name]
        if not per_run:
            continue
        rho_a[delta] = {S: np.array([s[S]["rho"][0] for s in per_run if S in s])
                        for S in windows_of([{"stats": s} for s in per_run])}
    out = {"pure": {}, "coupled": {}}
    fits = {}            # delta -> window -> (X of the mean rho_a, X of each resample)
    for delta, per_window in rho_a.items():
        entry = {}
        for S, values in per_window.items():
            rng = resampling_stream(seed, Cell.pure(delta).name, S)
            mean, boot = np.nanmean(values), bootstrap_means(values, resamples, rng)
            X_boot = fit_each(delta, boot, jobs=jobs, M=M, L=L, model=model)
            X = fit_or_nan(delta, mean, M=M, L=L, model=model)
            fits.setdefault(delta, {})[S] = (X, X_boot)
            entry[S] = {"X": X, **spread(X_boot)}
        out["pure"][Cell.pure(delta).name] = entry

    model_args = dict(M=M, L=L, model=model, couplings=tuple(couplings))
    for d1, d2 in coupled:
        name = Cell.coupled(d1, d2).name
        if d1 not in fits or d2 not in fits:
            out["coupled"][name] = {"error": f"needs the pure cells {d1:g} and {d2:g}"}
            continue
        entry = {}
        for S in fits[d1]:
            if S not in fits[d2]:
                continue
            (X1, boot1), (X2, boot2) = fits[d1][S], fits[d2][S]
            central = joint_at(d1, X1, d2, X2, method=method, **model_args)
            resampled = predict_each(d1, d2, list(zip(boot1, boot2)), jobs=jobs,
                                     method=resample_method, **model_args)
            w = {"X": 0.5 * (X1 + X2), "X_spread": spread([0.5 * (a + b) for a, b in
                                                          zip(boot1, boot2)]),
                 "couplings": {}}
            for coupling in couplings:
                c = {}
                for quantity in PREDICTED:
                    value = central[coupling][quantity]
                    err = spread(np.array([r[coupling][quantity] for r in resampled]))["stderr"]
                    c[quantity] = {"1": value[0].tolist(), "2": value[1].tolist()}
                    c[quantity + "_stderr"] = ({"1": err[0], "2": err[1]}
                                               if isinstance(err, list) else None)
                c["stderr"] = c.pop("rho_stderr")        # the rho_i errors, as read before
                # the wide minus narrow top, with the spread of the difference itself
                # (the two tops move together)
                top = central[coupling]["top"]
                c["top_difference"] = float(top[1] - top[0])
                c["top_difference_stderr"] = spread(np.array(
                    [r[coupling]["top"][1] - r[coupling]["top"][0] for r in resampled]))["stderr"]
                w["couplings"][coupling] = c
            entry[S] = w
        out["coupled"][name] = entry
    return out


#: what a coupling predicts per half, as study.predictions carries it
PREDICTED = ("rho", "area", "grains", "grains_per_half_row", "top")


def joint_at(d1: float, X1: float, d2: float, X2: float, couplings, method: str = "fast",
             **model) -> dict:
    """Per coupling, of joint_prediction_at: "rho" and "area" (<A_i> / d_p^2) (half,
    group), "grains", "grains_per_half_row" and "top" (half,) arrays; NaN where an X is
    NaN (a failed fit) or a coupling has no answer."""
    nan = {c: {"rho": np.full((2, 5), np.nan), "area": np.full((2, 5), np.nan),
               "grains": np.full(2, np.nan),
               "grains_per_half_row": np.full(2, np.nan), "top": np.full(2, np.nan)}
           for c in couplings}
    if not (math.isfinite(X1) and math.isfinite(X2)):
        return nan
    out = {}
    for coupling in couplings:
        try:
            res = joint_prediction_at(d1, X1, d2, X2, couplings=[coupling], method=method,
                                      **model).couplings[coupling]
        except (ArithmeticError, ValueError):
            out[coupling] = nan[coupling]
            continue
        halves = (res.halves["1"], res.halves["2"])
        out[coupling] = {"rho": np.array([h.rho for h in halves]),
                         "area": np.array([h.mean_areas for h in halves]),
                         "grains": np.array([h.grains for h in halves]),
                         "grains_per_half_row": np.array([h.grains_per_half_row
                                                          for h in halves]),
                         "top": np.array([h.top for h in halves])}
    return out


def _joint_at_of(job):
    d1, X1, d2, X2, model = job
    return joint_at(d1, X1, d2, X2, **model)


def predict_each(d1: float, d2: float, pairs, jobs: int = 1, **model) -> list:
    """joint_at of every (X1, X2) pair.  As fit_each, a bootstrap over a few
    realisations draws the same pair again and again: each distinct pair is predicted
    once (once_each), in jobs worker processes when jobs > 1."""
    def compute_all(distinct):
        return map_jobs(_joint_at_of, [(d1, float(a), d2, float(b), model)
                                       for a, b in distinct], jobs)
    return once_each([(float(a), float(b)) for a, b in pairs], compute_all)
