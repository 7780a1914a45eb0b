"""Averages over a window of taps of one run: rho_i and <A_i> (per half in the coupled
cell), grains per lattice row, and the narrow half's 30-degree triangles with the tops
of both halves.  Each takes a run folder (a RunFolder, or its path) and a Window."""

from __future__ import annotations

import numpy as np

from ..results import Results
from ..stats import mean_and_error
from .carried_rows import HALF_GRAINS, TOPS, TRIANGLES, RunFolderError
from .runfolder import RunFolder, Window


def present_areas(area: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """Per-tap group areas, NaN where the group has no grain (the compute reports 0)."""
    return np.where(rho > 0, area, np.nan)


def measure(run, window: Window) -> Results:
    """rho_i and <A_i> (d_p^2) over the window's taps; the coupled cell per half
    ('1': the narrow middle, x-range 1 of the deck; '2': the outer part)."""
    run = RunFolder.of(run)
    cell, stats = run.cell, run.stats
    rows = window.mask(stats["tap"])
    out = Results(kind=cell.kind, cell=cell, taps=(window.first, window.end))
    if out.kind == "pure":
        out.rho, out.rho_err = mean_and_error(stats["rho"][rows])
        out.area, out.area_err = mean_and_error(present_areas(stats["area"][rows],
                                                        stats["rho"][rows]))
    else:
        if len(stats["range_rho"]) < 2:
            raise RunFolderError(f"{run}: the coupled table has no per-half x-ranges")
        out.halves = {}
        for key, r in (("1", 0), ("2", 1)):
            rho, rho_err = mean_and_error(stats["range_rho"][r][rows])
            area, area_err = mean_and_error(present_areas(stats["range_area"][r][rows],
                                                    stats["range_rho"][r][rows]))
            out.halves[key] = Results(rho=rho, rho_err=rho_err, area=area, area_err=area_err)
    out.height = float(run.table["height"][rows].mean())
    return out


def window_rows(series: Results, window: Window) -> Results:
    """Grains per lattice row over the window's taps, from a run's series
    (RunFolder.series): the whole pure cell ('cell'; L at N = L), or each half of the
    coupled cell ('1', '2'; L/2 each)."""
    rows = window.contains(series.row_tap)
    per_row = {key: mean_and_error(v[rows]) for key, v in series.row_grains.items()}
    return Results(grains={k: float(m) for k, (m, _) in per_row.items()},
                   grains_err={k: float(e) for k, (_, e) in per_row.items()},
                   length=series.length)


def triangle_statistics(run, window: Window) -> Results:
    """rho_i of the narrow half in its 30-degree triangles (in_triangles), over the taps
    of the window; the top of each half (top_height, in d_p), the paper's equal-height
    premise, and the grains in each half (the halves may trade grains).  Per tap from
    the compute's per-atom groups in jammed.dump, or from rows.txt for taps carried
    without their dump (runfolder.coupled_state)."""
    run = RunFolder.of(run)
    if run.cell.kind != "coupled":
        raise RunFolderError(f"{run}: triangle statistics are the coupled cell's, "
                             f"this is a {run.cell.kind} cell")
    taps, columns = run.columns(window)
    try:
        return triangle_window(taps, columns, window)
    except RunFolderError as err:
        raise RunFolderError(f"{run}: {err}") from None


def triangle_window(taps, columns: dict, window: Window) -> Results:
    """triangle_statistics from per-tap columns (runfolder.COUPLED_STATE by tap, as
    RunFolder.columns or a series' .columns give them)."""
    in_window = window.mask(np.asarray(taps))
    counts = np.column_stack([columns[name] for name in TRIANGLES])[in_window]
    if not np.isfinite(counts).all():
        raise RunFolderError(f"{window} have neither a dump "
                             "frame nor triangle counts in rows.txt (a rows.txt without tri_ columns)")
    totals = counts.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        per_tap = np.where(totals[:, None] > 0, counts / totals[:, None], np.nan)
    rho, err = mean_and_error(per_tap)
    tops = np.column_stack([columns[TOPS[k]] for k in ("1", "2")])[in_window]
    top, top_err = mean_and_error(tops)
    return Results(rho=rho, rho_err=err, grains=float(totals.mean()),
                   top={"1": float(top[0]), "2": float(top[1])},
                   top_err={"1": float(top_err[0]), "2": float(top_err[1])},
                   half_grains={k: float(np.mean(np.asarray(columns[HALF_GRAINS[k]])[in_window]))
                                for k in ("1", "2")})
