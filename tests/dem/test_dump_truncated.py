"""A dump whose last frame was cut off (a run killed while writing it) is read up to its
last complete frame, with a warning that says so."""

import pytest

from tapcell.dump import DumpWarning, read_jammed_states


@pytest.mark.parametrize("where", ["ITEM: ATOMS", "ITEM: NUMBER OF ATOMS"])
def test_an_incomplete_last_frame_is_a_warning(pure_run, tmp_path, where):
    text = (pure_run / "jammed.dump").read_text()
    frames = text.count("ITEM: TIMESTEP")
    cut = text.rfind(where) + len(where) + 200        # inside the last frame
    (tmp_path / "cut.dump").write_text(text[:cut])
    with pytest.warns(DumpWarning, match=f"1 incomplete frame.*{frames - 1} complete"):
        states = read_jammed_states(tmp_path / "cut.dump")
    assert len(states) == frames - 1


def test_a_complete_dump_reads_without_that_warning(pure_run, recwarn):
    read_jammed_states(pure_run / "jammed.dump")
    assert not [w for w in recwarn if issubclass(w.category, DumpWarning)]
