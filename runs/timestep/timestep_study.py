#!/usr/bin/env python3
"""The timestep study: does a larger `dt` change the statistics of tapped packings?

Pure `delta = 0.3` cells (the deck's defaults otherwise) tapped `--taps` times at every
`--dts` value, one run per (dt, seed), one rank each, `--jobs` runs side by side.  The jam
test is in seconds (hold_time, sample_time, max_time), so "jammed" means the same at
every dt.  The first seed of each dt also samples the largest overlaps (grain pairs,
floor and walls; `overlap_every`, a few per cent slower), so the cost per tap is taken
from the other seeds.  Runs are resumable: run the same command again.

    python3 runs/timestep/timestep_study.py [--dir out/timestep] [--grains 3036] [--taps 50] \\
        [--dts 6e-6 1e-5 1.5e-5 2e-5] [--seeds P ...] [--jobs 2] [--analyse-only] \\
        [--var NAME VALUE ...] [--carry DIR --carry-every N] [--out docs/timestep]

--var sets a deck variable of every run (a contact setting: `--var tangential_damping
off`, `--var friction 0`); --carry packs each run into DIR every N taps (tapcell carry).

Writes OUT/timestep_study.md, .json and .png: per dt, steps and core-seconds per tap,
the largest overlaps, rho_a(S) and the height with their spread over seeds, and the group
fractions over the last window, each against dt = the first of --dts.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from tapcell.dem.runfolder import RunFolder, table_statistics
from tapcell.dem.cell import Cell
from tapcell.dem.carry import pack_runs
from tapcell.dem.runner import checkout_commit, run_cell
from tapcell.dem.taptable import read_tap_table
from tapcell.files import save_figure

GROUPS = "abcde"
SEEDS = [15485863, 32452843, 49979687, 67867967]   # primes > 10000
OVERLAP_SAMPLE = 2e-5     # s between overlap samples: a tenth of the contact time or less


def run_folder(root: Path, dt: float, seed: int) -> Path:
    return root / f"dt{dt:g}_seed{seed}"


def protocol(dt: float, seed: int, grains: int, measure_overlaps: bool,
             contact: dict | None = None) -> dict:
    variables = {**(contact or {}), "dt": dt, "seed": seed, "ngrains": grains,
                 "restart_every": 1}                          # a stop loses one tap
    if measure_overlaps:
        variables["overlap_every"] = max(1, round(OVERLAP_SAMPLE / dt))
    return variables


def run_all(args) -> None:
    cell = Cell.pure(0.3)
    jobs = []
    for k, seed in enumerate(args.seeds):          # whole seeds first: a stopped study
        for dt in args.dts:                          # still compares every dt
            jobs.append((dt, seed, k == 0))

    packing = threading.Lock()      # one pack at a time into the shared carry folder

    def one(job):
        dt, seed, overlaps = job
        folder = run_folder(args.dir, dt, seed)
        name = f"dt {dt:g} seed {seed}"
        echo = lambda line: print(f"{name}: {line}", flush=True)

        def after_every(done):           # between two parts, the run's lock held
            update_overlap_max(folder)
            with packing:
                pack_runs([folder], args.carry, echo=echo, own_lock=True)

        update_overlap_max(folder)       # before a resumed part overwrites overlap.txt
        return run_cell(cell, folder, args.taps,
                        protocol(dt, seed, args.grains, overlaps, dict(args.var)),
                        ranks=1, echo=echo, decks=args.decks, every=args.carry_every,
                        after_every=after_every if args.carry else None)

    with ThreadPoolExecutor(args.jobs) as pool:
        for result in pool.map(one, jobs):
            pass


OVERLAPS = ["pair", "floor", "front", "rear"]


def update_overlap_max(folder: Path) -> None:
    """overlap_max.txt: the largest overlaps (d_p) of every part of the run so far.  The
    deck's overlap.txt holds only the current part (a resumed run starts it again), so
    this is called before and after every part; tapcell carry takes it along."""
    path, summary = folder / "overlap.txt", folder / "overlap_max.txt"
    if not path.exists():
        return
    data = np.loadtxt(path, comments="#", ndmin=2)
    if not len(data):
        return
    largest = data[:, 1:5].max(axis=0)
    if summary.exists():
        largest = np.maximum(largest, np.loadtxt(summary, ndmin=1))
    summary.write_text("# largest overlap (d_p): " + " ".join(OVERLAPS) + "\n"
                       + " ".join(f"{v:.6g}" for v in largest) + "\n")


def largest_overlaps(folder: Path) -> dict | None:
    update_overlap_max(folder)
    summary = folder / "overlap_max.txt"
    if not summary.exists():
        return None
    return dict(zip(OVERLAPS, map(float, np.loadtxt(summary, ndmin=1))))


def run_statistics(folder: Path, taps: int, window: int) -> dict:
    table = read_tap_table(folder / "taps.txt")
    stats = table_statistics(table)
    tap = stats["tap"]
    lifted = (tap >= 1) & (tap <= taps)
    if lifted.sum() < taps:
        raise SystemExit(f"{folder}: {lifted.sum()} of {taps} taps in the table")
    rho_a = np.full(taps + 1, np.nan)
    height = np.full(taps + 1, np.nan)
    rho_a[tap.astype(int)] = stats["rho"][:, 0]
    height[tap.astype(int)] = table["height"]
    last = (tap > taps - window) & (tap <= taps)
    # Grains per lattice row (69 at N = L): a row that takes a 70th grain is another state.
    series = RunFolder(folder).series(taps)
    rows = series.row_grains["cell"][(series.row_tap > taps - window) & (series.row_tap <= taps)]
    return {"rho_a": rho_a.tolist(), "height": height.tolist(),
            "grains_per_row": float(np.mean(rows)),
            "rho_last": stats["rho"][last].mean(axis=0).tolist(),
            "steps_per_tap": float(table["steps"][lifted].mean()),
            "seconds_per_tap": float(table["wall"][lifted].mean()),
            "jammed": int(table["jammed"][lifted].sum()),
            "overlaps": largest_overlaps(folder)}


def window_means(series: np.ndarray, window: int) -> tuple[list[int], np.ndarray]:
    """Per run (rows), the mean over the last `window` taps before each S = window, 2 window..."""
    ends = list(range(window, series.shape[1], window))
    return ends, np.array([[np.mean(run[end - window + 1:end + 1]) for end in ends]
                           for run in series])


def analyse(args) -> dict:
    per_dt = {}
    for dt in args.dts:
        runs = {}
        for seed in args.seeds:
            folder = run_folder(args.dir, dt, seed)
            if (folder / "taps.txt").exists():
                runs[seed] = run_statistics(folder, args.taps, args.window)
        if not runs:
            continue
        rho_a = np.array([r["rho_a"] for r in runs.values()])
        height = np.array([r["height"] for r in runs.values()])
        ends, rho_windows = window_means(rho_a, args.window)
        _, height_windows = window_means(height, args.window)
        n = len(runs)
        last = np.array([r["rho_last"] for r in runs.values()])
        timed = [r["seconds_per_tap"] for r in runs.values() if r["overlaps"] is None]
        overlaps = [r["overlaps"] for r in runs.values() if r["overlaps"]]
        per_dt[f"{dt:g}"] = {
            "dt": dt, "seeds": list(runs), "realisations": n, "S": ends,
            "rho_a": rho_windows.mean(axis=0).tolist(),
            "rho_a_spread": rho_windows.std(axis=0, ddof=1).tolist() if n > 1 else None,
            "height": height_windows.mean(axis=0).tolist(),
            "height_spread": height_windows.std(axis=0, ddof=1).tolist() if n > 1 else None,
            "rho_last": dict(zip(GROUPS, last.mean(axis=0).tolist())),
            "rho_last_spread": dict(zip(GROUPS, last.std(axis=0, ddof=1).tolist()))
            if n > 1 else None,
            "grains_per_row": [r["grains_per_row"] for r in runs.values()],
            "steps_per_tap": float(np.mean([r["steps_per_tap"] for r in runs.values()])),
            "core_seconds_per_tap": float(np.mean(timed)) if timed else None,
            "timed_runs": len(timed),
            "not_jammed": int(sum(args.taps - r["jammed"] for r in runs.values())),
            "largest_overlap": overlaps[0] if overlaps else None,
            "series": {"rho_a": rho_a.tolist(), "height": height.tolist()},
        }
    return per_dt


def in_spreads(diff, spread):
    """diff / spread; a difference where both spreads are 0 is infinitely far."""
    diff, spread = np.asarray(diff, float), np.asarray(spread, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(spread > 0, diff / spread, np.where(diff == 0, 0.0, np.inf))


def agreement(per_dt: dict, reference: str) -> dict:
    """Per dt: each window's rho_a and height and the last window's rho_i minus the
    reference's, in units of the seed-to-seed spread (the larger of the two dts')."""
    ref = per_dt[reference]
    out = {}
    for key, entry in per_dt.items():
        if key == reference or entry["realisations"] < 2 or ref["realisations"] < 2:
            continue
        worst = 0.0
        rows = {}
        for name in ("rho_a", "height"):
            diff = np.array(entry[name]) - np.array(ref[name])
            spread = np.maximum(entry[f"{name}_spread"], ref[f"{name}_spread"])
            rows[name] = in_spreads(diff, spread).tolist()
            worst = max(worst, float(np.max(np.abs(rows[name]))))
        last = {g: float(in_spreads(entry["rho_last"][g] - ref["rho_last"][g],
                                    max(entry["rho_last_spread"][g], ref["rho_last_spread"][g])))
                for g in GROUPS}
        rows["rho_last"] = last
        worst = max(worst, max(abs(v) for v in last.values()))
        rows["worst"] = worst
        out[key] = rows
    return out


def plot(path: Path, per_dt: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for key, entry in per_dt.items():
        for ax, name in zip(axes, ("rho_a", "height")):
            series = np.array(entry["series"][name])
            taps = np.arange(series.shape[1])
            mean = np.nanmean(series, axis=0)
            line, = ax.plot(taps, mean, label=f"dt {key} s ({entry['realisations']} seeds)")
            if series.shape[0] > 1:
                spread = np.nanstd(series, axis=0, ddof=1)
                ax.fill_between(taps, mean - spread, mean + spread, color=line.get_color(),
                                alpha=0.15)
    axes[0].set_ylabel(r"$\rho_a$ per tap (mean, band: spread over seeds)")
    axes[1].set_ylabel(r"height per tap ($d_p$)")
    for ax in axes:
        ax.set_xlabel("tap")
    axes[0].legend(fontsize=8)
    fig.suptitle("Timestep study: pure cell delta = 0.3")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def fmt(mean, spread):
    return f"{mean:.3f}" + (f" ± {spread:.3f}" if spread is not None else "")


def report(args, per_dt: dict, agree: dict, command: str, commit: str) -> str:
    lines = [f"# Timestep study ({args.grains} grains, pure delta = 0.3, {args.taps} taps)", "",
             f"Made by `{command}` at commit {commit}.  One rank per run, "
             f"{args.jobs} runs side by side; ± is the spread (standard deviation) over seeds.",
             "", "| dt (s) | seeds | steps per tap | core-s per tap | core-s per tap per 1000 "
             "grains | largest overlap pair / floor / front / rear (d_p) | taps not jammed |",
             "|---|---|---|---|---|---|---|"]
    for key, e in per_dt.items():
        ov = e["largest_overlap"]
        overlap = " / ".join(f"{ov[k]:.4f}" for k in ("pair", "floor", "front", "rear")) \
            if ov else "-"
        cost = e["core_seconds_per_tap"]
        costs = f"{cost:.2f} | {1000 * cost / args.grains:.2f}" if cost else "- | -"
        lines.append(f"| {key} | {e['realisations']} | {e['steps_per_tap']:.0f} | {costs} | "
                     f"{overlap} | {e['not_jammed']} |")
    ends = next(iter(per_dt.values()))["S"]
    for name, title in (("rho_a", f"`rho_a` over the last {args.window} taps before each S:"),
                        ("height", "Height (`d_p`, twice the mean grain height) over the same "
                                   "windows:")):
        lines += ["", title, "", "| dt (s) | " + " | ".join(f"S = {s}" for s in ends) + " |",
                  "|---|" + "---|" * len(ends)]
        for key, e in per_dt.items():
            spreads = e[f"{name}_spread"] or [None] * len(ends)
            lines.append(f"| {key} | " + " | ".join(fmt(m, s) for m, s in zip(e[name], spreads))
                         + " |")
    lines += ["", f"Grains per lattice row over the last window, per seed (69 at N = L):", "",
              "| dt (s) | per seed |", "|---|---|"]
    for key, e in per_dt.items():
        lines.append(f"| {key} | " + " ".join(f"{g:.2f}" for g in e["grains_per_row"]) + " |")
    lines += ["", f"Group fractions over the last window (taps {args.taps - args.window + 1}.."
              f"{args.taps}):", "", "| dt (s) | " + " | ".join(f"rho_{g}" for g in GROUPS) + " |",
              "|---|" + "---|" * 5]
    for key, e in per_dt.items():
        spread = e["rho_last_spread"] or {g: None for g in GROUPS}
        lines.append(f"| {key} | " + " | ".join(fmt(e["rho_last"][g], spread[g])
                                                for g in GROUPS) + " |")
    reference = f"{args.dts[0]:g}"
    lines += ["", f"Difference to dt = {reference} s in units of the seed-to-seed spread "
              "(the larger of the two): every window's rho_a and height and the last window's "
              "rho_i; `worst` is the largest magnitude.", "",
              "| dt (s) | rho_a | height | rho_i (last window) | worst |", "|---|---|---|---|---|"]
    for key, a in agree.items():
        lines.append(f"| {key} | " + " ".join(f"{v:+.1f}" for v in a["rho_a"]) + " | "
                     + " ".join(f"{v:+.1f}" for v in a["height"]) + " | "
                     + " ".join(f"{g} {v:+.1f}" for g, v in a["rho_last"].items()) + " | "
                     + f"{a['worst']:.1f} |")
    lines += ["", "![rho_a and height per tap](timestep_study.png)", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dir", type=Path, default=Path("out/timestep"))
    parser.add_argument("--grains", type=int, default=3036)
    parser.add_argument("--taps", type=int, default=50)
    parser.add_argument("--window", type=int, default=10)
    parser.add_argument("--dts", type=float, nargs="+", default=[6e-6, 1e-5, 1.5e-5, 2e-5])
    parser.add_argument("--seeds", type=int, nargs="+", default=SEEDS)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--decks", type=Path, default=None,
                        help="folder of tap_pure.in (default: the checkout's inputs/)")
    parser.add_argument("--var", nargs=2, action="append", default=[],
                        metavar=("NAME", "VALUE"),
                        help="a deck variable of every run: the contact setting under "
                             "study (tangential_damping off, friction 0)")
    parser.add_argument("--carry", type=Path, default=None,
                        help="carry folder the runs are packed into every --carry-every taps")
    parser.add_argument("--carry-every", type=int, default=None)
    parser.add_argument("--analyse-only", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("docs/timestep"))
    args = parser.parse_args()
    if (args.carry is None) != (args.carry_every is None):
        parser.error("--carry and --carry-every go together")
    if args.carry_every is not None and args.carry_every < 1:
        parser.error(f"--carry-every must be >= 1, got {args.carry_every}")
    if not args.analyse_only:
        run_all(args)
    per_dt = analyse(args)
    if not per_dt:
        sys.exit(f"no runs in {args.dir}")
    agree = agreement(per_dt, f"{args.dts[0]:g}") if f"{args.dts[0]:g}" in per_dt else {}
    args.out.mkdir(parents=True, exist_ok=True)
    command = shlex.join(["python3", "runs/timestep/timestep_study.py"] + sys.argv[1:])
    commit = checkout_commit()
    (args.out / "timestep_study.json").write_text(json.dumps(
        {"command": command, "commit": commit, "grains": args.grains, "taps": args.taps,
         "window": args.window, "per_dt": per_dt, "agreement": agree}, indent=1) + "\n")
    (args.out / "timestep_study.md").write_text(report(args, per_dt, agree, command, commit))
    plot(args.out / "timestep_study.png", per_dt)
    print((args.out / "timestep_study.md").read_text())


if __name__ == "__main__":
    main()
