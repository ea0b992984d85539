"""The kernels' layout: rows generated from names, none shared, and every result and
trajectory column read back by its name."""

import numpy as np
import pytest

from kernels import driver, layout
from kernels.models import VARIANTS, thesis
from kernels.models.thesis import layout as thesis_layout
from sweeper import Rollout, pack
from sweeper.run.simulation import run_packed

DT_S = 0.001


def _groups(module):
    """Every named tuple of rows a layout module defines, by name."""
    return {name: value for name, value in vars(module).items()
            if isinstance(value, tuple) and hasattr(value, "_fields") and name.isupper()}


def test_every_row_belongs_to_one_quantity():
    rows = []
    for name, group in {**_groups(layout), **_groups(thesis_layout)}.items():
        if name in ("STATUS", "EXIT", "REST_POSITION", "TIRE_OUTPUT", "COLUMN", "Y", "YD"):
            continue  # codes and offsets, not rows; Y and YD name rows of STATE and RATE
        rows.extend(group)
    spans = [(layout.STATE, layout.MAX_STATES), (layout.RATE, layout.MAX_STATES),
             (layout.STAGE_START, layout.MAX_STATES), (layout.STAGE_SUM, layout.MAX_STATES),
             (thesis_layout.TIRE_ROWS, len(layout.TIRES) * thesis_layout.TIRE_STRIDE)]
    for first, count in spans:
        rows.extend(range(first, first + count))
    assert len(rows) == len(set(rows)), "two quantities share a row"
    assert max(rows) == thesis_layout.N_ROWS - 1 and min(rows) == 0
    assert sorted(rows) == list(range(thesis_layout.N_ROWS)), "a row belongs to no quantity"


def test_state_rows_follow_the_state_names():
    assert thesis_layout.Y._fields == thesis.STATE_NAMES
    assert list(thesis_layout.Y) == list(range(layout.STATE, layout.STATE + len(thesis.STATE_NAMES)))
    assert list(thesis_layout.YD) == list(range(layout.RATE, layout.RATE + len(thesis.STATE_NAMES)))


@pytest.mark.parametrize("model", list(VARIANTS))
def test_every_result_column_is_read_by_its_name(model):
    """A rollout's result row and its trajectory agree column by column, by name."""
    entry = VARIANTS[model]
    packed = pack([Rollout("jturn", 0.95, model=model)], DT_S)
    out, traj, traj_rows = run_packed(packed, DT_S, record_every=1, max_records=7000)
    result = dict(zip(entry.result_names, out[0]))
    history = dict(zip(entry.trajectory_names, traj[0, : traj_rows[0]].T))
    assert len(result) == len(entry.result_names) == out.shape[1]
    assert len(history) == len(entry.trajectory_names) == traj.shape[2]
    steps = int(result["steps_taken"])
    assert steps == driver.steps_for(6.0, DT_S)
    # the trajectory records the state at each step's start; the result's final state is
    # the state after the last step, one Euler step beyond the last recorded row
    last = traj_rows[0] - 1
    assert history["t_s"][last] == pytest.approx((steps - 1) * DT_S)
    for name in entry.state_names:
        assert np.isfinite(result[f"final_{name}"]), name
    # lift-off: the first recorded row with a zero normal force on that tire, after touching
    tire = layout.TIRES[int(result["first_liftoff_tire_index"])]
    loads = history[f"normal_force_{tire}_lbf"]
    first_zero = int(np.argmax(loads == 0.0))
    assert history["t_s"][first_zero] == pytest.approx(result["first_liftoff_time_s"])
    assert result[f"liftoff_time_{tire}_s"] == result["first_liftoff_time_s"]
    for t in layout.TIRES:
        assert result[f"min_normal_force_{t}_lbf"] == history[f"normal_force_{t}_lbf"].min(), t
    roll_deg = np.degrees(np.abs(history["reported_roll_rad"]))
    assert result["max_abs_roll_deg"] == pytest.approx(roll_deg.max(), rel=1e-15)
    pitch_deg = np.degrees(np.abs(history["reported_pitch_rad"]))
    assert result["max_abs_pitch_deg"] == pytest.approx(pitch_deg.max(), rel=1e-15)
    assert result["status_code"] == layout.STATUS.lifted
