"""Event rules on a lane's state and the outputs its derivative computed there.

Shared by every variant (they read only ``layout.OUTPUT`` rows): a tire lifts off when
it leaves the ground after having touched it; the vehicle tips up when the three tires
of one side are lifting off at once (each off the ground after touching it); it
overturns when |roll| passes the lane's overturn angle and pitches over when |pitch|
passes 90 deg. Times are first times, s; ``NOT_YET`` (-1) until then. At each event's
first time the summary keeps a snapshot of the motion (forward speed, wheel speeds,
lateral acceleration). After an overturn the vehicle is at rest once its speed and
angular speed have stayed below ``REST_SPEED_IPS`` and ``REST_RATE_RAD_PER_S`` for
``REST_HOLD_S``; the summary keeps when that quiet interval began and how the vehicle
lies (``REST_POSITIONS``). Extremes and minimum loads are kept up to an overturn, past
which the thesis's body falls through the ground (so it never comes to rest).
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
    REST_HOLD_S,
    REST_POSITION,
    REST_RATE_RAD_PER_S,
    REST_SPEED_IPS,
    REST_UPRIGHT_COS,
    STATUS,
    SUMMARY,
    TOUCHED,
    snapshot_fields,
)
from .select import kept, select

_RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
_RAD_TO_DEG = 180.0 / math.pi

_EVENT_TIMES = (SUMMARY.first_liftoff_time_s, SUMMARY.tipup_time_s, SUMMARY.overturn_time_s,
                SUMMARY.pitchover_time_s)
_SNAPSHOTS = (SUMMARY.forward_speed_at_liftoff_ips, SUMMARY.forward_speed_at_tipup_ips,
              SUMMARY.forward_speed_at_overturn_ips, SUMMARY.forward_speed_at_pitchover_ips)
"""Each event's time row and the first of its snapshot rows (``layout.snapshot_fields``)."""
_SNAPSHOT_ROWS = len(snapshot_fields("event"))
_WHEELS = float(REST_POSITION.wheels)
_SIDE = float(REST_POSITION.side)
_ROOF = float(REST_POSITION.roof)


@njit(inline="always", **FAST)
def _lifting(W, l, j):
    """True while tire j is lifting off: off the ground after having touched it.

    A tire counts as lifting only once it has touched the ground (on a ramp the level
    start can leave a tire in the air at t = 0: that is not a lift-off).
    """
    return (W[(OUTPUT.contact_LF + j) * LANES + l] == 0.0) & (W[(TOUCHED.LF + j) * LANES + l] != 0.0)


@njit(inline="always", **FAST)
def _tire_events(W, l, j, t, active, before_overturn):
    """Lift-off time and minimum load of tire j, and whether it has touched the ground
    (``_lifting`` reads the same after this as before)."""
    in_contact = W[(OUTPUT.contact_LF + j) * LANES + l] != 0.0
    touched = W[(TOUCHED.LF + j) * LANES + l]
    lifting = _lifting(W, l, j)
    lift_t = W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l]
    # the same values as select(condition, new, old) (times are never -0.0, touched is 0
    # or 1, a minimum load at most NO_LOAD_YET), written so that no time or flag stores
    # back the value it read (see select.kept)
    W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l] = select(active & lifting & (lift_t < 0.0), t, kept(lift_t))
    W[(TOUCHED.LF + j) * LANES + l] = select((active & in_contact) | (touched != 0.0), 1.0, 0.0)
    load = W[(OUTPUT.normal_force_LF_lbf + j) * LANES + l]
    min_load = W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l]
    candidate = select(active & before_overturn, load, NO_LOAD_YET)
    W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l] = select(candidate < min_load, candidate, min_load)


@njit(inline="always", **FAST)
def _first_lifting_and_tipping(W, l):
    """The first tire lifting off in the listing's order LF, LM, LA, RF, RM, RA (-1.0
    if none) and whether the three tires of one side are lifting at once."""
    first_lifting = -1.0
    tipping = False
    # a loop per side with its own accumulator: one six-tire loop updating both sides'
    # accumulators, masked by tire index, doubled the time of the event rules
    for side in range(2):
        side_up = True
        for j in range(3 * side, 3 * side + 3):
            lifting = _lifting(W, l, j)
            first_lifting = select(lifting & (first_lifting < 0.0), j, first_lifting)
            side_up &= lifting
        tipping |= side_up
    return first_lifting, tipping


@njit(inline="always", **FAST)
def _happenings(W, l, first_lifting, tipping):
    """Whether each event's condition holds now in lane l (an active lane): lift-off,
    tip-up, overturn, pitch-over."""
    active = W[CONTROL.active * LANES + l] != 0.0
    return (active & (first_lifting >= 0.0), active & tipping,
            active & (abs(W[OUTPUT.roll_rad * LANES + l]) > W[CONTROL.overturn_rad * LANES + l]),
            active & (abs(W[OUTPUT.pitch_rad * LANES + l]) > PITCHOVER_RAD))


@njit(inline="always", **FAST)
def _is_first(W, l, time_row, happening):
    """True if an event whose time is in ``time_row`` happens now for the first time."""
    return happening & (W[time_row * LANES + l] < 0.0)


@njit(inline="always", **FAST)
def _first_time(W, l, time_row, snapshot_row, happening, t, forward_ips, left_rpm, right_rpm,
                lateral_g):
    """Record an event's first time (s) in ``time_row`` and the motion then in the four
    rows from ``snapshot_row`` (``layout.snapshot_fields``: forward speed in/s, left and
    right wheel speeds rpm, lateral acceleration g); True at that first time."""
    first = _is_first(W, l, time_row, happening)
    W[time_row * LANES + l] = select(first, t, W[time_row * LANES + l])
    at = snapshot_row * LANES + l
    W[at] = select(first, forward_ips, W[at])
    W[at + LANES] = select(first, left_rpm, W[at + LANES])
    W[at + 2 * LANES] = select(first, right_rpm, W[at + 2 * LANES])
    W[at + 3 * LANES] = select(first, lateral_g, W[at + 3 * LANES])
    return first


@njit(inline="always", **FAST)
def _record_rest(W, l, t, active, overturned, dt_s):
    """After an overturn: the running quiet interval (both speeds below their rest limits)
    and, once it has lasted ``REST_HOLD_S``, the rest time (its start, s) and position."""
    quiet = (active & overturned
             & (W[OUTPUT.speed_sq_ips2 * LANES + l] < REST_SPEED_IPS * REST_SPEED_IPS)
             & (W[OUTPUT.angular_speed_sq_rad2_per_s2 * LANES + l] < REST_RATE_RAD_PER_S * REST_RATE_RAD_PER_S))
    since = W[CONTROL.quiet_since_s * LANES + l]
    # times and codes are never -0.0: kept (select.kept) changes none of them
    since = select(quiet & (since < 0.0), t, kept(since))
    since = select(active & (not quiet), NOT_YET, since)
    W[CONTROL.quiet_since_s * LANES + l] = since
    # half a step of slack: t - since is a whole number of steps, up to rounding
    rest_t = W[SUMMARY.rest_time_s * LANES + l]
    at_rest = quiet & (t - since > REST_HOLD_S - 0.5 * dt_s) & (rest_t < 0.0)
    W[SUMMARY.rest_time_s * LANES + l] = select(at_rest, since, kept(rest_t))
    upright = W[OUTPUT.upright_cos * LANES + l]
    position = _SIDE
    position = select(upright > REST_UPRIGHT_COS, _WHEELS, position)
    position = select(upright < -REST_UPRIGHT_COS, _ROOF, position)
    code = W[SUMMARY.rest_position_code * LANES + l]
    W[SUMMARY.rest_position_code * LANES + l] = select(at_rest, position, kept(code))


@njit(inline="always", **FAST)
def _keep_largest(W, at, keep, value):
    """W[at] = value where ``keep`` and value is larger, for a maximum of values >= 0
    starting at 0: the same as select(keep & (value > W[at]), value, W[at]), written so
    that it does not store back the value it read (see select.kept)."""
    candidate = select(keep, value, -1.0)
    largest = W[at]
    W[at] = select(candidate > largest, candidate, largest)


@njit(inline="always", **FAST)
def _record_lane(W, l, dt_s):
    """Every event rule of lane l but the events' first times (``_record_first_times``);
    True if some event happens for the first time now."""
    active = W[CONTROL.active * LANES + l] != 0.0
    t = W[CONTROL.t_s * LANES + l]
    overturn_t = W[SUMMARY.overturn_time_s * LANES + l]
    before_overturn = overturn_t < 0.0
    for j in range(6):
        _tire_events(W, l, j, t, active, before_overturn)
    first_lifting, tipping = _first_lifting_and_tipping(W, l)

    roll_deg = W[OUTPUT.roll_rad * LANES + l] * _RAD_TO_DEG
    pitch_deg = W[OUTPUT.pitch_rad * LANES + l] * _RAD_TO_DEG
    keep = active & before_overturn
    left_rpm = W[OUTPUT.left_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM
    right_rpm = W[OUTPUT.right_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM
    _keep_largest(W, SUMMARY.max_abs_roll_deg * LANES + l, keep, abs(roll_deg))
    _keep_largest(W, SUMMARY.max_abs_pitch_deg * LANES + l, keep, abs(pitch_deg))
    _keep_largest(W, SUMMARY.max_left_wheel_speed_rpm * LANES + l, keep, abs(left_rpm))
    _keep_largest(W, SUMMARY.max_right_wheel_speed_rpm * LANES + l, keep, abs(right_rpm))
    lifting_off, tipping_up, overturning, pitching_over = _happenings(W, l, first_lifting, tipping)
    first_overturn = _is_first(W, l, SUMMARY.overturn_time_s, overturning)
    _record_rest(W, l, t, active, (not before_overturn) | first_overturn, dt_s)
    # the step's distance, added when the step commits
    W[CONTROL.step_distance_in * LANES + l] = W[OUTPUT.ground_speed_ips * LANES + l] * dt_s
    return (_is_first(W, l, SUMMARY.first_liftoff_time_s, lifting_off)
            | _is_first(W, l, SUMMARY.tipup_time_s, tipping_up) | first_overturn
            | _is_first(W, l, SUMMARY.pitchover_time_s, pitching_over))


@njit(inline="always", **FAST)
def _record_first_times(W, l):
    """The first times of lane l's events happening now, and the motion then (after
    ``_record_lane``, whose updates leave every condition read here as it was)."""
    t = W[CONTROL.t_s * LANES + l]
    first_lifting, tipping = _first_lifting_and_tipping(W, l)
    lifting_off, tipping_up, overturning, pitching_over = _happenings(W, l, first_lifting, tipping)
    forward = W[OUTPUT.forward_speed_ips * LANES + l]
    left_rpm = W[OUTPUT.left_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM
    right_rpm = W[OUTPUT.right_wheel_speed_rad_per_s * LANES + l] * _RAD_S_TO_RPM
    lateral_g = W[OUTPUT.lateral_accel_ips2 * LANES + l] * W[CONTROL.inv_gravity_s2_per_in * LANES + l]
    first = _first_time(W, l, SUMMARY.first_liftoff_time_s, SUMMARY.forward_speed_at_liftoff_ips,
                        lifting_off, t, forward, left_rpm, right_rpm, lateral_g)
    tire = W[SUMMARY.first_liftoff_tire_index * LANES + l]
    W[SUMMARY.first_liftoff_tire_index * LANES + l] = select(first, first_lifting, tire)
    roll_at = W[SUMMARY.roll_at_liftoff_deg * LANES + l]
    W[SUMMARY.roll_at_liftoff_deg * LANES + l] = select(first, W[OUTPUT.roll_rad * LANES + l] * _RAD_TO_DEG,
                                                        roll_at)
    _first_time(W, l, SUMMARY.tipup_time_s, SUMMARY.forward_speed_at_tipup_ips, tipping_up, t, forward,
                left_rpm, right_rpm, lateral_g)
    _first_time(W, l, SUMMARY.overturn_time_s, SUMMARY.forward_speed_at_overturn_ips, overturning, t,
                forward, left_rpm, right_rpm, lateral_g)
    _first_time(W, l, SUMMARY.pitchover_time_s, SUMMARY.forward_speed_at_pitchover_ips, pitching_over, t,
                forward, left_rpm, right_rpm, lateral_g)


@njit(**FAST)  # called, not inlined: Numba copies an inlined function's whole IR at each call
def record_events(W, dt_s):
    """Update every lane's event summary from its state at its clock and the outputs
    the derivative computed there."""
    first = False
    for l in range(LANES):
        first |= _record_lane(W, l, dt_s)
    # the first times in their own loop, only in a step where some lane's event first
    # happens: selections storing back what they read, several under one condition,
    # compile to masked stores (vmaskmovpd on AVX2, slow on AMD's cores)
    if first:
        for l in range(LANES):
            _record_first_times(W, l)


@njit(inline="always", **FAST)
def event_stops(W, l):
    """True if lane l's exit mode names an event that has happened."""
    mode = W[CONTROL.exit_mode * LANES + l]
    return (((mode == EXIT.liftoff) & (W[SUMMARY.first_liftoff_time_s * LANES + l] >= 0.0))
            | ((mode == EXIT.overturn) & (W[SUMMARY.overturn_time_s * LANES + l] >= 0.0))
            | ((mode == EXIT.pitchover) & (W[SUMMARY.pitchover_time_s * LANES + l] >= 0.0))
            | ((mode == EXIT.tipup) & (W[SUMMARY.tipup_time_s * LANES + l] >= 0.0)))


@njit(**EXACT)
def reset_summary(W, l):
    """Lane l's summary, and the event rules' own state, before its first step."""
    for row in SUMMARY:
        W[row * LANES + l] = 0.0
    W[SUMMARY.status_code * LANES + l] = STATUS.finished
    for row in (*_EVENT_TIMES, SUMMARY.first_liftoff_tire_index, SUMMARY.rest_time_s):
        W[row * LANES + l] = NOT_YET
    for j in range(6):
        W[(SUMMARY.liftoff_time_LF_s + j) * LANES + l] = NOT_YET
        W[(SUMMARY.min_normal_force_LF_lbf + j) * LANES + l] = NO_LOAD_YET
    W[CONTROL.quiet_since_s * LANES + l] = NOT_YET


@njit(**EXACT)
def finish_summary(W, l, out_row):
    """Classify lane l's run (the most severe status) and copy its summary into the
    first ``len(SUMMARY)`` entries of out_row; events that did not happen are NaN, and
    so are their snapshots."""
    for k in range(len(SUMMARY)):
        out_row[k] = W[(SUMMARY[0] + k) * LANES + l]
    col = SUMMARY[0]
    lifted = out_row[SUMMARY.first_liftoff_time_s - col] >= 0.0
    # severity, most severe first: not the order of the codes, which only ever grow
    if W[CONTROL.diverged * LANES + l] != 0.0:
        status = STATUS.diverged
    elif out_row[SUMMARY.overturn_time_s - col] >= 0.0:
        status = STATUS.overturned
    elif out_row[SUMMARY.pitchover_time_s - col] >= 0.0:
        status = STATUS.pitched_over
    elif out_row[SUMMARY.tipup_time_s - col] >= 0.0:
        status = STATUS.tipped_up
    elif lifted:
        status = STATUS.lifted
    else:
        status = STATUS.finished
    out_row[SUMMARY.status_code - col] = status
    for e in range(len(_EVENT_TIMES)):
        if out_row[_EVENT_TIMES[e] - col] < 0.0:
            out_row[_EVENT_TIMES[e] - col] = math.nan
            for k in range(_SNAPSHOT_ROWS):
                out_row[_SNAPSHOTS[e] - col + k] = math.nan
    if not lifted:
        out_row[SUMMARY.first_liftoff_tire_index - col] = math.nan
        out_row[SUMMARY.roll_at_liftoff_deg - col] = math.nan
    if out_row[SUMMARY.rest_time_s - col] < 0.0:
        out_row[SUMMARY.rest_time_s - col] = math.nan
        out_row[SUMMARY.rest_position_code - col] = math.nan
    for j in range(6):
        if out_row[SUMMARY.liftoff_time_LF_s - col + j] < 0.0:
            out_row[SUMMARY.liftoff_time_LF_s - col + j] = math.nan
        if out_row[SUMMARY.min_normal_force_LF_lbf - col + j] == NO_LOAD_YET:
            out_row[SUMMARY.min_normal_force_LF_lbf - col + j] = math.nan
