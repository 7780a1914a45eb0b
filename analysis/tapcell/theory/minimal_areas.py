"""Minimal in-plane Voronoi area of the central grain of each of the 13
configurations, by constrained optimisation (beyond the paper's group
approximations A_i = c_i A2 + (6 - c_i) A1).

The centre sits at the origin; its 6 neighbours (in angular order, each on the
centre's wall or the other) move freely in the x-z plane.  Constraints: no two of
the 7 grains overlap (in-plane distance >= 1 on the same wall, >= sqrt(1 - delta^2)
across, since the walls are delta apart in y), and every neighbour stays a Voronoi
neighbour of the centre in cyclic order (each edge of the cell has non-negative
length, and consecutive neighbours are less than pi apart, so that they surround it).  The cell's vertices are the circumcentres of the centre and two
consecutive neighbours, so the area is smooth in the positions.  SLSQP from many
random starts; the smallest area wins.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from ..defaults import SEED
from ..files import write_text_atomic
from .configurations import CONFIGURATIONS
from .model import check_delta


def _circumcentres(p):
    """Circumcentres of (0, p_k, p_k+1), k = 0..5."""
    q = np.roll(p, -1, axis=0)
    a2 = (p**2).sum(axis=1)
    b2 = (q**2).sum(axis=1)
    d = 2.0 * (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0])
    x = (q[:, 1] * a2 - p[:, 1] * b2) / d
    z = (p[:, 0] * b2 - q[:, 0] * a2) / d
    return np.column_stack([x, z])


def cell_area(p) -> float:
    """Area of the hexagonal Voronoi cell of the origin among the 6 points p (6, 2),
    assuming each of them bounds it (shoelace over the circumcentres)."""
    v = _circumcentres(p)
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def edge_lengths(p) -> np.ndarray:
    """Signed length of the cell edge on the bisector of each neighbour (negative
    when the neighbour would drop out of the cell or the order would break)."""
    v = _circumcentres(p)
    previous = np.roll(v, 1, axis=0)      # vertex between p_k-1 and p_k
    tangent = np.column_stack([-p[:, 1], p[:, 0]])
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    return ((v - previous) * tangent).sum(axis=1)


def _turns(p) -> np.ndarray:
    """cross(p_k, p_k+1): positive when p_k+1 follows p_k counter-clockwise by less than pi."""
    q = np.roll(p, -1, axis=0)
    return p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]


def _contact_distances(ring: str, delta: float):
    """Pairs (i, j) of the 7 grains (0 = centre) and their smallest distance."""
    sides = [0] + [0 if c == "S" else 1 for c in ring]
    across = math.sqrt(1.0 - delta * delta)
    pairs = [(i, j) for i in range(7) for j in range(i + 1, 7)]
    return pairs, np.array([1.0 if sides[i] == sides[j] else across for i, j in pairs])


#: random starts per configuration: one table for every command (areas, mc, edwards
#: --areas computed), cached once per width
STARTS = 40


def minimal_area(configuration: int, delta: float, starts: int = STARTS, seed: int = SEED):
    """The smallest Voronoi area of the centre of `configuration` (1..13) at delta,
    and the neighbour positions that give it."""
    check_delta(delta)
    ring, _ = CONFIGURATIONS[configuration]
    pairs, dmin = _contact_distances(ring, delta)
    i_idx = np.array([i for i, _ in pairs])
    j_idx = np.array([j for _, j in pairs])

    def points(x):
        return np.vstack([[0.0, 0.0], x.reshape(6, 2)])

    constraints = [
        {"type": "ineq", "fun": lambda x: (np.linalg.norm(points(x)[i_idx] - points(x)[j_idx],
                                                         axis=1) ** 2 - dmin**2)},
        {"type": "ineq", "fun": lambda x: edge_lengths(x.reshape(6, 2))},
        # Consecutive neighbours less than pi apart: they surround the centre (a ring
        # on one circle through the centre would give a degenerate cell of area 0).
        {"type": "ineq", "fun": lambda x: _turns(x.reshape(6, 2)) - 1e-3},
    ]
    rng = np.random.default_rng(seed + configuration)
    # Regular hexagons with alternating radii first (the same for every seed), then
    # random perturbed hexagons.
    regular = [(1.0, 1.0), (0.96, 1.12), (1.12, 0.96), (0.96, 1.04), (1.04, 0.96)]
    best_area, best_points = math.inf, None
    for start in range(len(regular) + starts):
        if start < len(regular):
            angles = np.arange(6) * math.pi / 3
            radii = np.array(regular[start] * 3)
        else:
            angles = (np.arange(6) * math.pi / 3 + rng.uniform(-0.25, 0.25, 6)
                      + rng.uniform(0, 2 * math.pi))
            radii = rng.uniform(1.0, 1.3, 6)
        x0 = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]).ravel()
        result = minimize(lambda x: cell_area(x.reshape(6, 2)), x0, method="SLSQP",
                          constraints=constraints, options={"maxiter": 500, "ftol": 1e-12})
        if not result.success:
            continue
        x = result.x
        feasible = all(np.all(c["fun"](x) > -1e-7) for c in constraints)
        if feasible and result.fun < best_area:
            best_area, best_points = float(result.fun), x.reshape(6, 2)
    if best_points is None:
        raise ArithmeticError(f"no feasible optimum for configuration {configuration}")
    return best_area, best_points


def cache_folder() -> Path:
    """Where computed tables are kept between runs: $TAPCELL_CACHE, else
    $XDG_CACHE_HOME/tapcell, else ~/.cache/tapcell."""
    if os.environ.get("TAPCELL_CACHE"):
        return Path(os.environ["TAPCELL_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "tapcell"


def cache_path(delta: float, starts: int, seed: int) -> Path:
    """The file that keeps the table of (delta, starts, seed) between runs."""
    return cache_folder() / f"minimal_areas_{float(delta)!r}_{int(starts)}_{int(seed)}.json"


@lru_cache(maxsize=16)
def _table(delta: float, starts: int, seed: int) -> tuple:
    """The 13 minimal areas, from the disk cache when this (delta, starts, seed) was
    computed before (a table costs seconds of optimisation), else computed and kept.
    A cache that cannot be read or written is only a warning."""
    path = cache_path(delta, starts, seed)
    try:
        values = json.loads(path.read_text())["areas"]
        # an area is a positive finite number: anything else in the cache is recomputed
        if len(values) == 13 and all(isinstance(v, float) and math.isfinite(v) and v > 0
                                     for v in values):
            return tuple(values)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    values = tuple(minimal_area(c, delta, starts, seed)[0] for c in range(1, 14))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text_atomic(path, json.dumps({"delta": delta, "starts": starts, "seed": seed,
                                            "areas": list(values)}))
    except OSError as err:
        warnings.warn(f"minimal areas not cached in {path.parent}: {err}")
    return values


def minimal_area_table(delta: float, starts: int = STARTS, seed: int = SEED) -> np.ndarray:
    """Minimal areas of configurations 1..13 (d_p^2), cached per (delta, starts, seed)."""
    return np.array(_table(float(delta), int(starts), int(seed)))


def group_area_coefficients(delta: float, **kwargs) -> np.ndarray:
    """c_i of the groups a..e from the computed minimal areas: each group's area is
    the mean over its configurations weighted by their ring multiplicities, written
    as A_i = c_i A2 + (6 - c_i) A1 so that the Edwards model can use it."""
    from .configurations import CONFIG_OF_CODE, GROUP_OF_CONFIG
    from .model import area_equilateral, area_gap
    table = minimal_area_table(delta, **kwargs)
    per_code = table[CONFIG_OF_CODE - 1]
    groups = GROUP_OF_CONFIG[CONFIG_OF_CODE] - 1
    group_area = np.bincount(groups, weights=per_code, minlength=5) / np.bincount(groups, minlength=5)
    return (6.0 * area_equilateral() - group_area) / area_gap(delta)
