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

from importlib import import_module

__version__ = "0.1.0"

# The package's main objects, each imported from its module when first asked for, so
# that `import tapcell.cli` (every `tapcell` command) does not load MDAnalysis.
_HOMES = {"CellWalls": ".dem.classify", "ConfigGroupAnalysis": ".dem.configanalysis",
          "CouplingExperiment": ".pipeline.coupling_experiment",
          "CoupledEnsemble": ".theory.joint_ensemble", "EdwardsEnsemble": ".theory.edwards",
          "FitError": ".theory.edwards", "SpinModel": ".theory.montecarlo",
          "fit_compactivity": ".theory.edwards", "joint_prediction": ".theory.joint_ensemble"}

__all__ = sorted(_HOMES)


def __getattr__(name):
    if name in _HOMES:
        return getattr(import_module(_HOMES[name], __name__), name)
    raise AttributeError(f"module 'tapcell' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_HOMES))
