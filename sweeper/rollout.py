"""A rollout (one vehicle, one maneuver, one peak throttle) and its packing into kernel arrays."""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from kernels.layout import EXIT_MODES, PARAM_NAMES

from .maneuvers import Plan, plan_named
from .vehicle import vehicle_parameters

MOTOR_RPM_PARAM = "motor_no_load_speed_rpm"


@dataclass(frozen=True)
class Rollout:
    """One simulation: the thesis vehicle with ``overrides``, driven by ``maneuver``.

    ``maneuver`` is a plan name (see ``sweeper.maneuvers.plan_names()``) or a Plan;
    ``peak_throttle`` multiplies the plan's entries (the listing's ``speed``; values
    beyond 1 are allowed, the thesis uses 1.02); ``exit_at`` is "never", "liftoff" or
    "overturn": stop the rollout at that event.
    """

    maneuver: object = "jturn"
    peak_throttle: float = 0.9
    overrides: dict = field(default_factory=dict)
    exit_at: str = "never"

    @property
    def plan(self):
        return self.maneuver if isinstance(self.maneuver, Plan) else plan_named(self.maneuver)

    @property
    def maneuver_name(self):
        return self.plan.name


def check_plan(plan, where=""):
    """Raise ValueError unless the plan's times start at 0 and increase, all entries finite."""
    suffix = f" ({where})" if where else ""
    times, left, right = plan.as_arrays()
    if times.ndim != 1 or times.size < 2:
        raise ValueError(f"plan {plan.name!r} needs at least 2 breakpoints, got {times.size}{suffix}")
    if left.shape != times.shape or right.shape != times.shape:
        raise ValueError(f"plan {plan.name!r}: times, left and right must have the same length{suffix}")
    for label, values in (("times_s", times), ("left", left), ("right", right)):
        bad = ~np.isfinite(values)
        if bad.any():
            raise ValueError(f"plan {plan.name!r}: {label}[{int(np.argmax(bad))}] must be finite, "
                             f"got {float(values[bad][0])!r}{suffix}")
    if times[0] != 0.0:
        raise ValueError(f"plan {plan.name!r}: times_s must start at 0, got {float(times[0])!r}{suffix}")
    steps = np.diff(times)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"plan {plan.name!r}: times_s must increase, got {float(times[k])!r} after "
                         f"{float(times[k - 1])!r} at row {k}{suffix}")


def resolve_plan(maneuver, dt_s, where=""):
    """The checked Plan of a maneuver (a plan name or a Plan); ValueError naming it if unusable."""
    suffix = f" ({where})" if where else ""
    if not isinstance(maneuver, (str, Plan)):
        raise ValueError(f"maneuver must be a plan name or a Plan, got {maneuver!r}{suffix}")
    try:
        plan = maneuver if isinstance(maneuver, Plan) else plan_named(maneuver)
    except KeyError as err:
        raise ValueError(f"{err.args[0]}{suffix}") from None
    check_plan(plan, where)
    if plan.duration_s < dt_s:
        raise ValueError(f"dt_s = {dt_s!r} s is longer than plan {plan.name!r} "
                         f"({plan.duration_s!r} s){suffix}")
    return plan


def check_run_settings(dt_s, overturn_roll_deg):
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    if not (math.isfinite(overturn_roll_deg) and 0 < overturn_roll_deg <= 180):
        raise ValueError(f"overturn_roll_deg must be in (0, 180], got {overturn_roll_deg!r}")


@dataclass
class PackedBatch:
    """Kernel-ready arrays for a list of rollouts (see ``kernels.stepping.run_batch``)."""

    params: np.ndarray
    plan_times_s: np.ndarray
    plan_left: np.ndarray
    plan_right: np.ndarray
    plan_rows: np.ndarray
    peak: np.ndarray
    exit_mode: np.ndarray

    def kernel_args(self):
        return (self.params, self.plan_times_s, self.plan_left, self.plan_right, self.plan_rows,
                self.peak, self.exit_mode)

    def __len__(self):
        return self.params.shape[0]


def pack(rollouts, dt_s):
    """Validate every rollout and pack them into a PackedBatch; nothing runs on bad input."""
    n = len(rollouts)
    if n == 0:
        raise ValueError("no rollouts to run")
    plans = []
    params = np.empty((n, len(PARAM_NAMES)))
    peak = np.empty(n)
    exit_mode = np.empty(n, dtype=np.int64)
    for i, rollout in enumerate(rollouts):
        where = f"rollout {i}"
        if not isinstance(rollout.overrides, Mapping):
            raise ValueError(f"overrides must be a dict of parameter name -> value, "
                             f"got {rollout.overrides!r} ({where})")
        values = vehicle_parameters(rollout.overrides, where)
        params[i] = [values[name] for name in PARAM_NAMES]
        plans.append(resolve_plan(rollout.maneuver, dt_s, where))
        try:
            peak[i] = float(rollout.peak_throttle)
        except (TypeError, ValueError):
            raise ValueError(f"peak_throttle must be a number, got {rollout.peak_throttle!r} ({where})") from None
        if not math.isfinite(peak[i]):
            raise ValueError(f"peak_throttle must be finite, got {rollout.peak_throttle!r} ({where})")
        if rollout.exit_at not in EXIT_MODES:
            raise ValueError(f"exit_at must be one of {EXIT_MODES}, got {rollout.exit_at!r} ({where})")
        exit_mode[i] = EXIT_MODES.index(rollout.exit_at)
    plan_times, plan_left, plan_right, plan_rows = plan_arrays(plans)
    return PackedBatch(params, plan_times, plan_left, plan_right, plan_rows, peak, exit_mode)


def plan_arrays(plans):
    """Plan tables padded to a common width, as the kernel takes them.

    Returns (times_s, left, right) of shape (len(plans), width), padded with the last
    time and zeros, and the number of breakpoints of each plan.
    """
    width = max(len(p.times_s) for p in plans)
    times = np.zeros((len(plans), width))
    left = np.zeros((len(plans), width))
    right = np.zeros((len(plans), width))
    rows = np.empty(len(plans), dtype=np.int64)
    for i, plan in enumerate(plans):
        t, lt, rt = plan.as_arrays()
        k = t.size
        times[i, :k], left[i, :k], right[i, :k] = t, lt, rt
        times[i, k:] = t[-1]
        rows[i] = k
    return times, left, right, rows
