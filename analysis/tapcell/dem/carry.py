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
  and the triangle statistics survive without the dump (tapcell.dem.runfolder);
- the workflow's stage statuses (``status_S<taps>.json``, ``status.json``) of the
  stages the carried taps have finished, so that Snakemake on the unpacked study plans
  only the stages left.

The dump stays behind: what else needs it (classify, the per-grain figures) is for the
taps after the carry point.

Nothing is half written: a run's carry is written whole into a folder beside the old one
and only then takes its place, and unpacking writes the run's taps.txt (what says a run
folder has taps) last, each file complete before it takes its name.  A full disk or a
kill while packing leaves the carry as it was.

Nothing is taken on trust: each run's carry has its own record (``record.json``: the
taps, each file's size and SHA-256, and the size and CRC-32 of the restart file inside
the xz), and unpacking checks every file of every run against it, the xz to its end and
the table tap by tap, before it writes anything.
"""

from __future__ import annotations

import hashlib
import json
import lzma
import os
import re
import shutil
import time
import zlib
from pathlib import Path

from ..errors import TapcellError
from ..files import (DEM_LOCK, RUN_LOCK, finish_replacing, lock_holder, replace_folder,
                     write_file_atomic, write_text_atomic)
from .carried_rows import (ROWS, SIDES, RunFolderError, read_rows, read_sides, write_rows,
                           write_sides)
from .runfolder import RunFolder, taps_done
from .taptable import TapTableError

RESTART = "tap.restart"
COPIED = ("taps.txt", "cell.txt")
# fix tap's record of the restart file (size, CRC-32, tap), and small summaries that a
# run folder may hold (the timestep study's largest overlaps): carried when they are there.
RESTART_RECORD = RESTART + ".check"
OPTIONAL = (RESTART_RECORD, "overlap_max.txt")
# The carry's own record of a run: what it holds, checked before anything is unpacked.
RECORD = "record.json"
# What unpack writes into a run folder; anything else there (a dump, a log) is another
# run's, which the resumed run would append to.
UNPACKED = (RESTART, ROWS, SIDES, *COPIED, *OPTIONAL)
LOCKS = (RUN_LOCK, DEM_LOCK)
# The workflow's status of each stage of a run (rule dem's output), and of the whole run.
STAGE_STATUS = re.compile(r"status_S([0-9]+)\.json")
RUN_STATUS = "status.json"


class CarryError(TapcellError):
    """A run cannot be packed or unpacked as asked."""


def _runs(folder: Path) -> list[Path]:
    # (a name with a leading dot is a carry being written or set aside)
    runs = sorted(p for p in Path(folder).iterdir()
                  if not p.name.startswith(".") and (p / "taps.txt").exists())
    if not runs:
        raise CarryError(f"{folder}: no run folders (with a taps.txt) in it")
    return runs


def is_status(name: str) -> bool:
    """A stage's status file (status_S<taps>.json) or the run's (status.json)."""
    return name == RUN_STATUS or STAGE_STATUS.fullmatch(name) is not None


def _status_order(name: str) -> tuple:
    """Stages in the order of their taps, the run's status (a copy of its last
    stage's) after them: the order Snakemake needs their times in."""
    match = STAGE_STATUS.fullmatch(name)
    return (0, int(match.group(1))) if match else (1, 0)


def stage_statuses(run: Path, taps: int, echo=print) -> list[str]:
    """The status files of run that the carry of its first `taps` taps may hold: each
    a JSON object whose taps_done is at most taps (a status of taps the carry does not
    hold would tell Snakemake a stage is done that the unpacked run has not done)."""
    names = []
    for path in sorted(Path(run).iterdir(), key=lambda p: _status_order(p.name)):
        if not (path.is_file() and is_status(path.name)):
            continue
        try:
            status = json.loads(path.read_text())
            done = status["taps_done"]
            carried = done is not None and int(done) <= taps
        except (OSError, ValueError, KeyError, TypeError):
            carried = False
        if carried:
            names.append(path.name)
        else:
            echo(f"carry: {path} is not a status of the carried taps 0..{taps}: left out")
    return names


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


def read_restart_record(path: Path) -> dict | None:
    """fix tap's record 'restart bytes N crc32 HEX tap T' as {bytes, crc32, tap}; None
    if the line is not such a record."""
    words = Path(path).read_text().split()
    if len(words) != 7 or words[:2] != ["restart", "bytes"] or not words[2].isdigit():
        return None
    return {"bytes": int(words[2]), "crc32": words[4], "tap": words[6]}


def restart_damage(run: Path) -> str:
    """'' if run's restart file matches fix tap's record of it (or has none), else what
    differs."""
    record = Path(run) / RESTART_RECORD
    if not record.exists():
        return ""
    held = read_restart_record(record)
    if held is None:
        return f"{record} is not a restart record"
    data = (Path(run) / RESTART).read_bytes()
    if len(data) != held["bytes"] or f"{zlib.crc32(data):08x}" != held["crc32"]:
        return (f"{Path(run) / RESTART} is damaged: {len(data)} bytes, but fix tap wrote "
                f"{held['bytes']} after tap {held['tap']}")
    return ""


def _digest(path: Path) -> dict:
    sha, size = hashlib.sha256(), 0
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            sha.update(block)
            size += len(block)
    return {"bytes": size, "sha256": sha.hexdigest()}


def _restart_measure(stream) -> dict:
    crc, size = 0, 0
    for block in iter(lambda: stream.read(1 << 20), b""):
        crc = zlib.crc32(block, crc)
        size += len(block)
    return {"bytes": size, "crc32": f"{crc:08x}"}


def write_record(run_carry: Path, taps: int) -> None:
    """run_carry/record.json: the taps, each file's size and SHA-256, and the restart
    file's size and CRC-32 as the xz holds it."""
    run_carry = Path(run_carry)
    files = {p.name: _digest(p) for p in sorted(run_carry.iterdir())
             if p.is_file() and p.name != RECORD and not p.name.startswith(".")}
    with lzma.open(run_carry / (RESTART + ".xz"), "rb") as packed:
        restart = _restart_measure(packed)
    record = {"taps": int(taps), "files": files, "restart": restart}
    write_text_atomic(run_carry / RECORD, json.dumps(record, indent=1) + "\n")


def check_carried_run(run: Path, unrecorded: bool = False) -> int:
    """The taps of a run's carry, after every check that reading it allows: its
    record, each file's size and SHA-256, the whole xz and the restart inside it, the
    table tap by tap and the rows; CarryError naming what is wrong.  unrecorded: a
    carry without a record is checked as far as it can be."""
    run = Path(run)
    for name in (*COPIED, ROWS, RESTART + ".xz"):
        if not (run / name).exists():
            raise CarryError(f"{run}: no {name}")
    record = None
    if (run / RECORD).exists():
        try:
            record = json.loads((run / RECORD).read_text())
            files, restart, taps = record["files"], record["restart"], int(record["taps"])
        except (ValueError, KeyError, TypeError) as err:
            raise CarryError(f"{run / RECORD} is not a carry record ({err})") from None
        extra = sorted({p.name for p in run.iterdir() if p.is_file() and p.name != RECORD
                        and not p.name.startswith(".")} - set(files))
        if extra:
            raise CarryError(f"{run}: {extra[0]} is not in the carry's record")
        for name, expected in files.items():
            if not (run / name).is_file():
                raise CarryError(f"{run}: {name} is in the carry's record but missing")
            if _digest(run / name) != expected:
                raise CarryError(f"{run / name} differs from the carry's record (size or "
                                 "SHA-256): the carry was changed or damaged")
    elif not unrecorded:
        raise CarryError(f"{run}: no {RECORD} (a carry packed without one cannot be "
                         "checked: --unrecorded to unpack it as far as it can be checked)")
    try:
        with lzma.open(run / (RESTART + ".xz"), "rb") as packed:
            inside = _restart_measure(packed)
    except (lzma.LZMAError, EOFError, OSError) as err:
        raise CarryError(f"{run / (RESTART + '.xz')} is damaged ({err})") from None
    if record is not None and inside != restart:
        raise CarryError(f"{run / (RESTART + '.xz')} holds another restart file than the "
                         "carry's record")
    check = run / RESTART_RECORD
    if check.exists():
        held = read_restart_record(check)
        if held is None or (held["bytes"], held["crc32"]) != (inside["bytes"], inside["crc32"]):
            raise CarryError(f"{run / (RESTART + '.xz')}: the restart inside differs from "
                             f"fix tap's record of it ({check})")
    try:
        done = taps_done(run)
        read_rows(run / ROWS)
        if (run / SIDES).exists():
            read_sides(run / SIDES)
    except RunFolderError as err:
        raise CarryError(f"{run}: {err}") from None
    if record is not None and done != taps:
        raise CarryError(f"{run}: taps.txt ends at tap {done}, the carry's record at {taps}")
    return done


def _copy(source: Path, target: Path) -> None:
    with open(source, "rb") as src:
        write_file_atomic(target, lambda out: shutil.copyfileobj(src, out))


def _copy_statuses(run: Path, target: Path) -> None:
    """The carried status files into target, their times a millisecond apart in stage
    order: Snakemake takes an output older than its input for out of date, and files
    written within one clock tick of the kernel share a time."""
    names = sorted((p.name for p in run.iterdir() if is_status(p.name)), key=_status_order)
    start = time.time_ns() - 1_000_000 * len(names)
    for k, name in enumerate(names):
        _copy(run / name, target / name)
        stamp = start + 1_000_000 * k
        os.utime(target / name, ns=(stamp, stamp))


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
    return pack_runs(_runs(folder), carry, echo)


def pack_runs(runs, carry: Path, echo=print, own_lock: bool = False) -> dict:
    """The run folders `runs` into carry/<run name>, as pack.  own_lock: the caller
    holds the runs' DEM_LOCK itself, between two parts of the run (tapcell dem
    --carry-every); lmp's lock must still be free."""
    carry = Path(carry)
    done, contents = {}, {}
    runs = [Path(run) for run in runs]
    if carry.is_dir():
        # only these runs' own: the workflow packs other runs of a cell into the same
        # folder at the same time, each under its own run's lock
        finish_replacing(carry, echo=lambda m: echo(f"carry: {m}"),
                         only={run.name for run in runs})
    for run in runs:        # every run is checked before any carry is written
        for lock in (RUN_LOCK,) if own_lock else (RUN_LOCK, DEM_LOCK):
            holder = lock_holder(run / lock)
            if holder:
                raise CarryError(f"{run} is still running ({holder}): stop it first, "
                                 "nothing was packed")
        if not (run / RESTART).exists():
            raise CarryError(f"{run}: no {RESTART}, nothing to resume from")
        damage = restart_damage(run)
        if damage:
            raise CarryError(f"{damage}: not packed (resume the run from its "
                             f"{RESTART}.previous first)")
        if not (run / RESTART_RECORD).exists():
            echo(f"carry: WARNING: {run / RESTART} has no record ({RESTART_RECORD}) to "
                 "check it against: packed unchecked")
        _check_replaceable(run, carry / run.name)
        folder = RunFolder(run)
        try:                 # what the carry holds of the run, read before any is written
            contents[run] = (folder.taps_done, folder.series(folder.taps_done),
                             folder.last_sides())
        except (RunFolderError, TapTableError, ValueError) as err:
            raise CarryError(f"{run} cannot be read ({err}): nothing was packed") from None
    for run in runs:
        taps, series, sides = contents[run]
        target = carry / run.name
        staged = carry / f".{run.name}.packing"
        if staged.exists():             # left by a pack that was killed
            shutil.rmtree(staged)
        staged.mkdir(parents=True)
        try:
            for name in COPIED + tuple(n for n in OPTIONAL if (run / n).exists()):
                _copy(run / name, staged / name)
            for name in stage_statuses(run, taps, echo):
                _copy(run / name, staged / name)
            write_rows(staged / ROWS, series.row_tap, series.columns)
            if sides is not None:
                write_sides(staged / SIDES, *sides)
            _compress(run / RESTART, staged / (RESTART + ".xz"))
            write_record(staged, taps)
            replace_folder(staged, target)
        finally:
            if staged.exists():
                shutil.rmtree(staged, ignore_errors=True)
        done[run.name] = taps
        echo(f"carry: {run.name}: {taps} taps packed into {target}")
    return done


def unpack(carry: Path, folder: Path, echo=print, unrecorded: bool = False,
           only=None) -> dict:
    """Every run of carry (or those named in only) into folder/<run>, ready to resume;
    every one is checked (check_carried_run) before any is written, and a run folder
    that holds anything of another run (a table, a dump, a log) is not touched."""
    folder = Path(folder)
    done = {}
    finish_replacing(carry, echo=lambda m: echo(f"carry: {m}"))
    runs = [r for r in _runs(carry) if only is None or r.name in only]
    for run in runs:        # every run is checked before any run is written
        check_carried_run(run, unrecorded=unrecorded)
        target = folder / run.name
        if (target / "taps.txt").exists():
            raise CarryError(f"{target} already has a taps.txt: not overwritten")
        if target.is_dir():
            # files a half-done unpack left are its own; anything else is another run's
            foreign = sorted(p.name for p in target.iterdir() if p.name not in UNPACKED
                             and not is_status(p.name) and p.name not in LOCKS
                             and not p.name.endswith(".partial"))
            if foreign:
                raise CarryError(f"{target} holds {foreign[0]} of another run (a resumed run "
                                 "would go on writing into it): move it away, nothing was "
                                 "unpacked")
    for run in runs:
        target = folder / run.name
        target.mkdir(parents=True, exist_ok=True)
        _decompress(run / (RESTART + ".xz"), target / RESTART)
        # taps.txt last: a run folder unpacked half way has none, and unpacks again
        optional = (n for n in (*OPTIONAL, SIDES) if (run / n).exists())
        for name in (ROWS, *optional, "cell.txt"):
            _copy(run / name, target / name)
        _copy_statuses(run, target)
        _copy(run / "taps.txt", target / "taps.txt")
        done[run.name] = taps_done(target)
        echo(f"carry: {run.name}: {done[run.name]} taps unpacked into {target}")
    return done
