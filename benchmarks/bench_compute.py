#!/usr/bin/env python3
"""Benchmark of `compute configgroups` on the full pure cell (6000 grains): the cost
of one evaluation against the cost of one DEM timestep, on 1 and 2 MPI ranks.

    python3 benchmarks/bench_compute.py [--grains 6000] [--steps 300]

The same lift and the same steps run twice from one restart, once with the compute
evaluated at every step (thermo 1 on c_cg[2]) and once without; the difference per
step is the cost of one evaluation.  Run on an idle machine.  Prints, asserts nothing."""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from bench_tap import REPO, lmp, loop_time


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grains", type=int, default=6000)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_compute_"))
    print(f"# preparing: {args.grains} grains settled (2 ranks)", flush=True)
    lmp(REPO / "inputs" / "tap_pure.in", {"ngrains": args.grains, "taps": 1,
                                          "out": work / "prep", "restart_every": 1}, 2, work)
    restart = work / "prep" / "tap.restart"
    loop = REPO / "benchmarks" / "tap_loop.in"
    print(f"\ncompute configgroups on {args.grains} grains ({args.steps} steps each)")
    print(f"{'ranks':>5} {'s/step':>10} {'s/evaluation':>13} {'steps per evaluation':>21}")
    for ranks in args.ranks:
        times = {}
        for evaluate in (0, 1):
            out, _ = lmp(loop, {"restart_from": restart, "plain": 1, "steps": args.steps,
                                "evaluate": evaluate}, ranks, work)
            times[evaluate] = loop_time(out)[0] / args.steps
        per_eval = times[1] - times[0]
        print(f"{ranks:>5} {times[0]:>10.2e} {per_eval:>13.2e} {per_eval / times[0]:>21.1f}")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
