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
