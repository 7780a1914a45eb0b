"""Carry DEM runs from one machine to another: the run folders stay behind, a carry
folder small enough to commit travels.

A run folder holds about 0.76 MB of dump per jammed state of 6003 grains.  A carry holds,
per run, what resuming it and analysing it later need:

- ``tap.restart.xz``: the restart file (LIGGGHTS reads it uncompressed: unpack restores
  it), with fix tap's record of it (``tap.restart.check``) when there is one;
- ``taps.txt`` and ``cell.txt``: the per-tap table (rho_i of every tap) and the cell;
- ``rows.txt``: grains per lattice row of every tap whose jammed state is in the run's dump
  (or came with an earlier carry), and for the coupled cell the top and the grains of
  each half and the narrow half's 30-degree triangle counts, so that the per-tap series
  and the triangle statistics survive without the dump (tapcell.dem.runfolder).

The dump stays behind: what else needs it (classify, the per-grain figures) is for the
taps after the carry point.

Nothing is half written: a run's carry is written whole into a folder beside the old one
and only then takes its place, and unpacking writes the run's taps.txt (what says a run
folder has taps) last, each file complete before it takes its name.  A full disk or a
kill while packing leaves the carry as it was.
"""

from __future__ import annotations

import lzma
import shutil
import zlib
from pathlib import Path

from ..errors import TapcellError
from ..files import finish_replacing, replace_folder, write_file_atomic
from .runfolder import ROWS, tap_series, taps_done, write_rows

RESTART = "tap.restart"
COPIED = ("taps.txt", "cell.txt")
# fix tap's record of the restart file (size, CRC-32, tap), and small summaries that a
# run folder may hold (the timestep study's largest overlaps): carried when they are there.
RESTART_RECORD = RESTART + ".check"
OPTIONAL = (RESTART_RECORD, "overlap_max.txt")


class CarryError(TapcellError):
    """A run cannot be packed or unpacked as asked."""


def _runs(folder: Path) -> list[Path]:
    # (a name with a leading dot is a carry being written or set aside)
    runs = sorted(p for p in Path(folder).iterdir()
                  if not p.name.startswith(".") and (p / "taps.txt").exists())
    if not runs:
        raise CarryError(f"{folder}: no run folders (with a taps.txt) in it")
    return runs


def _check_replaceable(run: Path, target: Path) -> None:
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


def _copy(source: Path, target: Path) -> None:
    with open(source, "rb") as src:
        write_file_atomic(target, lambda out: shutil.copyfileobj(src, out))


def _compress(source: Path, target: Path) -> None:
    def fill(out):
        with open(source, "rb") as src, lzma.LZMAFile(out, "wb") as packed:
            shutil.copyfileobj(src, packed)
    write_file_atomic(target, fill)


def _decompress(source: Path, target: Path) -> None:
    with lzma.open(source, "rb") as src:
        write_file_atomic(target, lambda out: shutil.copyfileobj(src, out))


def pack(folder: Path, carry: Path, echo=print) -> dict:
    """Every run of folder (a subfolder with taps.txt) into carry/<run>; returns the taps
    done per run.  Stop the runs first: a run still going writes on."""
    carry = Path(carry)
    done = {}
    runs = _runs(folder)
    if carry.is_dir():
        finish_replacing(carry, echo=lambda m: echo(f"carry: {m}"))
    for run in runs:        # every run is checked before any carry is written
        if not (run / RESTART).exists():
            raise CarryError(f"{run}: no {RESTART}, nothing to resume from")
        damage = restart_damage(run)
        if damage:
            raise CarryError(f"{damage}: not packed (resume the run from its "
                             f"{RESTART}.previous first)")
        _check_replaceable(run, carry / run.name)
    for run in runs:
        taps = taps_done(run)
        series = tap_series(run, taps)
        target = carry / run.name
        staged = carry / f".{run.name}.packing"
        if staged.exists():             # left by a pack that was killed
            shutil.rmtree(staged)
        staged.mkdir(parents=True)
        try:
            for name in COPIED + tuple(n for n in OPTIONAL if (run / n).exists()):
                _copy(run / name, staged / name)
            write_rows(staged / ROWS, series.row_tap, series.columns)
            _compress(run / RESTART, staged / (RESTART + ".xz"))
            replace_folder(staged, target)
        finally:
            if staged.exists():
                shutil.rmtree(staged, ignore_errors=True)
        done[run.name] = taps
        echo(f"carry: {run.name}: {taps} taps packed into {target}")
    return done


def unpack(carry: Path, folder: Path, echo=print) -> dict:
    """Every run of carry into folder/<run>, ready to resume; refuses to touch a run
    folder that already has a table (it may hold more than the carry)."""
    folder = Path(folder)
    done = {}
    finish_replacing(carry, echo=lambda m: echo(f"carry: {m}"))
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
        _decompress(run / (RESTART + ".xz"), target / RESTART)
        # taps.txt last: a run folder unpacked half way has none, and unpacks again
        optional = (n for n in OPTIONAL if (run / n).exists())
        for name in (ROWS, *optional, "cell.txt", "taps.txt"):
            _copy(run / name, target / name)
        done[run.name] = taps_done(target)
        echo(f"carry: {run.name}: {done[run.name]} taps unpacked into {target}")
    return done
