"""compute configgroups inside DEM: it agrees with the independent Python twin on
real tapped packings of both decks, gives the same result on 1 and 2 ranks, and
refuses bad input with a clear message."""

import numpy as np
import pytest

from tapcell.dem.classify import CellWalls, classify_state
from tapcell.dem.configanalysis import ConfigGroupAnalysis
from tapcell.dem.dump import open_dump
from tapcell.dem.dump import dump_box_bounds
from tapcell.dem.runfolder import RunFolder
from tapcell.dem.taptable import read_tap_table
from tests.conftest import layout_line

SMALL, DP = 690, 0.002
CPP_COLUMNS = ["radius", "c_cg[1]", "c_cg[2]", "c_cg[3]", "c_cg[5]", "c_cg[6]"]
PURE_WALLS = CellWalls(0.0, 1.3 * DP)
COUPLED_WALLS = CellWalls(0.0, 1.3 * DP, [(0.25 * 69 * DP, 0.75 * 69 * DP, 1.2 * DP)])


def check_ok(code, output):
    assert code == 0, output[-3000:]


def compare_with_twin(out, walls):
    """Per grain and per tap: the compute's configuration against the twin's."""
    universe = open_dump(out / "jammed.dump", CPP_COLUMNS)
    bounds = dump_box_bounds(out / "jammed.dump")
    agree = total = 0
    unexplained = []
    for frame, ts in enumerate(universe.trajectory):
        lo, hi = bounds[frame][:, 0], bounds[frame][:, 1]
        positions = ts.positions.astype(float) + lo
        twin = classify_state(positions, walls, hi[0] - lo[0], DP, xlo=lo[0])
        cpp = np.rint(ts.data["c_cg[1]"]).astype(int)
        np.testing.assert_array_equal(twin.side, np.rint(ts.data["c_cg[3]"]).astype(int))
        classified = (cpp > 0) | (twin.config > 0)
        total += classified.sum()
        agree += (cpp[classified] == twin.config[classified]).sum()
        # A disagreement is explained when it sits on a near-degenerate Voronoi edge:
        # the twin itself changes its answer when edges up to 1e-3 d_p are ignored.
        coarse = classify_state(positions, walls, hi[0] - lo[0], DP, xlo=lo[0], min_edge=1e-3)
        for i in np.flatnonzero(classified & (cpp != twin.config)):
            if coarse.config[i] == twin.config[i]:
                unexplained.append((frame, i, cpp[i], twin.config[i]))
        both = (cpp > 0) & (twin.config > 0)
        np.testing.assert_allclose(ts.data["c_cg[5]"][both], twin.area[both], atol=1e-4)
    return agree / total, total, unexplained


@pytest.mark.parametrize("which", ["pure", "coupled"])
def test_compute_agrees_with_the_python_twin(which, pure_run, coupled_run):
    out, walls = (pure_run, PURE_WALLS) if which == "pure" else (coupled_run, COUPLED_WALLS)
    fraction, total, unexplained = compare_with_twin(out, walls)
    assert total > 0.7 * SMALL * 5
    assert fraction >= 0.999
    assert unexplained == []


def test_table_holds_the_twins_statistics(pure_run):
    table = read_tap_table(pure_run / "taps.txt")
    analysis = ConfigGroupAnalysis(pure_run / "jammed.dump", PURE_WALLS, DP).run()
    np.testing.assert_array_equal(table["c_cg[1]"], analysis.results.classified)
    rho = np.column_stack([table[f"c_cg[{k}]"] for k in range(2, 7)])
    np.testing.assert_allclose(rho, analysis.results.rho, atol=1e-9)
    area = np.column_stack([table[f"c_cg[{k}]"] for k in range(7, 12)])
    np.testing.assert_allclose(area, analysis.results.area, atol=1e-5)
    np.testing.assert_allclose(table["c_cg[12]"], analysis.results.rear_fraction, atol=1e-12)
    # Nine stripes of six values each follow the head of 14.
    stripes = np.array([[table[f"c_cg[{15 + 6 * s + k}]"] for k in range(1, 6)]
                        for s in range(9)]).transpose(2, 0, 1)
    np.testing.assert_allclose(stripes, analysis.results.stripe_rho, atol=1e-9)


def test_coupled_halves_are_measured_apart(coupled_run):
    table = read_tap_table(coupled_run / "taps.txt")
    head = 14 + 6 * 9
    narrow = table[f"c_cg[{head + 1}]"]
    wide = table[f"c_cg[{head + 12}]"]
    np.testing.assert_array_equal(narrow + wide, table["c_cg[1]"])
    analysis = ConfigGroupAnalysis(coupled_run / "jammed.dump", COUPLED_WALLS, DP,
                                   xranges=[(0.25 * 69 * DP, 0.75 * 69 * DP),
                                            (0.75 * 69 * DP, 0.25 * 69 * DP)]).run()
    rho_narrow = np.column_stack([table[f"c_cg[{head + 1 + k}]"] for k in range(1, 6)])
    np.testing.assert_allclose(rho_narrow, analysis.results.range_rho[:, 0], atol=1e-9)


STATE_DECK = """
atom_style granular
atom_modify map array sort 0 0
boundary p f f
newton off
communicate single vel yes cutoff {cutoff}
units si
processors * 1 1
read_data {data}
compute cg all configgroups walls 0 0.0026
dump d all custom 1 {dump} id c_cg[1] c_cg[2] c_cg[3] c_cg[4] c_cg[6]
dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g"
run 0
"""


def write_state(lmp, tmp_path, run):
    """The jammed state of a run's restart file as a data file."""
    convert = tmp_path / "convert.in"
    convert.write_text("atom_style granular\nnewton off\ncommunicate single vel yes\n"
                       f"read_restart {run / 'tap.restart'}\n"
                       # write_data initialises the pair style, which needs the materials.
                       "fix m1 all property/global youngsModulus peratomtype 5e6\n"
                       "fix m2 all property/global poissonsRatio peratomtype 0.45\n"
                       "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5\n"
                       "fix m4 all property/global coefficientFriction peratomtypepair 1 0.1\n"
                       f"write_data {tmp_path / 'state.data'}\n")
    check_ok(*lmp(convert, cwd=tmp_path))


def test_one_and_two_ranks_classify_the_same_state_identically(lmp, tmp_path, pure_run):
    write_state(lmp, tmp_path, pure_run)
    dumps = []
    for ranks in (1, 2):
        deck = tmp_path / f"state{ranks}.in"
        deck.write_text(STATE_DECK.format(cutoff=0.0054, data=tmp_path / "state.data",
                                          dump=tmp_path / f"state{ranks}.dump"))
        check_ok(*lmp(deck, cwd=tmp_path, ranks=ranks))
        text = (tmp_path / f"state{ranks}.dump").read_text().split("ITEM: ATOMS", 1)[1]
        dumps.append(text)
    assert dumps[0] == dumps[1]           # to the dump's digits (areas: %.10g), groups exactly
    rows = np.loadtxt(dumps[0].splitlines()[1:])
    assert (rows[:, 1] > 0).sum() > 0.7 * SMALL


def test_short_ghost_cutoff_is_refused(lmp, tmp_path, pure_run):
    write_state(lmp, tmp_path, pure_run)
    deck = tmp_path / "short.in"
    deck.write_text(STATE_DECK.format(cutoff=0.003, data=tmp_path / "state.data",
                                      dump=tmp_path / "short.dump"))
    code, output = lmp(deck, cwd=tmp_path, ranks=2)
    assert code != 0
    assert "ERROR: Compute configgroups needs ghost atoms within reach" in output
    assert "communicate single vel yes cutoff" in output


@pytest.mark.parametrize("args, needle", [
    ("walls 0.0026 0", "'walls' needs yfront < yrear"),
    ("walls 0", "'walls' needs 2 value(s)"),
    ("stripes 0", "'stripes'"),
    ("reach 1", "'reach'"),
    ("touch -1", "'touch'"),
    ("xrange 0.1 0.1", "'xrange'"),
    ("colour blue", "unknown keyword 'colour'"),
])
def test_bad_compute_arguments_are_named(lmp, tmp_path, args, needle):
    deck = tmp_path / "bad.in"
    deck.write_text("atom_style granular\nboundary p f f\nunits si\n"
                    "region b block 0 0.01 0 0.0026 0 0.01 units box\ncreate_box 1 b\n"
                    f"compute cg all configgroups {args}\n")
    code, output = lmp(deck, cwd=tmp_path)
    assert code != 0
    errors = [line for line in output.splitlines() if line.startswith("ERROR")]
    assert errors and "Illegal compute configgroups command" in errors[0]
    assert needle in errors[0], errors[0]


def test_the_tables_header_gives_the_computes_layout(pure_run, coupled_run):
    """The line fix tap writes for each deck is the one the tests' hand-made tables carry
    (layout_line), so the tests' copy of the layout is lmp's."""
    for run, ranges in ((pure_run, 0), (coupled_run, 2)):
        lines = (run / "taps.txt").read_text().splitlines()
        assert lines[1] == layout_line(9, ranges)
        assert lines[2].startswith("tap step ")


def test_a_deck_of_another_stripe_count_is_read_by_its_layout(lmp, repo, tmp_path):
    """stripes 4: the table says so, and RunFolder reads the stripes where the compute
    wrote them: they agree with the Python twin at 4 stripes, and their counts add up
    to the whole cell's classified grains."""
    out = tmp_path / "stripes4"
    check_ok(*lmp(repo / "inputs" / "tap_pure.in",
                  {"ngrains": SMALL, "taps": 2, "out": out, "restart_every": 0, "stripes": 4}))
    folder = RunFolder(out)
    layout = folder.table.layout("cg")
    assert (layout.stripes, layout.ranges, layout.size) == (4, 0, 14 + 4 * 6)
    stats = folder.stats
    assert stats["stripe_rho"].shape == (3, 4, 5)
    twin = ConfigGroupAnalysis(out / "jammed.dump", PURE_WALLS, DP, stripes=4).run()
    np.testing.assert_allclose(stats["stripe_rho"], twin.results.stripe_rho, atol=1e-9)
    counts = sum(folder.table[layout.column("cg", layout.stripe(s) + layout.classified)]
                 for s in range(4))
    np.testing.assert_array_equal(counts, folder.table["c_cg[1]"])
