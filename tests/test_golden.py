"""The faithful kernel against Octave runs of the thesis listing (data we did not make).

Row alignment (golden README): in the row for step i, the 16 states are the state
after the Euler update made at t_i (our state at step i+1), while the listing's keep
columns (throttle, motor torque, tire z forces) come from the derivative at t_i.
"""

import numpy as np
import pytest

from kernels.layout import TIRES
from sweeper import Rollout, trajectory

STATE_TOL = 1e-6  # in, rad, in/s, rad/s: the tolerance; a faithful port agrees to ~1e-9
FORCE_TOL_LBF = 1e-6
# The CSV holds 12 significant digits: rounding alone leaves up to 5e-12 |value|. Before
# any overturn the port must agree to that, plus 10 % for the two programs' own rounding
# and 1e-12 absolute for values at rounding-noise level (y and roll of the straight run).
CSV_RTOL = 5.5e-12
CSV_ATOL = 1e-12

GOLDEN_RUNS = [
    ("plan01_straight_s0.87_k10_cgz-10_flat.csv", "straight", 0.87),
    ("plan02_jturn_s0.90_k10_cgz-10_flat.csv", "jturn", 0.90),
    ("plan03_sturn_s1.02_k10_cgz-10_flat.csv", "lane_change", 1.02),
]
STATE_COLUMNS = ["x_in", "y_in", "z_in", "roll_rad", "pitch_rad", "yaw_rad", "thL_rad", "thR_rad",
                 "xd_ips", "yd_ips", "zd_ips", "wx_rad_per_s", "wy_rad_per_s", "wz_rad_per_s",
                 "thdL_rad_per_s", "thdR_rad_per_s"]


def run_full_resolution(maneuver, peak):
    history = trajectory(Rollout(maneuver, peak), every=1)
    return history, history.attrs["final_state"]


@pytest.fixture(scope="module", params=GOLDEN_RUNS, ids=[r[1] for r in GOLDEN_RUNS])
def golden_case(request, read_golden):
    filename, maneuver, peak = request.param
    golden = read_golden(filename)
    history, final_state = run_full_resolution(maneuver, peak)
    step = np.rint(golden["t"].to_numpy() / 0.001).astype(int)
    return golden, history, final_state, step


def test_every_row_has_its_step(golden_case):
    golden, history, _, step = golden_case
    assert len(history) == step[-1] + 1
    # the CSV holds 12 significant digits
    np.testing.assert_allclose(history["t_s"].to_numpy()[step], golden["t"].to_numpy(), rtol=1e-12, atol=0)


def test_states_match_at_every_row(golden_case):
    golden, history, final_state, step = golden_case
    states_after_update = np.vstack([history[STATE_COLUMNS].to_numpy()[1:],
                                     [[final_state["final_" + c] for c in STATE_COLUMNS]]])
    error = np.abs(states_after_update[step] - golden[STATE_COLUMNS].to_numpy())
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error.max() < STATE_TOL, (
        f"{STATE_COLUMNS[worst[1]]} off by {error.max():.3g} at t = {golden['t'].iloc[worst[0]]}")


def test_states_and_forces_agree_to_the_csvs_12_digits_until_any_overturn(golden_case):
    golden, history, final_state, step = golden_case
    upright = np.abs(golden["roll_rad"].to_numpy()) < np.pi / 2
    rows = slice(0, int(np.argmin(upright)) if not upright.all() else len(upright))
    states_after_update = np.vstack([history[STATE_COLUMNS].to_numpy()[1:],
                                     [[final_state["final_" + c] for c in STATE_COLUMNS]]])
    theirs = golden[STATE_COLUMNS].to_numpy()[rows]
    ratio = np.abs(states_after_update[step][rows] - theirs) / (CSV_RTOL * np.abs(theirs) + CSV_ATOL)
    worst = np.unravel_index(np.argmax(ratio), ratio.shape)
    assert ratio.max() <= 1.0, (f"{STATE_COLUMNS[worst[1]]} at t = {golden['t'].iloc[worst[0]]}: "
                                f"{ratio.max():.2f} x the CSV's rounding")
    ours = -history[[f"normal_force_{t}_lbf" for t in TIRES]].to_numpy()[step][rows]
    theirs = golden[[f"fz{t}" for t in TIRES]].to_numpy()[rows]
    assert (np.abs(ours - theirs) <= CSV_RTOL * np.abs(theirs) + CSV_ATOL).all()


def test_keep_columns_match_at_every_row(golden_case):
    golden, history, _, step = golden_case
    for ours, theirs in [("throttle_left", "tcL"), ("throttle_right", "tcR"),
                         ("motor_torque_left_in_lbf", "TmotorL_inlbf"),
                         ("motor_torque_right_in_lbf", "TmotorR_inlbf")]:
        np.testing.assert_allclose(history[ours].to_numpy()[step], golden[theirs], rtol=0, atol=1e-6)
    for tire in TIRES:
        # the listing keeps the global z force (z down); ours is the upward normal force
        ours = -history[f"normal_force_{tire}_lbf"].to_numpy()[step]
        error = np.abs(ours - golden[f"fz{tire}"].to_numpy())
        assert error.max() < FORCE_TOL_LBF, f"tire {tire} force off by {error.max():.3g} lbf"


def test_each_tire_leaves_the_ground_at_the_same_row(golden_case):
    golden, history, _, step = golden_case
    for tire in TIRES:
        theirs = np.flatnonzero(golden[f"fz{tire}"].to_numpy() == 0.0)
        ours = np.flatnonzero(history[f"normal_force_{tire}_lbf"].to_numpy()[step] == 0.0)
        assert (theirs[:1].tolist()) == (ours[:1].tolist()), tire


def test_jturn_right_aft_tire_lifts_first_at_4_494_s():
    """Golden README: at full resolution RA leaves the ground first at t = 4.494 s, for 340 steps."""
    history, _ = run_full_resolution("jturn", 0.90)
    summary = history.attrs["summary"]
    assert summary["first_liftoff_tire"] == "RA"
    assert summary["first_liftoff_time_s"] == pytest.approx(4.494, abs=1e-9)
    assert summary["status"] == "lifted"
    off_ground = history["normal_force_RA_lbf"].to_numpy() == 0.0
    assert off_ground.sum() == 340


def test_lane_change_overturns_with_all_six_tires_lifted_between_3_38_and_4_24_s():
    history, _ = run_full_resolution("lane_change", 1.02)
    summary = history.attrs["summary"]
    assert summary["status"] == "overturned"
    lift_times = [summary[f"liftoff_time_{tire}_s"] for tire in TIRES]
    assert min(lift_times) == pytest.approx(3.38, abs=5e-4)
    assert max(lift_times) == pytest.approx(4.233, abs=5e-4)
    assert 3.38 <= min(lift_times) and max(lift_times) <= 4.24


def test_straight_run_travels_880_5_in():
    """Golden README: the mass center travels 880.5 in over plan01's 8 s."""
    history, _ = run_full_resolution("straight", 0.87)
    assert history.attrs["summary"]["distance_travelled_in"] == pytest.approx(880.5, abs=0.05)
