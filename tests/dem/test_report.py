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
    for run in (pure_run, coupled_run):
        for kind in ("order", "rho_area", "stripes", "state"):
            png = out / f"{run.name}_{kind}.png"
            assert png.stat().st_size > 2000
            assert f"]({run.name}_{kind}.png)" in text
    pure, coupled = summary["runs"]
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


def test_a_window_longer_than_the_run_is_refused(pure_run, tmp_path, capsys):
    # pure_run has 4 taps: a window of 5 would average the settled filling (tap 0) in.
    with pytest.raises(ValueError, match="--window 5 is more than the 4 taps"):
        make_report([pure_run], tmp_path / "r", window=5)
    from tapcell.cli import main
    assert main(["report", str(pure_run), "--out", str(tmp_path / "r"), "--window", "5"]) == 2
    assert "more than the 4 taps" in capsys.readouterr().err
