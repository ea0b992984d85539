"""Throttle plans: piecewise-linear tables (time, left, right), as ``interp1`` in the listing.

A lane keeps the segment in force (its start and end time, and per side the value at
the start and the slope) in the work array. A cheap scalar pass moves each lane to
its next segment when the clock passes the segment's end; the vectorized derivative
then evaluates ``slope * (t - t0) + y0``, the formula Octave's ``interp1`` uses.
"""

from numba import njit

from .flags import FAST
from .layout import CONTROL, LANES, SEGMENT
from .select import select

NEVER_S = 1e300
"""``advance_at_s`` of a lane on its plan's last segment: it never advances."""


@njit(inline="always", **FAST)
def load_segment(W, l, times_s, left, right, k, peak, last_segment):
    """Make segment k (rows k, k+1 of the plan, values times peak) lane l's current one;
    ``last_segment`` is the plan's last segment index (the lane never advances past it)."""
    t0 = times_s[k]
    t1 = times_s[k + 1]
    y0_l = left[k] * peak
    y0_r = right[k] * peak
    W[SEGMENT.t0_s * LANES + l] = t0
    W[SEGMENT.t1_s * LANES + l] = t1
    W[SEGMENT.advance_at_s * LANES + l] = select(k < last_segment, t1, NEVER_S)
    W[SEGMENT.left0 * LANES + l] = y0_l
    W[SEGMENT.right0 * LANES + l] = y0_r
    W[SEGMENT.left_per_s * LANES + l] = (left[k + 1] * peak - y0_l) / (t1 - t0)
    W[SEGMENT.right_per_s * LANES + l] = (right[k + 1] * peak - y0_r) / (t1 - t0)


@njit(inline="always", **FAST)
def advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak):
    """Move every occupied lane (vehicle index >= 0) to the plan segment holding its stage time."""
    due = False
    for l in range(LANES):  # vectorized test; the scalar pass below runs a few times a rollout
        due |= W[CONTROL.stage_t_s * LANES + l] >= W[SEGMENT.advance_at_s * LANES + l]
    if due:
        _advance_due_lanes(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows,
                           peak)


@njit(**FAST)
def _advance_due_lanes(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak):
    for l in range(LANES):
        v = vehicles[l]
        if v < 0:
            continue
        t = W[CONTROL.stage_t_s * LANES + l]
        k = segment[l]
        last = plan_rows[v] - 2
        if k < last and t >= plan_times_s[v, k + 1]:
            while k < last and t >= plan_times_s[v, k + 1]:
                k += 1
            segment[l] = k
            load_segment(W, l, plan_times_s[v], plan_left[v], plan_right[v], k, peak[v], last)


@njit(inline="always", **FAST)
def throttle_at(W, l, t):
    """Left and right throttle of lane l at time t (s), dimensionless."""
    dt_seg = t - W[SEGMENT.t0_s * LANES + l]
    left = W[SEGMENT.left_per_s * LANES + l] * dt_seg + W[SEGMENT.left0 * LANES + l]
    right = W[SEGMENT.right_per_s * LANES + l] * dt_seg + W[SEGMENT.right0 * LANES + l]
    return left, right
