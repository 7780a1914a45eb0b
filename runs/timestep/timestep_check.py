#!/usr/bin/env python3
"""The full-size check of a timestep: one pure delta = 0.3 cell of 6003 grains tapped to
S at the new dt, against the S-window of the pure delta = 0.3 cells of the coupling
experiment's realisations (made at dt = 6e-6 s; docs/results/coupling*.json).

    tapcell dem --cell pure_0.3 --dir out/dtcheck/pure_0.3_dt2e-05 --taps 100 \\
        --grains 6000 --var dt 2e-5
    python3 runs/timestep/timestep_check.py out/dtcheck/pure_0.3_dt2e-05 [--S 100] \\
        [--reference docs/results/coupling.json docs/results/coupling_R2.json]

Prints a Markdown table (rho_i over the last --window taps before S, mean ± standard
error over those taps, and grains per row), the run's steps per tap and its dt.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from tapcell.dem.runfolder import RunFolder, Window
from tapcell.dem.windows import measure, window_rows

GROUPS = "abcde"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--S", type=int, default=100)
    parser.add_argument("--window", type=int, default=10)
    parser.add_argument("--reference", type=Path, nargs="+",
                        default=[Path("docs/results/coupling.json"),
                                 Path("docs/results/coupling_R2.json")])
    args = parser.parse_args()
    run, window = RunFolder(args.run), Window(args.S, args.window)
    this = measure(run, window)
    rows = window_rows(run.series(args.S), window)
    screen = (args.run / "screen.txt").read_text()
    dt = next((w.split()[3] for w in screen.splitlines() if w.startswith("fix tap: dt ")), "?")
    from tapcell.dem.taptable import read_tap_table
    table = read_tap_table(args.run / "taps.txt")
    lifted = (table["tap"] >= 1) & (table["tap"] <= args.S)
    lines = [f"Pure delta = 0.3, {args.run}: dt {dt} s, {table['steps'][lifted].mean():.0f} "
             f"steps per tap, taps {args.S - args.window + 1}..{args.S}; ± is the standard "
             "error over those taps.", "",
             "| run | dt (s) | " + " | ".join(f"rho_{g}" for g in GROUPS)
             + " | grains per row |", "|---|---|" + "---|" * 6]

    def row(name, step, rho, err, grains):
        cells = " | ".join(f"{m:.4f} ± {e:.4f}" for m, e in zip(rho, err))
        return f"| {name} | {step} | {cells} | {grains} |"

    lines.append(row(str(args.run), dt, this.rho, this.rho_err, f"{rows.grains['cell']:.2f}"))
    for path in args.reference:
        window = json.loads(path.read_text())["windows"].get(str(args.S))
        if window is None:
            sys.exit(f"{path}: no window S = {args.S}")
        pure = window["pure"]["2"]
        grains = window.get("row_grains", {}).get("pure_0.3", {}).get("grains", {})
        lines.append(row(path.name, "6e-06", pure["rho"], pure["rho_err"],
                         f"{grains['cell']:.2f}" if "cell" in grains else "-"))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
