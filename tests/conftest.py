"""Shared fixtures: where the golden data lives, and reading it."""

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
