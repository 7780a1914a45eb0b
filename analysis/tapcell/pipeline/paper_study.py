"""The paper's DEM study with real statistics (workflow/config/paper_study.yaml): the
workflow's aggregate and predictions over realisations, with what they leave out taken
from the run folders: grains per lattice row, X fitted at the measured grains per row as
well as at N = L, the narrow half's 30-degree triangles, the stripes, the per-tap
rho_a over realisations, and which couplings agree with the coupled cells within error.

Plain functions of the workflow's output folder; `write_outputs` makes
docs/results/paper_study.md, .json and the figures (Fig. 4, Fig. 6, rho_a(S), SM S3).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..defaults import GRAINS, LENGTH, SEED
from ..dem.runfolder import RunFolder, RunFolderError, Window, read_cell, taps_done
from ..dem.cell import Cell
from ..dem.runner import DECKS, deck_defaults
from ..dem.windows import triangle_window, window_rows
from ..files import save_figure, write_text_atomic
from ..stats import bootstrap_means, mean_and_error, spread
from ..theory.calibrate import paper_dem_values
from ..theory.configurations import GROUPS
from ..theory.edwards import EdwardsEnsemble, rho_dict
from .plots import GROUP_COLOURS
from .study import aggregate, fit_each, fit_or_nan, predictions, statistics_record

AGREE_SIGMAS = 2.0      # a coupling agrees when every |predicted - measured| <= 2 sigma


def run_record(run, cell: str, seed: int, windows, window: int) -> dict | None:
    """One run's record as the workflow's run_statistics rule writes it (stats.json),
    made here from the run folder where the rule has not run (a carried run, or one
    under way).  A run short of its last window counts at the windows it has reached,
    marked "in_progress"; a window's taps do not change once written.  None for a run
    that has not reached a window."""
    run = RunFolder.of(run)
    folder = run.path
    if (folder / "stats.json").exists():
        return {"cell": cell, "seed": seed, **json.loads((folder / "stats.json").read_text())}
    status = {"status": "ok"}
    if (folder / "status.json").exists():
        status.update(json.loads((folder / "status.json").read_text()))
        if status.get("status") != "ok":
            return statistics_record(cell, seed, status, run, [], window)
    done = run.taps_done
    reached = [S for S in windows if int(S) <= done]
    if not reached:
        return None
    status.update(taps_done=done, in_progress=done < max(int(S) for S in windows))
    return statistics_record(cell, seed, status, run, reached, window)


def study_mismatches(out: Path, config: dict, runs) -> tuple[list[str], list[str]]:
    """(missing, wrong): the config's runs (cell, seed) that have no run folder under
    out/runs, and those whose cell.txt holds another cell, seed, grains or deck value
    than the config asks; each a line naming the run."""
    missing, wrong = [], []
    deck = {**(config.get("deck") or {})}
    for cell, seed in sorted(runs):
        folder = Path(out) / "runs" / cell / f"seed{seed}"
        if not (folder / "taps.txt").exists():
            missing.append(f"{cell} seed {seed}: no run in {folder}")
            continue
        try:
            held = read_cell(folder)
        except (OSError, ValueError) as err:
            wrong.append(f"{cell} seed {seed}: {err}")
            continue
        asked = {"cell": Cell.parse(cell).kind, **Cell.parse(cell).variables,
                 "seed": seed, **deck}
        for key, value in asked.items():
            have = held.get(key)
            same = (have == value if isinstance(value, str) or isinstance(have, str)
                    else have is not None and math.isclose(float(have), float(value)))
            if not same:
                wrong.append(f"{cell} seed {seed}: {key} {have} in {folder / 'cell.txt'}, "
                             f"{value} in the config")
        # whole rows of `length` grains: the deck rounds the config's grains
        length = float(held.get("length", 69))
        if round(int(config["grains"]) / length) != round(float(held.get("ngrains", -1)) / length):
            wrong.append(f"{cell} seed {seed}: ngrains {held.get('ngrains')} in "
                         f"{folder / 'cell.txt'}, grains {config['grains']} in the config")
    return missing, wrong


def run_extras(run, windows, window: int) -> dict:
    """What the workflow's run statistics leave out, per window S the run reached:
    grains per lattice row (per part), the stripes' rho_i (pure cells) or the
    triangles' rho_i and the halves' tops (coupled cells)."""
    run = RunFolder.of(run)
    done = run.taps_done
    reached = [Window(int(S), window) for S in windows if int(S) <= done]
    out = {}
    if not reached:
        return out
    series = run.series(max(w.end for w in reached))
    stats = run.stats
    for w in reached:
        rows = window_rows(series, w)
        entry = {"grains_per_row": rows.grains}
        if "cell" in rows.grains:
            entry["stripes"] = np.nanmean(stats["stripe_rho"][w.mask(stats["tap"])],
                                          axis=0).tolist()
        else:
            try:
                tri = triangle_window(series.row_tap, series.columns, w)
                entry["triangle_rho"] = tri.rho.tolist()
                entry["top"] = tri.top
            except RunFolderError:     # a rows.txt without the triangle counts (tri_ columns)
                pass
        out[w.key] = entry
    return out


def rho_a_series(run) -> dict:
    """Per tap, rho_a of the pure cell ('cell') or of each half ('1', '2')."""
    run = RunFolder.of(run)
    series = run.series(run.taps_done)
    return {"tap": series.tap.tolist(), **{k: v.tolist() for k, v in series.rho_a.items()}}


def per_realisation(extras: list) -> dict:
    """Each realisation's own numbers at one window, by seed: rho_i and <A_i> (per half
    for a coupled cell), the height and the grains per lattice row."""
    out = {}
    for e in extras:
        st = e.get("window_stats")
        if st is None:
            continue
        row = {"height": st["height"], "grains_per_row": e["grains_per_row"]}
        if "halves" in st:
            row["halves"] = {k: {"rho": rho_dict(h["rho"]), "area": rho_dict(h["area"])}
                             for k, h in st["halves"].items()}
        else:
            row.update(rho=rho_dict(st["rho"]), area=rho_dict(st["area"]))
        out[str(e["seed"])] = row
    return out


def _spread(rows) -> list:
    """The standard deviation over realisations (rows) of each group, NaN for one."""
    return (np.std(np.array(rows, dtype=float), axis=0, ddof=1).tolist() if len(rows) > 1
            else [math.nan] * 5)


def pure_entry(delta: float, window: dict, extras: list, resamples: int, rng,
               model: str = "paper", M: int = GRAINS, L: float = LENGTH, jobs: int = 1) -> dict:
    """One pure cell at one window: the realisation means (aggregate) with their errors
    and spread, grains per row, X at N = L and at the measured N with bootstrap errors
    over realisations, and the model's rho_i and <A_i> at both."""
    per_run_rho_a = np.array([e["rho_a"] for e in extras])
    grains = np.array([e["grains_per_row"]["cell"] for e in extras])
    mean_grains, err_grains = mean_and_error(grains)
    boot = bootstrap_means(per_run_rho_a, resamples, rng)
    entry = {"rho": rho_dict(window["rho"]["mean"]), "rho_err": rho_dict(window["rho"]["stderr"]),
             "rho_sd": rho_dict(_spread([e["rho"] for e in extras])),
             "area": rho_dict(window["area"]["mean"]),
             "area_err": rho_dict(window["area"]["stderr"]),
             "height": window["height"]["mean"], "height_err": window["height"]["stderr"],
             "grains_per_row": float(mean_grains),
             "grains_per_row_err": float(err_grains), "realisations": len(extras),
             "seeds": window.get("seeds"), "per_realisation": per_realisation(extras)}
    rho_a = float(window["rho"]["mean"][0])
    for key, N in (("", None), ("_at_N", float(mean_grains))):
        kwargs = {"M": M, "L": L, "model": model, "row_length": N}
        X = fit_or_nan(delta, rho_a, **kwargs)
        entry["X" + key] = X
        # One realisation: every resample is the same run, a spread of 0 is no error.
        entry["X" + key + "_err"] = (
            spread(fit_each(delta, boot, jobs=jobs, **kwargs))["stderr"]
            if len(extras) > 1 else math.nan)
        if math.isfinite(X):
            res = EdwardsEnsemble(delta, M=M, L=L, model=model, row_length=N).compute(X).results
            entry["model_rho" + key] = rho_dict(res.rho)
            entry["model_area" + key] = rho_dict(res.mean_areas)
    if "stripes" in extras[0]:
        entry["stripes"] = np.nanmean([e["stripes"] for e in extras], axis=0).tolist()
    return entry


def coupled_entry(window: dict, prediction: dict, extras: list) -> dict:
    """One coupled cell at one window: measured per half (realisation means, errors),
    predicted per coupling at the mean X with bootstrap errors, and which couplings
    agree within AGREE_SIGMAS combined errors in every rho_i of both halves (None for
    every coupling with one realisation: the measurement has no error to judge by)."""
    judged = len(extras) > 1
    measured = {k: rho_dict(window["halves"][k]["rho"]["mean"]) for k in ("1", "2")}
    measured_err = {k: rho_dict(window["halves"][k]["rho"]["stderr"]) for k in ("1", "2")}
    predicted, predicted_err, agree, rms = {}, {}, {}, {}
    for coupling, c in prediction["couplings"].items():
        predicted[coupling] = {k: rho_dict(c["rho"][k]) for k in ("1", "2")}
        errors = c["stderr"] or {k: [math.nan] * 5 for k in ("1", "2")}
        predicted_err[coupling] = {k: rho_dict(errors[k]) for k in ("1", "2")}
        diffs, ok = [], True
        for k in ("1", "2"):
            for i, g in enumerate(GROUPS):
                d = c["rho"][k][i] - measured[k][g]
                sigma = math.hypot(np.nan_to_num(errors[k][i]), np.nan_to_num(measured_err[k][g]))
                diffs.append(d)
                ok = ok and abs(d) <= AGREE_SIGMAS * sigma
        agree[coupling] = bool(ok) if judged else None
        rms[coupling] = float(np.sqrt(np.mean(np.square(diffs))))
    entry = {"measured": measured, "measured_err": measured_err, "predicted": predicted,
             "predicted_err": predicted_err, "X": prediction["X"],
             "X_err": prediction["X_spread"]["stderr"], "agree": agree, "rms": rms,
             "realisations": len(extras), "seeds": window.get("seeds"),
             "height": window["height"]["mean"], "height_err": window["height"]["stderr"],
             "per_realisation": per_realisation(extras)}
    per_half = [e["window_stats"]["halves"] for e in extras if e.get("window_stats")]
    entry["measured_sd"] = {k: rho_dict(_spread([h[k]["rho"] for h in per_half]))
                            for k in ("1", "2")}
    halves = [e["grains_per_row"] for e in extras]
    entry["grains_per_row"] = {k: float(np.mean([h[k] for h in halves])) for k in ("1", "2")}
    triangles = [e["triangle_rho"] for e in extras if "triangle_rho" in e]
    if triangles:
        mean, err = mean_and_error(triangles)
        entry["triangle_rho"], entry["triangle_rho_err"] = rho_dict(mean), rho_dict(err)
        # a run whose rows.txt has no triangle counts has none for that window
        entry["triangle_realisations"] = len(triangles)
        tops = [e["top"]["2"] - e["top"]["1"] for e in extras if "top" in e]
        entry["wide_minus_narrow_top"] = float(np.mean(tops))
    return entry


def analyse(out: Path, config: dict, runs: dict, resamples: int = 200,
            seed: int = SEED, model: str = "paper", jobs: int = 1) -> dict:
    """The study's result from the workflow's folder `out` (runs/CELL/seedP/): runs maps
    (cell, seed) to its windows.  Every run counts at the windows it has reached
    (run_record: the workflow's stats.json, or statistics made from the folder of a run
    not finished), so the page can be made while a study goes on; the aggregate and the
    predictions are tapcell.pipeline.study's."""
    out = Path(out)
    # The model's cell: the grains and the length of the DEM's.
    M, L = int(config["grains"]), float(config.get("deck", {}).get("length", 69))
    by_run = {}
    folders = {key: RunFolder(out / "runs" / key[0] / f"seed{key[1]}") for key in runs}
    for (cell, seed_), windows in sorted(runs.items()):
        record = run_record(folders[cell, seed_], cell, seed_, windows, int(config["window"]))
        if record is not None:
            by_run[cell, seed_] = record
    records = list(by_run.values())
    agg = aggregate(records)
    cells = {Cell.parse(c) for c, _ in runs}
    pure = sorted(c.deltas[0] for c in cells if c.kind == "pure")
    coupled = sorted(c.deltas for c in cells if c.kind == "coupled")
    pred = predictions(records, pure, coupled, resamples=resamples, seed=seed, M=M, L=L,
                       model=model, jobs=jobs)
    rng = np.random.default_rng(seed)
    extras, series = {}, {}
    for (cell, seed_), windows in sorted(runs.items()):
        folder = folders[cell, seed_]
        record = by_run.get((cell, seed_), {})
        if record.get("status") != "ok" or not (folder.path / "taps.txt").exists():
            continue
        more = run_extras(folder, windows, config["window"])
        for S, entry in more.items():
            if S in record["stats"]:
                st = record["stats"][S]
                entry["rho"] = st.get("rho")
                entry["rho_a"] = st["rho"][0] if "rho" in st else None
                entry["window_stats"] = st
            entry["seed"] = seed_
        extras.setdefault(cell, {})[seed_] = more
        series.setdefault(cell, {})[seed_] = rho_a_series(folder)
    deck = config.get("deck", {})
    dt = deck["dt"] if "dt" in deck else deck_defaults(DECKS / "tap_pure.in").get("dt")
    settings = {"dt": str(dt),
                "deck": {k: str(v) for k, v in deck.items()},
                "ranks": sorted({r["ranks"] for r in records if "ranks" in r})}
    result = {"pure": {}, "coupled": {}, "series": series, "window": config["window"],
              "settings": settings,
              "grains": config["grains"], "model": model, "runs_planned": len(runs),
              "runs_finished": sum(r.get("status") == "ok" and not r.get("in_progress")
                                   for r in records),
              "runs_in_progress": {f"{r['cell']}/seed{r['seed']}": r["taps_done"]
                                   for r in records if r.get("in_progress")}}
    paper = paper_dem_values()       # the paper's own DEM, delta 0.2 and 0.3
    for cell, entry in agg.items():
        kind, deltas = Cell.parse(cell).kind, Cell.parse(cell).deltas
        for S, window in entry["windows"].items():
            runs_here = [e[S] for e in extras.get(cell, {}).values() if S in e]
            if not runs_here:
                continue
            if kind == "pure":
                key = Cell.parse(cell).label
                runs_here = [e for e in runs_here if e.get("rho_a") is not None]
                entry = pure_entry(float(deltas[0]), window, runs_here, resamples, rng,
                                   model=model, M=M, L=L, jobs=jobs)
                if S in paper.get(key, {}):
                    entry["paper_X"], entry["paper_rho_a"] = paper[key][S]
                result["pure"].setdefault(key, {})[S] = entry
            else:
                key = Cell.parse(cell).label
                p = pred["coupled"].get(cell, {}).get(S)
                if p:
                    result["coupled"].setdefault(key, {})[S] = coupled_entry(window, p, runs_here)
    return result


# ---- the page -------------------------------------------------------------------

NO_ERROR = "one realisation: no error to judge by"
NOT_JUDGED = "not judged (R = 1)"            # the same, in a table cell


def _finite(x) -> bool:
    """A number, not NaN (in memory) or None (null in the JSON)."""
    return x is not None and math.isfinite(x)


def _pm(m, e, digits=3, sign=""):
    """m ± e, or m alone where there is no error (NaN, or null in the JSON); sign "+"
    writes m with its sign."""
    if not _finite(e):
        return f"{m:{sign}.{digits}f}"
    return f"{m:{sign}.{digits}f} ± {e:.{digits}f}"


def _rho_cells(rho: dict, err: dict, sd_a) -> str:
    """A table's rho_a .. rho_e cells: m ± e, with the spread over realisations of rho_a
    (sd) beside it where there is one."""
    cells = [_pm(rho[g], err[g]) for g in GROUPS]
    cells[0] += f" (sd {sd_a:.3f})" if _finite(sd_a) else ""
    return " | ".join(cells)


def _judged(entry: dict) -> bool:
    """Whether a coupled entry's agreement was judged (two realisations or more)."""
    return all(ok is not None for ok in entry["agree"].values())


def _in_progress_note(result: dict) -> str:
    going = result.get("runs_in_progress") or {}
    if not going:
        return ""
    runs = ", ".join(f"{run} ({taps} taps)" for run, taps in sorted(going.items()))
    return f", runs not finished included at the windows they reached: {runs}"


def _settings_lines(result: dict) -> list[str]:
    settings = result.get("settings")
    if not settings:
        return []
    deck = ", ".join(f"{k} {v}" for k, v in settings["deck"].items())
    ranks = " or ".join(map(str, settings.get("ranks") or [])) or "not recorded"
    return [f"Settings: the decks' defaults{' with ' + deck if deck else ''}; "
            f"dt = {settings['dt']} s; MPI ranks per run, where recorded: {ranks} "
            "(runs at different ranks are equally valid realisations).  The coupling "
            "experiment's "
            "realisations in [README.md](README.md) ran at dt = 6e-6 s and are not among "
            "these.", ""]


def findings_lines(result: dict) -> list[str]:
    """What agrees and what does not, read off the numbers below: the order parameter
    against the width, X at the measured grains per row against X at N = L, and per
    coupled cell and S the couplings within error and the coupling effect (each half
    against its pure cell)."""
    lines = ["## What agrees and what does not", ""]
    for S in sorted({S for per_S in result["pure"].values() for S in per_S}, key=int):
        cells = [(d, per_S[S]) for d, per_S in sorted(result["pure"].items(),
                                                      key=lambda kv: float(kv[0])) if S in per_S]
        lines.append(f"- S = {S}, pure cells: rho_a " + ", ".join(
            f"{_pm(e['rho']['a'], e['rho_err']['a'])} (delta {d}, R = {e['realisations']})"
            for d, e in cells) + ".")
        for d, e in cells:
            if "paper_rho_a" in e:
                diff = e["rho"]["a"] - e["paper_rho_a"]
                err = e["rho_err"]["a"]
                sigmas = f", {abs(diff) / err:.1f} standard errors" if _finite(err) and err > 0 else ""
                lines.append(f"  delta {d}: the paper's DEM has rho_a {e['paper_rho_a']:.3f}; "
                             f"ours differs by {diff:+.3f}{sigmas}.")
        moved = [(d, e["X_at_N"] - e["X"]) for d, e in cells
                 if _finite(e.get("X_at_N")) and _finite(e["X"])]
        if moved:
            d, shift = max(moved, key=lambda m: abs(m[1]))
            lines.append(f"  X at the measured grains per row differs from X at N = L by at "
                         f"most {shift:+.4f} (delta {d}).")
    for pair, per_S in sorted(result["coupled"].items()):
        narrow, wide = pair.split("|")
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            agree = [c for c, ok in e["agree"].items() if ok]
            verdict = ("within error: " + ", ".join(agree) if agree else
                       "no coupling within error") if _judged(e) else NO_ERROR
            best = min(e["rms"], key=e["rms"].get)
            text = (f"- {pair}, S = {S} (R = {e['realisations']}): {verdict}"
                    f"; smallest rms {best} ({e['rms'][best]:.3f}).")
            for k, d in (("1", narrow), ("2", wide)):
                pure = result["pure"].get(d, {}).get(S)
                if pure:
                    diff = e["measured"][k]["a"] - pure["rho"]["a"]
                    errors = (e["measured_err"][k]["a"], pure["rho_err"]["a"])
                    # No ± unless both sides have an error: half of one would look small.
                    err = math.hypot(*errors) if all(map(_finite, errors)) else None
                    text += (f"  {'Narrow' if k == '1' else 'Wide'} half minus pure {d}: "
                             f"rho_a {_pm(diff, err, sign='+')}.")
            lines.append(text)
    return lines + [""]


def page_lines(result: dict, command: str, commit: str, figures: dict) -> list[str]:
    lines = ["# The paper's study with our DEM: five widths, realisations, S up to 600", "",
             f"Command: `{command}`  ", f"Commit: `{commit}`  ",
             f"{result['grains']} grains per cell, windows of the last {result['window']} taps "
             "before S; ± is the standard error over realisations, sd their standard "
             "deviation (the spread), beside rho_a (X: bootstrap over "
             f"realisations); a coupling *agrees* when every `rho_i` of both halves lies "
             f"within {AGREE_SIGMAS:g} combined errors of the measurement.", "",
             *_settings_lines(result),
             f"Runs finished: {result.get('runs_finished', '?')} of the study's "
             f"{result.get('runs_planned', '?')}; a window counts the realisations that "
             "reached it (column R)" + _in_progress_note(result) + ".", "",
             *findings_lines(result),
             "## Pure cells", "",
             "| delta | S | R | rho_a | rho_b | rho_c | rho_d | rho_e | height (d_p) | grains "
             "per row | X (N = L) | X (measured N) |", "|---|---|---|" + "---|" * 9]
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            rho = _rho_cells(e["rho"], e["rho_err"], e.get("rho_sd", {}).get("a"))
            lines.append(f"| {delta} | {S} | {e['realisations']} | {rho} | "
                         f"{_pm(e['height'], e['height_err'], 2)} | "
                         f"{_pm(e['grains_per_row'], e['grains_per_row_err'], 2)} | "
                         f"{_pm(e['X'], e['X_err'], 4)} | {_pm(e['X_at_N'], e['X_at_N_err'], 4)} |")
    lines += area_lines(result)
    for key in ("fig4", "series", "stripes"):
        if key in figures:
            lines += ["", f"![{key}]({figures[key]})"]
    lines += ["", "## Coupled cells", ""]
    for pair, per_S in sorted(result["coupled"].items()):
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            count = e["realisations"]
            lines += [f"### {pair}, S = {S} ({count} realisation{'s' * (count != 1)}, mean X = "
                      f"{_pm(e['X'], e['X_err'], 4)})", "",
                      "| half | source | " + " | ".join(f"rho_{g}" for g in GROUPS) +
                      " | rms | agrees |", "|---|---|" + "---|" * 7]
            for k in ("1", "2"):
                sd = e.get("measured_sd", {}).get(k, {}).get("a")
                lines.append(f"| {k} | DEM | "
                             f"{_rho_cells(e['measured'][k], e['measured_err'][k], sd)} | | |")
                for c in e["predicted"]:
                    lines.append(f"| {k} | {c} | " + " | ".join(
                        _pm(e["predicted"][c][k][g], e["predicted_err"][c][k][g])
                        for g in GROUPS) + f" | {e['rms'][c]:.3f} | "
                        f"{_verdict(e['agree'][c])} |")
            if "triangle_rho" in e:
                lines.append("")
                counted = e.get("triangle_realisations", e["realisations"])
                lines.append(f"Narrow half in its 30-degree triangles: rho_a = "
                             f"{_pm(e['triangle_rho']['a'], e['triangle_rho_err']['a'])} "
                             f"({counted} of the {e['realisations']} realisations); "
                             f"grains per half row {e['grains_per_row']['1']:.2f} (narrow), "
                             f"{e['grains_per_row']['2']:.2f} (wide); wide minus narrow top "
                             f"{e['wide_minus_narrow_top']:+.2f} d_p.")
            lines.append("")
        if f"fig6 {pair}" in figures:
            lines += [f"![Fig. 6, {pair}]({figures[f'fig6 {pair}']})", ""]
    return lines + realisation_lines(result)


def area_lines(result: dict) -> list[str]:
    """The pure cells' mean free area per grain of each group, <A_i> in d_p^2 (what Fig. 4
    plots rho_i against): DEM with its standard error over realisations, and the model's
    at the fitted X, at N = L and at the measured grains per row."""
    lines = ["", "Mean area per grain of each group, <A_i> / d_p^2: DEM and the model at the "
             "fitted X.", "", "| delta | S | source | " +
             " | ".join(f"A_{g}" for g in GROUPS) + " |", "|---|---|---|" + "---|" * 5]
    rows = 0
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            if "area" not in e:
                continue
            rows += 1
            lines.append(f"| {delta} | {S} | DEM | " + " | ".join(
                _pm(e["area"][g], e["area_err"][g], 4) for g in GROUPS) + " |")
            for key, source in (("", "model, N = L"), ("_at_N", "model, measured N")):
                if "model_area" + key in e:
                    lines.append(f"| {delta} | {S} | {source} | " + " | ".join(
                        f"{e['model_area' + key][g]:.4f}" for g in GROUPS) + " |")
    return lines if rows else []


def _verdict(ok) -> str:
    return NOT_JUDGED if ok is None else ("yes" if ok else "no")


def realisation_lines(result: dict) -> list[str]:
    """Every realisation at every window: rho_a (narrow / wide half for a coupled cell),
    the height and the grains per lattice row."""
    lines = ["## Realisations", "", "| cell | S | seed | rho_a | height (d_p) | grains per row |",
             "|---|---|---|---|---|---|"]
    cells = [(f"pure {d}", per_S) for d, per_S in sorted(result["pure"].items(),
                                                          key=lambda kv: float(kv[0]))]
    cells += [(f"coupled {pair.replace('|', ' / ')}", per_S)
              for pair, per_S in sorted(result["coupled"].items())]
    for name, per_S in cells:
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            for seed, r in sorted(e.get("per_realisation", {}).items()):
                if "halves" in r:
                    rho_a = " / ".join(f"{r['halves'][k]['rho']['a']:.3f}" for k in ("1", "2"))
                    rows = " / ".join(f"{r['grains_per_row'][k]:.2f}" for k in ("1", "2"))
                else:
                    rho_a = f"{r['rho']['a']:.3f}"
                    rows = f"{r['grains_per_row']['cell']:.2f}"
                lines.append(f"| {name} | {S} | {seed} | {rho_a} | {r['height']:.2f} | {rows} |")
    return lines + [""]


def summary_lines(result: dict) -> list[str]:
    """The README's short table: per cell and S, the realisations, rho_a (per half for a
    coupled cell, narrow / wide; the paper's DEM beside it where it has one), X and the
    couplings that agree within error."""
    lines = ["| cell | S | R | rho_a | X | couplings within error |", "|---|---|---|---|---|---|"]
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            paper = f" (paper {e['paper_rho_a']:.3f})" if "paper_rho_a" in e else ""
            lines.append(f"| pure {delta} | {S} | {e['realisations']} | "
                         f"{_pm(e['rho']['a'], e['rho_err']['a'])}{paper} | "
                         f"{_pm(e['X'], e['X_err'], 4)} | |")
    for pair, per_S in sorted(result["coupled"].items()):
        for S, e in sorted(per_S.items(), key=lambda kv: int(kv[0])):
            halves = " / ".join(_pm(e["measured"][k]["a"], e["measured_err"][k]["a"])
                                for k in ("1", "2"))
            agree = (", ".join(c for c, ok in e["agree"].items() if ok) or "none"
                     if _judged(e) else NOT_JUDGED)
            lines.append(f"| coupled {pair.replace('|', ' / ')} | {S} | {e['realisations']} "
                         f"| {halves} | {_pm(e['X'], e['X_err'], 4)} | {agree} |")
    return lines


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _first_window(result: dict) -> str | None:
    windows = {S for e in result["pure"].values() for S in e}
    return min(windows, key=int) if windows else None


def plot_fig4(path, result: dict, S: str | None = None) -> bool:
    """rho_i against <A_i> of the pure cells at S (default: the first window): DEM with
    error bars, the model at the fitted X (x: N = L; +: the measured N)."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e]
    if not cells:
        return False
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=120)
    for k, g in enumerate(GROUPS):
        area = [e["area"][g] for _, e in cells]
        ax.errorbar(area, [e["rho"][g] for _, e in cells],
                    xerr=[e["area_err"][g] for _, e in cells],
                    yerr=[e["rho_err"][g] for _, e in cells], fmt="o", ms=4,
                    color=GROUP_COLOURS[k], label=f"{g} (DEM)")
        for key, marker in (("", "x"), ("_at_N", "+")):
            model = [(e["model_area" + key][g], e["model_rho" + key][g]) for _, e in cells
                     if "model_rho" + key in e]
            if model:
                ax.plot(*zip(*model), marker, color=GROUP_COLOURS[k], ms=6)
    ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
    ax.set_ylabel(r"$\rho_i$")
    ax.set_title(f"pure cells at S = {S}: DEM (dots) and the model at the fitted X "
                 "(x: N = L, +: the measured N)", fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def plot_fig6(path, entries: dict) -> None:
    """Coupled cell, per half and S: measured rho_i and every coupling's prediction."""
    plt = _pyplot()
    S_list = sorted(entries, key=int)
    fig, axes = plt.subplots(len(S_list), 2, figsize=(8, 2.6 * len(S_list)), dpi=110,
                             squeeze=False)
    x = np.arange(5)
    for row, S in enumerate(S_list):
        e = entries[S]
        for col, k in enumerate(("1", "2")):
            ax = axes[row][col]
            ax.errorbar(x, [e["measured"][k][g] for g in GROUPS],
                        yerr=[e["measured_err"][k][g] for g in GROUPS], fmt="ko", ms=4,
                        label="DEM")
            for n, c in enumerate(e["predicted"]):
                ax.errorbar(x + 0.12 * (n + 1), [e["predicted"][c][k][g] for g in GROUPS],
                            yerr=[e["predicted_err"][c][k][g] for g in GROUPS], fmt="s",
                            mfc="none", ms=4, label=c)
            ax.set_xticks(x, [rf"$\rho_{g}$" for g in GROUPS])
            ax.set_title(f"S = {S}, half {k} ({'narrow' if k == '1' else 'wide'})", fontsize=8)
            ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def series_band(per_seed: dict, part: str) -> tuple:
    """(taps, mean, sd, count) of rho_a per tap over the realisations that reached each
    tap: a run that stopped earlier leaves the later taps to the others (sd NaN where
    fewer than two are left)."""
    longest = max(per_seed.values(), key=lambda s: len(s["tap"]))
    taps = np.asarray(longest["tap"])
    values = np.full((len(per_seed), len(taps)), np.nan)
    for k, s in enumerate(per_seed.values()):
        values[k, :len(s[part])] = s[part]
    count = np.sum(np.isfinite(values), axis=0)
    mean = np.nanmean(values, axis=0)
    sd = np.full(len(taps), np.nan)
    two = count > 1
    sd[two] = np.nanstd(values[:, two], axis=0, ddof=1)
    return taps, mean, sd, count


def plot_series(path, series: dict) -> None:
    """rho_a per tap: mean over the realisations that reached the tap, with a band of
    one standard deviation where there are two or more."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4), dpi=120)
    for cell, per_seed in sorted(series.items()):
        parts = [p for p in next(iter(per_seed.values())) if p != "tap"]
        for part in parts:
            taps, mean, sd, count = series_band(per_seed, part)
            label = cell if part == "cell" else f"{cell} half {part}"
            runs = str(count.max()) if count.min() == count.max() else \
                f"{count.max()}; {count[-1]} at tap {int(taps[-1])}"
            line, = ax.plot(taps, mean, lw=1, label=f"{label} ({runs})")
            ax.fill_between(taps, mean - sd, mean + sd, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("tap S")
    ax.set_ylabel(r"$\rho_a$")
    ax.legend(fontsize=6, ncol=2, title="(realisations)", title_fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_stripes(path, result: dict, S: str | None = None) -> bool:
    """SM Fig. S3 per width at S (default: the first window): the stripes' rho_i
    relative to the whole cell."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e and "stripes" in e[S]]
    if not cells:
        return False
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(cells), figsize=(2.6 * len(cells), 3), dpi=110,
                             squeeze=False, sharey=True)
    for ax, (delta, e) in zip(axes[0], cells):
        stripes = np.array(e["stripes"])
        whole = np.array([e["rho"][g] for g in GROUPS])
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = (stripes - whole) / whole
        for k, g in enumerate(GROUPS[:3]):
            ax.plot(np.arange(1, len(stripes) + 1), rel[:, k], "o-", ms=3,
                    color=GROUP_COLOURS[k], label=g)
        ax.axhline(0, color="#999999", lw=0.8)
        ax.set_title(f"delta = {delta}", fontsize=8)
        ax.set_xlabel("stripe (bottom to top)")
    axes[0][0].set_ylabel("relative difference to the cell")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def write_outputs(result: dict, out: Path, command: str, commit: str,
                  prefix: str = "paper_study") -> dict:
    """prefix.md, prefix.json and the figures in out; returns the files."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    if plot_fig4(out / f"{prefix}_fig4.png", result):
        figures["fig4"] = f"{prefix}_fig4.png"
    if result["series"]:
        plot_series(out / f"{prefix}_series.png", result["series"])
        figures["series"] = f"{prefix}_series.png"
    if plot_stripes(out / f"{prefix}_stripes.png", result):
        figures["stripes"] = f"{prefix}_stripes.png"
    for pair, entries in result["coupled"].items():
        name = f"{prefix}_fig6_{pair.replace('|', '_')}.png"
        plot_fig6(out / name, entries)
        figures[f"fig6 {pair}"] = name
    write_text_atomic(out / f"{prefix}.md",
                      "\n".join(page_lines(result, command, commit, figures)) + "\n")
    saved = {**result, "command": command, "commit": commit}
    # Strict JSON (jq, JavaScript): a missing error is null, not NaN.
    write_text_atomic(out / f"{prefix}.json", json.dumps(_nan_to_null(saved), indent=1,
                                                         default=float, allow_nan=False))
    return {"page": str(out / f"{prefix}.md"), "json": str(out / f"{prefix}.json"),
            **{k: str(out / v) for k, v in figures.items()}}


def _nan_to_null(value):
    """value with every NaN (numpy scalars and arrays included) as None."""
    if isinstance(value, dict):
        return {k: _nan_to_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_nan_to_null(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value
