"""What the CLI's commands share: the one-line usage error, number types, parent
parsers of the options several commands take, and the plain printer."""

from __future__ import annotations

import argparse

import numpy as np

from ..defaults import GRAINS, LENGTH
from ..dem.runner import check_deck_variable
from ..theory.model import DELTA_MAX, check_delta


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, unless there is none (None, False) or the
    help names it already."""

    def _get_help_string(self, action):
        text = action.help or ""
        default = action.default
        if (default is None or default is False or default is argparse.SUPPRESS
                or "default" in text.lower() or f"({default})" in text
                or not action.option_strings):
            return text
        return text + " (default: %(default)s)"


#: the help of a --delta option
DELTA_HELP = f"cell width W = (1 + delta) d_p, 0 < delta < {DELTA_MAX:g}"
#: the units of the model's quantities, for the commands' help
UNITS = ("Units: lengths in d_p; areas A (the Voronoi area of a grain's configuration in "
         "the x-z plane) in d_p^2; the free volume V_f (what the cell has beyond a "
         "perfect triangular packing: areas times the width (1 + delta) d_p) and the "
         "compactivity X, the volume that plays the part of a temperature, in d_p^3.")


def quiet_progress(command: str, args):
    """A progress line on stderr per step of a long command (stdout keeps its table or
    JSON); None with --quiet."""
    import sys
    if getattr(args, "quiet", False):
        return None
    return lambda text: print(f"{command}: {text}", file=sys.stderr, flush=True)


class UsageError(Exception):
    """Bad input that the user can fix: printed as one line, exit code 2."""


def finite_float(text: str) -> float:
    """argparse type of every real-valued option: nan and inf are refused."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not np.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def delta_option(value: float, option: str = "--delta") -> float:
    """A width from the command line (model.check_delta), its option named."""
    try:
        return check_delta(value)
    except ValueError as err:
        raise UsageError(f"{option}: {err}") from None


def require(ok: bool, message: str) -> None:
    if not ok:
        raise UsageError(message)


def json_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--json", action="store_true", help="print the result as JSON")
    return parent


def model_parent(M_help: str = "number of grains (6000)") -> argparse.ArgumentParser:
    """--model, --M, --L of the Edwards model."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--model", default="paper", choices=["paper", "text"],
                        help="model conventions (default: paper, calibrated; text: literal)")
    parent.add_argument("--M", type=int, default=GRAINS, help=M_help)
    parent.add_argument("--L", type=finite_float, default=float(LENGTH), help="cell length in d_p (69)")
    return parent


def areas_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--areas", choices=["paper", "computed"], default="paper",
                        help="group areas: the paper's approximations or computed minima")
    return parent


def check_model_args(args, M_min: int = 1) -> None:
    require(args.M >= M_min, f"--M must be an integer >= {M_min}, got {args.M}"
            if M_min > 1 else f"--M must be a positive integer, got {args.M}")
    require(args.L > 0, f"--L must be > 0, got {args.L}")
    # the cells the model holds: rows of at least 4 grains (as the decks' length), and
    # at least one of them
    require(args.L >= 4, f"--L must be >= 4 (grains per row, d_p), got {args.L:g}")
    require(args.M >= args.L, f"--M must be at least --L ({args.L:g}): the cell holds at "
            f"least one row, got {args.M}")


def dem_parent() -> argparse.ArgumentParser:
    """How a DEM run is started: lmp, its decks, mpirun or srun."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--lmp", default="lmp", help="the lmp to run (default: lmp on PATH)")
    parent.add_argument("--decks", default=None,
                        help="folder of tap_pure.in and tap_coupled.in (default: inputs/ of "
                             "the checkout tapcell is installed from)")
    parent.add_argument("--mpirun", default="mpirun", help="mpirun, or srun on Slurm")
    return parent


def deck_variables(pairs, reserved) -> dict:
    """--var NAME VALUE pairs as deck variables; the reserved ones the command sets,
    and a value LIGGGHTS would misread (runner.check_deck_variable) is refused."""
    out = {}
    for name, value in pairs or []:
        if name in reserved:
            raise UsageError(f"--var {name}: set by the command itself")
        if name in out:
            raise UsageError(f"--var {name}: given twice")
        try:
            out[name] = check_deck_variable(name, value)
        except ValueError as err:
            raise UsageError(f"--var {name}: {err}") from None
    return out


def format_value(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, dict):
        return "  ".join(f"{k}={format_value(v)}" for k, v in value.items())
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return "\n  " + "\n  ".join(format_value(v) for v in value)
    if isinstance(value, list):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def print_plain(result: dict) -> None:
    for key, value in result.items():
        print(f"{key}: {format_value(value)}")


def study_parent() -> argparse.ArgumentParser:
    """--config and --study-dir of the commands that name a study."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--config", required=True,
                        help="the study's config (workflow/config/*.yaml)")
    parent.add_argument("--study-dir",
                        help="the workflow's out folder (default: the config's out)")
    return parent
