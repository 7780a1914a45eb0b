"""tapcell carry takes a run's small summary files (the timestep study's largest
overlaps) along when they are there, and writes none when they are not."""

import shutil

from tapcell.carry import OPTIONAL, pack, unpack


def test_summaries_travel_with_the_carry(pure_run, tmp_path):
    runs = tmp_path / "runs"
    with_summary = runs / "with"
    shutil.copytree(pure_run, with_summary)
    shutil.copytree(pure_run, runs / "without")
    (with_summary / OPTIONAL[0]).write_text("# largest overlap (d_p)\n0.03 0.017 0.016 0.018\n")
    pack(runs, tmp_path / "carry", echo=lambda m: None)
    assert (tmp_path / "carry" / "with" / OPTIONAL[0]).exists()
    assert not (tmp_path / "carry" / "without" / OPTIONAL[0]).exists()
    unpack(tmp_path / "carry", tmp_path / "back", echo=lambda m: None)
    assert (tmp_path / "back" / "with" / OPTIONAL[0]).read_text() == \
        (with_summary / OPTIONAL[0]).read_text()
    assert not (tmp_path / "back" / "without" / OPTIONAL[0]).exists()


def test_a_carry_is_not_replaced_by_fewer_taps_or_another_run(pure_run, tmp_path):
    import pytest
    from tapcell.carry import CarryError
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
