#!/usr/bin/env python3
"""Benchmark of `fix tap` on the full pure cell (6000 grains): steps per second,
seconds per tap and taps per minute, against the same deck tapped by an
input-script loop (benchmarks/tap_loop.in), on 1 and 2 MPI ranks.

    python3 benchmarks/bench_tap.py [--grains 6000] [--taps 3] [--ranks 1 2]
        [--dts 6e-6 1.5e-5] [--cutoffs 2.7 1.3] [--only-dts]

--dts: core-seconds per tap per 1000 grains at each timestep (the decks' jam test in
seconds, so the same "jammed" at every dt), from the same prepared state, side by side.
--cutoffs: cost per step of plain DEM steps (no compute) at each ghost cutoff (d_p): the
decks' 2.7 d_p that compute configgroups needs once per tap, against the contacts' 1.2.

Run it on an idle machine: with another process busy on a core, Open MPI's busy
polling makes the 2-rank timings meaningless.  It prints one table; nothing is
asserted (this is not a test)."""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def lmp(deck, variables, ranks, cwd):
    exe = os.environ.get("TAPCELL_LMP") or shutil.which("lmp") or sys.exit("no lmp on PATH")
    cmd = [exe, "-in", str(deck)] + [a for k, v in variables.items() for a in ("-var", k, str(v))]
    if ranks > 1:
        cmd = ["mpirun", "-np", str(ranks)] + cmd
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          errors="replace", stdin=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"lmp failed ({' '.join(cmd)}):\n{proc.stdout[-3000:]}{proc.stderr[-2000:]}")
    return proc.stdout, wall


def loop_time(output):
    """Sum of 'Loop time of T on P procs for N steps' over the runs of one deck."""
    total, steps = 0.0, 0
    for t, n in re.findall(r"Loop time of ([\d.eE+-]+) on \d+ procs for (\d+) steps", output):
        total += float(t)
        steps += int(n)
    return total, steps


def last_step(output):
    steps = re.findall(r"jammed at step (\d+)", output)
    return int(steps[-1]) if steps else None


def timestep_costs(args, pure, restart, work):
    """Taps from one prepared state at every --dts value and rank count."""
    rows = []
    for ranks in args.ranks:
        for dt in args.dts:
            out, _ = lmp(pure, {"ngrains": args.grains, "taps": 1 + args.taps, "resume": 1,
                                "restart_from": restart, "dt": dt, "restart_every": 0,
                                "out": work / f"dt{dt:g}_{ranks}"}, ranks, work)
            seconds, _ = loop_time(out)
            steps = [int(n) for n in re.findall(r"jammed at step \d+ after (\d+) steps", out)]
            per_tap = ranks * seconds / args.taps
            rows.append((ranks, dt, sum(steps) / len(steps), seconds / args.taps, per_tap,
                         1000 * per_tap / grains_of(out, args.grains)))
            print(f"# dt {dt:g} on {ranks} rank(s) done", flush=True)
    print(f"\ntimestep: {args.grains} grains, {args.taps} taps from one state, 3 m g d_p "
          f"lifts; host {os.uname().nodename}, {os.cpu_count()} cores")
    print(f"{'ranks':>5} {'dt (s)':>8} {'steps/tap':>9} {'s/tap':>7} {'core-s/tap':>10} "
          f"{'core-s/tap/1000':>15}")
    for r in rows:
        print(f"{r[0]:>5} {r[1]:>8.2g} {r[2]:>9.0f} {r[3]:>7.2f} {r[4]:>10.2f} {r[5]:>15.2f}")
    base = {r[0]: r[4] for r in rows if r[1] == args.dts[0]}
    for r in rows:
        if r[1] != args.dts[0]:
            print(f"{r[0]} rank(s): dt {r[1]:g} costs {r[4] / base[r[0]]:.2f} of dt "
                  f"{args.dts[0]:g} per tap")


def cutoff_costs(args, loop, restart, work):
    """Plain DEM steps (one lift, no compute) at every --cutoffs value and rank count."""
    steps = 5000
    print(f"\nghost cutoff: {args.grains} grains, {steps} steps after a lift, no compute")
    print(f"{'ranks':>5} {'cutoff (d_p)':>12} {'us/step':>8} {'relative':>8}")
    for ranks in args.ranks:
        base = None
        for cutoff in args.cutoffs:
            out, _ = lmp(loop, {"restart_from": restart, "plain": 1, "steps": steps,
                                "cutoff": cutoff}, ranks, work)
            seconds, n = loop_time(out)
            per_step = 1e6 * seconds / n
            base = base or per_step
            print(f"{ranks:>5} {cutoff:>12.2f} {per_step:>8.1f} {per_step / base:>8.3f}")


def grains_of(output, default):
    found = re.findall(r"^\s*(\d+) atoms in group all", output, re.M) or \
        re.findall(r"Loop time of [\d.eE+-]+ on \d+ procs for \d+ steps with (\d+) atoms", output)
    return int(found[-1]) if found else default


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grains", type=int, default=6000)
    parser.add_argument("--taps", type=int, default=3)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--same-test", action="store_true",
                        help="give fix tap the script loop's jam test (hold 1, every 500)")
    parser.add_argument("--no-coupled", dest="coupled", action="store_false",
                        help="skip the coupled-against-pure cost per step")
    parser.add_argument("--dt", type=float, default=2e-5,
                        help="timestep (s) of the fix tap and loop comparison (the decks' 2e-5)")
    parser.add_argument("--dts", type=float, nargs="+", default=[],
                        help="timesteps (s) to compare in core-seconds per tap")
    parser.add_argument("--cutoffs", type=float, nargs="+", default=[],
                        help="ghost cutoffs (d_p) to compare in cost per step")
    parser.add_argument("--only-dts", action="store_true",
                        help="only the --dts and --cutoffs sections")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_tap_"))
    pure, loop = REPO / "inputs" / "tap_pure.in", REPO / "benchmarks" / "tap_loop.in"

    print(f"# preparing: {args.grains} grains settled and tapped once (2 ranks)", flush=True)
    out, wall = lmp(pure, {"ngrains": args.grains, "taps": 1, "out": work / "prep",
                           "restart_every": 1}, 2, work)
    restart = work / "prep" / "tap.restart"
    start_step = last_step(out)
    print(f"# prepared in {wall:.0f} s; restart at step {start_step}", flush=True)

    if args.dts:
        timestep_costs(args, pure, restart, work)
    if args.cutoffs:
        cutoff_costs(args, loop, restart, work)
    if args.only_dts:
        shutil.rmtree(work, ignore_errors=True)
        return
    rows = []
    for ranks in args.ranks:
        # Whole taps: fix tap against the script loop.
        # --same-test gives fix tap the loop's jam test: one sample below the
        # threshold at a multiple of 500 steps (hold 1, every 500).
        same = {"hold": 1, "every": 500} if args.same_test else {}
        out_tap, wall_tap = lmp(pure, {"ngrains": args.grains, "taps": 1 + args.taps,
                                       "resume": 1, "restart_from": restart,
                                       "out": work / f"tap{ranks}", "restart_every": 0,
                                       "dt": args.dt, **same}, ranks, work)
        out_loop, wall_loop = lmp(loop, {"restart_from": restart, "taps": args.taps,
                                         "dt": args.dt}, ranks, work)
        t_tap, _ = loop_time(out_tap)   # its step count is run's upper bound
        n_tap = last_step(out_tap) - start_step
        t_loop, n_loop = loop_time(out_loop)
        own = re.search(r"fix tap: ([\d.]+) s in fix tap over (\d+) steps \(([\d.]+) us per "
                        r"step, ([\d.]+)% of the run\)", out_tap)
        rows.append((ranks, n_tap / t_tap, float(own.group(3)), float(own.group(4)),
                     t_tap / args.taps, n_tap / args.taps, 60 * args.taps / wall_tap,
                     n_loop / t_loop, t_loop / args.taps, n_loop / args.taps,
                     60 * args.taps / wall_loop))
        print(f"# {ranks} rank(s) done", flush=True)

    print(f"\nfix tap benchmark: pure cell, {args.grains} grains, {args.taps} taps, "
          f"3 m g d_p lifts, dt {args.dt:g} s; host {os.uname().nodename}, {os.cpu_count()} cores"
          + ("; fix tap with the loop's jam test" if args.same_test else ""))
    print(f"{'ranks':>5} | {'steps/s':>8} {'us/step':>8} {'share':>6} {'s/tap':>6} "
          f"{'steps/tap':>9} {'taps/min':>8} | {'steps/s':>8} {'s/tap':>6} {'steps/tap':>9} "
          f"{'taps/min':>8}")
    print(f"{'':>5} | {'fix tap':-^50} | {'script loop':-^35}")
    for r in rows:
        print(f"{r[0]:>5} | {r[1]:>8.0f} {r[2]:>8.2f} {r[3]:>5.2f}% {r[4]:>6.1f} {r[5]:>9.0f} "
              f"{r[6]:>8.2f} | {r[7]:>8.0f} {r[8]:>6.1f} {r[9]:>9.0f} {r[10]:>8.2f}")
    if args.coupled:
        # Cost per step of the coupled cell (stepped STL rear wall) against the pure
        # cell: both from their own filling, settle plus the same number of taps.
        rates = {}
        for name in ("pure", "coupled"):
            out, _ = lmp(REPO / "inputs" / f"tap_{name}.in",
                         {"ngrains": args.grains, "taps": args.taps, "restart_every": 0,
                          "out": work / f"cost_{name}"}, 2, work)
            t, _ = loop_time(out)
            rates[name] = last_step(out) / t
        print(f"coupled / pure cost per step (2 ranks, settle + {args.taps} taps): "
              f"{rates['pure'] / rates['coupled']:.2f} "
              f"({rates['coupled']:.0f} against {rates['pure']:.0f} steps/s)")
    print("us/step and share: wall time inside fix tap's end_of_step per step and as a share "
          "of the run, measured by the fix itself")
    print("(s/tap from LIGGGHTS loop times; taps/min from the whole command's wall time, "
          "start-up included)")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
