"""A study's plan from its config (workflow/config/*.yaml): the config checked key by
key and made a StudyPlan (validate_config), its run groups, every Run (cell, seed) with
its taps, windows and folder, and the stages a run goes to its taps in (stage_ends).

>>> plan = validate_config({"out": "out/x", "grains": 690, "window": 2, "ranks": 1,
...                         "pure": [0.3], "taps": 4, "windows": [2, 4], "seeds": [15485863]})
>>> run = plan.runs[0]
>>> run.name, run.taps, run.windows, run.stages, str(run.path(plan.out))
('pure_0.3/seed15485863', 4, (2, 4), (2, 4), 'out/x/runs/pure_0.3/seed15485863')
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..dem.cell import Cell
from ..dem.runfolder import RunFolder, run_path
from ..dem.runner import check_deck_variable
from ..theory.model import check_delta


# A study config's keys, and those of a run group; anything else is a typo that would
# otherwise be ignored without a word.
CONFIG_KEYS = {"study", "out", "grains", "window", "ranks", "mpi", "deck", "bootstrap",
               "model", "runtime_minutes", "groups", "pure", "coupled", "taps", "windows",
               "seeds", "carry", "carry_every"}
GROUP_KEYS = ("pure", "coupled", "taps", "windows", "seeds")
# Deck variables a study sets itself, per run (tapcell dem's own).
STUDY_VARIABLES = ("taps", "out", "resume", "delta", "delta1", "delta2", "seed", "ngrains",
                   "overwrite", "restart_from", "restart_name", "restart_every")
MODELS = ("paper", "text")


def run_groups(config: dict) -> list[dict]:
    """The study's run groups: `groups` (each with its pure and coupled cells, taps,
    windows and seeds), or the top-level pure/coupled/taps/windows/seeds as one."""
    groups = config.get("groups") or [{k: config[k] for k in GROUP_KEYS if k in config}]
    if not isinstance(groups, list):
        raise ValueError("config: 'groups' must be a list of run groups")
    for k, group in enumerate(groups):
        if not isinstance(group, dict):
            raise ValueError(f"config: group {k + 1}: expected a mapping of {GROUP_KEYS}")
        for key in ("taps", "windows", "seeds"):
            if key not in group:
                raise ValueError(f"config: group {k + 1}: '{key}' is missing")
    return groups


def _whole(where: str, value, least: int) -> int:
    # bool is an int to Python, and "276; ..." or 2.5 must not become a count; a
    # number in words (snakemake's --config gives "[100]" as ['100']) is one
    if isinstance(value, str) and re.fullmatch(r"[0-9]+", value.strip()):
        value = int(value)
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f"config: {where} must be a whole number >= {least}, got {value!r}")
    return value


def _width(where: str, value) -> float:
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"config: {where} must be a number, got {value!r}")
    try:
        return check_delta(float(value))
    except ValueError as err:
        raise ValueError(f"config: {where}: {err}") from None


def _word(where: str, value) -> str:
    """A value that reaches a command line: one word (runner.check_deck_variable)."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"config: {where} must be a non-empty text, got {value!r}")
    try:
        return check_deck_variable(where, value)
    except ValueError:
        raise ValueError(f"config: {where} must be one word of letters, digits and "
                         f"_ . + - / : = , @ % ~, got {value!r}") from None


def _is_prime(n: int) -> bool:
    return n > 1 and all(n % d for d in range(2, math.isqrt(n) + 1))


@dataclass(frozen=True)
class Run:
    """One DEM run of a study: its cell, its seed, the taps it goes to and the window
    ends it is analysed at (a run in several groups: the largest S, every window)."""

    cell: Cell
    seed: int
    taps: int
    windows: tuple

    @property
    def key(self) -> tuple[str, int]:
        """(cell name, seed): how the workflow's wildcards name the run."""
        return self.cell.name, self.seed

    @property
    def name(self) -> str:
        return f"{self.cell.name}/seed{self.seed}"

    @property
    def stages(self) -> tuple:
        """The taps its stages end at (stage_ends)."""
        return tuple(stage_ends(self.taps, self.windows))

    def path(self, out) -> Path:
        """Its folder under the study's folder out (OUT/runs/CELL/seedP)."""
        return run_path(out, self.cell.name, self.seed)

    def folder(self, out) -> RunFolder:
        return RunFolder(self.path(out))

    def stage_status(self, out, stage: int) -> Path:
        """The status file its stage of `stage` taps writes."""
        return self.path(out) / f"status_S{int(stage)}.json"


@dataclass(frozen=True)
class StudyPlan:
    """A validated study config and its runs, in (cell, seed) order."""

    config: dict
    runs: tuple

    @property
    def out(self) -> Path:
        return Path(self.config["out"])

    @property
    def window(self) -> int:
        return int(self.config["window"])

    @property
    def pure(self) -> list[float]:
        """The widths of the pure cells, ascending."""
        return sorted({r.cell.deltas[0] for r in self.runs if r.cell.kind == "pure"})

    @property
    def coupled(self) -> list[tuple]:
        """The (delta1, delta2) of the coupled cells."""
        return sorted({r.cell.deltas for r in self.runs if r.cell.kind == "coupled"})

    @property
    def levels(self) -> list[int]:
        """Every stage end of any run: the study's breadth-first levels."""
        return sorted({S for r in self.runs for S in r.stages})

    def run(self, cell: str, seed) -> Run:
        """The run of that cell name and seed; ValueError if the study has none."""
        for r in self.runs:
            if r.key == (str(cell), int(seed)):
                return r
        raise ValueError(f"the study has no run {cell} seed {seed}")


def as_plan(config) -> StudyPlan:
    """A StudyPlan as it is, a config validated into one."""
    return config if isinstance(config, StudyPlan) else validate_config(config)


def validate_config(cfg: dict) -> StudyPlan:
    """A study's config (workflow/config/*.yaml) as the workflow needs it: every key
    known, every value of its type and in its range, before any job starts (values
    reach command lines: nothing may add words to them).  ValueError naming the key;
    else the StudyPlan of its runs."""
    if not isinstance(cfg, dict):
        raise ValueError("config: expected a mapping of keys (out, grains, window, ...)")
    unknown = sorted(set(map(str, cfg)) - CONFIG_KEYS)
    if unknown:
        raise ValueError(f"config: unknown key '{unknown[0]}' (known: "
                         f"{', '.join(sorted(CONFIG_KEYS))})")
    for key in ("out", "grains", "window", "ranks"):
        if key not in cfg:
            raise ValueError(f"config: '{key}' is missing")
    _word("out", cfg["out"])
    if "study" in cfg:
        _word("study", cfg["study"])
    _whole("grains", cfg["grains"], 1)
    _whole("window", cfg["window"], 1)
    _whole("ranks", cfg["ranks"], 1)
    _word("mpi", cfg.get("mpi", "mpirun"))
    _whole("bootstrap", cfg.get("bootstrap", 50), 1)
    _whole("runtime_minutes", cfg.get("runtime_minutes", 60), 1)
    if ("carry" in cfg) != ("carry_every" in cfg):
        raise ValueError("config: 'carry' (the folder the runs are packed into) and "
                         "'carry_every' (taps) go together")
    if "carry" in cfg:
        _word("carry", cfg["carry"])
        _whole("carry_every", cfg["carry_every"], 1)
    if cfg.get("model", "paper") not in MODELS:
        raise ValueError(f"config: model must be one of {', '.join(MODELS)}, "
                         f"got {cfg.get('model')!r}")
    deck = cfg.get("deck") or {}
    if not isinstance(deck, dict):
        raise ValueError("config: deck must be a mapping of deck variables to values")
    for name, value in deck.items():
        if name in STUDY_VARIABLES:
            raise ValueError(f"config: deck: '{name}' is set by the study itself")
        try:
            check_deck_variable(name, value)
        except ValueError as err:
            raise ValueError(f"config: deck: {err}") from None
    for k, group in enumerate(run_groups(cfg)):
        where = f"group {k + 1}: " if cfg.get("groups") else ""
        unknown = sorted(set(map(str, group)) - set(GROUP_KEYS))
        if unknown:
            raise ValueError(f"config: {where}unknown key '{unknown[0]}'")
        for key in ("pure", "coupled", "windows", "seeds"):
            if not isinstance(group.get(key, []), list):
                raise ValueError(f"config: {where}{key} must be a list")
        pure = [_width(f"{where}pure", d) for d in group.get("pure", [])]
        for pair in group.get("coupled", []):
            if not isinstance(pair, list) or len(pair) != 2:
                raise ValueError(f"config: {where}coupled cells are [delta1, delta2], got {pair}")
            for d in pair:
                if _width(f"{where}coupled", d) not in pure:
                    raise ValueError(f"config: {where}coupled cell {pair} needs pure cell {d} "
                                     "for its compactivity")
        if not group["seeds"]:
            raise ValueError(f"config: {where}seeds must not be empty")
        for s in group["seeds"]:
            try:
                seed = _whole(f"{where}seeds", s, 10001)
            except ValueError:
                seed = 0
            if not _is_prime(seed):
                raise ValueError(f"config: {where}seeds are primes > 10000 (LIGGGHTS), got {s!r}")
        if len(set(group["seeds"])) != len(group["seeds"]):
            raise ValueError(f"config: {where}a seed is given twice")
        taps = _whole(f"{where}taps", group["taps"], 1)
        windows = [_whole(f"{where}windows", S, 1) for S in group["windows"]]
        if not windows or max(windows) > taps or min(windows) < cfg["window"]:
            raise ValueError(f"config: {where}every window end must lie in window..taps")
    return StudyPlan(cfg, study_runs(cfg))


def cell_names(group: dict) -> list[str]:
    return ([Cell.pure(d).name for d in group.get("pure", [])]
            + [Cell.coupled(a, b).name for a, b in group.get("coupled", [])])


def study_runs(config: dict) -> tuple:
    """Every DEM run of a checked config, as Runs in (cell, seed) order: a run in
    several groups goes to the largest S of them and is analysed at all their
    windows."""
    taps, windows = {}, {}
    for group in run_groups(config):
        for cell in cell_names(group):
            for seed in map(int, group["seeds"]):
                taps[cell, seed] = max(taps.get((cell, seed), 0), int(group["taps"]))
                windows[cell, seed] = sorted(set(windows.get((cell, seed), []))
                                             | {int(S) for S in group["windows"]})
    return tuple(Run(Cell.parse(cell), seed, taps[cell, seed], tuple(windows[cell, seed]))
                 for cell, seed in sorted(taps))


def stage_ends(taps: int, windows) -> list[int]:
    """The taps at which a run's stages end: each window end, and its last tap."""
    return sorted({int(S) for S in windows if int(S) < int(taps)} | {int(taps)})
