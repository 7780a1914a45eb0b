"""The readings of the paper's joint calculation against its published coupled points
(data/paper_coupled.txt): every reading of joint_readings, and the couplings
COUPLINGS_TOO, at each point's X (docs/coupled_reading.md; `tapcell readings`)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..results import Results
from .joint_readings import PAPER_L, PAPER_M, READINGS, reading_pair
from .model import check_delta


@dataclass(frozen=True)
class CoupledPoint:
    """One row of data/paper_coupled.txt: a coupled cell at one S, its X, and the
    paper's calculated rho_a per half (None where it gives none)."""

    deltas: tuple
    S: int
    X: float
    rho_a: tuple | None


PAPER_COUPLED = "paper_coupled.txt"


def read_coupled_points(path=None) -> list[CoupledPoint]:
    """The rows of data/paper_coupled.txt (or of path): 'delta1 delta2 S X rho_a1
    rho_a2', '-' for a rho_a the paper does not give.  ValueError naming the line."""
    from importlib import resources
    text = (resources.files("tapcell").joinpath("data", PAPER_COUPLED).read_text()
            if path is None else open(path).read())
    where = path or PAPER_COUPLED
    points = []
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        if len(words) != 6:
            raise ValueError(f"{where}:{number}: expected 'delta1 delta2 S X rho_a1 rho_a2'")
        try:
            d1, d2, X = float(words[0]), float(words[1]), float(words[3])
            S = int(words[2])
            rho = None if words[4] == "-" else (float(words[4]), float(words[5]))
        except ValueError:
            raise ValueError(f"{where}:{number}: not a number in '{line.strip()}'") from None
        points.append(CoupledPoint((check_delta(d1), check_delta(d2)), S, X, rho))
    return points


#: the couplings of tapcell coupled that the comparison lists beside the readings
COUPLINGS_TOO = ("equal-c", "exchange")


def text_compactivity(point: CoupledPoint) -> float:
    """The X of `point` in the literal model: the mean of the text model's fits to the
    published pure rho_a of the same S (data/paper_dem_triples.txt)."""
    from importlib import resources
    from .calibrate import read_triples
    from .edwards import fit_compactivity
    path = resources.files("tapcell").joinpath("data", "paper_dem_triples.txt")
    triples = read_triples(path, with_taps=True)
    fits = []
    for delta in point.deltas:
        rows = triples[(np.isclose(triples[:, 0], delta)) & (triples[:, 3] == point.S)]
        if not len(rows):
            raise ValueError(f"no published pure rho_a of delta {delta} at S = {point.S}")
        fits.append(fit_compactivity(delta, float(rows[0, 2]), model="text"))
    return float(np.mean(fits))


def compare_readings(points, names=None, model="paper", method="saddle", M=PAPER_M,
                     L=PAPER_L, roughness=None, progress=None) -> Results:
    """Every reading (and the couplings COUPLINGS_TOO) at each point's X: rho_a per half,
    the difference from the paper's pair, and the seconds each took.

    X is the point's (the paper's) for model "paper", text_compactivity for "text" (a
    point without published pure rho_a is skipped, with the reason).
    Returns Results(rows=[{reading, S, X, rho_a: [narrow, wide], paper, difference,
    grains, heights, seconds}], model, method, M, L, roughness, skipped)."""
    from .joint_ensemble import CoupledEnsemble
    names = list(names or [*READINGS, *COUPLINGS_TOO])
    rows, skipped = [], []
    for point in points:
        try:
            X = point.X if str(model) == "paper" else text_compactivity(point)
        except ValueError as err:       # the literal model has no X without pure rho_a
            skipped.append({"deltas": list(point.deltas), "S": point.S, "why": str(err)})
            continue
        for name in names:
            if progress:
                progress(f"{name} at S = {point.S} (X = {X:.5g})")
            start = time.perf_counter()
            if name in READINGS:
                r = reading_pair(name, point.deltas, X, M=M, L=L, model=model,
                                 method=method, roughness=roughness)
                rho = [float(r.halves[k].rho[0]) for k in "12"]
                grains = [r.halves[k].grains for k in "12"]
                heights = [r.halves[k].height for k in "12"]
            else:
                ens = CoupledEnsemble(*point.deltas, M=M, L=L, model=model, coupling=name,
                                      method="saddle" if method == "saddle" else "exact"
                                      ).compute(X=X)
                rho = [float(ens.results.halves[k].rho[0]) for k in "12"]
                grains = [ens.results.halves[k].grains for k in "12"]
                heights = [ens.results.halves[k].top for k in "12"]
            seconds = time.perf_counter() - start
            paper = None if point.rho_a is None else list(point.rho_a)
            rows.append({"reading": name, "deltas": list(point.deltas), "S": point.S,
                         "X": X, "rho_a": rho, "paper": paper,
                         "difference": None if paper is None else
                         [rho[0] - paper[0], rho[1] - paper[1]],
                         "grains": grains, "heights": heights, "seconds": seconds})
    return Results(rows=rows, model=str(model), method=method, M=int(M), L=float(L),
                   roughness=roughness, skipped=skipped)
