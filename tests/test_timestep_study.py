"""runs/timestep/timestep_study.py's bookkeeping: the largest overlaps survive a resumed run
(whose overlap.txt starts again), and differences are measured in seed spreads."""

import importlib.util

import numpy as np

from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("timestep_study",
                                              REPO / "runs" / "timestep" / "timestep_study.py")
study = importlib.util.module_from_spec(spec)
spec.loader.exec_module(study)


def write_overlaps(folder, rows):
    lines = ["# Time-averaged data for fix overlaps",
             "# TimeStep v_ov_pair v_ov_floor v_ov_front v_ov_rear"]
    lines += [f"{step} {' '.join(map(str, values))}" for step, values in rows]
    (folder / "overlap.txt").write_text("\n".join(lines) + "\n")


def test_the_largest_overlaps_survive_a_resumed_part(tmp_path):
    write_overlaps(tmp_path, [(10, (0.02, 0.01, 0.0, 0.0)), (20, (0.03, 0.005, 0.001, 0.0))])
    study.update_overlap_max(tmp_path)
    # The resumed part writes overlap.txt anew, with smaller overlaps but a larger floor one.
    write_overlaps(tmp_path, [(30, (0.01, 0.02, 0.0, 0.002))])
    largest = study.largest_overlaps(tmp_path)
    assert largest == {"pair": 0.03, "floor": 0.02, "front": 0.001, "rear": 0.002}


def test_no_overlap_sampling_means_no_overlaps(tmp_path):
    assert study.largest_overlaps(tmp_path) is None


def test_differences_in_spreads():
    assert list(study.in_spreads([0.02, -0.01], [0.01, 0.01])) == [2.0, -1.0]
    assert study.in_spreads(0.0, 0.0) == 0.0 and np.isinf(study.in_spreads(0.1, 0.0))
