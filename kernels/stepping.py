"""Explicit-Euler stepping of a batch of vehicles in lane blocks (listing ``sixwh_main03.m``).

Each vehicle has its own parameter row, throttle plan and peak throttle. A block of
``LANES`` lanes steps through one work array, each lane on its own clock. A lane stops
when its plan ends, when its state turns non-finite, or at the event its exit mode
names; its summary is then written out and the lane takes the next vehicle of its
chunk, so early exits free work instead of idling. Lanes without a vehicle hold a
stopped copy of one, so every vehicle is computed by the same instructions wherever
it sits in the batch: results do not depend on position, batch size or threads.
"""

import math

import numpy as np
from numba import njit, prange

from .body import derivative_block
from .layout import (
    BLOCK_SIZE, C_ACTIVE, C_EXIT_MODE, C_N_STEPS, C_OVERTURN_RAD, C_STEP, C_T, C_TOUCHED,
    D_GC_OVER_JL, D_GC_OVER_JR, D_GC_OVER_JXX, D_GC_OVER_JYY, D_GC_OVER_JZZ, D_INV_MASS,
    D_INV_VSAT_LAT, D_INV_VSAT_RR, D_INV_VSAT_TRAC, D_INV_WMAX, D_TAN_SLOPE, EXIT_AT_LIFTOFF,
    EXIT_AT_OVERTURN, GC_LBM_IN_PER_LBF_S2, K_CONTACT, K_FWD_SPEED, K_LAT_ACC, K_LOAD, K_TC_L,
    K_TC_R, K_TM_L, K_TM_R, LANES, N_PARAMS, N_RESULTS, N_ROWS, N_STATES, P_CG, P_GRAVITY, P_JL,
    P_JR, P_JXX, P_JYY, P_JZZ, P_MASS, P_NMAX, P_RADIUS, P_SLOPE, P_STIFF, P_VSAT_LAT, P_VSAT_RR,
    P_VSAT_TRAC, R_DISTANCE, R_FINAL, R_FIRST, R_LIFT_ALAT, R_LIFT_NL, R_LIFT_NR, R_LIFT_ROLL,
    R_LIFT_T, R_LIFT_TIRE, R_LIFT_VFWD, R_MAX_PITCH, R_MAX_ROLL, R_OVERTURN_T, R_STATUS, R_STEPS,
    R_TIRE_LIFT_T, R_TIRE_MIN_LOAD, STATUS_DIVERGED, STATUS_FINISHED, STATUS_LIFTED,
    STATUS_OVERTURNED, Y, YD,
)
from .throttle import advance_segments, load_segment

_RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
_RAD_TO_DEG = 180.0 / math.pi


@njit(error_model="numpy", fastmath={"contract"})
def steps_for(t_end_s, dt_s):
    """Number of Euler steps over 0:dt:t_end (the listing's time vector), as Octave counts it."""
    return int(math.floor(t_end_s / dt_s * (1.0 + 4.0 * 2.220446049250313e-16))) + 1


@njit(error_model="numpy", fastmath={"contract"})
def _init_lane(W, l, v, segment, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
               exit_mode, dt_s, overturn_roll_deg, active):
    """Put vehicle v in lane l: parameters, derived constants, initial state, empty summary."""
    for row in range(N_ROWS):
        W[row * LANES + l] = 0.0
    for p in range(N_PARAMS):
        W[p * LANES + l] = params[v, p]
    W[D_GC_OVER_JXX * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JXX])
    W[D_GC_OVER_JYY * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JYY])
    W[D_GC_OVER_JZZ * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JZZ])
    W[D_INV_WMAX * LANES + l] = 1.0 / (params[v, P_NMAX] * 2.0 * math.pi / 60.0)
    W[D_GC_OVER_JL * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[v, P_JL]
    W[D_GC_OVER_JR * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[v, P_JR]
    W[D_INV_MASS * LANES + l] = 1.0 / params[v, P_MASS]
    W[D_INV_VSAT_TRAC * LANES + l] = 1.0 / params[v, P_VSAT_TRAC]
    W[D_INV_VSAT_LAT * LANES + l] = 1.0 / params[v, P_VSAT_LAT]
    W[D_INV_VSAT_RR * LANES + l] = 1.0 / params[v, P_VSAT_RR]
    # Octave's tand(x) is tan(x/180 * pi)
    W[D_TAN_SLOPE * LANES + l] = math.tan(params[v, P_SLOPE] / 180.0 * math.pi)
    segment[l] = 0
    load_segment(W, l, plan_times_s[v], plan_left[v], plan_right[v], 0, peak[v])

    # static ride height of the listing: every tire sunk by m/(6k), level, at rest
    z_design = -params[v, P_RADIUS] + params[v, P_MASS] / (6.0 * params[v, P_STIFF])
    W[(Y + 0) * LANES + l] = 0.0 + params[v, P_CG]
    W[(Y + 1) * LANES + l] = 0.0 + params[v, P_CG + 1]
    W[(Y + 2) * LANES + l] = z_design + params[v, P_CG + 2]

    W[C_ACTIVE * LANES + l] = 1.0 if active else 0.0
    W[C_N_STEPS * LANES + l] = steps_for(plan_times_s[v, plan_rows[v] - 1], dt_s)
    W[C_EXIT_MODE * LANES + l] = exit_mode[v]
    W[C_OVERTURN_RAD * LANES + l] = overturn_roll_deg / _RAD_TO_DEG
    W[R_STATUS * LANES + l] = STATUS_FINISHED
    for row in (R_LIFT_T, R_LIFT_TIRE, R_LIFT_VFWD, R_LIFT_NL, R_LIFT_NR, R_LIFT_ALAT,
                R_LIFT_ROLL, R_OVERTURN_T):
        W[row * LANES + l] = np.nan
    for j in range(6):
        W[(R_TIRE_LIFT_T + j) * LANES + l] = np.nan
        W[(R_TIRE_MIN_LOAD + j) * LANES + l] = np.inf


# In the lane loops below every load is unconditional and conditions combine with & and |
# (no short-circuit): a load under a branch stops LLVM from vectorizing the loop. Helpers
# are few and inlined by Numba; the per-tire and per-state code is written out by hand
# because an inner loop would keep LLVM from vectorizing the lane loop.


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _tire_events(W, l, j, t, active, before_overturn):
    """Lift-off time and minimum normal force of tire j; True if it is lifting off now.

    A tire lifts off when it is off the ground having touched it (on a ramp the level
    start can leave a tire in the air at t = 0: that is not a lift-off). The minimum
    load is kept up to the overturn, after which the listing's body falls through the
    ground.
    """
    in_contact = W[(K_CONTACT + j) * LANES + l] != 0.0
    touched = W[(C_TOUCHED + j) * LANES + l]
    lifting = (not in_contact) & (touched != 0.0)
    lift_t = W[(R_TIRE_LIFT_T + j) * LANES + l]
    W[(R_TIRE_LIFT_T + j) * LANES + l] = t if active & lifting & (lift_t != lift_t) else lift_t
    W[(C_TOUCHED + j) * LANES + l] = 1.0 if active & in_contact else touched
    load = W[(K_LOAD + j) * LANES + l]
    min_load = W[(R_TIRE_MIN_LOAD + j) * LANES + l]
    W[(R_TIRE_MIN_LOAD + j) * LANES + l] = (load if active & before_overturn & (load < min_load)
                                            else min_load)
    return lifting


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _record_events(W, l, t, active):
    """Update lane l's event summaries from the state at t (s) and its derivative."""
    overturn_t = W[R_OVERTURN_T * LANES + l]
    before_overturn = overturn_t != overturn_t
    off0 = _tire_events(W, l, 0, t, active, before_overturn)
    off1 = _tire_events(W, l, 1, t, active, before_overturn)
    off2 = _tire_events(W, l, 2, t, active, before_overturn)
    off3 = _tire_events(W, l, 3, t, active, before_overturn)
    off4 = _tire_events(W, l, 4, t, active, before_overturn)
    off5 = _tire_events(W, l, 5, t, active, before_overturn)
    # ties go to the first in the listing's order LF, LM, LA, RF, RM, RA
    first_lifting = (0.0 if off0 else 1.0 if off1 else 2.0 if off2 else 3.0 if off3
                     else 4.0 if off4 else 5.0 if off5 else -1.0)

    roll = W[(Y + 3) * LANES + l]
    roll_deg = roll * _RAD_TO_DEG
    pitch_deg = W[(Y + 4) * LANES + l] * _RAD_TO_DEG
    max_roll = W[R_MAX_ROLL * LANES + l]
    max_pitch = W[R_MAX_PITCH * LANES + l]
    keep = active & before_overturn
    W[R_MAX_ROLL * LANES + l] = abs(roll_deg) if keep & (abs(roll_deg) > max_roll) else max_roll
    W[R_MAX_PITCH * LANES + l] = (abs(pitch_deg) if keep & (abs(pitch_deg) > max_pitch)
                                  else max_pitch)

    lift_t = W[R_LIFT_T * LANES + l]
    first = active & (first_lifting >= 0.0) & (lift_t != lift_t)
    tire = W[R_LIFT_TIRE * LANES + l]
    v_fwd = W[R_LIFT_VFWD * LANES + l]
    n_left = W[R_LIFT_NL * LANES + l]
    n_right = W[R_LIFT_NR * LANES + l]
    a_lat = W[R_LIFT_ALAT * LANES + l]
    roll_at = W[R_LIFT_ROLL * LANES + l]
    W[R_LIFT_T * LANES + l] = t if first else lift_t
    W[R_LIFT_TIRE * LANES + l] = first_lifting if first else tire
    W[R_LIFT_VFWD * LANES + l] = W[K_FWD_SPEED * LANES + l] if first else v_fwd
    W[R_LIFT_NL * LANES + l] = W[(Y + 14) * LANES + l] * _RAD_S_TO_RPM if first else n_left
    W[R_LIFT_NR * LANES + l] = W[(Y + 15) * LANES + l] * _RAD_S_TO_RPM if first else n_right
    W[R_LIFT_ALAT * LANES + l] = (W[K_LAT_ACC * LANES + l] / W[P_GRAVITY * LANES + l] if first
                                  else a_lat)
    W[R_LIFT_ROLL * LANES + l] = roll_deg if first else roll_at

    threshold_rad = W[C_OVERTURN_RAD * LANES + l]
    W[R_OVERTURN_T * LANES + l] = (t if active & (abs(roll) > threshold_rad) & (overturn_t != overturn_t)
                                   else overturn_t)


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _update_lane(W, l, dt_s):
    """Events at the lane's clock, the Euler update y += yd*dt, the clock, the stopping rules."""
    active = W[C_ACTIVE * LANES + l] != 0.0
    t = W[C_T * LANES + l]
    _record_events(W, l, t, active)

    xd = W[(Y + 8) * LANES + l]
    yd = W[(Y + 9) * LANES + l]
    speed = math.sqrt(xd * xd + yd * yd)
    old0 = W[(Y + 0) * LANES + l]
    y0 = old0 + W[(YD + 0) * LANES + l] * dt_s
    old1 = W[(Y + 1) * LANES + l]
    y1 = old1 + W[(YD + 1) * LANES + l] * dt_s
    old2 = W[(Y + 2) * LANES + l]
    y2 = old2 + W[(YD + 2) * LANES + l] * dt_s
    old3 = W[(Y + 3) * LANES + l]
    y3 = old3 + W[(YD + 3) * LANES + l] * dt_s
    old4 = W[(Y + 4) * LANES + l]
    y4 = old4 + W[(YD + 4) * LANES + l] * dt_s
    old5 = W[(Y + 5) * LANES + l]
    y5 = old5 + W[(YD + 5) * LANES + l] * dt_s
    old6 = W[(Y + 6) * LANES + l]
    y6 = old6 + W[(YD + 6) * LANES + l] * dt_s
    old7 = W[(Y + 7) * LANES + l]
    y7 = old7 + W[(YD + 7) * LANES + l] * dt_s
    old8 = W[(Y + 8) * LANES + l]
    y8 = old8 + W[(YD + 8) * LANES + l] * dt_s
    old9 = W[(Y + 9) * LANES + l]
    y9 = old9 + W[(YD + 9) * LANES + l] * dt_s
    old10 = W[(Y + 10) * LANES + l]
    y10 = old10 + W[(YD + 10) * LANES + l] * dt_s
    old11 = W[(Y + 11) * LANES + l]
    y11 = old11 + W[(YD + 11) * LANES + l] * dt_s
    old12 = W[(Y + 12) * LANES + l]
    y12 = old12 + W[(YD + 12) * LANES + l] * dt_s
    old13 = W[(Y + 13) * LANES + l]
    y13 = old13 + W[(YD + 13) * LANES + l] * dt_s
    old14 = W[(Y + 14) * LANES + l]
    y14 = old14 + W[(YD + 14) * LANES + l] * dt_s
    old15 = W[(Y + 15) * LANES + l]
    y15 = old15 + W[(YD + 15) * LANES + l] * dt_s
    finite_check = (
        (y0 - y0) + (y1 - y1) + (y2 - y2) + (y3 - y3) +
        (y4 - y4) + (y5 - y5) + (y6 - y6) + (y7 - y7) +
        (y8 - y8) + (y9 - y9) + (y10 - y10) + (y11 - y11) +
        (y12 - y12) + (y13 - y13) + (y14 - y14) + (y15 - y15))
    finite = finite_check == 0.0
    commit = active & finite
    W[(Y + 0) * LANES + l] = y0 if commit else old0
    W[(Y + 1) * LANES + l] = y1 if commit else old1
    W[(Y + 2) * LANES + l] = y2 if commit else old2
    W[(Y + 3) * LANES + l] = y3 if commit else old3
    W[(Y + 4) * LANES + l] = y4 if commit else old4
    W[(Y + 5) * LANES + l] = y5 if commit else old5
    W[(Y + 6) * LANES + l] = y6 if commit else old6
    W[(Y + 7) * LANES + l] = y7 if commit else old7
    W[(Y + 8) * LANES + l] = y8 if commit else old8
    W[(Y + 9) * LANES + l] = y9 if commit else old9
    W[(Y + 10) * LANES + l] = y10 if commit else old10
    W[(Y + 11) * LANES + l] = y11 if commit else old11
    W[(Y + 12) * LANES + l] = y12 if commit else old12
    W[(Y + 13) * LANES + l] = y13 if commit else old13
    W[(Y + 14) * LANES + l] = y14 if commit else old14
    W[(Y + 15) * LANES + l] = y15 if commit else old15

    distance = W[R_DISTANCE * LANES + l]
    W[R_DISTANCE * LANES + l] = distance + speed * dt_s if commit else distance
    committed = W[R_STEPS * LANES + l]
    W[R_STEPS * LANES + l] = committed + 1.0 if commit else committed
    step = W[C_STEP * LANES + l]
    steps = step + 1.0 if active else step
    W[C_STEP * LANES + l] = steps
    W[C_T * LANES + l] = steps * dt_s

    diverged = active & (not finite)
    status = W[R_STATUS * LANES + l]
    W[R_STATUS * LANES + l] = float(STATUS_DIVERGED) if diverged else status
    mode = W[C_EXIT_MODE * LANES + l]
    n_steps = W[C_N_STEPS * LANES + l]
    lift_t = W[R_LIFT_T * LANES + l]
    overturn_t = W[R_OVERTURN_T * LANES + l]
    stop = (diverged | (steps >= n_steps) | ((mode == EXIT_AT_LIFTOFF) & (lift_t == lift_t))
            | ((mode == EXIT_AT_OVERTURN) & (overturn_t == overturn_t)))
    was_active = W[C_ACTIVE * LANES + l]
    W[C_ACTIVE * LANES + l] = 0.0 if stop else was_active


@njit(error_model="numpy", fastmath={"contract"})
def update_block(W, dt_s):
    """Events and the Euler step dt_s (s) of every lane of a block."""
    for l in range(LANES):
        _update_lane(W, l, dt_s)


@njit(error_model="numpy", fastmath={"contract"})
def _finish_lane(W, l, out_row):
    """Classify lane l's run and copy its summary into out_row (layout.RESULT_NAMES)."""
    status = W[R_STATUS * LANES + l]
    if status != STATUS_DIVERGED:
        if W[R_OVERTURN_T * LANES + l] == W[R_OVERTURN_T * LANES + l]:
            status = STATUS_OVERTURNED
        elif W[R_LIFT_T * LANES + l] == W[R_LIFT_T * LANES + l]:
            status = STATUS_LIFTED
    W[R_STATUS * LANES + l] = status
    for j in range(6):
        row = (R_TIRE_MIN_LOAD + j) * LANES + l
        W[row] = np.nan if W[row] == np.inf else W[row]
    for i in range(N_STATES):
        W[(R_FINAL + i) * LANES + l] = W[(Y + i) * LANES + l]
    for r in range(N_RESULTS):
        out_row[r] = W[(R_FIRST + r) * LANES + l]


@njit(error_model="numpy", fastmath={"contract"})
def aligned_work_array():
    """A zeroed block work array whose data starts on a 64-byte boundary.

    Numba aligns allocations to less than a 512-bit vector; a misaligned block splits
    every vector load across cache lines and costs about a third more time per step.
    """
    buffer = np.zeros(BLOCK_SIZE + 8)
    skip = (8 - (buffer.ctypes.data // 8) % 8) % 8
    return buffer[skip: skip + BLOCK_SIZE]


@njit(error_model="numpy", fastmath={"contract"})
def _run_chunk(first, stop, stride, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
               exit_mode, dt_s, overturn_roll_deg, out):
    """Simulate vehicles first, first + stride, ... (< stop) through one lane block,
    refilling lanes as they stop."""
    W = aligned_work_array()
    segment = np.zeros(LANES, dtype=np.int64)
    vehicles = np.full(LANES, -1, dtype=np.int64)
    waiting = first
    for l in range(LANES):
        if waiting < stop:
            vehicles[l] = waiting
            waiting += stride
        _init_lane(W, l, vehicles[l] if vehicles[l] >= 0 else first, segment, params,
                   plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode, dt_s,
                   overturn_roll_deg, vehicles[l] >= 0)
    running = True
    while running:
        advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows,
                         peak)
        derivative_block(W)
        update_block(W, dt_s)
        running = False
        for l in range(LANES):
            if W[C_ACTIVE * LANES + l] == 0.0 and vehicles[l] >= 0:
                _finish_lane(W, l, out[vehicles[l]])
                vehicles[l] = -1
                if waiting < stop:
                    vehicles[l] = waiting
                    waiting += stride
                    _init_lane(W, l, vehicles[l], segment, params, plan_times_s, plan_left,
                               plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg,
                               True)
            running = running or vehicles[l] >= 0


@njit(parallel=True, error_model="numpy", fastmath={"contract"}, cache=True)
def run_batch(params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode, dt_s,
              overturn_roll_deg, out, n_chunks=16):
    """Simulate a batch of vehicles and write one summary row per vehicle into out.

    Parameters
    ----------
    params : (N, N_PARAMS) float64
        One parameter row per vehicle, in ``layout.PARAM_NAMES`` order and units.
    plan_times_s, plan_left, plan_right : (N, P) float64
        Throttle plan tables: breakpoint times (s, from 0, increasing) and left/right
        throttle at each, as fractions of the peak; rows past ``plan_rows`` are ignored.
    plan_rows : (N,) int64
        Number of breakpoints of each plan (at least 2).
    peak : (N,) float64
        Peak throttle multiplying each plan's entries (the listing's ``speed``).
    exit_mode : (N,) int64
        ``layout.EXIT_*`` code of each vehicle.
    dt_s : float
        Euler step, s.
    overturn_roll_deg : float
        |roll| beyond which a vehicle counts as overturned, deg.
    out : (N, N_RESULTS) float64
        Receives the summaries, columns ``layout.RESULT_NAMES``.
    n_chunks : int
        Chunks the batch is dealt into (vehicle v to chunk v mod n_chunks, so a sorted
        batch spreads evenly) and run in parallel, each through one lane block; at most
        one chunk per 16 vehicles. Two or more per thread balance the load; fewer,
        longer chunks waste less at each chunk's end. A vehicle's row is the same
        whatever the chunking.
    """
    n = params.shape[0]
    n_chunks = max(1, min((n + LANES - 1) // LANES, n_chunks))
    for chunk in prange(n_chunks):
        # prange's index may be unsigned; int64 keeps the lane bookkeeping integral
        _run_chunk(np.int64(chunk), np.int64(n), np.int64(n_chunks), params, plan_times_s,
                   plan_left, plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg, out)


@njit(error_model="numpy", fastmath={"contract"}, cache=True)
def run_trajectories(params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode,
                     dt_s, overturn_roll_deg, record_every, out, traj, traj_rows):
    """As ``run_batch``, and also record every ``record_every``-th step of each vehicle.

    ``traj`` (N, R, N_TRAJ) receives, for steps 0, k, 2k, ... and each vehicle's last
    step, the time (s), the 16 states at that time, and the throttles, motor torques
    (in*lbf) and tire normal forces (lbf) the derivative computed from them
    (``layout.TRAJ_NAMES``). ``traj_rows`` (N,) receives how many rows were written.
    """
    n = params.shape[0]
    W = aligned_work_array()
    segment = np.zeros(LANES, dtype=np.int64)
    vehicles = np.full(LANES, -1, dtype=np.int64)
    for first in range(0, n, LANES):
        for l in range(LANES):
            v = first + l
            vehicles[l] = v if v < n else -1
            _init_lane(W, l, v if v < n else first, segment, params, plan_times_s, plan_left,
                       plan_right, plan_rows, peak, exit_mode, dt_s, overturn_roll_deg, v < n)
            if v < n:
                traj_rows[v] = 0
        running = True
        while running:
            advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right,
                             plan_rows, peak)
            derivative_block(W)
            for l in range(LANES):
                v = vehicles[l]
                if v < 0 or W[C_ACTIVE * LANES + l] == 0.0:
                    continue
                step = W[C_STEP * LANES + l]
                last = step + 1.0 >= W[C_N_STEPS * LANES + l]
                r = traj_rows[v]
                if (int(step) % record_every == 0 or last) and r < traj.shape[1]:
                    _record_row(W, l, W[C_T * LANES + l], traj[v, r])
                    traj_rows[v] = r + 1
            update_block(W, dt_s)
            running = False
            for l in range(LANES):
                if W[C_ACTIVE * LANES + l] == 0.0 and vehicles[l] >= 0:
                    _finish_lane(W, l, out[vehicles[l]])
                    vehicles[l] = -1
                running = running or vehicles[l] >= 0


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _record_row(W, l, t, row_out):
    row_out[0] = t
    for i in range(N_STATES):
        row_out[1 + i] = W[(Y + i) * LANES + l]
    row_out[17] = W[K_TC_L * LANES + l]
    row_out[18] = W[K_TC_R * LANES + l]
    row_out[19] = W[K_TM_L * LANES + l]
    row_out[20] = W[K_TM_R * LANES + l]
    for j in range(6):
        row_out[21 + j] = W[(K_LOAD + j) * LANES + l]
