"""Averages over a window of taps of one run: rho_i and <A_i> (per half in the coupled
cell), grains per lattice row, and the narrow half's 30-degree triangles with the tops
of both halves."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import Results
from ..stats import mean_and_error
from .halves import half_tops, in_triangles
from .runfolder import (RunFolderError, read_cell, table_statistics, window_frames,
                        window_mask)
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
    """rho_i of the narrow half in its 30-degree triangles (in_triangles), from the
    compute's per-atom groups in jammed.dump, over the taps of the window; and the
    top of each half (top_height, in d_p), the paper's equal-height premise, and the
    grains in each half (the halves may trade grains)."""
    cell, frames = window_frames(folder, end, length)
    dp, L = cell["dp"], cell["length"] * cell["dp"]
    xa, xb = 0.25 * L, 0.75 * L
    per_tap, grains, tops, counts_per_half = [], [], [], []
    for _, pos, group in frames:
        mask = in_triangles(pos[:, 0], pos[:, 2], xa, xb, pos[:, 2].max(), dp) & (group > 0)
        counts = np.bincount(group[mask], minlength=6)[1:6].astype(float)
        per_tap.append(counts / counts.sum() if counts.sum() > 0 else np.full(5, np.nan))
        grains.append(int(mask.sum()))
        n1, n2, top1, top2 = half_tops(pos, L, dp)
        counts_per_half.append([n1, n2])
        tops.append([top1, top2])
    rho, err = mean_and_error(np.array(per_tap))
    top, top_err = mean_and_error(np.array(tops))
    return Results(rho=rho, rho_err=err, grains=float(np.mean(grains)),
                   top={"1": float(top[0]), "2": float(top[1])},
                   top_err={"1": float(top_err[0]), "2": float(top_err[1])},
                   half_grains={"1": float(np.mean(counts_per_half, axis=0)[0]),
                                "2": float(np.mean(counts_per_half, axis=0)[1])})
