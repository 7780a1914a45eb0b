#!/usr/bin/env python3
"""Benchmark of the Monte Carlo spin model kernel: attempted flips per second on one
core (numba), on a 120 x 120 lattice at a few thresholds.

    python3 benchmarks/bench_mc.py

Prints numbers, asserts nothing.  The first call compiles (or loads the cache)."""

import time

from tapcell.theory.montecarlo import SpinModel


def main():
    model = SpinModel(size=120, delta=0.3, seed=15485863)
    start = time.perf_counter()
    model.run(0.5, 0.01)
    print(f"first call (compile or cache load): {time.perf_counter() - start:.2f} s")
    for dA in (-1.0, 0.0, 0.5, 2.0, 1e6):
        model = SpinModel(size=120, delta=0.3, seed=15485863)
        model.run(dA, 1)
        sweeps = 200
        start = time.perf_counter()
        model.run(dA, sweeps)
        elapsed = time.perf_counter() - start
        rate = sweeps * 120 * 120 / elapsed
        print(f"dA = {dA:>9}: {rate / 1e6:6.1f} million attempted flips/s, "
              f"acceptance {model.accepted / model.attempts:.3f}")


if __name__ == "__main__":
    main()
