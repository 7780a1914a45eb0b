"""Integration tests of `fix tap` and the decks on small packings.

Small systems (10 rows of 69 grains) keep the whole file at a few minutes on two
cores; the full-size runs are for the main job and the benchmarks."""

import numpy as np
import pytest

from tapcell.dem.dump import read_jammed_states
from tapcell.dem.stepped_wall import CoupledCell
from tapcell.dem.taptable import read_tap_table

SMALL = 690          # 10 rows of 69 grains
THRESHOLD = 1e-5     # the decks' default jam threshold, m g d_p
G, DP, DENSITY = 9.81, 0.002, 2500.0


def check_ok(code, output):
    assert code == 0, output[-3000:]


@pytest.fixture(scope="module")
def pure20(lmp, repo, tmp_path_factory):
    """The pure cell, 20 taps on one rank."""
    out = tmp_path_factory.mktemp("pure20")
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": SMALL, "taps": 20, "out": out, "restart_every": 0})
    check_ok(code, output)
    return out, output


def test_records_exactly_the_requested_taps(pure20):
    out, output = pure20
    table = read_tap_table(out / "taps.txt")
    assert list(table["tap"]) == list(range(0, 21))  # tap 0 is the settled pile
    assert np.all(np.diff(table["step"]) > 0)
    assert "fix tap: tap 20 of 20 jammed" in output
    assert "20 taps done; ending the run" in output


def test_every_recorded_state_is_at_rest(pure20):
    out, _ = pure20
    table = read_tap_table(out / "taps.txt")
    assert np.all(table["jammed"] == 1)
    assert np.all(table["ke_trans"] < THRESHOLD)
    # Independently of the fix: the kinetic energy of the dumped velocities.
    states = read_jammed_states(out / "jammed.dump")
    assert len(states) == 21
    mass = DENSITY * np.pi / 6 * DP**3
    for state in states:
        ke = 0.5 * mass * np.sum(state.velocities**2, axis=1).mean()
        assert ke / (mass * G * DP) < THRESHOLD
    assert [s.step for s in states] == [int(s) for s in table["step"]]


def test_tapping_compacts_the_pile(pure20):
    out, _ = pure20
    table = read_tap_table(out / "taps.txt")
    settled, tapped = table["height"][0], table["height"][-1]
    assert tapped < settled
    # Ten rows of a triangular packing: about 0.5 + 9 sqrt(3)/2 + 0.5 = 8.8 d_p.
    assert 7.5 < tapped < 10.0


def test_dump_is_readable_by_mdanalysis_with_extra_columns(pure20):
    import MDAnalysis as mda
    out, _ = pure20
    universe = mda.Universe(str(out / "jammed.dump"), format="LAMMPSDUMP",
                            topology_format="LAMMPSDUMP", additional_columns=["radius"])
    assert len(universe.trajectory) == 21
    assert universe.atoms.n_atoms == SMALL
    np.testing.assert_allclose(universe.trajectory[0].data["radius"], DP / 2)


def test_one_and_two_ranks_tap_alike(lmp, repo, tmp_path, pure20):
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": SMALL, "taps": 3, "out": tmp_path, "restart_every": 0},
                       ranks=2)
    check_ok(code, output)
    two = read_tap_table(tmp_path / "taps.txt")
    one = read_tap_table(pure20[0] / "taps.txt")
    assert list(two["tap"]) == [0, 1, 2, 3]
    # Same deck, same filling: the two runs differ only by floating-point divergence.
    np.testing.assert_allclose(two["height"], one["height"][:4], rtol=5e-3)


def test_restart_in_the_middle_gives_a_continuous_table(lmp, repo, tmp_path):
    deck = repo / "inputs" / "tap_pure.in"
    base = {"ngrains": SMALL, "out": tmp_path, "restart_every": 2,
            "restart_name": tmp_path / "tap.*.restart"}
    check_ok(*lmp(deck, dict(base, taps=4)))
    first = read_tap_table(tmp_path / "taps.txt")
    assert list(first["tap"]) == [0, 1, 2, 3, 4]
    # each restart is written beside and renamed into place: no partial file remains;
    # each has its record, and numbered restarts keep no extra previous copy
    assert sorted(p.name for p in tmp_path.glob("tap.*restart*")) == [
        "tap.2.restart", "tap.2.restart.check", "tap.4.restart", "tap.4.restart.check"]
    # As if the run had died after tap 4 with its last restart file at tap 2.
    code, output = lmp(deck, dict(base, taps=5, resume=1,
                                  restart_from=tmp_path / "tap.2.restart"))
    check_ok(code, output)
    table = read_tap_table(tmp_path / "taps.txt")
    assert list(table["tap"]) == [0, 1, 2, 3, 4, 5]   # nothing lost, nothing repeated
    assert np.all(np.diff(table["step"]) > 0)
    assert np.all(np.diff(table["time"]) > 0)
    np.testing.assert_array_equal(table["step"][:3], first["step"][:3])


def test_a_restart_with_a_grain_just_outside_the_periodic_box_reads_back(lmp, repo, tmp_path):
    """Grains are wrapped into the periodic x-range only when neighbour lists are
    rebuilt; a restart taken between rebuilds must still hold every grain inside, or
    read_restart loses it.  This 276-grain cell, resumed after tap 2, has such a
    grain at tap 3 (found with the tapcell experiment test's cells)."""
    deck = repo / "inputs" / "tap_pure.in"
    length = 23
    base = {"ngrains": 276, "length": length, "delta": 0.3, "out": tmp_path,
            "restart_every": 1, "restart_name": tmp_path / "tap.*.restart"}
    check_ok(*lmp(deck, dict(base, taps=2)))
    check_ok(*lmp(deck, dict(base, taps=4, resume=1, restart_from=tmp_path / "tap.2.restart")))
    table = read_tap_table(tmp_path / "taps.txt")
    tap_of = dict(zip(table["step"].astype(int), table["tap"].astype(int)))
    states = read_jammed_states(tmp_path / "jammed.dump")
    outside = sorted({tap_of[s.step] for s in states
                      if np.any((s.positions[:, 0] < 0) | (s.positions[:, 0] >= length * DP))})
    assert outside, "no grain outside the box in any state: the test tests nothing"
    tap = outside[0]
    code, output = lmp(deck, dict(base, taps=tap + 1, resume=1,
                                  restart_from=tmp_path / f"tap.{tap}.restart"))
    check_ok(code, output)
    assert list(read_tap_table(tmp_path / "taps.txt")["tap"]) == list(range(tap + 2))


def test_a_restart_that_cannot_be_put_in_place_is_an_error(lmp, repo, tmp_path):
    # the partial file is written, but a directory stands where it should go
    (tmp_path / "tap.2.restart").mkdir()
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": SMALL, "taps": 2, "out": tmp_path, "restart_every": 2,
                        "restart_name": tmp_path / "tap.*.restart"})
    assert code != 0
    assert "cannot rename restart file" in output and "tap.2.restart.partial" in output


def test_deck_runs_from_the_repository_root(lmp, repo, tmp_path):
    code, output = lmp("inputs/tap_pure.in",
                       {"ngrains": 138, "taps": 1, "out": tmp_path, "restart_every": 0},
                       cwd=repo)
    check_ok(code, output)
    assert list(read_tap_table(tmp_path / "taps.txt")["tap"]) == [0, 1]


def test_coupled_cell_keeps_every_grain_inside(lmp, repo, tmp_path):
    code, output = lmp(repo / "inputs" / "tap_coupled.in",
                       {"ngrains": SMALL, "taps": 3, "out": tmp_path, "restart_every": 0},
                       ranks=2)
    check_ok(code, output)
    assert list(read_tap_table(tmp_path / "taps.txt")["tap"]) == [0, 1, 2, 3]
    cell = CoupledCell(length=69 * DP, height=1.0, dp=DP, delta_mid=0.2, delta_out=0.3)
    states = read_jammed_states(tmp_path / "jammed.dump")
    assert len(states) == 4
    for state in states:
        x, y = state.positions[:, 0], state.positions[:, 1]
        r = state.radii
        rear = np.max(y + r - cell.local_width(x)) / DP
        front = np.max(r - y) / DP
        # Overlaps with the stepped rear wall are as small as with the flat front wall.
        assert front < 0.01 and rear < 0.01
        assert rear < 3 * front + 1e-3
        narrow = (x >= cell.x_steps[0]) & (x < cell.x_steps[1])
        assert narrow.sum() > 0.3 * SMALL


def test_stripe_filling_settles_into_stripes(lmp, repo, tmp_path):
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": SMALL, "taps": 1, "fill": "stripes", "out": tmp_path,
                        "restart_every": 0})
    check_ok(code, output)
    settled = read_jammed_states(tmp_path / "jammed.dump")[0]
    z, y = settled.positions[:, 2] / DP, settled.positions[:, 1] / DP
    rear = y > 0.5 * 1.3          # nearer the rear wall than the front
    # Rows of 69 grains, counted upwards (row spacing shrinks in the striped state).
    row = np.empty(len(z), dtype=int)
    row[np.argsort(z)] = np.arange(len(z)) // 69
    # Ordered stripes: rows alternate between the walls (paper's filling ii).
    agree = np.mean(rear == (row % 2 == 1))
    assert max(agree, 1 - agree) > 0.9
