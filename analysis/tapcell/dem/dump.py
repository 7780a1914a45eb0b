"""Reading the per-tap dumps (one frame per jammed state) with MDAnalysis.

The decks write ``dump custom`` frames with ``id type radius x y z vx vy vz``.
MDAnalysis's LAMMPSDUMP reader shifts positions by the box's lower corner; this
reader undoes that, so positions are in the deck's own frame (SI units)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

# A dump has no time step; MDAnalysis says so at every frame.  The steps are read
# from the dump itself.
warnings.filterwarnings("ignore", message="Reader has no dt information")


@dataclass
class JammedState:
    step: int
    ids: np.ndarray          # (n,)
    positions: np.ndarray    # (n, 3), m, deck frame
    velocities: np.ndarray   # (n, 3), m/s
    radii: np.ndarray        # (n,), m
    box_lo: np.ndarray       # (3,)
    box_hi: np.ndarray       # (3,)


class DumpWarning(UserWarning):
    """Something in a dump that the reader passed over."""


def dump_box_bounds(path):
    """Lower and upper box bounds of every frame, read from the dump's text."""
    bounds = []
    with open(path) as handle:
        for line in handle:
            if line.startswith("ITEM: BOX BOUNDS"):
                rows = [next(handle).split() for _ in range(3)]
                bounds.append(np.array([[float(a), float(b)] for a, b, *_ in rows]))
    return bounds


def dump_steps(path) -> list[int]:
    """The timestep of every frame, read from the dump's text (no positions parsed)."""
    steps = []
    with open(path) as handle:
        for line in handle:
            if line.startswith("ITEM: TIMESTEP"):
                steps.append(int(next(handle).split()[0]))
    return steps


def first_frame_radii(path) -> np.ndarray:
    """The radius column of the dump's first frame, read from its text (empty if the
    dump has no radius column or its first frame is cut short)."""
    with open(path) as handle:
        count = None
        for line in handle:
            if line.startswith("ITEM: NUMBER OF ATOMS"):
                count = int(next(handle).split()[0])
            elif line.startswith("ITEM: ATOMS"):
                names = line.split()[2:]
                if "radius" not in names or count is None:
                    return np.array([])
                k = names.index("radius")
                values = []
                for _ in range(count):
                    words = next(handle, "").split()
                    if len(words) != len(names):
                        return np.array([])
                    values.append(float(words[k]))
                return np.array(values)
    return np.array([])


def dump_columns(path) -> list[str]:
    """Column names of the dump's first frame."""
    with open(path) as handle:
        for line in handle:
            if line.startswith("ITEM: ATOMS"):
                return line.split()[2:]
    return []


def open_dump(path, extra_columns=("radius",)):
    """An MDAnalysis Universe of a dump, with the named per-atom columns in ts.data."""
    import MDAnalysis as mda
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # masses are not in a dump
        try:
            universe = mda.Universe(str(path), format="LAMMPSDUMP",
                                    topology_format="LAMMPSDUMP",
                                    additional_columns=list(extra_columns))
        except (IndexError, KeyError, ValueError) as err:
            # MDAnalysis reads the topology from the first frame and fails on one cut
            # short with an IndexError of its own
            raise ValueError(f"{path}: its first frame is incomplete or not a LAMMPS dump "
                             f"frame (a run stopped while writing it?): no jammed state to "
                             f"read ({type(err).__name__}: {err})") from None
    with open(path) as handle:
        headers = sum(1 for line in handle if line.startswith("ITEM: TIMESTEP"))
    if headers > len(universe.trajectory):
        # MDAnalysis drops an incomplete last frame without a word.
        warnings.warn(f"{path}: {headers - len(universe.trajectory)} incomplete frame(s) at "
                      f"the end (a run stopped while writing?); {len(universe.trajectory)} "
                      "complete frames read", DumpWarning, stacklevel=2)
    return universe


def read_jammed_states(path) -> list[JammedState]:
    """All frames of a per-tap dump, in the deck's frame, float64.  Velocities are
    zero where the dump has none."""
    columns = dump_columns(path)
    if "radius" not in columns:
        raise ValueError(f"{path}: the dump needs a radius column")
    has_v = all(c in columns for c in ("vx", "vy", "vz"))
    universe = open_dump(path, ["radius"] + (["vx", "vy", "vz"] if has_v else []))
    bounds = dump_box_bounds(path)
    states = []
    for frame, ts in enumerate(universe.trajectory):
        if states and int(ts.data["step"]) <= states[-1].step:
            warnings.warn(f"{path}: frame {frame} (step {int(ts.data['step'])}) does not "
                          f"follow step {states[-1].step}: a repeated or spliced dump (two "
                          "runs wrote into it?)", DumpWarning, stacklevel=2)
        lo, hi = bounds[frame][:, 0], bounds[frame][:, 1]
        velocities = (np.column_stack([ts.data["vx"], ts.data["vy"], ts.data["vz"]])
                      if has_v else np.zeros((len(ts.positions), 3)))
        states.append(JammedState(
            step=int(ts.data["step"]), ids=universe.atoms.ids.copy(),
            positions=ts.positions.astype(float) + lo, velocities=velocities.astype(float),
            radii=np.asarray(ts.data["radius"], dtype=float), box_lo=lo, box_hi=hi))
    return states
