"""scripts/mutation.py: the score read from cosmic-ray's dump, and the tests ordered
quickest first without losing one (a test left out would let its mutants survive)."""

import importlib.util
import json
import os
import shlex

import pytest

from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("mutation", REPO / "scripts" / "mutation.py")
mutation = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mutation)


def test_durations_are_summed_over_setup_call_and_teardown():
    report = "\n".join([
        "============ slowest durations ============",
        "2.50s call     tests/test_a.py::test_slow[x-1]",
        "0.25s setup    tests/test_a.py::test_slow[x-1]",
        "0.00s teardown tests/test_a.py::test_quick",
        "0.01s call     tests/test_a.py::test_quick",
        "3 passed in 2.80s",
    ])
    seconds = mutation.parse_durations(report)
    assert seconds == pytest.approx({"tests/test_a.py::test_slow[x-1]": 2.75,
                                     "tests/test_a.py::test_quick": 0.01})


def test_the_score_counts_run_mutants_and_a_timeout_as_killed():
    rows = [({"id": 1}, {"worker_outcome": "normal", "test_outcome": "killed"}),
            ({"id": 2}, {"worker_outcome": "normal", "test_outcome": "survived"}),
            ({"id": 3}, {"worker_outcome": "timeout", "test_outcome": "killed"}),
            ({"id": 4}, {"worker_outcome": "skipped"}),
            ({"id": 5}, None)]
    dump = "\n".join(json.dumps(row) for row in rows)
    assert mutation.score(dump) == (2, 3, 1, 1)


def test_every_test_is_kept_and_the_quick_ones_come_first(tmp_path):
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_toy.py").write_text(
        "import time\nimport pytest\n\n"
        "def test_slow():\n    time.sleep(0.6)\n\n"
        "@pytest.mark.parametrize('case', ['a b', 'c'])\n"
        "def test_quick(case):\n    pass\n\n"
        "def test_middle():\n    time.sleep(0.2)\n")
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPATH": str(REPO / "scripts")}
    order, seconds = mutation.fastest_first(["tests/test_toy.py"], tmp_path, env, timeout=60)
    assert list(seconds) == order and seconds["tests/test_toy.py::test_slow"] >= 0.6
    assert order[-2:] == ["tests/test_toy.py::test_middle", "tests/test_toy.py::test_slow"]
    assert sorted(order[:2]) == ["tests/test_toy.py::test_quick[a b]",
                                 "tests/test_toy.py::test_quick[c]"]
    # The command cosmic-ray splits with shlex runs exactly these tests, in this order.
    command = shlex.split(mutation.tests_command(order, 60))
    assert command[-4:] == order


def test_a_mutants_time_is_bounded_by_the_unmutated_times_above_their_floors():
    # slowest 30 s, all 45 s: a test may take 300 s, the whole set 180 s
    assert mutation.mutant_timeouts({"a": 30.0, "b": 10.0, "c": 5.0}) == (300.0, 180.0)
    assert mutation.mutant_timeouts({"a": 0.5, "b": 0.2}) == (60.0, 120.0)   # the floors
    assert mutation.mutant_timeouts({}) == (60.0, 120.0)


def test_each_test_is_stopped_at_its_own_limit(tmp_path):
    # A quick test that loops is stopped at ten times its own time (floor 20 s), not at
    # the limit of the slowest test: here limits of 0.5 s, as if the floor were lower.
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_toy.py").write_text(
        "import time\n\n"
        "def test_loops():\n    time.sleep(30)\n\n"
        "def test_quick():\n    pass\n")
    assert mutation.test_limits({"a": 0.1, "b": 3.0}) == {"a": 20.0, "b": 30.0}
    limits = tmp_path / "limits.json"
    limits.write_text(json.dumps({"tests/test_toy.py::test_loops": 0.5,
                                  "tests/test_toy.py::test_quick": 0.5}))
    env = {**os.environ, "MUTATION_TEST_LIMITS": str(limits),
           "PYTHONPATH": str(REPO / "scripts")}
    command = shlex.split(mutation.tests_command(["tests/test_toy.py"], 600))
    done = mutation.run(command, tmp_path, env)
    assert done.returncode == 1 and "Timeout (>0.5s" in done.stdout, done.stdout[-2000:]


def test_tests_that_fail_unmutated_stop_the_run_with_their_output(tmp_path):
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_bad.py").write_text("def test_bad():\n    assert 1 == 2\n")
    with pytest.raises(SystemExit, match="fail unmutated.*test_bad"):
        mutation.fastest_first(["tests/test_bad.py"], tmp_path,
                               {**os.environ, "PYTHONPATH": str(REPO / "scripts")}, timeout=60)


def test_a_session_goes_on_only_while_its_module_is_unchanged(tmp_path, monkeypatch):
    module = tmp_path / "analysis" / "tapcell" / "theory" / "toy.py"
    module.parent.mkdir(parents=True)
    module.write_text("X = 1\n")
    work = tmp_path / "out"
    work.mkdir()
    monkeypatch.setattr(mutation, "REPO", tmp_path)
    with pytest.raises(SystemExit, match="theory/toy.py changed since its session"):
        mutation.check_unchanged("theory/toy.py", work)          # no record of it
    (work / "module.txt").write_text("X = 1\n")
    mutation.check_unchanged("theory/toy.py", work)
    module.write_text("X = 2\n")
    with pytest.raises(SystemExit, match="changed since its session"):
        mutation.check_unchanged("theory/toy.py", work)


def _toy_session(tmp_path, monkeypatch, dump):
    """A session of theory/toy.py in tmp_path/out whose `cosmic-ray dump` is `dump`
    (every command run() runs answers it); its work folder."""
    from types import SimpleNamespace
    module = tmp_path / "analysis" / "tapcell" / "theory" / "toy.py"
    module.parent.mkdir(parents=True)
    module.write_text("X = 1\n")
    work = tmp_path / "out" / "theory_toy"
    work.mkdir(parents=True)
    (work / "session.sqlite").write_text("")
    (work / "module.txt").write_text("X = 1\n")
    monkeypatch.setattr(mutation, "REPO", tmp_path)
    monkeypatch.setattr(mutation, "scratch_copy", lambda target: None)
    monkeypatch.setattr(mutation, "run", lambda *a: SimpleNamespace(stdout=dump, returncode=0))
    return work


def test_a_retest_of_chosen_survivors_refuses_a_name_that_is_none(tmp_path, monkeypatch):
    survivor = {"mutations": [{"operator_name": "core/NumberReplacer", "occurrence": 3}]}
    dump = json.dumps([survivor, {"worker_outcome": "normal", "test_outcome": "survived"}])
    _toy_session(tmp_path, monkeypatch, dump)
    with pytest.raises(SystemExit, match="not a survivor of its session: core/Bogus:1$"):
        mutation.retest("theory/toy.py", tmp_path / "out", 60,
                        only=["core/NumberReplacer:3", "core/Bogus:1"])


def test_a_retest_leaves_out_the_survivors_classed_equivalent(tmp_path, monkeypatch):
    from types import SimpleNamespace
    survived = {"worker_outcome": "normal", "test_outcome": "survived"}
    dump = "\n".join(json.dumps([{"mutations": [{
        "module_path": "analysis/tapcell/theory/toy.py", "operator_name": operator,
        "occurrence": occurrence, "start_pos": [1, 4]}]}, survived])
        for operator, occurrence in (("core/NumberReplacer", 3), ("core/AddNot", 1)))
    work = _toy_session(tmp_path, monkeypatch, dump)
    (work / "equivalent.txt").write_text("core/NumberReplacer:3   # X is never read\n\n")
    tested = []

    def mutate_and_test(command, tree, env, session, name):
        tested.append(f"{command[3]}:{command[4]}")
        return SimpleNamespace(stdout=json.dumps({"test_outcome": "killed"}) + "\n",
                               returncode=0)
    monkeypatch.setitem(mutation.MODULES, "theory/toy.py", ["tests/test_toy.py"])
    monkeypatch.setattr(mutation, "fastest_first",
                        lambda tests, tree, env: (tests, {t: 1.0 for t in tests}))
    monkeypatch.setattr(mutation, "run_with_progress", mutate_and_test)
    assert mutation.retest("theory/toy.py", tmp_path / "out", 60) == (
        "theory/toy.py: survivors retested: 1 of 1 killed now (1 classed equivalent left out)")
    assert tested == ["core/AddNot:1"]
    assert (work / "retested.txt").read_text() == "core/AddNot 1 line 1: killed\n"
    # --only names its survivors, classed or not
    tested.clear()
    mutation.retest("theory/toy.py", tmp_path / "out", 60, only=["core/NumberReplacer:3"])
    assert tested == ["core/NumberReplacer:3"]
    # a classed mutant that is no survivor is a stale list: said, not skipped in silence
    (work / "equivalent.txt").write_text("core/NumberReplacer:4\n")
    with pytest.raises(SystemExit, match="equivalent.txt names what is not a survivor of "
                                         "its session: core/NumberReplacer:4$"):
        mutation.retest("theory/toy.py", tmp_path / "out", 60)


def _session(path, outcomes, items):
    """A cosmic-ray session's two tables, as far as progress reads them."""
    import sqlite3
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE work_items (job_id VARCHAR PRIMARY KEY)")
        db.execute("CREATE TABLE work_results (worker_outcome VARCHAR, job_id VARCHAR)")
        db.executemany("INSERT INTO work_items VALUES (?)", [(str(k),) for k in range(items)])
        db.executemany("INSERT INTO work_results VALUES (?, ?)",
                       [(outcome, str(k)) for k, outcome in enumerate(outcomes)])


def test_progress_counts_the_mutants_run_of_those_to_run(tmp_path):
    session = tmp_path / "session.sqlite"
    _session(session, ["SKIPPED", "NORMAL", "SKIPPED", "TIMEOUT", "NORMAL"], items=9)
    assert mutation.progress(session) == (3, 7)       # 2 of the 9 left out as skipped
    empty = tmp_path / "empty.sqlite"
    _session(empty, [], items=4)
    assert mutation.progress(empty) == (0, 4)


def test_a_long_session_prints_its_progress_while_it_runs(tmp_path, capsys):
    session = tmp_path / "session.sqlite"
    _session(session, ["NORMAL"], items=5)
    command = [mutation.PYTHON, "-c", "import time; time.sleep(1.0); print('ran')"]
    done = mutation.run_with_progress(command, tmp_path, dict(os.environ), session,
                                      "theory/toy.py", every=0.2)
    assert done.returncode == 0 and done.stdout == "ran\n"
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) >= 2 and set(lines) == {"theory/toy.py: 1 of 5 mutants run"}


def test_a_stopped_session_leaves_no_test_running(tmp_path):
    # A stand-in for cosmic-ray exec: it starts a "test" in a session of its own, as
    # cosmic-ray does, and waits.  Stopping the stand-in must stop that test too.
    import signal
    import subprocess
    import sys
    import time
    test_pid = tmp_path / "test.pid"
    stand_in = (f"import subprocess, sys, time\n"
                f"test = subprocess.Popen([sys.executable, '-c', 'import time; "
                f"time.sleep(60)'], start_new_session=True)\n"
                f"open({str(test_pid)!r}, 'w').write(str(test.pid))\n"
                f"time.sleep(60)\n")
    driver = (f"import importlib.util, os, signal, sys\n"
              f"spec = importlib.util.spec_from_file_location('m', "
              f"{str(REPO / 'scripts' / 'mutation.py')!r})\n"
              f"m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m)\n"
              f"signal.signal(signal.SIGTERM, lambda n, f: sys.exit(143))\n"
              f"m.run_with_progress([sys.executable, '-c', {stand_in!r}], '.', "
              f"dict(os.environ), None, 'theory/toy.py', every=30)\n")
    process = subprocess.Popen([sys.executable, "-c", driver], cwd=tmp_path)
    for _ in range(200):
        if test_pid.exists() and test_pid.read_text():
            break
        time.sleep(0.05)
    test = int(test_pid.read_text())
    assert test in mutation.descendants(process.pid)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=10) == 143
    for _ in range(100):
        try:
            os.kill(test, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        os.kill(test, signal.SIGKILL)
        pytest.fail("the mutant's test outlived its stopped session")


def test_a_retest_of_a_few_survivors_keeps_what_was_found_for_the_others():
    kept = ("core/AddNot 3 line 10: survived\n"
            "core/NumberReplacer 7 line 20: survived\n"
            "core/NumberReplacer 17 line 30: killed\n")
    merged = mutation.merge_retested(kept, ["core/NumberReplacer 7 line 20: killed",
                                            "core/ZeroIterationForLoop 1 line 40: killed"])
    assert merged == ("core/AddNot 3 line 10: survived\n"
                      "core/NumberReplacer 7 line 20: killed\n"
                      "core/NumberReplacer 17 line 30: killed\n"
                      "core/ZeroIterationForLoop 1 line 40: killed\n")
    assert mutation.merge_retested("", ["core/AddNot 3 line 10: killed"]) == \
        "core/AddNot 3 line 10: killed\n"


def test_a_command_without_a_session_runs_without_progress_lines(tmp_path, capsys):
    command = [mutation.PYTHON, "-c", "import time; time.sleep(0.5); print('ran')"]
    done = mutation.run_with_progress(command, tmp_path, dict(os.environ), None,
                                      "theory/toy.py", every=0.1)
    assert done.stdout == "ran\n" and capsys.readouterr().out == ""
