"""One DEM run of a cell with the decks in inputs/: its command line, and starting,
resuming (from the deck's restart file) or skipping it, so that a stopped run goes on
where it stopped."""

from __future__ import annotations

import contextlib
import math
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

from ..errors import TapcellError
from ..files import DEM_LOCK, FolderBusy, hold_lock, process_name
from .cell import Cell
from .runfolder import RunFolderError, read_cell, taps_done

REPO = Path(__file__).resolve().parents[3]
# The decks of the checkout this package is installed from; `--decks` (and the
# workflow, which passes its own) says otherwise.
DECKS = REPO / "inputs"

DECK_COPY = ".deck.in"      # the copy of its deck that a run's lmp reads
STOP_GRACE = 30.0           # seconds a stopped lmp has to end before it is killed


def checkout_commit(repo: Path = REPO) -> str:
    """The short commit of the checkout at repo, that a result names beside its command;
    "unknown" outside a git checkout."""
    done = subprocess.run(["git", "-C", str(repo), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True)
    return done.stdout.strip() or "unknown"


class RunError(TapcellError):
    """A DEM run cannot be started or ended before its taps were done."""


class RunBusy(RunError):
    """Another process runs in the run folder: nothing of this run was written."""


class RunKilled(RunError):
    """The DEM run was ended by a signal (a kill, the scheduler, Ctrl-C): not a result,
    failed or not; it resumes from its restart file."""


# LIGGGHTS substitutes a deck variable into its input lines as text and splits them at
# white space, so a value with a space would add words to the deck's commands (an `out`
# of "DIR overwrite 1" hands check_cell a second keyword pair).  A value is one word of
# these characters; names are identifiers.
DECK_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
DECK_VALUE = re.compile(r"[A-Za-z0-9_.+\-/:=,@%~]+\Z")


def check_deck_variable(name, value) -> str:
    """A deck variable's value as the command line passes it (one word); ValueError
    naming the variable if LIGGGHTS could misread it."""
    if not isinstance(name, str) or not DECK_NAME.match(name):
        raise ValueError(f"deck variable name {name!r} is not an identifier")
    if isinstance(value, bool) or not isinstance(value, (int, float, str, os.PathLike)):
        raise ValueError(f"deck variable '{name}' must be a number or a word, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"deck variable '{name}' must be finite, got {value}")
    text = str(value)
    if not DECK_VALUE.match(text):
        raise ValueError(f"deck variable '{name}' must be one word of letters, digits and "
                         f"_ . + - / : = , @ % ~ (LIGGGHTS splits its lines at spaces), "
                         f"got {text!r}")
    return text


def deck_defaults(deck: Path) -> dict:
    """A deck's `variable NAME index VALUE` lines: the values a run gets unless its
    command line (-var NAME ...) says otherwise, as text."""
    defaults = {}
    for line in Path(deck).read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) >= 4 and words[0] == "variable" and words[2] == "index":
            defaults[words[1]] = words[3]
    return defaults


def dem_command(cell: Cell, folder: Path, taps: int, protocol: dict, ranks: int,
                resume: bool, lmp: str = "lmp", mpirun: str = "mpirun",
                decks: Path = DECKS, deck: Path | None = None) -> list[str]:
    """The deck command line of one run (the variables of cell and protocol); deck: the
    file lmp reads (default the cell's deck in decks)."""
    # srun (Slurm) counts tasks with -n; mpirun with -np.
    flag = "-n" if Path(mpirun).name == "srun" else "-np"
    command = [mpirun, flag, str(ranks)] if ranks > 1 else []
    # -log none: the deck logs into its out folder; without it every run would also
    # write log.liggghts into the working directory, side-by-side runs into one file.
    command += [lmp, "-log", "none", "-in", str(deck or Path(decks) / cell.deck)]
    variables = {"taps": taps, "out": folder, "resume": 1 if resume else 0,
                 **cell.variables, **protocol}
    for name, value in variables.items():
        try:
            command += ["-var", name, check_deck_variable(name, value)]
        except ValueError as err:
            raise RunError(f"{cell.name}: {err}") from None
    return command


def run_cell(cell: Cell, folder: Path, taps: int, protocol: dict, ranks: int = 1,
             lmp: str = "lmp", mpirun: str = "mpirun", echo=print,
             decks: Path | None = None, every: int | None = None, after_every=None) -> str:
    """Start, resume or skip one DEM run; returns what was done.  Relative paths
    (folder, decks, an lmp with a '/') are relative to the working directory.

    every: the run goes in parts that end at the multiples of `every` taps (and at
    `taps`), each resumed from the last one's restart file; after_every(done) is
    called after each part, with the run folder's lock still held (tapcell dem
    --carry-every packs the run there)."""
    if every is not None and (isinstance(every, bool) or int(every) != every or every < 1):
        raise RunError(f"{cell.name}: every must be a whole number of taps >= 1, got {every!r}")
    if every is not None:
        every = int(every)          # 2.0 too: a part ends at tap 2, not at "2.0"
    folder = Path(folder).absolute()
    decks = Path(decks if decks is not None else DECKS).absolute()
    if "/" in lmp:
        lmp = str(Path(lmp).absolute())
    if not (decks / cell.deck).is_file():
        raise RunError(f"{cell.name}: no deck {decks / cell.deck} (--decks)")
    # a value LIGGGHTS would misread is refused before anything is written
    dem_command(cell, folder, taps, protocol, ranks, False, lmp, mpirun, decks)
    folder.mkdir(parents=True, exist_ok=True)
    try:    # held for the run: a second tapcell dem here stops at once
        lock = hold_lock(folder / DEM_LOCK, process_name("tapcell dem"))
    except FolderBusy as err:
        raise RunBusy(f"{cell.name}: {err}: nothing was written") from None
    try:
        return _run_locked(cell, folder, taps, protocol, ranks, lmp, mpirun, echo, decks,
                           every, after_every)
    finally:
        lock.close()


def check_folder_cell(cell: Cell, folder: Path, protocol: dict, deck: Path) -> None:
    """The run in folder is the one asked for: every word of its cell.txt against the
    cell, the protocol, or, for what the protocol leaves to the deck, the deck's
    default.  RunError naming the first field that differs: a folder of another cell,
    seed or physics is never skipped as done, nor resumed."""
    path = Path(folder) / "cell.txt"
    if not path.exists():
        raise RunError(f"{cell.name}: {folder} has taps but no cell.txt to check them "
                       "against: move the folder away to start again")
    try:
        held = read_cell(Path(folder))
    except ValueError as err:
        raise RunError(f"{cell.name}: {err}") from None
    asked = {**deck_defaults(deck), **{k: str(v) for k, v in cell.variables.items()},
             **{k: str(v) for k, v in protocol.items()}, "cell": cell.kind}
    for key, value in held.items():
        if key not in asked:
            continue
        want = asked[key]
        try:
            same = math.isclose(float(value), float(want), rel_tol=1e-12, abs_tol=0.0)
        except (TypeError, ValueError):
            same = str(value) == str(want)
        if not same:
            raise RunError(f"{cell.name}: {folder} holds a run with {key} {_word(value)}, "
                           f"not {want} as asked: not skipped or resumed (another folder, "
                           "or move this one away)")


def _word(value) -> str:
    return f"{value:.12g}" if isinstance(value, float) else str(value)


def _plan(cell: Cell, folder: Path, taps: int, protocol: dict, deck: Path | None = None):
    """(done, resume, protocol) of the run in folder, or None when its taps are done;
    a folder of another run (check_folder_cell) is an error either way."""
    done = _taps_done(cell, folder)
    if done > 0 and deck is not None:
        check_folder_cell(cell, folder, protocol, deck)
    if done >= taps:
        return None
    resume = done > 0 and (folder / "tap.restart").exists()
    if done > 0 and not resume:
        raise RunError(f"{cell.name}: {folder} has {done} taps but no tap.restart to "
                              "continue from; move the folder away to start again")
    # A folder whose whole table is the settled filling (a run stopped before its first
    # restart) starts again: the deck is told that replacing it is meant.  Nothing else
    # is ever overwritten: a table that does not parse stopped at _taps_done.
    if not resume and (folder / "taps.txt").exists():
        protocol = {**protocol, "overwrite": 1}
    return done, resume, protocol


def check_run(cell: Cell, folder: Path, taps: int, protocol: dict, lmp: str = "lmp",
              decks: Path | None = None) -> None:
    """What run_cell would start, checked by the deck's check_cell alone (the deck's
    check_only 1: it stops after its checks, in a second): a bad variable, a folder
    another run holds, a resume that does not match, before hours of other runs.
    RunError with the deck's ERROR line."""
    folder = Path(folder).absolute()
    decks = Path(decks if decks is not None else DECKS).absolute()
    if not (decks / cell.deck).is_file():
        raise RunError(f"{cell.name}: no deck {decks / cell.deck} (--decks)")
    plan = _plan(cell, folder, taps, protocol, decks / cell.deck)
    if plan is None:
        return
    done, resume, protocol = plan
    command = dem_command(cell, folder, taps, {**protocol, "check_only": 1}, 1, resume,
                          lmp, "mpirun", decks)
    proc = subprocess.run(command, capture_output=True, text=True, errors="replace",
                          stdin=subprocess.DEVNULL, env=_mpi_env())
    if proc.returncode < 0:
        raise RunError(f"{cell.name}: the deck's check was killed (signal "
                       f"{-proc.returncode})")
    if proc.returncode != 0:
        lines = (proc.stdout + proc.stderr).splitlines()
        said = lines[-1] if lines else (f"the deck's check ended with code "
                                        f"{proc.returncode} and printed nothing")
        raise RunError(f"{cell.name}: " + next((l for l in lines if l.startswith("ERROR")),
                                                said))


def _mpi_env() -> dict:
    env = dict(os.environ)
    if hasattr(os, "getuid") and os.getuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    return env


def _run_locked(cell, folder, taps, protocol, ranks, lmp, mpirun, echo, decks,
                every=None, after_every=None) -> str:
    plan = _plan(cell, folder, taps, protocol, Path(decks) / cell.deck)
    if plan is None:
        echo(f"{cell.name}: {_taps_done(cell, folder)} taps there already")
        return "skipped"
    resumed = plan[1]
    while plan is not None:
        done, resume, part_protocol = plan
        end = taps if every is None else min(taps, (done // every + 1) * every)
        _run_part(cell, folder, end, taps, part_protocol, resume, done, ranks, lmp, mpirun,
                  echo, decks)
        if after_every is not None:
            after_every(_taps_done(cell, folder))
        plan = _plan(cell, folder, taps, protocol, Path(decks) / cell.deck)
    return "resumed" if resumed else "ran"


def _run_part(cell, folder, end, taps, protocol, resume, done, ranks, lmp, mpirun, echo,
              decks) -> None:
    """lmp from tap `done` to tap `end` (of the run's `taps`)."""
    # lmp reads its deck line by line as it runs: a deck edited meanwhile (a checkout
    # updated under a study) would hand it the rest of another file.  It reads a copy.
    deck = folder / DECK_COPY
    shutil.copyfile(Path(decks) / cell.deck, deck)
    command = dem_command(cell, folder, end, protocol, ranks, resume, lmp, mpirun, decks, deck)
    part = f" (this part to tap {end})" if end < taps else ""
    echo(f"{cell.name}: {'resuming after tap ' + str(done) if resume else 'starting'}, "
         f"{taps} taps on {ranks} rank(s){part}")
    env = _mpi_env()
    try:
        with open(folder / "screen.txt", "a") as screen:
            screen.write(f"# deck {Path(decks) / cell.deck}, copied to {deck}\n"
                         f"# {shlex.join(command)}\n")
            process = subprocess.Popen(command, stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, text=True, env=env)
            with _stopping_with(process) as stopped:
                for line in process.stdout:
                    screen.write(line)
                    screen.flush()
                    if line.startswith(("fix tap: tap", "ERROR", "WARNING")):
                        echo(f"{cell.name}: {line.rstrip()}")
                code = process.wait()
    finally:
        deck.unlink(missing_ok=True)
    done = _taps_done(cell, folder)
    if stopped:
        raise RunKilled(f"{cell.name}: stopped by signal {stopped[0]} after {done} of {taps} "
                        "taps; it resumes from its restart file")
    if code < 0:
        raise RunKilled(f"{cell.name}: the DEM run was killed (signal {-code}) after {done} "
                        f"of {taps} taps; it resumes from its restart file")
    if code != 0 or done < end:
        raise RunError(f"{cell.name}: the DEM run ended with code {code} after "
                       f"{done} of {taps} taps; see {folder / 'screen.txt'}")


@contextlib.contextmanager
def _stopping_with(process):
    """While lmp runs: a SIGTERM or SIGINT to this process stops lmp too (by its own
    process id), instead of leaving it running as an orphan that goes on writing its
    folder.  Yields the list that gets the signal's number."""
    import signal
    import threading
    stopped = []
    if threading.current_thread() is not threading.main_thread():
        yield stopped
        return

    def stop(signum, frame):
        stopped.append(signum)
        if process.poll() is None:
            process.terminate()

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield stopped
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if stopped and process.poll() is None:
            try:
                process.wait(timeout=STOP_GRACE)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def _taps_done(cell: Cell, folder: Path) -> int:
    try:
        return taps_done(folder)
    except RunFolderError as err:
        raise RunError(f"{cell.name}: {err}") from None
