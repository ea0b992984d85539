"""Physical and computational invariants of the kernel: statics, mirror symmetry, batching.

- At rest on flat ground every tire carries m g / (6 g_c) (10 lbf for the thesis
  vehicle) at a sink of m / (6 k), and the vehicle stays where it is.
- The vehicle is symmetric about its x-z plane, so a maneuver and its mirror image
  (left and right throttles swapped) give mirrored histories.
- A vehicle's summary does not depend on what else is in its batch: order, position,
  batch size, lane-block boundaries, thread count and a diverging neighbour change
  nothing, bit for bit.
- Early exit stops at the event without changing what happened up to it.
"""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernels.layout import LANES, TIRES
from kernels.models import variant
from kernels.reference import initial_state, reference_derivative
from sweeper import LISTING_PLANS, Plan, Rollout, pack, plan_named, simulate, trajectory, vehicle_parameters
from sweeper.run.simulation import SUMMARY_COLUMNS, run_packed

DT_S = 0.001
RESULT_INDEX = {name: i for i, name in enumerate(variant("thesis").result_names)}
TRAJ_NAMES = variant("thesis").trajectory_names
MIRROR_RTOL = MIRROR_ATOL = 1e-8  # mirrored runs differ only by the order of the tire sums (~1e-13)


def raw_results(rollouts, n_threads=None):
    """The kernel's raw (N, N_RESULTS) summary array for rollouts."""
    return run_packed(pack(list(rollouts), DT_S), DT_S, n_threads=n_threads)


def assert_rows_identical(actual, expected):
    assert actual.shape == expected.shape
    same = np.array([np.array_equal(a, e, equal_nan=True) for a, e in zip(actual, expected)])
    assert same.all(), f"rows {np.flatnonzero(~same).tolist()} differ"


# ---- statics ---------------------------------------------------------------------------

STATIC_VEHICLES = [
    {},
    {"tire_stiffness_lbf_per_in": 7.0},
    {"chassis_mass_lbm": 90.0, "tire_stiffness_lbf_per_in": 13.0},
    {"cg_height_above_axle_in": 20.0, "tire_stiffness_lbf_per_in": 40.0},
]


@pytest.mark.parametrize("overrides", STATIC_VEHICLES,
                         ids=["thesis", "k7", "m90-k13", "cg20-k40"])
def test_vehicle_at_rest_carries_its_weight_and_stays_put(overrides):
    params = vehicle_parameters(overrides)
    mass_lbm, k = params["chassis_mass_lbm"], params["tire_stiffness_lbf_per_in"]
    # with g = g_c, a mass of m lbm weighs m lbf
    load_lbf = mass_lbm / 6
    history = trajectory(Rollout("straight", 0.0, overrides), every=1)
    start = history.iloc[0]
    design_point_z_in = -params["tire_radius_in"] + mass_lbm / (6 * k)
    assert start["z_in"] == pytest.approx(design_point_z_in + params["cg_z_in"], abs=1e-12)
    assert start["x_in"] == params["cg_x_in"]
    forces = history[[f"normal_force_{tire}_lbf" for tire in TIRES]].to_numpy()
    np.testing.assert_allclose(forces, load_lbf, rtol=1e-12, atol=0)
    states = history[list(TRAJ_NAMES[1:17])].to_numpy()
    np.testing.assert_allclose(states, np.broadcast_to(states[0], states.shape), rtol=0, atol=1e-9)
    assert history.attrs["summary"]["status"] == "finished"


def test_thesis_vehicle_at_rest_is_exactly_balanced():
    """The listing's numbers are exact: sink 60/60 = 1 in, 10 lbf a tire, zero derivative."""
    params = vehicle_parameters()
    y0 = initial_state(params)
    assert y0[2] == -4.0 + 1.0 - 10.0
    times, left, right = plan_named("straight").as_arrays()
    yd, keep = reference_derivative(0.0, y0, params, times, left, right, 0.0)
    np.testing.assert_array_equal(yd, np.zeros(16))
    np.testing.assert_array_equal(keep[4:], -10.0)


# ---- mirror symmetry -------------------------------------------------------------------

FLIPPED = {"y_in", "roll_rad", "yaw_rad", "yd_ips", "wx_rad_per_s", "wz_rad_per_s", "reported_roll_rad"}
SWAPPED = {
    "thL_rad": "thR_rad", "thdL_rad_per_s": "thdR_rad_per_s", "throttle_left": "throttle_right",
    "motor_torque_left_in_lbf": "motor_torque_right_in_lbf",
    **{f"normal_force_{a}_lbf": f"normal_force_{b}_lbf" for a, b in zip(TIRES[:3], TIRES[3:])},
}
SWAPPED.update({b: a for a, b in list(SWAPPED.items())})


def mirror_image(history):
    """History columns as the mirror image (y -> -y) of the vehicle would see them."""
    return {name: (-1.0 if name in FLIPPED else 1.0) * history[SWAPPED.get(name, name)].to_numpy()
            for name in TRAJ_NAMES[1:]}


def steps_while_upright(roll_rad, pitch_rad):
    """Number of leading steps before the vehicle overturns (|roll| > 90 deg) or pitches
    past 60 deg: the z-y-x Euler rates carry 1/cos(pitch), which amplifies rounding
    without bound as pitch nears 90 deg (a vehicle flipping over backwards)."""
    tipped = np.flatnonzero((np.abs(roll_rad) > np.pi / 2) | (np.abs(np.cos(pitch_rad)) < 0.5))
    return int(tipped[0]) if tipped.size else len(roll_rad)


def assert_mirror_symmetric(plan, peak, overrides):
    history = trajectory(Rollout(plan, peak, overrides), every=1)
    mirrored = mirror_image(trajectory(Rollout(plan.mirrored(), peak, overrides), every=1))
    n = steps_while_upright(history["roll_rad"].to_numpy(), history["pitch_rad"].to_numpy())
    for name in TRAJ_NAMES[1:]:
        np.testing.assert_allclose(mirrored[name][:n], history[name].to_numpy()[:n],
                                   rtol=MIRROR_RTOL, atol=MIRROR_ATOL, err_msg=name)
        if name.startswith("normal_force"):
            np.testing.assert_array_equal(mirrored[name][:n] == 0.0,
                                          history[name].to_numpy()[:n] == 0.0)
    return history.attrs["summary"], n


@pytest.mark.parametrize("maneuver, peak", [("jturn", 0.95), ("jturn", 1.02), ("lane_change", 1.02),
                                            ("lane_change", 0.9)])
def test_mirrored_maneuver_gives_the_mirror_image(maneuver, peak):
    summary, _ = assert_mirror_symmetric(plan_named(maneuver), peak, {})
    assert summary["status"] != "finished"  # a tire lifts: the check crosses an event


def test_mirrored_jturn_lifts_the_mirrored_tire_at_the_same_time():
    summaries = simulate([Rollout("jturn", 0.95), Rollout("jturn_mirrored", 0.95)])
    plain, mirrored = summaries.to_dict("records")
    assert (plain["first_liftoff_tire"], mirrored["first_liftoff_tire"]) == ("RA", "LA")
    assert mirrored["first_liftoff_time_s"] == plain["first_liftoff_time_s"]
    for a, b in zip(TIRES[:3], TIRES[3:]):
        assert mirrored[f"liftoff_time_{a}_s"] == pytest.approx(plain[f"liftoff_time_{b}_s"],
                                                                nan_ok=True)
    assert mirrored["max_abs_roll_deg"] == pytest.approx(plain["max_abs_roll_deg"], rel=1e-9)


SWEEPING_TURN = Plan("sweeping_turn", (0.0, 1.0, 3.0, 4.0, 6.0), (0.0, 1.0, 1.0, 1.0, 1.0),
                     (0.0, 1.0, 1.0, 0.4, 0.4), "up over 1 s, straight to 3 s, then a right turn")
"""A turn in which neither wheel triplet is ever brought to a stop.

The listing takes a tire's rolling direction from w x rho whenever |w| > 1e-4 rad/s, and
|w| includes the chassis yaw. A triplet whose spin passes through zero while the
vehicle yaws (the listing's J-turn and lane change cut one side to 0) takes that
direction from a near-zero vector: it flips from step to step and amplifies rounding
by ~1e7 within a few steps on light vehicles, so a random-vehicle test avoids it.
"""


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    peak=st.floats(0.5, 1.1),
    stiffness=st.floats(8.0, 60.0),
    cg_height=st.floats(-5.0, 25.0),
    mass=st.floats(30.0, 90.0),
    slope=st.floats(-5.0, 5.0),
)
def test_mirror_symmetry_holds_for_any_symmetric_vehicle(peak, stiffness, cg_height, mass, slope):
    assert_mirror_symmetric(SWEEPING_TURN, peak, {
        "tire_stiffness_lbf_per_in": stiffness, "cg_height_above_axle_in": cg_height,
        "chassis_mass_lbm": mass, "ground_slope_deg": slope})


# ---- batch invariance ------------------------------------------------------------------

def varied_rollouts(n=40, seed=2010):
    """n different rollouts: the listing's plans and their mirrors, peaks 0.6..1.1,
    stiffness, CG height, exit modes."""
    rng = np.random.default_rng(seed)
    names = (*LISTING_PLANS, *(f"{name}_mirrored" for name in LISTING_PLANS))
    exits = ("never", "liftoff", "overturn")
    return [Rollout(names[i % len(names)], round(float(rng.uniform(0.6, 1.1)), 3),
                    {"tire_stiffness_lbf_per_in": float(rng.choice([8.0, 10.0, 20.0, 40.0])),
                     "cg_height_above_axle_in": round(float(rng.uniform(0.0, 20.0)), 2)},
                    exits[i % len(exits)])
            for i in range(n)]


@pytest.fixture(scope="module")
def batch():
    rollouts = varied_rollouts()
    return rollouts, raw_results(rollouts)


def test_batch_is_varied(batch):
    _, raw = batch
    statuses = set(raw[:, RESULT_INDEX["status_code"]].astype(int).tolist())
    assert statuses >= {0, 1, 2}  # finished, lifted and overturned rollouts are all in it


def test_batch_rows_equal_rollouts_run_one_at_a_time(batch):
    rollouts, raw = batch
    alone = np.vstack([raw_results([r]) for r in rollouts])
    assert_rows_identical(alone, raw)


def test_batch_rows_do_not_depend_on_order(batch):
    rollouts, raw = batch
    assert_rows_identical(raw_results(rollouts[::-1])[::-1], raw)
    order = np.random.default_rng(7).permutation(len(rollouts))
    shuffled = raw_results([rollouts[i] for i in order])
    assert_rows_identical(shuffled[np.argsort(order)], raw)


@pytest.mark.parametrize("size", [1, LANES - 1, LANES, LANES + 1, 2 * LANES + 1])
@pytest.mark.parametrize("start", [0, 5])
def test_batch_rows_do_not_depend_on_batch_size_or_position(batch, size, start):
    rollouts, raw = batch
    assert_rows_identical(raw_results(rollouts[start:start + size]), raw[start:start + size])


def test_batch_rows_do_not_depend_on_thread_count(batch):
    rollouts, raw = batch
    assert_rows_identical(raw_results(rollouts, n_threads=1), raw)
    assert_rows_identical(raw_results(rollouts, n_threads=2), raw)


def test_simulate_frame_rows_do_not_depend_on_batch(batch):
    rollouts, _ = batch
    together = simulate(rollouts)
    one_by_one = [simulate(r) for r in rollouts[::-1]][::-1]
    for name in SUMMARY_COLUMNS:
        column = together[name].to_numpy()
        alone = np.concatenate([frame[name].to_numpy() for frame in one_by_one])
        if column.dtype.kind == "f":
            assert np.array_equal(column, alone, equal_nan=True), name
        else:
            # pandas stores a missing tire as None or NaN depending on the column's other rows
            def missing_as_none(values):
                return [None if pd.isna(v) else v for v in values]
            assert missing_as_none(column) == missing_as_none(alone), name


# ---- a diverging vehicle ---------------------------------------------------------------

DIVERGING = Rollout("jturn", 0.9, {"left_wheels_inertia_lbm_in2": 0.01})
"""Wheel inertia so small that explicit Euler at 1 ms blows up the wheel speed in ~15 steps."""


def test_diverging_vehicle_is_flagged_and_frozen_at_its_last_finite_state():
    summary = simulate(DIVERGING).iloc[0]
    assert summary["status"] == "diverged"
    assert 0 < summary["simulated_time_s"] < 0.1
    final = summary[[name for name in SUMMARY_COLUMNS if name.startswith("final_")]].to_numpy(float)
    assert np.isfinite(final).all()


@pytest.mark.parametrize("position", [0, 5, LANES - 1, LANES])
def test_diverging_vehicle_does_not_spoil_its_neighbours(batch, position):
    rollouts, raw = batch
    neighbours = rollouts[:LANES + 4]
    with_it = neighbours[:position] + [DIVERGING] + neighbours[position:]
    result = raw_results(with_it)
    assert result[position, RESULT_INDEX["status_code"]] == 3  # diverged
    others = np.delete(result, position, axis=0)
    assert_rows_identical(others, raw[:LANES + 4])


# ---- early exit ------------------------------------------------------------------------

AT_LIFTOFF = ["first_liftoff_time_s", "first_liftoff_tire_index", "forward_speed_at_liftoff_ips",
              "left_wheel_speed_at_liftoff_rpm", "right_wheel_speed_at_liftoff_rpm",
              "lateral_accel_at_liftoff_g", "roll_at_liftoff_deg"]


@pytest.mark.parametrize("maneuver, peak",
                         [("jturn", 0.95), ("lane_change", 1.02), ("jturn_mirrored", 1.0)])
def test_exit_at_liftoff_stops_at_the_first_liftoff_of_the_full_run(maneuver, peak):
    full, early = raw_results([Rollout(maneuver, peak), Rollout(maneuver, peak, exit_at="liftoff")])
    lift_t = full[RESULT_INDEX["first_liftoff_time_s"]]
    assert np.isfinite(lift_t)
    for name in AT_LIFTOFF:
        assert early[RESULT_INDEX[name]] == full[RESULT_INDEX[name]], name
    # the step that found the lift-off is the last one taken
    assert early[RESULT_INDEX["steps_taken"]] == round(lift_t / DT_S) + 1
    assert early[RESULT_INDEX["steps_taken"]] < full[RESULT_INDEX["steps_taken"]]
    assert early[RESULT_INDEX["status_code"]] == 1  # lifted


def test_exit_at_overturn_stops_at_the_overturn_of_the_full_run():
    full, early = raw_results([Rollout("lane_change", 1.02),
                               Rollout("lane_change", 1.02, exit_at="overturn")])
    overturn_t = full[RESULT_INDEX["overturn_time_s"]]
    assert np.isfinite(overturn_t)
    assert early[RESULT_INDEX["overturn_time_s"]] == overturn_t
    assert early[RESULT_INDEX["first_liftoff_time_s"]] == full[RESULT_INDEX["first_liftoff_time_s"]]
    assert early[RESULT_INDEX["steps_taken"]] == round(overturn_t / DT_S) + 1
    assert early[RESULT_INDEX["status_code"]] == 2  # overturned


def test_exit_at_liftoff_without_a_liftoff_runs_the_whole_plan():
    full, early = raw_results([Rollout("jturn", 0.8), Rollout("jturn", 0.8, exit_at="liftoff")])
    assert full[RESULT_INDEX["status_code"]] == 0  # finished
    assert np.array_equal(early, full, equal_nan=True)
