"""Reading the per-tap table that ``fix tap ... file`` writes, and its summary.

Lines starting with '#' are comments; ``# layout c_ID: KIND key value ...`` says how
compute ID lays out its global vector (offsets 0-based: column ``c_ID[k]`` holds
offset k-1).  The first other line names the columns (``tap step time jammed steps
height top ke_trans ke_rot wall`` and then one column per compute value, ``c_ID`` or
``c_ID[k]``); every further line is one jammed state.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

LAYOUT_MARK = "# layout c_"


class TapTableError(ValueError):
    """The file is not a per-tap table."""


@dataclass(frozen=True)
class VectorLayout:
    """compute configgroups' global vector as its table's header describes it: the head
    (classified grains, rho a..e, areas a..e, rear and touching-neither fractions,
    grains), then per stripe its classified count and rho a..e, then per x-range the
    head's first 11 values.  Offsets are 0-based; a block's parts sit at the head's.

    >>> v = VectorLayout.parse("configgroups size 55 head 14 stripes 5 per_stripe 6 "
    ...     "ranges 1 per_range 11 classified 0 rho_a 1 area_a 6 rear 11 neither 12 grains 13")
    >>> v.stripe(4), v.range(0), v.column("cg", v.stripe(4) + v.rho_a)
    (38, 44, 'c_cg[40]')
    """

    size: int
    head: int
    stripes: int
    per_stripe: int
    ranges: int
    per_range: int
    classified: int
    rho_a: int
    area_a: int
    rear: int
    neither: int
    grains: int

    @classmethod
    def parse(cls, text: str) -> "VectorLayout":
        words = text.split()
        if not words or words[0] != "configgroups" or len(words) % 2 != 1:
            raise TapTableError(f"not a configgroups layout: '{text[:80]}'")
        try:
            given = {key: int(value) for key, value in zip(words[1::2], words[2::2])}
        except ValueError:
            raise TapTableError(f"a layout value is not a whole number: '{text[:80]}'") from None
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in given]
        if missing:
            raise TapTableError(f"the layout '{text[:80]}' lacks {', '.join(missing)}")
        layout = cls(**{n: given[n] for n in names})
        if layout.size != layout.range(layout.ranges):
            raise TapTableError(f"the layout '{text[:80]}' does not add up to its size")
        return layout

    def text(self) -> str:
        """The header's words for this layout (parse reads them back)."""
        return "configgroups " + " ".join(f"{f.name} {getattr(self, f.name)}"
                                          for f in fields(self))

    def stripe(self, s: int) -> int:
        """Offset of stripe s's block (0 = the lowest)."""
        return self.head + self.per_stripe * s

    def range(self, r: int) -> int:
        """Offset of x-range r's block."""
        return self.head + self.per_stripe * self.stripes + self.per_range * r

    @staticmethod
    def column(compute: str, offset: int) -> str:
        return f"c_{compute}[{offset + 1}]"


class TapTable(dict):
    """The columns of a per-tap table (name -> float array) and the layouts its header
    gives for its computes' vectors."""

    def __init__(self, columns: dict, layouts: dict, path):
        super().__init__(columns)
        self.layouts, self.path = layouts, path

    def layout(self, compute: str) -> VectorLayout:
        """compute's layout, checked against the table's columns of that compute."""
        if compute not in self.layouts:
            raise TapTableError(
                f"{self.path}: its header has no '{LAYOUT_MARK}{compute}:' line, so the "
                f"table does not say how compute {compute}'s vector is laid out "
                "(fix tap writes it before the column names: a table without it was not "
                "written by this lmp's fix tap, or its header was cut)")
        layout = VectorLayout.parse(self.layouts[compute])
        width = sum(1 for name in self if name.startswith(f"c_{compute}["))
        if width != layout.size:
            raise TapTableError(f"{self.path}: the layout of compute {compute} has "
                                f"{layout.size} values, the table {width} columns c_{compute}[k]")
        return layout


def read_tap_table(path) -> TapTable:
    """Columns of a per-tap table as a dict of float arrays, keyed by column name, with
    the header's vector layouts (TapTable)."""
    names = None
    rows = []
    layouts = {}
    with open(path) as handle:
        for number, line in enumerate(handle, start=1):
            text = line.strip()
            if names is None and text.startswith(LAYOUT_MARK) and ":" in text:
                compute, description = text[len(LAYOUT_MARK):].split(":", 1)
                layouts[compute.strip()] = description.strip()
                continue
            if not text or text.startswith("#"):
                continue
            words = text.split()
            if names is None:
                names = words
                if names[:2] != ["tap", "step"]:
                    raise TapTableError(f"{path}:{number}: expected a header starting "
                                        f"'tap step', got '{text[:40]}'")
                continue
            if len(words) != len(names):
                raise TapTableError(f"{path}:{number}: {len(words)} values, "
                                    f"header has {len(names)}")
            try:
                rows.append([float(w) for w in words])
            except ValueError:
                raise TapTableError(f"{path}:{number}: not a number in '{text[:60]}'") from None
    if names is None:
        raise TapTableError(f"{path}: no header line")
    data = np.array(rows, dtype=float).reshape(len(rows), len(names))
    check_tap_sequence(data[:, 0], path)
    return TapTable({name: data[:, k] for k, name in enumerate(names)}, layouts, path)


def check_tap_sequence(taps: np.ndarray, path) -> None:
    """A run's table has every tap once, in order, from its first (0, the settled
    filling, or the tap after the restart a branched run started from) to its last:
    a repeated, missing or non-integer tap is a damaged table (two runs written into
    one folder, an edited or spliced file)."""
    if not len(taps):
        return
    if not np.all(np.isfinite(taps)) or np.any(taps != np.round(taps)) or taps[0] < 0:
        raise TapTableError(f"{path}: the tap column holds values that are not taps")
    steps = np.diff(taps)
    bad = np.flatnonzero(steps != 1)
    if len(bad):
        k = bad[0]
        what = "repeated" if steps[k] <= 0 else "missing"
        raise TapTableError(f"{path}: taps {what} after tap {int(taps[k])} (next row: tap "
                            f"{int(taps[k + 1])}); the table is damaged")


def summarize_taps(table: dict[str, np.ndarray]) -> dict:
    """Counts, heights (d_p) and cost of a per-tap table (see read_tap_table)."""
    taps = table["tap"].astype(int)
    height = table["height"]
    tapped = taps > 0
    return {
        "states": int(len(taps)),
        "taps": int(taps.max()) if len(taps) else 0,
        "not_jammed": int(np.sum(table["jammed"] == 0)),
        "height_settled": float(height[taps == 0][0]) if np.any(taps == 0) else None,
        "height_last": float(height[-1]) if len(height) else None,
        "steps_per_tap": float(np.mean(table["steps"][tapped])) if tapped.any() else None,
        "wall_seconds_per_tap": float(np.mean(table["wall"][tapped])) if tapped.any() else None,
        "max_ke_trans": float(np.max(table["ke_trans"])) if len(taps) else None,
    }
