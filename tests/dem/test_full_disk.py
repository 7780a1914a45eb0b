"""A run on a disk that fills up (a 900 kB tmpfs) ends with an ERROR that names the
file, keeps its last good restart file, and resumes from it in a roomier folder: every
tap once in the table and one dump frame per jammed state."""

import os
import shutil
import subprocess

import pytest

from tapcell.dem.taptable import read_tap_table

SMALL = 690


@pytest.fixture
def small_disk(tmp_path):
    mount = tmp_path / "small"
    mount.mkdir()
    if os.getuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=900k", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.strip()}")
    yield mount
    subprocess.run(["umount", str(mount)], check=True)


def frame_steps(dump):
    lines = dump.read_text().splitlines()
    return [int(lines[k + 1]) for k, line in enumerate(lines) if line == "ITEM: TIMESTEP"]


def test_a_full_disk_ends_the_run_and_keeps_the_last_restart(lmp, repo, small_disk, tmp_path):
    run = small_disk / "run"
    deck = repo / "inputs" / "tap_pure.in"
    variables = {"ngrains": SMALL, "energy": 1, "taps": 6, "restart_every": 1, "out": run}
    code, output = lmp(deck, variables)
    assert code != 0
    error = next(l for l in output.splitlines() if l.startswith("ERROR"))
    # Which write finds the disk full first depends on the sizes: the restart file's or
    # the check after the tap's table row and dump frame.
    assert ("no space left on the device?" in error or "is full after tap" in error), error
    assert str(run) in error
    assert "is kept" in error
    done = read_tap_table(run / "taps.txt")["tap"]
    assert 1 <= done.max() < 6
    # The restart file is whole: the run goes on from it elsewhere.
    roomy = tmp_path / "roomy"
    shutil.copytree(run, roomy)
    code, output = lmp(deck, {**variables, "out": roomy, "resume": 1})
    assert code == 0, output[-3000:]
    table = read_tap_table(roomy / "taps.txt")
    assert list(table["tap"]) == list(range(7))
    assert frame_steps(roomy / "jammed.dump") == [int(s) for s in table["step"]]
