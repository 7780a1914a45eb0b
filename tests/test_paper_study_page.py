"""The paper study's README table (scripts/paper_study.py): it is the one the committed
docs/results/paper_study.json gives, and rewriting it leaves the rest of README alone."""

import importlib.util
import json

import pytest

from tapcell.pipeline.paper_study import summary_lines
from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("paper_study_script",
                                              REPO / "scripts" / "paper_study.py")
script = importlib.util.module_from_spec(spec)
spec.loader.exec_module(script)


def readme_block(text):
    start, end = (text.index(m) for m in script.README_BLOCK)
    return text[start + len(script.README_BLOCK[0]):end].strip().splitlines()


def test_the_readme_table_is_the_committed_results():
    result = json.loads((REPO / "docs/results/paper_study.json").read_text())
    assert readme_block((REPO / "README.md").read_text()) == summary_lines(result)


def test_the_table_has_a_row_per_cell_and_window():
    result = {"pure": {"0.2": {"100": {"realisations": 4, "rho": {"a": 0.61},
                                       "rho_err": {"a": 0.01}, "X": 0.1, "X_err": 0.002},
                               "600": {"realisations": 3, "rho": {"a": 0.64},
                                       "rho_err": {"a": 0.02}, "X": 0.09, "X_err": 0.003}}},
              "coupled": {"0.2|0.3": {"600": {
                  "realisations": 3, "measured": {"1": {"a": 0.62}, "2": {"a": 0.5}},
                  "measured_err": {"1": {"a": 0.01}, "2": {"a": 0.02}}, "X": 0.2,
                  "X_err": 0.01, "agree": {"independent": False, "equal-c": True}}}}}
    lines = summary_lines(result)
    assert lines[2] == "| pure 0.2 | 100 | 4 | 0.610 ± 0.010 | 0.1000 ± 0.0020 | |"
    assert lines[3].startswith("| pure 0.2 | 600 | 3 | 0.640 ± 0.020 |")
    assert lines[4] == ("| coupled 0.2 / 0.3 | 600 | 3 | 0.620 ± 0.010 / 0.500 ± 0.020 "
                        "| 0.2000 ± 0.0100 | equal-c |")


def test_rewriting_the_table_keeps_the_rest(tmp_path):
    readme = tmp_path / "README.md"
    before, after = "# title\n\ntext\n\n", "\nmore text\n"
    readme.write_text(before + script.README_BLOCK[0] + "\n| old |\n" +
                      script.README_BLOCK[1] + after)
    result = json.loads((REPO / "docs/results/paper_study.json").read_text())
    script.update_readme(readme, result)
    text = readme.read_text()
    assert text.startswith(before) and text.endswith(script.README_BLOCK[1] + after)
    assert readme_block(text) == summary_lines(result) and "| old |" not in text
    readme.write_text("no block here\n")
    with pytest.raises(SystemExit, match="no paper_study summary block"):
        script.update_readme(readme, result)
    assert readme.read_text() == "no block here\n"
