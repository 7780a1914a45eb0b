"""A DEM run folder as the decks write it (cell.txt, taps.txt, jammed.dump) and as a
carry brings it back (rows.txt): the cell, the compute's columns per tap, the taps done,
and the per-tap series of rho_a, grains per lattice row and, for the coupled cell, what
else is read off a jammed state: the halves' tops and grains and the narrow half's
30-degree triangle counts, and the grains that changed wall (front <-> rear) since the
jammed state before.

`RunFolder` reads each file once and keeps it; `Window` is the one rule for which taps
an average takes (the last `length` taps up to S)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..results import Results
from .carried_rows import (HALF_GRAINS, LATER_COLUMNS, ROWS, SIDES, SWITCHED, TOPS,
                           TRIANGLES, RunFolderError, merge_rows, read_rows, read_sides,
                           wall_switches)
from .cell import CellRecord
from .dump import dump_box_bounds, dump_columns, dump_steps, open_dump
from .halves import half_tops, in_triangles
from .rows import row_grains
from .taptable import TapTable, TapTableError, read_tap_table



@dataclass(frozen=True)
class Window:
    """Taps end-length+1..end: the last `length` jammed states up to tap `end` (S), the
    one rule every average over taps uses.  Tap 0 is the settled filling.

    >>> w = Window(100, 10)
    >>> w.first, w.key
    (91, '100')
    """

    end: int
    length: int

    def __post_init__(self):
        for name in ("end", "length"):
            value = getattr(self, name)
            if isinstance(value, bool) or int(value) != value:
                raise ValueError(f"window {name} must be a whole number of taps, got {value!r}")
            object.__setattr__(self, name, int(value))
        if self.length < 1 or self.first < 0:
            raise ValueError(f"a window of {self.length} taps ending at tap {self.end} "
                             "needs 1 <= length <= end + 1")

    @classmethod
    def upto(cls, end: int) -> "Window":
        """Every tap from the settled filling (0) to end."""
        return cls(end, int(end) + 1)

    @property
    def first(self) -> int:
        return self.end - self.length + 1

    @property
    def key(self) -> str:
        """The window's name at the JSON edge: its last tap as text."""
        return str(self.end)

    def __str__(self) -> str:
        return f"taps {self.first}..{self.end}"

    def contains(self, taps) -> np.ndarray:
        taps = np.asarray(taps)
        return (taps >= self.first) & (taps <= self.end)

    def mask(self, taps) -> np.ndarray:
        """contains(taps), raising RunFolderError unless every tap of the window is there."""
        rows = self.contains(taps)
        if rows.sum() < self.length:
            raise RunFolderError(f"{self} are not all in the table")
        return rows


def taps_between(taps, first: int | None = None, last: int | None = None,
                 where: str = "the dump") -> list[int]:
    """The taps of `taps` (a dump's jammed states) from first to last, each end None for
    the data's own.  An end outside the data, a reversed pair, or a selection of none is
    a RunFolderError that names it: never an empty or a clipped selection in silence."""
    held = sorted(set(int(t) for t in taps))
    if not held:
        raise RunFolderError(f"{where} holds no jammed state")
    if first is not None and last is not None and last < first:
        raise RunFolderError(f"the last tap asked, {last}, is before the first, {first}")
    for name, value in (("first", first), ("last", last)):
        if value is not None and not held[0] <= value <= held[-1]:
            raise RunFolderError(f"the {name} tap asked, {value}, is outside {where}'s "
                                 f"jammed states (taps {held[0]}..{held[-1]})")
    chosen = [t for t in held if (first is None or t >= first) and (last is None or t <= last)]
    if not chosen:
        raise RunFolderError(f"{where} holds no jammed state of taps {first}..{last}")
    return chosen


def run_path(out, cell, seed) -> Path:
    """A study's run folder, OUT/runs/CELL/seedP: the one place the layout is written
    (the workflow's patterns pass "{cell}" and "{seed}")."""
    return Path(out) / "runs" / str(cell) / f"seed{seed}"


def read_cell(run: Path) -> CellRecord:
    """The deck's cell.txt: 'cell pure delta 0.3 dp 0.002 ...' as a CellRecord (a
    mapping of its words, numbers as floats, with its Cell and physics)."""
    words = (run / "cell.txt").read_text().split()
    if len(words) % 2 or words[0] != "cell":
        raise ValueError(f"{run / 'cell.txt'}: expected 'cell KIND key value ...'")
    cell = {}
    for key, value in zip(words[::2], words[1::2]):
        try:
            cell[key] = float(value)
        except ValueError:
            cell[key] = value
    return CellRecord(cell, source=str(run / "cell.txt"))


def table_statistics(table: TapTable, compute: str = "cg") -> dict:
    """rho, <A> per tap, per stripe, and per x-range from compute configgroups' columns,
    laid out as the table's header says (TapTable.layout)."""
    if f"c_{compute}[1]" not in table:
        raise TapTableError(f"{table.path}: the per-tap table has no compute configgroups "
                            f"columns (c_{compute}[k])")
    layout = table.layout(compute)

    def block(base, first):
        return np.column_stack([table[layout.column(compute, base + first + g)]
                                for g in range(5)])
    return {"tap": table["tap"].astype(int),
            "rho": block(0, layout.rho_a), "area": block(0, layout.area_a),
            "stripe_rho": np.stack([block(layout.stripe(s), layout.rho_a)
                                    for s in range(layout.stripes)], axis=1),
            "range_rho": [block(layout.range(r), layout.rho_a) for r in range(layout.ranges)],
            "range_area": [block(layout.range(r), layout.area_a)
                           for r in range(layout.ranges)]}


def taps_done(folder: Path) -> int:
    """The last tap in the run's table (0: none, or the settled filling only).  A table
    that does not parse, or has a tap twice or a gap, raises RunFolderError: it is
    a damaged run, never one to start again."""
    return RunFolder(folder).taps_done


def row_parts(cell: CellRecord) -> dict:
    """x-ranges (d_p) whose grains per row are counted: the pure cell, or each half."""
    L = cell["length"]
    return ({"cell": (0.0, L)} if cell.kind == "pure"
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


def frame_columns(cell: CellRecord, frames) -> dict:
    """Per frame: grains per row of each part (_row_parts) and, for the coupled cell,
    coupled_state under the carry's column names."""
    dp, L = cell["dp"], cell["length"]
    columns = {key: np.array([row_grains(pos[:, 0] / dp, pos[:, 2] / dp, L, lo, hi)
                              for _, pos, _ in frames])
               for key, (lo, hi) in row_parts(cell).items()}
    if cell.kind == "coupled":
        state = np.array([coupled_state(pos, group, L * dp, dp) for _, pos, group in frames],
                         dtype=float).reshape(-1, len(COUPLED_STATE))
        columns.update({name: state[:, k] for k, name in enumerate(COUPLED_STATE)})
    return columns


class RunFolder:
    """One run folder, each of its files read once when first asked for: the cell
    (cell.txt), the per-tap table (taps.txt) and its compute statistics, the carried
    rows (rows.txt) and the jammed states in jammed.dump.

    >>> run = RunFolder("out/pure_0.3")            # doctest: +SKIP
    >>> run.taps_done, run.series(run.taps_done).rho_a["cell"][-1]   # doctest: +SKIP
    """

    def __init__(self, path):
        self.path = Path(path)

    @classmethod
    def of(cls, run) -> "RunFolder":
        """run itself if it is a RunFolder, else the RunFolder at that path."""
        return run if isinstance(run, RunFolder) else cls(run)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __str__(self) -> str:
        return str(self.path)

    @cached_property
    def cell(self) -> CellRecord:
        """cell.txt: its words, its Cell (.cell) and its physics (.physics)."""
        return read_cell(self.path)

    @cached_property
    def table(self) -> TapTable:
        return read_tap_table(self.path / "taps.txt")

    @cached_property
    def stats(self) -> dict:
        """table_statistics of the table."""
        return table_statistics(self.table)

    @property
    def taps_done(self) -> int:
        """The last tap in the table (0: the settled filling only, or no table); a
        damaged table raises RunFolderError (see the module function taps_done)."""
        if not (self.path / "taps.txt").exists():
            return 0
        try:
            taps = self.table["tap"]
        except (TapTableError, OSError) as err:
            raise RunFolderError(f"{err}; repair it or move the run folder away "
                                 "(nothing was changed)") from None
        return int(taps.max()) if len(taps) else 0

    @cached_property
    def carried_rows(self):
        """(taps, columns) of rows.txt, or None for a run that was never carried."""
        return read_rows(self.path / ROWS) if (self.path / ROWS).exists() else None

    @property
    def _tap_of_step(self) -> dict:
        return dict(zip(self.table["step"].astype(int), self.table["tap"].astype(int)))

    def dump_taps(self) -> list[int]:
        """The taps of the table that jammed.dump holds a frame of, read from the dump's
        steps alone (no frame is parsed); none for a run without a dump."""
        dump = self.path / "jammed.dump"
        if not dump.exists() or dump.stat().st_size == 0:
            return []
        tap_of = self._tap_of_step
        return [tap_of[step] for step in dump_steps(dump) if step in tap_of]

    def tap_frames(self, columns):
        """Every frame of jammed.dump whose step is a tap of the table, the first of a
        repeated step (a resumed run may write a frame twice), with the dump's per-atom
        `columns`: yields (tap, step, ids, positions in m with the box origin added,
        {column: values}, box bounds).  Nothing for a run without a dump (a carried run,
        or one resumed and stopped before its first new frame)."""
        dump = self.path / "jammed.dump"
        if not dump.exists() or dump.stat().st_size == 0:
            return
        tap_of = self._tap_of_step
        universe = open_dump(dump, list(columns))
        bounds = dump_box_bounds(dump)
        seen = set()
        for frame, ts in enumerate(universe.trajectory):
            step = int(ts.data["step"])
            if step not in tap_of or step in seen:
                continue
            seen.add(step)
            yield (tap_of[step], step, universe.atoms.ids,
                   ts.positions.astype(float) + bounds[frame][:, 0],
                   {c: np.array(ts.data[c]) for c in columns}, bounds[frame])

    @cached_property
    def _dump_states(self) -> list:
        """Every jammed state of tap_frames: (tap, positions in m with the box origin
        added, compute groups, compute sides or None for a dump without them)."""
        dump = self.path / "jammed.dump"
        has_side = dump.exists() and "c_cg[3]" in dump_columns(dump)
        columns = ["c_cg[2]", "c_cg[3]"] if has_side else ["c_cg[2]"]
        return [(tap, pos, data["c_cg[2]"].astype(int),
                 data["c_cg[3]"].astype(np.uint8) if has_side else None)
                for tap, _, _, pos, data, _ in self.tap_frames(columns)]

    @property
    def jammed_states(self) -> list:
        """(tap, positions in m, groups, sides or None) of every jammed state in the dump
        whose step is a tap of the table, in tap order as written."""
        return self._dump_states

    @property
    def _dump_frames(self) -> list:
        """_dump_states without the sides: (tap, positions, groups)."""
        return [state[:3] for state in self._dump_states]

    @cached_property
    def carried_sides(self):
        """(tap, side per grain) of sides.txt, or None for a run without one."""
        return read_sides(self.path / SIDES) if (self.path / SIDES).exists() else None

    def last_sides(self):
        """(tap, side per grain) of the latest jammed state this folder knows: the dump's
        last frame with sides, else sides.txt; None if neither."""
        known = [(tap, side) for tap, _, _, side in self._dump_states if side is not None]
        if self.carried_sides is not None:
            known.append(self.carried_sides)
        return max(known, key=lambda k: k[0]) if known else None

    def _switches(self, taps) -> np.ndarray:
        """Wall switches of each tap in taps: against the dump frame of the tap before,
        or the carried sides.txt of that tap; NaN where neither holds a side."""
        side_of = {tap: side for tap, _, _, side in self._dump_states if side is not None}
        if self.carried_sides is not None:
            side_of.setdefault(*self.carried_sides)
        return np.array([wall_switches(side_of[t - 1], side_of[t])
                         if t in side_of and t - 1 in side_of else np.nan
                         for t in taps], dtype=float)

    def frames(self, window: Window, complete: bool = True) -> list:
        """The dump's jammed states of the window's taps (see _dump_frames); raises if
        one is missing, unless not complete (a carried run's dump starts at its carry
        point)."""
        window.mask(self.table["tap"].astype(int))
        dump = self.path / "jammed.dump"
        if complete and dump.exists() and dump.stat().st_size == 0:
            raise RunFolderError(f"{dump} is empty: no jammed state written yet")
        if complete and not dump.exists():
            raise RunFolderError(f"{dump}: no such file (a carried run keeps its jammed "
                                 "states in rows.txt, not as frames)")
        frames = [f for f in self._dump_frames if window.first <= f[0] <= window.end]
        if complete and len(frames) < window.length:
            raise RunFolderError(f"{dump} has {len(frames)} of the {window.length} "
                                 f"jammed states of {window}")
        return frames

    def columns(self, window: Window) -> tuple:
        """(taps, columns) of the window's taps: frame_columns of the dump's frames, the
        carried rows.txt for taps without one (before the carry point)."""
        frames = self.frames(window, complete=False)
        taps = [tap for tap, _, _ in frames]
        columns = {**frame_columns(self.cell, frames), SWITCHED: self._switches(taps)}
        try:
            return merge_rows(taps, columns,
                              self.carried_rows, window.end, optional=LATER_COLUMNS,
                              start=window.first)
        except RunFolderError as err:
            raise RunFolderError(f"{self.path}: {err}") from None

    def series(self, end: int) -> Results:
        """rho_a and grains per row of every tap up to end (tap 0: the settled filling):
        the pure cell's ('cell'), or each half's of the coupled cell ('1', '2'), to show
        whether a window sits on a plateau and in which row state; for the coupled cell
        also the top of each half per tap (d_p; None for a pure cell), the paper's
        equal-height premise.  Taps without a dump frame take these from the run's
        carried rows.txt (tapcell.dem.carry); tops missing there (a carry without them)
        are NaN.  columns: every per-tap column the carry keeps (frame_columns)."""
        stats, cell = self.stats, self.cell
        rows = stats["tap"] <= end
        row_tap, columns = self.columns(Window.upto(end))
        row_grains = {key: columns[key] for key in row_parts(cell)}
        top = None
        if cell.kind == "pure":
            rho_a = {"cell": stats["rho"][rows, 0]}
        elif len(stats["range_rho"]) < 2:
            raise RunFolderError(f"{self.path}: the coupled table has no per-half x-ranges")
        else:
            rho_a = {key: stats["range_rho"][r][rows, 0] for key, r in (("1", 0), ("2", 1))}
            top = {key: columns[name] for key, name in TOPS.items()}
        return Results(tap=stats["tap"][rows], rho_a=rho_a, row_tap=row_tap,
                       row_grains=row_grains, top=top, length=float(cell["length"]),
                       columns=columns)

