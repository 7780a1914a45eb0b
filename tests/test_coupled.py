"""The coupled cell's joint ensemble: pure limit, exact against fast, symmetry, the
equal-height constraint pair by pair, limits, and `tapcell coupled`."""

import copy
import json
import math
from functools import lru_cache

import numpy as np
import pytest
from scipy.special import logsumexp, ndtr

from tapcell.cli import main
from tapcell.theory.joint_ensemble import (COUPLINGS, FIXED_GRAINS, VISIBLE_SHARE,
                                           CoupledEnsemble, composition_step,
                                           constraint_scales, height_loss)
from tapcell.theory.edwards import EdwardsEnsemble
from tapcell.theory.joint_partition import (SLICE_STEP, SUBBINS, _frame, _slice_density,
                                            bin_index, combine, constraint_values,
                                            exact_histogram, fast_histogram, fast_joint,
                                            tilted, tilted_peak)
from tapcell.theory.model import LogWeight
from tapcell.theory.partition import STEP, WIDTH, compositions_of, exact_sum, fast_sum
from tests.built_weights import Flat, Gaussian

HALF_L = 34.5


@pytest.mark.parametrize("coupling", FIXED_GRAINS)      # exchanging: test_joint_exchange
def test_equal_widths_give_the_pure_ensemble_of_a_half(coupling):
    X = 0.3
    pure = EdwardsEnsemble(0.3, M=3000, L=HALF_L).compute(X).rho
    res = CoupledEnsemble(0.3, 0.3, M=6000, coupling=coupling).compute(X).results
    one, two = res.halves["1"].rho, res.halves["2"].rho
    np.testing.assert_allclose(one, two, atol=1e-12)
    if coupling == "independent":
        np.testing.assert_allclose(one, pure, atol=1e-12)
    else:
        # Conditioning on u_1 = u_2 moves a half's mean composition by O(1) grains
        # (third cumulants), not by a fraction of M: well below half a grain.
        assert np.abs(one - pure).max() * 3000 < 0.5


def test_the_pure_limit_deviation_is_a_fixed_number_of_grains():
    """Delta rho * M/2 is the same at M = 600 and 60000: a finite-size term of the
    conditioning, not an error of the sum."""
    shifts = []
    for M in (600, 60000):
        pure = EdwardsEnsemble(0.3, M=M // 2, L=HALF_L).compute(0.3).rho
        res = CoupledEnsemble(0.3, 0.3, M=M, coupling="equal-c").compute(0.3).results
        shifts.append((res.halves["1"].rho - pure) * (M // 2))
    np.testing.assert_allclose(shifts[0], shifts[1], atol=0.01)


@lru_cache(maxsize=None)
def _exact(coupling, half_M, X):
    weights = [LogWeight(d, X, M=half_M, L=HALF_L) for d in (0.2, 0.3)]
    kappas = constraint_scales(coupling, (0.2, 0.3))
    step = composition_step(kappas)
    hist = [exact_histogram(w, k, step) for w, k in zip(weights, kappas)]
    return weights, kappas, step, hist


@pytest.mark.parametrize("coupling,tolerance", [
    # The fast sum replaces the integer sum over a thin slab of compositions by its
    # integral; the difference falls with M (6e-5 at M/2 = 150 for equal-c).
    ("equal-c", 5e-4), ("equal-height", 2e-5)])
def test_exact_and_fast_joint_sums_agree(coupling, tolerance):
    weights, kappas, step, hist = _exact(coupling, 100, 1.0)
    exact = combine(*hist)
    fast = fast_joint(weights[0], kappas[0], weights[1], kappas[1], step)
    for half in range(2):
        assert np.abs(exact.mean_n[half] - fast.mean_n[half]).max() / 100 < tolerance
    # ln Z itself (the bins' widths and the slab volumes): 4e-3 apart for equal-c and
    # 2e-5 for equal-height, measured at M/2 = 100
    assert fast.ln_z == pytest.approx(exact.ln_z, abs=1e-2)
    assert exact.ln_z > 500


def test_swapping_the_halves_swaps_the_results():
    for coupling in FIXED_GRAINS:
        a = CoupledEnsemble(0.2, 0.3, coupling=coupling).compute(0.3).results
        b = CoupledEnsemble(0.3, 0.2, coupling=coupling).compute(0.3).results
        np.testing.assert_allclose(a.halves["1"].rho, b.halves["2"].rho, atol=1e-9)
        np.testing.assert_allclose(a.halves["2"].rho, b.halves["1"].rho, atol=1e-9)
    weights, kappas, step, hist = _exact("equal-height", 100, 1.0)
    ab, ba = combine(hist[0], hist[1]), combine(hist[1], hist[0])
    np.testing.assert_allclose(ab.mean_n[0], ba.mean_n[1], atol=1e-9)


def test_equal_height_sums_only_pairs_of_equal_height():
    """Brute force over every pair of compositions of 10 grains per half."""
    half_M, X = 10, 0.5
    deltas = (0.2, 0.3)
    weights = [LogWeight(d, X, M=half_M, L=HALF_L) for d in deltas]
    kappas = constraint_scales("equal-height", deltas)
    step = composition_step(kappas)
    n = compositions_of(half_M, 5).astype(float)
    ln_w = [w(n) for w in weights]
    heights = [height_loss(n, d, HALF_L) for d in deltas]
    bins = [bin_index(constraint_values(n, w, k), step) for w, k in zip(weights, kappas)]
    admitted = bins[0][:, None] == bins[1][None, :]
    # One bin of u is this much height: heights of admitted pairs differ by less.
    bin_height = VISIBLE_SHARE * step / HALF_L
    gap = np.abs(heights[0][:, None] - heights[1][None, :])
    assert admitted.any()
    assert gap[admitted].max() < bin_height
    pair = np.where(admitted, ln_w[0][:, None] + ln_w[1][None, :], -np.inf)
    p = np.exp(pair - pair.max())
    p /= p.sum()
    brute = (p.sum(axis=1) @ n, p.sum(axis=0) @ n)
    res = combine(*[exact_histogram(w, k, step) for w, k in zip(weights, kappas)])
    for half in range(2):
        np.testing.assert_allclose(res.mean_n[half], brute[half], atol=1e-9)
    # Z itself: the sum over the admitted pairs, and every composition of each half seen
    assert res.ln_z == pytest.approx(pair.max() + math.log(np.exp(pair - pair.max()).sum()),
                                     rel=1e-12)
    assert res.points == 2 * math.comb(half_M + 4, 4)


@pytest.mark.parametrize("tau_scale", [0.0, 1.5, -4.0])
def test_each_bin_of_the_exact_histogram_sums_its_compositions_whatever_the_tilt(tau_scale):
    """Brute force over the 1001 compositions of 10 grains: ln H(k) and the mean
    composition of each bin k = floor(u / step).  The tilt e^{tau u} only moves the
    reference (here by tau step = 1.5 or -4 a bin, across 30 bins)."""
    weight = LogWeight(0.3, 0.5, M=10, L=HALF_L)
    kappa = constraint_scales("equal-height", (0.2, 0.3))[1]
    step = composition_step(constraint_scales("equal-height", (0.2, 0.3)))
    n = compositions_of(10, 5).astype(float)
    ln_w = weight(n)
    k = np.floor(kappa * (n @ weight.c) / step + 1e-9).astype(int)
    hist = exact_histogram(weight, kappa, step, tau=tau_scale / step)
    assert hist.points == len(n) == 1001
    filled = 0
    for b in range(len(hist.ln_h)):
        inside = k == hist.first + b
        if not inside.any():
            assert hist.ln_h[b] == -np.inf
            continue
        filled += 1
        top = ln_w[inside].max()
        share = np.exp(ln_w[inside] - top)
        assert hist.ln_h[b] == pytest.approx(top + math.log(share.sum()), rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(hist.mean_n[b], share @ n[inside] / share.sum(), atol=1e-9)
    assert filled == len(set(k)) > 10


def test_each_bin_of_the_exact_histogram_of_two_grains_by_hand():
    """Two grains, kappa 1 and a step of 4.5 (the largest one-grain change): u runs
    from 3 (two e) to 12 (two a), bins 0 to 2, and the histogram covers them with its
    room of empty bins reaching below bin 0.  Each bin by hand from the 15
    compositions."""
    weight = LogWeight(0.3, 1.0, M=2, L=HALF_L)
    n = compositions_of(2, 5).astype(float)
    k = np.floor(n @ weight.c / 4.5 + 1e-9).astype(int)
    assert sorted(set(k)) == [0, 1, 2]
    hist = exact_histogram(weight, 1.0, 4.5)
    bins = hist.first + np.arange(len(hist.ln_h))
    assert hist.first <= 0 and bins[-1] >= 2
    ln_w = weight(n)
    for b, ln_h in zip(bins, hist.ln_h):
        if (k == b).any():
            assert ln_h == pytest.approx(np.logaddexp.reduce(ln_w[k == b]), rel=1e-12)
        else:
            assert ln_h == -np.inf


def test_a_strong_tilt_keeps_the_bins_at_the_top_of_the_tilted_weight():
    """10 grains, kappa 1, tau = 25 a unit of u: the tilt spans 25 * 45 = 1125 across
    u = 15..60, far more than ln w's own 37.  Every bin within e^-700 of the tilted
    maximum is its exact sum (brute force), and none overflows."""
    weight, step, tau = LogWeight(0.3, 1.0, M=10, L=HALF_L), 1.5, 25.0
    n = compositions_of(10, 5).astype(float)
    ln_w = weight(n)
    k = np.floor(n @ weight.c / step + 1e-9).astype(int)
    hist = exact_histogram(weight, 1.0, step, tau)
    bins = hist.first + np.arange(len(hist.ln_h))
    by_hand = np.array([np.logaddexp.reduce(ln_w[k == b]) if (k == b).any() else -np.inf
                        for b in bins])
    below_top = (by_hand + tau * bins * step).max() - (by_hand + tau * bins * step)
    kept = below_top < 700
    assert kept.sum() > 15 and not np.isnan(hist.ln_h).any()
    assert not np.isposinf(hist.ln_h).any()
    np.testing.assert_allclose(hist.ln_h[kept], by_hand[kept], rtol=1e-12)


def test_equal_height_halves_have_the_same_mean_height():
    res = CoupledEnsemble(0.2, 0.3, coupling="equal-height").compute(0.3).results
    step = res.constraint_step
    assert abs(res.halves["1"].height_loss - res.halves["2"].height_loss) \
        < VISIBLE_SHARE * step / HALF_L
    independent = CoupledEnsemble(0.2, 0.3, coupling="independent").compute(0.3).results
    assert abs(independent.halves["1"].height_loss - independent.halves["2"].height_loss) > 0.5


@pytest.mark.parametrize("coupling", ["independent", "equal-c"])
def test_small_compactivity_orders_both_halves(coupling):
    res = CoupledEnsemble(0.2, 0.3, coupling=coupling).compute(1e-4).results
    for half in ("1", "2"):
        assert res.halves[half].rho[0] > 0.999


def test_equal_c_gives_both_halves_one_composition():
    """The halves' weights differ only by a factor e^{beta sum n_i c_i}, which the
    constraint makes equal up to its change within one bin: the same composition on
    both sides to a small fraction of a grain, at any X."""
    for X in (0.1, 1.0, 1e6):
        res = CoupledEnsemble(0.2, 0.3, coupling="equal-c").compute(X).results
        shift = np.abs(res.halves["1"].rho - res.halves["2"].rho).max() * res.half_M
        assert shift < 0.1


def test_mean_compactivity_is_used(capsys):
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.2",
                 "--X2", "0.4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert math.isclose(out["X"], 0.3)
    assert set(out["rho"]) == {"1", "2"}
    assert set(out["rho"]["1"]) == set("abcde")
    assert math.isclose(sum(out["rho"]["2"].values()), 1.0, rel_tol=1e-9)
    direct = CoupledEnsemble(0.2, 0.3).compute(0.3).results
    assert math.isclose(out["rho"]["1"]["a"], direct.halves["1"].rho[0], rel_tol=1e-9)


def test_all_couplings_in_one_call(capsys):
    """One X: every coupling but own-x, which takes each half's X; X1 and X2: all."""
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X", "0.3",
                 "--coupling", "all", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["couplings"]) == set(COUPLINGS) - {"own-x"}
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.1", "--X2",
                 "0.25", "--coupling", "all", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["couplings"]
    assert set(out) == set(COUPLINGS)
    assert out["own-x"]["X_half"] == {"1": 0.1, "2": 0.25}
    assert out["exchange"]["X_half"] == {"1": 0.175, "2": 0.175}
    for r in out.values():
        assert r["grains"]["1"] + r["grains"]["2"] == pytest.approx(6000, abs=2)
        assert r["grains_per_half_row"] == {"1": 34.5, "2": 34.5}
    for name in ("exchange", "own-x"):
        assert out[name]["top"]["1"] == pytest.approx(out[name]["top"]["2"], abs=1e-9)
        assert out[name]["grains"]["2"] > out[name]["grains"]["1"]


@pytest.mark.parametrize("args,message", [
    (["--delta1", "0.5", "--delta2", "0.3", "--X", "1"], "--delta1"),
    (["--delta1", "0.2", "--delta2", "0", "--X", "1"], "--delta2"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "-1"], "--X"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X1", "0.2"], "--X2"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "1", "--X1", "1", "--X2", "1"], "not both"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "1", "--M", "1"], "--M"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "1", "--M", "6000", "--method", "exact"],
     "small M"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "0.2", "--coupling", "own-x"],
     "coupling own-x takes each half's own compactivity: give --X1 and --X2, not --X"),
    (["--delta1", "0.2", "--delta2", "0.3", "--X", "0.2", "--coupling", "exchange",
      "--method", "exact"], "the exact exchange sum is for small cells"),
])
def test_bad_input_is_named(args, message, capsys):
    assert main(["coupled"] + args) == 2
    assert message in capsys.readouterr().err


def test_the_paper_effect_is_reported_per_coupling(capsys):
    """X1 = 0.10, X2 = 0.24 give pure halves with rho_a 0.54 and 0.56.  At the mean X the
    independent halves follow their change of X (narrow less ordered, wide more);
    equal-c reverses both, the paper's 'opposite to the change of compactivity'."""
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.10",
                 "--X2", "0.24", "--coupling", "all", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["couplings"]
    alone = out["independent"]["effect"]["alone"]
    assert out["independent"]["rho"]["1"]["a"] < alone["1"]
    assert out["independent"]["rho"]["2"]["a"] > alone["2"]
    assert out["independent"]["effect"]["shows_effect"] is False
    assert out["equal-c"]["effect"]["shows_effect"] is True
    assert out["equal-c"]["effect"]["narrow"] == "1"


def test_results_before_compute_say_what_is_missing():
    from tapcell.results import NotComputedError
    with pytest.raises(NotComputedError, match="compute"):
        CoupledEnsemble(0.2, 0.3).results


def test_the_printed_exchanging_couplings_name_their_x_and_tension(capsys):
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.1",
                 "--X2", "0.25", "--coupling", "own-x"]) == 0
    out = capsys.readouterr().out
    assert "coupling own-x: delta1 0.2 | delta2 0.3, X 0.1 | 0.25 (each half its own)" in out
    assert "common surface held by tau = " in out and " grains 29" in out and " top 73." in out


def test_independent_halves_multiply_their_sums():
    """ln Z of independent halves is the sum of the two halves' ln Z (different widths,
    so a half counted twice shows)."""
    res = CoupledEnsemble(0.2, 0.3, M=6000, coupling="independent").compute(0.3).results
    halves = [fast_sum(LogWeight(d, 0.3, M=3000, L=HALF_L)).ln_z for d in (0.2, 0.3)]
    assert halves[0] != pytest.approx(halves[1], rel=1e-3)
    assert res.ln_z == pytest.approx(halves[0] + halves[1], rel=1e-12)


def test_a_method_named_at_run_time_is_the_same_method():
    # names built at run time, as argparse gives them: compared by value, not identity
    exact, fast = "".join(["ex", "act"]), "".join(["fa", "st"])
    by_name = CoupledEnsemble(0.2, 0.3, M=6, L=4.0, coupling="exchange", method=exact)
    literal = CoupledEnsemble(0.2, 0.3, M=6, L=4.0, coupling="exchange", method="exact")
    a, b = by_name.compute(X=0.2).results, literal.compute(X=0.2).results
    assert a.method == "exact" and a.tension == b.tension and a.ln_z == b.ln_z
    saddle = CoupledEnsemble(0.2, 0.3, coupling="exchange", method=fast).compute(X=0.2)
    assert saddle.results.method == "saddle"             # fast, for an exchanging coupling
    independent = CoupledEnsemble(0.2, 0.3, coupling="independent", method=fast)
    assert independent.compute(0.2).results.method == "fast"
    saddle_name = "".join(["sad", "dle"])
    for coupling in ("independent", "equal-c"):
        a = CoupledEnsemble(0.2, 0.3, coupling=coupling, method=saddle_name).compute(0.2)
        b = CoupledEnsemble(0.2, 0.3, coupling=coupling, method="saddle").compute(0.2)
        np.testing.assert_array_equal(a.results.halves["1"].rho, b.results.halves["1"].rho)
    # M = 40 a half: large enough for the fast sum to differ from the exact one (1e-7)
    small = dict(M=80, L=69.0, coupling="independent")
    a = CoupledEnsemble(0.2, 0.3, method=exact, **small).compute(0.2).results
    weights = [LogWeight(d, 0.2, M=40, L=34.5) for d in (0.2, 0.3)]
    assert a.ln_z == pytest.approx(sum(exact_sum(w).ln_z for w in weights), rel=1e-14)
    assert a.ln_z != pytest.approx(sum(fast_sum(w).ln_z for w in weights), rel=1e-9)


def test_the_prediction_at_two_compactivities_uses_their_mean_except_own_x():
    from tapcell.theory.joint_ensemble import joint_prediction_at
    out = joint_prediction_at(0.2, 0.1, 0.3, 0.3, couplings=["independent", "own-x"])
    assert (out.X1, out.X2) == (0.1, 0.3) and out.X == pytest.approx(0.2, rel=1e-15)
    assert list(out.couplings) == ["independent", "own-x"]         # those asked for
    independent = out.couplings["independent"]
    assert independent.X == out.X
    assert [independent.halves[k].X for k in "12"] == [out.X, out.X]
    own = out.couplings["own-x"]
    assert [own.halves[k].X for k in "12"] == [0.1, 0.3]
    assert own.X == pytest.approx(0.2, rel=1e-15)             # the mean of the halves' X


def test_the_paper_effect_compares_each_half_with_its_pure_ensemble_of_half_size():
    from tapcell.theory.joint_ensemble import paper_effect
    result = CoupledEnsemble(0.2, 0.3, coupling="equal-c").compute(0.2).results
    effect = paper_effect(result, 0.15, 0.25)
    for key, delta, X in (("1", 0.2, 0.15), ("2", 0.3, 0.25)):
        alone = EdwardsEnsemble(delta, M=3000, L=34.5).compute(X).rho[0]
        assert effect.alone[key] == alone
        assert effect.coupled[key] == result.halves[key].rho[0]
    assert effect.narrow == "1"
    # Under the paper's preset rho_a at fixed M does not depend on L; under the text's
    # g_s = (V_f / V_f(a))^L it does, so there the halves' length L/2 shows.
    text = paper_effect(result, 0.15, 0.25, model="text")
    for key, delta, X in (("1", 0.2, 0.15), ("2", 0.3, 0.25)):
        half = EdwardsEnsemble(delta, M=3000, L=34.5, model="text").compute(X).rho[0]
        whole = EdwardsEnsemble(delta, M=3000, L=69.0, model="text").compute(X).rho[0]
        assert text.alone[key] == half and half != pytest.approx(whole, rel=1e-3)


@pytest.mark.parametrize("coupling", COUPLINGS)
def test_a_coupling_named_at_run_time_is_the_same_coupling(coupling):
    # as argparse gives it: a string equal to the literal, not the same object
    named = "".join(list(coupling))
    for method in ("saddle", "fast"):
        a = CoupledEnsemble(0.2, 0.3, coupling=named, method=method).compute(X1=0.2, X2=0.25)
        b = CoupledEnsemble(0.2, 0.3, coupling=coupling, method=method).compute(X1=0.2, X2=0.25)
        for key in "12":
            np.testing.assert_array_equal(a.results.halves[key].rho, b.results.halves[key].rho)


def test_own_x_takes_both_halves_compactivities_and_nothing_else():
    from tapcell.theory.joint_ensemble import half_compactivities
    assert half_compactivities("own-x", X1=0.1, X2=0.3) == (0.1, 0.3)
    for given in ({"X": 0.2}, {"X": 0.2, "X1": 0.1, "X2": 0.3}, {"X1": 0.1}, {"X2": 0.3},
                  {"X": 0.2, "X1": 0.1}):
        with pytest.raises(ValueError, match="own-x takes each half's own compactivity"):
            half_compactivities("own-x", **given)


def test_the_prediction_from_two_pure_cells_fits_each_and_names_a_width_out_of_reach():
    from tapcell.theory.edwards import FitError, fit_compactivity
    from tapcell.theory.joint_ensemble import joint_prediction, joint_prediction_at
    out = joint_prediction(0.2, 0.62, 0.3, 0.55, couplings=["independent"])
    X1, X2 = fit_compactivity(0.2, 0.62), fit_compactivity(0.3, 0.55)
    assert (out.X1, out.X2) == (X1, X2)
    at = joint_prediction_at(0.2, X1, 0.3, X2, couplings=["independent"])
    np.testing.assert_array_equal(out.couplings["independent"].halves["1"].rho,
                                  at.couplings["independent"].halves["1"].rho)
    for bad, width in (((0.2, 0.01, 0.3, 0.55), "0.2"), ((0.2, 0.62, 0.3, 0.01), "0.3")):
        with pytest.raises(FitError, match=f"pure delta = {width}: rho_a = 0.01 is outside"):
            joint_prediction(*bad, couplings=["independent"])


def test_a_composition_step_is_the_largest_change_of_one_grain_to_a_neighbouring_group():
    from tapcell.theory.model import AREA_COEFFICIENTS
    for coupling in ("equal-height", "equal-c"):
        kappas = constraint_scales(coupling, (0.2, 0.3))
        changes = [abs(k * (AREA_COEFFICIENTS[i + 1] - AREA_COEFFICIENTS[i]))
                   for k in kappas for i in range(4)]
        assert composition_step(kappas) == pytest.approx(max(changes), rel=1e-15)


def _effect_of(coupled_rho_a, X1=0.15, X2=0.25, deltas=(0.2, 0.3)):
    """paper_effect on a result whose halves have the given rho_a (a stand-in result)."""
    from types import SimpleNamespace
    from tapcell.theory.joint_ensemble import paper_effect
    halves = {k: SimpleNamespace(rho=np.array([r, 1 - r, 0, 0, 0]))
              for k, r in zip("12", coupled_rho_a)}
    result = SimpleNamespace(deltas=deltas, half_M=3000, L=69.0, halves=halves)
    return paper_effect(result, X1, X2)


def test_the_paper_effect_needs_the_narrow_half_more_ordered_and_the_wide_less():
    alone = [EdwardsEnsemble(d, M=3000, L=34.5).compute(x).rho[0]
             for d, x in ((0.2, 0.15), (0.3, 0.25))]
    up, down = 0.01, -0.01
    cases = {(up, down): True, (up, up): False, (down, down): False, (down, up): False,
             (0.0, down): False, (up, 0.0): False}            # equal is no effect
    for (d1, d2), expected in cases.items():
        effect = _effect_of((alone[0] + d1, alone[1] + d2))
        assert effect.shows_effect is expected, (d1, d2)
    # the narrow half is the one of smaller delta, whichever the key
    assert _effect_of((0.5, 0.5)).narrow == "1"
    swapped = _effect_of((0.5, 0.5), X1=0.25, X2=0.15, deltas=(0.3, 0.2))
    assert swapped.narrow == "2"
    assert _effect_of((alone[1] - 0.01, alone[0] + 0.01), X1=0.25, X2=0.15,
                      deltas=(0.3, 0.2)).shows_effect


def test_an_effect_within_the_numerical_error_is_no_yes():
    """A coupled half that moves by 4e-4 from its pure ensemble, below the sums' error
    (EFFECT_TOLERANCE, 1e-3), is no evidence of the coupling effect either way."""
    from tapcell.theory.joint_ensemble import EFFECT_TOLERANCE, effect_verdict
    assert EFFECT_TOLERANCE == 1e-3
    alone = [EdwardsEnsemble(d, M=3000, L=34.5).compute(x).rho[0]
             for d, x in ((0.2, 0.15), (0.3, 0.25))]
    small = _effect_of((alone[0] + 4e-4, alone[1] - 4e-4))
    assert small.verdict == "within the numerical error" and small.shows_effect is False
    assert _effect_of((alone[0] + 2e-3, alone[1] - 2e-3)).verdict == "yes"
    assert _effect_of((alone[0] - 2e-3, alone[1] - 4e-4)).verdict == "no"
    # one half beyond the tolerance and the other within it: not both, no verdict
    assert effect_verdict({"1": 0.5, "2": 0.5}, {"1": 0.503, "2": 0.4995}, "1", "2") == \
        "within the numerical error"


def test_whole_number_cells_and_a_length_of_zero():
    whole = CoupledEnsemble(0.2, 0.3, M=6000.0, coupling="independent").compute(0.3)
    assert whole.M == 6000 and whole.half_M == 3000
    assert CoupledEnsemble(0.2, 0.3, M=2).half_M == 1             # the smallest cell
    assert CoupledEnsemble(0.2, 0.3, L=1.0).half_L == 0.5          # any length > 0
    for bad, message in (({"M": 6000.5}, "M must be an integer >= 2, got 6000.5"),
                         ({"M": 1}, "M must be an integer >= 2, got 1"),
                         ({"M": "10"}, "M must be an integer >= 2, got 10"),   # text
                         ({"L": 0.0}, "L must be > 0, got 0.0"),
                         ({"L": -5.0}, "L must be > 0, got -5.0")):
        with pytest.raises(ValueError, match=message):
            CoupledEnsemble(0.2, 0.3, **bad)


def test_only_the_constrained_couplings_have_constraint_scales():
    from tapcell.theory.model import area_gap
    assert constraint_scales("equal-height", (0.2, 0.3)) == (area_gap(0.2), area_gap(0.3))
    assert constraint_scales("equal-c", (0.2, 0.3)) == (1.0, 1.0)
    for coupling in ("independent", "exchange", "own-x"):
        with pytest.raises(ValueError, match=f"coupling '{coupling}' has no constraint"):
            constraint_scales(coupling, (0.2, 0.3))
    with pytest.raises(ValueError, match="unknown coupling 'equal' \\(choose independent, "
                       "equal-height, equal-c, exchange, own-x\\)"):
        constraint_scales("equal", (0.2, 0.3))


def test_one_compactivity_or_the_two_halves_not_both():
    from tapcell.theory.joint_ensemble import mean_compactivity
    assert mean_compactivity(X=0.2) == 0.2
    assert mean_compactivity(X1=0.1, X2=0.3) == pytest.approx(0.2, rel=1e-15)
    for given in ({"X": 0.2, "X1": 0.1}, {"X": 0.2, "X2": 0.3},
                  {"X": 0.2, "X1": 0.1, "X2": 0.3}):
        with pytest.raises(ValueError, match="give X, or X1 and X2, not both"):
            mean_compactivity(**given)


def test_the_exact_joint_sum_is_chosen_by_its_name_at_run_time():
    """equal-c with method "exact" (a name built at run time) is the exact joint sum:
    the combined exact histograms of the two halves (M/2 = 100), not the fast sum."""
    exact_name = "".join(["ex", "act"])
    res = CoupledEnsemble(0.2, 0.3, M=200, coupling="equal-c", method=exact_name).compute(1.0)
    weights, kappas, step, hist = _exact("equal-c", 100, 1.0)
    exact = combine(*hist)
    fast = fast_joint(weights[0], kappas[0], weights[1], kappas[1], step)
    for half, key in enumerate("12"):
        rho = res.results.halves[key].rho
        np.testing.assert_allclose(rho, exact.mean_n[half] / 100, rtol=1e-12)
    assert np.abs(exact.mean_n[0] - fast.mean_n[0]).max() > 1e-6     # the two sums differ


def test_an_all_narrow_peak_is_summed_over_its_box_of_integers_as_exactly():
    """At M/2 = 40 (X = 1) every group of both halves is narrow: the fast sum bins the
    integer compositions of the box around the tilted peak, the exact sum all of them
    (measured: 3e-10 apart in ln Z, 4e-9 grains in the means)."""
    from tapcell.theory.joint_partition import exact_joint
    weights = [LogWeight(d, 1.0, M=40, L=HALF_L) for d in (0.2, 0.3)]
    kappas = constraint_scales("equal-c", (0.2, 0.3))
    step = composition_step(kappas)
    fast = fast_joint(weights[0], kappas[0], weights[1], kappas[1], step)
    exact = exact_joint(weights[0], kappas[0], weights[1], kappas[1], step)
    assert exact.points == 2 * math.comb(44, 4) and 0 < fast.points < exact.points
    assert fast.ln_z == pytest.approx(exact.ln_z, abs=1e-8)
    for half in range(2):
        np.testing.assert_allclose(fast.mean_n[half], exact.mean_n[half], atol=1e-6)
    # ten grains a half have no Gaussian peak in u to sum around
    small = [LogWeight(d, 0.5, M=10, L=HALF_L) for d in (0.2, 0.3)]
    with pytest.raises(ArithmeticError, match="neither half has a Gaussian width"):
        fast_joint(small[0], kappas[0], small[1], kappas[1], step)


def test_an_all_narrow_box_of_many_blocks_bins_each_composition_once_in_its_window():
    """At M = 60 (X = 1, delta 0.3) every group is narrow and the box around the peak
    holds 210140 compositions, more than one block of the binning.  Over the whole box
    each composition is binned once, each bin is the sum over the box's compositions
    in it; over a window of +-1 sigma in u only the window's bins are summed, and they
    are the exact histogram's (the box reaches 5.5 sigma + 2 grains past them;
    measured: 1.4e-9 apart in ln H at most, in the window's first bin)."""
    weight, step = LogWeight(0.3, 1.0, M=60, L=HALF_L), 1.5
    coords, _, _, narrow, box = _frame(weight, WIDTH)
    assert narrow == [0, 1, 2, 3] and len(box) > 200_000
    n = coords.full(box)
    u = constraint_values(n, weight, 1.0)
    k, ln_w = bin_index(u, step), weight(n)
    peak = tilted_peak(weight, 1.0, 0.0)

    whole = fast_histogram(weight, 1.0, step, 0.0, u.min(), u.max(), peak.sigma_u)
    bins = whole.first + np.arange(len(whole.ln_h))
    assert whole.points == len(box)
    by_hand = [logsumexp(ln_w[k == b]) if (k == b).any() else -np.inf for b in bins]
    np.testing.assert_allclose(whole.ln_h, by_hand, rtol=0, atol=1e-10)

    window = fast_histogram(weight, 1.0, step, 0.0, peak.u - peak.sigma_u,
                            peak.u + peak.sigma_u, peak.sigma_u)
    inside = (k >= window.first) & (k < window.first + len(window.ln_h))
    assert len(window.ln_h) < len(whole.ln_h) and window.points == int(inside.sum())
    exact = exact_histogram(weight, 1.0, step)
    part = slice(window.first - exact.first, window.first - exact.first + len(window.ln_h))
    np.testing.assert_allclose(window.ln_h, exact.ln_h[part], rtol=0, atol=1e-8)
    np.testing.assert_allclose(window.mean_n, exact.mean_n[part], rtol=0, atol=1e-7)


@pytest.mark.parametrize("delta, pull", [(0.3, 2.0), (0.2, -2.0)])
def test_each_half_of_the_slice_sum_matches_the_exact_histogram_bin_by_bin(delta, pull):
    """The fast histogram of one half, tilted by tau = pull / sigma_u as the joint tilt
    tilts it, against the exact histogram bin by bin over +-3 sigma of the tilted peak
    (M = 150, X = 1: two groups are integrated, the others summed).  The tilt is divided
    out of every bin; the bins' integer-versus-integral errors do not cancel here as
    they do in Z.  Measured: at most 0.081 (0.049) in ln H per bin, 0.010 (0.0022) in
    the window's sum and 0.18 (0.20) grains in a bin's mean, for delta 0.3 (0.2)."""
    weight, step = LogWeight(delta, 1.0, M=150, L=HALF_L), 1.5
    tau = pull / tilted_peak(weight, 1.0, 0.0).sigma_u
    peak = tilted_peak(weight, 1.0, tau)
    assert 0 < len(_frame(tilted(weight, 1.0, tau), WIDTH)[3]) < 4    # the slice branch
    fast = fast_histogram(weight, 1.0, step, tau, peak.u - 3 * peak.sigma_u,
                          peak.u + 3 * peak.sigma_u, peak.sigma_u)
    exact = exact_histogram(weight, 1.0, step, tau)
    part = slice(fast.first - exact.first, fast.first - exact.first + len(fast.ln_h))
    np.testing.assert_allclose(fast.ln_h, exact.ln_h[part], rtol=0, atol=0.15)
    assert logsumexp(fast.ln_h) == pytest.approx(logsumexp(exact.ln_h[part]), abs=0.03)
    np.testing.assert_allclose(fast.mean_n, exact.mean_n[part], rtol=0, atol=0.4)


def test_a_half_without_narrow_groups_sums_to_its_pure_partition_function():
    """200000 grains at X = 3 have no narrow group (group e, the smallest, holds 59
    grains 7.6 sigma from 0): every group is integrated along the slices.  Summed over
    +-5.5 sigma of u, the histogram is partition.fast_sum's Z of the whole half and its
    means (measured: 1e-8 in ln Z of 7e5, 2e-6 grains)."""
    weight = LogWeight(0.3, 3.0, M=200_000, L=HALF_L)
    assert _frame(weight, WIDTH)[3] == []
    peak = tilted_peak(weight, 1.0, 0.0)
    spread = WIDTH * peak.sigma_u
    histogram = fast_histogram(weight, 1.0, 1.5, 0.0, peak.u - spread, peak.u + spread,
                               peak.sigma_u)
    pure = fast_sum(weight)
    ln_z = logsumexp(histogram.ln_h)
    assert ln_z == pytest.approx(pure.ln_z, rel=0, abs=1e-6)
    np.testing.assert_allclose(np.exp(histogram.ln_h - ln_z) @ histogram.mean_n, pure.mean_n,
                               rtol=0, atol=1e-4)


def test_the_exact_histogram_refuses_a_half_of_more_grains_than_the_exact_sums_limit():
    """At the real limit (partition.EXACT_FALLBACK_M, 200 grains a half): 201 is refused
    before a composition is made."""
    with pytest.raises(ValueError, match=r"small M \(<= 200 per half\), got M = 201"):
        exact_histogram(LogWeight(0.3, 1.0, M=201, L=HALF_L), 1.0, 1.5)


def test_the_exact_histogram_and_the_fast_ones_fallback_end_at_the_exact_sums_limit(monkeypatch):
    """exact_histogram takes M up to EXACT_FALLBACK_M (here made 10, as partition's
    tests do, so that the limit is cheap to reach) and refuses one grain more; a fast
    histogram of a half with no Gaussian maximum (10 grains) falls back to it up to
    that limit, and beyond it says why it cannot sum."""
    import tapcell.theory.joint_partition as joint_partition
    monkeypatch.setattr(joint_partition, "EXACT_FALLBACK_M", 10)
    at_limit = LogWeight(0.3, 1.0, M=10, L=HALF_L)
    exact = exact_histogram(at_limit, 1.0, 1.5)
    assert exact.points == math.comb(14, 4)
    fallback = fast_histogram(at_limit, 1.0, 1.5, 0.0, 0.0, 60.0, 1.0)
    assert fallback.first == exact.first
    np.testing.assert_array_equal(fallback.ln_h, exact.ln_h)
    with pytest.raises(ValueError, match=r"small M \(<= 10 per half\), got M = 11"):
        exact_histogram(LogWeight(0.3, 1.0, M=11, L=HALF_L), 1.0, 1.5)
    monkeypatch.setattr(joint_partition, "EXACT_FALLBACK_M", 9)
    with pytest.raises(ArithmeticError, match="no Gaussian maximum at M = 10"):
        fast_histogram(at_limit, 1.0, 1.5, 0.0, 0.0, 60.0, 1.0)


def test_a_constraint_value_on_a_bin_edge_goes_to_the_upper_bin():
    """Bins k = floor(u / step): an edge u = k step belongs to bin k, also when u is
    a rounding below it (sums of rational c_i); a value a visible fraction below the
    edge stays in the bin below, and negative values count down from bin -1."""
    step = 1.5
    u = np.array([0.0, 1.5, 3.0, 3.0 - 4e-16, 1.5 * 0.999, -0.1, -1.5])
    np.testing.assert_array_equal(bin_index(u, step), [0, 1, 2, 2, 0, -1, -1])
    # u of 5 grains of group b and 1 of e at kappa 1/3: 4.5 * 5 / 3 + 0.5 = 8.0, edge 16
    weight = LogWeight(0.3, 1.0, M=6, L=HALF_L)
    u_sum = constraint_values([0, 5, 0, 0, 1], weight, 1.0 / 3.0)
    assert bin_index(u_sum, 0.5) == 16


@pytest.mark.parametrize("tau", [0.0, 0.02])
def test_the_tilted_peak_is_the_mode_and_width_of_u_and_scales_with_kappa(tau):
    """At 20000 grains u = kappa sum n_i c_i is nearly Gaussian: the tilted peak's u
    and sigma_u against the mean and width of u under the fast histogram (measured:
    0.04 sigma apart, the mode's offset from the mean, and widths 2e-4 apart after
    Sheppard's correction step^2 / 12).  u is linear in kappa, so kappa 1e-3 and tilt
    tau / 1e-3 give the same weight with u and sigma_u (here 0.2) 1e-3 times as large."""
    weight, step = LogWeight(0.3, 1.0, M=20_000, L=HALF_L), 1.5
    peak = tilted_peak(weight, 1.0, tau)
    spread = WIDTH * peak.sigma_u
    histogram = fast_histogram(weight, 1.0, step, tau, peak.u - spread, peak.u + spread,
                               peak.sigma_u)
    u = (histogram.first + np.arange(len(histogram.ln_h)) + 0.5) * step
    ln_p = histogram.ln_h + tau * u
    p = np.exp(ln_p - logsumexp(ln_p))
    mean = p @ u
    width = math.sqrt(p @ (u - mean) ** 2 - step**2 / 12)
    assert abs(peak.u - mean) < 0.1 * peak.sigma_u
    assert peak.sigma_u == pytest.approx(width, rel=1e-3)
    small = tilted_peak(weight, 1e-3, tau / 1e-3)
    assert small.u == pytest.approx(1e-3 * peak.u, rel=1e-9)
    assert small.sigma_u == pytest.approx(1e-3 * peak.sigma_u, rel=1e-9) and small.sigma_u < 1
    np.testing.assert_allclose(small.n, peak.n, rtol=1e-9)


def test_a_window_past_the_sampled_density_has_empty_bins_there_and_the_whole_z():
    """3000 grains (X = 1), a window over every value of u, from all grains in group e
    (u = 1.5 M) to all in group a (6 M): the slice density is sampled only within 5.5
    sigma of the slabs' maxima, so most bins (8304 of 9001) lie past it on either side
    and are empty, not infinite.  The window holds the whole Z of the half (measured:
    6e-8 from partition.fast_sum's ln Z, 4e-6 grains in the means)."""
    weight = LogWeight(0.3, 1.0, M=3000, L=HALF_L)
    peak = tilted_peak(weight, 1.0, 0.0)
    histogram = fast_histogram(weight, 1.0, 1.5, 0.0, 1.5 * 3000, 6.0 * 3000, peak.sigma_u)
    empty = histogram.ln_h == -np.inf
    assert empty.sum() > 0.9 * len(empty) and not np.isposinf(histogram.ln_h).any()
    assert empty[0] and empty[-1]
    pure = fast_sum(weight)
    ln_z = logsumexp(histogram.ln_h)
    assert ln_z == pytest.approx(pure.ln_z, rel=0, abs=1e-6)
    np.testing.assert_allclose(np.exp(histogram.ln_h - ln_z) @ histogram.mean_n, pure.mean_n,
                               rtol=0, atol=1e-4)


class _Floor:
    """A weight w with none below `least` grains in one group (a hard floor): records
    whether each block of compositions it is asked for has any weight."""

    def __init__(self, weight, group, least):
        self.weight, self.group, self.least = weight, group, least
        self.M, self.c = weight.M, weight.c
        self.blocks = []

    def __call__(self, n):
        ln_w = np.where(n[:, self.group] < self.least, -np.inf, self.weight(n))
        self.blocks.append(bool(np.isfinite(ln_w).any()))
        return ln_w


def test_a_block_of_the_slab_without_weight_leaves_the_blocks_after_it_in_the_sum():
    """The slab is evaluated in blocks of rows, ordered by the narrow groups' values
    (M = 150, X = 1: three narrow groups, one wide; on this grid 1070670 rows in 3
    blocks).  Under a floor on the first narrow group that empties the whole first
    block, the slice density is the one summed with the rows in the reverse order,
    where the empty rows come last.  Under w e^-C, every row's weight below the smallest
    double, it is the same lowered by C: a sample's sum is referred to its own rows'
    maximum in whichever block they first come (4 samples of this grid first come in a
    block after one with weight elsewhere), never to e^0."""
    weight = LogWeight(0.3, 1.0, M=150, L=HALF_L)
    coords, x_star, A, D, d_grid = frame = _frame(weight, WIDTH)
    assert len(D) == 3
    peak = tilted_peak(weight, 1.0, 0.0)
    # a grid ten times as fine as fast_histogram's: more rows than one block holds
    h = SLICE_STEP * peak.sigma_u / 10
    u_grid = np.arange(peak.u - 4 * peak.sigma_u, peak.u + 4 * peak.sigma_u, h)
    first = d_grid[:, 0]
    least = np.quantile(first, 0.6)               # the lower 60 % of the rows: no weight
    floor = _Floor(weight, coords.free[D[0]], least)
    ln_s, mean, points = _slice_density(floor, 1.0, frame, u_grid, WIDTH, STEP)
    reverse = _Floor(weight, coords.free[D[0]], least)
    ln_r, mean_r, points_r = _slice_density(reverse, 1.0, (coords, x_star, A, D, d_grid[::-1]),
                                            u_grid, WIDTH, STEP)
    assert len(reverse.blocks) >= 3 and reverse.blocks[0] and not reverse.blocks[-1]
    assert not floor.blocks[0]
    finite = np.isfinite(ln_s)
    assert finite.sum() > len(u_grid) / 2 and (finite == np.isfinite(ln_r)).all()
    np.testing.assert_allclose(ln_s[finite], ln_r[finite], rtol=1e-12)
    np.testing.assert_allclose(mean[finite], mean_r[finite], rtol=1e-9)
    assert mean[finite, coords.free[D[0]]].min() >= least   # only the rows above the floor
    C = math.ceil(ln_s[finite].max()) + 800.0
    low = copy.copy(weight)
    low.constant = weight.constant - C
    ln_l, mean_l, _ = _slice_density(_Floor(low, coords.free[D[0]], least), 1.0, frame,
                                     u_grid, WIDTH, STEP)
    assert (np.isfinite(ln_l) == finite).all()
    np.testing.assert_allclose(ln_l[finite], ln_s[finite] - C, rtol=0, atol=1e-9 * C)
    np.testing.assert_allclose(mean_l[finite], mean[finite], rtol=1e-10)


@pytest.mark.parametrize("M", [40, 3000])
def test_a_constant_factor_of_the_weight_scales_every_bin_and_no_mean(M):
    """w e^-C has every bin's ln H lower by C and the same means: for the all-narrow box
    of 40 grains (X = 1, against the exact histogram too) and for the slices of 3000.
    C puts every bin below e^-50, where an empty bin counted as a weight of 1, or any
    other offset, would show."""
    weight = LogWeight(0.3, 1.0, M=M, L=HALF_L)
    peak = tilted_peak(weight, 1.0, 0.0)
    assert (len(_frame(weight, WIDTH)[3]) == 4) == (M == 40)
    args = (1.0, 1.5, 0.0, peak.u - 3 * peak.sigma_u, peak.u + 3 * peak.sigma_u,
            peak.sigma_u)
    sums = [fast_histogram] + ([lambda w, *a: exact_histogram(w, 1.0, 1.5)] if M == 40 else [])
    for histogram in sums:
        high = histogram(weight, *args)
        finite = np.isfinite(high.ln_h)
        C = math.ceil(high.ln_h[finite].max()) + 50.0
        low = copy.copy(weight)
        low.constant = weight.constant - C
        scaled = histogram(low, *args)
        assert finite.sum() >= 10 and (finite == np.isfinite(scaled.ln_h)).all()
        np.testing.assert_allclose(scaled.ln_h[finite], high.ln_h[finite] - C,
                                   rtol=0, atol=1e-9 * C)
        np.testing.assert_allclose(scaled.mean_n, high.mean_n, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("pull", [0.0, 2.0, -2.0])
def test_a_built_gaussian_halfs_histogram_is_its_density_integrated_over_each_bin(pull):
    """Every group of the built Gaussian half is integrated (s = 10, each at least 14 s
    from n = 0); its slice density is then exact (a Gaussian integral by the trapezoid rule,
    its ln a parabola, which the cubic spline reproduces), so each bin's H is the
    Gaussian's integral over the bin up to the midpoint rule's error on its SUBBINS
    sub-bins of width h, h^2 / 24 (x^2 - 1) / sigma_u^2 at x sigma_u from the mean
    (measured: 2.2e-4 at x = 3.06 in bins of sigma_u / 5, 2.5e-5 at the mean), under a
    tilt e^{tau u} of pull / sigma_u or none."""
    weight = Gaussian([260, 220, 200, 180, 140], 10.0)
    kappa = 0.1
    mean_u, sigma_u = weight.u_moments(kappa)
    peak = tilted_peak(weight, kappa, 0.0)
    assert peak.u == pytest.approx(mean_u) and peak.sigma_u == pytest.approx(sigma_u)
    assert _frame(weight, WIDTH)[3] == []
    step = sigma_u / 5
    histogram = fast_histogram(weight, kappa, step, pull / sigma_u, mean_u - 3 * sigma_u,
                               mean_u + 3 * sigma_u, sigma_u)
    edges = (histogram.first + np.arange(len(histogram.ln_h) + 1)) * step
    x = (edges - mean_u) / sigma_u
    expected = weight.ln_z() + np.log(np.diff(ndtr(x)))
    assert len(expected) == 31
    x_far = np.maximum(np.abs(x[:-1]), np.abs(x[1:]))
    rule = (step / SUBBINS) ** 2 / 24 * (x_far ** 2 + 1) / sigma_u ** 2
    assert np.all(np.abs(histogram.ln_h - expected) <= rule + 1e-9)
    # its evaluations of w: a slab of 13^3 points (ticks -5.5 to 5.3 sigma by 0.9) for
    # each value of u sampled
    ticks = np.arange(-WIDTH, WIDTH + STEP / 2, STEP)
    assert len(ticks) == 13 and histogram.points % 13 ** 3 == 0 and histogram.points > 0


def test_a_built_gaussian_halfs_slice_density_is_the_gaussian_density_of_u_at_every_sample():
    """The built Gaussian half's slices (no narrow group: one slab row of 13^3 points per
    sample of u, the first row the lowest sample) at 32 samples within 4 sigma_u: ln of
    the density is Z's Gaussian density of u, and the mean composition the conditional
    mean centre + kappa s^2 (c - mean c) (u - <u>) / sigma_u^2, to the trapezoid rule's
    error (e^{-2 pi^2 / 0.9^2} = 3e-11) and the cut of its four axes at 5.5 sigma
    (2 Phi(-5.5) = 4e-8 each; measured 6e-9 in ln, 8e-8 grains)."""
    weight = Gaussian([260, 220, 200, 180, 140], 10.0)
    kappa = 0.1
    mean_u, sigma_u = weight.u_moments(kappa)
    u_grid = np.arange(mean_u - 4 * sigma_u, mean_u + 4 * sigma_u, SLICE_STEP * sigma_u)
    ln_s, mean, points = _slice_density(weight, kappa, _frame(weight, WIDTH), u_grid,
                                        WIDTH, STEP)
    assert len(u_grid) == 32 and points == 32 * 13 ** 3
    x = (u_grid - mean_u) / sigma_u
    expected = weight.ln_z() - 0.5 * x ** 2 - math.log(math.sqrt(2 * math.pi) * sigma_u)
    np.testing.assert_allclose(ln_s, expected, rtol=0, atol=1e-7)
    spread = weight.c - weight.c.mean()
    conditional = weight.centre + np.outer(u_grid - mean_u,
                                           kappa * weight.s ** 2 * spread / sigma_u ** 2)
    np.testing.assert_allclose(mean, conditional, rtol=0, atol=1e-6)


def test_a_half_without_curvature_has_no_gaussian_width_in_u():
    """The precision of a flat weight is singular (exactly 0): the tilted peak's sigma_u
    is NaN, not an error, and the fast joint sum of two such halves says why it cannot
    sum.  One half's fast histogram falls back to the exact one, which counts the
    compositions of each bin (1001 of 10 grains in all)."""
    peak = tilted_peak(Flat(10), 1.0, 0.0)
    assert math.isnan(peak.sigma_u) and peak.n.sum() == pytest.approx(10)
    with pytest.raises(ArithmeticError, match="neither half has a Gaussian width"):
        fast_joint(Flat(10), 1.0, Flat(10), 1.0, 1.5)
    fast = fast_histogram(Flat(10), 1.0, 1.5, 0.0, 20.0, 50.0, 1.0)
    n = compositions_of(10, 5)
    counts = np.bincount(bin_index(n @ Flat(10).c, 1.5) - fast.first,
                         minlength=len(fast.ln_h))
    assert fast.points == len(n) == math.comb(14, 4)
    np.testing.assert_allclose(np.exp(fast.ln_h), counts, rtol=1e-12)


def test_two_histograms_combine_over_the_bins_they_share():
    """Z = sum_k H_1(k) H_2(k) by hand: bins 1 and 2 are shared, H_1 = (1, 2, 0) on
    bins 0..2 and H_2 = (3, 1) on bins 1..2, so Z = 2 * 3 + 0 * 1 = 6, all of it in
    bin 1."""
    from tapcell.theory.joint_partition import Histogram
    with np.errstate(divide="ignore"):          # ln 0 = -inf: an empty bin
        one = Histogram(0, np.log([1.0, 2.0, 0.0]), np.array([[1.0] * 5, [2.0] * 5, [9.0] * 5]))
    two = Histogram(1, np.log([3.0, 1.0]), np.array([[4.0] * 5, [5.0] * 5]), points=7)
    joint = combine(one, two)
    assert joint.ln_z == pytest.approx(math.log(6.0), rel=1e-14)
    np.testing.assert_allclose(joint.mean_n[0], 2.0)
    np.testing.assert_allclose(joint.mean_n[1], 4.0)
    assert joint.points == 7
    # the same bins swapped give the same Z
    assert combine(two, one).ln_z == pytest.approx(math.log(6.0), rel=1e-14)
    apart = Histogram(5, np.log([1.0]), np.ones((1, 5)))
    beside = Histogram(3, np.log([1.0]), np.ones((1, 5)))     # the bin just past one's last
    for other in (apart, beside):
        with pytest.raises(ArithmeticError, match="share no bin"):
            combine(one, other)
    with np.errstate(divide="ignore"):
        empty = Histogram(2, np.log([0.0]), np.ones((1, 5)))
        with pytest.raises(ArithmeticError, match="share no bin"):
            combine(one, empty)


def test_the_joint_tilt_brings_both_halves_peaks_to_one_constraint_value():
    from tapcell.theory.joint_partition import joint_tilt
    # Not at 300 grains a half for equal-height (X = 0.3): there the wide half's saddle
    # search stops on the face n_b = 0, at no maximum, once its tilt passes -104.525 (u
    # jumps from 7.57 to 6.18), and the tilt found leaves the halves' u at 6.44 and 6.18.
    # At the workflow's 3000 grains a half the search is smooth.
    for coupling, half_M in (("equal-c", 300), ("equal-height", 3000)):
        weights = [LogWeight(d, 0.3, M=half_M, L=HALF_L) for d in (0.2, 0.3)]
        k1, k2 = constraint_scales(coupling, (0.2, 0.3))
        untilted = tilted_peak(weights[0], k1, 0.0).u - tilted_peak(weights[1], k2, 0.0).u
        tau = joint_tilt(weights[0], k1, weights[1], k2)
        p1, p2 = tilted_peak(weights[0], k1, tau), tilted_peak(weights[1], k2, -tau)
        assert abs(untilted) > 3 * p1.sigma_u        # apart by several widths untilted
        assert p1.u == pytest.approx(p2.u, rel=1e-9)
        assert np.sign(tau) == -np.sign(untilted)    # the half ahead in u is pulled back
    # two equal halves need no tilt
    same = LogWeight(0.3, 0.3, M=300, L=HALF_L)
    assert joint_tilt(same, 1.0, same, 1.0) == 0.0


@pytest.mark.parametrize("error", [ValueError, ArithmeticError])
def test_the_exact_joint_sum_needs_no_tilt(monkeypatch, error):
    """The tilt only sets the exact histograms' reference: where it cannot be found the
    exact sum goes on untilted, to the same Z."""
    import tapcell.theory.joint_partition as joint_partition
    weights = [LogWeight(d, 0.5, M=10, L=HALF_L) for d in (0.2, 0.3)]
    kappas = constraint_scales("equal-height", (0.2, 0.3))
    step = composition_step(kappas)
    tilted = joint_partition.exact_joint(weights[0], kappas[0], weights[1], kappas[1], step)

    def no_tilt(*args):
        raise error("no tilt")
    monkeypatch.setattr(joint_partition, "joint_tilt", no_tilt)
    untilted = joint_partition.exact_joint(weights[0], kappas[0], weights[1], kappas[1], step)
    assert tilted.tau != 0.0 and untilted.tau == 0.0
    assert untilted.ln_z == pytest.approx(tilted.ln_z, rel=1e-12)
    np.testing.assert_allclose(untilted.mean_n[1], tilted.mean_n[1], rtol=1e-10)


def test_a_slice_density_of_three_points_is_too_few_to_interpolate(monkeypatch):
    """fast_histogram interpolates ln of the slice density with a cubic spline over its
    finite points: fewer than four is an error that says so, not a curve through three."""
    import tapcell.theory.joint_partition as joint_partition
    weight = LogWeight(0.3, 0.3, M=3000, L=HALF_L)
    kappas = constraint_scales("equal-c", (0.2, 0.3))
    kappa, step = kappas[1], composition_step(kappas)
    peak = joint_partition.tilted_peak(weight, kappa, 0.0)
    real = joint_partition._slice_density

    def thinned(w, kappa, frame, u_grid, width, step, keep):
        ln_s, mean, points = real(w, kappa, frame, u_grid, width, step)
        finite = np.flatnonzero(np.isfinite(ln_s))
        ln_s[finite[keep:]] = -np.inf
        return ln_s, mean, points
    for keep, fails in ((3, True), (4, False)):
        monkeypatch.setattr(joint_partition, "_slice_density",
                            lambda *a, keep=keep: thinned(*a, keep))
        args = (weight, kappa, step, 0.0, peak.u - 3 * peak.sigma_u,
                peak.u + 3 * peak.sigma_u, peak.sigma_u)
        if fails:
            with pytest.raises(ArithmeticError, match="the slice density has too few points"):
                joint_partition.fast_histogram(*args)
        else:
            assert np.isfinite(joint_partition.fast_histogram(*args).ln_h).any()


@pytest.mark.parametrize("wide", [0.3001, 0.2999, 0.30005, 0.29995])
def test_nearly_equal_halves_need_a_tilt_within_the_first_step_of_the_search(wide):
    """Widths 0.3 and 0.3 +- 1e-4 (or 5e-5) at M/2 = 3000: the peaks' u differ by 1.67
    (0.83, less than one unit of u), and the tilt (1.2e-4, or 6e-5) lies inside the
    search's first step (1e-2 / kappa), on either side of 0."""
    from tapcell.theory.joint_partition import joint_tilt
    weights = [LogWeight(d, 0.3, M=3000, L=HALF_L) for d in (0.3, wide)]
    k1, k2 = constraint_scales("equal-c", (0.3, wide))
    tau = joint_tilt(weights[0], k1, weights[1], k2)
    assert 1e-5 < abs(tau) < 1e-2 / max(k1, k2)
    assert np.sign(tau) == (1.0 if wide > 0.3 else -1.0)
    p1, p2 = tilted_peak(weights[0], k1, tau), tilted_peak(weights[1], k2, -tau)
    assert p1.u == pytest.approx(p2.u, rel=1e-9)


@pytest.mark.parametrize("M, refused", [(1_999_999, False), (2_000_000, True)])
def test_the_narrow_groups_box_is_summed_up_to_2_000_000_integer_points_and_refused_beyond(
        monkeypatch, M, refused):
    """MAX_INTEGER_POINTS at its real value.  A stand-in saddle point (the constant is
    not touched): group 0 is narrow (it reaches n = 0 within WIDTH standard deviations)
    and spans every integer 0..M, groups 1-3 are wide, group 4 is the dependent one.  Its
    box holds M + 1 points: 2 000 000 are summed, 2 000 001 refused."""
    import tapcell.theory.joint_partition as jp
    n_star = np.array([0.2 * M, 1000.0, 1000.0, 1000.0, 0.8 * M - 3000.0])
    sigma = np.array([float(M), 10.0, 10.0, 10.0])
    hess5 = -np.diag(np.append(1.0 / sigma**2, 0.0))   # precision diag(1/sigma^2)

    class StandIn:
        pass
    weight = StandIn()
    weight.M = M
    monkeypatch.setattr(jp, "saddle_point", lambda w: (n_star, hess5))
    if refused:
        with pytest.raises(ArithmeticError, match="more than 2000000 integer points"):
            _frame(weight, WIDTH)
    else:
        _, _, _, narrow, box = _frame(weight, WIDTH)
        assert narrow == [0] and box.shape == (2_000_000, 1)
