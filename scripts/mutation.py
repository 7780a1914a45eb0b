#!/usr/bin/env python3
"""Mutation testing of the Python core with cosmic-ray: every mutant of a module is run
against that module's tests, in a scratch copy of the checkout (the working tree is
never touched, so runs and the workflow beside it are safe).

    .venv/bin/python scripts/mutation.py [MODULE ...] [--out out/mutation] [--list]
        [--retest [--only OPERATOR:OCCURRENCE ...]] [--pack] [--carry runs/mutation]
    .venv/bin/python scripts/mutation.py --diff REV [MODULE ...]

--diff REV mutates only the lines that differ from REV (the working tree's, so a change
not committed yet counts), in sessions of their own (OUT/diff/MODULE): without MODULE,
every module of MODULES that changed.  A change costs minutes, not the module's hours.
With --retest, the survivors of those sessions run again.

MODULE is a path under analysis/tapcell (theory/partition.py, dem/runner.py, ...);
without one, every module of MODULES.  Per module it prints and writes to
OUT/scores.txt `MODULE: mutation score: K killed of M (S survived, T timeouts)`,
and the surviving mutants' diffs to OUT/MODULE/survivors.txt.  A session is kept in
OUT/MODULE/session.sqlite: run the command again to go on where a stopped one ended
(against the tests as they are then; the module itself must be unchanged).  Each mutant
runs its module's tests quickest first, stopping at the first failure; each test may
take ten times its unmutated time (at least 20 s: scripts/mutation_limits.py), so a
mutant that loops costs seconds, and counts as killed.  A running session prints its
progress every ten minutes; stopped (SIGTERM, SIGHUP, Ctrl-C), it stops its tests too.
A session lives on one machine: `--pack` writes each module's results so far (a running
session's too) and its equivalent.txt and retested.txt into CARRY/MODULE, to be
committed; a new session (or a retest) of a module with a carry there starts from it.
Needs the `mutation` extra (pip install -e 'analysis[mutation]').  Not part of CI: a
tool to run before a change to the core lands (docs/testing.md).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shlex
import shutil
import sqlite3
import subprocess
import sys
from contextlib import closing
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
CARRY = REPO / "runs" / "mutation"      # sessions packed to be committed (--pack)

# Each module with the tests that exercise it (fast ones: every mutant runs them).
MODULES = {
    "theory/partition.py": ["tests/test_partition.py", "tests/test_edwards.py"],
    "theory/edwards.py": ["tests/test_edwards.py"],
    "theory/model.py": ["tests/test_edwards.py", "tests/test_configurations.py",
                        "tests/test_minimal_areas.py"],
    "theory/joint_partition.py": ["tests/test_coupled.py"],
    "theory/joint_ensemble.py": ["tests/test_coupled.py", "tests/test_joint_exchange.py"],
    "theory/joint_saddle.py": ["tests/test_joint_exchange.py"],
    **{f"theory/couplings/{name}.py": ["tests/test_couplings.py", "tests/test_coupled.py",
                                       "tests/test_joint_exchange.py"]
       for name in ("base", "independent", "equal_height", "equal_c", "exchange", "own_x")},
    "theory/montecarlo.py": ["tests/test_montecarlo.py"],
    "dem/runfolder.py": ["tests/test_carry.py", "tests/test_run_types.py"],
    "dem/windows.py": ["tests/test_carry.py", "tests/test_run_types.py"],
    "dem/cell.py": ["tests/test_run_types.py", "tests/test_docstrings.py",
                    "tests/test_cell_variables.py"],
    "dem/runner.py": ["tests/test_runner.py"],
    "dem/carry.py": ["tests/test_carry.py", "tests/test_wall_switches.py"],
    # the study, along its seams (pipeline/study.py re-exports them)
    **{f"pipeline/{name}.py": ["tests/test_study.py", "tests/test_paper_study_page.py"]
       for name in ("study_statistics", "study_predictions", "study_report",
                    "study_control")},
    "pipeline/plan.py": ["tests/test_plan.py", "tests/test_study.py",
                         "tests/test_paper_study_page.py"],
    "stats.py": ["tests/test_stats.py", "tests/test_study.py"],
}

# Operators left out, a cost bound: bit and shift operators (on floats they raise
# TypeError at once, `1.5 | 2.0`; on the integers of indices and counts they are valid
# mutants, left untested: docs/testing.md says so).  //, % and ** run on floats like any
# arithmetic, and are run.
EXCLUDED_OPERATORS = [
    r"core/ReplaceBinaryOperator_.*_(BitOr|BitAnd|BitXor|RShift|LShift)",
    r"core/ReplaceBinaryOperator_(BitOr|BitAnd|BitXor|RShift|LShift)_.*",
]

DURATION_LINE = re.compile(r"^(\d+(?:\.\d+)?)s (setup|call|teardown)\s+(\S.*)$")

BASELINE_TIMEOUT = 600.0   # seconds a test may take unmutated, when it is timed
PROGRESS_EVERY = 600.0     # seconds between two progress lines of a session
TEST_LIMIT_FLOOR = 20.0    # seconds any one test may take in a mutant (test_limits)

# What the tests read of the checkout (the study page's tests read docs/ and README.md,
# the deck variables' tests lmp_driver/ and CMakeLists.txt).
COPIED = ("analysis", "tests", "inputs", "workflow", "scripts", "docs", "README.md",
          "pytest.ini", "lmp_driver", "CMakeLists.txt")


def scratch_copy(target: Path) -> None:
    """The parts of the checkout the tests read, copied fresh (no .venv, build, out)."""
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    for name in COPIED:
        source = REPO / name
        if source.is_dir():
            shutil.copytree(source, target / name,
                            ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(source, target / name)


def tests_command(tests: list[str], timeout: float) -> str:
    """The command every mutant of a module is tested with: its tests, first failure ends."""
    return (f"{PYTHON} -m pytest -x -q -p no:cacheprovider -p no:randomly "
            f"-p mutation_limits --timeout {int(timeout)} "
            + " ".join(shlex.quote(t) for t in tests))


def parse_durations(report: str) -> dict[str, float]:
    """Seconds per test (setup, call and teardown summed) from pytest's
    `--durations=0 -vv` lines such as `1.23s call     tests/test_x.py::test_y[a]`."""
    seconds: dict[str, float] = {}
    for line in report.splitlines():
        match = DURATION_LINE.match(line.strip())
        if match:
            node = match.group(3)
            seconds[node] = seconds.get(node, 0.0) + float(match.group(1))
    return seconds


def fastest_first(tests: list[str], tree: Path, env: dict,
                  timeout: float = BASELINE_TIMEOUT) -> tuple[list[str], dict[str, float]]:
    """Every test id of `tests`, quickest first (timed once, unmutated), and each one's
    seconds: with -x a killed mutant stops at its first failing test, so the quick tests
    kill most mutants in seconds and only a survivor pays for the slow ones.  Fails if
    the tests fail unmutated."""
    command = shlex.split(tests_command(tests, timeout))
    collected = run(command + ["--collect-only"], tree, env)      # -q: one id a line
    nodes = [line for line in collected.stdout.splitlines() if "::" in line]
    baseline = run(command + ["--durations=0", "--durations-min=0", "-vv"], tree, env)
    if collected.returncode != 0 or baseline.returncode != 0 or not nodes:
        raise SystemExit(f"mutation: the tests fail unmutated ({' '.join(tests)}):\n"
                         f"{collected.stdout[-1000:]}{baseline.stdout[-2000:]}")
    seconds = parse_durations(baseline.stdout)
    order = sorted(nodes, key=lambda node: seconds.get(node, 0.0))   # stable: ties keep order
    return order, {node: seconds.get(node, 0.0) for node in order}


def mutant_timeouts(seconds: dict[str, float]) -> tuple[float, float]:
    """(seconds a test may take, seconds all of a mutant's tests may take), from the
    unmutated times: a mutant that loops is stopped (and counted as killed) after ten
    times the slowest test or four times the whole set, not after a fixed ten minutes
    (the floors leave room for a machine busy with other work)."""
    slowest = max(seconds.values(), default=0.0)
    return max(60.0, 10.0 * slowest), max(120.0, 4.0 * sum(seconds.values()))


def test_limits(seconds: dict[str, float]) -> dict[str, float]:
    """Each test's own limit, ten times its unmutated time and at least TEST_LIMIT_FLOOR
    (scripts/mutation_limits.py applies them)."""
    return {node: max(TEST_LIMIT_FLOOR, 10.0 * time) for node, time in seconds.items()}


def limited_env(tree: Path, work: Path, seconds: dict[str, float]) -> dict:
    """The environment of a module's mutants: the scratch copy's package and
    scripts/mutation_limits.py importable, and each test's limit in work/limits.json."""
    limits = work / "limits.json"
    limits.write_text(json.dumps(test_limits(seconds), indent=0))
    return {**os.environ, "MUTATION_TEST_LIMITS": str(limits),
            "PYTHONPATH": f"{tree / 'analysis'}{os.pathsep}{tree / 'scripts'}"}


def config_text(module: str, tests: list[str], test_timeout: float,
                whole_timeout: float) -> str:
    test_command = tests_command(tests, test_timeout)
    excluded = ", ".join(json.dumps(p) for p in EXCLUDED_OPERATORS)
    return (f"[cosmic-ray]\n"
            f"module-path = \"analysis/tapcell/{module}\"\n"
            f"timeout = {whole_timeout}\n"
            f"excluded-modules = []\n"
            f"test-command = {json.dumps(test_command)}\n\n"
            f"[cosmic-ray.distributor]\nname = \"local\"\n\n"
            f"[cosmic-ray.filters.operators-filter]\nexclude-operators = [{excluded}]\n")


def run(command: list, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)


def read_only(session: Path, timeout: float = 5.0):
    """A read-only connection to a cosmic-ray session, closed on leaving its `with`: a
    running session can be read beside it (timeout: seconds to wait for its lock)."""
    return closing(sqlite3.connect(f"file:{session}?mode=ro", uri=True, timeout=timeout))


def progress(session: Path) -> tuple[int, int]:
    """(mutants run, mutants to run in all) of a cosmic-ray session: those of the
    operators left out (recorded as skipped) are in neither."""
    with read_only(session) as db:
        skipped, run_ = db.execute(
            "SELECT COALESCE(SUM(worker_outcome = 'SKIPPED'), 0), "
            "COALESCE(SUM(worker_outcome != 'SKIPPED'), 0) FROM work_results").fetchone()
        items = db.execute("SELECT COUNT(*) FROM work_items").fetchone()[0]
    return run_, items - skipped


def run_with_progress(command: list, cwd: Path, env: dict, session: Path, module: str,
                      every: float = PROGRESS_EVERY) -> subprocess.CompletedProcess:
    """run(), printing `MODULE: K of M mutants run` every `every` seconds meanwhile (no
    line without a session); stopped, it stops the command's whole tree."""
    with subprocess.Popen(command, cwd=cwd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as process:
        try:
            while True:
                try:
                    stdout, stderr = process.communicate(timeout=every)
                    break
                except subprocess.TimeoutExpired:
                    if session is not None:
                        done, total = progress(session)
                        print(f"{module}: {done} of {total} mutants run", flush=True)
        except BaseException:      # stopped (SIGTERM, SIGHUP, Ctrl-C): no test left running
            stop_tree(process.pid)
            raise
    return subprocess.CompletedProcess(command, process.returncode, stdout, stderr)


def descendants(pid: int) -> list[int]:
    """Every process below pid, read from /proc: cosmic-ray starts each mutant's tests in
    a session of their own, so stopping its process group would leave them running."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:            # ended meanwhile
            continue
        # "pid (name) state ppid ...": the name may hold spaces and parentheses
        parents[int(stat.parent.name)] = int(text[text.rindex(")") + 2:].split()[1])
    found, frontier = [], [pid]
    while frontier:
        children = [child for child, parent in parents.items() if parent in frontier]
        found += children
        frontier = children
    return found


def stop_tree(pid: int) -> None:
    """SIGTERM to pid and everything below it, found before any is stopped (a stopped
    parent's children would pass to init and be lost from the tree)."""
    import signal
    for member in [pid] + descendants(pid):
        try:
            os.kill(member, signal.SIGTERM)
        except ProcessLookupError:
            pass


def score(dump: str) -> tuple[int, int, int, int]:
    """(killed, run, survived, timeouts) from cosmic-ray dump's lines: the mutants that
    were run (those of the operators left out are skipped, and not counted)."""
    killed = survived = timeouts = 0
    for line in dump.splitlines():
        _, result = json.loads(line)
        if not result or result.get("worker_outcome") == "skipped":
            continue
        if result.get("worker_outcome") != "normal":
            timeouts += 1             # a hang or a crash of the tests: counted as killed
        elif result.get("test_outcome") == "survived":
            survived += 1
        else:
            killed += 1
    return killed + timeouts, killed + timeouts + survived, survived, timeouts


HUNK = re.compile(r"^@@ -\d+(?:,\d+)? \+(\d+)(?:,(\d+))? @@")


def parse_changed_lines(diff: str) -> set[int]:
    """The new file's line numbers that `git diff -U0` shows added or changed (a hunk
    that only removes lines adds none)."""
    lines = set()
    for text in diff.splitlines():
        match = HUNK.match(text)
        if match:
            start, count = int(match.group(1)), int(match.group(2) or 1)
            lines.update(range(start, start + count))
    return lines


def git_diff(rev: str, *options: str, path: str = "analysis/tapcell") -> str:
    """`git diff OPTIONS REV -- PATH` of the working tree; SystemExit naming REV if git
    refuses it."""
    done = subprocess.run(["git", "diff", *options, rev, "--", path], cwd=REPO,
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"mutation: --diff {rev}: {done.stderr.strip() or 'git diff failed'}")
    return done.stdout


def changed_lines(module: str, rev: str) -> set[int]:
    """Lines of the module that differ from REV in the working tree."""
    return parse_changed_lines(git_diff(rev, "-U0", "--no-color",
                                        path=str(module_source(module).relative_to(REPO))))


def skip_unchanged(session: Path, lines: set[int], rev: str) -> tuple[int, int]:
    """Every mutant of session not run yet that touches none of `lines` is marked
    skipped (as cosmic-ray's filters mark theirs); returns (to run, skipped)."""
    with closing(sqlite3.connect(session)) as db, db:
        pending = db.execute(
            "SELECT s.job_id, s.start_pos_row, s.end_pos_row FROM mutation_specs s "
            "LEFT JOIN work_results r ON s.job_id = r.job_id WHERE r.job_id IS NULL").fetchall()
        skipped = [job for job, first, last in pending
                   if not lines & set(range(first, last + 1))]
        db.executemany("INSERT INTO work_results (worker_outcome, output, test_outcome, diff, "
                       "job_id) VALUES ('SKIPPED', ?, NULL, NULL, ?)",
                       [(f"unchanged since {rev}", job) for job in skipped])
    return len(pending) - len(skipped), len(skipped)


def work_folder(out: Path, module: str) -> Path:
    """OUT/theory_partition for theory/partition.py: the module's session and scratch copy."""
    return out / module.replace("/", "_").removesuffix(".py")


def module_source(module: str) -> Path:
    return REPO / "analysis" / "tapcell" / module


def mutant_name(mutation: dict) -> str:
    """OPERATOR:OCCURRENCE, as --only takes it."""
    return f"{mutation['operator_name']}:{mutation['occurrence']}"


def check_unchanged(module: str, work: Path) -> None:
    """A session's mutants are positions in the module as it was: valid only while the
    module is unchanged (everything else, the tests above all, is taken as it is now)."""
    kept = work / "module.txt"
    if not kept.exists() or kept.read_text() != module_source(module).read_text():
        raise SystemExit(f"mutation: {module} changed since its session: run it again "
                         f"(remove {work})")


def new_session(module: str, work: Path, tree: Path, env: dict, config: Path,
                carry: Path) -> None:
    """work/session.sqlite for module: cosmic-ray's mutants of it, those of the operators
    left out marked skipped, and the results of carry/MODULE if there is one (unpack).
    Made under another name and renamed when whole: a session that failed halfway would
    be taken for one begun, and its carry never read."""
    (work / "module.txt").write_text(module_source(module).read_text())
    making = work / "session.sqlite.new"
    making.unlink(missing_ok=True)
    bin_dir = Path(PYTHON).parent
    for step in ([str(bin_dir / "cosmic-ray"), "init", str(config), str(making)],
                 [str(bin_dir / "cr-filter-operators"), str(making), str(config)]):
        done = run(step, tree, env)
        if done.returncode != 0:
            raise SystemExit(f"mutation: {module}: {' '.join(step[:2])} failed:\n"
                             f"{done.stdout[-2000:]}{done.stderr[-2000:]}")
    carried = carry / work.name if carry is not None else None
    if carried is not None and (carried / RECORD).exists():
        print(unpack(module, carried, work, making), flush=True)
    making.rename(work / "session.sqlite")


def diff_session(work: Path, module: str, rev: str) -> set[int]:
    """The lines of a --diff session: a session made for another REV or other lines is
    removed, to be made anew."""
    lines = changed_lines(module, rev)
    key = json.dumps({"rev": rev, "lines": sorted(lines)})
    if (work / "diff.json").exists() and (work / "diff.json").read_text() != key:
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    (work / "diff.json").write_text(key)
    return lines


def mutate(module: str, out: Path, timeout: float, carry: Path = CARRY,
           diff: str | None = None) -> str:
    work = work_folder(out / "diff" if diff else out, module)
    lines = diff_session(work, module, diff) if diff else None
    tree = work / "tree"
    session = work / "session.sqlite"
    fresh = not session.exists()
    work.mkdir(parents=True, exist_ok=True)
    if not fresh:      # its mutants are positions in the module as it was
        check_unchanged(module, work)
    # Copied afresh each time: a stopped session can leave its last mutant in the copy,
    # and a resumed one runs the tests as they are now, quickest first.
    scratch_copy(tree)
    config = work / "config.toml"
    order, seconds = fastest_first(MODULES[module], tree, limited_env(tree, work, {}))
    env = limited_env(tree, work, seconds)
    test_timeout, whole_timeout = (timeout, timeout) if timeout else mutant_timeouts(seconds)
    config.write_text(config_text(module, order, test_timeout, whole_timeout))
    bin_dir = Path(PYTHON).parent
    if fresh:
        # a --diff session is its own: the module's whole carry is not its results
        new_session(module, work, tree, env, config, None if diff else carry)
        if diff:
            to_run, skipped = skip_unchanged(session, lines, diff)
            print(f"{module}: {to_run} mutants on the {len(lines)} lines changed since "
                  f"{diff} ({skipped} elsewhere skipped)", flush=True)
    print(f"{module}: {len(order)} tests, {sum(seconds.values()):.0f} s unmutated; a "
          f"mutant's tests may take {whole_timeout:.0f} s, each {test_timeout:.0f} s",
          flush=True)
    execute = [str(bin_dir / "cosmic-ray"), "exec", str(config), str(session)]
    done = run_with_progress(execute, tree, env, session, module)
    if done.returncode != 0:
        raise SystemExit(f"mutation: {module}: cosmic-ray exec failed:\n"
                         f"{done.stdout[-2000:]}{done.stderr[-2000:]}")
    report = run([str(bin_dir / "cr-report"), str(session)], tree, env).stdout
    (work / "report.txt").write_text(report)
    survivors = run([str(bin_dir / "cr-report"), "--show-diff", "--surviving-only",
                     str(session)], tree, env).stdout
    (work / "survivors.txt").write_text(survivors)
    dump = run([str(bin_dir / "cosmic-ray"), "dump", str(session)], tree, env).stdout
    killed, total, survived, timeouts = score(dump)
    where = f" on the lines changed since {diff}" if diff else ""
    return (f"{module}: mutation score{where}: {killed} killed of {total} ({survived} "
            f"survived, {timeouts} timeouts)")


def retest(module: str, out: Path, timeout: float, only=None, carry: Path = CARRY) -> str:
    """The survivors of module's session run again against the tests as they are now
    (each with cosmic-ray mutate-and-test in the scratch tree, its tests copied fresh):
    a test written for a survivor is seen to kill it without running every mutant again.
    Writes OUT/MODULE/retested.txt: each survivor and whether it is killed now.  `only`:
    the survivors to retest, as OPERATOR:OCCURRENCE (the others are left out); without
    it, every survivor but those of OUT/MODULE/equivalent.txt (classed_equivalent).
    Without a session here, the one packed in carry/MODULE is unpacked first."""
    work = work_folder(out, module)
    tree, session = work / "tree", work / "session.sqlite"
    carried = carry is not None and (carry / work.name / RECORD).exists()
    if not session.exists() and not carried:
        packed = f", and none packed in {carry / work.name}" if carry is not None else ""
        raise SystemExit(f"mutation: {module}: no session to retest (run it first){packed}")
    if session.exists():
        check_unchanged(module, work)
    work.mkdir(parents=True, exist_ok=True)
    scratch_copy(tree)
    env = limited_env(tree, work, {})
    if not session.exists():      # the timeouts are exec's: a retest sets its own
        config = work / "config.toml"
        config.write_text(config_text(module, MODULES[module], 60.0, 120.0))
        new_session(module, work, tree, env, config, carry)
    bin_dir = Path(PYTHON).parent
    dump = run([str(bin_dir / "cosmic-ray"), "dump", str(session)], tree, env).stdout
    survivors = []
    for row in dump.splitlines():
        job, result = json.loads(row)
        if result and result.get("test_outcome") == "survived":
            survivors.append(job["mutations"][0])
    unknown = sorted(set(only or ()) - {mutant_name(m) for m in survivors})
    if unknown:      # checked before the tests are timed: a typo costs nothing
        raise SystemExit(f"mutation: {module}: not a survivor of its session: "
                         f"{', '.join(unknown)}")
    equivalent = set() if only else classed_equivalent(work)
    unknown = sorted(equivalent - {mutant_name(m) for m in survivors})
    if unknown:
        raise SystemExit(f"mutation: {module}: {work / 'equivalent.txt'} names what is not "
                         f"a survivor of its session: {', '.join(unknown)}")
    order, seconds = fastest_first(MODULES[module], tree, env)
    env = limited_env(tree, work, seconds)
    test_command = tests_command(order, timeout or mutant_timeouts(seconds)[0])
    lines, killed, total = [], 0, 0
    retested = work / "retested.txt"
    kept = retested.read_text() if only and retested.exists() else ""
    for mutation in survivors:
        if (only and mutant_name(mutation) not in only) or mutant_name(mutation) in equivalent:
            continue
        done = run_with_progress(
            [str(bin_dir / "cosmic-ray"), "mutate-and-test", mutation["module_path"],
             mutation["operator_name"], str(mutation["occurrence"]), test_command],
            tree, env, None, module)
        outcome = json.loads(done.stdout.strip().splitlines()[-1]).get("test_outcome")
        total += 1
        killed += outcome == "killed"
        lines.append(f"{mutation['operator_name']} {mutation['occurrence']} line "
                     f"{mutation['start_pos'][0]}: {outcome}")
        # written after each one: a retest stopped midway keeps what it found
        retested.write_text(merge_retested(kept, lines))
    left_out = f" ({len(equivalent)} classed equivalent left out)" if equivalent else ""
    return f"{module}: survivors retested: {killed} of {total} killed now{left_out}"


# A carry of a session: what it is of (record.json), the mutants run with their results
# (results.jsonl, one a line, by name) and the survivors' classes and retests as they were.
RECORD, RESULTS = "record.json", "results.jsonl"
CARRIED_NOTES = ("equivalent.txt", "retested.txt")
OUTPUT_KEPT = 600      # characters of a mutant's test output kept: its last lines


def source_digest(module: str) -> str:
    return hashlib.sha256(module_source(module).read_bytes()).hexdigest()


def cosmic_ray_version() -> str:
    from importlib.metadata import version
    return version("cosmic-ray")


def session_results(session: Path) -> list[dict]:
    """Each mutant of a session that was run (not those skipped), sorted by name: its
    name, line, outcomes as cosmic-ray stores them, the end of its tests' output and its
    diff.  Read-only, so a running session can be read."""
    with read_only(session, timeout=60) as db:
        rows = db.execute(
            "SELECT s.operator_name, s.occurrence, s.start_pos_row, r.worker_outcome, "
            "r.test_outcome, r.output, r.diff FROM mutation_specs s JOIN work_results r "
            "ON s.job_id = r.job_id WHERE r.worker_outcome != 'SKIPPED'").fetchall()
    results = [{"mutant": f"{operator}:{occurrence}", "line": line,
                "worker_outcome": worker, "test_outcome": test,
                "output": (output or "")[-OUTPUT_KEPT:], "diff": diff}
               for operator, occurrence, line, worker, test, output, diff in rows]
    return sorted(results, key=lambda result: result["mutant"])


def git_describe() -> str:
    done = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"],
                          capture_output=True, text=True)
    return done.stdout.strip() or "unknown"


def pack(module: str, out: Path, carry: Path) -> str:
    """module's session so far (a running one too) into carry/MODULE, replacing what was
    there only once the new carry is whole."""
    work = work_folder(out, module)
    session = work / "session.sqlite"
    if not session.exists():
        raise SystemExit(f"mutation: {module}: no session to pack ({session})")
    check_unchanged(module, work)
    try:
        results = session_results(session)
        total = progress(session)[1]
    except sqlite3.Error as err:
        raise SystemExit(f"mutation: {module}: cannot read {session} ({err}): nothing "
                         f"was packed") from None
    record = {"module": module, "sha256": source_digest(module),
              "cosmic_ray": cosmic_ray_version(), "mutants": total, "run": len(results),
              "commit": git_describe()}
    files = {RECORD: json.dumps(record, indent=1) + "\n",
             RESULTS: "".join(json.dumps(result, sort_keys=True) + "\n"
                              for result in results)}
    files.update({name: (work / name).read_text() for name in CARRIED_NOTES
                  if (work / name).exists()})
    target = carry / work.name
    write_whole(target, files)
    return f"{module}: {len(results)} of {total} mutants' results packed into {target}"


def write_whole(target: Path, files: dict[str, str]) -> None:
    """The folder target holding exactly `files` (name: text): written beside it, then
    put in its place; a full disk or a kill leaves the folder as it was."""
    staged = target.with_name(f".{target.name}.packing")
    old = target.with_name(f".{target.name}.old")
    if old.exists() and not target.exists():      # a pack killed between its renames
        old.rename(target)
    for leftover in (staged, old):
        shutil.rmtree(leftover, ignore_errors=True)
    try:
        staged.mkdir(parents=True)
        for name, text in files.items():
            with open(staged / name, "w") as file:
                file.write(text)
                file.flush()
                os.fsync(file.fileno())
        if target.exists():
            target.rename(old)
        staged.rename(target)
    except OSError as err:
        shutil.rmtree(staged, ignore_errors=True)
        if old.exists() and not target.exists():
            old.rename(target)
        raise SystemExit(f"mutation: cannot pack into {target} ({err.strerror or err}): "
                         f"what was there is as it was") from None
    shutil.rmtree(old, ignore_errors=True)


def unpack(module: str, carried: Path, work: Path, session: Path) -> str:
    """The results packed in `carried` written into a new session of module (made by
    cosmic-ray init and the operators' filter), with its equivalent.txt and retested.txt
    where work has none; refused, with nothing written, for a carry of another version of
    the module or of cosmic-ray, or one that names a mutant the session does not have."""
    def refuse(why):
        raise SystemExit(f"mutation: {carried}: {why}")
    try:
        record = json.loads((carried / RECORD).read_text())
        results = [json.loads(line) for line in
                   (carried / RESULTS).read_text().splitlines() if line.strip()]
    except (OSError, ValueError) as err:
        refuse(f"cannot be read ({err})")
    fields = {"mutant", "line", "worker_outcome", "test_outcome", "output", "diff"}
    if not isinstance(record, dict) or not all(
            isinstance(result, dict) and fields <= result.keys() for result in results):
        refuse(f"its {RECORD} or {RESULTS} is not a pack's (fields: {', '.join(sorted(fields))})")
    if record.get("module") != module or record.get("sha256") != source_digest(module):
        refuse(f"a session of {record.get('module')} as it was at {record.get('commit')}, "
               f"not of {module} as it is now (check that commit out, or remove the carry "
               f"to start afresh)")
    if record.get("cosmic_ray") != cosmic_ray_version():
        refuse(f"packed with cosmic-ray {record.get('cosmic_ray')}, whose mutants may be "
               f"numbered otherwise than {cosmic_ray_version()}'s")
    if len(results) != record.get("run"):
        refuse(f"{RESULTS} holds {len(results)} results, {RECORD} says {record.get('run')}")
    with closing(sqlite3.connect(session)) as db:
        jobs = {f"{operator}:{occurrence}": (job, line) for operator, occurrence, line, job
                in db.execute("SELECT operator_name, occurrence, start_pos_row, job_id "
                              "FROM mutation_specs")}
        skipped = {job for (job,) in db.execute(
            "SELECT job_id FROM work_results WHERE worker_outcome = 'SKIPPED'")}
        rows = []
        for result in results:
            job, line = jobs.get(result["mutant"], (None, None))
            if job is None or job in skipped or line != result["line"]:
                refuse(f"{result['mutant']} (line {result['line']}) is no mutant this "
                       f"session runs")
            rows.append((result["worker_outcome"], result["output"],
                         result["test_outcome"], result["diff"], job))
        with db:
            db.executemany("INSERT INTO work_results (worker_outcome, output, test_outcome, "
                           "diff, job_id) VALUES (?, ?, ?, ?, ?)", rows)
    for name in CARRIED_NOTES:
        if (carried / name).exists() and not (work / name).exists():
            shutil.copy2(carried / name, work / name)
    return (f"{module}: {len(results)} of {record.get('mutants')} mutants' results "
            f"unpacked from {carried} (packed at {record.get('commit')})")


def classed_equivalent(work: Path) -> set[str]:
    """The survivors of a session classed as equivalent, OPERATOR:OCCURRENCE one a line
    in OUT/MODULE/equivalent.txt (after a # a comment): a --retest without --only
    leaves them out, as no test can kill them."""
    listed = work / "equivalent.txt"
    if not listed.exists():
        return set()
    return {line.split("#", 1)[0].strip() for line in listed.read_text().splitlines()} - {""}


def merge_retested(kept: str, lines: list[str]) -> str:
    """retested.txt with `lines` (`OPERATOR OCCURRENCE line N: outcome`) in place of the
    kept lines of the same mutants: a --retest --only of a few survivors keeps what an
    earlier retest found for the others."""
    def mutant(line):
        return tuple(line.split()[:2])
    new = {mutant(line): line for line in lines}
    merged = [new.pop(mutant(line), line) for line in kept.splitlines() if line.strip()]
    return "\n".join(merged + list(new.values())) + "\n"


def changed_modules(rev: str) -> list[str]:
    """The modules of MODULES that differ from REV; the package's other changed files,
    which have no tests listed to mutate them with, are named on stderr."""
    changed = [name.removeprefix("analysis/tapcell/")
               for name in git_diff(rev, "--name-only").split() if name.endswith(".py")]
    others = [name for name in changed if name not in MODULES]
    if others:
        print(f"mutation: changed since {rev}, not in MODULES (no tests listed): "
              f"{', '.join(others)}", file=sys.stderr)
    return [name for name in changed if name in MODULES]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help="paths under analysis/tapcell")
    parser.add_argument("--out", type=Path, default=REPO / "out" / "mutation")
    parser.add_argument("--timeout", type=float, default=None,
                        help="seconds a mutant's tests may take (a hang is a kill); "
                             "default: from the unmutated times (mutant_timeouts)")
    parser.add_argument("--list", action="store_true", help="the modules and their tests")
    parser.add_argument("--retest", action="store_true",
                        help="run each module's survivors again against the tests of now")
    parser.add_argument("--only", nargs="+", metavar="OPERATOR:OCCURRENCE",
                        help="with --retest: only these survivors (as in retested.txt)")
    parser.add_argument("--pack", action="store_true",
                        help="pack each module's session so far into CARRY/MODULE")
    parser.add_argument("--diff", metavar="REV",
                        help="mutate only the lines changed since REV (a commit, a branch)")
    parser.add_argument("--carry", type=Path, default=CARRY,
                        help="where --pack writes and a new session reads its carry "
                             "(default: runs/mutation)")
    args = parser.parse_args()
    if args.list:
        for module, tests in MODULES.items():
            print(f"{module}: {' '.join(tests)}")
        return 0
    if args.only and not args.retest:
        parser.error("--only goes with --retest")
    if args.pack and args.retest:
        parser.error("--pack packs a session; it does not go with --retest")
    if args.diff and args.pack:
        parser.error("--diff makes sessions of its own, not packed: it goes without --pack")
    unknown = [m for m in args.modules if m not in MODULES]
    if unknown:
        parser.error(f"not a module of MODULES: {', '.join(unknown)} (--list)")
    if shutil.which("cosmic-ray", path=str(Path(PYTHON).parent)) is None:
        parser.error("cosmic-ray is not installed here (pip install -e 'analysis[mutation]')")
    args.out.mkdir(parents=True, exist_ok=True)
    import signal
    for stop in (signal.SIGTERM, signal.SIGHUP):      # stopped: unwind, stopping the tests
        signal.signal(stop, lambda number, frame: sys.exit(128 + number))
    if args.pack:
        modules = args.modules or [module for module in MODULES
                                   if (work_folder(args.out, module) / "session.sqlite").exists()]
        for module in modules:
            print(pack(module, args.out, args.carry), flush=True)
        return 0
    modules = args.modules or list(MODULES)
    if args.diff and not args.modules:
        modules = changed_modules(args.diff)
        if not modules:
            print(f"mutation: no module of MODULES changed since {args.diff}")
            return 0
    for module in modules:
        # a --diff session is its own: never started from the module's whole carry
        line = (retest(module, args.out / "diff" if args.diff else args.out, args.timeout,
                       args.only, None if args.diff else args.carry) if args.retest
                else mutate(module, args.out, args.timeout, args.carry, diff=args.diff))
        print(line, flush=True)
        with open(args.out / "scores.txt", "a") as scores:
            scores.write(line + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
