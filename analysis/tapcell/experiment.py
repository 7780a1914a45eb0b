"""The paper's coupling experiment on our own DEM (paper, "Coupling of two jammed
subsystems", Fig. 6): pure cells delta1 and delta2 and the coupled cell delta1 | delta2,
the same grains and protocol, S taps each; rho_i per tap from compute configgroups
(per half in the coupled cell); X fitted to each pure cell, their mean, and the joint
ensemble's prediction per half for every coupling, next to the coupled cell's DEM.

run_cell starts, resumes (from the deck's restart file) or skips one DEM run, so a
stopped experiment goes on where it stopped.  measure/predict are plain functions of
the run folders; CouplingExperiment ties them together for `tapcell experiment`.
"""

from __future__ import annotations

import math
import os
import shlex
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .results import HasResults, Results
from .study import mean_and_error

REPO = Path(__file__).resolve().parents[2]
# The decks of the checkout this package is installed from; `--decks` (and the
# workflow, which passes its own) says otherwise.
DECKS = REPO / "inputs"
TAN30 = math.tan(math.radians(30.0))
LAYER = math.sqrt(3.0) / 2.0          # row spacing of the triangular lattice, d_p


class ExperimentError(RuntimeError):
    """A DEM run failed or its output cannot be analysed."""


@dataclass
class Cell:
    name: str
    deck: str                   # inputs/<deck>
    variables: dict             # deck variables that define the cell
    kind: str                   # pure | coupled


def cell_from_name(name: str) -> Cell:
    """pure_D or coupled_D1_D2 (the names of coupling_cells and of the workflow)."""
    from .model import check_delta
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


def taps_done(folder: Path) -> int:
    """Taps in the run's table (tap 0, the settled filling, not counted)."""
    from .taptable import TapTableError, read_tap_table
    path = Path(folder) / "taps.txt"
    if not path.exists():
        return 0
    try:
        table = read_tap_table(path)
    except TapTableError:
        return 0
    return int(table["tap"].max()) if len(table["tap"]) else 0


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
        raise ExperimentError(f"{cell.name}: no deck {decks / cell.deck} (--decks)")
    done = taps_done(folder)
    if done >= taps:
        echo(f"{cell.name}: {done} taps there already")
        return "skipped"
    resume = done > 0 and (folder / "tap.restart").exists()
    if done > 0 and not resume:
        raise ExperimentError(f"{cell.name}: {folder} has {done} taps but no tap.restart to "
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
        raise ExperimentError(f"{cell.name}: the DEM run ended with code {code} after "
                              f"{taps_done(folder)} of {taps} taps; see {folder / 'screen.txt'}")
    return "resumed" if resume else "ran"


# ---- measurement ---------------------------------------------------------------

def _window(table_taps: np.ndarray, end: int, length: int) -> np.ndarray:
    rows = (table_taps > end - length) & (table_taps <= end)
    if rows.sum() < length:
        raise ExperimentError(f"taps {end - length + 1}..{end} are not all in the table")
    return rows


def _areas(area: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """Per-tap group areas, NaN where the group has no grain (the compute reports 0)."""
    return np.where(rho > 0, area, np.nan)


def measure(folder: Path, end: int, length: int) -> Results:
    """rho_i and <A_i> (d_p^2) over taps end-length+1..end; the coupled cell per half
    ('1': the narrow middle, x-range 1 of the deck; '2': the outer part)."""
    from .report import read_cell, table_statistics
    from .taptable import read_tap_table
    folder = Path(folder)
    cell = read_cell(folder)
    table = read_tap_table(folder / "taps.txt")
    stats = table_statistics(table, stripes=9)
    rows = _window(stats["tap"], end, length)
    out = Results(kind=cell["cell"], cell=cell, taps=(end - length + 1, end))
    if out.kind == "pure":
        out.rho, out.rho_err = mean_and_error(stats["rho"][rows])
        out.area, out.area_err = mean_and_error(_areas(stats["area"][rows],
                                                        stats["rho"][rows]))
    else:
        if len(stats["range_rho"]) < 2:
            raise ExperimentError(f"{folder}: the coupled table has no per-half x-ranges")
        out.halves = {}
        for key, r in (("1", 0), ("2", 1)):
            rho, rho_err = mean_and_error(stats["range_rho"][r][rows])
            area, area_err = mean_and_error(_areas(stats["range_area"][r][rows],
                                                    stats["range_rho"][r][rows]))
            out.halves[key] = Results(rho=rho, rho_err=rho_err, area=area, area_err=area_err)
    out.height = float(table["height"][rows].mean())
    return out


def in_triangles(x, z, xa, xb, top, dp):
    """The narrow half's two 30-degree triangles next to the wide half, below the top
    10 layers: a grain at height z above the floor sits on grains of the wide half
    through its lower neighbours (forces 30 degrees off vertical) when it is within
    z tan 30 of an interface.  Lengths in m."""
    inside = (x >= xa) & (x < xb)
    near = ((x - xa) <= z * TAN30) | ((xb - x) <= z * TAN30)
    below_top = z <= top - 10 * LAYER * dp
    return inside & near & below_top


def top_height(x, z, lo, hi, dp) -> float:
    """Mean over columns one d_p wide in lo <= x < hi of the highest grain centre (m)."""
    inside = (x >= lo) & (x < hi)
    columns = np.floor((x[inside] - lo) / dp).astype(int)
    tops = np.full(columns.max() + 1 if len(columns) else 0, -np.inf)
    np.maximum.at(tops, columns, z[inside])
    return float(tops[np.isfinite(tops)].mean()) if np.isfinite(tops).any() else math.nan


def half_tops(pos: np.ndarray, L: float, dp: float) -> tuple:
    """Grains and top (top_height, d_p) of the coupled cell's narrow middle half,
    L/4 <= x < 3L/4, and of its wide outer half; positions and lengths in m."""
    xa, xb = 0.25 * L, 0.75 * L
    x, z = pos[:, 0], pos[:, 2]
    narrow = (x >= xa) & (x < xb)
    x_wide = np.where(x < xa, x + L, x)              # the outer half as one piece
    return (int(narrow.sum()), int((~narrow).sum()),
            top_height(x, z, xa, xb, dp) / dp, top_height(x_wide, z, xb, xa + L, dp) / dp)


def _window_frames(folder: Path, end: int, length: int, complete: bool = True):
    """The cell, and per jammed state of taps end-length+1..end in jammed.dump its tap,
    positions (m, box origin added) and compute groups; raises if one is missing (unless
    not complete: a carried run's dump starts at its carry point)."""
    from .dump import dump_box_bounds, open_dump
    from .report import read_cell
    from .taptable import read_tap_table
    folder = Path(folder)
    cell = read_cell(folder)
    table = read_tap_table(folder / "taps.txt")
    rows = _window(table["tap"].astype(int), end, length)
    tap_of = dict(zip(table["step"][rows].astype(int), table["tap"][rows].astype(int)))
    frames, seen = [], set()
    if not complete and not (folder / "jammed.dump").exists():
        return cell, frames
    universe = open_dump(folder / "jammed.dump", ["c_cg[2]"])
    bounds = dump_box_bounds(folder / "jammed.dump")
    for frame, ts in enumerate(universe.trajectory):
        step = int(ts.data["step"])
        if step not in tap_of or step in seen:    # a resumed run may repeat frames
            continue
        seen.add(step)
        frames.append((tap_of[step], ts.positions.astype(float) + bounds[frame][:, 0],
                       np.asarray(ts.data["c_cg[2]"]).astype(int)))
    if complete and len(frames) < length:
        raise ExperimentError(f"{folder}/jammed.dump has {len(frames)} of the {length} "
                              f"jammed states of taps {end - length + 1}..{end}")
    return cell, frames


def _row_parts(cell: dict) -> dict:
    """x-ranges (d_p) whose grains per row are counted: the pure cell, or each half."""
    L = cell["length"]
    return ({"cell": (0.0, L)} if cell["cell"] == "pure"
            else {"1": (0.25 * L, 0.75 * L), "2": (0.75 * L, 0.25 * L)})


def _frame_columns(cell: dict, frames) -> dict:
    """Per frame: grains per row of each part (_row_parts) and, for the coupled cell,
    the top of each half (half_tops, d_p) under the carry's column names."""
    from .carry import TOPS
    from .rows import row_grains
    dp, L = cell["dp"], cell["length"]
    columns = {key: np.array([row_grains(pos[:, 0] / dp, pos[:, 2] / dp, L, lo, hi)
                              for _, pos, _ in frames])
               for key, (lo, hi) in _row_parts(cell).items()}
    if cell["cell"] == "coupled":
        tops = np.array([half_tops(pos, L * dp, dp)[2:] for _, pos, _ in frames]).reshape(-1, 2)
        columns.update({TOPS["1"]: tops[:, 0], TOPS["2"]: tops[:, 1]})
    return columns


def tap_series(folder: Path, end: int) -> Results:
    """rho_a and grains per row of every tap up to end (tap 0: the settled filling):
    the pure cell's ('cell'), or each half's of the coupled cell ('1', '2'), to show
    whether a window sits on a plateau and in which row state; for the coupled cell
    also the top of each half per tap (d_p; None for a pure cell), the paper's
    equal-height premise.  Taps without a dump frame take these from the run's carried
    rows.txt (tapcell.carry); tops missing there (an older carry) are NaN."""
    from .carry import ROWS, TOPS, CarryError, merge_rows, read_rows
    from .report import table_statistics
    from .taptable import read_tap_table
    folder = Path(folder)
    stats = table_statistics(read_tap_table(folder / "taps.txt"), stripes=9)
    rows = stats["tap"] <= end
    cell, frames = _window_frames(folder, end, end + 1, complete=False)
    try:
        carried = read_rows(folder / ROWS) if (folder / ROWS).exists() else None
        row_tap, columns = merge_rows([tap for tap, _, _ in frames],
                                      _frame_columns(cell, frames), carried, end,
                                      optional=TOPS.values())
    except CarryError as err:
        raise ExperimentError(f"{folder}: {err}") from None
    row_grains = {key: columns[key] for key in _row_parts(cell)}
    top = None
    if cell["cell"] == "pure":
        rho_a = {"cell": stats["rho"][rows, 0]}
    elif len(stats["range_rho"]) < 2:
        raise ExperimentError(f"{folder}: the coupled table has no per-half x-ranges")
    else:
        rho_a = {key: stats["range_rho"][r][rows, 0] for key, r in (("1", 0), ("2", 1))}
        top = {key: columns[name] for key, name in TOPS.items()}
    return Results(tap=stats["tap"][rows], rho_a=rho_a, row_tap=row_tap,
                   row_grains=row_grains, top=top, length=float(cell["length"]))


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
    cell, frames = _window_frames(folder, end, length)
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


# ---- prediction ----------------------------------------------------------------

def predict(pure1: Results, pure2: Results, delta1: float, delta2: float,
            M: int = 6000, L: float = 69, model: str = "paper",
            couplings=None) -> Results:
    """X fitted to each pure cell's rho_a, their mean, and the joint ensemble per
    coupling at the mean X (rho_i and <A_i> per half)."""
    from .coupled import COUPLINGS, CoupledEnsemble
    from .edwards import FitError, fit_compactivity
    X = {}
    for key, delta, meas in (("1", delta1, pure1), ("2", delta2, pure2)):
        try:
            X[key] = fit_compactivity(delta, float(meas.rho[0]), M=M, L=L, model=model)
        except FitError as err:
            raise ExperimentError(f"pure delta = {delta}: {err}") from None
    X_mean = 0.5 * (X["1"] + X["2"])
    out = Results(X1=X["1"], X2=X["2"], X=X_mean, couplings={})
    for coupling in couplings or COUPLINGS:
        res = CoupledEnsemble(delta1, delta2, M=M, L=L, model=model,
                              coupling=coupling).compute(X_mean).results
        out.couplings[coupling] = res
    return out


def score(prediction, measured_halves) -> float:
    """rms of predicted minus measured rho_i over both halves and all groups."""
    diff = [prediction.halves[k].rho - measured_halves[k].rho for k in ("1", "2")]
    return float(np.sqrt(np.mean(np.square(diff))))


@dataclass
class CouplingExperiment(HasResults):
    """Configure, run() the DEM (or pick up finished runs), and analyse each window.

    exp = CouplingExperiment("out/coupling", taps=[100], grains=6000).run()
    exp.results.windows[100].couplings["equal-c"]
    """

    folder: Path
    taps: list
    grains: int = 6000
    delta1: float = 0.2
    delta2: float = 0.3
    window: int = 10
    ranks: int = 1
    protocol: dict = field(default_factory=dict)   # further deck variables
    model: str = "paper"
    lmp: str = "lmp"
    mpirun: str = "mpirun"
    decks: Path | None = None      # None: DECKS
    echo: object = print

    def __post_init__(self):
        from .model import check_delta
        self.folder = Path(self.folder)
        check_delta(self.delta1)
        check_delta(self.delta2)
        if self.delta1 == self.delta2:
            raise ValueError("delta1 and delta2 must differ")
        self.taps = sorted(int(s) for s in self.taps)
        if not self.taps or self.taps[0] < 1:
            raise ValueError(f"taps must be positive, got {self.taps}")
        # The cell before the protocol: a wrong --grains is named first.
        if self.grains < 2:
            raise ValueError(f"grains must be >= 2, got {self.grains}")
        if self.ranks < 1:
            raise ValueError(f"ranks must be >= 1, got {self.ranks}")
        if not 1 <= self.window <= self.taps[0]:
            raise ValueError(f"window must be between 1 and the smallest S "
                             f"({self.taps[0]}), got {self.window}")
        self.cells = coupling_cells(self.delta1, self.delta2)
        self._results = None
        self._missing_call = "run()"

    def run(self, dem: bool = True, analyse: bool = True, only=None) -> "CouplingExperiment":
        """DEM runs (all cells, or those named in only), then the analysis."""
        start = time.time()
        actions = {}
        # A restart file after every tap: a stopped run loses at most one tap.
        protocol = {"ngrains": self.grains, "restart_every": 1, **self.protocol}
        names = [c.name for c in self.cells]
        for name in only or ():
            if name not in names:
                raise ValueError(f"unknown cell '{name}' (the cells: {', '.join(names)})")
        if dem:
            for cell in self.cells:
                if only and cell.name not in only:
                    continue
                actions[cell.name] = run_cell(cell, self.folder / cell.name, self.taps[-1],
                                              protocol, self.ranks, self.lmp, self.mpirun,
                                              self.echo, self.decks)
        dem_seconds = time.time() - start
        if not analyse:
            self._results = Results(windows={}, actions=actions, dem_seconds=dem_seconds,
                                    seconds=time.time() - start)
            return self
        # Per tap, up to the last window: the windows' row counts are read from it.
        series = {c.name: tap_series(self.folder / c.name, self.taps[-1])
                  for c in self.cells}
        windows = {}
        for S in self.taps:
            self.echo(f"analysis: taps {S - self.window + 1}..{S}")
            p1, p2, coupled = (measure(self.folder / c.name, S, self.window) for c in self.cells)
            triangle = triangle_statistics(self.folder / self.cells[2].name, S, self.window)
            rows = {name: window_rows(ser, S, self.window) for name, ser in series.items()}
            pred = predict(p1, p2, self.delta1, self.delta2, model=self.model)
            scores = {name: score(res, coupled.halves) for name, res in pred.couplings.items()}
            windows[S] = Results(pure={"1": p1, "2": p2}, coupled=coupled, triangle=triangle,
                                 rows=rows,
                                 prediction=pred, scores=scores,
                                 best=min(scores, key=scores.get))
        self._results = Results(windows=windows, series=series, actions=actions,
                                dem_seconds=dem_seconds, seconds=time.time() - start)
        return self
