"""A study's plan (tapcell.pipeline.plan): validate_config gives the StudyPlan of typed
Runs, each with its cell, seed, taps, windows, stages and folder, in one layout."""

from dataclasses import FrozenInstanceError

import pytest

from tapcell.dem.cell import Cell
from tapcell.dem.runfolder import RunFolder, run_path
from tapcell.pipeline.plan import Run, StudyPlan, as_plan, validate_config

BASE = {"out": "out/plan", "grains": 690, "window": 2, "ranks": 1}


def test_a_run_in_two_groups_goes_to_the_larger_S_and_is_analysed_at_every_window():
    plan = validate_config({**BASE, "groups": [
        {"pure": [0.2, 0.3], "taps": 4, "windows": [2, 4], "seeds": [15485863]},
        {"pure": [0.2, 0.3], "coupled": [[0.2, 0.3]], "taps": "6", "windows": ["6"],
         "seeds": [15485863, 32452843]}]})
    assert isinstance(plan, StudyPlan)
    assert [r.name for r in plan.runs] == [
        "coupled_0.2_0.3/seed15485863", "coupled_0.2_0.3/seed32452843",
        "pure_0.2/seed15485863", "pure_0.2/seed32452843", "pure_0.3/seed15485863",
        "pure_0.3/seed32452843"]
    twice = plan.run("pure_0.3", "15485863")          # the wildcards' words
    assert twice == Run(Cell.pure(0.3), 15485863, 6, (2, 4, 6))
    assert twice.stages == (2, 4, 6) and isinstance(twice.taps, int)
    assert plan.run("pure_0.2", 32452843).stages == (6,)
    assert plan.pure == [0.2, 0.3] and plan.coupled == [(0.2, 0.3)]
    assert plan.levels == [2, 4, 6] and plan.window == 2
    with pytest.raises(ValueError, match="the study has no run pure_0.25 seed 15485863"):
        plan.run("pure_0.25", 15485863)


def test_a_runs_folder_and_status_files_are_the_one_layout_of_run_path(tmp_path):
    run = Run(Cell.coupled(0.2, 0.3), 15485863, 100, (100,))
    assert run.path(tmp_path) == tmp_path / "runs" / "coupled_0.2_0.3" / "seed15485863"
    assert run.path(tmp_path) == run_path(tmp_path, run.cell, run.seed)
    assert str(run_path("out", "{cell}", "{seed}")) == "out/runs/{cell}/seed{seed}"
    assert isinstance(run.folder(tmp_path), RunFolder)
    assert run.folder(tmp_path).path == run.path(tmp_path)
    assert run.stage_status(tmp_path, "100") == run.path(tmp_path) / "status_S100.json"
    assert run.key == ("coupled_0.2_0.3", 15485863)
    with pytest.raises(FrozenInstanceError):
        run.taps = 200


def test_as_plan_takes_a_plan_as_it_is_and_validates_a_config():
    config = {**BASE, "pure": [0.3], "taps": 4, "windows": [4], "seeds": [15485863]}
    plan = validate_config(config)
    assert as_plan(plan) is plan
    assert as_plan(config) == plan
    with pytest.raises(ValueError, match="config: 'out' is missing"):
        as_plan({k: v for k, v in config.items() if k != "out"})
