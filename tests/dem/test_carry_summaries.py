"""tapcell carry takes a run's small summary files (the timestep study's largest
overlaps) along when they are there, and writes none when they are not; the restart
file's record travels with it, and a damaged restart file is not packed."""

import shutil

import pytest

from tapcell.dem.carry import RESTART_RECORD, CarryError, pack, restart_damage, unpack

SUMMARY = "overlap_max.txt"


def test_summaries_travel_with_the_carry(pure_run, tmp_path):
    runs = tmp_path / "runs"
    with_summary = runs / "with"
    shutil.copytree(pure_run, with_summary)
    shutil.copytree(pure_run, runs / "without")
    (with_summary / SUMMARY).write_text("# largest overlap (d_p)\n0.03 0.017 0.016 0.018\n")
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    assert (tmp_path / "carry" / "with" / SUMMARY).exists()
    assert not (tmp_path / "carry" / "without" / SUMMARY).exists()
    unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None)
    assert (tmp_path / "back" / "with" / SUMMARY).read_text() == \
        (with_summary / SUMMARY).read_text()
    assert not (tmp_path / "back" / "without" / SUMMARY).exists()


def test_a_carry_is_not_replaced_by_fewer_taps_or_another_run(pure_run, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(pure_run, runs / "r")
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    pack(runs, tmp_path / "carry", echo=lambda m: None)        # the same state again: fine
    carried = (tmp_path / "carry" / "r" / "taps.txt").read_text()
    # A stale copy of the run with two taps only (a forgotten resume) ...
    table = (runs / "r" / "taps.txt").read_text().splitlines()
    kept = [l for l in table if not l[:1].isdigit() or int(l.split()[0]) <= 2]
    (runs / "r" / "taps.txt").write_text("\n".join(kept) + "\n")
    with pytest.raises(CarryError, match="holds 4 taps, .* only 2: not replaced"):
        pack(runs, tmp_path / "carry", echo=lambda m: None)
    # ... or another run (another seed) in a folder of the same name.
    (runs / "r" / "taps.txt").write_text("\n".join(table) + "\n")
    cell = (runs / "r" / "cell.txt").read_text()
    (runs / "r" / "cell.txt").write_text(cell.replace("seed 15485863", "seed 32452843"))
    with pytest.raises(CarryError, match="carry of another run"):
        pack(runs, tmp_path / "carry", echo=lambda m: None)
    assert (tmp_path / "carry" / "r" / "taps.txt").read_text() == carried


def test_the_restart_record_travels_and_a_damaged_restart_stays(pure_run, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(pure_run, runs / "r")
    assert (runs / "r" / RESTART_RECORD).exists()
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None)
    assert (tmp_path / "back" / "r" / RESTART_RECORD).read_text() == \
        (runs / "r" / RESTART_RECORD).read_text()
    assert restart_damage(tmp_path / "back" / "r") == ""
    restart = runs / "r" / "tap.restart"
    restart.write_bytes(restart.read_bytes()[:-100])
    with pytest.raises(CarryError, match="tap.restart is damaged: .* after tap 4: not packed"):
        pack(runs, tmp_path / "carry2", echo=lambda m: None)
    assert not (tmp_path / "carry2").exists()
