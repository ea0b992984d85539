"""Every Adams run of the thesis's Chapter 4, rerun on the `physical` variant and set beside the thesis's figures.

Chapter 4 drives an Adams model (lost: only its prose survives) with motor torques and
reports distances, axle speeds and outcomes; ``studies.adams_runs`` holds each run as data
(torque knots per side in lbf*in, terrain, vehicle changes, reported figures with their
quotes, our readings of what the text leaves open). Here each run is driven on the
`physical` variant (docs/physical.md; its default options, rk4 at 1 ms) with
``drive = "torque"``: the plan's values are each side's motor torque in lbf*in, the text's
profile with peak 1.0. Nothing is tuned toward the thesis's figures.

Terrain: flat; the 2 deg ramp is ``Terrain("plane", 2.0)`` (uphill along the start heading);
the bumps are planks with ``adams_runs``' assumed 4 in width, their near edge 300 in ahead
of G's start on the vehicle's centreline, their edges rounded by ``PLANK_EDGE_RADIUS_IN``
(none of the three is the text's). The raised CG (cg_z_in = -15, 15 in above the axles)
needs a taller hull (the variant refuses a hull that does not enclose G): its top goes to
``RAISED_HULL_TOP_Z_IN``, 2 in above G as on the default vehicle.

Beside each run: the same run with ``tire_rolling_resistance_coeff = 0`` (a sensitivity: the
text says rolling resistance was neglected, the listing applies it), two distance
references computed from the torque alone (``lossless_distance_bound_in``, ``no_slip_distance_in``)
and, where the text states an overturn threshold, our search for the torque scale (the peak
multiplying the text's profile) at which the physical variant tips up and rolls over (a scan
then bisection rounds; ours, not the text's).

Writes into the output folder: ``adams_scenarios.parquet`` (one row per run: the physical
run, the thesis's figures from ``adams_runs``, the differences, the sensitivity, the
explanation); without ``--quick`` also ``adams_thresholds.parquet`` (one row per searched run
and event) and ``adams_threshold_probes.parquet`` (every probe's summary); ``figures/*.png``;
``summary.md``. Every Parquet file carries the provenance in its footer.

Run: ``python -m studies.adams_scenarios --out DIR [--quick]``.
"""

import argparse
import math
import sys
import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter

from kernels.models import variant
from sweeper.model.maneuvers import Plan
from sweeper.model.rollout import Rollout
from sweeper.model.terrain import Plank, Terrain
from sweeper.run.simulation import simulate, trajectories
from sweeper.sweeps.provenance import markdown_header, provenance, write_parquet

from . import adams_runs
from .common import StudyFolder

STUDY = "studies.adams_scenarios"
MODEL = "physical"
INTEGRATOR = "rk4"
DEFAULTS = variant(MODEL).defaults()
TRAJECTORY_EVERY = 10
"""Trajectory rows every 10 steps (10 ms)."""

QUICK_KEYS = ("straight_accelerating", "ramp_accelerating", "straight_bump")
"""The runs of ``--quick``: the flat and ramp runs of one torque profile, and the straight bump."""

PLANK_EDGE_RADIUS_IN = 0.25
"""The bumps' top edges are rounded by this (``Plank``'s default); the text gives no cross-section."""

RAISED_CG_CLEARANCE_IN = DEFAULTS["cg_z_in"] - DEFAULTS["hull_top_z_in"]
"""How far the default hull's top is above the default G (2 in), kept when the CG is raised."""

NO_RR = {"tire_rolling_resistance_coeff": 0.0}
"""The rolling-resistance sensitivity's override."""

SCAN_SCALES = tuple(float(v) for v in np.round(np.arange(0.25, 6.0 + 1e-9, 0.25), 6))
"""Torque scales (the peak multiplying the text's profile) of the threshold scan."""
REFINE_ROUNDS = 3
REFINE_POINTS = 7
"""Each refinement round runs this many equally spaced scales inside the bracket (8x narrower per round)."""

SEARCHES = {
    "oblique_bump": "oblique_bump",
    "straight_bump": "straight_bump",
    "circle_flat_raised_cg_higher": "circle_flat_raised_cg",
    "circle_ramp_raised_cg": "circle_ramp_raised_cg",
    "lane_change": "lane_change",
    "jturn": "jturn",
}
"""Runs whose text states an overturn (a threshold or a higher-torque run) -> the run whose torque
profile, terrain and vehicle the search scales."""

EVENTS = {
    "tipup": "tips up (the three tires of one side off the ground at once)",
    "rollover": "rolls over (|roll| > 90 deg or |pitch| > 90 deg)",
}

LABELS = {
    "straight_constant_torque": "straight, flat",
    "straight_accelerating": "accelerating, flat",
    "ramp_accelerating": "accelerating, 2° ramp",
    "oblique_bump": "oblique 2 in bump",
    "straight_bump": "straight 1 in bump",
    "circle_flat_raised_cg": "circle, CG +5 in",
    "circle_flat_raised_cg_higher": "circle, CG +5 in, higher torque",
    "circle_ramp_raised_cg": "circle on 2° ramp, CG +5 in",
    "lane_change": "lane change",
    "jturn": "J-turn",
}
"""Short names of the runs for tables and figures."""

G_C = 32.174 * 12.0  # lbm*in/(lbf*s^2)
WEIGHT_LBF = DEFAULTS["chassis_mass_lbm"] * DEFAULTS["gravity_ips2"] / G_C
WHEEL_RADIUS_IN = DEFAULTS["tire_radius_in"]
LOADED_RADIUS_IN = WHEEL_RADIUS_IN - WEIGHT_LBF / 6.0 / DEFAULTS["tire_stiffness_lbf_per_in"]
"""The hub's height above level ground at rest (each tire sunk by its sixth of the weight): the
radius the model's wheels roll on."""
RPM_TO_IPS_LOADED = 2.0 * math.pi / 60.0 * LOADED_RADIUS_IN
RPM_TO_IPS_4IN = 2.0 * math.pi / 60.0 * WHEEL_RADIUS_IN
WHEELS_PER_SIDE = 3


# ---------------------------------------------------------------------------------------------
# The runs as rollouts


def raised_hull_top_z_in(cg_z_in):
    """The hull's top (body z, down) for a vehicle with G at ``cg_z_in``: the default's clearance above G
    kept, never lower than the default top."""
    return min(DEFAULTS["hull_top_z_in"], cg_z_in - RAISED_CG_CLEARANCE_IN)


RAISED_HULL_TOP_Z_IN = raised_hull_top_z_in(dict(adams_runs.by_key("circle_flat_raised_cg").vehicle_changes)["cg_z_in"])


def terrain_of(run):
    """The run's ground as a ``Terrain`` (a bump: one plank, its near edge on the centreline
    ``start_x_in`` ahead of G's start)."""
    ground = run.terrain
    if ground.kind == "flat":
        return Terrain()
    if ground.kind == "plane":
        return Terrain("plane", ground.grade_deg)
    if ground.kind == "plank":
        half_along_path_in = 0.5 * ground.width_in / math.cos(math.radians(ground.angle_deg))
        centre_x_in = DEFAULTS["cg_x_in"] + ground.start_x_in + half_along_path_in
        return Terrain("planks", planks=(Plank(ground.height_in, ground.width_in, PLANK_EDGE_RADIUS_IN,
                                               centre_x_in, ground.angle_deg),))
    raise ValueError(f"{run.key}: terrain kind {ground.kind!r} has no Terrain here")


def vehicle_overrides(run):
    """Parameter overrides of the run's vehicle (torque drive, its changes, the hull they need)."""
    overrides = {"drive": "torque", **dict(run.vehicle_changes)}
    if "cg_z_in" in overrides:
        overrides["hull_top_z_in"] = raised_hull_top_z_in(overrides["cg_z_in"])
    return overrides


def torque_plan(run):
    """The run's torque profile as a Plan: values are lbf*in per side, to be run with peak 1."""
    return Plan(run.key, run.times_s, run.left_torque_in_lbf, run.right_torque_in_lbf,
                f"Adams run {run.section}: {run.title} (motor torque per side, lbf*in)")


def rollout(run, scale=1.0, extra=None):
    """The run on the physical variant, its torque profile times ``scale``."""
    return Rollout(torque_plan(run), float(scale), {**vehicle_overrides(run), **(extra or {})}, model=MODEL,
                   integrator=INTEGRATOR, terrain=terrain_of(run))


# ---------------------------------------------------------------------------------------------
# Distance references computed from the torque alone (straight runs)


def _double_integral(times_s, accel):
    """Position at the end, from rest, of an acceleration sampled at ``times_s`` (trapezoids)."""
    dt = np.diff(times_s)
    speed = np.concatenate([[0.0], np.cumsum(0.5 * (accel[1:] + accel[:-1]) * dt)])
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * dt))


def straight_line_distance_in(run, radius_in, inertial_mass_lbm, torque_factor=1.0):
    """Distance along the run's straight line (in) of a rigid vehicle driven by the run's two torques
    (times ``torque_factor``) through wheels of ``radius_in`` with no slip and no losses:
    ``inertial_mass_lbm`` is what the thrust accelerates (the wheels' inertia counted as mass if
    wanted), the 60 lbm vehicle's weight pulls along the grade. None for a run whose sides are
    driven differently."""
    if run.left_torque_in_lbf != run.right_torque_in_lbf:
        return None
    times = np.linspace(run.times_s[0], run.times_s[-1], 20001)
    torque = np.interp(times, run.times_s, run.left_torque_in_lbf) * torque_factor
    pull_lbf = WEIGHT_LBF * math.sin(math.radians(run.terrain.grade_deg))
    accel = (2.0 * torque / radius_in - pull_lbf) * G_C / inertial_mass_lbm
    return _double_integral(times, accel)


def lossless_distance_bound_in(run, torque_factor=1.0):
    """Upper bound on the distance any 60 lbm vehicle on 4 in wheels can cover with the run's torques:
    no slip, no loss, no wheel inertia (a wheel's inertia only takes thrust)."""
    return straight_line_distance_in(run, WHEEL_RADIUS_IN, DEFAULTS["chassis_mass_lbm"], torque_factor)


WHEELS_AS_MASS_LBM = (DEFAULTS["left_wheels_inertia_lbm_in2"] + DEFAULTS["right_wheels_inertia_lbm_in2"]) / (
    LOADED_RADIUS_IN ** 2)
"""The six wheels' spin inertia as mass at the loaded radius, lbm."""


def no_slip_distance_in(run, torque_factor=1.0):
    """The distance the physical vehicle would cover rolling without slip on its loaded radius, its wheels'
    inertia included."""
    return straight_line_distance_in(run, LOADED_RADIUS_IN, DEFAULTS["chassis_mass_lbm"] + WHEELS_AS_MASS_LBM,
                                     torque_factor)


def torque_factor_for(run, distance_in):
    """The factor on the run's torques at which ``lossless_distance_bound_in`` equals ``distance_in``
    (the bound is linear in it: factor x drive part - gravity part)."""
    drive = lossless_distance_bound_in(run, 1.0) - lossless_distance_bound_in(run, 0.0)
    return (distance_in - lossless_distance_bound_in(run, 0.0)) / drive


# ---------------------------------------------------------------------------------------------
# Measurements of one run


OUTCOME_OF_STATUS = {"finished": "safe", "lifted": "lifted", "tipped_up": "lifted", "overturned": "rolled over",
                     "pitched_over": "rolled over", "diverged": "diverged"}
"""The thesis's outcome words (``adams_runs.OUTCOMES``) for the model's statuses."""


def _yaw_rad(history):
    q0, q1, q2, q3 = (history[c].to_numpy() for c in ("q0", "q1", "q2", "q3"))
    return np.unwrap(np.arctan2(2 * (q1 * q2 + q0 * q3), 1 - 2 * (q2 * q2 + q3 * q3)))


def measure(history, run):
    """What a run's trajectory says beyond its summary: G's displacement, rise, speeds, heading change."""
    grade = math.radians(run.terrain.grade_deg)
    height = -history["x_in"] * math.sin(grade) - history["z_in"] * math.cos(grade)  # above the plane
    along = (history["x_in"] - history["x_in"].iloc[0]) / math.cos(grade)  # along the ramp's start heading
    ground_speed = np.hypot(history["xd_ips"], history["yd_ips"])
    yaw = _yaw_rad(history)
    return {
        "displacement_in": float(np.hypot(history["x_in"].iloc[-1] - history["x_in"].iloc[0],
                                          history["y_in"].iloc[-1] - history["y_in"].iloc[0])),
        "roll_back_in": float(max(0.0, -along.min())),
        "max_g_rise_in": float((height - height.iloc[0]).max()),
        "max_g_rise_time_s": float(history["t_s"].iloc[int(np.argmax(height.to_numpy()))]),
        "final_ground_speed_ips": float(ground_speed.iloc[-1]),
        "max_ground_speed_ips": float(ground_speed.max()),
        "heading_change_deg": float(np.degrees(yaw[-1] - yaw[0])),
    }


SUMMARY_KEEP = ("status", "distance_travelled_in", "max_left_wheel_speed_rpm", "max_right_wheel_speed_rpm",
                "first_liftoff_time_s", "first_liftoff_tire", "tipup_time_s", "overturn_time_s",
                "pitchover_time_s", "rest_time_s", "rest_position", "left_wheel_speed_at_overturn_rpm",
                "right_wheel_speed_at_overturn_rpm", "forward_speed_at_overturn_ips", "max_abs_roll_deg",
                "max_abs_pitch_deg")


def _peak(values):
    return float(max(values)) if values is not None else float("nan")


def run_row(run, summary, history, no_rr, scale=1.0, torque_source="text"):
    """One row of ``adams_scenarios.parquet``: the physical run, the thesis's figures, the differences."""
    measured = measure(history, run)
    distance = float(summary["distance_travelled_in"])
    left_rpm, right_rpm = float(summary["max_left_wheel_speed_rpm"]), float(summary["max_right_wheel_speed_rpm"])
    no_rr_distance = float(no_rr["distance_travelled_in"])
    thesis_distance = run.distance_in
    thesis_rpm = run.axle_speed_rpm
    thesis_overturn_rpm = next((r.value for r in run.reported if r.quantity == "overturn_axle_speed_rpm"), None)
    gap = None if thesis_distance is None else thesis_distance - distance
    row = {
        "key": run.key, "section": run.section, "title": run.title, "label": LABELS[run.key],
        "torque_source": torque_source, "torque_scale": float(scale),
        "peak_torque_left_in_lbf": _peak(run.left_torque_in_lbf if run.times_s else None) * scale,
        "peak_torque_right_in_lbf": _peak(run.right_torque_in_lbf if run.times_s else None) * scale,
        "end_time_s": float(history["t_s"].iloc[-1]),
        "terrain": terrain_of(run).describe(),
        "vehicle_changes": ", ".join(f"{k} = {v:g}" for k, v in vehicle_overrides(run).items() if k != "drive"),
        "physical_status": str(summary["status"]),
        "physical_outcome": OUTCOME_OF_STATUS[str(summary["status"])],
        "physical_distance_in": distance,
        "physical_max_left_axle_speed_rpm": left_rpm,
        "physical_max_right_axle_speed_rpm": right_rpm,
        "physical_max_axle_speed_rpm": max(left_rpm, right_rpm),
        **{f"physical_{name}": summary[name] for name in SUMMARY_KEEP
           if name not in ("status", "distance_travelled_in", "max_left_wheel_speed_rpm",
                           "max_right_wheel_speed_rpm")},
        **{f"physical_{name}": value for name, value in measured.items()},
        "thesis_distance_in": thesis_distance,
        "thesis_axle_speed_rpm": thesis_rpm,
        "thesis_outcome": run.outcome,
        "thesis_outcome_stated": run.outcome_stated,
        "thesis_overturn_axle_speed_rpm": thesis_overturn_rpm,
        "distance_difference_in": None if gap is None else -gap,
        "distance_difference_pct": None if gap is None else -gap / thesis_distance * 100.0,
        "axle_speed_difference_rpm": None if thesis_rpm is None else max(left_rpm, right_rpm) - thesis_rpm,
        "outcome_agrees": (OUTCOME_OF_STATUS[str(summary["status"])] == "rolled over") == (
            run.outcome == "rolled over"),
        "no_rr_status": str(no_rr["status"]),
        "no_rr_distance_in": no_rr_distance,
        "no_rr_max_axle_speed_rpm": max(float(no_rr["max_left_wheel_speed_rpm"]),
                                        float(no_rr["max_right_wheel_speed_rpm"])),
        "rr_distance_effect_in": no_rr_distance - distance,
        # the share of the gap the sensitivity closes, where physical falls short of Adams
        "rr_share_of_distance_gap": (no_rr_distance - distance) / gap if gap is not None and gap > 0 else None,
        "lossless_distance_bound_in": lossless_distance_bound_in(run) if scale == 1.0 else None,
        "no_slip_distance_in": no_slip_distance_in(run) if scale == 1.0 else None,
    }
    return row


# ---------------------------------------------------------------------------------------------
# Threshold searches (ours)


def _reached(summary, event):
    rolled = pd.notna(summary["overturn_time_s"]) or pd.notna(summary["pitchover_time_s"])
    return rolled if event == "rollover" else rolled or pd.notna(summary["tipup_time_s"])


def search_thresholds(keys, n_threads=None):
    """For each searched run in ``keys``: scan ``SCAN_SCALES``, then refine the first scale at which each
    event is reached by ``REFINE_ROUNDS`` rounds. Returns (thresholds table, probes table)."""
    searched = [key for key in SEARCHES if key in keys]
    base = {key: adams_runs.by_key(SEARCHES[key]) for key in searched}
    probes = []

    def run_batch(jobs):  # jobs: (key, event or "scan", round, scale)
        frame = simulate([rollout(base[key], scale) for key, _, _, scale in jobs], n_threads=n_threads)
        for (key, event, round_, scale), (_, summary) in zip(jobs, frame.iterrows()):
            probes.append({"key": key, "search": event, "round": round_, "torque_scale": scale, **summary})

    run_batch([(key, "scan", 0, s) for key in searched for s in SCAN_SCALES])
    brackets = {}
    for key in searched:
        scan = [p for p in probes if p["key"] == key]
        for event in EVENTS:
            hits = [p["torque_scale"] for p in scan if _reached(p, event)]
            if not hits:
                brackets[key, event] = None
                continue
            high = min(hits)
            below = [p["torque_scale"] for p in scan if p["torque_scale"] < high]
            brackets[key, event] = [max(below) if below else 0.0, high]
    for round_ in range(1, REFINE_ROUNDS + 1):
        jobs = []
        for (key, event), bracket in brackets.items():
            if bracket is None or bracket[0] == 0.0:
                continue
            low, high = bracket
            jobs += [(key, event, round_, low + (high - low) * i / (REFINE_POINTS + 1))
                     for i in range(1, REFINE_POINTS + 1)]
        if not jobs:
            break
        start = len(probes)
        run_batch(jobs)
        for (key, event), bracket in brackets.items():
            new = [p for p in probes[start:] if p["key"] == key and p["search"] == event]
            hits = [p["torque_scale"] for p in new if _reached(p, event)]
            if new and hits:
                high = min(hits)
                below = [p["torque_scale"] for p in new if p["torque_scale"] < high]
                bracket[:] = [max(below) if below else bracket[0], high]
            elif new:
                bracket[0] = max(p["torque_scale"] for p in new)
    probes = pd.DataFrame(probes)
    rows = [_threshold_row(key, event, base[key], brackets[key, event], probes) for key in searched
            for event in EVENTS]
    return pd.DataFrame(rows), probes


def _threshold_row(key, event, base, bracket, probes):
    run = adams_runs.by_key(key)
    scan = probes[(probes["key"] == key) & (probes["search"] == "scan")].sort_values("torque_scale")
    ours = probes[probes["key"] == key]
    reached = np.array([_reached(p, event) for _, p in ours.iterrows()], dtype=bool)
    scales = ours["torque_scale"].to_numpy()
    # some probe above the first scale that reached the event did not reach it (scan or refinement)
    non_monotone = bool(reached.any() and (~reached & (scales > scales[reached].min())).any())
    statement = next((r.statement for r in run.thresholds), "")
    quote = next((r.quote for r in run.thresholds), "")
    row = {"key": key, "section": run.section, "label": LABELS[key], "profile_of": base.key, "event": event,
           "event_meaning": EVENTS[event], "thesis_statement": statement, "thesis_quote": quote,
           "thesis_overturn_axle_speed_rpm": next((r.value for r in run.reported
                                                   if r.quantity == "overturn_axle_speed_rpm"), None),
           "scan_min_scale": SCAN_SCALES[0], "scan_max_scale": SCAN_SCALES[-1],
           "found": bracket is not None, "non_monotone": non_monotone}
    peak = max(_peak(base.left_torque_in_lbf), _peak(base.right_torque_in_lbf))
    if bracket is None:
        top = scan.iloc[-1]
        return {**row, "scale_low": None, "scale_high": None, "peak_torque_at_threshold_in_lbf": None,
                "status_at_threshold": None, "event_kind": None, "event_time_s": None, "axle_speed_at_event_rpm": None,
                "max_axle_speed_before_event_rpm": None, "forward_speed_at_event_ips": None,
                "status_at_scan_max": str(top["status"]),
                "max_axle_speed_at_scan_max_rpm": max(top["max_left_wheel_speed_rpm"],
                                                      top["max_right_wheel_speed_rpm"]),
                "peak_torque_at_scan_max_in_lbf": peak * SCAN_SCALES[-1]}
    low, high = bracket
    at = probes[(probes["key"] == key) & (probes["torque_scale"] == high)].iloc[0]
    name = ("overturn" if pd.notna(at["overturn_time_s"]) and (
        pd.isna(at["pitchover_time_s"]) or at["overturn_time_s"] <= at["pitchover_time_s"]) else
        "pitchover" if pd.notna(at["pitchover_time_s"]) else "tipup") if event == "rollover" else "tipup"
    return {**row, "scale_low": low, "scale_high": high, "peak_torque_at_threshold_in_lbf": peak * high,
            "status_at_threshold": str(at["status"]), "event_kind": name,
            "event_time_s": float(at[f"{name}_time_s"]),
            "axle_speed_at_event_rpm": max(abs(at[f"left_wheel_speed_at_{name}_rpm"]),
                                           abs(at[f"right_wheel_speed_at_{name}_rpm"])),
            "max_axle_speed_before_event_rpm": max(at["max_left_wheel_speed_rpm"], at["max_right_wheel_speed_rpm"]),
            "forward_speed_at_event_ips": float(at[f"forward_speed_at_{name}_ips"]),
            "status_at_scan_max": str(scan.iloc[-1]["status"]),
            "max_axle_speed_at_scan_max_rpm": max(scan.iloc[-1]["max_left_wheel_speed_rpm"],
                                                  scan.iloc[-1]["max_right_wheel_speed_rpm"]),
            "peak_torque_at_scan_max_in_lbf": peak * SCAN_SCALES[-1]}


# ---------------------------------------------------------------------------------------------
# Explanations, one per row, from the numbers


def _pct(value, reference):
    return f"{(value / reference - 1.0) * 100:+.0f} %"


def _events_text(row):
    parts = []
    if pd.notna(row["physical_first_liftoff_time_s"]):
        parts.append(f"first lift-off {row['physical_first_liftoff_tire']} at "
                     f"{row['physical_first_liftoff_time_s']:.2f} s")
    if pd.notna(row["physical_tipup_time_s"]):
        parts.append(f"tip-up at {row['physical_tipup_time_s']:.2f} s")
    if pd.notna(row["physical_overturn_time_s"]):
        parts.append(f"overturn at {row['physical_overturn_time_s']:.2f} s")
    if pd.notna(row["physical_pitchover_time_s"]):
        parts.append(f"pitch-over at {row['physical_pitchover_time_s']:.2f} s")
    return ", ".join(parts) if parts else "every tire on the ground throughout"


def _spinning(row):
    """Whether the faster axle's wheel surface outran G's top speed by half again: wheels spinning."""
    surface = row["physical_max_axle_speed_rpm"] * RPM_TO_IPS_LOADED
    return surface > 1.5 * row["physical_max_ground_speed_ips"]


def _rr_sentence(row):
    peak = max(row["peak_torque_left_in_lbf"], row["peak_torque_right_in_lbf"])
    thrust = (row["peak_torque_left_in_lbf"] + row["peak_torque_right_in_lbf"]) / WHEEL_RADIUS_IN
    mu = DEFAULTS["tire_rolling_resistance_coeff"]
    share = row["rr_share_of_distance_gap"]
    stuck = ", and the vehicle could not move" if mu * WEIGHT_LBF > thrust else ""
    share_text = "" if share is None or pd.isna(share) else f", {share * 100:.0f} % of the gap to Adams"
    change = (f"setting it to 0 changes the distance by {row['rr_distance_effect_in']:+.1f} in "
              f"({row['rr_distance_effect_in'] / row['physical_distance_in'] * 100:+.1f} %{share_text})")
    if row["no_rr_status"] != row["physical_status"]:
        change += f" and the run ends {row['no_rr_status']} instead of {row['physical_status']}"
    text = (f"Rolling resistance (sensitivity, not a tuning): as a drag, the listing's mu_rr = {mu:g} would be "
            f"{mu:g} x {WEIGHT_LBF:.0f} lbf = {mu * WEIGHT_LBF:.1f} lbf against the {thrust:.1f} lbf the peak torque "
            f"gives ({peak:.1f} lbf*in per driven side over 4 in){stuck}; ")
    if _spinning(row):
        return text + (f"here the driven wheels spin (traction saturated), so it does take thrust, and the run sits at "
                       f"its roll-over threshold: {change}.")
    return text + (f"yet {change}: the model applies it as a force at the contact point inside each wheel's torque "
                   f"balance, so a torque-driven wheel pays it with slip (its axle turns "
                   f"{row['physical_max_axle_speed_rpm'] - row['no_rr_max_axle_speed_rpm']:.0f} rpm faster), not "
                   f"thrust.")


def _axle_sentence(row, run):
    rpm = row["physical_max_axle_speed_rpm"]
    final, top = row["physical_final_ground_speed_ips"], row["physical_max_ground_speed_ips"]
    text = (f"Its axles reach {row['physical_max_left_axle_speed_rpm']:.0f} / "
            f"{row['physical_max_right_axle_speed_rpm']:.0f} rpm (left / right)")
    growing = (f"G is still speeding up at the end ({final:.0f} in/s)" if final >= 0.98 * top else
               f"G speeds up until the torque comes off ({top:.0f} in/s at most)")
    if run.axle_speed_rpm is None:
        return text + f"; the text gives no axle speed for this run; {growing}."
    ours, theirs = rpm * RPM_TO_IPS_LOADED, run.axle_speed_rpm * RPM_TO_IPS_4IN
    radius = (f"the wheels roll on their {LOADED_RADIUS_IN:.1f} in loaded radius (1 rpm = {RPM_TO_IPS_LOADED:.3f} "
              f"in/s), not the 4 in of the thesis's arithmetic ({RPM_TO_IPS_4IN:.3f} in/s)")
    text += f" against the text's {run.axle_speed_rpm:g} rpm ({row['axle_speed_difference_rpm']:+.0f} rpm)"
    if abs(ours / theirs - 1.0) < 0.1:
        return text + (f": as wheel-surface speeds the two agree, {ours:.0f} and {theirs:.0f} in/s "
                       f"({_pct(ours, theirs)}), so the radius alone makes the difference: {radius}.")
    return text + (f". Two reasons: with torque drive nothing caps the speed (no back-EMF, no drag), so {growing}; "
                   f"and {radius}: as wheel-surface speeds the two are {ours:.0f} and {theirs:.0f} in/s "
                   f"({_pct(ours, theirs)}).")


def _outcome_sentence(row, run):
    thesis = {"safe": "safe", "rolled over": "rolled over", "lifted": "lifted"}[run.outcome]
    how = "stated" if run.outcome_stated else "implied, our reading"
    verdict = "agrees" if row["outcome_agrees"] else "disagrees"
    return (f"Outcome: {row['physical_status']} ({_events_text(row)}); the text: {thesis} ({how}); on rolling over "
            f"or not the model {verdict}.")


def _straight_explanation(row, run, rows):
    thesis = run.distance_in
    bound = row["lossless_distance_bound_in"]
    ideal = row["no_slip_distance_in"]
    parts = [f"Physical covers {row['physical_distance_in']:.0f} in ({_pct(row['physical_distance_in'], thesis)} "
             f"against Adams's {thesis:g} in; G's displacement {row['physical_displacement_in']:.0f} in)."]
    per_wheel = lossless_distance_bound_in(run, WHEELS_PER_SIDE)
    factor = torque_factor_for(run, thesis)
    surface = "on flat ground" if run.terrain.kind != "plane" else f"up the {run.terrain.grade_deg:g} deg grade"
    parts.append(
        f"Even a lossless {DEFAULTS['chassis_mass_lbm']:g} lbm vehicle on rigid 4 in wheels, no wheel inertia, "
        f"driven by these torques {surface} covers at most {bound:.0f} in in {row['end_time_s']:g} s: Adams's "
        f"{thesis:g} in needs {factor:.2f} times the stated torque, or wheels rolling on "
        f"{WHEEL_RADIUS_IN / factor:.1f} in (read per wheel, {WHEELS_PER_SIDE} per side, the torque would give "
        f"{per_wheel:.0f} in): the Adams run's torque, mass or rolling radius was not what the text gives. "
        f"Physical covers {row['physical_displacement_in'] / ideal * 100:.0f} % of its own "
        f"no-slip ideal ({ideal:.0f} in at its {LOADED_RADIUS_IN:.1f} in loaded radius, wheel inertia included)"
        f"{_ideal_rest(row, run)}.")
    if run.terrain.kind == "plane":
        flat = rows.get("straight_accelerating")
        if flat is not None:
            ours = flat["physical_distance_in"] - row["physical_distance_in"]
            theirs = flat["thesis_distance_in"] - thesis
            pull = WEIGHT_LBF * math.sin(math.radians(run.terrain.grade_deg))
            parts.append(
                f"The grade takes {ours:.0f} in off physical's flat run "
                f"({ours / flat['physical_distance_in'] * 100:.0f} %) and {theirs:.0f} in off Adams's "
                f"({theirs / flat['thesis_distance_in'] * 100:.0f} %): its pull, "
                f"W sin {run.terrain.grade_deg:g} deg = {pull:.2f} lbf, alone takes "
                f"{-no_slip_distance_in(run, 0.0):.0f} in off a rolling vehicle in {row['end_time_s']:g} s "
                f"({-lossless_distance_bound_in(run, 0.0):.0f} in "
                f"without wheel inertia), so the losses agree in inches and differ in per cent because physical's runs "
                f"are shorter. Physical first rolls back {row['physical_roll_back_in']:.1f} in, until the rising "
                f"torque holds it.")
    if run.terrain.kind == "plank":
        parts.append(f"G rises {row['physical_max_g_rise_in']:.2f} in crossing the {run.terrain.height_in:g} in bump "
                     f"(highest at {row['physical_max_g_rise_time_s']:.2f} s).")
    parts.append(_axle_sentence(row, run))
    if run.key == "oblique_bump":
        top = run.axle_speed_rpm * RPM_TO_IPS_4IN
        parts.append(f"The text is inconsistent here: {thesis:g} in cannot be covered in {row['end_time_s']:g} s at "
                     f"{run.axle_speed_rpm:g} rpm ({top:.1f} in/s at 4 in: at most {top * row['end_time_s']:.0f} in); "
                     f"nothing here is tuned toward it.")
    parts.append(_rr_sentence(row))
    parts.append(_outcome_sentence(row, run))
    return " ".join(parts)


def _zero_sides(run):
    """The sides whose torque is zero at a knot where the other side's is not."""
    sides = []
    for left, right in zip(run.left_torque_in_lbf, run.right_torque_in_lbf):
        for side, own, other in (("left", left, right), ("right", right, left)):
            if own == 0.0 and other > 0.0 and side not in sides:
                sides.append(side)
    return sides


def _ideal_rest(row, run):
    share = row["physical_displacement_in"] / row["no_slip_distance_in"]
    if share > 1.0:
        return (f", {(share - 1) * 100:.0f} % above it: the ideal's fixed {LOADED_RADIUS_IN:.1f} in lever arm is "
                f"an approximation")
    return "; the rest is slip" + (" and the bump" if run.terrain.kind == "plank" else "")


def _free_side_sentence(row, run):
    sides = _zero_sides(run)
    turn = row["physical_heading_change_deg"]
    radius = (f" (a mean path radius of {row['physical_distance_in'] / math.radians(abs(turn)):.0f} in)"
              if abs(turn) > 90.0 else "")
    free_rpm = min(row["physical_max_left_axle_speed_rpm"], row["physical_max_right_axle_speed_rpm"])
    return (f"Under torque drive a side at zero torque rolls freely (the {' and '.join(sides)} side's torque is 0 "
            f"while the other's is not; the slower side's axle still reaches {free_rpm:.0f} rpm), so only the "
            f"difference in thrust turns the vehicle: its heading changes {turn:+.0f} deg over the run{radius}. In the "
            f"listing's throttle drive a side at zero throttle brakes (T = -T_max omega / omega_max); the text does "
            f"not give the Adams motor's law.")


def _turn_explanation(row, run):
    parts = []
    if run.distance_in is not None:
        parts.append(f"Physical covers {row['physical_distance_in']:.0f} in of path "
                     f"({_pct(row['physical_distance_in'], run.distance_in)} against Adams's {run.distance_in:g} in).")
    else:
        parts.append(f"The text gives no distance (only the path); physical covers "
                     f"{row['physical_distance_in']:.0f} in.")
    parts.append(_free_side_sentence(row, run))
    parts.append(_axle_sentence(row, run))
    if run.distance_in is not None and run.axle_speed_rpm is not None:
        hold = run.distance_in / (run.axle_speed_rpm * RPM_TO_IPS_4IN)
        parts.append(f"Adams's {run.distance_in:g} in at up to {run.axle_speed_rpm:g} rpm needs {hold:.1f} s at that "
                     f"speed at 4 in, {hold / row['end_time_s'] * 100:.0f} % of the {row['end_time_s']:g} s run: its "
                     f"vehicle must have reached its speed early, while physical's rises with the torque's whole "
                     f"hold (mean {row['physical_distance_in'] / row['end_time_s']:.0f} in/s, Adams "
                     f"{run.distance_in / row['end_time_s']:.0f} in/s).")
    if run.outcome == "rolled over" and row["physical_outcome"] != "rolled over":
        peak = max(row["peak_torque_left_in_lbf"], row["peak_torque_right_in_lbf"])
        parts.append(f"The text's overturn at about {row['thesis_overturn_axle_speed_rpm']:g} rpm (read as this "
                     f"run's) does not happen at the stated {peak:g} lbf*in; the threshold search scales the torque "
                     f"until it does.")
    parts.append(_rr_sentence(row))
    parts.append(_outcome_sentence(row, run))
    return " ".join(parts)


def _higher_explanation(row, run, threshold):
    surface = row["physical_max_left_axle_speed_rpm"] * RPM_TO_IPS_LOADED
    parts = [f"Torque: the text's Fig 4.18 is lost, so this row is our search's, not the text's: the 4.1.2.1 profile "
             f"at the smallest scale found to roll over, {row['torque_scale']:.3f} (peak "
             f"{row['peak_torque_left_in_lbf']:.1f} lbf*in on the driven side; no roll-over at "
             f"{threshold['scale_low']:.4f}).",
             f"Physical covers {row['physical_distance_in']:.0f} in "
             f"({_pct(row['physical_distance_in'], run.distance_in)} against Adams's {run.distance_in:g} in) and "
             f"overturns at {row['physical_overturn_time_s']:.2f} s with the driven axle at "
             f"{row['physical_left_wheel_speed_at_overturn_rpm']:.0f} rpm against the text's "
             f"{run.axle_speed_rpm:g} rpm: the driven wheels spin, their surface at up to {surface:.0f} in/s while G "
             f"moves at {row['physical_max_ground_speed_ips']:.0f} in/s at most, so this axle speed measures wheel "
             f"spin, not the vehicle's speed.",
             _rr_sentence(row), _outcome_sentence(row, run)]
    return " ".join(parts)


def explain(rows, thresholds):
    """The explanation sentence(s) of every row (dict key -> text)."""
    by_key = {row["key"]: row for row in rows}
    texts = {}
    for row in rows:
        run = adams_runs.by_key(row["key"])
        if row["torque_source"] != "text":
            threshold = thresholds[(thresholds["key"] == row["key"]) & (thresholds["event"] == "rollover")].iloc[0]
            texts[row["key"]] = _higher_explanation(row, run, threshold)
        elif run.left_torque_in_lbf == run.right_torque_in_lbf:
            texts[row["key"]] = _straight_explanation(row, run, by_key)
        else:
            texts[row["key"]] = _turn_explanation(row, run)
    return texts


def _heading_speed(ips):
    return f"{abs(ips):.0f} in/s along its heading" + (" (backwards)" if ips < 0 else "")


def threshold_sentence(t):
    """One sentence for a threshold row (ours, not the text's)."""
    step = SCAN_SCALES[1] - SCAN_SCALES[0]
    scan = f"scale {t['scan_min_scale']:g}-{t['scan_max_scale']:g} of the profile, step {step:g}"
    if not t["found"]:
        return (f"does not {t['event'].replace('rollover', 'roll over').replace('tipup', 'tip up')} anywhere in "
                f"the scan ({scan}); at {t['scan_max_scale']:g} ({t['peak_torque_at_scan_max_in_lbf']:.1f} lbf*in "
                f"peak) it ends {t['status_at_scan_max']} with the axle at "
                f"{t['max_axle_speed_at_scan_max_rpm']:.0f} rpm.")
    kind = {"overturn": "overturns", "pitchover": "pitches over", "tipup": "tips up"}[t["event_kind"]]
    speed = t["axle_speed_at_event_rpm"]
    text = (f"{kind} from scale {t['scale_high']:.4f} ({t['peak_torque_at_threshold_in_lbf']:.1f} lbf*in peak; not "
            f"at {t['scale_low']:.4f}), at {t['event_time_s']:.2f} s, the faster axle at {speed:.0f} rpm (its wheel "
            f"surface at {speed * RPM_TO_IPS_LOADED:.0f} in/s), G at {_heading_speed(t['forward_speed_at_event_ips'])}")
    if t["event"] == "rollover" and pd.notna(t["thesis_overturn_axle_speed_rpm"]):
        text += f"; the text: {t['thesis_overturn_axle_speed_rpm']:g} rpm"
    if t["non_monotone"]:
        text += " (not monotone: some larger scales probed do not reach it; this is the smallest scale found)"
    return text + "."


def _threshold_conclusion(thresholds, table):
    """A closing sentence on the searches' roll-overs, from their numbers."""
    found = thresholds[(thresholds["event"] == "rollover") & thresholds["found"]]
    missing = thresholds[(thresholds["event"] == "rollover") & ~thresholds["found"]]
    parts = []
    if len(found):
        ratio = found["axle_speed_at_event_rpm"] / found["thesis_overturn_axle_speed_rpm"].astype(float)
        parts.append(
            f"Where the physical variant rolls over ({'; '.join(found['label'])}), it takes "
            f"{found['scale_high'].min():.2f} to {found['scale_high'].max():.2f} times the text's torque, and the "
            f"faster axle then turns at {found['axle_speed_at_event_rpm'].min():.0f} to "
            f"{found['axle_speed_at_event_rpm'].max():.0f} rpm"
            + (f", {ratio.min():.1f} to {ratio.max():.1f} times the text's overturn speeds" if ratio.notna().any()
               else "") + ".")
        scaled = table[table["torque_source"] != "text"]
        for _, row in scaled.iterrows():
            parts.append(
                f"In the {row['label']} row above (the search's run), the driven wheels' surface reaches "
                f"{row['physical_max_left_axle_speed_rpm'] * RPM_TO_IPS_LOADED:.0f} in/s while G never passes "
                f"{row['physical_max_ground_speed_ips']:.0f} in/s: at these torques the wheels spin, and the axle "
                f"speed measures the spin, not the vehicle's speed; the text's thresholds cannot be compared with "
                f"them as speeds of the vehicle.")
    if len(missing):
        parts.append(f"No roll-over up to {SCAN_SCALES[-1]:g} times the torque: {'; '.join(missing['label'])}.")
    return " ".join(parts)


# ---------------------------------------------------------------------------------------------
# Figures


PHYSICAL_COLOR, NO_RR_COLOR, ADAMS_COLOR, BOUND_COLOR = "tab:blue", "lightsteelblue", "tab:orange", "black"


def _run_label(row):
    return f"{row['section']} {row['label']}"


def distance_speed_figure(table, path):
    """Distance and axle speed per run: physical, physical without rolling resistance, Adams."""
    fig = Figure(figsize=(11.0, 0.55 * len(table) + 2.2), layout="constrained")
    ax_d, ax_n = fig.subplots(1, 2, sharey=True)
    y = np.arange(len(table))[::-1]
    h = 0.26
    ax_d.barh(y + h, table["physical_distance_in"], h, color=PHYSICAL_COLOR, label="physical (mu_rr = 0.15)")
    ax_d.barh(y, table["no_rr_distance_in"], h, color=NO_RR_COLOR, label="physical, mu_rr = 0 (sensitivity)")
    ax_d.barh(y - h, table["thesis_distance_in"].astype(float), h, color=ADAMS_COLOR, label="Adams (thesis text)")
    bound = table["lossless_distance_bound_in"].astype(float).to_numpy()
    has = np.isfinite(bound)
    ax_d.vlines(bound[has], y[has] - 1.6 * h, y[has] + 1.6 * h, color=BOUND_COLOR, lw=2.0)
    ax_d.plot([], [], color=BOUND_COLOR, lw=2.0, label="lossless bound: 60 lbm, rigid 4 in wheels, the stated torque")
    ax_n.barh(y + h / 2, table["physical_max_axle_speed_rpm"], h, color=PHYSICAL_COLOR)
    ax_n.barh(y - h / 2, table["thesis_axle_speed_rpm"].astype(float), h, color=ADAMS_COLOR)
    overturn = table["thesis_overturn_axle_speed_rpm"].astype(float)
    ax_n.plot(overturn, y, "x", color="crimson", ms=9, mew=2.0, label="Adams overturn speed (thesis text)")
    text_rows = (table["torque_source"] == "text").to_numpy()
    for ax, what, columns, offset in (
            (ax_d, "distance travelled by G [in]", ("physical_distance_in", "no_rr_distance_in", "thesis_distance_in",
                                                     "lossless_distance_bound_in"), h),
            (ax_n, "max axle speed [rpm] (physical: faster side)", ("physical_max_axle_speed_rpm",
                                                                    "thesis_axle_speed_rpm",
                                                                    "thesis_overturn_axle_speed_rpm"), h / 2)):
        ax.set_xlabel(what)
        ax.grid(axis="x", alpha=0.3)
        # the axis fits the runs at the text's torques; a searched run's far larger values are written out
        limit = 1.12 * np.nanmax(table.loc[text_rows, list(columns)].astype(float).to_numpy())
        ax.set_xlim(0, limit)
        for yy, value in zip(y, table[columns[0]].astype(float)):
            if value > limit:
                ax.text(0.99 * limit, yy + offset, f"{value:.0f} →", ha="right", va="center", fontsize=7,
                        color="white", fontweight="bold")
    missing_d = table["thesis_distance_in"].isna()
    for yy in y[missing_d.to_numpy()]:
        ax_d.text(5, yy - h, "no distance in the text", va="center", fontsize=7, color="0.35")
    missing_n = table["thesis_axle_speed_rpm"].isna()
    for yy in y[missing_n.to_numpy()]:
        ax_n.text(5, yy - h / 2, "no axle speed in the text", va="center", fontsize=7, color="0.35")
    ax_d.set_yticks(y, [_run_label(r) for _, r in table.iterrows()], fontsize=8)
    ax_d.set_title("Distance over the run", fontsize=10)
    ax_n.set_title("Axle speed", fontsize=10)
    handles, names = ax_d.get_legend_handles_labels()
    more = ax_n.get_legend_handles_labels()
    fig.legend(handles + more[0], names + more[1], loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle("Adams runs of Chapter 4: the physical variant (torque drive) against the thesis's figures",
                 fontsize=11)
    fig.savefig(path, dpi=110)
    return path


def axle_speed_figure(table, histories, path):
    """Left and right axle speed against time, a panel per run, the text's axle speed dashed."""
    n = len(table)
    cols = 3 if n > 4 else n
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.0 * cols, 2.9 * rows + 0.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    to_rpm = 60.0 / (2.0 * math.pi)
    for ax, (_, row) in zip(axes, table.iterrows()):
        history = histories[row["key"]]
        t = history["t_s"]
        ax.plot(t, history["thdL_rad_per_s"] * to_rpm, color="tab:blue", lw=1.4, label="left axle")
        ax.plot(t, history["thdR_rad_per_s"] * to_rpm, color="tab:green", lw=1.2, ls="--", label="right axle")
        if pd.notna(row["thesis_axle_speed_rpm"]):
            ax.axhline(row["thesis_axle_speed_rpm"], color=ADAMS_COLOR, lw=1.5, ls=":",
                       label="Adams axle speed (text)")
        if pd.notna(row["thesis_overturn_axle_speed_rpm"]):
            ax.axhline(row["thesis_overturn_axle_speed_rpm"], color="crimson", lw=1.2, ls="-.",
                       label="Adams overturn speed (text)")
        for column, color in (("physical_first_liftoff_time_s", "0.5"), ("physical_tipup_time_s", "purple"),
                              ("physical_overturn_time_s", "crimson")):
            if pd.notna(row[column]):
                ax.axvline(row[column], color=color, lw=0.9)
        title = f"{row['section']} {row['label']}"
        if row["torque_source"] != "text":
            title += f"\n(our search: torque x {row['torque_scale']:.3f})"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("time [s]", fontsize=8)
        ax.set_ylabel("axle speed [rpm]", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        ax.axhline(0.0, color="0.3", lw=0.6)
    for ax in axes[n:]:
        ax.set_visible(False)
    handles = [axes[0].plot([], [], color=c, ls=ls, lw=lw)[0] for c, ls, lw in
               (("tab:blue", "-", 1.4), ("tab:green", "--", 1.2), (ADAMS_COLOR, ":", 1.5), ("crimson", "-.", 1.2),
                ("0.5", "-", 0.9), ("purple", "-", 0.9), ("crimson", "-", 0.9))]
    names = ["left axle (physical)", "right axle (physical)", "Adams axle speed (text)",
             "Adams overturn speed (text)", "first tire lift-off", "tip-up", "overturn"]
    fig.legend(handles, names, loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle("Axle speed (wheels relative to the chassis, + rolling forward) against time, physical variant "
                 "with the text's torque profiles", fontsize=11)
    fig.savefig(path, dpi=110)
    return path


def _straight(key):
    run = adams_runs.by_key(key)
    return run.times_s is not None and run.left_torque_in_lbf == run.right_torque_in_lbf


def path_figure(table, histories, path):
    """G's path of every run (Global Y across, Global X up, as the thesis's path figures): the straight runs
    (Y stretched, so a drift shows) beside the turning runs (to scale)."""
    straight = table[[_straight(k) for k in table["key"]]]
    turning = table[[not _straight(k) for k in table["key"]]]
    panels = [(part, title) for part, title in ((straight, "straight runs (Y stretched)"),
                                                 (turning, "turning runs (to scale)")) if len(part)]
    fig = Figure(figsize=(5.2 * len(panels) + 1.0, 7.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    colors = {key: f"C{i}" for i, key in enumerate(table["key"])}
    for ax, (part, title) in zip(axes, panels):
        for _, row in part.iterrows():
            history, color = histories[row["key"]], colors[row["key"]]
            ax.plot(history["y_in"], history["x_in"], color=color, lw=1.4, label=_run_label(row))
            ax.plot(history["y_in"].iloc[-1], history["x_in"].iloc[-1], "s", color=color, ms=5)
            if pd.notna(row["physical_overturn_time_s"]):
                at = history.iloc[int(np.argmin(np.abs(history["t_s"] - row["physical_overturn_time_s"])))]
                ax.plot(at["y_in"], at["x_in"], "X", color=color, mec="black", ms=10)
            if adams_runs.by_key(row["key"]).terrain.kind == "plank":
                (plank,) = terrain_of(adams_runs.by_key(row["key"])).planks
                across = np.array([-12.0, 12.0])
                tilt = math.tan(math.radians(plank.angle_deg))
                ax.fill_between(across, plank.x_in - plank.width_in / 2 + tilt * across,
                                plank.x_in + plank.width_in / 2 + tilt * across, color=color, alpha=0.35, lw=0)
        ax.set_xlabel("Global Y [in] (right of the start heading)")
        ax.set_ylabel("Global X [in] (start heading)")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        if part is straight:
            ax.set_xlim(-12.0, 12.0)
        else:
            ax.set_aspect("equal", adjustable="datalim")
    handles, names = [], []
    for ax in axes:
        h, n = ax.get_legend_handles_labels()
        handles += h
        names += n
    handles += [axes[0].fill_between([], [], [], color="0.55", alpha=0.35, lw=0),
                axes[0].plot([], [], "s", color="0.5", ms=5)[0],
                axes[0].plot([], [], "X", color="0.5", mec="black", ms=10)[0]]
    names += ["bump (assumed position and width), in its run's colour", "end of run", "overturn"]
    fig.legend(handles, names, loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle("Path of G, physical variant with the text's torque profiles", fontsize=11)
    fig.savefig(path, dpi=110)
    return path


def threshold_figure(probes, thresholds, path):
    """Each search's scan: the faster axle's max speed against the torque scale, coloured by status."""
    keys = list(dict.fromkeys(thresholds["key"]))
    cols = 3
    rows = math.ceil(len(keys) / cols)
    fig = Figure(figsize=(4.2 * cols, 3.0 * rows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    status_color = {"finished": "forestgreen", "lifted": "goldenrod", "tipped_up": "purple", "overturned": "crimson",
                    "pitched_over": "black", "diverged": "0.6"}
    for ax, key in zip(axes, keys):
        part = probes[probes["key"] == key].sort_values("torque_scale")
        speed = np.maximum(part["max_left_wheel_speed_rpm"], part["max_right_wheel_speed_rpm"])
        for status, color in status_color.items():
            chosen = part["status"] == status
            ax.plot(part.loc[chosen, "torque_scale"], speed[chosen], "o", color=color, ms=4)
        rows_ = thresholds[thresholds["key"] == key]
        stated = rows_["thesis_overturn_axle_speed_rpm"].iloc[0]
        if pd.notna(stated):
            ax.axhline(stated, color=ADAMS_COLOR, ls=":", lw=1.5)
        for _, t in rows_[rows_["found"]].iterrows():
            ax.axvline(t["scale_high"], color="crimson" if t["event"] == "rollover" else "purple", lw=0.9, ls="--")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_title(f"{rows_['section'].iloc[0]} {rows_['label'].iloc[0]}", fontsize=9)
        ax.set_xlabel("torque scale (x the text's profile)", fontsize=8)
        ax.set_ylabel("max axle speed [rpm]", fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3, which="both")
    for ax in axes[len(keys):]:
        ax.set_visible(False)
    handles = [axes[0].plot([], [], "o", color=c, ms=5)[0] for c in status_color.values()]
    names = [f"run ends {s}" for s in status_color]
    handles += [axes[0].plot([], [], color=ADAMS_COLOR, ls=":", lw=1.5)[0],
                axes[0].plot([], [], color="purple", ls="--", lw=0.9)[0],
                axes[0].plot([], [], color="crimson", ls="--", lw=0.9)[0]]
    names += ["Adams overturn speed (text)", "our tip-up threshold", "our roll-over threshold"]
    fig.legend(handles, names, loc="outside lower center", ncol=5, fontsize=8)
    fig.suptitle("Our threshold searches (not the text's): max axle speed before any overturn, by torque scale",
                 fontsize=11)
    fig.savefig(path, dpi=110)
    return path


# ---------------------------------------------------------------------------------------------
# summary.md


def _f(value, spec=".0f", missing="-"):
    return missing if value is None or pd.isna(value) else format(float(value), spec)


def summary_markdown(table, thresholds, probes, record, timings, quick, files):
    mu = DEFAULTS["tire_rolling_resistance_coeff"]
    lines = [
        "# The thesis's Adams runs (Chapter 4) on the `physical` variant",
        "",
        *markdown_header(record),
        "",
        "## What was run",
        "",
        f"{'A quick selection, ' + str(len(table)) if quick else 'Every one'} of the {len(adams_runs.runs())} "
        f"Adams runs of Chapter 4 on the `physical` variant, its default options (quaternion attitude, "
        f"ground-normal unilateral torus tires with a rim stop, "
        f"gyroscopic terms, hull contact), `{INTEGRATOR}` at {record['dt_s'] * 1000:g} ms, with `drive = \"torque\"`: "
        "each side's motor torque is the text's profile in lbf*in (`studies/adams_runs.py`, piecewise linear through "
        "its knots, peak 1.0). No settle phase: each run lasts its profile (`end_time_s`). Where the text leaves "
        "something open, `adams_runs.py`'s reading is used (run lengths, ramp-downs, the circle's driven side = "
        "left, the lane change's and J-turn's profiles).",
        "",
        f"- Ground: flat; the 2 deg ramp is a plane rising along the start heading (`Terrain(\"plane\", 2.0)`); each "
        f"bump is a plank (`Plank`) {adams_runs.by_key('straight_bump').terrain.width_in:g} in wide with its top "
        f"edges rounded by {PLANK_EDGE_RADIUS_IN:g} in, its near edge "
        f"{adams_runs.by_key('straight_bump').terrain.start_x_in:g} in ahead of G's start on the centreline "
        f"(x = {DEFAULTS['cg_x_in'] + adams_runs.by_key('straight_bump').terrain.start_x_in:g} in): width, "
        f"cross-section and position are assumed (the text gives "
        "none); the oblique bump is turned 6 deg from square to the path.",
        f"- Raised CG (4.1.2): cg_z_in = -15 (15 in above the axles, the thesis G 5 in higher). The variant refuses "
        f"a hull that does not enclose G, so the hull's top is raised to hull_top_z_in = {RAISED_HULL_TOP_Z_IN:g} "
        f"({RAISED_CG_CLEARANCE_IN:g} in above G, as on the default vehicle); the rest of the hull is the default's.",
        "- Distance: the horizontal path length of G over the run (`distance_travelled_in`); the Parquet file also "
        "has G's start-to-end displacement (the text measured the displacement on its straight runs).",
        "- Axle speed: the largest |wheel speed relative to the chassis| of each side before any overturn "
        "(`max_*_wheel_speed_rpm`).",
        f"- Two facts behind most differences: (1) the model's wheels roll on their loaded radius, "
        f"{LOADED_RADIUS_IN:.1f} in (4 in less the 1 in a tire sinks under its sixth of the {WEIGHT_LBF:.0f} lbf "
        f"weight at k = {DEFAULTS['tire_stiffness_lbf_per_in']:g} lbf/in), so 1 rpm is "
        f"{RPM_TO_IPS_LOADED:.3f} in/s of wheel surface, not the {RPM_TO_IPS_4IN:.3f} in/s of the thesis's 4 in; "
        "(2) with torque drive nothing caps the speed: no back-EMF, no drag, so the speed grows for as long as the "
        "torque is on, and a side at zero torque rolls freely instead of braking.",
        "",
        "## The runs next to the thesis's Adams figures",
        "",
        "| section | run | physical distance [in] | Adams distance [in] | difference | physical max axle speed L / R "
        "[rpm] | Adams axle speed [rpm] | physical outcome (events) | Adams outcome |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        diff = ("-" if pd.isna(row["distance_difference_in"]) else
                f"{row['distance_difference_in']:+.0f} in ({row['distance_difference_pct']:+.0f} %)")
        thesis_out = row["thesis_outcome"] + ("" if row["thesis_outcome_stated"] else " (implied)")
        if pd.notna(row["thesis_overturn_axle_speed_rpm"]) and row["thesis_outcome"] != "rolled over":
            thesis_out += "; " + next(r.statement for r in adams_runs.by_key(row["key"]).thresholds)
        elif pd.notna(row["thesis_overturn_axle_speed_rpm"]):
            thesis_out += f" at {row['thesis_overturn_axle_speed_rpm']:g} rpm"
        name = row["label"] + ("" if row["torque_source"] == "text" else
                               f" (our search: torque x {row['torque_scale']:.3f})")
        lines.append(
            f"| {row['section']} | {name} | {row['physical_distance_in']:.0f} | {_f(row['thesis_distance_in'], 'g')} | "
            f"{diff} | {row['physical_max_left_axle_speed_rpm']:.0f} / "
            f"{row['physical_max_right_axle_speed_rpm']:.0f} | {_f(row['thesis_axle_speed_rpm'], 'g')} | "
            f"{row['physical_status']} ({_events_text(row)}) | {thesis_out} |")
    lines += ["", "Why they differ, run by run (every figure computed in this run):", ""]
    for _, row in table.iterrows():
        lines.append(f"- **{row['section']} {row['label']}** (`{row['key']}`). {row['explanation']}")
    lines += [
        "",
        "## Rolling resistance: the listing's option against the text (a sensitivity, not a tuning)",
        "",
        f"The text says tire rolling resistance was neglected; the listing (and so this model) applies "
        f"mu_rr = {mu:g}. Each run was rerun once with `tire_rolling_resistance_coeff = 0`:",
        "",
        "| section | run | distance, mu_rr = 0.15 [in] | distance, mu_rr = 0 [in] | change | share of the gap to "
        "Adams | max axle speed, 0.15 / 0 [rpm] |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        share = "-" if pd.isna(row["rr_share_of_distance_gap"]) else f"{row['rr_share_of_distance_gap'] * 100:.1f} %"
        lines.append(f"| {row['section']} | {row['label']} | {row['physical_distance_in']:.1f} | "
                     f"{row['no_rr_distance_in']:.1f} | {row['rr_distance_effect_in']:+.1f} in "
                     f"({row['rr_distance_effect_in'] / row['physical_distance_in'] * 100:+.1f} %) | {share} | "
                     f"{row['physical_max_axle_speed_rpm']:.0f} / {row['no_rr_max_axle_speed_rpm']:.0f} |")
    texts = table[table["torque_source"] == "text"]
    effects = texts["rr_distance_effect_in"] / texts["physical_distance_in"] * 100
    lines += [
        "",
        f"At the text's torques removing it changes the distances by {effects.min():+.1f} % to "
        f"{effects.max():+.1f} %. A drag of "
        f"mu_rr x W = {mu * WEIGHT_LBF:.1f} lbf would stop most of these runs (it exceeds the thrust of any "
        f"torque below {mu * WEIGHT_LBF * WHEEL_RADIUS_IN / 2:g} lbf*in per side on 4 in wheels); the listing's "
        "law (docs/physical.md, Friction: f_r = mu_t f_n "
        "sign(s) - mu_rr f_n) puts it into the tire's longitudinal force at the contact point, whose moment the "
        "wheel's own torque balance carries, so a torque-driven wheel answers it with more slip (it turns "
        "faster), and the thrust on the body is still the motor torque over the contact's lever arm. It is not "
        "what closes the gap to Adams.",
        "",
    ]
    if thresholds is not None:
        lines += [
            "## Thresholds: our search, not the text's",
            "",
            f"For each run whose text states an overturn, the torque profile (and terrain and vehicle) of the "
            f"run was multiplied by a scale, {SCAN_SCALES[0]:g} to {SCAN_SCALES[-1]:g} in steps of "
            f"{SCAN_SCALES[1] - SCAN_SCALES[0]:g}, then the first scale reaching each event was bracketed by "
            f"{REFINE_ROUNDS} rounds of {REFINE_POINTS} equally spaced probes (to ±"
            f"{(SCAN_SCALES[1] - SCAN_SCALES[0]) / (REFINE_POINTS + 1) ** REFINE_ROUNDS:.4f} in scale). Roll-over "
            "is |roll| > 90 deg or |pitch| > 90 deg; tip-up is the three tires of one side off the ground at once "
            "(on a square bump both sides leave it together: the vehicle jumps). The axle speed is the faster "
            "side's at the event.",
            "",
            "| section | run | the text says | our search: tips up | our search: rolls over |",
            "|---|---|---|---|---|",
        ]
        for key in dict.fromkeys(thresholds["key"]):
            part = thresholds[thresholds["key"] == key].set_index("event", drop=False)
            first = part.iloc[0]
            cells = []
            for event in EVENTS:
                t = part.loc[event]
                flag = "; not monotone" if t["non_monotone"] else ""
                cells.append(f"scale {t['scale_high']:.3f} ({t['peak_torque_at_threshold_in_lbf']:.1f} lbf*in{flag}), "
                             f"{t['event_kind'].replace('tipup', 'tip-up').replace('pitchover', 'pitch-over')} at "
                             f"{t['event_time_s']:.2f} s, axle {t['axle_speed_at_event_rpm']:.0f} rpm"
                             if t["found"] else f"none up to scale {t['scan_max_scale']:g} "
                             f"({t['max_axle_speed_at_scan_max_rpm']:.0f} rpm)")
            lines.append(f"| {first['section']} | {first['label']} | {first['thesis_statement']} | {cells[0]} | "
                         f"{cells[1]} |")
        lines += [""]
        for key in dict.fromkeys(thresholds["key"]):
            part = thresholds[thresholds["key"] == key].set_index("event", drop=False)
            first = part.iloc[0]
            if not part["found"].any():
                said = threshold_sentence(part.loc["rollover"]).replace("does not roll over", "neither tips up nor "
                                                                                                 "rolls over")
            else:
                said = "; it ".join(threshold_sentence(part.loc[e]).rstrip(".") for e in EVENTS) + "."
            lines.append(f"- **{first['section']} {first['label']}** (text: \"{first['thesis_quote']}\"): it {said}")
        lines += ["", _threshold_conclusion(thresholds, table)]
        jumps = probes[(probes["key"] == "straight_bump") & (probes["status"] == "tipped_up")]
        if len(jumps):
            lines += ["", f"On the straight bump the event rules' \"tip-up\" is a jump: in each of its {len(jumps)} "
                          f"probes that end tipped_up, |roll| stays below {jumps['max_abs_roll_deg'].max():.1g} deg "
                          f"throughout; the three tires of each side leave the ground together."]
        lines += [""]
    lines += [
        "## Where the text is inconsistent",
        "",
    ]
    for run in adams_runs.runs():
        if run.key not in set(table["key"]):
            continue
        for note in run.notes:
            if note.startswith("Inconsistent") or "implausible" in note:
                lines.append(f"- {run.section} `{run.key}` (from `adams_runs.py`): {note}")
    beyond = table[table["thesis_distance_in"].astype(float) > table["lossless_distance_bound_in"].astype(float)]
    radius = {r["key"]: WHEEL_RADIUS_IN / torque_factor_for(adams_runs.by_key(r["key"]), r["thesis_distance_in"])
              for _, r in beyond.iterrows()}
    if len(beyond):
        lines.append(
            "- Distances beyond what the stated torques can give at all (the lossless bound, "
            "`lossless_distance_bound_in`: 60 lbm, rigid 4 in wheels, no slip, no loss, no wheel inertia): "
            + "; ".join(f"{r['section']} {r['label']} {r['thesis_distance_in']:g} in against at most "
                        f"{r['lossless_distance_bound_in']:.0f} in (it needs a rolling radius of "
                        f"{radius[r['key']]:.1f} in)" for _, r in beyond.iterrows())
            + f". The text's torque figures and these distances cannot both be the Adams run's unless its 4 in "
              f"wheels rolled on those radii (this model's roll on {LOADED_RADIUS_IN:.1f} in).")
    lines += [
        "",
        "## Files",
        "",
        *[f"- `{name}`" for name in files],
        "",
        f"Computed in {timings['total_s']:.1f} s (runs {timings['runs_s']:.1f} s, threshold searches "
        f"{timings['search_s']:.1f} s, figures {timings['figures_s']:.1f} s; compilation included if the kernels "
        "were not cached).",
    ]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# The study


@dataclass
class AdamsStudy:
    table: pd.DataFrame
    thresholds: pd.DataFrame | None
    probes: pd.DataFrame | None
    files: list
    timings_s: dict
    summary: str


def run_study(out_dir, quick=False, n_threads=None, out=sys.stdout):
    """Run the Adams runs on the physical variant, write the tables, figures and summary.md into ``out_dir``."""
    started = time.perf_counter()
    keys = [r.key for r in adams_runs.runs() if not quick or r.key in QUICK_KEYS]
    arguments = {"quick": quick, "runs": keys, "drive": "torque", "plank_edge_radius_in": PLANK_EDGE_RADIUS_IN,
                 "raised_hull_top_z_in": RAISED_HULL_TOP_Z_IN, "n_threads": n_threads,
                 "scan_scales": None if quick else list(SCAN_SCALES),
                 "refine_rounds": None if quick else REFINE_ROUNDS, "refine_points": None if quick else REFINE_POINTS,
                 "trajectory_every_steps": TRAJECTORY_EVERY}
    record = provenance(STUDY, arguments, model=MODEL, integrator=INTEGRATOR)
    folder = StudyFolder(out_dir, STUDY, record)

    driven = [adams_runs.by_key(k) for k in keys if adams_runs.by_key(k).times_s is not None]
    thresholds = probes = None
    search_s = 0.0
    if not quick:
        begun = time.perf_counter()
        thresholds, probes = search_thresholds(keys, n_threads)
        search_s = time.perf_counter() - begun
    # the runs without a torque of their own take their search's roll-over threshold
    scaled = []
    for key in keys:
        run = adams_runs.by_key(key)
        if run.times_s is None and thresholds is not None and key in SEARCHES:
            t = thresholds[(thresholds["key"] == key) & (thresholds["event"] == "rollover")].iloc[0]
            if t["found"]:
                scaled.append((run, adams_runs.by_key(SEARCHES[key]), float(t["scale_high"])))
    begun = time.perf_counter()
    cases = [(run, run, 1.0) for run in driven] + scaled
    histories = trajectories([rollout(base, scale) for _, base, scale in cases], every=TRAJECTORY_EVERY)
    no_rr = simulate([rollout(base, scale, NO_RR) for _, base, scale in cases], n_threads=n_threads)
    runs_s = time.perf_counter() - begun
    rows = []
    for (run, base, scale), history, (_, sensitivity) in zip(cases, histories, no_rr.iterrows()):
        row = run_row(_with_profile(run, base), history.attrs["summary"], history, sensitivity, scale,
                      "text" if base is run else f"our search (scaled {base.key})")
        rows.append(row)
    order = {key: i for i, key in enumerate(keys)}
    rows.sort(key=lambda r: order[r["key"]])
    texts = explain(rows, thresholds)
    for row in rows:
        row["explanation"] = texts[row["key"]]
    table = pd.DataFrame(rows)
    by_key = {run.key: history for (run, _, _), history in zip(cases, histories)}

    begun = time.perf_counter()
    names = ["adams_scenarios.parquet"]
    write_parquet(table, folder.path("adams_scenarios.parquet"), record)
    if thresholds is not None:
        write_parquet(thresholds, folder.path("adams_thresholds.parquet"), record)
        write_parquet(probes, folder.path("adams_threshold_probes.parquet"), record)
        names += ["adams_thresholds.parquet", "adams_threshold_probes.parquet"]
    distance_speed_figure(table, folder.path("figures/distance_and_axle_speed.png"))
    axle_speed_figure(table, by_key, folder.path("figures/axle_speed_vs_time.png"))
    path_figure(table, by_key, folder.path("figures/paths.png"))
    names += ["figures/distance_and_axle_speed.png", "figures/axle_speed_vs_time.png", "figures/paths.png"]
    if thresholds is not None:
        threshold_figure(probes, thresholds, folder.path("figures/threshold_scans.png"))
        names.append("figures/threshold_scans.png")
    figures_s = time.perf_counter() - begun
    timings = {"total_s": time.perf_counter() - started, "runs_s": runs_s, "search_s": search_s,
               "figures_s": figures_s}
    names.append("summary.md")
    text = summary_markdown(table, thresholds, probes, record, timings, quick, names)
    folder.path("summary.md").write_text(text)
    print(f"adams_scenarios: {len(table)} runs in {timings['total_s']:.1f} s; written to {folder.root}", file=out)
    return AdamsStudy(table, thresholds, probes, [folder.root / n for n in names], timings, text)


def _with_profile(run, base):
    """``run`` itself, or (a run without a torque of its own) ``run`` with ``base``'s profile for its row."""
    if run.times_s is not None:
        return run
    return replace(run, times_s=base.times_s, left_torque_in_lbf=base.left_torque_in_lbf,
                   right_torque_in_lbf=base.right_torque_in_lbf)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m studies.adams_scenarios",
        description="Run every Adams run of the thesis's Chapter 4 on the physical variant (torque drive, the "
                    "text's torque profiles and terrains) and set each beside the thesis's distance, axle speed "
                    "and outcome: adams_scenarios.parquet, figures and summary.md (with the rolling-resistance "
                    "sensitivity and our threshold searches).")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--quick", action="store_true",
                        help=f"only {', '.join(QUICK_KEYS)}, no threshold searches")
    parser.add_argument("--threads", type=int, metavar="N", help="Numba threads (default: all)")
    args = parser.parse_args(argv)
    try:
        run_study(args.out, args.quick, args.threads)
    except (ValueError, FileNotFoundError) as err:
        print(f"adams_scenarios: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
