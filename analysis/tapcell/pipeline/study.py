"""Ensembles of DEM realisations (the workflow in workflow/Snakefile): per-run
statistics, their aggregation over realisations with standard errors, the compactivity
fits and the coupled predictions with bootstrap errors over realisations.

Plain functions of plain data (dicts and lists, as stored in the workflow's JSON
files), so that they can be tested on synthetic realisations.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from ..defaults import GRAINS, LENGTH, SEED
from ..dem.cell import Cell
from ..dem.runner import check_deck_variable
from ..dem.runfolder import RunFolder, Window
from ..dem.windows import measure
from ..errors import TapcellError
from ..files import save_figure
from ..stats import bootstrap_means, mean_and_error, nan_for_null, spread, summary
from ..theory.configurations import GROUPS
from ..theory.edwards import fit_compactivity
from ..theory.joint_ensemble import COUPLINGS, joint_prediction_at
from ..theory.model import check_delta

__all__ = ["run_statistics", "aggregate", "predictions", "report_lines", "plot_study",
           "mean_and_error", "bootstrap_means"]


# A study config's keys, and those of a run group; anything else is a typo that would
# otherwise be ignored without a word.
CONFIG_KEYS = {"study", "out", "grains", "window", "ranks", "mpi", "deck", "bootstrap",
               "model", "runtime_minutes", "groups", "pure", "coupled", "taps", "windows",
               "seeds", "carry", "carry_every"}
GROUP_KEYS = ("pure", "coupled", "taps", "windows", "seeds")
# Deck variables a study sets itself, per run (tapcell dem's own).
STUDY_VARIABLES = ("taps", "out", "resume", "delta", "delta1", "delta2", "seed", "ngrains",
                   "overwrite", "restart_from", "restart_name", "restart_every")
MODELS = ("paper", "text")


def run_groups(config: dict) -> list[dict]:
    """The study's run groups: `groups` (each with its pure and coupled cells, taps,
    windows and seeds), or the top-level pure/coupled/taps/windows/seeds as one."""
    groups = config.get("groups") or [{k: config[k] for k in GROUP_KEYS if k in config}]
    if not isinstance(groups, list):
        raise ValueError("config: 'groups' must be a list of run groups")
    for k, group in enumerate(groups):
        if not isinstance(group, dict):
            raise ValueError(f"config: group {k + 1}: expected a mapping of {GROUP_KEYS}")
        for key in ("taps", "windows", "seeds"):
            if key not in group:
                raise ValueError(f"config: group {k + 1}: '{key}' is missing")
    return groups


def _whole(where: str, value, least: int) -> int:
    # bool is an int to Python, and "276; ..." or 2.5 must not become a count; a
    # number in words (snakemake's --config gives "[100]" as ['100']) is one
    if isinstance(value, str) and re.fullmatch(r"[0-9]+", value.strip()):
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f"config: {where} must be a whole number >= {least}, got {value!r}")
    return value


def _width(where: str, value) -> float:
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"config: {where} must be a number, got {value!r}")
    try:
        return check_delta(float(value))
    except ValueError as err:
        raise ValueError(f"config: {where}: {err}") from None


def _word(where: str, value) -> str:
    """A value that reaches a command line: one word (runner.check_deck_variable)."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"config: {where} must be a non-empty text, got {value!r}")
    try:
        return check_deck_variable(where, value)
    except ValueError:
        raise ValueError(f"config: {where} must be one word of letters, digits and "
                         f"_ . + - / : = , @ % ~, got {value!r}") from None


def _is_prime(n: int) -> bool:
    return n > 1 and all(n % d for d in range(2, math.isqrt(n) + 1))


def validate_config(cfg: dict) -> None:
    """A study's config (workflow/config/*.yaml) as the workflow needs it: every key
    known, every value of its type and in its range, before any job starts (values
    reach command lines: nothing may add words to them).  ValueError naming the key."""
    if not isinstance(cfg, dict):
        raise ValueError("config: expected a mapping of keys (out, grains, window, ...)")
    unknown = sorted(set(map(str, cfg)) - CONFIG_KEYS)
    if unknown:
        raise ValueError(f"config: unknown key '{unknown[0]}' (known: "
                         f"{', '.join(sorted(CONFIG_KEYS))})")
    for key in ("out", "grains", "window", "ranks"):
        if key not in cfg:
            raise ValueError(f"config: '{key}' is missing")
    _word("out", cfg["out"])
    if "study" in cfg:
        _word("study", cfg["study"])
    _whole("grains", cfg["grains"], 1)
    _whole("window", cfg["window"], 1)
    _whole("ranks", cfg["ranks"], 1)
    _word("mpi", cfg.get("mpi", "mpirun"))
    _whole("bootstrap", cfg.get("bootstrap", 50), 1)
    _whole("runtime_minutes", cfg.get("runtime_minutes", 60), 1)
    if ("carry" in cfg) != ("carry_every" in cfg):
        raise ValueError("config: 'carry' (the folder the runs are packed into) and "
                         "'carry_every' (taps) go together")
    if "carry" in cfg:
        _word("carry", cfg["carry"])
        _whole("carry_every", cfg["carry_every"], 1)
    if cfg.get("model", "paper") not in MODELS:
        raise ValueError(f"config: model must be one of {', '.join(MODELS)}, "
                         f"got {cfg.get('model')!r}")
    deck = cfg.get("deck") or {}
    if not isinstance(deck, dict):
        raise ValueError("config: deck must be a mapping of deck variables to values")
    for name, value in deck.items():
        if name in STUDY_VARIABLES:
            raise ValueError(f"config: deck: '{name}' is set by the study itself")
        try:
            check_deck_variable(name, value)
        except ValueError as err:
            raise ValueError(f"config: deck: {err}") from None
    for k, group in enumerate(run_groups(cfg)):
        where = f"group {k + 1}: " if cfg.get("groups") else ""
        unknown = sorted(set(map(str, group)) - set(GROUP_KEYS))
        if unknown:
            raise ValueError(f"config: {where}unknown key '{unknown[0]}'")
        for key in ("pure", "coupled", "windows", "seeds"):
            if not isinstance(group.get(key, []), list):
                raise ValueError(f"config: {where}{key} must be a list")
        pure = [_width(f"{where}pure", d) for d in group.get("pure", [])]
        for pair in group.get("coupled", []):
            if not isinstance(pair, list) or len(pair) != 2:
                raise ValueError(f"config: {where}coupled cells are [delta1, delta2], got {pair}")
            for d in pair:
                if _width(f"{where}coupled", d) not in pure:
                    raise ValueError(f"config: {where}coupled cell {pair} needs pure cell {d} "
                                     "for its compactivity")
        if not group["seeds"]:
            raise ValueError(f"config: {where}seeds must not be empty")
        for s in group["seeds"]:
            try:
                seed = _whole(f"{where}seeds", s, 10001)
            except ValueError:
                seed = 0
            if not _is_prime(seed):
                raise ValueError(f"config: {where}seeds are primes > 10000 (LIGGGHTS), got {s!r}")
        if len(set(group["seeds"])) != len(group["seeds"]):
            raise ValueError(f"config: {where}a seed is given twice")
        taps = _whole(f"{where}taps", group["taps"], 1)
        windows = [_whole(f"{where}windows", S, 1) for S in group["windows"]]
        if not windows or max(windows) > taps or min(windows) < cfg["window"]:
            raise ValueError(f"config: {where}every window end must lie in window..taps")


def cell_names(group: dict) -> list[str]:
    return ([Cell.pure(d).name for d in group.get("pure", [])]
            + [Cell.coupled(a, b).name for a, b in group.get("coupled", [])])


def study_runs(config: dict) -> tuple[dict, dict]:
    """Every DEM run (cell, seed) of a study with the taps it goes to and its windows:
    a run in several groups goes to the largest S of them and is analysed at all their
    windows."""
    taps, windows = {}, {}
    for group in run_groups(config):
        for cell in cell_names(group):
            for seed in map(int, group["seeds"]):
                taps[cell, seed] = max(taps.get((cell, seed), 0), int(group["taps"]))
                windows[cell, seed] = sorted(set(windows.get((cell, seed), []))
                                             | {int(S) for S in group["windows"]})
    return taps, windows


def stage_ends(taps: int, windows) -> list[int]:
    """The taps at which a run's stages end: each window end, and its last tap."""
    return sorted({int(S) for S in windows if int(S) < int(taps)} | {int(taps)})


def run_statistics(folder: Path, windows, window: int) -> dict:
    """One run's per-window means: rho, A (d_p^2, NaN where a group is absent) and the
    height; the coupled cell per half.  windows: the taps S that end a window."""
    out, run = {}, RunFolder.of(folder)
    for S in windows:
        m = measure(run, Window(int(S), int(window)))
        entry = {"height": m.height}
        if m.kind == "pure":
            entry.update(rho=m.rho.tolist(), area=m.area.tolist())
        else:
            entry["halves"] = {k: {"rho": h.rho.tolist(), "area": h.area.tolist()}
                               for k, h in m.halves.items()}
        out[int(S)] = entry
    return out


# What a run folder that cannot be read raises (a damaged table or dump, a missing file).
UNREADABLE = (TapcellError, OSError, ValueError)


def statistics_record(cell: str, seed: int, status: dict, folder, windows,
                      window: int) -> dict:
    """One run's record, as the workflow keeps it in stats.json: {cell, seed, **status}
    and, for a run whose status is ok, its run_statistics at windows; a run whose folder
    cannot be read becomes a failed run, not a crash of the study."""
    record = {"cell": cell, "seed": int(seed), **status}
    if record.get("status") == "ok":
        try:
            record["stats"] = run_statistics(folder, windows, window)
        except UNREADABLE as err:
            record.update(status="failed", error=f"statistics: {err}")
    return record


def _windows_of(runs) -> list[int]:
    """Every window S of the runs' statistics, in the order of S."""
    return sorted({S for r in runs for S in r["stats"]})


def int_windows(per_S: dict) -> dict:
    """A mapping of windows S read from JSON, its keys as ints again."""
    return {int(S): value for S, value in per_S.items()}


def read_record(text: str) -> dict:
    """A run's record from its stats.json (statistics_record), its windows S as ints:
    a window is an int inside the package, and text only in the JSON files."""
    record = nan_for_null(json.loads(text))
    if "stats" in record:
        record["stats"] = int_windows(record["stats"])
    return record


def read_aggregate(text: str) -> dict:
    """aggregate.json (aggregate), its windows S as ints."""
    agg = nan_for_null(json.loads(text))
    for cell in agg.values():
        cell["windows"] = int_windows(cell["windows"])
    return agg


def read_predictions(text: str) -> dict:
    """predictions.json (predictions), its windows S as ints."""
    pred = nan_for_null(json.loads(text))
    for section in ("pure", "coupled"):
        pred[section] = {name: entry if "error" in entry else int_windows(entry)
                         for name, entry in pred[section].items()}
    return pred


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
            # Runs of one cell may end at different S (a study of several run groups):
            # each window averages the realisations that reached it.
            for S in _windows_of(cell["runs"]):
                stats = [r["stats"][S] for r in cell["runs"] if S in r["stats"]]
                w = {"height": summary([s["height"] for s in stats]),
                     "seeds": [r["seed"] for r in cell["runs"] if S in r["stats"]]}
                if "halves" in stats[0]:
                    w["halves"] = {k: {"rho": summary([s["halves"][k]["rho"] for s in stats]),
                                       "area": summary([s["halves"][k]["area"] for s in stats])}
                                   for k in stats[0]["halves"]}
                else:
                    w["rho"] = summary([s["rho"] for s in stats])
                    w["area"] = summary([s["area"] for s in stats])
                entry["windows"][S] = w
        out[name] = entry
    return out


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
    rng = np.random.default_rng(seed)
    ok = [r for r in runs if r.get("status") == "ok"]
    rho_a = {}           # delta -> window -> per-realisation rho_a
    for delta in pure:
        name = Cell.pure(delta).name
        per_run = [r["stats"] for r in ok if r["cell"] == name]
        if not per_run:
            continue
        rho_a[delta] = {S: np.array([s[S]["rho"][0] for s in per_run if S in s])
                        for S in _windows_of([{"stats": s} for s in per_run])}
    out = {"pure": {}, "coupled": {}}
    fits = {}            # delta -> window -> (X of the mean rho_a, X of each resample)
    for delta, per_window in rho_a.items():
        entry = {}
        for S, values in per_window.items():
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


def report_lines(config: dict, agg: dict, pred: dict) -> list[str]:
    """The study's Markdown report: every cell's means with standard errors, the
    fits and the coupled predictions with bootstrap errors, failed runs."""
    def pm(mean, err):
        return " | ".join(f"{m:.4f} ± {e:.4f}" if np.isfinite(e) else f"{m:.4f}"
                          for m, e in zip(mean, err))
    lines = [f"# Study {config.get('study', '')}", "",
             f"{config['grains']} grains, {config['taps']} taps, energy "
             f"{config.get('energy', 3)} m g d_p, up to {len(config['seeds'])} realisations "
             f"per cell (R: those that reached the window); "
             f"means over realisations ± standard error; X and predictions ± bootstrap "
             f"standard error over realisations ({config.get('bootstrap', 50)} resamples).", ""]
    header = ("| cell | R | half | " + " | ".join(f"rho_{g}" for g in GROUPS) +
              " | height (d_p) |")
    for S in map(int, config["windows"]):
        lines += [f"## Taps {S - config['window'] + 1}..{S}", "", header,
                  "|---|---|---|" + "---|" * (len(GROUPS) + 1)]
        for name, cell in agg.items():
            w = cell["windows"].get(S)
            if w is None:
                continue
            h = w["height"]
            height = f"{h['mean']:.3f} ± {h['stderr']:.3f}"
            R = len(w.get("seeds", cell["seeds"]))
            if "halves" in w:
                for k, half in w["halves"].items():
                    lines.append(f"| {name} | {R} | {k} | "
                                 f"{pm(half['rho']['mean'], half['rho']['stderr'])} | {height} |")
            else:
                lines.append(f"| {name} | {R} | | {pm(w['rho']['mean'], w['rho']['stderr'])} "
                             f"| {height} |")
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
    S = int(config["windows"][-1])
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
    save_figure(fig, path)
    plt.close(fig)


def study_progress(out: Path, config: dict, cores: int = 2, last: int = 10) -> dict:
    """Where a study stands: per run (cell, seed) its taps done of its target and the
    mean wall-clock seconds of its last `last` taps (the table's `wall` column); the
    taps left, their cost (a run not started, or one whose table has no timing, costs
    the median of the runs of its kind that have one) and the time left on `cores`
    cores, one run per core.  A damaged table is reported as such, not counted."""
    from ..dem.runfolder import RunFolderError
    from ..dem.taptable import TapTableError, read_tap_table
    taps, _ = study_runs(config)
    rows = []
    for (cell, seed), target in sorted(taps.items()):
        folder = Path(out) / "runs" / cell / f"seed{seed}"
        row = {"cell": cell, "seed": seed, "target": target, "done": 0,
               "seconds_per_tap": None, "problem": None}
        if (folder / "taps.txt").exists():
            try:
                table = read_tap_table(folder / "taps.txt")
            except (TapTableError, RunFolderError, OSError) as err:
                row["problem"] = str(err)
                rows.append(row)
                continue
            tapped = table["tap"] > 0
            row["done"] = int(table["tap"].max()) if len(table["tap"]) else 0
            wall = table["wall"][tapped][-last:] if "wall" in table else []
            if len(wall):
                row["seconds_per_tap"] = float(np.mean(wall))
        rows.append(row)
    for kind in ("pure", "coupled"):
        known = [r["seconds_per_tap"] for r in rows
                 if r["cell"].startswith(kind) and r["seconds_per_tap"] is not None]
        typical = float(np.median(known)) if known else None
        for r in rows:
            if r["cell"].startswith(kind):
                r["cost_per_tap"] = r["seconds_per_tap"] if r["seconds_per_tap"] is not None \
                    else typical
    for r in rows:
        r["left"] = max(0, r["target"] - r["done"]) if r["problem"] is None else None
        r["seconds_left"] = (r["left"] * r["cost_per_tap"]
                             if r["left"] is not None and r["cost_per_tap"] is not None
                             else None)
    unknown = [r for r in rows if r["left"] and r["seconds_left"] is None]
    total = sum(r["seconds_left"] or 0.0 for r in rows)
    return {"runs": rows, "taps_done": sum(r["done"] for r in rows),
            "taps_target": sum(r["target"] for r in rows),
            "core_seconds_left": total, "cores": cores,
            # one run per core: the longest run bounds the wall time from below
            "hours_left": max(total / cores,
                              max((r["seconds_left"] or 0.0) for r in rows)) / 3600.0,
            "runs_without_cost": len(unknown),
            "damaged": [f"{r['cell']}/seed{r['seed']}" for r in rows if r["problem"]]}


STUDY_LOCK = ".study.lock"      # OUT/.study.lock: held by the workflow's snakemake


def study_processes(out: Path, config: dict) -> list[tuple[str, str]]:
    """(where, holder) of every process that holds a lock of this study: the workflow's
    snakemake (OUT/.study.lock, taken when it starts) and each run's tapcell dem (the
    run folder's .dem.lock)."""
    from ..files import DEM_LOCK, lock_holder
    found = []
    holder = lock_holder(Path(out) / STUDY_LOCK)
    if holder:
        found.append((str(Path(out) / STUDY_LOCK), holder))
    taps, _ = study_runs(config)
    for cell, seed in sorted(taps):
        lock = Path(out) / "runs" / cell / f"seed{seed}" / DEM_LOCK
        holder = lock_holder(lock)
        if holder:
            found.append((str(lock.parent), holder))
    return found


def stop_study(out: Path, config: dict, wait: float = 120.0, echo=print) -> dict:
    """Stops what this study started, by the process ids its locks name: first the
    workflow's snakemake (so that it starts nothing new), then each run's tapcell dem,
    which stops its lmp and writes no status (the run resumes from its restart file).
    Processes on other hosts (a cluster's nodes) are the scheduler's: snakemake cancels
    its jobs when it is stopped.  Waits until the locks are free or `wait` s pass."""
    import os
    import signal
    import socket
    import time
    from ..files import holder_process
    here = socket.gethostname()
    signalled, elsewhere = [], []
    for phase in ("snakemake", "tapcell dem"):
        for where, holder in study_processes(out, config):
            process = holder_process(holder)
            if not holder.startswith(phase) or process is None:
                continue
            pid, host = process
            if host != here:
                elsewhere.append(f"{where}: {holder}")
                continue
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            signalled.append(f"{where}: {holder}")
            echo(f"SIGTERM to {holder} ({where})")
        if phase == "snakemake" and signalled:
            time.sleep(2.0)        # it passes the signal to its jobs first
    def running_here():
        return [(w, h) for w, h in study_processes(out, config)
                if (holder_process(h) or (0, here))[1] == here]
    deadline = time.time() + wait
    left = running_here()
    while left and time.time() < deadline:
        time.sleep(1.0)
        left = running_here()
    return {"signalled": signalled, "elsewhere": elsewhere,
            "still_running": [f"{w}: {h}" for w, h in left]}
