#!/usr/bin/env python3
"""The timestep over hundreds of taps: rho_a(S) of full-size pure delta = 0.3 cells at
dt = 6e-6 s and 2e-5 s, every 50 taps, per realisation and over realisations, and the
difference in combined standard errors (docs/timestep/long_runs.json, .md, .png).

    .venv/bin/python runs/timestep/long_runs.py [--timestep-runs out/timestep/pure_0.3_dt6e-06]
        [--out docs/timestep]

Sources: the paper study's pure 0.3 runs at 2e-5 s (runs/paper_study/pure_0.3), the
coupling experiment's two pure 0.3 cells at 6e-6 s (per-tap series in
docs/results/coupling.json and coupling_R2.json) and the 6e-6 s runs of
runs/timestep (or their live folders, --timestep-runs).  rho_a(S) is the mean over
taps S-9..S; a realisation counts at every S it has reached.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

import numpy as np

from tapcell.dem.runfolder import RunFolder, Window
from tapcell.dem.runner import checkout_commit
from tapcell.files import save_figure, write_text_atomic

REPO = Path(__file__).resolve().parents[2]
WINDOW = 10
ENDS = (50, 100, 150, 200, 250, 300)
CONTACT = ("the decks' settings: Hertz with tangential history, E = 5e6 Pa, nu = 0.45, "
           "e = 0.5, mu = 0.1, 2 mm grains of 2500 kg/m^3")


def folder_series(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    run = RunFolder(folder)
    stats = run.stats
    return stats["tap"], stats["rho"][:, 0]


def json_series(path: Path) -> tuple[np.ndarray, np.ndarray]:
    series = json.loads(path.read_text())["series"]["pure_0.3"]
    rho = series["rho_a"]
    rho = rho["cell"] if isinstance(rho, dict) else rho
    return np.asarray(series["tap"], dtype=int), np.asarray(rho, dtype=float)


def sources(timestep_runs: Path) -> dict:
    """setting -> [(label, seed, taps, rho_a per tap)]."""
    def live_or_carried(seed):
        live = timestep_runs / f"seed{seed}"
        carried = REPO / "runs/timestep/pure_0.3_dt6e-06" / f"seed{seed}"
        done = [(RunFolder(f).taps_done, f) for f in (live, carried) if (f / "taps.txt").exists()]
        return max(done)[1]
    fine = [("coupling.json", 15485863, *json_series(REPO / "docs/results/coupling.json")),
            ("coupling_R2.json", 32452843, *json_series(REPO / "docs/results/coupling_R2.json"))]
    fine += [(f"runs/timestep seed{s}", s, *folder_series(live_or_carried(s)))
             for s in (49979687, 86028121)]
    coarse = [(f"runs/paper_study seed{s}", s,
               *folder_series(REPO / "runs/paper_study/pure_0.3" / f"seed{s}"))
              for s in (15485863, 32452843, 49979687)]
    return {"dt6e-06": fine, "dt2e-05": coarse}


def at_windows(taps, rho) -> dict:
    """rho_a over taps S-9..S for every S of ENDS the series has reached."""
    out = {}
    for S in ENDS:
        window = Window(S, WINDOW)
        if taps.max() >= S:
            out[S] = float(rho[window.mask(taps)].mean())
    return out


def summary(values) -> tuple[float, float]:
    values = np.asarray(values, dtype=float)
    error = values.std(ddof=1) / np.sqrt(len(values)) if len(values) > 1 else np.nan
    return float(values.mean()), float(error)


def analyse(sourced: dict) -> dict:
    """The comparison of the realisations of sources(), read once by the caller."""
    settings, table = {}, {}
    for name, runs in sourced.items():
        per_run = [(label, seed, at_windows(taps, rho)) for label, seed, taps, rho in runs]
        settings[name] = {
            "dt": 6e-6 if name == "dt6e-06" else 2e-5, "contact": CONTACT, "grains": 6003,
            "seeds": [seed for _, seed, _ in per_run],
            "sources": [label for label, _, _ in per_run],
            "taps_done": [int(taps.max()) for _, _, taps, _ in runs],
            "rho_a": {str(S): [w[S] for _, _, w in per_run if S in w] for S in ENDS},
        }
        table[name] = {S: summary(settings[name]["rho_a"][str(S)]) for S in ENDS
                       if settings[name]["rho_a"][str(S)]}
    comparison = {}
    for S in ENDS:
        if S in table["dt6e-06"] and S in table["dt2e-05"]:
            (m1, e1), (m2, e2) = table["dt6e-06"][S], table["dt2e-05"][S]
            combined = float(np.hypot(e1, e2))     # NaN with one realisation
            comparison[str(S)] = {"difference": m1 - m2, "combined_error": combined,
                                  "in_errors": (m1 - m2) / combined if combined > 0 else None,
                                  "realisations": [len(settings["dt6e-06"]["rho_a"][str(S)]),
                                                   len(settings["dt2e-05"]["rho_a"][str(S)])]}
    return {"reference": "dt6e-06", "chosen": "dt2e-05", "window": WINDOW,
            "settings": settings, "comparison": comparison}


def strict(value):
    """NaN (no error from one realisation) as null: strict JSON."""
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list):
        return [strict(v) for v in value]
    return None if isinstance(value, float) and not np.isfinite(value) else value


def page(result: dict, sourced: dict, command: str, commit: str) -> str:
    s = result["settings"]
    lines = ["# The timestep over hundreds of taps (pure delta = 0.3, 6003 grains)", "",
             f"Command: `{command}` (commit {commit}).  `rho_a(S)`: mean over taps S-9..S "
             "of each realisation; per dt the mean over realisations ± its standard error "
             "(the spread of the realisations over sqrt(n)); the difference in units of "
             "the combined standard error sqrt(se1^2 + se2^2).", "",
             "| S | dt = 6e-6 s | n | dt = 2e-5 s | n | 6e-6 minus 2e-5 | in combined errors |",
             "|---|---|---|---|---|---|---|"]
    for S in ENDS:
        cells = []
        for name in ("dt6e-06", "dt2e-05"):
            values = s[name]["rho_a"][str(S)]
            if values:
                m, e = summary(values)
                cells += [f"{m:.4f} ± {e:.4f}" if len(values) > 1 else f"{m:.4f}",
                          str(len(values))]
            else:
                cells += ["-", "0"]
        c = result["comparison"].get(str(S))
        diff = (f"{c['difference']:+.4f} ± {c['combined_error']:.4f}", f"{c['in_errors']:+.1f}") \
            if c and c["in_errors"] is not None else ("-", "-")
        lines.append(f"| {S} | {cells[0]} | {cells[1]} | {cells[2]} | {cells[3]} | "
                     f"{diff[0]} | {diff[1]} |")
    lines += ["", "Per realisation:", "", "| dt | source | seed | taps | " +
              " | ".join(f"S = {S}" for S in ENDS) + " |",
              "|---|---|---|---|" + "---|" * len(ENDS)]
    for name in ("dt6e-06", "dt2e-05"):
        for label, seed, taps, rho in sourced[name]:
            reached = at_windows(taps, rho)
            values = [f"{reached[S]:.3f}" if S in reached else "-" for S in ENDS]
            lines.append(f"| {s[name]['dt']:g} | {label} | {seed} | {int(taps.max())} | "
                         + " | ".join(values) + " |")
    lines += ["", "![rho_a per tap](long_runs.png)", ""]
    return "\n".join(lines)


def figure(result: dict, sourced: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 7.0), height_ratios=[2, 1])
    colours = {"dt6e-06": "#1f77b4", "dt2e-05": "#d62728"}
    for name, runs in sourced.items():
        for k, (label, _, taps, rho) in enumerate(runs):
            kernel = np.ones(WINDOW) / WINDOW
            smooth = np.convolve(rho, kernel, mode="valid")
            top.plot(taps[WINDOW - 1:], smooth, color=colours[name], lw=0.9, alpha=0.8,
                     label=f"dt = {result['settings'][name]['dt']:g} s" if k == 0 else None)
    top.set_xscale("log")
    top.set_xlim(10, 320)
    top.set_ylabel("rho_a (mean of the last 10 taps)")
    top.legend(loc="upper left", fontsize=8)
    top.set_title("pure delta = 0.3, 6003 grains: each line one realisation", fontsize=9)
    S = [int(k) for k in result["comparison"]]
    diff = [result["comparison"][str(k)]["difference"] for k in S]
    err = [result["comparison"][str(k)]["combined_error"] for k in S]
    bottom.errorbar(S, diff, yerr=err, fmt="o", color="k", capsize=3)
    bottom.axhline(0, color="#999999", lw=0.8)
    bottom.set_xlabel("taps S")
    bottom.set_ylabel("rho_a(6e-6) - rho_a(2e-5)")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timestep-runs", type=Path,
                        default=REPO / "out/timestep/pure_0.3_dt6e-06")
    parser.add_argument("--out", type=Path, default=REPO / "docs/timestep")
    args = parser.parse_args()
    sourced = sources(args.timestep_runs)
    result = analyse(sourced)
    commit = checkout_commit()
    command = ".venv/bin/python runs/timestep/long_runs.py " + shlex.join(sys.argv[1:])
    result.update(command=command, commit=commit)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "long_runs.json",
                      json.dumps(strict(result), indent=1, allow_nan=False) + "\n")
    write_text_atomic(args.out / "long_runs.md", page(result, sourced, command, commit))
    figure(result, sourced, args.out / "long_runs.png")
    for S, c in result["comparison"].items():
        errors = "-" if c["in_errors"] is None else f"{c['in_errors']:+.1f}"
        print(f"S = {S}: 6e-6 minus 2e-5 = {c['difference']:+.4f} ± {c['combined_error']:.4f} "
              f"({errors} combined errors; realisations {c['realisations']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
