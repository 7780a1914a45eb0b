"""docs/api.md's examples run as doctests, from the repository root (they read a carried
run of runs/paper_study)."""

import doctest
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_the_python_quick_start_runs_as_written(monkeypatch):
    monkeypatch.chdir(REPO)
    result = doctest.testfile(str(REPO / "docs" / "api.md"), module_relative=False,
                              optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 20 and result.failed == 0
