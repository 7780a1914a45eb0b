"""The protocol scan's analysis (tapcell.pipeline.protocol_scan): a tap's phases in
steps, the realisations of a protocol read from carries, the rms against the paper's
triples and the choice by its rule."""

import math

import numpy as np
import pytest

from tapcell.pipeline import protocol_scan as ps

DECKS = {"dt": 2e-5, "gravity": 9.81, "dp": 0.002, "energy": 3, "hold_time": 3e-3,
         "sample_time": 6e-5}


def test_the_decks_tap_has_fix_taps_flight_and_hold():
    """energy 3 m g d_p at 1 g: v0 = sqrt(2 g 3 d_p), 2 v0 / g = 0.06995 s, 3498 steps of
    2e-5 s (fix tap prints 'flight 3498 steps'); a hold of 150 steps sampled every 3 ends
    on the sample after its 149th step: 151."""
    phases = ps.tap_phases(DECKS, [12000, 10000, 9000])
    assert phases["flight"].tolist() == [0, 3498, 3498]
    assert phases["hold"].tolist() == [151] * 3
    assert phases["settle"].tolist() == [12000 - 151, 10000 - 3649, 9000 - 3649]
    # ten times the gravity: the same flight height takes sqrt(10) less time
    g10 = ps.tap_phases({**DECKS, "gravity": 98.1}, [0, 5000])
    assert g10["flight"][1] == math.ceil(3498 / math.sqrt(10) - 1e-6)


def test_steps_in_is_fix_taps():
    assert ps._steps_in(3e-3, 6e-6) == 500          # one up to rounding, not 501
    assert ps._steps_in(3e-3, 7e-6) == 429          # else rounded up
    assert ps._steps_in(1e-9, 1e-5) == 1


def _carry(folder, seed, friction, rho, fill="random", unjammed=(), delta=0.3):
    """A carried pure run with taps 0..len(rho)-1 at rho_a rho (taps.txt, cell.txt), the
    taps of unjammed recorded as not jammed."""
    folder.mkdir(parents=True)
    (folder / "cell.txt").write_text(
        f"cell pure delta {delta} dp 0.002 length 23 ngrains 276 energy 3 gravity 9.81 "
        f"seed {seed} fill {fill} dt 2e-5 youngs 5e6 poisson 0.45 restitution 0.5 "
        f"friction {friction} density 2500 threshold 1e-5 hold_time 3e-3 sample_time 6e-5 "
        "max_time 2.4\n")
    from tests.conftest import layout_line
    n = 14 + 6 * 9
    lines = [layout_line(9, 0),
             "tap step time jammed steps height top ke_trans ke_rot wall "
             + " ".join(f"c_cg[{k}]" for k in range(1, n + 1))]
    for t, r in enumerate(rho):
        values = np.zeros(n)
        values[1:6] = [r, 1 - r, 0, 0, 0]
        lines.append(f"{t} {10000 * (t + 1)} {0.2 * t} {int(t not in unjammed)} 10000 30 31 0 0 2.5 "
                     + " ".join(f"{v:g}" for v in values))
    (folder / "taps.txt").write_text("\n".join(lines) + "\n")
    (folder / "rows.txt").write_text("tap cell\n" + "".join(f"{t} 23\n" for t in range(len(rho))))


def test_a_protocols_realisations_are_averaged_and_another_protocol_is_refused(tmp_path):
    _carry(tmp_path / "a" / "pure_0.3" / "seed1", 1, 0.1, [0.5] * 51 + [0.6] * 50)
    _carry(tmp_path / "a" / "pure_0.3" / "seed2", 2, 0.1, [0.4] * 101)
    result = ps.scan_result({"a": tmp_path / "a"}, cells=("pure_0.3",))
    cell = result["protocols"]["a"]["cells"]["pure_0.3"]
    assert cell["seeds"] == [1, 2]
    assert cell["rho_a"]["50"] == [pytest.approx(0.5), pytest.approx(0.4)]
    assert cell["rho_a"]["100"] == [pytest.approx(0.6), pytest.approx(0.4)]
    assert cell["steps_per_tap"]["total"] == 10000
    assert result["protocols"]["a"]["friction"] == 0.1
    _carry(tmp_path / "a" / "pure_0.3" / "seed3", 3, 0.2, [0.4] * 101)
    with pytest.raises(ValueError, match=r"seed3 differs from .*seed1 in friction"):
        ps.scan_result({"a": tmp_path / "a"}, cells=("pure_0.3",))


def test_the_rule_takes_the_smallest_rms_and_of_equals_the_cheaper():
    paper = ps.paper_dem_values()
    near = paper["0.3"][100][1]
    def protocol(values, steps):
        return {"cells": {"pure_0.3": {"rho_a": {"100": values},
                                       "steps_per_tap": {"total": steps}}}}
    result = {"protocols": {"close": protocol([near + 0.01, near + 0.01], 9000),
                            "closer": protocol([near + 0.002, near - 0.002], 12000),
                            "far": protocol([near + 0.1, near + 0.1], 1000)}}
    rms, err, used = ps.rms_to_paper(result["protocols"]["close"])
    assert rms == pytest.approx(0.01) and used == [("0.3", 100)]
    choice = ps.choose(result)
    assert choice["chosen"] == "closer"               # 0.000 against 0.010: not equal
    result["protocols"]["close"] = protocol([near + 0.03, near - 0.028], 9000)
    choice = ps.choose(result)                        # within the combined error now
    assert set(choice["equal_to_best"]) == {"close", "closer"}
    assert choice["chosen"] == "close"                # the cheaper of the equals


def _protocol(cells, steps=10000):
    """{cell: {S: [rho_a per realisation]}} as scan_result gives it."""
    return {"cells": {c: {"rho_a": {str(S): v for S, v in by_S.items()},
                          "steps_per_tap": {"total": steps}} for c, by_S in cells.items()}}


def test_the_rule_waits_for_a_protocol_short_of_its_realisations_or_a_width():
    paper = ps.paper_dem_values()
    at = {d: paper[d][100][1] for d in ("0.2", "0.3")}
    done = _protocol({"pure_0.2": {100: [at["0.2"] + 0.01] * 2},
                      "pure_0.3": {100: [at["0.3"] + 0.01] * 2}})
    one_seed = _protocol({"pure_0.2": {100: [at["0.2"]] * 3}, "pure_0.3": {100: [at["0.3"]]}})
    one_width = _protocol({"pure_0.2": {100: [at["0.2"]] * 2}})
    result = {"protocols": {"done": done, "one_seed": one_seed, "one_width": one_width}}
    choice = ps.choose(result)
    # the two closer ones are not scored on what they have: one realisation, one width
    assert choice["pending"] == {
        "one_seed": "short of 2 realisations at S = 100: pure_0.3 R = 1",
        "one_width": "short of 2 realisations at S = 100: pure_0.3 R = 0"}
    assert set(choice["scores"]) == {"done"}
    assert choice["scores"]["done"]["rms"] == pytest.approx(0.01)
    assert choice["scores"]["done"]["rms_err"] == 0.0            # equal realisations
    assert choice["scores"]["done"]["compared"] == [("0.2", 100), ("0.3", 100)]
    assert choice["leading"] == "done" and choice["chosen"] is None
    result["protocols"]["one_seed"]["cells"]["pure_0.3"]["rho_a"]["100"].append(at["0.3"])
    del result["protocols"]["one_width"]
    choice = ps.choose(result)
    assert choice["pending"] == {} and choice["chosen"] == "one_seed"
    assert choice["scores"]["one_seed"]["rms"] == pytest.approx(0.0, abs=1e-12)
    assert choice["scores"]["done"]["rms"] == pytest.approx(0.01)
    assert ps.realisations(one_seed, "pure_0.3", 100) == 2
    assert ps.realisations(one_seed, "pure_0.3", 300) == 0
    assert ps.realisations(one_seed, "pure_0.25", 100) == 0


def test_the_rule_takes_the_s_every_protocol_reaches():
    paper = ps.paper_dem_values()
    at = {S: paper["0.3"][S][1] for S in (100, 300)}
    # "long" is closer at S = 100 but far at 300; "short" has no S = 300
    long = _protocol({"pure_0.3": {100: [at[100]] * 2, 300: [at[300] - 0.2] * 3}})
    short = _protocol({"pure_0.3": {100: [at[100] + 0.005] * 2}})
    choice = ps.choose({"protocols": {"long": long, "short": short}})
    assert choice["ends"] == [100]
    assert choice["scores"]["long"]["compared"] == [("0.3", 100)]
    assert choice["chosen"] == "long"
    # two realisations of "short" at S = 300 as well: both are compared there
    short["cells"]["pure_0.3"]["rho_a"]["300"] = [at[300] + 0.005] * 2
    choice = ps.choose({"protocols": {"long": long, "short": short}})
    assert choice["ends"] == [100, 300]
    assert choice["scores"]["long"]["compared"] == [("0.3", 100), ("0.3", 300)]
    assert choice["chosen"] == "short"
    assert ps.rms_to_paper(long, [100, 300])[0] == pytest.approx(0.2 / math.sqrt(2))


def test_the_widened_rule_scores_only_the_protocols_that_reach_the_longest_s():
    paper = ps.paper_dem_values()
    at = {(d, S): paper[d][S][1] for d in ("0.2", "0.3") for S in (100, 300)}
    def runs(offset_100, offset_300=None, r_300=2):
        cells = {}
        for d in ("0.2", "0.3"):
            by_S = {100: [at[(d, 100)] + offset_100] * 2}
            if offset_300 is not None:
                by_S[300] = [at[(d, 300)] + offset_300] * r_300
            cells[f"pure_{d}"] = by_S
        return _protocol(cells)
    result = {"protocols": {"short": runs(0.0), "near": runs(0.01, 0.02),
                            "far": runs(0.005, -0.05)}}
    assert ps.reached_ends(result) == {"short": {100}, "near": {100, 300},
                                       "far": {100, 300}}
    choice, wide = ps.choose(result), ps.widened(result)
    assert choice["ends"] == [100] and choice["chosen"] == "short"   # the rule as before
    assert wide["longest"] == 300 and wide["ends"] == [100, 300]
    assert set(wide["scores"]) == {"near", "far"} and wide["best"] == "near"
    assert wide["scores"]["near"]["rms"] == pytest.approx(math.sqrt((0.01**2 + 0.02**2) / 2))
    assert wide["scores"]["far"]["compared"] == [("0.2", 100), ("0.2", 300),
                                                 ("0.3", 100), ("0.3", 300)]
    # one realisation short at S = 300, or a filling not compared: one protocol is left
    # there, and one protocol alone is widened to nothing
    for protocols in ({"short": runs(0.0), "near": runs(0.01, 0.02),
                       "far": runs(0.005, -0.05, r_300=1)},
                      {"short": runs(0.0), "near": runs(0.01, 0.02),
                       "far": dict(runs(0.005, -0.05), variables={"fill": "stripes"})}):
        assert ps.widened({"protocols": protocols}) == {"longest": None, "ends": [],
                                                        "scores": {}, "best": None}
    # a third protocol there, and two realisations apart: its error is the one choose gives
    result["protocols"]["third"] = runs(0.0, 0.03)
    result["protocols"]["third"]["cells"]["pure_0.3"]["rho_a"]["300"] = [at[("0.3", 300)],
                                                                         at[("0.3", 300)] + 0.02]
    wide = ps.widened(result)
    assert set(wide["scores"]) == {"near", "far", "third"}
    rms, err, _ = ps.rms_to_paper(result["protocols"]["third"], [100, 300])
    assert err > 0 and wide["scores"]["third"]["rms_err"] == err
    assert wide["scores"]["third"]["rms"] == rms
    # S = 600 reached by two of them: the longest, and only those two are scored
    for name in ("near", "third"):
        for d in ("0.2", "0.3"):
            result["protocols"][name]["cells"][f"pure_{d}"]["rho_a"]["600"] = \
                [paper[d][600][1]] * 2
    wide = ps.widened(result)
    assert wide["longest"] == 600 and wide["ends"] == [100, 300, 600]
    assert set(wide["scores"]) == {"near", "third"}
    # every protocol at S = 300: the rule itself compares there, 600 is beyond it
    result["protocols"]["short"] = runs(0.0, 0.0)
    assert ps.choose(result)["ends"] == [100, 300]
    assert ps.widened(result)["longest"] == 600
    for name in ("near", "third"):
        for d in ("0.2", "0.3"):
            del result["protocols"][name]["cells"][f"pure_{d}"]["rho_a"]["600"]
    assert ps.widened(result)["longest"] is None


def test_a_configured_protocol_without_runs_keeps_the_rule_waiting(tmp_path):
    (tmp_path / "a.yaml").write_text("carry: runs/protocol_scan/a\n")
    (tmp_path / "a_to_300.yaml").write_text("carry: runs/protocol_scan/a\n")
    (tmp_path / "b.yaml").write_text("carry: runs/protocol_scan/b\nout: out/b\n")
    assert ps.candidates_of(tmp_path) == ["a", "b", "decks"]
    at = ps.paper_dem_values()["0.3"][100][1]
    result = {"protocols": {"a": _protocol({"pure_0.3": {100: [at, at]}}),
                            "decks": _protocol({"pure_0.3": {100: [at + 0.01] * 2}})}}
    choice = ps.choose(result, ps.candidates_of(tmp_path))
    assert choice["pending"] == {"b": "no runs carried yet"}
    assert choice["leading"] == "a" and choice["chosen"] is None
    assert ps.choose(result, ["a", "decks"])["chosen"] == "a"
    (tmp_path / "c.yaml").write_text("out: out/c\n")
    with pytest.raises(ValueError, match="c.yaml: no carry folder"):
        ps.candidates_of(tmp_path)


def test_the_page_builder_writes_the_choice_and_refuses_a_missing_config_folder(tmp_path, capsys):
    import json
    for seed in (1, 2):
        _carry(tmp_path / "scan" / "a" / "pure_0.3" / f"seed{seed}", seed, 0.1, [0.5] * 101)
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "a.yaml").write_text("carry: runs/protocol_scan/a\n")
    (configs / "b.yaml").write_text("carry: runs/protocol_scan/b\n")
    argv = ["--scan", str(tmp_path / "scan"), "--decks", str(tmp_path / "none"),
            "--configs", str(configs), "--out", str(tmp_path / "page")]
    assert ps.main(argv) == 0
    scan = json.loads((tmp_path / "page" / "scan.json").read_text())
    assert scan["choice"]["pending"] == {"b": "no runs carried yet",
                                         "decks": "no runs carried yet"}
    assert scan["choice"]["leading"] == "a" and scan["chosen"] is None
    assert scan["widened"] == {"longest": None, "ends": [], "scores": {}, "best": None}
    assert (tmp_path / "page" / "rho_a_S.png").stat().st_size > 0
    with pytest.raises(SystemExit):
        ps.main(argv[:4] + ["--configs", str(tmp_path / "nowhere"), "--out", str(tmp_path / "x")])
    assert f"--configs: no folder {tmp_path / 'nowhere'}" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    # a config without its carry, or no YAML: named, no traceback, nothing written
    for text, said in (("out: out/c\n", "c.yaml: no carry folder"), ("carry: [\n", "--configs: ")):
        (configs / "c.yaml").write_text(text)
        with pytest.raises(SystemExit):
            ps.main(argv[:6] + ["--out", str(tmp_path / "y")])
        assert said in capsys.readouterr().err
        assert not (tmp_path / "y").exists()


def test_the_other_filling_and_the_decks_own_configs_are_no_candidates(tmp_path):
    (tmp_path / "a.yaml").write_text("carry: runs/protocol_scan/a\n")
    (tmp_path / "decks_to_300.yaml").write_text("carry: runs/paper_study\n")
    (tmp_path / "decks_stripes.yaml").write_text(
        "carry: runs/protocol_scan/decks_stripes\ndeck:\n  fill: stripes\n")
    assert ps.candidates_of(tmp_path, "runs/paper_study") == ["a", "decks"]
    assert ps.candidates_of(tmp_path) == ["a", "decks", "paper_study"]
    # the random filling named, and a folder that sorts before the decks' one
    (tmp_path / "b.yaml").write_text("carry: runs/early/b\ndeck:\n  fill: random\n")
    assert ps.candidates_of(tmp_path, "runs/paper_study") == ["a", "b", "decks"]
    (tmp_path / "b.yaml").unlink()
    at = ps.paper_dem_values()["0.3"][100][1]
    stripes = _protocol({"pure_0.3": {100: [at]}})        # one realisation: never waited for
    stripes["variables"] = {"fill": "stripes"}
    result = {"protocols": {"a": _protocol({"pure_0.3": {100: [at + 0.01] * 2}}),
                            "decks": _protocol({"pure_0.3": {100: [at + 0.02] * 2}}),
                            "decks_stripes": stripes}}
    result["protocols"]["a"]["variables"] = {"fill": "random"}
    choice = ps.choose(result, ps.candidates_of(tmp_path, "runs/paper_study"))
    assert choice["pending"] == {} and set(choice["scores"]) == {"a", "decks"}
    assert choice["chosen"] == "a"
    assert not ps.is_candidate(stripes) and ps.is_candidate(result["protocols"]["decks"])


def test_tapcell_dem_names_the_decks_own_protocol():
    """The protocol `tapcell dem --help` states is the decks' defaults."""
    from tapcell.cli.dem_commands import DEM_PROTOCOL
    from tapcell.dem.runner import DECKS, deck_defaults
    decks = deck_defaults(DECKS / "tap_pure.in")
    assert float(decks["energy"]) == 3 and float(decks["gravity"]) == 9.81
    text = " ".join(DEM_PROTOCOL.split())
    for stated, name in (("e = 0.5", "restitution"), ("mu = 0.1", "friction"),
                         ("E = 5e6 Pa", "youngs"), ("dt = 2e-5 s", "dt")):
        assert stated in text and float(stated.split("= ")[1].split()[0]) == float(decks[name])
    assert "3 d_p flight (energy 3 m g d_p) at 1 g" in text


def test_the_impact_check_names_a_config_that_is_no_yaml(tmp_path, capsys):
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "a.yaml").write_text("deck: [\n")
    with pytest.raises(SystemExit):
        ps.main(["--impact", "--configs", str(configs), "--out", str(tmp_path / "page"),
                 "--impact-dir", str(tmp_path / "impacts")])
    assert "--configs: " in capsys.readouterr().err
    assert not (tmp_path / "page").exists() and not (tmp_path / "impacts").exists()


def test_a_tap_that_did_not_jam_is_counted_and_shown_in_the_cost_table(tmp_path):
    """fix tap records a tap that reached max_time as not jammed (the ordered filling's
    crystal rings for longer than that): the scan counts those of taps 0..done."""
    _carry(tmp_path / "a" / "pure_0.3" / "seed1", 1, 0.1, [0.5] * 101, unjammed=(0, 3, 7))
    _carry(tmp_path / "a" / "pure_0.3" / "seed2", 2, 0.1, [0.5] * 101)
    result = ps.scan_result({"a": tmp_path / "a"}, cells=("pure_0.3",))
    assert result["protocols"]["a"]["cells"]["pure_0.3"]["unjammed_taps"] == [3, 0]
    header, _, row = ps._cost_lines(result)
    # no wall switches carried: a dash; then the states not jammed of each realisation
    assert header.endswith("| states not jammed (tap 0 included) |") and row.endswith("| — | 3, 0 |")
    assert header.count("|") == row.count("|") == ps._cost_lines(result)[1].count("|")
    result["protocols"]["a"]["cells"]["pure_0.3"]["wall_switches_per_tap"] = {"100": [37.2, None]}
    assert ps._cost_lines(result)[2].endswith("| 37 | 3, 0 |")


def _protocols(**fills):
    """A scan JSON's protocols: name -> its variables (the decks' defaults but for the
    keyword's)."""
    base = {"energy": 3.0, "gravity": 9.81, "friction": 0.1, "restitution": 0.5, "dt": 2e-5,
            "tangential_damping": "on", "fill": "random"}
    return {"protocols": {name: {"variables": {**base, **changes}, "cells": {}}
                          for name, changes in fills.items()}}


def test_the_ordered_filling_is_paired_with_the_random_one_of_the_same_physics():
    from tapcell.pipeline.protocol_fillings import filling_pairs
    result = _protocols(decks={"tangential_damping": None}, friction_0_15={"friction": 0.15},
                        decks_stripes={"fill": "stripes"},
                        stripes_e75={"fill": "stripes", "restitution": 0.75})
    # a variable the random run does not record was the deck's default there; an ordered
    # protocol of no random one's physics has no pair
    assert filling_pairs(result) == [("decks", "decks_stripes")]
    result["protocols"]["decks"]["variables"]["tangential_damping"] = "off"
    assert filling_pairs(result) == []
    assert filling_pairs(_protocols(a={}, b={"fill": None})) == []
    # every variable compared (the flight's energy and dt sort before "fill"); of two
    # random protocols of the same physics the first by name
    assert filling_pairs(_protocols(decks={}, kick={"fill": "stripes", "energy": 5.0},
                                    fine={"fill": "stripes", "dt": 1e-5})) == []
    assert filling_pairs(_protocols(b={}, a={}, s={"fill": "stripes"})) == [("a", "s")]


def test_the_scan_figure_draws_the_random_fillings_protocols_only():
    """The ordered filling starts at rho_a = 1 (its own figure, protocol_fillings): drawn
    here it would stretch the axis the protocols are compared on."""
    result = _protocols(decks={}, friction_0_15={"friction": 0.15},
                        decks_stripes={"fill": "stripes"}, unnamed={"fill": None})
    for name, rho in (("decks", 0.55), ("friction_0_15", 0.59), ("decks_stripes", 1.0),
                      ("unnamed", 0.5)):
        result["protocols"][name]["cells"] = _protocol({"pure_0.3": {50: [rho, rho]}})["cells"]
    figure = ps.scan_figure(result)
    labels = [t.get_text() for t in figure.legends[0].get_texts()]
    assert labels == ["decks", "friction_0_15", "unnamed", "paper"]
    assert figure.axes[0].get_ylim()[1] < 0.7
    ps.pyplot().close(figure)


def test_the_fillings_figure_holds_every_tap_of_both_fillings(tmp_path):
    from tapcell.pipeline.protocol_fillings import filling_series, plot_fillings
    for seed in (1, 2):
        _carry(tmp_path / "decks" / "pure_0.3" / f"seed{seed}", seed, 0.1,
               np.linspace(0.3, 0.5, 31))
    _carry(tmp_path / "stripes" / "pure_0.3" / "seed1", 1, 0.1, [1.0] * 11, fill="stripes")
    runs = ps.find_runs({"decks": tmp_path / "decks", "stripes": tmp_path / "stripes"})
    series = filling_series(runs, [("decks", "stripes")])
    assert sorted(series) == ["pure_0.3"]
    (taps, rho), = series["pure_0.3"]["stripes"]
    assert taps.tolist() == list(range(11)) and rho.tolist() == [1.0] * 11
    assert [r.tolist() for _, r in series["pure_0.3"]["decks"]] == \
        [pytest.approx(np.linspace(0.3, 0.5, 31), abs=1e-6)] * 2
    plot_fillings(series, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 0


def test_the_fillings_table_has_a_row_per_realisation_of_both_fillings(tmp_path):
    from tapcell.pipeline.protocol_fillings import filling_series, fillings_lines
    rising = np.linspace(0.3, 0.5, 31)
    for seed in (1, 2):
        _carry(tmp_path / "decks" / "pure_0.3" / f"seed{seed}", seed, 0.1, rising)
    _carry(tmp_path / "stripes" / "pure_0.3" / "seed7", 7, 0.1, [1.0] * 6 + [0.9] * 5,
           fill="stripes")
    runs = ps.find_runs({"decks": tmp_path / "decks", "stripes": tmp_path / "stripes"})
    lines = fillings_lines(runs, filling_series(runs, [("decks", "stripes")]))
    assert lines[0].startswith("| cell | protocol | run | taps | rho_a at tap 0 |")
    last_10 = rising[-10:].mean()             # 0.470: taps 21..30
    assert lines[2:] == [
        f"| pure_0.3 | `decks` | seed{seed} | 30 | 0.300 | 0.300 | 0.500 | {last_10:.3f} |"
        for seed in (1, 2)] + ["| pure_0.3 | `stripes` | seed7 | 10 | 1.000 | 0.900 | 1.000 "
                               "| 0.950 |"]
    assert len(fillings_lines(runs, filling_series(runs, [("decks", "stripes")],
                                                   cells=("pure_0.2",)))) == 2


def test_the_page_builder_draws_the_fillings_once_there_is_an_ordered_one(tmp_path):
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "a.yaml").write_text("carry: runs/protocol_scan/a\n")
    argv = ["--scan", str(tmp_path / "scan"), "--decks", str(tmp_path / "none"),
            "--configs", str(configs), "--out", str(tmp_path / "page")]
    for seed in (1, 2):
        _carry(tmp_path / "scan" / "a" / "pure_0.3" / f"seed{seed}", seed, 0.1, [0.5] * 101)
    assert ps.main(argv) == 0
    assert not (tmp_path / "page" / "rho_a_fillings.png").exists()
    assert not (tmp_path / "page" / "fillings.md").exists()
    _carry(tmp_path / "scan" / "a_stripes" / "pure_0.3" / "seed1", 1, 0.1, [1.0] * 51,
           fill="stripes")
    assert ps.main(argv) == 0
    assert (tmp_path / "page" / "rho_a_fillings.png").stat().st_size > 0
    table = (tmp_path / "page" / "fillings.md").read_text().splitlines()
    assert [row.split(" | ")[1:4] for row in table[2:]] == [
        ["`a`", "seed1", "100"], ["`a`", "seed2", "100"], ["`a_stripes`", "seed1", "50"]]


def test_the_fillings_figure_draws_each_realisation_and_the_papers_values_it_reaches():
    from tapcell.pipeline.protocol_fillings import fillings_figure
    taps = np.arange(301)
    series = {"pure_0.3": {"decks": [(taps, 0.4 + 0 * taps), (taps, 0.5 + 0 * taps)],
                           "decks_stripes": [(taps[:101], 1.0 + 0 * taps[:101])]},
              "pure_0.2": {"decks": [(taps[:121], 0.45 + 0 * taps[:121])]}}
    figure = fillings_figure(series)
    narrow, wide = figure.axes[:2]
    assert "0.2" in narrow.get_title() and "0.3" in wide.get_title()
    assert "rho_a" in narrow.get_ylabel() and wide.get_ylabel() == ""
    lines = {ax: [(line.get_color(), line.get_xdata().tolist(), line.get_ydata().tolist())
                  for line in ax.lines] for ax in (narrow, wide)}
    # three realisations in the wide panel, one colour per protocol, then the stars
    assert [(c, x[-1], y[0]) for c, x, y in lines[wide][:3]] == \
        [("C0", 300, 0.4), ("C0", 300, 0.5), ("C1", 100, 1.0)]
    paper = ps.paper_dem_values()
    assert lines[wide][3][1:] == ([100, 300], [paper["0.3"][100][1], paper["0.3"][300][1]])
    assert lines[narrow][1][1:] == ([100], [paper["0.2"][100][1]])       # S <= 120 only
    labels = [t.get_text() for t in wide.get_legend().get_texts()]
    assert labels == ["decks (R = 2)", "decks_stripes (R = 1)", "paper (random y)"]
    assert [t.get_text() for t in narrow.get_legend().get_texts()] == \
        ["decks (R = 1)", "paper (random y)"]
    ps.pyplot().close(figure)


def _state(step, ids, positions, lo=(0.0, 0.0, 0.0)):
    """A jammed state of grains of d_p = 2 mm in a box 0.02 m long in x from lo."""
    from tapcell.dem.dump import JammedState
    positions = np.asarray(positions, dtype=float) + np.asarray(lo)
    return JammedState(step=step, ids=np.asarray(ids), positions=positions,
                       velocities=np.zeros_like(positions), radii=np.full(len(ids), 0.001),
                       box_lo=np.asarray(lo, dtype=float),
                       box_hi=np.asarray(lo) + np.array([0.02, 0.0026, 0.1]))


@pytest.mark.parametrize("lo", [(0.0, 0.0, 0.0), (-0.003, 0.0, 0.001)])
def test_the_lattice_drift_is_the_largest_move_the_short_way_round_and_the_wall_changes(lo):
    """The box's length is hi - lo in x, wherever the box starts.  A centre on the
    first state's mid-plane in y counts as the front side."""
    from tapcell.pipeline.protocol_fillings import lattice_drift
    mid = 0.5 * (0.0010 + 0.0014)
    first = _state(0, [1, 2, 3], [[0.0001, 0.0010, 0.001], [0.01, 0.0014, 0.001],
                                  [0.005, mid, 0.003]], lo)
    # grain 1 crosses x = lo by 0.1 d_p and ends on the mid-plane (the front still),
    # grain 3 drops 0.5 d_p and leaves the mid-plane for the rear; in another order
    moved = _state(7, [3, 1, 2], [[0.005, 0.0013, 0.002], [0.0199, mid, 0.001],
                                  [0.01, 0.0014, 0.001]], lo)
    same, drift = lattice_drift([first, first, moved])[1:]
    assert same == {"step": 0, "dx_max_dp": 0.0, "dz_max_dp": 0.0, "other_wall": 0}
    assert drift["step"] == 7 and drift["other_wall"] == 1
    assert drift["dx_max_dp"] == pytest.approx(0.1) and drift["dz_max_dp"] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="step 7: not the grains of step 0"):
        lattice_drift([first, _state(7, [1, 2, 4], moved.positions - np.asarray(lo), lo)])


def test_the_drift_command_reads_a_runs_dump_and_names_a_folder_without_one(tmp_path, capsys):
    from tapcell.pipeline import protocol_fillings
    from tests.test_cli import write_lattice_dump
    write_lattice_dump(tmp_path / "jammed.dump", [(100, lambda i, j: j % 2),
                                                  (200, lambda i, j: j % 2),
                                                  (300, lambda i, j: i % 2)])
    assert protocol_fillings.main([str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("state 0 (step 100): max |dx| 0.00e+00 d_p")
    assert lines[1].endswith("on the other wall 0") and lines[2].endswith("on the other wall 48")
    with pytest.raises(SystemExit):
        protocol_fillings.main([str(tmp_path / "carry")])
    assert "carry: no jammed.dump" in capsys.readouterr().err
    # a dump cut short in its first frame: named, no traceback
    (tmp_path / "cut").mkdir()
    (tmp_path / "cut" / "jammed.dump").write_text("ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n")
    with pytest.raises(SystemExit):
        protocol_fillings.main([str(tmp_path / "cut")])
    assert f"{tmp_path / 'cut' / 'jammed.dump'}: " in capsys.readouterr().err


def test_the_drift_command_runs_as_a_module():
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-m", "tapcell.pipeline.protocol_fillings"],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "the following arguments are required: run" in done.stderr
