"""Analyses of a study's samples: Monte Carlo probabilities, Sobol' indices, Morris screening.

Monte Carlo (method ``monte_carlo``), per maneuver and event:

- ``distribution``: how many samples found the event, found none in the searched range
  (``no_event``) or had it at the lowest probe (``below_range``); quantiles of the
  critical commanded axle speed over the samples that found it;
- ``cdf``: P(event at or below v), the fraction of samples whose critical speed is
  <= v, over a grid of speeds v, with a pointwise Clopper-Pearson interval
  (``ci_low``, ``ci_high``) and the Dvoretzky-Kiefer-Wolfowitz band, simultaneous over
  all v (``band_low``, ``band_high``; Massart's constant), at level ``confidence``;
- ``probabilities``: the same at the speeds the spec names.

A sample with no event in range counts as "not at or below v", one below the range as
"at or below v": exact for every v between the highest bottom and the lowest top of
the searched ranges (they move with ``motor_no_load_speed_rpm``), which is where the
curve is given; a named speed outside it gets a null probability. A critical speed is
known to +- the search tolerance (``critical_throttle_tolerance`` x no-load speed, 0.5
rpm for the thesis vehicle), which the probabilities do not widen for.

Sobol' (method ``sobol``) and Morris (``morris``), by SALib
(``SALib.analyze.sobol.analyze``, ``SALib.analyze.morris.analyze``; no estimator is
written here), of two outputs per maneuver and event:

- ``censored_speed_rpm``: the critical speed, a sample with no event in range entering
  at the top of the range it searched (its critical speed is at least that) and one
  below the range at its bottom. Censoring compresses the upper tail, so with many
  censored samples the indices describe the censored speed, not the unknown one:
  ``n_censored`` says how many there were.
- ``event_indicator``: 1 if the event occurred within the searched range, else 0
  (analysed only when each value occurs in at least ``MIN_INDICATOR_CLASS`` samples):
  which parameters decide whether the vehicle lifts a tire at all before the top of
  the range.

Sobol' indices are SALib's first-order (``S1``) and total (``ST``) estimators
(Saltelli 2010, Jansen 1999), with ``S1_conf`` and ``ST_conf`` the half-widths of
SALib's bootstrap confidence intervals (``bootstrap`` resamples, level
``confidence``): ``S1 +- S1_conf``. Morris: ``mu_star`` (mean |elementary effect|,
Campolongo et al. 2007), ``mu``, ``sigma``, ``mu_star_conf`` (bootstrap), in the
output's unit per move of Delta = levels / (2 (levels - 1)) of the quantile grid.
Both take the parameters as independent (the spec refuses a correlation for them).
"""

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import stats

from ..sweeps.provenance import markdown_header, provenance, write_parquet
from .responses import response_named
from .sampling import salib_problem
from .storage import load_samples

CDF_POINTS = 401
MIN_INDICATOR_CLASS = 10
"""The event indicator is analysed only when at least this many samples have each value."""
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


@dataclass
class Analysis:
    """The tables of an analysis (name -> DataFrame) and its summary lines (Markdown)."""

    tables: dict = field(default_factory=dict)
    summary: list = field(default_factory=list)


def analyse(spec, frame, design):
    """Analyse a study's samples (``frame``, one row per sample and maneuver) by its method."""
    quantities = response_named(spec.response).quantities(spec, frame)
    if spec.method == "monte_carlo":
        return monte_carlo(spec, quantities)
    if spec.method == "sobol":
        return sobol_indices(spec, quantities)
    return morris_screening(spec, quantities, design)


def analyse_folder(out, spec, design, figures=True, record=None):
    """Analyse the samples in the study folder ``out``; write the tables, summary.md and figures.

    Every table carries the provenance ``record`` in its Parquet footer
    (``sweeper.sweeps.provenance``; default: ``study_provenance(spec, metadata)``, made by
    ``sweeper uncertainty``) and summary.md starts with it.
    """
    frame, metadata = load_samples(out)
    record = record or study_provenance(spec, metadata)
    result = analyse(spec, frame, design)
    for name, table in result.tables.items():
        write_parquet(table, out / f"{name}.parquet", record)
    lines = [f"# Uncertainty study `{spec.name}`", "", *markdown_header(record), "",
             *describe_spec(spec, metadata), "", *result.summary]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    if figures:
        from .plots import study_figures

        study_figures(out / "figures", spec, frame, result)
    return result


def study_provenance(spec, metadata, made_by="sweeper uncertainty"):
    """The provenance record of a study's analysis outputs (the full spec is in ``_uncertainty.json``)."""
    arguments = {"name": spec.name, "method": spec.method, "samples": spec.samples, "seed": spec.seed,
                 "n_samples": metadata["n_samples"], "spec_hash": metadata["spec_hash"]}
    return provenance(made_by, arguments, model=metadata["model_variant"], integrator=metadata["integrator"],
                      dt_s=spec.dt_s, overturn_roll_deg=spec.overturn_roll_deg)


def describe_spec(spec, metadata=None):
    """Markdown lines: the method, the samples, the uncertain parameters and their reasons."""
    kind = "samples" if spec.method == "monte_carlo" else "base samples"
    rows = f" ({metadata['n_samples']} design rows)" if metadata else ""
    lines = [f"Method `{spec.method}`, {spec.samples} {kind}{rows}, seed {spec.seed}; "
             f"maneuvers {', '.join(p.name for p in spec.maneuvers)}; events {', '.join(spec.events)}."]
    if spec.response == "critical_speed":
        low, high = spec.throttle_range
        lines.append(f"Search: peak throttle {low:g} to {high:g}, coarse step {spec.coarse_step:g}, "
                     f"tolerance {spec.tolerance:g} (commanded axle speed = throttle x motor_no_load_speed_rpm).")
    lines += ["", "| parameter | distribution | reason |", "|---|---|---|"]
    lines += [f"| `{name}` | {d.describe()} | {d.reason or '-'} |" for name, d in spec.parameters]
    if spec.fixed:
        lines += ["", "Fixed: " + ", ".join(f"`{k}` = {v:g}" for k, v in spec.fixed.items()) + "."]
    if spec.correlation is not None:
        names, matrix = spec.correlation
        pairs = [f"`{names[i]}`-`{names[j]}` {matrix[i][j]:g}" for i in range(len(names))
                 for j in range(i + 1, len(names)) if matrix[i][j]]
        lines += ["", "Spearman rank correlations (Gaussian copula): " + ", ".join(pairs) + "."]
    return lines


def clopper_pearson(k, n, confidence):
    """Exact binomial interval of k events in n samples, at level ``confidence`` (arrays)."""
    k = np.asarray(k, dtype=float)
    alpha = 1.0 - confidence
    low = np.where(k > 0, stats.beta.ppf(alpha / 2, k, n - k + 1), 0.0)
    high = np.where(k < n, stats.beta.ppf(1 - alpha / 2, k + 1, n - k), 1.0)
    return low, high


def dkw_half_width(n, confidence):
    """Half-width of the Dvoretzky-Kiefer-Wolfowitz band, simultaneous over the whole CDF."""
    return float(np.sqrt(np.log(2.0 / (1.0 - confidence)) / (2.0 * n)))


def events_at_or_below(quantity, speeds):
    """Per speed, how many samples have the event at or below it (see the module docstring)."""
    below = quantity.outcome == "below_range"
    found = quantity.outcome == "found"
    values = np.sort(quantity.value[found])
    return np.searchsorted(values, np.asarray(speeds, dtype=float), side="right") + int(below.sum())


def valid_speed_range(quantity):
    """Speeds where P(event <= v) is exact: the highest range bottom to the lowest range top."""
    finite = quantity.value[np.isfinite(quantity.value)]
    low = np.nanmax(quantity.low_limit) if np.isfinite(quantity.low_limit).any() else finite.min()
    high = np.nanmin(quantity.high_limit) if np.isfinite(quantity.high_limit).any() else finite.max()
    return float(low), float(high)


def monte_carlo(spec, quantities):
    result = Analysis()
    distribution, cdf, probabilities = [], [], []
    for q in quantities:
        n = q.n
        found = q.value[q.outcome == "found"]
        row = {"maneuver": q.maneuver, "event": q.event, "n_samples": n, "n_found": int(found.size),
               "n_no_event": int((q.outcome == "no_event").sum()),
               "n_below_range": int((q.outcome == "below_range").sum())}
        k_in_range = n - row["n_no_event"]
        row["p_event_in_range"] = k_in_range / n
        row["p_event_in_range_ci_low"], row["p_event_in_range_ci_high"] = (
            float(v) for v in clopper_pearson(k_in_range, n, spec.confidence))
        row["mean_rpm"] = float(found.mean()) if found.size else np.nan
        row["sd_rpm"] = float(found.std(ddof=1)) if found.size > 1 else np.nan
        for p in QUANTILES:
            row[f"q{round(p * 100):02d}_rpm"] = float(np.quantile(found, p)) if found.size else np.nan
        distribution.append(row)

        low, high = valid_speed_range(q)
        grid = np.linspace(low, high, CDF_POINTS)
        k = events_at_or_below(q, grid)
        ci_low, ci_high = clopper_pearson(k, n, spec.confidence)
        half = dkw_half_width(n, spec.confidence)
        cdf.append(pd.DataFrame({
            "maneuver": q.maneuver, "event": q.event, "speed_rpm": grid, "n_events": k, "n_samples": n,
            "probability": k / n, "ci_low": ci_low, "ci_high": ci_high,
            "band_low": np.clip(k / n - half, 0, 1), "band_high": np.clip(k / n + half, 0, 1)}))
        for speed in spec.speeds_rpm:
            valid = low <= speed <= high
            k_v = int(events_at_or_below(q, [speed])[0])
            lo, hi = clopper_pearson(k_v, n, spec.confidence)
            probabilities.append({
                "maneuver": q.maneuver, "event": q.event, "speed_rpm": speed, "n_samples": n,
                "n_events": k_v if valid else None, "probability": k_v / n if valid else np.nan,
                "ci_low": float(lo) if valid else np.nan, "ci_high": float(hi) if valid else np.nan,
                "confidence": spec.confidence})
            if valid:
                result.summary.append(
                    f"- P({_event_words(q.event)} at <= {speed:g} rpm in the {q.maneuver}) = {k_v / n:.3f} "
                    f"[{float(lo):.3f}, {float(hi):.3f}] ({spec.confidence:.0%} Clopper-Pearson; "
                    f"{k_v} of {n} samples)")
            else:
                result.summary.append(
                    f"- P({_event_words(q.event)} at <= {speed:g} rpm in the {q.maneuver}): outside the "
                    f"speeds every sample searched ({low:.0f}-{high:.0f} rpm), not given")
    result.tables["distribution"] = pd.DataFrame(distribution)
    result.tables["cdf"] = pd.concat(cdf, ignore_index=True)
    probability_columns = ["maneuver", "event", "speed_rpm", "n_samples", "n_events", "probability", "ci_low",
                           "ci_high", "confidence"]
    result.tables["probabilities"] = pd.DataFrame(probabilities, columns=probability_columns).astype(
        {"n_events": "Int64"})
    result.summary += ["", "| maneuver | event | found | no event in range | below range | median rpm | "
                       "5-95 % rpm |", "|---|---|---|---|---|---|---|"]
    for row in distribution:
        result.summary.append(
            f"| {row['maneuver']} | {row['event']} | {row['n_found']} | {row['n_no_event']} | "
            f"{row['n_below_range']} | {_rpm(row['q50_rpm'])} | {_rpm(row['q05_rpm'])}-{_rpm(row['q95_rpm'])} |")
    return result


def outputs(quantity):
    """(output name, values) analysed by Sobol' and Morris for one quantity (module docstring)."""
    found = [("censored_speed_rpm", quantity.censored())] if quantity.event != "y" else [("y", quantity.value)]
    indicator = quantity.indicator()
    if quantity.event != "y" and min(indicator.sum(), (1 - indicator).sum()) >= MIN_INDICATOR_CLASS:
        found.append(("event_indicator", indicator))
    return found


def sobol_indices(spec, quantities):
    from SALib.analyze import sobol

    result = Analysis()
    problem = salib_problem(spec.parameter_names)
    rows, second = [], []
    for q in quantities:
        n_censored = int((q.outcome != "found").sum())
        for output, values in outputs(q):
            if not np.all(np.isfinite(values)) or np.ptp(values) == 0:
                continue
            indices = sobol.analyze(problem, values, calc_second_order=spec.second_order,
                                    num_resamples=spec.bootstrap, conf_level=spec.confidence,
                                    print_to_console=False, seed=spec.seed)
            for j, name in enumerate(spec.parameter_names):
                rows.append({"maneuver": q.maneuver, "event": q.event, "output": output, "parameter": name,
                             "S1": indices["S1"][j], "S1_conf": indices["S1_conf"][j], "ST": indices["ST"][j],
                             "ST_conf": indices["ST_conf"][j], "n_design_rows": q.n, "n_censored": n_censored,
                             "confidence": spec.confidence})
            if spec.second_order:
                for i, a in enumerate(spec.parameter_names):
                    for j in range(i + 1, len(spec.parameter_names)):
                        second.append({"maneuver": q.maneuver, "event": q.event, "output": output,
                                       "parameter_a": a, "parameter_b": spec.parameter_names[j],
                                       "S2": indices["S2"][i, j], "S2_conf": indices["S2_conf"][i, j]})
    table = pd.DataFrame(rows)
    result.tables["sobol"] = table
    if second:
        result.tables["sobol_second_order"] = pd.DataFrame(second)
    result.summary += sobol_summary(table, spec.confidence)
    return result


def most_influential(table, maneuver, event, output):
    """The row of the parameter with the largest total index (Sobol') or mu_star (Morris)."""
    rows = table[(table["maneuver"] == maneuver) & (table["event"] == event) & (table["output"] == output)]
    if rows.empty:
        return None
    key = "ST" if "ST" in rows else "mu_star"
    return rows.loc[rows[key].idxmax()]


def sobol_summary(table, confidence):
    lines = []
    if table.empty:
        return ["No Sobol' indices: every output was constant."]
    for (maneuver, event, output), rows in table.groupby(["maneuver", "event", "output"], sort=False):
        top = most_influential(table, maneuver, event, output)
        label = f"{maneuver} {event}".strip()
        lines += ["", f"### {label}, {output} ({int(rows['n_censored'].iloc[0])} of "
                      f"{int(rows['n_design_rows'].iloc[0])} design rows censored)", "",
                  f"Most influential: `{top['parameter']}` (total index {top['ST']:.3f} +- {top['ST_conf']:.3f}, "
                  f"first order {top['S1']:.3f} +- {top['S1_conf']:.3f}; {confidence:.0%} bootstrap).", "",
                  "| parameter | S1 | ST |", "|---|---|---|"]
        for _, row in rows.sort_values("ST", ascending=False).iterrows():
            lines.append(f"| `{row['parameter']}` | {row['S1']:.3f} +- {row['S1_conf']:.3f} | "
                         f"{row['ST']:.3f} +- {row['ST_conf']:.3f} |")
    return lines


def morris_screening(spec, quantities, design):
    from SALib.analyze import morris

    result = Analysis()
    problem = salib_problem(spec.parameter_names)
    rows = []
    for q in quantities:
        for output, values in outputs(q):
            if not np.all(np.isfinite(values)) or np.ptp(values) == 0:
                continue
            effects = morris.analyze(problem, design.unit, values, num_resamples=spec.bootstrap,
                                     conf_level=spec.confidence, print_to_console=False,
                                     num_levels=spec.levels, seed=spec.seed)
            for j, name in enumerate(spec.parameter_names):
                rows.append({"maneuver": q.maneuver, "event": q.event, "output": output, "parameter": name,
                             "mu": effects["mu"][j], "mu_star": effects["mu_star"][j],
                             "sigma": effects["sigma"][j], "mu_star_conf": effects["mu_star_conf"][j],
                             "n_design_rows": q.n, "n_censored": int((q.outcome != "found").sum())})
    table = pd.DataFrame(rows)
    result.tables["morris"] = table
    for (maneuver, event, output), group in table.groupby(["maneuver", "event", "output"], sort=False):
        top = group.loc[group["mu_star"].idxmax()]
        result.summary += ["", f"### {maneuver} {event}, {output}", "",
                           f"Most influential (Morris mu*): `{top['parameter']}` ({top['mu_star']:.3g} +- "
                           f"{top['mu_star_conf']:.3g}).", "", "| parameter | mu* | mu | sigma |", "|---|---|---|---|"]
        for _, row in group.sort_values("mu_star", ascending=False).iterrows():
            result.summary.append(f"| `{row['parameter']}` | {row['mu_star']:.3g} +- {row['mu_star_conf']:.3g} | "
                                  f"{row['mu']:.3g} | {row['sigma']:.3g} |")
    return result


def _event_words(event):
    return {"liftoff": "lift-off", "overturn": "overturn", "pitchover": "pitch-over",
            "tipup": "tip-up"}.get(event, event)


def _rpm(value):
    return "-" if value is None or not np.isfinite(value) else f"{value:.0f}"
