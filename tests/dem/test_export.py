"""tapcell export on small DEM runs, read back: extxyz through ASE and VTK through
meshio hold each jammed state's grains with the compute's side, configuration, group,
area and half; taps.csv holds the table's columns under their names."""

import csv

import numpy as np
import pytest

from tapcell.cli import main
from tapcell.dem.dump import open_dump
from tapcell.dem.runfolder import RunFolder
from tapcell.pipeline.export import export_run


def _dump_columns(run):
    """The dump's compute columns per frame, as written by the deck."""
    universe = open_dump(run / "jammed.dump", ["c_cg[1]", "c_cg[2]", "c_cg[3]", "c_cg[5]"])
    return [{k: np.asarray(ts.data[k], float).copy() for k in ts.data if k.startswith("c_")}
            | {"x": ts.positions[:, 0].astype(float).copy()} for ts in universe.trajectory]


def test_an_extxyz_export_reads_back_with_the_computes_columns(coupled_run, tmp_path):
    import ase.io
    result = export_run(coupled_run, tmp_path / "x", "extxyz")
    images = ase.io.read(result["files"][0], index=":")
    frames = _dump_columns(coupled_run)
    assert len(images) == result["frames"] == len(frames) == 5
    for atoms, frame, tap in zip(images, frames, result["taps"]):
        assert atoms.info["tap"] == tap
        np.testing.assert_array_equal(atoms.arrays["side"], frame["c_cg[3]"])
        np.testing.assert_array_equal(atoms.arrays["group"], frame["c_cg[2]"])
        np.testing.assert_array_equal(atoms.arrays["configuration"], frame["c_cg[1]"])
        np.testing.assert_allclose(atoms.arrays["area"], frame["c_cg[5]"], rtol=1e-7)  # %.8f
    # the halves: the narrow middle one is L/4 <= x < 3L/4
    cell = RunFolder(coupled_run).cell
    L = cell["length"] * cell["dp"]
    x = images[-1].positions[:, 0] + float(np.ravel(images[-1].info["origin"])[0])
    x = np.mod(x, L)
    half = images[-1].arrays["half"]
    assert set(half) == {1, 2}
    assert np.all((half == 1) == ((x >= 0.25 * L) & (x < 0.75 * L)))
    rho = RunFolder(coupled_run).stats["rho"][-1, 0]
    assert images[-1].info["rho_a"] == pytest.approx(rho)


def test_a_vtk_export_reads_back_and_the_table_has_names(pure_run, tmp_path, capsys):
    import meshio
    out = tmp_path / "v"
    assert main(["export", str(pure_run), "--format", "vtk", "--out", str(out), "--first",
                 "3", "--json"]) == 0
    files = sorted(out.glob("*.vtu"))
    assert [f.name for f in files] == ["jammed_0000_tap3.vtu", "jammed_0001_tap4.vtu"]
    mesh = meshio.read(files[-1])
    last = _dump_columns(pure_run)[-1]
    np.testing.assert_array_equal(mesh.point_data["side"], last["c_cg[3]"])
    np.testing.assert_array_equal(mesh.point_data["group"], last["c_cg[2]"])
    assert set(mesh.point_data["half"]) == {0}                 # a pure cell has no halves
    with open(out / "taps.csv") as handle:
        rows = list(csv.DictReader(handle))
    stats = RunFolder(pure_run).stats
    assert [int(r["tap"]) for r in rows] == stats["tap"].tolist()
    np.testing.assert_allclose([float(r["rho_a"]) for r in rows], stats["rho"][:, 0], rtol=1e-9)
    np.testing.assert_allclose([float(r["A_e"]) for r in rows], stats["area"][:, 4], rtol=1e-9)
    assert (pure_run / "taps.txt").read_text().startswith("# fix tap")   # left as it is


def test_bad_export_arguments_are_named(pure_run, tmp_path, capsys):
    assert main(["export", str(tmp_path)]) == 2
    assert "no cell.txt" in capsys.readouterr().err
    assert main(["export", str(pure_run), "--first", "7", "--out", str(tmp_path / "e")]) == 2
    assert "the first tap asked, 7, is outside" in capsys.readouterr().err
    assert main(["export", str(pure_run), "--last", "99", "--out", str(tmp_path / "e")]) == 2
    assert "the last tap asked, 99, is outside" in capsys.readouterr().err
