"""The study against the paper at a glance: per cell and S, the paper's rho_a and X beside
ours, and how many of our standard errors lie between them (the table at the top of the
study page).

The paper gives, per S = 100, 300, 600, the DEM's rho_a and fitted X of the pure cells
0.2 and 0.3 (data/paper_dem_triples.txt), and for the coupled cell 0.2 | 0.3 the X (the
mean of its pure cells') and the rho_a of each half from its joint calculation
(data/paper_coupled.txt).  Its other widths have no published DEM numbers: "—" (the
0.25 | 0.35 cell's X is the experiment's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..theory.calibrate import paper_dem_values
from ..theory.reading_comparison import read_coupled_points

HALF_NAMES = {"1": "narrow", "2": "wide"}
# The paper's DEM coupled cell.  Its 0.25 | 0.35 cell is the experiment's ("In the
# experiments the cell of the coupled system was a bit wider and had delta = 0.25 on one
# side and delta = 0.35 on the other"): its X is not a DEM number to compare with.
PAPER_DEM_COUPLED = ((0.2, 0.3),)


@dataclass(frozen=True)
class Comparison:
    """One cell (or half) at one S: ours with its standard error over realisations, the
    paper's where it has one (None where not), and what the paper's number is."""

    cell: str
    S: int
    realisations: int
    rho_a: float
    rho_a_err: float
    X: float
    X_err: float
    paper_rho_a: float | None = None
    paper_X: float | None = None
    paper_source: str = "DEM"

    @property
    def rho_a_sigmas(self) -> float | None:
        return sigmas(self.rho_a, self.rho_a_err, self.paper_rho_a)

    @property
    def X_sigmas(self) -> float | None:
        return sigmas(self.X, self.X_err, self.paper_X)


def sigmas(ours: float, err: float, paper: float | None) -> float | None:
    """(ours - paper) in our standard errors; None without a paper value, or without an
    error to count in (one realisation, a failed fit; None or NaN as the JSON has it)."""
    if paper is None or ours is None or err is None:
        return None
    if not (math.isfinite(ours) and math.isfinite(err)) or err <= 0:
        return None
    return (ours - paper) / err


def _finite(value) -> float:
    return float(value) if value is not None else math.nan


def paper_rho_a() -> dict:
    """Every rho_a the paper publishes, by the cell names of `comparisons` ("pure 0.2",
    "0.2|0.3 narrow"): [(S, rho_a)] in order of S, the S our study has not reached too."""
    points = {f"pure {delta}": sorted((S, rho) for S, (_, rho) in per_S.items())
              for delta, per_S in paper_dem_values().items()}
    for p in read_coupled_points():
        if p.deltas in PAPER_DEM_COUPLED and p.rho_a:
            pair = "|".join(f"{d:g}" for d in p.deltas)
            for k, half in HALF_NAMES.items():
                points.setdefault(f"{pair} {half}", []).append((p.S, p.rho_a[int(k) - 1]))
    return {cell: sorted(v) for cell, v in points.items()}


def comparisons(result: dict) -> list[Comparison]:
    """Every pure cell and every half of a coupled cell at every S the study reached,
    pure cells first, each by width and S."""
    paper = paper_dem_values()
    coupled_paper = {(p.deltas, p.S): p for p in read_coupled_points()
                     if p.deltas in PAPER_DEM_COUPLED}
    rows = []
    for delta, per_S in sorted(result["pure"].items(), key=lambda kv: float(kv[0])):
        for S, e in sorted(per_S.items()):
            X, rho = paper.get(delta, {}).get(int(S), (None, None))
            rows.append(Comparison(f"pure {delta}", int(S), e["realisations"],
                                   e["rho"]["a"], _finite(e["rho_err"]["a"]), _finite(e["X"]),
                                   _finite(e.get("X_err")), rho, X))
    for pair, per_S in sorted(result["coupled"].items()):
        deltas = tuple(float(d) for d in pair.split("|"))
        for S, e in sorted(per_S.items()):
            point = coupled_paper.get((deltas, int(S)))
            for k, half in HALF_NAMES.items():
                rho = point.rho_a[int(k) - 1] if point and point.rho_a else None
                rows.append(Comparison(
                    f"{pair} {half}", int(S), e["realisations"], e["measured"][k]["a"],
                    _finite(e["measured_err"][k]["a"]), _finite(e["X"]),
                    _finite(e.get("X_err")), rho, point.X if point else None,
                    "joint calculation"))
    return rows


def _number(value, digits: int) -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _ours(value: float, err: float, digits: int) -> str:
    if not math.isfinite(value):
        return "—"
    return f"{value:.{digits}f} ± {err:.{digits}f}" if math.isfinite(err) else \
        f"{value:.{digits}f}"


def _in_errors(value: float | None) -> str:
    return "—" if value is None else f"{value:+.1f}"


def comparison_lines(rows: list[Comparison]) -> list[str]:
    """The comparison as a markdown table, and what its columns mean."""
    lines = ["| cell | S | R | rho_a, paper | rho_a, ours | in errors | X, paper | X, ours "
             "| in errors |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        mark = "*" if r.paper_source != "DEM" and r.paper_rho_a is not None else ""
        lines.append(f"| {r.cell} | {r.S} | {r.realisations} | "
                     f"{_number(r.paper_rho_a, 3)}{mark} | {_ours(r.rho_a, r.rho_a_err, 3)} | "
                     f"{_in_errors(r.rho_a_sigmas)} | {_number(r.paper_X, 4)} | "
                     f"{_ours(r.X, r.X_err, 4)} | {_in_errors(r.X_sigmas)} |")
    return lines + ["", "*in errors*: (ours − paper) in our standard errors over "
                    "realisations; — where the paper gives no number or ours has no "
                    "error (one realisation).  Ours: the DEM's rho_a, and X fitted to it "
                    "(a coupled cell: the mean of its pure cells' X, as the paper's).  "
                    "\\* the paper's joint calculation of the half, not a DEM measurement."]
