"""The paper study's README table (scripts/paper_study.py): it is the one the committed
docs/results/paper_study.json gives, and rewriting it leaves the rest of README alone."""

import importlib.util
import json
import math

import numpy as np
import pytest

from tapcell.pipeline.paper_study_analysis import coupled_entry, pure_entry
from tapcell.pipeline.paper_study_figures import series_band
from tapcell.pipeline.paper_study_page import (_nan_to_null, area_lines, details_lines,
                                               findings_lines, read_result, realisation_lines,
                                               summary_lines)
from tapcell.theory.calibrate import paper_dem_values
from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("paper_study_script",
                                              REPO / "scripts" / "paper_study.py")
script = importlib.util.module_from_spec(spec)
spec.loader.exec_module(script)


def readme_block(text):
    start, end = (text.index(m) for m in script.README_BLOCK)
    return text[start + len(script.README_BLOCK[0]):end].strip().splitlines()



def pure_plan(config: dict, seeds):
    """The StudyPlan of pure 0.3 runs of these seeds (to S = 100) with the config's
    grains and deck."""
    from tapcell.pipeline.plan import validate_config
    return validate_config({"out": "out/x", "window": 10, "ranks": 1, "pure": [0.3],
                            "taps": 100, "windows": [100], "seeds": list(seeds), **config})

def test_the_readme_table_is_the_committed_results():
    result = read_result((REPO / "docs/results/paper_study.json").read_text())
    assert readme_block((REPO / "README.md").read_text()) == summary_lines(result)


def _result():
    """A hand-made study result: pure 0.2 at S = 100 (with the paper's value) and 600,
    pure 0.3 at 600, the coupled 0.2 | 0.3 at 600."""
    return {"pure": {"0.2": {100: {"realisations": 4, "rho": {"a": 0.61},
                                     "rho_err": {"a": 0.01}, "X": 0.1, "X_err": 0.002,
                                     "X_at_N": 0.12, "paper_rho_a": 0.545},
                             600: {"realisations": 3, "rho": {"a": 0.64},
                                     "rho_err": {"a": 0.02}, "X": 0.09, "X_err": 0.003}},
                     "0.3": {600: {"realisations": 3, "rho": {"a": 0.55},
                                     "rho_err": {"a": 0.01}, "X": 0.2, "X_err": 0.003}}},
            "coupled": {"0.2|0.3": {600: {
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
    result["coupled"]["0.2|0.3"][600]["agree"]["equal-c"] = False
    assert "no coupling within error" in "\n".join(findings_lines(result))


def test_the_papers_dem_values_are_read_with_their_taps():
    values = paper_dem_values()
    assert set(values) == {"0.2", "0.3"} and set(values["0.3"]) == {100, 300, 600}
    assert values["0.2"][100] == (0.0996, 0.545)


def test_the_table_has_a_row_per_cell_and_window():
    result = {"pure": {"0.2": {100: {"realisations": 4, "rho": {"a": 0.61},
                                       "rho_err": {"a": 0.01}, "X": 0.1, "X_err": 0.002,
                                       "paper_rho_a": 0.545},
                               600: {"realisations": 3, "rho": {"a": 0.64},
                                       "rho_err": {"a": 0.02}, "X": 0.09, "X_err": 0.003}}},
              "coupled": {"0.2|0.3": {600: {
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
    result = read_result((REPO / "docs/results/paper_study.json").read_text())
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
    result["pure"]["0.2"][100]["per_realisation"] = {
        "17": {"rho": {"a": 0.6}, "height": 72.0, "grains_per_row": {"cell": 69.0}},
        "11": {"rho": {"a": 0.62}, "height": 72.5, "grains_per_row": {"cell": 70.0}}}
    result["coupled"]["0.2|0.3"][600]["per_realisation"] = {
        "11": {"halves": {"1": {"rho": {"a": 0.7}}, "2": {"rho": {"a": 0.5}}},
               "height": 71.0, "grains_per_row": {"1": 69.0, "2": 69.5}}}
    lines = realisation_lines(result)
    assert lines[4:7] == ["| pure 0.2 | 100 | 11 | 0.620 | 72.50 | 70.00 |",
                          "| pure 0.2 | 100 | 17 | 0.600 | 72.00 | 69.00 |",
                          "| coupled 0.2 / 0.3 | 600 | 11 | 0.700 / 0.500 | 71.00 | "
                          "69.00 / 69.50 |"]


def test_the_areas_have_a_row_per_source():
    result = _result()
    fives = lambda *v: dict(zip("abcde", v))
    result["pure"]["0.2"][100].update(
        area=fives(0.844, 0.848, 0.85, 0.854, 0.859),
        area_err=fives(0.0002, 0.0001, 0.0001, math.nan, 0.0003),
        model_area=fives(0.858, 0.864, 0.866, 0.869, 0.875))
    lines = area_lines(result)
    # one DEM row, one model row (no model at the measured N); the entries without
    # areas (0.2 at S = 600, 0.3) have none
    assert lines[-2:] == [
        "| 0.2 | 100 | DEM | 0.8440 ± 0.0002 | 0.8480 ± 0.0001 | 0.8500 ± 0.0001 | "
        "0.8540 | 0.8590 ± 0.0003 |",
        "| 0.2 | 100 | model, N = L | 0.8580 | 0.8640 | 0.8660 | 0.8690 | 0.8750 |"]
    assert lines[-3].startswith("|---|") and area_lines(_result()) == []


def _one_realisation_coupled():
    """coupled_entry for one realisation: measured errors NaN, a prediction that lies
    far from the measurement in every coupling."""
    nan = [math.nan] * 5
    halves = {k: {"rho": {"mean": [0.55, 0.25, 0.18, 0.015, 0.005], "stderr": nan},
                  "area": {"mean": [0.82, 0.83, 0.84, 0.85, 0.86], "stderr": nan}}
              for k in ("1", "2")}
    window = {"halves": halves, "height": {"mean": 71.7, "stderr": math.nan}, "seeds": [11]}
    couplings = {c: {"rho": {k: [0.70, 0.20, 0.08, 0.015, 0.005] for k in ("1", "2")},
                     "stderr": {k: [0.001] * 5 for k in ("1", "2")}}
                 for c in ("independent", "equal-c")}
    prediction = {"couplings": couplings, "X": 0.26, "X_spread": {"stderr": 0.002}}
    return coupled_entry(window, prediction, [{"grains_per_row": {"1": 34.8, "2": 35.5}}])


def test_one_realisation_judges_no_coupling():
    entry = _one_realisation_coupled()
    # 0.15 apart with 0.001 of prediction error would be "no" if the NaN were taken as 0
    assert entry["agree"] == {"independent": None, "equal-c": None}
    result = {"pure": {"0.25": {100: {"realisations": 4, "rho": {"a": 0.54},
                                        "rho_err": {"a": 0.006}, "X": 0.17, "X_err": 0.002}}},
              "coupled": {"0.25|0.35": {100: entry}}}
    text = "\n".join(findings_lines(result))
    assert "0.25|0.35, S = 100 (R = 1): one realisation: no error to judge by" in text
    assert "no coupling within error" not in text
    # the half has no error, so the difference gets none either
    assert "Narrow half minus pure 0.25: rho_a +0.010." in text
    assert summary_lines(result)[3] == ("| coupled 0.25 / 0.35 | 100 | 1 | 0.550 / 0.550 "
                                        "| 0.2600 ± 0.0020 | not judged (R = 1) |")


def test_one_realisation_has_no_X_error():
    """A bootstrap over one run resamples the same run: its spread is no error."""
    rho = [0.55, 0.25, 0.18, 0.015, 0.005]
    nan = [math.nan] * 5
    window = {"rho": {"mean": rho, "stderr": nan}, "area": {"mean": [0.85] * 5, "stderr": nan},
              "height": {"mean": 73.7, "stderr": math.nan}, "seeds": [11]}
    extras = [{"rho_a": rho[0], "rho": rho, "grains_per_row": {"cell": 69.0}}]
    entry = pure_entry(0.2, window, extras, 5, np.random.default_rng(1))
    assert math.isfinite(entry["X"]) and math.isnan(entry["X_err"])
    assert math.isnan(entry["X_at_N_err"])
    result = {"pure": {"0.2": {100: entry}}, "coupled": {}}
    assert summary_lines(result)[2] == f"| pure 0.2 | 100 | 1 | 0.550 | {entry['X']:.4f} | |"


def test_the_json_is_strict(tmp_path):
    """NaN is not JSON: the page's JSON writes a missing error as null, and the page's
    text reads null as no error."""
    saved = _nan_to_null({"a": np.float64("nan"), "b": [1.0, math.nan], "c": np.arange(2),
                          "d": {"e": np.nan}, "f": "text", "g": None})
    assert saved == {"a": None, "b": [1.0, None], "c": [0, 1], "d": {"e": None},
                     "f": "text", "g": None}
    json.dumps(saved, allow_nan=False)
    entry = _nan_to_null(_one_realisation_coupled())
    result = read_result(json.dumps({"pure": {}, "coupled": {"0.25|0.35": {100: entry}}},
                                    allow_nan=False))
    assert list(result["coupled"]["0.25|0.35"]) == [100]   # a window is an int inside
    assert summary_lines(result)[2].startswith("| coupled 0.25 / 0.35 | 100 | 1 | 0.550 / 0.550 |")


@pytest.mark.parametrize("args, message", [
    (["--config", "nowhere.yaml"], "--config nowhere.yaml: [Errno 2]"),
    (["--config", "README.md"], "--config README.md: mapping values are not allowed"),
    (["--bootstrap", "0"], "argument --bootstrap: must be at least 1, got 0"),
])
def test_bad_arguments_are_named_without_a_traceback(args, message, tmp_path):
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "paper_study.py"), *args,
                           "--out", str(tmp_path), "--no-readme"], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode != 0 and message in proc.stderr
    assert "Traceback" not in proc.stderr and list(tmp_path.iterdir()) == []


def test_two_realisations_give_the_spread_beside_the_error():
    """The coupled cell's DEM rows: rho_a ± standard error (sd spread) of two
    realisations 0.54 and 0.56 per half: mean 0.55, sd 0.0141, error 0.01."""
    runs = [[0.54, 0.26, 0.18, 0.015, 0.005], [0.56, 0.24, 0.18, 0.015, 0.005]]
    halves = {k: {"rho": {"mean": np.mean(runs, axis=0).tolist(),
                          "stderr": (np.std(runs, axis=0, ddof=1) / math.sqrt(2)).tolist()},
                  "area": {"mean": [0.85] * 5, "stderr": [0.001] * 5}}
              for k in ("1", "2")}
    window = {"halves": halves, "height": {"mean": 71.7, "stderr": 0.1}, "seeds": [11, 13]}
    couplings = {"equal-c": {"rho": {k: [0.55, 0.25, 0.18, 0.015, 0.005] for k in ("1", "2")},
                             "stderr": {k: [0.001] * 5 for k in ("1", "2")}}}
    prediction = {"couplings": couplings, "X": 0.26, "X_spread": {"stderr": 0.002}}
    extras = [{"seed": seed, "grains_per_row": {"1": 34.8, "2": 35.5},
               "window_stats": {"height": 71.7, "halves": {
                   k: {"rho": rho, "area": [0.85] * 5} for k in ("1", "2")}}}
              for seed, rho in zip((11, 13), runs)]
    entry = coupled_entry(window, prediction, extras)
    assert entry["measured_sd"]["1"]["a"] == pytest.approx(0.02 / math.sqrt(2))
    assert entry["agree"] == {"equal-c": True}
    lines = details_lines({"pure": {}, "coupled": {"0.25|0.35": {100: entry}}, "grains": 6000,
                        "window": 10}, "cmd", "abc1234", {})
    assert "### 0.25|0.35, S = 100 (2 realisations, mean X = 0.2600 ± 0.0020)" in lines
    assert "| 1 | DEM | 0.550 ± 0.010 (sd 0.014) | 0.250 ± 0.010 |" in "\n".join(lines)
    one = details_lines({"pure": {}, "coupled": {"0.25|0.35": {100: _one_realisation_coupled()}},
                      "grains": 6000, "window": 10}, "cmd", "abc1234", {})
    assert "### 0.25|0.35, S = 100 (1 realisation, mean X = 0.2600 ± 0.0020)" in one
    assert "| 1 | DEM | 0.550 | 0.250 |" in "\n".join(one)


def test_the_series_band_keeps_the_taps_of_the_runs_that_went_on():
    # two runs to tap 3, one of them on to tap 5: the later taps are that run's alone
    per_seed = {1: {"tap": [0, 1, 2, 3], "cell": [0.3, 0.4, 0.5, 0.6]},
                2: {"tap": [0, 1, 2, 3, 4, 5], "cell": [0.3, 0.2, 0.5, 0.4, 0.7, 0.8]}}
    taps, mean, sd, count = series_band(per_seed, "cell")
    assert taps.tolist() == [0, 1, 2, 3, 4, 5] and count.tolist() == [2, 2, 2, 2, 1, 1]
    np.testing.assert_allclose(mean, [0.3, 0.3, 0.5, 0.5, 0.7, 0.8])
    np.testing.assert_allclose(sd[:4], [0.0, np.sqrt(0.02), 0.0, np.sqrt(0.02)], atol=1e-12)
    assert np.isnan(sd[4:]).all()        # one run left: no spread, not a spread of 0


def _page(args, cwd):
    import subprocess
    import sys
    return subprocess.run([sys.executable, str(REPO / "scripts" / "paper_study.py"), *args],
                          cwd=cwd, capture_output=True, text=True)


def test_an_empty_or_wrong_runs_folder_writes_nothing(tmp_path):
    # It exited 0 and replaced docs/results/paper_study.{md,json} and README's table.
    config = tmp_path / "study.yaml"
    config.write_text(f"out: {tmp_path}/study\ngrains: 690\nwindow: 2\nranks: 1\n"
                      "pure: [0.2]\ntaps: 4\nwindows: [4]\nseeds: [15485863, 32452843]\n"
                      "deck: {length: 69}\n")
    committed = {p: p.read_bytes() for p in [REPO / "README.md",
                                             *(REPO / "docs" / "results").glob("paper_study*")]}
    (tmp_path / "study" / "runs").mkdir(parents=True)
    proc = _page(["--config", str(config)], tmp_path)       # the default --out
    assert proc.returncode != 0 and "2 of the config's 2 runs have no run folder" in proc.stderr
    assert "Traceback" not in proc.stderr
    run = tmp_path / "study" / "runs" / "pure_0.2" / "seed15485863"
    run.mkdir(parents=True)
    (run / "taps.txt").write_text("tap step time jammed steps height top ke_trans ke_rot wall\n")
    (run / "cell.txt").write_text("cell pure delta 0.3 dp 0.002 length 69 ngrains 690 "
                                  "seed 15485863 fill random\n")
    proc = _page(["--config", str(config), "--allow-missing"], tmp_path)
    assert proc.returncode != 0 and "runs that are not the config's" in proc.stderr
    assert "pure_0.2 seed 15485863: delta 0.3 in" in proc.stderr
    (run / "cell.txt").write_text("cell pure delta 0.2 dp 0.002 length 69 ngrains 690 "
                                  "seed 15485863 fill random\n")
    proc = _page(["--config", str(config)], tmp_path)
    assert proc.returncode != 0 and "1 of the config's 2 runs have no run folder " \
        "(--allow-missing to go on)" in proc.stderr
    assert {p: p.read_bytes() for p in committed} == committed


def test_a_run_at_another_timestep_is_not_the_studys(tmp_path):
    """The config leaves dt to the deck: a run of the timestep's reference (6e-6 s) in
    the study's runs folder is refused, not averaged with the deck's 2e-5 s runs."""
    from tapcell.pipeline.paper_study_analysis import study_mismatches
    config = {"grains": 6000, "deck": {"length": 69}}
    physics = ("youngs 5e6 poisson 0.45 restitution 0.5 friction 0.1 density 2500 "
               "threshold 1e-5 hold_time 3e-3 sample_time 6e-5 max_time 2.4")
    for seed, dt in ((15485863, "2e-5"), (32452843, "6e-6")):
        run = tmp_path / "runs" / "pure_0.3" / f"seed{seed}"
        run.mkdir(parents=True)
        (run / "taps.txt").write_text("tap step\n")
        (run / "cell.txt").write_text(f"cell pure delta 0.3 dp 0.002 length 69 ngrains 6003 "
                                      f"seed {seed} fill random dt {dt} {physics}\n")
    missing, wrong = study_mismatches(tmp_path, pure_plan(config, (15485863, 32452843)))
    assert missing == []
    assert len(wrong) == 1 and "seed 32452843: dt 6e-06" in wrong[0]
    assert "2e-5 the deck's default" in wrong[0]
    # a config that asks for 6e-6 takes that run and refuses the other
    _, wrong = study_mismatches(tmp_path, pure_plan({**config, "deck": {"length": 69,
                                                                       "dt": 6e-6}},
                                                    (15485863, 32452843)))
    assert len(wrong) == 1 and "seed 15485863: dt 2e-05" in wrong[0]


def test_a_run_without_the_tangential_dashpot_is_not_the_studys(tmp_path):
    """A run of the contact study (tangential_damping off) is refused; a run whose
    cell.txt does not name the switch had the deck's default and is taken."""
    from tapcell.pipeline.paper_study_analysis import study_mismatches
    physics = ("dt 2e-5 youngs 5e6 poisson 0.45 restitution 0.5 friction 0.1 density 2500 "
               "threshold 1e-5 hold_time 3e-3 sample_time 6e-5 max_time 2.4")
    runs = [("pure_0.3", 15485863), ("pure_0.3", 32452843), ("pure_0.3", 49979687)]
    for (_, seed), switch in zip(runs, ("", " tangential_damping on",
                                        " tangential_damping off")):
        run = tmp_path / "runs" / "pure_0.3" / f"seed{seed}"
        run.mkdir(parents=True)
        (run / "taps.txt").write_text("tap step\n")
        (run / "cell.txt").write_text(f"cell pure delta 0.3 dp 0.002 length 69 ngrains 6003 "
                                      f"seed {seed} fill random {physics}{switch}\n")
    missing, wrong = study_mismatches(tmp_path, pure_plan({"grains": 6000,
                                                           "deck": {"length": 69}},
                                                          [seed for _, seed in runs]))
    assert missing == [] and len(wrong) == 1
    assert "seed 49979687: tangential_damping off in" in wrong[0]
    assert "on the deck's default" in wrong[0]


def test_the_drift_is_the_mean_slope_over_realisations_of_the_last_100_taps():
    from tapcell.pipeline.paper_study_analysis import drift
    taps = np.arange(0, 301)
    series = {s: {"tap": taps.tolist(), "cell": (0.5 + b * taps + 0.3 * (taps <= 200)).tolist()}
              for s, b in ((11, 1e-4), (13, 2e-4), (17, 3e-4))}
    series[19] = {"tap": taps[:250].tolist(), "cell": [0.5] * 250}   # short of S = 300
    d = drift(series, [11, 13, 17, 19], "cell", 300)
    # taps 201..300 only: the step at tap 200 lies outside the span
    assert d["per_100_taps"] == pytest.approx(0.02) and d["realisations"] == 3
    assert d["err"] == pytest.approx(np.std([0.01, 0.02, 0.03], ddof=1) / np.sqrt(3))
    assert d["taps"] == [201, 300]
    assert drift(series, [19], "cell", 300) is None
    assert drift(series, [11], "cell", 99) is None            # fewer than 100 taps to S
    one = drift(series, [11], "cell", 300)
    assert one["realisations"] == 1 and math.isnan(one["err"])


def test_the_page_shows_the_drift_in_errors():
    from tapcell.pipeline.paper_study_page import drift_lines
    result = {"pure": {"0.3": {300: {"drift": {"per_100_taps": 0.012, "err": 0.003,
                                               "realisations": 3, "taps": [201, 300]}}}},
              "coupled": {"0.2|0.3": {300: {"drift": {
                  "1": {"per_100_taps": -0.001, "err": None, "realisations": 1,
                        "taps": [201, 300]}, "2": None}}}}}
    lines = drift_lines(result)
    assert "| pure 0.3 | 300 | 3 | taps 201..300 | +0.0120 ± 0.0030 | 4.0 |" in lines
    assert "| coupled 0.2 / 0.3 half 1 | 300 | 1 | taps 201..300 | -0.0010 | " \
           "(one realisation) |" in lines
    assert drift_lines({"pure": {}, "coupled": {}}) == []


def _coupled_entry_for_shape(predicted_rows, predicted_top):
    from tapcell.pipeline.paper_study_analysis import judge_shape
    rho = {g: 0.2 for g in "abcde"}
    entry = {"realisations": 3, "grains_per_row": {"1": 34.55, "2": 35.26},
             "grains_per_row_err": {"1": 0.1, "2": 0.05},
             "wide_minus_narrow_top": 0.96, "wide_minus_narrow_top_err": 0.39,
             "half_grains": {"1": 2950.0, "2": 3053.0}, "half_grains_err": {"1": 8.0, "2": 8.0},
             "agree": {"c": True},
             "predicted": {"c": {k: {**rho, "grains": 3001.5, "grains_per_half_row": n,
                                     "top": 73.0}
                                 for k, n in zip(("1", "2"), predicted_rows)}},
             "predicted_err": {"c": {"1": {}, "2": {}, "top_difference": 0.1}}}
    entry["predicted"]["c"]["top_difference"] = predicted_top
    entry["shape"] = {"c": judge_shape(entry, "c")}
    return entry


def test_a_coupling_matches_the_halves_shape_only_with_its_rows_and_its_top():
    """Grains per half row within 0.1 in both halves; the top difference of the DEM's
    sign and within 2 combined errors; a difference that is 0 by construction has no
    sign and does not agree."""
    from tapcell.pipeline.paper_study_page import shape_lines
    good = _coupled_entry_for_shape((34.6, 35.2), 0.5)["shape"]["c"]
    assert good["grains_per_half_row"] is True and good["top_difference"] is True
    rows = _coupled_entry_for_shape((34.5, 34.5), 0.5)["shape"]["c"]
    assert rows["grains_per_half_row"] is False and rows["top_difference"] is True
    for top in (0.0, -0.5, 2.0):        # no sign; the wrong sign; 2.6 errors off
        assert _coupled_entry_for_shape((34.6, 35.2), top)["shape"]["c"]["top_difference"] \
            is False
    text = "\n".join(shape_lines(_coupled_entry_for_shape((34.5, 34.5), 0.0)))
    assert "| c | 3002 | 3002 | 34.50 | 34.50 | 0.00 ± 0.10 | no | no |" in text
    assert "| DEM | 2950 ± 8 | 3053 ± 8 | 34.55 ± 0.10 | 35.26 ± 0.05 | 0.96 ± 0.39 | | |" in text
    assert "No coupling describes the halves. Fails, and where: c (grains per half row, " \
        "top)." in text
    text = "\n".join(shape_lines(_coupled_entry_for_shape((34.6, 35.2), 0.5)))
    assert "Describes the halves: c." in text
