"""Bad input is rejected at the edge, before any kernel runs, with a message naming it.

Every rejection must be a ValueError whose message names the offending field and its
value, and must come before the batch kernels are called: a sweep of thousands of
rollouts with one typo in the last of them fails at once, not after the run.
"""

import importlib
import math

import numpy as np
import pytest

from sweeper import Plan, Rollout, parameter_names, simulate, trajectory, vehicle_parameters
from sweeper.cli import main

# the package re-exports the function simulate under the module's name
simulate_module = importlib.import_module("sweeper.run.simulation")

GOOD = Rollout("jturn", 0.9)
SHORT_PLAN = Plan("short", (0.0, 0.2, 0.5), (0.0, 1.0, 1.0), (0.0, 1.0, 0.5))


@pytest.fixture
def kernels_must_not_run(monkeypatch):
    """Replace the batch kernels by ones that fail the test if they are ever called."""
    def refuse(*args):
        pytest.fail("a kernel ran on input that should have been rejected")
    monkeypatch.setattr(simulate_module.driver, "run_batch", refuse)


def assert_rejected(rollouts, *fragments, dt_s=0.001):
    """simulate and trajectory both raise ValueError mentioning every fragment."""
    for run in (lambda: simulate(rollouts, dt_s=dt_s),
                lambda: simulate_module.trajectories(rollouts, dt_s=dt_s)):
        with pytest.raises(ValueError) as excinfo:
            run()
        for fragment in fragments:
            assert fragment in str(excinfo.value), (fragment, str(excinfo.value))


# ---- vehicle parameters ----------------------------------------------------------------

@pytest.mark.parametrize("name, value", [
    ("chassis_mass_lbm", 0.0),
    ("chassis_mass_lbm", -60.0),
    ("tire_stiffness_lbf_per_in", 0.0),
    ("tire_stiffness_lbf_per_in", -10.0),
    ("tire_radius_in", 0.0),
    ("tire_radius_in", -4.0),
    ("chassis_roll_inertia_lbm_in2", 0.0),
    ("left_wheels_inertia_lbm_in2", -72.0),
    ("tire_damping_lbf_s_per_in", -0.3),
])
def test_non_physical_parameter_is_rejected_with_its_name_and_value(kernels_must_not_run, name, value):
    assert_rejected([GOOD, Rollout("jturn", 0.9, {name: value})], repr(name), repr(value), "rollout 1")


@pytest.mark.parametrize("name", ["tire_damping_lbf_s_per_in", "cg_z_in", "cg_height_above_axle_in",
                                  "ground_slope_deg", "chassis_mass_lbm"])
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_non_finite_parameter_is_rejected(kernels_must_not_run, name, value):
    assert_rejected([Rollout("jturn", 0.9, {name: value})], repr(name), repr(value))


def test_parameter_that_is_not_a_number_is_rejected(kernels_must_not_run):
    assert_rejected([Rollout("jturn", 0.9, {"tire_stiffness_lbf_per_in": "stiff"})],
                    "'tire_stiffness_lbf_per_in'", "'stiff'")


def test_unknown_parameter_is_rejected_with_the_valid_names(kernels_must_not_run):
    with pytest.raises(ValueError) as excinfo:
        simulate([GOOD, GOOD, Rollout("jturn", 0.9, {"tire_stifness": 20})])
    message = str(excinfo.value)
    assert "'tire_stifness'" in message and "rollout 2" in message
    for name in parameter_names():
        assert name in message


def test_tire_sunk_past_its_radius_is_rejected(kernels_must_not_run):
    # m/(6k) = 60/(6*2) = 5 in > R = 4 in
    assert_rejected([Rollout("jturn", 0.9, {"tire_stiffness_lbf_per_in": 2.0})],
                    "tire_stiffness_lbf_per_in", "5 in", "tire_radius_in")


def test_overrides_must_be_a_mapping(kernels_must_not_run):
    assert_rejected([Rollout("jturn", 0.9, None)], "overrides", "None")


def test_vehicle_parameters_validates_on_its_own():
    with pytest.raises(ValueError, match="'chassis_mass_lbm' must be > 0, got -1.0"):
        vehicle_parameters({"chassis_mass_lbm": -1})
    assert vehicle_parameters({"cg_height_above_axle_in": 12})["cg_z_in"] == -12.0


# ---- run settings ----------------------------------------------------------------------

@pytest.mark.parametrize("dt_s", [0.0, -0.001, math.nan, math.inf, "0.001"])
def test_bad_time_step_is_rejected(kernels_must_not_run, dt_s):
    assert_rejected([GOOD], "dt_s", repr(dt_s), dt_s=dt_s)


def test_time_step_longer_than_the_plan_is_rejected(kernels_must_not_run):
    assert_rejected([Rollout(SHORT_PLAN, 1.0)], "dt_s", "'short'", dt_s=1.0)


@pytest.mark.parametrize("overturn_roll_deg", [0.0, -90.0, 181.0, math.nan])
def test_bad_overturn_threshold_is_rejected(kernels_must_not_run, overturn_roll_deg):
    with pytest.raises(ValueError, match="overturn_roll_deg"):
        simulate(GOOD, overturn_roll_deg=overturn_roll_deg)


def test_bad_trajectory_stride_is_rejected(kernels_must_not_run):
    for every in (0, -10, 2.5):
        with pytest.raises(ValueError, match=f"every must be an integer >= 1, got {every!r}"):
            trajectory(GOOD, every=every)


# ---- plans, peaks, maneuvers, exit modes -----------------------------------------------

@pytest.mark.parametrize("peak", [math.nan, math.inf, -math.inf])
def test_non_finite_peak_throttle_is_rejected(kernels_must_not_run, peak):
    assert_rejected([GOOD, Rollout("jturn", peak)], "peak_throttle", repr(peak), "rollout 1")


def test_peak_throttle_that_is_not_a_number_is_rejected(kernels_must_not_run):
    assert_rejected([Rollout("jturn", "fast")], "peak_throttle", "'fast'")


@pytest.mark.parametrize("plan, fragments", [
    (Plan("nan_left", (0.0, 1.0, 2.0), (0.0, math.nan, 1.0), (0.0, 1.0, 1.0)), ["left[1]", "got nan"]),
    (Plan("nan_right", (0.0, 1.0), (0.0, 1.0), (0.0, math.inf)), ["right[1]", "got inf"]),
    (Plan("nan_time", (0.0, math.nan), (0.0, 1.0), (0.0, 1.0)), ["times_s[1]", "got nan"]),
    (Plan("late_start", (0.5, 1.0, 2.0), (0.0, 1.0, 1.0), (0.0, 1.0, 1.0)), ["start at 0, got 0.5"]),
    (Plan("standing_still", (0.0, 1.0, 1.0, 2.0), (0, 1, 1, 1), (0, 1, 1, 1)),
     ["increase, got 1.0 after 1.0 at row 2"]),
    (Plan("backwards", (0.0, 2.0, 1.0), (0, 1, 1), (0, 1, 1)), ["increase, got 1.0 after 2.0 at row 2"]),
    (Plan("one_point", (0.0,), (0.0,), (0.0,)), ["at least 2"]),
    (Plan("ragged", (0.0, 1.0), (0.0, 1.0, 1.0), (0.0, 1.0)), ["same length"]),
], ids=lambda v: v.name if isinstance(v, Plan) else "")
def test_bad_plan_is_rejected(kernels_must_not_run, plan, fragments):
    assert_rejected([GOOD, Rollout(plan, 1.0)], repr(plan.name), "rollout 1", *fragments)


def test_unknown_maneuver_is_rejected_with_the_known_ones(kernels_must_not_run):
    assert_rejected([Rollout("jturm", 0.9)], "'jturm'", "jturn", "lane_change", "straight_mirrored")


def test_maneuver_that_is_neither_a_name_nor_a_plan_is_rejected(kernels_must_not_run):
    assert_rejected([Rollout(3, 0.9)], "maneuver", "3")


@pytest.mark.parametrize("exit_at", ["sometimes", "lift-off", None])
def test_bad_exit_mode_is_rejected(kernels_must_not_run, exit_at):
    assert_rejected([Rollout("jturn", 0.9, exit_at=exit_at)], "exit_at", repr(exit_at), "liftoff")


def test_empty_batch_is_rejected(kernels_must_not_run):
    with pytest.raises(ValueError, match="no rollouts"):
        simulate([])


# ---- throttle beyond +-1 is allowed ----------------------------------------------------

def test_thesis_peak_throttle_of_1_02_runs():
    summary = simulate(Rollout("lane_change", 1.02)).iloc[0]
    assert summary["status"] == "overturned"  # the golden run's outcome
    assert summary["commanded_axle_speed_rpm"] == pytest.approx(510.0)


@pytest.mark.parametrize("peak", [1.3, -1.3])
def test_throttle_beyond_one_is_applied_as_given(peak):
    plan = Plan("overdrive", (0.0, 0.2, 0.5), (0.0, 1.5, 1.5), (0.0, -1.2, 1.0))
    history = trajectory(Rollout(plan, peak), every=1)
    extreme = history["throttle_left"].max() if peak > 0 else history["throttle_left"].min()
    assert extreme == pytest.approx(1.5 * peak, rel=1e-12)
    assert np.isfinite(history[["x_in", "y_in", "z_in"]].to_numpy()).all()


# ---- the command line ------------------------------------------------------------------

@pytest.mark.parametrize("argv, fragments", [
    (["--set", "nonsense=1"], ["unknown parameter 'nonsense'", "tire_stiffness_lbf_per_in"]),
    (["--set", "tire_stiffness_lbf_per_in=stiff"], ["tire_stiffness_lbf_per_in", "'stiff'"]),
    (["--set", "chassis_mass_lbm=-5"], ["'chassis_mass_lbm'", "-5.0"]),
    (["--set", "tire_stiffness_lbf_per_in"], ["NAME=VALUE"]),
    (["--maneuver", "nope"], ["unknown maneuver 'nope'"]),
    (["--dt", "0"], ["dt_s", "0.0"]),
    (["--peak-throttle", "nan"], ["peak_throttle", "nan"]),
], ids=["unknown-name", "not-a-number", "negative-mass", "no-value", "maneuver", "dt", "peak"])
def test_cli_rejects_bad_input_with_exit_status_2(kernels_must_not_run, capsys, argv, fragments):
    assert main(["simulate", *argv]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.startswith("sweeper: error: ")
    for fragment in fragments:
        assert fragment in captured.err


def test_cli_rejects_an_unknown_exit_mode_through_argparse(kernels_must_not_run, capsys):
    with pytest.raises(SystemExit) as excinfo:
        main(["simulate", "--exit-at", "sometimes"])
    assert excinfo.value.code == 2
    assert "sometimes" in capsys.readouterr().err


def test_cli_runs_the_thesis_jturn(capsys):
    # the summary goes to the sys.stdout of import time (print_summary's default argument),
    # which capsys does not see, so only the exit status and stderr are checked here
    assert main(["simulate", "--maneuver", "jturn", "--peak-throttle", "0.9"]) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("overrides", [{"cg_height_above_axle_in": 5, "cg_z_in": -10},
                                       {"cg_z_in": -10, "cg_height_above_axle_in": 5}])
def test_an_alias_and_its_parameter_together_are_refused_in_either_order(overrides):
    with pytest.raises(ValueError, match="cg_height_above_axle_in.*cg_z_in"):
        simulate(Rollout("jturn", 0.9, overrides))
