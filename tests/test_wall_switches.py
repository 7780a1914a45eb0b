"""Wall switches per tap: the grains whose side (front <-> rear) differs from the jammed
state before, read from the dump's side column and kept across a carry (rows.txt's
`switched`, and sides.txt for the first tap after a resume on another machine)."""

import numpy as np
import pytest

from tapcell.dem.carry import pack, unpack
from tapcell.dem.carried_rows import SIDES, read_rows, read_sides, wall_switches, write_sides
from tapcell.dem.runfolder import RunFolder, RunFolderError

from test_run_types import DP_ROWS, _table

N = 12                     # grains per frame


def _side_dump(path, frames, with_side=True, append=False):
    """A jammed.dump of N grains in one row; per frame (step, sides in id order).  A grain
    on the rear wall has y = W - d_p/2, on the front d_p/2."""
    W = 1.3 * DP_ROWS
    lines = []
    for step, sides in frames:
        lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(N),
                  "ITEM: BOX BOUNDS pp ff ff", f"0 {23 * DP_ROWS:.12g}", f"0 {W:.12g}",
                  f"0 {10 * DP_ROWS:.12g}",
                  "ITEM: ATOMS id type x y z radius c_cg[2]" + (" c_cg[3]" if with_side else "")]
        for i, s in enumerate(sides):
            y = W - 0.5 * DP_ROWS if s else 0.5 * DP_ROWS
            lines.append(f"{i + 1} 1 {(i + 0.5) * DP_ROWS:.12g} {y:.12g} {0.5 * DP_ROWS:.12g} "
                         f"0.001 1" + (f" {s}" if with_side else ""))
    with open(path, "a" if append else "w") as handle:
        handle.write("\n".join(lines) + "\n")


def _run(folder, taps):
    return _table(folder, "pure", [[0.5, 0.2, 0.2, 0.1, 0.0]] * (taps + 1),
                  [[1.0, 2.0, 3.0, 4.0, 0.0]] * (taps + 1))


SIDES_OF = [[0] * 6 + [1] * 6,                 # tap 0
            [1] + [0] * 5 + [1] * 6,           # tap 1: grain 1 to the rear
            [0, 1] + [0] * 4 + [0, 0] + [1] * 4,   # tap 2: grains 1, 2, 7, 8 switch
            [0, 1] + [0] * 4 + [0, 0] + [1] * 4]   # tap 3: none


def test_two_states_differ_by_the_grains_that_changed_wall():
    assert wall_switches([0, 1, 1, 0], [0, 1, 1, 0]) == 0
    assert wall_switches([0, 1, 1, 0], [1, 0, 1, 0]) == 2
    assert wall_switches(np.zeros(50), np.ones(50)) == 50      # every grain
    for before, after in (([0, 1], [0, 1, 1]), ([0, 1, 1], [0, 1]), ([[0, 1]], [0, 1])):
        with pytest.raises(RunFolderError, match="not the same grains"):
            wall_switches(before, after)


def test_a_series_counts_each_taps_switches_against_the_state_before(tmp_path):
    folder = _run(tmp_path / "run", 3)
    _side_dump(folder / "jammed.dump", [(1000 * (t + 1), s) for t, s in enumerate(SIDES_OF)])
    columns = RunFolder(folder).series(3).columns
    switched = columns["switched"]
    assert np.isnan(switched[0])                    # the filling has no state before it
    assert switched[1:].tolist() == [1, 4, 0]


def test_a_dump_without_sides_gives_no_switches_rather_than_zero(tmp_path):
    folder = _run(tmp_path / "run", 2)
    _side_dump(folder / "jammed.dump", [(1000 * (t + 1), s) for t, s in
                                        enumerate(SIDES_OF[:3])], with_side=False)
    assert np.isnan(RunFolder(folder).series(2).columns["switched"]).all()


def test_sides_file_round_trip_and_a_damaged_one_is_named(tmp_path):
    write_sides(tmp_path / SIDES, 7, np.array([0, 1, 1, 0, 1]))
    tap, side = read_sides(tmp_path / SIDES)
    assert tap == 7 and side.tolist() == [0, 1, 1, 0, 1]
    # one line more or less, a tap that is no number, a side that is no 0 or 1
    for damaged in ("7\n01x1\n", "7\n0101\n0101\n", "0101\n", "x7\n0101\n", "-7\n0101\n"):
        (tmp_path / SIDES).write_text(damaged)
        with pytest.raises(RunFolderError, match="a tap and a line of 0s and 1s"):
            read_sides(tmp_path / SIDES)


def test_the_first_tap_after_a_carry_counts_against_the_carried_sides(tmp_path):
    """Taps 0..2 run on one machine and packed; unpacked elsewhere, the resumed run's dump
    starts at tap 3, and tap 3's switches are counted against tap 2's carried sides."""
    runs = tmp_path / "runs"
    run = _run(runs / "seed1", 2)
    _side_dump(run / "jammed.dump", [(1000 * (t + 1), s) for t, s in enumerate(SIDES_OF[:3])])
    (run / "tap.restart").write_bytes(b"restart" * 100)
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    carried = tmp_path / "carry" / "seed1"
    assert read_sides(carried / SIDES)[0] == 2
    assert read_rows(carried / "rows.txt")[1]["switched"][1:].tolist() == [1, 4]
    unpack(tmp_path / "carry", tmp_path / "there", echo=lambda m: None)
    there = tmp_path / "there" / "seed1"
    # the resumed run: one more row in the table, a dump of tap 3 alone
    _table(there, "pure", [[0.5, 0.2, 0.2, 0.1, 0.0]] * 4, [[1.0, 2.0, 3.0, 4.0, 0.0]] * 4)
    tap3 = [1, 1] + [0] * 4 + [0, 0] + [1] * 4          # grain 1 back to the rear
    _side_dump(there / "jammed.dump", [(4000, tap3)])
    switched = RunFolder(there).series(3).columns["switched"]
    assert switched[1:].tolist() == [1, 4, 1]
    # without the carried sides that tap is not known
    (there / SIDES).unlink()
    assert np.isnan(RunFolder(there).series(3).columns["switched"][3])
