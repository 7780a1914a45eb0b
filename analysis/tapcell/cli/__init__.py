"""The ``tapcell`` command line: thin shells around the package's functions.

Every command prints a short human-readable table, or with ``--json`` the same
numbers as a JSON object.  Bad input ends with a one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np


class UsageError(Exception):
    """Bad input that the user can fix: printed as one line, exit code 2."""


def finite_float(text: str) -> float:
    """argparse type of every real-valued option: nan and inf are refused."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def _cmd_taps(args) -> dict:
    from ..dem.taptable import TapTableError, read_tap_table
    from ..dem.taptable import summarize_taps
    from ..pipeline.plots import plot_height
    try:
        table = read_tap_table(args.table)
    except (OSError, TapTableError) as err:
        raise UsageError(str(err)) from None
    result = summarize_taps(table)
    if args.plot:
        plot_height(table, args.plot)
        result["plot"] = args.plot
    return result


def _check_delta(delta, name="delta"):
    from ..theory.model import DELTA_MAX
    if not (0.0 < delta < DELTA_MAX):
        raise UsageError(f"--{name} must satisfy 0 < {name} < {DELTA_MAX}, got {delta}")


def _check_model_args(args):
    if args.M < 1:
        raise UsageError(f"--M must be a positive integer, got {args.M}")
    if not args.L > 0:
        raise UsageError(f"--L must be > 0, got {args.L}")


def _cmd_cij(args) -> dict:
    from ..theory.configurations import GROUPS
    from ..theory.pair_counts import pair_counts
    C = pair_counts()
    return {"groups": list(GROUPS), "C": C.tolist(), "sum": int(C.sum()),
            "row_sums": C.sum(axis=1).tolist()}


def _ensemble_result(ens) -> dict:
    from ..theory.edwards import rho_dict
    r = ens.results
    return {"delta": r.delta, "X": r.X, "M": r.M, "L": r.L, "model": r.model,
            "rho": rho_dict(r.rho), "A": rho_dict(r.mean_areas),
            "A_min": rho_dict(r.minimal_areas), "V_f": r.free_volume,
            "V_f_per_grain": r.free_volume_per_grain}


def _cmd_edwards(args) -> dict:
    from ..theory.edwards import EdwardsEnsemble, grand_canonical
    _check_delta(args.delta)
    _check_model_args(args)
    if not args.X > 0:
        raise UsageError(f"--X must be > 0, got {args.X}")
    ens = EdwardsEnsemble(args.delta, M=args.M, L=args.L, model=args.model,
                          areas=args.areas).compute(args.X)
    result = _ensemble_result(ens)
    if args.grand:
        g = grand_canonical(args.delta, args.X, M=args.M, L=args.L, model=args.model)
        result["grand"] = {"mean_N": g.mean_N, "most_probable_N": g.most_probable_N,
                           "N_range": [float(g.rows[0]), float(g.rows[-1])]}
    return result


def _coupled_result(res) -> dict:
    from ..theory.edwards import rho_dict
    halves = res.halves
    out = {"delta1": res.deltas[0], "delta2": res.deltas[1], "X": res.X,
           "coupling": res.coupling, "M": res.M, "L": res.L, "model": res.model,
           "rho": {k: rho_dict(h.rho) for k, h in halves.items()},
           "A": {k: rho_dict(h.mean_areas) for k, h in halves.items()},
           "height_loss": {k: h.height_loss for k, h in halves.items()},
           "V_f": {k: h.free_volume for k, h in halves.items()}}
    if "constraint_step" in res:
        out["constraint_step"] = res.constraint_step
    return out


def _cmd_coupled(args) -> dict:
    from ..theory.joint_ensemble import COUPLINGS, CoupledEnsemble, mean_compactivity
    for name in ("delta1", "delta2"):
        _check_delta(getattr(args, name), name)
    if args.M < 2:
        raise UsageError(f"--M must be an integer >= 2, got {args.M}")
    if not args.L > 0:
        raise UsageError(f"--L must be > 0, got {args.L}")
    for name in ("X", "X1", "X2"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise UsageError(f"--{name} must be > 0, got {value}")
    try:
        X = mean_compactivity(args.X, args.X1, args.X2)
    except ValueError as err:
        raise UsageError(str(err).replace("give X", "give --X").replace("X1 and X2",
                                                                         "--X1 and --X2"))
    couplings = COUPLINGS if args.coupling == "all" else (args.coupling,)
    results, ensembles = {}, {}
    for coupling in couplings:
        try:
            ens = CoupledEnsemble(args.delta1, args.delta2, M=args.M, L=args.L,
                                  model=args.model, coupling=coupling,
                                  method=args.method).compute(X)
        except (ArithmeticError, ValueError) as err:
            raise UsageError(f"coupling {coupling}: {err}") from None
        results[coupling] = _coupled_result(ens.results)
        ensembles[coupling] = ens.results
    if args.X1 is not None:
        from ..theory.joint_ensemble import paper_effect
        for coupling, r in results.items():
            r["X1"], r["X2"] = args.X1, args.X2
            # rho_a of each half alone (at its own X) and coupled: does the narrow half
            # order more and the wide half less, as the paper found?
            r["effect"] = dict(paper_effect(ensembles[coupling], args.X1, args.X2,
                                            model=args.model))
    return results[couplings[0]] if len(couplings) == 1 else {"couplings": results}


def _print_coupled(result: dict) -> None:
    rows = result["couplings"] if "couplings" in result else {result["coupling"]: result}
    for name, r in rows.items():
        print(f"coupling {name}: delta1 {r['delta1']} | delta2 {r['delta2']}, X {r['X']:.6g}")
        for half in ("1", "2"):
            rho = r["rho"][half]
            print(f"  half {half}: " + "  ".join(f"rho_{g}={rho[g]:.4f}" for g in "abcde") +
                  f"  height loss {r['height_loss'][half]:.4f} d_p")
        if "effect" in r:
            e = r["effect"]
            print(f"  alone (pure halves at X1, X2): rho_a {e['alone']['1']:.4f} | "
                  f"{e['alone']['2']:.4f}; narrow orders more and wide less: "
                  f"{'yes' if e['shows_effect'] else 'no'}")


def _fit_one(delta, rho_a, args) -> dict:
    from ..theory.edwards import PAPER_FIT_TOLERANCE, FitError, fit_compactivity
    kwargs = {"M": args.M, "L": args.L, "model": args.model, "areas": args.areas}
    try:
        X = fit_compactivity(delta, rho_a, **kwargs)
        X_halving = fit_compactivity(delta, rho_a, tolerance=PAPER_FIT_TOLERANCE, **kwargs)
    except FitError as err:
        raise UsageError(str(err)) from None
    return {"delta": delta, "rho_a": rho_a, "X": X, "X_halving": X_halving,
            "halving_tolerance": PAPER_FIT_TOLERANCE}


def _cmd_fit(args) -> dict:
    _check_delta(args.delta)
    _check_model_args(args)
    if args.table is None:
        if args.rho_a is None:
            raise UsageError("give --rho-a R or a per-tap TABLE with --column")
        if not 0 < args.rho_a < 1:
            raise UsageError(f"--rho-a must be in (0, 1), got {args.rho_a}")
        result = _fit_one(args.delta, args.rho_a, args)
        result["model"] = args.model
        return result
    return _fit_table(args)


def _fit_table(args) -> dict:
    """X per window of taps from the rho_a column of a per-tap table."""
    from ..dem.taptable import TapTableError, read_tap_table
    try:
        table = read_tap_table(args.table)
    except (OSError, TapTableError) as err:
        raise UsageError(str(err)) from None
    if args.column not in table:
        raise UsageError(f"--column '{args.column}' is not in {args.table} "
                         f"(columns: {' '.join(table)})")
    if args.window < 1:
        raise UsageError(f"--window must be >= 1, got {args.window}")
    taps, values = table["tap"], table[args.column]
    tapped = taps > 0
    taps, values = taps[tapped], values[tapped]
    windows = []
    for start in range(0, len(taps), args.window):
        chunk = slice(start, start + args.window)
        mean = float(values[chunk].mean())
        entry = {"first_tap": int(taps[chunk][0]), "last_tap": int(taps[chunk][-1]),
                 "rho_a": mean}
        try:
            entry.update(_fit_one(args.delta, mean, args))
        except UsageError as err:
            entry["error"] = str(err)
        windows.append(entry)
    return {"table": args.table, "column": args.column, "model": args.model,
            "windows": windows}


def _cmd_calibrate(args) -> dict:
    from ..theory.calibrate import DataFileError, calibrate, read_triples, write_preset
    try:
        triples = read_triples(args.data)
    except (OSError, DataFileError) as err:
        raise UsageError(str(err)) from None
    result = calibrate(triples, M=args.M, L=args.L)
    if args.write_preset:
        write_preset(result, args.write_preset,
                     source=f"tapcell calibrate {args.data} --M {args.M} --L {args.L}")
        result["preset_file"] = args.write_preset
    return result


def _format(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return "  ".join(f"{k}={_format(v)}" for k, v in value.items())
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return "\n  " + "\n  ".join(_format(v) for v in value)
    if isinstance(value, list):
        return "[" + ", ".join(_format(v) for v in value) + "]"
    return str(value)


def _cmd_classify(args) -> dict:
    from ..dem.classify import CellWalls
    from ..dem.configanalysis import ConfigGroupAnalysis
    from ..theory.configurations import GROUPS
    from ..dem.dump import dump_box_bounds
    try:
        bounds = dump_box_bounds(args.dump)
    except OSError as err:
        raise UsageError(str(err)) from None
    if not bounds:
        raise UsageError(f"{args.dump} has no dump frames")
    if not args.dp > 0:
        raise UsageError(f"--dp must be > 0, got {args.dp}")
    yfront, yrear = args.walls if args.walls else (bounds[0][1, 0], bounds[0][1, 1])
    if not yrear > yfront:
        raise UsageError(f"--walls needs yfront < yrear, got {yfront} {yrear}")
    walls = CellWalls(yfront, yrear, [tuple(r) for r in args.rear or []])
    try:
        ana = ConfigGroupAnalysis(args.dump, walls, args.dp, stripes=args.stripes,
                                  xranges=[tuple(r) for r in args.xrange or []]).run()
    except (ValueError, EOFError) as err:
        raise UsageError(str(err)) from None
    r = ana.results
    taps = list(range(len(r.step)))
    result = {"dump": args.dump, "frames": len(taps), "taps": [
        {"frame": k, "step": int(r.step[k]), "classified": int(r.classified[k]),
         "rho": {g: float(v) for g, v in zip(GROUPS, r.rho[k])},
         "A": {g: float(v) for g, v in zip(GROUPS, r.area[k])},
         "rear_fraction": float(r.rear_fraction[k]),
         "stripes": [{g: float(v) for g, v in zip(GROUPS, s)} for s in r.stripe_rho[k]],
         "ranges": [{"rho": {g: float(v) for g, v in zip(GROUPS, rr)}}
                    for rr in r.range_rho[k]]}
        for k in taps]}
    if args.plot_state or args.plot_rho:
        from ..pipeline.plots import plot_fractions, plot_state
        from ..dem.classify import classify_state
        from ..dem.dump import read_jammed_states
        if args.plot_state:
            states = read_jammed_states(args.dump)
            frame = args.frame if args.frame >= 0 else len(states) + args.frame
            if not 0 <= frame < len(states):
                raise UsageError(f"--frame {args.frame} is not in 0..{len(states) - 1}")
            s = states[frame]
            c = classify_state(s.positions, walls, s.box_hi[0] - s.box_lo[0], args.dp,
                               xlo=s.box_lo[0])
            plot_state(s.positions, s.radii, c.side, c.group, args.plot_state, dp=args.dp,
                       title=f"{Path(args.dump).name}: frame {frame} (step {s.step})")
            result["plot_state"] = args.plot_state
        if args.plot_rho:
            plot_fractions(np.arange(len(taps)), r.rho, args.plot_rho,
                           title=f"{Path(args.dump).name}: group fractions per jammed state")
            result["plot_rho"] = args.plot_rho
    return result


def _print_classify(result: dict) -> None:
    print(f"{result['dump']}: {result['frames']} jammed states")
    print(f"{'frame':>5} {'step':>9} {'classified':>10} " +
          " ".join(f"{'rho_' + g:>7}" for g in "abcde") + f" {'rear':>6}")
    for t in result["taps"]:
        print(f"{t['frame']:>5} {t['step']:>9} {t['classified']:>10} " +
              " ".join(f"{t['rho'][g]:>7.4f}" for g in "abcde") + f" {t['rear_fraction']:>6.3f}")
    for key in ("plot_state", "plot_rho"):
        if key in result:
            print(f"{key}: {result[key]}")


def _cmd_report(args) -> dict:
    from ..pipeline.run_report import make_report
    from ..dem.taptable import TapTableError
    for run in args.runs:
        for name in ("cell.txt", "taps.txt"):
            if not (Path(run) / name).exists():
                raise UsageError(f"{run}: no {name} (a run folder of tap_pure.in or "
                                 "tap_coupled.in is needed)")
    if args.window < 1:
        raise UsageError(f"--window must be >= 1, got {args.window}")
    try:
        summary = make_report(args.runs, Path(args.out), window=args.window,
                              snapshots=not args.no_snapshots)
    except (ValueError, TapTableError, OSError) as err:
        raise UsageError(str(err)) from None
    summary["report"] = str(Path(args.out) / "report.md")
    return summary


def _cmd_areas(args) -> dict:
    from ..theory.configurations import CONFIGURATIONS, GROUPS
    from ..theory.minimal_areas import group_area_coefficients, minimal_area_table
    from ..theory.model import minimal_areas
    _check_delta(args.delta)
    if args.starts < 1:
        raise UsageError(f"--starts must be >= 1, got {args.starts}")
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


def _print_areas(result: dict) -> None:
    print(f"minimal Voronoi areas (d_p^2) at delta = {result['delta']}")
    print(f"{'#':>3} {'ring':>7} {'group':>5} {'A_min':>9} {'paper A_group':>14}")
    for r in result["configurations"]:
        print(f"{r['configuration']:>3} {r['ring']:>7} {r['group']:>5} {r['A_min']:>9.5f} "
              f"{r['A_group_paper']:>14.5f}")
    print("group areas, computed (multiplicity-weighted): " +
          "  ".join(f"{g}={v:.5f}" for g, v in result["A_group_computed"].items()))
    print("group areas, paper's approximation:            " +
          "  ".join(f"{g}={v:.5f}" for g, v in result["A_group_paper"].items()))


def _cmd_mc(args) -> dict:
    from ..theory.montecarlo import flip_statistics, order_parameter_curve, plot_curves
    for delta in args.delta:
        _check_delta(delta)
    if args.size < 3:
        raise UsageError(f"--size must be >= 3, got {args.size}")
    if args.runs < 1:
        raise UsageError(f"--runs must be >= 1, got {args.runs}")
    if len(args.dA) == 3 and args.dA_range:
        lo, hi, step = args.dA
        if not step > 0 or hi < lo:
            raise UsageError("--dA-range needs LO HI STEP with STEP > 0 and HI >= LO")
        thresholds = list(np.arange(lo, hi + step / 2, step))
    else:
        thresholds = args.dA
    def per_configuration(delta):
        if args.areas == "paper":
            return None
        from ..theory.minimal_areas import minimal_area_table
        return minimal_area_table(delta)
    if args.temperature:
        from ..theory.montecarlo import temperature_curve
        for t in args.temperature:
            if not (t > 0 and np.isfinite(t)):
                raise UsageError(f"--temperature must be finite numbers > 0, got {t}")
        curves = [temperature_curve(d, args.temperature, runs=args.runs, size=args.size,
                                    seed=args.seed, per_configuration=per_configuration(d))
                  for d in args.delta]
    else:
        curves = [order_parameter_curve(d, thresholds, runs=args.runs, size=args.size,
                                        seed=args.seed, per_configuration=per_configuration(d),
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


def _print_mc(result: dict) -> None:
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


def _cmd_experiment(args) -> dict:
    import shlex
    import subprocess
    from ..dem.runfolder import RunFolderError
    from ..dem.runner import REPO, RunError
    from ..pipeline.coupling_experiment import CouplingExperiment
    from ..pipeline.coupling_report import write_outputs
    protocol = _deck_variables(args.var, ("taps", "out", "resume", "delta", "delta1",
                                          "delta2", "ngrains"))
    try:
        exp = CouplingExperiment(args.dir, taps=args.taps, grains=args.grains,
                                 delta1=args.delta1, delta2=args.delta2, window=args.window,
                                 ranks=args.ranks, protocol=protocol, model=args.model,
                                 lmp=args.lmp, mpirun=args.mpirun, decks=args.decks,
                                 echo=lambda m: print(f"experiment: {m}", flush=True))
    except ValueError as err:
        raise UsageError(str(err)) from None
    if args.analyse_only and (args.dem_only or args.cell):
        raise UsageError("--analyse-only excludes --dem-only and --cell")
    try:
        exp.run(dem=not args.analyse_only, analyse=not (args.dem_only or args.cell),
                only=args.cell)
    except (RunError, RunFolderError, OSError, ValueError) as err:
        raise UsageError(str(err)) from None
    if not exp.results.windows:
        return {"dem": exp.results.actions, "dem_seconds": exp.results.dem_seconds}
    commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    files = write_outputs(exp, args.out, "tapcell experiment " + shlex.join(args.argv),
                          commit, prefix=args.prefix)
    if args.compare_with:
        from ..pipeline.coupling_report import height_comparison
        try:
            other = json.loads(Path(args.compare_with).read_text())
        except (OSError, ValueError) as err:
            raise UsageError(f"--compare-with: {err}") from None
        this = json.loads((Path(args.out) / f"{args.prefix}.json").read_text())
        for S, names in files.items():
            lines = height_comparison(this, other, S, f"`{args.compare_with}` "
                                      f"({other.get('grains')} grains)")
            with open(names["table"], "a") as table:
                table.write("\n".join(["", *lines]))
    return {"files": {str(k): v for k, v in files.items()},
            "best": {str(S): w.best for S, w in exp.results.windows.items()},
            "scores": {str(S): w.scores for S, w in exp.results.windows.items()}}


def _cmd_carry(args) -> dict:
    """Pack stopped runs into a carry folder, or unpack one to resume (tapcell.carry)."""
    from ..dem.carry import CarryError, pack, unpack
    from ..dem.runfolder import RunFolderError
    source, target = ((args.dir, args.carry) if args.action == "pack"
                      else (args.carry, args.dir))
    if not Path(source).is_dir():
        raise UsageError(f"{'--dir' if args.action == 'pack' else '--carry'}: "
                         f"no folder {source}")
    echo = lambda m: print(m, flush=True)
    try:
        done = (pack if args.action == "pack" else unpack)(source, target, echo=echo)
    except (CarryError, RunFolderError, OSError, ValueError) as err:
        raise UsageError(str(err)) from None
    return {"action": args.action, "taps": done}


def _dem_options(p) -> None:
    """How a DEM run is started: lmp, its decks, mpirun or srun."""
    p.add_argument("--lmp", default="lmp", help="the lmp to run (default: lmp on PATH)")
    p.add_argument("--decks", default=None,
                   help="folder of tap_pure.in and tap_coupled.in (default: inputs/ of the "
                        "checkout tapcell is installed from)")
    p.add_argument("--mpirun", default="mpirun", help="mpirun, or srun on Slurm")


def _deck_variables(pairs, reserved) -> dict:
    """--var NAME VALUE pairs as deck variables; the reserved ones the command sets."""
    out = {}
    for name, value in pairs or []:
        if name in reserved:
            raise UsageError(f"--var {name}: set by the command itself")
        out[name] = value
    return out


def _cmd_dem(args) -> dict:
    """One DEM run, started, resumed or skipped (the workflow's rule dem)."""
    import time
    from ..dem.runfolder import taps_done
    from ..dem.runner import RunError, cell_from_name, run_cell
    try:
        cell = cell_from_name(args.cell)
    except ValueError as err:
        raise UsageError(f"--cell: {err}") from None
    if args.taps < 1:
        raise UsageError(f"--taps must be >= 1, got {args.taps}")
    if args.ranks < 1:
        raise UsageError(f"--ranks must be >= 1, got {args.ranks}")
    protocol = {"ngrains": args.grains, "restart_every": 1}
    if args.seed is not None:
        protocol["seed"] = args.seed
    protocol.update(_deck_variables(args.var, ("taps", "out", "resume", "delta", "delta1",
                                               "delta2")))
    folder = Path(args.dir)
    start = time.time()
    status = {"cell": args.cell, "dir": str(folder), "taps": args.taps,
              "seed": args.seed, "ranks": args.ranks}
    if "SLURM_JOB_ID" in os.environ:     # the scheduler's record of this run
        status["slurm_job"] = int(os.environ["SLURM_JOB_ID"])
    try:
        status["action"] = run_cell(cell, folder, args.taps, protocol, args.ranks,
                                    args.lmp, args.mpirun,
                                    echo=lambda m: print(f"dem: {m}", flush=True),
                                    decks=args.decks)
        status["status"] = "ok"
    except (RunError, OSError) as err:
        status["status"] = "failed"
        status["error"] = str(err)
        screen = folder / "screen.txt"
        status["log"] = str(screen)
        status["log_tail"] = (screen.read_text(errors="replace").splitlines()[-20:]
                              if screen.exists() else [])
    status["taps_done"] = taps_done(folder)
    status["seconds"] = time.time() - start
    if args.status:
        Path(args.status).write_text(json.dumps(status, indent=1))
    elif status["status"] != "ok":
        raise UsageError(status["error"])
    return status


def _print_plain(result: dict) -> None:
    for key, value in result.items():
        print(f"{key}: {_format(value)}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tapcell", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("cij", help="the pair-count matrix C_ij (SM Sec. III), computed")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_cij)

    def model_options(p):
        p.add_argument("--model", default="paper", choices=["paper", "text"],
                       help="model conventions (default: paper, calibrated; text: literal)")
        p.add_argument("--M", type=int, default=6000, help="number of grains (6000)")
        p.add_argument("--L", type=finite_float, default=69.0, help="cell length in d_p (69)")
        p.add_argument("--areas", choices=["paper", "computed"], default="paper",
                       help="group areas: the paper's approximations or computed minima")
        p.add_argument("--json", action="store_true")

    p = sub.add_parser("edwards", help="<rho_i>, <A_i>, <V_f> of the pure cell at X")
    p.add_argument("--delta", type=finite_float, required=True)
    p.add_argument("--X", type=finite_float, required=True, help="compactivity")
    p.add_argument("--grand", action="store_true",
                   help="also sum Z(N) over grains per row N and report <N>")
    model_options(p)
    p.set_defaults(func=_cmd_edwards)

    p = sub.add_parser("coupled", help="joint ensemble of the coupled cell: rho_i per half")
    p.add_argument("--delta1", type=finite_float, required=True, help="delta of half 1")
    p.add_argument("--delta2", type=finite_float, required=True, help="delta of half 2")
    p.add_argument("--X", type=finite_float, help="compactivity")
    p.add_argument("--X1", type=finite_float, help="pure compactivity of half 1 (with --X2: mean)")
    p.add_argument("--X2", type=finite_float, help="pure compactivity of half 2")
    p.add_argument("--coupling", default="equal-height",
                   choices=["independent", "equal-height", "equal-c", "all"])
    p.add_argument("--method", choices=["fast", "exact"], default="fast",
                   help="fast (saddle point and quadrature) or exact (small M)")
    p.add_argument("--model", default="paper", choices=["paper", "text"])
    p.add_argument("--M", type=int, default=6000, help="grains of the whole cell (6000)")
    p.add_argument("--L", type=finite_float, default=69.0, help="cell length in d_p (69)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_coupled, printer=_print_coupled)

    p = sub.add_parser("dem", help="one DEM run of a cell: started, resumed or skipped")
    p.add_argument("--cell", required=True, help="pure_DELTA or coupled_DELTA1_DELTA2")
    p.add_argument("--dir", required=True, help="the run's folder")
    p.add_argument("--taps", type=int, required=True, help="taps S")
    p.add_argument("--grains", type=int, default=6000)
    p.add_argument("--seed", type=int, help="prime > 10000 (the realisation)")
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"))
    _dem_options(p)
    p.add_argument("--status", help="write the outcome here as JSON and exit 0 even when "
                                    "the run failed (a failed run does not stop a workflow)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_dem)

    p = sub.add_parser("experiment", help="the coupling experiment: DEM runs (resumable), "
                       "fits, joint-ensemble predictions, table and figure")
    p.add_argument("--dir", required=True, help="folder of the DEM runs (one per cell)")
    p.add_argument("--taps", type=int, nargs="+", default=[100],
                   help="windows end at these S; the runs go to the largest (100)")
    p.add_argument("--grains", type=int, default=6000, help="grains per cell (6000)")
    p.add_argument("--delta1", type=finite_float, default=0.2, help="narrow half (0.2)")
    p.add_argument("--delta2", type=finite_float, default=0.3, help="wide half (0.3)")
    p.add_argument("--window", type=int, default=10, help="taps averaged per window (10)")
    p.add_argument("--ranks", type=int, default=1, help="MPI ranks per DEM run (1)")
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="a further deck variable, e.g. --var energy 3 (repeat)")
    p.add_argument("--model", default="paper", choices=["paper", "text"])
    p.add_argument("--out", default="docs/results", help="folder for tables and figures")
    p.add_argument("--prefix", default="coupling", help="file name prefix (coupling)")
    p.add_argument("--analyse-only", action="store_true", help="no DEM: analyse the runs there")
    p.add_argument("--compare-with", metavar="JSON",
                   help="another experiment's coupling.json (e.g. the full cell, to show that "
                        "a shorter cell's statistics do not depend on height)")
    p.add_argument("--dem-only", action="store_true", help="the DEM runs, no analysis")
    p.add_argument("--cell", action="append",
                   help="run only this cell (pure_D, coupled_D1_D2; repeat), no analysis: "
                        "to spread the cells over cores or machines")
    _dem_options(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_experiment)

    p = sub.add_parser("carry", help="pack stopped DEM runs into a folder small enough to "
                       "commit (restart, table, row counts), or unpack one to resume")
    p.add_argument("action", choices=["pack", "unpack"])
    p.add_argument("--dir", required=True, help="the folder of the runs (one per cell)")
    p.add_argument("--carry", required=True, help="the carry folder")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_carry)

    p = sub.add_parser("fit", help="compactivity X for a measured rho_a")
    p.add_argument("--delta", type=finite_float, required=True)
    p.add_argument("--rho-a", type=finite_float, dest="rho_a")
    p.add_argument("table", nargs="?", help="a per-tap table instead of --rho-a")
    p.add_argument("--column", default="c_cg[2]",
                   help="the table's column holding rho_a (default c_cg[2]: the decks' "
                        "compute configgroups, whose 2nd value is rho_a)")
    p.add_argument("--window", type=int, default=10, help="taps per window (10)")
    model_options(p)
    p.set_defaults(func=_cmd_fit)

    p = sub.add_parser("calibrate", help="fit s and lambda to (delta, X, rho_a) triples")
    p.add_argument("data", help="file of 'delta X rho_a [S]' rows")
    p.add_argument("--M", type=int, default=6000)
    p.add_argument("--L", type=finite_float, default=69.0)
    p.add_argument("--write-preset", help="write the result as a model preset (JSON)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser("mc", help="Monte Carlo spin model: rho_a against dA (Fig. 5)")
    p.add_argument("--delta", type=finite_float, nargs="+", default=[0.2, 0.3])
    p.add_argument("--dA", type=finite_float, nargs="+", default=[-2, -1, -0.5, 0, 0.5, 1, 1.5, 2],
                   help="thresholds in units of A1 - A2 (or LO HI STEP with --dA-range)")
    p.add_argument("--dA-range", action="store_true")
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--size", type=int, default=120, help="lattice of size x size grains")
    p.add_argument("--seed", type=int, default=15485863)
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
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_mc, printer=_print_mc)

    p = sub.add_parser("report", help="figures and a Markdown summary of DEM runs")
    p.add_argument("runs", nargs="+", help="run folders (the decks' out folders)")
    p.add_argument("--out", default="report", help="folder for report.md and the PNGs")
    p.add_argument("--window", type=int, default=10, help="average over the last taps (10)")
    p.add_argument("--no-snapshots", action="store_true", help="skip the state pictures")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_report,
                   printer=lambda r: print(f"report: {r['report']} ({len(r['runs'])} runs)"))

    p = sub.add_parser("areas", help="minimal Voronoi area of each configuration at delta")
    p.add_argument("--delta", type=finite_float, required=True)
    p.add_argument("--starts", type=int, default=30, help="random starts per configuration")
    p.add_argument("--seed", type=int, default=15485863)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_areas, printer=_print_areas)

    p = sub.add_parser("classify", help="configurations of every jammed state of a dump")
    p.add_argument("dump", help="a per-tap dump (one frame per jammed state)")
    p.add_argument("--dp", type=finite_float, default=0.002, help="grain diameter, m (0.002)")
    p.add_argument("--walls", type=finite_float, nargs=2, metavar=("YFRONT", "YREAR"),
                   help="wall positions, m (default: the dump's y bounds)")
    p.add_argument("--rear", type=finite_float, nargs=3, action="append",
                   metavar=("XLO", "XHI", "YREAR"), help="rear wall in an x-range (repeat)")
    p.add_argument("--xrange", type=finite_float, nargs=2, action="append", metavar=("XLO", "XHI"),
                   help="measure this x-range on its own (repeat; XLO > XHI wraps)")
    p.add_argument("--stripes", type=int, default=9)
    p.add_argument("--plot-state", help="PNG of a jammed state (see --frame)")
    p.add_argument("--frame", type=int, default=-1, help="frame for --plot-state (-1: last)")
    p.add_argument("--plot-rho", help="PNG of rho_i against tap")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_classify, printer=_print_classify)

    p = sub.add_parser("taps", help="summarise a per-tap table written by fix tap")
    p.add_argument("table", help="the table file (fix tap ... file PATH)")
    p.add_argument("--plot", help="write height against tap number to this PNG")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_taps)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[2:] if argv is None else argv[1:])
    try:
        result = args.func(args)
    except (UsageError, ValueError) as err:
        # A value the library refuses (ValueError names it) is the user's to fix, too:
        # one line and exit code 2, never a traceback.
        print(f"tapcell {args.command}: error: {err}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(result, indent=1))
    else:
        getattr(args, "printer", _print_plain)(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
