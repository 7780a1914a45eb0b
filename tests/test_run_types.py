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


def test_a_cell_is_a_value_hashable_and_unchangeable():
    import dataclasses
    cells = {Cell.parse("pure_0.3"), Cell.pure(0.3), Cell.coupled(0.2, 0.3)}
    assert len(cells) == 2              # the study keeps its cells in a set
    with pytest.raises(dataclasses.FrozenInstanceError):
        Cell.pure(0.3).kind = "coupled"


@pytest.mark.parametrize("kind, deltas, message", [
    ("pure", (0.2, 0.3), "a pure cell has 1 width(s), got 2"),
    ("coupled", (0.2,), "a coupled cell has 2 width(s), got 1"),
    ("stepped", (0.2,), "cell kind 'stepped' is not pure or coupled")])
def test_a_cell_of_the_wrong_shape_says_what_it_needs(kind, deltas, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Cell(kind, deltas)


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


def _table(folder, kind, rho, area, ranges=(), heights=None):
    """cell.txt and taps.txt with the compute's columns: per tap the whole cell's rho and
    <A> (5 each) and, per x-range, its own (a list of (rho, area) per tap)."""
    from tapcell.dem.runfolder import HEAD, PER_RANGE, PER_STRIPE, STRIPES
    folder.mkdir(parents=True, exist_ok=True)
    cell = ("cell pure delta 0.3" if kind == "pure" else "cell coupled delta1 0.2 delta2 0.3")
    (folder / "cell.txt").write_text(f"{cell} dp 0.002 length 23\n")
    n_values = HEAD + PER_STRIPE * STRIPES + PER_RANGE * len(ranges)
    lines = ["tap step height " + " ".join(f"c_cg[{k}]" for k in range(1, n_values + 1))]
    for t in range(len(rho)):
        values = np.zeros(n_values + 1)               # 1-based as the compute's
        values[2:7], values[7:12] = rho[t], area[t]
        for r, per_tap in enumerate(ranges):
            base = HEAD + PER_STRIPE * STRIPES + PER_RANGE * r
            values[base + 2:base + 7], values[base + 7:base + 12] = per_tap[t]
        height = heights[t] if heights is not None else 10.0
        lines.append(f"{t} {1000 * (t + 1)} {height} " + " ".join(f"{v:.10g}" for v in values[1:]))
    (folder / "taps.txt").write_text("\n".join(lines) + "\n")
    return folder


def test_measure_averages_the_window_and_leaves_absent_groups_out_of_the_areas(tmp_path):
    rho = [[0.4, 0.3, 0.2, 0.1, 0.0], [0.5, 0.3, 0.2, 0.0, 0.0], [0.6, 0.2, 0.1, 0.05, 0.05],
           [0.7, 0.1, 0.1, 0.1, 0.0]]
    area = [[1.0, 2.0, 3.0, 4.0, 0.0], [1.2, 2.2, 3.2, 0.0, 0.0], [1.4, 2.4, 3.4, 4.4, 5.4],
            [1.6, 2.6, 3.6, 4.6, 0.0]]
    folder = _table(tmp_path / "pure", "pure", rho, area, heights=[9.0, 9.5, 10.0, 11.0])
    m = measure(folder, Window(3, 3))                  # taps 1..3
    np.testing.assert_allclose(m.rho, [0.6, 0.2, 0.4 / 3, 0.05, 0.05 / 3])
    np.testing.assert_allclose(m.rho_err[0], np.std([0.5, 0.6, 0.7], ddof=1) / np.sqrt(3))
    # <A_d> over the taps that have a d grain (2 and 3), <A_e> over tap 2 alone
    np.testing.assert_allclose(m.area, [1.4, 2.4, 3.4, 4.5, 5.4])
    assert m.height == pytest.approx((9.5 + 10.0 + 11.0) / 3)
    assert m.kind == "pure" and m.taps == (1, 3)


def test_measure_reads_the_halves_from_the_first_two_x_ranges(tmp_path):
    rho = [[0.5, 0.2, 0.2, 0.1, 0.0]] * 3
    area = [[1.0, 2.0, 3.0, 4.0, 0.0]] * 3
    narrow = [([0.6, 0.2, 0.1, 0.1, 0.0], [1.1, 2.1, 3.1, 4.1, 0.0]),
              ([0.8, 0.1, 0.1, 0.0, 0.0], [1.3, 2.3, 3.3, 0.0, 0.0]),
              ([0.7, 0.2, 0.1, 0.0, 0.0], [1.2, 2.2, 3.2, 0.0, 0.0])]
    wide = [([0.4, 0.3, 0.2, 0.1, 0.0], [0.9, 1.9, 2.9, 3.9, 0.0])] * 3
    third = [([0.0] * 5, [0.0] * 5)] * 3
    folder = _table(tmp_path / "coupled", "coupled", rho, area, ranges=(narrow, wide, third))
    m = measure(folder, Window(2, 2))                  # taps 1 and 2; a third range is extra
    np.testing.assert_allclose(m.halves["1"].rho, [0.75, 0.15, 0.1, 0.0, 0.0])
    np.testing.assert_allclose(m.halves["1"].rho_err[0], 0.05)
    np.testing.assert_allclose(m.halves["2"].rho, [0.4, 0.3, 0.2, 0.1, 0.0])
    np.testing.assert_allclose(m.halves["1"].area[:3], [1.25, 2.25, 3.25])
    assert np.isnan(m.halves["1"].area[3]) and np.isnan(m.halves["1"].area[4])
    one = _table(tmp_path / "one_range", "coupled", rho, area, ranges=(narrow,))
    with pytest.raises(RunFolderError, match="no per-half x-ranges"):
        measure(one, Window(2, 2))


def test_triangles_leave_out_taps_without_triangle_grains_and_keep_single_grains(tmp_path):
    counts = [[0, 0, 0, 0, 0], [1, 0, 0, 0, 0], [0, 0, 0, 0, 0], [0, 2, 0, 0, 0]]
    tops = [[9.0, 9.5], [9.0, 9.4], [9.6, 9.8], [9.3, 9.9]]
    folder = _carried_coupled_folder(tmp_path / "run", counts, tops)
    w = triangle_statistics(folder, Window(3, 3))      # taps 1..3: one grain, none, two
    np.testing.assert_allclose(w.rho, [0.5, 0.5, 0, 0, 0])
    assert w.grains == pytest.approx(1.0)
    assert w.top_err["1"] == pytest.approx(np.std([9.0, 9.6, 9.3], ddof=1) / np.sqrt(3))
    assert w.top_err["2"] == pytest.approx(np.std([9.4, 9.8, 9.9], ddof=1) / np.sqrt(3))
    pure = _table(tmp_path / "pure", "pure", [[1, 0, 0, 0, 0]] * 2, [[1, 0, 0, 0, 0]] * 2)
    with pytest.raises(RunFolderError, match="triangle statistics are the coupled cell's"):
        triangle_statistics(pure, Window(1, 1))
