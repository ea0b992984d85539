"""The NumPy reference stepper against the Octave golden runs, and the Numba kernel against it.

The reference (kernels/reference.py) follows the listing with 3x3 matrices and general
vectors; the kernel folds in the flat geometry's zeros and uses its own sin/cos. On the
golden cases the reference is held to Octave; on other cases (peaks, stiffness, CG
height, the ramp, a lane change, random vehicles) the kernel is held to the reference.
The two differ only by rounding, so the tolerance is tight.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernels.driver import steps_for
from kernels.layout import TIRES
from kernels.models import variant
from kernels.reference import KEEP_NAMES, initial_state, reference_derivative, reference_rollout
from sweeper import Plan, Rollout, plan_named, trajectory, vehicle_parameters

DT_S = 0.001
GOLDEN_TOL = 1e-6  # the tolerance; the reference agrees to 5e-10, the CSV's 12 digits
KERNEL_RTOL = KERNEL_ATOL = 1e-8  # the kernel and the reference agree to ~1e-12

TRAJ_NAMES = variant("thesis").trajectory_names
STATE_COLUMNS = list(TRAJ_NAMES[1:17])
GOLDEN_KEEP_COLUMNS = ["tcL", "tcR", "TmotorL_inlbf", "TmotorR_inlbf", *(f"fz{tire}" for tire in TIRES)]
KERNEL_KEEP_COLUMNS = ["throttle_left", "throttle_right", "motor_torque_left_in_lbf",
                       "motor_torque_right_in_lbf"]
FORCE_COLUMNS = [f"normal_force_{tire}_lbf" for tire in TIRES]


# ---- the reference against Octave ------------------------------------------------------

GOLDEN_RUNS = [
    ("plan01_straight_s0.87_k10_cgz-10_flat.csv", "straight", 0.87),
    ("plan02_jturn_s0.90_k10_cgz-10_flat.csv", "jturn", 0.90),
    ("plan03_sturn_s1.02_k10_cgz-10_flat.csv", "lane_change", 1.02),
]


@pytest.fixture(scope="module", params=GOLDEN_RUNS, ids=[run[1] for run in GOLDEN_RUNS])
def golden_run(request, read_golden):
    """(golden frame, reference states, reference keep, step index of each golden row, rows
    compared tightly). Golden README: the row for t_i holds the state after the update made
    at t_i and the keep values of the derivative at t_i; after an overturn the body falls
    through the ground, so states and forces are compared tightly only before it."""
    filename, maneuver, peak = request.param
    golden = read_golden(filename)
    states, keep = reference_rollout(vehicle_parameters(), plan_named(maneuver), peak, DT_S)
    step = np.rint(golden["t"].to_numpy() / DT_S).astype(int)
    overturned = np.flatnonzero(np.abs(golden["roll_rad"].to_numpy()) > np.pi / 2)
    upright_rows = int(overturned[0]) if overturned.size else len(golden)
    return golden, states, keep, step, upright_rows


def test_reference_takes_the_listing_number_of_steps(golden_run):
    golden, states, keep, step, _ = golden_run
    n = steps_for(golden["t"].iloc[-1], DT_S)
    assert step[-1] == n - 1  # the CSV's last row is t_end
    assert keep.shape == (n, len(KEEP_NAMES))
    assert states.shape == (n + 1, 16)


def test_reference_states_match_golden_at_every_row(golden_run):
    golden, states, _, step, rows = golden_run
    error = np.abs(states[step + 1][:rows] - golden[STATE_COLUMNS].to_numpy()[:rows])
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error.max() < GOLDEN_TOL, (
        f"{STATE_COLUMNS[worst[1]]} off by {error.max():.3g} at t = {golden['t'].iloc[worst[0]]}")


def test_reference_keep_matches_golden_at_every_row(golden_run):
    golden, _, keep, step, rows = golden_run
    error = np.abs(keep[step][:rows] - golden[GOLDEN_KEEP_COLUMNS].to_numpy()[:rows])
    worst = np.unravel_index(np.argmax(error), error.shape)
    assert error.max() < GOLDEN_TOL, (
        f"{GOLDEN_KEEP_COLUMNS[worst[1]]} off by {error.max():.3g} at t = {golden['t'].iloc[worst[0]]}")
    np.testing.assert_array_equal(keep[step, 4:][:rows] == 0.0,
                                  golden[GOLDEN_KEEP_COLUMNS[4:]].to_numpy()[:rows] == 0.0)


def test_reference_each_tire_leaves_the_ground_at_the_golden_row(golden_run):
    golden, _, keep, step, _ = golden_run
    for j, tire in enumerate(TIRES):
        theirs = np.flatnonzero(golden[f"fz{tire}"].to_numpy() == 0.0)[:1].tolist()
        ours = np.flatnonzero(keep[step, 4 + j] == 0.0)[:1].tolist()
        assert ours == theirs, tire


def test_reference_jturn_right_aft_tire_lifts_first_at_4_494_s_for_340_steps():
    _, keep = reference_rollout(vehicle_parameters(), plan_named("jturn"), 0.90, DT_S)
    off_ground = keep[:, 4:] == 0.0
    first_step = [np.flatnonzero(off_ground[:, j])[:1].tolist() for j in range(6)]
    assert first_step == [[], [], [], [], [], [4494]]  # RA only
    assert off_ground[:, 5].sum() == 340


def test_reference_initial_state_is_the_listing_ride_height():
    # z_D = -R + m/(6k) = -4 + 1; G is 10.125 in behind and 10 in above D
    np.testing.assert_array_equal(initial_state(vehicle_parameters()), [-10.125, 0, -13, *[0] * 13])


def test_reference_derivative_is_the_step_the_rollout_takes():
    params, plan = vehicle_parameters(), plan_named("jturn")
    states, keep = reference_rollout(params, plan, 0.90, DT_S, n_steps=1500)
    times, left, right = plan.as_arrays()
    for i in (0, 1, 999, 1499):
        yd, keep_i = reference_derivative(i * DT_S, states[i], params, times, left, right, 0.90)
        np.testing.assert_array_equal(states[i] + yd * DT_S, states[i + 1])
        np.testing.assert_array_equal(keep_i, keep[i])


# ---- the kernel against the reference -------------------------------------------------

def kernel_history(rollout, dt_s=DT_S):
    """The kernel's states at t_0 .. t_n (the last one after the last update) and keep rows."""
    history = trajectory(rollout, dt_s=dt_s, every=1)
    final = history.attrs["final_state"]
    final_state = [[final["final_" + c] for c in STATE_COLUMNS]]
    states = np.vstack([history[STATE_COLUMNS].to_numpy(), final_state])
    keep = np.column_stack([history[KERNEL_KEEP_COLUMNS].to_numpy(),
                            -history[FORCE_COLUMNS].to_numpy()])
    return states, keep, history.attrs["summary"]


def first_overturned_state(states):
    """Index of the first state with |roll| > 90 deg, or len(states) if none."""
    over = np.flatnonzero(np.abs(states[:, 3]) > np.pi / 2)
    return int(over[0]) if over.size else len(states)


def steps_while_upright(states):
    """Number of leading states before |roll| > 90 deg or |pitch| > 60 deg.

    Past an overturn the listing's body falls through the ground and tumbles; near
    pitch +-90 deg its Euler rates carry 1/cos(pitch), which amplifies rounding without
    bound. Neither is a state two roundings of the same model can be held to.
    """
    tipped = np.flatnonzero((np.abs(states[:, 3]) > np.pi / 2) | (np.abs(np.cos(states[:, 4])) < 0.5))
    return int(tipped[0]) if tipped.size else len(states)


def assert_kernel_matches_reference(rollout, dt_s=DT_S):
    params = vehicle_parameters(rollout.overrides)
    ref_states, ref_keep = reference_rollout(params, rollout.plan, rollout.peak_throttle, dt_s)
    states, keep, summary = kernel_history(rollout, dt_s)
    assert states.shape == ref_states.shape and keep.shape == ref_keep.shape
    n = steps_while_upright(ref_states)
    assert n == steps_while_upright(states)
    np.testing.assert_allclose(states[:n], ref_states[:n], rtol=KERNEL_RTOL, atol=KERNEL_ATOL,
                               err_msg="states")
    m = min(n, len(ref_keep))
    np.testing.assert_allclose(keep[:m], ref_keep[:m], rtol=KERNEL_RTOL, atol=KERNEL_ATOL,
                               err_msg="throttles, torques, tire z forces")
    # lift-off is an exact event: a tire's force is exactly 0 off the ground
    np.testing.assert_array_equal(keep[:m, 4:] == 0.0, ref_keep[:m, 4:] == 0.0)
    return summary, ref_states


KERNEL_CASES = [
    # maneuver, peak, overrides, kernel status
    ("jturn", 0.80, {}, "finished"),
    ("jturn", 0.95, {}, "lifted"),
    ("jturn", 1.02, {}, "overturned"),
    ("jturn", 1.00, {"tire_stiffness_lbf_per_in": 20}, "lifted"),
    ("jturn", 1.00, {"tire_stiffness_lbf_per_in": 40}, "lifted"),
    ("jturn", 0.90, {"cg_height_above_axle_in": 0}, "finished"),
    ("jturn", 0.90, {"cg_height_above_axle_in": 20}, "overturned"),
    ("straight", 0.87, {"ground_slope_deg": 2}, "finished"),
    ("lane_change", 1.02, {}, "overturned"),
]


@pytest.mark.parametrize(
    "maneuver, peak, overrides, status", KERNEL_CASES,
    ids=[f"{m}-{p}-" + ("-".join(f"{k}={v}" for k, v in o.items()) or "thesis")
         for m, p, o, _ in KERNEL_CASES])
def test_kernel_matches_reference(maneuver, peak, overrides, status):
    summary, ref_states = assert_kernel_matches_reference(Rollout(maneuver, peak, overrides))
    assert summary["status"] == status
    if status == "overturned":
        # the kernel flags the overturn at t_n, n the reference's first state past 90 deg roll
        overturn_s = first_overturned_state(ref_states) * DT_S
        assert summary["overturn_time_s"] == pytest.approx(overturn_s, abs=1e-12)


SHORT_PLAN = Plan("short_turn", (0.0, 0.4, 0.7, 1.0), (0.0, 1.0, 1.0, 0.6), (0.0, 1.0, 0.3, 0.3),
                  "1 s: up, then a right turn; neither side is brought to a stop")
"""A short turn for random vehicles. Neither wheel triplet stops while the vehicle yaws:
there the listing takes the rolling direction from a near-zero w x rho (|w| > 1e-4
rad/s counts the chassis yaw too), which amplifies rounding by ~1e7 in a few steps."""


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    peak=st.floats(0.3, 1.1),
    reverse=st.booleans(),
    stiffness=st.floats(8.0, 60.0),
    damping=st.floats(0.0, 1.0),
    mass=st.floats(30.0, 90.0),
    cg_height=st.floats(-5.0, 25.0),
    adhesion=st.floats(0.3, 1.2),
    slope=st.floats(-5.0, 5.0),
)
def test_kernel_matches_reference_on_random_vehicles(peak, reverse, stiffness, damping, mass,
                                                     cg_height, adhesion, slope):
    overrides = {"tire_stiffness_lbf_per_in": stiffness, "tire_damping_lbf_s_per_in": damping,
                 "chassis_mass_lbm": mass, "cg_height_above_axle_in": cg_height,
                 "tire_adhesion_coeff": adhesion, "ground_slope_deg": slope}
    assert_kernel_matches_reference(Rollout(SHORT_PLAN, -peak if reverse else peak, overrides))


def test_kernel_matches_reference_at_a_coarser_step():
    assert_kernel_matches_reference(Rollout(SHORT_PLAN, 1.0, {}), dt_s=0.004)


def test_initial_state_sits_at_the_static_ride_height():
    params = vehicle_parameters({"tire_stiffness_lbf_per_in": 16, "cg_z_in": -7.5})
    expected = np.zeros(16)
    expected[:3] = [-10.125, 0.0, -4.0 + 60.0 / (6 * 16) - 7.5]
    np.testing.assert_array_equal(initial_state(params), expected)
