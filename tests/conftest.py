"""Shared fixtures: the repository's paths, and a runner for `lmp`."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


NO_LMP = "no `lmp` on PATH (run scripts/setup.sh) and TAPCELL_LMP not set"
# Tests that run lmp: marked `dem`, so that `pytest -m "not dem"` runs the rest alone.
DEM_PATHS = ("dem", "workflow", "test_install.py")


def _lmp_executable() -> str:
    exe = os.environ.get("TAPCELL_LMP") or shutil.which("lmp")
    if not exe:
        pytest.fail(NO_LMP)
    return exe


def pytest_collection_modifyitems(config, items):
    have_lmp = bool(os.environ.get("TAPCELL_LMP") or shutil.which("lmp"))
    # scripts/test.sh (CI) has just built lmp: a missing one there is a failure.
    required = os.environ.get("TAPCELL_REQUIRE_LMP") == "1"
    for item in items:
        part = Path(str(item.fspath)).relative_to(REPO / "tests").parts[0]
        if part in DEM_PATHS or "lmp" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.dem)
            if not have_lmp and not required:
                item.add_marker(pytest.mark.skip(reason=NO_LMP))


ALLOWED_SKIPS = REPO / "tests" / "skips_allowed.txt"


def allowed_skips() -> list[str]:
    return [line.strip() for line in ALLOWED_SKIPS.read_text().splitlines()
            if line.strip() and not line.startswith("#")]


def unexpected_skips(reports, allowed) -> list[str]:
    """The skipped tests whose reason starts with none of the allowed ones."""
    out = []
    for report in reports:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        reason = reason.removeprefix("Skipped: ")
        if not any(reason.startswith(a) for a in allowed):
            out.append(f"{report.nodeid}: {reason}")
    return out


def unexpected_xfails(reports, allowed) -> list[str]:
    """The tests that failed or passed as expected-to-fail (xfail, xpass) with a reason
    that starts with none of the allowed ones: an xfail hides a failure as a skip does."""
    out = []
    for report in reports:
        reason = str(getattr(report, "wasxfail", "") or "").removeprefix("reason: ")
        if not any(reason.startswith(a) for a in allowed):
            out.append(f"{report.nodeid}: xfail {reason!r}")
    return out


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    """In CI (TAPCELL_REQUIRE_LMP=1) a skip or an xfail that is not on
    tests/skips_allowed.txt fails the run: a test that quietly stops running, or quietly
    fails, is a hole in the suite."""
    if os.environ.get("TAPCELL_REQUIRE_LMP") != "1":
        return
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None:
        return
    allowed = allowed_skips()
    bad = unexpected_skips(reporter.stats.get("skipped", []), allowed)
    bad += unexpected_xfails(reporter.stats.get("xfailed", []) + reporter.stats.get("xpassed", []),
                             allowed)
    if bad:
        reporter.write_line("skips and xfails not on tests/skips_allowed.txt (CI fails on "
                            "them):", red=True)
        for line in bad:
            reporter.write_line(f"  {line}", red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def mpi_env() -> dict:
    env = dict(os.environ)
    # Open MPI refuses to run as root without these; CI runs as root.
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return env


def run_lmp(deck, variables=None, ranks=1, cwd=None, timeout=900):
    """Runs `lmp -in deck -var k v ...`; returns (exit code, screen output).  No
    log.liggghts in the working directory (the decks log into their out folder)."""
    cmd = [_lmp_executable(), "-log", "none", "-in", str(deck)]
    for key, value in (variables or {}).items():
        cmd += ["-var", key, str(value)]
    if ranks > 1:
        cmd = ["mpirun", "-np", str(ranks)] + cmd
    proc = subprocess.run(cmd, cwd=cwd, env=mpi_env(), capture_output=True, text=True, errors="replace",
                          timeout=timeout, stdin=subprocess.DEVNULL)
    return proc.returncode, proc.stdout + proc.stderr


def snakemake(*args, timeout=1800):
    """Runs snakemake in the repository (no lock: tests plan into their own folders);
    returns (exit code, output)."""
    exe = shutil.which("snakemake")
    if exe is None:
        pytest.fail("snakemake is not installed (pip install -e analysis[test])")
    proc = subprocess.run([exe, "--nolock", *args], cwd=REPO, env=mpi_env(),
                          capture_output=True, text=True, timeout=timeout)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def lmp():
    """The runner: lmp(deck, variables, ranks=1, cwd=None) -> (code, output)."""
    _lmp_executable()
    return run_lmp


def load_script(name: str):
    """scripts/NAME.py as a module (the scripts are no package)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def deck_layout(stripes: int, ranges: int):
    """compute configgroups' layout (config_settings.h, VectorLayout) at stripes, ranges:
    the tables the tests write by hand carry the line lmp writes."""
    from tapcell.dem.taptable import VectorLayout
    head, per_stripe, per_range = 14, 6, 11
    return VectorLayout(size=head + per_stripe * stripes + per_range * ranges, head=head,
                        stripes=stripes, per_stripe=per_stripe, ranges=ranges,
                        per_range=per_range, classified=0, rho_a=1, area_a=6, rear=11,
                        neither=12, grains=13)


def layout_line(stripes: int = 9, ranges: int = 0) -> str:
    """The header line fix tap writes for the decks' compute cg (deck_layout, held to
    what lmp writes in tests/dem/test_configgroups.py)."""
    return f"# layout c_cg: {deck_layout(stripes, ranges).text()}"
