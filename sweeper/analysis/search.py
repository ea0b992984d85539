"""Critical-throttle search: the smallest peak throttle at which a tire lifts off, a side tips up or the vehicle flips.

For every configuration (a maneuver and a set of parameter overrides) and every event
searched, a coarse scan over the throttle range brackets the first transition from
"no event" to "event", then bisection narrows the bracket until its midpoint is
within the tolerance of the threshold. Each round runs the next probe of every
still-open search in one batch (``run_packed``), so the kernel's lane blocks keep
both cores busy. Probes stop early (``exit_at``): a coarse-scan probe, shared by the
configuration's searches, at the last event searched; a bisection probe at its own.

Events (``EVENTS``): ``liftoff`` (a tire leaves the ground), ``overturn`` (|roll|
passes the overturn angle), ``pitchover`` (|pitch| passes 90 deg: flipped end over
end) and ``tipup`` (the three tires of one side off the ground at once). Overturn and
pitch-over each end a rollout physically (past either, the thesis model's Euler
angles or its ground contact stop meaning anything), so a probe shows the one that
came first: a vehicle that pitches over and later reaches 90 deg of roll has pitched
over, not overturned. For the same reason a tip-up counts only if no overturn or
pitch-over came before it (the thesis model's |roll| can pass 90 deg while a tire of
each side still touches the ground, e.g. pitched nose down with both front tires in contact).

What the scan guarantees: its throttles are evenly spaced, at most ``coarse_step``
apart, from the bottom to the top of the range, so every throttle interval wider
than the step contains one of them. No window of throttles showing the event that
is wider than the scan step lies below the reported threshold unseen; a window
narrower than the step can. Bisection then finds a transition inside the bracket of
the scan's first one.

Outcomes of a search:

- ``found``: the threshold lies in (``critical_throttle_low``, ``critical_throttle_high``];
  ``critical_throttle`` is the midpoint, within ``critical_throttle_tolerance``.
- ``no_event``: no probe up to the top of the range showed the event; the critical
  values and their bracket (``critical_throttle_low``, ``critical_throttle_high``) are
  null (the top of the range is ``throttle_range_high``, ``search_limit_axle_speed_rpm``).
- ``below_range``: the lowest probe already showed it; the critical values are null
  and ``critical_throttle_high`` is the bottom of the range.

Every transition the probes found (scan and bisection: between two neighbouring
probed throttles, one showing the event and the other not) is listed:
``SearchResult.transitions`` has one row per transition, the envelope's
``transitions`` column the same as text and ``n_transitions`` their number.
``non_monotone`` is True when a probe showed the event at one throttle and not at a
higher one (an ``end`` transition); the reported threshold is then that of the first
onset, and ``interrupted_by`` says what the probes just above each end did instead:
``pitchover`` or ``overturn`` (that terminal event came first), ``divergence``,
or ``plan end`` (the plan ran out first).
A probe whose state diverged counts as showing the event only if the event came
before the divergence; ``n_diverged_probes`` says how many there were.
"""

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from kernels import layout
from kernels.models import DEFAULT_MODEL, VARIANTS

from ..model.maneuvers import resolve_plan
from ..model.rollout import Rollout, check_run_settings, pack, resolve_integrator
from ..model.thesis_vehicle import THESIS_DT_S
from ..model.vehicle import vehicle_parameters
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG, run_packed, summary_frame

EVENTS = ("liftoff", "overturn", "pitchover", "tipup")
"""Events a search can look for: a tire leaving the ground, |roll| beyond the overturn angle,
|pitch| beyond 90 deg, the three tires of one side off the ground at once."""

DEFAULT_EVENTS = ("liftoff", "overturn")
"""Events searched unless told otherwise."""

TERMINAL_EVENTS = ("overturn", "pitchover")
"""Events that end a rollout physically: a probe shows whichever came first, and no
tip-up after it."""

NON_TERMINAL_EVENTS = ("liftoff", "tipup")
"""Events a rollout goes on after: a probe stopped at one (its ``exit_at``) cannot tell
the events it had not recorded by then."""

OUTCOMES = ("found", "no_event", "below_range")

DEFAULT_THROTTLE_RANGE = (0.2, 1.5)
DEFAULT_COARSE_STEP = 0.1
DEFAULT_TOLERANCE = 0.001

_EVENT_TIME_COLUMN = {"liftoff": "first_liftoff_time_s", "overturn": "overturn_time_s",
                      "pitchover": "pitchover_time_s", "tipup": "tipup_time_s"}

AT_EVENT_COLUMNS = (
    "first_liftoff_tire",
    "first_liftoff_time_s",
    "forward_speed_at_liftoff_ips",
    "left_wheel_speed_at_liftoff_rpm",
    "right_wheel_speed_at_liftoff_rpm",
    "lateral_accel_at_liftoff_g",
    "roll_at_liftoff_deg",
    "tipup_time_s",
    "overturn_time_s",
    "pitchover_time_s",
)
"""Summary columns of the lowest probe showing the event, copied into the envelope."""


@dataclass(frozen=True)
class Configuration:
    """A vehicle (thesis vehicle with ``overrides``) driven through ``maneuver`` (name or Plan)."""

    maneuver: object = "jturn"
    overrides: dict = field(default_factory=dict)

    @property
    def plan(self):
        return resolve_plan(self.maneuver)


@dataclass
class SearchResult:
    """What ``find_critical_throttles`` returns.

    ``envelope``: one row per (configuration, event): the configuration's columns
    (``configuration_frame``), then ``envelope_columns()``.
    ``probes``: one row per rollout run: the configuration's columns, ``round``
    (0 = coarse scan), ``purpose``, ``peak_throttle``, ``exit_at``, ``liftoff_seen``,
    ``overturn_seen``, ``pitchover_seen``, ``tipup_seen`` (null when the probe stopped
    before it could tell: at its lift-off or tip-up), then ``sweeper.SUMMARY_COLUMNS``.
    ``transitions``: one row per transition the probes found (``TRANSITION_COLUMNS``).
    ``rounds``: batches run; ``n_rollouts``: rollouts run in all.
    """

    envelope: pd.DataFrame
    probes: pd.DataFrame
    rounds: int
    n_rollouts: int
    transitions: pd.DataFrame = None


TRANSITION_COLUMNS = ("configuration_id", "event", "kind", "throttle_below", "throttle_above",
                      "axle_speed_below_rpm", "axle_speed_above_rpm", "status_without_event")
"""Columns of ``SearchResult.transitions``: ``kind`` is ``onset`` (no event at ``throttle_below``,
the event at ``throttle_above``) or ``end`` (the reverse); ``status_without_event`` says what
the probe of the pair that did not show the event did instead (``pitchover``, ``overturn``,
``divergence`` or ``plan end``); ``*_rpm`` are commanded axle
speeds."""


def coarse_throttles(throttle_range=DEFAULT_THROTTLE_RANGE, coarse_step=DEFAULT_COARSE_STEP):
    """Evenly spaced throttles from the bottom to the top of the range, spaced at most ``coarse_step``."""
    low, high = throttle_range
    count = int(math.ceil((high - low) / coarse_step - 1e-9)) + 1
    return np.linspace(low, high, max(count, 2))


def bisection_rounds(bracket_width, tolerance):
    """Bisection rounds that bring a bracket's midpoint within ``tolerance`` of the threshold."""
    return max(0, int(math.ceil(math.log2(bracket_width / (2.0 * tolerance)) - 1e-12)))


def check_search_settings(throttle_range, coarse_step, tolerance, events):
    low, high = (float(v) for v in throttle_range)
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        raise ValueError(f"throttle_range must be two finite numbers, low < high, got {throttle_range!r}")
    if not (math.isfinite(coarse_step) and 0 < coarse_step <= high - low):
        raise ValueError(f"coarse_step must be in (0, {high - low:g}], got {coarse_step!r}")
    if not (math.isfinite(tolerance) and 0 < tolerance < coarse_step):
        raise ValueError(f"tolerance must be in (0, coarse_step = {coarse_step:g}), got {tolerance!r}")
    bad = [e for e in events if e not in EVENTS]
    if bad or not events:
        raise ValueError(f"events must be a non-empty subset of {EVENTS}, got {tuple(events)!r}")


def _check_configurations(configurations, dt_s, model):
    if not configurations:
        raise ValueError("no configurations to search")
    n_max_rpm = np.empty(len(configurations))
    for i, configuration in enumerate(configurations):
        where = f"configuration {i}"
        params = vehicle_parameters(configuration.overrides, where, model)
        n_max_rpm[i] = params["motor_no_load_speed_rpm"]
        resolve_plan(configuration.maneuver, dt_s, where)
    return n_max_rpm


def configuration_frame(configurations):
    """Input columns of each configuration: id, maneuver name, overridden parameters (NaN: default)."""
    names = sorted({name for c in configurations for name in c.overrides})
    frame = {"configuration_id": np.arange(len(configurations)),
             "maneuver": [c.plan.name for c in configurations]}
    for name in names:
        frame[name] = [_as_number(name, c.overrides[name]) if name in c.overrides else np.nan
                       for c in configurations]
    return pd.DataFrame(frame)


def _as_number(name, value):
    """A parameter's value as a number: an option's choice given by name becomes its code."""
    if isinstance(value, str):
        for entry in VARIANTS.values():
            for parameter in entry.parameters:
                if parameter.name == name:
                    return float(parameter.code_of(value))
    return float(value)


def _run_round(configurations, probe_configs, probe_throttles, probe_exits, dt_s,
               overturn_roll_deg, n_threads, model, integrator):
    """Run one batch of probes; return its summary frame in probe order."""
    rollouts = [Rollout(configurations[c].maneuver, float(t), configurations[c].overrides, exit_at=x,
                        model=model, integrator=integrator)
                for c, t, x in zip(probe_configs, probe_throttles, probe_exits)]
    # Lanes of a block step until the last of them stops: put probes likely to stop
    # together (same exit event and plan, nearby throttle) in the same blocks.
    order = sorted(range(len(rollouts)), key=lambda i: (
        probe_exits[i], rollouts[i].plan.duration_s, rollouts[i].plan.name, -probe_throttles[i]))
    packed = pack([rollouts[i] for i in order], dt_s)
    raw = run_packed(packed, dt_s, overturn_roll_deg, n_threads)
    summary = summary_frame(raw, packed, dt_s)
    inverse = np.empty(len(order), dtype=np.int64)
    inverse[np.asarray(order)] = np.arange(len(order))
    return summary.iloc[inverse].reset_index(drop=True)


def _seen(summary, event, exits):
    """Per probe: whether it showed ``event``, and whether it could tell.

    An overturn or a pitch-over is shown only if the other did not come first, a tip-up
    only if neither did. A probe stopped at a lift-off or tip-up (``NON_TERMINAL_EVENTS``)
    that is not ``event`` cannot tell an ``event`` it had not recorded by then.
    """
    times = {name: summary[column].to_numpy(dtype=float) for name, column in _EVENT_TIME_COLUMN.items()}
    recorded = np.isfinite(times[event])
    happened = recorded.copy()
    if event != "liftoff":
        for other in TERMINAL_EVENTS:
            if other != event:
                happened &= ~(np.isfinite(times[other]) & (times[other] < times[event]))
    exits = np.asarray(exits, dtype=object)
    stopped_early = np.zeros(happened.size, dtype=bool)
    for stop in NON_TERMINAL_EVENTS:
        if stop != event:
            stopped_early |= (exits == stop) & np.isfinite(times[stop])
    known = ~stopped_early | recorded
    return happened & known, known


def _coarse_exit(events):
    """Exit mode of the coarse scan: the last event searched (an overturn or a pitch-over
    always follows a lift-off, and a tip-up after either does not count, so one rollout
    answers them all)."""
    for event in ("overturn", "pitchover", "tipup", "liftoff"):
        if event in events:
            return event


def find_critical_throttles(configurations, events=DEFAULT_EVENTS, throttle_range=DEFAULT_THROTTLE_RANGE,
                            coarse_step=DEFAULT_COARSE_STEP, tolerance=DEFAULT_TOLERANCE,
                            dt_s=THESIS_DT_S, overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG,
                            n_threads=None, model=DEFAULT_MODEL, integrator=None):
    """Find, per configuration and event, the smallest peak throttle at which the event occurs.

    The coarse scan runs every configuration once per scan throttle, stopping at the
    last event searched; each bisection probe then stops at the event its search is
    for. No window of throttles showing the event that is wider than ``coarse_step``
    lies unseen below the reported threshold (see the module's docstring).

    Parameters
    ----------
    configurations : sequence of Configuration
    events : sequence of str
        Any of ``EVENTS``: "liftoff" (a tire leaves the ground), "overturn" (|roll|
        beyond ``overturn_roll_deg`` before any pitch-over), "pitchover" (|pitch|
        beyond 90 deg before any overturn), "tipup" (the three tires of one side off
        the ground at once, before any overturn or pitch-over). Default
        ``DEFAULT_EVENTS``.
    throttle_range : (float, float)
        Peak throttles searched (dimensionless; x motor no-load speed = commanded
        axle speed, rpm).
    coarse_step : float
        Largest spacing of the coarse scan, throttle: the widest event window that
        can go unseen below the reported threshold.
    tolerance : float
        Half-width of the final bracket, throttle (0.001 = 0.5 rpm of axle speed at
        motor_no_load_speed_rpm = 500 rpm, the thesis vehicle).
    dt_s : float
        Integration step, s.
    overturn_roll_deg : float
        |roll| that counts as overturned, deg.
    n_threads : int, optional
        Numba threads.
    model : str
        Model variant of every probe (``kernels.models.VARIANTS``); the overrides are
        checked against its parameters.
    integrator : str, optional
        Integrator of every probe (default: the variant's).

    Returns
    -------
    SearchResult
        ``envelope`` has per (configuration, event): ``outcome``, ``non_monotone``,
        ``n_transitions``, ``transitions``, ``interrupted_by``, ``critical_throttle``
        (bracket midpoint), its bracket and tolerance,
        ``critical_commanded_axle_speed_rpm``, ``event_time_s`` and the lift-off
        quantities of the lowest probe that showed the event (``AT_EVENT_COLUMNS``:
        which tire lifted first, wheel speeds rpm, forward speed in/s, lateral
        acceleration g, roll deg). Null where the outcome is not ``found``.
    """
    configurations = list(configurations)
    events = tuple(dict.fromkeys((events,) if isinstance(events, str) else events))
    check_run_settings(dt_s, overturn_roll_deg)
    check_search_settings(throttle_range, coarse_step, tolerance, events)
    integrator = resolve_integrator(model, integrator)
    n_max_rpm = _check_configurations(configurations, dt_s, model)

    n_configs = len(configurations)
    unit_config = np.repeat(np.arange(n_configs), len(events))
    unit_event = np.tile(np.asarray(events, dtype=object), n_configs)
    n_units = unit_config.size
    grid = coarse_throttles(throttle_range, coarse_step)
    rounds = []  # one (probe configurations, throttles, exits, purposes, summary) per batch

    def run(probe_configs, throttles, exits, purposes):
        summary = _run_round(configurations, probe_configs, throttles, exits, dt_s,
                             overturn_roll_deg, n_threads, model, integrator)
        rounds.append((np.asarray(probe_configs), np.asarray(throttles), list(exits),
                       list(purposes), summary))
        return summary

    n_coarse = n_configs * grid.size
    coarse_exits = [_coarse_exit(events)] * n_coarse
    summary = run(np.repeat(np.arange(n_configs), grid.size), np.tile(grid, n_configs),
                  coarse_exits, ["coarse scan"] * n_coarse)
    seen_by_event = {event: _seen(summary, event, coarse_exits)[0].reshape(n_configs, grid.size)
                     for event in events}

    outcome = np.empty(n_units, dtype=object)
    low = np.full(n_units, np.nan)
    high = np.full(n_units, np.nan)
    high_row = [None] * n_units  # summary row (a Series) of the lowest probe with the event
    for u in range(n_units):
        c = unit_config[u]
        seen = seen_by_event[unit_event[u]][c]
        if not seen.any():
            outcome[u] = "no_event"  # no bracket: the searched range is in throttle_range_high
            continue
        first = int(np.argmax(seen))
        high[u] = grid[first]
        high_row[u] = summary.iloc[c * grid.size + first]
        if first == 0:
            outcome[u] = "below_range"
        else:
            outcome[u] = "found"
            low[u] = grid[first - 1]

    while True:
        open_units = np.flatnonzero((outcome == "found") & (high - low > 2.0 * tolerance * (1 + 1e-9)))
        if open_units.size == 0:
            break
        mid = 0.5 * (low[open_units] + high[open_units])
        exits = list(unit_event[open_units])
        summary = run(unit_config[open_units], mid, exits, [f"bisection {e}" for e in exits])
        seen_mid = {event: _seen(summary, event, exits)[0] for event in events}
        for i, u in enumerate(open_units):
            if seen_mid[unit_event[u]][i]:
                high[u] = mid[i]
                high_row[u] = summary.iloc[i]
            else:
                low[u] = mid[i]

    probes = _probe_frame(configurations, rounds)
    transitions = _transition_frame(probes, events, n_max_rpm)
    envelope = _envelope_frame(configurations, unit_config, unit_event, outcome, low, high, high_row,
                               n_max_rpm, probes, transitions, throttle_range)
    return SearchResult(envelope, probes, len(rounds), len(probes), transitions)


def _probe_frame(configurations, rounds):
    inputs = configuration_frame(configurations)
    parts = []
    for number, (probe_configs, throttles, exits, purposes, summary) in enumerate(rounds):
        head = inputs.iloc[probe_configs].reset_index(drop=True)
        head["round"] = number
        head["purpose"] = purposes
        head["peak_throttle"] = throttles
        head["exit_at"] = exits
        for event in EVENTS:
            seen, known = _seen(summary, event, exits)
            head[f"{event}_seen"] = (seen if known.all() else
                                     pd.array([bool(s) if k else None for s, k in zip(seen, known)],
                                              dtype="boolean"))
        parts.append(pd.concat([head, summary], axis=1))
    probes = pd.concat(parts, ignore_index=True)
    for event in (*TERMINAL_EVENTS, "tipup"):  # may be unknown: one dtype whatever the rounds held
        probes[f"{event}_seen"] = probes[f"{event}_seen"].astype("boolean")
    return probes


def _transition_frame(probes, events, n_max_rpm):
    """Every change of an event's presence between neighbouring probed throttles of a configuration.

    Rows are ordered by configuration, then event (in ``events`` order), then throttle.
    """
    frames = []
    for order, event in enumerate(events):
        known = probes[probes[f"{event}_seen"].notna()]
        known = known.sort_values(["configuration_id", "peak_throttle"], kind="stable")
        known = known.drop_duplicates(["configuration_id", "peak_throttle"]).reset_index(drop=True)
        config = known["configuration_id"].to_numpy(np.int64)
        throttle = known["peak_throttle"].to_numpy(float)
        seen = known[f"{event}_seen"].to_numpy(bool)
        i = np.flatnonzero((config[1:] == config[:-1]) & (seen[1:] != seen[:-1]))
        onset = seen[i + 1]
        without = known.iloc[np.where(onset, i, i + 1)]
        rpm = n_max_rpm[config[i]]
        frames.append(pd.DataFrame({
            "configuration_id": config[i], "event": event,
            "kind": np.where(onset, "onset", "end").astype(object),
            "throttle_below": throttle[i], "throttle_above": throttle[i + 1],
            "axle_speed_below_rpm": throttle[i] * rpm, "axle_speed_above_rpm": throttle[i + 1] * rpm,
            "status_without_event": _statuses_without(without, event),
            "_order": order}))
    frame = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=[*TRANSITION_COLUMNS, "_order"])
    frame = frame.sort_values(["configuration_id", "_order", "throttle_below"], kind="stable")
    frame = frame.reset_index(drop=True)[list(TRANSITION_COLUMNS)]
    return frame.astype({"configuration_id": "int64", "event": object, "kind": object,
                         "status_without_event": object})


def _statuses_without(probes, event):
    """What each probe (row) that did not show ``event`` did instead, as ``interrupted_by``
    says it: "divergence", the first other terminal event it showed, or "plan end"."""
    result = np.full(len(probes), "plan end", dtype=object)
    decided = np.zeros(len(probes), dtype=bool)
    diverged = (probes["status"] == "diverged").to_numpy()
    result[diverged] = "divergence"
    decided |= diverged
    for other in TERMINAL_EVENTS:
        if other == event:
            continue
        seen = probes[f"{other}_seen"].fillna(False).to_numpy(bool) & ~decided
        result[seen] = other
        decided |= seen
    return result


def _transition_text(part):
    return "; ".join(f"{kind} {below:.4f}-{above:.4f}" for kind, below, above in
                     zip(part["kind"], part["throttle_below"], part["throttle_above"]))


def _nullable(values):
    """float64 with NaN for a missing value (the tables' one convention for numbers)."""
    return np.array([np.nan if v is None else float(v) for v in values], dtype=np.float64)


def _envelope_frame(configurations, unit_config, unit_event, outcome, low, high, high_row, n_max_rpm,
                    probes, transitions, throttle_range):
    inputs = configuration_frame(configurations)
    frame = inputs.iloc[unit_config].reset_index(drop=True)
    found = outcome == "found"
    critical = np.where(found, 0.5 * (low + high), np.nan)
    by_unit = {key: part for key, part in transitions.groupby(["configuration_id", "event"], sort=False)}
    empty = transitions.iloc[0:0]
    unit_transitions = [by_unit.get((int(c), e), empty) for c, e in zip(unit_config, unit_event)]
    frame["event"] = unit_event
    frame["outcome"] = outcome
    frame["non_monotone"] = [bool((part["kind"] == "end").any()) for part in unit_transitions]
    frame["n_transitions"] = [len(part) for part in unit_transitions]
    frame["transitions"] = [_transition_text(part) if len(part) else None for part in unit_transitions]
    frame["interrupted_by"] = [
        ", ".join(dict.fromkeys(part.loc[part["kind"] == "end", "status_without_event"])) or None
        for part in unit_transitions]
    frame["critical_throttle"] = _nullable(critical)
    frame["critical_throttle_tolerance"] = _nullable(np.where(found, 0.5 * (high - low), np.nan))
    frame["critical_throttle_low"] = _nullable(low)
    frame["critical_throttle_high"] = _nullable(high)
    frame["critical_commanded_axle_speed_rpm"] = _nullable(critical * n_max_rpm[unit_config])
    event_time = [row[_EVENT_TIME_COLUMN[e]] if f else np.nan
                  for row, e, f in zip(high_row, unit_event, found)]
    frame["event_time_s"] = _nullable(event_time)
    for name in AT_EVENT_COLUMNS:
        values = [row[name] if f else None for row, f in zip(high_row, found)]
        frame[name] = values if name == "first_liftoff_tire" else _nullable(values)
    frame["tires_lifted"] = [
        "/".join(t for t in layout.TIRES if np.isfinite(row[f"liftoff_time_{t}_s"])) if f else None
        for row, f in zip(high_row, found)]
    frame["throttle_range_low"] = float(throttle_range[0])
    frame["throttle_range_high"] = float(throttle_range[1])
    frame["search_limit_axle_speed_rpm"] = float(throttle_range[1]) * n_max_rpm[unit_config]
    coarse = probes["round"] == 0
    coarse_counts = probes[coarse].groupby("configuration_id").size()
    coarse_diverged = probes[coarse & (probes["status"] == "diverged")].groupby("configuration_id").size()
    bisect = probes[~coarse]
    bisect_counts = bisect.groupby(["configuration_id", "exit_at"]).size()
    bisect_diverged = bisect[bisect["status"] == "diverged"].groupby(["configuration_id", "exit_at"]).size()
    keys = list(zip(frame["configuration_id"], frame["event"]))
    frame["n_probes"] = [int(coarse_counts.get(c, 0) + bisect_counts.get((c, e), 0)) for c, e in keys]
    frame["n_diverged_probes"] = [int(coarse_diverged.get(c, 0) + bisect_diverged.get((c, e), 0))
                                  for c, e in keys]
    return frame


def envelope_columns():
    """Column names of ``SearchResult.envelope`` after the configuration's own columns."""
    return ("event", "outcome", "non_monotone", "n_transitions", "transitions", "interrupted_by",
            "critical_throttle", "critical_throttle_tolerance", "critical_throttle_low",
            "critical_throttle_high", "critical_commanded_axle_speed_rpm", "event_time_s",
            *AT_EVENT_COLUMNS, "tires_lifted", "throttle_range_low", "throttle_range_high",
            "search_limit_axle_speed_rpm", "n_probes", "n_diverged_probes")
