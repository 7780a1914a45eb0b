"""The couplings as registered models (tapcell.theory.couplings): one module each, found
by name by CoupledEnsemble, the command line and the pages; a coupling added as a class
is computed and offered without any other change."""

import pkgutil

import numpy as np
import pytest

import tapcell.theory.couplings as couplings
from tapcell.cli import build_parser, main
from tapcell.theory.couplings import (COUPLINGS, Coupling, FixedGrains, coupling_named,
                                      register)
from tapcell.theory.joint_ensemble import CoupledEnsemble


@pytest.fixture
def registry():
    """The registry as it was, after a test that registers its own couplings."""
    saved = dict(COUPLINGS)
    yield COUPLINGS
    COUPLINGS.clear()
    COUPLINGS.update(saved)


def test_every_module_of_the_package_registers_one_coupling_in_its_listed_order():
    modules = [m.name for m in pkgutil.iter_modules(couplings.__path__) if m.name != "base"]
    assert len(modules) == len(COUPLINGS) == 5
    assert list(COUPLINGS) == ["independent", "equal-height", "equal-c", "exchange", "own-x"]
    assert sorted(c.__module__.rsplit(".", 1)[1] for c in map(type, COUPLINGS.values())) \
        == sorted(modules)
    assert [c.listed for c in COUPLINGS.values()] == sorted(c.listed for c in COUPLINGS.values())
    # their places leave room for a new coupling between any two (docs/methods.md)
    assert [c.listed for c in COUPLINGS.values()] == [10, 20, 30, 40, 50]


def test_each_coupling_declares_a_meaning_methods_and_a_style_of_its_own():
    for name, c in COUPLINGS.items():
        assert c.name == name and c.meaning and set(c.methods) <= {"fast", "exact", "saddle"}
    markers = [c.style[0] for c in COUPLINGS.values()]
    colours = [c.style[1] for c in COUPLINGS.values()]
    assert len(set(markers)) == len(markers) and len(set(colours)) == len(colours)
    assert [n for n, c in COUPLINGS.items() if c.exchanges_grains] == ["exchange", "own-x"]
    assert [n for n, c in COUPLINGS.items() if c.own_compactivity] == ["own-x"]


def test_a_name_is_looked_up_and_an_unknown_one_refused_with_the_choices():
    assert coupling_named("equal-c") is COUPLINGS["equal-c"]
    for bad in ("equal", "", None, 3):
        with pytest.raises(ValueError, match=f"unknown coupling '{bad}' \\(choose "
                           "independent, equal-height, equal-c, exchange, own-x\\)"):
            coupling_named(bad)
    with pytest.raises(ValueError, match="unknown coupling 'equal'"):
        CoupledEnsemble(0.2, 0.3, coupling="equal")


def test_register_refuses_a_second_coupling_of_a_name_and_one_without_meaning(registry):
    class Again(FixedGrains):
        name, meaning, listed = "equal-c", "a second equal-c", 30
    with pytest.raises(TypeError, match="coupling 'equal-c' is registered already"):
        register(Again)

    class Mute(FixedGrains):
        name = "mute"
    with pytest.raises(TypeError, match="Mute: a coupling declares a name and a meaning"):
        register(Mute)

    class Unplaced(FixedGrains):
        name, meaning = "unplaced", "no place in the lists"
    with pytest.raises(TypeError, match=r"Unplaced: a coupling declares its place in lists "
                                        r"\(listed, a whole number\), got None"):
        register(Unplaced)
    Unplaced.listed = True
    with pytest.raises(TypeError, match="got True"):
        register(Unplaced)
    assert list(registry) == ["independent", "equal-height", "equal-c", "exchange", "own-x"]


def test_a_coupling_added_as_a_class_is_computed_offered_and_listed_in_its_place(
        registry, capsys, monkeypatch):
    """A copy of equal-c's constraint rows under another name (listed between
    equal-height and equal-c) gives equal-c's halves exactly, and the command line
    offers it with its meaning."""
    @register
    class SameC(FixedGrains):
        name, meaning, listed = "same-c", "equal-c's rows under another name", 25

        def scales(self, deltas):
            return (1.0, 1.0)
    assert list(registry)[2] == "same-c"
    for method in ("fast", "saddle"):
        new = CoupledEnsemble(0.2, 0.3, coupling="same-c", method=method).compute(X=0.3)
        old = CoupledEnsemble(0.2, 0.3, coupling="equal-c", method=method).compute(X=0.3)
        for key in "12":
            np.testing.assert_array_equal(new.results.halves[key].rho,
                                          old.results.halves[key].rho)
        assert new.results.coupling == "same-c"
    monkeypatch.setenv("COLUMNS", "1000")       # argparse wraps help at the terminal's width
    with pytest.raises(SystemExit):
        main(["coupled", "--help"])
    assert "same-c: equal-c's rows under another name;" in capsys.readouterr().out
    args = build_parser().parse_args(["coupled", "--delta1", "0.2", "--delta2", "0.3",
                                      "--X", "0.3", "--coupling", "same-c"])
    assert args.coupling == "same-c"


def test_a_coupling_refuses_a_method_it_does_not_declare(registry):
    @register
    class SaddleOnly(FixedGrains):
        name, meaning, listed, methods = "saddle-only", "only a saddle point", 60, ("saddle",)
    with pytest.raises(ValueError, match="method must be one of saddle, got 'fast'"):
        CoupledEnsemble(0.2, 0.3, coupling="saddle-only", method="fast")
    assert CoupledEnsemble(0.2, 0.3, coupling="saddle-only", method="saddle").method == "saddle"


def test_a_coupling_that_does_not_say_how_to_sum_is_an_error_not_a_result():
    with pytest.raises(NotImplementedError):
        Coupling().solve(None, (0.3, 0.3), "fast")


def test_a_fixed_grain_coupling_of_each_halfs_own_X_sums_each_half_at_its_X(registry):
    """A coupling without a constraint whose halves keep their own pure X (a class
    declaring compactivities as own-x does): each half is the pure ensemble of M/2 grains
    and length L/2 at its own X, exactly, by the histogram sums and the saddle point."""
    from tapcell.theory.edwards import EdwardsEnsemble

    @register
    class OwnIndependent(FixedGrains):
        name, meaning, listed = "own-independent", "independent halves at their own X", 70
        own_compactivity = True

        def compactivities(self, X=None, X1=None, X2=None):
            return float(X1), float(X2)
    X1, X2 = 0.12, 0.3
    for method, tolerance in (("fast", 1e-12), ("exact", 1e-12), ("saddle", 2e-3)):
        M = 200 if method == "exact" else 6000
        res = CoupledEnsemble(0.2, 0.3, M=M, coupling="own-independent",
                              method=method).compute(X1=X1, X2=X2).results
        for key, delta, X in (("1", 0.2, X1), ("2", 0.3, X2)):
            pure = EdwardsEnsemble(delta, M=M // 2, L=34.5, method=method if method != "saddle"
                                   else "fast").compute(X).rho
            np.testing.assert_allclose(res.halves[key].rho, pure, atol=tolerance)
            assert res.halves[key].X == X


def test_a_coupling_asked_to_sum_by_a_method_it_lacks_refuses_before_summing():
    for name, coupling in COUPLINGS.items():
        with pytest.raises(ValueError, match="method must be one of fast, exact, saddle, "
                                             "got 'quick'"):
            coupling.solve(None, (0.3, 0.3), "quick")
