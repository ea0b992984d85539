"""Shared fixtures: where the golden data lives, and reading it; Ctrl-C as a terminal gives it."""

import signal
from pathlib import Path

import pandas as pd
import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"
GOLDEN_DIR = SHARED / "reference" / "golden"


@pytest.fixture(scope="session")
def golden_dir():
    if not GOLDEN_DIR.is_dir():
        pytest.fail(f"golden trajectories not found at {GOLDEN_DIR} (expected ../shared beside the repo)")
    return GOLDEN_DIR


@pytest.fixture(scope="session")
def read_golden(golden_dir):
    """Read a golden CSV by file name, its rad/s columns under the package's ``_rad_per_s``
    names (the CSVs keep the names they were written with, ``_rps``)."""
    def read(filename):
        golden = pd.read_csv(golden_dir / filename)
        return golden.rename(columns={name: name.removesuffix("_rps") + "_rad_per_s"
                                      for name in golden.columns if name.endswith("_rps")})
    return read


@pytest.fixture(autouse=True)
def sigint_as_a_terminal_gives_it():
    """Python's Ctrl-C handler before each test, in this process and so in every process a
    test starts. Partway through full runs of 2026-12-16 this process had SIGINT and SIGQUIT
    ignored at the C level (/proc status SigIgn 0x1001006, while ``signal.getsignal`` still
    named Python's handler): the pair C's ``system()`` ignores while its child runs, left
    so by some library. A child inherits an ignored signal across exec, so a sweep a test
    started then ignored the test's Ctrl-C and ran to its end. A terminal's foreground job
    gets SIGINT at its default."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
