"""The commands of DEM runs: dem, experiment, impact, carry, progress, stop, taps (and,
from run_commands, the analysis of run folders: report, movie, export, classify)."""

from __future__ import annotations

import json
import os
import shlex
import sys
import time
from pathlib import Path

from ..defaults import GRAINS
from ..dem.carry import CarryError, pack, pack_runs, unpack
from ..dem.runfolder import taps_done
from ..dem.cell import Cell
from ..dem.runner import RunBusy, RunError, RunKilled, checkout_commit, run_cell
from ..dem.taptable import read_tap_table, summarize_taps
from ..errors import TapcellError
from ..files import strict_json, write_text_atomic
from ..pipeline.coupling_experiment import CouplingExperiment
from ..pipeline.coupling_report import height_comparison, write_outputs
from ..pipeline.plots import plot_height
from ..stats import nan_for_null
from . import run_commands
from .common import (UsageError, deck_variables, dem_parent, finite_float, json_parent,
                     require, study_parent)

# Deck variables the commands set themselves.
CELL_VARIABLES = ("taps", "out", "resume", "delta", "delta1", "delta2")


def progress(command: str, args):
    """Progress lines of a long command: on stdout, or on stderr when stdout is the
    command's JSON (--json), so that the JSON stays whole."""
    stream = sys.stderr if getattr(args, "json", False) else sys.stdout
    return lambda m: print(f"{command}: {m}", file=stream, flush=True)


def cmd_dem(args) -> dict:
    """One DEM run, started, resumed or skipped (the workflow's rule dem)."""
    try:
        cell = Cell.parse(args.cell)
    except ValueError as err:
        raise UsageError(f"--cell: {err}") from None
    require(args.taps >= 1, f"--taps must be >= 1, got {args.taps}")
    require(args.ranks >= 1, f"--ranks must be >= 1, got {args.ranks}")
    require((args.carry is None) == (args.carry_every is None),
            "--carry and --carry-every go together (the carry folder, and every how many taps)")
    require(args.carry_every is None or args.carry_every >= 1,
            f"--carry-every must be >= 1, got {args.carry_every}")
    protocol = {"ngrains": args.grains, "restart_every": 1}
    if args.seed is not None:
        protocol["seed"] = args.seed
    protocol.update(deck_variables(args.var, CELL_VARIABLES))
    folder = Path(args.dir)
    start = time.time()
    status = {"cell": args.cell, "dir": str(folder), "taps": args.taps,
              "seed": args.seed, "ranks": args.ranks}
    if "SLURM_JOB_ID" in os.environ:     # the scheduler's record of this run
        status["slurm_job"] = int(os.environ["SLURM_JOB_ID"])
    echo = progress("dem", args)
    after_every = None
    if args.carry is not None:
        def after_every(done):        # between two parts, the run's lock still held
            pack_runs([folder], Path(args.carry), echo=echo, own_lock=True)
    try:
        status["action"] = run_cell(cell, folder, args.taps, protocol, args.ranks,
                                    args.lmp, args.mpirun, echo=echo, decks=args.decks,
                                    every=args.carry_every, after_every=after_every)
        status["status"] = "ok"
    except (RunBusy, RunKilled) as err:
        # another process's run, or one that was killed: no status (the workflow runs
        # the job again, and a killed run resumes), never one that says it is done
        raise UsageError(str(err)) from None
    except CarryError as err:
        # the run itself is whole: no status either, so that the job runs again
        raise UsageError(f"{err}; the run is intact and resumes from its restart "
                         "file") from None
    except (RunError, OSError) as err:
        status["status"] = "failed"
        status["error"] = str(err)
        screen = folder / "screen.txt"
        status["log"] = str(screen)
        status["log_tail"] = (screen.read_text(errors="replace").splitlines()[-20:]
                              if screen.exists() else [])
    try:
        status["taps_done"] = taps_done(folder)
    except TapcellError:
        status["taps_done"] = None      # a damaged table: its error says so
    status["seconds"] = time.time() - start
    if args.status:
        write_text_atomic(args.status, strict_json(status))
        if args.carry is not None and status["status"] == "ok":
            _carry_status(folder, Path(args.status), Path(args.carry), echo)
    elif status["status"] != "ok":
        raise UsageError(status["error"])
    return status


def _carry_status(folder: Path, status: Path, carry: Path, echo) -> None:
    """The run packed once more, now that its stage's status is written, so that the
    status travels with the carry (tapcell.dem.carry).  The stage is done either way: a
    pack that fails leaves the carry a stage behind, which the workflow runs again as a
    skip, and is only reported."""
    if status.resolve().parent != folder.resolve():
        return          # a status outside the run folder is not the run's to carry
    try:
        pack_runs([folder], carry, echo=echo)
    except (CarryError, OSError) as err:
        echo(f"WARNING: the stage's status was not carried ({err}); the carry holds the "
             "taps, and the stage runs again as a skip where it is unpacked")


def cmd_experiment(args) -> dict:
    protocol = deck_variables(args.var, CELL_VARIABLES + ("ngrains",))
    exp = CouplingExperiment(args.dir, taps=args.taps, grains=args.grains,
                             delta1=args.delta1, delta2=args.delta2, window=args.window,
                             ranks=args.ranks, protocol=protocol, model=args.model,
                             lmp=args.lmp, mpirun=args.mpirun, decks=args.decks,
                             echo=progress("experiment", args))
    require(not (args.analyse_only and (args.dem_only or args.cell)),
            "--analyse-only excludes --dem-only and --cell")
    exp.run(dem=not args.analyse_only, analyse=not (args.dem_only or args.cell),
            only=args.cell)
    if not exp.results.windows:
        return {"dem": exp.results.actions, "dem_seconds": exp.results.dem_seconds}
    if args.out is None:      # never the committed docs/results unless asked for
        args.out = str(Path(args.dir) / "results")
    commit = checkout_commit()
    files = write_outputs(exp, args.out, "tapcell experiment " + shlex.join(args.argv),
                          commit, prefix=args.prefix)
    if args.compare_with:
        try:
            other = nan_for_null(json.loads(Path(args.compare_with).read_text()))
        except (OSError, ValueError) as err:
            raise UsageError(f"--compare-with: {err}") from None
        this = nan_for_null(json.loads((Path(args.out) / f"{args.prefix}.json").read_text()))
        for S, names in files.items():
            lines = height_comparison(this, other, S, f"`{args.compare_with}` "
                                      f"({other.get('grains')} grains)")
            with open(names["table"], "a") as table:
                table.write("\n".join(["", *lines]))
    return {"files": {str(k): v for k, v in files.items()},
            "best": {str(S): w.best for S, w in exp.results.windows.items()},
            "scores": {str(S): w.scores for S, w in exp.results.windows.items()}}


def _unpack_study(args, echo) -> dict:
    """Every cell of a study's carry (STUDY/CELL/seedP) into OUT/runs/CELL, as the
    workflow lays its runs out; a cell folder there already is left as it is."""
    study, out = Path(args.study), Path(args.out)
    cells = sorted(p for p in study.iterdir() if p.is_dir() and not p.name.startswith(".")
                   and any(q.is_dir() and (q / "taps.txt").exists() for q in p.iterdir()))
    require(bool(cells), f"--study: {study} holds no cell folders of carried runs "
                         "(CELL/seedP with a taps.txt)")
    done = {}
    for cell in cells:
        runs = out / "runs" / cell.name
        fresh = [r.name for r in cell.iterdir() if r.is_dir() and (r / "taps.txt").exists()
                 and not (runs / r.name / "taps.txt").exists()]
        if not fresh:
            echo(f"carry: {cell.name}: every run is in {runs} already")
            continue
        if any((runs / name).exists() for name in fresh):
            raise UsageError(f"{runs} holds part of a run of {cell.name} without its "
                             "taps.txt: unpack that cell by hand (tapcell carry unpack "
                             "--dir ... --carry ...)")
        for name, taps in unpack(cell, runs, echo=echo, unrecorded=args.unrecorded,
                                 only=fresh).items():
            done[f"{cell.name}/{name}"] = taps
    return {"action": "unpack", "study": str(study), "out": str(out), "taps": done}


def cmd_carry(args) -> dict:
    """Pack stopped runs into a carry folder, or unpack one to resume (tapcell.dem.carry)."""
    stream = sys.stderr if args.json else sys.stdout
    if args.study is not None:
        require(args.action == "unpack", "--study is for unpack (pack a study's runs with "
                                         "tapcell dem --carry, or per cell)")
        require(args.out is not None and args.dir is None and args.carry is None,
                "--study goes with --out (the workflow's out folder), without --dir and --carry")
        require(Path(args.study).is_dir(), f"--study: no folder {args.study}")
        return _unpack_study(args, lambda m: print(m, file=stream, flush=True))
    require(args.dir is not None and args.carry is not None,
            "give --dir and --carry (or, to unpack a whole study, --study and --out)")
    source, target = ((args.dir, args.carry) if args.action == "pack"
                      else (args.carry, args.dir))
    require(Path(source).is_dir(),
            f"{'--dir' if args.action == 'pack' else '--carry'}: no folder {source}")
    echo = lambda m: print(m, file=stream, flush=True)      # noqa: E731
    require(not (args.unrecorded and args.action == "pack"),
            "--unrecorded is for unpack (pack always writes the carry's record)")
    if args.action == "pack":
        done = pack(source, target, echo=echo)
    else:
        done = unpack(source, target, echo=echo, unrecorded=args.unrecorded)
    return {"action": args.action, "taps": done}


IMPACT_MATERIAL = ("dp", "youngs", "poisson", "restitution", "friction", "density")
IMPACT_SWITCHES = ("tangential_damping",)      # on | off


def cmd_impact(args) -> dict:
    """Impacts at the decks' contact settings (tapcell.dem.impact): one row per target,
    speed and angle."""
    from ..dem.impact import run_impact
    material = {}
    for name, value in args.var or []:
        require(name in IMPACT_MATERIAL + IMPACT_SWITCHES, f"--var {name}: the impact "
                f"deck's material variables are {', '.join(IMPACT_MATERIAL + IMPACT_SWITCHES)}")
        if name in IMPACT_SWITCHES:
            require(value in ("on", "off"), f"--var {name}: on or off, got {value!r}")
            material[name] = value
            continue
        try:
            material[name] = float(value)
        except ValueError:
            raise UsageError(f"--var {name}: not a number: {value!r}") from None
    rows = []
    for target in args.target:
        for speed in args.speed:
            for angle in args.angle:
                folder = Path(args.dir) / f"{target}_v{speed:g}_a{angle:g}_dt{args.dt:g}"
                rows.append(run_impact(folder, target, speed, angle, args.dt, lmp=args.lmp,
                                       decks=args.decks, **material))
    return {"dt": args.dt, "material": material, "impacts": rows}


def print_impacts(result: dict) -> None:
    material = ", ".join(f"{k} {v:g}" if isinstance(v, float) else f"{k} {v}"
                         for k, v in result["material"].items())
    print(f"impacts at dt = {result['dt']:g} s ({material or 'the deck defaults'})")
    print("target  speed  angle  steps  t_c/t_Hertz  overlap/d_p  e_n     v't/v_t  r w/v_t")
    for r in result["impacts"]:
        print(f"{r['target']:6} {r['speed']:6.3f} {r['angle']:6.1f} {r['contact_steps']:6d} "
              f"{r['contact_time'] / r['hertz_time']:11.3f} {r['max_overlap']:12.4f} "
              f"{r['normal_restitution']:7.4f} {r['tangential_ratio']:8.4f} "
              f"{r['spin_ratio']:8.4f}")


def cmd_taps(args) -> dict:
    table = read_tap_table(args.table)
    result = summarize_taps(table)
    if args.plot:
        plot_height(table, args.plot)
        result["plot"] = args.plot
    return result


def study_config(args):
    """A study command's --config, read and validated into its StudyPlan, and the
    study's folder (--study-dir, or the config's out)."""
    import yaml
    from ..pipeline.study import validate_config
    try:
        plan = validate_config(yaml.safe_load(Path(args.config).read_text()))
    except (OSError, yaml.YAMLError, ValueError) as err:
        raise UsageError(f"--config {args.config}: {err}") from None
    return plan, Path(args.study_dir or plan.out)


def cmd_progress(args) -> dict:
    """Where a study stands (tapcell.pipeline.study.study_progress)."""
    from ..pipeline.study import study_progress
    require(args.cores >= 1, f"--cores must be >= 1, got {args.cores}")
    plan, out = study_config(args)
    return study_progress(out, plan, cores=args.cores)


def cmd_stop(args) -> dict:
    """Stops a study's snakemake and its runs (tapcell.pipeline.study.stop_study)."""
    from ..pipeline.study import stop_study
    require(args.wait >= 0, f"--wait must be >= 0, got {args.wait}")
    plan, out = study_config(args)
    result = stop_study(out, plan, wait=args.wait, echo=progress("stop", args))
    if not result["signalled"] and not result["elsewhere"]:
        progress("stop", args)(f"nothing of the study in {out} is running")
    if result["still_running"]:
        raise UsageError(f"still running after {args.wait:g} s: "
                         + "; ".join(result["still_running"]))
    return result


def print_progress(result: dict) -> None:
    print("run                              done / target   s per tap   hours left")
    for r in result["runs"]:
        name = f"{r['cell']}/seed{r['seed']}"
        if r["problem"]:
            print(f"{name:32} damaged: {r['problem']}")
            continue
        cost = "-" if r["seconds_per_tap"] is None else f"{r['seconds_per_tap']:.1f}"
        left = "-" if r["seconds_left"] is None else f"{r['seconds_left'] / 3600:.2f}"
        print(f"{name:32} {r['done']:5d} / {r['target']:<6d} {cost:>11} {left:>12}")
    print(f"taps: {result['taps_done']} of {result['taps_target']}; left: "
          f"{result['core_seconds_left'] / 3600:.1f} core-hours, about "
          f"{result['hours_left']:.1f} h on {result['cores']} cores"
          + (f" ({result['runs_without_cost']} runs of unknown cost not counted)"
             if result["runs_without_cost"] else ""))


# the decks' protocol, as docs/methods.md ("The tap protocol") gives it
DEM_PROTOCOL = (
    "The tap: each grain is kicked up to a 3 d_p flight (energy 3 m g d_p) at 1 g and "
    "falls back until the cell is jammed; e = 0.5, mu = 0.1, E = 5e6 Pa, dt = 2e-5 s "
    "(--var energy, gravity, restitution, friction, youngs, dt).  The paper leaves its "
    "lift open (1 to 10 g, 3 to 100 m g d_p, e 0.25 to 0.75, mu 0 to 0.2, E 5e6 to "
    "5e8 Pa); the protocol scan at full size chose these defaults by their rms against "
    "the paper's rho_a at S = 100 (docs/protocol).  A tap takes about 10 000 steps, "
    "20 to 22 core-seconds for 6003 grains on a 2-core x86 VM.")


def add_parsers(sub) -> None:
    json_, dem = json_parent(), dem_parent()

    p = sub.add_parser("dem", parents=[dem, json_],
                       help="one DEM run of a cell: started, resumed or skipped",
                       epilog=DEM_PROTOCOL)
    p.add_argument("--cell", required=True, help="pure_DELTA or coupled_DELTA1_DELTA2")
    p.add_argument("--dir", required=True, help="the run's folder")
    p.add_argument("--taps", type=int, required=True, help="taps S")
    p.add_argument("--grains", type=int, default=GRAINS,
                   help="grains, rounded by the deck to whole rows of L")
    p.add_argument("--seed", type=int, help="prime > 10000 (the realisation)")
    p.add_argument("--ranks", type=int, default=1, help="MPI ranks")
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="a deck variable (inputs/tap_*.in; repeat), SI units")
    p.add_argument("--status", help="write the outcome here as JSON and exit 0 even when "
                                    "the run failed (a failed run does not stop a workflow)")
    p.add_argument("--carry", help="with --carry-every: pack the run into CARRY/<run folder "
                                   "name> every so many taps, as tapcell carry pack does")
    p.add_argument("--carry-every", type=int, metavar="N",
                   help="run in parts of N taps, each packed into --carry when it ends")
    p.set_defaults(func=cmd_dem)

    p = sub.add_parser("experiment", parents=[dem, json_],
                       help="the coupling experiment: DEM runs (resumable), fits, "
                            "joint-ensemble predictions, table and figure")
    p.add_argument("--dir", required=True, help="folder of the DEM runs (one per cell)")
    p.add_argument("--taps", type=int, nargs="+", default=[100],
                   help="windows end at these S; the runs go to the largest (100)")
    p.add_argument("--grains", type=int, default=GRAINS, help="grains per cell (6000)")
    p.add_argument("--delta1", type=finite_float, default=0.2, help="narrow half (0.2)")
    p.add_argument("--delta2", type=finite_float, default=0.3, help="wide half (0.3)")
    p.add_argument("--window", type=int, default=10, help="taps averaged per window (10)")
    p.add_argument("--ranks", type=int, default=1, help="MPI ranks per DEM run (1)")
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="a further deck variable, e.g. --var energy 3 (repeat)")
    p.add_argument("--model", default="paper", choices=["paper", "text"],
                   help="Edwards model conventions (paper: calibrated; text: literal)")
    p.add_argument("--out", default=None, help="folder for tables and figures (DIR/results; "
                   "the committed results only when named: --out docs/results)")
    p.add_argument("--prefix", default="coupling", help="file name prefix (coupling)")
    p.add_argument("--analyse-only", action="store_true", help="no DEM: analyse the runs there")
    p.add_argument("--compare-with", metavar="JSON",
                   help="another experiment's coupling.json (e.g. the full cell, to show that "
                        "a shorter cell's statistics do not depend on height)")
    p.add_argument("--dem-only", action="store_true", help="the DEM runs, no analysis")
    p.add_argument("--cell", action="append",
                   help="run only this cell (pure_D, coupled_D1_D2; repeat), no analysis: "
                        "to spread the cells over cores or machines")
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("impact", parents=[json_],
                       help="impacts of a grain on the wall or on a grain at the decks' "
                            "contact settings: restitution, rebound, spin, contact steps")
    p.add_argument("--target", nargs="+", choices=["wall", "grain"], default=["wall", "grain"],
                   help="what the grain hits")
    p.add_argument("--speed", nargs="+", type=finite_float, default=[0.1, 0.34],
                   help="impact speeds, m/s (0.1 0.34; the decks' lift gives 0.343)")
    p.add_argument("--angle", nargs="+", type=finite_float, default=[0, 30, 45, 60],
                   help="angles from the contact normal, degrees (0 30 45 60)")
    p.add_argument("--dt", type=finite_float, default=2e-5, help="timestep, s (2e-5)")
    p.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="material: dp, youngs, poisson, restitution, friction, density; "
                   "tangential_damping on|off")
    p.add_argument("--dir", default="out/impact", help="folder of the impact runs")
    p.add_argument("--lmp", default="lmp", help="the lmp to run")
    p.add_argument("--decks", default=None, help="folder of impact.in (default: inputs/)")
    p.set_defaults(func=cmd_impact, printer=print_impacts)

    p = sub.add_parser("carry", parents=[json_],
                       help="pack stopped DEM runs into a folder small enough to commit "
                            "(restart, table, row counts), or unpack one to resume")
    p.add_argument("action", choices=["pack", "unpack"])
    p.add_argument("--dir", help="the folder of the runs (one per cell)")
    p.add_argument("--carry", help="the carry folder")
    p.add_argument("--study", help="unpack: a study's carry (CELL/seedP, as runs/paper_study), "
                                   "every cell into --out/runs/CELL")
    p.add_argument("--out", help="with --study: the workflow's out folder (its config's out)")
    p.add_argument("--unrecorded", action="store_true",
                   help="unpack a carry that has no record.json (packed without one), "
                        "checked as far as it can be")
    p.set_defaults(func=cmd_carry)

    run_commands.add_parsers(sub, json_)

    study = study_parent()
    p = sub.add_parser("progress", parents=[study, json_],
                       help="where a study stands: taps done per run, the last taps' "
                            "cost, the time left")
    p.add_argument("--cores", type=int, default=2, help="cores the runs share (2)")
    p.set_defaults(func=cmd_progress, printer=print_progress)

    p = sub.add_parser("stop", parents=[study, json_],
                       help="stop a study: its snakemake and every run it started, by "
                            "their own process ids (they resume where they stopped)")
    p.add_argument("--wait", type=float, default=120.0,
                   help="seconds to wait for the runs to end (120)")
    p.set_defaults(func=cmd_stop)

    p = sub.add_parser("taps", parents=[json_],
                       help="summarise a per-tap table written by fix tap")
    p.add_argument("table", help="the table file (fix tap ... file PATH)")
    p.add_argument("--plot", help="write height against tap number to this PNG")
    p.set_defaults(func=cmd_taps)
