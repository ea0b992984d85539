"""Throttle plans: piecewise-linear tables (time, left, right), as ``interp1`` in the listing.

A lane keeps the segment in force (its start and end time, and per side the value at
the start and the slope) in the work array. A cheap scalar pass moves each lane to
its next segment when the clock passes the segment's end; the vectorized derivative
then evaluates ``slope * (t - t0) + y0``, the formula Octave's ``interp1`` uses.
"""

from numba import njit

from .layout import C_T, LANES, S_SLOPE_L, S_SLOPE_R, S_T0, S_T1, S_Y0_L, S_Y0_R


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def load_segment(W, l, times_s, left, right, k, peak):
    """Make segment k (rows k, k+1 of the plan, values times peak) lane l's current one."""
    t0 = times_s[k]
    t1 = times_s[k + 1]
    y0_l = left[k] * peak
    y0_r = right[k] * peak
    W[S_T0 * LANES + l] = t0
    W[S_T1 * LANES + l] = t1
    W[S_Y0_L * LANES + l] = y0_l
    W[S_Y0_R * LANES + l] = y0_r
    W[S_SLOPE_L * LANES + l] = (left[k + 1] * peak - y0_l) / (t1 - t0)
    W[S_SLOPE_R * LANES + l] = (right[k + 1] * peak - y0_r) / (t1 - t0)


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak):
    """Move every occupied lane (vehicle index >= 0) to the plan segment holding its clock."""
    for l in range(LANES):
        v = vehicles[l]
        if v < 0:
            continue
        t = W[C_T * LANES + l]
        k = segment[l]
        if k < plan_rows[v] - 2 and t >= plan_times_s[v, k + 1]:
            while k < plan_rows[v] - 2 and t >= plan_times_s[v, k + 1]:
                k += 1
            segment[l] = k
            load_segment(W, l, plan_times_s[v], plan_left[v], plan_right[v], k, peak[v])


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def throttle_at(W, l, t):
    """Left and right throttle of lane l at time t (s), dimensionless."""
    dt_seg = t - W[S_T0 * LANES + l]
    left = W[S_SLOPE_L * LANES + l] * dt_seg + W[S_Y0_L * LANES + l]
    right = W[S_SLOPE_R * LANES + l] * dt_seg + W[S_Y0_R * LANES + l]
    return left, right
