"""Integrators: a registry of one-step methods over a lane block's state rows.

Each takes every active lane of a block from the state at the step's start (rows
``STATE``, with the rates there already in rows ``RATE`` and the clock in
``CONTROL.t_s``) to the state one step of dt later, and refuses a lane whose step
would leave the finite range: its state stays as it was and ``refused[l]`` is set (the
driver then flags it diverged). Throttle plans and the clock are evaluated at each
stage's own time. Adding an integrator is one kernel here and one entry in
``INTEGRATORS``.
"""

from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.extending import overload

from .dispatch import GLUE, derivative, position_rates, variant_sizes
from .flags import FAST
from .layout import CONTROL, LANES, RATE, STAGE_START, STAGE_SUM, STATE
from .select import masked, select
from .throttle import advance_segments


@njit(inline="always", **FAST)
def euler_step(W, W_bits, dt_s, model, refused, segment, vehicles, plan_times_s, plan_left,
               plan_right, plan_rows, peak):
    """Explicit Euler, order 1: y += f(t, y) dt (the listing's update)."""
    _, n_states, _ = variant_sizes(model)
    # lanes outer, states inner: the state loop has a constant trip count and unrolls,
    # so the lane loop vectorizes with constant row offsets
    any_refused = False
    for l in range(LANES):
        # |y| and |f| below 2**1022 keep y + f dt (dt < 1) finite, so the check needs no
        # second pass over the new state
        bad = False
        for i in range(n_states):
            bad |= out_of_range(W_bits, STATE + i, l) | out_of_range(W_bits, RATE + i, l)
        active = W[CONTROL.active * LANES + l] != 0.0
        refuse = active & bad
        refused[l] = refuse
        any_refused |= refuse
        W_bits[CONTROL.stepping * LANES + l] = select(active, np.int64(-1), np.int64(0))
    if any_refused:  # a lane's state stays as it was: a selection per value
        for l in range(LANES):
            commit = (W[CONTROL.active * LANES + l] != 0.0) & (not refused[l])
            for i in range(n_states):
                old = W[(STATE + i) * LANES + l]
                W[(STATE + i) * LANES + l] = select(commit, old + W[(RATE + i) * LANES + l] * dt_s, old)
    else:
        # every active lane steps; a stopped lane's rates count as +0.0 (its state, which
        # nothing reads again, stays but for a -0.0 turning +0.0). Written as selections
        # (in this loop or the check's), LLVM compiled the update to masked loads and
        # stores, or to a branch per lane (see select.kept, select.masked)
        for l in range(LANES):
            stepping = W_bits[CONTROL.stepping * LANES + l]
            for i in range(n_states):
                W[(STATE + i) * LANES + l] += masked(W[(RATE + i) * LANES + l], stepping) * dt_s


@njit(inline="always", **FAST)
def _save_start(W, n_states):
    for l in range(LANES):
        for i in range(n_states):
            W[(STAGE_START + i) * LANES + l] = W[(STATE + i) * LANES + l]


@njit(inline="always", **FAST)
def _refuse_out_of_range(W, W_bits, n_states, refused):
    """After a multi-stage step: refuse active lanes whose new state is out of range, and
    put back the step's start in every lane that did not step (refused or stopped)."""
    restore = False
    for l in range(LANES):
        bad = False
        for i in range(n_states):
            bad |= out_of_range(W_bits, STATE + i, l)
        active = W[CONTROL.active * LANES + l] != 0.0
        refused[l] = active & bad
        restore |= (not active) | bad
    if restore:
        for l in range(LANES):
            if refused[l] or W[CONTROL.active * LANES + l] == 0.0:
                for i in range(n_states):
                    W[(STATE + i) * LANES + l] = W[(STAGE_START + i) * LANES + l]


@njit(inline="always", **FAST)
def semi_implicit_euler_step(W, W_bits, dt_s, model, refused, segment, vehicles, plan_times_s,
                             plan_left, plan_right, plan_rows, peak):
    """Semi-implicit (symplectic) Euler, order 1: the velocities first, v += a(t, q, v) dt,
    then the positions from the new velocities, q += qdot(q, v_new) dt."""
    _, n_states, n_positions = variant_sizes(model)
    _save_start(W, n_states)
    for l in range(LANES):
        for i in range(n_positions, n_states):
            W[(STATE + i) * LANES + l] += W[(RATE + i) * LANES + l] * dt_s
    position_rates(W, model)
    for l in range(LANES):
        for i in range(n_positions):
            W[(STATE + i) * LANES + l] += W[(RATE + i) * LANES + l] * dt_s
    _refuse_out_of_range(W, W_bits, n_states, refused)


@njit(inline="always", **FAST)
def _set_stage_time(W, dt_s, fraction):
    for l in range(LANES):
        W[CONTROL.stage_t_s * LANES + l] = (W[CONTROL.step * LANES + l] + fraction) * dt_s


@njit(inline="always", **FAST)
def _middle_stage(W, n_states, step_s):
    """RK4's k2 or k3 (in RATE): add 2 k to the weighted sum; the next stage's state is
    start + step_s * k."""
    for l in range(LANES):
        for i in range(n_states):
            k = W[(RATE + i) * LANES + l]
            W[(STAGE_SUM + i) * LANES + l] += 2.0 * k
            W[(STATE + i) * LANES + l] = W[(STAGE_START + i) * LANES + l] + step_s * k


@njit(inline="always", **FAST)
def rk4_step(W, W_bits, dt_s, model, refused, segment, vehicles, plan_times_s, plan_left,
             plan_right, plan_rows, peak):
    """Classic Runge-Kutta, order 4: stages at t, t + dt/2 (twice) and t + dt."""
    _, n_states, _ = variant_sizes(model)
    half = 0.5 * dt_s
    for l in range(LANES):
        for i in range(n_states):
            start = W[(STATE + i) * LANES + l]
            k1 = W[(RATE + i) * LANES + l]
            W[(STAGE_START + i) * LANES + l] = start
            W[(STAGE_SUM + i) * LANES + l] = k1
            W[(STATE + i) * LANES + l] = start + half * k1
    _set_stage_time(W, dt_s, 0.5)
    advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak)
    derivative(W, model)
    _middle_stage(W, n_states, half)  # k2: the next stage from t + dt/2
    derivative(W, model)
    _middle_stage(W, n_states, dt_s)  # k3: the last stage from t + dt
    _set_stage_time(W, dt_s, 1.0)
    advance_segments(W, segment, vehicles, plan_times_s, plan_left, plan_right, plan_rows, peak)
    derivative(W, model)
    sixth = dt_s / 6.0
    for l in range(LANES):
        for i in range(n_states):
            k4 = W[(RATE + i) * LANES + l]
            W[(STATE + i) * LANES + l] = (W[(STAGE_START + i) * LANES + l]
                                          + sixth * (W[(STAGE_SUM + i) * LANES + l] + k4))
    _refuse_out_of_range(W, W_bits, n_states, refused)


@dataclass(frozen=True)
class Integrator:
    """One registered integrator: its name, order of accuracy, derivative evaluations per
    step, and kernel."""

    name: str
    code: int
    order: int
    stages: int
    description: str
    step: object


INTEGRATORS = {
    "euler": Integrator("euler", 0, 1, 1, "explicit Euler, y += f(t, y) dt (the listing's)",
                        euler_step),
    "semi_implicit_euler": Integrator(
        "semi_implicit_euler", 1, 1, 1,
        "semi-implicit Euler: velocities first, then positions from the new velocities",
        semi_implicit_euler_step),
    "rk4": Integrator("rk4", 2, 4, 4, "classic fourth-order Runge-Kutta", rk4_step),
}
"""Integrator name -> Integrator. ``code`` is its position here."""

BY_CODE = {entry.code: entry for entry in INTEGRATORS.values()}
assert sorted(BY_CODE) == list(range(len(INTEGRATORS)))


def integrator(name):
    """The registered Integrator called name; ValueError listing the names otherwise."""
    try:
        return INTEGRATORS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown integrator {name!r}; registered: {', '.join(INTEGRATORS)}") from None


def integrator_step(W, W_bits, dt_s, model, integrator, refused, segment, vehicles, plan_times_s,
                    plan_left, plan_right, plan_rows, peak):
    """One step of the integrator whose code is ``integrator`` (a literal)."""


@overload(integrator_step, inline="always", jit_options=GLUE)
def _integrator_step(W, W_bits, dt_s, model, integrator, refused, segment, vehicles, plan_times_s,
                     plan_left, plan_right, plan_rows, peak):
    if not isinstance(integrator, types.IntegerLiteral):
        return None
    kernel = BY_CODE[integrator.literal_value].step

    def impl(W, W_bits, dt_s, model, integrator, refused, segment, vehicles, plan_times_s,
             plan_left, plan_right, plan_rows, peak):
        kernel(W, W_bits, dt_s, model, refused, segment, vehicles, plan_times_s, plan_left,
               plan_right, plan_rows, peak)
    return impl


EXPONENT_MASK = np.int64(0x7FF0000000000000)
LARGE_EXPONENT = np.int64(0x7FD0000000000000)
"""Exponent bits of 2**1022: a float64 at or beyond it in magnitude (inf and NaN included)
counts as out of range."""


@njit(inline="always", **FAST)
def out_of_range(W_bits, row, l):
    """True if the float64 at row of lane l is NaN, infinite or >= 2**1022 in magnitude,
    read from its bits (so the test holds under ``nnan``/``ninf``, which delete
    ``x != x``). ``W_bits`` is the work array viewed as int64."""
    return (W_bits[row * LANES + l] & EXPONENT_MASK) >= LARGE_EXPONENT
