"""Carry DEM runs from one machine to the next when the work tree does not survive.

A full-size coupling experiment to S = 300 needs more than one sitting of two cores, and a
run folder (out/, about 0.76 MB of dump per jammed state of 6003 grains) is not kept
between sittings.  A carry folder holds, per run, what resuming it and analysing it later
need, small enough to commit:

- ``tap.restart.xz``: the restart file (LIGGGHTS reads it uncompressed: unpack restores it);
- ``taps.txt`` and ``cell.txt``: the per-tap table (rho_i of every tap) and the cell;
- ``rows.txt``: grains per lattice row of every tap whose jammed state is in the run's dump
  (or came with an earlier carry), and for the coupled cell the top of each half, so that
  the per-tap series survives without the dump.

The dump stays behind: a window analysed after unpacking must lie after the carry point.
"""

from __future__ import annotations

import lzma
import shutil
import zlib
from pathlib import Path

import numpy as np

ROWS = "rows.txt"
TOPS = {"1": "top1", "2": "top2"}      # rows.txt's columns of the coupled halves' tops
RESTART = "tap.restart"
COPIED = ("taps.txt", "cell.txt")
# fix tap's record of the restart file (size, CRC-32, tap), and small summaries that a
# run folder may hold (the timestep study's largest overlaps): carried when they are there.
RESTART_RECORD = RESTART + ".check"
OPTIONAL = (RESTART_RECORD, "overlap_max.txt")


class CarryError(RuntimeError):
    """A run cannot be packed or unpacked as asked."""


def write_rows(path: Path, taps, columns: dict) -> None:
    """rows.txt: one line per tap, its grains per row for each part ('cell', or the
    coupled cell's halves '1' and '2') and any further per-tap column (the halves'
    tops 'top1', 'top2', d_p)."""
    names = list(columns)
    lines = ["# per jammed state: grains per lattice row (tapcell.rows) per part of the cell"
             " and, for a coupled cell, the top of each half (d_p)",
             "tap " + " ".join(names)]
    for k, tap in enumerate(taps):
        lines.append(f"{int(tap)} " + " ".join(f"{columns[p][k]:.6f}" for p in names))
    Path(path).write_text("\n".join(lines) + "\n")


def read_rows(path: Path) -> tuple[np.ndarray, dict]:
    """(taps, {column: value per tap}) from rows.txt."""
    path = Path(path)
    lines = [l for l in path.read_text().splitlines() if l.strip() and not l.startswith("#")]
    if not lines or lines[0].split()[0] != "tap":
        raise CarryError(f"{path}: expected a header line 'tap PART ...'")
    parts = lines[0].split()[1:]
    try:
        values = np.array([[float(w) for w in l.split()] for l in lines[1:]]).reshape(
            -1, len(parts) + 1)
    except ValueError:
        raise CarryError(f"{path}: every line needs a tap and {len(parts)} numbers") from None
    return values[:, 0].astype(int), {p: values[:, i + 1] for i, p in enumerate(parts)}


def merge_rows(frame_taps, frame_columns: dict, carried, end: int, optional=()):
    """Per-tap columns of taps 0..end: from the dump's frames where there is one (a
    resumed run's own state), else from a carried rows.txt; raises if a tap has neither.
    A column named in optional may be missing from rows.txt (a carry written before it
    was kept): NaN for the carried taps."""
    by_tap = {}
    if carried is not None:
        taps, columns = carried
        required = set(frame_columns) - set(optional)
        if not required <= set(columns) <= set(frame_columns):
            raise CarryError(f"rows.txt has parts {sorted(columns)}, the cell "
                             f"{sorted(frame_columns)}")
        for k, tap in enumerate(taps):
            by_tap[int(tap)] = {p: columns[p][k] if p in columns else np.nan
                                for p in frame_columns}
    for k, tap in enumerate(frame_taps):
        by_tap[int(tap)] = {p: frame_columns[p][k] for p in frame_columns}
    missing = [t for t in range(end + 1) if t not in by_tap]
    if missing:
        raise CarryError(f"no jammed state (dump frame or rows.txt) of {len(missing)} taps "
                         f"of 0..{end}, the first {missing[0]}")
    taps = np.arange(end + 1)
    return taps, {p: np.array([by_tap[t][p] for t in taps]) for p in frame_columns}


def _runs(folder: Path) -> list[Path]:
    runs = sorted(p for p in Path(folder).iterdir() if (p / "taps.txt").exists())
    if not runs:
        raise CarryError(f"{folder}: no run folders (with a taps.txt) in it")
    return runs


def _check_replaceable(run: Path, target: Path, taps_done) -> None:
    """A carry of a run may be replaced by a later state of the same run only: not by
    fewer taps (a forgotten resume, a stale run folder) nor by another run."""
    if not (target / "taps.txt").exists():
        return
    if (target / "cell.txt").exists() and \
            (target / "cell.txt").read_text() != (run / "cell.txt").read_text():
        raise CarryError(f"{target} is the carry of another run (its cell.txt differs from "
                         f"{run / 'cell.txt'}): not replaced")
    carried, now = taps_done(target), taps_done(run)
    if carried > now:
        raise CarryError(f"{target} holds {carried} taps, {run} only {now}: not replaced")


def restart_damage(run: Path) -> str:
    """'' if run's restart file matches fix tap's record of it (or has none), else what
    differs."""
    record = Path(run) / RESTART_RECORD
    if not record.exists():
        return ""
    words = record.read_text().split()
    if len(words) != 7 or words[:2] != ["restart", "bytes"]:
        return f"{record} is not a restart record"
    data = (Path(run) / RESTART).read_bytes()
    if len(data) != int(words[2]) or f"{zlib.crc32(data):08x}" != words[4]:
        return (f"{Path(run) / RESTART} is damaged: {len(data)} bytes, but fix tap wrote "
                f"{words[2]} after tap {words[6]}")
    return ""


def pack(folder: Path, carry: Path, echo=print) -> dict:
    """Every run of folder (a subfolder with taps.txt) into carry/<run>; returns the taps
    done per run.  Stop the runs first: a run still going writes on."""
    from .experiment import tap_series, taps_done
    carry = Path(carry)
    done = {}
    runs = _runs(folder)
    for run in runs:        # every run is checked before any carry is written
        if not (run / RESTART).exists():
            raise CarryError(f"{run}: no {RESTART}, nothing to resume from")
        damage = restart_damage(run)
        if damage:
            raise CarryError(f"{damage}: not packed (resume the run from its "
                             f"{RESTART}.previous first)")
        _check_replaceable(run, carry / run.name, taps_done)
    for run in runs:
        taps = taps_done(run)
        series = tap_series(run, taps)
        target = carry / run.name
        target.mkdir(parents=True, exist_ok=True)
        for name in COPIED + tuple(n for n in OPTIONAL if (run / n).exists()):
            shutil.copyfile(run / name, target / name)
        write_rows(target / ROWS, series.row_tap, {**series.row_grains, **(
            {} if series.top is None else {TOPS[k]: v for k, v in series.top.items()})})
        with open(run / RESTART, "rb") as src, lzma.open(target / (RESTART + ".xz"), "wb") as dst:
            shutil.copyfileobj(src, dst)
        done[run.name] = taps
        echo(f"carry: {run.name}: {taps} taps packed into {target}")
    return done


def unpack(carry: Path, folder: Path, echo=print) -> dict:
    """Every run of carry into folder/<run>, ready to resume; refuses to touch a run
    folder that already has a table (it may hold more than the carry)."""
    from .experiment import taps_done
    folder = Path(folder)
    done = {}
    runs = _runs(carry)
    for run in runs:        # every file of every run is there before any run is written
        for name in (*COPIED, ROWS, RESTART + ".xz"):
            if not (run / name).exists():
                raise CarryError(f"{run}: no {name}")
        if (folder / run.name / "taps.txt").exists():
            raise CarryError(f"{folder / run.name} already has a taps.txt: not overwritten")
    for run in runs:
        target = folder / run.name
        target.mkdir(parents=True, exist_ok=True)
        for name in (*COPIED, ROWS, *(n for n in OPTIONAL if (run / n).exists())):
            shutil.copyfile(run / name, target / name)
        with lzma.open(run / (RESTART + ".xz"), "rb") as src, open(target / RESTART, "wb") as dst:
            shutil.copyfileobj(src, dst)
        done[run.name] = taps_done(target)
        echo(f"carry: {run.name}: {done[run.name]} taps unpacked into {target}")
    return done
