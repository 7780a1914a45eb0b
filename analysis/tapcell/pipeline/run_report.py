"""`tapcell report RUN_DIR...`: figures and a Markdown summary of DEM runs, from
the files the decks write (cell.txt, taps.txt, jammed.dump).

For every run: the order parameter and the fitted compactivity against tap number,
rho_i against <A_i> measured and calculated with the fitted X (paper Fig. 4; for a
coupled cell per half, measured only: the joint ensemble is not part of the
report yet), the group fractions in the horizontal stripes with their relative
difference to the whole cell (SM Fig. S3), and a snapshot of the last jammed state
in two shades (SM Fig. S2).  The per-tap compactivities are kept in the report's own
fits.json (OUT/fits.json), keyed by tap and measured rho_a, so a re-made report fits
only new taps; the run folders are only read.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..dem.runfolder import RunFolder, Window
from ..dem.windows import present_areas
from ..files import save_figure, strict_json, write_text_atomic
from ..stats import mean_and_error
from ..theory.configurations import GROUPS
from .plots import GROUP_COLOURS, plot_state, pyplot

#: the report's record of the files it wrote, so that a report made again removes its
#: own figures of runs it no longer shows, and nothing else
MANIFEST = "report_files.json"


def run_label(folder: RunFolder) -> str:
    """A run's name in a report: CELL/seedP as the study lays runs out, from its
    cell.txt (the folder's name where the cell.txt has no seed)."""
    cell = folder.cell
    name = cell.cell.name
    return f"{name}/seed{int(cell['seed'])}" if "seed" in cell else f"{name}/{folder.path.name}"


def report_stems(folders) -> list[tuple[str, str]]:
    """(label, file stem) per run: the stem is the label with '/' as '_', and a label
    that two runs share (one cell and seed at two protocols) gets a count, so that no
    run's figure overwrites another's."""
    seen, out = {}, []
    for folder in folders:
        label = run_label(folder)
        seen[label] = seen.get(label, 0) + 1
        stem = label.replace("/", "_") + (f"_{seen[label]}" if seen[label] > 1 else "")
        out.append((label, stem))
    return out

def fitted_compactivities(cache_path: Path, delta: float, taps, rho_a,
                          model="paper") -> np.ndarray:
    """X per tap (NaN where the model cannot reach rho_a), cached in cache_path (the
    report's own folder: a report reads its runs, never writes into them).  A cached
    value that is not a positive finite number or null is fitted again."""
    from ..theory.edwards import FitError, fit_compactivity
    cache_path = Path(cache_path)
    try:
        cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
    except ValueError:          # a damaged cache is rebuilt
        cache = {}
    if not isinstance(cache, dict):
        cache = {}
    values = []
    for tap, target in zip(taps, rho_a):
        key = f"{model} {delta} {int(tap)} {target:.10g}"
        held = cache.get(key, "missing")
        if not (held is None or (isinstance(held, float) and math.isfinite(held) and held > 0)):
            try:
                cache[key] = fit_compactivity(delta, float(target), model=model)
            except FitError:
                cache[key] = None
        values.append(np.nan if cache[key] is None else cache[key])
    cache_path.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(cache_path, json.dumps(cache, indent=0, allow_nan=False))
    return np.array(values, dtype=float)


def _plot_rho_against_area(path, panels):
    """panels: list of (title, measured_area, measured_rho, calc_area or None, calc_rho)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), dpi=120,
                             squeeze=False)
    for ax, (title, area, rho, calc_area, calc_rho) in zip(axes[0], panels):
        present = np.isfinite(area) & (rho > 0)      # a group without grains has no area
        ax.plot(area[present], rho[present], "o:", color="#1f77b4", label="DEM")
        if calc_area is not None:
            ax.plot(calc_area, calc_rho, "s--", color="#d62728", label="Edwards, fitted X")
        for k, g in enumerate(GROUPS):
            if present[k]:
                ax.annotate(g, (area[k], rho[k]), textcoords="offset points", xytext=(4, 4),
                            color=GROUP_COLOURS[k], fontsize=9)
        ax.set_xlabel(r"$\langle A_i \rangle / d_p^2$")
        ax.set_ylabel(r"$\rho_i$")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _plot_order_and_X(path, taps, rho_a, X, title):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.2), dpi=120)
    ax.plot(taps, rho_a, "o-", ms=3, color="#d62728")
    ax.set_xlabel("tap")
    ax.set_ylabel(r"$\rho_a$", color="#d62728")
    if X is not None:
        ax2 = ax.twinx()
        ax2.plot(taps, X, "s-", ms=3, color="#1f77b4")
        ax2.set_ylabel("fitted X", color="#1f77b4")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _plot_stripes(path, stripe_rho, whole, title):
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), dpi=120)
    n = stripe_rho.shape[0]
    width = 0.8 / n
    for s in range(n):
        x = np.arange(5) - 0.4 + (s + 0.5) * width
        axes[0].bar(x, stripe_rho[s], width, color=GROUP_COLOURS, alpha=0.3 + 0.7 * s / n)
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = (stripe_rho[s] - whole) / whole
        axes[1].plot(x, rel, "o", ms=3, color="#333333")
    for ax in axes:
        ax.set_xticks(range(5), [rf"${g}$" for g in GROUPS])
    axes[0].set_ylabel("fraction per stripe (bottom to top)")
    axes[1].set_ylabel("relative difference to the whole cell")
    axes[1].axhline(0, color="#999999", lw=0.8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def make_report(runs, out: Path, window: int = 10, model="paper",
                snapshots: bool = True, echo=None) -> dict:
    """Writes out/report.md and the PNG figures; returns the summary numbers.  echo(text)
    says what is under way: per run, its fits and its figures."""
    echo = echo or (lambda text: None)
    from ..theory.edwards import EdwardsEnsemble
    out.mkdir(parents=True, exist_ok=True)
    lines = ["# tapcell report", ""]
    summary = {"runs": []}
    folders = [RunFolder(r) for r in runs]
    written = []
    for folder, (label, name) in zip(folders, report_stems(folders)):
        run, cell = folder.path, folder.cell
        echo(f"{label}: reading {run}")
        stats = folder.stats
        tapped = stats["tap"] > 0
        if window > tapped.sum():
            # The settled filling (tap 0) is no jammed state of tapping: never averaged.
            raise ValueError(f"{run}: --window {window} is more than the {int(tapped.sum())} "
                             "taps in its table (tap 0, the settled filling, is not averaged)")
        last = Window(folder.taps_done, window).mask(stats["tap"])
        taps = stats["tap"]
        rho_mean = stats["rho"][last].mean(axis=0)
        area_mean = _mean_area(stats["area"][last], stats["rho"][last])
        entry = {"run": str(run), "name": label, "cell": cell.kind, "taps": int(taps.max()),
                 "window": [int(taps[last][0]), int(taps[last][-1])],
                 "rho": dict(zip(GROUPS, map(float, rho_mean))),
                 "A": dict(zip(GROUPS, map(float, area_mean)))}
        lines += [f"## {label} ({cell.kind} cell)", "", f"Run folder: `{run}`", "",
                  "Cell: " + ", ".join(f"{k} = {_number(v)}" for k, v in cell.items()
                                      if k != "cell"), "",
                  f"Taps recorded: {int(taps.max())}; averages over taps "
                  f"{entry['window'][0]}..{entry['window'][1]}.", ""]
        panels = []
        if cell.kind == "pure":
            delta = cell["delta"]
            echo(f"{label}: the compactivity of {int(tapped.sum())} taps (cached in fits.json)")
            X_taps = fitted_compactivities(Path(out) / "fits.json", delta, taps[tapped],
                                           stats["rho"][tapped, 0], model)
            X = np.full(len(taps), np.nan)
            X[tapped] = X_taps
            try:
                from ..theory.edwards import fit_compactivity
                X_fit = fit_compactivity(delta, float(rho_mean[0]), model=model)
                ens = EdwardsEnsemble(delta, model=model).compute(X_fit).results
                calc_rho, calc_area = ens.rho, ens.mean_areas
            except ValueError:
                X_fit, calc_rho, calc_area = math.nan, None, None
            entry["X"] = X_fit
            panels.append((f"{name}: delta = {delta:g}, X = {X_fit:.4g}", area_mean, rho_mean,
                           calc_area, calc_rho))
            _plot_order_and_X(out / f"{name}_order.png", taps, stats["rho"][:, 0], X,
                              f"{name}: order parameter and fitted X")
            lines += [f"Fitted compactivity of the window: X = {X_fit:.5g} (model {model}).", ""]
            lines += _rho_table(rho_mean, area_mean, calc_rho, calc_area)
        else:
            halves = [("narrow half", cell.get("delta1")), ("wide half", cell.get("delta2"))]
            entry["halves"] = {}
            for (label, delta), rho_r, area_r in zip(halves, stats["range_rho"],
                                                     stats["range_area"]):
                rm, am = rho_r[last].mean(axis=0), _mean_area(area_r[last], rho_r[last])
                entry["halves"][label] = {"delta": delta, "rho": dict(zip(GROUPS, map(float, rm)))}
                panels.append((f"{name}: {label}, delta = {delta:g}", am, rm, None, None))
                lines += [f"{label} (delta = {delta:g}):", ""] + _rho_table(rm, am, None, None)
            _plot_order_and_X(out / f"{name}_order.png", taps, stats["rho"][:, 0], None,
                              f"{name}: order parameter (whole cell)")
        echo(f"{label}: figures")
        _plot_rho_against_area(out / f"{name}_rho_area.png", panels)
        stripe_mean = stats["stripe_rho"][last].mean(axis=0)
        _plot_stripes(out / f"{name}_stripes.png", stripe_mean, rho_mean,
                      f"{name}: {stats['stripe_rho'].shape[1]} horizontal stripes")
        figures = [f"{name}_order.png", f"{name}_rho_area.png", f"{name}_stripes.png"]
        if snapshots and (run / "jammed.dump").exists():
            _snapshot(run, cell, out / f"{name}_state.png", name)
            figures.append(f"{name}_state.png")
        lines += [f"![{f}]({f})" for f in figures] + [""]
        entry["figures"] = figures
        written += figures
        summary["runs"].append(entry)
    _remove_stale(out, written)
    write_text_atomic(out / "report.md", "\n".join(lines) + "\n")
    write_text_atomic(out / "summary.json", strict_json(summary))
    return summary


def _number(value) -> str:
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() else f"{value:g}"
    return str(value)


def _snapshot(run: Path, cell: dict, path: Path, name: str) -> None:
    """The last jammed state in two shades and by group.  The groups and sides come
    from the dump's compute columns when it has them (nothing is classified again),
    else from the Python classifier."""
    from ..dem.classify import cell_walls, classify_state
    from ..dem.dump import dump_columns, open_dump, read_jammed_states
    dump = run / "jammed.dump"
    state = read_jammed_states(dump)[-1]
    if {"c_cg[2]", "c_cg[3]"} <= set(dump_columns(dump)):
        universe = open_dump(dump, ["c_cg[2]", "c_cg[3]"])
        ts = universe.trajectory[len(universe.trajectory) - 1]
        group = np.rint(ts.data["c_cg[2]"]).astype(int)
        side = np.rint(ts.data["c_cg[3]"]).astype(int)
    else:
        c = classify_state(state.positions, cell_walls(cell),
                           state.box_hi[0] - state.box_lo[0], cell["dp"], xlo=state.box_lo[0])
        group, side = c.group, c.side
    plot_state(state.positions, state.radii, side, group, path, dp=cell["dp"],
               title=f"{name}: last jammed state (step {state.step})")


def _mean_area(area, rho) -> np.ndarray:
    """<A_i> over a window's taps, each tap's area counted only where the group has
    grains; NaN for a group absent from every tap (the compute writes 0 for it)."""
    return mean_and_error(present_areas(area, rho))[0]


def _remove_stale(out: Path, written) -> None:
    """Removes the figures an earlier report wrote into out (its MANIFEST) that this one
    did not write again, and records this report's; files it never wrote are kept."""
    manifest = out / MANIFEST
    try:
        before = json.loads(manifest.read_text()) if manifest.exists() else []
    except ValueError:
        before = []
    for name in set(before if isinstance(before, list) else []) - set(written):
        target = out / Path(str(name)).name          # never outside out
        if target.suffix == ".png" and target.is_file():
            target.unlink()
    write_text_atomic(manifest, json.dumps(sorted(written), indent=0))


def _cell_text(value: float, present: bool) -> str:
    return f"{value:.4f}" if present else "—"


def _rho_table(rho, area, calc_rho, calc_area) -> list:
    head = "| group | rho (DEM) | <A> (DEM) |" + (" rho (Edwards) | <A> (Edwards) |"
                                                 if calc_rho is not None else "")
    rule = "|---|---|---|" + ("---|---|" if calc_rho is not None else "")
    rows = []
    for k, g in enumerate(GROUPS):
        present = bool(rho[k] > 0 and np.isfinite(area[k]))
        row = f"| {g} | {rho[k]:.4f} | {_cell_text(area[k], present)} |"
        if calc_rho is not None:
            row += f" {calc_rho[k]:.4f} | {calc_area[k]:.4f} |"
        rows.append(row)
    return [head, rule] + rows + [""]
