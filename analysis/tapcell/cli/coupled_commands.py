"""The commands of the coupled cell's theory: coupled (the joint ensemble, every
registered coupling) and readings (the readings of the paper's joint calculation)."""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..theory import joint_readings, reading_comparison
from ..theory.edwards import rho_dict
from ..theory.joint_ensemble import COUPLINGS, METHODS, CoupledEnsemble, paper_effect
from .common import (UNITS, UsageError, check_model_args, delta_option, finite_float,
                     model_parent, quiet_progress, require)


def _coupled_result(res) -> dict:
    halves = res.halves
    out = {"delta1": res.deltas[0], "delta2": res.deltas[1], "X": res.X,
           "coupling": res.coupling, "M": res.M, "L": res.L, "model": res.model,
           "rho": {k: rho_dict(h.rho) for k, h in halves.items()},
           "A": {k: rho_dict(h.mean_areas) for k, h in halves.items()},
           "height_loss": {k: h.height_loss for k, h in halves.items()},
           "V_f": {k: h.free_volume for k, h in halves.items()},
           "X_half": {k: h.X for k, h in halves.items()},
           "grains": {k: h.grains for k, h in halves.items()},
           "grains_per_half_row": {k: h.grains_per_half_row for k, h in halves.items()},
           "top": {k: h.top for k, h in halves.items()}}
    for extra in ("constraint_step", "tension"):
        if extra in res:
            out[extra] = res[extra]
    return out


def cmd_coupled(args) -> dict:
    for name in ("delta1", "delta2"):
        delta_option(getattr(args, name), f"--{name}")
    check_model_args(args, M_min=2)
    for name in ("X", "X1", "X2"):
        value = getattr(args, name)
        require(value is None or value > 0, f"--{name} must be > 0, got {value}")
    if args.coupling == "all":
        # own-x needs each half's X: with one X given it is left out
        couplings = tuple(name for name, c in COUPLINGS.items()
                          if not c.own_compactivity or args.X1 is not None)
    else:
        couplings = (args.coupling,)
    results, ensembles = {}, {}
    for coupling in couplings:
        try:
            ens = CoupledEnsemble(args.delta1, args.delta2, M=args.M, L=args.L,
                                  model=args.model, coupling=coupling,
                                  method=args.method).compute(X=args.X, X1=args.X1,
                                                              X2=args.X2)
        except ParameterError as err:
            raise UsageError(err.named(lambda field: f"--{field}")) from None
        except (ArithmeticError, ValueError) as err:
            raise UsageError(f"coupling {coupling}: {err}") from None
        results[coupling] = _coupled_result(ens.results)
        ensembles[coupling] = ens.results
    if args.X1 is not None:
        for coupling, r in results.items():
            r["X1"], r["X2"] = args.X1, args.X2
            # rho_a of each half alone (at its own X) and coupled: does the narrow half
            # order more and the wide half less, as the paper found?
            r["effect"] = dict(paper_effect(ensembles[coupling], args.X1, args.X2,
                                            model=args.model))
    return results[couplings[0]] if len(couplings) == 1 else {"couplings": results}


def print_coupled(result: dict) -> None:
    rows = result["couplings"] if "couplings" in result else {result["coupling"]: result}
    for name, r in rows.items():
        X = r["X_half"]
        X_text = (f"X {r['X']:.6g}" if X["1"] == X["2"]
                  else f"X {X['1']:.6g} | {X['2']:.6g} (each half its own)")
        print(f"coupling {name}: delta1 {r['delta1']} | delta2 {r['delta2']}, {X_text}")
        for half in ("1", "2"):
            rho = r["rho"][half]
            print(f"  half {half}: " + "  ".join(f"rho_{g}={rho[g]:.4f}" for g in "abcde") +
                  f"  height loss {r['height_loss'][half]:.4f} d_p  grains "
                  f"{r['grains'][half]:.1f}  top {r['top'][half]:.3f} d_p")
        if "tension" in r:
            print(f"  common surface held by tau = {r['tension']:.4g} per d_p of H_1 - H_2")
        if "effect" in r:
            e = r["effect"]
            print(f"  alone (pure halves at X1, X2): rho_a {e['alone']['1']:.4f} | "
                  f"{e['alone']['2']:.4f}; narrow orders more and wide less: "
                  f"{e['verdict']} (tolerance {e['tolerance']:g} in rho_a)")


def cmd_readings(args) -> dict:
    names = None if args.reading == ["all"] else args.reading
    for name in names or []:
        require(name in joint_readings.READINGS or name in reading_comparison.COUPLINGS_TOO,
                f"--reading: unknown '{name}' (choose "
                f"{', '.join([*joint_readings.READINGS, *reading_comparison.COUPLINGS_TOO])}, all)")
    require(args.roughness is None or args.roughness >= 0,
            f"--roughness must be >= 0 (d_p), got {args.roughness}")
    if args.roughness is None:
        names = [n for n in (names or [*joint_readings.READINGS, *reading_comparison.COUPLINGS_TOO])
                 if n != "height-within-roughness"]
    points = reading_comparison.read_coupled_points(args.points)
    if args.S:
        points = [p for p in points if p.S in args.S]
        require(points, f"--S: no coupled cell at S = {', '.join(map(str, args.S))} in the "
                        "points file")
    if args.method == "exact":
        require(args.M // 2 <= joint_readings.EXACT_HALF_MAX,
                f"--method exact: at most {2 * joint_readings.EXACT_HALF_MAX} grains (--M), "
                f"got {args.M}")
    progress = quiet_progress("readings", args)
    result = dict(reading_comparison.compare_readings(points, names, model=args.model,
                                                  method=args.method, M=args.M, L=args.L,
                                                  roughness=args.roughness, progress=progress))
    if args.plot:
        from ..pipeline.plots import plot_readings
        family = {}
        for p in points:
            if p.rho_a is not None and args.model == "paper" and args.method == "saddle":
                family[p.S] = [joint_readings.ratio_pair(p.deltas, p.X, r, M=args.M, L=args.L)
                               for r in np.linspace(0.96, 1.12, 17)]
        plot_readings(result, args.plot, family)
        result["plot"] = args.plot
    return result


def print_readings(result: dict) -> None:
    print(f"readings of the joint calculation: model {result['model']}, method "
          f"{result['method']}, M = {result['M']}, L = {result['L']:g} d_p"
          + (f", roughness {result['roughness']:g} d_p" if result["roughness"] is not None
             else ""))
    print(f"{'reading':24s} {'cell':10s} {'S':>4s} {'X':>8s}  {'narrow':>6s} {'wide':>6s}  "
          f"{'paper':>13s}  {'grains':>11s}  {'s':>6s}")
    for r in result["rows"]:
        paper = ("—" if r["paper"] is None else f"{r['paper'][0]:.3f}|{r['paper'][1]:.3f}")
        cell = "|".join(f"{d:g}" for d in r["deltas"])
        print(f"{r['reading']:24s} {cell:10s} {r['S']:4d} {r['X']:8.5g}  {r['rho_a'][0]:6.3f} "
              f"{r['rho_a'][1]:6.3f}  {paper:>13s}  {r['grains'][0]:5.0f}|{r['grains'][1]:<5.0f}"
              f"  {r['seconds']:6.2f}")
    if result.get("plot"):
        print(f"plot: {result['plot']}")
    for s in result.get("skipped", []):
        print(f"skipped {'|'.join(f'{d:g}' for d in s['deltas'])} at S = {s['S']}: {s['why']}")


def add_parsers(sub, json_) -> None:
    p = sub.add_parser("coupled", parents=[model_parent("grains of the whole cell (6000)"),
                                           json_],
                       help="joint ensemble of the coupled cell: rho_i per half",
                       epilog=UNITS)
    p.add_argument("--delta1", type=finite_float, required=True, help="delta of half 1")
    p.add_argument("--delta2", type=finite_float, required=True, help="delta of half 2")
    p.add_argument("--X", type=finite_float, help="compactivity, d_p^3")
    p.add_argument("--X1", type=finite_float,
                   help="pure compactivity of half 1 (with --X2: their mean; own-x: each "
                        "half's own)")
    p.add_argument("--X2", type=finite_float, help="pure compactivity of half 2")
    p.add_argument("--coupling", default="equal-height", choices=[*COUPLINGS, "all"],
                   help="; ".join(f"{name}: {c.meaning}" for name, c in COUPLINGS.items())
                   + " (docs/methods.md); all: every coupling (those of each half's own X "
                     "with --X1, --X2)")
    p.add_argument("--method", choices=list(METHODS), default="fast",
                   help="fast (saddle point and quadrature; exchange, own-x: the saddle "
                        "point), exact (small M) or saddle (the constrained maximum)")
    p.set_defaults(func=cmd_coupled, printer=print_coupled)

    p = sub.add_parser("readings", parents=[model_parent("grains of the whole cell (6000)"),
                                            json_],
                       help="the readings of the paper's joint calculation against its "
                            "published coupled pairs (docs/coupled_reading.md)",
                       epilog=UNITS)
    p.add_argument("--reading", nargs="+", default=["all"],
                   help="readings (theory.joint_readings.READINGS) and couplings "
                        f"({', '.join(reading_comparison.COUPLINGS_TOO)}) to compute, or all")
    p.add_argument("--S", type=int, nargs="+", help="only the points of these S")
    p.add_argument("--points", help="a file of 'delta1 delta2 S X rho_a1 rho_a2' rows "
                                    "(default: the paper's, data/paper_coupled.txt)")
    p.add_argument("--method", choices=list(joint_readings.METHODS), default="saddle",
                   help="saddle (the constrained maximum, M = 6000) or exact (every "
                        "composition, small M)")
    p.add_argument("--roughness", type=finite_float,
                   help="the top's roughness in d_p, for height-within-roughness "
                        "(without it that reading is left out)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--plot", help="PNG of the readings in the plane of the halves' rho_a, "
                                  "beside the paper's pairs")
    p.set_defaults(func=cmd_readings, printer=print_readings)
