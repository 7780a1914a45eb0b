"""The analysis of the paper's DEM study (workflow/config/paper_study.yaml): the
workflow's aggregate and predictions over realisations, with what they leave out taken
from the run folders: grains per lattice row, X fitted at the measured grains per row as
well as at N = L, the narrow half's 30-degree triangles, the stripes, the per-tap
rho_a over realisations, and which couplings agree with the coupled cells within error.

Plain functions of the workflow's output folder; `analyse` gives the result that
paper_study_page writes and paper_study_figures draws (tapcell.pipeline.paper_study).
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
from ..stats import bootstrap_means, mean_and_error, resampling_stream, slope, spread
from ..theory.calibrate import paper_dem_values
from ..theory.configurations import GROUPS
from ..theory.edwards import EdwardsEnsemble, rho_dict
from .study import (aggregate, fit_each, fit_or_nan, predictions, read_record,
                    statistics_record)

AGREE_SIGMAS = 2.0      # a coupling agrees when every |predicted - measured| <= 2 sigma


def run_record(run, cell: str, seed: int, windows, window: int) -> dict | None:
    """One run's record as the workflow's run_statistics rule writes it (stats.json),
    made here from the run folder where the rule has not run (a carried run, or one
    under way).  A run short of its last window counts at the windows it has reached,
    marked "in_progress"; a window's taps do not change once written.  None for a run
    that has not reached a window.  windows: whole taps (a Run's windows)."""
    run = RunFolder.of(run)
    folder = run.path
    if (folder / "stats.json").exists():
        return {"cell": cell, "seed": seed, **read_record((folder / "stats.json").read_text())}
    status = {"status": "ok"}
    if (folder / "status.json").exists():
        status.update(json.loads((folder / "status.json").read_text()))
        if status.get("status") != "ok":
            return statistics_record(cell, seed, status, run, [], window)
    done = run.taps_done
    reached = [S for S in windows if S <= done]
    if not reached:
        return None
    status.update(taps_done=done, in_progress=done < max(windows))
    return statistics_record(cell, seed, status, run, reached, window)


def study_mismatches(out: Path, plan, runs=None) -> tuple[list[str], list[str]]:
    """(missing, wrong): the plan's runs (or those given) that have no run folder under
    out/runs, and those whose cell.txt holds another cell, seed, grains or deck value
    than the config asks; each a line naming the run."""
    missing, wrong = [], []
    config = plan.config
    deck = {**(config.get("deck") or {})}
    defaults_of = {}         # each deck file read once
    for run in sorted(plan.runs if runs is None else runs, key=lambda r: r.key):
        cell, seed, parsed = run.cell.name, run.seed, run.cell
        folder = run.path(out)
        if not (folder / "taps.txt").exists():
            missing.append(f"{cell} seed {seed}: no run in {folder}")
            continue
        try:
            held = read_cell(folder)
        except (OSError, ValueError) as err:
            wrong.append(f"{cell} seed {seed}: {err}")
            continue
        # the physics the config leaves to the deck is the deck's default: a run made at
        # another dt (the timestep's reference runs) is another study's, never mixed in
        deck_file = parsed.deck
        if deck_file not in defaults_of:
            defaults_of[deck_file] = deck_defaults(DECKS / deck_file)
        defaults = defaults_of[deck_file]
        # the physics the run's cell.txt records (CellRecord.physics: check_cell's list,
        # data/cell_variables.txt), against the config's deck values or the deck's defaults
        physics = {key: defaults[key] for key in held.physics
                   if key in defaults and key not in deck}
        asked = {"cell": parsed.kind, **parsed.variables,
                 "seed": seed, **deck}
        for key, value in {**asked, **physics}.items():
            have = held.get(key)
            same = (have == value if isinstance(have, str) or key == "cell"
                    else have is not None and math.isclose(float(have), float(value)))
            if not same:
                where = "in the config" if key in asked else "the deck's default"
                wrong.append(f"{cell} seed {seed}: {key} {have} in {folder / 'cell.txt'}, "
                             f"{value} {where}")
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
    reached = [Window(S, window) for S in windows if S <= done]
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
                entry["half_grains"] = tri.half_grains
            except RunFolderError:     # a rows.txt without the triangle counts (tri_ columns)
                pass
        out[w.end] = entry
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


DRIFT_TAPS = 100        # the drift check: the slope of rho_a over the last 100 taps


def drift(series: dict, seeds, part: str, end: int, length: int = DRIFT_TAPS) -> dict | None:
    """The slope of rho_a (of `part`: 'cell', '1', '2') over taps end-length+1..end, per
    realisation, as the change per 100 taps: the mean over the realisations with its
    standard error (their slopes are independent, the taps of one run are not).  None
    when no realisation has every tap of the span, or S < length.  Tapped packings
    compact roughly as ln S: a tail that looks flat can still be drifting, and this says
    by how much."""
    if end < length:
        return None
    window = Window(end, length)
    slopes = []
    for seed in seeds:
        run = series.get(seed)
        if run is None:
            continue
        taps = np.asarray(run["tap"])
        rows = window.contains(taps)
        if rows.sum() == length:
            slopes.append(100.0 * slope(taps[rows], np.asarray(run[part], float)[rows]))
    if not slopes:
        return None
    mean, err = mean_and_error(slopes)
    return {"per_100_taps": float(mean), "err": float(err), "realisations": len(slopes),
            "taps": [window.first, window.end]}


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
    # <A_i> / d_p^2 per half: Fig. 6 draws rho_i against it
    area = {k: rho_dict(window["halves"][k]["area"]["mean"]) for k in ("1", "2")}
    area_err = {k: rho_dict(window["halves"][k]["area"]["stderr"]) for k in ("1", "2")}
    predicted, predicted_err, agree, rms = {}, {}, {}, {}
    for coupling, c in prediction["couplings"].items():
        predicted[coupling] = {k: rho_dict(c["rho"][k]) for k in ("1", "2")}
        errors = c["stderr"] or {k: [math.nan] * 5 for k in ("1", "2")}
        predicted_err[coupling] = {k: rho_dict(errors[k]) for k in ("1", "2")}
        for quantity in ("area", "grains", "grains_per_half_row", "top"):
            if quantity in c:            # predictions made before the halves' shapes: none
                err = c[quantity + "_stderr"] or {"1": math.nan, "2": math.nan}
                for k in ("1", "2"):
                    predicted[coupling][k][quantity] = c[quantity][k]
                    predicted_err[coupling][k][quantity] = err[k]
        if "top_difference" in c:
            predicted[coupling]["top_difference"] = c["top_difference"]
            predicted_err[coupling]["top_difference"] = c["top_difference_stderr"]
        diffs, ok = [], True
        for k in ("1", "2"):
            for i, g in enumerate(GROUPS):
                d = c["rho"][k][i] - measured[k][g]
                sigma = math.hypot(np.nan_to_num(errors[k][i]), np.nan_to_num(measured_err[k][g]))
                diffs.append(d)
                ok = ok and abs(d) <= AGREE_SIGMAS * sigma
        agree[coupling] = bool(ok) if judged else None
        rms[coupling] = float(np.sqrt(np.mean(np.square(diffs))))
    entry = {"measured": measured, "measured_err": measured_err, "area": area,
             "area_err": area_err, "predicted": predicted,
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
    entry["grains_per_row_err"] = {k: float(mean_and_error([h[k] for h in halves])[1])
                                   for k in ("1", "2")}
    triangles = [e["triangle_rho"] for e in extras if "triangle_rho" in e]
    if triangles:
        mean, err = mean_and_error(triangles)
        entry["triangle_rho"], entry["triangle_rho_err"] = rho_dict(mean), rho_dict(err)
        # a run whose rows.txt has no triangle counts has none for that window
        entry["triangle_realisations"] = len(triangles)
    grains = [[e["half_grains"][k] for k in ("1", "2")] for e in extras if "half_grains" in e]
    if grains:           # NaN for the taps of a rows.txt without the halves' grain counts
        mean, err = mean_and_error(grains)
        entry["half_grains"] = {"1": float(mean[0]), "2": float(mean[1])}
        entry["half_grains_err"] = {"1": float(err[0]), "2": float(err[1])}
    tops = [e["top"]["2"] - e["top"]["1"] for e in extras if "top" in e]
    if tops:
        entry["wide_minus_narrow_top"] = float(np.mean(tops))
        entry["wide_minus_narrow_top_err"] = float(mean_and_error(tops)[1])
    entry["shape"] = {c: judge_shape(entry, c) if judged else None for c in predicted}
    return entry


GRAINS_PER_ROW_TOLERANCE = 0.1     # a half's predicted grains per half row, at most this off
TOP_ZERO = 1e-6                    # d_p: a predicted top difference below this has no sign


def judge_shape(entry: dict, coupling: str) -> dict:
    """Does a coupling's shape of the halves match the DEM's: every half's grains per
    half row within GRAINS_PER_ROW_TOLERANCE, and the wide minus narrow top of the
    same sign and within AGREE_SIGMAS combined errors?  Each None where the prediction
    or the measurement has no such number."""
    pred = entry["predicted"][coupling]
    out = {"grains_per_half_row": None, "top_difference": None,
           "predicted_top_difference": None}
    if "grains_per_half_row" in pred["1"]:
        out["grains_per_half_row"] = all(
            abs(pred[k]["grains_per_half_row"] - entry["grains_per_row"][k])
            <= GRAINS_PER_ROW_TOLERANCE for k in ("1", "2"))
    if "top_difference" in pred and "wide_minus_narrow_top" in entry:
        predicted = pred["top_difference"]
        measured = entry["wide_minus_narrow_top"]
        sigma = math.hypot(np.nan_to_num(entry["predicted_err"][coupling]["top_difference"]),
                           np.nan_to_num(entry["wide_minus_narrow_top_err"]))
        out["predicted_top_difference"] = float(predicted)
        # a difference that is 0 by construction (equal tops) has no sign to agree with
        signed = abs(predicted) > TOP_ZERO
        out["top_difference"] = bool(signed and np.sign(predicted) == np.sign(measured)
                                     and abs(predicted - measured) <= AGREE_SIGMAS * sigma)
    return out


def analyse(out: Path, plan, runs=None, resamples: int = 200,
            seed: int = SEED, model: str = "paper", jobs: int = 1) -> dict:
    """The study's result from the workflow's folder `out` (runs/CELL/seedP/): the
    plan's runs (StudyPlan), or the Runs given.  Every run counts at the windows it has reached
    (run_record: the workflow's stats.json, or statistics made from the folder of a run
    not finished), so the page can be made while a study goes on; the aggregate and the
    predictions are tapcell.pipeline.study's."""
    out, config = Path(out), plan.config
    runs = sorted(plan.runs if runs is None else runs, key=lambda r: r.key)
    # The model's cell: the grains and the length of the DEM's.
    M, L = int(config["grains"]), float(config.get("deck", {}).get("length", 69))
    by_run = {}
    folders = {run.key: run.folder(out) for run in runs}
    for run in runs:
        record = run_record(folders[run.key], *run.key, run.windows, plan.window)
        if record is not None:
            by_run[run.key] = record
    records = list(by_run.values())
    agg = aggregate(records)
    cells = {run.cell for run in runs}
    pure = sorted(c.deltas[0] for c in cells if c.kind == "pure")
    coupled = sorted(c.deltas for c in cells if c.kind == "coupled")
    pred = predictions(records, pure, coupled, resamples=resamples, seed=seed, M=M, L=L,
                       model=model, jobs=jobs)
    extras, series = {}, {}
    for run in runs:
        (cell, seed_), folder = run.key, folders[run.key]
        record = by_run.get(run.key, {})
        if record.get("status") != "ok" or not (folder.path / "taps.txt").exists():
            continue
        more = run_extras(folder, run.windows, plan.window)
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
        parsed = Cell.parse(cell)
        kind, deltas, key = parsed.kind, parsed.deltas, parsed.label
        for S, window in entry["windows"].items():
            runs_here = [e[S] for e in extras.get(cell, {}).values() if S in e]
            if not runs_here:
                continue
            if kind == "pure":
                runs_here = [e for e in runs_here if e.get("rho_a") is not None]
                rng = resampling_stream(seed, cell, S)     # the workflow's draws
                done = pure_entry(float(deltas[0]), window, runs_here, resamples, rng,
                                  model=model, M=M, L=L, jobs=jobs)
                if S in paper.get(key, {}):
                    done["paper_X"], done["paper_rho_a"] = paper[key][S]
                done["drift"] = drift(series.get(cell, {}), window["seeds"], "cell", S)
                result["pure"].setdefault(key, {})[S] = done
            else:
                p = pred["coupled"].get(cell, {}).get(S)
                if p:
                    done = coupled_entry(window, p, runs_here)
                    done["drift"] = {k: drift(series.get(cell, {}), window["seeds"], k, S)
                                     for k in ("1", "2")}
                    result["coupled"].setdefault(key, {})[S] = done
    return result
