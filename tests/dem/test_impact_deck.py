"""The impact deck (inputs/impact.in) at the decks' contact settings: restitution as
set, the contact as long as Hertz's elastic one and a little longer (damping), and the
limits: no friction, no spin; no damping, no loss."""

import os

import pytest

from tapcell.dem.impact import run_impact

LMP = os.environ.get("TAPCELL_LMP", "lmp")


@pytest.mark.parametrize("target", ["wall", "grain"])
def test_a_normal_impact_restitutes_as_set_and_lasts_about_the_hertz_time(target, tmp_path):
    r = run_impact(tmp_path, target, speed=0.34, angle=0, dt=6e-6, lmp=LMP)
    assert r["normal_restitution"] == pytest.approx(0.5, abs=0.01)
    # the damped contact outlasts the elastic one; the two moduli mixed as for two
    # grains (a wall of the grains' material), or the ratio would be 1.45 on the wall
    assert 1.0 < r["contact_time"] / r["hertz_time"] < 1.2
    assert r["spin"] == 0.0 and 0.005 < r["max_overlap"] < 0.05


def test_without_friction_an_oblique_impact_keeps_its_tangential_speed(tmp_path):
    r = run_impact(tmp_path, "wall", speed=0.34, angle=45, dt=6e-6, lmp=LMP, friction=0)
    assert r["tangential_ratio"] == pytest.approx(1.0, abs=1e-9) and r["spin"] == 0.0
    r = run_impact(tmp_path, "wall", speed=0.34, angle=45, dt=6e-6, lmp=LMP)
    assert r["tangential_ratio"] < 1.0 and r["spin"] > 0       # friction rolls it forward


def test_without_damping_nothing_is_lost(tmp_path):
    r = run_impact(tmp_path, "grain", speed=0.34, angle=0, dt=6e-6, lmp=LMP, restitution=1)
    assert r["normal_restitution"] == pytest.approx(1.0, abs=0.01)
