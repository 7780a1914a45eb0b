"""The paper study's page (docs/results/paper_study.md: against the paper at a glance),
its details page (every table), its JSON and README's summary table, from the result
of paper_study_analysis.analyse; write_outputs writes them with the figures
(paper_study_figures)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..files import write_text_atomic
from ..theory.configurations import GROUPS
from .paper_study_analysis import AGREE_SIGMAS
from .paper_study_compare import comparison_lines, comparisons, sigmas
from .paper_study_figures import plot_figures
from .study import int_windows

NO_ERROR = "one realisation: no error to judge by"
NOT_JUDGED = "not judged (R = 1)"            # the same, in a table cell


def _finite(x) -> bool:
    """A number, not NaN (in memory) or None (null in the JSON)."""
    return x is not None and math.isfinite(x)


def _pm(m, e, digits=3, sign=""):
    """m ± e, or m alone where there is no error (NaN, or null in the JSON); sign "+"
    writes m with its sign."""
    if not _finite(e):
        return f"{m:{sign}.{digits}f}"
    return f"{m:{sign}.{digits}f} ± {e:.{digits}f}"


def _rho_cells(rho: dict, err: dict, sd_a) -> str:
    """A table's rho_a .. rho_e cells: m ± e, with the spread over realisations of rho_a
    (sd) beside it where there is one."""
    cells = [_pm(rho[g], err[g]) for g in GROUPS]
    cells[0] += f" (sd {sd_a:.3f})" if _finite(sd_a) else ""
    return " | ".join(cells)


def _judged(entry: dict) -> bool:
    """Whether a coupled entry's agreement was judged (two realisations or more)."""
    return all(ok is not None for ok in entry["agree"].values())


def _in_progress_note(result: dict) -> str:
    going = result.get("runs_in_progress") or {}
    if not going:
        return ""
    runs = ", ".join(f"{run} ({taps} taps)" for run, taps in sorted(going.items()))
    return f", runs not finished included at the windows they reached: {runs}"


def _settings_lines(result: dict) -> list[str]:
    settings = result.get("settings")
    if not settings:
        return []
    deck = ", ".join(f"{k} {v}" for k, v in settings["deck"].items())
    ranks = " or ".join(map(str, settings.get("ranks") or [])) or "not recorded"
    return [f"Settings: the decks' defaults{' with ' + deck if deck else ''}; "
            f"dt = {settings['dt']} s; MPI ranks per run, where recorded: {ranks} "
            "(runs at different ranks are equally valid realisations).  The coupling "
            "experiment's "
            "realisations in [README.md](README.md) ran at dt = 6e-6 s and are not among "
            "these.", ""]


def findings_lines(result: dict) -> list[str]:
    """What agrees and what does not, read off the numbers below: the order parameter
    against the width, X at the measured grains per row against X at N = L, and per
    coupled cell and S the couplings within error and the coupling effect (each half
    against its pure cell)."""
    lines = ["## What agrees and what does not", ""]
    for S in sorted({S for per_S in result["pure"].values() for S in per_S}):
        cells = [(d, per_S[S]) for d, per_S in sorted(result["pure"].items(),
                                                      key=lambda kv: float(kv[0])) if S in per_S]
        lines.append(f"- S = {S}, pure cells: rho_a " + ", ".join(
            f"{_pm(e['rho']['a'], e['rho_err']['a'])} (delta {d}, R = {e['realisations']})"
            for d, e in cells) + ".")
        for d, e in cells:
            if "paper_rho_a" in e:
                diff = e["rho"]["a"] - e["paper_rho_a"]
                err = e["rho_err"]["a"]
                apart = sigmas(e["rho"]["a"], err, e["paper_rho_a"])
                sigmas_text = f", {abs(apart):.1f} standard errors" if apart is not None else ""
                lines.append(f"  delta {d}: the paper's DEM has rho_a {e['paper_rho_a']:.3f}; "
                             f"ours differs by {diff:+.3f}{sigmas_text}.")
        moved = [(d, e["X_at_N"] - e["X"]) for d, e in cells
                 if _finite(e.get("X_at_N")) and _finite(e["X"])]
        if moved:
            d, shift = max(moved, key=lambda m: abs(m[1]))
            lines.append(f"  X at the measured grains per row differs from X at N = L by at "
                         f"most {shift:+.4f} (delta {d}).")
    for pair, per_S in sorted(result["coupled"].items()):
        narrow, wide = pair.split("|")
        for S, e in sorted(per_S.items()):
            agree = [c for c, ok in e["agree"].items() if ok]
            verdict = ("within error: " + ", ".join(agree) if agree else
                       "no coupling within error") if _judged(e) else NO_ERROR
            best = min(e["rms"], key=e["rms"].get)
            text = (f"- {pair}, S = {S} (R = {e['realisations']}): {verdict}"
                    f"; smallest rms {best} ({e['rms'][best]:.3f}).")
            for k, d in (("1", narrow), ("2", wide)):
                pure = result["pure"].get(d, {}).get(S)
                if pure:
                    diff = e["measured"][k]["a"] - pure["rho"]["a"]
                    errors = (e["measured_err"][k]["a"], pure["rho_err"]["a"])
                    # No ± unless both sides have an error: half of one would look small.
                    err = math.hypot(*errors) if all(map(_finite, errors)) else None
                    text += (f"  {'Narrow' if k == '1' else 'Wide'} half minus pure {d}: "
                             f"rho_a {_pm(diff, err, sign='+')}.")
            lines.append(text)
    return lines + [""]


DETAILS = "{prefix}_details.md"


def page_lines(result: dict, command: str, commit: str, figures: dict,
               details: str = "paper_study_details.md") -> list[str]:
    """The page at a glance: ours against the paper in one table, rho_a(S) per cell,
    Fig. 4 and Fig. 6 as the paper draws them, and what agrees; every table behind
    them is on the details page."""
    lines = ["# The paper's study with our DEM: five widths, realisations, S up to 600", "",
             f"Command: `{command}`  ", f"Commit: `{commit}`  ",
             f"{result['grains']} grains per cell, windows of the last {result['window']} "
             "taps before S; ± is the standard error over realisations.  Runs finished: "
             f"{result.get('runs_finished', '?')} of the study's "
             f"{result.get('runs_planned', '?')}; a window counts the realisations that "
             f"reached it (column R).  Every table, each realisation and the settings: "
             f"[{details}]({details}).", "",
             "## Against the paper", "", *comparison_lines(comparisons(result)), ""]
    captions = {"series": "rho_a(S) per cell, ours (line: mean over realisations, band: "
                          "one sd; dots: the windows) and the paper's (stars)",
                "fig4": "Fig. 4: rho_i against <A_i> of the pure cells, DEM and model"}
    for key in ("series", "fig4"):
        if key in figures:
            lines += [f"![{captions[key]}]({figures[key]})", ""]
    for pair in sorted(result["coupled"]):
        if f"fig6 {pair}" in figures:
            lines += [f"![Fig. 6, {pair}: rho_i against <A_i> per half, DEM and every "
                      f"coupling]({figures[f'fig6 {pair}']})", ""]
    return lines + findings_lines(result)


def details_lines(result: dict, command: str, commit: str, figures: dict,
                  page: str = "paper_study.md") -> list[str]:
    """Every table of the study: the pure cells, the areas, the coupled cells with every
    coupling, the halves' shape, the drift and each realisation."""
    lines = ["# The paper's study with our DEM: every table", "",
             f"The page at a glance, against the paper: [{page}]({page}).", "",
             f"Command: `{command}`  ", f"Commit: `{commit}`  ",
             f"{result['grains']} grains per cell, windows of the last {result['window']} taps "
             "before S; ± is the standard error over realisations, sd their standard "
             "deviation (the spread), beside rho_a (X: bootstrap over "
             f"realisations); a coupling *agrees* when every `rho_i` of both halves lies "
             f"within {AGREE_SIGMAS:g} combined errors of the measurement.", "",
             *_settings_lines(result),
             f"Runs finished: {result.get('runs_finished', '?')} of the study's "
             f"{result.get('runs_planned', '?')}; a window counts the realisations that "
             "reached it (column R)" + _in_progress_note(result) + ".", "",
             "## Pure cells", "",
             "| delta | S | R | rho_a | rho_b | rho_c | rho_d | rho_e | height (d_p) | grains "
             "per row | X (N = L) | X (measured N) |", "|---|---|---|" + "---|" * 9]
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items()):
            rho = _rho_cells(e["rho"], e["rho_err"], e.get("rho_sd", {}).get("a"))
            lines.append(f"| {delta} | {S} | {e['realisations']} | {rho} | "
                         f"{_pm(e['height'], e['height_err'], 2)} | "
                         f"{_pm(e['grains_per_row'], e['grains_per_row_err'], 2)} | "
                         f"{_pm(e['X'], e['X_err'], 4)} | {_pm(e['X_at_N'], e['X_at_N_err'], 4)} |")
    lines += area_lines(result)
    for key in ("stripes",):
        if key in figures:
            lines += ["", f"![{key}]({figures[key]})"]
    lines += ["", "## Coupled cells", "",
              "Couplings `independent`, `equal-height`, `equal-c` keep M/2 grains in each "
              "half; `exchange` (one X) and `own-x` (each half its pure X) let grains move "
              "between the halves under a common surface "
              "([methods](../methods.md#grains-between-the-halves-exchange-and-own-x)).  "
              "Every coupling's halves are row-canonical, in rows of L/2 grains: their "
              "grains per half row are L/2 by construction.  In `exchange` and `own-x` the "
              "grain split absorbs the surface (a grain moved changes a top by 0.025 d_p, a "
              "change of group at most 2e-4 d_p), so their compositions are those of the "
              "independent halves at the mean X and of the pure cells.", ""]
    for pair, per_S in sorted(result["coupled"].items()):
        for S, e in sorted(per_S.items()):
            count = e["realisations"]
            lines += [f"### {pair}, S = {S} ({count} realisation{'s' * (count != 1)}, mean X = "
                      f"{_pm(e['X'], e['X_err'], 4)})", "",
                      "| half | source | " + " | ".join(f"rho_{g}" for g in GROUPS) +
                      " | rms | agrees |", "|---|---|" + "---|" * 7]
            for k in ("1", "2"):
                sd = e.get("measured_sd", {}).get(k, {}).get("a")
                lines.append(f"| {k} | DEM | "
                             f"{_rho_cells(e['measured'][k], e['measured_err'][k], sd)} | | |")
                for c in e["predicted"]:
                    lines.append(f"| {k} | {c} | " + " | ".join(
                        _pm(e["predicted"][c][k][g], e["predicted_err"][c][k][g])
                        for g in GROUPS) + f" | {e['rms'][c]:.3f} | "
                        f"{_verdict(e['agree'][c])} |")
            if "triangle_rho" in e:
                lines.append("")
                counted = e.get("triangle_realisations", e["realisations"])
                lines.append(f"Narrow half in its 30-degree triangles: rho_a = "
                             f"{_pm(e['triangle_rho']['a'], e['triangle_rho_err']['a'])} "
                             f"({counted} of the {e['realisations']} realisations); "
                             f"grains per half row {e['grains_per_row']['1']:.2f} (narrow), "
                             f"{e['grains_per_row']['2']:.2f} (wide); wide minus narrow top "
                             f"{e['wide_minus_narrow_top']:+.2f} d_p.")
            lines += shape_lines(e)
            lines.append("")
        if f"fig6 {pair}" in figures:
            lines += [f"![Fig. 6, {pair}]({figures[f'fig6 {pair}']})", ""]
    return lines + drift_lines(result) + realisation_lines(result)


def shape_lines(e: dict) -> list[str]:
    """The halves' shape per coupling against the DEM: grains per half row of each half
    (within 0.1) and the wide minus narrow top (same sign, within 2 combined errors)."""
    shapes = e.get("shape") or {}
    if not any("grains_per_half_row" in e["predicted"][c]["1"] for c in e["predicted"]):
        return []
    rows_err = e.get("grains_per_row_err", {"1": math.nan, "2": math.nan})
    top = e.get("wide_minus_narrow_top")
    top_text = (_pm(top, e.get("wide_minus_narrow_top_err", math.nan), 2)
                if top is not None else "-")
    grains = e.get("half_grains")
    grains_err = e.get("half_grains_err", {"1": math.nan, "2": math.nan})
    grains_text = (f"{_pm(grains['1'], grains_err['1'], 0)} | {_pm(grains['2'], grains_err['2'], 0)}"
                   if grains else "- | -")
    lines = ["", "The halves' shape: grains in each half, grains per half row (agrees: "
             "both within 0.1) and the wide minus narrow top (agrees: same sign and within "
             f"{AGREE_SIGMAS:g} combined errors).", "",
             "| source | grains, narrow | wide | grains per half row, narrow | wide "
             "| wide minus narrow top (d_p) | rows agree | top agrees |",
             "|---|---|---|---|---|---|---|---|",
             f"| DEM | {grains_text} | {_pm(e['grains_per_row']['1'], rows_err['1'], 2)} | "
             f"{_pm(e['grains_per_row']['2'], rows_err['2'], 2)} | {top_text} | | |"]
    for c, pred in e["predicted"].items():
        if "grains_per_half_row" not in pred["1"]:
            continue
        shape = shapes.get(c) or {}
        diff = pred.get("top_difference")
        if diff is not None and abs(diff) < 5e-3:     # 0 to two digits: no "-0.00"
            diff = 0.0
        diff_text = (_pm(diff, e["predicted_err"][c].get("top_difference", math.nan), 2)
                     if diff is not None else "-")
        grains_pred = (f"{pred['1']['grains']:.0f} | {pred['2']['grains']:.0f}"
                       if "grains" in pred["1"] else "- | -")
        lines.append(f"| {c} | {grains_pred} | {pred['1']['grains_per_half_row']:.2f} | "
                     f"{pred['2']['grains_per_half_row']:.2f} | {diff_text} | "
                     f"{_verdict(shape.get('grains_per_half_row'))} | "
                     f"{_verdict(shape.get('top_difference'))} |")
    return lines + [""] + verdict_lines(e)


def verdict_lines(e: dict) -> list[str]:
    """Which coupling describes the halves (rho_i, grains per half row and top all
    agree), and for each that fails, where."""
    if e["realisations"] < 2:
        return [f"Not judged: {NO_ERROR}."]
    fails, passes = [], []
    for c in e["predicted"]:
        shape = (e.get("shape") or {}).get(c) or {}
        where = [what for what, ok in (("rho_i", e["agree"][c]),
                                       ("grains per half row", shape.get("grains_per_half_row")),
                                       ("top", shape.get("top_difference")))
                 if ok is False]
        (fails.append(f"{c} ({', '.join(where)})") if where else passes.append(c))
    text = (f"Describes the halves: {', '.join(passes)}. " if passes
            else "No coupling describes the halves. ")
    return [text + (f"Fails, and where: {'; '.join(fails)}." if fails else "")]


def area_lines(result: dict) -> list[str]:
    """The pure cells' mean free area per grain of each group, <A_i> in d_p^2 (what Fig. 4
    plots rho_i against): DEM with its standard error over realisations, and the model's
    at the fitted X, at N = L and at the measured grains per row."""
    lines = ["", "Mean area per grain of each group, <A_i> / d_p^2: DEM and the model at the "
             "fitted X.", "", "| delta | S | source | " +
             " | ".join(f"A_{g}" for g in GROUPS) + " |", "|---|---|---|" + "---|" * 5]
    rows = 0
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items()):
            if "area" not in e:
                continue
            rows += 1
            lines.append(f"| {delta} | {S} | DEM | " + " | ".join(
                _pm(e["area"][g], e["area_err"][g], 4) for g in GROUPS) + " |")
            for key, source in (("", "model, N = L"), ("_at_N", "model, measured N")):
                if "model_area" + key in e:
                    lines.append(f"| {delta} | {S} | {source} | " + " | ".join(
                        f"{e['model_area' + key][g]:.4f}" for g in GROUPS) + " |")
    return lines if rows else []


def _verdict(ok) -> str:
    return NOT_JUDGED if ok is None else ("yes" if ok else "no")


def drift_lines(result: dict) -> list[str]:
    """The drift check: the change of rho_a per 100 taps over the last 100 taps before
    each S (the mean slope over realisations ± its standard error), and that change in
    errors: a window whose rho_a still moves by several errors has not settled."""
    rows = []
    cells = [(f"pure {d}", per_S, lambda e: {"": e.get("drift")})
             for d, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0]))]
    cells += [(f"coupled {pair.replace('|', ' / ')}", per_S,
               lambda e: {f"half {k}": d for k, d in (e.get("drift") or {}).items()})
              for pair, per_S in sorted(result["coupled"].items())]
    for name, per_S, parts in cells:
        for S, e in sorted(per_S.items()):
            for part, d in parts(e).items():
                if not d:
                    continue
                size = (f"{abs(d['per_100_taps']) / d['err']:.1f}" if _finite(d["err"])
                        and d["err"] > 0 else "(one realisation)")
                label = f"{name} {part}" if part else name
                rows.append(f"| {label} | {S} | {d['realisations']} | taps "
                            f"{d['taps'][0]}..{d['taps'][1]} | "
                            f"{_pm(d['per_100_taps'], d['err'], 4, sign='+')} | {size} |")
    if not rows:
        return []
    return ["## Drift", "",
            "rho_a still changes while a packing is tapped (roughly as ln S): the slope over "
            "the last 100 taps before S, per realisation, as the change per 100 taps, its "
            "mean ± standard error over realisations, and its size in errors.", "",
            "| cell | S | R | taps | d rho_a per 100 taps | in errors |",
            "|---|---|---|---|---|---|", *rows, ""]


def realisation_lines(result: dict) -> list[str]:
    """Every realisation at every window: rho_a (narrow / wide half for a coupled cell),
    the height and the grains per lattice row."""
    lines = ["## Realisations", "", "| cell | S | seed | rho_a | height (d_p) | grains per row |",
             "|---|---|---|---|---|---|"]
    cells = [(f"pure {d}", per_S) for d, per_S in sorted(result["pure"].items(),
                                                          key=lambda kv: float(kv[0]))]
    cells += [(f"coupled {pair.replace('|', ' / ')}", per_S)
              for pair, per_S in sorted(result["coupled"].items())]
    for name, per_S in cells:
        for S, e in sorted(per_S.items()):
            for seed, r in sorted(e.get("per_realisation", {}).items()):
                if "halves" in r:
                    rho_a = " / ".join(f"{r['halves'][k]['rho']['a']:.3f}" for k in ("1", "2"))
                    rows = " / ".join(f"{r['grains_per_row'][k]:.2f}" for k in ("1", "2"))
                else:
                    rho_a = f"{r['rho']['a']:.3f}"
                    rows = f"{r['grains_per_row']['cell']:.2f}"
                lines.append(f"| {name} | {S} | {seed} | {rho_a} | {r['height']:.2f} | {rows} |")
    return lines + [""]


def summary_lines(result: dict) -> list[str]:
    """The README's short table: per cell and S, the realisations, rho_a (per half for a
    coupled cell, narrow / wide; the paper's DEM beside it where it has one), X and the
    couplings that agree within error."""
    lines = ["| cell | S | R | rho_a | X | couplings within error |", "|---|---|---|---|---|---|"]
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items()):
            paper = f" (paper {e['paper_rho_a']:.3f})" if "paper_rho_a" in e else ""
            lines.append(f"| pure {delta} | {S} | {e['realisations']} | "
                         f"{_pm(e['rho']['a'], e['rho_err']['a'])}{paper} | "
                         f"{_pm(e['X'], e['X_err'], 4)} | |")
    for pair, per_S in sorted(result["coupled"].items()):
        for S, e in sorted(per_S.items()):
            halves = " / ".join(_pm(e["measured"][k]["a"], e["measured_err"][k]["a"])
                                for k in ("1", "2"))
            agree = (", ".join(c for c, ok in e["agree"].items() if ok) or "none"
                     if _judged(e) else NOT_JUDGED)
            lines.append(f"| coupled {pair.replace('|', ' / ')} | {S} | {e['realisations']} "
                         f"| {halves} | {_pm(e['X'], e['X_err'], 4)} | {agree} |")
    return lines


def write_outputs(result: dict, out: Path, command: str, commit: str,
                  prefix: str = "paper_study") -> dict:
    """prefix.md, prefix.json and the figures in out; returns the files."""
    out = Path(out)
    figures = plot_figures(result, out, prefix)
    page, details = f"{prefix}.md", DETAILS.format(prefix=prefix)
    write_text_atomic(out / page, "\n".join(
        page_lines(result, command, commit, figures, details=details)) + "\n")
    write_text_atomic(out / details, "\n".join(
        details_lines(result, command, commit, figures, page=page)) + "\n")
    saved = {**result, "command": command, "commit": commit}
    # Strict JSON (jq, JavaScript): a missing error is null, not NaN.
    write_text_atomic(out / f"{prefix}.json", json.dumps(_nan_to_null(saved), indent=1,
                                                         default=float, allow_nan=False))
    return {"page": str(out / page), "details": str(out / details),
            "json": str(out / f"{prefix}.json"),
            **{k: str(out / v) for k, v in figures.items()}}


def read_result(text: str) -> dict:
    """A study result from its JSON (write_outputs): the windows S of its pure and
    coupled cells as ints, as analyse gives them."""
    result = json.loads(text)
    for section in ("pure", "coupled"):
        result[section] = {name: int_windows(per_S) for name, per_S in result[section].items()}
    return result


def _nan_to_null(value):
    """value with every NaN (numpy scalars and arrays included) as None."""
    if isinstance(value, dict):
        return {k: _nan_to_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_nan_to_null(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value
