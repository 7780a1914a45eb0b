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
