"""The ``sweeper`` command line (console script ``sweeper.cli:main``), one module per sub-command."""

import argparse
import sys

from . import info, run, simulate, uncertainty, version

COMMANDS = [simulate, run, info, uncertainty]
"""Sub-commands: each module has ``add_parser`` and ``main``."""


def build_parser():
    parser = argparse.ArgumentParser(
        prog="sweeper",
        description="Rollover-onset sweeps of the thesis's six-wheel skid-steer vehicle "
                    "(units: inch, lbm, lbf, second).")
    version.add_option(parser)
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(subparsers)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError, FileExistsError) as err:
        print(f"sweeper: error: {err}", file=sys.stderr)
        return 2

