"""A dump whose last frame was cut off (a run killed while writing it) is read up to its
last complete frame, with a warning that says so."""

import pytest

from tapcell.dem.dump import DumpWarning, read_jammed_states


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


def _classify_cut(dump, cut_at, tmp_path):
    """tapcell classify on the dump cut at cut_at(text)."""
    import subprocess
    import sys
    text = dump.read_text()
    (tmp_path / "cut.dump").write_text(text[:cut_at(text)])
    return subprocess.run([sys.executable, "-m", "tapcell.cli", "classify",
                           str(tmp_path / "cut.dump")], capture_output=True, text=True)


def test_classify_warns_too(pure_run, tmp_path):
    proc = _classify_cut(pure_run / "jammed.dump",
                         lambda text: text.rfind("ITEM: ATOMS") + 300, tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "1 incomplete frame(s) at the end" in proc.stderr


def test_a_dump_cut_inside_its_first_frame_is_named_not_a_traceback(pure_run, tmp_path):
    # MDAnalysis reads the topology from the first frame: an IndexError of its own.
    proc = _classify_cut(pure_run / "jammed.dump",
                         lambda text: text.find("ITEM: ATOMS") + 400, tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert "cut.dump: its first frame is incomplete" in proc.stderr
