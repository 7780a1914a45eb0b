"""How scripts/mutation.py tests a mutant: the test command (tests_command), the tests
timed once unmutated and put quickest first (fastest_first), and the time limits that
follow from those times (mutant_timeouts, test_limits, limited_env), so that a mutant
that loops costs seconds."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

PYTHON = sys.executable
DURATION_LINE = re.compile(r"^(\d+(?:\.\d+)?)s (setup|call|teardown)\s+(\S.*)$")

BASELINE_TIMEOUT = 600.0   # seconds a test may take unmutated, when it is timed
TEST_LIMIT_FLOOR = 20.0    # seconds any one test may take in a mutant (test_limits)


def run(command: list, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)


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
