"""The impact check at the scan's protocols (tapcell.pipeline.protocol_impact): the
speed and the contact each protocol's config gives the impact deck."""

import math

import pytest

from tapcell.dem.runner import DECKS, deck_defaults
from tapcell.pipeline.protocol_impact import MATERIAL, impact_case, impact_lines, protocols
from tests.conftest import REPO

DEFAULTS = deck_defaults(DECKS / "tap_pure.in")


def test_the_decks_tap_falls_at_the_speed_the_impact_deck_names():
    # inputs/impact.in: "the decks' lift energy 3 m g d_p gives 0.343"
    speed, dt, material = impact_case({}, DEFAULTS)
    assert speed == pytest.approx(math.sqrt(2 * 9.81 * 3 * 0.002)) and round(speed, 3) == 0.343
    assert dt == 2e-5
    assert material == {k: DEFAULTS[k] for k in MATERIAL}


@pytest.mark.parametrize("deck, speed", [({"energy": 5}, math.sqrt(2 * 9.81 * 5 * 0.002)),
                                          ({"gravity": 98.1}, math.sqrt(2 * 98.1 * 3 * 0.002)),
                                          ({"friction": 0.2}, 0.343)])
def test_a_protocols_kick_and_gravity_set_the_speed(deck, speed):
    got, _, material = impact_case(deck, DEFAULTS)
    assert got == pytest.approx(speed, abs=5e-4)
    assert material["friction"] == str(deck.get("friction", DEFAULTS["friction"]))


def test_every_config_of_the_scan_is_a_protocol_beside_the_decks():
    found = protocols(REPO / "workflow" / "config" / "protocol_scan")
    assert found["decks"] == {}
    assert found["restitution_0.25"] == {"energy": 3, "gravity": 9.81, "restitution": 0.25}
    assert {"friction_0.15", "friction_0.2", "kick_5dp", "gravity_10g"} <= set(found)
    # friction_0.15_to_300 takes friction 0.15 on to more taps: one protocol, checked once
    assert "friction_0.15_to_300" not in found
    # the decks' runs taken on, and the other filling at the decks: the decks' impact
    assert "decks_to_300" not in found and "decks_stripes" not in found


def test_a_config_of_an_impact_already_listed_is_not_checked_again(tmp_path):
    (tmp_path / "a.yaml").write_text("deck:\n  friction: 0.2\n")
    (tmp_path / "b.yaml").write_text("deck:\n  friction: 0.2\n  fill: stripes\n  length: 40\n")
    (tmp_path / "c.yaml").write_text("deck:\n  energy: 3\n  restitution: 0.5\n")  # the decks'
    (tmp_path / "d.yaml").write_text("deck:\n  energy: 5\n")
    assert protocols(tmp_path, DEFAULTS) == {"decks": {}, "a": {"friction": 0.2},
                                             "d": {"energy": 5}}


def test_the_table_has_a_row_per_impact_and_a_dash_for_no_tangent():
    impact = {"target": "wall", "angle": 0.0, "contact_steps": 20, "contact_time": 4e-4,
              "hertz_time": 3.6e-4, "max_overlap": 0.0163, "normal_restitution": 0.488,
              "tangential_ratio": None, "spin_ratio": None}
    lines = impact_lines({"decks": {"speed": 0.343, "impacts": [impact]}})
    assert lines[2] == "| decks | 0.343 | wall | 0 | 20 | 1.111 | 0.0163 | 0.488 | - | - |"


def test_a_normal_impacts_missing_tangent_is_a_dash_and_null():
    from tapcell.files import strict_json
    impact = {"target": "grain", "angle": 0.0, "contact_steps": 17, "contact_time": 3.4e-4,
              "hertz_time": 3.4e-4, "max_overlap": 0.0141, "normal_restitution": 0.491,
              "tangential_ratio": math.nan, "spin_ratio": math.nan}
    lines = impact_lines({"decks": {"speed": 0.343, "impacts": [impact]}})
    assert lines[2].endswith("| 0.491 | - | - |")
    assert '"tangential_ratio": null' in strict_json(impact)
