"""Ensembles of DEM realisations (the workflow in workflow/Snakefile): per-run
statistics, their aggregation over realisations with standard errors, the compactivity
fits and the coupled predictions with bootstrap errors over realisations.

Pure functions of plain data (dicts and lists, as stored in the workflow's JSON
files), so that they can be tested on synthetic realisations.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .configurations import GROUPS


def run_statistics(folder: Path, windows, window: int) -> dict:
    """One run's per-window means: rho, A (d_p^2, NaN where a group is absent) and the
    height; the coupled cell per half.  windows: the taps S that end a window."""
    from .experiment import measure
    out = {}
    for S in windows:
        m = measure(Path(folder), int(S), int(window))
        entry = {"height": m.height}
        if m.kind == "pure":
            entry.update(rho=m.rho.tolist(), area=m.area.tolist())
        else:
            entry["halves"] = {k: {"rho": h.rho.tolist(), "area": h.area.tolist()}
                               for k, h in m.halves.items()}
        out[str(S)] = entry
    return out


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


def _summary(values) -> dict:
    mean, err = mean_and_error(values)
    return {"mean": np.atleast_1d(mean).tolist() if np.ndim(mean) else float(mean),
            "stderr": np.atleast_1d(err).tolist() if np.ndim(err) else float(err),
            "realisations": int(np.asarray(values).shape[0])}


def aggregate(runs: list[dict]) -> dict:
    """runs: [{"cell", "seed", "status", "stats": run_statistics(...)}, ...].
    Per cell and window: mean and standard error of rho_i, <A_i> and the height over
    the realisations that finished; failed runs are listed, not averaged."""
    cells = {}
    for run in runs:
        cell = cells.setdefault(run["cell"], {"runs": [], "failed": []})
        if run.get("status") != "ok":
            cell["failed"].append({k: run.get(k) for k in ("seed", "error", "log", "log_tail")})
        else:
            cell["runs"].append(run)
    out = {}
    for name, cell in cells.items():
        entry = {"seeds": [r["seed"] for r in cell["runs"]], "failed": cell["failed"],
                 "windows": {}}
        if cell["runs"]:
            for S in cell["runs"][0]["stats"]:
                stats = [r["stats"][S] for r in cell["runs"]]
                w = {"height": _summary([s["height"] for s in stats])}
                if "halves" in stats[0]:
                    w["halves"] = {k: {"rho": _summary([s["halves"][k]["rho"] for s in stats]),
                                       "area": _summary([s["halves"][k]["area"] for s in stats])}
                                   for k in stats[0]["halves"]}
                else:
                    w["rho"] = _summary([s["rho"] for s in stats])
                    w["area"] = _summary([s["area"] for s in stats])
                entry["windows"][S] = w
        out[name] = entry
    return out


def bootstrap_means(values, resamples: int, rng) -> np.ndarray:
    """Means over realisations (axis 0) of `resamples` resamplings with replacement."""
    values = np.asarray(values, dtype=float)
    picks = rng.integers(0, len(values), size=(resamples, len(values)))
    return np.nanmean(values[picks], axis=1)


def _spread(samples) -> dict:
    samples = np.asarray(samples, dtype=float)
    ok = samples[np.all(np.isfinite(samples.reshape(len(samples), -1)), axis=1)] \
        if samples.ndim > 1 else samples[np.isfinite(samples)]
    if len(ok) < 2:
        return {"stderr": float("nan"), "p16": float("nan"), "p84": float("nan"),
                "resamples": int(len(ok))}
    return {"stderr": np.std(ok, axis=0, ddof=1).tolist(),
            "p16": np.percentile(ok, 16, axis=0).tolist(),
            "p84": np.percentile(ok, 84, axis=0).tolist(), "resamples": int(len(ok))}


def fit_or_nan(delta: float, rho_a: float, **model) -> float:
    from .edwards import FitError, fit_compactivity
    try:
        return fit_compactivity(delta, float(rho_a), **model)
    except (FitError, ValueError):
        return float("nan")


def predictions(runs: list[dict], pure: list[float], coupled: list, resamples: int = 50,
                seed: int = 15485863, M: int = 6000, L: float = 69, model: str = "paper",
                couplings=None) -> dict:
    """Per window: X of each pure cell fitted to the realisation mean of rho_a, with a
    bootstrap over realisations; for each coupled cell the joint ensemble at the mean
    of its halves' X, with the bootstrap of those fits carried through."""
    from .coupled import COUPLINGS, CoupledEnsemble
    couplings = list(couplings or COUPLINGS)
    rng = np.random.default_rng(seed)
    ok = [r for r in runs if r.get("status") == "ok"]
    rho_a = {}           # delta -> window -> per-realisation rho_a
    for delta in pure:
        name = f"pure_{delta:g}"
        per_run = [r["stats"] for r in ok if r["cell"] == name]
        if not per_run:
            continue
        rho_a[delta] = {S: np.array([s[S]["rho"][0] for s in per_run]) for S in per_run[0]}
    out = {"pure": {}, "coupled": {}}
    fits = {}            # delta -> window -> (X, bootstrap X)
    for delta, per_window in rho_a.items():
        entry = {}
        for S, values in per_window.items():
            X = fit_or_nan(delta, np.nanmean(values), M=M, L=L, model=model)
            boot = np.array([fit_or_nan(delta, v, M=M, L=L, model=model)
                             for v in bootstrap_means(values, resamples, rng)])
            fits.setdefault(delta, {})[S] = (X, boot)
            entry[S] = {"X": X, **_spread(boot)}
        out["pure"][f"pure_{delta:g}"] = entry
    for d1, d2 in coupled:
        name = f"coupled_{d1:g}_{d2:g}"
        if d1 not in fits or d2 not in fits:
            out["coupled"][name] = {"error": f"needs the pure cells {d1:g} and {d2:g}"}
            continue
        entry = {}
        for S in fits[d1]:
            if S not in fits[d2]:
                continue
            X = 0.5 * (fits[d1][S][0] + fits[d2][S][0])
            X_boot = 0.5 * (fits[d1][S][1] + fits[d2][S][1])
            w = {"X": X, "X_spread": _spread(X_boot), "couplings": {}}
            for coupling in couplings:
                def rho_pair(x):
                    if not (np.isfinite(x) and x > 0):
                        return np.full((2, 5), np.nan)
                    res = CoupledEnsemble(d1, d2, M=M, L=L, model=model,
                                          coupling=coupling).compute(x).results
                    return np.array([res.halves["1"].rho, res.halves["2"].rho])
                central = rho_pair(X)
                boot = np.array([rho_pair(x) for x in X_boot])
                spread = _spread(boot)
                w["couplings"][coupling] = {
                    "rho": {"1": central[0].tolist(), "2": central[1].tolist()},
                    "stderr": ({"1": spread["stderr"][0], "2": spread["stderr"][1]}
                               if isinstance(spread["stderr"], list) else None)}
            entry[S] = w
        out["coupled"][name] = entry
    return out


def report_lines(config: dict, agg: dict, pred: dict) -> list[str]:
    """The study's Markdown report: every cell's means with standard errors, the
    fits and the coupled predictions with bootstrap errors, failed runs."""
    def pm(mean, err):
        return " | ".join(f"{m:.4f} ± {e:.4f}" if np.isfinite(e) else f"{m:.4f}"
                          for m, e in zip(mean, err))
    lines = [f"# Study {config.get('study', '')}", "",
             f"{config['grains']} grains, {config['taps']} taps, energy "
             f"{config.get('energy', 3)} m g d_p, {len(config['seeds'])} realisations per cell; "
             f"means over realisations ± standard error; X and predictions ± bootstrap "
             f"standard error over realisations ({config.get('bootstrap', 50)} resamples).", ""]
    header = "| cell | half | " + " | ".join(f"rho_{g}" for g in GROUPS) + " | height (d_p) |"
    for S in map(str, config["windows"]):
        lines += [f"## Taps {int(S) - config['window'] + 1}..{S}", "", header,
                  "|---|---|" + "---|" * (len(GROUPS) + 1)]
        for name, cell in agg.items():
            w = cell["windows"].get(S)
            if w is None:
                continue
            h = w["height"]
            height = f"{h['mean']:.3f} ± {h['stderr']:.3f}"
            if "halves" in w:
                for k, half in w["halves"].items():
                    lines.append(f"| {name} | {k} | {pm(half['rho']['mean'], half['rho']['stderr'])}"
                                 f" | {height} |")
            else:
                lines.append(f"| {name} | | {pm(w['rho']['mean'], w['rho']['stderr'])} | {height} |")
        lines.append("")
        for name, fits in pred["pure"].items():
            f = fits.get(S)
            if f:
                lines.append(f"- {name}: X = {f['X']:.5g} ± {f['stderr']:.2g} "
                             f"(16-84 %: {f['p16']:.4g}..{f['p84']:.4g})")
        for name, entry in pred["coupled"].items():
            w = entry.get(S) if isinstance(entry, dict) else None
            if not w:
                if "error" in entry:
                    lines.append(f"- {name}: {entry['error']}")
                continue
            lines.append(f"- {name}: mean X = {w['X']:.5g}")
            for coupling, c in w["couplings"].items():
                for k in ("1", "2"):
                    err = c["stderr"][k] if c["stderr"] else [math.nan] * 5
                    lines.append(f"  - {coupling}, half {k}: {pm(c['rho'][k], err)}")
        lines.append("")
    failed = [(name, f) for name, cell in agg.items() for f in cell["failed"]]
    lines.append("## Failed runs" if failed else "No run failed.")
    for name, f in failed:
        lines += ["", f"- {name}, seed {f['seed']}: {f['error']} (log: {f['log']})", "",
                  "```", *(f.get("log_tail") or []), "```"]
    lines.append("")
    return lines


def plot_study(path, config: dict, agg: dict, pred: dict) -> None:
    """rho_i against <A_i> per cell (and half) for the last window, with error bars
    over realisations; the coupled halves' Edwards predictions (bootstrap errors) are
    drawn at the measured <A_i>."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    S = str(config["windows"][-1])
    panels = []
    for name, cell in agg.items():
        w = cell["windows"].get(S)
        if w is None:
            continue
        if "halves" in w:
            for k, half in w["halves"].items():
                panels.append((f"{name}, half {k}", half, name, k))
        else:
            panels.append((name, w, None, None))
    if not panels:
        return
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.3), dpi=110,
                             squeeze=False)
    for ax, (title, w, coupled_name, half) in zip(axes[0], panels):
        ax.errorbar(w["area"]["mean"], w["rho"]["mean"], xerr=w["area"]["stderr"],
                    yerr=w["rho"]["stderr"], fmt="o", color="#1f77b4", label="DEM")
        if coupled_name and S in pred["coupled"].get(coupled_name, {}):
            for coupling, c in pred["coupled"][coupled_name][S]["couplings"].items():
                err = c["stderr"][half] if c["stderr"] else None
                ax.errorbar(w["area"]["mean"], c["rho"][half], yerr=err, fmt="s", mfc="none",
                            ms=5, label=coupling)
        ax.set_title(title, fontsize=8)
        ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
        ax.set_ylabel(r"$\rho_i$")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
