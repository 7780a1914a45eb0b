"""The paper's DEM study with real statistics (workflow/config/paper_study.yaml), in the
shape of freud's and MDAnalysis's analyses: configure, compute(), then report() (the
page, its JSON) and plot() (the figures).

    >>> study = PaperStudy("out/paper_study", validate_config(config)).compute()  # doctest: +SKIP
    >>> study.report("docs/results", command, commit)                   # doctest: +SKIP
    >>> study.plot("out/figures")                                       # doctest: +SKIP

The analysis is paper_study_analysis, the page paper_study_page, the figures
paper_study_figures; scripts/paper_study.py is the command.
"""

from __future__ import annotations

from pathlib import Path

from ..defaults import SEED
from ..results import HasResults
from .paper_study_analysis import analyse
from .paper_study_figures import plot_figures
from .paper_study_page import write_outputs


class PaperStudy(HasResults):
    """The study of the workflow's folder `out` (runs/CELL/seedP/).

    Parameters
    ----------
    out : path
        The workflow's out folder.
    plan : StudyPlan
        The study's plan (tapcell.pipeline.plan.validate_config of its config).
    runs : sequence of Run, optional
        The runs to analyse (default: every run of the plan).
    resamples, seed, model, jobs
        The bootstrap over realisations and the model, as paper_study_analysis.analyse.
    """

    _missing_call = "compute()"

    def __init__(self, out, plan, runs=None, resamples: int = 200,
                 seed: int = SEED, model: str = "paper", jobs: int = 1):
        self.out, self.plan = Path(out), plan
        self.runs = tuple(plan.runs if runs is None else runs)
        self.resamples, self.seed, self.model, self.jobs = resamples, seed, model, jobs

    def compute(self) -> "PaperStudy":
        """Every run at the windows it has reached, the aggregate and the predictions."""
        self._results = analyse(self.out, self.plan, self.runs, resamples=self.resamples,
                                seed=self.seed, model=self.model, jobs=self.jobs)
        return self

    def report(self, folder, command: str, commit: str, prefix: str = "paper_study") -> dict:
        """PREFIX.md, PREFIX.json and the figures in folder; returns the files written."""
        return write_outputs(self.results, Path(folder), command, commit, prefix=prefix)

    def plot(self, folder, prefix: str = "paper_study") -> dict:
        """The figures alone in folder: {name: file name}."""
        return plot_figures(self.results, Path(folder), prefix)
