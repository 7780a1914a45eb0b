"""A DEM run folder as the decks write it (cell.txt, taps.txt, jammed.dump) and as a
carry brings it back (rows.txt): the cell, the compute's columns per tap, the taps done,
and the per-tap series of rho_a, grains per lattice row and, for the coupled cell, what
else is read off a jammed state: the halves' tops and grains and the narrow half's
30-degree triangle counts."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TapcellError
from ..files import write_text_atomic
from ..results import Results
from .dump import dump_box_bounds, open_dump
from .halves import half_tops, in_triangles
from .rows import row_grains
from .taptable import TapTableError, read_tap_table

ROWS = "rows.txt"
TOPS = {"1": "top1", "2": "top2"}      # rows.txt's columns of the coupled halves' tops
HALF_GRAINS = {"1": "grains1", "2": "grains2"}            # ... and of their grains
TRIANGLES = tuple(f"tri_{g}" for g in "abcde")   # the narrow half's triangles, per group
# Columns a carry made before they were carried lacks (NaN for its taps).
LATER_COLUMNS = (*TOPS.values(), *HALF_GRAINS.values(), *TRIANGLES)
HEAD, PER_STRIPE, PER_RANGE = 14, 6, 11   # compute configgroups' vector layout


class RunFolderError(TapcellError):
    """A run folder's files do not hold what is asked of them."""


def read_cell(run: Path) -> dict:
    """The deck's cell.txt: 'cell pure delta 0.3 dp 0.002 ...' as a dict."""
    words = (run / "cell.txt").read_text().split()
    if len(words) % 2 or words[0] != "cell":
        raise ValueError(f"{run / 'cell.txt'}: expected 'cell KIND key value ...'")
    cell = {}
    for key, value in zip(words[::2], words[1::2]):
        try:
            cell[key] = float(value)
        except ValueError:
            cell[key] = value
    return cell


def table_statistics(table: dict, stripes: int) -> dict:
    """rho, <A> per tap, per stripe, and per x-range from the compute's columns."""
    def col(k):
        return table[f"c_cg[{k}]"]
    if "c_cg[1]" not in table:
        raise ValueError("the per-tap table has no compute configgroups columns (c_cg[k])")
    n_values = max(int(name[5:-1]) for name in table if name.startswith("c_cg["))
    ranges = (n_values - HEAD - PER_STRIPE * stripes) // PER_RANGE
    out = {"tap": table["tap"].astype(int),
           "rho": np.column_stack([col(k) for k in range(2, 7)]),
           "area": np.column_stack([col(k) for k in range(7, 12)]),
           "stripe_rho": np.stack([np.column_stack([col(HEAD + PER_STRIPE * s + k)
                                                    for k in range(2, 7)])
                                   for s in range(stripes)], axis=1),
           "range_rho": [], "range_area": []}
    for r in range(ranges):
        base = HEAD + PER_STRIPE * stripes + PER_RANGE * r
        out["range_rho"].append(np.column_stack([col(base + k) for k in range(2, 7)]))
        out["range_area"].append(np.column_stack([col(base + k) for k in range(7, 12)]))
    return out


def taps_done(folder: Path) -> int:
    """The last tap in the run's table (0: none, or the settled filling only).  A table
    that does not parse, or has a tap twice or a gap, raises RunFolderError: it is
    a damaged run, never one to start again."""
    path = Path(folder) / "taps.txt"
    if not path.exists():
        return 0
    try:
        table = read_tap_table(path)
    except (TapTableError, OSError) as err:
        raise RunFolderError(f"{err}; repair it or move the run folder away "
                             "(nothing was changed)") from None
    return int(table["tap"].max()) if len(table["tap"]) else 0


def write_rows(path: Path, taps, columns: dict) -> None:
    """rows.txt: one line per tap, its grains per row for each part ('cell', or the
    coupled cell's halves '1' and '2') and any further per-tap column (the coupled
    cell's COUPLED_STATE)."""
    names = list(columns)
    lines = ["# per jammed state: grains per lattice row (tapcell.dem.rows) per part of the cell"
             " and, for a coupled cell, the top of each half (d_p), its grains and the narrow"
             " half's 30-degree triangle grains per group",
             "tap " + " ".join(names)]
    for k, tap in enumerate(taps):
        lines.append(f"{int(tap)} " + " ".join(f"{columns[p][k]:.6f}" for p in names))
    write_text_atomic(path, "\n".join(lines) + "\n")


def read_rows(path: Path) -> tuple[np.ndarray, dict]:
    """(taps, {column: value per tap}) from rows.txt."""
    path = Path(path)
    lines = [l for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    if not lines or lines[0].split()[0] != "tap":
        raise RunFolderError(f"{path}: expected a header line 'tap PART ...'")
    parts = lines[0].split()[1:]
    try:
        values = np.array([[float(w) for w in l.split()] for l in lines[1:]]).reshape(
            -1, len(parts) + 1)
    except ValueError:
        raise RunFolderError(f"{path}: every line needs a tap and {len(parts)} numbers") from None
    return values[:, 0].astype(int), {p: values[:, i + 1] for i, p in enumerate(parts)}


def merge_rows(frame_taps, frame_columns: dict, carried, end: int, optional=(),
               start: int = 0):
    """Per-tap columns of taps start..end: from the dump's frames where there is one (a
    resumed run's own state), else from a carried rows.txt; raises if a tap has neither.
    A column named in optional may be missing from rows.txt (a carry made without it):
    NaN for the carried taps."""
    by_tap = {}
    if carried is not None:
        taps, columns = carried
        required = set(frame_columns) - set(optional)
        if not required <= set(columns) <= set(frame_columns):
            raise RunFolderError(f"rows.txt has parts {sorted(columns)}, the cell "
                             f"{sorted(frame_columns)}")
        for k, tap in enumerate(taps):
            by_tap[int(tap)] = {p: columns[p][k] if p in columns else np.nan
                                for p in frame_columns}
    for k, tap in enumerate(frame_taps):
        by_tap[int(tap)] = {p: frame_columns[p][k] for p in frame_columns}
    missing = [t for t in range(start, end + 1) if t not in by_tap]
    if missing:
        raise RunFolderError(f"no jammed state (dump frame or rows.txt) of {len(missing)} taps "
                             f"of {start}..{end}, the first {missing[0]}")
    taps = np.arange(start, end + 1)
    return taps, {p: np.array([by_tap[t][p] for t in taps]) for p in frame_columns}


def window_mask(table_taps: np.ndarray, end: int, length: int) -> np.ndarray:
    rows = (table_taps > end - length) & (table_taps <= end)
    if rows.sum() < length:
        raise RunFolderError(f"taps {end - length + 1}..{end} are not all in the table")
    return rows


def window_frames(folder: Path, end: int, length: int, complete: bool = True):
    """The cell, and per jammed state of taps end-length+1..end in jammed.dump its tap,
    positions (m, box origin added) and compute groups; raises if one is missing (unless
    not complete: a carried run's dump starts at its carry point)."""
    folder = Path(folder)
    cell = read_cell(folder)
    table = read_tap_table(folder / "taps.txt")
    rows = window_mask(table["tap"].astype(int), end, length)
    tap_of = dict(zip(table["step"][rows].astype(int), table["tap"][rows].astype(int)))
    frames, seen = [], set()
    dump = folder / "jammed.dump"
    # a carried run has no dump, or an empty one if resumed and stopped before its first
    # new frame
    written = dump.exists() and dump.stat().st_size > 0
    if not complete and not written:
        return cell, frames
    if dump.exists() and not written:
        raise RunFolderError(f"{dump} is empty: no jammed state written yet")
    universe = open_dump(dump, ["c_cg[2]"])
    bounds = dump_box_bounds(dump)
    for frame, ts in enumerate(universe.trajectory):
        step = int(ts.data["step"])
        if step not in tap_of or step in seen:    # a resumed run may repeat frames
            continue
        seen.add(step)
        frames.append((tap_of[step], ts.positions.astype(float) + bounds[frame][:, 0],
                       np.asarray(ts.data["c_cg[2]"]).astype(int)))
    if complete and len(frames) < length:
        raise RunFolderError(f"{folder}/jammed.dump has {len(frames)} of the {length} "
                              f"jammed states of taps {end - length + 1}..{end}")
    return cell, frames


def row_parts(cell: dict) -> dict:
    """x-ranges (d_p) whose grains per row are counted: the pure cell, or each half."""
    L = cell["length"]
    return ({"cell": (0.0, L)} if cell["cell"] == "pure"
            else {"1": (0.25 * L, 0.75 * L), "2": (0.75 * L, 0.25 * L)})


def coupled_state(pos: np.ndarray, group: np.ndarray, L: float, dp: float) -> list:
    """What the carry keeps of a coupled jammed state besides its rows: the top of each
    half (d_p), the grains in each half, and the narrow half's grains in its 30-degree
    triangles per group a..e (in_triangles; positions and lengths in m)."""
    n1, n2, top1, top2 = half_tops(pos, L, dp)
    inside = in_triangles(pos[:, 0], pos[:, 2], 0.25 * L, 0.75 * L, pos[:, 2].max(), dp)
    counts = np.bincount(group[inside & (group > 0)], minlength=6)[1:6]
    return [top1, top2, n1, n2, *counts]


COUPLED_STATE = (TOPS["1"], TOPS["2"], HALF_GRAINS["1"], HALF_GRAINS["2"], *TRIANGLES)


def frame_columns(cell: dict, frames) -> dict:
    """Per frame: grains per row of each part (_row_parts) and, for the coupled cell,
    coupled_state under the carry's column names."""
    dp, L = cell["dp"], cell["length"]
    columns = {key: np.array([row_grains(pos[:, 0] / dp, pos[:, 2] / dp, L, lo, hi)
                              for _, pos, _ in frames])
               for key, (lo, hi) in row_parts(cell).items()}
    if cell["cell"] == "coupled":
        state = np.array([coupled_state(pos, group, L * dp, dp) for _, pos, group in frames],
                         dtype=float).reshape(-1, len(COUPLED_STATE))
        columns.update({name: state[:, k] for k, name in enumerate(COUPLED_STATE)})
    return columns


def carried_columns(folder: Path, frames, start: int, end: int) -> tuple:
    """(taps, columns) of taps start..end: frame_columns of the dump's frames, the
    carried rows.txt for taps without one (before the carry point)."""
    folder = Path(folder)
    cell = read_cell(folder)
    carried = read_rows(folder / ROWS) if (folder / ROWS).exists() else None
    try:
        return merge_rows([tap for tap, _, _ in frames], frame_columns(cell, frames),
                          carried, end, optional=LATER_COLUMNS, start=start)
    except RunFolderError as err:
        raise RunFolderError(f"{folder}: {err}") from None


def tap_series(folder: Path, end: int) -> Results:
    """rho_a and grains per row of every tap up to end (tap 0: the settled filling):
    the pure cell's ('cell'), or each half's of the coupled cell ('1', '2'), to show
    whether a window sits on a plateau and in which row state; for the coupled cell
    also the top of each half per tap (d_p; None for a pure cell), the paper's
    equal-height premise.  Taps without a dump frame take these from the run's carried
    rows.txt (tapcell.dem.carry); tops missing there (a carry without them) are NaN.
    columns: every per-tap column the carry keeps (frame_columns)."""
    folder = Path(folder)
    stats = table_statistics(read_tap_table(folder / "taps.txt"), stripes=9)
    rows = stats["tap"] <= end
    cell, frames = window_frames(folder, end, end + 1, complete=False)
    row_tap, columns = carried_columns(folder, frames, 0, end)
    row_grains = {key: columns[key] for key in row_parts(cell)}
    top = None
    if cell["cell"] == "pure":
        rho_a = {"cell": stats["rho"][rows, 0]}
    elif len(stats["range_rho"]) < 2:
        raise RunFolderError(f"{folder}: the coupled table has no per-half x-ranges")
    else:
        rho_a = {key: stats["range_rho"][r][rows, 0] for key, r in (("1", 0), ("2", 1))}
        top = {key: columns[name] for key, name in TOPS.items()}
    return Results(tap=stats["tap"][rows], rho_a=rho_a, row_tap=row_tap,
                   row_grains=row_grains, top=top, length=float(cell["length"]),
                   columns=columns)
