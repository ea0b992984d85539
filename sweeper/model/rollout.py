"""A rollout (one vehicle, one maneuver, one peak throttle) and its packing into kernel arrays."""

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from kernels.integrators import integrator as registered_integrator
from kernels.layout import EXIT_MODES
from kernels.models import DEFAULT_MODEL, variant

from .maneuvers import resolve_plan
from .terrain import resolve_terrain
from .vehicle import vehicle_parameters


@dataclass(frozen=True)
class Rollout:
    """One simulation: the thesis vehicle with ``overrides``, driven by ``maneuver``.

    ``maneuver`` is a plan name (see ``sweeper.plan_names()``) or a Plan;
    ``peak_throttle`` multiplies the plan's entries (the listing's ``speed``; values
    beyond 1 are allowed, the thesis uses 1.02); ``exit_at`` is "never", "liftoff",
    "overturn", "pitchover" or "tipup" (``kernels.layout.EXIT_MODES``): stop the rollout
    at that event. ``model`` names a
    registered model variant (``kernels.models.VARIANTS``) and ``integrator`` a
    registered integrator (``kernels.integrators.INTEGRATORS``); None takes the
    variant's default (`thesis`: the listing's explicit Euler). ``terrain`` is the
    ground (a ``sweeper.model.terrain.Terrain``, a table or a ``--terrain`` string; None:
    flat); it sets the variant's terrain parameters, and ``overrides`` of those win.
    """

    maneuver: object = "jturn"
    peak_throttle: float = 0.9
    overrides: dict = field(default_factory=dict)
    exit_at: str = "never"
    model: str = DEFAULT_MODEL
    integrator: str | None = None
    terrain: object = None

    @property
    def method(self):
        """The integrator this rollout runs with (its own, or its variant's default)."""
        return resolve_integrator(self.model, self.integrator)

    @property
    def plan(self):
        return resolve_plan(self.maneuver)

    @property
    def maneuver_name(self):
        return self.plan.name


def resolve_integrator(model, integrator=None):
    """The registered integrator name for a model variant: ``integrator``, or the variant's
    default when None; ValueError naming the registered ones otherwise."""
    entry = variant(model)
    name = entry.default_integrator if integrator is None else integrator
    return registered_integrator(name).name


def check_run_settings(dt_s, overturn_roll_deg):
    if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    if not (math.isfinite(overturn_roll_deg) and 0 < overturn_roll_deg <= 180):
        raise ValueError(f"overturn_roll_deg must be in (0, 180], got {overturn_roll_deg!r}")


@dataclass
class PackedBatch:
    """Kernel-ready arrays for rollouts of one model variant and integrator
    (see ``kernels.driver.run_batch``)."""

    params: np.ndarray
    plan_times_s: np.ndarray
    plan_left: np.ndarray
    plan_right: np.ndarray
    plan_rows: np.ndarray
    peak: np.ndarray
    exit_mode: np.ndarray
    model: str = DEFAULT_MODEL
    integrator: str = "euler"
    heightfield: object = None
    """The batch's heightfield (``sweeper.model.terrain.Heightfield``), or None."""

    def terrain_grid(self):
        """The heightfield as the kernel takes it, or None."""
        return None if self.heightfield is None else self.heightfield.grid()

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
    models = {(r.model, r.method) for r in rollouts}
    if len(models) > 1:
        raise ValueError(f"one batch runs one model variant and integrator, got {sorted(models)}; "
                         f"simulate() runs mixed rollouts in groups")
    model, method = models.pop()
    fields = {heightfield_of(r) for r in rollouts}
    if len(fields) > 1:
        raise ValueError("one batch drives on one heightfield at most; simulate() runs rollouts on "
                         "different heightfields in groups")
    heightfield = fields.pop()
    param_names = variant(model).param_names
    plans = []
    params = np.empty((n, len(param_names)))
    peak = np.empty(n)
    exit_mode = np.empty(n, dtype=np.int64)
    for i, rollout in enumerate(rollouts):
        where = f"rollout {i}"
        if not isinstance(rollout.overrides, Mapping):
            raise ValueError(f"overrides must be a dict of parameter name -> value, "
                             f"got {rollout.overrides!r} ({where})")
        try:
            ground = resolve_terrain(rollout.terrain).parameters(model)
        except ValueError as error:
            raise ValueError(f"{error} ({where})") from None
        values = vehicle_parameters({**ground, **rollout.overrides}, where, model)
        if values.get("terrain_heightfield", 0.0) != 0.0 and heightfield is None:
            raise ValueError(f"parameter 'terrain_heightfield' is on but the rollout's terrain has no "
                             f"heightfield: give terrain=Terrain('heightfield', heightfield=...) ({where})")
        params[i] = [values[name] for name in param_names]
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
    return PackedBatch(params, plan_times, plan_left, plan_right, plan_rows, peak, exit_mode,
                       model, method, heightfield)


def heightfield_of(rollout):
    """The rollout's heightfield, or None (its terrain is not a heightfield)."""
    return resolve_terrain(rollout.terrain).heightfield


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
