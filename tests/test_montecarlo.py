"""The Monte Carlo spin model: lattice, energy bookkeeping, limits."""

import numpy as np
import pytest

from tapcell.theory.configurations import CONFIG_OF_CODE, group_multiplicities
from tapcell.theory.montecarlo import (SpinModel, neighbour_table, order_parameter_curve, relax,
                                reverse_slot, ring_codes)


def test_neighbour_table_is_a_periodic_triangular_lattice():
    table = neighbour_table(8)
    slot = reverse_slot(table)
    for i in range(64):
        assert len(set(table[i])) == 6 and i not in table[i]
        for k in range(6):
            assert table[table[i, k], slot[i, k]] == i   # i is in its neighbour's ring
    with pytest.raises(ValueError):
        neighbour_table(2)


def test_incremental_area_and_codes_match_a_recount():
    model = SpinModel(size=30, delta=0.3, seed=15485863)
    for dA in (2.0, 0.5, -0.5, 50.0):
        model.run(dA, 20)
        np.testing.assert_array_equal(model.codes, ring_codes(model.sides, model.table))
        assert model.area == pytest.approx(model.total_area(), rel=1e-12)
    assert model.accepted > 0


def test_huge_threshold_gives_random_sides():
    counts = np.zeros(5)
    for seed in (15485867, 32452867, 49979693):
        model = SpinModel(size=60, delta=0.3, seed=seed)
        model.run(1e6, 20)
        counts += model.group_fractions() * len(model.sides)
    expected = group_multiplicities() / 64
    measured = counts / counts.sum()
    sigma = np.sqrt(expected * (1 - expected) / counts.sum())
    assert np.all(np.abs(measured - expected) < 10 * sigma)


@pytest.mark.parametrize("dA", [0.0, -0.5, -3.0])
def test_stripe_ground_state_is_stable(dA):
    size = 20
    r = np.arange(size * size) % size
    model = SpinModel(size=size, delta=0.3, sides=r % 2)
    assert set(CONFIG_OF_CODE[model.codes]) == {5}
    assert model.run(dA, 20) == 0
    assert model.order_parameter() == 1.0


def test_order_rises_with_the_threshold_but_misses_the_ground_state():
    curve = order_parameter_curve(0.3, [-2.0, 0.0, 1.0], runs=2, size=48)
    low, zero, one = curve["rho_a"]
    assert low < zero < one
    assert zero < 0.95          # the ground state (rho_a = 1) is not reached at dA = 0
    assert relax(SpinModel(size=24, delta=0.2), -5.0)["reason"] == "frozen"


def test_per_configuration_areas_are_accepted_and_checked():
    areas = np.linspace(0.8, 0.87, 13)
    model = SpinModel(size=12, delta=0.3, per_configuration=areas)
    assert model.total_area() == pytest.approx(areas[CONFIG_OF_CODE[model.codes] - 1].sum())
    with pytest.raises(ValueError):
        SpinModel(size=12, per_configuration=areas[:5])
    with pytest.raises(ValueError, match="13 values"):
        SpinModel(size=12, per_configuration=np.append(areas, 0.9))


def stripes(size=20):
    return np.arange(size * size) % size % 2


def test_a_flip_costing_exactly_a_positive_dA_is_accepted():
    # In the stripe state every flip costs exactly 13.4 (A1 - A2) (134 tenths).
    model = SpinModel(size=20, delta=0.3, sides=stripes())
    assert set(model.flip_quanta()) == {134}
    assert model.acceptable(13.4).all()              # dA > 0: inclusive
    assert not model.acceptable(13.39).any()
    assert SpinModel(size=20, delta=0.3, sides=stripes()).run(13.39, 2) == 0
    assert SpinModel(size=20, delta=0.3, sides=stripes()).run(13.4, 2) > 0


def test_a_flip_gaining_exactly_a_negative_dA_is_refused():
    sides = stripes()
    sides[45] = 1 - sides[45]                         # one defect: flipping back gains 13.4
    model = SpinModel(size=20, delta=0.3, sides=sides)
    assert model.flip_quanta().min() == model.flip_quanta()[45] == -134
    assert not model.acceptable(-13.4).any()         # dA < 0: strict
    assert model.run(-13.4, 5) == 0
    assert list(np.flatnonzero(model.acceptable(-13.3))) == [45]
    assert model.run(-13.3, 5) >= 1 and model.sides[45] == stripes()[45]


@pytest.mark.parametrize("rule", ["strict", "inclusive"])
def test_the_rule_at_zero_is_the_option(rule):
    model = SpinModel(size=60, delta=0.3, seed=15485863, rule_at_zero=rule)
    change = model.flip_quanta()
    assert np.mean(change == 0) > 0.02               # ties at dA = 0 are common
    expected = change <= 0 if rule == "inclusive" else change < 0
    np.testing.assert_array_equal(model.acceptable(0.0), expected)
    with pytest.raises(ValueError, match="rule_at_zero"):
        SpinModel(size=12, rule_at_zero="sometimes")


def test_equal_areas_give_exactly_zero_changes():
    # Every configuration the same area: every flip changes the area by exactly 0, so
    # the strict rule freezes the lattice and the inclusive one accepts every flip.
    areas = np.full(13, 0.8437)
    strict = SpinModel(size=12, delta=0.3, per_configuration=areas)
    assert set(strict.flip_quanta()) == {0}
    assert strict.run(0.0, 3) == 0
    inclusive = SpinModel(size=12, delta=0.3, per_configuration=areas, rule_at_zero="inclusive")
    assert inclusive.run(0.0, 1) == 144


def test_thresholds_on_the_grid_are_whole_quanta():
    from tapcell.theory.montecarlo import threshold_units
    unit = 0.01
    assert threshold_units(0.3, unit, unit / 10) == 3.0
    assert threshold_units(-1.5, unit, unit / 10) == -15.0
    assert threshold_units(0.25, unit, unit / 10) == 2.5


def test_the_kernels_integer_limit_is_the_rule():
    from tapcell.theory.montecarlo import acceptance_limit
    for threshold in (-15.0, -2.5, 0.0, 2.5, 3.0, 134.0):
        for inclusive in (False, True):
            limit = acceptance_limit(threshold, inclusive)
            for change in range(-200, 200):
                rule = change < threshold or (inclusive and change == threshold)
                assert (change <= limit) == rule, (threshold, inclusive, change)


def test_metropolis_samples_the_boltzmann_distribution_of_a_tiny_lattice():
    """3 x 3 sites: all 512 states enumerated.  Each flip's exact change is the
    difference of the enumerated areas, so exp(-A/T) satisfies detailed balance for
    min(1, exp(-change/T)); and the kernel's chain visits states with those weights."""
    import itertools
    model = SpinModel(size=3, delta=0.3, seed=15485863)
    states = np.array(list(itertools.product([0, 1], repeat=9)))
    powers = 1 << np.arange(9)[::-1]
    area = np.array([model.units[ring_codes(s, model.table)].sum() for s in states])
    probe = SpinModel(size=3, delta=0.3)
    for index in (0, 5, 77, 300, 511):
        probe = SpinModel(size=3, delta=0.3, sides=states[index])
        for i, change in enumerate(probe.flip_quanta()):
            flipped = states[index].copy()
            flipped[i] ^= 1
            assert change == area[flipped @ powers] - area[index]
    T = 3.0
    energy = area * model.quantum / model.unit
    weight = np.exp(-(energy - energy.min()) / T)
    expected = weight / weight.sum()
    counts = np.zeros(512)
    for _ in range(200000):
        model.run(0.0, 1 / 9, temperature=T)
        counts[model.sides @ powers] += 1
    measured = counts / counts.sum()
    levels = np.round(energy, 6)
    for level in np.unique(levels):
        sel = levels == level
        assert abs(measured[sel].sum() - expected[sel].sum()) < 0.01
    assert 0.5 * np.abs(measured - expected).sum() < 0.06
    # A chain that ignored the temperature (the dA = 0 rule) would not: it freezes.
    frozen = SpinModel(size=3, delta=0.3, seed=15485863)
    frozen.run(0.0, 2000)
    assert frozen.run(0.0, 200) == 0


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_temperature_is_refused(bad):
    with pytest.raises(ValueError, match="temperature"):
        SpinModel(size=6).run(0.0, 1, temperature=bad)


def test_a_finite_temperature_compactifies_more_than_zero():
    # The paper: the system "compactifies more at finite temperature than at zero".
    from tapcell.theory.montecarlo import temperature_curve
    curve = temperature_curve(0.3, [0.5, 50.0], runs=2, size=36)
    zero = order_parameter_curve(0.3, [0.0], runs=2, size=36)["rho_a"][0]
    assert curve["rho_a"][0] > zero            # a low T orders more than dA = 0 ...
    assert curve["rho_a"][1] < curve["rho_a"][0]   # ... and a huge T randomises


def test_the_neighbours_are_the_axial_steps_in_angular_order():
    # Site (q, r) = (2, 2) of a 5 x 5 rhombus is 2*5 + 2 = 12; its neighbours, worked
    # out by hand from STEPS (1,0) (0,1) (-1,1) (-1,0) (0,-1) (1,-1): (3,2) (2,3) (1,3)
    # (1,2) (2,1) (3,1).  Site 0 wraps: (-1,0) is (4,0) = 20, (0,-1) is (0,4) = 4.
    table = neighbour_table(5)
    assert list(table[12]) == [17, 13, 8, 7, 11, 16]
    assert list(table[0]) == [5, 1, 21, 20, 4, 9]


def test_the_area_is_exact_from_the_start_for_both_area_tables():
    # model.area is kept incrementally; it must equal a recount before any flip too,
    # with the paper's group areas and with per-configuration ones.
    areas = np.linspace(0.8, 0.87, 13)
    # Per configuration the areas are rounded to a quantum of 1e-9 (A1 - A2): a half
    # quantum per grain at most.
    from tapcell.theory.model import area_gap
    quantum = 1e-9 * area_gap(0.3)
    for model in (SpinModel(size=12, delta=0.3, seed=15485863),
                  SpinModel(size=12, delta=0.3, seed=15485863, per_configuration=areas)):
        tolerance = 0.5 * quantum * len(model.sides) + 1e-12
        assert model.area == pytest.approx(model.total_area(), abs=tolerance)
        model.run(0.5, 3)
        assert model.area == pytest.approx(model.total_area(), abs=tolerance)


def test_per_configuration_flip_changes_are_the_recounted_area_differences():
    areas = np.linspace(0.8, 0.87, 13)
    from tapcell.theory.model import area_gap
    model = SpinModel(size=6, delta=0.3, seed=15485863, per_configuration=areas)
    assert model.quantum == pytest.approx(1e-9 * area_gap(0.3), rel=1e-12)
    changes = model.flip_changes() * area_gap(0.3)          # d_p^2
    for i in (0, 7, 20, 35):
        flipped = model.sides.copy()
        flipped[i] ^= 1
        after = SpinModel(size=6, delta=0.3, sides=flipped, per_configuration=areas)
        # 14 rounded areas (7 codes before and after), a half quantum each at most
        assert changes[i] == pytest.approx(after.total_area() - model.total_area(),
                                           abs=7 * model.quantum + 1e-15)


def test_a_threshold_off_the_grid_by_rounding_only_is_the_whole_number():
    from tapcell.theory.montecarlo import threshold_units
    # 0.7 * 0.1 / 0.01 is 6.999999999999999 in floating point: 7 quanta.
    assert threshold_units(0.7, 0.1, 0.01) == 7.0
    assert threshold_units(1.1, 0.07, 0.007) == 11.0
    # The tolerance is relative (1e-6): 10000.001 quanta are 10000, 10000.1 are not.
    assert threshold_units(10000.001, 1.0, 1.0) == 10000.0
    assert threshold_units(10000.1, 1.0, 1.0) == 10000.1
    # ... and absolute (1e-6) below 1 quantum: 1e-7 is 0, 1.0000015 is not 1.
    assert threshold_units(1e-7, 1.0, 1.0) == 0.0
    assert threshold_units(1.0000015, 1.0, 1.0) == 1.0000015


def test_a_negative_dA_is_strict_whatever_the_rule_at_zero():
    from tapcell.theory.montecarlo import accepts_ties
    assert not accepts_ties(-0.5, "inclusive")
    assert accepts_ties(0.5, "strict")
    # The option compares by value: a name built at run time (a CLI's) is the same.
    assert accepts_ties(0.0, "".join(["inclu", "sive"]))


@pytest.mark.timeout(60)
def test_relax_stops_stationary_only_when_the_window_means_agree():
    # At a huge threshold every flip is accepted: rho_a stays at its random value
    # within ~0.01, so a tolerance of 0.02 stops at the second window ...
    model = SpinModel(size=40, delta=0.3, seed=15485863)
    out = relax(model, 1e6, window=2.0, tolerance=0.02, max_sweeps=40)
    assert out["reason"] == "stationary" and out["sweeps"] == 4.0
    assert model.attempts == 4 * len(model.sides)      # the sweeps counted are run
    # ... and a tolerance of 0 never does: the run ends at max_sweeps.
    model = SpinModel(size=40, delta=0.3, seed=15485863)
    out = relax(model, 1e6, window=2.0, tolerance=0.0, max_sweeps=8)
    assert out["reason"] == "max_sweeps" and out["sweeps"] == 8.0


def test_the_generator_is_xorshift64_star():
    # Vigna's xorshift64*, written here with Python integers modulo 2^64.
    from tapcell.theory.montecarlo import _next
    mask = (1 << 64) - 1
    state = reference = 88172645463325252
    for _ in range(5):
        reference ^= reference >> 12
        reference ^= (reference << 25) & mask
        reference ^= reference >> 27
        expected = (reference * 2685821657736338717) & mask
        state, out = _next(np.uint64(state))
        assert int(state) == reference and int(out) == expected


def test_flip_statistics_are_per_group_means_of_the_flip_changes():
    from tapcell.theory.configurations import GROUP_OF_CODE
    from tapcell.theory.montecarlo import flip_statistics
    stats = flip_statistics(0.3, size=30, seed=15485863, sweeps=0)
    model = SpinModel(size=30, delta=0.3, seed=15485863)        # the same random start
    groups = GROUP_OF_CODE[model.codes]
    assert stats["count"] == list(np.bincount(groups, minlength=5))
    change = model.flip_changes()
    for g in range(5):
        assert stats["mean_change"][g] == pytest.approx(change[groups == g].mean())
    # tapcell mc --flips labels its relaxed states "relaxed dA=0": the default dA.
    default, zero = (repr(flip_statistics(0.3, size=30, seed=15485863, sweeps=5, **dA))
                     for dA in ({}, {"dA": 0.0}))                  # repr: NaN == NaN
    assert default == zero
    # The paper: in states relaxed at dA = 0, flipping a group-c grain costs area.
    assert flip_statistics(0.3, size=60, sweeps=50)["mean_change"][2] > 0


def test_the_temperature_curves_axis_is_logarithmic_and_named(monkeypatch):
    import tapcell.theory.montecarlo as mc
    figures = []
    monkeypatch.setattr(mc, "save_figure", lambda fig, path: figures.append(fig))
    common = {"delta": 0.3, "rho_a": [0.5, 0.6], "rho_a_std": [0.01, 0.01], "size": 12,
              "runs": 1}
    mc.plot_curves([{**common, "T": [0.5, 5.0]}], "unused.png")
    mc.plot_curves([{**common, "dA": [-1.0, 1.0]}, {**common, "dA": [0.0, 2.0]}],
                   "unused.png")
    temperature, threshold = (fig.axes[0] for fig in figures)
    assert len(temperature.containers) == 1 and len(threshold.containers) == 2
    assert temperature.get_xscale() == "log" and "T /" in temperature.get_xlabel()
    assert threshold.get_xscale() == "linear" and "dA /" in threshold.get_xlabel()


def test_metropolis_keeps_the_area_and_counts_only_accepted_flips():
    model = SpinModel(size=30, delta=0.3, seed=15485863)
    accepted = model.run(0.0, 5, temperature=2.0) + model.run(0.0, 5, temperature=0.5)
    assert accepted == model.accepted > 0
    assert model.attempts == 10 * len(model.sides)
    np.testing.assert_array_equal(model.codes, ring_codes(model.sides, model.table))
    assert model.area == pytest.approx(model.total_area(), abs=1e-9)
    # In the stripe ground state every flip costs 13.4 (A1 - A2): at T = 0.01 none goes.
    frozen = SpinModel(size=20, delta=0.3, sides=stripes())
    assert frozen.run(0.0, 5, temperature=0.01) == 0 and frozen.accepted == 0


def test_stationary_means_the_next_sweeps_stay_there():
    # relax's default stopping rule at dA = 1 (flips go on): the mean rho_a of the next
    # 40 sweeps is within 0.01 of the value it stopped at (a stop after two windows,
    # before the state is stationary, is 0.02 to 0.03 short).
    for seed in (15485863, 32452843, 49979687):
        model = SpinModel(size=48, delta=0.3, seed=seed)
        out = relax(model, 1.0)
        assert out["reason"] == "stationary"
        later = []
        for _ in range(40):
            model.run(1.0, 1)
            later.append(model.order_parameter())
        assert abs(np.mean(later) - out["rho_a"]) < 0.01, seed


def test_without_numba_the_kernel_runs_as_python_with_the_same_flips():
    import json
    import subprocess
    import sys
    script = ("import sys, json\n"
              "sys.modules['numba'] = None\n"          # import numba now fails
              "from tapcell.theory.montecarlo import SpinModel\n"
              "m = SpinModel(size=12, delta=0.3, seed=15485863)\n"
              "a = m.run(0.5, 5); b = m.run(0.0, 2, temperature=1.0)\n"
              "print(json.dumps({'sides': m.sides.tolist(), 'accepted': [a, b],"
              " 'area': m.area_quanta}))\n")
    # numpy warns of the uint64 product's wrap-around, which xorshift64* relies on
    done = subprocess.run([sys.executable, "-W", "ignore::RuntimeWarning", "-c", script],
                          capture_output=True, text=True, check=True)
    plain = json.loads(done.stdout)
    model = SpinModel(size=12, delta=0.3, seed=15485863)
    accepted = [model.run(0.5, 5), model.run(0.0, 2, temperature=1.0)]
    assert plain == {"sides": model.sides.tolist(), "accepted": accepted,
                     "area": model.area_quanta}
    assert min(accepted) > 0


def test_one_quantum_uphill_is_refused_at_a_huge_beta():
    # All grains on one wall: every code is 63.  With an area table that is 0 except
    # for code 0 (1 quantum), flipping any grain costs exactly +1 quantum (its own code
    # becomes 0, each neighbour loses one bit: 0 to 0).  At beta = 1000 per quantum the
    # Metropolis probability is e^-1000: nothing flips; the energy rule at limit 0 agrees.
    from tapcell.theory.montecarlo import _sweep_energy, _sweep_metropolis, reverse_slot
    table = neighbour_table(6)
    slot = reverse_slot(table)
    units = np.zeros(64, dtype=np.int64)
    units[0] = 1
    for sweep, parameter in ((_sweep_metropolis, 1000.0), (_sweep_energy, 0)):
        sides = np.zeros(36, dtype=np.int64)
        codes = ring_codes(sides, table)
        state = np.array([np.uint64(88172645463325252)], dtype=np.uint64)
        accepted, change = sweep(sides, codes, table, slot, units, parameter, 200, state)
        assert (accepted, change) == (0, 0) and not sides.any()
        # at limit 1 (energy) or beta ~ 0 (Metropolis) every attempt goes
        sides = np.zeros(36, dtype=np.int64)
        codes = ring_codes(sides, table)
        easy = 1e-12 if sweep is _sweep_metropolis else 1
        accepted, _ = sweep(sides, codes, table, slot, units, easy, 1, state)
        assert accepted == 1


def test_the_random_state_goes_on_from_run_to_run():
    for temperature in (None, 1.0):
        model = SpinModel(size=12, delta=0.3, seed=15485863)
        before = int(model.seed_state[0])
        model.run(0.5, 1, temperature)
        after = int(model.seed_state[0])
        model.run(0.5, 1, temperature)
        assert before != after != int(model.seed_state[0])


def test_five_group_fractions_even_when_groups_are_absent():
    model = SpinModel(size=20, delta=0.3, sides=stripes())
    np.testing.assert_array_equal(model.group_fractions(), [1, 0, 0, 0, 0])
    from tapcell.theory.montecarlo import flip_statistics
    assert len(flip_statistics(0.3, size=12, sweeps=0)["mean_change"]) == 5


@pytest.mark.timeout(60)        # a stopping rule that misses max_sweeps loops for ever
def test_relax_stops_at_max_sweeps_between_two_windows():
    # max_sweeps need not be a multiple of the window: 7 stops after the fourth of 2.
    out = relax(SpinModel(size=12, delta=0.3), 1e6, window=2.0, tolerance=0.0,
                max_sweeps=7)
    assert out == {**out, "reason": "max_sweeps", "sweeps": 8.0}
