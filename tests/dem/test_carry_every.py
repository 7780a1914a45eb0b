"""tapcell dem --carry-every: the run goes in parts and is packed after each, so that a
kill (of tapcell dem and its lmp at once) loses no carried tap: the carry holds the
last part whole, unpacks, and the run goes on to its end, its carry with it."""

import json
import os
import signal
import subprocess
import sys
import time

from tapcell.dem.carry import check_carried_run, unpack
from tests.conftest import _lmp_executable, mpi_env

GRAINS = 690


def _rows(table):
    return [line for line in table.read_text().splitlines() if line[:1].isdigit()]


def test_a_killed_run_keeps_its_last_carry_and_goes_on(tmp_path):
    folder, carry = tmp_path / "runs" / "seed15485863", tmp_path / "carry"
    argv = [sys.executable, "-m", "tapcell.cli", "dem", "--cell", "pure_0.3", "--seed",
            "15485863", "--dir", str(folder), "--taps", "6", "--grains", str(GRAINS),
            "--lmp", _lmp_executable(), "--carry", str(carry), "--carry-every", "2"]
    record = carry / folder.name / "record.json"
    proc = subprocess.Popen(argv, start_new_session=True, env=mpi_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 600
        # killed while its second part runs: after the first carry, before the second
        while time.time() < deadline and proc.poll() is None:
            if record.exists() and json.loads(record.read_text())["taps"] in (2, 4) and \
                    len(_rows(folder / "taps.txt")) >= 4:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read()
        os.killpg(proc.pid, signal.SIGKILL)           # tapcell dem and its lmp, no warning
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stderr.close()
    # (2; or 4, should the second part have ended in the moment before the kill)
    carried = check_carried_run(carry / folder.name)
    assert carried in (2, 4)
    back = tmp_path / "back"
    assert unpack(carry, back, echo=lambda m: None) == {folder.name: carried}

    # The killed run resumes to its end (the same command), and its carry follows.
    done = subprocess.run(argv, env=mpi_env(), capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "action: resumed" in done.stdout
    assert check_carried_run(carry / folder.name) == 6
    # The carried taps are the run's own: the resumed run repeats none and changes none.
    assert _rows(back / folder.name / "taps.txt") == _rows(folder / "taps.txt")[:carried + 1]
