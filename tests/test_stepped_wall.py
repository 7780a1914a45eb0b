"""The coupled cell's geometry (its mesh is tested in tests/cpp/test_stepped_wall.cpp
and, written by the deck, in tests/dem/test_fix_tap.py)."""

import pytest

from tapcell.dem.stepped_wall import CoupledCell

CELL = CoupledCell(length=0.138, height=0.2, dp=0.002, delta_mid=0.2, delta_out=0.3)


def test_local_width_is_periodic():
    assert CELL.local_width(0.0) == pytest.approx(1.3 * 0.002)
    assert CELL.local_width(0.069) == pytest.approx(1.2 * 0.002)
    assert CELL.local_width(0.069 + 0.138) == pytest.approx(1.2 * 0.002)


@pytest.mark.parametrize("kwargs", [dict(delta_mid=0.3, delta_out=0.2),
                                    dict(delta_mid=0.0, delta_out=0.2),
                                    dict(delta_mid=0.2, delta_out=0.5)])
def test_bad_geometry_is_refused(kwargs):
    with pytest.raises(ValueError):
        CoupledCell(0.138, 0.2, 0.002, **kwargs)
