"""The impact deck (inputs/impact.in) at the decks' contact settings: restitution as
set, the contact as long as Hertz's elastic one and a little longer (damping), and the
limits: no friction, no spin; no damping, no loss; and the part of the contact that
depends on the step: LIGGGHTS' tangential dashpot."""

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


@pytest.mark.parametrize("target", ["wall", "grain"])
def test_only_the_tangential_dashpot_makes_the_spin_depend_on_the_step(target, tmp_path):
    """The dashpot acts uncapped in a contact's first microseconds (a force over mu F_n):
    a step of 1e-6 s resolves it, 2e-5 s steps over it.  Without it the spin after a
    45-degree impact is the same at every step; with it 1e-6 s gives about 10 % more,
    and at 2e-5 s the switch changes nothing."""
    def spin(dt, damping):
        folder = tmp_path / f"{damping}_{dt:g}"
        return run_impact(folder, target, speed=0.34, angle=45, dt=dt, lmp=LMP,
                          tangential_damping=damping)["spin_ratio"]
    off_fine, off_coarse = spin(1e-6, "off"), spin(2e-5, "off")
    on_fine, on_coarse = spin(1e-6, "on"), spin(2e-5, "on")
    assert off_fine == pytest.approx(off_coarse, rel=0.01)
    assert on_fine > 1.05 * on_coarse
    assert on_coarse == pytest.approx(off_coarse, rel=1e-3)
