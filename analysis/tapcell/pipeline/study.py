"""Ensembles of DEM realisations (the workflow in workflow/Snakefile), in five modules
along their seams, every name importable from here as well:

- plan: the config checked, its run groups, runs and stages (validate_config,
  study_runs, stage_ends);
- study_statistics: per-run statistics, their aggregate over realisations, the JSON
  files read back;
- study_predictions: the compactivity fits and the coupled predictions with bootstrap
  errors over realisations;
- study_report: the Markdown report and its figure;
- study_control: a study's progress, its processes and their stop.

Plain functions of plain data (dicts and lists, as stored in the workflow's JSON
files), so that they can be tested on synthetic realisations.
"""

from __future__ import annotations

from ..stats import bootstrap_means, mean_and_error, nan_for_null  # noqa: F401
from .plan import (CONFIG_KEYS, GROUP_KEYS, MODELS, STUDY_VARIABLES, Run,  # noqa: F401
                   StudyPlan, as_plan, cell_names, run_groups, stage_ends, study_runs,
                   validate_config)
from .study_control import (STUDY_LOCK, stop_study, study_processes,  # noqa: F401
                            study_progress)
from .study_predictions import (PREDICTED, fit_each, fit_or_nan, joint_at,  # noqa: F401
                                map_jobs, once_each, predict_each, predictions)
from .study_report import plot_study, report_lines  # noqa: F401
from .study_statistics import (UNREADABLE, aggregate, int_windows,  # noqa: F401
                               read_aggregate, read_predictions, read_record,
                               run_statistics, statistics_record, windows_of)

__all__ = ["run_statistics", "aggregate", "predictions", "report_lines", "plot_study",
           "mean_and_error", "bootstrap_means"]
