"""Aggregation over realisations, bootstrap and fits, on synthetic realisations with
known mean and spread (tapcell.study)."""

import copy
import math
import os
import re
from pathlib import Path

import numpy as np
import pytest

from tapcell.theory.edwards import EdwardsEnsemble
from tapcell.pipeline.study import (aggregate, predictions, report_lines, statistics_record,
                                    validate_config)
from tapcell.stats import bootstrap_means, mean_and_error


def _pure_run(seed, rho, area=None, height=70.0, status="ok", cell="pure_0.3"):
    area = [0.85, 0.86, 0.87, 0.88, float("nan")] if area is None else area
    return {"cell": cell, "seed": seed, "status": status,
            "stats": {10: {"rho": list(rho), "area": list(area), "height": height}}}


def test_mean_and_standard_error_of_known_values():
    rho_a = [0.4, 0.5, 0.6]
    runs = [_pure_run(11 + k, [r, 0.3, 0.2, 0.1 - r + 0.4, 0.0], height=70 + k)
            for k, r in enumerate(rho_a)]
    w = aggregate(runs)["pure_0.3"]["windows"][10]
    assert w["rho"]["mean"][0] == pytest.approx(0.5)
    assert w["rho"]["stderr"][0] == pytest.approx(0.1 / math.sqrt(3))
    assert w["rho"]["stderr"][1] == pytest.approx(0.0)
    assert w["height"]["mean"] == pytest.approx(71.0)
    assert w["height"]["stderr"] == pytest.approx(1.0 / math.sqrt(3))
    assert w["rho"]["realisations"] == 3


def test_absent_groups_and_single_realisations_give_nan_not_zero():
    mean, err = mean_and_error([[1.0, np.nan], [3.0, np.nan]])
    assert mean[0] == 2.0 and np.isnan(mean[1]) and np.isnan(err[1])
    mean, err = mean_and_error([[1.0, 2.0]])
    assert np.all(np.isnan(err))


def test_failed_runs_are_listed_and_left_out():
    ok = "".join(["o", "k"])          # as read from stats.json: not an interned "ok"
    runs = [_pure_run(11, [0.4, 0.3, 0.2, 0.1, 0.0], status=ok),
            _pure_run(13, [0.6, 0.2, 0.1, 0.1, 0.0]),
            {"cell": "pure_0.3", "seed": 17, "status": "failed", "error": "code 1",
             "log": "x/screen.txt", "log_tail": ["ERROR: boom"]}]
    agg = aggregate(runs)["pure_0.3"]
    assert agg["seeds"] == [11, 13]
    assert agg["failed"][0]["seed"] == 17 and agg["failed"][0]["log_tail"] == ["ERROR: boom"]
    assert agg["windows"][10]["rho"]["mean"][0] == pytest.approx(0.5)


def test_bootstrap_spread_is_the_standard_error():
    rng = np.random.default_rng(104729)
    values = rng.normal(0.5, 0.1, size=40)
    boot = bootstrap_means(values, 4000, np.random.default_rng(15485863))
    expected = values.std(ddof=0) / math.sqrt(len(values))
    assert boot.std() == pytest.approx(expected, rel=0.05)
    assert np.all(bootstrap_means(np.full(5, 0.3), 50, rng) == 0.3)


def test_fits_recover_the_compactivity_and_identical_realisations_have_no_spread():
    rho = {d: EdwardsEnsemble(d).compute(X).rho for d, X in ((0.2, 0.15), (0.3, 0.25))}
    runs = [_pure_run(s, rho[d], cell=f"pure_{d:g}") for d in (0.2, 0.3) for s in (11, 13, 17)]
    pred = predictions(runs, [0.2, 0.3], [(0.2, 0.3)], resamples=5,
                       couplings=["independent"])
    assert pred["pure"]["pure_0.2"][10]["X"] == pytest.approx(0.15, rel=1e-6)
    assert pred["pure"]["pure_0.3"][10]["X"] == pytest.approx(0.25, rel=1e-6)
    assert pred["pure"]["pure_0.3"][10]["stderr"] == pytest.approx(0.0, abs=1e-9)
    coupled = pred["coupled"]["coupled_0.2_0.3"][10]
    assert coupled["X"] == pytest.approx(0.2, rel=1e-6)
    assert coupled["couplings"]["independent"]["stderr"]["1"] == pytest.approx([0.0] * 5, abs=1e-9)


def test_a_realisation_added_to_one_cell_leaves_the_bootstrap_of_another_as_it_was():
    """Each (cell, window) resamples from its own stream: a fifth realisation of the 0.2
    cell (more draws from one shared stream) leaves the 0.3 cell's X and its bootstrap
    error the same numbers, and the 0.2 cell's change."""
    def realisations(delta, Xs):
        return [_pure_run(11 + 2 * k, EdwardsEnsemble(delta).compute(X).rho,
                          cell=f"pure_{delta:g}") for k, X in enumerate(Xs)]
    pure_3 = realisations(0.3, (0.2, 0.25, 0.3))
    before = predictions(realisations(0.2, (0.1, 0.15, 0.2, 0.25)) + pure_3, [0.2, 0.3], [],
                         resamples=5)["pure"]
    after = predictions(realisations(0.2, (0.1, 0.15, 0.2, 0.25, 0.3)) + pure_3, [0.2, 0.3],
                        [], resamples=5)["pure"]
    assert after["pure_0.3"][10] == before["pure_0.3"][10]
    assert before["pure_0.3"][10]["stderr"] > 0
    assert after["pure_0.2"][10]["stderr"] != before["pure_0.2"][10]["stderr"]


def test_a_coupled_cell_without_its_pure_cells_says_so():
    runs = [_pure_run(11, [0.4, 0.3, 0.2, 0.1, 0.0], cell="pure_0.2")]
    pred = predictions(runs, [0.2], [(0.2, 0.3)], resamples=2)
    assert "needs the pure cells" in pred["coupled"]["coupled_0.2_0.3"]["error"]


def test_height_comparison_of_two_experiments():
    from tapcell.pipeline.coupling_report import height_comparison

    def experiment(rho_a):
        cell = {"rho": [rho_a, 0.3, 0.2, 0.05, 0.0], "rho_err": [0.003, 0.004, 0.0, 0.01, 0.0]}
        return {"delta1": 0.2, "delta2": 0.3, "grains": 6000, "windows": {"100": {
            "pure": {"1": cell, "2": cell}, "coupled": {"1": cell, "2": cell}}}}
    lines = height_comparison(experiment(0.45), experiment(0.40), 100, "full")
    # 0.05 / hypot(0.003, 0.003) = 11.8; rho_c has no error: left out, not infinite
    assert "+0.0500 (+11.8)" in lines[4]
    assert lines[-2].endswith("11.8.")
    assert "no window" in height_comparison(experiment(0.4), experiment(0.4), 300, "x")[0]


def test_runs_ending_at_different_taps_are_averaged_per_window():
    # Two realisations to S = 600, one to S = 100 only (a study of several run groups).
    long = [_pure_run(11, [0.5, 0.2, 0.2, 0.1, 0.0]), _pure_run(13, [0.7, 0.1, 0.1, 0.1, 0.0])]
    for run, rho_600 in zip(long, ([0.6, 0.2, 0.1, 0.1, 0.0], [0.8, 0.1, 0.05, 0.05, 0.0])):
        run["stats"] = {100: run["stats"][10], 600: {**run["stats"][10],
                                                          "rho": rho_600}}
    short = _pure_run(17, [0.3, 0.3, 0.2, 0.2, 0.0])
    short["stats"] = {100: short["stats"][10]}
    agg = aggregate(long + [short])["pure_0.3"]
    assert list(agg["windows"]) == [100, 600]
    assert agg["windows"][100]["seeds"] == [11, 13, 17]
    assert agg["windows"][100]["rho"]["mean"][0] == pytest.approx(0.5)
    assert agg["windows"][600]["seeds"] == [11, 13]
    assert agg["windows"][600]["rho"]["mean"][0] == pytest.approx(0.7)
    assert agg["windows"][600]["rho"]["realisations"] == 2
    pred = predictions(long + [short], [0.3], [], resamples=5)
    assert set(pred["pure"]["pure_0.3"]) == {100, 600}
    # The report counts per window the realisations that reached it.
    config = {"grains": 6000, "taps": 600, "window": 10, "windows": [100, 600],
              "seeds": [11, 13, 17]}
    report = report_lines(config, {"pure_0.3": agg}, pred)
    rows = [line for line in report if line.startswith("| pure_0.3 |")]
    assert [row.split(" | ")[1] for row in rows] == ["3", "2"]
    assert rows[0].startswith("| pure_0.3 | 3 | | 0.5000 ± ")


def test_a_bootstrap_fits_each_distinct_mean_once(monkeypatch):
    import tapcell.pipeline.study_predictions as study
    rho = EdwardsEnsemble(0.3).compute(0.2).results.rho[0]
    values = [rho, rho + 0.01, rho, (rho + rho + 0.01) / 2, rho + 0.01, rho]
    exact = [study.fit_or_nan(0.3, v) for v in values]
    calls = []
    real = study.fit_or_nan
    monkeypatch.setattr(study, "fit_or_nan", lambda d, v, **m: calls.append(v) or real(d, v, **m))
    fitted = study.fit_each(0.3, values)
    assert fitted.tolist() == exact and fitted[0] == pytest.approx(0.2, rel=1e-6)
    assert len(calls) == 3
    # out of the model's reach: NaN, as fit_or_nan
    assert math.isnan(study.fit_each(0.3, [0.01])[0])


def test_a_run_folder_that_cannot_be_read_is_a_failed_run(tmp_path):
    """The workflow's record (stats.json): a failed status passes through untouched, an
    ok run whose folder has no table becomes failed with the reason, not a crash."""
    failed = {"status": "failed", "error": "lmp: exit 1", "taps_done": 3}
    assert statistics_record("pure_0.3", "17", failed, tmp_path, [10], 10) == {
        "cell": "pure_0.3", "seed": 17, **failed}
    ok = "".join(["o", "k"])          # as read from a status file: not an interned "ok"
    record = statistics_record("pure_0.3", 17, {"status": ok, "taps_done": 10},
                               tmp_path, [10], 10)
    assert record["status"] == "failed" and "stats" not in record
    assert record["error"].startswith("statistics: ") and "cell.txt" in record["error"]


@pytest.mark.parametrize("change, message", [
    ({"grains": None}, "'grains' is missing"),
    ({"seeds": [997]}, "seeds are primes > 10000"),
    ({"coupled": [[0.2, 0.35]]}, "needs pure cell 0.35"),
    ({"coupled": [[0.2]]}, "coupled cells are [delta1, delta2]"),
    ({"pure": [0.2, 0.9]}, "delta must satisfy"),
    ({"windows": [5]}, "every window end must lie in window..taps"),
    ({"taps": None}, "'taps' is missing"),
])
def test_a_bad_study_config_is_named(change, message):
    config = {"out": "out/x", "grains": 690, "window": 10, "ranks": 1, "pure": [0.2, 0.3],
              "coupled": [[0.2, 0.3]], "taps": 20, "windows": [10, 20], "seeds": [15485863]}
    validate_config(config)
    for key, value in change.items():
        if value is None:
            del config[key]
        else:
            config[key] = value
    with pytest.raises(ValueError, match=re.escape(message)):
        validate_config(config)
    with pytest.raises(ValueError, match="expected a mapping"):
        validate_config(["not", "a", "mapping"])


def test_coupled_predictions_are_made_once_per_distinct_pair_in_any_number_of_processes(
        monkeypatch):
    import tapcell.pipeline.study_predictions as study
    pairs = [(0.15, 0.25), (0.16, 0.25), (0.15, 0.25), (0.16, 0.25 + 1e-15)]
    model = {"couplings": ("independent", "exchange"), "M": 6000, "L": 69, "model": "paper",
             "method": "saddle"}
    calls, real = [], study.joint_at
    monkeypatch.setattr(study, "joint_at",
                        lambda *a, **m: calls.append(a) or real(*a, **m))
    serial = study.predict_each(0.2, 0.3, pairs, **model)
    assert len(calls) == 2 and len(serial) == 4
    monkeypatch.undo()
    parallel = study.predict_each(0.2, 0.3, pairs, jobs=2, **model)
    for one, two in zip(serial, parallel):
        for coupling in model["couplings"]:
            for quantity in study.PREDICTED:
                assert np.array_equal(one[coupling][quantity], two[coupling][quantity])
    assert serial[0] is serial[2] or all(np.array_equal(serial[0][c]["rho"], serial[2][c]["rho"])
                                        for c in model["couplings"])
    exact = real(0.2, 0.16, 0.3, 0.25, **model)
    assert np.array_equal(serial[1]["exchange"]["top"], exact["exchange"]["top"])
    assert serial[1]["exchange"]["top"][0] == pytest.approx(serial[1]["exchange"]["top"][1])


def test_a_failed_fit_predicts_nothing_for_every_coupling():
    import tapcell.pipeline.study_predictions as study
    out = study.joint_at(0.2, float("nan"), 0.3, 0.25, couplings=("independent", "own-x"))
    for c in ("independent", "own-x"):
        assert np.isnan(out[c]["rho"]).all() and np.isnan(out[c]["top"]).all()
        # the shapes of an answer: (half, group) and (half,)
        assert {q: out[c][q].shape for q in out[c]} == {
            "rho": (2, 5), "area": (2, 5), "grains": (2,), "grains_per_half_row": (2,),
            "top": (2,)}


def test_bootstrap_fits_are_made_once_per_distinct_mean_in_any_number_of_processes(
        monkeypatch):
    import tapcell.pipeline.study_predictions as study
    rho = EdwardsEnsemble(0.2).compute(0.15).results.rho[0]
    values = [rho, rho + 0.01, rho, rho + 0.01 + 1e-15, 2.0]     # 2.0: out of reach
    model = {"M": 6000, "L": 69, "model": "paper"}
    calls, real = [], study.fit_or_nan
    monkeypatch.setattr(study, "fit_or_nan", lambda *a, **m: calls.append(a) or real(*a, **m))
    serial = study.fit_each(0.2, values, **model)
    assert len(calls) == 3 and serial.shape == (5,)
    monkeypatch.undo()
    parallel = study.fit_each(0.2, values, jobs=2, **model)
    assert np.array_equal(serial, parallel, equal_nan=True)
    assert serial[0] == serial[2] and serial[1] == serial[3] and np.isnan(serial[4])
    assert abs(serial[0] - 0.15) < 0.005 and serial[1] == real(0.2, rho + 0.01, **model)


def test_the_smallest_config_values_are_accepted():
    validate_config({"out": "out/x", "grains": 1, "window": 1, "ranks": 1, "pure": [0.3],
                     "taps": 1, "windows": [1], "seeds": [10007], "bootstrap": 1,
                     "runtime_minutes": 1})


@pytest.mark.parametrize("change, message", [
    # values that would reach the dem rule's shell line
    ({"grains": "276; id > FILE; exit 1 #"}, "grains must be a whole number >= 1"),
    ({"ranks": "1 && touch x"}, "ranks must be a whole number >= 1"),
    ({"mpi": "mpirun; touch x"}, "mpi must be one word"),
    ({"out": "out/a b"}, "out must be one word"),
    ({"out": "out/$(touch x)"}, "out must be one word"),
    ({"deck": {"energy": "3; touch x"}}, "deck: deck variable 'energy' must be one word"),
    ({"deck": {"energy; touch x": 3}}, "is not an identifier"),
    ({"deck": {"out": "elsewhere"}}, "'out' is set by the study itself"),
    ({"deck": {"friction": float("nan")}}, "'friction' must be finite"),
    ({"seeds": ["15485863; touch x"]}, "seeds are primes > 10000"),
    ({"seeds": [15485865]}, "seeds are primes > 10000"),          # not a prime
    ({"seeds": [15485863, 15485863]}, "a seed is given twice"),
    ({"taps": 2.5}, "taps must be a whole number >= 1"),
    ({"grains": True}, "grains must be a whole number >= 1"),
    ({"pure": ["0.2; touch x"]}, "pure must be a number"),
    ({"model": "other"}, "model must be one of paper, text"),
    ({"bootsrap": 10}, "unknown key 'bootsrap'"),
    ({"carry": "runs/x"}, "'carry' (the folder the runs are packed into) and 'carry_every'"),
    ({"carry_every": 10}, "'carry' (the folder the runs are packed into) and 'carry_every'"),
    ({"carry": "runs/x y", "carry_every": 10}, "carry must be one word"),
    ({"carry": "runs/x", "carry_every": 0}, "carry_every must be a whole number >= 1"),
    ({"bootstrap": 0}, "bootstrap must be a whole number >= 1"),
    ({"runtime_minutes": 0}, "runtime_minutes must be a whole number >= 1"),
    ({"window": 0}, "window must be a whole number >= 1"),
    ({"seeds": [15838]}, "seeds are primes > 10000"),              # 2 x 7919
    ({"pure": 0.3}, "pure must be a list"),
    ({"groups": [{"taps": 20, "windows": [20], "seeds": [15485863], "zeta": 1, "beta": 2}]},
     "config: group 1: unknown key 'beta'"),
    ({"seeds": [100140049]}, "seeds are primes > 10000"),        # 10007 squared
    ({"coupled": [[0.2, 0.3, 0.3]]}, "coupled cells are [delta1, delta2]"),
    ({"zeta": 1, "bootsrap": 10}, "unknown key 'bootsrap'"),      # the first, sorted
    ({"windows": [10, 30]}, "every window end must lie in window..taps"),
    ({"windows": []}, "every window end must lie in window..taps"),
    # in a study of run groups, the group is named by its place, from 1
    ({"groups": [{"taps": 20, "windows": [20], "seeds": [15485863]}, "group"]},
     "config: group 2: expected a mapping"),
    ({"groups": [{"taps": 20, "windows": [20], "seeds": [15485863]},
                 {"taps": 20, "windows": [20]}]}, "config: group 2: 'seeds' is missing"),
    ({"groups": [{"taps": 20, "windows": [20], "seeds": [15485863]},
                 {"taps": 20, "windows": [30], "seeds": [15485863]}]},
     "config: group 2: every window end must lie in window..taps"),
])
def test_every_config_value_is_checked_before_any_job(change, message):
    config = {"out": "out/x", "grains": 690, "window": 10, "ranks": 1, "pure": [0.2, 0.3],
              "coupled": [[0.2, 0.3]], "taps": 20, "windows": [10, 20], "seeds": [15485863],
              "deck": {"energy": 3}}
    validate_config(config)
    with pytest.raises(ValueError, match=re.escape(message)):
        validate_config({**config, **change})


def test_where_a_study_stands(tmp_path):
    from tapcell.pipeline.study import study_progress
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1,
              "pure": [0.2, 0.3], "taps": 10, "windows": [10],
              "seeds": [15485863, 32452843]}
    header = "tap step time jammed steps height top ke_trans ke_rot wall"

    def table(cell, seed, walls):
        folder = tmp_path / "runs" / cell / f"seed{seed}"
        folder.mkdir(parents=True)
        rows = [header, "0 0 0 1 10 70 71 0 0 5"]
        rows += [f"{t} {100 * t} 0 1 10 70 71 0 0 {w}" for t, w in enumerate(walls, 1)]
        (folder / "taps.txt").write_text("\n".join(rows) + "\n")
        return folder
    table("pure_0.2", 15485863, [100, 2, 4])              # the last 10 taps: 2 and 4 and 100
    table("pure_0.2", 32452843, [6] * 10)                 # done
    damaged = table("pure_0.3", 15485863, [3, 3])
    (damaged / "taps.txt").write_text((damaged / "taps.txt").read_text() + "3 300 0\n")
    p = study_progress(tmp_path, config, cores=2)         # pure_0.3 seed 32452843 not begun
    by = {(r["cell"], r["seed"]): r for r in p["runs"]}
    going = by["pure_0.2", 15485863]
    assert going["done"] == 3 and going["seconds_per_tap"] == pytest.approx(106 / 3)
    assert going["seconds_left"] == pytest.approx(7 * 106 / 3)
    assert by["pure_0.2", 32452843]["seconds_left"] == 0
    # not begun: the median cost of its kind's runs that have one
    assert by["pure_0.3", 32452843]["seconds_left"] == pytest.approx(
        10 * np.median([106 / 3, 6.0]))
    assert by["pure_0.3", 15485863]["problem"] and p["damaged"] == ["pure_0.3/seed15485863"]
    assert p["core_seconds_left"] == pytest.approx(7 * 106 / 3 + 10 * np.median([106 / 3, 6.0]))
    # one run per core: the longest run (247 s) outlasts half of all (227 s)
    assert p["hours_left"] == pytest.approx(max(p["core_seconds_left"] / 2, 7 * 106 / 3) / 3600)
    assert p["taps_done"] == 13 and p["taps_target"] == 40


def test_stop_leaves_a_process_on_another_host_to_the_scheduler(tmp_path):
    """A lock held by a process of another host (a cluster's node) is named, never
    signalled: a pid there is not a pid here."""
    from tapcell.files import DEM_LOCK, hold_lock, holder_process, process_name
    from tapcell.pipeline.study import stop_study, study_processes
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1,
              "pure": [0.3], "taps": 4, "windows": [4], "seeds": [15485863]}
    run = tmp_path / "runs" / "pure_0.3" / "seed15485863"
    run.mkdir(parents=True)
    lock = hold_lock(run / DEM_LOCK, f"tapcell dem, pid {os.getpid()} on elsewhere-node")
    try:
        assert study_processes(tmp_path, config) == [
            (str(run), f"tapcell dem, pid {os.getpid()} on elsewhere-node")]
        said = []
        result = stop_study(tmp_path, config, wait=0, echo=said.append)
        assert result["signalled"] == [] and said == []
        assert result["elsewhere"] == [f"{run}: tapcell dem, pid {os.getpid()} on elsewhere-node"]
        assert result["still_running"] == []
    finally:
        lock.close()
    assert holder_process(process_name("snakemake"))[0] == os.getpid()
    assert holder_process("tapcell dem, pid 12") is None


def test_the_json_files_give_the_windows_back_as_ints():
    """A window S is an int inside the package and text only in the JSON files: each
    reader gives back what was written."""
    import json
    from tapcell.pipeline.study import read_aggregate, read_predictions, read_record
    runs = [_pure_run(s, [0.5, 0.2, 0.2, 0.1, 0.0]) for s in (11, 13)]
    for run in runs:
        run["stats"] = {100: run["stats"][10], 600: run["stats"][10]}
    for run in runs:                     # (NaN areas: compared as their JSON text)
        back = read_record(json.dumps(run))
        assert list(back["stats"]) == [100, 600] and json.dumps(back) == json.dumps(run)
    agg = aggregate(runs)
    back = read_aggregate(json.dumps(agg))
    assert list(back["pure_0.3"]["windows"]) == [100, 600]
    assert json.dumps(back) == json.dumps(agg)
    pred = predictions(runs, [0.3], [(0.3, 0.35)], resamples=2)
    back = read_predictions(json.dumps(pred))
    assert list(back["pure"]["pure_0.3"]) == [100, 600]
    assert json.dumps(back) == json.dumps(pred)
    assert "error" in back["coupled"]["coupled_0.3_0.35"]   # an error entry stays as it is
    assert json.loads(json.dumps(agg))["pure_0.3"]["windows"].keys() == {"100", "600"}


def test_a_runs_stages_end_at_each_window_before_its_last_tap_and_at_it():
    from tapcell.pipeline.study import stage_ends
    assert stage_ends(600, [100, 300, 600, 900]) == [100, 300, 600]
    assert stage_ends("250", ["100", "300"]) == [100, 250]
    assert stage_ends(100, [100]) == [100]


@pytest.fixture(scope="module")
def pure_and_coupled_study():
    """Two realisations each of pure_0.2, pure_0.3 and coupled_0.2_0.3 at S = 100 and
    200 (the pure cells' areas differ between the windows, their X between the seeds),
    aggregated and predicted with 20 bootstrap resamples (once: the tests only read it)."""
    rho = {(d, seed): EdwardsEnsemble(d).compute(X * (1.0 if seed == 11 else 1.2)).rho.tolist()
           for d, X in ((0.2, 0.15), (0.3, 0.25)) for seed in (11, 13)}
    runs = []
    for seed in (11, 13):
        for d in (0.2, 0.3):
            run = _pure_run(seed, rho[d, seed], cell=f"pure_{d:g}")
            run["stats"] = {100: run["stats"][10],
                            200: {**run["stats"][10], "area": [0.9 + 0.01 * d] * 5}}
            runs.append(run)
        halves = {k: {"rho": rho[d, seed], "area": [0.8 + 0.01 * int(k)] * 5}
                  for k, d in (("1", 0.2), ("2", 0.3))}
        runs.append({"cell": "coupled_0.2_0.3", "seed": seed, "status": "ok",
                     "stats": {S: {"height": 70.0, "halves": halves} for S in (100, 200)}})
    return aggregate(runs), predictions(runs, [0.2, 0.3], [(0.2, 0.3)], resamples=20,
                                        couplings=["independent"])


def test_the_report_has_a_row_per_half_of_a_coupled_cell_and_its_predictions(
        pure_and_coupled_study):
    agg, pred = pure_and_coupled_study
    config = {"grains": 6000, "taps": 200, "window": 100, "windows": [100, 200],
              "seeds": [11, 13]}
    report = report_lines(config, agg, pred)
    halves = [line for line in report if line.startswith("| coupled_0.2_0.3 |")]
    assert [row.split(" | ")[1:3] for row in halves] == [["2", "1"], ["2", "2"]] * 2
    predicted = [line for line in report if line.startswith("  - independent, half ")]
    assert [line.split(":")[0] for line in predicted] == [
        "  - independent, half 1", "  - independent, half 2"] * 2
    assert all(line.count("±") == 5 for line in predicted)       # with bootstrap errors
    assert "## Taps 1..100" in report and "## Taps 101..200" in report
    assert "No run failed." in report and "## Failed runs" not in report
    assert "energy 3 m g d_p" in report[2] and "(50 resamples)" in report[2]
    header = report.index("## Taps 1..100") + 2
    assert report[header].count("|") == report[header + 1].count("|") == 10
    assert sum(line.startswith(("- pure_0.2: X = ", "- pure_0.3: X = ")) for line in report) == 4
    # predictions without bootstrap errors: five values, none with an error
    bare = copy.deepcopy(pred)
    for w in bare["coupled"]["coupled_0.2_0.3"].values():
        w["couplings"]["independent"]["stderr"] = None
    predicted = [line for line in report_lines(config, agg, bare)
                 if line.startswith("  - independent, half ")]
    assert all(len(line.split(": ")[1].split(" | ")) == 5 and "±" not in line
               for line in predicted)


def test_the_report_names_failed_runs_with_their_log_and_a_coupled_cell_it_cannot_predict(
        pure_and_coupled_study):
    runs = [_pure_run(11, [0.4, 0.3, 0.2, 0.1, 0.0]),
            {"cell": "pure_0.3", "seed": 13, "status": "failed", "error": "code 1",
             "log": "x/screen.txt", "log_tail": ["ERROR: boom"]}]
    agg, pred = aggregate(runs), predictions(runs, [0.3], [(0.2, 0.3), (0.3, 0.35)],
                                             resamples=2)
    _, pred_c = pure_and_coupled_study
    # a cell that cannot be predicted, then one with predictions (at S = 100)
    pred["coupled"] = {"coupled_0.3_0.35": pred["coupled"]["coupled_0.3_0.35"],
                       "coupled_0.2_0.3": pred_c["coupled"]["coupled_0.2_0.3"]}
    config = {"grains": 6000, "taps": 100, "window": 10, "windows": [100], "seeds": [11, 13]}
    report = report_lines(config, agg, pred)
    assert "## Failed runs" in report and "ERROR: boom" in report
    assert "- pure_0.3, seed 13: code 1 (log: x/screen.txt)" in report
    assert "- coupled_0.2_0.3: needs the pure cells 0.2 and 0.3" not in report
    assert "- coupled_0.3_0.35: needs the pure cells 0.3 and 0.35" in report
    assert any(line.startswith("- coupled_0.2_0.3: mean X = ") for line in report)


def test_the_study_plot_has_a_panel_per_cell_and_half_at_the_last_window(
        pure_and_coupled_study, monkeypatch):
    import tapcell.pipeline.study_report as study
    from tapcell.pipeline.study import plot_study
    agg, pred = pure_and_coupled_study
    saved = []
    monkeypatch.setattr(study, "save_figure", lambda fig, path: saved.append(fig))
    plot_study("study.png", {"windows": [100, 150, 200]}, agg, pred)
    (fig,) = saved
    assert [ax.get_title() for ax in fig.axes] == [
        "pure_0.2", "pure_0.3", "coupled_0.2_0.3, half 1", "coupled_0.2_0.3, half 2"]
    assert len({round(ax.get_position().y0, 6) for ax in fig.axes}) == 1     # one row
    # the DEM points are the last window's (S = 200): its areas, not S = 100's
    for ax, area in zip(fig.axes, (0.902, 0.903, 0.81, 0.82)):
        np.testing.assert_allclose(np.asarray(ax.lines[0].get_xdata(), float), [area] * 5)
    labels = [[t.get_text() for t in ax.get_legend().get_texts()] for ax in fig.axes]
    assert labels == [["DEM"], ["DEM"], ["DEM", "independent"], ["DEM", "independent"]]
    assert [ax.containers[1].has_yerr for ax in fig.axes[2:]] == [True, True]
    # a coupled cell without predictions: its halves have the DEM points alone
    plot_study("study.png", {"windows": [200]}, agg,
               {**pred, "coupled": {"coupled_0.2_0.3": {"error": "needs the pure cells"}}})
    labels = [[t.get_text() for t in ax.get_legend().get_texts()] for ax in saved[1].axes]
    assert labels == [["DEM"]] * 4
    # a cell that did not reach the last window, before the others, has no panel
    early = {"pure_0.1": {"seeds": [11], "failed": [],
                          "windows": {100: agg["pure_0.2"]["windows"][100]}}}
    plot_study("study.png", {"windows": [200]}, {**early, **agg}, pred)
    assert len(saved[2].axes) == 4


def test_stop_gives_snakemake_time_to_pass_the_signal_before_the_runs(tmp_path, monkeypatch):
    import socket
    import subprocess
    import sys
    import time
    from tapcell.files import DEM_LOCK, hold_lock
    from tapcell.pipeline.study import STUDY_LOCK, stop_study
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1,
              "pure": [0.3], "taps": 4, "windows": [4], "seeds": [15485863]}
    run = tmp_path / "runs" / "pure_0.3" / "seed15485863"
    run.mkdir(parents=True)
    # stand-ins for the workflow's snakemake and a run's tapcell dem, named in the locks
    snakemake, dem = (subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
                      for _ in range(2))
    host = socket.gethostname()
    locks = [hold_lock(tmp_path / STUDY_LOCK, f"snakemake, pid {snakemake.pid} on {host}"),
             hold_lock(run / DEM_LOCK, f"tapcell dem, pid {dem.pid} on {host}")]
    happened = []
    monkeypatch.setattr(time, "sleep", lambda s: happened.append(f"sleep {s}"))
    try:
        result = stop_study(tmp_path, config, wait=0,
                            echo=lambda m: happened.append(m.split(",")[0]))
    finally:
        for lock in locks:
            lock.close()
        monkeypatch.undo()
        for process in (snakemake, dem):
            process.kill()
            process.wait()
    assert happened == ["SIGTERM to snakemake", "sleep 2.0", "SIGTERM to tapcell dem"]
    # wait 0: both locks were still held here when it returned
    assert [entry.split(": ")[1].split(",")[0] for entry in result["still_running"]] == [
        "snakemake", "tapcell dem"]


def test_a_stop_with_nothing_running_returns_at_once(tmp_path, monkeypatch):
    import time
    from tapcell.pipeline.study import stop_study
    config, _ = _study_with_a_run_lock(tmp_path)
    slept = []
    monkeypatch.setattr(time, "sleep", slept.append)
    result = stop_study(tmp_path, config, wait=2.0, echo=lambda m: None)
    assert slept == [] and result == {"signalled": [], "elsewhere": [], "still_running": []}


def test_a_study_not_begun_has_no_cost_to_tell():
    from tapcell.pipeline.study import study_progress
    config = {"out": "nowhere", "grains": 276, "window": 2, "ranks": 1, "pure": [0.2, 0.3],
              "taps": 10, "windows": [10], "seeds": [15485863, 32452843]}
    p = study_progress(Path("nowhere"), config)
    assert p["runs_without_cost"] == 4 and p["taps_done"] == 0
    assert p["core_seconds_left"] == 0 and p["hours_left"] == 0


def test_the_coupled_predictions_are_each_halfs_own(pure_and_coupled_study):
    from tapcell.pipeline.study import joint_at
    _, pred = pure_and_coupled_study
    for S in (100, 200):
        X1, X2 = (pred["pure"][f"pure_{d}"][S]["X"] for d in ("0.2", "0.3"))
        expected = joint_at(0.2, X1, 0.3, X2, ["independent"])["independent"]
        predicted = pred["coupled"]["coupled_0.2_0.3"][S]["couplings"]["independent"]
        for k, half in (("1", 0), ("2", 1)):
            np.testing.assert_allclose(predicted["rho"][k], expected["rho"][half], rtol=1e-12)
            assert predicted["top"][k] == pytest.approx(expected["top"][half], rel=1e-12)
        assert abs(predicted["rho"]["1"][0] - predicted["rho"]["2"][0]) > 0.01
        assert predicted["top_difference"] == pytest.approx(
            expected["top"][1] - expected["top"][0], rel=1e-12)
        # bootstrap errors per half, each its own; the spread of a difference or a mean
        # is at most the sum of (half) the spreads (the triangle inequality)
        assert predicted["stderr"]["1"] != predicted["stderr"]["2"]
        assert predicted["grains_stderr"]["1"] != predicted["grains_stderr"]["2"]
        tops = predicted["top_stderr"]
        assert 0 < predicted["top_difference_stderr"] <= tops["1"] + tops["2"] + 1e-12
        w = pred["coupled"]["coupled_0.2_0.3"][S]
        pure_errors = [pred["pure"][f"pure_{d}"][S]["stderr"] for d in ("0.2", "0.3")]
        assert w["X"] == pytest.approx(0.5 * (X1 + X2))
        assert 0 < w["X_spread"]["stderr"] <= 0.5 * sum(pure_errors) + 1e-12
        assert w["X_spread"]["p16"] <= w["X"] <= w["X_spread"]["p84"]


def _study_with_a_run_lock(tmp_path):
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1,
              "pure": [0.3], "taps": 4, "windows": [4], "seeds": [15485863]}
    run = tmp_path / "runs" / "pure_0.3" / "seed15485863"
    run.mkdir(parents=True)
    return config, run


def test_stop_waits_until_the_runs_let_go_of_their_locks(tmp_path):
    import socket
    import subprocess
    import sys
    import threading
    from tapcell.files import DEM_LOCK, hold_lock
    from tapcell.pipeline.study import stop_study
    config, run = _study_with_a_run_lock(tmp_path)
    dem = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    lock = hold_lock(run / DEM_LOCK, f"tapcell dem, pid {dem.pid} on {socket.gethostname()}")
    # the run "ends" 0.3 s after its SIGTERM: its lock is let go then
    threading.Timer(0.3, lock.close).start()
    try:
        result = stop_study(tmp_path, config, wait=0.8, echo=lambda m: None)
    finally:
        lock.close()
        dem.kill()
        dem.wait()
    assert len(result["signalled"]) == 1 and result["still_running"] == []


def test_stop_passes_over_a_holder_that_has_ended(tmp_path):
    import socket
    import subprocess
    import sys
    from tapcell.files import DEM_LOCK, hold_lock
    from tapcell.pipeline.study import stop_study
    config, run = _study_with_a_run_lock(tmp_path)
    config["seeds"] = [15485863, 32452843]
    other = tmp_path / "runs" / "pure_0.3" / "seed32452843"
    other.mkdir(parents=True)
    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()                      # its pid names no process now
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    host = socket.gethostname()
    locks = [hold_lock(run / DEM_LOCK, f"tapcell dem, pid {ended.pid} on {host}"),
             hold_lock(other / DEM_LOCK, f"tapcell dem, pid {live.pid} on {host}")]
    try:
        said = []
        result = stop_study(tmp_path, config, wait=0, echo=said.append)
    finally:
        for lock in locks:
            lock.close()
        live.kill()
        live.wait()
    # the ended one is passed over, the next one still signalled
    assert result["signalled"] == [f"{other}: tapcell dem, pid {live.pid} on {host}"]


@pytest.mark.parametrize("host", ["aa-node", "zz-node"])
def test_a_run_on_another_host_is_not_waited_for(tmp_path, host):
    # another host's name may sort before or after this one's
    from tapcell.files import DEM_LOCK, hold_lock
    from tapcell.pipeline.study import stop_study
    import socket
    import subprocess
    import sys
    config, run = _study_with_a_run_lock(tmp_path)
    config["seeds"] = [15485863, 32452843]
    here = tmp_path / "runs" / "pure_0.3" / "seed32452843"
    here.mkdir(parents=True)
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    locks = [hold_lock(run / DEM_LOCK, f"tapcell dem, pid {os.getpid()} on {host}"),
             hold_lock(here / DEM_LOCK, f"tapcell dem, pid {live.pid} on "
                                        f"{socket.gethostname()}")]
    try:
        result = stop_study(tmp_path, config, wait=0, echo=lambda m: None)
    finally:
        for lock in locks:
            lock.close()
        live.kill()
        live.wait()
    assert len(result["elsewhere"]) == 1 and len(result["signalled"]) == 1   # then this host's
    assert [entry.split(": ")[0] for entry in result["still_running"]] == [str(here)]


def test_a_coupling_without_an_answer_leaves_the_others_theirs(monkeypatch):
    import tapcell.pipeline.study_predictions as study
    real = study.joint_prediction_at

    def failing_exchange(*args, couplings, **kw):
        if couplings == ["exchange"]:
            raise ArithmeticError("no maximum")
        return real(*args, couplings=couplings, **kw)
    monkeypatch.setattr(study, "joint_prediction_at", failing_exchange)
    out = study.joint_at(0.2, 0.15, 0.3, 0.25, ["exchange", "independent"])
    assert list(out) == ["exchange", "independent"]
    assert np.isnan(out["exchange"]["rho"]).all()
    assert np.isfinite(out["independent"]["rho"]).all()


def test_a_coupled_cell_is_predicted_at_the_windows_both_its_pure_cells_reached():
    # pure_0.3 reached S = 200 only: the coupled cell is predicted there, not at 100
    runs = [_pure_run(s, [0.5, 0.2, 0.2, 0.1, 0.0], cell="pure_0.2") for s in (11, 13)]
    for run in runs:
        run["stats"] = {100: run["stats"][10], 200: run["stats"][10]}
    late = [_pure_run(s, [0.45, 0.2, 0.2, 0.15, 0.0], cell="pure_0.3") for s in (11, 13)]
    for run in late:
        run["stats"] = {200: run["stats"][10]}
    pred = predictions(runs + late, [0.2, 0.3], [(0.2, 0.3)], resamples=2,
                       couplings=["independent"])
    assert list(pred["coupled"]["coupled_0.2_0.3"]) == [200]


def test_the_cost_of_a_tap_is_the_mean_of_the_last_taps_and_an_empty_table_has_none(tmp_path):
    from tapcell.pipeline.study import study_progress
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1, "pure": [0.2, 0.3],
              "taps": 20, "windows": [20], "seeds": [15485863]}
    header = "tap step time jammed steps height top ke_trans ke_rot wall"
    walls = [100, 100, 5] + [6] * 9                     # the last ten: 5 s, then 6 s
    long_run = tmp_path / "runs" / "pure_0.2" / "seed15485863"
    long_run.mkdir(parents=True)
    (long_run / "taps.txt").write_text("\n".join(
        [header, "0 0 0 1 10 70 71 0 0 5"]
        + [f"{t} {100 * t} 0 1 10 70 71 0 0 {w}" for t, w in enumerate(walls, 1)]) + "\n")
    empty = tmp_path / "runs" / "pure_0.3" / "seed15485863"
    empty.mkdir(parents=True)
    (empty / "taps.txt").write_text(header + "\n")
    by = {r["cell"]: r for r in study_progress(tmp_path, config)["runs"]}
    assert by["pure_0.2"]["done"] == 12
    assert by["pure_0.2"]["seconds_per_tap"] == pytest.approx(5.9)
    assert by["pure_0.3"]["done"] == 0 and by["pure_0.3"]["left"] == 20


def test_a_coupled_cell_of_one_realisation_is_aggregated():
    halves = {k: {"rho": [0.5, 0.2, 0.2, 0.1, 0.0], "area": [0.8] * 5} for k in ("1", "2")}
    run = {"cell": "coupled_0.2_0.3", "seed": 11, "status": "ok",
           "stats": {100: {"height": 70.0, "halves": halves}}}
    w = aggregate([run])["coupled_0.2_0.3"]["windows"][100]
    assert list(w["halves"]) == ["1", "2"] and w["halves"]["2"]["rho"]["mean"][0] == 0.5


def test_predictions_take_a_status_read_at_run_time():
    ok = "".join(["o", "k"])          # as read from stats.json: not an interned "ok"
    runs = [_pure_run(s, [0.5, 0.2, 0.2, 0.1, 0.0], status=ok) for s in (11, 13)]
    pred = predictions(runs, [0.3], [], resamples=2)
    assert list(pred["pure"]["pure_0.3"]) == [10]


def test_a_runs_statistics_are_per_half_for_a_coupled_cell_and_whole_for_a_pure_one(tmp_path):
    from test_run_types import _table
    from tapcell.pipeline.study import run_statistics
    whole = [[0.5, 0.2, 0.2, 0.1, 0.0]] * 4
    whole_area = [[1.0, 2.0, 3.0, 4.0, 0.0]] * 4
    narrow = [([0.6, 0.2, 0.1, 0.1, 0.0], [1.1, 2.1, 3.1, 4.1, 0.0]),
              ([0.8, 0.1, 0.1, 0.0, 0.0], [1.3, 2.3, 3.3, 0.0, 0.0]),
              ([0.7, 0.2, 0.1, 0.0, 0.0], [1.2, 2.2, 3.2, 0.0, 0.0]),
              ([0.9, 0.1, 0.0, 0.0, 0.0], [1.4, 2.4, 0.0, 0.0, 0.0])]
    wide = [([0.4, 0.3, 0.2, 0.1, 0.0], [0.9, 1.9, 2.9, 3.9, 0.0])] * 4
    coupled = _table(tmp_path / "coupled", "coupled", whole, whole_area, ranges=(narrow, wide),
                     heights=[9.0, 9.5, 10.0, 11.0])
    stats = run_statistics(coupled, [2, 3], 2)         # taps 1..2 and 2..3
    assert list(stats) == [2, 3]
    for S, (first, second) in ((2, (1, 2)), (3, (2, 3))):
        entry = stats[S]
        assert set(entry) == {"height", "halves"} and list(entry["halves"]) == ["1", "2"]
        np.testing.assert_allclose(entry["halves"]["1"]["rho"],
                                   0.5 * (np.add(narrow[first][0], narrow[second][0])))
        np.testing.assert_allclose(entry["halves"]["2"]["rho"], wide[0][0])
        np.testing.assert_allclose(entry["halves"]["2"]["area"][:4], wide[0][1][:4])
    assert stats[3]["height"] == pytest.approx(10.5)
    # a pure cell: the whole cell's rho and <A>, no halves
    pure_rho = [rho for rho, _ in narrow]
    pure = run_statistics(_table(tmp_path / "pure", "pure", pure_rho,
                                 [area for _, area in narrow]), [3], 2)
    assert set(pure[3]) == {"height", "rho", "area"}
    np.testing.assert_allclose(pure[3]["rho"], 0.5 * np.add(pure_rho[2], pure_rho[3]))
    np.testing.assert_allclose(pure[3]["area"][:2], [1.3, 2.3])


def test_the_top_difference_error_is_the_spread_of_the_resampled_differences(monkeypatch):
    """Resampled tops built so that the difference and the ratio of the two halves'
    tops spread differently: the wide top is 3 times the narrow one (a constant ratio),
    their difference 2 (1 + k) for resample k."""
    import tapcell.pipeline.study_predictions as study
    resamples = 6
    difference = 2.0 * (1.0 + np.arange(resamples))

    def prediction(top):
        return {"independent": {"rho": np.full((2, 5), 0.2), "area": np.full((2, 5), 0.85),
                                "grains": np.full(2, 100.0),
                                "grains_per_half_row": np.full(2, 10.0),
                                "top": np.asarray(top, dtype=float)}}

    def resampled(d1, d2, pairs, jobs=1, **model):
        return [prediction([1.0 + k, 3.0 * (1.0 + k)]) for k in range(len(pairs))]
    monkeypatch.setattr(study, "joint_at", lambda *a, **kw: prediction([40.0, 42.5]))
    monkeypatch.setattr(study, "predict_each", resampled)
    runs = [_pure_run(s, [0.5 + 0.01 * k, 0.2, 0.2, 0.1 - 0.01 * k, 0.0], cell=cell)
            for k, s in enumerate((11, 13, 17)) for cell in ("pure_0.2", "pure_0.3")]
    pred = predictions(runs, [0.2, 0.3], [(0.2, 0.3)], resamples=resamples,
                       couplings=["independent"])
    c = pred["coupled"]["coupled_0.2_0.3"][10]["couplings"]["independent"]
    assert c["top_difference"] == pytest.approx(2.5)
    # np.std(2 (1 + k), ddof=1) = 2 sqrt(3.5) for k = 0..5: worked out, not read back
    assert np.std(difference, ddof=1) == pytest.approx(2.0 * math.sqrt(3.5))
    assert c["top_difference_stderr"] == pytest.approx(2.0 * math.sqrt(3.5), rel=1e-12)


def test_a_record_without_a_status_is_a_failed_run_not_an_error(tmp_path):
    """tapcell dem writes "ok" or "failed"; a status file without either (written by
    hand or by something else) is not taken for a finished run."""
    record = statistics_record("pure_0.3", 17, {"taps_done": 10}, tmp_path, [10], 10)
    assert "stats" not in record and record.get("status") is None
    runs = [_pure_run(11, [0.5, 0.2, 0.2, 0.1, 0.0]), _pure_run(13, [0.4, 0.3, 0.2, 0.1, 0.0])]
    del runs[1]["status"]
    cell = aggregate(runs)["pure_0.3"]
    assert cell["seeds"] == [11] and [f["seed"] for f in cell["failed"]] == [13]


def test_predictions_leave_out_a_run_without_a_status_and_a_width_without_runs():
    runs = [_pure_run(s, [0.5, 0.2, 0.2, 0.1, 0.0]) for s in (11, 13)]
    runs.append({k: v for k, v in _pure_run(17, [0.9, 0.1, 0, 0, 0]).items() if k != "status"})
    # pure_0.2 has no runs and comes first: pure_0.3 is still fitted
    pred = predictions(runs, [0.2, 0.3], [], resamples=2)
    assert list(pred["pure"]) == ["pure_0.3"]
    alone = predictions(runs[:2], [0.3], [], resamples=2)
    assert pred["pure"]["pure_0.3"][10]["X"] == alone["pure"]["pure_0.3"][10]["X"]


@pytest.mark.parametrize("key, value", [("out", 5), ("out", ""), ("study", ["x"])])
def test_a_word_of_the_config_that_is_no_text_is_named(key, value):
    config = {"out": "out/x", "grains": 690, "window": 10, "ranks": 1, "pure": [0.3],
              "taps": 20, "windows": [20], "seeds": [15485863]}
    with pytest.raises(ValueError, match=re.escape(
            f"config: {key} must be a non-empty text, got {value!r}")):
        validate_config({**config, key: value})


def test_widths_given_as_text_are_numbers():
    # snakemake's --config gives pure=[0.3] as ['0.3']
    validate_config({"out": "out/x", "grains": 690, "window": 10, "ranks": 1,
                     "pure": ["0.2", "0.3"], "coupled": [["0.2", "0.3"]], "taps": 20,
                     "windows": [20], "seeds": [15485863]})


def test_the_report_goes_on_past_a_cell_that_did_not_reach_a_window(pure_and_coupled_study):
    agg, pred = pure_and_coupled_study
    config = {"grains": 6000, "taps": 200, "window": 100, "windows": [100, 200],
              "seeds": [11, 13]}
    short = copy.deepcopy(agg["pure_0.2"])
    del short["windows"][200]
    report = report_lines(config, {"pure_short": short, **agg}, pred)
    last = report[report.index("## Taps 101..200"):]
    assert not any(line.startswith("| pure_short |") for line in last)
    assert any(line.startswith("| pure_0.3 |") for line in last)
    assert any(line.startswith("| coupled_0.2_0.3 |") for line in last)


def test_a_run_beyond_its_target_has_no_taps_left(tmp_path):
    from tapcell.pipeline.study import study_progress
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1, "pure": [0.3],
              "taps": 5, "windows": [5], "seeds": [15485863]}
    run = tmp_path / "runs" / "pure_0.3" / "seed15485863"
    run.mkdir(parents=True)
    (run / "taps.txt").write_text("tap step time jammed steps height top ke_trans ke_rot wall\n"
                                  + "".join(f"{t} {100 * t} 0 1 10 70 71 0 0 5\n"
                                            for t in range(9)))     # 8 taps of a longer study
    row = study_progress(tmp_path, config)["runs"][0]
    assert row["done"] == 8 and row["left"] == 0 and row["seconds_left"] == 0


def test_windows_may_end_before_the_last_tap():
    # a run tapped to 300 and analysed at 100 and 200 (its last tap is no window end)
    validate_config({"out": "out/x", "grains": 690, "window": 10, "ranks": 1, "pure": [0.3],
                     "taps": 300, "windows": [100, 200], "seeds": [15485863]})


def test_a_damaged_or_finished_run_is_no_run_without_a_cost(tmp_path):
    from tapcell.pipeline.study import study_progress
    config = {"out": str(tmp_path), "grains": 276, "window": 2, "ranks": 1, "pure": [0.3],
              "taps": 3, "windows": [3], "seeds": [15485863, 32452843]}
    damaged, finished = (tmp_path / "runs" / "pure_0.3" / f"seed{s}" for s in config["seeds"])
    damaged.mkdir(parents=True)
    (damaged / "taps.txt").write_text("tap step time\n0 0 zero\n")
    finished.mkdir(parents=True)
    (finished / "taps.txt").write_text("tap step height\n" + "".join(
        f"{t} {100 * t} 70\n" for t in range(4)))                   # no wall column
    p = study_progress(tmp_path, config)
    assert p["damaged"] == ["pure_0.3/seed15485863"]
    assert [r["left"] for r in p["runs"]] == [None, 0]
    assert p["runs_without_cost"] == 0


def test_a_window_end_of_zero_is_named_as_no_whole_number_of_taps():
    config = {"out": "out/x", "grains": 690, "window": 10, "ranks": 1, "pure": [0.3],
              "taps": 20, "windows": [0, 20], "seeds": [15485863]}
    with pytest.raises(ValueError, match=re.escape("config: windows must be a whole number "
                                                   ">= 1, got 0")):
        validate_config(config)


def test_a_couplings_areas_are_each_halfs_mean_areas_at_its_rho():
    """Fig. 6 draws rho_i against <A_i>: the predicted <A_i> of each half is the
    model's mean area at the half's own rho and width, so a wider half has larger areas."""
    import tapcell.pipeline.study_predictions as study
    from tapcell.theory.model import mean_areas
    out = study.joint_at(0.2, 0.1, 0.3, 0.25, couplings=("independent",))["independent"]
    for k, delta in enumerate((0.2, 0.3)):
        np.testing.assert_allclose(out["area"][k], mean_areas(out["rho"][k], delta), rtol=1e-12)
    assert (out["area"][1] != out["area"][0]).all()


def test_one_realisations_nan_goes_through_strict_json_and_back():
    """One realisation per cell: its standard errors are NaN, written as null
    (files.strict_json) and read back as NaN, so the report formats them as before;
    a prediction without errors keeps its null "stderr"."""
    import json
    from tapcell.files import strict_json
    from tapcell.pipeline.study import (aggregate, nan_for_null, read_aggregate,
                                        read_predictions, report_lines)
    from tapcell.stats import spread
    runs = [_pure_run(11, [0.5, 0.2, 0.2, 0.1, 0.0], cell="pure_0.2")]
    agg = aggregate(runs)
    text = strict_json(agg)
    assert "NaN" not in text and "null" in text
    back = read_aggregate(text)
    w = back["pure_0.2"]["windows"][10]
    assert math.isnan(w["height"]["stderr"]) and math.isnan(w["rho"]["stderr"][0])
    pred = {"pure": {"pure_0.2": {10: {"X": math.nan, "stderr": math.nan, "p16": math.nan,
                                       "p84": math.nan, "resamples": 0}}},
            "coupled": {"coupled_0.2_0.3": {10: {"X": 0.2, "X_spread": spread([0.2]),
                                                 "couplings": {"equal-c": {
                                                     "rho": {"1": [0.5] * 5, "2": [0.5] * 5},
                                                     "stderr": None}}}}}}
    pred_back = read_predictions(strict_json(pred))
    fit = pred_back["pure"]["pure_0.2"][10]
    assert all(math.isnan(fit[k]) for k in ("X", "stderr", "p16", "p84"))
    coupled = pred_back["coupled"]["coupled_0.2_0.3"][10]
    assert coupled["couplings"]["equal-c"]["stderr"] is None
    assert math.isnan(coupled["X_spread"]["stderr"])
    config = {"grains": 276, "taps": 10, "windows": [10], "window": 2, "seeds": [11]}
    assert report_lines(config, back, pred_back) == report_lines(config, agg, pred)
    assert nan_for_null([None, [None, 1.0]])[1][1] == 1.0
