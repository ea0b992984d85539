"""Event rules on a lane's state and the outputs its derivative computed there.

Shared by every variant (they read only ``layout.OUTPUT`` rows): a tire lifts off when
it leaves the ground after having touched it; the vehicle overturns when |roll|
passes the lane's overturn angle and pitches over when |pitch| passes 90 deg. Times
are first times, s; ``NOT_YET`` (-1) until then. Extremes and minimum loads are kept
up to an overturn, past which the thesis's body falls through the ground.
"""

import math

from numba import njit

from .flags import EXACT, FAST
from .layout import (
    CONTROL,
    EXIT,
    LANES,
    NO_LOAD_YET,
    NOT_YET,
    OUTPUT,
    PITCHOVER_RAD,
    STATUS,
    SUMMARY,
    TOUCHED,
)

_RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
_RAD_TO_DEG = 180.0 / math.pi


@njit(inline="always", **FAST)
def _tire_events(W, l, j, t, active, before_overturn):
    """Lift-off time and minimum load of tire j; True while it is lifting off.

    A tire counts as lifting only once it has touched the ground (on a ramp the level
    start can leave a tire in the air at t = 0: that is not a lift-off).
    """
    in_contact = W[(OUTPUT.contact_LF + j) * LANES + l] != 0.0
    touched = W[(TOUCHED.LF + j) * LANES + l]
    lifting = (not in_contact) & (touched != 0.0)
    lift_t = W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l]
    W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l] = t if active & lifting & (lift_t < 0.0) else lift_t
    W[(TOUCHED.LF + j) * LANES + l] = 1.0 if active & in_contact else touched
    load = W[(OUTPUT.normal_force_LF_lbf + j) * LANES + l]
    min_load = W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l]
    W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l] = (
        load if active & before_overturn & (load < min_load) else min_load)
    return lifting


@njit(inline="always", **FAST)
def _record_lane(W, l, dt_s):
    active = W[CONTROL.active * LANES + l] != 0.0
    t = W[CONTROL.t_s * LANES + l]
    overturn_t = W[SUMMARY.overturn_time_s * LANES + l]
    before_overturn = overturn_t < 0.0
    # ties go to the first in the listing's order LF, LM, LA, RF, RM, RA
    first_lifting = -1.0
    for j in range(6):
        lifting = _tire_events(W, l, j, t, active, before_overturn)
        first_lifting = j if lifting & (first_lifting < 0.0) else first_lifting

    roll = W[OUTPUT.roll_rad * LANES + l]
    pitch = W[OUTPUT.pitch_rad * LANES + l]
    roll_deg = roll * _RAD_TO_DEG
    pitch_deg = pitch * _RAD_TO_DEG
    max_roll = W[SUMMARY.max_abs_roll_deg * LANES + l]
    max_pitch = W[SUMMARY.max_abs_pitch_deg * LANES + l]
    keep = active & before_overturn
    W[SUMMARY.max_abs_roll_deg * LANES + l] = abs(roll_deg) if keep & (abs(roll_deg) > max_roll) else max_roll
    W[SUMMARY.max_abs_pitch_deg * LANES + l] = (abs(pitch_deg) if keep & (abs(pitch_deg) > max_pitch)
                                                else max_pitch)

    lift_t = W[SUMMARY.first_liftoff_time_s * LANES + l]
    first = active & (first_lifting >= 0.0) & (lift_t < 0.0)
    tire = W[SUMMARY.first_liftoff_tire_index * LANES + l]
    v_fwd = W[SUMMARY.forward_speed_at_liftoff_ips * LANES + l]
    n_left = W[SUMMARY.left_wheel_speed_at_liftoff_rpm * LANES + l]
    n_right = W[SUMMARY.right_wheel_speed_at_liftoff_rpm * LANES + l]
    a_lat = W[SUMMARY.lateral_accel_at_liftoff_g * LANES + l]
    roll_at = W[SUMMARY.roll_at_liftoff_deg * LANES + l]
    inv_gravity = W[CONTROL.inv_gravity_s2_per_in * LANES + l]
    W[SUMMARY.first_liftoff_time_s * LANES + l] = t if first else lift_t
    W[SUMMARY.first_liftoff_tire_index * LANES + l] = first_lifting if first else tire
    W[SUMMARY.forward_speed_at_liftoff_ips * LANES + l] = W[OUTPUT.forward_speed_ips * LANES + l] if first else v_fwd
    W[SUMMARY.left_wheel_speed_at_liftoff_rpm * LANES + l] = (
        W[OUTPUT.left_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM if first else n_left)
    W[SUMMARY.right_wheel_speed_at_liftoff_rpm * LANES + l] = (
        W[OUTPUT.right_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM if first else n_right)
    W[SUMMARY.lateral_accel_at_liftoff_g * LANES + l] = (
        W[OUTPUT.lateral_accel_ips2 * LANES + l] * inv_gravity if first else a_lat)
    W[SUMMARY.roll_at_liftoff_deg * LANES + l] = roll_deg if first else roll_at

    threshold_rad = W[CONTROL.overturn_rad * LANES + l]
    W[SUMMARY.overturn_time_s * LANES + l] = (
        t if active & (abs(roll) > threshold_rad) & (overturn_t < 0.0) else overturn_t)
    pitch_t = W[SUMMARY.pitchover_time_s * LANES + l]
    W[SUMMARY.pitchover_time_s * LANES + l] = (
        t if active & (abs(pitch) > PITCHOVER_RAD) & (pitch_t < 0.0) else pitch_t)
    # the step's distance, added when the step commits
    W[CONTROL.step_distance_in * LANES + l] = W[OUTPUT.ground_speed_ips * LANES + l] * dt_s


@njit(inline="always", **FAST)
def record_events(W, dt_s):
    """Update every lane's event summary from its state at its clock and the outputs
    the derivative computed there."""
    for l in range(LANES):
        _record_lane(W, l, dt_s)


@njit(inline="always", **FAST)
def event_stops(W, l):
    """True if lane l's exit mode names an event that has happened."""
    mode = W[CONTROL.exit_mode * LANES + l]
    return (((mode == EXIT.liftoff) & (W[SUMMARY.first_liftoff_time_s * LANES + l] >= 0.0))
            | ((mode == EXIT.overturn) & (W[SUMMARY.overturn_time_s * LANES + l] >= 0.0))
            | ((mode == EXIT.pitchover) & (W[SUMMARY.pitchover_time_s * LANES + l] >= 0.0)))


@njit(**EXACT)
def reset_summary(W, l):
    """Lane l's summary before its first step."""
    for row in SUMMARY:
        W[row * LANES + l] = 0.0
    W[SUMMARY.status_code * LANES + l] = STATUS.finished
    for row in (SUMMARY.first_liftoff_time_s, SUMMARY.overturn_time_s, SUMMARY.pitchover_time_s,
                SUMMARY.first_liftoff_tire_index):
        W[row * LANES + l] = NOT_YET
    for j in range(6):
        W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l] = NOT_YET
        W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l] = NO_LOAD_YET


@njit(**EXACT)
def finish_summary(W, l, out_row):
    """Classify lane l's run (the most severe status) and copy its summary into the
    first ``len(SUMMARY)`` entries of out_row; events that did not happen are NaN."""
    for k in range(len(SUMMARY)):
        out_row[k] = W[(SUMMARY[0] + k) * LANES + l]
    col = SUMMARY[0]
    lifted = out_row[SUMMARY.first_liftoff_time_s - col] >= 0.0
    if W[CONTROL.diverged * LANES + l] != 0.0:
        status = STATUS.diverged
    elif out_row[SUMMARY.overturn_time_s - col] >= 0.0:
        status = STATUS.overturned
    elif out_row[SUMMARY.pitchover_time_s - col] >= 0.0:
        status = STATUS.pitched_over
    elif lifted:
        status = STATUS.lifted
    else:
        status = STATUS.finished
    out_row[SUMMARY.status_code - col] = status
    for row in (SUMMARY.overturn_time_s, SUMMARY.pitchover_time_s):
        if out_row[row - col] < 0.0:
            out_row[row - col] = math.nan
    if not lifted:
        for row in (SUMMARY.first_liftoff_time_s, SUMMARY.first_liftoff_tire_index,
                    SUMMARY.forward_speed_at_liftoff_ips, SUMMARY.left_wheel_speed_at_liftoff_rpm,
                    SUMMARY.right_wheel_speed_at_liftoff_rpm, SUMMARY.lateral_accel_at_liftoff_g,
                    SUMMARY.roll_at_liftoff_deg):
            out_row[row - col] = math.nan
    for j in range(6):
        if out_row[SUMMARY.liftoff_time_LF_s - col + j] < 0.0:
            out_row[SUMMARY.liftoff_time_LF_s - col + j] = math.nan
        if out_row[SUMMARY.min_normal_force_LF_lbf - col + j] == NO_LOAD_YET:
            out_row[SUMMARY.min_normal_force_LF_lbf - col + j] = math.nan
