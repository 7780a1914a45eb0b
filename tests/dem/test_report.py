"""tapcell report on small DEM output of both decks."""

import json

import numpy as np

from tapcell import report as report_module
from tapcell.report import make_report
from tapcell.taptable import read_tap_table


def test_report_of_a_pure_and_a_coupled_run(pure_run, coupled_run, tmp_path, monkeypatch):
    out = tmp_path / "report"
    summary = make_report([pure_run, coupled_run], out, window=3)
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

    # Made again: every compactivity comes from report/fits.json, none is refitted.
    def refuse(*args, **kwargs):
        raise AssertionError("a cached compactivity was fitted again")
    import tapcell.edwards
    monkeypatch.setattr(tapcell.edwards, "fit_compactivity", refuse)
    fits = json.loads((pure_run / "report" / "fits.json").read_text())
    assert len(fits) == 4
    again = report_module.fitted_compactivities(
        pure_run, 0.3, table["tap"][1:], table["c_cg[2]"][1:])
    assert np.all(np.isfinite(again))
