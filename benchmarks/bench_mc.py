#!/usr/bin/env python3
"""Benchmark of the Monte Carlo spin model kernels: attempted flips per second on one
core (numba), on a 120 x 120 lattice at a few thresholds, for the energy control, for
Metropolis, and for the reference kernel the exact rule replaced (float areas,
`change < dA (A1 - A2)`: ties decided by rounding), interleaved in one run so that the
ratio holds even on a machine that is not idle.

    python3 benchmarks/bench_mc.py [--sweeps 200] [--repeats 3]

Prints numbers, asserts nothing.  The first calls compile (or load the cache)."""

import argparse
import time

import numpy as np

from tapcell.theory.model import area_equilateral, area_isosceles, minimal_areas
from tapcell.theory.configurations import GROUP_OF_CODE
from tapcell.theory.montecarlo import SpinModel, njit


@njit(cache=True)
def reference_sweep(sides, codes, table, slot, area_code, threshold, attempts, seed_state):
    """The kernel before the exact rule: float areas, `change < threshold`."""
    n = sides.shape[0]
    state = seed_state[0]
    accepted = 0
    total_change = 0.0
    for _ in range(attempts):
        state ^= state >> np.uint64(12)
        state ^= state << np.uint64(25)
        state ^= state >> np.uint64(27)
        i = int((state * np.uint64(2685821657736338717)) >> np.uint64(33)) % n
        code_i = codes[i]
        change = area_code[code_i ^ 63] - area_code[code_i]
        for k in range(6):
            j = table[i, k]
            bit = 1 << slot[i, k]
            change += area_code[codes[j] ^ bit] - area_code[codes[j]]
        if change < threshold:
            sides[i] = 1 - sides[i]
            codes[i] = code_i ^ 63
            for k in range(6):
                j = table[i, k]
                codes[j] ^= 1 << slot[i, k]
            accepted += 1
            total_change += change
    seed_state[0] = state
    return accepted, total_change


def rate(run, sweeps, size=120):
    start = time.perf_counter()
    run(sweeps)
    return sweeps * size * size / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweeps", type=float, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    delta = 0.3
    unit = area_equilateral() - area_isosceles(delta)
    group_areas = minimal_areas(delta)[GROUP_OF_CODE]     # the reference's float table
    start = time.perf_counter()
    SpinModel(size=120, delta=delta).run(0.5, 0.01)
    SpinModel(size=120, delta=delta).run(0.5, 0.01, temperature=1.0)
    probe = SpinModel(size=120, delta=delta)
    reference_sweep(probe.sides, probe.codes, probe.table, probe.slot, group_areas,
                    0.5 * unit, 10, probe.seed_state)
    print(f"first calls (compile or cache load): {time.perf_counter() - start:.2f} s")
    print(f"{args.sweeps:g} sweeps of 120 x 120, best of {args.repeats}, group areas, "
          "million attempted flips per second")
    print(f"{'dA':>9} {'exact rule':>11} {'reference':>10} {'ratio':>6} {'acceptance':>10}")
    for dA in (-1.0, 0.0, 0.5, 2.0, 1e6):
        exact, reference = [], []
        for _ in range(args.repeats):           # interleaved: the same machine state
            model = SpinModel(size=120, delta=delta, seed=15485863)
            model.run(dA, 1)
            exact.append(rate(lambda s: model.run(dA, s), args.sweeps))
            old = SpinModel(size=120, delta=delta, seed=15485863)
            attempts = int(args.sweeps * 120 * 120)
            reference.append(rate(lambda s: reference_sweep(
                old.sides, old.codes, old.table, old.slot, group_areas, dA * unit,
                attempts, old.seed_state), args.sweeps))
        e, r = max(exact), max(reference)
        print(f"{dA:>9g} {e / 1e6:>11.1f} {r / 1e6:>10.1f} {e / r:>6.3f} "
              f"{model.accepted / model.attempts:>10.3f}")
    for T in (0.2, 1.0, 5.0):
        best = 0.0
        for _ in range(args.repeats):
            model = SpinModel(size=120, delta=delta, seed=15485863)
            model.run(0.0, 1, temperature=T)
            best = max(best, rate(lambda s: model.run(0.0, s, temperature=T), args.sweeps))
        print(f"Metropolis T = {T:g}: {best / 1e6:.1f} million attempted flips/s, "
              f"acceptance {model.accepted / model.attempts:.3f}")


if __name__ == "__main__":
    main()
