"""The commands of the theory: cij, edwards, fit, calibrate, mc, areas (and, from
coupled_commands, coupled and readings in their place after edwards)."""

from __future__ import annotations

import numpy as np

from ..defaults import GRAINS, LENGTH, SEED
from ..dem.taptable import read_tap_table
from ..theory.calibrate import calibrate, read_triples, write_preset
from ..theory.configurations import CONFIGURATIONS, GROUPS
from ..theory.edwards import (PAPER_FIT_TOLERANCE, EdwardsEnsemble, FitError, fit_compactivity,
                              grand_canonical, rho_dict)
from ..theory.minimal_areas import STARTS, group_area_coefficients, minimal_area_table
from ..theory.model import minimal_areas
from ..theory.pair_counts import pair_counts
from . import coupled_commands
from .common import (DELTA_HELP, UNITS, UsageError, areas_parent, check_model_args,
                     delta_option, finite_float, json_parent, model_parent, quiet_progress,
                     require)


#: what --grand prints with its numbers (docs/methods.md, "Grand canonical check")
GRAND_CAVEAT = ("an artefact of the formula as written: ln Z(N) falls monotonically with "
                "N for both presets, so <N> sits at the smallest N summed, not at L; the "
                "paper and every other command use N = L (canonical)")


def cmd_cij(args) -> dict:
    C = pair_counts()
    return {"groups": list(GROUPS), "C": C.tolist(), "sum": int(C.sum()),
            "row_sums": C.sum(axis=1).tolist()}


def _ensemble_result(ens) -> dict:
    r = ens.results
    return {"delta": r.delta, "X": r.X, "M": r.M, "L": r.L, "model": r.model,
            "rho": rho_dict(r.rho), "A": rho_dict(r.mean_areas),
            "A_min": rho_dict(r.minimal_areas), "V_f": r.free_volume,
            "V_f_per_grain": r.free_volume_per_grain}


def cmd_edwards(args) -> dict:
    delta_option(args.delta)
    check_model_args(args)
    require(args.X > 0, f"--X must be > 0, got {args.X}")
    ens = EdwardsEnsemble(args.delta, M=args.M, L=args.L, model=args.model,
                          areas=args.areas).compute(args.X)
    result = _ensemble_result(ens)
    if args.grand:
        g = grand_canonical(args.delta, args.X, M=args.M, L=args.L, model=args.model)
        result["grand"] = {"caveat": GRAND_CAVEAT,
                           "mean_N": g.mean_N, "most_probable_N": g.most_probable_N,
                           "N_range": [float(g.rows[0]), float(g.rows[-1])]}
    return result


def _fit_one(delta, rho_a, args) -> dict:
    kwargs = {"M": args.M, "L": args.L, "model": args.model, "areas": args.areas}
    X = fit_compactivity(delta, rho_a, **kwargs)
    X_halving = fit_compactivity(delta, rho_a, tolerance=PAPER_FIT_TOLERANCE, **kwargs)
    return {"delta": delta, "rho_a": rho_a, "X": X, "X_halving": X_halving,
            "halving_tolerance": PAPER_FIT_TOLERANCE}


def _delta_of_table(args) -> None:
    """delta from the cell.txt beside the table, when there is one: a --delta that
    contradicts it is refused, and a coupled cell's table is not a pure cell's."""
    from pathlib import Path
    from ..dem.runfolder import read_cell
    where = Path(args.table).parent / "cell.txt"
    if not where.exists():
        require(args.delta is not None, f"--delta is needed: no cell.txt beside {args.table}")
        return
    cell = read_cell(where.parent)
    if cell.kind != "pure":
        raise UsageError(f"{args.table} is the coupled cell {cell['delta1']:g}|"
                         f"{cell['delta2']:g}'s ({where}): its rho_a is the whole cell's; fit "
                         "each half's rho_a with --delta and --rho-a")
    if args.delta is not None and abs(args.delta - cell["delta"]) > 1e-12:
        raise UsageError(f"--delta {args.delta:g} contradicts {where} (delta "
                         f"{cell['delta']:g}): leave it out, the run's cell.txt gives it")
    args.delta = cell["delta"]


def cmd_fit(args) -> dict:
    if args.table is not None:
        _delta_of_table(args)
    require(args.delta is not None, "--delta is needed with --rho-a")
    delta_option(args.delta)
    check_model_args(args)
    if args.table is None:
        require(args.rho_a is not None, "give --rho-a R or a per-tap TABLE with --column")
        require(0 < args.rho_a < 1, f"--rho-a must be in (0, 1), got {args.rho_a}")
        result = _fit_one(args.delta, args.rho_a, args)
        result["model"] = args.model
        return result
    return _fit_table(args)


def _fit_table(args) -> dict:
    """X per window of taps from the rho_a column of a per-tap table."""
    table = read_tap_table(args.table)
    require(args.column in table, f"--column '{args.column}' is not in {args.table} "
                                  f"(columns: {' '.join(table)})")
    require(args.window >= 1, f"--window must be >= 1, got {args.window}")
    taps, values = table["tap"], table[args.column]
    tapped = taps > 0
    taps, values = taps[tapped], values[tapped]
    require(args.window <= len(taps), f"--window {args.window} is longer than the run: "
            f"{args.table} has {len(taps)} taps")
    windows = []
    # whole windows only: a last one of fewer taps would be a mean over another length
    for start in range(0, len(taps) - args.window + 1, args.window):
        chunk = slice(start, start + args.window)
        mean = float(values[chunk].mean())
        entry = {"first_tap": int(taps[chunk][0]), "last_tap": int(taps[chunk][-1]),
                 "rho_a": mean}
        try:
            entry.update(_fit_one(args.delta, mean, args))
        except FitError as err:
            entry["error"] = str(err)
        windows.append(entry)
    return {"table": args.table, "column": args.column, "model": args.model,
            "windows": windows, "taps_left_out": int(len(taps) % args.window)}


def cmd_calibrate(args) -> dict:
    result = calibrate(read_triples(args.data), M=args.M, L=args.L,
                       progress=quiet_progress("calibrate", args))
    if args.write_preset:
        write_preset(result, args.write_preset,
                     source=f"tapcell calibrate {args.data} --M {args.M} --L {args.L}")
        result["preset_file"] = args.write_preset
    return result


def _say_if_not_cached(command, delta, starts, seed, args) -> None:
    """One line before the minimal areas of a width are computed (tens of seconds, then
    cached for every command that uses them)."""
    from ..theory.minimal_areas import cache_path
    say = quiet_progress(command, args)
    path = cache_path(delta, starts, seed)
    if say and not path.exists():
        say(f"minimising the 13 configurations' areas at delta {delta:g} ({starts} starts "
            f"each, about 30 s; kept in {path.parent} for the next command)")


def cmd_areas(args) -> dict:
    delta_option(args.delta)
    require(args.starts >= 1, f"--starts must be >= 1, got {args.starts}")
    _say_if_not_cached("areas", args.delta, args.starts, args.seed, args)
    table = minimal_area_table(args.delta, starts=args.starts, seed=args.seed)
    paper = minimal_areas(args.delta)
    computed = minimal_areas(args.delta, group_area_coefficients(
        args.delta, starts=args.starts, seed=args.seed))
    rows = [{"configuration": c, "ring": CONFIGURATIONS[c][0], "group": CONFIGURATIONS[c][1],
             "A_min": float(table[c - 1]),
             "A_group_paper": float(paper[GROUPS.index(CONFIGURATIONS[c][1])])}
            for c in range(1, 14)]
    return {"delta": args.delta, "configurations": rows,
            "A_group_computed": {g: float(v) for g, v in zip(GROUPS, computed)},
            "A_group_paper": {g: float(v) for g, v in zip(GROUPS, paper)}}


def print_areas(result: dict) -> None:
    print(f"minimal Voronoi areas (d_p^2) at delta = {result['delta']}")
    print(f"{'#':>3} {'ring':>7} {'group':>5} {'A_min':>9} {'paper A_group':>14}")
    for r in result["configurations"]:
        print(f"{r['configuration']:>3} {r['ring']:>7} {r['group']:>5} {r['A_min']:>9.5f} "
              f"{r['A_group_paper']:>14.5f}")
    print("group areas, computed (multiplicity-weighted): " +
          "  ".join(f"{g}={v:.5f}" for g, v in result["A_group_computed"].items()))
    print("group areas, paper's approximation:            " +
          "  ".join(f"{g}={v:.5f}" for g, v in result["A_group_paper"].items()))


def cmd_mc(args) -> dict:
    # here, not at the top: numba's import would slow every tapcell command's start
    from ..theory.montecarlo import (flip_statistics, order_parameter_curve, plot_curves,
                                     temperature_curve)
    for delta in args.delta:
        delta_option(delta)
    require(args.size >= 3, f"--size must be >= 3, got {args.size}")
    require(args.runs >= 1, f"--runs must be >= 1, got {args.runs}")
    if args.dA_range:
        require(len(args.dA) == 3, f"--dA-range needs --dA LO HI STEP, got {len(args.dA)} "
                                   "number(s)")
        lo, hi, step = args.dA
        require(step > 0 and hi >= lo, "--dA-range needs LO HI STEP with STEP > 0 and HI >= LO")
        thresholds = list(np.arange(lo, hi + step / 2, step))
    else:
        thresholds = args.dA

    say = quiet_progress("mc", args)

    def per_configuration(delta):
        if args.areas == "paper":
            return None
        _say_if_not_cached("mc", delta, STARTS, SEED, args)
        return minimal_area_table(delta)

    def announced(delta):
        if say:
            say(f"delta {delta:g}: {args.runs} runs of {args.size} x {args.size} grains"
                " (the first compiles the kernel, numba, once per machine)")
        return delta

    if args.temperature:
        for t in args.temperature:
            require(t > 0 and np.isfinite(t),
                    f"--temperature must be finite numbers > 0, got {t}")
        curves = [temperature_curve(announced(d), args.temperature, runs=args.runs,
                                    size=args.size, seed=args.seed,
                                    per_configuration=per_configuration(d))
                  for d in args.delta]
    else:
        curves = [order_parameter_curve(announced(d), thresholds, runs=args.runs,
                                        size=args.size, seed=args.seed,
                                        per_configuration=per_configuration(d),
                                        rule_at_zero=args.rule_at_zero)
                  for d in args.delta]
    result = {"curves": curves, "areas": args.areas, "rule_at_zero": args.rule_at_zero}
    if args.flips:
        # In random states (every neighbourhood equally likely: the "average
        # neighbourhood") and in states relaxed at dA = 0 for 50 sweeps.
        result["flip_change_per_group"] = [
            {"delta": d, "state": state, **dict(zip("abcde", flip_statistics(
                d, size=args.size, seed=args.seed, sweeps=sweeps,
                per_configuration=per_configuration(d))["mean_change"]))}
            for d in args.delta for state, sweeps in (("random", 0.0), ("relaxed dA=0", 50.0))]
    if args.plot:
        plot_curves(curves, args.plot)
        result["plot"] = args.plot
    return result


def print_mc(result: dict) -> None:
    for curve in result["curves"]:
        print(f"delta = {curve['delta']}: {curve['runs']} runs on {curve['size']}^2 grains")
        key = "T" if "T" in curve else "dA"
        print(f"{key + '/(A1-A2)':>11} {'rho_a':>8} {'std':>8} {'sweeps':>7}")
        for row in zip(curve[key], curve["rho_a"], curve["rho_a_std"], curve["sweeps"]):
            print(f"{row[0]:>11.3f} {row[1]:>8.4f} {row[2]:>8.4f} {row[3]:>7.0f}")
    for flips in result.get("flip_change_per_group", []):
        print(f"mean area change of a flip (A1 - A2), delta {flips['delta']}, "
              f"{flips['state']} states: " +
              "  ".join(f"{g}={flips[g]:+.3f}" for g in "abcde"))
    if "plot" in result:
        print(f"plot: {result['plot']}")


def add_parsers(sub) -> None:
    json_, model, areas = json_parent(), model_parent(), areas_parent()

    p = sub.add_parser("cij", parents=[json_],
                       help="the pair-count matrix C_ij (SM Sec. III), computed")
    p.set_defaults(func=cmd_cij)

    p = sub.add_parser("edwards", parents=[model, areas, json_],
                       help="<rho_i>, <A_i>, <V_f> of the pure cell at X", epilog=UNITS)
    p.add_argument("--delta", type=finite_float, required=True, help=DELTA_HELP)
    p.add_argument("--X", type=finite_float, required=True, help="compactivity, d_p^3")
    p.add_argument("--grand", action="store_true",
                   help="also sum Z(N) over grains per row N and report <N> (an artefact "
                        "of the formula as written: see docs/methods.md)")
    p.set_defaults(func=cmd_edwards)

    coupled_commands.add_parsers(sub, json_)

    p = sub.add_parser("fit", parents=[model, areas, json_],
                       help="compactivity X for a measured rho_a", epilog=UNITS)
    p.add_argument("--delta", type=finite_float,
                   help="cell width (1 + delta) d_p; with a TABLE, the run's cell.txt beside it")
    p.add_argument("--rho-a", type=finite_float, dest="rho_a",
                   help="the measured order parameter rho_a, 0 < rho_a < 1")
    p.add_argument("table", nargs="?", help="a per-tap table instead of --rho-a")
    p.add_argument("--column", default="c_cg[2]",
                   help="the table's column holding rho_a (default c_cg[2]: the decks' "
                        "compute configgroups, whose 2nd value is rho_a)")
    p.add_argument("--window", type=int, default=10, help="taps per window (10)")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("calibrate", parents=[json_],
                       help="fit s and lambda to (delta, X, rho_a) triples")
    p.add_argument("data", help="file of 'delta X rho_a [S]' rows")
    p.add_argument("--M", type=int, default=GRAINS, help="grains of the cells")
    p.add_argument("--L", type=finite_float, default=float(LENGTH), help="cell length, d_p")
    p.add_argument("--write-preset", help="write the result as a model preset (JSON)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("mc", parents=[json_],
                       help="Monte Carlo spin model: rho_a against dA (Fig. 5)")
    p.add_argument("--delta", type=finite_float, nargs="+", default=[0.2, 0.3],
                   help="cell widths (1 + delta) d_p, one curve each")
    p.add_argument("--dA", type=finite_float, nargs="+", default=[-2, -1, -0.5, 0, 0.5, 1, 1.5, 2],
                   help="thresholds in units of A1 - A2 (or LO HI STEP with --dA-range)")
    p.add_argument("--dA-range", action="store_true", help="--dA is LO HI STEP")
    p.add_argument("--runs", type=int, default=10, help="independent runs per point")
    p.add_argument("--size", type=int, default=120, help="lattice of size x size grains")
    p.add_argument("--seed", type=int, default=SEED, help="random seed")
    p.add_argument("--areas", choices=["computed", "paper"], default="computed",
                   help="minimal areas per configuration (tapcell areas; the paper's "
                        "Methods; default), or the paper's five group areas")
    p.add_argument("--temperature", type=finite_float, nargs="+",
                   help="Metropolis flips at these temperatures (units of A1 - A2) instead "
                        "of the energy control dA: rho_a against T")
    p.add_argument("--rule-at-zero", choices=["strict", "inclusive"], default="strict",
                   help="at dA = 0, accept a flip whose area change is exactly 0? strict "
                        "(no; Methods: 'less than') or inclusive; dA < 0 is always strict, "
                        "dA > 0 inclusive (the paper's text)")
    p.add_argument("--flips", action="store_true",
                   help="also the mean area change of a flip per group")
    p.add_argument("--plot", help="PNG of rho_a against dA")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_mc, printer=print_mc)

    p = sub.add_parser("areas", parents=[json_],
                       help="minimal Voronoi area of each configuration at delta")
    p.add_argument("--delta", type=finite_float, required=True, help=DELTA_HELP)
    p.add_argument("--starts", type=int, default=STARTS,
                   help=f"random starts per configuration ({STARTS}: the table mc and "
                        "edwards --areas computed use, one cache for all)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--seed", type=int, default=SEED, help="random seed")
    p.set_defaults(func=cmd_areas, printer=print_areas)
