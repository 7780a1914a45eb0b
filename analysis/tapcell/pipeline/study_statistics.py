"""A study's statistics: each run's per-window means (run_statistics, the record the
workflow writes as stats.json), their aggregation over realisations with standard
errors (aggregate), and the study's JSON files read back (read_record, read_aggregate,
read_predictions; strict JSON's nulls as NaN)."""

from __future__ import annotations

import json
from pathlib import Path

from ..dem.runfolder import RunFolder, Window
from ..dem.windows import measure
from ..errors import TapcellError
from ..stats import nan_for_null, summary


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


def windows_of(runs) -> list[int]:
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
            for S in windows_of(cell["runs"]):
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
