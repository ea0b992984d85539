"""``sweeper --version``: the package version, and the git commit and tree state of a checkout."""

import argparse

from ..sweeps.storage import _git_commit, _git_tree_modified, _package_version


def version_text():
    """One line: the package version, and the git commit and tree state when run from a checkout."""
    commit = _git_commit()
    where = "" if commit is None else f" (git {commit[:12]}{', tree modified' if _git_tree_modified() else ''})"
    return f"rollover-sweeper {_package_version() or 'unknown'}{where}"


class _VersionAction(argparse.Action):
    """Print ``version_text()`` and exit; git is asked only when the option is given."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def add_option(parser):
    """Give ``parser`` a ``--version`` option."""
    parser.add_argument("--version", action=_VersionAction,
                        help="print the package version and git commit, and exit")
