"""The ``tapcell`` command line: thin shells around the package's functions.

Every command prints a short human-readable table, or with ``--json`` the same
numbers as a JSON object.  Bad input ends with a one-line error and exit code 2.
Each command's parser sits next to its handler: theory_commands, coupled_commands,
dem_commands, run_commands.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import TapcellError
from ..files import strict_json
from . import dem_commands, theory_commands
from .common import HelpFormatter, UsageError, finite_float, print_plain

__all__ = ["main", "build_parser", "UsageError", "finite_float"]

# What a user can fix, from anywhere below the CLI: a bad value (ValueError names it),
# a file that cannot be read or written, a dump cut short, a run, run folder or carry
# that cannot be used as asked.
USER_ERRORS = (UsageError, ValueError, OSError, EOFError, TapcellError)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="tapcell", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    theory_commands.add_parsers(sub)
    dem_commands.add_parsers(sub)
    for command in sub.choices.values():       # every command's help shows its defaults
        command.formatter_class = HelpFormatter
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[2:] if argv is None else argv[1:])
    try:
        try:
            result = args.func(args)
        except BrokenPipeError:
            raise
        except USER_ERRORS as err:
            # One line and exit code 2, never a traceback.
            print(f"tapcell {args.command}: error: {err}", file=sys.stderr)
            return 2
        if getattr(args, "json", False):
            # strict JSON: a value the model could not give (NaN) is null
            print(strict_json(result, indent=1))
        else:
            getattr(args, "printer", print_plain)(result)
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader went away (`tapcell ... | head`): what it read stands.  Python's own
        # flush at exit would raise again into a closed pipe: stdout goes to /dev/null.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
