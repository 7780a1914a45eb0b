"""A results container in the manner of MDAnalysis's ``Results``: attributes that
are also dictionary keys."""

from __future__ import annotations


class Results(dict):
    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError:
            raise AttributeError(key) from None

    def __setattr__(self, key, value):
        self[key] = value


class NotComputedError(RuntimeError):
    """A result was read before compute() ran."""


class HasResults:
    """For compute objects: `results` is there once compute() or run() has set
    self._results, and says which call is missing before."""

    _results = None
    _missing_call = "compute(X)"

    @property
    def results(self) -> Results:
        if self._results is None:
            raise NotComputedError(f"call {self._missing_call} before reading results")
        return self._results
