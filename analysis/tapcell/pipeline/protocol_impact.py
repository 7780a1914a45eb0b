"""The impact check (tapcell impact) at every protocol of the scan: one grain strikes the
floor wall and a grain at rest at the speed its tap gives, sqrt(2 g E d_p), with the
protocol's contact (restitution, friction, modulus), normally and at 45 degrees.  It says
whether the contact restitutes as set and how many steps a contact lasts at the
protocol's dt (docs/protocol/README.md, "The impact check").

    python -m tapcell.pipeline.protocol_scan --impact --out docs/protocol
"""

from __future__ import annotations

import math
from pathlib import Path

import yaml

from ..dem.impact import run_impact
from ..dem.runner import DECKS, deck_defaults

#: the tap deck's variables that the impact deck takes as they are
MATERIAL = ("dp", "youngs", "poisson", "restitution", "friction", "density",
            "tangential_damping")
TARGETS = ("wall", "grain")
ANGLES = (0.0, 45.0)


def impact_case(deck: dict, defaults: dict) -> tuple[float, float, dict]:
    """(impact speed in m/s, dt in s, the impact deck's material) of a protocol: its
    config's deck values over the tap deck's defaults.  The speed is the fall from the
    top of the flight, sqrt(2 g E d_p) (fix tap's kick to a flight of E d_p)."""
    value = {**defaults, **{k: str(v) for k, v in deck.items()}}
    g, energy, dp = (float(value[k]) for k in ("gravity", "energy", "dp"))
    speed = math.sqrt(2.0 * g * energy * dp)
    # every material word from the tap deck: the impact deck's own defaults may differ
    material = {k: value[k] for k in MATERIAL}
    return speed, float(value["dt"]), material


def scan_configs(configs: Path) -> list[tuple[Path, dict]]:
    """(path, config) of every study config in the folder configs, in name order."""
    return [(path, yaml.safe_load(path.read_text()) or {})
            for path in sorted(Path(configs).glob("*.yaml"))]


def protocols(configs: Path, defaults: dict | None = None) -> dict:
    """name -> the config's deck values: the decks' own ("decks": their defaults) and
    every config in the folder configs; a config whose impact (impact_case over the tap
    deck's defaults) is one before it (a protocol taken on to more taps, the decks'
    runs taken on, another filling) is the same protocol, checked once."""
    defaults = deck_defaults(DECKS / "tap_pure.in") if defaults is None else defaults
    found, cases = {"decks": {}}, [impact_case({}, defaults)]
    for path, config in scan_configs(configs):
        deck = {k: v for k, v in (config.get("deck") or {}).items() if k != "length"}
        case = impact_case(deck, defaults)
        if case not in cases:
            found[path.stem] = deck
            cases.append(case)
    return found


def impact_checks(configs: Path, folder: Path, lmp: str = "lmp", decks: Path = DECKS,
                  echo=print) -> dict:
    """Every protocol's impacts: name -> {speed, dt, material, impacts: [run_impact]}."""
    defaults = deck_defaults(Path(decks) / "tap_pure.in")
    out = {}
    for name, deck in protocols(configs, defaults).items():
        speed, dt, material = impact_case(deck, defaults)
        impacts = [run_impact(Path(folder) / name / f"{target}_{angle:g}", target, speed,
                              angle, dt, lmp=lmp, decks=decks, **material)
                   for target in TARGETS for angle in ANGLES]
        out[name] = {"speed": speed, "dt": dt, "material": material, "impacts": impacts}
        echo(f"impact: {name}: {len(impacts)} impacts at {speed:.3f} m/s")
    return out


def _value(x, digits: int) -> str:
    """x, or "-" for none (a normal impact has no tangential rebound)."""
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}f}"


def impact_lines(checks: dict) -> list[str]:
    """The checks as a markdown table: one row per protocol, target and angle."""
    lines = ["| protocol | speed (m/s) | target | angle | steps | t_c / t_Hertz | overlap / d_p "
             "| e_n | v't / v_t | r w / v_t |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name, check in checks.items():
        for i in check["impacts"]:
            lines.append(f"| {name} | {check['speed']:.3f} | {i['target']} | {i['angle']:g} | "
                         f"{i['contact_steps']} | {i['contact_time'] / i['hertz_time']:.3f} | "
                         f"{i['max_overlap']:.4f} | {i['normal_restitution']:.3f} | "
                         f"{_value(i['tangential_ratio'], 3)} | {_value(i['spin_ratio'], 3)} |")
    return lines
