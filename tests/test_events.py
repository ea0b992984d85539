"""Event rules see every state a rollout produces, its last one included."""

import numpy as np
import pytest

from sweeper import Rollout, simulate, trajectory

LAST_STEP_OVERTURN = Rollout("circle", 1.154, {"tire_stiffness_lbf_per_in": 5.0,
                                               "cg_height_above_axle_in": 16.0})
"""A circle whose |roll| first passes 90 deg in its very last Euler step (found by a scan of
the k = 5 envelope cells; before the last state was checked it reported 'lifted' with
max |roll| 89.76 deg and a final roll of -90.40 deg)."""


def test_an_overturn_on_the_last_step_counts():
    row = simulate(LAST_STEP_OVERTURN).iloc[0]
    final_roll_deg = abs(np.degrees(row["final_roll_rad"]))
    assert final_roll_deg > 90.0
    assert row["status"] == "overturned"
    assert row["overturn_time_s"] == pytest.approx(row["simulated_time_s"])
    assert row["max_abs_roll_deg"] == pytest.approx(final_roll_deg, rel=1e-12)


def test_the_state_before_the_last_step_had_not_overturned():
    """The trajectory's last row is the state the last step starts from: below 90 deg, so
    only the final state can have overturned."""
    history = trajectory(LAST_STEP_OVERTURN, every=1000)
    assert abs(np.degrees(history["roll_rad"].iloc[-1])) < 90.0


@pytest.mark.parametrize("exit_at", ["never", "overturn"])
def test_extremes_include_the_final_state(exit_at):
    """max |roll| and |pitch| are at least the final state's, whatever stopped the rollout
    (up to an overturn, after which the extremes freeze)."""
    rows = simulate([Rollout(m, p, exit_at=exit_at) for m, p in
                     (("jturn", 0.95), ("lane_change", 1.02), ("straight", 0.87), ("circle", 1.2))])
    for row in rows.itertuples():
        assert row.max_abs_roll_deg >= abs(np.degrees(row.final_roll_rad)) * (1 - 1e-12) or \
            row.status == "overturned", row
        assert row.max_abs_pitch_deg >= abs(np.degrees(row.final_pitch_rad)) * (1 - 1e-12) or \
            row.status == "overturned", row
