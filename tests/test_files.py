"""write_text_atomic: a failed write (a full disk) keeps the old file whole and leaves
nothing behind; a good one replaces it with the file's mode kept."""

import errno
import os

import pytest

from tapcell.files import write_text_atomic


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
