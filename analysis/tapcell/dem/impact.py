"""One impact at the decks' contact settings (inputs/impact.in), measured: the
particle-impact checks of the DEM literature (Chung and Ooi 2011) to run after any
change of E, e, mu or dt.

impact_measures is a plain function of the per-step series the deck writes; run_impact
runs the deck for one case.  Lengths in m, speeds in m/s, spin in rad/s (about y)."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np

from ..errors import TapcellError
from ..files import number_rows
from .runner import DECKS, check_deck_variable

TARGETS = ("wall", "grain")
COLUMNS = ("step", "x1", "z1", "vx1", "vz1", "wy1", "x2", "z2", "vx2", "vz2", "wy2")


class ImpactError(TapcellError):
    """An impact run that did not give a whole contact (or did not run)."""


def read_impact(path) -> dict:
    """impact.txt as columns (COLUMNS): its title line, then one line of COLUMNS a step."""
    lines = Path(path).read_text().splitlines()
    if not lines or lines[0].lstrip("# ").split() != list(COLUMNS):
        raise ImpactError(f"{path}: expected the title line '{' '.join(COLUMNS)}' "
                          "(inputs/impact.in writes it)")
    try:
        data = number_rows([line.split() for line in lines[1:] if line.strip()], len(COLUMNS))
    except ValueError as err:
        raise ImpactError(f"{path}: {err}: every line needs the {len(COLUMNS)} numbers "
                          f"{' '.join(COLUMNS)}") from None
    return {name: data[:, k] for k, name in enumerate(COLUMNS)}


def hertz_contact_time(dp: float, density: float, youngs: float, poisson: float,
                       speed: float, target: str) -> float:
    """2.87 (m*^2 / (R* E*^2 v))^(1/5), the elastic Hertz contact time of a normal
    impact at speed v (Johnson, Contact Mechanics), with E* = E / (2 (1 - nu^2)) for
    both targets: the decks' walls (wall/gran ... type 1) have the grains' material,
    and LIGGGHTS mixes the two moduli as for two grains.  m* = m, R* = R on the wall
    (a flat of infinite mass); m* = m/2, R* = R/2 grain on grain."""
    mass = density * math.pi / 6.0 * dp**3
    estar = youngs / (2.0 * (1.0 - poisson**2))
    m, r = (mass, dp / 2) if target == "wall" else (mass / 2, dp / 4)
    return 2.87 * (m * m / (r * estar * estar * speed)) ** 0.2


def impact_measures(series: dict, dp: float, target: str, dt: float) -> dict:
    """From the per-step series of one impact: the contact's duration (steps and s),
    its largest overlap (in d_p), the normal restitution e_n = -v'_n / v_n of the
    relative velocity, the tangential ratio v'_t / v_t (NaN for a normal impact) and
    the moving grain's spin after the impact, omega_y and r omega_y / v_t."""
    if target not in TARGETS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}, got {target!r}")
    x1, z1 = series["x1"], series["z1"]
    v1 = np.column_stack([series["vx1"], series["vz1"]])
    if target == "wall":
        gap = np.column_stack([np.zeros_like(z1), z1])        # from the floor's contact point
        overlap = dp / 2 - z1
        relative = v1
    else:
        gap = np.column_stack([x1 - series["x2"], z1 - series["z2"]])
        overlap = dp - np.hypot(gap[:, 0], gap[:, 1])
        relative = v1 - np.column_stack([series["vx2"], series["vz2"]])
    touching = overlap > 0
    if not touching.any():
        raise ImpactError("the grains never touched: a longer run (steps) or a smaller gap")
    first = int(np.argmax(touching))
    if touching[-1]:
        raise ImpactError("the contact had not ended when the run did: more steps")
    if touching[0]:
        raise ImpactError("the grains touched from the first step: a larger gap")
    normal = gap[first] / np.hypot(*gap[first])
    tangent = np.array([normal[1], -normal[0]])
    before, after = relative[0], relative[-1]
    vn, vt = before @ normal, before @ tangent
    spin = float(series["wy1"][-1])
    return {"contact_steps": int(touching.sum()), "contact_time": float(touching.sum() * dt),
            "max_overlap": float(overlap.max() / dp),
            "normal_restitution": float(-(after @ normal) / vn),
            "tangential_ratio": float((after @ tangent) / vt) if abs(vt) > 1e-12 * abs(vn)
            else math.nan,
            "spin": spin,
            "spin_ratio": float(0.5 * dp * spin / vt) if abs(vt) > 1e-12 * abs(vn) else math.nan}


def run_impact(folder: Path, target: str = "wall", speed: float = 0.34, angle: float = 0.0,
               dt: float = 2e-5, lmp: str = "lmp", decks: Path | None = None,
               **material) -> dict:
    """Runs inputs/impact.in for one case in folder (made if need be) and returns its
    impact_measures with the case, the Hertz contact time and dt's share of it.
    material: dp, youngs, poisson, restitution, friction, density, tangential_damping
    (on | off) (the deck's defaults where not given)."""
    if target not in TARGETS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}, got {target!r}")
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed must be > 0, got {speed}")
    if not 0 <= angle < 90:
        raise ValueError(f"angle must be in [0, 90) degrees from the normal, got {angle}")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be > 0, got {dt}")
    deck = Path(decks if decks is not None else DECKS) / "impact.in"
    variables = {"target": target, "speed": speed, "angle": angle, "dt": dt,
                 "out": Path(folder).absolute(), **material}
    command = [lmp, "-log", "none", "-in", str(deck)]
    for name, value in variables.items():
        command += ["-var", name, check_deck_variable(name, value)]
    Path(folder).mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(command, capture_output=True, text=True, errors="replace",
                          stdin=subprocess.DEVNULL)
    if proc.returncode != 0:
        lines = (proc.stdout + proc.stderr).splitlines()
        raise ImpactError(next((l for l in lines if l.startswith("ERROR")),
                               f"lmp ended with code {proc.returncode}"))
    defaults = _deck_material(deck)
    mat = {k: float(material.get(k, defaults[k])) for k in defaults}
    measured = impact_measures(read_impact(Path(folder) / "impact.txt"), mat["dp"], target, dt)
    hertz = hertz_contact_time(mat["dp"], mat["density"], mat["youngs"], mat["poisson"],
                               speed * math.cos(math.radians(angle)), target)
    return {"target": target, "speed": speed, "angle": angle, "dt": dt, **measured,
            "hertz_time": hertz, "dt_over_hertz": dt / hertz}


def _deck_material(deck: Path) -> dict:
    from .runner import deck_defaults
    defaults = deck_defaults(deck)
    return {k: defaults[k] for k in ("dp", "youngs", "poisson", "density")}
