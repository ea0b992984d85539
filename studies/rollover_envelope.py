"""The rollover envelope of the thesis vehicle: the speeds at which a tire lifts off and it overturns.

For every configuration (maneuver x CG height above the axle x tire stiffness x any
other swept parameter) a critical-throttle search (``sweeper.analysis.search``) finds the
smallest peak throttle at which a tire leaves the ground and the smallest at which
the vehicle overturns, to +-0.001 throttle (the thesis's convention: commanded axle
speed = peak throttle x motor_no_load_speed_rpm, 500 rpm for the thesis vehicle, so
+-0.5 rpm).

Writes into the output folder:

- ``envelope.parquet``: one row per (configuration, event), the critical throttle and
  axle speed, the measured wheel speeds, forward speed and lateral acceleration at
  lift-off and the first tire to lift; nulls where the event did not happen in the
  searched range (see ``sweeper.analysis.search`` for every column);
- ``probes.parquet``: every rollout the search ran, with its summary;
- ``transitions.parquet``: every transition between "no event" and "event" the
  search's probes found, per configuration and event;
- ``figures/critical_speed_vs_cg.png``: critical axle speed against CG height, one
  line per tire stiffness, a panel per maneuver and event;
- ``figures/heatmap_<maneuver>.png``: the same as a CG height x stiffness heatmap;
- ``figures/detail_path.png``, ``detail_throttle_wheels.png``, ``detail_tire_forces.png``:
  thesis-style plots (Figs 5.12/5.15, 5.11, 5.13) of one configuration just below
  and just above its lift-off threshold and just above its overturn threshold;
- ``summary.md``: what made it (provenance), the run's settings, timings, the
  non-monotone cells and what interrupted them, and the critical-speed tables;
- ``_study.json``: the files this study wrote, with the provenance. Every Parquet
  file carries the same provenance in its footer (``sweeper.provenance``).

Each maneuver is followed by a settle phase (``DEFAULT_SETTLE_S`` at
``DEFAULT_SETTLE_THROTTLE``, see ``SETTLE_WHY``): an overturn the maneuver started is
counted even when it completes after the plan's last breakpoint.

Run: ``python -m studies.rollover_envelope --out DIR [--quick]`` (``--help`` for options).
"""

import argparse
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from sweeper.analysis.plots import (
    critical_speed_heatmap,
    critical_speed_vs_parameter,
    path_plot,
    throttle_and_wheel_speeds,
    tire_normal_forces,
)
from sweeper.analysis.search import (
    DEFAULT_EVENTS,
    DEFAULT_THROTTLE_RANGE,
    DEFAULT_TOLERANCE,
    EVENTS,
    find_critical_throttles,
)
from sweeper.model.maneuvers import SETTLE_THROTTLES, resolve_plan, with_settle
from sweeper.model.rollout import Rollout
from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.run.simulation import trajectories
from sweeper.sweeps.provenance import markdown_header, provenance, write_parquet

from .common import (
    THESIS_CG_HEIGHT_ABOVE_AXLE_IN,
    THESIS_STATEMENTS,
    THESIS_TIRE_STIFFNESS_LBF_PER_IN,
    StudyFolder,
    format_rpm,
    grid_configurations,
    parse_assignment,
    parse_values,
    resolve_maneuver,
)

STUDY = "studies.rollover_envelope"
NO_LOAD_RPM = thesis_defaults()["motor_no_load_speed_rpm"]
THESIS_LABEL = (f"thesis vehicle (CG {THESIS_CG_HEIGHT_ABOVE_AXLE_IN:g} in above axle, "
                f"k = {THESIS_TIRE_STIFFNESS_LBF_PER_IN:g} lbf/in)")

CG = "cg_height_above_axle_in"
STIFFNESS = "tire_stiffness_lbf_per_in"

DEFAULT_MANEUVERS = ("jturn", "lane_change", "circle")
DEFAULT_CG_HEIGHTS_IN = tuple(float(v) for v in np.arange(0.0, 20.0 + 1e-9, 2.0))
DEFAULT_STIFFNESSES_LBF_PER_IN = (5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0)
QUICK_CG_HEIGHTS_IN = (5.0, 10.0, 15.0)
QUICK_STIFFNESSES_LBF_PER_IN = (10.0, 30.0)
DETAIL_EVERY = 5  # trajectory rows every 5 ms: smooth curves, small files
DETAIL_MIN_SEPARATION_RPM = 5.0
"""Detail runs closer than this in commanded axle speed are not both drawn: their curves coincide."""

DEFAULT_COARSE_STEP = 0.02
"""The envelope's coarse scan step, throttle (10 rpm): on the default grid, steps of 0.1 and 0.05
report 10 overturn thresholds up to 56 rpm off those of a 0.01 scan (narrow overturn windows
stepped over), 0.02 none, at twice the search time of 0.1 (the table in docs/sweep_spec.md)."""

DEFAULT_SETTLE_S = 2.0
DEFAULT_SETTLE_THROTTLE = "hold"
SETTLE_WHY = (
    "In the listing's plans many overturns begin near the end: the plan stops the run while the body "
    "is still rolling over. The settle phase lets a motion the maneuver started finish. The throttle is "
    "held, not cut: the J-turn and the circle already end at zero throttle (the two are the same there), "
    "and cutting the lane change's full throttle would add a hard brake (the listing's motor law makes "
    "zero throttle one), a maneuver of its own.")
"""Why the envelope study settles as it does (printed in summary.md)."""


@dataclass
class EnvelopeStudy:
    """What ``run_study`` produced: the tables, the files written and the timings (s)."""

    envelope: pd.DataFrame
    probes: pd.DataFrame
    files: list
    timings_s: dict
    rounds: int
    summary: str = ""
    detail: dict = field(default_factory=dict)


def run_study(out_dir, maneuvers=DEFAULT_MANEUVERS, cg_heights_in=DEFAULT_CG_HEIGHTS_IN,
              stiffnesses_lbf_per_in=DEFAULT_STIFFNESSES_LBF_PER_IN, sweeps=None, fixed=None,
              throttle_range=DEFAULT_THROTTLE_RANGE, coarse_step=DEFAULT_COARSE_STEP,
              tolerance=DEFAULT_TOLERANCE, detail_maneuver=None, n_threads=None, out=sys.stdout,
              events=DEFAULT_EVENTS, settle_s=DEFAULT_SETTLE_S, settle_throttle=DEFAULT_SETTLE_THROTTLE):
    """Search the envelope over the grid, write tables and figures into ``out_dir``.

    Parameters
    ----------
    out_dir : path
        Output folder: created if missing; it may hold only this study's earlier
        outputs, which are replaced (see ``studies.common.StudyFolder``).
    maneuvers : sequence of str or Plan
        Plan names (``sweeper.plan_names()``) or Plans, without a settle phase.
    cg_heights_in : sequence of float
        CG heights above the axle plane, in (the thesis vehicle: 10).
    stiffnesses_lbf_per_in : sequence of float
        Tire radial stiffnesses, lbf/in (the thesis vehicle: 10).
    sweeps : dict, optional
        Further parameters to sweep, name -> values (unit in the name).
    fixed : dict, optional
        Parameters set for every configuration, name -> value.
    throttle_range, coarse_step, tolerance, events
        Search settings (see ``sweeper.analysis.search.find_critical_throttles``).
    detail_maneuver : str or Plan, optional
        Maneuver of the thesis-style detail plots (default: lane_change if swept,
        else the first maneuver); the configuration is the one nearest the thesis
        vehicle (CG 10 in above the axle, k = 10 lbf/in).
    settle_s : float
        Settle phase after every maneuver, s (0: none).
    settle_throttle : {"hold", "zero"}
        Throttle in the settle phase (``sweeper.model.maneuvers.with_settle``).
    """
    started = time.perf_counter()
    plans = [with_settle(resolve_plan(m), settle_s, settle_throttle) for m in maneuvers]
    detail_plan = None if detail_maneuver is None else resolve_plan(detail_maneuver)
    grid = {CG: tuple(cg_heights_in), STIFFNESS: tuple(stiffnesses_lbf_per_in), **(sweeps or {})}
    arguments = {
        "maneuvers": [_plan_record(plan) for plan in plans], "grid": {k: list(v) for k, v in grid.items()},
        "fixed": dict(fixed or {}), "events": list(events), "throttle_range": list(throttle_range),
        "coarse_step": coarse_step, "tolerance": tolerance, "settle_s": settle_s,
        "settle_throttle": settle_throttle, "detail_maneuver": None if detail_plan is None else detail_plan.name,
        "n_threads": n_threads}
    record = provenance(STUDY, arguments)
    folder = StudyFolder(out_dir, STUDY, record)
    configurations = grid_configurations(plans, grid, fixed)

    result = find_critical_throttles(configurations, events, throttle_range, coarse_step, tolerance,
                                     n_threads=n_threads)
    searched = time.perf_counter()

    files = [write_parquet(result.envelope, folder.path("envelope.parquet"), record),
             write_parquet(result.probes, folder.path("probes.parquet"), record),
             write_parquet(result.transitions, folder.path("transitions.parquet"), record)]

    labels = [plan.name for plan in plans]
    extra_axes = [name for name in grid if name not in (CG, STIFFNESS)]
    durations = {plan.name: _duration_text(plan) for plan in plans}
    for suffix, part in _facets(result.envelope, extra_axes):
        files.append(critical_speed_vs_parameter(
            part, folder.path(f"figures/critical_speed_vs_cg{suffix}.png"),
            reference={"x": THESIS_CG_HEIGHT_ABOVE_AXLE_IN, "line": THESIS_TIRE_STIFFNESS_LBF_PER_IN,
                       "label": THESIS_LABEL},
            statements=THESIS_STATEMENTS, durations=durations, model=record["model_variant"],
            facet=suffix.lstrip("_")))
        for maneuver in dict.fromkeys(part["maneuver"]):
            files.append(critical_speed_heatmap(
                part, maneuver, folder.path(f"figures/heatmap_{maneuver}{suffix}.png"),
                rpm_range=_rpm_range(result.envelope),
                reference={"x": THESIS_CG_HEIGHT_ABOVE_AXLE_IN, "y": THESIS_TIRE_STIFFNESS_LBF_PER_IN,
                           "label": THESIS_LABEL},
                statements=THESIS_STATEMENTS.get(maneuver), duration=durations[maneuver],
                model=record["model_variant"], facet=suffix.lstrip("_")))

    if detail_plan is None:
        detail_name = "lane_change" if "lane_change" in labels else labels[0]
    else:
        detail_name = detail_plan.name
    detail = _detail_runs(result.envelope, configurations, detail_name)
    if detail:
        histories = trajectories([run["rollout"] for run in detail["runs"]], every=DETAIL_EVERY)
        names = [run["label"] for run in detail["runs"]]
        title = f"{record['model_variant']} model, {detail['title']}\n{durations[detail_name]}"
        files.append(path_plot(histories, names, folder.path("figures/detail_path.png"), title))
        files.append(throttle_and_wheel_speeds(histories, names,
                                               folder.path("figures/detail_throttle_wheels.png"), title))
        files.append(tire_normal_forces(histories, names, folder.path("figures/detail_tire_forces.png"), title))
    finished = time.perf_counter()

    timings = {"search_s": searched - started, "outputs_s": finished - searched, "total_s": finished - started}
    study = EnvelopeStudy(result.envelope, result.probes, files, timings, result.rounds, detail=detail)
    study.summary = summary_text(study, grid, fixed, throttle_range, tolerance, coarse_step, plans)
    summary_path = folder.path("summary.md")
    summary_path.write_text("\n".join(["# Rollover envelope", "", *markdown_header(record), "", study.summary,
                                       "", non_monotone_text(result.envelope, result.transitions), "",
                                       critical_speed_tables(result.envelope)]) + "\n")
    study.files.append(summary_path)
    print(study.summary, file=out)
    return study


def _plan_record(plan):
    return {"name": plan.name, "times_s": list(plan.times_s), "left": list(map(float, plan.left)),
            "right": list(map(float, plan.right)), "settle_s": plan.settle_s,
            "settle_throttle": plan.settle_throttle}


def _duration_text(plan):
    """'6 s plan + 2 s settle (throttle held)', or '6 s plan'."""
    text = f"{plan.maneuver_duration_s:g} s plan"
    if plan.settle_s:
        text += f" + {plan.settle_s:g} s settle (throttle {'held' if plan.settle_throttle == 'hold' else 'zero'})"
    return text


def _rpm_range(envelope):
    """One colour scale for every heatmap: the range of every critical speed found."""
    rpm = envelope["critical_commanded_axle_speed_rpm"].astype("Float64").to_numpy(dtype=float, na_value=np.nan)
    return (float(np.nanmin(rpm)), float(np.nanmax(rpm))) if np.isfinite(rpm).any() else (0.0, 1.0)


def _facets(envelope, axes):
    if not axes:
        yield "", envelope
        return
    for values, part in envelope.groupby(axes, sort=True):
        values = values if isinstance(values, tuple) else (values,)
        yield "_" + "_".join(f"{name}={value:g}" for name, value in zip(axes, values)), part


def _detail_runs(envelope, configurations, maneuver):
    """Rollouts of the configuration nearest the thesis vehicle, at speeds a reader can tell apart.

    Just above the model's lift-off and overturn thresholds, and, for a maneuver the
    thesis states speeds for, at its safe and overturned speeds (else 10 % below the
    lift-off threshold); a run within ``DETAIL_MIN_SEPARATION_RPM`` of an earlier one is
    left out, so no two curves lie on top of each other.
    """
    part = envelope[(envelope["maneuver"] == maneuver) & (envelope["event"] == "liftoff")
                    & (envelope["outcome"] == "found")]
    if part.empty:
        return {}
    distance = (np.abs(part[CG] - THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
                + np.abs(part[STIFFNESS] - THESIS_TIRE_STIFFNESS_LBF_PER_IN))
    lift = part.loc[distance.idxmin()]
    configuration = configurations[int(lift["configuration_id"])]
    over = envelope[(envelope["configuration_id"] == lift["configuration_id"])
                    & (envelope["event"] == "overturn") & (envelope["outcome"] == "found")]
    rpm_per_throttle = float(lift["critical_commanded_axle_speed_rpm"] / lift["critical_throttle"])
    stated = THESIS_STATEMENTS.get(maneuver)
    candidates = []
    if stated:
        candidates.append((stated["safe_rpm"] / rpm_per_throttle, "thesis's safe speed"))
    else:
        candidates.append((0.9 * float(lift["critical_throttle"]), "10 % below lift-off"))
    candidates.append((float(lift["critical_throttle_high"]), "just above lift-off"))
    if not over.empty:
        candidates.append((float(over.iloc[0]["critical_throttle_high"]), "just above overturn"))
    if stated:
        candidates.append((stated["overturned_rpm"] / rpm_per_throttle, "thesis's overturn speed"))
    runs = []
    for throttle, label in sorted(candidates):
        if any(abs(throttle - run["throttle"]) * rpm_per_throttle < DETAIL_MIN_SEPARATION_RPM for run in runs):
            continue
        runs.append({"throttle": throttle,
                     "label": f"{label}: {throttle * rpm_per_throttle:.1f} rpm (throttle {throttle:.4f})",
                     "rollout": Rollout(configuration.maneuver, float(throttle), configuration.overrides,
                                        exit_at="overturn")})
    title = f"{maneuver}, CG {lift[CG]:g} in above axle, k = {lift[STIFFNESS]:g} lbf/in"
    return {"configuration_id": int(lift["configuration_id"]), "title": title, "runs": runs}


def critical_speed_tables(envelope):
    """Markdown tables per maneuver and event: critical commanded axle speed (rpm), CG height x stiffness."""
    lines = []
    for (maneuver, event), part in envelope.groupby(["maneuver", "event"], sort=False):
        if CG not in part or STIFFNESS not in part:
            continue
        table = part.pivot_table(index=CG, columns=STIFFNESS, values="critical_commanded_axle_speed_rpm",
                                 aggfunc="first", dropna=False)
        stiffnesses = list(table.columns)
        lines.append(f"### {maneuver}: critical axle speed of {event} [rpm]; rows CG height above "
                     f"axle [in], columns tire stiffness [lbf/in]; '-' none up to the search limit")
        lines.append("")
        lines.append("| CG [in] | " + " | ".join(f"k={k:g}" for k in stiffnesses) + " |")
        lines.append("|---|" + "---|" * len(stiffnesses))
        for cg, row in table.iterrows():
            lines.append(f"| {cg:g} | " + " | ".join(format_rpm(row[k]) for k in stiffnesses) + " |")
        lines.append("")
    return "\n".join(lines)


def summary_text(study, grid, fixed, throttle_range, tolerance, coarse_step, plans):
    """The summary's settings and results paragraph (Markdown), also printed to the terminal."""
    envelope = study.envelope
    n_configs = envelope["configuration_id"].nunique()
    axes = " x ".join(f"{len(values)} {name}" for name, values in grid.items())
    counts = envelope.groupby(["event", "outcome"]).size()
    odd = envelope[envelope["non_monotone"]]
    interrupted = odd.groupby(["event", "interrupted_by"]).size()
    settled = {(p.settle_s, p.settle_throttle) for p in plans}
    settle = ", ".join(f"{d:g} s, throttle {'held' if t == 'hold' else 'zero'}" for d, t in sorted(settled))
    lines = [
        f"- configurations: {n_configs} ({envelope['maneuver'].nunique()} maneuvers x {axes})"
        + (f", fixed {fixed}" if fixed else ""),
        "- maneuvers: " + ", ".join(f"{p.name} ({_duration_text(p)})" for p in plans),
        f"- settle phase: {settle}." + (f" {SETTLE_WHY}" if settled == {(DEFAULT_SETTLE_S, DEFAULT_SETTLE_THROTTLE)}
                                        else ""),
        f"- search: peak throttle {throttle_range[0]:g} to {throttle_range[1]:g}, coarse scan step "
        f"{coarse_step:g}, to +-{tolerance:g}; {len(study.probes)} rollouts in {study.rounds} batches. "
        f"Guarantee: no window of throttles showing the event wider than the step ({coarse_step:g} throttle, "
        f"{coarse_step * NO_LOAD_RPM:g} rpm) lies unseen below a reported threshold.",
        "- outcomes: " + ", ".join(f"{event} {outcome} {n}" for (event, outcome), n in counts.items()),
        f"- non-monotone searches: {len(odd)}"
        + (" (interrupted by: " + ", ".join(f"{event} by {by} {n}" for (event, by), n in interrupted.items()) + ")"
           if len(odd) else ""),
        f"- wall time: search {study.timings_s['search_s']:.1f} s, tables and figures "
        f"{study.timings_s['outputs_s']:.1f} s, total {study.timings_s['total_s']:.1f} s",
    ]
    near = _nearest_thesis_rows(envelope)
    if not near.empty:
        lines += ["", "Critical commanded axle speed [rpm] of the configuration nearest the thesis "
                      f"vehicle (CG {THESIS_CG_HEIGHT_ABOVE_AXLE_IN:g} in above axle, "
                      f"k = {THESIS_TIRE_STIFFNESS_LBF_PER_IN:g} lbf/in):", ""]
        lines.append("| maneuver | CG [in] | k [lbf/in] | lift-off | first tire | lateral accel [g] | overturn |")
        lines.append("|---|---|---|---|---|---|---|")
        for maneuver, part in near.groupby("maneuver", sort=False):
            lift = part[part["event"] == "liftoff"].iloc[0]
            over = part[part["event"] == "overturn"]
            over_rpm = format_rpm(over.iloc[0]["critical_commanded_axle_speed_rpm"]) if not over.empty else "-"
            accel = lift["lateral_accel_at_liftoff_g"]
            lines.append(f"| {maneuver} | {lift[CG]:g} | {lift[STIFFNESS]:g} | "
                         f"{format_rpm(lift['critical_commanded_axle_speed_rpm'])} | "
                         f"{lift['first_liftoff_tire'] or '-'} | "
                         f"{'-' if pd.isna(accel) else f'{float(accel):.3f}'} | {over_rpm} |")
    lines += ["", "files: " + ", ".join(str(p.name) for p in study.files if p.suffix == ".parquet")
              + f", figures/ ({sum(p.suffix == '.png' for p in study.files)} PNG), summary.md, _study.json"]
    return "\n".join(lines)


def non_monotone_text(envelope, transitions):
    """Markdown: each non-monotone search, its transitions and what interrupted the event above each end."""
    odd = envelope[envelope["non_monotone"]]
    lines = ["### Non-monotone searches", ""]
    if odd.empty:
        return "\n".join(lines + ["None: every search saw its event at every throttle above its threshold."])
    lines += ["The event was seen at one throttle and not at a higher one. 'interrupted by' is what the "
              "probe just above each end did instead: `pitchover` (|pitch| passed 90 deg first: flipped end "
              "over end), `overturn` (|roll| passed 90 deg first), `divergence`, or `plan end` (the plan, "
              "settle phase included, ran out first). Transitions are in commanded axle speed [rpm] "
              "(last probe without / first with the event for an onset, the reverse for an end).", "",
              "| maneuver | CG [in] | k [lbf/in] | event | threshold [rpm] | transitions [rpm] | interrupted by |",
              "|---|---|---|---|---|---|---|"]
    for _, row in odd.iterrows():
        part = transitions[(transitions["configuration_id"] == row["configuration_id"])
                           & (transitions["event"] == row["event"])]
        text = "; ".join(f"{kind} {below:.1f}-{above:.1f}" for kind, below, above in
                         zip(part["kind"], part["axle_speed_below_rpm"], part["axle_speed_above_rpm"]))
        cg = f"{row[CG]:g}" if CG in row else "-"
        k = f"{row[STIFFNESS]:g}" if STIFFNESS in row else "-"
        lines.append(f"| {row['maneuver']} | {cg} | {k} | {row['event']} | "
                     f"{format_rpm(row['critical_commanded_axle_speed_rpm'])} | {text} | {row['interrupted_by']} |")
    return "\n".join(lines)


def _nearest_thesis_rows(envelope):
    if CG not in envelope or STIFFNESS not in envelope:
        return envelope.iloc[0:0]
    distance = (np.abs(envelope[CG] - THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
                + np.abs(envelope[STIFFNESS] - THESIS_TIRE_STIFFNESS_LBF_PER_IN))
    best = envelope.assign(_d=distance).sort_values("_d").groupby("maneuver", sort=False).head(1)
    ids = set(best["configuration_id"])
    return envelope[envelope["configuration_id"].isin(ids)]


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m studies.rollover_envelope",
        description="Rollover envelope of the thesis's six-wheel skid-steer vehicle: for every "
                    "maneuver x CG height x tire stiffness, the smallest peak throttle (and commanded "
                    "axle speed = throttle x motor_no_load_speed_rpm, "
                    f"{thesis_defaults()['motor_no_load_speed_rpm']:g} rpm for the thesis vehicle) at which "
                    "a tire lifts off and at which the vehicle overturns, to +-0.001 throttle. Writes "
                    "envelope.parquet, probes.parquet, "
                    "figures/*.png and summary.md into --out. The default grid (3 maneuvers x 11 CG heights x 7 "
                    "stiffnesses = 231 configurations, about 16,600 early-exiting rollouts) takes about 10 s on "
                    "2 cores with the kernels compiled. Units: inch, lbm, lbf, second.",
        epilog="examples:\n"
               "  python -m studies.rollover_envelope --out results/envelope\n"
               "  python -m studies.rollover_envelope --out /tmp/quick --quick\n"
               "  python -m studies.rollover_envelope --out results/ramp --set ground_slope_deg=2 \\\n"
               "      --maneuvers jturn,jturn_mirrored --sweep tire_damping_lbf_s_per_in=0.3,1\n"
               "  python -m studies.rollover_envelope --out results/mine --maneuvers my_plan.toml\n",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--quick", action="store_true",
                        help=f"small grid for CI: CG {','.join(f'{v:g}' for v in QUICK_CG_HEIGHTS_IN)} in x k "
                             f"{','.join(f'{v:g}' for v in QUICK_STIFFNESSES_LBF_PER_IN)} lbf/in "
                             f"(unless given explicitly)")
    parser.add_argument("--maneuvers", default=",".join(DEFAULT_MANEUVERS), metavar="LIST",
                        help="comma list of plan names (e.g. jturn, lane_change, circle, straight, "
                             "accelerating_straight, sturn_long, any with _mirrored) or .toml/.csv "
                             f"plan files (default: {','.join(DEFAULT_MANEUVERS)})")
    parser.add_argument("--cg-heights", metavar="VALUES",
                        help="CG heights above the axle [in], 'start:stop:step' or a comma list "
                             "(default: 0:20:2)")
    parser.add_argument("--stiffnesses", metavar="VALUES",
                        help="tire stiffnesses [lbf/in] (default: 5,7.5,10,15,20,30,40)")
    parser.add_argument("--sweep", action="append", default=[], metavar="NAME=VALUES",
                        help="sweep another parameter too (repeatable), e.g. ground_slope_deg=0,2")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="set a parameter for every configuration (repeatable)")
    parser.add_argument("--throttle-range", nargs=2, type=float, default=DEFAULT_THROTTLE_RANGE,
                        metavar=("LOW", "HIGH"), help="peak throttles searched (default: 0.2 1.5)")
    parser.add_argument("--coarse-step", type=float, default=DEFAULT_COARSE_STEP, metavar="X",
                        help=f"spacing of the coarse scan: no event window wider than it is missed below "
                             f"a reported threshold (default: {DEFAULT_COARSE_STEP:g})")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE, metavar="X",
                        help="half-width of the final bracket in throttle (default: 0.001, i.e. "
                             "0.5 rpm of commanded axle speed with the thesis's 500 rpm motor)")
    parser.add_argument("--events", default=",".join(DEFAULT_EVENTS), metavar="LIST",
                        help=f"comma list of events searched, of {', '.join(EVENTS)} "
                             f"(default: {','.join(DEFAULT_EVENTS)})")
    parser.add_argument("--settle", type=float, default=DEFAULT_SETTLE_S, metavar="S",
                        help=f"settle phase after each maneuver, s (default: {DEFAULT_SETTLE_S:g}; 0: none)")
    parser.add_argument("--settle-throttle", choices=SETTLE_THROTTLES, default=DEFAULT_SETTLE_THROTTLE,
                        help=f"throttle in the settle phase: hold the plan's last, or zero, a strong brake "
                             f"under the listing's motor law (default: {DEFAULT_SETTLE_THROTTLE})")
    parser.add_argument("--detail-maneuver", metavar="NAME",
                        help="maneuver of the thesis-style detail plots (default: lane_change)")
    parser.add_argument("--threads", type=int, metavar="N", help="Numba threads (default: all)")
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        maneuvers = [resolve_maneuver(m.strip()) for m in args.maneuvers.split(",") if m.strip()]
        sweeps = {}
        for item in args.sweep:
            name, values = parse_assignment(item, "--sweep")
            sweeps[name] = parse_values(values, f"--sweep {name}")
        fixed = {}
        for item in args.set:
            name, value = parse_assignment(item, "--set")
            fixed[name] = parse_values(value, f"--set {name}")[0]
        axes = sorted((set(sweeps) | set(fixed)) & {CG, STIFFNESS})
        if axes:
            raise ValueError(f"{', '.join(axes)} are grid axes: give them with --cg-heights / --stiffnesses")
        clash = sorted(set(sweeps) & set(fixed))
        if clash:
            raise ValueError(f"parameters both swept and set: {', '.join(clash)}")
        cg = (parse_values(args.cg_heights, "--cg-heights") if args.cg_heights
              else QUICK_CG_HEIGHTS_IN if args.quick else DEFAULT_CG_HEIGHTS_IN)
        k = (parse_values(args.stiffnesses, "--stiffnesses") if args.stiffnesses
             else QUICK_STIFFNESSES_LBF_PER_IN if args.quick else DEFAULT_STIFFNESSES_LBF_PER_IN)
        detail = resolve_maneuver(args.detail_maneuver) if args.detail_maneuver else None
        events = tuple(e.strip() for e in args.events.split(",") if e.strip())
        run_study(args.out, maneuvers, cg, k, sweeps, fixed, tuple(args.throttle_range), args.coarse_step,
                  args.tolerance, detail, args.threads, events=events, settle_s=args.settle,
                  settle_throttle=args.settle_throttle)
    except (ValueError, FileNotFoundError) as err:
        print(f"rollover_envelope: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
