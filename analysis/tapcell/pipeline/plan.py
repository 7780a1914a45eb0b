"""A study's plan from its config (workflow/config/*.yaml): the config checked key by
key (validate_config), its run groups, every run (cell, seed) with its taps and windows
(study_runs), and the stages a run goes to its taps in (stage_ends)."""

from __future__ import annotations

import math
import re

from ..dem.cell import Cell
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


def validate_config(cfg: dict) -> None:
    """A study's config (workflow/config/*.yaml) as the workflow needs it: every key
    known, every value of its type and in its range, before any job starts (values
    reach command lines: nothing may add words to them).  ValueError naming the key."""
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


def cell_names(group: dict) -> list[str]:
    return ([Cell.pure(d).name for d in group.get("pure", [])]
            + [Cell.coupled(a, b).name for a, b in group.get("coupled", [])])


def study_runs(config: dict) -> tuple[dict, dict]:
    """Every DEM run (cell, seed) of a study with the taps it goes to and its windows:
    a run in several groups goes to the largest S of them and is analysed at all their
    windows."""
    taps, windows = {}, {}
    for group in run_groups(config):
        for cell in cell_names(group):
            for seed in map(int, group["seeds"]):
                taps[cell, seed] = max(taps.get((cell, seed), 0), int(group["taps"]))
                windows[cell, seed] = sorted(set(windows.get((cell, seed), []))
                                             | {int(S) for S in group["windows"]})
    return taps, windows


def stage_ends(taps: int, windows) -> list[int]:
    """The taps at which a run's stages end: each window end, and its last tap."""
    return sorted({int(S) for S in windows if int(S) < int(taps)} | {int(taps)})
