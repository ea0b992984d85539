"""Event rules see every state a rollout produces, its last one included; tip-ups,
snapshots at each event, the most severe status, and rest after an overturn."""

import math

import numpy as np
import pandas as pd
import pytest
from numba import njit

from kernels import layout
from kernels.events import finish_summary, record_events, reset_summary
from kernels.layout import CONTROL, LANES, OUTPUT, SUMMARY, TIRES
from kernels.models import variant
from sweeper import Rollout, pack, simulate, trajectories, trajectory
from sweeper.run.simulation import summary_frame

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


# ---- tip-up, snapshots and severity on the thesis model ------------------------------------

K20 = {"tire_stiffness_lbf_per_in": 20.0}
OVERTURNS_AFTER_TIPUP = Rollout("lane_change", 1.02)
"""Lifts off at 3.380 s, its right side is all off the ground at 3.993 s, overturns at 3.999 s."""
TIPS_UP_LEFT = Rollout("jturn_mirrored", 1.05, K20)
"""Stiff tires: the left side is all off the ground at 5.545 s at under 7 deg of roll; no overturn."""
PITCHES_OVER = Rollout("jturn", 1.25, {"cg_height_above_axle_in": 14.0, "tire_stiffness_lbf_per_in": 40.0})
"""Tips up at 1.151 s (every tire off the ground), pitches over at 1.283 s, never overturns."""
SIDES = {"left": [f"normal_force_{t}_lbf" for t in TIRES[:3]],
         "right": [f"normal_force_{t}_lbf" for t in TIRES[3:]]}


CASES = {"overturns_after_tipup": OVERTURNS_AFTER_TIPUP, "tips_up_left": TIPS_UP_LEFT,
         "pitches_over": PITCHES_OVER}


@pytest.fixture(scope="module")
def every_step():
    """Every-step trajectories of the three cases, by name."""
    return dict(zip(CASES, trajectories(list(CASES.values()), every=1)))


def first_tipup_row(history):
    """Index of the first row where the three tires of a side have zero normal force, each
    having carried load in an earlier row, and that side's name; (None, None) if never."""
    for side, columns in SIDES.items():
        loads = history[columns].to_numpy()
        touched = np.maximum.accumulate(loads != 0.0, axis=0)
        touched_before = np.vstack([np.zeros((1, 3), bool), touched[:-1]])
        up = ((loads == 0.0) & touched_before).all(axis=1)
        if up.any():
            yield int(np.argmax(up)), side


def motion_at(history, row):
    """What an event snapshot holds, from the trajectory's states at ``row`` (the thesis:
    forward speed of G along the heading, in/s; wheel speeds, rpm; the acceleration of G
    toward the heading's right, g, from the Euler step to the next row)."""
    now, after = history.iloc[row], history.iloc[row + 1]
    dt_s = after["t_s"] - now["t_s"]
    yaw = now["yaw_rad"]
    xdd, ydd = (after["xd_ips"] - now["xd_ips"]) / dt_s, (after["yd_ips"] - now["yd_ips"]) / dt_s
    return {"forward_speed": math.cos(yaw) * now["xd_ips"] + math.sin(yaw) * now["yd_ips"],
            "left_wheel_speed": now["thdL_rad_per_s"] * 60.0 / (2.0 * math.pi),
            "right_wheel_speed": now["thdR_rad_per_s"] * 60.0 / (2.0 * math.pi),
            "lateral_accel": (-math.sin(yaw) * xdd + math.cos(yaw) * ydd) / (32.174 * 12.0)}


def snapshot(summary, event):
    names = layout.snapshot_fields(event)
    return dict(zip(("forward_speed", "left_wheel_speed", "right_wheel_speed", "lateral_accel"),
                    (summary[name] for name in names)))


@pytest.mark.parametrize("case, side", [("overturns_after_tipup", "right"), ("tips_up_left", "left"),
                                        ("pitches_over", "left")])
def test_tipup_is_the_first_row_with_a_whole_side_off_the_ground(every_step, case, side):
    history = every_step[case]
    summary = history.attrs["summary"]
    row, first_side = min(first_tipup_row(history))
    assert first_side == side
    assert summary["tipup_time_s"] == history["t_s"].iloc[row]
    assert summary["first_liftoff_time_s"] < summary["tipup_time_s"]
    assert not summary["overturn_time_s"] < summary["tipup_time_s"]  # NaN or later


@pytest.mark.parametrize("case, events", [
    ("overturns_after_tipup", ("liftoff", "tipup", "overturn")),
    ("tips_up_left", ("liftoff", "tipup")),
    ("pitches_over", ("liftoff", "tipup", "pitchover")),
])
def test_each_event_keeps_the_motion_at_its_first_time(every_step, case, events):
    history = every_step[case]
    summary = history.attrs["summary"]
    for event in events:
        time_column = "first_liftoff_time_s" if event == "liftoff" else f"{event}_time_s"
        row = int(np.flatnonzero(history["t_s"].to_numpy() == summary[time_column])[0])
        expected = motion_at(history, row)
        for name, value in snapshot(summary, event).items():
            assert value == pytest.approx(expected[name], rel=1e-9, abs=1e-9), (event, name)
    for event in {"tipup", "overturn", "pitchover"} - set(events):
        assert np.isnan(summary[f"{event}_time_s"]), event
        assert all(np.isnan(v) for v in snapshot(summary, event).values()), event


def test_status_is_the_most_severe_event():
    rows = simulate([TIPS_UP_LEFT, OVERTURNS_AFTER_TIPUP, PITCHES_OVER, Rollout("jturn", 1.0, K20)])
    assert rows["status"].tolist() == ["tipped_up", "overturned", "pitched_over", "lifted"]
    assert rows["tipup_time_s"].notna().tolist() == [True, True, True, False]
    assert rows["first_liftoff_time_s"].notna().all()
    assert layout.STATUS_NAMES.index("tipped_up") == 5  # appended: the older codes keep theirs


@pytest.mark.parametrize("rollout", [OVERTURNS_AFTER_TIPUP, TIPS_UP_LEFT],
                         ids=["overturns_after_tipup", "tips_up_left"])
def test_exit_at_tipup_stops_at_the_tipup_step(rollout):
    full, early = simulate([rollout, Rollout(rollout.maneuver, rollout.peak_throttle, rollout.overrides,
                                             exit_at="tipup")]).itertuples()
    assert early.tipup_time_s == full.tipup_time_s
    for name in ("first_liftoff_time_s", *layout.snapshot_fields("tipup")):
        assert getattr(early, name) == getattr(full, name), name
    # the step that found the tip-up is the last one taken
    assert early.simulated_time_s == pytest.approx(full.tipup_time_s + 0.001, abs=1e-12)
    assert early.simulated_time_s < full.simulated_time_s
    assert early.status == "tipped_up" and np.isnan(early.overturn_time_s)


def test_the_thesis_body_never_comes_to_rest_after_an_overturn():
    """Past an overturn the listing's body falls through the ground: never at rest."""
    rows = simulate([OVERTURNS_AFTER_TIPUP, LAST_STEP_OVERTURN, Rollout("jturn", 1.02),
                     Rollout("circle", 1.2), TIPS_UP_LEFT])
    assert (rows["status"].iloc[:4] == "overturned").all()
    assert rows["rest_time_s"].isna().all()
    assert rows["rest_position"].isna().all() and rows["rest_position"].dtype == "str"


# ---- the rules themselves, driven with made-up outputs (as any variant would write them) ----

DT_S = 0.001


@njit
def _record(W, dt_s):
    record_events(W, dt_s)


def run_rules(n_steps, outputs):
    """Drive the event rules of one lane block through n_steps of made-up outputs.

    ``outputs(k)`` gives {OUTPUT row: value or (LANES,) values} at step k (every tire in
    contact carrying 10 lbf, level, still, upright unless it says otherwise). Returns one
    {summary field: value} per lane, as ``finish_summary`` writes it.
    """
    W = np.zeros(layout.COMMON_ROWS * LANES)
    for l in range(LANES):
        reset_summary(W, l)
    W[CONTROL.active * LANES: (CONTROL.active + 1) * LANES] = 1.0
    W[CONTROL.overturn_rad * LANES: (CONTROL.overturn_rad + 1) * LANES] = math.pi / 2
    W[CONTROL.inv_gravity_s2_per_in * LANES: (CONTROL.inv_gravity_s2_per_in + 1) * LANES] = 1.0 / 386.088
    defaults = {**{getattr(OUTPUT, f"contact_{t}"): 1.0 for t in TIRES},
                **{getattr(OUTPUT, f"normal_force_{t}_lbf"): 10.0 for t in TIRES},
                OUTPUT.upright_cos: 1.0}
    for k in range(n_steps):
        W[CONTROL.t_s * LANES: (CONTROL.t_s + 1) * LANES] = k * DT_S
        for row, value in {**defaults, **outputs(k)}.items():
            W[row * LANES: (row + 1) * LANES] = value
        for t in TIRES:  # a tire off the ground carries nothing
            contact = W[getattr(OUTPUT, f"contact_{t}") * LANES:][:LANES]
            W[getattr(OUTPUT, f"normal_force_{t}_lbf") * LANES:][:LANES] *= contact
        _record(W, DT_S)
    out = np.empty((LANES, len(SUMMARY)))
    for l in range(LANES):
        finish_summary(W, l, out[l])
    return [dict(zip(layout.SUMMARY_FIELDS, row)) for row in out]


def test_tipup_needs_the_three_tires_of_a_side_off_at_once_each_after_touching():
    def outputs(k):
        contact = {t: np.ones(LANES) for t in TIRES}
        # lane 0: RF, RM, RA leave at steps 100, 120, 150 and stay off
        # lane 1: RM is back down from 130 to 199, so the side is first all off at 200
        # lane 2: LA never touched the ground; LF and LM leave at 100: no tip-up
        # lane 3: LF, RM and RA off: two sides, neither whole
        # lane 4: every tire leaves at 300 (airborne: both sides up)
        for lane, tire, off_from, back_at in ((0, "RF", 100, None), (0, "RM", 120, None), (0, "RA", 150, None),
                                              (1, "RF", 100, None), (1, "RM", 120, 130), (1, "RM", 200, None),
                                              (1, "RA", 150, None),
                                              (2, "LA", 0, None), (2, "LF", 100, None), (2, "LM", 100, None),
                                              (3, "LF", 100, None), (3, "RM", 100, None), (3, "RA", 100, None),
                                              *((4, t, 300, None) for t in TIRES)):
            if k >= off_from and (back_at is None or k < back_at):
                contact[tire][lane] = 0.0
        return {**{getattr(OUTPUT, f"contact_{t}"): contact[t] for t in TIRES},
                OUTPUT.forward_speed_ips: float(k),
                OUTPUT.left_wheel_speed_rad_per_s: 2.0 * math.pi / 60.0 * (k + 1),
                OUTPUT.right_wheel_speed_rad_per_s: 2.0 * math.pi / 60.0 * (k + 2),
                OUTPUT.lateral_accel_ips2: 386.088 * (k + 3)}

    summary = run_rules(400, outputs)
    times = [summary[l]["tipup_time_s"] for l in range(6)]
    assert times[:2] == [0.150, 0.200] and times[4] == 0.300
    assert np.isnan(times[2]) and np.isnan(times[3]) and np.isnan(times[5])
    tipped_up, lifted, finished = layout.STATUS.tipped_up, layout.STATUS.lifted, layout.STATUS.finished
    assert [summary[l]["status_code"] for l in range(6)] == [tipped_up, tipped_up, lifted, lifted, tipped_up,
                                                             finished]
    for l, step in ((0, 150), (1, 200), (4, 300)):
        assert [summary[l][name] for name in layout.snapshot_fields("tipup")] == pytest.approx(
            [step, step + 1, step + 2, step + 3], rel=1e-12), l
    assert [summary[0][name] for name in layout.snapshot_fields("liftoff")] == pytest.approx(
        [100, 101, 102, 103], rel=1e-12)
    assert all(np.isnan(summary[2][name]) for name in layout.snapshot_fields("tipup"))


QUIET = (0.1, 0.01)  # |v_G| in/s, |omega| rad/s: below REST_SPEED_IPS and REST_RATE_RAD_PER_S
LOUD = (50.0, 3.0)


def test_rest_after_an_overturn_begins_a_quiet_interval_held_for_the_hold_time():
    assert (layout.REST_SPEED_IPS, layout.REST_RATE_RAD_PER_S, layout.REST_HOLD_S) == (0.5, 0.05, 0.25)

    def motion(lane, k):
        """(speed, angular speed, overturned, upright cosine) of a lane at step k."""
        if lane in (0, 1, 2):  # overturned at 10, loud to 99, quiet, a bounce at 200, quiet again
            quiet = k >= 100 and k != 200
            # the position is the one when rest is declared (at 451): lane 2 turns onto its
            # wheels during the quiet interval, and every lane upright after rest, no matter
            upright = (-0.9, 0.0, 0.0 if k < 300 else 0.9)[lane] if k < 500 else 1.0
            return (*(QUIET if quiet else LOUD), k >= 10, upright)
        if lane == 3:  # quiet throughout, overturned only at 300: the interval starts there
            return (*QUIET, k >= 300, -0.9)
        if lane in (4, 5):  # quiet for 250 samples (0.249 s) or 251 (0.250 s), then loud again;
            # from step 102, where the clock's 352 * dt - 102 * dt rounds below 0.25
            return (*(QUIET if 102 <= k < (352 if lane == 4 else 353) else LOUD), k >= 10, -0.9)
        if lane == 6:  # slow, but still turning
            return (QUIET[0], LOUD[1], k >= 10, -0.9)
        return (*QUIET, False, 1.0)  # at rest but never overturned

    def outputs(k):
        rows = np.array([motion(lane, k) for lane in range(LANES)])
        return {OUTPUT.speed_sq_ips2: rows[:, 0] ** 2, OUTPUT.angular_speed_sq_rad2_per_s2: rows[:, 1] ** 2,
                OUTPUT.roll_rad: np.where(rows[:, 2] != 0.0, 2.0, 0.0), OUTPUT.upright_cos: rows[:, 3]}

    summary = run_rules(700, outputs)
    times = [summary[l]["rest_time_s"] for l in range(8)]
    assert times[:4] == [0.201, 0.201, 0.201, 0.300]
    assert np.isnan(times[4]) and times[5] == 102 * DT_S
    assert np.isnan(times[6]) and np.isnan(times[7])
    codes = [summary[l]["rest_position_code"] for l in range(8)]
    assert codes[:4] == [layout.REST_POSITION.roof, layout.REST_POSITION.side, layout.REST_POSITION.wheels,
                         layout.REST_POSITION.roof]
    assert np.isnan(codes[4]) and np.isnan(codes[6]) and np.isnan(codes[7])
    assert summary[0]["status_code"] == layout.STATUS.overturned
    assert summary[0]["overturn_time_s"] == 0.010


def test_rest_position_becomes_a_text_column_like_status():
    """The summary frame names rest positions (missing where the vehicle never came to rest)."""
    packed = pack([Rollout("jturn", 0.9)] * 4, DT_S)
    names = variant(packed.model).result_names
    raw = np.zeros((4, len(names)))
    raw[:, names.index("rest_position_code")] = [np.nan, 0, 1, 2]
    frame = summary_frame(raw, packed, DT_S)
    assert frame["rest_position"].dtype == "str"
    assert pd.isna(frame["rest_position"].iloc[0])
    assert frame["rest_position"].iloc[1:].tolist() == ["wheels", "side", "roof"]
    assert "rest_position_code" not in frame.columns and "rest_time_s" in frame.columns
