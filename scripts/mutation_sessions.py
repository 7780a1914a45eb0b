"""A cosmic-ray session of scripts/mutation.py as it lies on disk, and its carry: read
(progress, score, session_results), the lines a --diff leaves out marked skipped
(parse_changed_lines, skip_unchanged), and the carry of runs/mutation/MODULE written
whole (write_whole) and loaded into a new session (load_carry), with the survivors'
classes (classed_equivalent) and retests (merge_retested).  Also a session run with
its progress, and the process tree it stops when stopped (run_with_progress,
descendants, stop_tree)."""

from __future__ import annotations

import json
import os
import re
import shutil
import sqlite3
import subprocess
from contextlib import closing
from pathlib import Path

PROGRESS_EVERY = 600.0     # seconds between two progress lines of a session

# A carry of a session: what it is of (record.json), the mutants run with their results
# (results.jsonl, one a line, by name) and the survivors' classes and retests as they were.
RECORD, RESULTS = "record.json", "results.jsonl"
CARRIED_NOTES = ("equivalent.txt", "retested.txt")
OUTPUT_KEPT = 600      # characters of a mutant's test output kept: its last lines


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


def load_carry(module: str, carried: Path, work: Path, session: Path, digest: str,
               cosmic_ray: str) -> str:
    """The results packed in `carried` written into a new session of module (made by
    cosmic-ray init and the operators' filter), with its equivalent.txt and retested.txt
    where work has none; refused, with nothing written, for a carry of another version of
    the module (digest: the sha256 of its source now) or of cosmic-ray (cosmic_ray: the
    version here), or one that names a mutant the session does not have."""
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
    if record.get("module") != module or record.get("sha256") != digest:
        refuse(f"a session of {record.get('module')} as it was at {record.get('commit')}, "
               f"not of {module} as it is now (check that commit out, or remove the carry "
               f"to start afresh)")
    if record.get("cosmic_ray") != cosmic_ray:
        refuse(f"packed with cosmic-ray {record.get('cosmic_ray')}, whose mutants may be "
               f"numbered otherwise than {cosmic_ray}'s")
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
