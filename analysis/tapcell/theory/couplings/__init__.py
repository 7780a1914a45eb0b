"""The couplings of the coupled cell's joint ensemble, one module each (base: what a
coupling declares, and the registry).  Every module of this package is loaded here,
so a coupling added as a module of its own is registered."""

import importlib
import pkgutil

from .base import (COUPLINGS, METHODS, Coupling, Exchanging, FixedGrains, composition_step,
                   coupling_named, mean_compactivity, register)

for _module in pkgutil.iter_modules(__path__):
    if _module.name != "base":
        importlib.import_module(f"{__name__}.{_module.name}")

__all__ = ["COUPLINGS", "METHODS", "Coupling", "Exchanging", "FixedGrains",
           "composition_step", "coupling_named", "mean_compactivity", "register"]
