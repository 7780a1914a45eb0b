#!/usr/bin/env python3
"""Benchmark of the Edwards partition sum: the pair counts, one <rho>(X) at M = 6000
by the fast method, one compactivity fit, beside the exact sum's cost at small M; and
the coupled cell's joint ensemble (per coupling at M = 6000; exact against fast at
small M).

    python3 benchmarks/bench_edwards.py

Single-threaded numpy work; run it on an idle core.  Prints numbers, asserts nothing."""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from tapcell.theory.joint_ensemble import COUPLINGS, CoupledEnsemble  # noqa: E402
from tapcell.theory.edwards import EdwardsEnsemble, fit_compactivity  # noqa: E402
from tapcell.theory.model import LogWeight  # noqa: E402
from tapcell.theory.pair_counts import pair_counts  # noqa: E402
from tapcell.theory.partition import exact_sum, fast_sum  # noqa: E402


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def main():
    start = time.perf_counter()
    pair_counts.cache_clear()
    pair_counts()
    print(f"C_ij by enumeration of 2^19 placements: {time.perf_counter() - start:.3f} s")

    print("\nfast <rho>(X) at M = 6000, L = 69, model paper (median of 20):")
    for delta, X in [(0.2, 0.0996), (0.3, 0.2355), (0.3, 0.02), (0.3, 5.0)]:
        t, ens = timed(lambda: EdwardsEnsemble(delta).compute(X), 20)
        r = ens.results
        print(f"  delta {delta} X {X:<7}: {1e3 * t:6.1f} ms, {r.points:6d} points, "
              f"rho_a = {r.rho[0]:.4f}")

    print("\ncompactivity fit at M = 6000 (median of 5):")
    for delta, rho_a in [(0.2, 0.545), (0.3, 0.674)]:
        t, X = timed(lambda: fit_compactivity(delta, rho_a), 5)
        t2, X2 = timed(lambda: fit_compactivity(delta, rho_a, tolerance=0.005), 5)
        print(f"  delta {delta} rho_a {rho_a}: brentq {t:.3f} s (X = {X:.5f}), "
              f"halving to +-0.005 {t2:.3f} s (X = {X2:.5f})")

    print("\nexact sum against the fast sum at small M (delta 0.3, X 0.2):")
    for M in (20, 40, 60, 80):
        weight = LogWeight(0.3, 0.2, M=M)
        t_exact, exact = timed(lambda: exact_sum(weight), 1)
        t_fast, fast = timed(lambda: fast_sum(weight), 3)
        diff = abs(exact.mean_n - fast.mean_n).max() / M
        print(f"  M {M:3d}: exact {t_exact:7.3f} s ({exact.points:8d} compositions), "
              f"fast {1e3 * t_fast:6.1f} ms, max |d rho| = {diff:.1e}")

    print("\njoint ensemble, delta 0.2 | 0.3, M = 6000 (median of 5):")
    for coupling in COUPLINGS:
        for X in (0.1, 0.3, 1.0):
            t, ens = timed(lambda: CoupledEnsemble(0.2, 0.3, coupling=coupling).compute(X), 5)
            h = ens.results.halves
            print(f"  {coupling:12s} X {X:<4}: {1e3 * t:7.1f} ms, rho_a = {h['1'].rho[0]:.4f} | "
                  f"{h['2'].rho[0]:.4f}")
    print("\njoint ensemble, exact against fast at small M (X 1.0):")
    for coupling, sizes in (("equal-c", (120, 200, 300)), ("equal-height", (120, 200))):
        for M in sizes:
            t_exact, exact = timed(lambda: CoupledEnsemble(
                0.2, 0.3, M=M, coupling=coupling, method="exact").compute(1.0), 1)
            t_fast, fast = timed(lambda: CoupledEnsemble(
                0.2, 0.3, M=M, coupling=coupling).compute(1.0), 1)
            diff = max(abs(exact.results.halves[k].rho - fast.results.halves[k].rho).max()
                       for k in ("1", "2"))
            print(f"  {coupling:12s} M {M:3d}: exact {t_exact:7.2f} s, fast {1e3 * t_fast:7.1f} ms,"
                  f" max |d rho| = {diff:.1e}")


if __name__ == "__main__":
    main()
