"""Shared fixtures: where the golden data lives."""

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / "shared"
GOLDEN_DIR = SHARED / "reference" / "golden"


@pytest.fixture(scope="session")
def golden_dir():
    if not GOLDEN_DIR.is_dir():
        pytest.fail(f"golden trajectories not found at {GOLDEN_DIR} (expected ../shared beside the repo)")
    return GOLDEN_DIR
