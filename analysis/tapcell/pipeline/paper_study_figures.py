"""The paper study's figures (Fig. 4, Fig. 6, rho_a(S) over realisations, SM Fig. S3)
from the result of paper_study_analysis.analyse."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..files import save_figure
from ..theory.configurations import GROUPS
from .plots import GROUP_COLOURS


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _first_window(result: dict) -> int | None:
    windows = {S for e in result["pure"].values() for S in e}
    return min(windows) if windows else None


def plot_fig4(path, result: dict, S: int | None = None) -> bool:
    """rho_i against <A_i> of the pure cells at S (default: the first window): DEM with
    error bars, the model at the fitted X (x: N = L; +: the measured N)."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e]
    if not cells:
        return False
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=120)
    for k, g in enumerate(GROUPS):
        area = [e["area"][g] for _, e in cells]
        ax.errorbar(area, [e["rho"][g] for _, e in cells],
                    xerr=[e["area_err"][g] for _, e in cells],
                    yerr=[e["rho_err"][g] for _, e in cells], fmt="o", ms=4,
                    color=GROUP_COLOURS[k], label=f"{g} (DEM)")
        for key, marker in (("", "x"), ("_at_N", "+")):
            model = [(e["model_area" + key][g], e["model_rho" + key][g]) for _, e in cells
                     if "model_rho" + key in e]
            if model:
                ax.plot(*zip(*model), marker, color=GROUP_COLOURS[k], ms=6)
    ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
    ax.set_ylabel(r"$\rho_i$")
    ax.set_title(f"pure cells at S = {S}: DEM (dots) and the model at the fitted X "
                 "(x: N = L, +: the measured N)", fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
    return True


def plot_fig6(path, entries: dict) -> None:
    """Coupled cell, per half and S: measured rho_i and every coupling's prediction."""
    plt = _pyplot()
    S_list = sorted(entries)
    fig, axes = plt.subplots(len(S_list), 2, figsize=(8, 2.6 * len(S_list)), dpi=110,
                             squeeze=False)
    x = np.arange(5)
    for row, S in enumerate(S_list):
        e = entries[S]
        for col, k in enumerate(("1", "2")):
            ax = axes[row][col]
            ax.errorbar(x, [e["measured"][k][g] for g in GROUPS],
                        yerr=[e["measured_err"][k][g] for g in GROUPS], fmt="ko", ms=4,
                        label="DEM")
            for n, c in enumerate(e["predicted"]):
                ax.errorbar(x + 0.12 * (n + 1), [e["predicted"][c][k][g] for g in GROUPS],
                            yerr=[e["predicted_err"][c][k][g] for g in GROUPS], fmt="s",
                            mfc="none", ms=4, label=c)
            ax.set_xticks(x, [rf"$\rho_{g}$" for g in GROUPS])
            ax.set_title(f"S = {S}, half {k} ({'narrow' if k == '1' else 'wide'})", fontsize=8)
            ax.legend(fontsize=6)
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


def plot_series(path, series: dict) -> None:
    """rho_a per tap: mean over the realisations that reached the tap, with a band of
    one standard deviation where there are two or more; on a linear and on a
    logarithmic tap axis (tapped packings compact roughly as ln S, a straight line
    there)."""
    plt = _pyplot()
    fig, (ax, log_ax) = plt.subplots(1, 2, figsize=(11, 4), dpi=120)
    for cell, per_seed in sorted(series.items()):
        parts = [p for p in next(iter(per_seed.values())) if p != "tap"]
        for part in parts:
            taps, mean, sd, count = series_band(per_seed, part)
            label = cell if part == "cell" else f"{cell} half {part}"
            runs = str(count.max()) if count.min() == count.max() else \
                f"{count.max()}; {count[-1]} at tap {int(taps[-1])}"
            line, = ax.plot(taps, mean, lw=1, label=f"{label} ({runs})")
            ax.fill_between(taps, mean - sd, mean + sd, color=line.get_color(), alpha=0.2)
            tapped = taps >= 1                  # tap 0, the settled filling, has no ln S
            log_ax.plot(taps[tapped], mean[tapped], lw=1, color=line.get_color())
            log_ax.fill_between(taps[tapped], (mean - sd)[tapped], (mean + sd)[tapped],
                                color=line.get_color(), alpha=0.2)
    for axis in (ax, log_ax):
        axis.set_xlabel("tap S")
        axis.set_ylabel(r"$\rho_a$")
    log_ax.set_xscale("log")
    log_ax.set_title("logarithmic tap axis", fontsize=8)
    ax.legend(fontsize=6, ncol=2, title="(realisations)", title_fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def plot_stripes(path, result: dict, S: int | None = None) -> bool:
    """SM Fig. S3 per width at S (default: the first window): the stripes' rho_i
    relative to the whole cell."""
    S = S or _first_window(result)
    cells = [(d, e[S]) for d, e in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))
             if S in e and "stripes" in e[S]]
    if not cells:
        return False
    plt = _pyplot()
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
    if result["series"]:
        plot_series(out / f"{prefix}_series.png", result["series"])
        figures["series"] = f"{prefix}_series.png"
    if plot_stripes(out / f"{prefix}_stripes.png", result):
        figures["stripes"] = f"{prefix}_stripes.png"
    for pair, entries in result["coupled"].items():
        name = f"{prefix}_fig6_{pair.replace('|', '_')}.png"
        plot_fig6(out / name, entries)
        figures[f"fig6 {pair}"] = name
    return figures
