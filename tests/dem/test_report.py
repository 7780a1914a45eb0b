"""tapcell report on small DEM output of both decks."""

import json

import numpy as np
import pytest

from tapcell.pipeline import run_report as report_module
from tapcell.pipeline.run_report import make_report
from tapcell.dem.taptable import read_tap_table


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_report_of_a_pure_and_a_coupled_run(pure_run, coupled_run, tmp_path, monkeypatch):
    out = tmp_path / "report"
    before = {run: _files(run) for run in (pure_run, coupled_run)}
    summary = make_report([pure_run, coupled_run], out, window=3)
    # a report reads its runs and writes nothing into them (its cache is its own)
    assert {run: _files(run) for run in (pure_run, coupled_run)} == before
    text = (out / "report.md").read_text()
    pure, coupled = summary["runs"]
    # each run named CELL/seedP as the study lays runs out, its figures after it
    assert (pure["name"], coupled["name"]) == ("pure_0.3/seed15485863",
                                               "coupled_0.2_0.3/seed15485863")
    for entry, stem in ((pure, "pure_0.3_seed15485863"), (coupled, "coupled_0.2_0.3_seed15485863")):
        assert f"## {entry['name']}" in text
        for kind in ("order", "rho_area", "stripes", "state"):
            png = out / f"{stem}_{kind}.png"
            assert png.stat().st_size > 2000
            assert f"]({stem}_{kind}.png)" in text
    table = read_tap_table(pure_run / "taps.txt")
    # Window means of the compute's columns, last 3 taps.
    np.testing.assert_allclose(pure["rho"]["a"], table["c_cg[2]"][-3:].mean())
    assert pure["X"] > 0 and "narrow half" in coupled["halves"]
    assert json.loads((out / "summary.json").read_text())["runs"][0]["X"] == pure["X"]

    # Made again: every compactivity comes from the report's fits.json, none is refitted.
    def refuse(*args, **kwargs):
        raise AssertionError("a cached compactivity was fitted again")
    import tapcell.theory.edwards
    monkeypatch.setattr(tapcell.theory.edwards, "fit_compactivity", refuse)
    fits = json.loads((out / "fits.json").read_text())
    assert len(fits) == 4
    again = report_module.fitted_compactivities(
        out / "fits.json", 0.3, table["tap"][1:], table["c_cg[2]"][1:])
    assert np.all(np.isfinite(again))
    # a cached value that is no compactivity is fitted again, not reported
    key = next(iter(fits))
    (out / "fits.json").write_text(json.dumps({**fits, key: -1.0}))
    monkeypatch.undo()
    again = report_module.fitted_compactivities(
        out / "fits.json", 0.3, table["tap"][1:], table["c_cg[2]"][1:])
    assert np.all(np.isfinite(again) & (again > 0))


def test_two_runs_of_one_cell_and_seed_keep_their_own_figures_and_stale_ones_go(
        pure_run, tmp_path):
    """The same cell and seed in two run folders (two protocols, say): neither figure
    overwrites the other; a report made again without one removes that one's figures,
    and only the figures it wrote."""
    import shutil
    other = tmp_path / "protocol_b" / "pure_0.3" / "seed15485863"
    shutil.copytree(pure_run, other)
    out = tmp_path / "report"
    out.mkdir()
    (out / "mine.png").write_bytes(b"not the report's")
    summary = make_report([pure_run, other], out, window=3, snapshots=False)
    first, second = (set(r["figures"]) for r in summary["runs"])
    assert not first & second and len(first) == len(second) == 3
    text = (out / "report.md").read_text()
    assert text.count("## pure_0.3/seed15485863") == 2 and str(other) in text
    make_report([pure_run], out, window=3, snapshots=False)
    assert not any((out / f).exists() for f in second)
    assert all((out / f).exists() for f in first) and (out / "mine.png").exists()


def test_a_group_absent_from_the_window_has_no_area(tmp_path):
    """The compute writes <A> = 0 for a group without grains: the report's table says
    '—' and the figure leaves it out, and a tap without the group does not pull the
    window's area towards 0."""
    area = np.array([[0.8, 0.9, 0.0], [1.0, 0.0, 0.0]])    # 2 taps x 3 groups
    rho = np.array([[0.5, 0.2, 0.0], [0.5, 0.0, 0.0]])     # b absent from tap 2, c from both
    mean = report_module._mean_area(area, rho)
    np.testing.assert_allclose(mean[:2], [0.9, 0.9])      # b: its one tap, not (0.9 + 0) / 2
    assert np.isnan(mean[2])
    rows = report_module._rho_table(np.array([0.6, 0.4, 0, 0, 0]),
                                    np.array([0.82, 0.84, np.nan, 0.0, np.nan]), None, None)
    assert rows[2] == "| a | 0.6000 | 0.8200 |" and rows[4] == "| c | 0.0000 | — |"
    assert rows[5] == "| d | 0.0000 | — |"


def test_a_window_longer_than_the_run_is_refused(pure_run, tmp_path, capsys):
    # pure_run has 4 taps: a window of 5 would average the settled filling (tap 0) in.
    with pytest.raises(ValueError, match="--window 5 is more than the 4 taps"):
        make_report([pure_run], tmp_path / "r", window=5)
    from tapcell.cli import main
    assert main(["report", str(pure_run), "--out", str(tmp_path / "r"), "--window", "5"]) == 2
    assert "more than the 4 taps" in capsys.readouterr().err


def test_a_report_says_what_it_is_doing_unless_quiet(pure_run, tmp_path, capsys):
    from tapcell.cli import main
    assert main(["report", str(pure_run), "--out", str(tmp_path / "r"), "--window", "2",
                 "--no-snapshots"]) == 0
    err = capsys.readouterr().err
    assert "report: pure_0.3/seed15485863: the compactivity of 4 taps" in err
    assert "report: pure_0.3/seed15485863: figures" in err
    assert main(["report", str(pure_run), "--out", str(tmp_path / "r"), "--window", "2",
                 "--no-snapshots", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
