"""The docstring examples of the package run as written (the costly ones, a DEM run or
a dump, are marked +SKIP in place)."""

import doctest
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "analysis" / "tapcell"
WITH_EXAMPLES = sorted(".".join(("tapcell",) + p.relative_to(PACKAGE).with_suffix("").parts)
                       for p in PACKAGE.rglob("*.py") if ">>>" in p.read_text())


def test_the_examples_are_found():
    assert {"tapcell.dem.cell", "tapcell.dem.runfolder", "tapcell.theory.edwards"} <= \
        set(WITH_EXAMPLES)


@pytest.mark.parametrize("name", WITH_EXAMPLES)
def test_docstring_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0
