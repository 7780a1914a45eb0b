"""The paper study's figures (Fig. 4 and Fig. 6 as the paper draws them, rho_a(S) per
cell against the paper's points, SM Fig. S3) from the result of
paper_study_analysis.analyse."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..dem.cell import Cell
from ..files import save_figure
from ..theory.configurations import GROUPS
from ..theory.couplings import COUPLINGS
from .paper_study_compare import comparisons, paper_rho_a
from .plots import GROUP_COLOURS, pyplot


def _first_window(result: dict) -> int | None:
    windows = {S for e in result["pure"].values() for S in e}
    return min(windows) if windows else None


def plot_fig4(path, result: dict, S: int | None = None) -> bool:
    """Fig. 4, one panel per width as the paper draws it: rho_i against <A_i> of the
    pure cells at S (default: the first window), the DEM with error bars, the model at
    the fitted X (x: N = L; +: the measured N)."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e]
    if not cells:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(1, len(cells), figsize=(2.7 * len(cells) + 0.6, 3.2), dpi=120,
                             squeeze=False, sharey=True)
    for ax, (delta, e) in zip(axes[0], cells):
        for k, g in enumerate(GROUPS):
            if not np.isfinite(e["area"][g]):
                continue              # a group with no grains has no <A_i>
            ax.errorbar(e["area"][g], e["rho"][g], xerr=e["area_err"][g],
                        yerr=e["rho_err"][g], fmt="o", ms=4, color=GROUP_COLOURS[k],
                        label=g)
            for key, marker in (("", "x"), ("_at_N", "+")):
                if "model_rho" + key in e:
                    ax.plot(e["model_area" + key][g], e["model_rho" + key][g], marker,
                            color=GROUP_COLOURS[k], ms=6)
        ax.set_title(f"delta = {delta} (R = {e['realisations']})", fontsize=8)
        ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
        ax.tick_params(labelsize=7)
    axes[0][0].set_ylabel(r"$\rho_i$")
    axes[0][0].legend(fontsize=7, title="group", title_fontsize=7)
    fig.suptitle(f"pure cells at S = {S}: DEM (dots) and the model at the fitted X "
                 "(x: N = L, +: the measured N)", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def plot_fig6(path, entries: dict) -> None:
    """Fig. 6 of a coupled cell, as the paper draws it: per S (rows) and half
    (columns), rho_i against <A_i>, the DEM with error bars (dots, one colour per
    group) and every coupling's prediction at its own <A_i> (open markers, one shape
    per coupling, in the group's colour)."""
    plt = pyplot()
    S_list = sorted(entries)
    fig, axes = plt.subplots(len(S_list), 2, figsize=(8, 3 * len(S_list)), dpi=110,
                             squeeze=False)
    for row, S in enumerate(S_list):
        e = entries[S]
        for col, k in enumerate(("1", "2")):
            ax = axes[row][col]
            for i, g in enumerate(GROUPS):
                area = e.get("area", {}).get(k, {}).get(g, np.nan)
                if not np.isfinite(area):
                    continue
                ax.errorbar(area, e["measured"][k][g], xerr=e["area_err"][k][g],
                            yerr=e["measured_err"][k][g], fmt="o", ms=5,
                            color=GROUP_COLOURS[i], label=f"{g} (DEM)")
            for c in e["predicted"]:
                pred = e["predicted"][c][k]
                if "area" not in pred:
                    continue              # a prediction made before the halves' areas
                marker = COUPLINGS[c].style[0] if c in COUPLINGS else "*"
                for i, g in enumerate(GROUPS):     # the group's colour, the coupling's mark
                    ax.plot(pred["area"][i], pred[g], marker, mfc="none", ms=5,
                            color=GROUP_COLOURS[i])
                ax.plot([], [], marker, mfc="none", ms=5, color="#444444", label=c)
            ax.set_title(f"S = {S}, half {k} ({'narrow' if k == '1' else 'wide'}), "
                         f"R = {e['realisations']}", fontsize=8)
            ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
            ax.set_ylabel(r"$\rho_i$")
            ax.tick_params(labelsize=7)
    axes[0][1].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def series_band(per_seed: dict, part: str) -> tuple:
    """(taps, mean, sd, count) of rho_a per tap over the realisations that reached each
    tap: a run that stopped earlier leaves the later taps to the others (sd NaN where
    fewer than two are left)."""
    longest = max(per_seed.values(), key=lambda s: len(s["tap"]))
    taps = np.asarray(longest["tap"])
    values = np.full((len(per_seed), len(taps)), np.nan)
    for k, s in enumerate(per_seed.values()):
        values[k, :len(s[part])] = s[part]
    count = np.sum(np.isfinite(values), axis=0)
    mean = np.nanmean(values, axis=0)
    sd = np.full(len(taps), np.nan)
    two = count > 1
    sd[two] = np.nanstd(values[:, two], axis=0, ddof=1)
    return taps, mean, sd, count


def _panels(count: int):
    """(rows, columns) of a grid of count panels, at most three a row."""
    columns = min(count, 3)
    return -(-count // columns), columns


def plot_against_paper(path, result: dict) -> bool:
    """rho_a(S) per cell on a logarithmic tap axis (tapped packings compact roughly as
    ln S): the mean over the realisations that reached each tap with a band of one
    standard deviation, our windows' means with their standard errors, and the
    paper's points (its DEM for the pure cells; for the coupled cell its joint
    calculation, per half)."""
    series = result["series"]
    if not series:
        return False
    paper = {}
    for r in comparisons(result):
        paper.setdefault(r.cell, []).append(r)
    published = paper_rho_a()
    names = sorted(series, key=lambda n: (not n.startswith("pure"), n))
    rows, columns = _panels(len(names))
    plt = pyplot()
    fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.9 * rows), dpi=110,
                             squeeze=False, sharey=True)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        per_seed = series[name]
        cell_of = Cell.parse(name)
        label = f"pure {cell_of.label}" if cell_of.kind == "pure" else cell_of.label
        parts = [p for p in next(iter(per_seed.values())) if p != "tap"]
        for part in parts:
            taps, mean, sd, count = series_band(per_seed, part)
            cell = label if part == "cell" else f"{label} {'narrow' if part == '1' else 'wide'}"
            tapped = taps >= 1                  # tap 0, the settled filling, has no ln S
            line, = ax.plot(taps[tapped], mean[tapped], lw=1,
                            label=f"ours, {'' if part == 'cell' else cell.split()[-1] + ', '}"
                                  f"R = {count.max()}")
            ax.fill_between(taps[tapped], (mean - sd)[tapped], (mean + sd)[tapped],
                            color=line.get_color(), alpha=0.2)
            windows = paper.get(cell, [])
            ax.errorbar([w.S for w in windows], [w.rho_a for w in windows],
                        yerr=[w.rho_a_err for w in windows], fmt="o", ms=3,
                        color=line.get_color())
            points = published.get(cell, [])
            if points:
                source = "DEM" if part == "cell" else "calc."
                ax.plot([S for S, _ in points], [rho for _, rho in points], "*", ms=9,
                        mfc="none", color=line.get_color(), label=f"paper ({source})")
        ax.set_xscale("log")
        ax.set_title(label, fontsize=8)
        ax.set_xlabel("tap S", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6)
    for row in axes:
        row[0].set_ylabel(r"$\rho_a$")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def plot_stripes(path, result: dict, S: int | None = None) -> bool:
    """SM Fig. S3 per width at S (default: the first window): the stripes' rho_i
    relative to the whole cell."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e and "stripes" in e[S]]
    if not cells:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(1, len(cells), figsize=(2.6 * len(cells), 3), dpi=110,
                             squeeze=False, sharey=True)
    for ax, (delta, e) in zip(axes[0], cells):
        stripes = np.array(e["stripes"])
        whole = np.array([e["rho"][g] for g in GROUPS])
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = (stripes - whole) / whole
        for k, g in enumerate(GROUPS[:3]):
            ax.plot(np.arange(1, len(stripes) + 1), rel[:, k], "o-", ms=3,
                    color=GROUP_COLOURS[k], label=g)
        ax.axhline(0, color="#999999", lw=0.8)
        ax.set_title(f"delta = {delta}", fontsize=8)
        ax.set_xlabel("stripe (bottom to top)")
    axes[0][0].set_ylabel("relative difference to the cell")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def plot_figures(result: dict, out, prefix: str = "paper_study") -> dict:
    """Every figure of the page in out: {name: file name}, the figures drawn."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = {}
    if plot_fig4(out / f"{prefix}_fig4.png", result):
        figures["fig4"] = f"{prefix}_fig4.png"
    if plot_against_paper(out / f"{prefix}_series.png", result):
        figures["series"] = f"{prefix}_series.png"
    if plot_stripes(out / f"{prefix}_stripes.png", result):
        figures["stripes"] = f"{prefix}_stripes.png"
    for pair, entries in result["coupled"].items():
        name = f"{prefix}_fig6_{pair.replace('|', '_')}.png"
        plot_fig6(out / name, entries)
        figures[f"fig6 {pair}"] = name
    return figures
