"""The protocol scan (docs/protocol/README.md): the decks' tap, friction and restitution
varied at full size, each protocol's rho_a against S beside the paper's pure triples,
its wall switches and steps per tap by phase, and the choice by a rule written first.

A protocol is the physics a run's cell.txt records (PROTOCOL_VARIABLES): runs of one
protocol are averaged, runs of two are never.  The runs are read from their carries
(runs/protocol_scan/NAME/CELL/seedP, and the decks' own runs in runs/paper_study) or
from live run folders; `scan_result` gives the JSON the page shows, `plot_scan` its
figure (the random filling's protocols; protocol_fillings draws the other filling),
`choose` the rule's choice and `widened` the rule taken to the longest runs beside it.

    python -m tapcell.pipeline.protocol_scan --out docs/protocol
    python -m tapcell.pipeline.protocol_scan --impact --out docs/protocol   # impact check
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import yaml

from ..dem.runfolder import RunFolder, RunFolderError, Window, read_cell
from ..dem.taptable import summarize_taps
from ..files import save_figure, strict_json, write_text_atomic
from ..stats import mean_and_error
from ..theory.calibrate import paper_dem_values
from .protocol_fillings import (filling_pairs, filling_series, fillings_lines,
                                is_random_filling, plot_fillings)
from .protocol_impact import impact_checks, impact_lines, scan_configs
from .plots import pyplot

#: cell.txt words that make a protocol (the tap, the contact and the jam test)
PROTOCOL_VARIABLES = ("energy", "gravity", "friction", "restitution", "youngs", "poisson",
                      "dt", "tangential_damping", "threshold", "hold_time", "sample_time",
                      "fill")
WINDOW = 10                       # rho_a at S: the mean over taps S-9..S of a realisation
ENDS = (50, 100, 300, 600)
TARGET = 100                      # every protocol of the scan runs to S = 100 ...
MIN_REALISATIONS = 2              # ... with at least two realisations of each width
#: written before any scan result was looked at (docs/protocol/README.md, "The rule")
RULE = ("the smallest rms over the paper's published pure triples (delta 0.2 and 0.3 at "
        "S = 100, 300, 600; data/paper_dem_triples.txt) of the mean rho_a over "
        "realisations, over the S every candidate reaches; a protocol within the combined "
        "standard error of the best counts as equal, and of equals the one with the fewest "
        "steps per tap is chosen")


def tap_phases(cell: dict, steps) -> dict:
    """Steps of each tap by phase, as fix tap runs it: the ballistic flight (jam test
    off, ceil(2 sqrt(2 E d_p / g) / dt) steps), the settling up to the first quiet
    sample of the final quiet spell, and that spell (the hold: hold steps rounded up to
    whole samples, plus the recording step).  Tap 0, the settled filling, has no flight.
    steps: the table's steps per tap, tap 0 first."""
    steps = np.asarray(steps, dtype=float)
    dt, g, dp = cell["dt"], cell["gravity"], cell["dp"]
    flight = math.ceil(2.0 * math.sqrt(2.0 * cell["energy"] * dp / g) / dt - 1e-9)
    every = _steps_in(cell["sample_time"], dt)
    hold = every * math.ceil((_steps_in(cell["hold_time"], dt) - 1) / every) + 1
    flights = np.full(len(steps), float(flight))
    flights[0] = 0.0
    holds = np.full(len(steps), float(hold))
    return {"flight": flights, "settle": steps - flights - holds, "hold": holds}


def _steps_in(seconds: float, dt: float) -> int:
    """fix tap's steps_in: the nearest integer when the quotient is one up to rounding,
    else rounded up; at least 1."""
    quotient = seconds / dt
    nearest = round(quotient)
    steps = nearest if abs(quotient - nearest) <= 1e-9 * max(1.0, quotient) else math.ceil(quotient)
    return max(1, int(steps))


def protocol_of(cell: dict) -> dict:
    """The protocol variables of a cell.txt (missing ones are the deck's defaults,
    which a run without them had: None here)."""
    return {k: cell.get(k) for k in PROTOCOL_VARIABLES}


def run_summary(run) -> dict:
    """One realisation: rho_a at each reached S of ENDS, the wall switches per tap over
    each window (NaN where the carry has none), the steps per tap by phase and the
    wall-clock seconds per tap, both over taps 1..done."""
    folder = RunFolder.of(run)
    cell, table = folder.cell, folder.table
    done = folder.taps_done
    series = folder.series(done)
    rho = series.rho_a["cell"] if "cell" in series.rho_a else None
    if rho is None:
        raise RunFolderError(f"{folder}: the scan is of pure cells")
    taps = np.asarray(series.tap, dtype=int)
    switched = np.asarray(series.columns.get("switched", np.full(len(series.row_tap), np.nan)))
    out = {"taps": done, "rho_a": {}, "wall_switches_per_tap": {}}
    for S in ENDS:
        if S > done:
            continue
        window = Window(S, WINDOW)
        out["rho_a"][str(S)] = float(rho[window.contains(taps)].mean())
        values = switched[window.contains(np.asarray(series.row_tap, dtype=int))]
        out["wall_switches_per_tap"][str(S)] = (float(np.mean(values))
                                                if np.isfinite(values).all() else None)
    phases = tap_phases(cell, table["steps"])
    tapped = table["tap"] >= 1
    out["steps_per_tap"] = {k: float(v[tapped].mean()) for k, v in phases.items()}
    out["steps_per_tap"]["total"] = float(table["steps"][tapped].mean())
    # a tap (or the settling, tap 0) that reached max_time before its quiet spell:
    # recorded, but not jammed
    out["unjammed_taps"] = summarize_taps(table)["not_jammed"]
    # one rank: the wall-clock seconds of a tap are its core-seconds
    out["core_seconds_per_tap"] = float(table["wall"][tapped].mean())
    return out


def find_runs(roots) -> dict:
    """{(protocol name, cell name): [run folders]} of every run folder or carry under the
    roots, {NAME: root}: root/NAME-or-CELL/.../seedP with a taps.txt and a cell.txt."""
    runs = {}
    for name, root in roots.items():
        for table in sorted(Path(root).glob("**/seed*/taps.txt")):
            folder = table.parent
            if any(part.startswith(".") for part in folder.parts):
                continue          # a carry being written or set aside
            runs.setdefault((name, folder.parent.name), []).append(folder)
    return runs


def scan_result(roots, cells=("pure_0.2", "pure_0.3"), chosen=None) -> dict:
    """The scan's JSON (docs/protocol/scan.json): per protocol its variables and per cell
    its realisations; a protocol whose runs differ in a protocol variable is an error
    naming the two runs."""
    protocols = {}
    for (name, cell_name), folders in sorted(find_runs(roots).items()):
        if cell_name not in cells:
            continue
        entry = protocols.setdefault(name, {"cells": {}})
        for folder in folders:
            variables = protocol_of(read_cell(folder))
            if "variables" not in entry:
                entry["variables"], entry["first"] = variables, folder
            elif variables != entry["variables"]:
                differ = [k for k in variables if variables[k] != entry["variables"][k]]
                raise ValueError(f"protocol {name}: {folder} differs from {entry['first']} "
                                 f"in {', '.join(differ)}: not one protocol")
            summary = run_summary(folder)
            seed = int(read_cell(folder)["seed"])
            c = entry["cells"].setdefault(cell_name, {"seeds": [], "runs": []})
            c["seeds"].append(seed)
            c["runs"].append(summary)
    out = {"rule": RULE, "chosen": chosen, "window": WINDOW, "protocols": {}}
    for name, entry in protocols.items():
        v = entry["variables"]
        p = {"lift": "kick", "flight_dp": v["energy"], "gravity_g": _in_g(v["gravity"]),
             "friction": v["friction"], "restitution": v["restitution"],
             "youngs": v["youngs"], "dt": v["dt"], "variables": v, "cells": {}}
        for cell_name, c in entry["cells"].items():
            runs = c["runs"]
            ends = sorted({S for r in runs for S in r["rho_a"]}, key=int)
            p["cells"][cell_name] = {
                "seeds": c["seeds"], "taps": [r["taps"] for r in runs],
                "rho_a": {S: [r["rho_a"][S] for r in runs if S in r["rho_a"]] for S in ends},
                "wall_switches_per_tap": {S: [r["wall_switches_per_tap"][S] for r in runs
                                              if S in r["wall_switches_per_tap"]]
                                          for S in ends},
                "steps_per_tap": {k: float(np.mean([r["steps_per_tap"][k] for r in runs]))
                                  for k in ("flight", "settle", "hold", "total")},
                "core_seconds_per_tap": float(np.mean([r["core_seconds_per_tap"]
                                                        for r in runs])),
                "unjammed_taps": [r["unjammed_taps"] for r in runs]}
        out["protocols"][name] = p
    return out


def _in_g(gravity) -> float | None:
    return None if gravity is None else round(float(gravity) / 9.81, 6)


def rms_to_paper(protocol: dict, ends=None) -> tuple[float, float, list]:
    """(rms of mean rho_a - paper, its standard error, the (delta, S) compared) over the
    paper's pure triples that the protocol's runs reach (ends: only these S)."""
    paper = paper_dem_values()
    diffs, errs, used = [], [], []
    for cell_name, c in protocol["cells"].items():
        delta = cell_name.split("_", 1)[1]
        for S, values in c["rho_a"].items():
            if int(S) not in paper.get(delta, {}) or (ends and int(S) not in ends):
                continue
            mean, err = mean_and_error(values)
            diffs.append(float(mean) - paper[delta][int(S)][1])
            errs.append(float(err) if np.isfinite(err) else np.nan)
            used.append((delta, int(S)))
    if not diffs:
        return math.nan, math.nan, used
    d, e = np.array(diffs), np.array(errs)
    rms = float(np.sqrt(np.mean(d**2)))
    # error of the rms from the errors of its terms (linearised)
    err = float(np.sqrt(np.nansum((d * e) ** 2)) / (len(d) * rms)) if rms > 0 else math.nan
    return rms, err, used


def realisations(protocol: dict, cell: str, S: int) -> int:
    """How many realisations of the protocol's cell have rho_a at S."""
    return len(protocol["cells"].get(cell, {}).get("rho_a", {}).get(str(S), []))


def reached_ends(result: dict) -> dict[str, set[int]]:
    """{candidate: the S of the paper's triples it reaches with MIN_REALISATIONS in each
    of the scan's cells (those of every candidate)}."""
    protocols = {n: p for n, p in result["protocols"].items() if is_candidate(p)}
    cells = sorted({c for p in protocols.values() for c in p["cells"]})
    paper_S = sorted({S for triples in paper_dem_values().values() for S in triples})
    return {name: {S for S in paper_S
                   if all(realisations(p, c, S) >= MIN_REALISATIONS for c in cells)}
            for name, p in protocols.items()}


def rule_ends(result: dict) -> tuple[list[int], dict]:
    """The S of the rule: those of the paper's triples that every protocol reaches with
    MIN_REALISATIONS in each of the scan's cells, and {name: why} of the protocols that
    have not reached TARGET so (the rule waits for them)."""
    protocols = {n: p for n, p in result["protocols"].items() if is_candidate(p)}
    cells = sorted({c for p in protocols.values() for c in p["cells"]})
    reached = reached_ends(result)
    pending = {}
    for name, p in protocols.items():
        if TARGET not in reached[name]:
            short = [f"{c} R = {realisations(p, c, TARGET)}" for c in cells
                     if realisations(p, c, TARGET) < MIN_REALISATIONS]
            pending[name] = (f"short of {MIN_REALISATIONS} realisations at S = {TARGET}: "
                             + ", ".join(short))
    complete = [reached[n] for n in protocols if n not in pending]
    ends = sorted(set.intersection(*complete)) if complete else []
    return ends, pending


def is_candidate(protocol: dict) -> bool:
    """A protocol the rule compares: one of the random-y filling (the other filling,
    the paper's ordered stripes, is run at the chosen protocol, not chosen between)."""
    return is_random_filling(protocol)


def candidates_of(configs, decks=None) -> list[str]:
    """The scan's protocols: the decks, and the carry folder of each study config in
    configs of the random filling (a config that takes a protocol on to more taps shares
    its folder; one whose carry is the decks' folder, decks, is the decks)."""
    names = {"decks"}
    for config, text in scan_configs(configs):
        carry = text.get("carry")
        if not carry:
            raise ValueError(f"{config}: no carry folder (the scan's protocols are carried)")
        if (text.get("deck") or {}).get("fill", "random") != "random":
            continue
        same = decks is not None and Path(carry).resolve() == Path(decks).resolve()
        names.add("decks" if same else Path(carry).name)
    return sorted(names)


def choose(result: dict, candidates=()) -> dict:
    """The RULE applied: per protocol its rms and error over rule_ends' S, the protocols
    equal to the best, the leading one among those complete, and `chosen`, that one once
    no protocol is pending (None before).  candidates: the protocols the scan runs; one
    without runs yet is pending too."""
    ends, pending = rule_ends(result)
    pending.update({name: "no runs carried yet" for name in candidates
                    if name not in result["protocols"]})
    scores = {name: rms_to_paper(p, ends) for name, p in result["protocols"].items()
              if name not in pending and is_candidate(p)}
    scores = {k: v for k, v in scores.items() if math.isfinite(v[0])}
    out = {"ends": ends, "pending": pending, "scores": {}, "equal_to_best": [],
           "leading": None, "chosen": None}
    if not scores:
        return out
    best = min(scores, key=lambda k: scores[k][0])
    b_rms, b_err, _ = scores[best]
    equal = [k for k, (rms, err, _) in scores.items()
             if rms - b_rms <= math.hypot(np.nan_to_num(err), np.nan_to_num(b_err))]
    cost = {k: np.mean([c["steps_per_tap"]["total"]
                        for c in result["protocols"][k]["cells"].values()]) for k in equal}
    leading = min(cost, key=cost.get)
    out.update(scores=_scores_json(scores), equal_to_best=equal, leading=leading,
               chosen=None if pending else leading)
    return out


def widened(result: dict) -> dict:
    """The rule widened to the longest runs, beside the choice (never instead of it):
    `longest`, the largest S of the paper's triples that at least two candidates reach
    (reached_ends) beyond the rule's S, or None; `ends`, the S all of those reach; their
    `scores` over these S (as choose gives them) and the `best` of them."""
    reached = reached_ends(result)
    rule = rule_ends(result)[0]
    beyond = sorted({S for ends in reached.values() for S in ends
                     if S > max(rule, default=0)
                     and sum(S in e for e in reached.values()) >= 2})
    out = {"longest": None, "ends": [], "scores": {}, "best": None}
    if not beyond:
        return out
    longest = beyond[-1]
    names = sorted(n for n, ends in reached.items() if longest in ends)
    ends = sorted(set.intersection(*(reached[n] for n in names)))
    scores = {n: rms_to_paper(result["protocols"][n], ends) for n in names}
    out.update(longest=longest, ends=ends, scores=_scores_json(scores),
               best=min(scores, key=lambda n: scores[n][0]))
    return out


def _scores_json(scores: dict) -> dict:
    """{name: rms_to_paper's (rms, error, compared)} as scan.json gives them."""
    return {name: {"rms": rms, "rms_err": err, "compared": compared}
            for name, (rms, err, compared) in scores.items()}


def plot_scan(result: dict, path) -> None:
    """scan_figure, saved to path."""
    figure = scan_figure(result)
    save_figure(figure, path)
    pyplot().close(figure)


def scan_figure(result: dict):
    """rho_a against S (log axis) for every protocol of the random filling, one panel
    per width: the mean over realisations with a band of +- one standard error, each
    realisation as a dot, the paper's published triples as stars.  The other fillings
    start at rho_a = 1 and have a figure of their own (protocol_fillings)."""
    plt = pyplot()
    protocols = {name: p for name, p in result["protocols"].items() if is_random_filling(p)}
    cells = sorted({c for p in protocols.values() for c in p["cells"]})
    paper = paper_dem_values()
    fig, axes = plt.subplots(1, len(cells), figsize=(5.2 * len(cells) + 1.5, 4), dpi=120,
                             squeeze=False, sharey=True)
    for ax, cell_name in zip(axes[0], cells):
        for k, (name, p) in enumerate(sorted(protocols.items())):
            c = p["cells"].get(cell_name)
            if not c:
                continue
            S = np.array([int(s) for s in c["rho_a"]])
            stats = [mean_and_error(v) for v in c["rho_a"].values()]
            mean = np.array([float(m) for m, _ in stats])
            err = np.nan_to_num(np.array([float(e) for _, e in stats]))
            colour = f"C{k % 10}"
            ax.plot(S, mean, "o-", color=colour, label=name, ms=4)
            ax.fill_between(S, mean - err, mean + err, color=colour, alpha=0.2, lw=0)
            for s, values in zip(S, c["rho_a"].values()):
                ax.plot([s] * len(values), values, ".", color=colour, ms=3, alpha=0.6)
        delta = cell_name.split("_", 1)[1]
        if delta in paper:
            ps = sorted(paper[delta])
            ax.plot(ps, [paper[delta][s][1] for s in ps], "*", color="k", ms=12,
                    label="paper", zorder=5)
        ax.set_xscale("log")
        ax.set_xticks(ENDS, [str(s) for s in ENDS])
        ax.minorticks_off()
        ax.set_xlabel("taps S")
        ax.set_title(rf"pure $\delta$ = {delta}: $\rho_a$ over taps S-9..S", fontsize=10)
    axes[0][0].set_ylabel(r"$\rho_a$")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(dict(zip(labels, handles)).values(), dict(zip(labels, handles)).keys(),
               loc="center right", fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0, 1 - 1.5 / (5.2 * len(cells) + 1.5), 1))
    return fig


def _cost_lines(result: dict) -> list[str]:
    lines = ["| protocol | cell | R | taps | steps per tap: flight | settle | hold | total | "
             "core-s per tap | wall switches per tap (S = 100) | "
             "states not jammed (tap 0 included) |", "|---" * 11 + "|"]
    for name, p in sorted(result["protocols"].items()):
        for cell_name, c in sorted(p["cells"].items()):
            s = c["steps_per_tap"]
            sw = [v for v in c["wall_switches_per_tap"].get("100", []) if v is not None]
            lines.append(f"| {name} | {cell_name} | {len(c['seeds'])} | "
                         f"{', '.join(map(str, c['taps']))} | {s['flight']:.0f} | "
                         f"{s['settle']:.0f} | {s['hold']:.0f} | {s['total']:.0f} | "
                         f"{c['core_seconds_per_tap']:.1f} | "
                         f"{', '.join(f'{v:.0f}' for v in sw) or '—'} | "
                         f"{', '.join(map(str, c['unjammed_taps']))} |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tapcell.pipeline.protocol_scan",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--scan", default="runs/protocol_scan",
                        help="folder of the protocols' carries (one folder each)")
    parser.add_argument("--decks", default="runs/paper_study",
                        help="the decks' own runs (the paper study's carries)")
    parser.add_argument("--out", default="docs/protocol", help="where scan.json, the "
                        "figures and the cost and fillings tables go")
    parser.add_argument("--impact", action="store_true",
                        help="the impact check at every protocol instead (tapcell impact; "
                             "impact.json and impact.md in --out)")
    parser.add_argument("--configs", default="workflow/config/protocol_scan",
                        help="the scan's study configs (one per protocol)")
    parser.add_argument("--impact-dir", default="out/protocol_impact",
                        help="with --impact: the impact runs' folder")
    parser.add_argument("--lmp", default="lmp", help="with --impact: the lmp to run")
    args = parser.parse_args(argv)
    out = Path(args.out)
    if not Path(args.configs).is_dir():
        parser.error(f"--configs: no folder {args.configs}")
    if args.impact:
        try:
            checks = impact_checks(Path(args.configs), Path(args.impact_dir), lmp=args.lmp)
        except yaml.YAMLError as err:
            parser.error(f"--configs: {err}")
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "impact.json", strict_json(checks) + "\n")
        write_text_atomic(out / "impact.md", "\n".join(impact_lines(checks)) + "\n")
        return 0
    roots = {"decks": args.decks}
    roots.update({p.name: p for p in sorted(Path(args.scan).iterdir()) if p.is_dir()})
    result = scan_result(roots)
    try:
        candidates = candidates_of(args.configs, args.decks)
    except (ValueError, yaml.YAMLError) as err:
        parser.error(f"--configs: {err}")
    result["choice"] = choose(result, candidates)
    result["chosen"] = result["choice"]["chosen"]
    result["widened"] = widened(result)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "scan.json", strict_json(result) + "\n")
    plot_scan(result, out / "rho_a_S.png")
    pairs = filling_pairs(result)
    if pairs:
        runs = find_runs(roots)
        series = filling_series(runs, pairs)           # read once, for figure and table
        plot_fillings(series, out / "rho_a_fillings.png")
        write_text_atomic(out / "fillings.md", "\n".join(fillings_lines(runs, series)) + "\n")
    write_text_atomic(out / "cost.md", "\n".join(_cost_lines(result)) + "\n")
    print(f"protocol scan: {len(result['protocols'])} protocols -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
