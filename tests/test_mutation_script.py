"""scripts/mutation.py: the score read from cosmic-ray's dump, and the tests ordered
quickest first without losing one (a test left out would let its mutants survive)."""

import importlib.util
import json
import os
import shlex
import subprocess
from pathlib import Path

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


# cosmic-ray 8.7's session tables, as far as a carry reads and writes them.
_SCHEMA = ("CREATE TABLE work_items (job_id VARCHAR PRIMARY KEY)",
           "CREATE TABLE mutation_specs (module_path VARCHAR, operator_name VARCHAR, "
           "operator_args JSON, occurrence INTEGER, start_pos_row INTEGER, "
           "start_pos_col INTEGER, end_pos_row INTEGER, end_pos_col INTEGER, "
           "definition_name VARCHAR, job_id VARCHAR PRIMARY KEY)",
           "CREATE TABLE work_results (worker_outcome VARCHAR(9), output TEXT, "
           "test_outcome VARCHAR(11), diff TEXT, job_id VARCHAR PRIMARY KEY)")

# name: (line, result as (worker outcome, test outcome, output, diff) or None if not run)
_MUTANTS = {"core/NumberReplacer:0": (1, ("NORMAL", "KILLED", "x" * 900 + "1 failed", "-1")),
            "core/NumberReplacer:1": (2, ("NORMAL", "SURVIVED", "3 passed", "-2")),
            "core/AddNot:0": (3, ("TIMEOUT", "KILLED", None, "-3")),
            "core/ReplaceBinaryOperator_Add_Mod:0": (4, ("SKIPPED", None, None, None)),
            "core/AddNot:1": (5, None)}


def _cosmic_session(path, mutants, prefix):
    """A session holding `mutants` (as _MUTANTS) under job ids of its own."""
    import sqlite3
    from contextlib import closing
    with closing(sqlite3.connect(path)) as db, db:
        for statement in _SCHEMA:
            db.execute(statement)
        for k, (name, (line, result)) in enumerate(mutants.items()):
            job = f"{prefix}{k}"
            operator, occurrence = name.rsplit(":", 1)
            db.execute("INSERT INTO work_items VALUES (?)", (job,))
            db.execute("INSERT INTO mutation_specs VALUES (?, ?, '{}', ?, ?, 0, ?, 1, NULL, ?)",
                       ("analysis/tapcell/theory/toy.py", operator, int(occurrence),
                        line, line, job))
            if result:
                db.execute("INSERT INTO work_results VALUES (?, ?, ?, ?, ?)",
                           (result[0], result[2], result[1], result[3], job))


def _results_by_name(path):
    import sqlite3
    from contextlib import closing
    with closing(sqlite3.connect(path)) as db:
        return {f"{operator}:{occurrence}": (worker, test, output, diff)
                for operator, occurrence, worker, test, output, diff in db.execute(
                    "SELECT s.operator_name, s.occurrence, r.worker_outcome, r.test_outcome, "
                    "r.output, r.diff FROM mutation_specs s JOIN work_results r "
                    "ON s.job_id = r.job_id")}


def _carried_toy(tmp_path, monkeypatch):
    """theory/toy.py with a session in tmp_path/out, packed into tmp_path/carry; a new
    session of it, just made (every mutant skipped that the operators' filter skips)."""
    module = tmp_path / "analysis" / "tapcell" / "theory" / "toy.py"
    module.parent.mkdir(parents=True)
    module.write_text("X = 1\n")
    monkeypatch.setattr(mutation, "REPO", tmp_path)
    monkeypatch.setattr(mutation, "cosmic_ray_version", lambda: "8.7.0")
    monkeypatch.setattr(mutation, "git_describe", lambda: "abc1234")
    work = tmp_path / "out" / "theory_toy"
    work.mkdir(parents=True)
    (work / "module.txt").write_text("X = 1\n")
    (work / "equivalent.txt").write_text("core/NumberReplacer:1  # X is never read\n")
    _cosmic_session(work / "session.sqlite", _MUTANTS, "old-")
    line = mutation.pack("theory/toy.py", tmp_path / "out", tmp_path / "carry")
    fresh = {name: (row, result if result and result[0] == "SKIPPED" else None)
             for name, (row, result) in _MUTANTS.items()}
    elsewhere = tmp_path / "elsewhere" / "theory_toy"
    elsewhere.mkdir(parents=True)
    _cosmic_session(elsewhere / "new.sqlite", fresh, "new-")
    return line, tmp_path / "carry" / "theory_toy", elsewhere


def test_a_packed_session_goes_on_elsewhere_with_every_result_it_had(tmp_path, monkeypatch):
    line, carried, elsewhere = _carried_toy(tmp_path, monkeypatch)
    assert line == f"theory/toy.py: 3 of 4 mutants' results packed into {carried}"
    record = json.loads((carried / "record.json").read_text())
    assert record == {"module": "theory/toy.py", "commit": "abc1234", "cosmic_ray": "8.7.0",
                      "mutants": 4, "run": 3, "sha256": mutation.source_digest("theory/toy.py")}
    assert sorted(p.name for p in carried.iterdir()) == ["equivalent.txt", "record.json",
                                                         "results.jsonl"]
    said = mutation.unpack("theory/toy.py", carried, elsewhere, elsewhere / "new.sqlite")
    assert said == (f"theory/toy.py: 3 of 4 mutants' results unpacked from {carried} "
                    f"(packed at abc1234)")
    old = _results_by_name(tmp_path / "out" / "theory_toy" / "session.sqlite")
    new = _results_by_name(elsewhere / "new.sqlite")
    assert set(new) == set(old) == {"core/NumberReplacer:0", "core/NumberReplacer:1",
                                    "core/AddNot:0", "core/ReplaceBinaryOperator_Add_Mod:0"}
    for name, (worker, test, output, diff) in old.items():
        kept = (output or "")[-mutation.OUTPUT_KEPT:]
        assert new[name] == (worker, test, kept if worker != "SKIPPED" else None, diff)
    assert new["core/NumberReplacer:0"][2].endswith("1 failed")
    assert mutation.progress(elsewhere / "new.sqlite") == (3, 4)
    assert (elsewhere / "equivalent.txt").read_text() == \
        "core/NumberReplacer:1  # X is never read\n"


def test_an_unpack_keeps_the_classes_written_where_it_goes_on(tmp_path, monkeypatch):
    _, carried, elsewhere = _carried_toy(tmp_path, monkeypatch)
    (elsewhere / "equivalent.txt").write_text("core/AddNot:0\n")
    mutation.unpack("theory/toy.py", carried, elsewhere, elsewhere / "new.sqlite")
    assert (elsewhere / "equivalent.txt").read_text() == "core/AddNot:0\n"


@pytest.mark.parametrize("damage, why", [
    ("module", r"a session of theory/toy.py as it was at abc1234, not of theory/toy.py "
               r"as it is now"),
    ("cosmic-ray", r"packed with cosmic-ray 8.7.0, whose mutants may be numbered "
                   r"otherwise than 9.0's"),
    ("count", r"results.jsonl holds 2 results, record.json says 3"),
    ("unknown", r"core/AddNot:7 \(line 3\) is no mutant this session runs"),
    ("moved", r"core/AddNot:0 \(line 30\) is no mutant this session runs"),
    ("skipped", r"core/ReplaceBinaryOperator_Add_Mod:0 \(line 4\) is no mutant"),
    ("unreadable", r"cannot be read"),
    ("fields", r"its record.json or results.jsonl is not a pack's \(fields: diff, line, "),
])
def test_an_unpack_that_cannot_match_the_session_writes_nothing(tmp_path, monkeypatch,
                                                                 damage, why):
    _, carried, elsewhere = _carried_toy(tmp_path, monkeypatch)
    results = carried / "results.jsonl"
    lines = results.read_text().splitlines()
    if damage == "module":
        (tmp_path / "analysis" / "tapcell" / "theory" / "toy.py").write_text("X = 2\n")
    elif damage == "cosmic-ray":
        monkeypatch.setattr(mutation, "cosmic_ray_version", lambda: "9.0")
    elif damage == "count":
        results.write_text("\n".join(lines[:2]) + "\n")
    elif damage == "unreadable":
        results.write_text(lines[0][:20] + "\n")
    elif damage == "fields":
        first = json.loads(lines[0])
        del first["line"]
        results.write_text("\n".join([json.dumps(first)] + lines[1:]) + "\n")
    else:
        edits = {"unknown": {"mutant": "core/AddNot:7"}, "moved": {"line": 30},
                 "skipped": {"mutant": "core/ReplaceBinaryOperator_Add_Mod:0", "line": 4}}
        first = {**json.loads(lines[0]), **edits[damage]}
        results.write_text("\n".join([json.dumps(first)] + lines[1:]) + "\n")
    before = _results_by_name(elsewhere / "new.sqlite")
    with pytest.raises(SystemExit, match=f"mutation: {carried}: {why}"):
        mutation.unpack("theory/toy.py", carried, elsewhere, elsewhere / "new.sqlite")
    assert _results_by_name(elsewhere / "new.sqlite") == before
    assert not (elsewhere / "equivalent.txt").exists()


def test_a_pack_that_fails_to_write_leaves_the_carry_as_it_was(tmp_path, monkeypatch):
    import errno
    target = tmp_path / "carry" / "theory_toy"
    mutation.write_whole(target, {"record.json": "old\n", "results.jsonl": "old\n"})

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(os, "fsync", full)          # write_whole (mutation_sessions)
    with pytest.raises(SystemExit, match=r"cannot pack into .*theory_toy \(No space left on "
                                         r"device\): what was there is as it was"):
        mutation.write_whole(target, {"record.json": "new\n"})
    assert {p.name: p.read_text() for p in target.iterdir()} == \
        {"record.json": "old\n", "results.jsonl": "old\n"}
    assert sorted(p.name for p in target.parent.iterdir()) == ["theory_toy"]
    # the new carry whole, but not put in the old one's place: the old one is put back
    monkeypatch.undo()
    rename = mutation.Path.rename

    def refused(self, to):
        if self.name == ".theory_toy.packing":
            raise OSError(errno.EACCES, "Permission denied")
        return rename(self, to)
    monkeypatch.setattr(mutation.Path, "rename", refused)
    with pytest.raises(SystemExit, match=r"\(Permission denied\): what was there is as it"):
        mutation.write_whole(target, {"record.json": "new\n"})
    assert {p.name: p.read_text() for p in target.iterdir()} == \
        {"record.json": "old\n", "results.jsonl": "old\n"}
    assert sorted(p.name for p in target.parent.iterdir()) == ["theory_toy"]
    # a pack killed between its two renames: the old carry is put back first, so that
    # it is there even if this pack fails too
    monkeypatch.undo()
    target.rename(target.with_name(".theory_toy.old"))
    monkeypatch.setattr(os, "fsync", full)          # write_whole (mutation_sessions)
    with pytest.raises(SystemExit, match="No space left on device"):
        mutation.write_whole(target, {"record.json": "new\n"})
    assert {p.name: p.read_text() for p in target.iterdir()} == \
        {"record.json": "old\n", "results.jsonl": "old\n"}
    monkeypatch.undo()
    mutation.write_whole(target, {"record.json": "new\n"})
    assert {p.name: p.read_text() for p in target.iterdir()} == {"record.json": "new\n"}
    assert sorted(p.name for p in target.parent.iterdir()) == ["theory_toy"]


def test_a_new_session_whose_carry_is_refused_is_not_taken_for_one_begun(tmp_path,
                                                                         monkeypatch):
    # A session made halfway would be resumed next time, its carry never read again.
    from types import SimpleNamespace
    _, carried, _ = _carried_toy(tmp_path, monkeypatch)
    (tmp_path / "analysis" / "tapcell" / "theory" / "toy.py").write_text("X = 2\n")
    work = tmp_path / "new-out" / "theory_toy"
    work.mkdir(parents=True)

    def cosmic_ray(step, tree, env):          # init makes the tables, the filter nothing
        if step[1] == "init":
            _cosmic_session(step[3], {}, "new-")
        return SimpleNamespace(returncode=0, stdout="", stderr="")
    monkeypatch.setattr(mutation, "run", cosmic_ray)
    with pytest.raises(SystemExit, match="not of theory/toy.py as it is now"):
        mutation.new_session("theory/toy.py", work, tmp_path, {}, work / "config.toml",
                             tmp_path / "carry")
    assert not (work / "session.sqlite").exists()
    # without a carry the session is made, under its own name only when whole
    mutation.new_session("theory/toy.py", work, tmp_path, {}, work / "config.toml",
                         tmp_path / "no-carry")
    assert sorted(p.name for p in work.iterdir()) == ["module.txt", "session.sqlite"]


def test_a_session_that_cannot_be_read_is_not_packed(tmp_path, monkeypatch):
    _, carried, _ = _carried_toy(tmp_path, monkeypatch)
    before = {p.name: p.read_text() for p in carried.iterdir()}
    (tmp_path / "out" / "theory_toy" / "session.sqlite").write_text("not a database")
    with pytest.raises(SystemExit, match=r"theory/toy.py: cannot read .*session.sqlite "
                                         r"\(file is not a database\): nothing was packed"):
        mutation.pack("theory/toy.py", tmp_path / "out", tmp_path / "carry")
    assert {p.name: p.read_text() for p in carried.iterdir()} == before


def test_a_retest_without_a_session_or_a_carry_says_where_it_looked(tmp_path, monkeypatch):
    monkeypatch.setattr(mutation, "REPO", tmp_path)
    with pytest.raises(SystemExit, match=r"theory/toy.py: no session to retest \(run it "
                                         r"first\), and none packed in .*carry/theory_toy$"):
        mutation.retest("theory/toy.py", tmp_path / "out", 60, carry=tmp_path / "carry")


def test_a_diff_sessions_retest_never_starts_from_the_modules_whole_carry(tmp_path,
                                                                          monkeypatch):
    """--diff --retest passes no carry: a packed whole-module session is not a diff
    session's results, so without a diff session there is nothing to retest."""
    _, carried, _ = _carried_toy(tmp_path, monkeypatch)
    assert (carried / mutation.RECORD).exists()
    with pytest.raises(SystemExit, match=r"theory/toy.py: no session to retest \(run it "
                                         r"first\)$"):
        mutation.retest("theory/toy.py", tmp_path / "out" / "diff", 60, carry=None)


def test_the_changed_lines_are_the_hunks_new_lines():
    diff = ("diff --git a/x.py b/x.py\n@@ -3 +3 @@ def f():\n-    return 1\n+    return 2\n"
            "@@ -10,0 +11,2 @@\n+a = 1\n+b = 2\n@@ -20,3 +22,0 @@\n-gone\n-gone\n-gone\n")
    assert mutation.parse_changed_lines(diff) == {3, 11, 12}


def test_a_diff_session_runs_only_the_mutants_on_changed_lines(tmp_path):
    """_MUTANTS sit on lines 1..5; those run already keep their results, of the two not
    run (lines 4: skipped by the operators' filter, so run; and 5) only the one on a
    changed line stays to run."""
    fresh = {name: (row, None) for name, (row, _) in _MUTANTS.items()}
    _cosmic_session(tmp_path / "s.sqlite", fresh, "j")
    assert mutation.skip_unchanged(tmp_path / "s.sqlite", {2, 5}, "HEAD~1") == (2, 3)
    results = _results_by_name(tmp_path / "s.sqlite")
    assert set(results) == {"core/NumberReplacer:0", "core/AddNot:0",
                            "core/ReplaceBinaryOperator_Add_Mod:0"}
    assert all(r[0] == "SKIPPED" and r[2] == "unchanged since HEAD~1" for r in results.values())


def test_diff_finds_the_changed_modules_and_their_lines_in_git(tmp_path, monkeypatch, capsys):
    import subprocess
    package = tmp_path / "analysis" / "tapcell"
    (package / "theory").mkdir(parents=True)
    (package / "theory" / "partition.py").write_text("a = 1\nb = 2\nc = 3\n")
    (package / "helper.py").write_text("x = 1\n")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    for step in (["init", "-q"], ["add", "."], ["commit", "-qm", "one"]):
        subprocess.run(git + step, cwd=tmp_path, check=True)
    (package / "theory" / "partition.py").write_text("a = 1\nb = 20\nc = 3\nd = 4\n")
    (package / "helper.py").write_text("x = 2\n")
    monkeypatch.setattr(mutation, "REPO", tmp_path)
    assert mutation.changed_modules("HEAD") == ["theory/partition.py"]
    assert "helper.py" in capsys.readouterr().err
    assert mutation.changed_lines("theory/partition.py", "HEAD") == {2, 4}
    with pytest.raises(SystemExit, match="--diff nosuchrev"):
        mutation.changed_lines("theory/partition.py", "nosuchrev")


def test_docs_list_every_module_that_was_never_mutated():
    """docs/testing.md names every Python file of the package outside MODULES."""
    text = (REPO / "docs" / "testing.md").read_text()
    section = text.split("### What was never mutated", 1)[1]
    package = REPO / "analysis" / "tapcell"
    never = [str(p.relative_to(package)) for p in package.rglob("*.py")
             if "__pycache__" not in p.parts and str(p.relative_to(package)) not in
             mutation.MODULES and p.name != "__main__.py"
             and str(p.relative_to(package)) != "__init__.py"]
    missing = [name for name in never if f"`{Path(name).stem}`" not in section]
    assert not missing, f"docs/testing.md does not list as never mutated: {missing}"


def test_a_pack_is_dirty_only_for_changes_to_what_the_tests_read(tmp_path):
    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)
    git("init", "-q")
    git("config", "user.email", "t@t"), git("config", "user.name", "t")
    (tmp_path / "analysis").mkdir(), (tmp_path / "runs").mkdir()
    (tmp_path / "analysis" / "m.py").write_text("x = 1\n")
    (tmp_path / "runs" / "carry.txt").write_text("tap 1\n")
    git("add", "."), git("commit", "-q", "-m", "one")
    head = subprocess.run(["git", "-C", str(tmp_path), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip()
    (tmp_path / "runs" / "carry.txt").write_text("tap 2\n")     # a DEM carry moves on
    assert mutation.git_describe(tmp_path, ("analysis",)) == head
    (tmp_path / "analysis" / "m.py").write_text("x = 2\n")
    assert mutation.git_describe(tmp_path, ("analysis",)) == head + "-dirty"
    assert mutation.git_describe(tmp_path / "nothing", ("analysis",)) == "unknown"
