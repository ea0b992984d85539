"""How likely is a rollover? The thesis vehicle's critical speeds under a documented uncertainty.

Two studies of the same ten uncertain parameters (``DEFAULT_UNCERTAINTY``, each with
the reason for its range), both through ``sweeper.uncertainty`` (the code path of
``sweeper uncertainty``):

- ``monte_carlo/``: independent samples (mass correlated with the inertias and the CG
  height, ``DEFAULT_CORRELATION``), the critical-throttle search of lift-off and
  overturn per sample; P(event at or below v) with its confidence band, and the
  probability at ``--speed``;
- ``sobol/``: a Saltelli/Sobol' design, SALib's first-order and total indices with
  bootstrap CIs (parameters independent, as the indices assume).

Writes ``summary.md`` (the provenance, the answer in words, then both studies' tables), and
keeps each study's folder (samples as Parquet, analysis tables, figures):
``monte_carlo/figures/critical_speed_cdf.png``, ``sobol/figures/sobol_indices.png``,
``sobol/figures/critical_speed_vs_most_influential.png``.

The folder follows the study-folder rules (``studies.common.StudyFolder``, docs/envelope.md):
``_study.json`` lists what the study wrote, with its provenance; a folder holding files
it did not write is refused; a rerun replaces its own earlier outputs. Every analysis
table (``monte_carlo/*.parquet``, ``sobol/sobol.parquet``) carries the provenance record
in its Parquet footer (``sweeper.sweeps.provenance``); the samples parts carry their
study's metadata, as a sweep's parts do.

Run: ``python -m studies.rollover_probability --out DIR [--quick]`` (``--help`` for options).
Rerunning into the same folder resumes (only missing samples are computed).
"""

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.sweeps.provenance import markdown_header, provenance
from sweeper.uncertainty import run_uncertainty, uncertainty_spec
from sweeper.uncertainty.analysis import describe_spec, most_influential

from .common import StudyFolder

STUDY = "studies.rollover_probability"
_THESIS = thesis_defaults()

DEFAULT_UNCERTAINTY = {
    "cg_height_above_axle_in": {
        "distribution": "normal", "mean": -_THESIS["cg_z_in"], "sd": 1.0, "low": -_THESIS["cg_z_in"] - 3.0,
        "high": -_THESIS["cg_z_in"] + 3.0,
        "reason": "payload placed on the deck moves G up or down by about 2 in (2 sd); the listing's 10 in "
                  "is a design estimate; truncated at +-3 in, the deck's height range"},
    "chassis_mass_lbm": {
        "distribution": "triangular", "low": 0.95 * _THESIS["chassis_mass_lbm"],
        "mode": _THESIS["chassis_mass_lbm"], "high": _THESIS["chassis_mass_lbm"] + 10.0,
        "reason": "the listing's 60 lbm is the bare vehicle (-5 % for build tolerance); a payload adds up to "
                  "10 lbm, rarely all of it (triangular, mode at the listing value)"},
    "chassis_roll_inertia_lbm_in2": {
        "distribution": "lognormal", "median": _THESIS["chassis_roll_inertia_lbm_in2"], "sigma": 0.15,
        "reason": "the listing computes it as a uniform box, m (12^2 + 7^2) / 12; batteries and motors sit "
                  "low and outboard, so the true value differs by ~15 % (1 sd of ln)"},
    "chassis_pitch_inertia_lbm_in2": {
        "distribution": "lognormal", "median": _THESIS["chassis_pitch_inertia_lbm_in2"], "sigma": 0.15,
        "reason": "uniform-box estimate in the listing, as the roll inertia: ~15 % (1 sd of ln)"},
    "chassis_yaw_inertia_lbm_in2": {
        "distribution": "lognormal", "median": _THESIS["chassis_yaw_inertia_lbm_in2"], "sigma": 0.15,
        "reason": "uniform-box estimate in the listing, as the roll inertia: ~15 % (1 sd of ln)"},
    "tire_stiffness_lbf_per_in": {
        "distribution": "uniform", "low": 0.8 * _THESIS["tire_stiffness_lbf_per_in"],
        "high": 1.4 * _THESIS["tire_stiffness_lbf_per_in"],
        "reason": "inflation and wear; the listing itself hesitates (k = 10, with k = 20 commented out): "
                  "-20 % to +40 % of its value, no value favoured"},
    "tire_damping_lbf_s_per_in": {
        "distribution": "uniform", "low": 0.2, "high": 0.4,
        "reason": "never measured for these tires; the listing's 0.3 is a guess: +-33 %, no value favoured"},
    "tire_adhesion_coeff": {
        "distribution": "discrete", "values": [0.6, 0.7, 0.8, 0.9], "weights": [0.15, 0.25, 0.4, 0.2],
        "reason": "depends on the floor: dusty concrete 0.6, painted or sealed floors 0.7, the listing's "
                  "0.8 (clean concrete, the most common), asphalt or carpet 0.9"},
    "motor_stall_torque_in_lbf": {
        "distribution": "normal", "mean": _THESIS["motor_stall_torque_in_lbf"],
        "sd": 0.05 * _THESIS["motor_stall_torque_in_lbf"], "low": 0.85 * _THESIS["motor_stall_torque_in_lbf"],
        "high": 1.15 * _THESIS["motor_stall_torque_in_lbf"],
        "reason": "motor-to-motor spread and battery voltage: a catalogue tolerance of +-5 % (1 sd), "
                  "truncated at 3 sd"},
    "motor_no_load_speed_rpm": {
        "distribution": "normal", "mean": _THESIS["motor_no_load_speed_rpm"],
        "sd": 0.03 * _THESIS["motor_no_load_speed_rpm"], "low": 0.91 * _THESIS["motor_no_load_speed_rpm"],
        "high": 1.09 * _THESIS["motor_no_load_speed_rpm"],
        "reason": "no-load speed follows the battery voltage (charge state, sag): +-3 % (1 sd), truncated "
                  "at 3 sd"},
}
"""The default uncertainty of the thesis vehicle: parameter -> distribution, with the reason for it."""

DEFAULT_CORRELATION = {
    "parameters": ["chassis_mass_lbm", "cg_height_above_axle_in", "chassis_roll_inertia_lbm_in2",
                   "chassis_pitch_inertia_lbm_in2", "chassis_yaw_inertia_lbm_in2"],
    # payload adds mass above the deck (raising G) and away from G (raising every inertia)
    "rank_matrix": [[1.0, 0.4, 0.6, 0.6, 0.6],
                    [0.4, 1.0, 0.0, 0.0, 0.0],
                    [0.6, 0.0, 1.0, 0.4, 0.4],
                    [0.6, 0.0, 0.4, 1.0, 0.4],
                    [0.6, 0.0, 0.4, 0.4, 1.0]],
}
"""Spearman rank correlations of the Monte Carlo study."""


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m studies.rollover_probability",
        description="P(lift-off / overturn at or below a commanded axle speed) of the thesis vehicle under a "
                    "documented parameter uncertainty, and which parameter matters most (Sobol').")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--maneuver", default="jturn", help="throttle plan (default: jturn)")
    parser.add_argument("--speed", type=float, default=450.0, metavar="RPM",
                        help="commanded axle speed asked about, rpm (default: 450)")
    parser.add_argument("--samples", type=int, default=1000, help="Monte Carlo samples (default: 1000)")
    parser.add_argument("--sobol-n", type=int, default=256, metavar="N",
                        help="Sobol' base sample, a power of 2; the design has N (D + 2) rows (default: 256)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of both designs (default: 2026)")
    parser.add_argument("--jobs", type=int, default=None, help="cores (default: all)")
    parser.add_argument("--quick", action="store_true", help="32 Monte Carlo samples and N = 8: a smoke run")
    parser.add_argument("--overwrite", action="store_true",
                        help="discard samples already in DIR (another spec's, or of other kernel sources)")
    return parser


def study_specs(args):
    samples, sobol_n = (32, 8) if args.quick else (args.samples, args.sobol_n)
    common = dict(maneuvers=(args.maneuver,), events=("liftoff", "overturn"), speeds_rpm=(args.speed,),
                  seed=args.seed)
    monte_carlo = uncertainty_spec(DEFAULT_UNCERTAINTY, correlation=DEFAULT_CORRELATION, samples=samples,
                                   name="rollover_probability_monte_carlo", **common)
    sobol = uncertainty_spec(DEFAULT_UNCERTAINTY, method="sobol", samples=sobol_n,
                             name="rollover_probability_sobol", **common)
    return monte_carlo, sobol


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        monte_carlo, sobol = study_specs(args)
    except ValueError as err:
        print(f"rollover_probability: error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out)
    record = provenance(STUDY, study_arguments(args, monte_carlo, sobol), dt_s=monte_carlo.dt_s,
                        overturn_roll_deg=monte_carlo.overturn_roll_deg)
    timings = {}
    reports = {}
    try:
        folder = StudyFolder(out, STUDY, record)
        for label, spec in (("monte_carlo", monte_carlo), ("sobol", sobol)):
            started = time.perf_counter()
            reports[label] = run_uncertainty(spec, folder.folder(label), n_jobs=args.jobs,
                                             overwrite=args.overwrite, record=record)
            timings[label] = time.perf_counter() - started
    except ValueError as err:
        print(f"rollover_probability: error: {err}", file=sys.stderr)
        return 2
    text = summary(args, monte_carlo, sobol, out, reports, timings, record)
    folder.path("summary.md").write_text(text)
    print(text.split("\n\n")[2])
    return 0


def study_arguments(args, monte_carlo, sobol):
    """The study's arguments for its provenance record (JSON-ready; the specs' in their folders)."""
    return {"maneuver": args.maneuver, "speed_rpm": args.speed, "samples": monte_carlo.samples,
            "sobol_n": sobol.samples, "seed": args.seed, "quick": args.quick, "jobs": args.jobs}


def summary(args, monte_carlo, sobol, out, reports, timings, record):
    probabilities = pd.read_parquet(out / "monte_carlo" / "probabilities.parquet")
    indices = pd.read_parquet(out / "sobol" / "sobol.parquet")
    answer = []
    for event, words in (("liftoff", "lift-off"), ("overturn", "overturn")):
        row = probabilities[(probabilities["event"] == event)].iloc[0]
        top = most_influential(indices, args.maneuver, event, "censored_speed_rpm")
        influence = (f"most influential: `{top['parameter']}` (total Sobol' index {top['ST']:.2f} +- "
                     f"{top['ST_conf']:.2f})" if top is not None else "no Sobol' indices")
        probability = ("not given (outside the searched speeds)" if pd.isna(row["probability"]) else
                       f"{row['probability']:.3f} [{row['ci_low']:.3f}, {row['ci_high']:.3f}]")
        answer.append(f"P({words} at <= {args.speed:g} rpm in the {args.maneuver}) = {probability}; {influence}.")
    lines = ["# How likely is a rollover? The thesis vehicle under parameter uncertainty", "",
             *markdown_header(record), "",
             "**" + "  \n".join(answer) + "**", "",
             f"Probabilities: {monte_carlo.samples} Monte Carlo samples, {monte_carlo.confidence:.0%} "
             f"Clopper-Pearson intervals. Indices: Sobol' design N = {sobol.samples} "
             f"({reports['sobol'].n_samples} rows), {sobol.confidence:.0%} bootstrap intervals; a sample "
             f"with no event below the top of the searched range enters the indices at that top (censored; "
             f"see docs/uncertainty.md).", "",
             f"Run: Monte Carlo {timings['monte_carlo']:.1f} s ({reports['monte_carlo'].n_rollouts:,} rollouts), "
             f"Sobol' {timings['sobol']:.1f} s ({reports['sobol'].n_rollouts:,} rollouts); "
             f"{reports['sobol'].workers}.", "",
             "Figures: `monte_carlo/figures/critical_speed_cdf.png`, `sobol/figures/sobol_indices.png`, "
             "`sobol/figures/critical_speed_vs_most_influential.png`.", "",
             "## Monte Carlo", "", *describe_spec(monte_carlo), "", *reports["monte_carlo"].analysis.summary, "",
             "## Sobol' indices", "", *reports["sobol"].analysis.summary]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
