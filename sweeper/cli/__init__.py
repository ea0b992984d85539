"""The ``sweeper`` command line (console script ``sweeper.cli:main``), one module per sub-command.

Exit status: 0 done; 2 bad input, an unusable file or folder, or output cut short (a
closed pipe); 1 a sweep's chunk failed or its workers died; 130 interrupted (Ctrl-C).
Each failure is one line on stderr, never a traceback.
"""

import argparse
import functools
import os
import sys
import warnings

from ..sweeps.spec import InputWarning
from . import info, run, simulate, uncertainty, version

COMMANDS = [simulate, run, info, uncertainty]
"""Sub-commands: each module has ``add_parser`` and ``main``."""

INTERRUPTED = 130
"""Exit status after Ctrl-C: 128 + SIGINT, as the shell reports a process SIGINT ended."""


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


QUIET_RESOURCE_TRACKER = "ignore:resource_tracker:UserWarning"
"""A -W option the processes loky starts inherit (``sys.warnoptions``). After Ctrl-C
loky's resource tracker finds the interrupted executor's semaphore still registered,
removes it, and says so on the terminal ("There appear to be 1 leaked semlock objects
to clean up at shutdown"); the user has already been told the run was interrupted."""


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 2
    if QUIET_RESOURCE_TRACKER not in sys.warnoptions:
        sys.warnoptions.append(QUIET_RESOURCE_TRACKER)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = functools.partial(_show_warning, warnings.showwarning)
            return args.run(args)
    except (ValueError, OSError) as err:
        if isinstance(err, BrokenPipeError):
            return _output_closed()
        print(f"sweeper: error: {_one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"sweeper: interrupted{getattr(args, 'on_interrupt', '')}", file=sys.stderr)
        return INTERRUPTED


def _one_line(err):
    text = str(err).strip() or type(err).__name__
    return " ".join(text.split())


def _show_warning(default, message, category, filename, lineno, file=None, line=None):
    """Warnings about the user's input as one line; library warnings as Python shows them."""
    if issubclass(category, InputWarning):
        print(f"sweeper: warning: {message}", file=sys.stderr)
    else:
        default(message, category, filename, lineno, file, line)


def _output_closed():
    """stdout was closed early (``sweeper info DIR | head``): say so once, and keep Python's
    exit-time flush of stdout from raising again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    print("sweeper: error: the output was closed before it was all written (broken pipe)", file=sys.stderr)
    return 2
