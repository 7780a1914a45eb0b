"""Tables and figures of the coupling experiment (tapcell experiment): a Markdown
table, the same numbers as JSON, a PNG per window like the paper's Fig. 6 (per half,
rho_i against <A_i>, the coupled DEM and the joint ensemble of every coupling), and
rho_a and grains per row per tap of all three runs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..files import save_figure, strict_json, write_text_atomic
from ..stats import nan_for_null
from ..theory.configurations import GROUPS
from ..theory.couplings import COUPLINGS
from .plots import GROUP_COLOURS, pyplot

HALF_NAMES = {"1": "narrow middle (delta1)", "2": "wide outer (delta2)"}


def _row(values, errors=None) -> str:
    if errors is None:
        return " | ".join(f"{v:.4f}" for v in values)
    return " | ".join(f"{v:.4f} ± {e:.4f}" for v, e in zip(values, errors))


def window_table(S: int, w, delta1: float, delta2: float) -> list[str]:
    pred = w.prediction
    lines = [f"### Taps {w.coupled.taps[0]}..{w.coupled.taps[1]} (S = {S})", "",
             f"Fitted compactivities: X({delta1:g}) = {pred.X1:.5g}, X({delta2:g}) = "
             f"{pred.X2:.5g}; coupled cell at their mean X = {pred.X:.5g}.", "",
             "| cell | source | " + " | ".join(f"rho_{g}" for g in GROUPS) + " |",
             "|---|---|" + "---|" * len(GROUPS)]
    for key, delta in (("1", delta1), ("2", delta2)):
        p = w.pure[key]
        lines.append(f"| pure {delta:g} | DEM | {_row(p.rho, p.rho_err)} |")
    for key in ("1", "2"):
        half = w.coupled.halves[key]
        lines.append(f"| coupled, {HALF_NAMES[key]} | DEM | {_row(half.rho, half.rho_err)} |")
        for name, res in pred.couplings.items():
            lines.append(f"| coupled, {HALF_NAMES[key]} | {name} | "
                         f"{_row(res.halves[key].rho)} |")
    t = w.triangle
    lines.append(f"| coupled, narrow, 30° triangles, top 10 layers out ({t.grains:.0f} grains) "
                 f"| DEM | {_row(t.rho, t.rho_err)} |")
    lines += ["", f"DEM top of the packing (mean highest grain centre over 1 d_p columns): "
              f"narrow {t.top['1']:.3f} ± {t.top_err['1']:.3f} d_p, wide "
              f"{t.top['2']:.3f} ± {t.top_err['2']:.3f} d_p; grains in the halves: narrow "
              f"{t.half_grains['1']:.1f}, wide {t.half_grains['2']:.1f}.  Edwards height loss to the "
              "visible free volume per half: " + ", ".join(
                  f"{name} {res.halves['1'].height_loss:.3f} | {res.halves['2'].height_loss:.3f}"
                  for name, res in pred.couplings.items()) + " d_p.", "",
              *rows_line(w.rows, delta1, delta2),
              "rms of predicted minus measured rho_i over both halves: " +
              ", ".join(f"{name} {value:.4f}" for name, value in w.scores.items()) +
              f"; best: **{w.best}**.", ""]
    d_narrow = w.coupled.halves["1"].rho[0] - w.pure["1"].rho[0]
    d_wide = w.coupled.halves["2"].rho[0] - w.pure["2"].rho[0]
    lines.append(f"DEM, coupled minus pure rho_a: narrow {d_narrow:+.4f}, wide {d_wide:+.4f} "
                 "(the paper: narrow orders more, wide less).  Per coupling, predicted "
                 "coupled minus fitted pure: " + ", ".join(
                     f"{name} narrow {res.halves['1'].rho[0] - w.pure['1'].rho[0]:+.4f} / "
                     f"wide {res.halves['2'].rho[0] - w.pure['2'].rho[0]:+.4f}"
                     for name, res in pred.couplings.items()) + ".")
    lines.append("")
    return lines


def rows_line(rows, delta1: float, delta2: float) -> list[str]:
    """Grains per lattice row of every run (rows in the order of coupling_cells)."""
    pure1, pure2, coupled = rows.values()
    L = coupled.length

    def value(r, key):
        return f"{r.grains[key]:.2f} ± {r.grains_err[key]:.2f}"
    return [f"Grains per lattice row (the Edwards count assumes N = L = {L:g}; grains on "
            f"alternating walls let a row hold more): pure {delta1:g} {value(pure1, 'cell')}, "
            f"pure {delta2:g} {value(pure2, 'cell')}; coupled narrow half "
            f"{value(coupled, '1')}, wide half {value(coupled, '2')} (of {L / 2:g} each "
            "at N = L).", ""]


def plot_window(path, S: int, w) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), dpi=120)
    for ax, key in zip(axes, ("1", "2")):
        half = w.coupled.halves[key]
        ax.errorbar(half.area, half.rho, yerr=half.rho_err, xerr=half.area_err, fmt="o",
                    color="#1f77b4", ms=6, label="coupled DEM")
        for name, res in w.prediction.couplings.items():
            marker, colour = COUPLINGS[name].style if name in COUPLINGS else ("x", "k")
            h = res.halves[key]
            ax.plot(h.mean_areas, h.rho, marker, mfc="none", color=colour, ms=7,
                    ls="--", lw=0.7, label=f"Edwards, {name}")
        for k, g in enumerate(GROUPS):
            ax.annotate(g, (half.area[k], half.rho[k]), textcoords="offset points",
                        xytext=(5, 4), color=GROUP_COLOURS[k], fontsize=9)
        ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
        ax.set_ylabel(r"$\rho_i$")
        ax.set_title(f"{HALF_NAMES[key]}, taps {w.coupled.taps[0]}..{w.coupled.taps[1]}",
                     fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"Coupled cell after S = {S} taps, X = {w.prediction.X:.4g} "
                 "(mean of the pure fits)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_series(path, series: dict, windows, window: int, delta1: float,
                delta2: float) -> None:
    """Per tap, rho_a (top), grains per row over the grains a row holds at N = L
    (middle): each pure cell (dashed) and the coupled half of the same width (solid);
    and how much higher the coupled cell's wide half stands than its narrow half
    (bottom, the paper's equal-height premise).  The averaged windows shaded; series
    in the order of coupling_cells (RunFolder.series)."""
    plt = pyplot()
    pure1, pure2, coupled = series.values()
    length = pure1.length                   # d_p: the grains of a row at N = L
    fig, axes = plt.subplots(3, 1, figsize=(8, 9.0), dpi=120, sharex=True,
                             gridspec_kw={"height_ratios": [3, 2, 2]})
    top, middle, bottom = axes
    for pure, key, delta, colour in ((pure1, "1", delta1, "#d62728"),
                                     (pure2, "2", delta2, "#1f77b4")):
        half = HALF_NAMES[key].split(" (")[0]
        top.plot(pure.tap, pure.rho_a["cell"], "--", lw=0.9, color=colour,
                 label=f"pure cell, delta = {delta:g}")
        top.plot(coupled.tap, coupled.rho_a[key], "-", lw=1.2, color=colour,
                 label=f"coupled cell, {half} half")
        middle.plot(pure.row_tap, pure.row_grains["cell"] / length, "--", lw=0.9,
                    color=colour)
        middle.plot(coupled.row_tap, coupled.row_grains[key] / (0.5 * length), "-", lw=1.2,
                    color=colour)
    bottom.plot(coupled.row_tap, np.asarray(coupled.top["2"]) - np.asarray(coupled.top["1"]),
                "-", lw=1.0, color="k")
    bottom.axhline(0.0, color="k", lw=0.5)
    bottom.set_ylabel("top wide − narrow\nhalf / $d_p$")
    for ax in axes:
        for S in windows:
            ax.axvspan(S - window + 0.5, S + 0.5, color="0.85", zorder=0)
    top.set_ylabel(r"$\rho_a$")
    top.set_title("Per tap (shaded: the averaged windows)", fontsize=10)
    top.legend(fontsize=8, ncol=2)
    middle.axhline(1.0, color="k", lw=0.5)
    middle.set_ylabel("grains per row / L")
    bottom.set_xlabel("tap")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


NOTES_HEADING = "## How these runs were made"


def kept_notes(md: Path) -> str:
    """The hand-written section of an earlier table (from NOTES_HEADING on), so that
    regenerating the table keeps how its runs were made."""
    if not md.exists():
        return ""
    text = md.read_text()
    at = text.find("\n" + NOTES_HEADING)
    return "" if at < 0 else text[at:]


def write_outputs(experiment, out_dir, command: str, commit: str, prefix="coupling") -> dict:
    """coupling_S<S>.md/.png per window, coupling_series.png and coupling.json (names
    with prefix); returns the file names."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    res = experiment.results
    files = {}
    json_path = out_dir / f"{prefix}.json"
    identity = {"dir": str(experiment.folder), "grains": experiment.grains,
                "delta1": experiment.delta1, "delta2": experiment.delta2,
                "window": experiment.window}
    kept = earlier_windows(json_path, identity, res.windows)
    series_png = out_dir / f"{prefix}_series.png"
    plot_series(series_png, res.series, sorted([*res.windows, *map(int, kept)]),
                experiment.window, experiment.delta1, experiment.delta2)
    for S, w in res.windows.items():
        png = out_dir / f"{prefix}_S{S}.png"
        plot_window(png, S, w)
        lines = [f"# Coupling experiment, S = {S}", "",
                 f"Command: `{command}`  ", f"Commit: `{commit}`  ",
                 f"Cells: {experiment.grains} grains, delta {experiment.delta1:g} | "
                 f"{experiment.delta2:g}; mean over the last {experiment.window} taps "
                 "(± standard error over those taps, treated as independent).  ",
                 f"Time: DEM {res.dem_seconds:.0f} s in this invocation "
                 f"({', '.join(f'{k} {v}' for k, v in res.actions.items()) or 'analysis only'}), "
                 f"total {res.seconds:.0f} s.", "",
                 *window_table(S, w, experiment.delta1, experiment.delta2),
                 f"![rho_i against <A_i> per half]({png.name})", "",
                 f"![rho_a and grains per row per tap]({series_png.name})", ""]
        md = out_dir / f"{prefix}_S{S}.md"
        write_text_atomic(md, "\n".join(lines) + kept_notes(md))
        files[S] = {"table": str(md), "figure": str(png), "series": str(series_png)}
    windows = {str(S): _jsonable({
                "command": command, "commit": commit,
                "pure": {k: {"rho": p.rho, "rho_err": p.rho_err, "area": p.area}
                         for k, p in w.pure.items()},
                "coupled": {k: {"rho": h.rho, "rho_err": h.rho_err, "area": h.area}
                            for k, h in w.coupled.halves.items()},
                "triangle": {"rho": w.triangle.rho, "rho_err": w.triangle.rho_err,
                             "grains": w.triangle.grains},
                "top": w.triangle.top, "top_err": w.triangle.top_err,
                "half_grains": w.triangle.half_grains,
                "row_grains": {name: {"grains": r.grains, "grains_err": r.grains_err}
                               for name, r in w.rows.items()},
                "X1": w.prediction.X1, "X2": w.prediction.X2, "X": w.prediction.X,
                "predicted": {name: {k: {"rho": r.halves[k].rho, "A": r.halves[k].mean_areas,
                                         "height_loss": r.halves[k].height_loss}
                                     for k in ("1", "2")}
                              for name, r in w.prediction.couplings.items()},
                "scores": w.scores, "best": w.best}) for S, w in res.windows.items()}
    windows.update(kept)
    data = {"command": command, "commit": commit, **identity, "dem_seconds": res.dem_seconds,
            "windows": dict(sorted(windows.items(), key=lambda item: int(item[0]))),
            "series": {name: _jsonable(ser) for name, ser in res.series.items()}}
    write_text_atomic(json_path, strict_json(data))
    return files


def earlier_windows(path: Path, identity: dict, analysed) -> dict:
    """The windows of an earlier JSON at path that this invocation did not analyse, if it
    is of the same runs (folder, grains, widths, window length): a window analysed on
    another machine, whose dump frames did not travel with the carried runs, stays."""
    try:
        old = nan_for_null(json.loads(Path(path).read_text()))
    except (OSError, ValueError):
        return {}
    if any(old.get(key) != value for key, value in identity.items()):
        return {}
    done = {str(S) for S in analysed}
    return {S: w for S, w in old.get("windows", {}).items() if S not in done}


def height_comparison(this: dict, other: dict, S: int, label: str) -> list[str]:
    """Markdown: rho_i of every cell (and half) of this experiment's JSON against
    another's at the same S, e.g. a shorter cell against the full one: the difference
    and its ratio to the combined standard error."""
    a, b = this["windows"].get(str(S)), other["windows"].get(str(S))
    if a is None or b is None:
        return [f"(no window S = {S} in both experiments)", ""]
    rows = [("pure " + str(this["delta1"]), a["pure"]["1"], b["pure"]["1"]),
            ("pure " + str(this["delta2"]), a["pure"]["2"], b["pure"]["2"]),
            ("coupled, narrow", a["coupled"]["1"], b["coupled"]["1"]),
            ("coupled, wide", a["coupled"]["2"], b["coupled"]["2"])]
    lines = [f"### Against {label} (S = {S}): this minus that, (difference / combined "
             "standard error)", "",
             "| cell | " + " | ".join(f"rho_{g}" for g in GROUPS) + " |",
             "|---|" + "---|" * len(GROUPS)]
    worst = 0.0
    for name, x, y in rows:
        cells = []
        for k in range(len(GROUPS)):
            diff = x["rho"][k] - y["rho"][k]
            err = float(np.hypot(x["rho_err"][k], y["rho_err"][k]))
            z = diff / err if err > 0 else float("nan")
            if k < 3 and np.isfinite(z):     # groups a..c: the frequent ones
                worst = max(worst, abs(z))
            cells.append(f"{diff:+.4f} ({z:+.1f})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", f"Largest |difference| / error in groups a..c: {worst:.1f}.", ""]
    return lines
