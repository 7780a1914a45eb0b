"""The paper's two fillings at one protocol (docs/protocol/README.md, "The other
filling"): rho_a of every tap of the ordered stripes' runs (the paper's method ii) beside
those of the random-y filling (method i) at the same tap, friction and contact, to show
from which side each approaches its plateau.

    pairs = filling_pairs(scan_result(roots))          # [("decks", "decks_stripes")]
    runs = find_runs(roots)
    series = filling_series(runs, pairs)
    plot_fillings(series, "docs/protocol/rho_a_fillings.png")
    fillings_lines(runs, series)                       # their table, docs/protocol/fillings.md
    python -m tapcell.pipeline.protocol_fillings RUN_FOLDER    # does the crystal move?

(scan_result and find_runs: tapcell.pipeline.protocol_scan, which builds the page with
these.)  The last reads a live run's jammed.dump (a carry keeps no dump): lattice_drift.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..dem.dump import read_jammed_states
from ..dem.runfolder import RunFolder
from ..files import save_figure
from ..theory.calibrate import paper_dem_values
from .plots import pyplot


def is_random_filling(protocol: dict) -> bool:
    """A protocol (an entry of the scan's JSON) of the random-y filling: its runs record
    fill random, or no fill (the deck's default, random)."""
    return (protocol.get("variables") or {}).get("fill") in (None, "random")


def filling_pairs(result: dict) -> list[tuple[str, str]]:
    """(random, ordered) protocol names of the scan's JSON: each protocol of another
    filling than the random one beside the random-filling protocol of the same physics
    (every other protocol variable equal where both runs record it: a run without one
    had the deck's default).  An ordered protocol without its random one is left out."""
    protocols = result["protocols"]
    of_random = {name for name, p in protocols.items() if is_random_filling(p)}
    pairs = []
    for ordered in sorted(set(protocols) - of_random):
        mine = protocols[ordered]["variables"]
        same = [name for name in sorted(of_random)
                if all(mine[k] == v for k, v in protocols[name]["variables"].items()
                        if k != "fill" and v is not None and mine.get(k) is not None)]
        if same:
            pairs.append((same[0], ordered))
    return pairs


def filling_series(runs: dict, pairs, cells=("pure_0.2", "pure_0.3")) -> dict:
    """{cell: {protocol: [(taps, rho_a) of each realisation]}} for the protocols of
    pairs, every tap of each run from tap 0 (the settled filling).  runs: {(protocol,
    cell): [run folders]}, as protocol_scan.find_runs gives them."""
    out = {}
    for cell in cells:
        for name in dict.fromkeys(n for pair in pairs for n in pair):
            for folder in runs.get((name, cell), []):
                run = RunFolder.of(folder)
                series = run.series(run.taps_done)
                out.setdefault(cell, {}).setdefault(name, []).append(
                    (np.asarray(series.tap, dtype=int),
                     np.asarray(series.rho_a["cell"], dtype=float)))
    return out


def fillings_lines(runs: dict, series: dict) -> list[str]:
    """A Markdown table of filling_series(runs, ...), a row per realisation: its run
    folder, taps, rho_a at tap 0, its lowest and highest, and the mean of its last 10
    taps (fewer where it has fewer)."""
    lines = ["| cell | protocol | run | taps | rho_a at tap 0 | lowest | highest | "
             "last 10 taps |", "|---|---|---|---|---|---|---|---|"]
    for cell, by_name in series.items():
        for name, realisations in by_name.items():
            # filling_series took the folders in this order, one realisation each
            for folder, (taps, rho) in zip(runs[(name, cell)], realisations):
                lines.append(f"| {cell} | `{name}` | {Path(folder).name} | {taps.max()} | "
                             f"{rho[0]:.3f} | {rho.min():.3f} | {rho.max():.3f} | "
                             f"{rho[-10:].mean():.3f} |")
    return lines


def plot_fillings(series: dict, path) -> None:
    """fillings_figure, saved to path."""
    figure = fillings_figure(series)
    save_figure(figure, path)
    pyplot().close(figure)


def fillings_figure(series: dict):
    """rho_a against the tap (linear axis: the approach from each side), one panel per
    width: each realisation of each protocol as a line of the protocol's colour, the
    paper's published values of the random filling up to the last tap as stars."""
    plt = pyplot()
    cells = sorted(series)
    paper = paper_dem_values()
    fig, axes = plt.subplots(1, len(cells), figsize=(5.2 * len(cells), 3.8), dpi=120,
                             squeeze=False, sharey=True)
    names = sorted({n for by_name in series.values() for n in by_name})
    for ax, cell in zip(axes[0], cells):
        longest = 0
        for k, name in enumerate(names):
            for i, (taps, rho) in enumerate(series[cell].get(name, [])):
                ax.plot(taps, rho, "-", color=f"C{k % 10}", lw=0.8, alpha=0.8,
                        label=f"{name} (R = {len(series[cell][name])})" if i == 0 else None)
                longest = max(longest, int(taps.max()))
        delta = cell.split("_", 1)[1]
        shown = [S for S in sorted(paper.get(delta, {})) if S <= longest]
        ax.plot(shown, [paper[delta][S][1] for S in shown], "*", color="k", ms=11,
                label="paper (random y)", zorder=5)
        ax.set_xlabel("tap")
        ax.set_title(rf"pure $\delta$ = {delta}", fontsize=10)
        ax.legend(fontsize=7, frameon=False)
    axes[0][0].set_ylabel(r"$\rho_a$ of the jammed state")
    fig.tight_layout()
    return fig


def lattice_drift(states) -> list[dict]:
    """Each jammed state against the first, grains matched by id: the largest
    displacement of a grain in x (the shorter way round the periodic box) and in z, in
    d_p (twice the mean radius), and how many grains sit on the other wall (a grain's
    wall: the side of the first state's mid-plane in y its centre is on)."""
    first = states[0]
    order0 = np.argsort(first.ids)
    x0, y0, z0 = first.positions[order0].T
    dp = 2.0 * float(np.mean(first.radii))
    length = float(first.box_hi[0] - first.box_lo[0])
    mid = 0.5 * (y0.min() + y0.max())
    out = []
    for state in states:
        order = np.argsort(state.ids)
        if not np.array_equal(state.ids[order], first.ids[order0]):
            raise ValueError(f"step {state.step}: not the grains of step {first.step}")
        x, y, z = state.positions[order].T
        dx = (x - x0 + 0.5 * length) % length - 0.5 * length
        out.append({"step": state.step, "dx_max_dp": float(np.abs(dx).max() / dp),
                    "dz_max_dp": float(np.abs(z - z0).max() / dp),
                    "other_wall": int(((y > mid) != (y0 > mid)).sum())})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m tapcell.pipeline.protocol_fillings",
        description="How far the grains of a run's jammed states moved from its first "
                    "(lattice_drift of the run folder's jammed.dump)")
    parser.add_argument("run", help="a run folder with its jammed.dump")
    args = parser.parse_args(argv)
    dump = Path(args.run) / "jammed.dump"
    if not dump.is_file():
        parser.error(f"{args.run}: no jammed.dump (a carry keeps none: use the live run)")
    try:
        drift = lattice_drift(read_jammed_states(dump))
    except ValueError as err:
        parser.error(f"{dump}: {err}")
    for k, row in enumerate(drift):
        print(f"state {k} (step {row['step']}): max |dx| {row['dx_max_dp']:.2e} d_p, "
              f"max |dz| {row['dz_max_dp']:.2e} d_p, on the other wall {row['other_wall']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
