"""A damaged restart file is named before LIGGGHTS reads it: fix tap records the size
and CRC-32 of every restart file it writes and keeps the one before it; a resume from a
truncated or corrupted file ends with an ERROR that names it and offers the previous
one, and the resume from that one gives every tap once in table and dump."""

import os
import zlib

import pytest

from tapcell.dem.taptable import read_tap_table

SMALL = 276   # 4 rows of 69 grains


def frame_steps(dump):
    lines = dump.read_text().splitlines()
    return [int(lines[k + 1]) for k, line in enumerate(lines) if line == "ITEM: TIMESTEP"]


@pytest.fixture(scope="module")
def run(lmp, repo, tmp_path_factory):
    here = tmp_path_factory.mktemp("restart_damage")
    out = here / "run"
    variables = {"ngrains": SMALL, "energy": 1, "taps": 3, "restart_every": 1, "out": out}
    code, output = lmp(repo / "inputs" / "tap_pure.in", variables, cwd=here)
    assert code == 0, output[-3000:]
    # The deck writes into its run folder only (LIGGGHTS' `shell mkdir -p` made "-p").
    assert [p.name for p in here.iterdir()] == ["run"]
    return out, variables


def test_each_restart_has_its_record_and_a_previous_one(run):
    out, _ = run
    restart = out / "tap.restart"
    record = (out / "tap.restart.check").read_text().split()
    data = restart.read_bytes()
    assert record == ["restart", "bytes", str(len(data)), "crc32",
                      f"{zlib.crc32(data):08x}", "tap", "3"]
    previous = (out / "tap.restart.previous.check").read_text().split()
    assert previous[-1] == "2"
    assert int(previous[2]) == (out / "tap.restart.previous").stat().st_size
    assert not list(out.glob("*.partial*"))


@pytest.mark.parametrize("damage", ["truncate", "flip a byte"])
def test_a_damaged_restart_is_named_and_the_previous_one_resumes(lmp, repo, run, tmp_path,
                                                                 damage):
    source, variables = run
    out = tmp_path / "run"
    out.mkdir()
    for f in source.iterdir():
        (out / f.name).write_bytes(f.read_bytes())
    restart = out / "tap.restart"
    data = bytearray(restart.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    else:
        data[len(data) // 2] ^= 0xFF
    restart.write_bytes(bytes(data))
    table_before = (out / "taps.txt").read_text()
    deck = repo / "inputs" / "tap_pure.in"
    variables = {**variables, "out": out, "taps": 4, "resume": 1}
    code, output = lmp(deck, variables)
    assert code != 0
    error = next(l for l in output.splitlines() if l.startswith("ERROR"))
    assert f"restart file {restart} is damaged" in error, error
    assert "after tap 3" in error
    assert f"-var restart_from {out}/tap.restart.previous" in error
    assert "Invalid flag" not in output and "Did not assign" not in output
    assert (out / "taps.txt").read_text() == table_before   # nothing was written
    # The advice works: taps 0..4 once each, one dump frame per row.
    code, output = lmp(deck, {**variables, "restart_from": out / "tap.restart.previous"})
    assert code == 0, output[-3000:]
    table = read_tap_table(out / "taps.txt")
    assert list(table["tap"]) == list(range(5))
    assert frame_steps(out / "jammed.dump") == [int(s) for s in table["step"]]
    # Restarts are whole again, with their records.
    assert (out / "tap.restart.check").read_text().split()[-1] == "4"
