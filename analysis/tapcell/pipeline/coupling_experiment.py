"""The paper's coupling experiment on our own DEM (paper, "Coupling of two jammed
subsystems", Fig. 6): pure cells delta1 and delta2 and the coupled cell delta1 | delta2,
the same grains and protocol, S taps each; rho_i per tap from compute configgroups
(per half in the coupled cell); X fitted to each pure cell, their mean, and the joint
ensemble's prediction per half for every coupling, next to the coupled cell's DEM.

CouplingExperiment runs (or resumes, or skips) the three DEM runs and analyses each
window with the plain functions of tapcell.dem.windows and joint_prediction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..defaults import GRAINS, LENGTH
from ..dem.runfolder import RunFolder, Window
from ..dem.cell import coupling_cells
from ..dem.runner import check_run, run_cell
from ..dem.windows import measure, triangle_statistics, window_rows
from ..results import HasResults, Results
from ..theory.joint_ensemble import COUPLINGS, joint_prediction
from ..theory.model import check_delta


def predict(pure1: Results, pure2: Results, delta1: float, delta2: float,
            M: int = GRAINS, L: float = LENGTH, model: str = "paper",
            couplings=None) -> Results:
    """joint_prediction from two pure cells' window measurements (tapcell.dem.windows)."""
    return joint_prediction(delta1, float(pure1.rho[0]), delta2, float(pure2.rho[0]), M=M,
                            L=L, model=model, couplings=couplings or COUPLINGS)


def score(prediction, measured_halves) -> float:
    """rms of predicted minus measured rho_i over both halves and all groups."""
    diff = [prediction.halves[k].rho - measured_halves[k].rho for k in ("1", "2")]
    return float(np.sqrt(np.mean(np.square(diff))))


@dataclass
class CouplingExperiment(HasResults):
    """The coupling experiment: configure, run() the DEM (or pick up finished runs),
    and analyse each window.

    Parameters
    ----------
    folder : path
        Folder of the three runs (pure_delta1, pure_delta2, coupled_delta1_delta2).
    taps : list of int
        Window ends S; the runs go to the largest.
    grains : int
        Grains per cell (6000).
    delta1, delta2 : float
        The narrow and the wide half (0.2, 0.3).
    window : int
        Taps averaged per window (10).
    ranks : int
        MPI ranks per DEM run.
    protocol : dict
        Further deck variables (energy, dt, ...: SI units, as the decks).
    model : str
        Edwards model conventions ("paper").
    lmp, mpirun, decks
        How the runs are started (tapcell.dem.runner.run_cell).

    Results (after ``run()``)
    -------------------------
    windows : dict
        Per S: ``pure`` and ``coupled`` measurements (rho_i, <A_i> in d_p^2, height
        in d_p), ``prediction`` (joint_prediction: X1, X2, X and rho_i per coupling),
        ``scores`` (rms per coupling), ``best``, ``rows``, ``triangle``.
    series : dict
        Per cell the per-tap series (tapcell.dem.runfolder.RunFolder.series).

    Examples
    --------
    >>> exp = CouplingExperiment("out/coupling", taps=[100], grains=6000).run()
    ... # doctest: +SKIP
    >>> exp.results.windows[100].prediction.couplings["equal-c"]   # doctest: +SKIP
    """

    folder: Path
    taps: list
    grains: int = GRAINS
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
            chosen = [c for c in self.cells if not only or c.name in only]
            # every deck checked before any run starts: a bad variable of the coupled
            # deck is named now, not after hours of the pure runs
            for cell in chosen:
                check_run(cell, self.folder / cell.name, self.taps[-1], protocol, self.lmp,
                          self.decks)
            for cell in chosen:
                actions[cell.name] = run_cell(cell, self.folder / cell.name, self.taps[-1],
                                              protocol, self.ranks, self.lmp, self.mpirun,
                                              self.echo, self.decks)
        dem_seconds = time.time() - start
        if not analyse:
            self._results = Results(windows={}, actions=actions, dem_seconds=dem_seconds,
                                    seconds=time.time() - start)
            return self
        # Per tap, up to the last window: the windows' row counts are read from it.
        runs = {c.name: RunFolder(self.folder / c.name) for c in self.cells}
        series = {name: run.series(self.taps[-1]) for name, run in runs.items()}
        windows = {}
        for S in self.taps:
            self.echo(f"analysis: taps {S - self.window + 1}..{S}")
            window = Window(S, self.window)
            p1, p2, coupled = (measure(runs[c.name], window) for c in self.cells)
            triangle = triangle_statistics(runs[self.cells[2].name], window)
            rows = {name: window_rows(ser, window) for name, ser in series.items()}
            pred = predict(p1, p2, self.delta1, self.delta2, model=self.model)
            scores = {name: score(res, coupled.halves) for name, res in pred.couplings.items()}
            windows[S] = Results(pure={"1": p1, "2": p2}, coupled=coupled, triangle=triangle,
                                 rows=rows,
                                 prediction=pred, scores=scores,
                                 best=min(scores, key=scores.get))
        self._results = Results(windows=windows, series=series, actions=actions,
                                dem_seconds=dem_seconds, seconds=time.time() - start)
        return self
