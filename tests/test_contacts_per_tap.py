"""runs/timestep/contacts_per_tap.py: the deck it runs is the pure deck plus its record, and
a tap's phases are found on a hand-built series."""

import importlib.util

import numpy as np
import pytest

from tests.conftest import REPO

spec = importlib.util.spec_from_file_location("contacts_per_tap",
                                              REPO / "runs" / "timestep" / "contacts_per_tap.py")
contacts = importlib.util.module_from_spec(spec)
spec.loader.exec_module(contacts)


def test_the_deck_is_the_pure_deck_with_the_record_before_thermo_style():
    deck = contacts.measurement_deck("pure")
    original = (REPO / "inputs" / "tap_pure.in").read_text()
    assert deck.count(contacts.MEASUREMENT) == 1
    assert deck.index(contacts.MEASUREMENT) < deck.index("\nthermo_style")
    assert deck.replace(contacts.MEASUREMENT, "") == original


def test_a_coupled_run_is_refused_by_name():
    with pytest.raises(SystemExit, match="pure cell.*got coupled"):
        contacts.measurement_deck("coupled")


def test_a_folder_without_a_restart_is_refused_before_anything_is_written(tmp_path):
    work = tmp_path / "work"
    with pytest.raises(SystemExit, match="no tap.restart"):
        contacts.branch(tmp_path, work, "lmp")
    assert not work.exists()


def test_the_flight_ends_where_the_mean_height_is_back_at_its_start():
    # Lift at step 0 from 36 d_p, top 38 at step 10, back below 36 from step 20 on.
    steps = np.arange(40)
    height = np.concatenate([36 + 2 * np.sin(np.pi * steps[:20] / 20),
                             np.full(20, 35.9)])
    pairs = np.full(40, 100.0)
    pairs[5:15] = 0                          # no pair contact in the middle of the flight
    touching = np.full(40, 50.0)
    touching[8:12] = 0                       # nor a wall contact for 4 of those steps
    phases = contacts.phases(steps, pairs, touching, height)
    assert phases["flight"]["steps"] == 20 and phases["settling"]["steps"] == 20
    assert phases["flight"]["pair_contacts_min"] == 0
    assert phases["flight"]["steps_without_contact"] == 4
    assert phases["settling"]["pair_contacts_min"] == 100
    assert phases["settling"]["steps_without_contact"] == 0
