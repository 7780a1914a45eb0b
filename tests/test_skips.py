"""CI fails on a skip that is not on tests/skips_allowed.txt (conftest's session hook)."""

from types import SimpleNamespace

pytest_plugins = "pytester"

from tests.conftest import allowed_skips, unexpected_skips, unexpected_xfails


def report(nodeid, reason):
    return SimpleNamespace(nodeid=nodeid, longrepr=("file.py", 3, f"Skipped: {reason}"))


def test_a_skip_is_unexpected_unless_its_reason_starts_as_an_allowed_one():
    reports = [report("a", "cannot mount a tmpfs here: permission denied"),
               report("b", "no `lmp` on PATH")]
    assert unexpected_skips(reports, ["cannot mount a tmpfs here"]) == ["b: no `lmp` on PATH"]
    assert len(unexpected_skips(reports, [])) == 2


def test_the_allow_list_is_short_and_read_without_its_comments():
    allowed = allowed_skips()
    assert len(allowed) <= 5 and not any(a.startswith("#") for a in allowed)


def test_an_xfail_is_unexpected_unless_its_reason_is_allowed():
    reports = [SimpleNamespace(nodeid="a", wasxfail="reason: cannot mount a tmpfs here"),
               SimpleNamespace(nodeid="b", wasxfail="a known bug")]
    assert unexpected_xfails(reports, ["cannot mount a tmpfs here"]) == ["b: xfail 'a known bug'"]


def test_an_xfail_fails_the_ci_run(pytester, monkeypatch):
    """A suite with one xfail ends red under TAPCELL_REQUIRE_LMP=1, as with a skip: the
    session hook of tests/conftest.py with the project's allow-list."""
    from pathlib import Path
    repo = Path(__file__).resolve().parents[1]
    pytester.makeconftest("from tests.conftest import pytest_sessionfinish\n")
    pytester.makepyfile(test_one="""
import pytest

@pytest.mark.xfail(reason="hidden failure")
def test_x():
    assert False
""")
    monkeypatch.setenv("TAPCELL_REQUIRE_LMP", "1")
    monkeypatch.setenv("PYTHONPATH", str(repo))
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    assert result.ret == 1
    result.stdout.fnmatch_lines(["*xfail 'hidden failure'*"])
    monkeypatch.setenv("TAPCELL_REQUIRE_LMP", "0")
    assert pytester.runpytest_subprocess("-p", "no:cacheprovider").ret == 0
