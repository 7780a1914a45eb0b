"""pytest plugin of scripts/mutation.py: each test gets its own time limit, read from
the JSON file that MUTATION_TEST_LIMITS names ({node id: seconds}), so that a mutant
that makes a quick test loop is stopped in seconds, not at the limit of the slowest
test.  Without the variable it does nothing."""

import json
import os
from pathlib import Path

import pytest


def pytest_collection_modifyitems(config, items):
    path = os.environ.get("MUTATION_TEST_LIMITS")
    if not path:
        return
    limits = json.loads(Path(path).read_text())
    for item in items:
        if item.nodeid in limits:   # first, so that it wins over a test's own marker
            item.add_marker(pytest.mark.timeout(limits[item.nodeid]), append=False)
