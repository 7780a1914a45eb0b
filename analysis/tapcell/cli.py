"""The ``tapcell`` command line: thin shells around the package's functions.

Every command prints a short human-readable table, or with ``--json`` the same
numbers as a JSON object.  Bad input ends with a one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys


class UsageError(Exception):
    """Bad input that the user can fix: printed as one line, exit code 2."""


def _cmd_stepwall(args) -> dict:
    from .stepped_wall import (CoupledCell, smallest_angle_degrees,
                               stepped_wall_triangles, write_ascii_stl)
    try:
        cell = CoupledCell(length=args.length, height=args.height, dp=args.dp,
                           delta_mid=args.delta1, delta_out=args.delta2)
    except ValueError as err:
        raise UsageError(str(err)) from None
    triangles = stepped_wall_triangles(cell)
    write_ascii_stl(args.out, triangles)
    return {"file": args.out, "triangles": int(len(triangles)),
            "smallest_angle_deg": smallest_angle_degrees(triangles),
            "x_steps": list(cell.x_steps), "w_mid": cell.w_mid, "w_out": cell.w_out}


def _print_plain(result: dict) -> None:
    for key, value in result.items():
        print(f"{key}: {value}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tapcell", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("stepwall", help="write the coupled cell's stepped rear wall (STL)")
    p.add_argument("--length", type=float, required=True, help="cell length L, m")
    p.add_argument("--height", type=float, required=True, help="cell height H, m")
    p.add_argument("--dp", type=float, required=True, help="grain diameter, m")
    p.add_argument("--delta1", type=float, required=True, help="delta of the middle half")
    p.add_argument("--delta2", type=float, required=True, help="delta of the outer half")
    p.add_argument("--out", required=True, help="STL file to write")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_stepwall)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = args.func(args)
    except UsageError as err:
        print(f"tapcell {args.command}: error: {err}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(result, indent=1))
    else:
        _print_plain(result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
