"""What a carry keeps of a run's jammed states beside its table (tapcell.dem.carry), so
that a run resumed on another machine, whose dump starts at the carry point, still has
every tap: rows.txt (per tap the grains per lattice row of each part, for the coupled
cell its halves' tops and grains and the narrow half's triangles, and the grains that
changed wall) and sides.txt (the side of every grain in the last jammed state)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TapcellError
from ..files import number_rows, write_text_atomic

ROWS = "rows.txt"
TOPS = {"1": "top1", "2": "top2"}      # rows.txt's columns of the coupled halves' tops
HALF_GRAINS = {"1": "grains1", "2": "grains2"}            # ... and of their grains
TRIANGLES = tuple(f"tri_{g}" for g in "abcde")   # the narrow half's triangles, per group
SWITCHED = "switched"      # rows.txt's column of the grains that changed wall in the tap
# The last jammed state's side of every grain, kept by a carry so that the first tap after
# a resume on another machine (whose dump starts there) still counts its wall switches.
SIDES = "sides.txt"
# Columns that a rows.txt may lack (NaN for its taps): the coupled state beyond the rows,
# and the wall switches.
LATER_COLUMNS = (*TOPS.values(), *HALF_GRAINS.values(), *TRIANGLES, SWITCHED)


class RunFolderError(TapcellError):
    """A run folder's files do not hold what is asked of them."""


def write_rows(path: Path, taps, columns: dict) -> None:
    """rows.txt: one line per tap, its grains per row for each part ('cell', or the
    coupled cell's halves '1' and '2') and any further per-tap column (the coupled
    cell's COUPLED_STATE)."""
    names = list(columns)
    lines = ["# per jammed state: grains per lattice row (tapcell.dem.rows) per part of the cell"
             " and, for a coupled cell, the top of each half (d_p), its grains and the narrow"
             " half's 30-degree triangle grains per group; the grains that changed wall in the"
             " tap (switched; NaN where the state before is not known)",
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
        values = number_rows([l.split() for l in lines[1:]], len(parts) + 1)
    except ValueError as err:
        raise RunFolderError(f"{path}: {err}: every line needs a tap and {len(parts)} "
                             "numbers") from None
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


def wall_switches(before: np.ndarray, after: np.ndarray) -> int:
    """Grains whose side (0 front, 1 rear; one per grain in id order) differs between two
    jammed states of the same grains."""
    before, after = np.asarray(before), np.asarray(after)
    if before.shape != after.shape:
        raise RunFolderError(f"two jammed states of {before.size} and {after.size} grains: "
                             "not the same grains")
    return int(np.count_nonzero(before != after))


def write_sides(path: Path, tap: int, side: np.ndarray) -> None:
    """sides.txt: the tap of a jammed state and the side of each of its grains in id order,
    one character each (0 front, 1 rear)."""
    text = "".join("1" if s else "0" for s in np.asarray(side).astype(int))
    write_text_atomic(path, f"# tapcell: side of every grain (id order, 0 front, 1 rear) "
                            f"in the jammed state of tap {int(tap)}\n{int(tap)}\n{text}\n")


def read_sides(path: Path) -> tuple[int, np.ndarray]:
    """(tap, side per grain) from sides.txt."""
    lines = [l for l in Path(path).read_text().splitlines() if l and not l.startswith("#")]
    if len(lines) != 2 or not lines[0].isdigit() or set(lines[1]) - {"0", "1"}:
        raise RunFolderError(f"{path}: expected a tap and a line of 0s and 1s")
    return int(lines[0]), (np.frombuffer(lines[1].encode(), dtype=np.uint8)
                           == ord("1")).astype(np.int8)
