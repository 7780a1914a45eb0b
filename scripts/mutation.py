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
tool to run before a change to the core lands (docs/testing.md).  Its parts:
mutation_timing.py (how a mutant's tests are run and timed), mutation_sessions.py (a
session on disk and its carry), mutation_limits.py (the per-test limits, a pytest plugin).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

# how a mutant is tested, and a session on disk with its carry (the tests read
# OUTPUT_KEPT, descendants, parse_durations and test_limits through this module)
sys.path.insert(0, str(Path(__file__).resolve().parent))
from mutation_timing import (PYTHON, fastest_first, limited_env,  # noqa: E402,F401
                             mutant_timeouts, parse_durations, run, test_limits,
                             tests_command)
from mutation_sessions import (CARRIED_NOTES, OUTPUT_KEPT, RECORD, RESULTS,  # noqa: E402,F401
                               classed_equivalent, descendants, load_carry, merge_retested,
                               parse_changed_lines, progress, run_with_progress, score,
                               session_results, skip_unchanged, write_whole)

REPO = Path(__file__).resolve().parents[1]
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
    "dem/carried_rows.py": ["tests/test_carry.py", "tests/test_run_types.py",
                            "tests/test_wall_switches.py"],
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
    # the protocol scan's rule (docs/protocol): it chooses the decks' protocol
    "pipeline/protocol_scan.py": ["tests/test_protocol_scan.py"],
    "pipeline/protocol_fillings.py": ["tests/test_protocol_scan.py"],
}

# Operators left out, a cost bound: bit and shift operators (on floats they raise
# TypeError at once, `1.5 | 2.0`; on the integers of indices and counts they are valid
# mutants, left untested: docs/testing.md says so).  //, % and ** run on floats like any
# arithmetic, and are run.
EXCLUDED_OPERATORS = [
    r"core/ReplaceBinaryOperator_.*_(BitOr|BitAnd|BitXor|RShift|LShift)",
    r"core/ReplaceBinaryOperator_(BitOr|BitAnd|BitXor|RShift|LShift)_.*",
]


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


def source_digest(module: str) -> str:
    return hashlib.sha256(module_source(module).read_bytes()).hexdigest()


def cosmic_ray_version() -> str:
    from importlib.metadata import version
    return version("cosmic-ray")


def git_describe(repo: Path = REPO, paths=COPIED) -> str:
    """The checkout's commit, with -dirty when a file the tests read (paths) differs from
    it: the carries that DEM runs write meanwhile (runs/) do not count."""
    head = subprocess.run(["git", "-C", str(repo), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip()
    if not head:
        return "unknown"
    changed = subprocess.run(["git", "-C", str(repo), "status", "--porcelain",
                              "--untracked-files=no", "--", *paths],
                             capture_output=True, text=True).stdout.strip()
    return head + ("-dirty" if changed else "")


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


def unpack(module: str, carried: Path, work: Path, session: Path) -> str:
    """mutation_sessions.load_carry for the module as it is now and this cosmic-ray."""
    return load_carry(module, carried, work, session, source_digest(module),
                      cosmic_ray_version())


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
