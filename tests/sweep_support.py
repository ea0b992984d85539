"""Helpers shared by the sweep tests: short plans, small specs, bitwise table comparison."""

import os
import signal

import numpy as np
import pandas as pd

from sweeper.model.maneuvers import Plan
from sweeper.sweeps.chunks import compute_chunk

SHORT_CUT = Plan("short_cut", (0.0, 0.15, 0.3), (0.0, 1.0, 1.0), (0.0, 1.0, 0.2),
                 "0.3 s: up over 0.15 s, then the right side cut to 0.2 of the peak")
"""A 0.3 s plan: long enough to lift a tire at high throttle, short enough for fast tests."""

SMALL_GRID = {
    "maneuver": ["short_cut", "jturn_mirrored"],
    "peak_throttle": [0.8, 1.0, 1.2],
    "cg_height_above_axle_in": [8.0, 12.0],
    "tire_stiffness_lbf_per_in": [10.0, 20.0, 30.0],
}
"""36 rollouts; jturn_mirrored (6 s) stops at lift-off to stay fast (see SMALL_SETTINGS)."""

SMALL_SETTINGS = {"plans": (SHORT_CUT,), "exit_at": "liftoff"}


def assert_bit_identical(left, right):
    """Same columns, dtypes and values; floats compared bit for bit (NaN payloads, -0.0)."""
    assert list(left.columns) == list(right.columns)
    assert len(left) == len(right)
    pd.testing.assert_index_equal(left.index, right.index)
    for name in left.columns:
        a, b = left[name].to_numpy(), right[name].to_numpy()
        assert left[name].dtype == right[name].dtype, name
        if a.dtype.kind == "f":
            assert np.array_equal(a.view(np.int64), b.view(np.int64)), name
        else:
            assert [None if pd.isna(x) else x for x in a] == [None if pd.isna(x) else x for x in b], name


def kill_at_second_chunk(task):
    """A compute_chunk whose worker process dies (SIGKILL) on the chunk starting at 16."""
    if task.first == 16:
        os.kill(os.getpid(), signal.SIGKILL)
    return compute_chunk(task)


def failing_compute(task):
    """compute_chunk, given an invalid dt_s on the chunk starting at 16, so that it raises there."""
    if task.first == 16:
        task.dt_s = -1.0
    return compute_chunk(task)
