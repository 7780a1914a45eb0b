"""The data types the pipeline passes: Cell (the one maker and parser of cell names),
Window (the one window rule) and RunFolder (a run read once)."""

import numpy as np
import pytest

from tapcell.dem import runfolder
from tapcell.dem.cell import Cell, coupling_cells
from tapcell.dem.runfolder import RunFolder, RunFolderError, Window
from tapcell.dem.windows import measure, triangle_statistics, window_rows

from test_carry import _carried_coupled_folder, _write_compute_table


@pytest.mark.parametrize("name, kind, deltas, deck, variables", [
    ("pure_0.3", "pure", (0.3,), "tap_pure.in", {"delta": 0.3}),
    ("coupled_0.2_0.3", "coupled", (0.2, 0.3), "tap_coupled.in",
     {"delta1": 0.2, "delta2": 0.3}),
    ("coupled_0.25_0.35", "coupled", (0.25, 0.35), "tap_coupled.in",
     {"delta1": 0.25, "delta2": 0.35})])
def test_a_cell_name_parses_to_its_widths_and_deck_and_back(name, kind, deltas, deck, variables):
    cell = Cell.parse(name)
    assert (cell.kind, cell.deltas, cell.deck, cell.variables) == (kind, deltas, deck, variables)
    assert cell.name == name and Cell(kind, deltas) == cell


def test_cells_made_from_widths_have_the_workflow_names_and_page_labels():
    assert [c.name for c in coupling_cells(0.2, 0.3)] == ["pure_0.2", "pure_0.3",
                                                         "coupled_0.2_0.3"]
    assert [c.label for c in coupling_cells(0.25, 0.35)] == ["0.25", "0.35", "0.25|0.35"]
    assert Cell.parse("pure_0.30").name == "pure_0.3"      # one name per cell


@pytest.mark.parametrize("name", ["pure_0.5", "pure_0", "pure_x", "coupled_0.2",
                                  "pure_0.2_0.3", "stepped_0.2", "pure", ""])
def test_a_name_that_is_no_cell_is_refused_with_the_forms_it_may_take(name):
    with pytest.raises(ValueError, match="pure_DELTA or coupled_DELTA1_DELTA2"):
        Cell.parse(name)


def test_a_window_is_the_last_length_taps_up_to_its_end():
    w = Window(100, 10)
    assert (w.first, w.end, w.key, str(w)) == (91, 100, "100", "taps 91..100")
    taps = np.arange(0, 120)
    assert taps[w.mask(taps)].tolist() == list(range(91, 101))
    assert Window.upto(5).first == 0 and Window.upto(5).length == 6
    with pytest.raises(RunFolderError, match="taps 91..100 are not all in the table"):
        w.mask(np.arange(0, 95))
    assert w.contains(np.arange(0, 95)).sum() == 4      # contains does not ask for all


@pytest.mark.parametrize("end, length", [(10, 0), (3, 5), (10.5, 2), (10, 2.5), (True, 1)])
def test_a_window_that_is_no_run_of_taps_is_refused(end, length):
    with pytest.raises(ValueError, match="window"):
        Window(end, length)


def test_a_run_folder_reads_each_file_once_for_all_its_windows(tmp_path, monkeypatch):
    counts = [[0, 0, 0, 0, 0], [6, 2, 2, 0, 0], [3, 1, 0, 0, 0], [0, 0, 0, 0, 0],
              [1, 1, 1, 1, 0]]
    tops = [[9.0, 9.5], [9.1, 9.4], [9.3, 9.6], [9.2, 9.2], [9.0, 9.9]]
    folder = _carried_coupled_folder(tmp_path / "run", counts, tops)
    _write_compute_table(folder, 4)
    reads = []
    for module in (runfolder,):
        real_table, real_cell, real_rows = (module.read_tap_table, module.read_cell,
                                            module.read_rows)
        monkeypatch.setattr(module, "read_tap_table",
                            lambda p: reads.append("taps") or real_table(p))
        monkeypatch.setattr(module, "read_cell", lambda p: reads.append("cell") or real_cell(p))
        monkeypatch.setattr(module, "read_rows", lambda p: reads.append("rows") or real_rows(p))
    run = RunFolder(folder)
    series = run.series(run.taps_done)
    for w in (Window(2, 2), Window(4, 2), Window(4, 4)):
        measure(run, w)
        triangle_statistics(run, w)
        window_rows(series, w)
    assert sorted(reads) == ["cell", "rows", "taps"]
    assert RunFolder.of(run) is run and RunFolder.of(folder).path == folder


def test_taps_done_of_a_damaged_table_is_an_error_not_zero(tmp_path):
    (tmp_path / "taps.txt").write_text("tap step height\n0 10 1.0\n1 20 1.0\n3 30 1.0\n")
    with pytest.raises(RunFolderError, match="missing after tap 1"):
        RunFolder(tmp_path).taps_done
    assert RunFolder(tmp_path / "none").taps_done == 0
