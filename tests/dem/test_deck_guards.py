"""The decks' guard (check_cell) before they write anything: a bad variable is an ERROR
that names it and its range, a fresh run does not overwrite a run folder, and a resume
must ask for the cell its folder holds."""

import pytest

from tapcell.dem.taptable import read_tap_table


@pytest.mark.parametrize("deck, variables, needle", [
    ("tap_pure.in", {"delta": -0.1}, "'delta' must be a number with 0 < delta < 0.45"),
    ("tap_pure.in", {"delta": 0}, "'delta' must be"),
    ("tap_pure.in", {"delta": 0.6}, "'delta' must be"),
    ("tap_pure.in", {"seed": 4}, "'seed' must be a prime > 10000, got 4"),
    ("tap_pure.in", {"seed": -7}, "'seed' must be a prime > 10000"),
    ("tap_pure.in", {"ngrains": 5}, "'ngrains' must be a whole number >= length"),
    ("tap_pure.in", {"ngrains": 0}, "'ngrains'"),
    ("tap_pure.in", {"fill": "nonsense"}, "'fill' must be random or stripes, got nonsense"),
    ("tap_coupled.in", {"delta1": 0.3, "delta2": 0.2}, "'delta1' must be smaller than delta2"),
    ("tap_coupled.in", {"delta1": 0.3, "delta2": 0.3}, "'delta1' must be smaller than delta2"),
])
def test_a_bad_variable_is_named_before_anything_is_written(lmp, repo, tmp_path, deck,
                                                             variables, needle):
    out = tmp_path / "run"
    code, output = lmp(repo / "inputs" / deck, {"out": out, "taps": 1, **variables})
    assert code != 0
    assert any(l.startswith("ERROR: check_cell: deck variable") and needle in l
               for l in output.splitlines()), output[-2000:]
    assert not out.exists()


def test_a_fresh_run_does_not_overwrite_a_run(lmp, repo, tmp_path):
    out = tmp_path / "run"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"out": out, "ngrains": 276, "taps": 1, "restart_every": 1}
    assert lmp(deck, small)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    code, output = lmp(deck, {**small, "taps": 2})            # resume forgotten
    assert code != 0 and "holds a run already (taps.txt): continue it with -var resume 1" \
        in output
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    code, output = lmp(deck, {**small, "overwrite": 1})       # meant: starts again
    assert code == 0, output[-2000:]
    assert list(read_tap_table(out / "taps.txt")["tap"]) == [0, 1]


@pytest.mark.parametrize("other", [{"delta": 0.2}, {"ngrains": 6000}, {"seed": 32452843}])
def test_a_resume_asks_for_the_cell_its_folder_holds(lmp, repo, tmp_path, other):
    out = tmp_path / "run"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"out": out, "ngrains": 276, "taps": 1, "restart_every": 1}
    assert lmp(deck, small)[0] == 0
    cell = (out / "cell.txt").read_text()
    table = (out / "taps.txt").read_text()
    code, output = lmp(deck, {**small, "taps": 2, "resume": 1, **other})
    assert code != 0 and "cannot resume the run in" in output
    name = next(iter(other))
    assert f"{name} " in output.split("other cell variables (", 1)[1]
    assert (out / "cell.txt").read_text() == cell and (out / "taps.txt").read_text() == table
    code, output = lmp(deck, {**small, "taps": 2, "resume": 1})
    assert code == 0, output[-2000:]
    assert (out / "cell.txt").read_text() == cell


def test_a_resume_needs_a_run(lmp, repo, tmp_path):
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"out": tmp_path / "none", "resume": 1})
    assert code != 0 and "has a cell.txt: there is no run to continue" in output


def test_a_resume_from_another_folders_restart_compares_with_that_folders_cell(lmp, repo,
                                                                                tmp_path):
    run, branch = tmp_path / "run", tmp_path / "branch"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"ngrains": 276, "taps": 1, "restart_every": 1}
    assert lmp(deck, {**small, "out": run})[0] == 0
    restart = run / "tap.restart"
    code, output = lmp(deck, {**small, "out": branch, "taps": 2, "resume": 1,
                              "restart_from": restart, "delta": 0.2})
    assert code != 0 and f"cannot resume the run in {run}" in output
    code, output = lmp(deck, {**small, "out": branch, "taps": 2, "resume": 1,
                              "restart_from": restart})
    assert code == 0, output[-2000:]
    assert (branch / "cell.txt").read_text() == (run / "cell.txt").read_text()


def test_a_wall_mesh_that_cannot_be_written_is_an_error_in_the_log(lmp, repo, tmp_path):
    # lmp's stepwall writes the mesh and reports into the log; a `shell` command's
    # failure went to the screen only and the run ended later at "Cannot open mesh file".
    out = tmp_path / "run"
    (out / "rear_wall.stl").mkdir(parents=True)     # a folder where the file should go
    code, output = lmp(repo / "inputs" / "tap_coupled.in", {"out": out, "taps": 1,
                                                            "ngrains": 276})
    assert code != 0
    message = f"stepwall: cannot open {out}/rear_wall.stl for writing"
    assert any(l.startswith("ERROR") and message in l for l in output.splitlines()), \
        output[-2000:]
    assert message in (out / "log.liggghts").read_text()
    assert "Cannot open mesh file" not in output


def test_a_value_with_a_space_cannot_add_a_keyword_pair(lmp, repo, tmp_path):
    # -var out "DIR overwrite 1" put 'overwrite 1' on check_cell's line, ahead of the
    # deck's own 'overwrite 0', and so replaced an existing run.
    out = tmp_path / "run"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"out": out, "ngrains": 276, "taps": 1, "restart_every": 1}
    assert lmp(deck, small)[0] == 0
    before = (out / "taps.txt").read_bytes()
    code, output = lmp(deck, {**small, "out": f"{out} overwrite 1"})
    assert code != 0 and "'overwrite' is given twice" in output, output[-2000:]
    assert (out / "taps.txt").read_bytes() == before


def test_a_run_does_not_go_on_from_another_runs_restart(lmp, repo, tmp_path):
    # Resuming run A from run B's restart spliced B's taps onto A's table.
    deck = repo / "inputs" / "tap_pure.in"
    small = {"ngrains": 276, "taps": 1, "restart_every": 1}
    a, b = tmp_path / "a", tmp_path / "b"
    assert lmp(deck, {**small, "out": a})[0] == 0
    assert lmp(deck, {**small, "out": b, "seed": 32452843})[0] == 0
    before = {p.name: p.read_bytes() for p in a.iterdir() if p.is_file()}
    for seed in (15485863, 32452843):
        code, output = lmp(deck, {**small, "out": a, "taps": 2, "resume": 1, "seed": seed,
                                  "restart_from": b / "tap.restart"})
        assert code != 0 and "would splice two realisations" in output, output[-2000:]
    assert {p.name: p.read_bytes() for p in a.iterdir() if p.is_file()} == before


@pytest.mark.parametrize("other", [{"friction": 0}, {"restitution": 0.6}, {"dt": 1e-5},
                                   {"youngs": 1e7}, {"threshold": 1e-4}])
def test_a_resume_keeps_the_runs_physics_a_branch_may_change_it(lmp, repo, tmp_path, other):
    deck = repo / "inputs" / "tap_pure.in"
    run, branch = tmp_path / "run", tmp_path / "branch"
    small = {"ngrains": 276, "taps": 1, "restart_every": 1, "out": run}
    assert lmp(deck, small)[0] == 0
    name = next(iter(other))
    assert f" {name} " in (run / "cell.txt").read_text()
    table = (run / "taps.txt").read_bytes()
    code, output = lmp(deck, {**small, "taps": 2, "resume": 1, **other})
    assert code != 0 and "other cell variables (" in output, output[-2000:]
    assert output.split("other cell variables (", 1)[1].startswith(f"{name} ")
    assert (run / "taps.txt").read_bytes() == table
    # the same grains under other physics, in a folder of its own
    code, output = lmp(deck, {**small, "out": branch, "taps": 2, "resume": 1, **other,
                              "restart_from": run / "tap.restart"})
    assert code == 0, output[-2000:]
    recorded = (branch / "cell.txt").read_text().split()
    assert float(recorded[recorded.index(name) + 1]) == float(other[name])


def test_a_run_folder_is_locked_for_the_runs_life(repo, tmp_path):
    import signal
    import subprocess
    import time

    from tests.conftest import _lmp_executable, mpi_env, run_lmp

    deck = repo / "inputs" / "tap_pure.in"
    out = tmp_path / "run"
    small = {"ngrains": 276, "restart_every": 1, "out": out}
    command = [_lmp_executable(), "-log", "none", "-in", str(deck)]
    for key, value in {**small, "taps": 500}.items():
        command += ["-var", key, str(value)]
    first = subprocess.Popen(command, env=mpi_env(), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while not (out / "tap.restart").exists() and time.time() < deadline:
            time.sleep(0.2)
        assert first.poll() is None, "the first run ended before the test could start"
        for second in ({**small, "taps": 500, "resume": 1}, {**small, "overwrite": 1}):
            code, output = run_lmp(deck, second)
            assert code != 0, output[-2000:]
            assert f"is in use by another run (pid {first.pid} on " in output, output[-2000:]
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    # the lock dies with its process: the killed run resumes
    code, output = run_lmp(deck, {**small, "taps": 2, "resume": 1})
    assert code == 0, output[-2000:]


@pytest.mark.parametrize("deck", ["tap_pure.in", "tap_coupled.in"])
def test_check_only_stops_after_the_checks(lmp, repo, tmp_path, deck):
    out = tmp_path / "run"
    code, output = lmp(repo / "inputs" / deck, {"out": out, "taps": 1, "check_only": 1})
    assert code == 0, output[-2000:]
    assert "Created" not in output and not (out / "taps.txt").exists()
    code, output = lmp(repo / "inputs" / deck, {"out": out, "taps": 1, "check_only": 1,
                                                "friction": -1})
    assert code != 0 and "'friction' must be a number >= 0" in output


def test_an_experiment_checks_every_deck_before_any_run(repo, tmp_path):
    # the coupled deck's delta1 > delta2 reached lmp after both pure runs' hours
    import os
    from tapcell.dem.runner import RunError
    from tapcell.pipeline.coupling_experiment import CouplingExperiment
    exp = CouplingExperiment(tmp_path / "exp", taps=[2], grains=276, delta1=0.3, delta2=0.2,
                             window=1, protocol={"length": 23},
                             lmp=os.environ.get("TAPCELL_LMP", "lmp"), echo=lambda m: None)
    with pytest.raises(RunError, match="'delta1' must be smaller than delta2"):
        exp.run()
    assert not list((tmp_path / "exp").rglob("taps.txt"))


def test_a_cell_txt_that_records_no_physics_says_how_to_go_on(lmp, repo, tmp_path):
    out = tmp_path / "run"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"out": out, "ngrains": 276, "taps": 1, "restart_every": 1}
    assert lmp(deck, small)[0] == 0
    words = (out / "cell.txt").read_text().split()
    older = " ".join(words[:words.index("dt")])          # as check_cell wrote it before
    (out / "cell.txt").write_text(older + "\n")
    code, output = lmp(deck, {**small, "taps": 2, "resume": 1})
    assert code != 0 and "dt nothing in the run, 2e-5 asked" in output, output[-2000:]
    assert f"add 'NAME VALUE' to {out}/cell.txt if the run was made at that value" in output
    (out / "cell.txt").write_text(" ".join(words) + "\n")
    assert lmp(deck, {**small, "taps": 2, "resume": 1})[0] == 0


@pytest.mark.parametrize("edit, needle", [
    (lambda rows: rows[:1] + rows[2:], "a row of tap 2 where tap 1 comes next (taps missing)"),
    (lambda rows: rows[:2] + rows[1:], "a row of tap 1 where tap 2 comes next (a repeated tap)"),
    (lambda rows: rows[:2], "the rows end at tap 1, the restart file is at tap 2")])
def test_a_resume_refuses_a_table_without_every_tap_up_to_its_restart(lmp, repo, tmp_path,
                                                                       edit, needle):
    """fix tap appends to the table of the run it resumes: a row missing, repeated or
    out of sequence up to the restart's tap is an ERROR before the first step, and
    neither the table nor the dump changes."""
    out = tmp_path / "run"
    deck = repo / "inputs" / "tap_pure.in"
    small = {"out": out, "ngrains": 276, "taps": 2, "restart_every": 1}
    assert lmp(deck, small)[0] == 0
    lines = (out / "taps.txt").read_text().splitlines(keepends=True)
    head = [l for l in lines if not l[:1].isdigit()]
    rows = [l for l in lines if l[:1].isdigit()]
    assert [int(r.split()[0]) for r in rows] == [0, 1, 2]
    (out / "taps.txt").write_text("".join(head + edit(rows)))
    before = {name: (out / name).read_bytes() for name in ("taps.txt", "jammed.dump")}
    code, output = lmp(deck, {**small, "taps": 3, "resume": 1})
    assert code != 0
    errors = [l for l in output.splitlines() if l.startswith("ERROR")]
    assert errors and "Fix tap 'file': cannot resume from tap 2" in errors[0] \
        and needle in errors[0] and "nothing was written" in errors[0], output[-2000:]
    assert {name: (out / name).read_bytes() for name in before} == before
