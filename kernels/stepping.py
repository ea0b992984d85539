"""Explicit-Euler stepping of a batch of vehicles in lane blocks (listing ``sixwh_main03.m``).

Each vehicle has its own parameter row, throttle plan and peak throttle. A block of
``LANES`` vehicles steps together through one work array; a lane stops when its plan
ends, when its state turns non-finite, or at the event its exit mode names. A partial
last block is padded with copies of a real vehicle that never run, so every vehicle
is computed by the same instructions wherever it sits in the batch.
"""

import math

import numpy as np
from numba import njit, prange

from .body import derivative_lane
from .layout import (
    BLOCK_SIZE, C_ACTIVE, C_EXIT_MODE, C_N_STEPS, C_OVERTURN_RAD, D_GC_OVER_JXX,
    D_GC_OVER_JYY, D_GC_OVER_JZZ, D_TAN_SLOPE, D_WMAX, EXIT_AT_LIFTOFF, EXIT_AT_OVERTURN,
    GC_LBM_IN_PER_LBF_S2, K_CONTACT, K_FWD_SPEED, K_LAT_ACC, K_LOAD, K_TC_L, K_TC_R, K_TM_L, K_TM_R, LANES,
    N_PARAMS, N_RESULTS, N_STATES, N_TRAJ, P_CG, P_GRAVITY, P_JXX, P_JYY, P_JZZ, P_MASS, P_NMAX,
    P_RADIUS, P_SLOPE, P_STIFF, R_DISTANCE, R_FINAL, R_FIRST, R_LIFT_ALAT, R_LIFT_NL, R_LIFT_NR,
    R_LIFT_ROLL, R_LIFT_T, R_LIFT_TIRE, R_LIFT_VFWD, R_MAX_PITCH, R_MAX_ROLL, R_OVERTURN_T,
    R_STATUS, R_STEPS, R_TIRE_LIFT_T, R_TIRE_MIN_LOAD, STATUS_DIVERGED, STATUS_FINISHED,
    STATUS_LIFTED, STATUS_OVERTURNED, Y, YD,
)
from .throttle import advance_segments, load_segment

_RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
_RAD_TO_DEG = 180.0 / math.pi


@njit(error_model="numpy")
def steps_for(t_end_s, dt_s):
    """Number of Euler steps over 0:dt:t_end (the listing's time vector), as Octave counts it."""
    return int(math.floor(t_end_s / dt_s * (1.0 + 4.0 * 2.220446049250313e-16))) + 1


@njit(error_model="numpy")
def _init_block(W, segment, vehicles, n_real, params, plan_times_s, plan_left, plan_right,
                plan_rows, peak, exit_mode, dt_s, overturn_roll_deg):
    """Fill a block's work array: parameters, derived constants, initial state, summaries."""
    W[:] = 0.0
    for l in range(LANES):
        v = vehicles[l]
        for p in range(N_PARAMS):
            W[p * LANES + l] = params[v, p]
        W[D_GC_OVER_JXX * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JXX])
        W[D_GC_OVER_JYY * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JYY])
        W[D_GC_OVER_JZZ * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[v, P_JZZ])
        W[D_WMAX * LANES + l] = params[v, P_NMAX] * 2.0 * math.pi / 60.0
        # Octave's tand(x) is tan(x/180 * pi)
        W[D_TAN_SLOPE * LANES + l] = math.tan(params[v, P_SLOPE] / 180.0 * math.pi)
        segment[l] = 0
        load_segment(W, l, plan_times_s[v], plan_left[v], plan_right[v], 0, peak[v])

        # static ride height of the listing: every tire sunk by m/(6k), level, at rest
        z_design = -params[v, P_RADIUS] + params[v, P_MASS] / (6.0 * params[v, P_STIFF])
        W[(Y + 0) * LANES + l] = 0.0 + params[v, P_CG]
        W[(Y + 1) * LANES + l] = 0.0 + params[v, P_CG + 1]
        W[(Y + 2) * LANES + l] = z_design + params[v, P_CG + 2]

        real = l < n_real
        n_steps = steps_for(plan_times_s[v, plan_rows[v] - 1], dt_s)
        W[C_ACTIVE * LANES + l] = 1.0 if real else 0.0
        W[C_N_STEPS * LANES + l] = n_steps if real else 0.0
        W[C_EXIT_MODE * LANES + l] = exit_mode[v]
        W[C_OVERTURN_RAD * LANES + l] = overturn_roll_deg / _RAD_TO_DEG
        W[R_STATUS * LANES + l] = STATUS_FINISHED
        for row in (R_LIFT_T, R_LIFT_TIRE, R_LIFT_VFWD, R_LIFT_NL, R_LIFT_NR, R_LIFT_ALAT,
                    R_LIFT_ROLL, R_OVERTURN_T):
            W[row * LANES + l] = np.nan
        for j in range(6):
            W[(R_TIRE_LIFT_T + j) * LANES + l] = np.nan
            W[(R_TIRE_MIN_LOAD + j) * LANES + l] = np.inf


@njit(inline="always", error_model="numpy")
def _record_events(W, l, t, active):
    """Update lane l's event summaries from the state at t (s) and its derivative."""
    first_lifting = -1.0
    for j in range(5, -1, -1):
        off_ground = W[(K_CONTACT + j) * LANES + l] == 0.0
        row = (R_TIRE_LIFT_T + j) * LANES + l
        lift_t = W[row]
        W[row] = t if (active and off_ground and lift_t != lift_t) else lift_t
        first_lifting = float(j) if off_ground else first_lifting
        row = (R_TIRE_MIN_LOAD + j) * LANES + l
        load = W[(K_LOAD + j) * LANES + l]
        W[row] = load if (active and load < W[row]) else W[row]

    roll = W[(Y + 3) * LANES + l]
    pitch = W[(Y + 4) * LANES + l]
    row = R_MAX_ROLL * LANES + l
    W[row] = abs(roll) * _RAD_TO_DEG if (active and abs(roll) * _RAD_TO_DEG > W[row]) else W[row]
    row = R_MAX_PITCH * LANES + l
    W[row] = abs(pitch) * _RAD_TO_DEG if (active and abs(pitch) * _RAD_TO_DEG > W[row]) else W[row]

    lifted_before = W[R_LIFT_T * LANES + l] == W[R_LIFT_T * LANES + l]
    first_lift = active and first_lifting >= 0.0 and not lifted_before
    g = W[P_GRAVITY * LANES + l]
    values = (t, first_lifting, W[K_FWD_SPEED * LANES + l], W[(Y + 14) * LANES + l] * _RAD_S_TO_RPM,
              W[(Y + 15) * LANES + l] * _RAD_S_TO_RPM, W[K_LAT_ACC * LANES + l] / g,
              roll * _RAD_TO_DEG)
    rows = (R_LIFT_T, R_LIFT_TIRE, R_LIFT_VFWD, R_LIFT_NL, R_LIFT_NR, R_LIFT_ALAT, R_LIFT_ROLL)
    for i in range(7):
        row = rows[i] * LANES + l
        W[row] = values[i] if first_lift else W[row]

    row = R_OVERTURN_T * LANES + l
    over = active and abs(roll) > W[C_OVERTURN_RAD * LANES + l] and W[row] != W[row]
    W[row] = t if over else W[row]


@njit(inline="always", error_model="numpy")
def _update_lane(W, l, t, dt_s):
    """Events at t, then the Euler update y += yd*dt of lane l, and its stopping rules."""
    active = W[C_ACTIVE * LANES + l] != 0.0
    _record_events(W, l, t, active)

    speed = math.sqrt(W[(Y + 8) * LANES + l] ** 2 + W[(Y + 9) * LANES + l] ** 2)
    finite_check = 0.0
    for i in range(N_STATES):
        y_new = W[(Y + i) * LANES + l] + W[(YD + i) * LANES + l] * dt_s
        finite_check += y_new - y_new
        W[(YD + i) * LANES + l] = y_new  # YD now holds the candidate state
    finite = finite_check == 0.0
    commit = active and finite
    for i in range(N_STATES):
        row = (Y + i) * LANES + l
        W[row] = W[(YD + i) * LANES + l] if commit else W[row]

    row = R_DISTANCE * LANES + l
    W[row] = W[row] + speed * dt_s if commit else W[row]
    steps = W[R_STEPS * LANES + l] + (1.0 if commit else 0.0)
    W[R_STEPS * LANES + l] = steps

    row = R_STATUS * LANES + l
    diverged = active and not finite
    W[row] = STATUS_DIVERGED if diverged else W[row]
    mode = W[C_EXIT_MODE * LANES + l]
    lifted = W[R_LIFT_T * LANES + l] == W[R_LIFT_T * LANES + l]
    overturned = W[R_OVERTURN_T * LANES + l] == W[R_OVERTURN_T * LANES + l]
    stop = (diverged or steps >= W[C_N_STEPS * LANES + l]
            or (mode == EXIT_AT_LIFTOFF and lifted) or (mode == EXIT_AT_OVERTURN and overturned))
    W[C_ACTIVE * LANES + l] = 0.0 if stop else W[C_ACTIVE * LANES + l]


@njit(error_model="numpy")
def _finish_block(W, out, vehicles, n_real):
    """Classify each real lane and copy its summary row into out."""
    for l in range(n_real):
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
        v = vehicles[l]
        for r in range(N_RESULTS):
            out[v, r] = W[(R_FIRST + r) * LANES + l]


@njit(error_model="numpy")
def _block_members(block, n_vehicles):
    """Vehicle index of each lane of a block (pad lanes repeat the block's first vehicle)."""
    vehicles = np.empty(LANES, dtype=np.int64)
    first = block * LANES
    n_real = min(LANES, n_vehicles - first)
    for l in range(LANES):
        vehicles[l] = first + l if l < n_real else first
    return vehicles, n_real


@njit(error_model="numpy")
def _max_steps(W):
    n = 0.0
    for l in range(LANES):
        n = max(n, W[C_N_STEPS * LANES + l])
    return int(n)


@njit(error_model="numpy")
def _any_active(W):
    for l in range(LANES):
        if W[C_ACTIVE * LANES + l] != 0.0:
            return True
    return False


@njit(error_model="numpy")
def _run_block(block, params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode,
               dt_s, overturn_roll_deg, out):
    W = np.empty(BLOCK_SIZE)
    segment = np.zeros(LANES, dtype=np.int64)
    vehicles, n_real = _block_members(block, params.shape[0])
    _init_block(W, segment, vehicles, n_real, params, plan_times_s, plan_left, plan_right,
                plan_rows, peak, exit_mode, dt_s, overturn_roll_deg)
    for i in range(_max_steps(W)):
        t = i * dt_s
        advance_segments(W, segment, t, vehicles, plan_times_s, plan_left, plan_right,
                         plan_rows, peak)
        for l in range(LANES):
            derivative_lane(W, l, t)
            _update_lane(W, l, t, dt_s)
        if i % 64 == 63 and not _any_active(W):
            break
    _finish_block(W, out, vehicles, n_real)


@njit(parallel=True, error_model="numpy", cache=True)
def run_batch(params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode, dt_s,
              overturn_roll_deg, out):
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
    """
    n_blocks = (params.shape[0] + LANES - 1) // LANES
    for block in prange(n_blocks):
        _run_block(block, params, plan_times_s, plan_left, plan_right, plan_rows, peak,
                   exit_mode, dt_s, overturn_roll_deg, out)


@njit(error_model="numpy", cache=True)
def run_trajectories(params, plan_times_s, plan_left, plan_right, plan_rows, peak, exit_mode,
                     dt_s, overturn_roll_deg, record_every, out, traj, traj_rows):
    """As ``run_batch``, and also record every ``record_every``-th step of each vehicle.

    ``traj`` (N, R, N_TRAJ) receives, for steps 0, k, 2k, ... and each vehicle's last
    step, the time (s), the 16 states at that time, and the throttles, motor torques
    (in*lbf) and tire normal forces (lbf) the derivative computed from them
    (``layout.TRAJ_NAMES``). ``traj_rows`` (N,) receives how many rows were written.
    """
    n_blocks = (params.shape[0] + LANES - 1) // LANES
    W = np.empty(BLOCK_SIZE)
    segment = np.zeros(LANES, dtype=np.int64)
    for block in range(n_blocks):
        vehicles, n_real = _block_members(block, params.shape[0])
        _init_block(W, segment, vehicles, n_real, params, plan_times_s, plan_left, plan_right,
                    plan_rows, peak, exit_mode, dt_s, overturn_roll_deg)
        for l in range(n_real):
            traj_rows[vehicles[l]] = 0
        for i in range(_max_steps(W)):
            t = i * dt_s
            advance_segments(W, segment, t, vehicles, plan_times_s, plan_left, plan_right,
                             plan_rows, peak)
            for l in range(LANES):
                derivative_lane(W, l, t)
            for l in range(n_real):
                if W[C_ACTIVE * LANES + l] == 0.0:
                    continue
                last = W[R_STEPS * LANES + l] + 1.0 >= W[C_N_STEPS * LANES + l]
                if i % record_every == 0 or last:
                    v = vehicles[l]
                    r = traj_rows[v]
                    if r < traj.shape[1]:
                        _record_row(W, l, t, traj[v, r])
                        traj_rows[v] = r + 1
            for l in range(LANES):
                _update_lane(W, l, t, dt_s)
            if not _any_active(W):
                break
        _finish_block(W, out, vehicles, n_real)


@njit(inline="always", error_model="numpy")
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
