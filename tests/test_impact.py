"""tapcell.dem.impact without lmp: the measures of one impact from a hand-made series
with known answers, and the Hertz contact time against its formula."""

import math

import numpy as np
import pytest

from tapcell.dem.impact import ImpactError, hertz_contact_time, impact_measures

DP, DT = 0.002, 1e-5


def wall_series(vn=0.3, vt=0.2, e=0.5, t_ratio=0.8, spin=50.0, touching=7):
    """A grain coming down onto the floor at (vt, -vn), touching for `touching` steps,
    leaving at (t_ratio vt, e vn) with spin about y."""
    n_in, n_out = 5, 5
    z = list(DP / 2 + vn * DT * np.arange(n_in, 0, -1))          # above the floor
    z += [DP / 2 - 1e-6 * (1 + min(k, touching - 1 - k)) for k in range(touching)]
    z += list(DP / 2 + e * vn * DT * np.arange(1, n_out + 1))
    n = len(z)
    after = n_in + touching
    vx = np.where(np.arange(n) < after, vt, t_ratio * vt)
    vz = np.where(np.arange(n) < after, -vn, e * vn)
    wy = np.where(np.arange(n) < after, 0.0, spin)
    zeros = np.zeros(n)
    return {"step": np.arange(1, n + 1), "x1": np.cumsum(vx) * DT, "z1": np.array(z),
            "vx1": vx, "vz1": vz, "wy1": wy, "x2": zeros, "z2": zeros, "vx2": zeros,
            "vz2": zeros, "wy2": zeros}


def test_the_measures_of_a_known_wall_impact():
    m = impact_measures(wall_series(), DP, "wall", DT)
    assert m["contact_steps"] == 7 and m["contact_time"] == pytest.approx(7 * DT)
    assert m["max_overlap"] == pytest.approx(4e-6 / DP)
    assert m["normal_restitution"] == pytest.approx(0.5)
    assert m["tangential_ratio"] == pytest.approx(0.8)
    assert m["spin"] == 50.0 and m["spin_ratio"] == pytest.approx(0.5 * DP * 50.0 / 0.2)


def test_a_head_on_impact_has_no_tangential_ratio():
    m = impact_measures(wall_series(vt=0.0, spin=0.0), DP, "wall", DT)
    assert math.isnan(m["tangential_ratio"]) and math.isnan(m["spin_ratio"])
    assert m["normal_restitution"] == pytest.approx(0.5)


def test_grain_on_grain_uses_the_relative_velocity_along_the_line_of_centres():
    # grain 2 at the origin; grain 1 comes down the z axis and bounces, grain 2 recoils
    s = wall_series(vt=0.0, spin=0.0)
    s["z1"] = s["z1"] + DP / 2            # a centre distance of DP at the contact
    n = len(s["step"])
    after = np.arange(n) >= 12
    s["vz2"] = np.where(after, -0.1, 0.0)   # relative speed after: 0.15 - (-0.1)
    m = impact_measures(s, DP, "grain", DT)
    assert m["normal_restitution"] == pytest.approx((0.15 + 0.1) / 0.3)
    assert m["contact_steps"] == 7


@pytest.mark.parametrize("change, message", [
    ({"z1": 1.0}, "never touched"),
])
def test_an_impact_that_is_not_whole_is_named(change, message):
    s = wall_series()
    s["z1"] = s["z1"] + change["z1"]
    with pytest.raises(ImpactError, match=message):
        impact_measures(s, DP, "wall", DT)
    s = wall_series()
    s["z1"][-3:] = DP / 4                   # still pressed in at the end
    with pytest.raises(ImpactError, match="had not ended"):
        impact_measures(s, DP, "wall", DT)
    with pytest.raises(ValueError, match="target must be one of wall, grain"):
        impact_measures(wall_series(), DP, "floor", DT)


def test_the_hertz_time_is_the_textbook_formula():
    # 2 mm glass at E = 5e6 Pa, nu = 0.45, 0.34 m/s: m = 1.0472e-5 kg,
    # E* = 5e6 / (2 (1 - 0.2025)) = 3.1348e6 Pa; on the wall m* = m, R* = 1e-3 m:
    # 2.87 (1.0967e-10 / (1e-3 * 9.8270e12 * 0.34))^(1/5) = 2.87 * 0.12664 = 3.634e-4 s
    assert hertz_contact_time(DP, 2500, 5e6, 0.45, 0.34, "wall") == pytest.approx(3.634e-4,
                                                                                 rel=2e-3)
    # grain on grain: m* = m/2, R* = R/2: (1/4) / (1/2) = 1/2 under the root, 2^(-1/5)
    assert (hertz_contact_time(DP, 2500, 5e6, 0.45, 0.34, "grain")
            / hertz_contact_time(DP, 2500, 5e6, 0.45, 0.34, "wall")) == pytest.approx(2 ** -0.2)


def test_an_impact_file_is_read_by_its_title_and_a_damaged_one_is_named(tmp_path):
    from tapcell.dem.impact import COLUMNS, read_impact
    path = tmp_path / "impact.txt"
    title = " ".join(COLUMNS) + "\n"
    path.write_text(title + "1 " + " ".join(["0.5"] * 10) + "\n2 " + " ".join(["0.25"] * 10) + "\n")
    data = read_impact(path)
    assert data["step"].tolist() == [1.0, 2.0] and data["wy2"].tolist() == [0.5, 0.25]
    (tmp_path / "title.txt").write_text(title)                # the title alone: no steps
    assert read_impact(tmp_path / "title.txt")["x1"].shape == (0,)
    for damaged, said in (
            ("", "expected the title line"),
            ("1 2 3\n", "expected the title line"),
            (title + "1 " + " ".join(["0.5"] * 9) + "\n", "every line needs the 11 numbers"),
            # 11 lines of 10 numbers: never re-read as 10 lines of 11
            (title + ("1 " + " ".join(["0.5"] * 9) + "\n") * 11, "every line needs the 11"),
            (title + "1 " + " ".join(["x"] * 10) + "\n", "every line needs the 11")):
        path.write_text(damaged)
        with pytest.raises(ImpactError, match=said):
            read_impact(path)
