"""Rollover on a side slope: critical speeds of the J-turn, circle and straight traverse against
cross-slope and CG height, and the static tilt-table angle against CG height.

The ground is a plane through the origin with cross-slope theta (``terrain_cross_slope_deg``,
``sweeper.model.terrain.Terrain("plane", 0, theta)``): it rises toward +y, so at heading 0
(driving along +x, across the slope) the vehicle's right side (+y, body z down) is uphill.
Each maneuver starts there at rest, standing on the plane at heading 0:

- the turning plans (``jturn``, ``circle``) turn one way, toward the side they drive less:
  ``jturn`` cuts its right side first and ``circle`` drives only its left, so both turn
  right, toward +y, uphill (``turn_direction`` "uphill"); their mirror images
  (``*_mirrored``) turn left, downhill. ``turn_direction`` is read from the plan (the
  side with the larger time integral of throttle is the outside of the turn) and checked
  on a trajectory (``checks.parquet``: the heading grows in a right turn, and y with it on
  level ground);
- ``straight`` (the listing's plan01) drives both sides alike along x, across the slope
  (``turn_direction`` "none").

Every maneuver is followed by the envelope study's settle phase (2 s, throttle held). The
model is ``physical`` (the listing's ``thesis`` variant has no cross-slope) with its
default integrator (rk4) at the thesis's 1 ms. For every maneuver x direction x slope x
CG height above the axle, ``sweeper.analysis.search.find_critical_throttles`` finds the
lowest peak throttle (x 500 rpm = commanded axle speed) at which a tire lifts off, a side
tips up and the vehicle overturns, to +-0.001 throttle (0.5 rpm).

Writes into the output folder (``studies.common.StudyFolder``: it refuses files it did
not write and replaces its own), every Parquet file with the provenance in its footer:

- ``side_slope.parquet``: one row per maneuver x direction x slope x CG height x event:
  the configuration's columns (``maneuver``, ``base_maneuver``, ``turn_direction``, the
  terrain's parameters, ``cg_height_above_axle_in``), ``outcome`` (``found``; ``no_event``:
  not up to the top of the searched range; ``below_range``: already at its bottom), the
  critical throttle and commanded axle speed (null unless found), ``reading`` (the
  same in words) and the search's other columns (``sweeper.analysis.search``);
- ``tilt_table.parquet``: per CG height the static stability factor, the rigid
  tilt-table angle atan(SSF), the angle corrected for the tires' compliance (torus, the
  default tire), the simulated tilt table's angle (the plane tilted at 0.5 deg/s), the
  sliding angle atan(mu) and the lowest studied slope at which the vehicle tipped at rest;
- ``checks.parquet``: one trajectory per slope x CG height x run (at rest with the
  motors off, each maneuver at ``CHECK_PEAK_THROTTLE``, and the straight plan even when
  it is not searched): heading at the turn's start and its change over the turn, y's
  change, downhill drift, the downhill creep speed measured at rest against the friction
  law's V_l tan(theta) / mu, the tires' starting load and the uphill side's lowest;
- ``figures/critical_speed_vs_slope.png``, ``figures/tilt_table.png``,
  ``figures/straight_traverse.png``;
- ``summary.md``: provenance, settings, sentences computed from the run, the tables.

Run: ``python -m studies.side_slope --out DIR [--quick]`` (``--help`` for options).
"""

import argparse
import dataclasses
import math
import re
import sys
import time

import numpy as np
import pandas as pd
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from kernels.layout import TIRES
from sweeper.analysis.search import (
    DEFAULT_THROTTLE_RANGE,
    DEFAULT_TOLERANCE,
    EVENTS,
    Configuration,
    find_critical_throttles,
)
from sweeper.analysis.tilt_table import (
    cg_height_above_ground_in,
    compliant_tipping_angle_deg,
    rigid_tipping_angle_deg,
    simulated_tipping_angle_deg,
    static_stability_factor,
    track_in,
)
from sweeper.model.maneuvers import MIRROR_SUFFIX, SETTLE_THROTTLES, Plan, plan_named, with_settle
from sweeper.model.rollout import Rollout, resolve_integrator
from sweeper.model.terrain import Terrain
from sweeper.model.vehicle import vehicle_parameters
from sweeper.run.simulation import trajectories
from sweeper.sweeps.provenance import markdown_header, provenance, write_parquet

from .common import THESIS_CG_HEIGHT_ABOVE_AXLE_IN, StudyFolder, parse_values, resolve_maneuver
from .rollover_envelope import (
    DEFAULT_COARSE_STEP,
    DEFAULT_SETTLE_S,
    DEFAULT_SETTLE_THROTTLE,
    EVENT_NAMES,
    model_overrides,
)

STUDY = "studies.side_slope"
MODEL = "physical"
"""The variant with a cross-slope: ``thesis`` has the listing's ground only."""
SLOPE = "terrain_cross_slope_deg"
CG = "cg_height_above_axle_in"
RPM = "critical_commanded_axle_speed_rpm"

DEFAULT_SLOPES_DEG = (0.0, 5.0, 10.0, 15.0, 20.0, 25.0)
DEFAULT_CG_HEIGHTS_IN = (4.0, 7.0, 10.0)
"""Heights of G above the axle plane (``cg_z_in`` = -height): 10 in is the thesis's; the
default hull encloses G for heights in (-1, 12) in."""
DEFAULT_MANEUVERS = ("jturn", "circle", "straight")
DEFAULT_EVENTS = ("liftoff", "tipup", "overturn")
QUICK_SLOPES_DEG = (0.0, 10.0)
QUICK_CG_HEIGHTS_IN = (10.0,)
QUICK_MANEUVERS = ("jturn",)

CHECK_PEAK_THROTTLE = 0.5
"""Peak throttle of the trajectory checks (250 rpm with the thesis's motor): below every
maneuver's lift-off on level ground, so a turn's direction is seen on a vehicle still on
its wheels."""
CHECK_EVERY = 20  # trajectory rows every 20 ms: headings and drifts, not tire transients
CREEP_AVERAGE_S = 1.0
"""The creep speed at rest is averaged over the run's last second: the roll wobble the
start leaves decays slowly (docs: tests/test_terrain.py)."""
UPHILL, DOWNHILL, NO_TURN = "uphill", "downhill", "none"
RIGHT_TIRES = tuple(t for t in TIRES if t.startswith("R"))
"""The right side's tires: the uphill side at heading 0."""
DIRECTION_TEXT = {UPHILL: "turning uphill", DOWNHILL: "turning downhill", NO_TURN: "no turn"}
EVENT_STYLE = {"liftoff": dict(marker="o", ls="-"), "tipup": dict(marker="s", ls="--"),
               "overturn": dict(marker="^", ls=":"), "pitchover": dict(marker="D", ls="-.")}


# --------------------------------------------------------------------------- maneuvers and directions

def harder_driven_side(plan):
    """'left', 'right' or None: the side with the larger time integral of throttle (the
    outside of the turn: a skid-steer turns away from the side it drives harder)."""
    times, left, right = plan.as_arrays()
    excess = float(np.sum(0.5 * ((left - right)[1:] + (left - right)[:-1]) * np.diff(times)))
    if abs(excess) < 1e-12:
        return None
    return "left" if excess > 0 else "right"


def turn_direction(plan):
    """'uphill', 'downhill' or 'none' for ``plan`` started at heading 0 on a plane rising toward +y.

    A harder-driven left turns the vehicle right, toward +y (body y points right, z
    down): uphill. The label is the plan's; ``checks.parquet`` holds the measured turn.
    """
    side = harder_driven_side(plan)
    if side is None:
        return NO_TURN
    return UPHILL if side == "left" else DOWNHILL


def _mirror(plan):
    """The plan with left and right swapped, named without a double mirror suffix."""
    mirrored = plan.mirrored()
    if plan.name.endswith(MIRROR_SUFFIX):
        mirrored = dataclasses.replace(mirrored, name=plan.name.removesuffix(MIRROR_SUFFIX))
    return mirrored


def maneuver_variants(plans):
    """Each plan and, for a turning plan, its mirror image: [(plan, base name, direction)],
    uphill before downhill, each plan once."""
    variants, seen = [], set()
    for plan in plans:
        base = plan.name.removesuffix(MIRROR_SUFFIX)
        pair = [plan] if harder_driven_side(plan) is None else [plan, _mirror(plan)]
        for member in sorted(pair, key=lambda p: turn_direction(p) != UPHILL):
            if member.name not in seen:
                seen.add(member.name)
                variants.append((member, base, turn_direction(member)))
    return variants


def check_slopes(slopes_deg):
    slopes = tuple(dict.fromkeys(float(s) for s in slopes_deg))
    bad = [s for s in slopes if not 0.0 <= s < 90.0]
    if bad or not slopes:
        raise ValueError(f"--slopes: cross-slopes must be in [0, 90) deg (the plane rises toward +y; the "
                         f"mirrored plans cover the other side), got {bad[0] if bad else 'none'}")
    return slopes


def configuration_overrides(slope_deg, cg_height_in):
    """A configuration's parameters: the plane's (``Terrain.parameters``), the CG height,
    and the hull's top raised with G where needed (``rollover_envelope.HULL_RULE``)."""
    overrides = {**Terrain("plane", 0.0, float(slope_deg)).parameters(MODEL), CG: float(cg_height_in)}
    return model_overrides(overrides, MODEL)


# --------------------------------------------------------------------------- the study

@dataclasses.dataclass
class SideSlopeStudy:
    """What ``run_study`` produced: the tables, the files written, the timings (s)."""

    envelope: pd.DataFrame
    tilt: pd.DataFrame
    checks: pd.DataFrame
    files: list
    timings_s: dict
    n_rollouts: int
    summary: str = ""


def run_study(out_dir, maneuvers=DEFAULT_MANEUVERS, slopes_deg=DEFAULT_SLOPES_DEG,
              cg_heights_in=DEFAULT_CG_HEIGHTS_IN, events=DEFAULT_EVENTS, throttle_range=DEFAULT_THROTTLE_RANGE,
              coarse_step=DEFAULT_COARSE_STEP, tolerance=DEFAULT_TOLERANCE, settle_s=DEFAULT_SETTLE_S,
              settle_throttle=DEFAULT_SETTLE_THROTTLE, check_peak_throttle=CHECK_PEAK_THROTTLE,
              n_threads=None, out=sys.stdout):
    """Search every maneuver x direction x slope x CG height, run the tilt tables and the
    checks, write the tables, figures and summary.md into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder (created if missing; only this study's earlier outputs may be in it).
    maneuvers : sequence of str or Plan
        Plan names or Plans without a settle phase; a turning plan is run mirrored too.
    slopes_deg : sequence of float
        Cross-slopes, deg, in [0, 90): the plane rises toward +y.
    cg_heights_in : sequence of float
        Heights of G above the axle plane, in (the thesis vehicle: 10).
    events, throttle_range, coarse_step, tolerance
        Search settings (``sweeper.analysis.search.find_critical_throttles``).
    settle_s, settle_throttle
        Settle phase after each maneuver (``sweeper.model.maneuvers.with_settle``).
    check_peak_throttle : float
        Peak throttle of the trajectory checks.
    n_threads : int, optional
        Numba threads.
    """
    started = time.perf_counter()
    slopes = check_slopes(slopes_deg)
    heights = tuple(dict.fromkeys(float(h) for h in cg_heights_in))
    plans = [resolve_maneuver(m) if isinstance(m, str) else m for m in maneuvers]
    variants = [(with_settle(plan, settle_s, settle_throttle), base, direction)
                for plan, base, direction in maneuver_variants(plans)]
    events = tuple(dict.fromkeys(events))
    arguments = {"maneuvers": [_plan_record(plan, direction) for plan, _, direction in variants],
                 "slopes_deg": list(slopes), "cg_heights_in": list(heights), "events": list(events),
                 "throttle_range": list(throttle_range), "coarse_step": coarse_step, "tolerance": tolerance,
                 "settle_s": settle_s, "settle_throttle": settle_throttle,
                 "check_peak_throttle": check_peak_throttle, "n_threads": n_threads}
    record = provenance(STUDY, arguments, model=MODEL)
    folder = StudyFolder(out_dir, STUDY, record)

    labels, configurations = [], []
    for plan, base, direction in variants:
        for slope in slopes:
            for height in heights:
                overrides = configuration_overrides(slope, height)
                vehicle_parameters(overrides, f"{plan.name}, slope {slope:g} deg, CG {height:g} in", MODEL)
                configurations.append(Configuration(plan, overrides))
                labels.append((base, direction))
    result = find_critical_throttles(configurations, events, throttle_range, coarse_step, tolerance,
                                     n_threads=n_threads, model=MODEL)
    envelope = envelope_table(result.envelope, labels)
    searched = time.perf_counter()

    checks, straight_histories = run_checks(variants, slopes, heights, check_peak_throttle)
    checked = time.perf_counter()
    tilt = tilt_table(heights, slopes, checks)
    tilted = time.perf_counter()

    files = [write_parquet(envelope, folder.path("side_slope.parquet"), record),
             write_parquet(tilt, folder.path("tilt_table.parquet"), record),
             write_parquet(checks, folder.path("checks.parquet"), record)]
    files.append(critical_speed_figure(envelope, folder.path("figures/critical_speed_vs_slope.png")))
    files.append(tilt_table_figure(tilt, slopes, folder.path("figures/tilt_table.png")))
    files.append(straight_traverse_figure(straight_histories, folder.path("figures/straight_traverse.png"),
                                          check_peak_throttle))
    finished = time.perf_counter()
    timings = {"search_s": searched - started, "checks_s": checked - searched, "tilt_table_s": tilted - checked,
               "outputs_s": finished - tilted, "total_s": finished - started}
    study = SideSlopeStudy(envelope, tilt, checks, files, timings, result.n_rollouts)
    text = summary_text(study, variants, slopes, heights, throttle_range, coarse_step, tolerance)
    study.summary = text
    summary_path = folder.path("summary.md")
    summary_path.write_text("\n".join(["# Rollover on a side slope", "", *markdown_header(record), "", text]) + "\n")
    study.files.append(summary_path)
    print(headline_text(study), file=out)
    return study


def _plan_record(plan, direction):
    return {"name": plan.name, "turn_direction": direction, "times_s": list(plan.times_s),
            "left": list(map(float, plan.left)), "right": list(map(float, plan.right)),
            "settle_s": plan.settle_s, "settle_throttle": plan.settle_throttle}


def envelope_table(envelope, labels):
    """The search's envelope with ``model``, ``integrator``, ``base_maneuver``,
    ``turn_direction`` after ``maneuver`` and ``reading`` after the critical speed."""
    frame = envelope.copy()
    ids = frame["configuration_id"].to_numpy()
    at = list(frame.columns).index("maneuver") + 1
    frame.insert(at, "turn_direction", pd.array([labels[i][1] for i in ids], dtype="str"))
    frame.insert(at, "base_maneuver", pd.array([labels[i][0] for i in ids], dtype="str"))
    frame.insert(1, "integrator", pd.array([resolve_integrator(MODEL)] * len(frame), dtype="str"))
    frame.insert(1, "model", pd.array([MODEL] * len(frame), dtype="str"))
    frame.insert(list(frame.columns).index(RPM) + 1, "reading",
                 pd.array([reading(row) for _, row in frame.iterrows()], dtype="str"))
    return frame


def _rpm_per_throttle(row):
    return float(row["search_limit_axle_speed_rpm"]) / float(row["throttle_range_high"])


def floor_rpm(row):
    """Commanded axle speed of the lowest throttle searched, rpm."""
    return float(row["throttle_range_low"]) * _rpm_per_throttle(row)


def reading(row):
    """An envelope row's critical speed in words."""
    if row["outcome"] == "found":
        return f"{float(row[RPM]):.1f} rpm" + (" (non-monotone: the first onset)" if row["non_monotone"] else "")
    if row["outcome"] == "below_range":
        return f"at or below {floor_rpm(row):.0f} rpm (the lowest throttle searched)"
    return f"not within the searched range (none up to {float(row['search_limit_axle_speed_rpm']):.0f} rpm)"


# --------------------------------------------------------------------------- trajectory checks

def rest_plan(duration_s):
    return Plan("rest", (0.0, float(duration_s)), (0.0, 0.0), (0.0, 0.0),
                "motors off (zero throttle) on the slope, from rest")


def turn_start_s(plan):
    """The first time the plan drives its sides differently (NaN for a plan that never does)."""
    times, left, right = plan.as_arrays()
    differ = np.flatnonzero(left != right)
    if differ.size == 0:
        return math.nan
    first = int(differ[0])
    return float(times[max(first - 1, 0)])


def headings_deg(history):
    """Heading (yaw of the body x axis about the vertical, deg, unwrapped) over a trajectory:
    0 along +x, +90 toward +y (uphill)."""
    q0, q1, q2, q3 = (history[c].to_numpy() for c in ("q0", "q1", "q2", "q3"))
    return np.degrees(np.unwrap(np.arctan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3))))


def predicted_creep_speed_ips(params, slope_deg):
    """The listing's lateral friction mu N min(|v| / V_l, 1) holds m sin(theta) only while
    sliding at v = V_l tan(theta) / mu (no stiction); NaN above the sliding angle atan(mu)."""
    mu = params["tire_adhesion_coeff"] * params["terrain_friction_scale"]
    ratio = math.tan(math.radians(slope_deg)) / mu
    return params["lateral_saturation_speed_ips"] * ratio if ratio < 1.0 else math.nan


def measure_check(history, plan, params, slope_deg):
    """What one check trajectory did: its events, its turn and its drift down the slope."""
    summary = history.attrs["summary"]
    t = history["t_s"].to_numpy()
    y = history["y_in"].to_numpy()
    heading = headings_deg(history)
    start = turn_start_s(plan)
    i0 = int(np.searchsorted(t, start)) if np.isfinite(start) else None
    if i0 is not None and i0 >= t.size:  # it overturned before the turn
        i0 = None
    beta = math.radians(slope_deg)
    downhill_ips = -history["yd_ips"].to_numpy() * math.cos(beta) + history["zd_ips"].to_numpy() * math.sin(beta)
    last = t >= t[-1] - CREEP_AVERAGE_S
    return {
        "status": summary["status"],
        "first_liftoff_time_s": float(summary["first_liftoff_time_s"]),
        "first_liftoff_tire": summary["first_liftoff_tire"],
        "tipup_time_s": float(summary["tipup_time_s"]),
        "overturn_time_s": float(summary["overturn_time_s"]),
        "max_abs_roll_deg": float(summary["max_abs_roll_deg"]),
        "initial_normal_force_lbf": float(history[[f"normal_force_{t}_lbf" for t in TIRES]].iloc[0].mean()),
        "min_right_side_normal_force_lbf": min(float(summary[f"min_normal_force_{t}_lbf"]) for t in RIGHT_TIRES),
        "end_time_s": float(t[-1]),
        "turn_start_s": start,
        "heading_at_turn_start_deg": float(heading[i0]) if i0 is not None else math.nan,
        "heading_change_in_turn_deg": float(heading[-1] - heading[i0]) if i0 is not None else math.nan,
        "y_change_in_turn_in": float(y[-1] - y[i0]) if i0 is not None else math.nan,
        "heading_at_end_deg": float(heading[-1]),
        "downhill_drift_in": float(y[0] - y[-1]),
        "downhill_speed_last_second_ips": float(np.mean(downhill_ips[last])),
        "predicted_creep_speed_ips": predicted_creep_speed_ips(params, slope_deg),
    }


def run_checks(variants, slopes, heights, peak_throttle):
    """One trajectory per slope x CG height x run: at rest (motors off, as long as the longest
    plan) and each maneuver variant at ``peak_throttle``, each stopped at an overturn.

    The straight plan is run even when it is not searched (``searched`` False): its drift
    is where a turn's straight leg points.

    Returns a frame (one row per run, ``measure_check``'s columns) and the straight plan's
    histories at the CG height nearest the thesis's ({plan name: {slope: history}}).
    """
    runs = list(variants)
    searched = {plan.name for plan, _, _ in variants}
    if all(direction != NO_TURN for _, _, direction in variants):
        # the straight plan's drift explains where a turn's straight leg points: always run it
        first = variants[0][0]
        runs.append((with_settle(plan_named("straight"), first.settle_s, first.settle_throttle), "straight", NO_TURN))
    runs.insert(0, (rest_plan(max(plan.duration_s for plan, _, _ in runs)), "rest", NO_TURN))
    rows, rollouts = [], []
    for plan, base, direction in runs:
        for slope in slopes:
            for height in heights:
                overrides = configuration_overrides(slope, height)
                peak = 1.0 if base == "rest" else float(peak_throttle)
                rows.append({"run": "at rest" if base == "rest" else "maneuver", "maneuver": plan.name,
                             "searched": plan.name in searched,
                             "base_maneuver": base, "turn_direction": direction, SLOPE: slope, CG: height,
                             "peak_throttle": peak if base != "rest" else 0.0, "plan": plan,
                             "overrides": overrides})
                rollouts.append(Rollout(plan, peak, overrides, exit_at="overturn", model=MODEL))
    histories = trajectories(rollouts, every=CHECK_EVERY)
    nearest = _nearest(heights, THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
    straight = {}
    for row, history in zip(rows, histories):
        params = vehicle_parameters(row.pop("overrides"), model=MODEL)
        plan = row.pop("plan")
        row["commanded_axle_speed_rpm"] = row["peak_throttle"] * params["motor_no_load_speed_rpm"]
        row.update(measure_check(history, plan, params, row[SLOPE]))
        if row["base_maneuver"] != "rest" and row["turn_direction"] == NO_TURN and row[CG] == nearest:
            straight.setdefault(row["maneuver"], {})[row[SLOPE]] = history
    frame = pd.DataFrame(rows)
    frame.insert(0, "model", MODEL)
    return frame, straight


def _nearest(values, target):
    values = np.asarray(sorted(values), dtype=float)
    return float(values[np.argmin(np.abs(values - target))])


# --------------------------------------------------------------------------- tilt table

def tilt_table(heights, slopes, checks):
    """Per CG height: the static tipping angles (``sweeper.analysis.tilt_table``), the sliding
    angle, and the lowest studied slope at which the vehicle tipped up at rest (NaN: none)."""
    rows = []
    rest = checks[checks["run"] == "at rest"]
    for height in heights:
        overrides = configuration_overrides(0.0, height)
        params = vehicle_parameters(overrides, model=MODEL)
        mu = params["tire_adhesion_coeff"] * params["terrain_friction_scale"]
        tipped = rest[(rest[CG] == height) & np.isfinite(rest["tipup_time_s"])]
        rows.append({
            CG: height,
            "cg_height_above_ground_in": cg_height_above_ground_in(params),
            "track_in": track_in(params),
            "static_stability_factor": static_stability_factor(params),
            "rigid_tipping_angle_deg": rigid_tipping_angle_deg(params),
            "compliant_tipping_angle_deg": compliant_tipping_angle_deg(params, "torus"),
            "simulated_tipping_angle_deg": simulated_tipping_angle_deg(model_overrides({CG: height}, MODEL)),
            "sliding_angle_deg": math.degrees(math.atan(mu)),
            "tire_shape": "torus",
            "lowest_slope_tipped_at_rest_deg": float(tipped[SLOPE].min()) if len(tipped) else math.nan,
            "highest_slope_at_rest_deg": float(max(slopes)),
        })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- figures

def _values(envelope_rows):
    """(slopes, rpm) of envelope rows, an event at or below the range's bottom drawn at it,
    none in the range as a gap."""
    part = envelope_rows.sort_values(SLOPE)
    rpm = [float(r[RPM]) if r["outcome"] == "found" else floor_rpm(r) if r["outcome"] == "below_range"
           else np.nan for _, r in part.iterrows()]
    return part[SLOPE].to_numpy(float), np.asarray(rpm, float), (part["outcome"] == "below_range").to_numpy()


def critical_speed_figure(envelope, path):
    """Critical commanded axle speed against cross-slope: a column per maneuver, a row per
    turn direction, a colour per CG height, a line style and marker per event."""
    bases = list(dict.fromkeys(envelope["base_maneuver"]))
    directions = [d for d in (UPHILL, DOWNHILL, NO_TURN) if (envelope["turn_direction"] == d).any()]
    rows = [d for d in directions if d != NO_TURN] or [NO_TURN]
    heights = sorted(envelope[CG].unique())
    colours = dict(zip(heights, colormaps["viridis"](np.linspace(0.0, 0.8, len(heights)))))
    events = list(dict.fromkeys(envelope["event"]))
    first = envelope.iloc[0]
    floor, limit = floor_rpm(first), float(first["search_limit_axle_speed_rpm"])
    width_in = max(6.5, 4.2 * len(bases))
    fig = Figure(figsize=(width_in, 3.4 * len(rows) + 1.4), layout="constrained")
    axes = fig.subplots(len(rows), len(bases), squeeze=False, sharex=True, sharey=True)
    for j, base in enumerate(bases):
        turning = (envelope.loc[envelope["base_maneuver"] == base, "turn_direction"] != NO_TURN).any()
        for i, row_direction in enumerate(rows):
            ax = axes[i, j]
            direction = row_direction if turning else NO_TURN
            if not turning and i > 0:
                ax.set_axis_off()
                continue
            part = envelope[(envelope["base_maneuver"] == base) & (envelope["turn_direction"] == direction)]
            name = part["maneuver"].iloc[0] if len(part) else base
            ax.set_title(f"{name}: {DIRECTION_TEXT[direction]}", fontsize=10)
            for height in heights:
                for event in events:
                    rows_ = part[(part[CG] == height) & (part["event"] == event)]
                    if rows_.empty:
                        continue
                    x, y, low = _values(rows_)
                    style = EVENT_STYLE[event]
                    ax.plot(x, y, color=colours[height], ls=style["ls"], lw=1.3)
                    ax.plot(x[~low], y[~low], color=colours[height], marker=style["marker"], ls="none", ms=5)
                    ax.plot(x[low], y[low], color=colours[height], marker=style["marker"], ls="none", ms=7,
                            mfc="white", mew=1.4)
            ax.axhline(floor, color="grey", lw=0.8, ls="-.")
            ax.axhline(limit, color="grey", lw=0.8, ls=(0, (1, 3)))
            ax.set_ylim(0, 1.06 * limit)
            ax.grid(alpha=0.3)
            if i == len(rows) - 1 or not turning:
                ax.set_xlabel("cross-slope [deg]")
                ax.xaxis.set_tick_params(labelbottom=True)
            if j == 0:
                ax.set_ylabel("critical commanded axle speed [rpm]")
    handles = [Line2D([], [], color=colours[h], lw=2.5, label=f"CG {h:g} in above axle") for h in heights]
    handles += [Line2D([], [], color="black", ls=EVENT_STYLE[e]["ls"], marker=EVENT_STYLE[e]["marker"],
                       label=EVENT_NAMES.get(e, e)) for e in events]
    handles += [Line2D([], [], color="black", marker="o", mfc="white", ls="none", ms=7,
                       label=f"event at the lowest throttle\nsearched ({floor:.0f} rpm) or below"),
                Line2D([], [], color="grey", ls="-.", label=f"lowest searched ({floor:.0f} rpm)"),
                Line2D([], [], color="grey", ls=(0, (1, 3)), label=f"search limit ({limit:.0f} rpm);\n"
                                                                     f"a gap: no event up to it")]
    fig.legend(handles=handles, loc="outside lower center", ncol=max(1, min(4, int(width_in / 2.9))), fontsize=8)
    fig.suptitle(f"{MODEL} model on a cross-slope rising toward +y (start: heading 0, right side uphill)",
                 fontsize=10)
    return _save(fig, path)


def tilt_table_figure(tilt, slopes, path):
    """Static tipping angle against CG height: the rigid atan(SSF) line, the compliance-corrected
    and simulated tilt-table points, the sliding angle, the slopes studied."""
    heights = tilt[CG].to_numpy(float)
    fine = np.linspace(min(0.0, heights.min()), heights.max() + 1.0, 60)
    rigid = [rigid_tipping_angle_deg(vehicle_parameters(configuration_overrides(0.0, h), model=MODEL))
             for h in fine]
    fig = Figure(figsize=(8.6, 4.6), layout="constrained")
    ax = fig.subplots()
    ax.plot(fine, rigid, "-", color="black", lw=1.4, label="rigid tires: atan(SSF)")
    ax.plot(heights, tilt["compliant_tipping_angle_deg"], "o", ms=8, mfc="white", mec="tab:blue", mew=1.8,
            label="corrected for the tires' compliance\n(torus, the default tire)")
    simulated = tilt["simulated_tipping_angle_deg"].to_numpy(float)
    ax.plot(heights, simulated, "x", ms=9, mew=2.0, color="tab:red", label="simulated tilt table (0.5 deg/s)")
    sliding = float(tilt["sliding_angle_deg"].iloc[0])
    for height in heights[~np.isfinite(simulated)]:
        ax.annotate("simulated: slides\nfirst, no tip-up", (height, sliding), xytext=(0, -6),
                    textcoords="offset points", ha="center", va="top", fontsize=8, color="tab:red")
    ax.axhline(sliding, color="tab:orange", ls="--", lw=1.2, label=f"sliding angle atan(mu) = {sliding:.1f} deg")
    ax.axhspan(min(slopes), max(slopes), color="tab:green", alpha=0.12, label="cross-slopes studied")
    rest = tilt["lowest_slope_tipped_at_rest_deg"].to_numpy(float)
    if np.isfinite(rest).any():
        ax.plot(heights, rest, "v", ms=8, color="tab:purple", label="lowest studied slope tipping it at rest")
    ax.set_xlabel("CG height above the axle [in]")
    ax.set_ylabel("cross-slope at which the uphill side tips up [deg]")
    top = np.nanmax(np.concatenate([rigid, simulated, [sliding, max(slopes)]]))
    ax.set_ylim(0, 1.1 * top)
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8)
    ax.set_title(f"static tilt table, {MODEL} model; SSF = (track / 2) / (height of G above the ground)", fontsize=9)
    return _save(fig, path)


def straight_traverse_figure(histories, path, peak_throttle):
    """The straight plan's path and heading at each slope (CG nearest the thesis's)."""
    fig = Figure(figsize=(11.0, 4.4), layout="constrained")
    left, right = fig.subplots(1, 2)
    for name, by_slope in histories.items():
        slopes = sorted(by_slope)
        colours = dict(zip(slopes, colormaps["plasma"](np.linspace(0.0, 0.85, len(slopes)))))
        for slope in slopes:
            history = by_slope[slope]
            overturn_s = history.attrs["summary"]["overturn_time_s"]
            label = f"{slope:g} deg" + (f" (overturned\nat {overturn_s:.1f} s)" if np.isfinite(overturn_s) else "")
            left.plot(history["x_in"], history["y_in"], color=colours[slope], label=label)
            right.plot(history["t_s"], headings_deg(history), color=colours[slope])
        title = name
    if not histories:
        left.text(0.5, 0.5, "no straight plan in this run", ha="center", transform=left.transAxes)
        title = "straight"
    left.set_xlabel("x [in] (across the slope)")
    left.set_ylabel("y [in] (uphill +)")
    left.set_aspect("equal", adjustable="datalim")
    left.grid(alpha=0.3)
    right.set_xlabel("time [s]")
    right.set_ylabel("heading [deg]: 0 across, -90 downhill")
    right.grid(alpha=0.3)
    if histories:
        handles, labels = left.get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncol=min(6, len(labels)), fontsize=8,
                   title="cross-slope")
    fig.suptitle(f"{title} at peak throttle {peak_throttle:g}, CG {THESIS_CG_HEIGHT_ABOVE_AXLE_IN:g} in above "
                 f"axle (or the nearest studied), plane rising toward +y: path of G and heading", fontsize=10)
    return _save(fig, path)


def _save(fig, path):
    fig.savefig(path, dpi=110)
    return path


# --------------------------------------------------------------------------- summary

def rpm_cell(row):
    """A table cell: the critical speed (rpm), '<=F' at or below the lowest searched, '-' none
    in the range, '*' non-monotone."""
    if row is None:
        return ""
    if row["outcome"] == "found":
        text = f"{float(row[RPM]):.0f}"
    elif row["outcome"] == "below_range":
        text = f"<={floor_rpm(row):.0f}"
    else:
        text = "-"
    return text + ("*" if row["non_monotone"] else "")


def _one(frame, **where):
    mask = np.ones(len(frame), dtype=bool)
    for name, value in where.items():
        mask &= (frame[name] == value).to_numpy()
    part = frame[mask]
    return None if part.empty else part.iloc[0]


def table_title(maneuver, direction):
    return f"{maneuver}, {DIRECTION_TEXT[direction]}"


def critical_speed_tables(envelope):
    """Markdown: per maneuver variant, rows the slope, columns event x CG height."""
    lines = []
    events = list(dict.fromkeys(envelope["event"]))
    heights = sorted(envelope[CG].unique())
    for maneuver, part in envelope.groupby("maneuver", sort=False):
        direction = part["turn_direction"].iloc[0]
        columns = [(e, h) for e in events for h in heights]
        lines += [f"#### {table_title(maneuver, direction)}", "",
                  "| cross-slope [deg] | " + " | ".join(f"{EVENT_NAMES.get(e, e)}, CG {h:g} in"
                                                        for e, h in columns) + " |",
                  "|---|" + "---|" * len(columns)]
        for slope in sorted(part[SLOPE].unique()):
            cells = [rpm_cell(_one(part, **{SLOPE: slope, CG: h, "event": e})) for e, h in columns]
            lines.append(f"| {slope:g} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def lift_off_trend(envelope, maneuver, height):
    """(rpm lost per 5 deg of slope, slopes used, lowest slope at or below the range's bottom)
    of a maneuver's lift-off at a CG height: a least-squares line through the slopes where the
    threshold was found (NaN with fewer than two)."""
    part = envelope[(envelope["maneuver"] == maneuver) & (envelope[CG] == height) & (envelope["event"] == "liftoff")]
    found = part[part["outcome"] == "found"].sort_values(SLOPE)
    below = part.loc[part["outcome"] == "below_range", SLOPE]
    first_below = float(below.min()) if len(below) else math.nan
    if len(found) < 2:
        return math.nan, tuple(found[SLOPE]), first_below
    gradient = np.polyfit(found[SLOPE].to_numpy(float), found[RPM].to_numpy(float), 1)[0]
    return -5.0 * float(gradient), tuple(float(s) for s in found[SLOPE]), first_below


def _slopes_text(slopes):
    return ", ".join(f"{s:g}" for s in slopes) + " deg"


def _turn_measured(run):
    """What a check run's turn did, in words: the heading change, and y's for a turn of less than a half circle."""
    change = run["heading_change_in_turn_deg"]
    text = f"heading {_signed(change)} deg"
    if abs(change) <= 180.0:
        text += f" and y {run['y_change_in_turn_in']:+.0f} in"
    else:
        text += f" ({abs(change) / 360.0:.1f} circles)"
    return text + f" from {run['turn_start_s']:g} s to {run['end_time_s']:g} s"


def direction_lines(envelope, checks, variants):
    """Sentences: which plan turns which way, as read from the plan and as measured."""
    lines = []
    nearest = _nearest(checks[CG].unique(), THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
    level = checks[(checks["run"] == "maneuver") & (checks[SLOPE] == checks[SLOPE].min()) & (checks[CG] == nearest)]
    for base in dict.fromkeys(b for _, b, d in variants if d != NO_TURN):
        pair = {d: p for p, b, d in variants if b == base and d != NO_TURN}
        parts = []
        for direction in (UPHILL, DOWNHILL):
            plan = pair.get(direction)
            if plan is None:
                continue
            run = _one(level, maneuver=plan.name)
            side = harder_driven_side(plan)
            turn = "right, toward +y" if side == "left" else "left, toward -y"
            measured = "" if run is None or not np.isfinite(run["heading_change_in_turn_deg"]) else (
                f" (measured at {run['commanded_axle_speed_rpm']:.0f} rpm on the {run[SLOPE]:g} deg slope, CG "
                f"{nearest:g} in: {_turn_measured(run)})")
            parts.append(f"`{plan.name}` drives its {side} side harder and turns {turn}: "
                         f"**{DIRECTION_TEXT[direction]}**" + measured)
        lines.append("- " + "; ".join(parts) + ".")
    flat = envelope[envelope[SLOPE] == 0.0]
    turning = flat[flat["turn_direction"] != NO_TURN]
    if len(turning):
        pivot = turning.pivot_table(index=["base_maneuver", CG, "event"], columns="turn_direction", values=RPM,
                                    aggfunc="first")
        if {UPHILL, DOWNHILL} <= set(pivot.columns):
            difference = (pivot[UPHILL] - pivot[DOWNHILL]).abs().max()
            lines.append(f"- On level ground the two directions are mirror images: their critical speeds differ by at "
                         f"most {0.0 if pd.isna(difference) else float(difference):.2f} rpm.")
    return lines


def _ended_early(run):
    """' (overturned at 1.1 s)' for a check run stopped by its overturn, else ''."""
    return f" (overturned at {run['overturn_time_s']:.1f} s)" if np.isfinite(run["overturn_time_s"]) else ""


def drift_lines(checks):
    """Sentences: the straight plan and a turn's straight leg do not hold their heading on a slope."""
    lines = []
    moving = checks[(checks["run"] == "maneuver")]
    nearest = _nearest(checks[CG].unique(), THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
    straight = moving[(moving["turn_direction"] == NO_TURN) & (moving[CG] == nearest)].sort_values(SLOPE)
    if len(straight):
        rpm = straight["commanded_axle_speed_rpm"].iloc[0]
        lines.append(
            f"- The straight plan at {rpm:.0f} rpm (CG {nearest:g} in) does not stay across the slope. At its end "
            f"({straight['end_time_s'].max():g} s) it heads " + ", ".join(
                f"{_signed(r['heading_at_end_deg'])} deg with G {r['downhill_drift_in']:.0f} in further downhill at "
                f"{r[SLOPE]:g} deg" + _ended_early(r) for _, r in straight.iterrows())
            + " (heading 0: across the slope, -90: straight downhill). With its sides driven alike it side-slips at "
              "the friction law's creep (below) and swings its nose downhill (`figures/straight_traverse.png`).")
    turning = moving[(moving["turn_direction"] != NO_TURN) & (moving[CG] == nearest)
                     & (moving["turn_start_s"] > 0)]
    if len(turning):
        entry = turning.groupby(SLOPE, sort=True).first()
        names = ", ".join(dict.fromkeys(turning["base_maneuver"]))
        lines.append(
            f"- A turn that follows a straight leg ({names}) therefore starts already pointing downhill: heading at "
            f"the turn's start " + ", ".join(
                (f"{_signed(r['heading_at_turn_start_deg'])} deg" if np.isfinite(r["heading_at_turn_start_deg"])
                 else "none (overturned before it)") + f" at {s:g} deg" for s, r in entry.iterrows())
            + f" ({rpm_text(turning)}). 'Turning uphill' is turning toward the side that was uphill at the start "
              f"(+y); it stays the vehicle's uphill side while |heading| < 90 deg.")
    return lines


def _span(values, spec):
    """'a-b' of the smallest and largest value as formatted, or one value if they format alike."""
    low, high = format(float(values.min()), spec), format(float(values.max()), spec)
    return low if low == high else f"{low}-{high}"


def _signed(value):
    """A signed whole number of degrees, '+0' for anything that rounds to 0, '-' for NaN."""
    return f"{int(round(value)):+d}" if np.isfinite(value) else "-"


def rpm_text(frame):
    return f"{frame['commanded_axle_speed_rpm'].iloc[0]:.0f} rpm, CG {frame[CG].iloc[0]:g} in"


def _direction_comparison(envelope, maneuvers, height):
    """' Turning downhill lifts off lower at 4 of 5 slopes above 0 (by -20 to +5 rpm against uphill)' from
    the slopes where both directions' lift-off was found."""
    rows = envelope[(envelope[CG] == height) & (envelope["event"] == "liftoff") & (envelope[SLOPE] > 0)
                    & (envelope["outcome"] == "found")]
    speeds = {d: rows[rows["maneuver"] == maneuvers[d]].set_index(SLOPE)[RPM].astype(float) for d in maneuvers}
    difference = (speeds[DOWNHILL] - speeds[UPHILL]).dropna()
    if difference.empty:
        return ""
    lower = int((difference < 0).sum())
    return (f" Turning downhill lifts off at a lower speed than turning uphill at {lower} of the {len(difference)} "
            f"slopes above 0 where both were found (downhill - uphill: {difference.min():+.0f} to "
            f"{difference.max():+.0f} rpm).")


def trend_lines(envelope):
    """Sentences: rpm of lift-off lost per 5 deg of slope, turning downhill against uphill."""
    lines = []
    for base in dict.fromkeys(envelope.loc[envelope["turn_direction"] != NO_TURN, "base_maneuver"]):
        names = {d: _one(envelope, base_maneuver=base, turn_direction=d) for d in (UPHILL, DOWNHILL)}
        if names[UPHILL] is None or names[DOWNHILL] is None:
            continue
        maneuvers = {d: names[d]["maneuver"] for d in names}
        for height in sorted(envelope[CG].unique()):
            parts = []
            for direction in (DOWNHILL, UPHILL):
                maneuver = maneuvers[direction]
                loss, used, first_below = lift_off_trend(envelope, maneuver, height)
                text = (f"{DIRECTION_TEXT[direction]} (`{maneuver}`) "
                        + (f"by {loss:.0f} rpm (least squares over {_slopes_text(used)})" if np.isfinite(loss)
                           else f"by an amount not measured (lift-off found at {len(used)} slope(s) only)"))
                if np.isfinite(first_below):
                    text += f", lifting a tire at the lowest throttle searched from {first_below:g} deg"
                parts.append(text)
            lines.append(f"- {base}, CG {height:g} in: each 5 deg of cross-slope lowers the lift-off speed "
                         + "; ".join(parts) + "." + _direction_comparison(envelope, maneuvers, height))
    return lines


def straight_lines(envelope):
    """Sentences: whether the straight traverse lifts, tips and overturns within the searched range."""
    part = envelope[envelope["turn_direction"] == NO_TURN]
    lines = []
    if part.empty:
        return lines
    limit = float(part["search_limit_axle_speed_rpm"].max())
    for maneuver in dict.fromkeys(part["maneuver"]):
        sentences = []
        for event in dict.fromkeys(part["event"]):
            rows = part[(part["maneuver"] == maneuver) & (part["event"] == event)]
            seen = rows[rows["outcome"] != "no_event"]
            if seen.empty:
                sentences.append(f"no {EVENT_NAMES.get(event, event)} up to {limit:.0f} rpm at any slope and CG height")
                continue
            by_height = []
            for height, group in seen.groupby(CG):
                by_height.append(f"CG {height:g} in from {group[SLOPE].min():g} deg (" + ", ".join(
                    f"{rpm_cell(r)} rpm at {r[SLOPE]:g}" for _, r in group.sort_values(SLOPE).iterrows()) + ")")
            never = sorted(set(rows[CG]) - set(seen[CG]))
            text = f"{EVENT_NAMES.get(event, event)}: " + "; ".join(by_height)
            if never:
                text += f"; never for CG {', '.join(f'{h:g}' for h in never)} in"
            sentences.append(text)
        lines.append(f"- The straight traverse (`{maneuver}`), within the searched range (up to {limit:.0f} rpm): "
                     + ". ".join(sentences) + ".")
    return lines


def rest_lines(envelope, tilt, checks):
    """Sentences: at which slope the vehicle tips standing still, against the tilt-table angles,
    and what that means for the rows at the lowest throttle."""
    lines = []
    top = float(tilt["highest_slope_at_rest_deg"].iloc[0])
    rest = checks[checks["run"] == "at rest"]
    duration = float(rest["end_time_s"].max()) if len(rest) else math.nan
    for _, row in tilt.iterrows():
        height = row[CG]
        first = row["lowest_slope_tipped_at_rest_deg"]
        simulated = row["simulated_tipping_angle_deg"]
        at_rest = (f"tips up standing still (motors off, {duration:g} s) from {first:g} deg"
                   if np.isfinite(first) else f"does not tip standing still ({duration:g} s) on any slope studied "
                                              f"(up to {top:g} deg)")
        tilt_text = (f"the tilt table tips it at {simulated:.1f} deg simulated" if np.isfinite(simulated)
                     else f"on the tilt table it slides (from atan(mu) = {row['sliding_angle_deg']:.1f} deg) "
                          f"and does not tip")
        below = envelope[(envelope[CG] == height) & (envelope["outcome"] == "below_range")
                         & (envelope["event"] != "liftoff")]
        dynamic = below[below[SLOPE] < (simulated if np.isfinite(simulated) else np.inf)]
        text = (f"- CG {height:g} in: {at_rest}; {tilt_text} ({row['compliant_tipping_angle_deg']:.1f} deg "
                f"compliance-corrected, {row['rigid_tipping_angle_deg']:.1f} deg rigid, SSF "
                f"{row['static_stability_factor']:.3f})")
        if len(dynamic):
            text += (f". Below that angle, {len(dynamic)} search(es) still see a tip-up or overturn at the lowest "
                     f"throttle searched, at " + _slopes_text(sorted(set(dynamic[SLOPE])))
                     + ": the maneuver's own motion tips a vehicle this close to its static limit, which standing "
                       "still stays up (the start's roll transient, below, takes most of the margin)")
        lines.append(text + ".")
    static_rows = envelope.merge(tilt[[CG, "simulated_tipping_angle_deg"]], on=CG)
    above = static_rows[static_rows[SLOPE] >= static_rows["simulated_tipping_angle_deg"]]
    if len(above):
        expected = int((above["outcome"] == "below_range").sum())
        lines.append(f"- Above the static tipping angle the vehicle tips at zero speed, so every event there is "
                     f"expected at the lowest throttle searched (outcome `below_range`): {expected} of the "
                     f"{len(above)} rows at or above it are.")
    else:
        lines.append(f"- Above the static tipping angle the vehicle would tip at zero speed and every event there "
                     f"would show at the lowest throttle searched (`below_range`); no studied slope (up to "
                     f"{top:g} deg) reaches the simulated tilt-table angle of any CG height studied.")
    return lines


def creep_lines(checks):
    """Sentences: the friction law's creep down the slope, predicted and measured at rest, and the
    roll transient every run starts with."""
    rest = checks[(checks["run"] == "at rest") & (checks[SLOPE] > 0)]
    upright = rest[~np.isfinite(rest["tipup_time_s"])]
    lines = []
    if len(upright):
        steepest = upright[upright[SLOPE] == upright[SLOPE].max()]
        measured = steepest["downhill_speed_last_second_ips"]
        error = (upright["downhill_speed_last_second_ips"] / upright["predicted_creep_speed_ips"] - 1.0).abs().max()
        lines.append(
            f"- The listing's lateral friction mu N min(|v| / V_l, 1) (V_l = `lateral_saturation_speed_ips`) has no "
            f"stiction: on a slope it holds the vehicle only while it slides, at the lateral creep speed "
            f"V_l tan(theta) / mu. Standing with the motors off at {steepest[SLOPE].iloc[0]:g} deg it creeps downhill "
            f"at {_span(measured, '.2f')} in/s (CG {', '.join(f'{h:g}' for h in steepest[CG])} in), "
            f"predicted {steepest['predicted_creep_speed_ips'].iloc[0]:.2f} in/s; every slope and CG height that did "
            f"not tip: within {100 * error:.2g} % over the last {CREEP_AVERAGE_S:g} s. Above atan(mu) it slides "
            f"outright.")
    if len(rest):
        worst = rest.loc[rest["min_right_side_normal_force_lbf"].idxmin()]
        lines.append(
            f"- Every run starts with the six tires equally loaded (m cos(theta) / 6: "
            f"{worst['initial_normal_force_lbf']:.2f} lbf at {worst[SLOPE]:g} deg), not at the slope's static split, "
            f"so the body first rolls downhill into it and overshoots: standing still, the uphill tires' load falls "
            f"to {worst['min_right_side_normal_force_lbf']:.3f} lbf at its lowest ({worst[SLOPE]:g} deg, CG "
            f"{worst[CG]:g} in, max roll {worst['max_abs_roll_deg']:.1f} deg). That transient is part of every "
            f"search's lowest-throttle probe.")
    return lines


def checks_table(checks):
    """Markdown: the checks at the CG height nearest the thesis's (every row is in checks.parquet)."""
    nearest = _nearest(checks[CG].unique(), THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
    rows = checks[checks[CG] == nearest]
    lines = ["| run | maneuver | cross-slope [deg] | CG [in] | status | heading at turn start [deg] | heading change "
             "in turn [deg] | heading at end [deg] | downhill drift [in] | downhill speed, last s [in/s] | creep "
             "predicted [in/s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]

    def number(value, spec=".0f"):
        return "-" if not np.isfinite(value) else format(value, spec)

    for _, r in rows.iterrows():
        lines.append(f"| {r['run']} | {r['maneuver']} | {r[SLOPE]:g} | {r[CG]:g} | {r['status']} | "
                     f"{number(r['heading_at_turn_start_deg'], '+.0f')} | "
                     f"{number(r['heading_change_in_turn_deg'], '+.0f')} | "
                     f"{number(r['heading_at_end_deg'], '+.0f')} | {number(r['downhill_drift_in'])} | "
                     f"{number(r['downhill_speed_last_second_ips'], '.2f')} | "
                     f"{number(r['predicted_creep_speed_ips'], '.2f')} |")
    return lines


def _transitions_rpm(row):
    """The search's transitions (text, in throttle) in commanded axle speed, whole rpm."""
    return re.sub(r"\d+\.\d+", lambda m: f"{float(m.group()) * _rpm_per_throttle(row):.0f}", row["transitions"])


def non_monotone_lines(envelope):
    """Markdown: every non-monotone search and what the probes above its end did instead."""
    odd = envelope[envelope["non_monotone"]]
    lines = ["## Non-monotone searches", ""]
    if odd.empty:
        return lines + ["None: every search saw its event at every throttle above its threshold.", ""]
    lines += ["The event was seen at one throttle and not at a higher one; the table's threshold is the first onset. "
              "'above the end': what the probe just above each end did instead (`plan end`: the plan, settle phase "
              "included, ran out before the event; `overturn`, `pitchover`: that came first).", "",
              "| maneuver | cross-slope [deg] | CG [in] | event | threshold [rpm] | transitions [rpm] | "
              "above the end |",
              "|---|---|---|---|---|---|---|"]
    for _, r in odd.iterrows():
        lines.append(f"| {r['maneuver']} | {r[SLOPE]:g} | {r[CG]:g} | {EVENT_NAMES.get(r['event'], r['event'])} | "
                     f"{rpm_cell(r)} | {_transitions_rpm(r)} | {r['interrupted_by']} |")
    return lines + [""]


def tilt_table_lines(tilt):
    lines = ["| CG above axle [in] | G above ground [in] | SSF | rigid atan(SSF) [deg] | compliance-corrected "
             "[deg] | simulated tilt table [deg] | sliding atan(mu) [deg] | lowest studied slope tipping it at rest "
             "[deg] |", "|---|---|---|---|---|---|---|---|"]
    for _, r in tilt.iterrows():
        simulated = r["simulated_tipping_angle_deg"]
        rest = r["lowest_slope_tipped_at_rest_deg"]
        rest_text = f"none up to {r['highest_slope_at_rest_deg']:g}" if not np.isfinite(rest) else f"{rest:g}"
        lines.append(f"| {r[CG]:g} | {r['cg_height_above_ground_in']:g} | {r['static_stability_factor']:.3f} | "
                     f"{r['rigid_tipping_angle_deg']:.1f} | {r['compliant_tipping_angle_deg']:.1f} | "
                     f"{'does not tip (slides)' if not np.isfinite(simulated) else f'{simulated:.1f}'} | "
                     f"{r['sliding_angle_deg']:.1f} | "
                     f"{rest_text} |")
    return lines


def summary_text(study, variants, slopes, heights, throttle_range, coarse_step, tolerance):
    """The summary's body (Markdown), every number from the run."""
    envelope, tilt, checks = study.envelope, study.tilt, study.checks
    first = envelope.iloc[0]
    floor, limit = floor_rpm(first), float(first["search_limit_axle_speed_rpm"])
    counts = envelope.groupby(["event", "outcome"]).size()
    odd = envelope[envelope["non_monotone"]]
    timings = study.timings_s
    plans = ", ".join(f"`{plan.name}` ({DIRECTION_TEXT[d]})" for plan, _, d in variants)
    lines = [
        "## What was run", "",
        f"- model: {MODEL} (integrator {resolve_integrator(MODEL)}, dt 0.001 s); ground: a plane with cross-slope "
        f"theta rising toward +y (`{SLOPE}`); every run starts at rest on it at heading 0 (along +x, across the "
        f"slope), so the vehicle's right side (+y) is uphill",
        f"- maneuvers: {plans}; each followed by a {variants[0][0].settle_s:g} s settle phase, throttle "
        f"{'held' if variants[0][0].settle_throttle == 'hold' else 'zero'}",
        f"- grid: cross-slope {_slopes_text(slopes)} x CG height above the axle "
        f"{', '.join(f'{h:g}' for h in heights)} in (`cg_z_in` = -height; 10 in is the thesis vehicle) = "
        f"{envelope['configuration_id'].nunique()} configurations",
        f"- search: peak throttle {throttle_range[0]:g}-{throttle_range[1]:g} ({floor:.0f}-{limit:.0f} rpm of "
        f"commanded axle speed), coarse step {coarse_step:g}, to +-{tolerance:g}; {study.n_rollouts} rollouts",
        "- outcomes: " + ", ".join(f"{EVENT_NAMES.get(e, e)} {o} {n}" for (e, o), n in counts.items())
        + f"; non-monotone searches: {len(odd)} (marked '*': the event seen at one throttle and not at a higher one; "
          f"the first onset is reported; listed at the end)",
        f"- checks: a trajectory per slope x CG height, at rest (motors off) and each maneuver at "
        f"{checks.loc[checks['run'] == 'maneuver', 'commanded_axle_speed_rpm'].max():.0f} rpm"
        + ("" if checks["searched"].all() else " (the straight plan too, not searched: its drift is where a turn's "
                                               "straight leg points)") + " (`checks.parquet`)",
        f"- wall time: search {timings['search_s']:.1f} s, checks {timings['checks_s']:.1f} s, tilt tables "
        f"{timings['tilt_table_s']:.1f} s, figures and tables {timings['outputs_s']:.1f} s, total "
        f"{timings['total_s']:.1f} s",
        "", "## What it shows", "",
        "Which way is which:", "", *direction_lines(envelope, checks, variants), *drift_lines(checks), "",
        "Lift-off against slope:", "", *trend_lines(envelope), "",
        *_paragraph(straight_lines(envelope)),
        "Tipping at rest, against the tilt table:", "", *rest_lines(envelope, tilt, checks), *creep_lines(checks), "",
        "## Critical commanded axle speed [rpm]", "",
        f"'<={floor:.0f}': the event already at the lowest throttle searched; '-': none up to {limit:.0f} rpm (not "
        f"within the searched range); '*': non-monotone (the first onset). `side_slope.parquet` holds every row, "
        f"with the search's brackets and the first tire to lift.", "",
        *critical_speed_tables(envelope),
        "## Static tilt table (`tilt_table.parquet`)", "",
        "The uphill side's three tires leave the ground at the tilt-table angle: rigid tires tip at atan(SSF); on "
        "compliant tires the body rolls downhill and G with it, which lowers the angle "
        "(`sweeper.analysis.tilt_table`); the simulated tilt table raises the slope at 0.5 deg/s on the "
        f"{MODEL} model. A vehicle whose SSF exceeds mu slides before it can tip.", "",
        *tilt_table_lines(tilt), "",
        "## Checks (`checks.parquet`)", "",
        f"At CG {_nearest(checks[CG].unique(), THESIS_CG_HEIGHT_ABOVE_AXLE_IN):g} in (every CG height is in the "
        f"Parquet file). Headings: 0 along +x (across the slope), +90 uphill, -90 downhill, unwrapped. Downhill "
        "drift: the fall of G's y over the run.", "",
        *checks_table(checks), "",
        *non_monotone_lines(envelope),
        "files: " + ", ".join(p.name for p in study.files if str(p).endswith(".parquet"))
        + ", figures/ (critical_speed_vs_slope.png, tilt_table.png, straight_traverse.png), summary.md, _study.json",
    ]
    return "\n".join(lines)


def _paragraph(lines):
    """Lines followed by a blank one; nothing for no lines."""
    return [*lines, ""] if lines else []


def headline_text(study):
    """A few lines for the terminal."""
    envelope = study.envelope
    lines = [f"side slope: {envelope['configuration_id'].nunique()} configurations, {study.n_rollouts} rollouts, "
             f"{study.timings_s['total_s']:.1f} s"]
    lines += trend_lines(envelope)
    return "\n".join(lines)


# --------------------------------------------------------------------------- command line

def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m studies.side_slope",
        description="Rollover of the six-wheel skid-steer vehicle on a side slope (physical model, rk4): the "
                    "critical commanded axle speed of lift-off, tip-up and overturn for each maneuver (turning "
                    "plans also mirrored: turning uphill and downhill) x cross-slope x CG height, and the static "
                    "tilt-table angle against CG height. Writes side_slope.parquet, tilt_table.parquet, "
                    "checks.parquet, figures/*.png and summary.md into --out. Units: inch, lbm, lbf, second.",
        epilog="examples:\n"
               "  python -m studies.side_slope --out results/side_slope\n"
               "  python -m studies.side_slope --out /tmp/quick --quick\n"
               "  python -m studies.side_slope --out results/steep --slopes 20:30:2 --cg-heights 10 \\\n"
               "      --maneuvers jturn\n",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--quick", action="store_true",
                        help=f"small run for CI: slopes {','.join(f'{v:g}' for v in QUICK_SLOPES_DEG)} deg x CG "
                             f"{','.join(f'{v:g}' for v in QUICK_CG_HEIGHTS_IN)} in x "
                             f"{','.join(QUICK_MANEUVERS)} (both directions), unless given explicitly")
    parser.add_argument("--slopes", metavar="VALUES",
                        help="cross-slopes [deg], 'start:stop:step' or a comma list (default: 0:25:5)")
    parser.add_argument("--cg-heights", metavar="VALUES",
                        help="CG heights above the axle [in] (default: 4,7,10)")
    parser.add_argument("--maneuvers", metavar="LIST",
                        help="comma list of plan names or .toml/.csv plan files; a turning plan is run mirrored "
                             f"too (default: {','.join(DEFAULT_MANEUVERS)})")
    parser.add_argument("--events", default=",".join(DEFAULT_EVENTS), metavar="LIST",
                        help=f"comma list of events, of {', '.join(EVENTS)} (default: {','.join(DEFAULT_EVENTS)})")
    parser.add_argument("--throttle-range", nargs=2, type=float, default=DEFAULT_THROTTLE_RANGE,
                        metavar=("LOW", "HIGH"), help="peak throttles searched (default: 0.2 1.5)")
    parser.add_argument("--coarse-step", type=float, default=DEFAULT_COARSE_STEP, metavar="X",
                        help=f"spacing of the coarse scan, throttle (default: {DEFAULT_COARSE_STEP:g})")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE, metavar="X",
                        help="half-width of the final bracket, throttle (default: 0.001 = 0.5 rpm)")
    parser.add_argument("--settle", type=float, default=DEFAULT_SETTLE_S, metavar="S",
                        help=f"settle phase after each maneuver, s (default: {DEFAULT_SETTLE_S:g})")
    parser.add_argument("--settle-throttle", choices=SETTLE_THROTTLES, default=DEFAULT_SETTLE_THROTTLE,
                        help=f"throttle in the settle phase (default: {DEFAULT_SETTLE_THROTTLE})")
    parser.add_argument("--check-throttle", type=float, default=CHECK_PEAK_THROTTLE, metavar="X",
                        help=f"peak throttle of the trajectory checks (default: {CHECK_PEAK_THROTTLE:g})")
    parser.add_argument("--threads", type=int, metavar="N", help="Numba threads (default: all)")
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        slopes = (parse_values(args.slopes, "--slopes") if args.slopes
                  else QUICK_SLOPES_DEG if args.quick else DEFAULT_SLOPES_DEG)
        heights = (parse_values(args.cg_heights, "--cg-heights") if args.cg_heights
                   else QUICK_CG_HEIGHTS_IN if args.quick else DEFAULT_CG_HEIGHTS_IN)
        names = ([m.strip() for m in args.maneuvers.split(",") if m.strip()] if args.maneuvers
                 else QUICK_MANEUVERS if args.quick else DEFAULT_MANEUVERS)
        if not names:
            raise ValueError("--maneuvers: no maneuver given")
        maneuvers = [resolve_maneuver(name) for name in names]
        events = tuple(e.strip() for e in args.events.split(",") if e.strip())
        run_study(args.out, maneuvers, slopes, heights, events, tuple(args.throttle_range), args.coarse_step,
                  args.tolerance, args.settle, args.settle_throttle, args.check_throttle, args.threads)
    except (ValueError, FileNotFoundError) as err:
        print(f"side_slope: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
