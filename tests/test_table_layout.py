"""scripts/table_layout.py: a table written without its compute's layout line gains the
line of the decks' compute (the one lmp writes: tests/dem/test_configgroups.py), its
rows unchanged; a carry's record follows, so that it still unpacks; a running run and
a table that is no configgroups vector are refused."""

import numpy as np
import pytest

from tapcell.dem.carry import pack, unpack, write_record
from tapcell.dem.runfolder import RunFolder
from tapcell.files import DEM_LOCK, hold_lock
from test_carry import _packable_run
from tests.conftest import load_script

table_layout = load_script("table_layout")


def _without_layout(run):
    table = run / "taps.txt"
    lines = table.read_text().splitlines(keepends=True)
    table.write_text("".join(line for line in lines if not line.startswith("# layout")))
    return table.read_text()


def test_a_run_gains_the_line_and_reads_again_with_its_rows_unchanged(tmp_path, capsys):
    run = _packable_run(tmp_path / "run", 3)
    before = _without_layout(run)
    assert table_layout.main([str(tmp_path)]) == 0
    after = (run / "taps.txt").read_text()
    assert [line for line in after.splitlines() if not line.startswith("# layout")] == \
        before.splitlines()
    layout = RunFolder(run).table.layout("cg")
    assert (layout.stripes, layout.ranges) == (9, 2)       # the halves, from its width
    np.testing.assert_allclose(RunFolder(run).stats["range_rho"][1][:, 0], 0.2)
    assert "gained its layout line" in capsys.readouterr().out
    table_layout.main([str(tmp_path)])                     # once only
    assert (run / "taps.txt").read_text() == after
    assert "has its layout line" in capsys.readouterr().out


def test_a_carry_keeps_a_record_that_unpacks(tmp_path):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "a", 2)
    pack(runs, carry, echo=lambda m: None)
    _without_layout(carry / "a")                # a carry whose table has no layout line:
    write_record(carry / "a", 2)                # ... its record made with that table
    table_layout.main([str(carry)])
    assert unpack(carry, tmp_path / "back", echo=lambda m: None) == {"a": 2}
    assert RunFolder(tmp_path / "back" / "a").table.layout("cg").ranges == 2


def test_a_damaged_carry_is_not_blessed_with_a_new_record(tmp_path):
    runs, carry = tmp_path / "runs", tmp_path / "carry"
    runs.mkdir()
    _packable_run(runs / "a", 2)
    pack(runs, carry, echo=lambda m: None)
    text = _without_layout(carry / "a")         # changed after its record was made
    record = (carry / "a" / "record.json").read_text()
    with pytest.raises(SystemExit, match="differs from the carry's record.*nothing was changed"):
        table_layout.main([str(carry)])
    assert (carry / "a" / "taps.txt").read_text() == text
    assert (carry / "a" / "record.json").read_text() == record


def test_a_running_run_and_a_foreign_table_are_refused(tmp_path):
    run = _packable_run(tmp_path / "run", 2)
    text = _without_layout(run)
    with hold_lock(run / DEM_LOCK, "tapcell dem, pid 4242 on host"):
        with pytest.raises(SystemExit, match="still running .*nothing was changed"):
            table_layout.main([str(run)])
    assert (run / "taps.txt").read_text() == text
    with pytest.raises(SystemExit, match="no configgroups vector of 5 stripes"):
        table_layout.main([str(run), "--stripes", "5"])
    assert (run / "taps.txt").read_text() == text
