"""Small DEM runs shared by the test modules (each costs tens of seconds)."""

import pytest

SMALL = 690   # 10 rows of 69 grains


@pytest.fixture(scope="session")
def pure_run(lmp, repo, tmp_path_factory):
    """The pure cell, 4 taps on one rank, with a restart file at the end."""
    out = tmp_path_factory.mktemp("cg_pure")
    code, output = lmp(repo / "inputs" / "tap_pure.in",
                       {"ngrains": SMALL, "taps": 4, "out": out, "restart_every": 4})
    assert code == 0, output[-3000:]
    return out


@pytest.fixture(scope="session")
def coupled_run(lmp, repo, tmp_path_factory):
    """The coupled cell, 4 taps on two ranks."""
    out = tmp_path_factory.mktemp("cg_coupled")
    code, output = lmp(repo / "inputs" / "tap_coupled.in",
                       {"ngrains": SMALL, "taps": 4, "out": out, "restart_every": 0}, ranks=2)
    assert code == 0, output[-3000:]
    return out
