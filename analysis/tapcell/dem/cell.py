"""The cell of a DEM run, pure (one width) or coupled (a narrow middle half between the
wide outer parts), and its name: the one place that makes or parses a cell's name.

    >>> Cell.parse("coupled_0.2_0.3").deltas
    (0.2, 0.3)
    >>> Cell.pure(0.25).name
    'pure_0.25'
    >>> Cell.coupled(0.2, 0.3).label
    '0.2|0.3'
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..theory.model import DELTA_MAX, check_delta

KINDS = {"pure": ("tap_pure.in", ("delta",)),
         "coupled": ("tap_coupled.in", ("delta1", "delta2"))}
#: A cell name as the workflow's wildcard matches it (Snakefile wildcard_constraints).
NAME_PATTERN = r"(pure_[0-9.]+|coupled_[0-9.]+_[0-9.]+)"
CELL_VARIABLE_FILE = "cell_variables.txt"
VARIABLE_KINDS = ("run", "physics", "cell")


def read_cell_variables(text: str | None = None) -> dict:
    """The decks' variables by kind, {"run": (...), "physics": (...), "cell": (...)}, from
    data/cell_variables.txt: the list lmp's check_cell is compiled with (or from text).
    ValueError naming the line for a kind that is unknown, repeated or missing."""
    if text is None:
        from importlib import resources
        text = resources.files("tapcell").joinpath("data", CELL_VARIABLE_FILE).read_text()
    kinds = {}
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        if words[0] not in VARIABLE_KINDS or words[0] in kinds or len(words) < 2:
            raise ValueError(f"{CELL_VARIABLE_FILE}:{number}: expected one line "
                             f"'KIND NAME ...' per kind ({', '.join(VARIABLE_KINDS)})")
        kinds[words[0]] = tuple(words[1:])
    missing = [k for k in VARIABLE_KINDS if k not in kinds]
    if missing:
        raise ValueError(f"{CELL_VARIABLE_FILE}: no line of kind {', '.join(missing)}")
    return kinds


#: The decks' variables by kind (run, physics, cell), as lmp's check_cell has them.
CELL_VARIABLE_KINDS = read_cell_variables()


@dataclass(frozen=True)
class Cell:
    """kind: 'pure' or 'coupled'; deltas: (delta,) or (delta1, delta2), the narrow
    middle half first.  Each 0 < delta < DELTA_MAX."""

    kind: str
    deltas: tuple

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"cell kind '{self.kind}' is not pure or coupled")
        deltas = tuple(check_delta(float(d)) for d in self.deltas)
        if len(deltas) != len(KINDS[self.kind][1]):
            raise ValueError(f"a {self.kind} cell has {len(KINDS[self.kind][1])} width(s), "
                             f"got {len(deltas)}")
        object.__setattr__(self, "deltas", deltas)

    @classmethod
    def pure(cls, delta: float) -> "Cell":
        return cls("pure", (delta,))

    @classmethod
    def coupled(cls, delta1: float, delta2: float) -> "Cell":
        return cls("coupled", (delta1, delta2))

    @classmethod
    def parse(cls, name: str) -> "Cell":
        """pure_D or coupled_D1_D2, the names of the run folders and of the workflow."""
        kind, *words = str(name).split("_")
        try:
            return cls(kind, tuple(float(w) for w in words))
        except ValueError:
            raise ValueError(f"cell '{name}' is not pure_DELTA or coupled_DELTA1_DELTA2 "
                             f"(0 < delta < {DELTA_MAX:g})") from None

    @property
    def name(self) -> str:
        return "_".join([self.kind, *(f"{d:g}" for d in self.deltas)])

    @property
    def label(self) -> str:
        """The page's short name: '0.3' for a pure cell, '0.2|0.3' for a coupled one."""
        return "|".join(f"{d:g}" for d in self.deltas)

    @property
    def deck(self) -> str:
        """The deck in inputs/ that runs this cell."""
        return KINDS[self.kind][0]

    @property
    def variables(self) -> dict:
        """The deck variables that define the cell: {'delta': ..} or {'delta1', 'delta2'}."""
        return dict(zip(KINDS[self.kind][1], self.deltas))

    def __str__(self) -> str:
        return self.name


class CellRecord(Mapping):
    """A run's cell.txt: every word pair the deck wrote ('cell' -> its kind, 'delta',
    'dp', 'length', 'seed', the physics, ...) as a read-only mapping, with the Cell it
    is and its physics (the words of kind physics in data/cell_variables.txt).

    >>> rec = CellRecord({"cell": "coupled", "delta1": 0.2, "delta2": 0.3, "dt": 2e-5})
    >>> rec.kind, rec.cell.name, rec.physics
    ('coupled', 'coupled_0.2_0.3', {'dt': 2e-05})
    """

    def __init__(self, values: dict, source: str = "cell.txt"):
        self._values, self.source = dict(values), source

    def __getitem__(self, key):
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"CellRecord({self._values!r})"

    @property
    def kind(self) -> str:
        """'pure' or 'coupled'."""
        kind = self._values.get("cell")
        if kind not in KINDS:
            raise ValueError(f"{self.source}: cell kind {kind!r} is not pure or coupled")
        return kind

    @property
    def cell(self) -> Cell:
        """The Cell of its kind and widths; ValueError naming the file if one is missing."""
        names = KINDS[self.kind][1]
        missing = [n for n in names if n not in self._values]
        if missing:
            raise ValueError(f"{self.source}: a {self.kind} cell needs {', '.join(missing)}")
        return Cell(self.kind, tuple(float(self._values[n]) for n in names))

    @property
    def physics(self) -> dict:
        """The physics it records, in the order of data/cell_variables.txt."""
        return {k: self._values[k] for k in CELL_VARIABLE_KINDS["physics"] if k in self._values}


def coupling_cells(delta1: float, delta2: float) -> list[Cell]:
    """The coupling experiment's three cells: each half's width alone, then coupled."""
    return [Cell.pure(delta1), Cell.pure(delta2), Cell.coupled(delta1, delta2)]
