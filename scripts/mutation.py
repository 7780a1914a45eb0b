#!/usr/bin/env python3
"""Mutation testing of the Python core with cosmic-ray: every mutant of a module is run
against that module's tests, in a scratch copy of the checkout (the working tree is
never touched, so runs and the workflow beside it are safe).

    .venv/bin/python scripts/mutation.py [MODULE ...] [--out out/mutation] [--list]
        [--retest [--only OPERATOR:OCCURRENCE ...]]

MODULE is a path under analysis/tapcell (theory/partition.py, dem/runner.py, ...);
without one, every module of MODULES.  Per module it prints and writes to
OUT/scores.txt `MODULE: mutation score: K killed of M (S survived, T timeouts)`,
and the surviving mutants' diffs to OUT/MODULE/survivors.txt.  A session is kept in
OUT/MODULE/session.sqlite: run the command again to go on where a stopped one ended
(against the tests as they are then; the module itself must be unchanged).  Each mutant
runs its module's tests quickest first, stopping at the first failure.
Needs the `mutation` extra (pip install -e 'analysis[mutation]').  Not part of CI: a
tool to run before a change to the core lands (docs/testing.md).
"""

from __future__ import annotations

import argparse
import json
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable

# Each module with the tests that exercise it (fast ones: every mutant runs them).
MODULES = {
    "theory/partition.py": ["tests/test_partition.py", "tests/test_edwards.py"],
    "theory/edwards.py": ["tests/test_edwards.py"],
    "theory/model.py": ["tests/test_edwards.py", "tests/test_configurations.py",
                        "tests/test_minimal_areas.py"],
    "theory/joint_partition.py": ["tests/test_coupled.py"],
    "theory/joint_ensemble.py": ["tests/test_coupled.py", "tests/test_joint_exchange.py"],
    "theory/joint_saddle.py": ["tests/test_joint_exchange.py"],
    "theory/montecarlo.py": ["tests/test_montecarlo.py"],
    "dem/runfolder.py": ["tests/test_carry.py", "tests/test_run_types.py"],
    "dem/windows.py": ["tests/test_carry.py", "tests/test_run_types.py"],
    "dem/cell.py": ["tests/test_run_types.py", "tests/test_docstrings.py"],
    "dem/runner.py": ["tests/test_runner.py"],
    "dem/carry.py": ["tests/test_carry.py"],
    "pipeline/study.py": ["tests/test_study.py", "tests/test_paper_study_page.py"],
}

# Operators left out: replacing arithmetic by bit and shift operators, or + by ** and %,
# makes mutants that die at once on floats (TypeError), a cost without a finding.
EXCLUDED_OPERATORS = [
    r"core/ReplaceBinaryOperator_.*_(BitOr|BitAnd|BitXor|RShift|LShift)",
    r"core/ReplaceBinaryOperator_(BitOr|BitAnd|BitXor|RShift|LShift)_.*",
    r"core/ReplaceBinaryOperator_.*_(FloorDiv|Mod|Pow)",
]

DURATION_LINE = re.compile(r"^(\d+(?:\.\d+)?)s (setup|call|teardown)\s+(\S.*)$")

COPIED = ("analysis", "tests", "inputs", "workflow", "scripts", "pytest.ini")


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
            f"--timeout {int(timeout)} " + " ".join(shlex.quote(t) for t in tests))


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


def fastest_first(tests: list[str], tree: Path, env: dict, timeout: float) -> list[str]:
    """Every test id of `tests`, quickest first (timed once, unmutated): with -x a killed
    mutant stops at its first failing test, so the quick tests kill most mutants in
    seconds and only a survivor pays for the slow ones.  Fails if the tests fail
    unmutated."""
    command = shlex.split(tests_command(tests, timeout))
    collected = run(command + ["--collect-only"], tree, env)      # -q: one id a line
    nodes = [line for line in collected.stdout.splitlines() if "::" in line]
    baseline = run(command + ["--durations=0", "--durations-min=0", "-vv"], tree, env)
    if collected.returncode != 0 or baseline.returncode != 0 or not nodes:
        raise SystemExit(f"mutation: the tests fail unmutated ({' '.join(tests)}):\n"
                         f"{collected.stdout[-1000:]}{baseline.stdout[-2000:]}")
    seconds = parse_durations(baseline.stdout)
    return sorted(nodes, key=lambda node: seconds.get(node, 0.0))   # stable: ties keep order


def config_text(module: str, tests: list[str], timeout: float) -> str:
    test_command = tests_command(tests, timeout)
    excluded = ", ".join(json.dumps(p) for p in EXCLUDED_OPERATORS)
    return (f"[cosmic-ray]\n"
            f"module-path = \"analysis/tapcell/{module}\"\n"
            f"timeout = {timeout}\n"
            f"excluded-modules = []\n"
            f"test-command = {json.dumps(test_command)}\n\n"
            f"[cosmic-ray.distributor]\nname = \"local\"\n\n"
            f"[cosmic-ray.filters.operators-filter]\nexclude-operators = [{excluded}]\n")


def run(command: list, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)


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


def mutate(module: str, out: Path, timeout: float) -> str:
    import os
    work = work_folder(out, module)
    tree = work / "tree"
    session = work / "session.sqlite"
    fresh = not session.exists()
    work.mkdir(parents=True, exist_ok=True)
    if fresh:      # the module its mutants are positions in (retest checks it is unchanged)
        (work / "module.txt").write_text(module_source(module).read_text())
    else:
        check_unchanged(module, work)
    # Copied afresh each time: a stopped session can leave its last mutant in the copy,
    # and a resumed one runs the tests as they are now, quickest first.
    scratch_copy(tree)
    env = {**os.environ, "PYTHONPATH": str(tree / "analysis")}
    config = work / "config.toml"
    config.write_text(config_text(module, fastest_first(MODULES[module], tree, env, timeout),
                                  timeout))
    bin_dir = Path(PYTHON).parent
    steps = []
    if fresh:
        steps += [[str(bin_dir / "cosmic-ray"), "init", str(config), str(session)],
                  [str(bin_dir / "cr-filter-operators"), str(session), str(config)]]
    steps.append([str(bin_dir / "cosmic-ray"), "exec", str(config), str(session)])
    for step in steps:
        done = run(step, tree, env)
        if done.returncode != 0:
            raise SystemExit(f"mutation: {module}: {' '.join(step[:2])} failed:\n"
                             f"{done.stdout[-2000:]}{done.stderr[-2000:]}")
    report = run([str(bin_dir / "cr-report"), str(session)], tree, env).stdout
    (work / "report.txt").write_text(report)
    survivors = run([str(bin_dir / "cr-report"), "--show-diff", "--surviving-only",
                     str(session)], tree, env).stdout
    (work / "survivors.txt").write_text(survivors)
    dump = run([str(bin_dir / "cosmic-ray"), "dump", str(session)], tree, env).stdout
    killed, total, survived, timeouts = score(dump)
    return (f"{module}: mutation score: {killed} killed of {total} ({survived} survived, "
            f"{timeouts} timeouts)")


def retest(module: str, out: Path, timeout: float, only=None) -> str:
    """The survivors of module's session run again against the tests as they are now
    (each with cosmic-ray mutate-and-test in the scratch tree, its tests copied fresh):
    a test written for a survivor is seen to kill it without running every mutant again.
    Writes OUT/MODULE/retested.txt: each survivor and whether it is killed now.  `only`:
    the survivors to retest, as OPERATOR:OCCURRENCE (the others are left out)."""
    import os
    work = work_folder(out, module)
    tree, session = work / "tree", work / "session.sqlite"
    if not session.exists():
        raise SystemExit(f"mutation: {module}: no session to retest (run it first)")
    check_unchanged(module, work)
    scratch_copy(tree)
    env = {**os.environ, "PYTHONPATH": str(tree / "analysis")}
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
    test_command = tests_command(fastest_first(MODULES[module], tree, env, timeout),
                                 timeout)
    lines, killed, total = [], 0, 0
    for mutation in survivors:
        if only and mutant_name(mutation) not in only:
            continue
        done = run([str(bin_dir / "cosmic-ray"), "mutate-and-test", mutation["module_path"],
                    mutation["operator_name"], str(mutation["occurrence"]), test_command],
                   tree, env)
        outcome = json.loads(done.stdout.strip().splitlines()[-1]).get("test_outcome")
        total += 1
        killed += outcome == "killed"
        lines.append(f"{mutation['operator_name']} {mutation['occurrence']} line "
                     f"{mutation['start_pos'][0]}: {outcome}")
    (work / "retested.txt").write_text("\n".join(lines) + "\n")
    return f"{module}: survivors retested: {killed} of {total} killed now"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help="paths under analysis/tapcell")
    parser.add_argument("--out", type=Path, default=REPO / "out" / "mutation")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds a mutant's tests may take (a hang is a kill)")
    parser.add_argument("--list", action="store_true", help="the modules and their tests")
    parser.add_argument("--retest", action="store_true",
                        help="run each module's survivors again against the tests of now")
    parser.add_argument("--only", nargs="+", metavar="OPERATOR:OCCURRENCE",
                        help="with --retest: only these survivors (as in retested.txt)")
    args = parser.parse_args()
    if args.list:
        for module, tests in MODULES.items():
            print(f"{module}: {' '.join(tests)}")
        return 0
    if args.only and not args.retest:
        parser.error("--only goes with --retest")
    unknown = [m for m in args.modules if m not in MODULES]
    if unknown:
        parser.error(f"not a module of MODULES: {', '.join(unknown)} (--list)")
    if shutil.which("cosmic-ray", path=str(Path(PYTHON).parent)) is None:
        parser.error("cosmic-ray is not installed here (pip install -e 'analysis[mutation]')")
    args.out.mkdir(parents=True, exist_ok=True)
    for module in args.modules or list(MODULES):
        line = (retest(module, args.out, args.timeout, args.only) if args.retest
                else mutate(module, args.out, args.timeout))
        print(line, flush=True)
        with open(args.out / "scores.txt", "a") as scores:
            scores.write(line + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
