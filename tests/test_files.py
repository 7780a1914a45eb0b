"""write_text_atomic: a failed write (a full disk) keeps the old file whole and leaves
nothing behind; a good one replaces it with the file's mode kept.  replace_folder: a folder
takes another's place whole, and one stopped between its renames is mended."""

import errno
import os

import pytest

from tapcell.files import finish_replacing, replace_folder, save_figure, write_text_atomic


def test_a_write_replaces_the_file_and_keeps_its_mode(tmp_path):
    path = tmp_path / "status.json"
    write_text_atomic(path, "first\n")
    assert path.read_text() == "first\n"
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    path.chmod(0o640)
    write_text_atomic(path, "second ü\n")
    assert path.read_text(encoding="utf-8") == "second ü\n"
    assert path.stat().st_mode & 0o777 == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["status.json"]


def test_a_full_disk_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "stats.json"
    path.write_text("old, whole\n")

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        write_text_atomic(path, "new" * 1000)
    assert path.read_text() == "old, whole\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stats.json"]


def test_a_missing_folder_is_an_error_that_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such folder: '.*nowhere'"):
        write_text_atomic(tmp_path / "nowhere" / "x.json", "x")


def test_a_folder_replaces_another_whole_and_a_half_done_one_is_mended(tmp_path):
    old, new = tmp_path / "run", tmp_path / ".run.packing"
    old.mkdir()
    (old / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    replace_folder(new, old)
    assert (old / "a").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]
    # killed after the first rename: the old one gets its name back ...
    (old).rename(tmp_path / ".run.replaced")
    said = []
    finish_replacing(tmp_path, echo=said.append)
    assert (old / "a").read_text() == "new" and len(said) == 1
    # ... and after the second: the one set aside is removed, the new one stays
    (tmp_path / ".run.replaced").mkdir()
    (tmp_path / ".run.replaced" / "a").write_text("older")
    finish_replacing(tmp_path, echo=said.append)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"] and len(said) == 1
    assert (old / "a").read_text() == "new"


def test_a_figure_is_saved_in_its_suffix_format_or_not_at_all(tmp_path, monkeypatch):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "f.png")
    save_figure(fig, tmp_path / "f.svg")
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (tmp_path / "f.svg").read_bytes()[:400]
    before = (tmp_path / "f.png").read_bytes()
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, "No space left on device")))
    ax.plot([0, 1], [0, 1])
    with pytest.raises(OSError, match="No space left"):
        save_figure(fig, tmp_path / "f.png")
    plt.close(fig)
    assert (tmp_path / "f.png").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png", "f.svg"]


def test_number_rows_counts_each_line_and_never_rechunks():
    import numpy as np
    from tapcell.files import number_rows
    assert number_rows([["0", "1.5"], ["1", "2"]], 2).tolist() == [[0.0, 1.5], [1.0, 2.0]]
    assert number_rows([], 3).shape == (0, 3)
    with pytest.raises(ValueError, match="the line '1' has 1 words"):
        number_rows([["0"], ["1"]][1:], 2)
    with pytest.raises(ValueError, match="the line '0' has 1 words"):
        number_rows([["0"], ["1"], ["2"], ["3"]], 2)        # four numbers, never two rows
    with pytest.raises(ValueError, match="a word is not a number"):
        number_rows([["0", "x"]], 2)
    assert isinstance(number_rows([["1", "2"]], 2), np.ndarray)
