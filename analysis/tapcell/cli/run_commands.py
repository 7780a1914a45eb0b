"""The commands that analyse run folders and dumps: report, movie, export, classify."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ..dem.classify import CellWalls, cell_halves, cell_walls, check_xranges, classify_state
from ..dem.dump import dump_box_bounds, first_frame_radii, read_jammed_states
from ..pipeline.plots import plot_fractions, plot_state
from ..pipeline.run_report import make_report
from ..theory.configurations import GROUPS
from .common import UsageError, finite_float, quiet_progress, require


def _run_cell_of(path) -> tuple:
    """The cell.txt of the run folder a file sits in (None if there is none)."""
    from ..dem.runfolder import read_cell
    folder = Path(path).parent
    return (read_cell(folder) if (folder / "cell.txt").exists() else None), folder / "cell.txt"


def _same(a, b) -> bool:
    return len(a) == len(b) and all(abs(x - y) <= 1e-9 * max(1.0, abs(y)) for x, y in zip(a, b))


def _walls_from_cell(args) -> CellWalls | None:
    """The walls, the diameter and (coupled) the halves from the dump's cell.txt; an
    explicit option that contradicts it is refused by name.  None without a cell.txt."""
    cell, where = _run_cell_of(args.dump)
    if cell is None:
        return None
    walls = cell_walls(cell)
    if args.dp is not None:
        require(_same([args.dp], [cell["dp"]]), f"--dp {args.dp:g} contradicts {where} "
                f"(dp {cell['dp']:g}): leave it out, the run's cell.txt gives it")
    args.dp = cell["dp"]
    if args.walls:
        require(_same(args.walls, [walls.yfront, walls.yrear]),
                f"--walls {args.walls[0]:g} {args.walls[1]:g} contradicts {where} (front "
                f"{walls.yfront:g}, rear {walls.yrear:g} m): leave it out")
    if args.rear:
        given = sorted(tuple(r) for r in args.rear)
        require(len(given) == len(walls.rear_steps) and all(
            _same(g, w) for g, w in zip(given, sorted(walls.rear_steps))),
            f"--rear contradicts {where} ({', '.join(' '.join(f'{v:g}' for v in s) for s in walls.rear_steps) or 'no rear step'}): leave it out")
    if not args.xrange:
        args.xrange = [list(r) for r in cell_halves(cell)]
    return walls


def cmd_classify(args) -> dict:
    bounds = dump_box_bounds(args.dump)
    require(bool(bounds), f"{args.dump} has no dump frames")
    from_cell = _walls_from_cell(args)
    if from_cell is None and not args.walls and not args.rear:
        print(f"classify: no cell.txt beside {args.dump}: the walls are its y bounds, a "
              "uniform cell's (give --walls and --rear for a coupled cell)", file=sys.stderr)
    if args.dp is None:
        args.dp = 0.002
    require(args.dp > 0, f"--dp must be > 0, got {args.dp}")
    radii = first_frame_radii(args.dump)
    if len(radii):
        # --dp in the dump's own units: 0.002 against a dump in d_p would find no contacts
        diameter = 2.0 * float(np.median(radii))
        require(abs(diameter - args.dp) <= 0.01 * diameter,
                f"--dp {args.dp:g} is not the diameter of the dump's grains ({diameter:g}, "
                "from its radius column): give --dp in the dump's units")
    if from_cell is not None:
        walls = from_cell
    else:
        yfront, yrear = args.walls if args.walls else (bounds[0][1, 0], bounds[0][1, 1])
        require(yrear > yfront, f"--walls needs yfront < yrear, got {yfront} {yrear}")
        walls = CellWalls(yfront, yrear, [tuple(r) for r in args.rear or []])
    try:
        check_xranges(args.xrange or [], *bounds[0][0], name="--xrange")
    except ValueError as err:
        raise UsageError(str(err)) from None
    from ..dem.configanalysis import ConfigGroupAnalysis   # MDAnalysis: only here
    ana = ConfigGroupAnalysis(args.dump, walls, args.dp, stripes=args.stripes,
                              xranges=[tuple(r) for r in args.xrange or []]).run()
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
    if args.plot_state:
        states = read_jammed_states(args.dump)
        frame = args.frame if args.frame >= 0 else len(states) + args.frame
        require(0 <= frame < len(states), f"--frame {args.frame} is not in 0..{len(states) - 1}")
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


def print_classify(result: dict) -> None:
    print(f"{result['dump']}: {result['frames']} jammed states")
    print(f"{'frame':>5} {'step':>9} {'classified':>10} " +
          " ".join(f"{'rho_' + g:>7}" for g in "abcde") + f" {'rear':>6}")
    for t in result["taps"]:
        print(f"{t['frame']:>5} {t['step']:>9} {t['classified']:>10} " +
              " ".join(f"{t['rho'][g]:>7.4f}" for g in "abcde") + f" {t['rear_fraction']:>6.3f}")
    for key in ("plot_state", "plot_rho"):
        if key in result:
            print(f"{key}: {result[key]}")


def _require_run_files(run, names=("cell.txt", "taps.txt", "jammed.dump")) -> None:
    """Each of the files a command reads is in the run folder (UsageError naming it)."""
    for name in names:
        require((Path(run) / name).exists(), f"{run}: no {name} (a run folder of "
                                             "tap_pure.in or tap_coupled.in is needed)")


def _require_tap_range(args) -> None:
    """--first and --last, each optional, in order and not below tap 0."""
    require(args.first is None or args.first >= 0, f"--first must be >= 0, got {args.first}")
    require(args.last is None or args.first is None or args.last >= args.first,
            f"--last {args.last} is before --first {args.first}")


def cmd_report(args) -> dict:
    for run in args.runs:
        _require_run_files(run, ("cell.txt", "taps.txt"))
    require(args.window >= 1, f"--window must be >= 1, got {args.window}")
    echo = quiet_progress("report", args)
    summary = make_report(args.runs, Path(args.out), window=args.window,
                          snapshots=not args.no_snapshots, echo=echo)
    summary["report"] = str(Path(args.out) / "report.md")
    return summary


def cmd_movie(args) -> dict:
    from ..pipeline.movie import make_movie
    _require_run_files(args.run)
    require(args.fps > 0, f"--fps must be > 0, got {args.fps}")
    _require_tap_range(args)
    out = Path(args.out) if args.out else Path(args.run) / "movie"
    echo = quiet_progress("movie", args)
    try:
        result = make_movie(args.run, out, color=args.color, fps=args.fps,
                            mp4=not args.frames_only, first=args.first, last=args.last,
                            echo=echo)
    except RuntimeError as err:
        raise UsageError(str(err)) from None
    result.pop("layout")
    return result


def cmd_export(args) -> dict:
    from ..pipeline.export import export_run
    _require_run_files(args.run)
    _require_tap_range(args)
    out = Path(args.out) if args.out else Path(args.run) / "export"
    return export_run(args.run, out, args.format, args.first, args.last)


def print_movie(result: dict) -> None:
    print(f"movie: {len(result['frames'])} frames (taps {result['taps'][0]}.."
          f"{result['taps'][-1]}) in {Path(result['frames'][0]).parent}")
    if result["movie"]:
        print(f"movie: {result['movie']}")


def add_parsers(sub, json_) -> None:
    p = sub.add_parser("report", parents=[json_],
                       help="figures and a Markdown summary of DEM runs")
    p.add_argument("runs", nargs="+", help="run folders (the decks' out folders)")
    p.add_argument("--out", default="report", help="folder for report.md and the PNGs")
    p.add_argument("--window", type=int, default=10, help="average over the last taps (10)")
    p.add_argument("--no-snapshots", action="store_true", help="skip the state pictures")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_report,
                   printer=lambda r: print(f"report: {r['report']} ({len(r['runs'])} runs)"))

    p = sub.add_parser("movie", parents=[json_],
                       help="the jammed states of a run as PNG frames and an MP4")
    p.add_argument("run", help="a run folder (cell.txt, taps.txt, jammed.dump)")
    p.add_argument("--out", help="folder of the frames and movie.mp4 (default: RUN/movie)")
    p.add_argument("--color", choices=["sides", "group"], default="sides",
                   help="sides: dark front, light rear, as the paper's photos; group: a..e")
    p.add_argument("--fps", type=finite_float, default=4.0, help="frames per second")
    p.add_argument("--first", type=int, help="first tap (default: the first in the dump)")
    p.add_argument("--last", type=int, help="last tap (default: the last in the dump)")
    p.add_argument("--frames-only", action="store_true", help="PNG frames, no MP4 (no ffmpeg)")
    p.add_argument("--quiet", action="store_true", help="no progress per frame on stderr")
    p.set_defaults(func=cmd_movie, printer=print_movie)

    p = sub.add_parser("export", parents=[json_],
                       help="a run's jammed states with named per-grain properties (side, "
                            "configuration, group, area, half) as extxyz or VTK, and its "
                            "table as taps.csv")
    p.add_argument("run", help="a run folder (cell.txt, taps.txt, jammed.dump)")
    p.add_argument("--format", choices=["extxyz", "vtk"], default="extxyz",
                   help="extxyz: one file (OVITO, ASE); vtk: a .vtu per state (ParaView)")
    p.add_argument("--out", help="folder of the export (default: RUN/export)")
    p.add_argument("--first", type=int, help="first tap (default: the first in the dump)")
    p.add_argument("--last", type=int, help="last tap (default: the last in the dump)")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("classify", parents=[json_],
                       help="configurations of every jammed state of a dump")
    p.add_argument("dump", help="a per-tap dump (one frame per jammed state)")
    p.add_argument("--dp", type=finite_float, default=None,
                   help="grain diameter, m (default: the run's cell.txt beside the dump, "
                        "else 0.002)")
    p.add_argument("--walls", type=finite_float, nargs=2, metavar=("YFRONT", "YREAR"),
                   help="wall positions, m (default: the run's cell.txt beside the dump, "
                        "else the dump's y bounds)")
    p.add_argument("--rear", type=finite_float, nargs=3, action="append",
                   metavar=("XLO", "XHI", "YREAR"), help="rear wall in an x-range (repeat)")
    p.add_argument("--xrange", type=finite_float, nargs=2, action="append",
                   metavar=("XLO", "XHI"),
                   help="measure this x-range on its own (repeat; XLO > XHI wraps)")
    p.add_argument("--stripes", type=int, default=9,
                   help="horizontal stripes of the statistics (paper SM: 9)")
    p.add_argument("--plot-state", help="PNG of a jammed state (see --frame)")
    p.add_argument("--frame", type=int, default=-1, help="frame for --plot-state (-1: last)")
    p.add_argument("--plot-rho", help="PNG of rho_i against tap")
    p.set_defaults(func=cmd_classify, printer=print_classify)
