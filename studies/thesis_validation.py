"""Every result the thesis states, rerun on the model and set side by side.

Chapter 5 (the MATLAB model) states distances of three straight runs and, for the
lane change and the J-turn, a safe and an overturning axle speed; Chapter 6 quotes
the J-turn's distance; the listing's ``sixwh_throttle.m`` comments what plan02 did at
four settings. Each row below runs the model for that statement and compares
(distances within ``DISTANCE_TOLERANCE``; events exactly). Axle speed is the
thesis's convention: commanded, peak throttle x motor_no_load_speed_rpm (500 rpm for
the thesis vehicle).

The model is the faithful port of the listing; where the listing and the prose
disagree the table says what the model does and, when it disagrees, why, with the
numbers of the runs that explain it. Nothing here is tuned toward the prose.

Writes ``thesis_validation.md`` and ``thesis_validation.csv`` into the output folder.
Run: ``python -m studies.thesis_validation --out DIR``.
"""

import argparse
import sys
import time
from dataclasses import dataclass

import pandas as pd

from kernels.layout import TIRES
from sweeper.analysis.search import Configuration, find_critical_throttles
from sweeper.model.rollout import Rollout
from sweeper.model.thesis_vehicle import THESIS_RAMP_SLOPE_DEG, thesis_defaults
from sweeper.run.simulation import simulate
from sweeper.sweeps.provenance import markdown_header, provenance

from .common import THESIS_STATEMENTS, StudyFolder

STUDY = "studies.thesis_validation"

DISTANCE_TOLERANCE = 0.02
"""Relative tolerance on distances: the thesis calls its 1.9 % MATLAB/Adams gap a match."""

ACCELERATING_PEAK = 1.0
"""Peak of our accelerating straight runs: the text only says 'monotonically increasing'; we
read it as rising to full throttle (the listing's range is -1 to 1)."""

NO_LOAD_RPM = thesis_defaults()["motor_no_load_speed_rpm"]
START_X_IN = thesis_defaults()["cg_x_in"]  # G starts at x = cg_x (the design point at the origin)


def _rpm(throttle):
    return throttle * NO_LOAD_RPM


def _throttle(key):
    """Peak throttle of ``ROLLOUTS[key]``, as the table prints it."""
    return f"{ROLLOUTS[key].peak_throttle:g}"


# Every rollout the table needs, run in one batch.
ROLLOUTS = {
    "straight": Rollout("straight", 0.87),
    "straight_no_rr": Rollout("straight", 0.87, {"tire_rolling_resistance_coeff": 0.0}),
    "accel_flat": Rollout("accelerating_straight", ACCELERATING_PEAK),
    "accel_ramp": Rollout("accelerating_straight", ACCELERATING_PEAK, {"ground_slope_deg": THESIS_RAMP_SLOPE_DEG}),
    "accel_flat_no_rr": Rollout("accelerating_straight", ACCELERATING_PEAK, {"tire_rolling_resistance_coeff": 0.0}),
    "accel_ramp_no_rr": Rollout("accelerating_straight", ACCELERATING_PEAK,
                                {"ground_slope_deg": THESIS_RAMP_SLOPE_DEG, "tire_rolling_resistance_coeff": 0.0}),
    "lane_430": Rollout("lane_change", THESIS_STATEMENTS["lane_change"]["safe_rpm"] / NO_LOAD_RPM),
    "lane_510": Rollout("lane_change", THESIS_STATEMENTS["lane_change"]["overturned_rpm"] / NO_LOAD_RPM),
    "jturn_415": Rollout("jturn", THESIS_STATEMENTS["jturn"]["safe_rpm"] / NO_LOAD_RPM),
    "jturn_530": Rollout("jturn", THESIS_STATEMENTS["jturn"]["overturned_rpm"] / NO_LOAD_RPM),
    "plan02_0.88_k10": Rollout("jturn", 0.88),
    "plan02_0.90_k10": Rollout("jturn", 0.90),
    "plan02_0.99_k10": Rollout("jturn", 0.99),
    "plan02_1.00_k10": Rollout("jturn", 1.00),
    "plan02_1.00_k20": Rollout("jturn", 1.00, {"tire_stiffness_lbf_per_in": 20.0}),
}

# Thresholds that explain the event rows: the thesis vehicle (k = 10) and k = 20 in plan02.
SEARCHES = {
    "lane_change": Configuration("lane_change"),
    "jturn": Configuration("jturn"),
    "jturn_k20": Configuration("jturn", {"tire_stiffness_lbf_per_in": 20.0}),
}


@dataclass
class Evidence:
    """The model's answers: one summary row per rollout, critical throttles per search and event."""

    runs: dict
    critical: dict

    def x_distance_in(self, key):
        return float(self.runs[key]["final_x_in"]) - START_X_IN

    def tires_lifted(self, key):
        run = self.runs[key]
        return [t for t in TIRES if pd.notna(run[f"liftoff_time_{t}_s"])]

    def event_text(self, key):
        run = self.runs[key]
        status = run["status"]
        if status == "finished":
            return "no tire leaves the ground"
        lifted = "/".join(self.tires_lifted(key))
        first = f"first {run['first_liftoff_tire']} at {run['first_liftoff_time_s']:.3f} s"
        if status == "overturned":
            return f"overturns at {run['overturn_time_s']:.3f} s ({first}; lifted {lifted})"
        return f"lifts {lifted} ({first}), no overturn"

    def threshold_text(self, search):
        parts = []
        for event, label in (("liftoff", "first lift-off"), ("overturn", "overturn")):
            value = self.critical[search][event]
            parts.append(f"{label} at {_rpm(value):.1f} rpm (throttle {value:.4f})" if pd.notna(value)
                         else f"no {label} up to the search limit")
        return "model thresholds: " + ", ".join(parts)


def gather_evidence(n_threads=None):
    """Run every rollout and threshold search the table needs (two batches of the kernel, then the search)."""
    keys = list(ROLLOUTS)
    frame = simulate([ROLLOUTS[k] for k in keys], n_threads=n_threads)
    runs = {k: frame.iloc[i] for i, k in enumerate(keys)}
    names = list(SEARCHES)
    envelope = find_critical_throttles([SEARCHES[n] for n in names], n_threads=n_threads).envelope
    critical = {}
    for i, name in enumerate(names):
        rows = envelope[envelope["configuration_id"] == i]
        critical[name] = {event: (float(v) if pd.notna(v) else float("nan"))
                          for event, v in zip(rows["event"], rows["critical_throttle"])}
    return Evidence(runs, critical)


def _rolling_resistance_why(thesis_in, ours_in, no_rr_in):
    """Why a straight-run distance differs, from the run without rolling resistance."""
    mu_rr = thesis_defaults()["tire_rolling_resistance_coeff"]
    text = (f"The listing applies rolling resistance (mu_rr = {mu_rr:g}) that the text says was neglected; "
            f"without it the same run covers {no_rr_in:.1f} in ({(no_rr_in / thesis_in - 1) * 100:+.1f} %). ")
    if abs(no_rr_in / thesis_in - 1) <= DISTANCE_TOLERANCE:
        return text + "That alone accounts for the difference."
    if min(ours_in, no_rr_in) < thesis_in < max(ours_in, no_rr_in):
        return text + (f"{thesis_in:g} in lies between the two: the text's run differed from the listing's in "
                       f"more than that one setting (its plan and figure are lost).")
    return text + "Neither reaches the text's distance: its run differed in more than rolling resistance."


def _distance_row(claim, thesis_in, ours_in, how, why_if_not):
    error = ours_in / thesis_in - 1.0
    agree = abs(error) <= DISTANCE_TOLERANCE
    return {**claim, "thesis_value": f"{thesis_in:g} in", "how_we_ran_it": how,
            "our_value": f"{ours_in:.1f} in ({error * 100:+.1f} %)",
            "criterion": f"within {DISTANCE_TOLERANCE * 100:g} %", "agree": agree,
            "why_not": "" if agree else why_if_not}


def _event_row(claim, thesis_value, how, our_text, agree, why_if_not):
    return {**claim, "thesis_value": thesis_value, "how_we_ran_it": how, "our_value": our_text,
            "criterion": claim.pop("criterion_text"), "agree": agree, "why_not": "" if agree else why_if_not}


def validation_table(evidence):
    """The side-by-side table (a DataFrame), every 'our_value' computed from ``evidence``."""
    e = evidence
    rows = []

    straight = e.x_distance_in("straight")
    no_rr = e.x_distance_in("straight_no_rr")
    rows.append(_distance_row(
        {"source": "5.4.1.1", "statement": "Straight line on flat road: the distance measured was 901 inch."},
        901.0, straight, f"plan01 (straight) at the listing's speed {_throttle('straight')}; displacement of G "
                         "along x over 8 s",
        _rolling_resistance_why(901.0, straight, no_rr)))

    flat = e.x_distance_in("accel_flat")
    ramp = e.x_distance_in("accel_ramp")
    plan_why = (f"The text gives no throttle plan (only 'monotonically increasing'); our reading, a linear rise "
                f"to {ACCELERATING_PEAK:g} over 8 s, covers {flat:.1f} in on flat road against {straight:.1f} in "
                f"for plan01 at {_throttle('straight')}, while the thesis's two runs differ by "
                f"{(1 - 891 / 901) * 100:.1f} %: its plan is not ours. The distance measures the plan read more "
                f"than the model.")
    rows.append(_distance_row(
        {"source": "5.4.1.2", "statement": "Accelerating on flat road: the distance travelled was 891 inches."},
        891.0, flat, f"accelerating_straight (0 to {ACCELERATING_PEAK:g} linearly over 8 s); displacement along x",
        plan_why))
    rows.append(_distance_row(
        {"source": "5.4.1.3", "statement": "Accelerating on a 2 degree ramp: the distance travelled was 776 inch."},
        776.0, ramp, "accelerating_straight on ground_slope_deg = 2 (uphill); displacement along x", plan_why))

    ratio = ramp / flat
    thesis_ratio = 776.0 / 891.0
    ratio_error = ratio / thesis_ratio - 1.0
    ratio_agree = abs(ratio_error) <= DISTANCE_TOLERANCE
    ratio_no_rr = e.x_distance_in("accel_ramp_no_rr") / e.x_distance_in("accel_flat_no_rr")
    rows.append({
        "source": "5.4.1.2-3", "statement": "Ramp against flat road, same throttle: 776 in / 891 in (derived).",
        "thesis_value": f"{thesis_ratio:.3f}", "how_we_ran_it": "the two runs above, ramp distance / flat distance",
        "our_value": f"{ratio:.3f} ({ratio_error * 100:+.1f} %)", "criterion": f"within {DISTANCE_TOLERANCE * 100:g} %",
        "agree": ratio_agree,
        "why_not": "" if ratio_agree else (
            f"The ratio depends little on the plan read. In the listing's ramp (ramp = 1) gravity and the tire "
            f"normals stay vertical, so the slope enters only through the ground height under each hub: the "
            f"model loses {(1 - ratio) * 100:.1f} % of the distance on the ramp (without rolling resistance "
            f"{(1 - ratio_no_rr) * 100:.1f} %), the text {(1 - thesis_ratio) * 100:.1f} %.")})

    lane_thresholds = e.threshold_text("lane_change")
    jturn_thresholds = e.threshold_text("jturn")
    lift_lane = _rpm(e.critical["lane_change"]["liftoff"])
    over_lane = _rpm(e.critical["lane_change"]["overturn"])
    lift_jturn = _rpm(e.critical["jturn"]["liftoff"])
    over_jturn = _rpm(e.critical["jturn"]["overturn"])
    safe = "no tire leaves the ground ('safe operation' of Fig 5.13)"
    rows.append(_event_row(
        {"source": "5.4.2", "statement": "Lane change: 'The throttle command increased the axle speed up to 430 rpm'; "
                                         "Fig 5.13 calls it 'safe operation'.",
         "criterion_text": safe}, "430 rpm: safe",
        f"plan03 (lane_change) at throttle {_throttle('lane_430')}", f"{e.event_text('lane_430')}; {lane_thresholds}",
        e.runs["lane_430"]["status"] == "finished",
        f"the model's lift-off threshold, {lift_lane:.1f} rpm, is below 430 rpm."))
    rows.append(_event_row(
        {"source": "5.4.2", "statement": "The vehicle over turned when the same maneuver was performed at an axle "
                                         "speed of 510 rpm.", "criterion_text": "overturns (abs(roll) > 90 deg)"},
        "510 rpm: overturns", f"plan03 (lane_change) at throttle {_throttle('lane_510')} (the listing's speed)",
        f"{e.event_text('lane_510')}; {lane_thresholds}", e.runs["lane_510"]["status"] == "overturned",
        f"the model's overturn threshold, {over_lane:.1f} rpm, is above 510 rpm."))
    rows.append(_event_row(
        {"source": "5.4.3", "statement": "J-turn: 'The value of maximum throttle command in this case was 0.83 ... "
                                         "to get an axle speed of about 415 rpm', the run before the roll-over one.",
         "criterion_text": safe}, "415 rpm: safe",
        f"plan02 (jturn) at throttle {_throttle('jturn_415')}", f"{e.event_text('jturn_415')}; {jturn_thresholds}",
        e.runs["jturn_415"]["status"] == "finished",
        f"the model's lift-off threshold, {lift_jturn:.1f} rpm, is below 415 rpm."))
    rows.append(_event_row(
        {"source": "5.4.3", "statement": "The vehicle rolled over when the same maneuver was performed at an axle "
                                         "speed of about 530 rpm.", "criterion_text": "overturns (abs(roll) > 90 deg)"},
        "530 rpm: overturns", f"plan02 (jturn) at throttle {_throttle('jturn_530')}",
        f"{e.event_text('jturn_530')}; {jturn_thresholds}",
        e.runs["jturn_530"]["status"] == "overturned",
        f"the model's overturn threshold, {over_jturn:.1f} rpm, is above 530 rpm."))

    jturn_path = float(e.runs["jturn_415"]["distance_travelled_in"])
    rows.append(_distance_row(
        {"source": "6", "statement": "J-turn against straight line on flat road: distance travelled 600 inch vs "
                                     "901 inch."},
        600.0, jturn_path, f"plan02 (jturn) at {_throttle('jturn_415')} (the 5.4.3 run); path length of G "
                           "over 6 s",
        f"the J-turn's 600 in is not in Chapter 5 and its run is not described; the model's 5.4.3 J-turn "
        f"covers {jturn_path:.1f} in of path ({e.x_distance_in('jturn_415'):.1f} in along x). Chapter 6 also says "
        f"both runs lasted as long, but plan02 lasts 6 s and plan01 8 s."))

    listing = [
        ("plan02_0.88_k10", "speed=0.88, zG2wrtD2=-10, k=10 - lift RA", "lifts RA only", ["RA"], False, "jturn"),
        ("plan02_0.99_k10", "speed=0.99, zG2wrtD2=-10, k=10 - lift LA/RF/RM/RA", "lifts LA/RF/RM/RA, no overturn",
         ["LA", "RF", "RM", "RA"], False, "jturn"),
        ("plan02_1.00_k10", "speed=1.0, zG2wrtD2=-10, k=10 - complete overturn", "overturns", None, True, "jturn"),
        ("plan02_1.00_k20", "speed=1.0, zG2wrtD2=-10, k=20 - lift RM/RA", "lifts RM/RA, no overturn",
         ["RM", "RA"], False, "jturn_k20"),
    ]
    for key, comment, thesis_value, tires, overturn, search in listing:
        run = e.runs[key]
        throttle = float(ROLLOUTS[key].peak_throttle)
        if overturn:
            agree = run["status"] == "overturned"
            criterion = "overturns (abs(roll) > 90 deg)"
        else:
            agree = run["status"] == "lifted" and e.tires_lifted(key) == tires
            criterion = "no overturn, and exactly these tires leave the ground"
        lift = e.critical[search]["liftoff"]
        over = e.critical[search]["overturn"]
        if run["status"] == "finished":
            why = (f"the model's lift-off threshold is throttle {lift:.4f}, {lift - throttle:+.4f} from {throttle:g}, "
                   f"so any small difference between the commented run and the printed listing flips it; at the "
                   f"listing's own 0.90 the model {e.event_text('plan02_0.90_k10')}, as the Octave golden run does.")
        elif run["status"] == "overturned" and not overturn:
            why = (f"the model's overturn threshold is throttle {over:.4f}, below {throttle:g}, so the run goes on "
                   f"from lifting those tires to overturning.")
        elif overturn:
            why = f"the model's overturn threshold is throttle {over:.4f}, above {throttle:g}."
        else:
            why = f"the model lifts {'/'.join(e.tires_lifted(key))}, not {'/'.join(tires)}."
        rows.append({
            "source": "sixwh_throttle.m", "statement": f"plan02 - {comment}", "thesis_value": thesis_value,
            "how_we_ran_it": (f"plan02 (jturn) at {throttle:g}"
                              + (", tire_stiffness_lbf_per_in = 20" if "k20" in key else "")),
            "our_value": f"{e.event_text(key)}; {e.threshold_text(search)}", "criterion": criterion,
            "agree": bool(agree), "why_not": "" if agree else why})

    table = pd.DataFrame(rows)
    table["agree"] = table["agree"].astype(bool)
    return table[["source", "statement", "thesis_value", "how_we_ran_it", "our_value", "criterion", "agree",
                  "why_not"]]


def markdown(table, wall_s, record=None):
    def cell(text):
        return str(text).replace("|", "/").replace("\n", " ")
    n_agree = int(table["agree"].sum())
    lines = [
        "# The thesis's stated results against the model",
        "",
        *(markdown_header(record) + [""] if record else []),
        "Every 'our value' below was computed by running the model (the faithful port of the thesis "
        "listing) in this run; axle speed is the thesis's convention, commanded = peak throttle x "
        f"motor_no_load_speed_rpm ({NO_LOAD_RPM:g} rpm). "
        f"Distances agree within {DISTANCE_TOLERANCE * 100:g} %; events must match exactly. "
        f"{n_agree} of {len(table)} statements agree. (Computed in {wall_s:.1f} s.)",
        "",
        "| source | thesis says | thesis value | how we ran it | our value | criterion | agree | why not |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(cell(row[c]) for c in ("source", "statement", "thesis_value", "how_we_ran_it",
                                                             "our_value", "criterion"))
                     + f" | {'yes' if row['agree'] else 'no'} | {cell(row['why_not'])} |")
    return "\n".join(lines) + "\n"


def run_validation(out_dir, n_threads=None, out=sys.stdout):
    """Run every statement on the model; write the Markdown and CSV tables; return the table."""
    started = time.perf_counter()
    record = provenance(STUDY, {"n_threads": n_threads})
    folder = StudyFolder(out_dir, STUDY, record)
    table = validation_table(gather_evidence(n_threads))
    wall = time.perf_counter() - started
    text = markdown(table, wall, record)
    markdown_path = folder.path("thesis_validation.md")
    markdown_path.write_text(text)
    # a CSV has no footer: its provenance is in the folder's _study.json
    csv_path = folder.path("thesis_validation.csv")
    table.to_csv(csv_path, index=False)
    print(text, file=out)
    print(f"written: {markdown_path}, {csv_path} (provenance in {folder.root / '_study.json'})", file=out)
    return table


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m studies.thesis_validation",
        description="Rerun every result the thesis states (Chapter 5 distances and safe / overturning axle "
                    "speeds, Chapter 6's J-turn distance, the listing's plan02 comments) on the model and "
                    "write them side by side with ours: thesis_validation.md and thesis_validation.csv.")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--threads", type=int, metavar="N", help="Numba threads (default: all)")
    args = parser.parse_args(argv)
    try:
        run_validation(args.out, args.threads)
    except (ValueError, FileNotFoundError) as err:
        print(f"thesis_validation: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
