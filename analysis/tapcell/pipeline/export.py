"""`tapcell export RUN`: a run's jammed states with named per-grain properties, for
OVITO, ParaView or a notebook, and its per-tap table with named columns.

- extxyz (through ASE): one file, a frame per jammed state, positions and radius in m,
  per grain `side` (0 front, 1 rear), `configuration` (0..13, 0 unclassified), `group`
  (0 none, 1..5 = a..e), `area` (Voronoi area in the x-z plane, d_p^2; 0 where open),
  `half` (0 pure cell, 1 the coupled cell's narrow middle half, 2 its wide half); per
  frame its tap, step and rho_a.
- vtk (through meshio): one VTK XML file (.vtu) per jammed state with the same point data.
- taps.csv: the per-tap table's columns under their names (rho_a .. rho_e, A_a .. A_e,
  and per half for a coupled cell) instead of c_cg[k]; taps.txt stays as it is.

The properties are the DEM compute's (the dump's c_cg columns), not classified again.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..dem.classify import cell_halves, in_xrange, wrap_x
from ..dem.dump import dump_columns
from ..dem.runfolder import RunFolder, RunFolderError, taps_between
from ..files import write_text_atomic
from ..theory.configurations import GROUPS

FORMATS = ("extxyz", "vtk")
#: the dump's compute columns (inputs/tap_*.in) and their names in an export
COMPUTE_COLUMNS = {"c_cg[1]": "configuration", "c_cg[2]": "group", "c_cg[3]": "side",
                   "c_cg[5]": "area"}


def jammed_frames(run: RunFolder, first: int | None = None,
                  last: int | None = None) -> list[dict]:
    """Every jammed state of the dump from tap first to last (None: the dump's own ends;
    an end outside them is refused, taps_between): tap, step, positions and radii (m,
    the box origin added), the named compute columns and the half of each grain."""
    dump = run.path / "jammed.dump"
    if not dump.exists() or dump.stat().st_size == 0:
        raise RunFolderError(f"{dump}: no jammed states to export")
    columns = dump_columns(dump)
    missing = [c for c in ("radius", *COMPUTE_COLUMNS) if c not in columns]
    if missing:
        raise RunFolderError(f"{dump} lacks {', '.join(missing)} (the decks' dump has them)")
    cell = run.cell
    L = cell["length"] * cell["dp"]
    # the dump's jammed states from its steps alone: a bad end is refused before a frame
    # is read
    chosen = set(taps_between(run.dump_taps(), first, last, str(dump)))
    frames = []
    for tap, step, ids, pos, data, box in run.tap_frames(["radius", *COMPUTE_COLUMNS]):
        if tap not in chosen:
            continue
        half = np.zeros(len(pos), dtype=int)
        for h, (lo, hi) in enumerate(cell_halves(cell), start=1):
            half[in_xrange(wrap_x(pos[:, 0], L), lo, hi)] = h
        frame = {"tap": int(tap), "step": step, "ids": ids.astype(int), "positions": pos,
                 "radius": data["radius"].astype(float), "half": half, "box": box}
        for column, name in COMPUTE_COLUMNS.items():
            values = data[column].astype(float)
            frame[name] = values if name == "area" else np.rint(values).astype(int)
        frames.append(frame)
    return frames


def write_extxyz(frames, path: Path, rho_a: dict) -> None:
    """frames as one extended XYZ file (ase.io.write), written whole before it takes its
    name."""
    import ase
    import ase.io
    images = []
    for f in frames:
        box = f["box"]
        atoms = ase.Atoms(symbols=["X"] * len(f["positions"]),
                          positions=f["positions"] - box[:, 0],
                          cell=np.diag(box[:, 1] - box[:, 0]), pbc=[True, False, False])
        atoms.set_array("id", f["ids"])
        atoms.set_array("radius", f["radius"])
        for name in (*COMPUTE_COLUMNS.values(), "half"):
            atoms.set_array(name, f[name])
        atoms.info.update(tap=f["tap"], step=f["step"], rho_a=rho_a[f["tap"]],
                          origin=" ".join(f"{v:.10g}" for v in box[:, 0]))
        images.append(atoms)
    partial = path.with_name(path.name + ".partial")
    ase.io.write(partial, images, format="extxyz")
    partial.replace(path)


def write_vtk(frames, folder: Path) -> list[Path]:
    """One VTK XML unstructured grid per frame (meshio): the grains as vertices."""
    import meshio
    paths = []
    for k, f in enumerate(frames):
        n = len(f["positions"])
        mesh = meshio.Mesh(f["positions"], [("vertex", np.arange(n).reshape(-1, 1))],
                           point_data={"id": f["ids"], "radius": f["radius"],
                                       **{name: f[name] for name in
                                          (*COMPUTE_COLUMNS.values(), "half")}})
        path = folder / f"jammed_{k:04d}_tap{f['tap']}.vtu"
        partial = path.with_name(path.stem + ".partial.vtu")
        meshio.write(partial, mesh)
        partial.replace(path)
        paths.append(path)
    return paths


def named_columns(run: RunFolder) -> tuple[list[str], np.ndarray]:
    """The per-tap table with names: its own columns before the compute's, then rho and
    <A> per group, and for a coupled cell per half (narrow_, wide_)."""
    table, stats = run.table, run.stats
    own = [c for c in table if not c.startswith("c_")]
    names, values = list(own), [np.asarray(table[c], float) for c in own]
    blocks = [("", stats["rho"], stats["area"])]
    if run.cell.kind == "coupled":
        blocks += [(f"{label}_", stats["range_rho"][r], stats["range_area"][r])
                   for r, label in enumerate(("narrow", "wide"))]
    for prefix, rho, area in blocks:
        names += [f"{prefix}rho_{g}" for g in GROUPS] + [f"{prefix}A_{g}" for g in GROUPS]
        values += list(rho.T) + list(area.T)
    return names, np.column_stack(values)


def write_taps_csv(run: RunFolder, path: Path) -> None:
    names, values = named_columns(run)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(names)
    for row in values:
        writer.writerow([f"{v:.10g}" for v in row])
    write_text_atomic(path, text.getvalue())


def export_run(run, out: Path, fmt: str = "extxyz", first: int | None = None,
               last: int | None = None) -> dict:
    """A run's jammed states as fmt (extxyz or vtk) and its table as taps.csv, into out."""
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got '{fmt}'")
    run = RunFolder.of(run)
    frames = jammed_frames(run, first, last)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rho_a = dict(zip(run.stats["tap"].tolist(), run.stats["rho"][:, 0].tolist()))
    if fmt == "extxyz":
        files = [out / "jammed.extxyz"]
        write_extxyz(frames, files[0], rho_a)
    else:
        files = write_vtk(frames, out)
    write_taps_csv(run, out / "taps.csv")
    return {"run": str(run.path), "format": fmt, "frames": len(frames),
            "taps": [f["tap"] for f in frames], "files": [str(f) for f in files],
            "table": str(out / "taps.csv")}
