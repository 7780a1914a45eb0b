"""tapcell: statistics of tapped, jammed granular packings in a thin cell.

Lévay et al., "Interacting jammed granular systems" (``shared/paper``): identical
spheres in a cell of width (1+delta) d_p, tapped by LIGGGHTS with ``fix tap``; the
Edwards volume ensemble predicts the fractions of the five configuration groups.

The package in layers (imports go downwards only):

- ``tapcell.theory``: configurations, pair counts, the model, partition sums, the
  Edwards and joint ensembles, calibration, minimal areas, the Monte Carlo model;
- ``tapcell.dem``: the DEM's files (tap table, dump, run folders, carry), the
  classifier twin, grains per row, window averages, the DEM runner;
- ``tapcell.pipeline``: the coupling experiment, studies over realisations, reports;
- ``tapcell.cli``: the ``tapcell`` command;

over ``results`` (the results container), ``stats`` and ``errors``.
"""

from .dem.classify import CellWalls
from .dem.configanalysis import ConfigGroupAnalysis
from .pipeline.coupling_experiment import CouplingExperiment
from .theory.edwards import EdwardsEnsemble, FitError, fit_compactivity
from .theory.joint_ensemble import CoupledEnsemble, joint_prediction
from .theory.montecarlo import SpinModel

__version__ = "0.1.0"

__all__ = ["CellWalls", "ConfigGroupAnalysis", "CouplingExperiment", "CoupledEnsemble",
           "EdwardsEnsemble", "FitError", "SpinModel", "fit_compactivity", "joint_prediction"]
