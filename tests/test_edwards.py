"""The Edwards ensemble of the pure cell: exact versus fast, limits, fit, calibration."""

import math

import numpy as np
import pytest

from tapcell.theory.calibrate import calibrate, convention_for, model_rho_a, read_triples
from tapcell.theory.edwards import (PAPER_FIT_TOLERANCE, EdwardsEnsemble, FitError,
                             fit_compactivity, grand_canonical, rho_a)
from tapcell.theory.model import (TEXT, LogWeight, area_equilateral, area_isosceles, mean_areas,
                           minimal_areas, paper_convention)
from tapcell.theory.partition import exact_sum, fast_sum
from tapcell.results import NotComputedError


@pytest.mark.parametrize("M, X, delta, model", [
    (30, 0.05, 0.3, "text"), (40, 0.4, 0.2, "text"), (50, 0.01, 0.35, "text"),
    (40, 0.2, 0.3, "paper"), (60, 2.0, 0.2, "paper"), (24, 0.005, 0.1, "paper"),
])
def test_fast_sum_agrees_with_exact_sum(M, X, delta, model):
    weight = LogWeight(delta, X, M=M, L=69, model=model)
    exact, fast = exact_sum(weight), fast_sum(weight)
    np.testing.assert_allclose(fast.mean_n / M, exact.mean_n / M, atol=2e-5)
    assert abs(fast.ln_z - exact.ln_z) < 1e-4


@pytest.mark.parametrize("X", [0.02, 0.1, 0.3, 3.0])
def test_fast_sum_is_converged_under_step_refinement(X):
    result = fast_sum(LogWeight(0.3, X, M=6000, model="paper"), check=True)
    assert result.refinement_change < 1e-6


def test_fractions_sum_to_one():
    for delta, X in [(0.2, 0.1), (0.3, 0.3), (0.4, 5.0)]:
        assert EdwardsEnsemble(delta).compute(X).rho.sum() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("model", ["paper", "text"])
def test_small_compactivity_orders_the_cell(model):
    assert rho_a(0.3, 1e-4, model=model) > 0.999


@pytest.mark.parametrize("model", ["paper", "text"])
def test_large_compactivity_reaches_an_X_independent_limit(model):
    far = EdwardsEnsemble(0.3, model=model).compute(1e7).rho
    farther = EdwardsEnsemble(0.3, model=model).compute(1e9).rho
    np.testing.assert_allclose(far, farther, atol=1e-5)
    moderate = EdwardsEnsemble(0.3, model=model).compute(0.05).rho
    assert abs(moderate[0] - far[0]) > 1e-3


def test_order_parameter_falls_with_compactivity():
    values = [rho_a(0.3, X) for X in (0.05, 0.1, 0.2, 0.4, 1.0)]
    assert all(a > b for a, b in zip(values, values[1:]))


def test_intensive_at_large_M():
    a = EdwardsEnsemble(0.3, M=3000).compute(0.2).rho
    b = EdwardsEnsemble(0.3, M=6000).compute(0.2).rho
    np.testing.assert_allclose(a, b, atol=2e-3)


def test_areas_follow_the_paper():
    a1, a2 = area_equilateral(), area_isosceles(0.3)
    A = minimal_areas(0.3)
    assert A[0] == pytest.approx(6 * a2)
    assert A[4] == pytest.approx(1.5 * a2 + 4.5 * a1)
    assert 6 * a1 == pytest.approx(np.sqrt(3) / 2)
    rho = np.array([0.5, 0.3, 0.2, 0.0, 0.0])
    extra = mean_areas(rho, 0.3) - A
    np.testing.assert_allclose(extra, extra[0])  # the same Voronoi share for every group
    assert extra[0] > 0


@pytest.mark.parametrize("delta, X", [(0.2, 0.1), (0.3, 0.2355), (0.3, 0.05)])
def test_fit_inverts_edwards(delta, X):
    target = rho_a(delta, X)
    assert fit_compactivity(delta, target) == pytest.approx(X, rel=1e-6)
    halved = fit_compactivity(delta, target, tolerance=PAPER_FIT_TOLERANCE)
    assert abs(rho_a(delta, halved) - target) <= PAPER_FIT_TOLERANCE


def test_fit_refuses_targets_outside_the_model():
    with pytest.raises(FitError, match="outside the model's range"):
        fit_compactivity(0.3, 0.01)
    with pytest.raises(FitError):
        fit_compactivity(0.3, 1.2)


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="delta"):
        EdwardsEnsemble(0.5)
    with pytest.raises(ValueError, match="X"):
        LogWeight(0.3, -1.0)
    with pytest.raises(NotComputedError):
        EdwardsEnsemble(0.3).results


def test_calibration_recovers_known_conventions():
    s, lam = 0.6, 4.0
    pairs = np.array([[0.2, 0.08], [0.3, 0.2], [0.3, 0.12], [0.25, 0.15]])
    rho = model_rho_a(np.column_stack([pairs, np.zeros(len(pairs))]), s, lam, 6000, 69)
    triples = np.column_stack([pairs, rho])
    fitted = calibrate(triples)
    assert fitted["s"] == pytest.approx(s, abs=1e-4)
    assert fitted["lambda"] == pytest.approx(lam, rel=1e-4)


def test_paper_preset_is_the_calibration_of_its_data_file():
    from importlib import resources
    path = resources.files("tapcell").joinpath("data", "paper_dem_triples.txt")
    triples = read_triples(path)
    conv = paper_convention()
    assert (conv.pair_power, conv.gs_exponent) == (3.0, "M")
    fitted = calibrate(triples)
    assert fitted["s"] == pytest.approx(conv.row_sum_power, abs=1e-4)
    assert fitted["lambda"] == pytest.approx(conv.volume_factor, rel=1e-4)
    # And the preset reproduces the published triples within the three decimals the
    # paper gives them to (README's claim; measured: 4.6e-4 at delta 0.2, X 0.0933).
    model = model_rho_a(triples, conv.row_sum_power, conv.volume_factor, 6000, 69)
    assert np.abs(model - triples[:, 2]).max() < 5e-4


def test_text_reading_misses_the_published_compactivities():
    # At the published X the literal reading gives almost no order (issue's remark).
    assert rho_a(0.3, 0.2355, model=TEXT) < 0.05


def test_grand_canonical_sum_runs_and_reports_where_it_peaks():
    result = grand_canonical(0.3, 0.2355)
    assert result.rows[0] <= 69 <= result.rows[-1]
    assert np.all(np.isfinite(result.ln_z[result.rows <= 69]))
    assert result.rows[0] <= result.mean_N <= result.rows[-1]


def test_row_length_L_is_the_canonical_weight():
    n = np.array([[3000, 1500, 1000, 400, 100]])
    a = LogWeight(0.3, 0.2, row_length=69)(n)
    b = LogWeight(0.3, 0.2)(n)
    np.testing.assert_allclose(a, b)
    assert convention_for(0.5, 2.0).gs_exponent == "M"


def test_grains_per_row_enter_as_in_the_grand_canonical_sum():
    from tapcell.theory.edwards import grand_canonical
    default = EdwardsEnsemble(0.2).compute(0.1).results
    at_L = EdwardsEnsemble(0.2, row_length=69).compute(0.1).results
    assert at_L.ln_z == default.ln_z and list(at_L.rho) == list(default.rho)
    # 70 grains per row in 69 d_p: less free volume, more order at the same X, and
    # the same Z(N) as the grand-canonical sum's term N = 70.
    at_70 = EdwardsEnsemble(0.2, row_length=70).compute(0.1).results
    assert at_70.rho[0] > default.rho[0] and at_70.row_length == 70
    grand = grand_canonical(0.2, 0.1, rows=[69, 70])
    assert grand.ln_z[1] == pytest.approx(at_70.ln_z, rel=1e-12)
    assert grand.ln_z[0] == pytest.approx(default.ln_z, rel=1e-12)


def test_the_halving_fit_gives_up_after_its_cap_of_halvings_instead_of_looping(monkeypatch):
    """A tolerance no X meets (and a mutant that swaps the bounds) ended in while True.
    At the real HALVING_CAP (200) the fit evaluates rho_a exactly 200 times after its
    bracket, then says so.  The ensemble is a stand-in whose rho_a jumps from 0.6 to 0.4
    at X = 1, so that no X comes within 0.05 of rho_a = 0.5 and the 200 evaluations
    cost nothing (each is a full sum in the model)."""
    import tapcell.theory.edwards as edwards
    evaluations = []

    def stand_in(self, X):
        evaluations.append(X)
        self._results = edwards.Results(rho=np.array([0.6 if X < 1.0 else 0.4, 0, 0, 0, 0]))
        return self
    monkeypatch.setattr(edwards.EdwardsEnsemble, "compute", stand_in)
    with pytest.raises(edwards.FitError, match=r"did not come within 0.05 in 200 steps "
                                               r"\(X between 1 and 1\)"):
        edwards.fit_compactivity(0.3, 0.5, tolerance=0.05)
    # the bracket's evaluations, then one per halving
    assert evaluations[:3] == [edwards.X_INFINITE, 1e-3, 1.0] and len(evaluations) == 203
    evaluations.clear()
    assert edwards.fit_compactivity(0.3, 0.5, tolerance=0.1) == pytest.approx(
        math.sqrt(1e-3), rel=1e-12)               # the first halving meets a wide tolerance
    assert len(evaluations) == 4
    monkeypatch.undo()
    assert edwards.fit_compactivity(0.3, 0.565, tolerance=0.005) > 0


@pytest.mark.parametrize("tolerance", [0.0, -0.1, math.nan, math.inf, float("inf")])
def test_the_halving_fit_refuses_a_tolerance_that_is_no_positive_number(tolerance):
    """A tolerance <= 0 or NaN is never met (the fit ran its 200 halvings and then said it
    "did not come within -0.1"), and an infinite one takes the first X of all (an inf
    read from text is another object than math.inf)."""
    with pytest.raises(ValueError, match=rf"tolerance must be a number > 0, or None for "
                                         rf"full precision, got {tolerance}"):
        fit_compactivity(0.3, 0.565, tolerance=tolerance)


@pytest.mark.parametrize("edge, below, above", [(0.01, 0.45, 0.6), (0.01, 0.25, 0.6),
                                               (0.1, 0.4, 0.75)])
def test_the_halving_fit_stops_at_the_first_x_within_tolerance_from_either_side(
        monkeypatch, edge, below, above):
    """|rho_a - target| <= tolerance ends the halving whichever side of the target rho_a
    is, and at the tolerance itself.  Stand-in ensemble: rho_a = `above` for X < edge,
    `below` beyond; target 0.5, tolerance 0.25.  The bracket is [1e-3, 1], and the first
    halving, X = sqrt(1e-3) = 0.0316, is the fit: 0.05 below the target, exactly 0.25
    below it, and exactly 0.25 above it."""
    import tapcell.theory.edwards as edwards

    def stand_in(self, X):
        self._results = edwards.Results(rho=np.array([above if X < edge else below, 0, 0,
                                                      0, 0]))
        return self
    monkeypatch.setattr(edwards.EdwardsEnsemble, "compute", stand_in)
    assert edwards.fit_compactivity(0.3, 0.5, tolerance=0.25) == pytest.approx(
        math.sqrt(1e-3), rel=1e-12)


def test_the_rows_of_the_grand_sum_end_before_a_row_with_no_free_volume():
    """At delta = 0.26406039300974810, L = 20 the widest row with free volume is exactly
    L / (1 - 12 (A1 - A2) / sqrt3) = 21.0 grains in double precision, and a row of 21 has
    none (ln Z is NaN there): the sum ends at 20, and <N> is a number."""
    from tapcell.theory.model import area_gap
    delta = 0.2640603930097481
    assert 20 / (1.0 - 12.0 * area_gap(delta) / math.sqrt(3.0)) == 21.0
    grand = grand_canonical(delta, 0.3, M=40, L=20)
    assert grand.rows[-1] == 20 and np.isfinite(grand.ln_z).all()
    assert np.isfinite(grand.mean_N)


def test_a_weight_moved_to_another_X_is_the_weight_built_there():
    rng = np.random.default_rng(5)
    n = rng.dirichlet(np.ones(5), size=20) * 300
    for model in ("paper", "text"):
        built = LogWeight(0.25, 0.7, M=300, L=30, model=model, row_length=28)
        for X in (0.05, 0.3, 2.0):
            np.testing.assert_array_equal(built.at(X)(n),
                                          LogWeight(0.25, X, M=300, L=30, model=model,
                                                    row_length=28)(n))
        assert built.X == 0.7                  # at() leaves the weight it came from alone
    with pytest.raises(ValueError, match="X must be > 0, got -1"):
        built.at(-1.0)


def test_a_fit_checks_delta_and_builds_its_weight_once_whatever_its_steps(monkeypatch):
    """delta is checked where it enters (the ensemble, its weight), not at each of the
    root finder's X; the X-independent parts of ln w are built once."""
    import tapcell.theory.edwards as edwards
    import tapcell.theory.model as model
    calls = {"check": 0, "build": 0}
    check = model.check_delta

    def counting_check(delta):
        calls["check"] += 1
        return check(delta)
    real_init = LogWeight.__init__

    def counting_init(self, *args, **kwargs):
        calls["build"] += 1
        real_init(self, *args, **kwargs)
    for module in (edwards, model):
        monkeypatch.setattr(module, "check_delta", counting_check)
    monkeypatch.setattr(LogWeight, "__init__", counting_init)
    steps = []
    real_compute = EdwardsEnsemble.compute
    monkeypatch.setattr(EdwardsEnsemble, "compute",
                        lambda self, X, **kw: steps.append(X) or real_compute(self, X, **kw))
    X = fit_compactivity(0.3, 0.55)
    assert len(steps) > 10
    assert calls == {"check": 2, "build": 1}       # the ensemble's and its weight's
    assert EdwardsEnsemble(0.3).compute(X).rho[0] == pytest.approx(0.55, abs=1e-9)


@pytest.mark.parametrize("delta", [0.3, 0.4])
def test_the_grand_canonical_rows_run_from_half_a_row_to_the_last_N_with_free_volume(delta):
    """By default N runs from ceil(L/2) to the largest N at which any state has free
    volume: every Z(N) there is positive, and Z(N + 1) beyond the last is an empty sum
    (ln Z = -inf, which a row beyond the range given explicitly shows too).  At delta =
    0.4 L / N_max is within 0.2 of a whole number: the bound's coefficients matter."""
    result = grand_canonical(delta, 0.2)
    assert result.rows[0] == 35                               # ceil(69 / 2)
    assert np.all(np.isfinite(result.ln_z))
    last = result.rows[-1]
    assert last > 69                                          # more grains than L fit
    beyond = grand_canonical(delta, 0.2, rows=[last, last + 1, last + 2])
    assert beyond.ln_z[0] == pytest.approx(result.ln_z[-1], rel=1e-12)
    assert beyond.ln_z[1] == -np.inf and beyond.ln_z[2] == -np.inf
    assert beyond.mean_N == last and beyond.most_probable_N == last


def test_the_groups_areas_are_the_papers_or_the_computed_minimal_ones():
    from tapcell.theory.minimal_areas import group_area_coefficients
    from tapcell.theory.model import AREA_COEFFICIENTS
    # a name built at run time (as from a command line) is the same name
    assert EdwardsEnsemble(0.3, areas="".join(["pa", "per"])).coefficients is AREA_COEFFICIENTS
    computed = EdwardsEnsemble(0.3, areas="".join(["com", "puted"]))
    np.testing.assert_array_equal(computed.coefficients, group_area_coefficients(0.3))
    # names sorting before "computed", between it and "paper", and after "paper"
    for bad in ("bogus", "average", "Paper", "minimal", "text"):
        with pytest.raises(ValueError, match=f"areas must be paper or computed, got '{bad}'"):
            EdwardsEnsemble(0.3, areas=bad)


def test_the_exact_method_is_the_exact_sum_and_the_fast_one_the_fast_sum():
    weight = LogWeight(0.3, 0.2, M=40, L=69)
    exact = EdwardsEnsemble(0.3, M=40, method="exact").compute(0.2).results
    fast = EdwardsEnsemble(0.3, M=40, method="fast").compute(0.2).results
    assert exact.ln_z == exact_sum(weight).ln_z and fast.ln_z == fast_sum(weight).ln_z
    assert exact.ln_z != fast.ln_z                  # the two sums differ in their last digits
    by_name = EdwardsEnsemble(0.3, M=40, method="".join(["ex", "act"])).compute(0.2).results
    assert by_name.ln_z == exact.ln_z           # a name built at run time: compared by value


@pytest.mark.parametrize("delta, X", [(0.01, 1e-4), (0.3, 20.0)])
def test_fit_inverts_edwards_below_and_above_its_first_bracket(delta, X):
    """The fit starts from X in (1e-3, 1): at delta = 0.01 rho_a(1e-3) = 0.22 is far from
    its X -> 0 limit, so a fit of rho_a(1e-4) widens the bracket down; at X = 20 up."""
    target = rho_a(delta, X)
    assert 0.05 < target < 0.99
    assert fit_compactivity(delta, target) == pytest.approx(X, rel=1e-6)


def test_targets_outside_zero_to_one_are_refused_as_such():
    for bad in (0.0, -0.5, 1.0, 1.2):
        with pytest.raises(FitError, match=r"rho_a must be in \(0, 1\), got"):
            fit_compactivity(0.3, bad)


def test_the_limits_of_X_are_out_of_a_fits_reach():
    from tapcell.theory.edwards import X_INFINITE
    # the X -> infinity limit itself is reached at no finite X
    with pytest.raises(FitError, match="outside the model's range"):
        fit_compactivity(0.3, rho_a(0.3, X_INFINITE))
    # at delta = 1e-6 a grain gains 1e-13 d_p^2 by ordering: 0.99 would need X < 1e-12
    with pytest.raises(FitError, match="no compactivity gives rho_a = 0.99 at delta = 1e-06"):
        fit_compactivity(1e-6, 0.99)


def test_the_step_refinement_check_runs_only_when_asked():
    # it repeats the sum at half the step: twice the cost, so not by default
    assert np.isnan(EdwardsEnsemble(0.3).compute(0.2).results.refinement_change)
    assert EdwardsEnsemble(0.3).compute(0.2, check=True).results.refinement_change < 1e-6


def test_a_cell_two_grains_long_has_rows_of_one_and_two():
    assert list(grand_canonical(0.3, 0.2, L=2.0).rows) == [1.0, 2.0]


def test_the_order_parameter_range_is_the_two_limits_of_X():
    from tapcell.theory.edwards import X_INFINITE, order_parameter_range
    low, high = order_parameter_range(0.3)
    assert low == rho_a(0.3, X_INFINITE)
    assert high == pytest.approx(rho_a(0.3, 1e-4), abs=1e-12)    # X -> 0: all in group a
    assert low < rho_a(0.3, 1.0) < high


def test_the_paper_fit_tolerance_is_the_papers():
    # regression pin of a quoted number: "until precision +-0.005 is reached on the order
    # parameter" (paper, "Calculations according to the canonical ensemble")
    assert PAPER_FIT_TOLERANCE == 0.005


def test_the_grand_canonical_mean_is_the_explicit_average_over_N():
    """<N> = sum_N N Z(N) / sum_N Z(N), with each Z(N) from the exact sum: a small, loose
    cell (M = 30, X = 20), where Z(N) falls by only e^2.4 per grain a row, so the
    average is not just its smallest N."""
    rows = np.arange(35, 41)
    result = grand_canonical(0.3, 20.0, M=30, rows=rows)
    ln_z = np.array([exact_sum(LogWeight(0.3, 20.0, M=30, row_length=n)).ln_z for n in rows])
    weights = np.exp(ln_z - ln_z.max())
    explicit = float(rows @ weights / weights.sum())
    assert 35.05 < explicit < 35.2
    assert result.mean_N == pytest.approx(explicit, abs=1e-4)
    assert result.most_probable_N == 35


def test_the_free_volume_per_grain_is_the_cells_over_M():
    res = EdwardsEnsemble(0.3, M=6000).compute(0.2).results
    assert res.free_volume > 0
    assert res.free_volume_per_grain == pytest.approx(res.free_volume / 6000, rel=1e-15)


def test_a_composition_without_free_volume_has_no_weight():
    # rows of N = 20 grains in a cell of length L = 10: V_f = (1 + delta)(A1 - A2)
    # sum_i n_i c_i + (sqrt3/2)(1 + delta) M (L/N - 1) < 0 for every composition
    from tapcell.theory.model import LogWeight
    weight = LogWeight(0.3, 0.5, M=100, L=10, row_length=20)
    n = np.array([[100.0, 0, 0, 0, 0], [20.0, 20, 20, 20, 20]])
    assert np.all(weight(n) == -np.inf)
    assert weight.continuous(n[1])[0] == -np.inf
    assert np.isfinite(LogWeight(0.3, 0.5, M=100, L=10)(n)).all()    # rows of L: it has


def test_the_voronoi_share_of_the_free_space_has_the_papers_value():
    """<A_i> - A_i = VORONOI_SHARE V_f / (M (1 + delta)) for every group: with
    (sqrt3 - 1/3) / (1 + sqrt3/2) = 1.398717 / 1.866025 = 0.749570 (paper, Edwards
    volume ensemble) and V_f / (1 + delta) = M (A1 - A2) sum_i rho_i c_i."""
    delta, rho = 0.3, np.array([0.5, 0.3, 0.2, 0.0, 0.0])
    gap = (np.sqrt(3.0) - np.sqrt(3.0 - 4.0 * delta ** 2)) / 12.0      # A1 - A2
    free_area = gap * (rho @ [6.0, 4.5, 3.8, 3.0, 1.5])                # per grain
    np.testing.assert_allclose(mean_areas(rho, delta) - minimal_areas(delta),
                               0.749570 * free_area, rtol=1e-6)


def _ln_weight_by_hand(n, delta, X, M, L, p, s, G, lam, N=None):
    """ln w(n) of the module docstring, term by term, in plain Python; rows of N grains
    (L, the canonical cell, by default) add the free volume (sqrt3/2)(1 + delta) M (L/N - 1)
    of Eq. Vf."""
    import math
    from tapcell.theory.pair_counts import pair_counts
    C = pair_counts().astype(float)
    N = L if N is None else N
    G = {"L": N, "M": M}.get(G, G)
    gap = (math.sqrt(3.0) - math.sqrt(3.0 - 4.0 * delta ** 2)) / 12.0
    vf = (1.0 + delta) * gap * sum(ni * ci for ni, ci in zip(n, (6.0, 4.5, 3.8, 3.0, 1.5)))
    vf += math.sqrt(3.0) / 2.0 * (1.0 + delta) * M * (L / N - 1.0)
    vf_all_a = (1.0 + delta) * gap * 6.0 * M
    ln_gc = math.lgamma(M + 1) - sum(math.lgamma(ni + 1) for ni in n)
    pairs = p * sum(n[i] * n[j] / M * math.log(C[i, j]) for i in range(5) for j in range(5))
    rows = -p * s * sum(n[i] * math.log(C[i].sum()) for i in range(5))
    return ln_gc + pairs + rows + G * math.log(vf / vf_all_a) + lam * vf / X


def _preset_file_values():
    import json
    from pathlib import Path
    import tapcell
    data = json.loads((Path(tapcell.__file__).parent / "data" / "paper_preset.json").read_text())
    return data["p"], data["s"], data["G"], data["lambda"]


@pytest.mark.parametrize("model", ["text", "paper"])
def test_the_log_weight_is_the_papers_formula_term_by_term(model):
    # the text read literally: 3M pairs, no row sums, g_s to the power N = L, e^{V_f/X}
    p, s, G, lam = (3.0, 0.0, "L", 1.0) if model == "text" else _preset_file_values()
    M, L, delta, X = 12, 6.0, 0.3, 0.4
    weight = LogWeight(delta, X, M=M, L=L, model=model)
    for n in ([4, 3, 2, 2, 1], [12, 0, 0, 0, 0], [0, 0, 1, 5, 6]):
        expected = _ln_weight_by_hand(n, delta, X, M, L, p, s, G, lam)
        assert weight(np.array([n]))[0] == pytest.approx(expected, rel=1e-12, abs=1e-9)
        assert weight.continuous(np.array(n, float))[0] == pytest.approx(expected, rel=1e-12,
                                                                          abs=1e-9)
    # rows of 5.5 grains in a cell of 6: every composition has extra free volume
    rows = LogWeight(delta, X, M=M, L=L, model=model, row_length=5.5)
    for n in ([4, 3, 2, 2, 1], [0, 0, 1, 5, 6]):
        expected = _ln_weight_by_hand(n, delta, X, M, L, p, s, G, lam, N=5.5)
        assert rows(np.array([n]))[0] == pytest.approx(expected, rel=1e-12)
        assert rows.continuous(np.array(n, float))[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("M", [0, -6, 2.5])
def test_a_grain_count_that_is_no_positive_integer_is_refused(M):
    with pytest.raises(ValueError, match=f"M must be a positive integer, got {M}"):
        LogWeight(0.3, 0.2, M=M, L=6.0)
    assert LogWeight(0.3, 0.2, M=1, L=1.0).M == 1
    assert LogWeight(0.3, 0.2, M=300.0, L=6.0).M == 300         # a whole number as a float


@pytest.mark.parametrize("name", ["calibrated", "Paper", "zebra", ""])
def test_an_unknown_model_is_refused_with_the_ones_there_are(name):
    from tapcell.theory.model import convention
    with pytest.raises(ValueError, match=f"unknown model '{name}' \\(choose paper or text\\)"):
        convention(name)


def test_a_conventions_g_s_exponent_is_the_length_the_grain_count_or_a_number():
    from tapcell.theory.model import Convention
    def exponent(G):
        return Convention("built", 3.0, 0.0, G, 1.0).gs_value(M=100, L=30.0)
    assert (exponent("L"), exponent("M"), exponent(2.5), exponent(7)) == (30.0, 100.0, 2.5, 7.0)


@pytest.mark.parametrize("delta", [0.0, -0.1, 0.45, 0.6])
def test_a_width_outside_the_thin_cell_is_refused(delta):
    from tapcell.theory.model import check_delta
    with pytest.raises(ValueError, match=f"delta must satisfy 0 < delta < 0.45, got {delta}"):
        check_delta(delta)
    assert check_delta(0.44) == 0.44 and check_delta(1e-6) == 1e-6


@pytest.mark.parametrize("X", [0.0, -0.2, float("inf"), float("nan")])
def test_a_compactivity_that_is_not_positive_and_finite_is_refused(X):
    from tapcell.theory.model import check_compactivity
    with pytest.raises(ValueError, match="X must be > 0, got"):
        check_compactivity(X)
    assert check_compactivity(1e-9) == 1e-9


@pytest.mark.parametrize("coefficients", [[6.0, 4.5, -3.8, 3.0, 1.5], [6.0, 4.5, 0.0, 3.0, 1.5],
                                          [6.0, 4.5, 3.8, 3.0], [6.0, 4.5, 3.8, 3.0, 1.5, 1.0]])
def test_area_coefficients_are_five_positive_numbers(coefficients):
    with pytest.raises(ValueError, match="coefficients must be 5 positive numbers"):
        LogWeight(0.3, 0.2, M=12, L=6.0, coefficients=coefficients)
    small = [6.0, 4.5, 3.8, 3.0, 0.5]                  # below 1 is still positive
    np.testing.assert_array_equal(LogWeight(0.3, 0.2, M=12, L=6.0, coefficients=small).c, small)


@pytest.mark.parametrize("keyword, value", [("L", 0.0), ("L", -6.0), ("row_length", 0.0),
                                            ("row_length", -5.0)])
def test_a_cell_length_or_row_length_that_is_not_positive_is_refused(keyword, value):
    with pytest.raises(ValueError, match=f"{keyword} must be > 0, got {value}"):
        LogWeight(0.3, 0.2, M=12, **{"L": 6.0, keyword: value})


@pytest.mark.parametrize("model", ["text", "paper"])
def test_the_continuous_gradient_and_hessian_are_the_derivatives_of_ln_w(model):
    """Central differences of ln w at an interior composition (the 5-D gradient and
    Hessian, n treated as free of the sum rule)."""
    weight = LogWeight(0.3, 0.4, M=60, L=6.0, model=model)
    n = np.array([20.5, 15.25, 12.0, 8.0, 4.25])
    _, grad, hess = weight.continuous(n)
    h = 1e-4
    for i in range(5):
        e = np.zeros(5)
        e[i] = h
        up, down = weight.continuous(n + e), weight.continuous(n - e)
        assert grad[i] == pytest.approx((up[0] - down[0]) / (2 * h), rel=1e-6, abs=1e-6)
        np.testing.assert_allclose(hess[i], (up[1] - down[1]) / (2 * h), rtol=1e-5, atol=1e-6)


def test_the_g_s_exponent_of_a_cell_is_its_row_length_its_grain_count_or_a_number():
    from tapcell.theory.model import Convention
    for G, expected in (("L", 5.0), ("M", 12.0), (2.5, 2.5)):
        conv = Convention("built", 3.0, 0.0, G, 1.0)
        # rows of N = 5 grains in a cell of L = 6: the text's N is the row length
        assert LogWeight(0.3, 0.4, M=12, L=6.0, model=conv, row_length=5.0).G == expected


def test_free_volume_just_below_zero_has_no_weight_and_just_above_it_has():
    """Rows long enough that all-a has u = sum_i n_i c_i + offset = +0.7 (in units of
    the c_i): it has a weight; one a grain made b (c 6 -> 4.5) gives u = -0.8, none."""
    import math
    from tapcell.theory.model import area_gap
    M, L, delta = 10, 6.0, 0.3
    vf_per_c = (1.0 + delta) * area_gap(delta)
    offset = 0.7 - 6.0 * M            # wanted: u(all a) = 6 M + offset = 0.7
    N = L / (1.0 + offset * vf_per_c / (math.sqrt(3.0) / 2.0 * (1.0 + delta) * M))
    weight = LogWeight(delta, 0.4, M=M, L=L, row_length=N)
    n = np.array([[10.0, 0, 0, 0, 0], [9.0, 1, 0, 0, 0]])
    assert n[0] @ weight.c + weight.c_offset == pytest.approx(0.7)
    values = weight(n)
    assert np.isfinite(values[0]) and values[1] == -np.inf
    assert np.isfinite(weight.continuous(n[0])[0]) and weight.continuous(n[1])[0] == -np.inf
    # just above zero (u = 0.7 < 1) both forms take ln u itself
    assert values[0] == pytest.approx(weight.continuous(n[0])[0], rel=1e-12)


def test_a_free_volume_of_exactly_zero_has_no_weight():
    """Rows longer than the cell (N = 8 > L = 6) give a negative offset; group a's area
    coefficient chosen as -offset / M makes u = M c_a + offset exactly 0.0 for all-a
    (M = 8: the products by 8 are exact).  Zero free volume is no weight in both forms."""
    M = 8
    rows = LogWeight(0.3, 0.4, M=M, L=6.0, row_length=8.0)
    assert rows.c_offset < 0
    c_a = -rows.c_offset / M
    weight = LogWeight(0.3, 0.4, M=M, L=6.0, row_length=8.0,
                       coefficients=(c_a, 4.5, 3.8, 3.0, 1.5))
    n = np.array([[8.0, 0, 0, 0, 0]])
    assert n[0] @ weight.c + weight.c_offset == 0.0
    assert weight(n)[0] == -np.inf
    assert weight.continuous(n[0])[0] == -np.inf


def test_a_grain_count_given_as_text_is_refused_by_name():
    # int("10") is 10, and 10 != "10": named, not a TypeError from comparing the two
    with pytest.raises(ValueError, match="M must be a positive integer"):
        LogWeight(0.3, 0.4, M="10")


def test_model_names_given_at_run_time_are_the_presets():
    from tapcell.theory.model import convention
    text, paper = "".join(["te", "xt"]), "".join(["pa", "per"])    # not interned
    assert convention(text) is TEXT and convention(paper) == paper_convention()


def test_a_convention_is_a_value_that_cannot_be_changed():
    import dataclasses
    from tapcell.theory.model import Convention
    built = Convention("built", 3.0, 0.0, "L", 1.0)
    assert built == Convention("built", 3.0, 0.0, "L", 1.0) and len({built, TEXT}) == 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        built.pair_power = 4.0


def test_the_bracket_gives_up_once_it_grows_beyond_x_infinite(monkeypatch):
    """The bracket's upper end grows by 4 from X = 1 while rho_a(hi) >= target, and a hi
    beyond X_INFINITE (1e9) is refused: 4^15 = 1.07e9 is the first.  Stand-in ensemble:
    rho_a = 0.4 + 0.2 exp(-X / 5e8), so rho_a(X_INFINITE) = 0.427 is below the target
    0.45 and rho_a(4^14 = 2.7e8) = 0.517 above it: the root, X = 6.9e8, lies beyond the
    last bracket the cap allows, and the fit says so rather than use it."""
    import tapcell.theory.edwards as edwards

    def stand_in(self, X):
        self._results = edwards.Results(rho=np.array([0.4 + 0.2 * math.exp(-X / 5e8), 0, 0,
                                                      0, 0]))
        return self
    monkeypatch.setattr(edwards.EdwardsEnsemble, "compute", stand_in)
    with pytest.raises(edwards.FitError, match="no compactivity gives rho_a = 0.45"):
        edwards.fit_compactivity(0.3, 0.45)
    # a root below the cap is found
    assert edwards.fit_compactivity(0.3, 0.55) == pytest.approx(5e8 * math.log(4 / 3), rel=1e-8)
