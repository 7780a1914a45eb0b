"""The Python run-folder guards of dem/runner.py, without lmp: a stand-in executable
records its command line and writes the table a finished run would have, so that
every branch of run_cell (start, resume, skip, the settled filling, the refusals) is
seen in the command it would run, or in the command it never runs."""

import json
import stat
import sys

import pytest

from tapcell.cli import main
from tapcell.dem.cell import Cell
from tapcell.dem.runner import RunError, run_cell

HEADER = "tap step time jammed steps height top ke_trans ke_rot wall"
STAND_IN = f"""#!{sys.executable}
# a stand-in lmp: records its arguments, then writes the rows of taps up to 'taps'
import sys
from pathlib import Path
args = sys.argv[1:]
var = {{args[i + 1]: args[i + 2] for i in range(len(args) - 2) if args[i] == "-var"}}
out = Path(var["out"])
with open(Path(__file__).parent / "calls.txt", "a") as calls:
    calls.write(" ".join(args) + "\\n")
table = out / "taps.txt"
rows = [l for l in table.read_text().splitlines()[1:]] if table.exists() else []
done = int(rows[-1].split()[0]) if rows and var["resume"] == "1" else -1
lines = ["{HEADER}"] + (rows if done >= 0 else [])
for tap in range(done + 1, int(var["taps"]) + 1):
    lines.append(f"{{tap}} {{100 * tap}} 0 1 10 70 71 0 0 1")
out.mkdir(parents=True, exist_ok=True)
# the deck's check_cell records the cell and what it was given
(out / "cell.txt").write_text("cell pure delta " + var["delta"] + "".join(
    f" {{k}} {{var[k]}}" for k in ("seed", "friction", "ngrains") if k in var) + "\\n")
table.write_text("\\n".join(lines) + "\\n")
(out / "tap.restart").write_text("restart")
"""


@pytest.fixture
def stand_in(tmp_path):
    exe = tmp_path / "bin" / "lmp"
    exe.parent.mkdir()
    exe.write_text(STAND_IN)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    decks = tmp_path / "decks"
    decks.mkdir()
    (decks / "tap_pure.in").write_text("# stand-in deck\n")
    calls = exe.parent / "calls.txt"

    def run(folder, taps=3, protocol=None):
        return run_cell(Cell.parse("pure_0.3"), folder, taps, protocol or {},
                        lmp=str(exe), decks=decks, echo=lambda m: None)

    def commands():
        return [line.split() for line in calls.read_text().splitlines()] \
            if calls.exists() else []
    return run, commands


def variables(command):
    return {command[i + 1]: command[i + 2] for i, w in enumerate(command) if w == "-var"}


def write_table(folder, taps, restart=True, last=None, cell="cell pure delta 0.3"):
    folder.mkdir(parents=True, exist_ok=True)
    if cell is not None:
        (folder / "cell.txt").write_text(cell + "\n")
    rows = [HEADER] + [f"{t} {100 * t} 0 1 10 70 71 0 0 1" for t in taps]
    if last is not None:
        rows.append(last)
    (folder / "taps.txt").write_text("\n".join(rows) + "\n")
    if restart:
        (folder / "tap.restart").write_text("restart")


def snapshot(folder):
    # the run's files; the lock files (.dem.lock, .run.lock) hold no data
    return {p.name: p.read_bytes() for p in folder.iterdir() if not p.name.endswith(".lock")}


def test_a_fresh_run_starts_without_overwrite(stand_in, tmp_path):
    run, commands = stand_in
    assert run(tmp_path / "run") == "ran"
    (command,) = commands()
    v = variables(command)
    assert v["resume"] == "0" and "overwrite" not in v and v["taps"] == "3"


def test_a_run_with_taps_and_its_restart_resumes(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1, 2])
    assert run(tmp_path / "run", taps=5) == "resumed"
    v = variables(commands()[0])
    assert v["resume"] == "1" and "overwrite" not in v


def test_a_finished_run_is_skipped(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1, 2, 3])
    assert run(tmp_path / "run") == "skipped" and commands() == []


@pytest.mark.parametrize("held, asked, field", [
    ("cell pure delta 0.2", {}, "delta 0.2, not 0.3"),
    ("cell coupled delta1 0.2 delta2 0.3", {}, "cell coupled, not pure"),
    ("cell pure delta 0.3 seed 10007", {"seed": 15485863}, "seed 10007, not 15485863"),
    ("cell pure delta 0.3 friction 0.1", {"friction": 0.2}, "friction 0.1, not 0.2")])
def test_a_finished_run_of_another_cell_seed_or_physics_is_an_error_not_a_skip(
        stand_in, tmp_path, held, asked, field):
    """tapcell dem on a folder whose run is done: the folder's cell.txt is compared with
    what was asked, field by field, before anything is skipped (or resumed)."""
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1, 2, 3], cell=held)
    with pytest.raises(RunError, match=field):
        run(tmp_path / "run", protocol=asked)
    write_table(tmp_path / "run", [0, 1], cell=held)           # a resume likewise
    with pytest.raises(RunError, match=field):
        run(tmp_path / "run", protocol=asked)
    assert commands() == []


def test_a_finished_run_without_its_cell_is_not_skipped(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1, 2, 3], cell=None)
    with pytest.raises(RunError, match="no cell.txt to check them against"):
        run(tmp_path / "run")


def test_a_deck_default_is_what_the_protocol_leaves_out(stand_in, tmp_path):
    """A run made at the deck's default seed is the run asked for without --seed, and
    another folder's seed is not."""
    run, commands = stand_in
    decks = tmp_path / "decks"
    (decks / "tap_pure.in").write_text("variable seed index 15485863   # prime\n")
    write_table(tmp_path / "run", [0, 1, 2, 3], cell="cell pure delta 0.3 seed 15485863")
    assert run(tmp_path / "run") == "skipped"
    write_table(tmp_path / "other", [0, 1, 2, 3], cell="cell pure delta 0.3 seed 32452843")
    with pytest.raises(RunError, match="seed 32452843, not 15485863"):
        run(tmp_path / "other")


def test_only_the_settled_filling_is_started_again(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0], restart=False)
    assert run(tmp_path / "run") == "ran"
    v = variables(commands()[0])
    assert v["resume"] == "0" and v["overwrite"] == "1"


@pytest.mark.parametrize("taps", [[0, 1, 2], [0, 1]])
def test_taps_without_a_restart_are_refused(stand_in, tmp_path, taps):
    run, commands = stand_in
    write_table(tmp_path / "run", taps, restart=False)
    before = snapshot(tmp_path / "run")
    with pytest.raises(RunError, match=f"has {taps[-1]} taps but no tap.restart"):
        run(tmp_path / "run")
    assert commands() == [] and snapshot(tmp_path / "run") == before


@pytest.mark.parametrize("taps, last, message", [
    ([0, 1, 2], "3 300 0 1", "4 values, header has 10"),            # a row cut short
    ([0, 1, 2], "3 300 0 1 10 70 71 0 0 x", "not a number"),
    ([0, 1, 2, 2], None, "taps repeated after tap 2"),               # two runs in one
    ([0, 1, 3], None, "taps missing after tap 1"),
])
def test_a_damaged_table_is_never_started_again(stand_in, tmp_path, taps, last, message):
    # A table that did not parse counted as 0 taps: the run was overwritten.
    run, commands = stand_in
    write_table(tmp_path / "run", taps, last=last)
    before = snapshot(tmp_path / "run")
    with pytest.raises(RunError, match=message):
        run(tmp_path / "run")
    assert commands() == [] and snapshot(tmp_path / "run") == before


def test_a_value_that_would_add_words_to_the_deck_is_refused(stand_in, tmp_path):
    run, commands = stand_in
    with pytest.raises(RunError, match="deck variable 'out' must be one word"):
        run(tmp_path / "a run")
    with pytest.raises(RunError, match="deck variable 'friction' must be one word"):
        run(tmp_path / "run", protocol={"friction": "0.1 overwrite 1"})
    assert commands() == []


def test_tapcell_dem_records_a_damaged_table_as_failed(tmp_path, capsys):
    folder = tmp_path / "run"
    write_table(folder, [0, 1, 2], last="3 300 0")
    status = tmp_path / "status.json"
    code = main(["dem", "--cell", "pure_0.3", "--dir", str(folder), "--taps", "5",
                 "--status", str(status), "--lmp", "/nonexistent/lmp"])
    assert code == 0
    record = json.loads(status.read_text())
    assert record["status"] == "failed" and "3 values, header has 10" in record["error"]
    assert record["taps_done"] is None


@pytest.mark.parametrize("pair, message", [
    (["friction", "0.1 overwrite 1"], "--var friction: deck variable 'friction' must be one word"),
    (["out;id", "1"], "is not an identifier"),
])
def test_tapcell_dem_refuses_a_deck_value_with_a_space(tmp_path, capsys, pair, message):
    code = main(["dem", "--cell", "pure_0.3", "--dir", str(tmp_path / "r"), "--taps", "1",
                 "--var", *pair])
    assert code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_a_second_tapcell_dem_on_a_running_folder_stops_at_once(stand_in, tmp_path, capsys):
    from tapcell.files import DEM_LOCK, hold_lock
    run, commands = stand_in
    folder = tmp_path / "run"
    folder.mkdir()
    status = tmp_path / "status.json"
    with hold_lock(folder / DEM_LOCK, "tapcell dem, pid 4242"):
        with pytest.raises(RunError, match=r"in use by another run \(tapcell dem, pid 4242\)"):
            run(folder)
        code = main(["dem", "--cell", "pure_0.3", "--dir", str(folder), "--taps", "1",
                     "--status", str(status)])
        assert code == 2 and "pid 4242" in capsys.readouterr().err
    assert commands() == [] and not status.exists()
    assert run(folder) == "ran"          # the lock went with its holder


def test_tapcell_dem_json_is_json_alone(stand_in, tmp_path, capsys):
    exe = tmp_path / "bin" / "lmp"
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    code = main(["dem", "--cell", "pure_0.3", "--dir", str(tmp_path / "r"), "--taps", "2",
                 "--lmp", str(exe), "--decks", str(tmp_path / "decks"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and json.loads(out)["status"] == "ok"
    assert "dem: pure_0.3: starting" in err


def test_a_killed_run_writes_no_status_and_resumes(stand_in, tmp_path, capsys):
    # killed first, lmp's end was recorded as a finished ("failed") status: the workflow
    # took the job as done and never resumed it
    run, commands = stand_in
    exe = tmp_path / "bin" / "lmp"
    exe.write_text(STAND_IN.replace('(out / "tap.restart").write_text("restart")',
                                    '(out / "tap.restart").write_text("restart")\n'
                                    'import os, signal\n'
                                    'if int(var["taps"]) > 2 and var["resume"] == "0":\n'
                                    '    os.kill(os.getpid(), signal.SIGKILL)'))
    folder, status = tmp_path / "run", tmp_path / "status.json"
    argv = ["dem", "--cell", "pure_0.3", "--dir", str(folder), "--taps", "4",
            "--lmp", str(exe), "--decks", str(tmp_path / "decks"), "--status", str(status)]
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    assert main(argv) == 2
    assert "was killed (signal 9) after 4 of 4 taps" in capsys.readouterr().err
    assert not status.exists()
    assert main(argv) == 0 and json.loads(status.read_text())["status"] == "ok"


def test_a_stopped_tapcell_dem_stops_its_lmp_and_writes_no_status(tmp_path):
    # SIGTERM to tapcell dem ended it and left lmp running as an orphan
    import os
    import signal
    import subprocess
    import time
    exe = tmp_path / "lmp"
    exe.write_text(f"#!{sys.executable}\nimport os, time\n"
                   f"open({str(tmp_path / 'lmp.pid')!r}, 'w').write(str(os.getpid()))\n"
                   "time.sleep(600)\n")
    exe.chmod(0o755)
    (tmp_path / "decks").mkdir()
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    status = tmp_path / "status.json"
    tapcell = subprocess.Popen(
        [sys.executable, "-c", "import sys; from tapcell.cli import main; sys.exit(main())",
         "dem", "--cell", "pure_0.3", "--dir", str(tmp_path / "run"), "--taps", "2",
         "--lmp", str(exe), "--decks", str(tmp_path / "decks"), "--status", str(status)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.time() + 60
        while not (tmp_path / "lmp.pid").exists() and time.time() < deadline:
            time.sleep(0.1)
        lmp_pid = int((tmp_path / "lmp.pid").read_text())
        tapcell.send_signal(signal.SIGTERM)
        _, err = tapcell.communicate(timeout=60)
        assert tapcell.returncode == 2 and "stopped by signal 15" in err, err
        assert not status.exists()
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                os.kill(lmp_pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            pytest.fail("lmp went on after tapcell dem was stopped")
    finally:
        # a failing run of this test (a mutant of the stopping code) leaves nothing behind
        try:
            os.killpg(tapcell.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def test_a_run_in_parts_ends_each_at_a_multiple_and_calls_back_between(stand_in, tmp_path):
    run, commands = stand_in
    exe = tmp_path / "bin" / "lmp"
    folder, seen = tmp_path / "run", []
    write_table(folder, [0, 1, 2, 3])                   # resumed after tap 3
    assert run_cell(Cell.parse("pure_0.3"), folder, 9, {}, lmp=str(exe),
                    decks=tmp_path / "decks", echo=lambda m: None, every=4,
                    after_every=seen.append) == "resumed"
    parts = [(variables(c)["taps"], variables(c)["resume"]) for c in commands()]
    assert parts == [("4", "1"), ("8", "1"), ("9", "1")]
    assert seen == [4, 8, 9]
    with pytest.raises(RunError, match="every must be a whole number of taps >= 1, got 0"):
        run_cell(Cell.parse("pure_0.3"), folder, 12, {}, lmp=str(exe),
                 decks=tmp_path / "decks", every=0)


def test_tapcell_dem_carry_options_go_together(tmp_path, capsys):
    base = ["dem", "--cell", "pure_0.3", "--dir", str(tmp_path / "r"), "--taps", "2"]
    assert main(base + ["--carry", str(tmp_path / "c")]) == 2
    assert "--carry and --carry-every go together" in capsys.readouterr().err
    assert main(base + ["--carry", str(tmp_path / "c"), "--carry-every", "0"]) == 2
    assert "--carry-every must be >= 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_a_carry_that_fails_writes_no_status_and_the_run_goes_on(stand_in, tmp_path, capsys):
    # the stand-in's table has no compute columns, so packing it fails: the run is whole
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    folder, status = tmp_path / "run", tmp_path / "status.json"
    code = main(["dem", "--cell", "pure_0.3", "--dir", str(folder), "--taps", "4",
                 "--lmp", str(tmp_path / "bin" / "lmp"), "--decks", str(tmp_path / "decks"),
                 "--carry", str(tmp_path / "carry"), "--carry-every", "2",
                 "--status", str(status)])
    err = capsys.readouterr().err
    assert code == 2 and "the run is intact and resumes from its restart file" in err
    assert not status.exists() and not (tmp_path / "carry" / "run").exists()


def test_lmp_reads_a_copy_of_its_deck_so_an_edit_meanwhile_cannot_reach_it(stand_in, tmp_path):
    # lmp reads its deck line by line while it runs: an edited deck (a checkout updated
    # under a running study) handed a run the rest of another file after its last tap
    exe = tmp_path / "bin" / "lmp"
    deck = tmp_path / "decks" / "tap_pure.in"
    deck.write_text("# the deck at the start\n")
    exe.write_text(STAND_IN.replace(
        'out.mkdir(parents=True, exist_ok=True)',
        'out.mkdir(parents=True, exist_ok=True)\n'
        'deck_in = Path(args[args.index("-in") + 1])\n'
        f'Path({str(deck)!r}).write_text("# edited while the run goes on\\n")\n'
        '(out / "read.txt").write_text(str(deck_in) + "\\n" + deck_in.read_text())'))
    folder = tmp_path / "run"
    run, _ = stand_in
    assert run(folder) == "ran"
    where, text = (folder / "read.txt").read_text().split("\n", 1)
    assert where == str(folder / ".deck.in") and text == "# the deck at the start\n"
    assert not (folder / ".deck.in").exists()            # removed when lmp ended
    assert f"# deck {deck}, copied to {folder / '.deck.in'}" in (folder / "screen.txt").read_text()


FAILING = f"""#!{sys.executable}
# a stand-in lmp that fails as a deck's check does: its ERROR line on stdout
import sys
print("LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)")
print("ERROR: check_cell: deck variable 'seed' must be a prime > 10000, got 4")
sys.stderr.write("mpi: the rank ended\\n")
sys.exit(1)
"""


def test_a_failing_check_names_the_decks_error_and_a_failing_run_its_log(stand_in, tmp_path):
    from tapcell.dem.runner import check_run
    exe = tmp_path / "bin" / "lmp"
    exe.write_text(FAILING)
    with pytest.raises(RunError, match=r"^pure_0.3: ERROR: check_cell: deck variable 'seed'"):
        check_run(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                  decks=tmp_path / "decks")
    run, _ = stand_in
    with pytest.raises(RunError, match=r"ended with code 1 after 0 of 3 taps; see "
                                       + str(tmp_path / "run" / "screen.txt")):
        run(tmp_path / "run")
    assert "ERROR: check_cell" in (tmp_path / "run" / "screen.txt").read_text()


def test_a_deck_value_that_is_neither_number_nor_word_is_named():
    from tapcell.dem.runner import check_deck_variable
    for value in ([1], {"a": 1}, None, True):
        with pytest.raises(ValueError, match="deck variable 'x' must be a number or a word"):
            check_deck_variable("x", value)
    assert check_deck_variable("x", 0.5) == "0.5"


def test_a_decks_defaults_are_its_index_variables(tmp_path):
    from tapcell.dem.runner import deck_defaults
    deck = tmp_path / "deck.in"
    deck.write_text("variable dt          index 2e-5       # timestep, s\n"
                    "variable fill index random\n"
                    "variable seed index 15485863#a prime\n"
                    "variable widths index 0.2 0.3      # a list: its first value\n"
                    "variable W equal (1+${delta})*${dp}\n"
                    "fix tap index 3 4                  # not a variable\n"
                    "# variable old index 1\n"
                    "variable short index\n"
                    "variable tag string pure         # not an index variable\n"
                    "velocity all index 1             # not a variable\n")
    assert deck_defaults(deck) == {"dt": "2e-5", "fill": "random", "seed": "15485863",
                                   "widths": "0.2"}


def test_mpi_runs_as_root_only_where_it_is_root(monkeypatch):
    from tapcell.dem import runner
    monkeypatch.delenv("OMPI_ALLOW_RUN_AS_ROOT", raising=False)
    monkeypatch.setattr(runner.os, "getuid", lambda: 0)
    assert runner._mpi_env()["OMPI_ALLOW_RUN_AS_ROOT"] == "1"
    monkeypatch.setattr(runner.os, "getuid", lambda: 1000)
    assert "OMPI_ALLOW_RUN_AS_ROOT" not in runner._mpi_env()


def test_a_run_in_parts_says_which_part_it_runs(stand_in, tmp_path):
    exe, said = tmp_path / "bin" / "lmp", []
    run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 5, {}, lmp=str(exe),
             decks=tmp_path / "decks", echo=said.append, every=3)
    assert said == ["pure_0.3: starting, 5 taps on 1 rank(s) (this part to tap 3)",
                    "pure_0.3: resuming after tap 3, 5 taps on 1 rank(s)"]


@pytest.mark.parametrize("signal_name", ["SIGHUP", "SIGTERM", "SIGKILL"])
def test_an_lmp_ended_by_any_signal_is_a_killed_run(stand_in, tmp_path, signal_name):
    from tapcell.dem.runner import RunKilled
    exe = tmp_path / "bin" / "lmp"
    # The default action first: a test run under nohup inherits SIGHUP ignored.
    default = ("" if signal_name == "SIGKILL"
               else f"signal.signal(signal.{signal_name}, signal.SIG_DFL)\n")
    exe.write_text(STAND_IN.replace('(out / "tap.restart").write_text("restart")',
                                    '(out / "tap.restart").write_text("restart")\n'
                                    'import os, signal\n' + default +
                                    f'os.kill(os.getpid(), signal.{signal_name})'))
    run, _ = stand_in
    with pytest.raises(RunKilled, match="was killed"):
        run(tmp_path / "run")


@pytest.mark.parametrize("output, error", [
    ("LIGGGHTS (3.8.0)\nSegmentation fault in the last line", "Segmentation fault in the last line"),
    ("LIGGGHTS (3.8.0)\nReading the deck\nSegmentation fault", "Segmentation fault"),
    ("", "the deck's check ended with code 3 and printed nothing"),
])
def test_a_check_that_fails_without_an_error_line_names_its_last_line(tmp_path, output, error):
    from tapcell.dem.runner import check_run
    exe = tmp_path / "lmp"
    exe.write_text(f"#!{sys.executable}\nimport sys\nsys.stdout.write({output!r})\nsys.exit(3)\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    (tmp_path / "decks").mkdir()
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    with pytest.raises(RunError) as raised:
        check_run(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                  decks=tmp_path / "decks")
    assert str(raised.value) == f"pure_0.3: {error}"


def test_the_progress_shows_lmps_tap_error_and_warning_lines_alone(stand_in, tmp_path):
    exe, said = tmp_path / "bin" / "lmp", []
    exe.write_text(STAND_IN.replace('out.mkdir(parents=True, exist_ok=True)',
                                    'out.mkdir(parents=True, exist_ok=True)\n'
                                    'print("Setting up run ...")\n'
                                    'print("fix tap: tap 1 of 2 jammed")\n'
                                    'print("WARNING: a warning")\n'
                                    'print("  Step Atoms")'))
    run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 2, {}, lmp=str(exe),
             decks=tmp_path / "decks", echo=said.append)
    assert said[1:] == ["pure_0.3: fix tap: tap 1 of 2 jammed", "pure_0.3: WARNING: a warning"]
    assert "Setting up run" in (tmp_path / "run" / "screen.txt").read_text()


def test_the_settled_filling_with_a_restart_beside_it_is_started_again(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0], restart=True)      # a restart of tap 0 alone
    assert run(tmp_path / "run") == "ran"
    v = variables(commands()[0])
    assert v["resume"] == "0" and v["overwrite"] == "1"


def test_a_run_beyond_its_taps_is_skipped_and_one_into_new_folders_starts(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1, 2, 3, 4, 5])
    assert run(tmp_path / "run", taps=3) == "skipped" and commands() == []
    assert run(tmp_path / "new" / "study" / "run", taps=2) == "ran"    # parents made


def test_a_run_of_many_taps_that_ends_at_them_is_done(stand_in, tmp_path):
    run, commands = stand_in
    assert run(tmp_path / "run", taps=300) == "ran"


def test_an_lmp_that_fails_after_its_last_tap_is_a_failed_run(stand_in, tmp_path):
    # the run's taps are all there, but lmp said ERROR after them (a deck edited meanwhile)
    exe = tmp_path / "bin" / "lmp"
    exe.write_text(STAND_IN + 'print("ERROR: Unknown command: 6] cpu")\nsys.exit(1)\n')
    run, _ = stand_in
    with pytest.raises(RunError, match="ended with code 1 after 3 of 3 taps"):
        run(tmp_path / "run")


def test_every_must_be_a_count_and_a_check_needs_its_deck(stand_in, tmp_path):
    from tapcell.dem.runner import check_run
    exe = tmp_path / "bin" / "lmp"
    with pytest.raises(RunError, match="every must be a whole number of taps >= 1, got True"):
        run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                 decks=tmp_path / "decks", every=True)
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunError, match="no deck .*empty/tap_pure.in"):
        check_run(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                  decks=tmp_path / "empty")


def test_a_check_runs_one_lmp_on_one_rank(stand_in, tmp_path):
    from tapcell.dem.runner import check_run
    _, commands = stand_in
    check_run(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(tmp_path / "bin" / "lmp"),
              decks=tmp_path / "decks")
    assert len(commands()) == 1 and variables(commands()[0])["check_only"] == "1"
    assert commands()[0][:2] == ["-log", "none"]


def test_the_checkout_commit_is_gits_or_unknown(tmp_path):
    import subprocess
    from tapcell.dem.runner import REPO, checkout_commit
    expected = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True).stdout.strip() or "unknown"
    assert checkout_commit() == expected
    assert checkout_commit(tmp_path) == "unknown"       # not a git checkout


def test_a_run_needs_its_deck(stand_in, tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunError, match="no deck .*empty/tap_pure.in \\(--decks\\)"):
        run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 3, {},
                 lmp=str(tmp_path / "bin" / "lmp"), decks=tmp_path / "empty")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("launcher, flag", [
    ("mpirun", "-np"), ("/usr/bin/mpiexec", "-np"), ("/opt/site/wrapped_mpirun", "-np"),
    ("srun", "-n"), ("/usr/bin/srun", "-n")])
def test_ranks_are_counted_with_the_launchers_own_flag(tmp_path, launcher, flag):
    from tapcell.dem.runner import dem_command
    cell = Cell.parse("pure_0.3")
    command = dem_command(cell, tmp_path, 3, {}, 2, False, "lmp", launcher, tmp_path)
    assert command[:4] == [launcher, flag, "2", "lmp"]
    assert dem_command(cell, tmp_path, 3, {}, 1, False, "lmp", launcher, tmp_path)[0] == "lmp"


@pytest.mark.parametrize("every", [1, 2.0, 4])
def test_every_whole_number_of_taps_from_one_goes(stand_in, tmp_path, every):
    run, commands = stand_in
    exe = tmp_path / "bin" / "lmp"
    assert run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 4, {}, lmp=str(exe),
                    decks=tmp_path / "decks", echo=lambda m: None, every=every) == "ran"
    ends = [variables(command)["taps"] for command in commands()]
    assert ends == [str(end) for end in range(int(every), 5, int(every))]


@pytest.mark.parametrize("every", [0, 2.5, -1.5])
def test_every_that_is_no_count_of_taps_is_refused(stand_in, tmp_path, every):
    with pytest.raises(RunError, match=f"every must be a whole number of taps >= 1, "
                                       f"got {every!r}"):
        run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 4, {},
                 lmp=str(tmp_path / "bin" / "lmp"), decks=tmp_path / "decks", every=every)


def test_a_run_of_one_tap_and_its_restart_resumes(stand_in, tmp_path):
    run, commands = stand_in
    write_table(tmp_path / "run", [0, 1])
    assert run(tmp_path / "run") == "resumed"
    assert variables(commands()[0])["resume"] == "1"


@pytest.mark.parametrize("signal_name, number", [("SIGHUP", 1), ("SIGKILL", 9)])
def test_a_check_whose_lmp_is_killed_fails(tmp_path, signal_name, number):
    from tapcell.dem.runner import check_run
    exe = tmp_path / "lmp"
    # the default action first: a test run under nohup inherits SIGHUP ignored
    default = ("" if signal_name == "SIGKILL"
               else f"signal.signal(signal.{signal_name}, signal.SIG_DFL)\n")
    exe.write_text(f"#!{sys.executable}\nimport os, signal\nprint('LIGGGHTS (3.8.0)')\n"
                   + default + f"os.kill(os.getpid(), signal.{signal_name})\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    (tmp_path / "decks").mkdir()
    (tmp_path / "decks" / "tap_pure.in").write_text("# stand-in\n")
    with pytest.raises(RunError, match=f"pure_0.3: the deck's check was killed "
                                       f"\\(signal {number}\\)"):
        check_run(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                  decks=tmp_path / "decks")


def _lmp_that_taps_and_waits(tmp_path, ignore_sigterm=False):
    """A stand-in lmp that says one tap, writes its process id and waits a minute."""
    exe = tmp_path / "bin" / "lmp"
    exe.write_text(f"#!{sys.executable}\nimport os, signal, sys, time\n"
                   + ("signal.signal(signal.SIGTERM, signal.SIG_IGN)\n" if ignore_sigterm
                      else "signal.signal(signal.SIGTERM, signal.SIG_DFL)\n")
                   + f"open({str(tmp_path / 'lmp.pid')!r}, 'w').write(str(os.getpid()))\n"
                   "print('fix tap: tap 1 jammed', flush=True)\ntime.sleep(60)\n")
    return exe


def _ended(pid, seconds=10.0):
    import os
    import time
    deadline = time.time() + seconds
    while time.time() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def test_a_run_stopped_twice_names_the_signal_that_stopped_it(stand_in, tmp_path):
    import os
    import signal
    from tapcell.dem.runner import RunKilled
    exe = _lmp_that_taps_and_waits(tmp_path)

    def echo(line):       # SIGTERM, then SIGINT, to this process while lmp runs
        if "fix tap: tap" in line:
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
    with pytest.raises(RunKilled, match="stopped by signal 15 after 0 of 3 taps"):
        run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                 decks=tmp_path / "decks", echo=echo)
    assert _ended(int((tmp_path / "lmp.pid").read_text()))


def test_a_stopped_lmp_that_does_not_end_is_killed_after_the_grace(stand_in, tmp_path,
                                                                    monkeypatch):
    # tapcell dem is stopped and then fails (here: its console is gone) while lmp,
    # which ignores SIGTERM, runs on: lmp is killed once STOP_GRACE has passed.
    import os
    import signal
    from tapcell.dem import runner
    monkeypatch.setattr(runner, "STOP_GRACE", 0.5)
    exe = _lmp_that_taps_and_waits(tmp_path, ignore_sigterm=True)

    def echo(line):
        if "fix tap: tap" in line:
            os.kill(os.getpid(), signal.SIGTERM)
            raise BrokenPipeError("the console is gone")
    with pytest.raises(BrokenPipeError, match="the console is gone"):
        run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp=str(exe),
                 decks=tmp_path / "decks", echo=echo)
    assert _ended(int((tmp_path / "lmp.pid").read_text()), seconds=2.0)


def test_a_stopped_lmp_has_the_real_grace_of_30_s_before_it_is_killed():
    """STOP_GRACE at its real value: once stopped, lmp is asked to end (SIGTERM), waited
    for 30 s, then killed.  The process is a stand-in that records what it is asked and
    never ends, so no 30 s are spent."""
    import os
    import signal
    import subprocess
    from tapcell.dem.runner import _stopping_with

    class NeverEnds:
        def __init__(self):
            self.calls = []

        def poll(self):
            return None

        def terminate(self):
            self.calls.append("terminate")

        def kill(self):
            self.calls.append("kill")

        def wait(self, timeout=None):
            self.calls.append(("wait", timeout))
            if timeout is not None:
                raise subprocess.TimeoutExpired("lmp", timeout)
    process = NeverEnds()
    with _stopping_with(process) as stopped:
        os.kill(os.getpid(), signal.SIGTERM)
    assert stopped == [signal.SIGTERM]
    assert process.calls == ["terminate", ("wait", 30.0), "kill", ("wait", None)]


def test_an_lmp_that_ends_well_before_its_taps_is_a_failed_run(stand_in, tmp_path):
    # code 0, but the table stops at tap 2 of 3 (a deck that ends its loop early)
    exe = tmp_path / "bin" / "lmp"
    exe.write_text(STAND_IN.replace('for tap in range(done + 1, int(var["taps"]) + 1):',
                                    'for tap in range(done + 1, int(var["taps"])):'))
    run, _ = stand_in
    with pytest.raises(RunError, match="ended with code 0 after 2 of 3 taps"):
        run(tmp_path / "run")


def test_the_signal_handlers_are_given_back_after_a_run(stand_in, tmp_path):
    import signal
    run, _ = stand_in
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGINT)}
    assert run(tmp_path / "run") == "ran"
    assert {sig: signal.getsignal(sig) for sig in before} == before


def test_an_lmp_named_alone_is_found_on_the_path(stand_in, tmp_path, monkeypatch):
    import os
    run_in = tmp_path / "elsewhere"
    run_in.mkdir()
    monkeypatch.chdir(run_in)          # no lmp here: a bare name is looked up on PATH
    monkeypatch.setenv("PATH", f"{tmp_path / 'bin'}{os.pathsep}{os.environ['PATH']}")
    _, commands = stand_in
    assert run_cell(Cell.parse("pure_0.3"), tmp_path / "run", 3, {}, lmp="lmp",
                    decks=tmp_path / "decks", echo=lambda m: None) == "ran"
    assert commands()[0][0] == "-log"          # the stand-in was called, as lmp
