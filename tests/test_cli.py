"""The `tapcell` command line: JSON output and one-line errors with exit code 2."""

import json

import pytest

from tapcell.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cij_json(capsys):
    code, out, _ = run(capsys, "cij", "--json")
    data = json.loads(out)
    assert code == 0 and data["groups"] == ["a", "b", "c", "d", "e"]
    assert data["sum"] == 6 * 2**19


def test_edwards_json_keys(capsys):
    code, out, _ = run(capsys, "edwards", "--delta", "0.3", "--X", "0.2", "--json")
    data = json.loads(out)
    assert code == 0
    assert set(data["rho"]) == set("abcde") and set(data["A"]) == set("abcde")
    assert sum(data["rho"].values()) == pytest.approx(1.0)
    assert data["model"] == "paper" and data["V_f"] > 0


def test_fit_json_inverts_edwards(capsys):
    _, out, _ = run(capsys, "edwards", "--delta", "0.2", "--X", "0.1", "--json")
    target = json.loads(out)["rho"]["a"]
    code, out, _ = run(capsys, "fit", "--delta", "0.2", "--rho-a", str(target), "--json")
    assert code == 0 and json.loads(out)["X"] == pytest.approx(0.1, rel=1e-5)


def test_fit_per_tap_windows(capsys, tmp_path):
    table = tmp_path / "taps.txt"
    rows = ["# fix tap t", "tap step time jammed steps height top ke_trans ke_rot wall c_cg[2]"]
    rows += [f"{k} {1000 * k} {0.01 * k} 1 1000 70 71 1e-6 1e-6 1 {0.55 + 0.001 * k}"
             for k in range(0, 21)]
    table.write_text("\n".join(rows) + "\n")
    code, out, _ = run(capsys, "fit", "--delta", "0.3", str(table), "--window", "10", "--json")
    data = json.loads(out)
    assert code == 0 and len(data["windows"]) == 2
    assert data["windows"][0]["first_tap"] == 1 and data["windows"][1]["last_tap"] == 20
    assert data["windows"][1]["X"] < data["windows"][0]["X"]   # more order, smaller X
    # whole windows only, and none longer than the run
    code, out, _ = run(capsys, "fit", "--delta", "0.3", str(table), "--window", "15", "--json")
    data = json.loads(out)
    assert len(data["windows"]) == 1 and data["windows"][0]["last_tap"] == 15
    assert data["taps_left_out"] == 5
    code, _, err = run(capsys, "fit", "--delta", "0.3", str(table), "--window", "21")
    assert code == 2 and "--window 21 is longer than the run" in err


@pytest.mark.parametrize("argv, needle", [
    (["edwards", "--delta", "0.5", "--X", "0.2"], "--delta"),
    (["edwards", "--delta", "0", "--X", "0.2"], "--delta"),
    (["edwards", "--delta", "0.3", "--X", "0"], "--X"),
    (["fit", "--delta", "0.3", "--rho-a", "1.5"], "--rho-a"),
    (["fit", "--delta", "0.3", "--rho-a", "0"], "--rho-a"),
    (["fit", "--delta", "0.3", "--rho-a", "0.01"], "outside the model's range"),
    (["fit", "--delta", "0.3", "/no/such/table"], "No such file"),
    (["edwards", "--delta", "0.3", "--X", "0.2", "--M", "0"], "--M"),
    (["impact", "--var", "tangential_damping", "0"], "--var tangential_damping: on or off"),
    (["impact", "--var", "friction", "high"], "--var friction: not a number"),
    (["impact", "--var", "seed", "15485863"], "--var seed: the impact deck's material"),
    # a range asked for is a range: never two thresholds taken silently as the list
    (["mc", "--delta", "0.2", "--dA", "0", "1", "--dA-range"],
     "--dA-range needs --dA LO HI STEP, got 2 number(s)"),
    (["mc", "--delta", "0.2", "--dA", "1", "0", "0.1", "--dA-range"], "HI >= LO"),
    (["mc", "--delta", "0.2", "--dA", "0", "1", "0", "--dA-range"], "STEP > 0"),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, needle):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err


@pytest.mark.parametrize("content, needle", [
    ("0.2 0.1\n", "expected 'delta X rho_a [S]'"),
    ("0.2 abc 0.5\n", "not a number"),
    ("0.7 0.1 0.5\n", "delta"),
    ("0.2 -0.1 0.5\n", "X must be > 0"),
    ("0.2 0.1 1.5\n", "rho_a must be in (0, 1)"),
    ("# only a comment\n", "no data rows"),
])
def test_malformed_calibration_data(capsys, tmp_path, content, needle):
    path = tmp_path / "triples.txt"
    path.write_text(content)
    code, out, err = run(capsys, "calibrate", str(path))
    assert code == 2 and needle in err


def write_lattice_dump(path, frames, rear_y=0.8):
    """A LAMMPS dump of triangular lattices in SI units (d_p = 2 mm, W = 1.3 d_p),
    one frame per side pattern (a rear grain at y = rear_y d_p); x periodic over 12 d_p."""
    import numpy as np
    dp, columns, rows = 0.002, 12, 8
    lines = []
    for step, side_of in frames:
        atoms = []
        for j in range(rows):
            for i in range(columns):
                x = dp * (i + 0.5 * (j % 2))
                z = dp * (0.5 + j * np.sqrt(3) / 2)
                y = 0.5 * dp if side_of(i, j) == 0 else rear_y * dp
                atoms.append((len(atoms) + 1, x, y, z))
        lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(len(atoms)),
                  "ITEM: BOX BOUNDS pp ff ff", f"0 {columns * dp}", f"0 {1.3 * dp}",
                  f"0 {rows * dp}", "ITEM: ATOMS id type radius x y z"]
        lines += [f"{a} 1 0.001 {x:.12g} {y:.12g} {z:.12g}" for a, x, y, z in atoms]
    path.write_text("\n".join(lines) + "\n")


def test_classify_reads_a_dump_and_draws(capsys, tmp_path):
    dump = tmp_path / "lattice.dump"
    write_lattice_dump(dump, [(100, lambda i, j: j % 2), (200, lambda i, j: i % 2),
                              (300, lambda i, j: 0)])
    state, rho = tmp_path / "state.png", tmp_path / "rho.png"
    code, out, _ = run(capsys, "classify", str(dump), "--json", "--plot-state", str(state),
                       "--plot-rho", str(rho), "--frame", "0")
    data = json.loads(out)
    assert code == 0 and data["frames"] == 3
    stripes, zigzag, one_wall = data["taps"]
    assert stripes["step"] == 100 and stripes["rho"]["a"] == 1.0   # configuration 5
    assert zigzag["rho"]["a"] == 1.0                                 # configuration 4
    assert one_wall["rho"]["e"] == 1.0                               # configuration 13
    assert stripes["classified"] == 12 * 6
    # A unit triangular lattice of 2 mm grains: every cell sqrt(3)/2 d_p^2.
    assert stripes["A"]["a"] == pytest.approx(0.5 * 3 ** 0.5, rel=1e-6)
    assert state.stat().st_size > 1000 and rho.stat().st_size > 1000
    assert len(stripes["stripes"]) == 9


def test_classify_takes_the_walls_and_halves_from_the_runs_cell(capsys, tmp_path):
    """Grains at y = 0.62 d_p are beyond the narrow half's midplane (rear at 1.2 d_p) and
    before the wide half's (1.3 d_p): with the coupled cell.txt beside the dump, the
    narrow half's are rear and each half is measured; without it, a uniform cell."""
    dump = tmp_path / "jammed.dump"
    write_lattice_dump(dump, [(100, lambda i, j: 1)], rear_y=0.62)
    code, out, err = run(capsys, "classify", str(dump), "--json")
    assert code == 0 and json.loads(out)["taps"][0]["rear_fraction"] == 0.0
    assert "no cell.txt beside" in err
    (tmp_path / "cell.txt").write_text("cell coupled delta1 0.2 delta2 0.3 dp 0.002 length 12\n")
    code, out, err = run(capsys, "classify", str(dump), "--json")
    tap = json.loads(out)["taps"][0]
    assert code == 0 and 0.4 < tap["rear_fraction"] < 0.6      # the narrow half, of 12 d_p
    assert len(tap["ranges"]) == 2 and err == ""
    for argv, needle in ((["--walls", "0", "0.0028"], "--walls 0 0.0028 contradicts"),
                         (["--rear", "0.006", "0.018", "0.0026"], "--rear contradicts"),
                         (["--dp", "0.001"], "--dp 0.001 contradicts")):
        code, _, err = run(capsys, "classify", str(dump), *argv)
        assert code == 2 and needle in err and "cell.txt" in err
    # what agrees with the cell is taken
    code, _, _ = run(capsys, "classify", str(dump), "--walls", "0", "0.0026", "--dp", "0.002")
    assert code == 0


def test_an_xrange_that_is_empty_or_outside_the_box_is_refused(capsys, tmp_path):
    """--xrange XLO XHI selects the grains of [XLO, XHI) m (XLO > XHI wraps): equal ends
    select nothing and an end beyond the dump's box selects what is not there; both are
    refused by name (the library's ConfigGroupAnalysis too), a wrapping range is taken."""
    from tapcell.dem.classify import CellWalls
    from tapcell.dem.configanalysis import ConfigGroupAnalysis
    from tapcell.dem.dump import dump_box_bounds
    dump = tmp_path / "jammed.dump"
    write_lattice_dump(dump, [(100, lambda i, j: 1)], rear_y=0.62)
    xhi = float(dump_box_bounds(dump)[0][0, 1])
    for xrange, needle in (((0.004, 0.004), "--xrange: range 1 (0.004, 0.004) m is empty"),
                           ((0.004, xhi + 0.001), "--xrange: range 1 (0.004, "),
                           ((-0.001, 0.004), "reaches outside the box's x from 0 to")):
        code, _, err = run(capsys, "classify", str(dump), "--xrange", *map(str, xrange))
        assert code == 2 and needle in err and "Traceback" not in err, err
    code, out, _ = run(capsys, "classify", str(dump), "--xrange", str(0.75 * xhi),
                       str(0.25 * xhi), "--xrange", "0", str(xhi), "--json")
    ranges = json.loads(out)["taps"][0]["ranges"]
    assert code == 0 and len(ranges) == 2
    with pytest.raises(ValueError, match=r"xranges: range 2 \(0\.004, 0\.004\) m is empty"):
        ConfigGroupAnalysis(dump, CellWalls(0.0, 0.0026), 0.002,
                            xranges=[(0.0, 0.004), (0.004, 0.004)])
    with pytest.raises(ValueError, match=r"xranges: range 1 is \(0\.004,\), not"):
        ConfigGroupAnalysis(dump, CellWalls(0.0, 0.0026), 0.002, xranges=[(0.004,)])


def test_fit_of_a_table_takes_delta_from_the_runs_cell(capsys, tmp_path):
    table = tmp_path / "taps.txt"
    rows = ["tap step time jammed steps height top ke_trans ke_rot wall c_cg[2]"]
    rows += [f"{k} {1000 * k} 0 1 1000 70 71 0 0 1 0.55" for k in range(0, 11)]
    table.write_text("\n".join(rows) + "\n")
    code, _, err = run(capsys, "fit", str(table))
    assert code == 2 and "--delta is needed: no cell.txt beside" in err
    (tmp_path / "cell.txt").write_text("cell pure delta 0.2 dp 0.002 length 69\n")
    code, out, _ = run(capsys, "fit", str(table), "--json")
    by_cell = json.loads(out)["windows"][0]
    code, out, _ = run(capsys, "fit", "--delta", "0.2", "--rho-a", "0.55", "--json")
    assert by_cell["delta"] == 0.2 and by_cell["X"] == pytest.approx(json.loads(out)["X"])
    code, _, err = run(capsys, "fit", "--delta", "0.3", str(table))
    assert code == 2 and "--delta 0.3 contradicts" in err and "delta 0.2" in err
    (tmp_path / "cell.txt").write_text("cell coupled delta1 0.2 delta2 0.3 dp 0.002 length 69\n")
    code, _, err = run(capsys, "fit", str(table))
    assert code == 2 and "coupled cell 0.2|0.3" in err


def test_classify_errors(capsys, tmp_path):
    code, _, err = run(capsys, "classify", str(tmp_path / "none.dump"))
    assert code == 2 and "No such file" in err
    dump = tmp_path / "lattice.dump"
    write_lattice_dump(dump, [(100, lambda i, j: j % 2)])
    code, _, err = run(capsys, "classify", str(dump), "--walls", "0.003", "0.001")
    assert code == 2 and "--walls" in err
    code, _, err = run(capsys, "classify", str(dump), "--plot-state", str(tmp_path / "s.png"),
                       "--frame", "5")
    assert code == 2 and "--frame" in err
    # --dp in other units than the dump's (d_p against a dump in m): no contacts, no word
    code, _, err = run(capsys, "classify", str(dump), "--dp", "1")
    assert code == 2 and "--dp 1 is not the diameter of the dump's grains (0.002" in err


def test_a_repeated_frame_in_a_dump_is_a_warning(tmp_path):
    from tapcell.dem.dump import DumpWarning, read_jammed_states
    dump = tmp_path / "lattice.dump"
    write_lattice_dump(dump, [(100, lambda i, j: j % 2), (200, lambda i, j: 0),
                              (200, lambda i, j: 0)])
    with pytest.warns(DumpWarning, match=r"frame 2 \(step 200\) does not follow step 200"):
        assert len(read_jammed_states(dump)) == 3


def test_mc_uses_the_per_configuration_areas_by_default(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("TAPCELL_CACHE", str(tmp_path))
    from tapcell.theory.minimal_areas import minimal_area_table
    from tapcell.theory.montecarlo import order_parameter_curve
    code, text, _ = run(capsys, "mc", "--delta", "0.3", "--dA", "0.75", "--runs", "2",
                        "--size", "24", "--json")
    out = json.loads(text)
    assert code == 0 and out["areas"] == "computed" and out["rule_at_zero"] == "strict"
    # the same curve as the model with the computed areas, not with the group areas
    computed = order_parameter_curve(0.3, [0.75], runs=2, size=24,
                                     per_configuration=minimal_area_table(0.3))
    assert out["curves"][0]["rho_a"] == computed["rho_a"]
    code, text, _ = run(capsys, "mc", "--delta", "0.3", "--dA", "0.75", "--runs", "2",
                        "--size", "24", "--areas", "paper", "--rule-at-zero", "inclusive",
                        "--json")
    paper = json.loads(text)
    assert paper["rule_at_zero"] == "inclusive" and paper["curves"][0]["rho_a"] == order_parameter_curve(0.3, [0.75], runs=2,
                                                                size=24)["rho_a"]


def test_mc_at_temperatures(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("TAPCELL_CACHE", str(tmp_path))
    code, text, _ = run(capsys, "mc", "--delta", "0.3", "--temperature", "1", "5", "--runs",
                        "1", "--size", "24", "--areas", "paper", "--json")
    curve = json.loads(text)["curves"][0]
    assert code == 0 and curve["T"] == [1.0, 5.0] and curve["rho_a"][0] > curve["rho_a"][1]
    with pytest.raises(SystemExit) as stop:
        main(["mc", "--delta", "0.3", "--temperature", "nan"])
    assert stop.value.code == 2 and "--temperature" in capsys.readouterr().err
    code, _, err = run(capsys, "mc", "--delta", "0.3", "--temperature", "0")
    assert code == 2 and "--temperature must be finite numbers > 0" in err


@pytest.mark.parametrize("argv, needle", [
    (["edwards", "--delta", "0.3", "--X", "inf"], "--X: must be a finite number"),
    (["mc", "--delta", "0.3", "--dA", "nan"], "--dA: must be a finite number"),
    (["fit", "--delta", "0.3", "--rho-a", "nan"], "--rho-a: must be a finite number"),
    (["experiment", "--dir", "x", "--taps", "5", "--grains", "0"], "grains must be >= 2"),
])
def test_bad_numbers_are_one_line_errors(capsys, argv, needle):
    try:
        code = main(argv)
    except SystemExit as stop:          # argparse's own errors: also exit code 2
        code = stop.code
    err = capsys.readouterr().err
    assert code == 2 and needle in err and "Traceback" not in err


def test_a_value_the_library_refuses_is_a_usage_error(capsys, monkeypatch):
    # Any ValueError from below the CLI is one line and exit code 2, not a traceback.
    import tapcell.cli as cli
    from tapcell.cli import theory_commands

    def refuse(args):
        raise ValueError("X must be > 0, got inf")
    monkeypatch.setattr(theory_commands, "cmd_cij", refuse)   # bound when the parser is built
    assert cli.main(["cij"]) == 2
    assert capsys.readouterr().err.strip() == "tapcell cij: error: X must be > 0, got inf"


def test_a_tiny_width_is_an_answer_or_an_error_never_a_traceback(capsys):
    # A1 - A2 cancelled to 0 below delta ~ 1e-8: ZeroDivisionError in fit, edwards, mc.
    from tapcell.cli import main
    assert main(["fit", "--delta", "1e-10", "--rho-a", "0.5"]) == 2
    assert "no compactivity gives rho_a = 0.5 at delta = 1e-10" in capsys.readouterr().err
    assert main(["edwards", "--delta", "1e-10", "--X", "0.1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["V_f"] > 0
    assert main(["mc", "--delta", "1e-10", "--runs", "1", "--size", "10"]) == 0


def test_the_area_gap_is_the_difference_of_the_areas_and_its_small_width_limit():
    import math
    from tapcell.theory.model import area_equilateral, area_gap, area_isosceles
    for delta in (0.05, 0.2, 0.3, 0.44):
        assert area_gap(delta) == pytest.approx(area_equilateral() - area_isosceles(delta),
                                                rel=1e-12)
    for delta in (1e-4, 1e-9, 1e-12):     # (A1 - A2) -> delta^2 / (6 sqrt3)
        assert area_gap(delta) == pytest.approx(delta**2 / (6 * math.sqrt(3)), rel=1e-7)


def test_a_reader_that_goes_away_is_no_traceback():
    import subprocess
    import sys
    command = [sys.executable, "-c", "import sys; from tapcell.cli import main; sys.exit(main())",
               "edwards", "--delta", "0.3", "--X", "0.2", "--json"]
    tapcell = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    tapcell.stdout.close()      # gone before tapcell writes (it takes ~0.5 s to start)
    err = tapcell.stderr.read().decode()
    assert tapcell.wait() == 0 and "Traceback" not in err, err


@pytest.mark.parametrize("args, message", [
    (["edwards", "--delta", "0.3", "--X", "0.2", "--M", "5"], "--M must be at least --L (69)"),
    (["edwards", "--delta", "0.3", "--X", "0.2", "--L", "0.5"], "--L must be >= 4"),
    (["edwards", "--delta", "0.3", "--X", "0.2", "--L", "1e9"], "--M must be at least --L"),
    (["fit", "--delta", "0.3", "--rho-a", "0.55", "--M", "20"], "--M must be at least --L"),
])
def test_a_cell_the_model_cannot_hold_is_named(args, message, capsys):
    assert main(args) == 2 and message in capsys.readouterr().err


@pytest.mark.parametrize("rows", [["0.2 0.1 0.545"], ["0.2 0.1 0.545"] * 3])
def test_calibrate_needs_as_many_data_as_it_fits_parameters(rows, tmp_path, capsys):
    data = tmp_path / "triples.txt"
    data.write_text("\n".join(rows) + "\n")
    assert main(["calibrate", str(data)]) == 2
    assert "needs at least 2 distinct 'delta X rho_a' triples, got 1" in capsys.readouterr().err


@pytest.mark.parametrize("args,message", [
    (["--taps", "0"], "taps must be positive"),
    (["--taps", "5", "--window", "6"], "window"),
    (["--delta1", "0.3", "--delta2", "0.3"], "must differ"),
    (["--delta1", "0.6"], "delta"),
    (["--cell", "pure_0.25", "--dem-only"], "unknown cell"),
    (["--var", "taps", "4"], "--var taps"),
])
def test_bad_experiment_input_is_named(args, message, tmp_path, capsys):
    assert main(["experiment", "--dir", str(tmp_path), "--lmp", "no-such-lmp"] + args) == 2
    assert message in capsys.readouterr().err


def test_a_compactivity_error_names_the_options_on_the_command_line(capsys):
    from tapcell.theory.joint_ensemble import mean_compactivity
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X1", "0.1"]) == 2
    assert "give --X, or both --X1 and --X2" in capsys.readouterr().err
    assert main(["coupled", "--delta1", "0.2", "--delta2", "0.3", "--X", "0.2", "--X1", "0.1",
                 "--X2", "0.2"]) == 2
    assert "give --X, or --X1 and --X2, not both" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"^give X, or both X1 and X2$"):   # in Python
        mean_compactivity(X1=0.1)


def test_every_help_shows_its_defaults_and_the_model_its_units(capsys):
    for argv, needles in ((["classify", "--help"], ["(default: 9)"]),
                          (["mc", "--help"], ["(default: 10)", "(default: 120)"]),
                          (["edwards", "--help"], ["compactivity, d_p^3", "in d_p^2",
                                                   "artefact"]),
                          (["coupled", "--help"], ["(default: equal-height)", "d_p^3"])):
        with pytest.raises(SystemExit):
            main(argv)
        out = " ".join(capsys.readouterr().out.split())
        for needle in needles:
            assert needle in out, (argv, needle)
    with pytest.raises(SystemExit):
        main(["fit", "--help"])
    assert "(default: None)" not in capsys.readouterr().out    # no default is no default


def test_every_option_says_what_it_is():
    from tapcell.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.__class__.__name__ == "_SubParsersAction")
    silent = [(name, a.option_strings) for name, p in sub.choices.items() for a in p._actions
              if a.option_strings and not a.help and a.dest != "help"]
    assert silent == []


def test_numpy_values_in_a_result_print_as_json_numbers(capsys, monkeypatch):
    """A command whose result holds numpy numbers, arrays or NaN prints strict JSON, never
    a traceback (a run's taps come from numpy tables)."""
    import math
    import numpy as np
    from tapcell.cli import theory_commands
    monkeypatch.setattr(theory_commands, "cmd_cij", lambda args: {
        "tap": np.int64(3), "rho": np.array([0.5, 0.25]), "X": np.float64(math.nan),
        "taps": [np.int64(1), np.int64(2)]})
    assert main(["cij", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"tap": 3, "rho": [0.5, 0.25], "X": None,
                                                    "taps": [1, 2]}


def test_long_commands_say_what_they_do_on_stderr_unless_quiet(capsys, tmp_path, monkeypatch):
    from types import SimpleNamespace
    from tapcell.cli import theory_commands
    code, out, err = run(capsys, "mc", "--delta", "0.2", "--runs", "1", "--size", "12",
                         "--dA", "0", "--areas", "paper", "--json")
    assert code == 0 and "mc: delta 0.2: 1 runs of 12 x 12 grains" in err
    json.loads(out)                                           # stdout stays the JSON
    code, _, err = run(capsys, "mc", "--delta", "0.2", "--runs", "1", "--size", "12",
                       "--dA", "0", "--areas", "paper", "--quiet")
    assert code == 0 and err == ""
    # the minimal areas: one line before they are computed, none once cached
    monkeypatch.setenv("TAPCELL_CACHE", str(tmp_path))
    args = SimpleNamespace(quiet=False)
    theory_commands._say_if_not_cached("areas", 0.3, 40, 15485863, args)
    assert "areas: minimising the 13 configurations' areas at delta 0.3" in capsys.readouterr().err
    (tmp_path / "minimal_areas_0.3_40_15485863.json").write_text("{}")
    theory_commands._say_if_not_cached("areas", 0.3, 40, 15485863, args)
    assert capsys.readouterr().err == ""


def test_calibrate_reports_each_evaluation():
    import numpy as np
    from tapcell.theory.calibrate import calibrate
    lines = []
    triples = np.array([[0.2, 0.0996, 0.545], [0.3, 0.2355, 0.565]])
    fit = calibrate(triples, M=300, L=69.0 * 300 / 6000, start=(0.8, 8.0), progress=lines.append)
    assert len(lines) >= 3 and lines[0].startswith("evaluation 1: s = 0.80000, lambda = 8.0000")
    assert fit["success"]
