"""Maneuvers as data: the listing's plans kept, the thesis-text plans, mirrors, user plans from files."""

import math

import numpy as np
import pytest

from sweeper import Rollout, simulate, trajectory
from sweeper.model.maneuvers import (
    LISTING_PLANS,
    NAMED_PLANS,
    STUDY_PLANS,
    THESIS_TEXT_PLANS,
    ZERO_CUT_S,
    Plan,
    check_plan,
    load_plan,
    plan_named,
    plan_names,
    with_settle,
)


def test_listing_plans_are_untouched():
    assert list(LISTING_PLANS) == ["straight", "jturn", "lane_change", "sturn_long"]
    jturn = plan_named("jturn")
    assert jturn.times_s == (0.0, 1.0, 3.0, 4.0, 5.0, 6.0)
    assert jturn.left == (0, 1, 1, 1, 1, 0) and jturn.right == (0, 1, 1, 1, 0, 0)


def test_every_named_plan_has_a_mirror_with_sides_swapped():
    for name, plan in NAMED_PLANS.items():
        mirrored = plan_named(f"{name}_mirrored")
        assert mirrored.name == f"{name}_mirrored"
        assert mirrored.left == plan.right and mirrored.right == plan.left
        assert mirrored.times_s == plan.times_s
        assert name in plan_names() and f"{name}_mirrored" in plan_names()


def test_unknown_plan_names_the_known_ones():
    with pytest.raises(KeyError, match="circle_mirrored"):
        plan_named("figure_eight")


def test_circle_drives_one_side_and_holds_the_other_at_zero():
    circle = THESIS_TEXT_PLANS["circle"]
    assert set(circle.right) == {0}
    # ramped up over 1 s, held for 8 s, brought back to 0 (Chapter 4.1.2)
    assert circle.times_s == (0.0, 1.0, 9.0, 10.0) and circle.left == (0, 1, 1, 0)


def test_accelerating_straight_rises_monotonically_on_both_sides():
    times, left, right = THESIS_TEXT_PLANS["accelerating_straight"].as_arrays()
    np.testing.assert_array_equal(left, right)
    assert (np.diff(left) > 0).all() and left[0] == 0 and left[-1] == 1


def test_steady_circle_is_a_slow_one_sided_ramp():
    times, left, right = STUDY_PLANS["steady_circle"].as_arrays()
    assert (right == 0).all() and left[-1] / times[-1] <= 1 / 20  # at most 1/20 of the peak per second


def test_mirrored_jturn_lifts_the_mirrored_tire_at_the_same_step():
    # the thesis vehicle is symmetric (hubs at y = +-8 in, G on the midline), so the mirror image of
    # a maneuver must give the mirror-image rollout: RA <-> LA, y and yaw negated
    summary = simulate([Rollout("jturn", 0.9), Rollout("jturn_mirrored", 0.9)])
    plain, mirrored = summary.iloc[0], summary.iloc[1]
    assert plain["first_liftoff_tire"] == "RA" and mirrored["first_liftoff_tire"] == "LA"
    assert plain["first_liftoff_time_s"] == mirrored["first_liftoff_time_s"] == pytest.approx(4.494)
    assert mirrored["final_x_in"] == pytest.approx(plain["final_x_in"], abs=1e-9)
    assert mirrored["final_y_in"] == pytest.approx(-plain["final_y_in"], abs=1e-9)
    assert mirrored["final_yaw_rad"] == pytest.approx(-plain["final_yaw_rad"], abs=1e-12)
    assert mirrored["lateral_accel_at_liftoff_g"] == pytest.approx(-plain["lateral_accel_at_liftoff_g"], abs=1e-12)


TOML_PLAN = """
name = "late_swerve"
description = "straight, then a right swerve"
times_s = [0.0, 0.5, 1.0, 1.5]
left    = [0.0, 1.0, 1.0, 0.5]
right   = [0.0, 1.0, 0.0, 0.5]
"""


def test_toml_plan_round_trip(tmp_path):
    path = tmp_path / "swerve.toml"
    path.write_text(TOML_PLAN)
    plan = load_plan(path)
    assert plan == Plan("late_swerve", (0.0, 0.5, 1.0, 1.5), (0.0, 1.0, 1.0, 0.5), (0.0, 1.0, 0.0, 0.5),
                        "straight, then a right swerve")


def test_csv_plan_round_trip_named_after_the_file(tmp_path):
    path = tmp_path / "my_turn.csv"
    path.write_text("# a user plan\ntimes_s,left,right\n0,0,0\n0.5,1,1\n1.0,1,0\n")
    plan = load_plan(path)
    assert plan.name == "my_turn"
    assert plan.times_s == (0.0, 0.5, 1.0) and plan.left == (0.0, 1.0, 1.0) and plan.right == (0.0, 1.0, 0.0)
    assert plan.mirrored().name == "my_turn_mirrored"


def test_peak_throttle_scales_a_user_plan(tmp_path):
    path = tmp_path / "hold.csv"
    path.write_text("times_s,left,right\n0,0,0\n0.1,1,0.5\n0.2,1,0.5\n")
    history = trajectory(Rollout(load_plan(path), 0.6), every=1)
    at_hold = history[np.isclose(history["t_s"], 0.15)].iloc[0]
    assert at_hold["throttle_left"] == pytest.approx(0.6)
    assert at_hold["throttle_right"] == pytest.approx(0.3)


@pytest.mark.parametrize("text, message", [
    ("times_s,left\n0,0\n1,1\n", "lacks right"),
    ("times_s,left,right\n0,0,0\n1,x,1\n", "left in data row 2 must be a number"),
    ("times_s,left,right\n0,0,0\n1,1,1\n1,1,1\n", "times_s must increase"),
    ("times_s,left,right\n0.5,0,0\n1,1,1\n", "times_s must start at 0"),
    ("times_s,left,right\n0,0,0\n", "at least 2 breakpoints"),
    ("times_s,left,right\n0,0,0\n1,nan,1\n", "must be finite"),
    ("times_s,left,rihgt\n0,0,0\n1,1,1\n", "unknown column 'rihgt'; expected times_s,left,right"),
    ("times_s,left,right,right\n0,0,0,0\n1,1,1,1\n", "column 'right' appears twice"),
    ("time_s,left,right\n0,0,0\n1,1,1\n", "column 'time_s' is called 'times_s'"),
])
def test_bad_csv_plans_are_rejected_naming_the_file(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as err:
        load_plan(path)
    assert "bad.csv" in str(err.value)


@pytest.mark.parametrize("text, message", [
    ("times_s = [0, 1]\nleft = [0, 1]\n", "missing right"),
    ("times_s = [0, 1]\nleft = [0, 1]\nright = [0, 'a']\n", r"right\[1\] must be a number"),
    ("times_s = [0, 1]\nleft = [0, 1]\nright = [0, 1]\nspeed = 2\n", "unknown keys"),
    ("times_s = [0, 1\n", "not valid TOML"),
    ("time_s = [0, 1]\nleft = [0, 1]\nright = [0, 1]\n", "key 'time_s' is called 'times_s'"),
])
def test_bad_toml_plans_are_rejected(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_plan(path)


def test_plan_files_need_a_known_suffix_and_to_exist(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_plan(tmp_path / "missing.toml")
    path = tmp_path / "plan.json"
    path.write_text("{}")
    with pytest.raises(ValueError, match="expected a .toml or .csv suffix"):
        load_plan(path)


def test_named_plan_durations_are_what_their_descriptions_say():
    durations = {name: plan.duration_s for name, plan in NAMED_PLANS.items()}
    assert durations == {"straight": 8.0, "jturn": 6.0, "lane_change": 8.0, "sturn_long": 11.0,
                         "circle": 10.0, "accelerating_straight": 8.0, "steady_circle": 40.0}
    assert all(math.isfinite(d) for d in durations.values())


def test_settle_phase_holds_or_zeroes_the_throttle():
    lane = plan_named("lane_change")
    held = with_settle(lane, 2.0, "hold")
    assert held.name == "lane_change" and held.duration_s == 10.0 and held.maneuver_duration_s == 8.0
    assert held.times_s[:-1] == lane.times_s and held.times_s[-1] == 10.0
    assert (held.left[-1], held.right[-1]) == (1, 1)
    zeroed = with_settle(lane, 2.0, "zero")  # lane_change ends at full throttle: a cut, then zero
    assert zeroed.times_s[-2:] == (8.0 + ZERO_CUT_S, 10.0) and zeroed.left[-2:] == (0.0, 0.0)
    check_plan(zeroed)
    # the J-turn ends at zero throttle: both settle the same way, with one breakpoint more
    jturn = plan_named("jturn")
    assert with_settle(jturn, 2.0, "hold").times_s == with_settle(jturn, 2.0, "zero").times_s == (
        *jturn.times_s, 8.0)
    assert with_settle(jturn, 0.0) is jturn
    mirrored = with_settle(jturn, 2.0).mirrored()
    assert mirrored.settle_s == 2.0 and mirrored.maneuver_duration_s == 6.0
    history = trajectory(Rollout(zeroed, 0.8), every=100)
    assert history["t_s"].iloc[-1] == pytest.approx(10.0, abs=0.1)
    after = history[history["t_s"] > 8.01]
    assert (after["throttle_left"] == 0).all() and (after["throttle_right"] == 0).all()
    history = trajectory(Rollout(held, 0.8), every=100)
    np.testing.assert_allclose(history.loc[history["t_s"] > 8.0, "throttle_left"], 0.8)


@pytest.mark.parametrize("args, message", [
    ((-1.0, "hold"), "settle_s must be"),
    ((float("nan"), "hold"), "settle_s must be"),
    ((1.0, "brake"), "settle_throttle must be one of hold, zero, got 'brake'"),
])
def test_bad_settle_phase_is_refused_naming_the_field(args, message):
    with pytest.raises(ValueError, match=message):
        with_settle(plan_named("jturn"), *args)
    with pytest.raises(ValueError, match="already has a settle phase"):
        with_settle(with_settle(plan_named("jturn"), 1.0), 1.0)
