#!/usr/bin/env python3
"""Benchmark of one joint prediction of the coupled cell, as the study page's bootstrap
makes hundreds of them: the pure cells' rho_a in, every coupling's rho_i per half out.

- histogram sums: joint_prediction as the page made it (two compactivity fits, then the
  three fixed-grain couplings by the histogram sums, method "fast");
- saddle point: joint_prediction_at from the pure cells' fits, which the page has
  already made for the pure cells' own bootstrap, every coupling (the two exchanging
  ones too) by the constrained maximum (method "saddle").

Same inputs in one run (0.2 | 0.3, M = 6003, L = 69, rho_a = 0.547 and 0.547, the
study's S = 100 values); also the largest difference in rho_i between the two.

    python3 benchmarks/bench_joint.py [--repeat 5]

Single-threaded numpy work; run it on an idle core.  Prints numbers, asserts nothing."""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tapcell.theory.edwards import fit_compactivity  # noqa: E402
from tapcell.theory.joint_ensemble import (COUPLINGS, FIXED_GRAINS, joint_prediction,  # noqa: E402
                                           joint_prediction_at)

CELL = dict(delta1=0.2, delta2=0.3, M=6003, L=69.0)
RHO_A = (0.547, 0.547)


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), value


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    d1, d2, M, L = CELL["delta1"], CELL["delta2"], CELL["M"], CELL["L"]
    print(f"coupled {d1} | {d2}, M = {M}, L = {L:g}, pure rho_a = {RHO_A[0]} and {RHO_A[1]}; "
          f"median (min) of {args.repeat}")
    t_old, m_old, old = timed(lambda: joint_prediction(d1, RHO_A[0], d2, RHO_A[1], M=M, L=L,
                                                       couplings=FIXED_GRAINS), args.repeat)
    print(f"histogram sums, with the two fits, {len(FIXED_GRAINS)} couplings: "
          f"{t_old:.3f} s ({m_old:.3f})")
    t_fit, _, X = timed(lambda: (fit_compactivity(d1, RHO_A[0], M=M, L=L),
                                 fit_compactivity(d2, RHO_A[1], M=M, L=L)), args.repeat)
    print(f"  of which the two fits: {t_fit:.3f} s")
    for couplings, label in ((FIXED_GRAINS, "the same couplings"), (COUPLINGS, "every coupling")):
        t_new, m_new, new = timed(lambda: joint_prediction_at(d1, X[0], d2, X[1], M=M, L=L,
                                                              couplings=couplings,
                                                              method="saddle"), args.repeat)
        print(f"saddle point from the fits, {label} ({len(couplings)}): {t_new:.3f} s "
              f"({m_new:.3f}); {t_old / t_new:.0f} times faster")
    for coupling in FIXED_GRAINS:
        diff = max(np.abs(old.couplings[coupling].halves[k].rho
                          - new.couplings[coupling].halves[k].rho).max() for k in ("1", "2"))
        print(f"  {coupling}: largest |rho_i(saddle) - rho_i(histogram)| = {diff:.1e}")


if __name__ == "__main__":
    main()
