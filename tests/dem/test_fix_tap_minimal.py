"""fix tap on a minimal two-grain deck: every bad argument ends with a LIGGGHTS ERROR
line naming it; time-outs, computes in the table, the vector in thermo, `clear`."""

import numpy as np
import pytest

# A minimal granular deck: a few grains on a floor; {gravity} and {tap} vary.
DECK = """
atom_style granular
atom_modify map array
boundary p f f
newton off
communicate single vel yes
units si
region box block 0 0.01 0 0.0026 0 0.02 units box
create_box 1 box
create_atoms 1 single 0.002 0.0013 0.002 units box
create_atoms 1 single 0.005 0.0013 0.002 units box
set group all diameter 0.002 density 2500
region nowhere block 0 0.001 0 0.001 0.015 0.016 units box
group none region nowhere
fix m1 all property/global youngsModulus peratomtype 5e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.1
pair_style gran model hertz tangential history
pair_coeff * *
timestep 6e-6
fix bottom all wall/gran model hertz tangential history primitive type 1 zplane 0
fix integrate all nve/sphere
{gravity}
{tap}
run 200000
"""
GRAVITY = "fix gravity all gravity 9.81 vector 0 0 -1"


def run_deck(lmp, tmp_path, tap, gravity=GRAVITY, ranks=1):
    deck = tmp_path / "deck.in"
    deck.write_text(DECK.format(gravity=gravity, tap=tap))
    return lmp(deck, cwd=tmp_path, ranks=ranks, timeout=300)


@pytest.mark.parametrize("tap, needle", [
    ("fix t all tap taps 3", "'energy'"),
    ("fix t all tap energy 3", "'taps'"),
    ("fix t all tap energy -3 taps 3", "'energy'"),
    ("fix t all tap energy 3 taps -1", "'taps'"),
    ("fix t all tap energy 3 taps 0", "'taps'"),
    ("fix t all tap energy 3 taps 3 threshold 0", "'threshold'"),
    ("fix t all tap energy 3 taps 3 hold 0", "'hold'"),
    ("fix t all tap energy 3 taps 3 max_steps x", "'max_steps'"),
    ("fix t all tap energy 3 taps 3 gravity -1", "'gravity'"),
    ("fix t all tap energy 3 taps 3 wobble 2", "'wobble'"),
    ("fix t all tap energy 3 taps 3 compute nosuch", "'nosuch'"),
    ("fix t all tap energy 3 taps 3 dump nosuch", "'nosuch'"),
    ("fix t none tap energy 3 taps 3", "group 'none' has no grains"),
])
def test_bad_argument_is_named(lmp, tmp_path, tap, needle):
    code, output = run_deck(lmp, tmp_path, tap)
    assert code != 0
    errors = [line for line in output.splitlines() if line.startswith("ERROR")]
    assert errors, output[-2000:]
    assert needle in errors[0], errors[0]


def test_deck_without_gravity_is_refused(lmp, tmp_path):
    code, output = run_deck(lmp, tmp_path, "fix t all tap energy 3 taps 2", gravity="")
    assert code != 0
    assert "ERROR: Fix tap needs a 'fix gravity'" in output


def test_gravity_keyword_replaces_fix_gravity_for_the_lift(lmp, tmp_path):
    # The keyword sets g for the lift and the energy unit; fix gravity still makes
    # the grains fall.  Here: the keyword is accepted and the cycle runs through.
    code, output = run_deck(lmp, tmp_path, "fix t all tap energy 1 taps 1 gravity 9.81",
                            gravity=GRAVITY)
    assert code == 0, output[-2000:]
    assert "fix tap: tap 1 of 1 jammed" in output


def test_error_text_reaches_a_pipe_on_two_ranks(lmp, tmp_path):
    code, output = run_deck(lmp, tmp_path, "fix t all tap energy 3 taps -1", ranks=2)
    assert code != 0
    assert "ERROR: Illegal fix tap command: 'taps' must be >= 1" in output


def test_styles_survive_clear(lmp, tmp_path):
    one = DECK.format(gravity=GRAVITY, tap="fix t all tap energy 1 taps 1").replace(
        "run 200000", "run 200000\nclear")
    deck = tmp_path / "deck.in"
    deck.write_text(one + one)
    code, output = lmp(deck, cwd=tmp_path, timeout=300)
    assert code == 0, output[-2000:]
    assert output.count("fix tap: tap 1 of 1 jammed") == 2


def test_timeout_warns_and_goes_on(lmp, tmp_path):
    # A lift of 1 m g d_p flies 6731 steps; max_steps 7000 with hold 6900 can never
    # be met (nor by the initial drop): every state is recorded as not jammed.
    code, output = run_deck(lmp, tmp_path, "fix t all tap energy 1 taps 2 hold 6900 "
                            "max_steps 7000 file taps.txt")
    assert code == 0, output[-2000:]
    assert output.count("WARNING: Fix tap: tap") == 3   # taps 0, 1, 2
    assert "did not jam within max_steps = 7000" in output
    from tapcell.dem.taptable import read_tap_table
    table = read_tap_table(tmp_path / "taps.txt")
    assert list(table["tap"]) == [0, 1, 2]
    assert list(table["jammed"]) == [0, 0, 0]
    assert list(table["steps"]) == [7000, 7000, 7000]


def test_max_steps_shorter_than_the_flight_is_refused(lmp, tmp_path):
    code, output = run_deck(lmp, tmp_path, "fix t all tap energy 1 taps 2 hold 100 "
                            "max_steps 5000")
    assert code != 0
    assert "ERROR: Fix tap 'max_steps' (5000) must exceed the flight of 6731 steps" in output


def test_named_computes_land_in_the_table(lmp, tmp_path):
    tap = ("compute cke all ke\n"
           "compute zs all reduce max z x\n"
           "fix t all tap energy 1 taps 2 file taps.txt compute cke compute zs")
    code, output = run_deck(lmp, tmp_path, tap)
    assert code == 0, output[-2000:]
    from tapcell.dem.taptable import read_tap_table
    table = read_tap_table(tmp_path / "taps.txt")
    assert {"c_cke", "c_zs[1]", "c_zs[2]"} <= set(table)
    mass = 2500 * 3.141592653589793 / 6 * 0.002**3
    # The compute's total KE, per grain in m g d_p, is the fix's own ke_trans.
    ke_mgd = table["c_cke"] / 2 / (mass * 9.81 * 0.002)
    np.testing.assert_allclose(ke_mgd, table["ke_trans"], rtol=1e-4)
    # Two grains resting on the floor: the highest centre at z = r, the last at x = 5 mm.
    assert abs(table["c_zs[1]"] - 0.001).max() < 1e-5
    assert abs(table["c_zs[2]"] - 0.005).max() < 1e-4


def test_thermo_reads_the_fix_vector(lmp, tmp_path):
    tap = ("fix t all tap energy 1 taps 1\n"
           "variable done equal f_t[1]\n"
           "thermo_style custom step f_t[1] f_t[2] f_t[4] f_t[6]\n"
           "thermo 1000")
    deck = DECK.format(gravity=GRAVITY, tap=tap) + 'print "taps done: ${done}"\n'
    path = tmp_path / "deck.in"
    path.write_text(deck)
    code, output = lmp(path, cwd=tmp_path, timeout=300)
    assert code == 0, output[-2000:]
    assert "taps done: 1" in output


def test_times_and_steps_give_the_same_taps(lmp, tmp_path):
    # At dt 6e-6 s, hold_time 3e-3 s and sample_time 6e-5 s are 500 and 10 steps.
    runs = {}
    for name, keywords in {"steps": "hold 500 every 10 max_steps 400000",
                           "times": "hold_time 3e-3 sample_time 6e-5 max_time 2.4"}.items():
        folder = tmp_path / name
        folder.mkdir()
        code, output = run_deck(lmp, folder, f"fix t all tap energy 1 taps 2 {keywords} "
                                "file taps.txt")
        assert code == 0, output[-2000:]
        assert "for 500 steps (0.003 s), sampled every 10 steps (6e-05 s)" in output
        from tapcell.dem.taptable import read_tap_table
        runs[name] = read_tap_table(folder / "taps.txt")
    assert list(runs["steps"]["step"]) == list(runs["times"]["step"])


def test_the_jam_test_keeps_its_seconds_at_another_timestep(lmp, tmp_path):
    deck = DECK.replace("timestep 6e-6", "timestep 1.5e-5")
    (tmp_path / "deck.in").write_text(deck.format(
        gravity=GRAVITY, tap="fix t all tap energy 1 taps 1 hold_time 3e-3 sample_time 6e-5"))
    code, output = lmp(tmp_path / "deck.in", cwd=tmp_path, timeout=300)
    assert code == 0, output[-2000:]
    assert "for 200 steps (0.003 s), sampled every 4 steps (6e-05 s)" in output


def test_the_timestep_margin_is_reported(lmp, tmp_path):
    (tmp_path / "deck.in").write_text(DECK.format(gravity=GRAVITY,
                                                  tap="fix t all tap energy 3 taps 1")
                                      + 'print "margin $(f_t[9]) $(f_t[10])"\n')
    code, output = lmp(tmp_path / "deck.in", cwd=tmp_path, timeout=300)
    assert code == 0, output[-2000:]
    # The deck's grains (2 mm, 2500 kg/m^3, E 5e6 Pa, nu 0.45, m = 1.0472e-5 kg):
    # T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766) = 1.2592e-4 s (G = 1.7241e6 Pa); the
    # grain-pair Hertz time of an impact at 0.3431 m/s, 2.87 ((m/2)^2 / ((R/2) E*^2 v))^(1/5)
    # with E* = E / (2 (1 - nu^2)) = 3.1348e6 Pa, is 3.163e-4 s, the shorter (the wall's,
    # m* = m and R* = R, is 2^(1/5) times longer).
    assert ("timestep 6e-06 s = 4.76 % of the Rayleigh time 0.0001259 s, 1.90 % of the "
            "Hertz contact time") in output
    words = next(l for l in output.splitlines() if l.startswith("margin ")).split()
    assert abs(float(words[1]) - 6e-6 / 1.2592e-4) < 1e-5
    assert abs(float(words[2]) - 6e-6 / 3.163e-4) < 1e-5


def test_without_material_properties_the_margin_is_a_warning(lmp, tmp_path):
    # No granular pair style and no youngsModulus: fix tap still runs (setup of run 0).
    deck = (DECK.replace("atom_modify map array", "atom_modify map array sort 0 0")
            .replace("fix m1 all property/global youngsModulus peratomtype 5e6\n", "")
            .replace("pair_style gran", "#").replace("pair_coeff", "#")
            .replace("fix bottom", "#").replace("run 200000", "run 0"))
    (tmp_path / "deck.in").write_text(deck.format(gravity=GRAVITY,
                                                  tap="fix t all tap energy 1 taps 1"))
    code, output = lmp(tmp_path / "deck.in", cwd=tmp_path, timeout=300)
    assert code == 0, output[-2000:]
    assert "WARNING: Fix tap: no youngsModulus/poissonsRatio property/global; the " \
        "timestep's margin is not reported" in output


@pytest.mark.parametrize("gravity, tap, needle", [
    ("fix gravity all gravity 9.81 vector 1 0 0", "fix t all tap energy 1 taps 1",
     "needs gravity along -z"),
    ("fix gravity all gravity 9.81 vector 0 0 1", "fix t all tap energy 1 taps 1",
     "needs gravity along -z"),
    (GRAVITY, "fix t all tap energy 1 taps 1 gravity 19.62", "disagrees with fix gravity"),
    (GRAVITY, "fix t all tap energy 1 taps 1\nfix u all tap energy 1 taps 1",
     "Only one fix tap per run: 't' and 'u'"),
])
def test_gravity_and_the_one_fix_tap_are_checked(lmp, tmp_path, gravity, tap, needle):
    code, output = run_deck(lmp, tmp_path, tap, gravity=gravity)
    assert code != 0
    assert "ERROR: " in output and needle in output


def test_compute_walls_outside_the_box_are_refused(lmp, tmp_path):
    # The minimal deck's box is 0 .. 0.0026 in y: walls at -1 and 1 would put every
    # grain on the front, touching neither wall (rho_a 0 without a word).
    code, output = run_deck(lmp, tmp_path, "compute cg all configgroups walls -1 1\n"
                            "fix t all tap energy 1 taps 1 compute cg")
    assert code != 0
    assert "ERROR: Illegal compute configgroups command: 'walls' -1 1 lie outside the " \
        "box's y range 0 .. 0.0026" in output
