"""runs/timestep/long_runs.py, the timestep over hundreds of taps: the committed comparison
(docs/timestep/long_runs.json) is what the committed runs give, in the issue's schema,
and the decision rests on at least 3 realisations per dt at S = 200."""

import importlib.util
import json
import math

import numpy as np
import pytest

from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("long_runs", REPO / "runs" / "timestep" / "long_runs.py")
long_runs = importlib.util.module_from_spec(spec)
spec.loader.exec_module(long_runs)
COMMITTED = json.loads((REPO / "docs/timestep/long_runs.json").read_text())


def test_rho_a_at_S_is_the_mean_of_the_last_ten_taps():
    taps = np.arange(0, 121)
    rho = taps / 1000.0
    values = long_runs.at_windows(taps, rho)
    assert set(values) == {50, 100}                       # 150 not reached
    assert values[100] == pytest.approx(np.mean(np.arange(91, 101)) / 1000)


def test_the_committed_comparison_is_what_the_carried_runs_give():
    again = long_runs.analyse(long_runs.sources(REPO / "runs/timestep/pure_0.3_dt6e-06"))
    for name in ("dt6e-06", "dt2e-05"):
        ours, theirs = again["settings"][name], COMMITTED["settings"][name]
        assert ours["seeds"] == theirs["seeds"]
        for S in ("100", "150", "200", "250", "300"):
            # the committed file was made from the carried runs; a window never changes
            np.testing.assert_allclose(ours["rho_a"][S], theirs["rho_a"][S], atol=5e-5)


def test_the_schema_and_the_realisations_behind_the_decision():
    assert COMMITTED["reference"] in COMMITTED["settings"]
    assert COMMITTED["chosen"] in COMMITTED["settings"]
    for entry in COMMITTED["settings"].values():
        assert {"dt", "contact", "grains", "seeds", "rho_a"} <= set(entry)
        for S in ("200", "250", "300"):
            assert len(entry["rho_a"][S]) >= 3          # the decision's realisations
    for S in ("200", "300"):
        comparison = COMMITTED["comparison"][S]
        assert math.isclose(comparison["difference"],
                            np.mean(COMMITTED["settings"]["dt6e-06"]["rho_a"][S])
                            - np.mean(COMMITTED["settings"]["dt2e-05"]["rho_a"][S]))
        assert math.isclose(comparison["in_errors"],
                            comparison["difference"] / comparison["combined_error"])
