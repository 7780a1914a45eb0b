"""A study's report: the Markdown tables of its means, fits and predictions
(report_lines) and rho_i against <A_i> per cell and half (plot_study)."""

from __future__ import annotations

import math

import numpy as np

from ..files import save_figure
from ..theory.configurations import GROUPS
from .plots import pyplot


def report_lines(config: dict, agg: dict, pred: dict) -> list[str]:
    """The study's Markdown report: every cell's means with standard errors, the
    fits and the coupled predictions with bootstrap errors, failed runs."""
    def pm(mean, err):
        return " | ".join(f"{m:.4f} ± {e:.4f}" if np.isfinite(e) else f"{m:.4f}"
                          for m, e in zip(mean, err))
    lines = [f"# Study {config.get('study', '')}", "",
             f"{config['grains']} grains, {config['taps']} taps, energy "
             f"{config.get('energy', 3)} m g d_p, up to {len(config['seeds'])} realisations "
             f"per cell (R: those that reached the window); "
             f"means over realisations ± standard error; X and predictions ± bootstrap "
             f"standard error over realisations ({config.get('bootstrap', 50)} resamples).", ""]
    header = ("| cell | R | half | " + " | ".join(f"rho_{g}" for g in GROUPS) +
              " | height (d_p) |")
    for S in map(int, config["windows"]):
        lines += [f"## Taps {S - config['window'] + 1}..{S}", "", header,
                  "|---|---|---|" + "---|" * (len(GROUPS) + 1)]
        for name, cell in agg.items():
            w = cell["windows"].get(S)
            if w is None:
                continue
            h = w["height"]
            height = f"{h['mean']:.3f} ± {h['stderr']:.3f}"
            R = len(w.get("seeds", cell["seeds"]))
            if "halves" in w:
                for k, half in w["halves"].items():
                    lines.append(f"| {name} | {R} | {k} | "
                                 f"{pm(half['rho']['mean'], half['rho']['stderr'])} | {height} |")
            else:
                lines.append(f"| {name} | {R} | | {pm(w['rho']['mean'], w['rho']['stderr'])} "
                             f"| {height} |")
        lines.append("")
        for name, fits in pred["pure"].items():
            f = fits.get(S)
            if f:
                lines.append(f"- {name}: X = {f['X']:.5g} ± {f['stderr']:.2g} "
                             f"(16-84 %: {f['p16']:.4g}..{f['p84']:.4g})")
        for name, entry in pred["coupled"].items():
            w = entry.get(S) if isinstance(entry, dict) else None
            if not w:
                if "error" in entry:
                    lines.append(f"- {name}: {entry['error']}")
                continue
            lines.append(f"- {name}: mean X = {w['X']:.5g}")
            for coupling, c in w["couplings"].items():
                for k in ("1", "2"):
                    err = c["stderr"][k] if c["stderr"] else [math.nan] * 5
                    lines.append(f"  - {coupling}, half {k}: {pm(c['rho'][k], err)}")
        lines.append("")
    failed = [(name, f) for name, cell in agg.items() for f in cell["failed"]]
    lines.append("## Failed runs" if failed else "No run failed.")
    for name, f in failed:
        lines += ["", f"- {name}, seed {f['seed']}: {f['error']} (log: {f['log']})", "",
                  "```", *(f.get("log_tail") or []), "```"]
    lines.append("")
    return lines


def plot_study(path, config: dict, agg: dict, pred: dict) -> None:
    """rho_i against <A_i> per cell (and half) for the last window, with error bars
    over realisations; the coupled halves' Edwards predictions (bootstrap errors) are
    drawn at the measured <A_i>."""
    plt = pyplot()
    S = int(config["windows"][-1])
    panels = []
    for name, cell in agg.items():
        w = cell["windows"].get(S)
        if w is None:
            continue
        if "halves" in w:
            for k, half in w["halves"].items():
                panels.append((f"{name}, half {k}", half, name, k))
        else:
            panels.append((name, w, None, None))
    if not panels:
        return
    fig, axes = plt.subplots(1, len(panels), figsize=(3.6 * len(panels), 3.3), dpi=110,
                             squeeze=False)
    for ax, (title, w, coupled_name, half) in zip(axes[0], panels):
        ax.errorbar(w["area"]["mean"], w["rho"]["mean"], xerr=w["area"]["stderr"],
                    yerr=w["rho"]["stderr"], fmt="o", color="#1f77b4", label="DEM")
        if coupled_name and S in pred["coupled"].get(coupled_name, {}):
            for coupling, c in pred["coupled"][coupled_name][S]["couplings"].items():
                err = c["stderr"][half] if c["stderr"] else None
                ax.errorbar(w["area"]["mean"], c["rho"][half], yerr=err, fmt="s", mfc="none",
                            ms=5, label=coupling)
        ax.set_title(title, fontsize=8)
        ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
        ax.set_ylabel(r"$\rho_i$")
        ax.legend(fontsize=6)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
