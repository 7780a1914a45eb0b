"""tapcell.carry without a DEM run: the row-count file and how it fills a series, and
packing and unpacking that stop half way (a full disk, a kill) without losing a carry."""

import errno
import os
import shutil

import numpy as np
import pytest

from tapcell.dem.carry import pack, unpack
from tapcell.dem.carried_rows import merge_rows, read_rows, write_rows
from tapcell.dem.runfolder import (COUPLED_STATE, RunFolder, RunFolderError, Window,
                                   coupled_state, taps_done)
from tapcell.dem.windows import triangle_statistics, triangle_window
from tests.conftest import layout_line

DP, L = 0.002, 23 * 0.002     # m: the tiny coupled cell's grain and length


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
    # every line short of one number (or with one more): named, never read as other rows
    for lines in ("0\n1\n2\n3\n", "0 69 1\n1 69 1\n"):
        path.write_text("tap cell\n" + lines)
        with pytest.raises(RunFolderError, match=r"the line '0.*' has [13] words: every "
                                                 r"line needs a tap and 1 numbers"):
            read_rows(path)
    path.write_text("tap cell\n0 x\n")
    with pytest.raises(RunFolderError, match="every line needs a tap and 1 numbers"):
        read_rows(path)
    path.write_text("tap 1 2\n")                      # a header alone: no taps yet
    taps, columns = read_rows(path)
    assert taps.shape == (0,) and columns["1"].shape == (0,) and set(columns) == {"1", "2"}


def test_tops_missing_from_an_older_carry_are_nan_and_others_are_refused():
    frame = {"1": np.array([34.9]), "2": np.array([35.4]), "top1": np.array([72.1]),
             "top2": np.array([72.3])}
    older = (np.array([0]), {"1": np.array([34.5]), "2": np.array([34.5])})
    taps, columns = merge_rows([1], frame, older, 1, optional=("top1", "top2"))
    assert list(columns["1"]) == [34.5, 34.9]
    assert np.isnan(columns["top1"][0]) and columns["top2"][1] == 72.3
    with pytest.raises(RunFolderError, match="parts"):         # only the tops may be missing
        merge_rows([1], frame, older, 1, optional=("top1",))


def test_a_coupled_state_keeps_tops_halves_and_triangle_grains_by_group():
    """Hand-placed grains, top at 20 d_p: the triangles are the narrow half
    (L/4 <= x < 3L/4) within z tan 30 of an interface and 10 layers below the top."""
    xa, xb = 0.25 * L, 0.75 * L
    grains = [  # x, z (m), group
        (xa + 0.1 * DP, 1.0 * DP, 1),     # in, a
        (xb - 0.2 * DP, 2.0 * DP, 3),     # in, c
        (xb - 0.3 * DP, 3.0 * DP, 1),     # in, a
        (xa + 0.1 * DP, 1.5 * DP, 0),     # in, but the compute gave it no group
        (0.5 * L, 1.0 * DP, 2),           # the middle: 5.75 d_p from either interface
        (xa + 0.1 * DP, 15.0 * DP, 2),    # too high: above top - 10 layers
        (xa - 0.1 * DP, 1.0 * DP, 4),     # the wide half
        (0.9 * L, 20.0 * DP, 5),          # the wide half, the top
    ]
    pos = np.array([[x, 0.0, z] for x, z, _ in grains])
    group = np.array([g for _, _, g in grains])
    top1, top2, n1, n2, *counts = coupled_state(pos, group, L, DP)
    assert (n1, n2) == (6, 2) and counts == [2, 0, 1, 0, 0]
    assert len(COUPLED_STATE) == 9


def _carried_coupled_folder(folder, counts, tops):
    """A coupled run folder as a carry leaves it (no dump): cell.txt, a table of taps
    0..N and rows.txt with the coupled state per tap."""
    folder.mkdir()
    (folder / "cell.txt").write_text(f"cell coupled delta1 0.2 delta2 0.3 dp {DP} length 23\n")
    (folder / "taps.txt").write_text("tap step height\n" + "".join(
        f"{t} {1000 * (t + 1)} 10.0\n" for t in range(len(counts))))
    columns = {"1": np.full(len(counts), 11.5), "2": np.full(len(counts), 11.5),
               "top1": np.array(tops)[:, 0], "top2": np.array(tops)[:, 1],
               "grains1": np.full(len(counts), 138.0), "grains2": np.full(len(counts), 138.0)}
    columns.update({f"tri_{g}": np.array(counts, dtype=float)[:, i] for i, g in enumerate("abcde")})
    write_rows(folder / "rows.txt", range(len(counts)), columns)
    return folder


def test_triangle_statistics_from_rows_alone(tmp_path):
    counts = [[0, 0, 0, 0, 0], [6, 2, 2, 0, 0], [3, 1, 0, 0, 0], [0, 0, 0, 0, 0]]
    tops = [[9.0, 9.5], [9.1, 9.4], [9.3, 9.6], [9.2, 9.2]]
    folder = _carried_coupled_folder(tmp_path / "run", counts, tops)
    window = triangle_statistics(folder, Window(2, 2))        # taps 1 and 2
    np.testing.assert_allclose(window.rho, [(0.6 + 0.75) / 2, (0.2 + 0.25) / 2, 0.1, 0, 0])
    assert window.grains == 7.0 and window.half_grains == {"1": 138.0, "2": 138.0}
    assert window.top["1"] == pytest.approx(9.2) and window.top["2"] == pytest.approx(9.5)
    # a tap without triangle grains is left out of the mean, not counted as zeros
    np.testing.assert_allclose(triangle_statistics(folder, Window(3, 2)).rho, [0.75, 0.25, 0, 0, 0])


def test_an_older_carry_without_triangle_counts_says_so(tmp_path):
    folder = _carried_coupled_folder(tmp_path / "run", [[1, 0, 0, 0, 0]] * 3, [[9.0, 9.0]] * 3)
    taps, columns = read_rows(folder / "rows.txt")
    write_rows(folder / "rows.txt", taps, {k: v for k, v in columns.items()
                                          if not k.startswith("tri_")})
    with pytest.raises(RunFolderError, match="neither a dump frame nor triangle counts"):
        triangle_statistics(folder, Window(2, 2))


def _write_compute_table(folder, taps):
    """taps.txt with the compute's columns (9 stripes, 2 halves), as tap_series needs."""
    values = 14 + 6 * 9 + 11 * 2
    (folder / "taps.txt").write_text(
        layout_line(9, 2) + "\n" + "tap step height " + " ".join(f"c_cg[{k}]" for k in range(1, values + 1)) + "\n"
        + "".join(f"{t} {1000 * (t + 1)} 10.0 " + " 0.2" * values + "\n"
                  for t in range(taps + 1)))


def test_a_tap_series_windows_the_triangles_as_triangle_statistics_does(tmp_path):
    counts = [[0, 0, 0, 0, 0], [6, 2, 2, 0, 0], [3, 1, 0, 0, 0], [0, 0, 0, 0, 0], [1, 1, 1, 1, 0]]
    tops = [[9.0, 9.5], [9.1, 9.4], [9.3, 9.6], [9.2, 9.2], [9.0, 9.9]]
    folder = _carried_coupled_folder(tmp_path / "run", counts, tops)
    _write_compute_table(folder, 4)
    series = RunFolder(folder).series(4)        # the whole run read once, windowed twice
    for end, length in ((2, 2), (4, 2), (4, 4)):
        one, other = triangle_window(series.row_tap, series.columns, Window(end, length)), \
            triangle_statistics(folder, Window(end, length))
        np.testing.assert_array_equal(one.rho, other.rho)
        assert (one.top, one.half_grains, one.grains) == \
            (other.top, other.half_grains, other.grains)
    assert triangle_window(series.row_tap, series.columns, Window(4, 2)).top["2"] == \
        pytest.approx((9.2 + 9.9) / 2)
    # the paper study's per-run extras take them from that one read
    from tapcell.pipeline.paper_study_analysis import run_extras
    extras = run_extras(folder, [2, 4, 9], 2)
    assert set(extras) == {2, 4}                # S = 9 not reached
    assert extras[4]["triangle_rho"] == triangle_statistics(folder, Window(4, 2)).rho.tolist()
    assert extras[2]["top"] == triangle_statistics(folder, Window(2, 2)).top


def _packable_run(folder, taps):
    """A carried coupled run folder with taps 0..taps and a restart file to pack."""
    _carried_coupled_folder(folder, [[1, 0, 0, 0, 0]] * (taps + 1), [[9.0, 9.0]] * (taps + 1))
    _write_compute_table(folder, taps)
    (folder / "tap.restart").write_bytes(bytes(range(256)) * 40 + bytes([taps % 256]))
    return folder


def test_a_carried_run_stopped_before_its_first_new_tap_packs_from_its_rows(tmp_path):
    # resumed from a carry, the deck opens an empty jammed.dump before the first new frame
    (tmp_path / "runs").mkdir()
    run = _packable_run(tmp_path / "runs" / "seed1", 3)
    (run / "jammed.dump").write_text("")
    series = RunFolder(run).series(3)
    assert list(series.row_tap) == [0, 1, 2, 3]
    assert pack(tmp_path / "runs", tmp_path / "carry", echo=lambda m: None) == {"seed1": 3}
    assert read_rows(tmp_path / "carry" / "seed1" / "rows.txt")[1]["1"].tolist() == [11.5] * 4
    with pytest.raises(RunFolderError, match="jammed.dump is empty"):
        RunFolder(run).frames(Window(3, 2))        # what needs the dump's frames says so


def _files(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _fail_fsync_at(monkeypatch, call):
    """os.fsync raises ENOSPC (a full disk) from its call-th call on."""
    real, calls = os.fsync, []

    def fsync(fd):
        calls.append(fd)
        if len(calls) >= call:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)
    monkeypatch.setattr(os, "fsync", fsync)


@pytest.mark.parametrize("call", [1, 3, 4, 5])   # a copied file, rows.txt, the restart, the folder
def test_a_pack_that_fails_half_way_leaves_the_old_carry_whole(tmp_path, monkeypatch, call):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "r", 2)
    pack(runs, carry, echo=lambda m: None)
    before = _files(carry)
    shutil.rmtree(runs / "r")
    _packable_run(runs / "r", 3)                   # the run went on by a tap
    _fail_fsync_at(monkeypatch, call)
    with pytest.raises(OSError, match="No space left"):
        pack(runs, carry, echo=lambda m: None)
    monkeypatch.undo()
    assert _files(carry) == before and sorted(p.name for p in carry.iterdir()) == ["r"]
    unpack(carry, tmp_path / "back", echo=lambda m: None)
    assert taps_done(tmp_path / "back" / "r") == 2
    assert (tmp_path / "back" / "r" / "tap.restart").read_bytes()[-1] == 2


def test_a_pack_killed_between_its_renames_is_mended(tmp_path):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "r", 2)
    pack(runs, carry, echo=lambda m: None)
    before = _files(carry / "r")
    # killed after the old carry stepped aside, before the new one took its name, with
    # the new one's staging folder left behind
    (carry / "r").rename(carry / ".r.replaced")
    (carry / ".r.packing").mkdir()
    (carry / ".r.packing" / "taps.txt").write_text("tap step\n0 1\n")
    said = []
    done = unpack(carry, tmp_path / "back", echo=said.append)
    assert done == {"r": 2} and _files(carry / "r") == before
    assert any("restored" in m for m in said)
    shutil.rmtree(runs / "r")
    _packable_run(runs / "r", 3)
    assert pack(runs, carry, echo=lambda m: None) == {"r": 3}
    assert sorted(p.name for p in carry.iterdir()) == ["r"]


def test_an_unpack_that_fails_half_way_can_be_done_again(tmp_path, monkeypatch):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "r", 2)
    pack(runs, carry, echo=lambda m: None)
    _fail_fsync_at(monkeypatch, 4)           # restart, rows.txt, cell.txt: taps.txt fails
    with pytest.raises(OSError, match="No space left"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)
    monkeypatch.undo()
    assert not (tmp_path / "back" / "r" / "taps.txt").exists()
    assert unpack(carry, tmp_path / "back", echo=lambda m: None) == {"r": 2}
    assert (tmp_path / "back" / "r" / "tap.restart").read_bytes() == \
        (runs / "r" / "tap.restart").read_bytes()


@pytest.mark.parametrize("lock", [".run.lock", ".dem.lock"])
def test_a_running_run_is_not_packed(tmp_path, lock):
    from tapcell.dem.carry import CarryError
    from tapcell.files import hold_lock
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "a", 2)
    _packable_run(runs / "b", 2)
    with hold_lock(runs / "b" / lock, "pid 4242 on host"):
        with pytest.raises(CarryError, match=r"b is still running \(pid 4242 on host\)"):
            pack(runs, carry, echo=lambda m: None)
    assert not carry.exists()            # not even the other run
    assert pack(runs, carry, echo=lambda m: None) == {"a": 2, "b": 2}


def _two_run_carry(tmp_path):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "a", 2)
    _packable_run(runs / "b", 3)
    pack(runs, carry, echo=lambda m: None)
    return carry


def _edit_taps_value(path):
    lines = path.read_text().splitlines()
    words = lines[-1].split()
    words[5] = "99.5"                       # the last tap's height
    lines[-1] = " ".join(words)
    path.write_text("\n".join(lines) + "\n")


def _drop_a_tap(path):
    lines = path.read_text().splitlines()
    del lines[-2]
    path.write_text("\n".join(lines) + "\n")


def _spoil_xz(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage, message", [
    (lambda run: _edit_taps_value(run / "taps.txt"), "taps.txt differs from the carry's record"),
    (lambda run: _drop_a_tap(run / "taps.txt"), "taps.txt differs from the carry's record"),
    (lambda run: _spoil_xz(run / "tap.restart.xz"), "tap.restart.xz differs from the carry's record"),
    (lambda run: (run / "record.json").unlink(), "no record.json"),
    (lambda run: (run / "record.json").write_text("{"), "is not a carry record"),
    (lambda run: (run / "extra.txt").write_text("x"), "extra.txt is not in the carry's record"),
])
def test_every_run_of_a_carry_is_checked_before_any_is_unpacked(tmp_path, damage, message):
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    damage(carry / "b")                      # the second run: the first must not be written
    with pytest.raises(CarryError, match=message):
        unpack(carry, tmp_path / "back", echo=lambda m: None)
    assert not (tmp_path / "back").exists()


@pytest.mark.parametrize("damage, message", [
    (lambda run: _drop_a_tap(run / "taps.txt"), "taps missing after tap 1"),
    (lambda run: _spoil_xz(run / "tap.restart.xz"), "tap.restart.xz is damaged"),
])
def test_a_carry_without_its_record_is_still_checked(tmp_path, damage, message):
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    for run in ("a", "b"):
        (carry / run / "record.json").unlink()
    damage(carry / "b")
    with pytest.raises(CarryError, match=message):
        unpack(carry, tmp_path / "back", echo=lambda m: None, unrecorded=True)
    assert not (tmp_path / "back").exists()


def test_the_restart_inside_the_xz_must_be_the_one_fix_tap_recorded(tmp_path):
    from tapcell.dem.carry import CarryError, write_record
    carry = _two_run_carry(tmp_path)
    # fix tap's record of another restart file, the carry re-recorded around it
    (carry / "b" / "tap.restart.check").write_text("restart bytes 5 crc32 0badf00d tap 3\n")
    write_record(carry / "b", 3)
    with pytest.raises(CarryError, match="differs from fix tap's record of it"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_an_unpack_does_not_leave_another_runs_dump_to_append_to(tmp_path):
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    stale = tmp_path / "back" / "b"
    stale.mkdir(parents=True)
    (stale / "jammed.dump").write_text("ITEM: TIMESTEP\n0\n")
    with pytest.raises(CarryError, match="holds jammed.dump of another run"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)
    assert sorted(p.name for p in stale.iterdir()) == ["jammed.dump"]
    assert not (tmp_path / "back" / "a").exists()


def _with_fix_taps_record(run, taps):
    """fix tap's record of the run's restart file (its size and CRC-32, computed here
    with zlib as fix tap computes it in C++: restart_record.cpp)."""
    import zlib
    data = (run / "tap.restart").read_bytes()
    (run / "tap.restart.check").write_text(
        f"restart bytes {len(data)} crc32 {zlib.crc32(data):08x} tap {taps}\n")
    return run


def test_fix_taps_record_of_the_restart_is_read_and_held_against_the_file(tmp_path):
    from tapcell.dem.carry import read_restart_record, restart_damage
    run = _with_fix_taps_record(_packable_run(tmp_path / "run", 2), 2)
    assert restart_damage(run) == ""
    held = read_restart_record(run / "tap.restart.check")
    assert held["bytes"] == (run / "tap.restart").stat().st_size and held["tap"] == "2"
    for bad in ("restart bytes 12 crc32 0badf00d", "checks bytes 12 crc32 0badf00d tap 2",
                "stored bytes 12 crc32 0badf00d tap 2",
                "restart bytes 12 crc32 0badf00d tap 2 more",
                "restart bytes x2 crc32 0badf00d tap 2"):
        (tmp_path / "bad").write_text(bad + "\n")
        assert read_restart_record(tmp_path / "bad") is None
    # the same size, one byte changed: only the CRC tells
    data = bytearray((run / "tap.restart").read_bytes())
    data[100] ^= 0x01
    (run / "tap.restart").write_bytes(bytes(data))
    assert "is damaged" in restart_damage(run)


def test_a_carry_keeps_fix_taps_record_and_unpacks_against_it(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    _with_fix_taps_record(_packable_run(runs / "a", 3), 3)
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    assert unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None) == {"a": 3}
    assert (tmp_path / "back" / "a" / "tap.restart").read_bytes() == \
        (runs / "a" / "tap.restart").read_bytes()


def test_a_record_of_another_restart_file_is_refused(tmp_path):
    import json
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    record = json.loads((carry / "b" / "record.json").read_text())
    record["restart"]["crc32"] = "0badf00d"       # every file as recorded, the restart not
    (carry / "b" / "record.json").write_text(json.dumps(record))
    with pytest.raises(CarryError, match="holds another restart file than the carry's record"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_a_carry_is_replaced_by_a_later_state_of_its_run_only(tmp_path):
    from tapcell.dem.carry import CarryError
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    run = _packable_run(runs / "a", 3)
    pack(runs, carry, echo=lambda m: None)
    pack(runs, carry, echo=lambda m: None)                # the same state again: fine
    table = (run / "taps.txt").read_text().splitlines()
    (run / "taps.txt").write_text("\n".join(table[:-1]) + "\n")   # a stale copy: 2 taps
    with pytest.raises(CarryError, match=r"holds 3 taps, .* only 2: not replaced"):
        pack(runs, carry, echo=lambda m: None)
    (run / "taps.txt").write_text("\n".join(table) + "\n")
    (run / "cell.txt").write_text("cell coupled delta1 0.25 delta2 0.35 dp 0.002 length 23\n")
    with pytest.raises(CarryError, match=r"is the carry of another run \(its cell.txt differs "
                                         r"from .*cell.txt\): not replaced"):
        pack(runs, carry, echo=lambda m: None)


def test_a_pack_mends_a_pack_killed_between_its_renames_before_it_packs(tmp_path):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "r", 2)
    pack(runs, carry, echo=lambda m: None)
    (carry / "r").rename(carry / ".r.replaced")         # killed between the two renames
    said = []
    assert pack(runs, carry, echo=said.append) == {"r": 2}
    assert any("restored" in m for m in said)
    assert sorted(p.name for p in carry.iterdir()) == ["r"]


def test_a_pack_warns_of_a_restart_without_fix_taps_record_only(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    _packable_run(runs / "bare", 2)
    _with_fix_taps_record(_packable_run(runs / "checked", 2), 2)
    said = []
    pack(runs, tmp_path / "carry", echo=said.append)
    warnings = [m for m in said if "WARNING" in m]
    assert len(warnings) == 1 and "bare/tap.restart has no record" in warnings[0]


def test_a_carrys_record_gives_each_files_size_and_its_taps(tmp_path):
    import json
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    record = json.loads((carry / "b" / "record.json").read_text())
    for name, held in record["files"].items():
        assert held["bytes"] == (carry / "b" / name).stat().st_size
    record["taps"] = 2                                   # the table ends at 3
    (carry / "b" / "record.json").write_text(json.dumps(record))
    with pytest.raises(CarryError, match="taps.txt ends at tap 3, the carry's record at 2"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_a_carry_without_a_file_it_needs_names_it(tmp_path):
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    (carry / "b" / "rows.txt").unlink()
    with pytest.raises(CarryError, match=r"b: no rows.txt$"):
        unpack(carry, tmp_path / "back", echo=lambda m: None, unrecorded=True)


def test_a_run_whose_table_cannot_be_read_is_not_packed_and_nothing_is(tmp_path):
    from tapcell.dem.carry import CarryError
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "a", 2)
    b = _packable_run(runs / "b", 2)
    lines = (b / "taps.txt").read_text().splitlines(keepends=True)
    (b / "taps.txt").write_text("".join(l for l in lines if not l.startswith("# layout")))
    with pytest.raises(CarryError, match=r"b cannot be read \(.*no '# layout c_cg:' line.*\): "
                                         "nothing was packed"):
        pack(runs, carry, echo=lambda m: None)
    assert not carry.exists()


@pytest.mark.parametrize("flip", range(6))
def test_a_restart_changed_in_any_byte_is_damaged_whichever_way_its_crc_moves(tmp_path, flip):
    # a CRC or size that is merely different, larger or smaller, is damage
    import zlib
    from tapcell.dem.carry import restart_damage
    run = _with_fix_taps_record(_packable_run(tmp_path / "run", 2), 2)
    data = bytearray((run / "tap.restart").read_bytes())
    crc = zlib.crc32(data)
    data[37 * flip + 5] ^= 0x10
    assert zlib.crc32(data) != crc
    (run / "tap.restart").write_bytes(bytes(data))
    assert "is damaged" in restart_damage(run)


@pytest.mark.parametrize("held", ["restart bytes 1 crc32 00000000 tap 2",
                                  "restart bytes 99999999 crc32 ffffffff tap 2"])
def test_a_record_of_a_smaller_or_larger_restart_is_damage(tmp_path, held):
    from tapcell.dem.carry import restart_damage
    run = _packable_run(tmp_path / "run", 2)
    (run / "tap.restart.check").write_text(held + "\n")
    assert "is damaged" in restart_damage(run)


@pytest.mark.parametrize("taps_held", [2, 4])
def test_a_record_of_fewer_or_more_taps_than_the_table_is_refused(tmp_path, taps_held):
    import json
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    record = json.loads((carry / "b" / "record.json").read_text())
    record["taps"] = taps_held                            # the table ends at 3
    (carry / "b" / "record.json").write_text(json.dumps(record))
    with pytest.raises(CarryError, match=f"ends at tap 3, the carry's record at {taps_held}"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_a_carry_of_many_taps_unpacks(tmp_path):
    runs = tmp_path / "runs"
    runs.mkdir()
    _packable_run(runs / "a", 300)
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    assert unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None) == {"a": 300}


@pytest.mark.parametrize("other", ["cell coupled delta1 0.1 delta2 0.3 dp 0.002 length 23\n",
                                   "cell coupled delta1 0.3 delta2 0.4 dp 0.002 length 23\n"])
def test_a_carry_of_another_cell_either_way_is_not_replaced(tmp_path, other):
    from tapcell.dem.carry import CarryError
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    run = _packable_run(runs / "a", 3)
    pack(runs, carry, echo=lambda m: None)
    (run / "cell.txt").write_text(other)
    with pytest.raises(CarryError, match="is the carry of another run"):
        pack(runs, carry, echo=lambda m: None)


@pytest.mark.parametrize("held", ["restart bytes 5 crc32 0badf00d tap 3",
                                  "restart bytes 99999999 crc32 ffffffff tap 3"])
def test_fix_taps_record_of_a_smaller_or_larger_restart_than_the_carrys_is_refused(tmp_path, held):
    from tapcell.dem.carry import CarryError, write_record
    carry = _two_run_carry(tmp_path)
    (carry / "b" / "tap.restart.check").write_text(held + "\n")
    write_record(carry / "b", 3)
    with pytest.raises(CarryError, match="differs from fix tap's record of it"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_files_beside_a_carry_that_its_record_lacks_are_named_first_by_name(tmp_path):
    from tapcell.dem.carry import CarryError, check_carried_run
    carry = _two_run_carry(tmp_path)
    for name in ("zz.txt", "aa.txt"):
        (carry / "b" / name).write_text("x")
    with pytest.raises(CarryError, match="aa.txt is not in the carry's record"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)
    (carry / "b" / "aa.txt").unlink()
    with pytest.raises(CarryError, match="zz.txt is not in the carry's record"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)
    (carry / "b" / "zz.txt").unlink()
    (carry / "b" / "record.json").unlink()
    with pytest.raises(CarryError, match="no record.json"):
        check_carried_run(carry / "b")              # a record is asked for unless told


@pytest.mark.parametrize("name", ["tap.restart.previous", "wall.stl"])
def test_an_unpack_refuses_another_runs_file_whatever_its_name(tmp_path, name):
    """Names sorting after status.json are no statuses either."""
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    (tmp_path / "back" / "b").mkdir(parents=True)
    (tmp_path / "back" / "b" / name).write_text("x")
    with pytest.raises(CarryError, match=f"holds {name} of another run"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_an_unpack_names_the_first_of_another_runs_files(tmp_path):
    from tapcell.dem.carry import CarryError
    carry = _two_run_carry(tmp_path)
    stale = tmp_path / "back" / "b"
    stale.mkdir(parents=True)
    for name in ("log.liggghts", "jammed.dump"):
        (stale / name).write_text("x")
    with pytest.raises(CarryError, match="holds jammed.dump of another run"):
        unpack(carry, tmp_path / "back", echo=lambda m: None)


def test_a_whole_study_is_unpacked_by_cell_as_the_workflow_lays_it_out(tmp_path, capsys):
    """tapcell carry unpack --study STUDY --out OUT: every CELL/seedP of the study's carry
    into OUT/runs/CELL/seedP; made again, what is there already is left alone."""
    from tapcell.cli import main
    for cell in ("coupled_0.2_0.3", "coupled_0.25_0.35"):
        (tmp_path / "runs" / cell).mkdir(parents=True)
        _packable_run(tmp_path / "runs" / cell / "seed1", 3)
        assert pack(tmp_path / "runs" / cell, tmp_path / "study" / cell,
                    echo=lambda m: None) == {"seed1": 3}
    assert main(["carry", "unpack", "--study", str(tmp_path / "study"), "--out",
                 str(tmp_path / "out"), "--json"]) == 0
    import json
    out = json.loads(capsys.readouterr().out)
    assert out["taps"] == {"coupled_0.2_0.3/seed1": 3, "coupled_0.25_0.35/seed1": 3}
    assert (tmp_path / "out" / "runs" / "coupled_0.2_0.3" / "seed1" / "tap.restart").exists()
    assert main(["carry", "unpack", "--study", str(tmp_path / "study"), "--out",
                 str(tmp_path / "out"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["taps"] == {}
    assert main(["carry", "unpack", "--study", str(tmp_path / "nothing"), "--out", "x"]) == 2
    assert "--study: no folder" in capsys.readouterr().err
    assert main(["carry", "pack", "--study", str(tmp_path / "study"), "--out", "x"]) == 2
    assert "--study is for unpack" in capsys.readouterr().err
    assert main(["carry", "unpack", "--carry", "x"]) == 2
    assert "give --dir and --carry" in capsys.readouterr().err


def test_a_pack_leaves_another_runs_replacement_under_way_alone(tmp_path):
    """Two runs of a cell pack into one carry folder at the same time: while run a's
    carry is set aside (.a.replaced, between replace_folder's two renames), packing run
    b must not give it its name back, which would make a's second rename fail."""
    from tapcell.dem.carry import pack_runs
    carry = _two_run_carry(tmp_path)
    os.rename(carry / "a", carry / ".a.replaced")
    pack_runs([tmp_path / "runs" / "b"], carry, echo=lambda m: None)
    assert (carry / ".a.replaced").is_dir() and not (carry / "a").exists()
    # a's own pack mends its own name (a replacement that was killed half way)
    pack_runs([tmp_path / "runs" / "a"], carry, echo=lambda m: None)
    assert (carry / "a" / "taps.txt").exists() and not (carry / ".a.replaced").exists()


def test_stage_statuses_travel_with_the_carry_in_stage_order(tmp_path, monkeypatch):
    """A run's status_S<taps>.json and status.json are carried when they are statuses of
    the carried taps (a later or unreadable one is left out, and said so) and come
    back with their times in stage order, the run's status last: Snakemake takes an
    output older than its input for out of date."""
    import json
    from tapcell.dem.carry import pack_runs
    (tmp_path / "runs").mkdir()
    run = _packable_run(tmp_path / "runs" / "seed1", 3)
    for name, done in (("status_S10.json", 10), ("status_S1.json", 1), ("status_S3.json", 3),
                       ("status.json", 3)):
        (run / name).write_text(json.dumps({"status": "ok", "taps_done": done}))
    (run / "status_S2.json").write_text("{not json")
    said = []
    pack_runs([run], tmp_path / "carry", echo=said.append)
    carried = tmp_path / "carry" / "seed1"
    assert sorted(p.name for p in carried.glob("status*")) == [
        "status.json", "status_S1.json", "status_S3.json"]
    # exactly the two that are no statuses of the carried taps are named, no other file
    left_out = sorted(m.split()[1].rsplit("/", 1)[-1] for m in said if "left out" in m)
    assert left_out == ["status_S10.json", "status_S2.json"]
    assert "status_S3.json" in json.loads((carried / "record.json").read_text())["files"]
    import tapcell.dem.carry as carry_module
    clock = 1_766_000_000_123_456_789           # ns: the unpack's clock, held still
    monkeypatch.setattr(carry_module.time, "time_ns", lambda: clock)
    unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None)
    back = tmp_path / "back" / "seed1"
    # a millisecond apart in stage order, the last a millisecond before the clock: none
    # in the future, and apart in st_mtime, the float Snakemake reads
    times = [(back / n).stat().st_mtime_ns
             for n in ("status_S1.json", "status_S3.json", "status.json")]
    assert times == [clock - 3_000_000, clock - 2_000_000, clock - 1_000_000]
    floats = [(back / n).stat().st_mtime for n in ("status_S1.json", "status_S3.json",
                                                    "status.json")]
    assert floats[0] < floats[1] < floats[2] < clock / 1e9
    # a status file in a folder being unpacked is the unpack's own, not another run's
    (back / "taps.txt").unlink()
    unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None)
    assert (back / "taps.txt").exists()
