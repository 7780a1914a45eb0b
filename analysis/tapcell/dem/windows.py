"""Averages over a window of taps of one run: rho_i and <A_i> (per half in the coupled
cell), grains per lattice row, and the narrow half's 30-degree triangles with the tops
of both halves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import Results
from ..stats import mean_and_error
from .runfolder import (HALF_GRAINS, TOPS, TRIANGLES, RunFolderError, carried_columns,
                        read_cell, table_statistics, window_frames, window_mask)
from .taptable import read_tap_table


def _areas(area: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """Per-tap group areas, NaN where the group has no grain (the compute reports 0)."""
    return np.where(rho > 0, area, np.nan)


def measure(folder: Path, end: int, length: int) -> Results:
    """rho_i and <A_i> (d_p^2) over taps end-length+1..end; the coupled cell per half
    ('1': the narrow middle, x-range 1 of the deck; '2': the outer part)."""
    folder = Path(folder)
    cell = read_cell(folder)
    table = read_tap_table(folder / "taps.txt")
    stats = table_statistics(table, stripes=9)
    rows = window_mask(stats["tap"], end, length)
    out = Results(kind=cell["cell"], cell=cell, taps=(end - length + 1, end))
    if out.kind == "pure":
        out.rho, out.rho_err = mean_and_error(stats["rho"][rows])
        out.area, out.area_err = mean_and_error(_areas(stats["area"][rows],
                                                        stats["rho"][rows]))
    else:
        if len(stats["range_rho"]) < 2:
            raise RunFolderError(f"{folder}: the coupled table has no per-half x-ranges")
        out.halves = {}
        for key, r in (("1", 0), ("2", 1)):
            rho, rho_err = mean_and_error(stats["range_rho"][r][rows])
            area, area_err = mean_and_error(_areas(stats["range_area"][r][rows],
                                                    stats["range_rho"][r][rows]))
            out.halves[key] = Results(rho=rho, rho_err=rho_err, area=area, area_err=area_err)
    out.height = float(table["height"][rows].mean())
    return out


def window_rows(series: Results, end: int, length: int) -> Results:
    """Grains per lattice row over taps end-length+1..end, from a run's tap_series:
    the whole pure cell ('cell'; L at N = L), or each half of the coupled cell ('1',
    '2'; L/2 each)."""
    rows = (series.row_tap > end - length) & (series.row_tap <= end)
    per_row = {key: mean_and_error(v[rows]) for key, v in series.row_grains.items()}
    return Results(grains={k: float(m) for k, (m, _) in per_row.items()},
                   grains_err={k: float(e) for k, (_, e) in per_row.items()},
                   length=series.length)


def triangle_statistics(folder: Path, end: int, length: int) -> Results:
    """rho_i of the narrow half in its 30-degree triangles (in_triangles), over the taps
    of the window; the top of each half (top_height, in d_p), the paper's equal-height
    premise, and the grains in each half (the halves may trade grains).  Per tap from
    the compute's per-atom groups in jammed.dump, or from rows.txt for taps carried
    without their dump (runfolder.coupled_state)."""
    folder = Path(folder)
    cell, frames = window_frames(folder, end, length, complete=False)
    if cell["cell"] != "coupled":
        raise RunFolderError(f"{folder}: triangle statistics are the coupled cell's, "
                             f"this is a {cell['cell']} cell")
    taps, columns = carried_columns(folder, frames, end - length + 1, end)
    try:
        return triangle_window(taps, columns, end, length)
    except RunFolderError as err:
        raise RunFolderError(f"{folder}: {err}") from None


def triangle_window(taps, columns: dict, end: int, length: int) -> Results:
    """triangle_statistics from per-tap columns (runfolder.COUPLED_STATE by tap, as
    carried_columns or a tap_series' .columns give them)."""
    in_window = window_mask(np.asarray(taps), end, length)
    counts = np.column_stack([columns[name] for name in TRIANGLES])[in_window]
    if not np.isfinite(counts).all():
        raise RunFolderError(f"taps {end - length + 1}..{end} have neither a dump "
                             "frame nor triangle counts in rows.txt (carried before it held them)")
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
