#!/usr/bin/env python3
"""Adds compute configgroups' layout line ('# layout c_cg: configgroups size ...') to
per-tap tables whose header lacks it, so that tapcell can read their stripes and
x-ranges.  fix tap writes the line itself; a table written without it holds the decks'
compute (`stripes` 9 unless --stripes says otherwise; its x-ranges follow from its
column count).

    .venv/bin/python scripts/table_layout.py PATH ... [--stripes 9] [--dry-run]

PATH: a run folder, a carry of runs (`tapcell carry pack`), or any folder above them:
every taps.txt below it.  A table that has the line is left alone; a run still going
(its lock held) is refused.  A carry's record (record.json) is checked before and
written again after, so that `tapcell carry unpack` accepts it.  Only the header
changes: every row stays byte for byte.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tapcell.dem.carry import RECORD, CarryError, check_carried_run, write_record
from tapcell.dem.taptable import LAYOUT_MARK, VectorLayout
from tapcell.files import DEM_LOCK, RUN_LOCK, lock_holder, write_text_atomic

COMPUTE = "cg"


def deck_layout(stripes: int, ranges: int) -> VectorLayout:
    """compute configgroups' layout (config_settings.h, VectorLayout) at stripes, ranges."""
    head, per_stripe, per_range = 14, 6, 11
    return VectorLayout(size=head + per_stripe * stripes + per_range * ranges, head=head,
                        stripes=stripes, per_stripe=per_stripe, ranges=ranges,
                        per_range=per_range, classified=0, rho_a=1, area_a=6, rear=11,
                        neither=12, grains=13)


def with_layout(text: str, stripes: int, path: Path) -> str | None:
    """The table's text with the layout line before its column names; None if it has
    the line already."""
    lines = text.splitlines(keepends=True)
    if any(line.startswith(f"{LAYOUT_MARK}{COMPUTE}:") for line in lines):
        return None
    for k, line in enumerate(lines):
        if line.strip() and not line.startswith("#"):
            names = line.split()
            break
    else:
        raise SystemExit(f"table_layout: {path}: no column names line")
    width = sum(1 for name in names if name.startswith(f"c_{COMPUTE}["))
    ranges, rest = divmod(width - 14 - 6 * stripes, 11)
    if width == 0 or ranges < 0 or rest:
        raise SystemExit(f"table_layout: {path}: {width} columns c_{COMPUTE}[k] are no "
                         f"configgroups vector of {stripes} stripes (--stripes)")
    line = f"{LAYOUT_MARK}{COMPUTE}: {deck_layout(stripes, ranges).text()}\n"
    return "".join(lines[:k] + [line] + lines[k:])


def add_layout(run: Path, stripes: int, dry_run: bool) -> bool:
    """True if run's table gained the line (or would, with dry_run)."""
    for lock in (RUN_LOCK, DEM_LOCK):
        holder = lock_holder(run / lock)
        if holder:
            raise SystemExit(f"table_layout: {run} is still running ({holder}): stop it "
                             "first, nothing was changed")
    table = run / "taps.txt"
    carry = (run / RECORD).exists()
    new = with_layout(table.read_text(), stripes, table)
    if new is None or dry_run:
        return new is not None
    if carry:
        try:
            check_carried_run(run)
        except CarryError as err:
            raise SystemExit(f"table_layout: {err} (nothing was changed)") from None
        taps = json.loads((run / RECORD).read_text())["taps"]
    write_text_atomic(table, new)
    if carry:
        write_record(run, taps)
        check_carried_run(run)
    return True


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="+", type=Path)
    parser.add_argument("--stripes", type=int, default=9,
                        help="the compute's stripes when the table was written (default 9)")
    parser.add_argument("--dry-run", action="store_true", help="say what would change")
    args = parser.parse_args(argv)
    if args.stripes < 1:
        parser.error(f"--stripes must be at least 1, got {args.stripes}")
    runs = []
    for path in args.paths:
        if not path.is_dir():
            parser.error(f"{path} is not a folder")
        runs += sorted(t.parent for t in path.rglob("taps.txt")
                       if not any(part.startswith(".") for part in t.relative_to(path).parts))
    if not runs:
        parser.error("no taps.txt below " + ", ".join(map(str, args.paths)))
    for run in runs:
        changed = add_layout(run, args.stripes, args.dry_run)
        verb = ("would gain" if args.dry_run else "gained") if changed else "has"
        print(f"table_layout: {run / 'taps.txt'} {verb} its layout line")
    return 0


if __name__ == "__main__":
    sys.exit(main())
