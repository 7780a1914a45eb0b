"""The data types the pipeline passes: Cell (the one maker and parser of cell names),
Window (the one window rule) and RunFolder (a run read once)."""

import re

import numpy as np
import pytest

from tapcell.dem import runfolder
from tapcell.dem.cell import Cell, coupling_cells
from tapcell.dem.runfolder import RunFolder, RunFolderError, Window
from tapcell.dem.windows import measure, triangle_statistics, window_rows

from test_carry import _carried_coupled_folder, _write_compute_table
from tests.conftest import layout_line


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
    folder.mkdir(parents=True, exist_ok=True)
    cell = ("cell pure delta 0.3" if kind == "pure" else "cell coupled delta1 0.2 delta2 0.3")
    (folder / "cell.txt").write_text(f"{cell} dp 0.002 length 23\n")
    HEAD, PER_STRIPE, PER_RANGE, STRIPES = 14, 6, 11, 9
    n_values = HEAD + PER_STRIPE * STRIPES + PER_RANGE * len(ranges)
    lines = [layout_line(STRIPES, len(ranges)),
             "tap step height " + " ".join(f"c_cg[{k}]" for k in range(1, n_values + 1))]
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


@pytest.mark.parametrize("stripes, ranges", [(9, 2), (4, 3), (1, 0)])
def test_the_table_columns_follow_the_layout_in_its_header(tmp_path, stripes, ranges):
    """compute_configgroups.txt: 1 grains, 2-6 rho, 7-11 areas, 14 head values; per
    stripe 6 (grains, rho_a..e), per x-range 11 (grains, rho, areas), at the stripes and
    ranges the header gives.  Each column holds its own index, so a misplaced offset
    shows."""
    from tapcell.dem.runfolder import RunFolder
    n = 14 + 6 * stripes + 11 * ranges
    (tmp_path / "taps.txt").write_text(
        layout_line(stripes, ranges) + "\n" + "tap step " +
        " ".join(f"c_cg[{k}]" for k in range(1, n + 1)) + "\n" +
        "".join(f"{t} {10 * t} " + " ".join(f"{k + 0.5 * t}" for k in range(1, n + 1)) + "\n"
                for t in (0, 1)))
    stats = RunFolder(tmp_path).stats
    np.testing.assert_array_equal(stats["rho"][0], [2, 3, 4, 5, 6])
    np.testing.assert_array_equal(stats["area"][1], [7.5, 8.5, 9.5, 10.5, 11.5])
    assert stats["stripe_rho"].shape == (2, stripes, 5)
    for s in range(stripes):
        np.testing.assert_array_equal(stats["stripe_rho"][0, s], 14 + 6 * s + np.arange(2, 7))
    assert len(stats["range_rho"]) == len(stats["range_area"]) == ranges
    for r in range(ranges):
        base = 14 + 6 * stripes + 11 * r
        np.testing.assert_array_equal(stats["range_rho"][r][0], base + np.arange(2, 7))
        np.testing.assert_array_equal(stats["range_area"][r][0], base + np.arange(7, 12))


def test_a_table_without_its_layout_or_with_another_one_says_so(tmp_path):
    from tapcell.dem.runfolder import RunFolder
    from tapcell.dem.taptable import TapTableError
    n = 14 + 6 * 9
    columns = "tap step " + " ".join(f"c_cg[{k}]" for k in range(1, n + 1)) + "\n"
    row = "0 10 " + " ".join(["0.1"] * n) + "\n"
    (tmp_path / "taps.txt").write_text(columns + row)
    with pytest.raises(TapTableError, match="no '# layout c_cg:' line"):
        RunFolder(tmp_path).stats
    (tmp_path / "taps.txt").write_text(layout_line(9, 1) + "\n" + columns + row)
    with pytest.raises(TapTableError, match="has 79 values, the table 68 columns"):
        RunFolder(tmp_path).stats
    (tmp_path / "taps.txt").write_text(layout_line(9, 0).replace(" rho_a 1", "") + "\n"
                                       + columns + row)
    with pytest.raises(TapTableError, match="lacks rho_a"):
        RunFolder(tmp_path).stats
    assert RunFolder(tmp_path).taps_done == 0          # the rest of the table still reads


DP_ROWS = 0.002


def _row_dump(path, frames, length, origin=(0.0, 0.0, 0.0)):
    """A jammed.dump of 3 rows of 20 grains (x, z in m; y on the front wall): per frame
    its step and the in-row spacing in d_p (20 grains at 20/N d_p: N grains per row, the
    gap left at the end too wide to count as a neighbour).  origin (m): the box's lower
    corner, every position written shifted by it."""
    lines = []
    for step, per_row in frames:
        spacing = length / per_row
        atoms = []
        for j in range(3):
            for i in range(20):
                atoms.append((len(atoms) + 1, DP_ROWS * spacing * (i + 0.5 * (j % 2)),
                              0.5 * DP_ROWS, DP_ROWS * (0.5 + 0.87 * j), 1 + (i % 5)))
        lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(atoms)),
                  "ITEM: BOX BOUNDS pp ff ff",
                  f"{origin[0]:.12g} {origin[0] + length * DP_ROWS:.12g}",
                  f"{origin[1]:.12g} {origin[1] + 1.3 * DP_ROWS:.12g}",
                  f"{origin[2]:.12g} {origin[2] + 10 * DP_ROWS:.12g}",
                  "ITEM: ATOMS id type x y z radius c_cg[2]"]
        lines += [f"{a} 1 {x + origin[0]:.12g} {y + origin[1]:.12g} {z + origin[2]:.12g} "
                  f"0.001 {g}" for a, x, y, z, g in atoms]
    path.write_text("\n".join(lines) + "\n")


def test_a_series_counts_grains_per_row_from_the_dump_frames_of_its_taps(tmp_path):
    """Rows at 20, 21 and 22 grains per row in 20 d_p: the series reads each tap's
    frame (by its step in the table), in d_p, in the x-z plane; a frame of a step that
    is no tap of the table is left out, and a window whose frame is missing says so."""
    length = 20
    folder = _table(tmp_path / "run", "pure", [[0.5, 0.2, 0.2, 0.1, 0.0]] * 3,
                    [[1.0, 2.0, 3.0, 4.0, 0.0]] * 3)
    (folder / "cell.txt").write_text(f"cell pure delta 0.3 dp {DP_ROWS} length {length}\n")
    # steps 1000, 2000, 3000 are taps 0, 1, 2; 2500 is not a tap
    _row_dump(folder / "jammed.dump", [(1000, 20), (2000, 21), (2500, 25), (3000, 22)],
              length)
    run = RunFolder(folder)
    series = run.series(2)
    np.testing.assert_allclose(series.row_grains["cell"], [20.0, 21.0, 22.0], rtol=1e-6)  # float32
    assert list(series.row_tap) == [0, 1, 2]
    assert [tap for tap, _, _ in run.frames(Window(2, 2))] == [1, 2]
    assert [tap for tap, _, _ in run.frames(Window(1, 2))] == [0, 1]   # not tap 2
    np.testing.assert_allclose(series.rho_a["cell"], [0.5] * 3)        # rho_a, not rho_b
    groups = run.frames(Window(1, 1))[0][2]
    assert sorted(set(groups)) == [1, 2, 3, 4, 5]
    (folder / "taps.txt").write_text((folder / "taps.txt").read_text()
                                     + (folder / "taps.txt").read_text().splitlines()[-1]
                                     .replace("2 3000", "3 4000", 1) + "\n")
    with pytest.raises(RunFolderError, match="has 0 of the 1 jammed states of taps 3..3"):
        RunFolder(folder).frames(Window(3, 1))
    with pytest.raises(RunFolderError, match=r"no jammed state .* of 1 taps of 0..3, the first 3"):
        RunFolder(folder).series(3)


def test_a_coupled_series_reads_each_halfs_rows_tops_and_grains_from_the_frames(tmp_path):
    length = 20
    ranges = ([([0.6, 0.2, 0.1, 0.1, 0.0], [1.0] * 5)] * 2, [([0.5, 0.3, 0.1, 0.1, 0.0],
                                                              [1.0] * 5)] * 2)
    folder = _table(tmp_path / "run", "coupled", [[0.5, 0.2, 0.2, 0.1, 0.0]] * 2,
                    [[1.0] * 5] * 2, ranges=ranges)
    (folder / "cell.txt").write_text(
        f"cell coupled delta1 0.2 delta2 0.3 dp {DP_ROWS} length {length}\n")
    _row_dump(folder / "jammed.dump", [(1000, 20), (2000, 21)], length)
    series = RunFolder(folder).series(1)
    # each half is 10 d_p long: half the row's grains
    np.testing.assert_allclose(series.row_grains["1"], [10.0, 10.5], rtol=1e-6)
    np.testing.assert_allclose(series.row_grains["2"], [10.0, 10.5], rtol=1e-6)
    np.testing.assert_allclose(series.rho_a["1"], [0.6, 0.6])
    np.testing.assert_allclose(series.rho_a["2"], [0.5, 0.5])
    grains = series.columns["grains1"] + series.columns["grains2"]
    np.testing.assert_array_equal(grains, [60, 60])
    assert series.columns["grains1"][0] == 30              # x in 5..15 d_p of 0..20
    np.testing.assert_allclose(series.top["1"], series.top["2"])


def test_a_window_takes_whole_numbers_of_any_type_and_is_a_value():
    # A config's numbers come as floats or numpy integers: 300.0 and np.int64(300) are
    # whole numbers of taps.
    assert Window(300.0, 10.0) == Window(np.int64(300), np.int64(10)) == Window(300, 10)
    assert isinstance(Window(300.0, 10).end, int)
    assert {Window(300, 10): "S = 300"}[Window(300.0, 10)] == "S = 300"     # hashable
    with pytest.raises(AttributeError):
        Window(300, 10).end = 200                                              # frozen


def test_a_cell_line_that_is_not_one_says_which_file(tmp_path):
    from tapcell.dem.runfolder import read_cell
    (tmp_path / "cell.txt").write_text("pure delta 0.3 dp\n")
    with pytest.raises(ValueError, match=r"cell\.txt: expected 'cell KIND key value"):
        read_cell(tmp_path)


def test_the_counted_parts_are_the_manuals_halves():
    # docs/manual.md: the narrow half is the middle L/4 <= x < 3L/4, the wide half the
    # rest (periodic: from 3L/4 round to L/4).
    from tapcell.dem.cell import CellRecord
    from tapcell.dem.runfolder import frame_columns, row_parts
    assert row_parts(CellRecord({"cell": "pure", "length": 69})) == {"cell": (0.0, 69)}
    assert row_parts(CellRecord({"cell": "coupled", "length": 68})) == {"1": (17.0, 51.0),
                                                                         "2": (51.0, 17.0)}
    # A pure cell's columns are its rows only (no halves' tops, grains or triangles).
    x = np.tile(np.arange(20.0), 3) + 0.5 * np.repeat(np.arange(3) % 2, 20)
    z = np.repeat(0.5 + 0.866 * np.arange(3), 20)
    pos = np.column_stack([x, np.full_like(x, 0.5), z]) * 0.002
    columns = frame_columns(CellRecord({"cell": "pure", "length": 20, "dp": 0.002}),
                            [(1, pos, np.ones(len(x), dtype=int))])
    assert list(columns) == ["cell"]
    assert columns["cell"][0] == pytest.approx(20.0)


def test_a_table_with_no_rows_yet_has_no_taps_done(tmp_path):
    # fix tap writes its header at the start: a run stopped before the settled filling
    # has a table without rows, and no tap done
    from tapcell.dem.runfolder import taps_done
    _write_compute_table(tmp_path, 2)
    lines = (tmp_path / "taps.txt").read_text().splitlines(keepends=True)
    (tmp_path / "taps.txt").write_text("".join(lines[:2]))
    assert taps_done(tmp_path) == 0
    _write_compute_table(tmp_path, 2)
    assert taps_done(tmp_path) == 2


def test_frames_are_in_the_boxs_coordinates_whatever_its_origin(tmp_path):
    # The dump's positions are absolute; a box whose corner is not at 0 gives the same
    # rows and the positions as written.
    length, origin = 20, (-5 * DP_ROWS, 0.1 * DP_ROWS, 2 * DP_ROWS)
    runs = {}
    for name, corner in (("zero", (0.0, 0.0, 0.0)), ("shifted", origin)):
        folder = _table(tmp_path / name, "pure", [[0.5, 0.2, 0.2, 0.1, 0.0]] * 3,
                        [[1.0, 2.0, 3.0, 4.0, 0.0]] * 3)
        (folder / "cell.txt").write_text(f"cell pure delta 0.3 dp {DP_ROWS} length {length}\n")
        _row_dump(folder / "jammed.dump", [(1000, 20), (2000, 21), (3000, 22)], length,
                  corner)
        runs[name] = RunFolder(folder)
    zero, shifted = (runs[k].frames(Window(2, 3)) for k in ("zero", "shifted"))
    for (_, at_zero, _), (_, moved, _) in zip(zero, shifted):
        np.testing.assert_allclose(moved - at_zero, np.tile(origin, (len(moved), 1)),
                                   atol=1e-8)                     # float32 positions
    np.testing.assert_allclose(runs["shifted"].series(2).row_grains["cell"],
                               [20.0, 21.0, 22.0], rtol=1e-6)


def test_a_window_before_the_filling_is_refused():
    with pytest.raises(ValueError, match="whole number"):
        Window(-0.5, 1)


@pytest.mark.parametrize("text", ["box delta 0.3 dp\n", "pure delta 0.3 dp\n",
                                  "cell pure delta\n"])
def test_a_cell_line_of_another_kind_or_odd_length_is_refused(tmp_path, text):
    from tapcell.dem.runfolder import read_cell
    (tmp_path / "cell.txt").write_text(text)
    with pytest.raises(ValueError, match="expected 'cell KIND"):
        read_cell(tmp_path)


def test_carried_rows_need_their_header_and_the_cells_parts(tmp_path):
    from tapcell.dem.carried_rows import merge_rows, read_rows
    (tmp_path / "rows.txt").write_text("width cell\n0 69\n")
    with pytest.raises(RunFolderError, match="expected a header line 'tap PART"):
        read_rows(tmp_path / "rows.txt")
    frame = {"cell": np.array([69.0])}
    extra = (np.array([0, 1]), {"cell": np.array([69.0, 69.0]), "1": np.array([34.0, 34.0])})
    with pytest.raises(RunFolderError, match="rows.txt has parts"):
        merge_rows([2], frame, extra, 2)
    carried = (np.array([0, 3]), {"cell": np.array([69.0, 69.0])})
    with pytest.raises(RunFolderError, match="of 2 taps of 0..4, the first 1"):
        merge_rows([2], frame, carried, 4)                 # taps 1 and 4 have no state


def test_a_coupled_table_without_its_halves_ranges_is_refused(tmp_path):
    length = 20
    folder = _table(tmp_path / "run", "coupled", [[0.5, 0.2, 0.2, 0.1, 0.0]] * 3,
                    [[1.0] * 5] * 3, ranges=([([0.6, 0.2, 0.1, 0.1, 0.0], [1.0] * 5)] * 3,))
    (folder / "cell.txt").write_text(f"cell coupled delta1 0.2 delta2 0.3 dp {DP_ROWS} "
                                     f"length {length}\n")
    (folder / "rows.txt").write_text("tap 1 2\n" + "".join(f"{t} 10 10\n" for t in range(3)))
    with pytest.raises(RunFolderError, match="no per-half x-ranges"):
        RunFolder(folder).series(2)


def test_a_window_of_hundreds_of_taps_finds_all_its_frames(tmp_path):
    # 300 taps (S = 300 from the filling): lengths past the small integers CPython
    # keeps once, compared by value.
    length, taps = 20, 301
    folder = _table(tmp_path / "run", "pure", [[0.5, 0.2, 0.2, 0.1, 0.0]] * taps,
                    [[1.0, 2.0, 3.0, 4.0, 0.0]] * taps)
    (folder / "cell.txt").write_text(f"cell pure delta 0.3 dp {DP_ROWS} length {length}\n")
    _row_dump(folder / "jammed.dump", [(1000 * (t + 1), 20) for t in range(taps)], length)
    frames = RunFolder(folder).frames(Window.upto(300))
    assert [tap for tap, _, _ in frames] == list(range(301))


@pytest.mark.parametrize("first, last, chosen", [
    (None, None, [2, 3, 4, 5]), (3, None, [3, 4, 5]), (None, 4, [2, 3, 4]), (4, 4, [4])])
def test_a_tap_selection_within_the_data(first, last, chosen):
    from tapcell.dem.runfolder import taps_between
    assert taps_between([5, 2, 3, 4, 3], first, last) == chosen


@pytest.mark.parametrize("first, last, needle", [
    (6, None, "the first tap asked, 6, is outside the dump's jammed states (taps 2..5)"),
    (1, None, "the first tap asked, 1, is outside"),
    (None, 9, "the last tap asked, 9, is outside"),
    (None, 1, "the last tap asked, 1, is outside"),
    (4, 3, "the last tap asked, 3, is before the first, 4")])
def test_a_tap_selection_outside_the_data_or_reversed_is_refused(first, last, needle):
    from tapcell.dem.runfolder import RunFolderError, taps_between
    with pytest.raises(RunFolderError, match=re.escape(needle)):
        taps_between([2, 3, 4, 5], first, last)
    with pytest.raises(RunFolderError, match="holds no jammed state"):
        taps_between([], None, None)


def test_a_cell_record_is_its_cell_and_names_its_file_when_it_is_not_one(tmp_path):
    from tapcell.dem.cell import Cell, CellRecord
    from tapcell.dem.runfolder import read_cell
    (tmp_path / "cell.txt").write_text("cell coupled delta1 0.2 delta2 0.3 dp 0.002 length 69\n")
    record = read_cell(tmp_path)
    assert record.kind == "coupled" and record.cell == Cell.coupled(0.2, 0.3)
    assert record["length"] == 69.0 and dict(record)["cell"] == "coupled" and len(record) == 5
    with pytest.raises(TypeError):
        record["length"] = 70                                   # read-only
    (tmp_path / "cell.txt").write_text("cell coupled delta1 0.2 dp 0.002\n")
    with pytest.raises(ValueError, match=r"cell\.txt: a coupled cell needs delta2"):
        read_cell(tmp_path).cell
    with pytest.raises(ValueError, match=r"src: cell kind 'box' is not pure or coupled"):
        CellRecord({"cell": "box"}, source="src").kind
    with pytest.raises(ValueError, match=r"cell kind None is not pure or coupled"):
        CellRecord({}).kind
