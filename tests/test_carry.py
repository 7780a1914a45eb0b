"""tapcell.carry without a DEM run: the row-count file and how it fills a series."""

import numpy as np
import pytest

from tapcell.dem.runfolder import RunFolderError, merge_rows, read_rows, write_rows


def test_rows_file_round_trip(tmp_path):
    grains = {"1": np.array([34.5, 34.75, 35.0]), "2": np.array([34.5, 34.25, 35.5])}
    write_rows(tmp_path / "rows.txt", [0, 1, 2], grains)
    taps, back = read_rows(tmp_path / "rows.txt")
    assert list(taps) == [0, 1, 2]
    assert set(back) == {"1", "2"}
    for part in grains:
        np.testing.assert_allclose(back[part], grains[part])


def test_frames_win_over_carried_rows_and_fill_the_rest():
    carried = (np.array([0, 1, 2, 3]), {"cell": np.array([69.0, 69.0, 70.0, 70.0])})
    # taps 3 and 4 ran again after the carry point: their own frames count
    taps, grains = merge_rows([3, 4], {"cell": np.array([71.0, 72.0])}, carried, 4)
    assert list(taps) == [0, 1, 2, 3, 4]
    assert list(grains["cell"]) == [69.0, 69.0, 70.0, 71.0, 72.0]


def test_a_tap_with_neither_frame_nor_row_is_an_error():
    carried = (np.array([0, 1]), {"cell": np.array([69.0, 69.0])})
    with pytest.raises(RunFolderError, match="of 1 taps of 0..3, the first 2"):
        merge_rows([3], {"cell": np.array([69.0])}, carried, 3)
    with pytest.raises(RunFolderError, match="the first 0"):
        merge_rows([1], {"cell": np.array([69.0])}, None, 1)


def test_rows_of_another_cell_kind_are_refused():
    carried = (np.array([0]), {"cell": np.array([69.0])})
    with pytest.raises(RunFolderError, match="parts"):
        merge_rows([1], {"1": np.array([34.5]), "2": np.array([34.5])}, carried, 1)


def test_a_malformed_rows_file_is_named(tmp_path):
    path = tmp_path / "rows.txt"
    path.write_text("tap cell\n0 69.0\n1\n")
    with pytest.raises(RunFolderError, match="rows.txt"):
        read_rows(path)
    path.write_text("0 69.0\n")
    with pytest.raises(RunFolderError, match="header"):
        read_rows(path)


def test_tops_missing_from_an_older_carry_are_nan_and_others_are_refused():
    frame = {"1": np.array([34.9]), "2": np.array([35.4]), "top1": np.array([72.1]),
             "top2": np.array([72.3])}
    older = (np.array([0]), {"1": np.array([34.5]), "2": np.array([34.5])})
    taps, columns = merge_rows([1], frame, older, 1, optional=("top1", "top2"))
    assert list(columns["1"]) == [34.5, 34.9]
    assert np.isnan(columns["top1"][0]) and columns["top2"][1] == 72.3
    with pytest.raises(RunFolderError, match="parts"):         # only the tops may be missing
        merge_rows([1], frame, older, 1, optional=("top1",))
