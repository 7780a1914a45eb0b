"""CI fails on a skip that is not on tests/skips_allowed.txt (conftest's session hook)."""

from types import SimpleNamespace

from tests.conftest import allowed_skips, unexpected_skips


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
