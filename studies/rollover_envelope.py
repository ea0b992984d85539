"""The rollover envelope of the thesis vehicle: the speeds at which a tire lifts off, a side tips up and it overturns.

For every model variant (``models``: by default the faithful ``thesis`` listing and
``physical``, see docs/physical.md) and every configuration (maneuver x CG height above
the axle x tire stiffness x any other swept parameter) a critical-throttle search
(``sweeper.analysis.search``) finds the smallest peak throttle at which a tire leaves
the ground, the three tires of one side are off it and the vehicle overturns, to
+-0.001 throttle (the thesis's convention: commanded axle speed = peak throttle x
motor_no_load_speed_rpm, 500 rpm for the thesis vehicle, so +-0.5 rpm).

A variant with a hull (``physical``) refuses a vehicle whose hull does not enclose G:
where the grid raises G above the default hull's reach, its top is raised with it
(``HULL_RULE``, ``model_overrides``).

Writes into the output folder:

- ``envelope.parquet``: one row per (model, configuration, event), the critical throttle and
  axle speed, the measured wheel speeds, forward speed and lateral acceleration at
  lift-off and the first tire to lift; nulls where the event did not happen in the
  searched range (see ``sweeper.analysis.search`` for every column); ``model`` and
  ``integrator`` say which variant made the row, ``configuration_id`` is unique across
  models;
- ``probes.parquet``: every rollout the searches ran, with its summary;
- ``transitions.parquet``: every transition between "no event" and "event" the
  searches' probes found, per configuration and event;
- ``attribution.parquet`` (with ``thesis`` and a variant with options): that variant's
  searches at the configuration nearest the thesis vehicle with its options set back
  to the listing's choice, one at a time and all together (``options_at_listing``);
- ``figures/<model>/critical_speed_vs_cg.png``: critical axle speed against CG height,
  one line per tire stiffness, a panel per maneuver and event;
- ``figures/<model>/heatmap_<maneuver>.png``: the same as a CG height x stiffness heatmap
  (one colour scale for every model);
- ``figures/<model>/detail_path.png``, ``detail_throttle_wheels.png``, ``detail_tire_forces.png``:
  thesis-style plots (Figs 5.12/5.15, 5.11, 5.13) of one configuration just below
  and just above its lift-off threshold and just above its overturn threshold;
- ``figures/critical_speed_vs_cg_models.png`` (with two models or more): the models
  side by side at the stiffness nearest the thesis's, one line per model;
- ``summary.md``: what made it (provenance), the run's settings, timings, the models
  side by side at the thesis vehicle (thresholds, the thesis's stated speeds held
  against each model, why they differ, measured), the non-monotone cells and what
  interrupted them, and the critical-speed tables;
- ``_study.json``: the files this study wrote, with the provenance. Every Parquet
  file carries the same provenance in its footer (``sweeper.provenance``); its
  ``model_variant`` and ``integrator`` list every model and its integrator
  (comma-separated) and ``vehicle_defaults`` is keyed by model.

Each maneuver is followed by a settle phase (``DEFAULT_SETTLE_S`` at
``DEFAULT_SETTLE_THROTTLE``, see ``SETTLE_WHY``): an overturn the maneuver started is
counted even when it completes after the plan's last breakpoint.

Run: ``python -m studies.rollover_envelope --out DIR [--quick] [--models thesis,physical]``
(``--help`` for options).
"""

import argparse
import sys
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from kernels.layout import TIRES
from kernels.models import VARIANTS, variant
from kernels.reference_physical import euler_matrix, quaternion_matrix
from sweeper.analysis.plots import (
    critical_speed_heatmap,
    critical_speed_vs_parameter,
    path_plot,
    throttle_and_wheel_speeds,
    tire_normal_forces,
)
from sweeper.analysis.search import (
    DEFAULT_THROTTLE_RANGE,
    DEFAULT_TOLERANCE,
    EVENTS,
    Configuration,
    find_critical_throttles,
)
from sweeper.model.maneuvers import SETTLE_THROTTLES, resolve_plan, with_settle
from sweeper.model.rollout import Rollout, resolve_integrator
from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.model.vehicle import vehicle_parameters
from sweeper.run.simulation import simulate, trajectories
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
HULL_TOP = "hull_top_z_in"

REFERENCE_MODEL = "thesis"
"""The model the others are held against: the listing as written."""
DEFAULT_MODELS = ("thesis", "physical")
DEFAULT_EVENTS = ("liftoff", "tipup", "overturn")
"""The study's events: tip-up costs about a tenth more probes (its bisection; the coarse scan
already runs to the overturn) and tells a vehicle that tips onto three wheels and falls
back from one that rolls over."""

DEFAULT_MANEUVERS = ("jturn", "lane_change", "circle")
DEFAULT_CG_HEIGHTS_IN = tuple(float(v) for v in np.arange(0.0, 20.0 + 1e-9, 2.0))
DEFAULT_STIFFNESSES_LBF_PER_IN = (5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 40.0)
QUICK_CG_HEIGHTS_IN = (5.0, 10.0, 15.0)
QUICK_STIFFNESSES_LBF_PER_IN = (10.0, 30.0)
DETAIL_EVERY = 5  # trajectory rows every 5 ms: smooth curves, small files
DETAIL_MIN_SEPARATION_RPM = 5.0
"""Detail runs closer than this in commanded axle speed are not both drawn: their curves coincide."""
EVIDENCE_EVERY = 2  # trajectory rows every 2 ms for the comparison's measurements
SAME_RPM = 1.0
"""Threshold changes up to this (rpm, two search tolerances) are read as no change."""

DEFAULT_COARSE_STEP = 0.02
"""The envelope's coarse scan step, throttle (10 rpm): on the default grid, steps of 0.1 and 0.05
report 10 overturn thresholds up to 56 rpm off those of a 0.01 scan (narrow overturn windows
stepped over), 0.02 none, at twice the search time of 0.1 (the table in docs/envelope.md)."""

DEFAULT_SETTLE_S = 2.0
DEFAULT_SETTLE_THROTTLE = "hold"
SETTLE_WHY = (
    "In the listing's plans many overturns begin near the end: the plan stops the run while the body "
    "is still rolling over. The settle phase lets a motion the maneuver started finish. The throttle is "
    "held, not cut: the J-turn and the circle already end at zero throttle (the two are the same there), "
    "and cutting the lane change's full throttle would add a hard brake (the listing's motor law makes "
    "zero throttle one), a maneuver of its own.")
"""Why the envelope study settles as it does (printed in summary.md)."""

_HULLED = variant("physical").defaults()
HULL_CLEARANCE_ABOVE_G_IN = _HULLED["cg_z_in"] - _HULLED[HULL_TOP]
"""How far the default hull's top is above the default G (2 in): kept when the grid raises G."""
HULL_RULE = (
    f"A model with a hull (`physical`) refuses a vehicle whose hull does not enclose G. Where the grid "
    f"raises G (CG height h above the axle) above the default hull's top ({-_HULLED[HULL_TOP]:g} in above "
    f"the axle plane), the top is raised with it so that it stays {HULL_CLEARANCE_ABOVE_G_IN:g} in above G, "
    f"as on the default vehicle: `hull_top_z_in` = min({_HULLED[HULL_TOP]:g}, -(h + "
    f"{HULL_CLEARANCE_ABOVE_G_IN:g})) in (body z points down), the default for h up to "
    f"{-_HULLED[HULL_TOP] - HULL_CLEARANCE_ABOVE_G_IN:g} in; the rest of the hull is the default's. A "
    f"`hull_top_z_in` given with --set or --sweep is used as given.")
"""The hull-top rule (printed in summary.md)."""


def model_overrides(overrides, model):
    """A configuration's overrides as ``model`` runs it: see ``HULL_RULE``.

    For a variant with a hull and a configuration that sets the CG height but not the
    hull's top, ``hull_top_z_in`` (in, z down) is set to min(default top, -(h + the
    default's clearance above G)); other variants and configurations are unchanged.
    """
    defaults = variant(model).defaults()
    overrides = dict(overrides)
    if HULL_TOP not in defaults or HULL_TOP in overrides or CG not in overrides:
        return overrides
    clearance_in = defaults["cg_z_in"] - defaults[HULL_TOP]
    overrides[HULL_TOP] = min(defaults[HULL_TOP], -(float(overrides[CG]) + clearance_in))
    return overrides


def check_models(models, option="models"):
    """The models, each once, in order; ValueError (one line) naming an unknown one."""
    models = tuple(dict.fromkeys(models))
    if not models:
        raise ValueError(f"{option}: no model given; registered: {', '.join(VARIANTS)}")
    for model in models:
        if model not in VARIANTS:
            raise ValueError(f"{option}: unknown model {model!r}; registered: {', '.join(VARIANTS)}")
    return models


@dataclass
class Comparison:
    """The models side by side at the configuration nearest the thesis vehicle.

    ``near``: envelope rows of that configuration, every model. ``statements``: the
    thesis's stated speeds run on each model. ``attribution``: each option of a
    variant set back to the listing's choice, searched. ``evidence``: what the runs
    of each model at the reference model's overturn speed measured.
    """

    near: pd.DataFrame
    statements: pd.DataFrame
    attribution: pd.DataFrame
    evidence: pd.DataFrame


@dataclass
class EnvelopeStudy:
    """What ``run_study`` produced: the tables, the files written and the timings (s)."""

    envelope: pd.DataFrame
    probes: pd.DataFrame
    files: list
    timings_s: dict
    rounds: dict
    summary: str = ""
    detail: dict = field(default_factory=dict)
    transitions: pd.DataFrame = None
    comparison: Comparison = None


def run_study(out_dir, maneuvers=DEFAULT_MANEUVERS, cg_heights_in=DEFAULT_CG_HEIGHTS_IN,
              stiffnesses_lbf_per_in=DEFAULT_STIFFNESSES_LBF_PER_IN, sweeps=None, fixed=None,
              throttle_range=DEFAULT_THROTTLE_RANGE, coarse_step=DEFAULT_COARSE_STEP,
              tolerance=DEFAULT_TOLERANCE, detail_maneuver=None, n_threads=None, out=sys.stdout,
              events=DEFAULT_EVENTS, settle_s=DEFAULT_SETTLE_S, settle_throttle=DEFAULT_SETTLE_THROTTLE,
              models=DEFAULT_MODELS):
    """Search the envelope over the grid for every model, write tables and figures into ``out_dir``.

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
    models : sequence of str
        Model variants (``kernels.models.VARIANTS``), each with its default
        integrator; every configuration is searched with each (a hull's top follows
        ``HULL_RULE``). With ``thesis`` and another, summary.md sets them side by side.
    """
    started = time.perf_counter()
    models = check_models(models)
    plans = [with_settle(resolve_plan(m), settle_s, settle_throttle) for m in maneuvers]
    detail_plan = None if detail_maneuver is None else resolve_plan(detail_maneuver)
    grid = {CG: tuple(cg_heights_in), STIFFNESS: tuple(stiffnesses_lbf_per_in), **(sweeps or {})}
    integrators = {model: resolve_integrator(model) for model in models}
    arguments = {
        "maneuvers": [_plan_record(plan) for plan in plans], "grid": {k: list(v) for k, v in grid.items()},
        "fixed": dict(fixed or {}), "events": list(events), "throttle_range": list(throttle_range),
        "coarse_step": coarse_step, "tolerance": tolerance, "settle_s": settle_s,
        "settle_throttle": settle_throttle, "detail_maneuver": None if detail_plan is None else detail_plan.name,
        "n_threads": n_threads, "models": integrators}
    record = study_provenance(arguments, models)
    folder = StudyFolder(out_dir, STUDY, record)
    base = grid_configurations(plans, grid, fixed)
    by_model = {model: [Configuration(c.maneuver, model_overrides(c.overrides, model)) for c in base]
                for model in models}
    for model, model_configurations in by_model.items():  # every model's vehicles, before any runs
        for i, configuration in enumerate(model_configurations):
            vehicle_parameters(configuration.overrides, f"model {model}, configuration {i}", model)

    results, search_s = {}, {}
    for model, model_configurations in by_model.items():
        begun = time.perf_counter()
        results[model] = find_critical_throttles(model_configurations, events, throttle_range, coarse_step,
                                                 tolerance, n_threads=n_threads, model=model)
        search_s[model] = time.perf_counter() - begun
    configurations = [c for model in models for c in by_model[model]]  # by configuration_id
    envelope, probes, transitions = combined_tables(results)
    searched = time.perf_counter()

    comparison = None
    if REFERENCE_MODEL in models and len(models) > 1:
        comparison = gather_comparison(envelope, configurations, events, throttle_range, coarse_step,
                                       tolerance, n_threads)
    compared = time.perf_counter()

    files = [write_parquet(envelope, folder.path("envelope.parquet"), record),
             write_parquet(probes, folder.path("probes.parquet"), record),
             write_parquet(transitions, folder.path("transitions.parquet"), record)]
    if comparison is not None and not comparison.attribution.empty:
        files.append(write_parquet(comparison.attribution, folder.path("attribution.parquet"), record))

    labels = [plan.name for plan in plans]
    extra_axes = [name for name in grid if name not in (CG, STIFFNESS)]
    durations = {plan.name: _duration_text(plan) for plan in plans}
    rpm_range = _rpm_range(envelope)
    for model in models:
        for suffix, part in _facets(envelope[envelope["model"] == model], extra_axes):
            files.append(critical_speed_vs_parameter(
                part, folder.path(f"figures/{model}/critical_speed_vs_cg{suffix}.png"),
                reference={"x": THESIS_CG_HEIGHT_ABOVE_AXLE_IN, "line": THESIS_TIRE_STIFFNESS_LBF_PER_IN,
                           "label": THESIS_LABEL},
                statements=THESIS_STATEMENTS, durations=durations, model=model, facet=suffix.lstrip("_")))
            for maneuver in dict.fromkeys(part["maneuver"]):
                files.append(critical_speed_heatmap(
                    part, maneuver, folder.path(f"figures/{model}/heatmap_{maneuver}{suffix}.png"),
                    rpm_range=rpm_range,
                    reference={"x": THESIS_CG_HEIGHT_ABOVE_AXLE_IN, "y": THESIS_TIRE_STIFFNESS_LBF_PER_IN,
                               "label": THESIS_LABEL},
                    statements=THESIS_STATEMENTS.get(maneuver), duration=durations[maneuver],
                    model=model, facet=suffix.lstrip("_")))
    if len(models) > 1:
        for suffix, part in _facets(envelope, extra_axes):
            files.append(_models_figure(part, folder.path(f"figures/critical_speed_vs_cg_models{suffix}.png"),
                                        durations, suffix.lstrip("_")))

    if detail_plan is None:
        detail_name = "lane_change" if "lane_change" in labels else labels[0]
    else:
        detail_name = detail_plan.name
    details = {}
    for model in models:
        detail = _detail_runs(envelope, configurations, detail_name, model)
        if not detail:
            continue
        details[model] = detail
        histories = trajectories([run["rollout"] for run in detail["runs"]], every=DETAIL_EVERY)
        names = [run["label"] for run in detail["runs"]]
        title = f"{model} model, {detail['title']}\n{durations[detail_name]}"
        files.append(path_plot(histories, names, folder.path(f"figures/{model}/detail_path.png"), title))
        files.append(throttle_and_wheel_speeds(
            histories, names, folder.path(f"figures/{model}/detail_throttle_wheels.png"), title))
        files.append(tire_normal_forces(histories, names, folder.path(f"figures/{model}/detail_tire_forces.png"),
                                        title))
    finished = time.perf_counter()

    timings = {"search_s": searched - started, "search_by_model_s": search_s, "comparison_s": compared - searched,
               "outputs_s": finished - compared, "total_s": finished - started}
    rounds = {model: result.rounds for model, result in results.items()}
    study = EnvelopeStudy(envelope, probes, files, timings, rounds, detail=details, transitions=transitions,
                          comparison=comparison)
    study.summary = summary_text(study, grid, fixed, throttle_range, tolerance, coarse_step, plans, models)
    sections = ["# Rollover envelope", "", *markdown_header(record), "", study.summary, ""]
    if comparison is not None:
        sections += [comparison_text(comparison, envelope, models), ""]
    sections += [non_monotone_text(envelope, transitions), "", critical_speed_tables(envelope)]
    summary_path = folder.path("summary.md")
    summary_path.write_text("\n".join(sections) + "\n")
    study.files.append(summary_path)
    print(study.summary, file=out)
    return study


def study_provenance(arguments, models):
    """The provenance record of every output: ``model_variant`` and ``integrator`` name every
    model and its integrator (comma-separated, in order), ``vehicle_defaults`` is keyed by model."""
    record = provenance(STUDY, arguments, model=models[0])
    record["model_variant"] = ", ".join(models)
    record["integrator"] = ", ".join(resolve_integrator(model) for model in models)
    record["vehicle_defaults"] = {model: variant(model).defaults() for model in models}
    return record


def combined_tables(results):
    """Every model's envelope, probes and transitions as one table each: ``model`` and
    ``integrator`` after ``configuration_id``, which is renumbered to be unique across models
    (the models' configurations one after the other, in order)."""
    tables = {"envelope": [], "probes": [], "transitions": []}
    offset = 0
    for model, result in results.items():
        integrator = resolve_integrator(model)
        for name, frame in (("envelope", result.envelope), ("probes", result.probes),
                            ("transitions", result.transitions)):
            frame = frame.copy()
            frame["configuration_id"] = frame["configuration_id"].astype("int64") + offset
            frame.insert(1, "model", pd.array([model] * len(frame), dtype="str"))
            frame.insert(2, "integrator", pd.array([integrator] * len(frame), dtype="str"))
            tables[name].append(frame)
        offset += int(result.envelope["configuration_id"].max()) + 1
    return tuple(_concat_inputs_first(tables[name]) for name in ("envelope", "probes", "transitions"))


def _concat_inputs_first(frames):
    """Concatenate; a parameter column only some models have (a hull's) joins the inputs, after
    ``maneuver``, not the end."""
    frame = pd.concat(frames, ignore_index=True)
    first = list(frames[0].columns)
    new = [name for name in frame.columns if name not in first]
    if "maneuver" in first and new:
        at = first.index("maneuver") + 1
        while at < len(first) and first[at] in _PARAMETER_NAMES:
            at += 1
        first[at:at] = new
    return frame[first + [name for name in frame.columns if name not in first]]


_PARAMETER_NAMES = {name for model in VARIANTS.values() for name in model.param_names} | {CG}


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


def _nearest(values, target):
    values = np.unique(np.asarray(values, dtype=float))
    return float(values[np.argmin(np.abs(values - target))])


def _models_figure(envelope, path, durations, facet):
    """Critical speed against CG height, one line per model, at the stiffness nearest the thesis's."""
    k = _nearest(envelope[STIFFNESS], THESIS_TIRE_STIFFNESS_LBF_PER_IN)
    part = envelope[envelope[STIFFNESS] == k]
    return critical_speed_vs_parameter(
        part, path, line="model", line_label="{} model",
        reference={"x": THESIS_CG_HEIGHT_ABOVE_AXLE_IN, "line": REFERENCE_MODEL,
                   "label": f"{REFERENCE_MODEL} model, {THESIS_LABEL}"},
        statements=THESIS_STATEMENTS, durations=durations,
        facet=" ".join(t for t in (f"of each model, k = {k:g} lbf/in", facet) if t))


def _detail_runs(envelope, configurations, maneuver, model=REFERENCE_MODEL):
    """Rollouts of ``model`` at the configuration nearest the thesis vehicle, at speeds a reader can tell apart.

    Just above the model's lift-off and overturn thresholds, and, for a maneuver the
    thesis states speeds for, at its safe and overturned speeds (else 10 % below the
    lift-off threshold); a run within ``DETAIL_MIN_SEPARATION_RPM`` of an earlier one is
    left out, so no two curves lie on top of each other. ``configurations`` are indexed
    by ``configuration_id``.
    """
    rows = envelope[envelope["model"] == model] if "model" in envelope else envelope
    part = rows[(rows["maneuver"] == maneuver) & (rows["event"] == "liftoff") & (rows["outcome"] == "found")]
    if part.empty:
        return {}
    distance = (np.abs(part[CG] - THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
                + np.abs(part[STIFFNESS] - THESIS_TIRE_STIFFNESS_LBF_PER_IN))
    lift = part.loc[distance.idxmin()]
    configuration = configurations[int(lift["configuration_id"])]
    over = rows[(rows["configuration_id"] == lift["configuration_id"])
                & (rows["event"] == "overturn") & (rows["outcome"] == "found")]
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
                     "label": f"{label}: {throttle * rpm_per_throttle:.1f} rpm",  # throttle = rpm / no-load rpm
                     "rollout": Rollout(configuration.maneuver, float(throttle), configuration.overrides,
                                        exit_at="overturn", model=model)})
    title = f"{maneuver}, CG {lift[CG]:g} in above axle, k = {lift[STIFFNESS]:g} lbf/in"
    return {"configuration_id": int(lift["configuration_id"]), "title": title, "runs": runs}


# --------------------------------------------------------------------------- the models side by side

def gather_comparison(envelope, configurations, events, throttle_range, coarse_step, tolerance, n_threads=None):
    """Run what ``comparison_text`` needs, at the configuration nearest the thesis vehicle.

    The thesis's stated speeds on every model; each model's runs at the reference
    model's overturn speed (just above its threshold), measured (``_measure``); and,
    for every model with options, searches with its options set back to the listing's
    choice one at a time and all together (the study's search settings).
    """
    near = _nearest_thesis_rows(envelope)
    ids = near.groupby(["model", "maneuver"], sort=False)["configuration_id"].first()
    statements = _statement_runs(ids, configurations, n_threads)
    evidence = _evidence_runs(near, ids, configurations)
    parts = []
    for model in dict.fromkeys(near["model"]):
        options = [p for p in variant(model).parameters if p.choices]
        if model == REFERENCE_MODEL or not options:
            continue
        reverted, labels = [], []
        for maneuver in dict.fromkeys(near.loc[near["model"] == model, "maneuver"]):
            configuration = configurations[int(ids[(model, maneuver)])]
            for option in options:
                reverted.append(Configuration(configuration.maneuver, {**configuration.overrides, option.name: 0.0}))
                labels.append(f"{option.name} = {option.choices[0]}")
            reverted.append(Configuration(configuration.maneuver,
                                          {**configuration.overrides, **{p.name: 0.0 for p in options}}))
            labels.append("every option")
        result = find_critical_throttles(reverted, events, throttle_range, coarse_step, tolerance,
                                         n_threads=n_threads, model=model)
        frame = result.envelope.copy()
        frame.insert(1, "model", pd.array([model] * len(frame), dtype="str"))
        frame.insert(2, "integrator", pd.array([resolve_integrator(model)] * len(frame), dtype="str"))
        frame.insert(3, "options_at_listing", pd.array([labels[i] for i in frame["configuration_id"]], dtype="str"))
        parts.append(frame)
    attribution = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    return Comparison(near, statements, attribution, evidence)


def _statement_runs(ids, configurations, n_threads):
    """Each model at the thesis's stated safe and overturned speeds, its configuration nearest the thesis vehicle."""
    rows, rollouts = [], []
    for (model, maneuver), configuration_id in ids.items():
        stated = THESIS_STATEMENTS.get(maneuver)
        if not stated:
            continue
        configuration = configurations[int(configuration_id)]
        rpm_per_throttle = vehicle_parameters(configuration.overrides, model=model)["motor_no_load_speed_rpm"]
        for claim, key in (("safe", "safe_rpm"), ("overturned", "overturned_rpm")):
            rows.append({"model": model, "maneuver": maneuver, "claim": claim, "rpm": stated[key],
                         "source": stated["source"]})
            rollouts.append(Rollout(configuration.maneuver, stated[key] / rpm_per_throttle, configuration.overrides,
                                    exit_at="overturn", model=model))
    if not rollouts:
        return pd.DataFrame(columns=["model", "maneuver", "claim", "rpm", "source", "status", "lifted",
                                     "overturned", "agrees"])
    summary = simulate(rollouts, n_threads=n_threads)
    frame = pd.DataFrame(rows)
    frame["status"] = summary["status"].to_numpy(dtype=object)
    frame["lifted"] = np.isfinite(summary["first_liftoff_time_s"].to_numpy(float))
    overturn = summary["overturn_time_s"].to_numpy(float)
    pitchover = summary["pitchover_time_s"].to_numpy(float)
    frame["overturned"] = np.isfinite(overturn) & ~(pitchover < overturn)  # the search's rule: first of the two
    frame["agrees"] = np.where(frame["claim"] == "safe", ~frame["lifted"], frame["overturned"])
    return frame


def _heights_above_ground_in(history, params, points_in):
    """Heights above the ground (in, along its upward normal) of body points (in, from D,
    body axes) over a trajectory: (rows, points)."""
    if "q0" in history:
        A = np.array([quaternion_matrix(q) for q in history[["q0", "q1", "q2", "q3"]].to_numpy()])
    else:
        A = np.array([euler_matrix(e) for e in history[["roll_rad", "pitch_rad", "yaw_rad"]].to_numpy()])
    slope = np.radians(params["ground_slope_deg"])
    up = np.array([-np.sin(slope), 0.0, -np.cos(slope)])  # the ground plane passes through the origin
    s_G = np.array([params[f"cg_{axis}_in"] for axis in "xyz"])
    r_G = history[["x_in", "y_in", "z_in"]].to_numpy()
    return (np.einsum("tij,kj->tki", A, np.asarray(points_in) - s_G) + r_G[:, None, :]) @ up


def _hull_corners_in(params):
    return [[x, y, z] for x in (params["hull_rear_x_in"], params["hull_front_x_in"])
            for y in (params["hull_left_y_in"], params["hull_right_y_in"])
            for z in (params["hull_top_z_in"], params["hull_bottom_z_in"])]


def _measure(history, params):
    """What one run did before it overturned (all of it if it did not): the lowest hub and
    when, the first hub below the ground and its tire force while there, the hull's first
    ground contact, and the summary's status, event times and largest roll."""
    summary = history.attrs["summary"]
    t = history["t_s"].to_numpy()
    overturn_s = float(summary["overturn_time_s"])
    before = t < overturn_s if np.isfinite(overturn_s) else np.ones(t.size, dtype=bool)
    hubs = _heights_above_ground_in(history, params, [[params[f"hub_{tire}_{a}_in"] for a in "xyz"]
                                                      for tire in TIRES])[before]
    t = t[before]
    lowest_row, lowest_tire = np.unravel_index(np.argmin(hubs), hubs.shape)
    row = {"status": summary["status"], "overturn_time_s": overturn_s,
           "tipup_time_s": float(summary["tipup_time_s"]), "max_abs_roll_deg": float(summary["max_abs_roll_deg"]),
           "lowest_hub_tire": TIRES[lowest_tire], "lowest_hub_height_in": float(hubs[lowest_row, lowest_tire]),
           "lowest_hub_time_s": float(t[lowest_row]), "hub_below_ground_tire": None,
           "hub_below_ground_time_s": np.nan, "normal_force_while_below_lbf": np.nan, "hull_contact_time_s": np.nan,
           "hull_contact_side": None}
    below = hubs < 0.0
    if below.any():
        first_row = int(np.argmax(below.any(axis=1)))
        tire = int(np.argmax(below[first_row]))
        force = history[f"normal_force_{TIRES[tire]}_lbf"].to_numpy()[before]
        row.update(hub_below_ground_tire=TIRES[tire], hub_below_ground_time_s=float(t[first_row]),
                   normal_force_while_below_lbf=float(force[below[:, tire]].min()))
    if HULL_TOP in params:
        corners = _hull_corners_in(params)
        touching = _heights_above_ground_in(history, params, corners)[before] < 0.0
        if touching.any():
            first_row = int(np.argmax(touching.any(axis=1)))
            corner = corners[int(np.argmax(touching[first_row]))]
            row.update(hull_contact_time_s=float(t[first_row]),
                       hull_contact_side="bottom" if corner[2] == params["hull_bottom_z_in"] else "top")
    return row


def _evidence_runs(near, ids, configurations):
    """Every model's run at the reference model's overturn speed (the lowest throttle its search
    saw overturn), per maneuver where the reference overturns, measured (``_measure``)."""
    over = near[(near["model"] == REFERENCE_MODEL) & (near["event"] == "overturn") & (near["outcome"] == "found")]
    rows, rollouts = [], []
    for _, reference in over.iterrows():
        for (model, maneuver), configuration_id in ids.items():
            if maneuver != reference["maneuver"]:
                continue
            configuration = configurations[int(configuration_id)]
            throttle = float(reference["critical_throttle_high"])
            rows.append({"model": model, "maneuver": maneuver, "peak_throttle": throttle,
                         "commanded_axle_speed_rpm": throttle * vehicle_parameters(
                             configuration.overrides, model=model)["motor_no_load_speed_rpm"]})
            rollouts.append(Rollout(configuration.maneuver, throttle, configuration.overrides, exit_at="overturn",
                                    model=model))
    if not rollouts:
        return pd.DataFrame(columns=["model", "maneuver", "peak_throttle", "commanded_axle_speed_rpm"])
    histories = trajectories(rollouts, every=EVIDENCE_EVERY)
    for row, rollout, history in zip(rows, rollouts, histories):
        row.update(_measure(history, vehicle_parameters(rollout.overrides, model=rollout.model)))
    return pd.DataFrame(rows)


EVENT_NAMES = {"liftoff": "lift-off", "tipup": "tip-up", "overturn": "overturn", "pitchover": "pitch-over"}


def _rpm_cell(row):
    """Critical rpm of an envelope row for a table: '-' none, '*' non-monotone."""
    if row is None:
        return "-"
    return format_rpm(row["critical_commanded_axle_speed_rpm"]) + ("*" if row["non_monotone"] else "")


def _row(frame, **where):
    mask = np.ones(len(frame), dtype=bool)
    for name, value in where.items():
        mask &= (frame[name] == value).to_numpy()
    part = frame[mask]
    return None if part.empty else part.iloc[0]


def _rpm(row):
    """Critical rpm of an envelope row, NaN if none."""
    return np.nan if row is None else float(row["critical_commanded_axle_speed_rpm"])


def comparison_text(comparison, envelope, models):
    """Markdown: the models side by side at the configuration nearest the thesis vehicle."""
    near = comparison.near
    others = [m for m in models if m != REFERENCE_MODEL]
    first = near.iloc[0]
    limit = float(near["search_limit_axle_speed_rpm"].max())
    lines = [f"### The models side by side: {', '.join(models)}", "",
             f"At the configuration nearest the thesis vehicle: CG {first[CG]:g} in above the axle, "
             f"k = {first[STIFFNESS]:g} lbf/in. Critical commanded axle speed [rpm]; '-': none up to {limit:.0f} rpm "
             f"(the search limit); '*': non-monotone search (the first onset; see below).", "",
             "| maneuver | event | " + " | ".join(models) + " | " + " | ".join(f"{m} - {REFERENCE_MODEL}"
                                                                          for m in others) + " |",
             "|---|---|" + "---|" * (len(models) + len(others))]
    for maneuver in dict.fromkeys(near["maneuver"]):
        for event in dict.fromkeys(near["event"]):
            rows = {m: _row(near, model=m, maneuver=maneuver, event=event) for m in models}
            differences = [_rpm(rows[m]) - _rpm(rows[REFERENCE_MODEL]) for m in others]
            lines.append(f"| {maneuver} | {EVENT_NAMES.get(event, event)} | "
                         + " | ".join(_rpm_cell(rows[m]) for m in models) + " | "
                         + " | ".join("-" if np.isnan(d) else f"{d:+.0f}" for d in differences) + " |")
    lines += ["", "Non-monotone searches over the whole grid: " + "; ".join(
        f"{model} {_count_text(envelope[envelope['model'] == model])}" for model in models) + ".", "",
        HULL_RULE, ""]
    lines += _statement_lines(comparison, models)
    for model in others:
        lines += [f"Why {model} and {REFERENCE_MODEL} differ, measured (the runs at the {REFERENCE_MODEL} model's "
                  f"overturn speed, just above its threshold, and the searches with {model}'s options set back "
                  f"below):", ""]
        for maneuver in dict.fromkeys(near["maneuver"]):
            lines.append(f"- **{maneuver}**: " + why_sentence(comparison, model, maneuver))
        lines.append("")
        lines += _attribution_lines(comparison, model)
    return "\n".join(lines).rstrip()


def _count_text(part):
    """'47 of 693 (liftoff 1, overturn 46)': non-monotone searches of a model, by event."""
    odd = part[part["non_monotone"]]
    by_event = ", ".join(f"{EVENT_NAMES.get(e, e)} {int((odd['event'] == e).sum())}"
                         for e in dict.fromkeys(part["event"]))
    return f"{len(odd)} of {len(part)} ({by_event})"


def _statement_lines(comparison, models):
    frame = comparison.statements
    if frame.empty:
        return []
    near = comparison.near
    lines = ["The thesis's stated speeds (section in brackets; stated for the listing's plans, run here with the "
             "study's, settle phase included), each model at the same configuration: its threshold, and a run "
             "at the stated speed.", "",
             "| maneuver | the thesis states | " + " | ".join(f"{m} model" for m in models) + " |",
             "|---|---|" + "---|" * len(models)]
    for (maneuver, claim), part in frame.groupby(["maneuver", "claim"], sort=False):
        stated = part.iloc[0]
        what = ("safe, no tire lifts" if claim == "safe" else "overturned")
        cells = []
        for model in models:
            run = _row(part, model=model)
            if run is None:
                cells.append("-")
                continue
            event = "liftoff" if claim == "safe" else "overturn"
            threshold = _row(near, model=model, maneuver=maneuver, event=event)
            did = ("no tire lifts" if not run["lifted"] else "a tire lifts") if claim == "safe" else \
                ("it overturns" if run["overturned"] else f"it does not overturn ({run['status']})")
            cells.append(f"{EVENT_NAMES[event]} at {_rpm_cell(threshold)} rpm; at {stated['rpm']:.0f} rpm "
                         f"{did}: **{'agrees' if run['agrees'] else 'disagrees'}**")
        lines.append(f"| {maneuver} | {what} at {stated['rpm']:.0f} rpm ({stated['source']}) | "
                     + " | ".join(cells) + " |")
    return lines + [""]


def _attribution_lines(comparison, model):
    frame = comparison.attribution
    if frame.empty or not (frame["model"] == model).any():
        return []
    frame = frame[frame["model"] == model]
    near = comparison.near
    maneuvers = list(dict.fromkeys(frame["maneuver"]))
    events = list(dict.fromkeys(frame["event"]))
    lines = [f"{model} with options set back to the listing's choice (the {REFERENCE_MODEL} model's), one at a "
             f"time and all together, at the same configuration: critical commanded axle speed [rpm].", "",
             "| options at the listing's choice | " + " | ".join(
                 f"{m} {EVENT_NAMES.get(e, e)}" for m in maneuvers for e in events) + " |",
             "|---|" + "---|" * (len(maneuvers) * len(events))]
    sources = [(f"none ({model} as is)", near[near["model"] == model])]
    sources += [(label, part) for label, part in frame.groupby("options_at_listing", sort=False)]
    sources.append((f"({REFERENCE_MODEL} model)", near[near["model"] == REFERENCE_MODEL]))
    for label, part in sources:
        lines.append(f"| {label} | " + " | ".join(_rpm_cell(_row(part, maneuver=m, event=e))
                                                 for m in maneuvers for e in events) + " |")
    return lines + [""]


def why_sentence(comparison, model, maneuver):
    """One sentence: why ``model`` and the reference differ on ``maneuver``, from what was measured.

    The overturn thresholds; what the runs at the reference's overturn speed did (hubs,
    tire forces, hull, roll); which of ``model``'s options, set back to the listing's
    choice alone, moves the overturn and the lift-off threshold most, and what all of
    them together give.
    """
    near = comparison.near
    limit = float(near["search_limit_axle_speed_rpm"].max())
    ours = {e: _row(near, model=model, maneuver=maneuver, event=e) for e in ("liftoff", "overturn")}
    theirs = {e: _row(near, model=REFERENCE_MODEL, maneuver=maneuver, event=e) for e in ("liftoff", "overturn")}
    text = (f"{model} {_threshold_phrase(ours['overturn'], 'overturns', limit)}, {REFERENCE_MODEL} "
            f"{_threshold_phrase(theirs['overturn'], 'overturns', limit)}")
    evidence = comparison.evidence
    mine = reference = None
    if not evidence.empty:
        mine = _row(evidence, model=model, maneuver=maneuver)
        reference = _row(evidence, model=REFERENCE_MODEL, maneuver=maneuver)
    if mine is not None and reference is not None:
        text += (f": at {reference['commanded_axle_speed_rpm']:.1f} rpm {_run_phrase(reference, REFERENCE_MODEL)}, "
                 f"while {_run_phrase(mine, model, contrast=True)}")
    attribution = comparison.attribution
    if not attribution.empty and (attribution["model"] == model).any():
        part = attribution[(attribution["model"] == model) & (attribution["maneuver"] == maneuver)]
        label, moved = _most_moving_option(part, "overturn", ours["overturn"], limit)
        every = _row(part, options_at_listing="every option", event="overturn")
        text += ("; set back to the listing's choice one at a time, "
                 + (f"`{label}` moves {model}'s overturn most (to {_rpm_cell(moved)} rpm)" if label else
                    f"no option moves {model}'s overturn by more than {SAME_RPM:g} rpm")
                 + f", and with every option at the listing's it {_threshold_phrase(every, 'overturns', limit)}")
        label, moved = _most_moving_option(part, "liftoff", ours["liftoff"], limit)
        text += (f"; lift-off ({_rpm_cell(ours['liftoff'])} vs {_rpm_cell(theirs['liftoff'])} rpm) "
                 + (f"moves most with `{label}` (to {_rpm_cell(moved)} rpm)" if label else
                    f"moves by at most {SAME_RPM:g} rpm with any one option"))
    else:
        text += f"; lift-off {_rpm_cell(ours['liftoff'])} vs {_rpm_cell(theirs['liftoff'])} rpm"
    return text + "."


def _threshold_phrase(row, verb, limit):
    rpm = _rpm(row)
    if np.isnan(rpm):
        return f"does not {verb.removesuffix('s')} up to {limit:.0f} rpm"
    return f"{verb} at {rpm:.0f} rpm" + (" (non-monotone)" if row["non_monotone"] else "")


def _run_phrase(run, model, contrast=False):
    """What one measured run did before it overturned, in words."""
    if np.isfinite(run["hub_below_ground_time_s"]):
        text = (f"the {model} model's {run['hub_below_ground_tire']} hub passes below the ground at "
                f"{run['hub_below_ground_time_s']:.2f} s")
        if np.isfinite(run["overturn_time_s"]):
            text += f", {run['overturn_time_s'] - run['hub_below_ground_time_s']:.2f} s before |roll| passes 90 deg"
        if run["normal_force_while_below_lbf"] < 0:
            text += (f", and its tire force then points down (to {run['normal_force_while_below_lbf']:.0f} lbf: "
                     f"below the ground the listing's contact normal reverses)")
    else:
        text = (f"{'in the' if contrast else 'the'} {model} {'run at that speed' if contrast else 'model'} no hub "
                f"comes closer than {run['lowest_hub_height_in']:.1f} in to the ground")
    if np.isfinite(run["hull_contact_time_s"]):
        text += f", the hull's {run['hull_contact_side']} touches the ground at {run['hull_contact_time_s']:.2f} s"
    if np.isfinite(run["overturn_time_s"]):
        if not np.isfinite(run["hub_below_ground_time_s"]):
            text += f" and it overturns at {run['overturn_time_s']:.2f} s"
    else:
        text += f" and its roll peaks at {run['max_abs_roll_deg']:.0f} deg ({run['status']}, no overturn)"
    return text


def _most_moving_option(part, event, ours, limit):
    """(label, envelope row) of the single option that, set back, moves ``event``'s threshold most
    (a search without the event counts at the search limit); (None, None) if none moves it by more
    than ``SAME_RPM``."""
    single = part[(part["options_at_listing"] != "every option") & (part["event"] == event)]
    if single.empty:
        return None, None
    base = _rpm(ours)
    speeds = single["critical_commanded_axle_speed_rpm"].astype(float).fillna(limit).to_numpy()
    moves = np.abs(speeds - (limit if np.isnan(base) else base))
    if not moves.max() > SAME_RPM:
        return None, None
    best = single.iloc[int(np.argmax(moves))]
    return best["options_at_listing"], best


def critical_speed_tables(envelope):
    """Markdown tables per model, maneuver and event: critical commanded axle speed (rpm), CG height x stiffness."""
    lines = []
    keys = ["model", "maneuver", "event"] if "model" in envelope else ["maneuver", "event"]
    for key, part in envelope.groupby(keys, sort=False):
        if CG not in part or STIFFNESS not in part:
            continue
        *model, maneuver, event = key
        table = part.pivot_table(index=CG, columns=STIFFNESS, values="critical_commanded_axle_speed_rpm",
                                 aggfunc="first", dropna=False)
        stiffnesses = list(table.columns)
        lines.append(f"### {''.join(f'{m} model, ' for m in model)}{maneuver}: critical axle speed of {event} "
                     f"[rpm]; rows CG height above axle [in], columns tire stiffness [lbf/in]; '-' none up to the "
                     f"search limit")
        lines.append("")
        lines.append("| CG [in] | " + " | ".join(f"k={k:g}" for k in stiffnesses) + " |")
        lines.append("|---|" + "---|" * len(stiffnesses))
        for cg, row in table.iterrows():
            lines.append(f"| {cg:g} | " + " | ".join(format_rpm(row[k]) for k in stiffnesses) + " |")
        lines.append("")
    return "\n".join(lines)


def summary_text(study, grid, fixed, throttle_range, tolerance, coarse_step, plans, models):
    """The summary's settings and results paragraph (Markdown), also printed to the terminal."""
    envelope = study.envelope
    n_configs = envelope.loc[envelope["model"] == models[0], "configuration_id"].nunique()
    axes = " x ".join(f"{len(values)} {name}" for name, values in grid.items())
    settled = {(p.settle_s, p.settle_throttle) for p in plans}
    settle = ", ".join(f"{d:g} s, throttle {'held' if t == 'hold' else 'zero'}" for d, t in sorted(settled))
    timings = study.timings_s
    lines = [
        "- models: " + ", ".join(f"{m} (integrator {resolve_integrator(m)})" for m in models)
        + "; every configuration is searched with each",
        f"- configurations per model: {n_configs} ({envelope['maneuver'].nunique()} maneuvers x {axes})"
        + (f", fixed {fixed}" if fixed else ""),
        "- maneuvers: " + ", ".join(f"{p.name} ({_duration_text(p)})" for p in plans),
        f"- settle phase: {settle}." + (f" {SETTLE_WHY}" if settled == {(DEFAULT_SETTLE_S, DEFAULT_SETTLE_THROTTLE)}
                                        else ""),
        f"- search: peak throttle {throttle_range[0]:g} to {throttle_range[1]:g}, coarse scan step "
        f"{coarse_step:g}, to +-{tolerance:g}; " + ", ".join(
            f"{m} {int((study.probes['model'] == m).sum())} rollouts in {study.rounds[m]} batches" for m in models)
        + f". Guarantee: no window of throttles showing the event wider than the step ({coarse_step:g} throttle, "
        f"{coarse_step * NO_LOAD_RPM:g} rpm) lies unseen below a reported threshold.",
    ]
    if any(HULL_TOP in variant(m).defaults() for m in models):
        raised = envelope[envelope[HULL_TOP].notna() & (envelope[HULL_TOP] < _HULLED[HULL_TOP])] \
            if HULL_TOP in envelope else envelope.iloc[0:0]
        heights = sorted(set(raised[CG])) if CG in raised else []
        lines.append("- hull: " + (f"top raised for CG heights {', '.join(f'{h:g}' for h in heights)} in "
                                   f"(to {', '.join(f'{v:g}' for v in sorted(set(raised[HULL_TOP]), reverse=True))} "
                                   f"in)" if heights else "the default's for every configuration")
                     + f" (`hull_top_z_in` in the tables). {HULL_RULE}")
    for model in models:
        part = envelope[envelope["model"] == model]
        counts = part.groupby(["event", "outcome"]).size()
        odd = part[part["non_monotone"]]
        interrupted = odd.groupby(["event", "interrupted_by"]).size()
        lines.append(f"- {model}: outcomes " + ", ".join(f"{event} {outcome} {n}" for (event, outcome), n
                                                          in counts.items())
                     + f"; non-monotone searches: {len(odd)}"
                     + (" (interrupted by: " + ", ".join(f"{event} by {by} {n}" for (event, by), n
                                                         in interrupted.items()) + ")" if len(odd) else ""))
    lines.append("- wall time: search " + ", ".join(f"{m} {timings['search_by_model_s'][m]:.1f} s" for m in models)
                 + (f", the models side by side {timings['comparison_s']:.1f} s" if study.comparison is not None
                    else "")
                 + f", tables and figures {timings['outputs_s']:.1f} s, total {timings['total_s']:.1f} s")
    near = _nearest_thesis_rows(envelope)
    if not near.empty:
        lines += ["", "Critical commanded axle speed [rpm] of the configuration nearest the thesis "
                      f"vehicle (CG {THESIS_CG_HEIGHT_ABOVE_AXLE_IN:g} in above axle, "
                      f"k = {THESIS_TIRE_STIFFNESS_LBF_PER_IN:g} lbf/in):", ""]
        lines.append("| model | maneuver | CG [in] | k [lbf/in] | lift-off | first tire | lateral accel [g] | "
                     "tip-up | overturn |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for (model, maneuver), part in near.groupby(["model", "maneuver"], sort=False):
            lift = _row(part, event="liftoff")
            if lift is None:
                continue
            accel = lift["lateral_accel_at_liftoff_g"]
            lines.append(f"| {model} | {maneuver} | {lift[CG]:g} | {lift[STIFFNESS]:g} | "
                         f"{format_rpm(lift['critical_commanded_axle_speed_rpm'])} | "
                         f"{lift['first_liftoff_tire'] or '-'} | "
                         f"{'-' if pd.isna(accel) else f'{float(accel):.3f}'} | "
                         f"{_rpm_cell(_row(part, event='tipup'))} | {_rpm_cell(_row(part, event='overturn'))} |")
    figures = sum(p.suffix == ".png" for p in study.files)
    lines += ["", "files: " + ", ".join(str(p.name) for p in study.files if p.suffix == ".parquet")
              + f", figures/ ({figures} PNG: one folder per model), summary.md, _study.json"]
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
              "| model | maneuver | CG [in] | k [lbf/in] | event | threshold [rpm] | transitions [rpm] | "
              "interrupted by |",
              "|---|---|---|---|---|---|---|---|"]
    for _, row in odd.iterrows():
        part = transitions[(transitions["configuration_id"] == row["configuration_id"])
                           & (transitions["event"] == row["event"])]
        text = "; ".join(f"{kind} {below:.1f}-{above:.1f}" for kind, below, above in
                         zip(part["kind"], part["axle_speed_below_rpm"], part["axle_speed_above_rpm"]))
        cg = f"{row[CG]:g}" if CG in row else "-"
        k = f"{row[STIFFNESS]:g}" if STIFFNESS in row else "-"
        model = row["model"] if "model" in row else "-"
        lines.append(f"| {model} | {row['maneuver']} | {cg} | {k} | {row['event']} | "
                     f"{format_rpm(row['critical_commanded_axle_speed_rpm'])} | {text} | {row['interrupted_by']} |")
    return "\n".join(lines)


def _nearest_thesis_rows(envelope):
    """Envelope rows of the configuration nearest the thesis vehicle, per model and maneuver."""
    if CG not in envelope or STIFFNESS not in envelope:
        return envelope.iloc[0:0]
    distance = (np.abs(envelope[CG] - THESIS_CG_HEIGHT_ABOVE_AXLE_IN)
                + np.abs(envelope[STIFFNESS] - THESIS_TIRE_STIFFNESS_LBF_PER_IN))
    keys = ["model", "maneuver"] if "model" in envelope else ["maneuver"]
    best = envelope.assign(_d=distance).sort_values("_d", kind="stable").groupby(keys, sort=False).head(1)
    ids = set(best["configuration_id"])
    return envelope[envelope["configuration_id"].isin(ids)]


def build_parser():
    parser = argparse.ArgumentParser(
        prog="python -m studies.rollover_envelope",
        description="Rollover envelope of the thesis's six-wheel skid-steer vehicle: for every "
                    "model x maneuver x CG height x tire stiffness, the smallest peak throttle (and commanded "
                    "axle speed = throttle x motor_no_load_speed_rpm, "
                    f"{thesis_defaults()['motor_no_load_speed_rpm']:g} rpm for the thesis vehicle) at which "
                    "a tire lifts off, a side tips up and the vehicle overturns, to +-0.001 throttle. Writes "
                    "envelope.parquet, probes.parquet, transitions.parquet, attribution.parquet, "
                    "figures/<model>/*.png and summary.md (the models side by side) into --out. The default "
                    "grid (3 maneuvers x 11 CG heights x 7 stiffnesses = 231 configurations per model) takes "
                    "about a minute on 2 cores with the kernels compiled (--quick: about 20 s). Units: inch, "
                    "lbm, lbf, second.",
        epilog="examples:\n"
               "  python -m studies.rollover_envelope --out results/envelope\n"
               "  python -m studies.rollover_envelope --out results/physical --models physical\n"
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
    parser.add_argument("--models", default=",".join(DEFAULT_MODELS), metavar="LIST",
                        help=f"comma list of model variants, of {', '.join(VARIANTS)}, each run with its "
                             f"default integrator (default: {','.join(DEFAULT_MODELS)})")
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
        models = check_models([m.strip() for m in args.models.split(",") if m.strip()], "--models")
        maneuvers = [resolve_maneuver(m.strip()) for m in args.maneuvers.split(",") if m.strip()]
        sweeps = {}
        for item in args.sweep:
            name, values = parse_assignment(item, "--sweep", models)
            sweeps[name] = parse_values(values, f"--sweep {name}")
        fixed = {}
        for item in args.set:
            name, value = parse_assignment(item, "--set", models)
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
                  settle_throttle=args.settle_throttle, models=models)
    except (ValueError, FileNotFoundError) as err:
        print(f"rollover_envelope: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
