#!/usr/bin/env python3
"""Benchmark of `fix tap` on the full pure cell (6000 grains): steps per second,
seconds per tap and taps per minute, against the same deck tapped by an
input-script loop (benchmarks/tap_loop.in), on 1 and 2 MPI ranks.

    python3 benchmarks/bench_tap.py [--grains 6000] [--taps 3] [--ranks 1 2]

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grains", type=int, default=6000)
    parser.add_argument("--taps", type=int, default=3)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--same-test", action="store_true",
                        help="give fix tap the script loop's jam test (hold 1, every 500)")
    parser.add_argument("--no-coupled", dest="coupled", action="store_false",
                        help="skip the coupled-against-pure cost per step")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_tap_"))
    pure, loop = REPO / "inputs" / "tap_pure.in", REPO / "benchmarks" / "tap_loop.in"

    print(f"# preparing: {args.grains} grains settled and tapped once (2 ranks)", flush=True)
    out, wall = lmp(pure, {"ngrains": args.grains, "taps": 1, "out": work / "prep",
                           "restart_every": 1}, 2, work)
    restart = work / "prep" / "tap.restart"
    start_step = last_step(out)
    print(f"# prepared in {wall:.0f} s; restart at step {start_step}", flush=True)

    rows = []
    for ranks in args.ranks:
        # Whole taps: fix tap against the script loop.
        # --same-test gives fix tap the loop's jam test: one sample below the
        # threshold at a multiple of 500 steps (hold 1, every 500).
        same = {"hold": 1, "every": 500} if args.same_test else {}
        out_tap, wall_tap = lmp(pure, {"ngrains": args.grains, "taps": 1 + args.taps,
                                       "resume": 1, "restart_from": restart,
                                       "out": work / f"tap{ranks}", "restart_every": 0,
                                       **same}, ranks, work)
        out_loop, wall_loop = lmp(loop, {"restart_from": restart, "taps": args.taps},
                                  ranks, work)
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
          f"3 m g d_p lifts, dt 6e-6 s; host {os.uname().nodename}, {os.cpu_count()} cores"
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
