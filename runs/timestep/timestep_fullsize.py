#!/usr/bin/env python3
"""The full-size check of the timestep, all runs side by side: pure delta = 0.3 cells of
6003 grains tapped to S, each with its dt (from its screen.txt) and seed, against the
coupling experiment's pure delta = 0.3 cells (dt = 6e-6 s, docs/results/coupling*.json).

    python3 runs/timestep/timestep_fullsize.py RUN... [--S 100] [--window 10] \\
        [--reference docs/results/coupling.json docs/results/coupling_R2.json] \\
        [--series docs/timestep/fullsize_series.txt]

Prints a Markdown table: rho_a (mean ± standard error over the window's taps), the
height, grains per lattice row over the window, and the first tap whose rows held more
than 69.25 grains on average (a 70th grain in a quarter of the rows); then per dt the
mean and the spread over its realisations, and each larger dt's rho_a in units of the
6e-6 realisations' spread.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from tapcell.dem.runfolder import RunFolder, Window, read_cell
from tapcell.dem.windows import measure, window_rows

REFERENCE_DT = 6e-6
SEVENTIETH = 69.25       # grains per row above which a 70th grain sits in >= 1/4 of the rows


def run_dt(folder: Path) -> float:
    for line in (folder / "screen.txt").read_text(errors="replace").splitlines():
        if line.startswith("fix tap: dt "):
            return float(line.split()[3])
    raise SystemExit(f"{folder}/screen.txt: no 'fix tap: dt' line")


def write_series(path: Path, runs, end: int) -> None:
    """Per tap 0..end: rho_a and grains per row of each run (a table that travels
    without the runs' dumps)."""
    columns, names = [], []
    for folder in runs:
        series = RunFolder(folder).series(end)
        label = f"dt{run_dt(folder):g}_seed{int(read_cell(folder)['seed'])}"
        columns += [series.rho_a["cell"], series.row_grains["cell"]]
        names += [f"rho_a[{label}]", f"rows[{label}]"]
    lines = ["# Per tap: rho_a and grains per lattice row (tapcell.dem.runfolder.RunFolder.series)",
             "# of the runs " + " ".join(map(str, runs)),
             "tap " + " ".join(names)]
    lines += [f"{t} " + " ".join(f"{c[t]:.6f}" for c in columns) for t in range(end + 1)]
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--S", type=int, default=100)
    parser.add_argument("--window", type=int, default=10)
    parser.add_argument("--reference", type=Path, nargs="*",
                        default=[Path("docs/results/coupling.json"),
                                 Path("docs/results/coupling_R2.json")])
    parser.add_argument("--series", type=Path,
                        help="also write every run's rho_a and grains per row per tap here")
    args = parser.parse_args()
    if args.series:
        write_series(args.series, args.runs, args.S)
    rows = []      # (name, dt, seed, rho_a, err, height, grains, first tap over 69.25)
    for folder in args.runs:
        run, window = RunFolder(folder), Window(args.S, args.window)
        m = measure(run, window)
        grains = window_rows(run.series(args.S), window).grains["cell"]
        over = series.row_tap[series.row_grains["cell"] > SEVENTIETH]
        rows.append((str(folder), run_dt(folder), int(read_cell(folder)["seed"]),
                     float(m.rho[0]), float(m.rho_err[0]), m.height, grains,
                     int(over[0]) if len(over) else None))
    for path in args.reference:
        data = json.loads(path.read_text())
        window = data["windows"][str(args.S)]
        pure = window["pure"]["2"]
        grains = window.get("row_grains", {}).get("pure_0.3", {}).get("grains", {}).get("cell")
        rows.append((path.name, REFERENCE_DT, None, pure["rho"][0], pure["rho_err"][0],
                     pure.get("height"), grains, None))
    lines = [f"Pure delta = 0.3, 6003 grains, taps {args.S - args.window + 1}..{args.S} "
             "(± standard error over those taps).", "",
             "| run | dt (s) | seed | rho_a | height (d_p) | grains per row | first tap > "
             f"{SEVENTIETH} per row |", "|---|---|---|---|---|---|---|"]
    for name, dt, seed, rho, err, height, grains, first in rows:
        lines.append(f"| {name} | {dt:g} | {seed or '-'} | {rho:.4f} ± {err:.4f} | "
                     f"{'-' if height is None else f'{height:.3f}'} | "
                     f"{'-' if grains is None else f'{grains:.2f}'} | "
                     f"{'-' if first is None else first} |")
    by_dt = {}
    for _, dt, _, rho, *_ in rows:
        by_dt.setdefault(dt, []).append(rho)
    reference = np.array(by_dt[REFERENCE_DT])
    spread = reference.std(ddof=1) if len(reference) > 1 else float("nan")
    lines += ["", f"| dt (s) | realisations | mean rho_a | spread (sd) | (mean - "
              f"mean at {REFERENCE_DT:g}) / sd at {REFERENCE_DT:g} |", "|---|---|---|---|---|"]
    for dt in sorted(by_dt):
        values = np.array(by_dt[dt])
        sd = values.std(ddof=1) if len(values) > 1 else float("nan")
        lines.append(f"| {dt:g} | {len(values)} | {values.mean():.4f} | "
                     f"{'-' if np.isnan(sd) else f'{sd:.4f}'} | "
                     f"{(values.mean() - reference.mean()) / spread:+.2f} |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
