"""The coupled cell's stepped rear wall mesh."""

import numpy as np
import pytest

from tapcell.stepped_wall import (CoupledCell, smallest_angle_degrees, stepped_wall_triangles,
                                  write_ascii_stl)

CELL = CoupledCell(length=0.138, height=0.2, dp=0.002, delta_mid=0.2, delta_out=0.3)


def test_mesh_spans_the_narrow_face_and_both_steps():
    tris = stepped_wall_triangles(CELL)
    xs, ys, zs = tris[..., 0], tris[..., 1], tris[..., 2]
    assert xs.min() == pytest.approx(0.25 * 0.138) and xs.max() == pytest.approx(0.75 * 0.138)
    assert ys.min() == pytest.approx(1.2 * 0.002) and ys.max() == pytest.approx(1.3 * 0.002)
    assert zs.min() == 0.0 and zs.max() == pytest.approx(0.2)
    # Area: the narrow face plus two step faces.
    area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]),
                                axis=1).sum()
    expected = 0.5 * 0.138 * 0.2 + 2 * 0.1 * 0.002 * 0.2
    assert area == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("delta_out", [0.21, 0.3, 0.44])
def test_no_tiny_angles(delta_out):
    cell = CoupledCell(0.138, 0.2, 0.002, 0.2, delta_out)
    assert smallest_angle_degrees(stepped_wall_triangles(cell)) > 5.0


def test_local_width_is_periodic():
    assert CELL.local_width(0.0) == pytest.approx(1.3 * 0.002)
    assert CELL.local_width(0.069) == pytest.approx(1.2 * 0.002)
    assert CELL.local_width(0.069 + 0.138) == pytest.approx(1.2 * 0.002)


def test_stl_round_trips_at_full_precision(tmp_path):
    tris = stepped_wall_triangles(CELL)
    path = tmp_path / "w.stl"
    write_ascii_stl(path, tris)
    vertices = [list(map(float, line.split()[1:])) for line in path.read_text().splitlines()
                if line.strip().startswith("vertex")]
    np.testing.assert_array_equal(np.array(vertices), tris.reshape(-1, 3))


@pytest.mark.parametrize("kwargs", [dict(delta_mid=0.3, delta_out=0.2),
                                    dict(delta_mid=0.0, delta_out=0.2),
                                    dict(delta_mid=0.2, delta_out=0.5)])
def test_bad_geometry_is_refused(kwargs):
    with pytest.raises(ValueError):
        CoupledCell(0.138, 0.2, 0.002, **kwargs)
