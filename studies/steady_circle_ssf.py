"""Lateral acceleration at lift-off on a circle against the static stability factor.

The rigid-body static stability factor SSF = track / (2 h), h the CG height above
ground, is the lateral acceleration (in g) at which a rigid vehicle on rigid tires
starts to tip in a steady turn. This study sweeps the CG height (and the tire
stiffness, which sets how far the body rolls on its tires) and measures, on the
model, the lateral acceleration of G at the moment the first tire lifts off, on
two circles:

- ``steady_circle``: the driven side's throttle rises slowly (0 to the peak over
  40 s), the other side at zero, so the speed on the circle grows quasi-statically;
- ``circle`` (Chapter 4): one side ramped up over 1 s and held, at the critical
  throttle found by ``sweeper.analysis.search`` (lift-off may come in the ramps: dynamics).

Writes ``ssf.parquet`` and ``ssf.csv`` (one row per circle x configuration),
``figures/ssf_lateral_accel.png`` and ``ssf_summary.md`` with a paragraph, computed
from the runs, on where and why the simulation and SSF differ.

Run: ``python -m studies.steady_circle_ssf --out DIR [--quick]``.
"""

import argparse
import sys
import time

import numpy as np
import pandas as pd

from kernels.layout import TIRES
from sweeper.analysis.plots import ssf_comparison
from sweeper.analysis.search import Configuration, find_critical_throttles
from sweeper.model.rollout import Rollout
from sweeper.model.vehicle import vehicle_parameters
from sweeper.run.simulation import trajectories
from sweeper.sweeps.provenance import markdown_header, provenance, write_parquet

from .common import StudyFolder, parse_values

STUDY = "studies.steady_circle_ssf"

CG = "cg_height_above_axle_in"
STIFFNESS = "tire_stiffness_lbf_per_in"
DEFAULT_CG_HEIGHTS_IN = tuple(float(v) for v in np.arange(0.0, 20.0 + 1e-9, 2.0))
DEFAULT_STIFFNESSES_LBF_PER_IN = (10.0, 40.0)
QUICK_CG_HEIGHTS_IN = (4.0, 12.0, 20.0)
QUICK_STIFFNESSES_LBF_PER_IN = (40.0,)
STEADY_PEAK_THROTTLE = 1.5  # the top of the envelope study's search range
CIRCLE_THROTTLE_RANGE = (0.2, 1.5)
STEADY_SERIES = "steady circle (40 s ramp)"
CIRCLE_SERIES = "Ch. 4 circle at critical throttle"
TRAJECTORY_EVERY = 10  # 10 ms rows: enough to differentiate the velocity for the lateral acceleration


def cg_height_above_ground_in(params):
    """Height of G above the ground at rest: above the axle + tire radius - static sink m/(6k), in."""
    return (-params["cg_z_in"] + params["tire_radius_in"]
            - params["chassis_mass_lbm"] / (6.0 * params["tire_stiffness_lbf_per_in"]))


def track_width_in(params):
    """Lateral distance between the left and right hubs (front axle), in."""
    return params["hub_RF_y_in"] - params["hub_LF_y_in"]


def static_stability_factor(params):
    """SSF = track / (2 h): lateral acceleration (g) of rigid-body tipping in a steady turn."""
    return track_width_in(params) / (2.0 * cg_height_above_ground_in(params))


def compliant_stability_factor(params, roll_deg):
    """SSF corrected for a body roll ``roll_deg`` on the tires: G moved outboard by h sin(roll)."""
    h = cg_height_above_ground_in(params)
    roll = np.radians(np.abs(roll_deg))
    return (track_width_in(params) / 2.0 - h * np.sin(roll)) / (h * np.cos(roll))


def _lateral_accel_g(history, gravity_ips2):
    """Acceleration of G toward the heading's right (g), differentiated from the recorded velocity."""
    t = history["t_s"].to_numpy()
    if t.size < 3:
        return np.full(t.size, np.nan)
    ax = np.gradient(history["xd_ips"].to_numpy(), t)
    ay = np.gradient(history["yd_ips"].to_numpy(), t)
    yaw = history["yaw_rad"].to_numpy()
    return (-np.sin(yaw) * ax + np.cos(yaw) * ay) / gravity_ips2


def _describe_run(history, params, series, peak_throttle, plan_duration_s):
    """One row of the study table from a rollout that stopped at its lift-off (or ran to its end)."""
    summary = history.attrs["summary"]
    lift_t = summary["first_liftoff_time_s"]
    lifted = np.isfinite(lift_t)
    row = {
        "series": series,
        CG: -params["cg_z_in"],
        STIFFNESS: params["tire_stiffness_lbf_per_in"],
        "cg_height_above_ground_in": cg_height_above_ground_in(params),
        "static_stability_factor": static_stability_factor(params),
        # the friction limit of the lateral acceleration: SSF above it, the tires slide before the vehicle tips
        "tire_adhesion_coeff": params["tire_adhesion_coeff"],
        "peak_throttle": peak_throttle,
        "lifted": bool(lifted),
        "first_liftoff_tire": summary["first_liftoff_tire"],
        "first_liftoff_time_s": lift_t,
        "lateral_accel_at_liftoff_g": summary["lateral_accel_at_liftoff_g"],
        "roll_at_liftoff_deg": summary["roll_at_liftoff_deg"],
        "forward_speed_at_liftoff_ips": summary["forward_speed_at_liftoff_ips"],
        "compliant_stability_factor": (compliant_stability_factor(params, summary["roll_at_liftoff_deg"])
                                       if lifted else np.nan),
    }
    row["liftoff_to_ssf_ratio"] = row["lateral_accel_at_liftoff_g"] / row["static_stability_factor"]
    accel = _lateral_accel_g(history, params["gravity_ips2"])
    row["max_lateral_accel_g"] = float(np.nanmax(accel[1:-1])) if accel.size > 2 else np.nan
    speed = np.hypot(history["xd_ips"].to_numpy(), history["yd_ips"].to_numpy())
    yaw_rate = np.abs(history["wz_rad_per_s"].to_numpy())
    moving = yaw_rate > 0.1
    radius = np.where(moving, speed / np.where(moving, yaw_rate, 1.0), np.nan)
    row["min_turn_radius_in"] = float(np.nanmin(radius)) if moving.any() else np.nan
    row["final_turn_radius_in"] = float(radius[-1]) if moving[-1] else np.nan
    if lifted:
        tire = summary["first_liftoff_tire"]
        side = [t for t in TIRES if t[0] == tire[0]]
        side_forces = history[[f"normal_force_{t}_lbf" for t in side]].iloc[-1]
        row["liftoff_side_max_normal_force_lbf"] = float(side_forces.max())
        row["liftoff_throttle"] = (peak_throttle * lift_t / plan_duration_s if series == STEADY_SERIES
                                   else peak_throttle)
    else:
        row["liftoff_side_max_normal_force_lbf"] = np.nan
        row["liftoff_throttle"] = np.nan
    row["static_normal_force_lbf"] = params["chassis_mass_lbm"] / 6.0
    return row


def run_study(out_dir, cg_heights_in=DEFAULT_CG_HEIGHTS_IN, stiffnesses_lbf_per_in=DEFAULT_STIFFNESSES_LBF_PER_IN,
              n_threads=None, out=sys.stdout):
    """Run both circles over the grid; write the table, the figure and the summary paragraph."""
    started = time.perf_counter()
    record = provenance(STUDY, {"cg_heights_in": list(map(float, cg_heights_in)),
                                "stiffnesses_lbf_per_in": list(map(float, stiffnesses_lbf_per_in)),
                                "n_threads": n_threads})
    folder = StudyFolder(out_dir, STUDY, record)
    grid = [{CG: float(h), STIFFNESS: float(k)} for k in stiffnesses_lbf_per_in for h in cg_heights_in]
    params = [vehicle_parameters(overrides) for overrides in grid]

    search = find_critical_throttles([Configuration("circle", o) for o in grid], events=("liftoff",),
                                     throttle_range=CIRCLE_THROTTLE_RANGE, n_threads=n_threads).envelope
    steady = [Rollout("steady_circle", STEADY_PEAK_THROTTLE, o, exit_at="liftoff") for o in grid]
    circle_peaks = [float(v) if pd.notna(v) else STEADY_PEAK_THROTTLE for v in search["critical_throttle_high"]]
    circle = [Rollout("circle", peak, o, exit_at="liftoff") for peak, o in zip(circle_peaks, grid)]
    histories = trajectories(steady + circle, every=TRAJECTORY_EVERY)

    rows = []
    for i, p in enumerate(params):
        rows.append(_describe_run(histories[i], p, STEADY_SERIES, STEADY_PEAK_THROTTLE, steady[i].plan.duration_s))
    for i, p in enumerate(params):
        row = _describe_run(histories[len(grid) + i], p, CIRCLE_SERIES, circle_peaks[i], circle[i].plan.duration_s)
        if search["outcome"].iat[i] != "found":
            row.update({k: np.nan for k in ("lateral_accel_at_liftoff_g", "liftoff_to_ssf_ratio", "liftoff_throttle",
                                            "compliant_stability_factor", "first_liftoff_time_s")})
            row["lifted"] = False
        row["search_outcome"] = search["outcome"].iat[i]
        rows.append(row)
    table = pd.DataFrame(rows)
    table["search_outcome"] = table["search_outcome"].fillna("")

    note = explain(table)
    # a CSV has no footer: its provenance is in the folder's _study.json
    files = [write_parquet(table, folder.path("ssf.parquet"), record), folder.path("ssf.csv")]
    table.to_csv(files[1], index=False)
    files.append(ssf_comparison(table, folder.path("figures/ssf_lateral_accel.png")))
    wall = time.perf_counter() - started
    text = ("# Lateral acceleration at lift-off against the static stability factor\n\n"
            + "\n".join(markdown_header(record)) + f"\n\n{note}\n\n"
            + _markdown_table(table) + f"\n\n(Computed in {wall:.1f} s.)\n")
    files.append(folder.path("ssf_summary.md"))
    files[-1].write_text(text)
    print(note, file=out)
    print(f"\nwritten: {', '.join(str(f) for f in files)} ({wall:.1f} s)", file=out)
    return table, note


def _span(values, fmt="{:.0%}"):
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return "-"
    low, high = values.min(), values.max()
    return fmt.format(low) if np.isclose(low, high) else f"{fmt.format(low)} to {fmt.format(high)}"


def explain(table):
    """A paragraph, from the numbers in ``table``, on where and why lift-off departs from SSF."""
    steady = table[table["series"] == STEADY_SERIES]
    lifted = steady[steady["lifted"]]
    sentences = []
    if not lifted.empty:
        gap = lifted["static_stability_factor"] - lifted["lateral_accel_at_liftoff_g"]
        compliance = lifted["static_stability_factor"] - lifted["compliant_stability_factor"]
        share = float(np.clip(compliance.sum() / gap.sum(), 0, 1)) if gap.sum() > 0 else np.nan
        tires = ", ".join(sorted(set(lifted["first_liftoff_tire"])))
        roll_by_k = np.abs(lifted["roll_at_liftoff_deg"]).groupby(lifted[STIFFNESS]).mean()
        softer_rolls_more = len(roll_by_k) > 1 and roll_by_k.iloc[0] > roll_by_k.iloc[-1]
        sentences.append(
            f"On the steady circle the first tire lifts at {_span(lifted['liftoff_to_ssf_ratio'])} of SSF·g "
            f"({len(lifted)} of {len(steady)} configurations lift). Tire compliance accounts for about "
            f"{share:.0%} of the gap: the body rolls {_span(np.abs(lifted['roll_at_liftoff_deg']), '{:.1f}')} deg "
            f"on its tires before lift-off{', more on soft tires' if softer_rolls_more else ''}, moving G outboard "
            f"(the 'compliant' factor "
            f"(track/2 - h sin roll) / (h cos roll) is "
            f"{_span(lifted['compliant_stability_factor'] / lifted['static_stability_factor'])} of SSF).")
        sentences.append(
            f"The rest comes from the skid-steer turn itself: the first tire to lift is {tires}, while the "
            f"other tires on its side still carry up to {lifted['liftoff_side_max_normal_force_lbf'].max():.1f} lbf "
            f"(static load {lifted['static_normal_force_lbf'].iloc[0]:.0f} lbf), so load moves fore-aft as well "
            f"as across and one tire unloads before the whole side does (SSF assumes the whole inner side "
            f"unloads at once).")
    flat = steady[~steady["lifted"]]
    if not flat.empty:
        where = "; ".join(f"k = {k:g} lbf/in: CG {', '.join(f'{h:g}' for h in part[CG])} in"
                          for k, part in flat.groupby(STIFFNESS))
        sentence = (f"At {len(flat)} configurations ({where} above the axle) the steady circle lifts no tire "
                    f"up to throttle {STEADY_PEAK_THROTTLE:g}: its lateral acceleration tops out at "
                    f"{_span(flat['max_lateral_accel_g'] / flat['static_stability_factor'])} of SSF·g")
        widening = int((flat["final_turn_radius_in"] > 1.5 * flat["min_turn_radius_in"]).sum())
        if widening:
            sentence += (f"; in {widening} of them the turn widens as the throttle grows (the radius ends more than "
                         f"1.5 times its minimum), so the lateral acceleration stops growing with the speed")
        adhesion = flat["tire_adhesion_coeff"]
        sliding = flat[(flat["static_stability_factor"] > adhesion) & (flat["max_lateral_accel_g"] < adhesion)]
        if not sliding.empty:
            sentence += (f"; where SSF ({_span(sliding['static_stability_factor'], '{:.2f}')}) exceeds the tire "
                         f"adhesion {_span(sliding['tire_adhesion_coeff'], '{:g}')}, the tires slide (at most "
                         f"{_span(sliding['max_lateral_accel_g'], '{:.2f}')} g) before the vehicle can tip")
        sentences.append(sentence + ".")
    circle = table[(table["series"] == CIRCLE_SERIES) & table["lifted"]]
    if not circle.empty:
        t = circle["first_liftoff_time_s"]
        early = int((t < 2.0).sum())
        late = int((t > 9.0).sum())
        both = circle.merge(lifted, on=[CG, STIFFNESS], suffixes=("", "_steady"))
        compared = ""
        if not both.empty:
            ratio_circle = float(both["liftoff_to_ssf_ratio"].median())
            ratio_steady = float(both["liftoff_to_ssf_ratio_steady"].median())
            relation = "lower than" if ratio_circle < ratio_steady - 0.02 else (
                "higher than" if ratio_circle > ratio_steady + 0.02 else "about as")
            compared = (f" ({relation} on the steady circle where both lift: median {ratio_circle:.0%} against "
                        f"{ratio_steady:.0%})")
        sentences.append(
            f"With the Chapter 4 circle's 1 s ramps, lift-off at the critical throttle comes at "
            f"{_span(circle['liftoff_to_ssf_ratio'])} of SSF·g{compared}: of {len(circle)} lift-offs, {early} come "
            f"during or within 1 s after the ramp up and {late} in the ramp down (9-10 s), "
            f"{len(circle) - early - late} in the hold; the pitch and roll transients of those ramps add to the "
            f"steady load transfer, which a static factor does not see.")
    return " ".join(sentences)


def _markdown_table(table):
    columns = ["series", CG, STIFFNESS, "cg_height_above_ground_in", "static_stability_factor",
               "lateral_accel_at_liftoff_g", "liftoff_to_ssf_ratio", "compliant_stability_factor",
               "roll_at_liftoff_deg", "first_liftoff_tire", "first_liftoff_time_s", "liftoff_throttle",
               "max_lateral_accel_g"]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, row in table.iterrows():
        cells = []
        for c in columns:
            value = row[c]
            if isinstance(value, float):
                cells.append("-" if np.isnan(value) else f"{value:.3f}")
            else:
                cells.append("-" if value is None else str(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m studies.steady_circle_ssf",
        description="Lateral acceleration at the first tire lift-off on a circle (a slowly ramped steady circle "
                    "and the Chapter 4 circle at its critical throttle) against the static stability factor "
                    "SSF = track / (2 x CG height above ground), over CG height and tire stiffness. Writes "
                    "ssf.parquet, ssf.csv, figures/ssf_lateral_accel.png and ssf_summary.md into --out.")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--quick", action="store_true",
                        help=f"small grid for CI: CG {','.join(f'{v:g}' for v in QUICK_CG_HEIGHTS_IN)} in, "
                             f"k {','.join(f'{v:g}' for v in QUICK_STIFFNESSES_LBF_PER_IN)} lbf/in")
    parser.add_argument("--cg-heights", metavar="VALUES",
                        help="CG heights above the axle [in], 'start:stop:step' or comma list (default: 0:20:2)")
    parser.add_argument("--stiffnesses", metavar="VALUES",
                        help="tire stiffnesses [lbf/in] (default: 10,40)")
    parser.add_argument("--threads", type=int, metavar="N", help="Numba threads (default: all)")
    args = parser.parse_args(argv)
    try:
        cg = (parse_values(args.cg_heights, "--cg-heights") if args.cg_heights
              else QUICK_CG_HEIGHTS_IN if args.quick else DEFAULT_CG_HEIGHTS_IN)
        k = (parse_values(args.stiffnesses, "--stiffnesses") if args.stiffnesses
             else QUICK_STIFFNESSES_LBF_PER_IN if args.quick else DEFAULT_STIFFNESSES_LBF_PER_IN)
        run_study(args.out, cg, k, args.threads)
    except (ValueError, FileNotFoundError) as err:
        print(f"steady_circle_ssf: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
