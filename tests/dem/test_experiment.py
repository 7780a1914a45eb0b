"""`tapcell experiment` end to end on three tiny cells (276 grains, 23 d_p long, a
few taps): the DEM runs, a resumed continuation, the analysis and its files."""

import json
import os

import numpy as np
import pytest

from tapcell.cli import main
from tapcell.dem.runfolder import taps_done
from tapcell.dem.cell import coupling_cells
from tapcell.pipeline.coupling_experiment import CouplingExperiment
from tapcell.pipeline.coupling_report import NOTES_HEADING
from tapcell.dem.taptable import read_tap_table

TINY = ["--grains", "276", "--var", "length", "23", "--window", "2",
        "--lmp", os.environ.get("TAPCELL_LMP", "lmp")]


@pytest.fixture(scope="module")
def experiment(lmp, tmp_path_factory):
    """Two taps per cell, then the same command with three: a resumed run."""
    folder = tmp_path_factory.mktemp("experiment")
    assert main(["experiment", "--dir", str(folder), "--taps", "2", "--dem-only"] + TINY) == 0
    out = folder / "results"
    code = main(["experiment", "--dir", str(folder), "--taps", "3", "--out", str(out),
                 "--json"] + TINY)
    assert code == 0
    return folder, out


def test_the_second_invocation_resumes_every_run(experiment):
    folder, _ = experiment
    for cell in coupling_cells(0.2, 0.3):
        run = folder / cell.name
        assert taps_done(run) == 3
        taps = read_tap_table(run / "taps.txt")["tap"].astype(int)
        assert list(taps) == [0, 1, 2, 3]        # continued, nothing repeated or lost
        screen = (run / "screen.txt").read_text()
        assert screen.count("-var resume 1") == 1 and screen.count("-var resume 0") == 1


def test_a_finished_run_is_not_run_again(experiment, capsys):
    folder, _ = experiment
    assert main(["experiment", "--dir", str(folder), "--taps", "3", "--dem-only"] + TINY) == 0
    out = capsys.readouterr().out
    assert out.count("3 taps there already") == 3


def test_table_figure_and_json(experiment):
    _, out = experiment
    table = (out / "coupling_S3.md").read_text()
    assert "tapcell experiment" in table and "Commit:" in table
    for name in ("independent", "equal-height", "equal-c", "30° triangles"):
        assert name in table
    assert (out / "coupling_S3.png").stat().st_size > 10000
    data = json.loads((out / "coupling.json").read_text())
    window = data["windows"]["3"]
    assert window["best"] in ("independent", "equal-height", "equal-c")
    assert window["X"] == pytest.approx(0.5 * (window["X1"] + window["X2"]))
    # the tiny cell is 12 rows high: both tops lie within its settled height
    assert 5 < window["top"]["1"] < 12 and 5 < window["top"]["2"] < 12
    assert window["half_grains"]["1"] + window["half_grains"]["2"] == pytest.approx(276)
    # rows of the 23 d_p cell: 23 grains at N = L, a row on alternating walls a few more
    rows = window["row_grains"]
    for name in ("pure_0.2", "pure_0.3"):
        assert 22.5 < rows[name]["grains"]["cell"] < 24.5
    halves = rows["coupled_0.2_0.3"]["grains"]
    assert 22.5 < halves["1"] + halves["2"] < 24.5
    assert "Grains per lattice row" in table
    assert (out / "coupling_series.png").stat().st_size > 10000
    assert "coupling_series.png" in table
    # the per-tap series, averaged over the window (taps 2, 3), is what the table averaged
    series = data["series"]
    assert series["pure_0.2"]["tap"] == [0, 1, 2, 3]
    for name, key, measured in (("pure_0.2", "cell", window["pure"]["1"]),
                                ("pure_0.3", "cell", window["pure"]["2"]),
                                ("coupled_0.2_0.3", "1", window["coupled"]["1"]),
                                ("coupled_0.2_0.3", "2", window["coupled"]["2"])):
        assert np.mean(series[name]["rho_a"][key][2:]) == pytest.approx(measured["rho"][0])
        assert series[name]["row_tap"] == [0, 1, 2, 3]
        assert np.mean(series[name]["row_grains"][key][2:]) == pytest.approx(
            window["row_grains"][name]["grains"][key])
    for half in ("1", "2"):
        assert sum(window["coupled"][half]["rho"]) == pytest.approx(1.0, abs=1e-6)
        for coupling in ("independent", "equal-height", "equal-c"):
            assert sum(window["predicted"][coupling][half]["rho"]) == pytest.approx(1.0)


def test_regenerating_keeps_the_hand_written_notes(experiment, tmp_path):
    folder, _ = experiment
    out = tmp_path / "results"
    args = ["experiment", "--dir", str(folder), "--taps", "3", "--analyse-only",
            "--out", str(out)] + TINY
    assert main(args) == 0
    table = out / "coupling_S3.md"
    generated = table.read_text()
    note = "\n## How these runs were made\n\nOne realisation, by hand.\n"
    table.write_text(generated + note)
    assert main(args) == 0
    again = table.read_text()
    assert again.endswith(note) and again.count(NOTES_HEADING) == 1
    lines, first = again[:-len(note)].split("\n"), generated.split("\n")

    def kept(page):      # all but the timing line and the commit (one may land meanwhile)
        return [l for k, l in enumerate(page) if k != 5 and not l.startswith("Commit:")]
    assert kept(lines) == kept(first) and len(lines) == len(first)


def test_a_window_analysed_earlier_stays_in_the_json(experiment, tmp_path):
    """Windows analysed in separate invocations (as when a carried run
    has lost the dump frames of its earlier windows) end up in one JSON; a JSON of
    other runs is replaced, not merged."""
    folder, _ = experiment
    out = tmp_path / "results"
    base = ["experiment", "--dir", str(folder), "--analyse-only", "--out", str(out)]
    assert main(base + ["--taps", "2"] + TINY) == 0
    assert main(base + ["--taps", "3"] + TINY) == 0
    data = json.loads((out / "coupling.json").read_text())
    assert list(data["windows"]) == ["2", "3"]
    assert "--taps 2" in data["windows"]["2"]["command"]
    assert "--taps 3" in data["windows"]["3"]["command"] and "--taps 3" in data["command"]
    other = [a if a != "2" else "1" for a in TINY]           # --window 1: other windows
    assert main(base + ["--taps", "3"] + other) == 0
    assert list(json.loads((out / "coupling.json").read_text())["windows"]) == ["3"]


def test_without_out_the_tables_go_into_the_experiment_folder(experiment, tmp_path,
                                                                monkeypatch):
    """The default --out is DIR/results: an experiment run from the repository root
    never replaces the committed docs/results unless told to."""
    folder, _ = experiment
    monkeypatch.chdir(tmp_path)
    (tmp_path / "docs" / "results").mkdir(parents=True)
    assert main(["experiment", "--dir", str(folder), "--taps", "3", "--analyse-only"]
                + TINY) == 0
    written = json.loads((folder / "results" / "coupling.json").read_text())
    assert "--analyse-only" in written["command"] and "--out" not in written["command"]
    assert list((tmp_path / "docs" / "results").iterdir()) == []


def test_half_statistics_match_the_per_atom_groups(experiment):
    """The narrow half's rho from the compute's x-range columns (what measure()
    averages) equals the count of the compute's per-atom groups in the dump."""
    from tapcell.dem.dump import dump_box_bounds, open_dump
    folder, _ = experiment
    run = folder / "coupled_0.2_0.3"
    exp = CouplingExperiment(folder, taps=[3], grains=276, window=2).run(dem=False)
    measured = exp.results.windows[3].coupled.halves["1"].rho
    length = 23 * 0.002
    universe = open_dump(run / "jammed.dump", ["c_cg[2]"])
    bounds = dump_box_bounds(run / "jammed.dump")
    steps = read_tap_table(run / "taps.txt")
    wanted = set(steps["step"][steps["tap"] >= 2].astype(int))
    per_frame, seen = [], set()
    for frame, ts in enumerate(universe.trajectory):
        step = int(ts.data["step"])
        if step not in wanted or step in seen:
            continue
        seen.add(step)
        x = ts.positions[:, 0].astype(float) + bounds[frame][0, 0]
        group = np.asarray(ts.data["c_cg[2]"]).astype(int)
        mask = (x >= 0.25 * length) & (x < 0.75 * length) & (group > 0)
        counts = np.bincount(group[mask], minlength=6)[1:]
        per_frame.append(counts / counts.sum())
    assert len(per_frame) == 2
    np.testing.assert_allclose(np.mean(per_frame, axis=0), measured, atol=1e-6)


def test_carried_runs_resume_and_analyse_without_their_dumps(experiment, tmp_path):
    """Pack the three runs (3 taps), unpack them where no dump is, resume them to 5
    taps and analyse taps 4..5: the series keeps the first taps' row counts."""
    from tapcell.dem.runfolder import RunFolder
    folder, _ = experiment
    carry, again = tmp_path / "carry", tmp_path / "again"
    assert main(["carry", "pack", "--dir", str(folder), "--carry", str(carry)]) == 0
    for cell in coupling_cells(0.2, 0.3):
        files = sorted(p.name for p in (carry / cell.name).iterdir())
        assert files == ["cell.txt", "record.json", "rows.txt", "sides.txt", "tap.restart.check",
                         "tap.restart.xz", "taps.txt"]
    assert main(["carry", "unpack", "--dir", str(again), "--carry", str(carry)]) == 0
    before = {c.name: RunFolder(folder / c.name).series(3) for c in coupling_cells(0.2, 0.3)}
    for name, series in before.items():
        assert not (again / name / "jammed.dump").exists()
        carried = RunFolder(again / name).series(3)          # row counts from rows.txt alone
        for part, grains in series.row_grains.items():
            np.testing.assert_allclose(carried.row_grains[part], grains, atol=1e-6)
        if series.top is not None:                    # and the coupled halves' tops
            for half, tops in series.top.items():
                np.testing.assert_allclose(carried.top[half], tops, atol=1e-6)
    # the narrow half's triangles, tops and half grains from rows.txt alone, as from the dump
    from tapcell.dem.runfolder import Window
    from tapcell.dem.windows import triangle_statistics
    coupled = "coupled_0.2_0.3"
    dumped, carried = (triangle_statistics(f / coupled, Window(3, 2)) for f in (folder, again))
    np.testing.assert_array_equal(carried.rho, dumped.rho)
    assert carried.half_grains == dumped.half_grains and carried.grains == dumped.grains
    for half in ("1", "2"):
        assert carried.top[half] == pytest.approx(dumped.top[half], abs=1e-6)
    out = tmp_path / "results"
    assert main(["experiment", "--dir", str(again), "--taps", "5", "--out", str(out)]
                + TINY) == 0
    # a window across the carry point: tap 3 from rows.txt, tap 4 from the new dump (this
    # cell is too low for grains in the triangles; tests/test_carry.py has counts)
    across = triangle_statistics(again / coupled, Window(4, 2))
    per_tap = [triangle_statistics(f / coupled, Window(tap, 1)) for f, tap in ((folder, 3), (again, 4))]
    for half in ("1", "2"):
        assert across.top[half] == pytest.approx(np.mean([t.top[half] for t in per_tap]))
        assert across.half_grains[half] == np.mean([t.half_grains[half] for t in per_tap])
    series = json.loads((out / "coupling.json").read_text())["series"]
    for name, old in before.items():
        assert read_tap_table(again / name / "taps.txt")["tap"].astype(int).tolist() == \
            [0, 1, 2, 3, 4, 5]
        for part, grains in old.row_grains.items():
            rows = series[name]["row_grains"][part]
            assert len(rows) == 6
            np.testing.assert_allclose(rows[:4], grains, atol=1e-6)
        if old.top is not None:
            for half, tops in old.top.items():
                np.testing.assert_allclose(series[name]["top"][half][:4], tops, atol=1e-6)


def test_carry_refuses_what_it_cannot_do_safely(experiment, tmp_path, capsys):
    folder, _ = experiment
    carry = tmp_path / "carry"
    assert main(["carry", "pack", "--dir", str(folder), "--carry", str(carry)]) == 0
    assert main(["carry", "unpack", "--dir", str(folder), "--carry", str(carry)]) == 2
    assert "already has a taps.txt" in capsys.readouterr().err
    (carry / "pure_0.3" / "rows.txt").unlink()         # nothing is unpacked then
    assert main(["carry", "unpack", "--dir", str(tmp_path / "y"), "--carry", str(carry)]) == 2
    assert "no rows.txt" in capsys.readouterr().err and not (tmp_path / "y").exists()
    norestart = tmp_path / "norestart" / "pure_0.2"
    norestart.mkdir(parents=True)
    (norestart / "taps.txt").write_text((folder / "pure_0.2" / "taps.txt").read_text())
    assert main(["carry", "pack", "--dir", str(norestart.parent), "--carry",
                 str(tmp_path / "c2")]) == 2
    assert "no tap.restart" in capsys.readouterr().err
    assert main(["carry", "unpack", "--dir", str(tmp_path / "x"), "--carry",
                 str(tmp_path / "missing")]) == 2
    assert "--carry: no folder" in capsys.readouterr().err


def test_the_series_tops_are_what_the_window_averages(experiment):
    """The coupled series' per-tap tops of both halves (JSON) average over the window's
    taps to the table's top of each half; a pure cell's series has none."""
    _, out = experiment
    data = json.loads((out / "coupling.json").read_text())
    series, window = data["series"]["coupled_0.2_0.3"], data["windows"]["3"]
    assert series["row_tap"] == [0, 1, 2, 3]
    for half in ("1", "2"):
        tops = np.array(series["top"][half])
        assert np.all(np.isfinite(tops)) and np.all(tops > 3)   # 12 rows of grains
        assert tops[2:].mean() == pytest.approx(window["top"][half], rel=1e-12)
    assert data["series"]["pure_0.2"]["top"] is None


def test_a_run_logs_into_its_folder_only(lmp, repo, tmp_path):
    """Runs side by side must not share a log.liggghts in the working directory (the
    repository root): the run's log is in its folder."""
    from tapcell.dem.cell import Cell
    from tapcell.dem.runner import run_cell

    def stray():
        path = repo / "log.liggghts"
        return path.stat().st_mtime_ns if path.exists() else None
    before = stray()
    folder = tmp_path / "pure_0.3"
    assert run_cell(Cell.parse("pure_0.3"), folder, 1,
                    {"ngrains": 138, "restart_every": 0},
                    lmp=os.environ.get("TAPCELL_LMP", "lmp"), echo=lambda _: None) == "ran"
    assert stray() == before
    assert "Neighbor list builds" in (folder / "log.liggghts").read_text()
