"""The paper study's README table (scripts/paper_study.py): it is the one the committed
docs/results/paper_study.json gives, and rewriting it leaves the rest of README alone."""

import importlib.util
import json

import pytest

from tapcell.pipeline.paper_study import findings_lines, realisation_lines, summary_lines
from tapcell.theory.calibrate import paper_dem_values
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


def _result():
    """A hand-made study result: pure 0.2 at S = 100 (with the paper's value) and 600,
    pure 0.3 at 600, the coupled 0.2 | 0.3 at 600."""
    return {"pure": {"0.2": {"100": {"realisations": 4, "rho": {"a": 0.61},
                                     "rho_err": {"a": 0.01}, "X": 0.1, "X_err": 0.002,
                                     "X_at_N": 0.12, "paper_rho_a": 0.545},
                             "600": {"realisations": 3, "rho": {"a": 0.64},
                                     "rho_err": {"a": 0.02}, "X": 0.09, "X_err": 0.003}},
                     "0.3": {"600": {"realisations": 3, "rho": {"a": 0.55},
                                     "rho_err": {"a": 0.01}, "X": 0.2, "X_err": 0.003}}},
            "coupled": {"0.2|0.3": {"600": {
                "realisations": 3, "measured": {"1": {"a": 0.67}, "2": {"a": 0.5}},
                "measured_err": {"1": {"a": 0.01}, "2": {"a": 0.02}}, "X": 0.2,
                "X_err": 0.01, "agree": {"independent": False, "equal-c": True},
                "rms": {"independent": 0.1, "equal-c": 0.02}}}}}


def test_what_agrees_is_read_off_the_numbers():
    text = "\n".join(findings_lines(_result()))
    assert "the paper's DEM has rho_a 0.545; ours differs by +0.065, 6.5 standard errors" \
        in text
    assert "differs from X at N = L by at most +0.0200 (delta 0.2)" in text
    assert "0.2|0.3, S = 600 (R = 3): within error: equal-c; smallest rms equal-c (0.020)" \
        in text
    # the coupling effect: each half against its own pure cell at the same S
    assert "Narrow half minus pure 0.2: rho_a +0.030 ± 0.022" in text
    assert "Wide half minus pure 0.3: rho_a -0.050 ± 0.022" in text
    result = _result()
    result["coupled"]["0.2|0.3"]["600"]["agree"]["equal-c"] = False
    assert "no coupling within error" in "\n".join(findings_lines(result))


def test_the_papers_dem_values_are_read_with_their_taps():
    values = paper_dem_values()
    assert set(values) == {"0.2", "0.3"} and set(values["0.3"]) == {"100", "300", "600"}
    assert values["0.2"]["100"] == (0.0996, 0.545)


def test_the_table_has_a_row_per_cell_and_window():
    result = {"pure": {"0.2": {"100": {"realisations": 4, "rho": {"a": 0.61},
                                       "rho_err": {"a": 0.01}, "X": 0.1, "X_err": 0.002,
                                       "paper_rho_a": 0.545},
                               "600": {"realisations": 3, "rho": {"a": 0.64},
                                       "rho_err": {"a": 0.02}, "X": 0.09, "X_err": 0.003}}},
              "coupled": {"0.2|0.3": {"600": {
                  "realisations": 3, "measured": {"1": {"a": 0.62}, "2": {"a": 0.5}},
                  "measured_err": {"1": {"a": 0.01}, "2": {"a": 0.02}}, "X": 0.2,
                  "X_err": 0.01, "agree": {"independent": False, "equal-c": True}}}}}
    lines = summary_lines(result)
    assert lines[2] == "| pure 0.2 | 100 | 4 | 0.610 ± 0.010 (paper 0.545) | 0.1000 ± 0.0020 | |"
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


def test_the_settings_line_takes_the_decks_defaults(tmp_path):
    from tapcell.dem.runner import deck_defaults
    deck = tmp_path / "deck.in"
    deck.write_text("variable dt          index 2e-5   # timestep, s\n"
                    "# variable dt index 1e-3\n"
                    "variable half       equal ${dt}/2\n"
                    "variable out index out/pure\n")
    assert deck_defaults(deck) == {"dt": "2e-5", "out": "out/pure"}


def test_each_realisation_has_a_row():
    result = _result()
    result["pure"]["0.2"]["100"]["per_realisation"] = {
        "17": {"rho": {"a": 0.6}, "height": 72.0, "grains_per_row": {"cell": 69.0}},
        "11": {"rho": {"a": 0.62}, "height": 72.5, "grains_per_row": {"cell": 70.0}}}
    result["coupled"]["0.2|0.3"]["600"]["per_realisation"] = {
        "11": {"halves": {"1": {"rho": {"a": 0.7}}, "2": {"rho": {"a": 0.5}}},
               "height": 71.0, "grains_per_row": {"1": 69.0, "2": 69.5}}}
    lines = realisation_lines(result)
    assert lines[4:7] == ["| pure 0.2 | 100 | 11 | 0.620 | 72.50 | 70.00 |",
                          "| pure 0.2 | 100 | 17 | 0.600 | 72.00 | 69.00 |",
                          "| coupled 0.2 / 0.3 | 600 | 11 | 0.700 / 0.500 | 71.00 | "
                          "69.00 / 69.50 |"]
