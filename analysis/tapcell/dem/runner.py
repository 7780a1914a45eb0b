"""One DEM run of a cell with the decks in inputs/: its command line, and starting,
resuming (from the deck's restart file) or skipping it, so that a stopped run goes on
where it stopped."""

from __future__ import annotations

import os
import shlex
import subprocess
from dataclasses import dataclass
from pathlib import Path

from ..errors import TapcellError
from ..theory.model import check_delta
from .runfolder import taps_done

REPO = Path(__file__).resolve().parents[3]
# The decks of the checkout this package is installed from; `--decks` (and the
# workflow, which passes its own) says otherwise.
DECKS = REPO / "inputs"


class RunError(TapcellError):
    """A DEM run cannot be started or ended before its taps were done."""


@dataclass
class Cell:
    name: str
    deck: str                   # inputs/<deck>
    variables: dict             # deck variables that define the cell
    kind: str                   # pure | coupled


def cell_from_name(name: str) -> Cell:
    """pure_D or coupled_D1_D2 (the names of coupling_cells and of the workflow)."""
    parts = name.split("_")
    try:
        values = [check_delta(float(p)) for p in parts[1:]]
    except ValueError:
        values = None
    if parts[0] == "pure" and values and len(values) == 1:
        return Cell(name, "tap_pure.in", {"delta": values[0]}, "pure")
    if parts[0] == "coupled" and values and len(values) == 2:
        return Cell(name, "tap_coupled.in", {"delta1": values[0], "delta2": values[1]},
                    "coupled")
    raise ValueError(f"cell '{name}' is not pure_DELTA or coupled_DELTA1_DELTA2 "
                     "(0 < delta < 0.45)")


def coupling_cells(delta1: float, delta2: float) -> list[Cell]:
    return [Cell(f"pure_{delta1:g}", "tap_pure.in", {"delta": delta1}, "pure"),
            Cell(f"pure_{delta2:g}", "tap_pure.in", {"delta": delta2}, "pure"),
            Cell(f"coupled_{delta1:g}_{delta2:g}", "tap_coupled.in",
                 {"delta1": delta1, "delta2": delta2}, "coupled")]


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
                decks: Path = DECKS) -> list[str]:
    """The deck command line of one run (the variables of cell and protocol)."""
    # srun (Slurm) counts tasks with -n; mpirun with -np.
    flag = "-n" if Path(mpirun).name == "srun" else "-np"
    command = [mpirun, flag, str(ranks)] if ranks > 1 else []
    # -log none: the deck logs into its out folder; without it every run would also
    # write log.liggghts into the working directory, side-by-side runs into one file.
    command += [lmp, "-log", "none", "-in", str(Path(decks) / cell.deck),
                "-var", "taps", str(taps),
                "-var", "out", str(folder), "-var", "resume", "1" if resume else "0"]
    for name, value in {**cell.variables, **protocol}.items():
        command += ["-var", name, str(value)]
    return command


def run_cell(cell: Cell, folder: Path, taps: int, protocol: dict, ranks: int = 1,
             lmp: str = "lmp", mpirun: str = "mpirun", echo=print,
             decks: Path | None = None) -> str:
    """Start, resume or skip one DEM run; returns what was done.  Relative paths
    (folder, decks, an lmp with a '/') are relative to the working directory."""
    folder = Path(folder).absolute()
    decks = Path(decks if decks is not None else DECKS).absolute()
    if "/" in lmp:
        lmp = str(Path(lmp).absolute())
    if not (decks / cell.deck).is_file():
        raise RunError(f"{cell.name}: no deck {decks / cell.deck} (--decks)")
    done = taps_done(folder)
    if done >= taps:
        echo(f"{cell.name}: {done} taps there already")
        return "skipped"
    resume = done > 0 and (folder / "tap.restart").exists()
    if done > 0 and not resume:
        raise RunError(f"{cell.name}: {folder} has {done} taps but no tap.restart to "
                              "continue from; move the folder away to start again")
    # A folder with the settled filling only (a run stopped before its first restart)
    # starts again: the deck is told that replacing it is meant.
    if not resume and (folder / "taps.txt").exists():
        protocol = {**protocol, "overwrite": 1}
    command = dem_command(cell, folder, taps, protocol, ranks, resume, lmp, mpirun, decks)
    folder.mkdir(parents=True, exist_ok=True)
    echo(f"{cell.name}: {'resuming after tap ' + str(done) if resume else 'starting'}, "
         f"{taps} taps on {ranks} rank(s)")
    env = dict(os.environ)
    if hasattr(os, "getuid") and os.getuid() == 0:
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    with open(folder / "screen.txt", "a") as screen:
        screen.write(f"# {shlex.join(command)}\n")
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   text=True, env=env)
        for line in process.stdout:
            screen.write(line)
            screen.flush()
            if line.startswith("fix tap: tap") or line.startswith("ERROR"):
                echo(f"{cell.name}: {line.rstrip()}")
        code = process.wait()
    if code != 0 or taps_done(folder) < taps:
        raise RunError(f"{cell.name}: the DEM run ended with code {code} after "
                              f"{taps_done(folder)} of {taps} taps; see {folder / 'screen.txt'}")
    return "resumed" if resume else "ran"
