"""The Monte Carlo spin model of the paper ("Incompatible domain structure can be
described by Monte Carlo simulations"; Methods, "Monte Carlo model").

Grains on a periodic triangular lattice are two-state spins (front/rear wall).  The
energy is the total area: the sum over grains of the minimal area of each grain's
configuration.  The elementary step is one grain switching sides; instead of a
temperature, a step is accepted by the change of total area against dA (in units of
A1 - A2), as the paper's text says: for dA < 0 a step is allowed only if it reduces the
area by more than |dA| (change < dA, strict); for dA > 0 only steps that increase the
area by more than dA are suppressed (change <= dA, inclusive).  At dA = 0 the rule is an
option (`rule_at_zero`): strict by default (Methods: "volume change less than Delta V").

Area changes are exact: areas are integers in a quantum of the area (a tenth of
A1 - A2 for the paper's group areas, whose changes all lie on that grid; 1e-9 (A1 - A2)
for per-configuration areas), so a change that equals the threshold, or a sum of
changes that is zero, is decided by the rule and not by floating-point rounding.

The kernel keeps every grain's 6-bit ring code (bit k: neighbour k on the grain's
own wall), so a flip changes 7 codes and the area change is 7 table look-ups.
"""

from __future__ import annotations

import math

import numpy as np

from ..defaults import SEED
from ..files import save_figure
from .configurations import CONFIG_OF_CODE, GROUP_OF_CODE
from .model import AREA_COEFFICIENTS, area_equilateral, area_gap, check_delta, minimal_areas

try:
    from numba import njit
except ImportError:  # the kernel then runs (slowly) as plain Python
    def njit(*args, **kwargs):
        def wrap(f):
            return f
        return wrap(args[0]) if args and callable(args[0]) else wrap

# Axial steps of the triangular lattice, in angular order (as pair_counts.STEPS).
STEPS = ((1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1))


def neighbour_table(size: int) -> np.ndarray:
    """(size*size, 6) indices of the 6 neighbours, in angular order, on a periodic
    size x size rhombus of the triangular lattice (axial coordinates)."""
    if size < 3:
        raise ValueError(f"the lattice needs at least 3 x 3 sites, got {size}")
    q, r = np.divmod(np.arange(size * size), size)
    table = np.empty((size * size, 6), dtype=np.int64)
    for k, (dq, dr) in enumerate(STEPS):
        table[:, k] = ((q + dq) % size) * size + (r + dr) % size
    return table


def reverse_slot(table: np.ndarray) -> np.ndarray:
    """slot[i, k]: the position of i in the ring of its k-th neighbour (k + 3 mod 6)."""
    return np.tile((np.arange(6) + 3) % 6, (len(table), 1))


def ring_codes(sides: np.ndarray, table: np.ndarray) -> np.ndarray:
    same = sides[table] == sides[:, None]
    return (same.astype(np.int64) << np.arange(6)).sum(axis=1)


def area_of_code(delta: float, per_configuration=None) -> np.ndarray:
    """Minimal area (d_p^2) of each of the 64 ring codes: the paper's group areas
    A_a..A_e, or a 13-entry table per configuration."""
    if per_configuration is None:
        return minimal_areas(delta)[GROUP_OF_CODE]
    areas = np.asarray(per_configuration, dtype=float)
    if areas.shape != (13,):
        raise ValueError("per-configuration areas need 13 values")
    return areas[CONFIG_OF_CODE - 1]


RULES_AT_ZERO = ("strict", "inclusive")
PER_CONFIGURATION_QUANTUM = 1e-9      # of A1 - A2


def area_units(delta: float, per_configuration=None) -> tuple[np.ndarray, float]:
    """Each ring code's minimal area as an integer number of quanta above 6 A1, and
    the quantum (d_p^2): exact for the paper's group areas A_i = 6 A1 - c_i (A1 - A2)
    (a tenth of A1 - A2; c_i in tenths), 1e-9 (A1 - A2) for per-configuration areas."""
    unit = area_gap(delta)
    if per_configuration is None:
        tenths = np.rint(10 * AREA_COEFFICIENTS).astype(np.int64)
        if not np.allclose(tenths, 10 * AREA_COEFFICIENTS, rtol=0, atol=1e-9):
            raise ValueError("group coefficients c_i must be whole tenths")
        return -tenths[GROUP_OF_CODE], unit / 10
    quantum = unit * PER_CONFIGURATION_QUANTUM
    areas = area_of_code(delta, per_configuration)
    return np.rint((areas - 6 * area_equilateral()) / quantum).astype(np.int64), quantum


def threshold_units(dA: float, unit: float, quantum: float) -> float:
    """dA (units of A1 - A2) in quanta; a whole number of quanta up to rounding is
    that whole number (0.3 is 3 tenths, not 3.0000000000000004): within 1e-6 of it,
    relative to the value above 1."""
    value = dA * unit / quantum
    nearest = round(value)
    return float(nearest) if abs(value - nearest) <= 1e-6 * max(1.0, abs(value)) else value


def accepts_ties(dA: float, rule_at_zero: str = "strict") -> bool:
    """The paper's rule: strict for dA < 0, inclusive for dA > 0; at 0 the option."""
    if rule_at_zero not in RULES_AT_ZERO:
        raise ValueError(f"rule_at_zero must be one of {RULES_AT_ZERO}, got {rule_at_zero!r}")
    return dA > 0 or (dA == 0 and rule_at_zero == "inclusive")


def acceptance_limit(threshold: float, inclusive: bool) -> int:
    """The largest integer area change (quanta) that the energy control accepts: a
    change below the threshold, or equal to it when inclusive.  One integer comparison
    per flip in the kernel, exact for any threshold."""
    limit = math.floor(threshold)
    if limit == threshold and not inclusive:
        limit -= 1
    return int(limit)


@njit(cache=True)
def _next(state):
    """xorshift64* step: the new state and a 64-bit output."""
    state ^= state >> np.uint64(12)
    state ^= state << np.uint64(25)
    state ^= state >> np.uint64(27)
    return state, state * np.uint64(2685821657736338717)


@njit(cache=True)
def _flip_change(i, codes, table, slot, area_code):
    """Area change (quanta) of flipping grain i: its own ring and its 6 neighbours'."""
    code_i = codes[i]
    change = area_code[code_i ^ 63] - area_code[code_i]
    for k in range(6):
        j = table[i, k]
        change += area_code[codes[j] ^ (1 << slot[i, k])] - area_code[codes[j]]
    return change


@njit(cache=True)
def _flip(i, sides, codes, table, slot):
    sides[i] = 1 - sides[i]
    codes[i] ^= 63
    for k in range(6):
        codes[table[i, k]] ^= 1 << slot[i, k]


@njit(cache=True)
def _sweep_energy(sides, codes, table, slot, area_code, limit, attempts, seed_state):
    """`attempts` flip attempts under the energy control: a flip is accepted when its
    area change (integer quanta of area_code) is at most limit (acceptance_limit).
    Returns the accepted count and their total change; seed_state is a one-element
    uint64 array (xorshift64*), updated in place."""
    n = sides.shape[0]
    state = seed_state[0]
    accepted = 0
    total_change = 0
    for _ in range(attempts):
        state, out = _next(state)
        i = int(out >> np.uint64(33)) % n
        change = _flip_change(i, codes, table, slot, area_code)
        if change <= limit:
            _flip(i, sides, codes, table, slot)
            accepted += 1
            total_change += change
    seed_state[0] = state
    return accepted, total_change


@njit(cache=True)
def _sweep_metropolis(sides, codes, table, slot, area_code, beta, attempts, seed_state):
    """`attempts` Metropolis flip attempts: accepted with probability
    min(1, exp(-beta change)), beta in inverse quanta.  Returns as _sweep_energy."""
    n = sides.shape[0]
    state = seed_state[0]
    accepted = 0
    total_change = 0
    for _ in range(attempts):
        state, out = _next(state)
        i = int(out >> np.uint64(33)) % n
        change = _flip_change(i, codes, table, slot, area_code)
        ok = change <= 0
        if not ok:
            state, out = _next(state)
            uniform = float(out >> np.uint64(11)) * (1.0 / 9007199254740992.0)
            ok = uniform < np.exp(-beta * change)
        if ok:
            _flip(i, sides, codes, table, slot)
            accepted += 1
            total_change += change
    seed_state[0] = state
    return accepted, total_change


class SpinModel:
    """The paper's Monte Carlo spin model: a triangular lattice of size x size grains,
    each on the front or the rear wall, flipped one at a time under an energy control
    (a flip is accepted when it changes the area by less than dA) or, with a
    temperature, by Metropolis.

    Parameters
    ----------
    size : int
        Lattice of size x size grains (periodic).
    delta : float
        Cell width (1 + delta) d_p, for the configuration areas.
    seed : int
        Random seed (the initial sides and the flips).
    sides : array of int, optional
        Initial side (0 front, 1 rear) per grain; random by default.
    per_configuration : array (13,), optional
        Minimal area of each configuration (d_p^2); None: the paper's group areas.
    rule_at_zero : str
        At dA = 0, is an exactly zero area change accepted? "strict" (no) or "inclusive".

    Examples
    --------
    >>> model = SpinModel(size=120, delta=0.3, seed=15485863)
    >>> flips = model.run(dA=0.5, sweeps=50)
    >>> 0.0 <= model.order_parameter() <= 1.0          # rho_a
    True
    """

    def __init__(self, size: int = 120, delta: float = 0.3, seed: int = SEED,
                 sides=None, per_configuration=None, rule_at_zero: str = "strict"):
        self.size = int(size)
        self.table = neighbour_table(self.size)
        self.slot = reverse_slot(self.table)
        self.delta = check_delta(delta)
        self.area_code = area_of_code(self.delta, per_configuration)
        self.units, self.quantum = area_units(delta, per_configuration)
        self.unit = area_gap(delta)   # A1 - A2
        accepts_ties(0.0, rule_at_zero)                           # checks the option
        self.rule_at_zero = rule_at_zero
        rng = np.random.default_rng(seed)
        n = self.size * self.size
        self.sides = (rng.integers(0, 2, n) if sides is None
                      else np.asarray(sides, dtype=np.int64).copy())
        self.sides = self.sides.astype(np.int64)
        self.codes = ring_codes(self.sides, self.table)
        self.seed_state = np.array([np.uint64(rng.integers(1, 2**63))], dtype=np.uint64)
        self.area_quanta = int(self.units[self.codes].sum())   # above 6 A1 per grain
        self.area = len(self.sides) * 6 * area_equilateral() + self.area_quanta * self.quantum
        self.attempts = 0
        self.accepted = 0

    def total_area(self) -> float:
        return float(self.area_code[ring_codes(self.sides, self.table)].sum())

    def run(self, dA: float, sweeps: float, temperature: float | None = None) -> int:
        """Attempts sweeps * N flips with threshold dA (units of A1 - A2), or, with a
        temperature T (units of A1 - A2), Metropolis flips: accepted with probability
        min(1, exp(-change / T)); dA is then not used."""
        attempts = int(round(sweeps * len(self.sides)))
        if temperature is not None and not (temperature > 0 and np.isfinite(temperature)):
            raise ValueError(f"temperature must be a finite number > 0, got {temperature}")
        lattice = (self.sides, self.codes, self.table, self.slot, self.units)
        if temperature is None:
            limit = acceptance_limit(threshold_units(dA, self.unit, self.quantum),
                                     accepts_ties(dA, self.rule_at_zero))
            accepted, change = _sweep_energy(*lattice, limit, attempts, self.seed_state)
        else:
            beta = self.quantum / (self.unit * temperature)
            accepted, change = _sweep_metropolis(*lattice, beta, attempts, self.seed_state)
        self.area_quanta += int(change)
        self.area = len(self.sides) * 6 * area_equilateral() + self.area_quanta * self.quantum
        self.attempts += attempts
        self.accepted += accepted
        return accepted

    def group_fractions(self) -> np.ndarray:
        return np.bincount(GROUP_OF_CODE[self.codes], minlength=5) / len(self.codes)

    def order_parameter(self) -> float:
        return float(self.group_fractions()[0])

    def flip_quanta(self) -> np.ndarray:
        """Exact area change (integer quanta) of flipping each grain in the current state."""
        change = self.units[self.codes ^ 63] - self.units[self.codes]
        for k in range(6):
            j = self.table[:, k]
            bit = 1 << self.slot[:, k]
            change = change + self.units[self.codes[j] ^ bit] - self.units[self.codes[j]]
        return change

    def flip_changes(self) -> np.ndarray:
        """Area change (units of A1 - A2) of flipping each grain in the current state."""
        return self.flip_quanta() * (self.quantum / self.unit)

    def acceptable(self, dA: float) -> np.ndarray:
        """Which grains' flips the rule accepts now at dA (the kernel's own test)."""
        threshold = threshold_units(dA, self.unit, self.quantum)
        inclusive = accepts_ties(dA, self.rule_at_zero)
        return self.flip_quanta() <= acceptance_limit(threshold, inclusive)


def relax(model: SpinModel, dA: float, window: float = 5.0, tolerance: float = 2e-3,
          max_sweeps: float = 2000.0, temperature: float | None = None) -> dict:
    """Runs until rho_a is stationary: the mean over a window of `window` sweeps
    changes by less than `tolerance` from the previous window, or no flip is accepted
    in a window (a frozen state), or max_sweeps is reached.  With a temperature the
    flips are Metropolis ones (SpinModel.run), under the same stopping rule."""
    previous = None
    sweeps = 0.0
    while True:
        samples, accepted = [], 0
        for _ in range(5):
            accepted += model.run(dA, window / 5, temperature)
            samples.append(model.order_parameter())
        sweeps += window
        mean = float(np.mean(samples))
        if accepted == 0:
            return {"rho_a": mean, "sweeps": sweeps, "reason": "frozen"}
        if previous is not None and abs(mean - previous) < tolerance:
            return {"rho_a": mean, "sweeps": sweeps, "reason": "stationary"}
        if sweeps >= max_sweeps:
            return {"rho_a": mean, "sweeps": sweeps, "reason": "max_sweeps"}
        previous = mean


def order_parameter_curve(delta: float, thresholds, runs: int = 10, size: int = 120,
                          seed: int = SEED, per_configuration=None,
                          rule_at_zero: str = "strict", **relax_options) -> dict:
    """rho_a (mean and standard deviation over `runs` independent random starts)
    against the threshold dA (paper's Fig. 5)."""
    rng = np.random.default_rng(seed)
    means, stds, sweeps = [], [], []
    for dA in thresholds:
        values, used = [], []
        for _ in range(runs):
            model = SpinModel(size=size, delta=delta, seed=int(rng.integers(1, 2**62)),
                              per_configuration=per_configuration, rule_at_zero=rule_at_zero)
            out = relax(model, dA, **relax_options)
            values.append(out["rho_a"])
            used.append(out["sweeps"])
        means.append(float(np.mean(values)))
        stds.append(float(np.std(values)))
        sweeps.append(float(np.mean(used)))
    return {"delta": delta, "dA": [float(t) for t in thresholds], "rho_a": means,
            "rho_a_std": stds, "sweeps": sweeps, "runs": runs, "size": size,
            "rule_at_zero": rule_at_zero}


def temperature_curve(delta: float, temperatures, runs: int = 10, size: int = 120,
                      seed: int = SEED, per_configuration=None, **relax_options) -> dict:
    """rho_a (mean and standard deviation over `runs` random starts) against the
    temperature T (units of A1 - A2) of Metropolis flips, stopped as the dA curve."""
    rng = np.random.default_rng(seed)
    means, stds, sweeps = [], [], []
    for temperature in temperatures:
        values, used = [], []
        for _ in range(runs):
            model = SpinModel(size=size, delta=delta, seed=int(rng.integers(1, 2**62)),
                              per_configuration=per_configuration)
            out = relax(model, 0.0, temperature=float(temperature), **relax_options)
            values.append(out["rho_a"])
            used.append(out["sweeps"])
        means.append(float(np.mean(values)))
        stds.append(float(np.std(values)))
        sweeps.append(float(np.mean(used)))
    return {"delta": delta, "T": [float(t) for t in temperatures], "rho_a": means,
            "rho_a_std": stds, "sweeps": sweeps, "runs": runs, "size": size}


def flip_statistics(delta: float, size: int = 120, seed: int = SEED, dA: float = 0.0,
                    sweeps: float = 50.0, per_configuration=None) -> dict:
    """Mean area change (units of A1 - A2) of flipping a grain, per group of its
    configuration, in states relaxed at dA (the paper: flipping a group-c grain in its
    average neighbourhood increases the area on average)."""
    model = SpinModel(size=size, delta=delta, seed=seed, per_configuration=per_configuration)
    model.run(dA, sweeps)
    change = model.flip_changes()
    groups = GROUP_OF_CODE[model.codes]
    return {"delta": delta, "dA": dA, "sweeps": sweeps,
            "mean_change": [float(change[groups == g].mean()) if np.any(groups == g)
                            else float("nan") for g in range(5)],
            "count": [int(np.sum(groups == g)) for g in range(5)]}


def plot_curves(curves, path) -> None:
    """rho_a against dA for each delta (paper's Fig. 5)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.4), dpi=120)
    key = "T" if "T" in curves[0] else "dA"
    for curve, colour in zip(curves, ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"]):
        ax.errorbar(curve[key], curve["rho_a"], yerr=curve["rho_a_std"], fmt="o-", ms=3,
                    capsize=2, color=colour, label=rf"$\delta = {curve['delta']}$")
    if key == "T":
        ax.set_xscale("log")
    ax.set_xlabel(r"$T / (A_1 - A_2)$ (Metropolis)" if key == "T" else r"$dA / (A_1 - A_2)$")
    ax.set_ylabel(r"$\rho_a$")
    ax.set_title(f"Monte Carlo, {curves[0]['size']}$^2$ grains, {curves[0]['runs']} runs",
                 fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
