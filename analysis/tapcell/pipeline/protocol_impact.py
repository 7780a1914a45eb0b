"""The impact check (tapcell impact) at every protocol of the scan: one grain strikes the
floor wall and a grain at rest at the speed its tap gives, sqrt(2 g E d_p), with the
protocol's contact (restitution, friction, modulus), normally and at 45 degrees.  It says
whether the contact restitutes as set and how many steps a contact lasts at the
protocol's dt (docs/protocol/README.md, "The impact check").

    python -m tapcell.pipeline.protocol_impact --configs workflow/config/protocol_scan \\
        --out docs/protocol
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import yaml

from ..dem.impact import run_impact
from ..dem.runner import DECKS, deck_defaults
from ..files import strict_json, write_text_atomic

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


def protocols(configs: Path) -> dict:
    """name -> the config's deck values: the decks' own ("decks": their defaults) and
    every config in the folder configs."""
    found = {"decks": {}}
    for path in sorted(Path(configs).glob("*.yaml")):
        config = yaml.safe_load(path.read_text()) or {}
        found[path.stem] = {k: v for k, v in (config.get("deck") or {}).items()
                            if k != "length"}
    return found


def impact_checks(configs: Path, folder: Path, lmp: str = "lmp", decks: Path = DECKS,
                  echo=print) -> dict:
    """Every protocol's impacts: name -> {speed, dt, material, impacts: [run_impact]}."""
    defaults = deck_defaults(Path(decks) / "tap_pure.in")
    out = {}
    for name, deck in protocols(configs).items():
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tapcell.pipeline.protocol_impact",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--configs", default="workflow/config/protocol_scan",
                        help="folder of the scan's study configs (one per protocol)")
    parser.add_argument("--out", default="docs/protocol",
                        help="where impact.json and impact.md go")
    parser.add_argument("--dir", default="out/protocol_impact", help="the impact runs' folder")
    parser.add_argument("--lmp", default="lmp", help="the lmp to run")
    args = parser.parse_args(argv)
    if not Path(args.configs).is_dir():
        parser.error(f"--configs: no folder {args.configs}")
    checks = impact_checks(Path(args.configs), Path(args.dir), lmp=args.lmp)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "impact.json", strict_json(checks) + "\n")
    write_text_atomic(out / "impact.md", "\n".join(impact_lines(checks)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
