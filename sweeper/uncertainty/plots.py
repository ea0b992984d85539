"""Figures of an uncertainty study: CDF with its band, Sobol' bars with CI whiskers, scatter."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .responses import response_named  # noqa: E402

EVENT_COLOURS = {"liftoff": "tab:blue", "overturn": "tab:red", "pitchover": "tab:green", "tipup": "tab:orange",
                 "y": "tab:blue"}


def study_figures(folder, spec, frame, analysis):
    """Write the figures of one analysis into ``folder``; return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    if "cdf" in analysis.tables:
        paths.append(cdf_figure(analysis.tables["cdf"], spec.speeds_rpm, spec.confidence,
                                folder / "critical_speed_cdf.png"))
    if "sobol" in analysis.tables and not analysis.tables["sobol"].empty:
        paths.append(sobol_bars(analysis.tables["sobol"], spec.confidence, folder / "sobol_indices.png"))
        paths.append(scatter_most_influential(spec, frame, analysis.tables["sobol"],
                                              folder / "critical_speed_vs_most_influential.png"))
    if "morris" in analysis.tables and not analysis.tables["morris"].empty:
        paths.append(morris_figure(analysis.tables["morris"], folder / "morris_screening.png"))
        paths.append(scatter_most_influential(spec, frame, analysis.tables["morris"],
                                              folder / "critical_speed_vs_most_influential.png"))
    return paths


def cdf_figure(cdf, speeds_rpm, confidence, path):
    """P(event at or below v) against v, one panel per maneuver, with pointwise CI and DKW band."""
    maneuvers = list(dict.fromkeys(cdf["maneuver"]))
    fig, axes = plt.subplots(1, len(maneuvers), figsize=(6.4 * len(maneuvers), 4.6), squeeze=False)
    for ax, maneuver in zip(axes[0], maneuvers):
        for event, rows in cdf[cdf["maneuver"] == maneuver].groupby("event", sort=False):
            colour = EVENT_COLOURS.get(event, None)
            n = int(rows["n_samples"].iloc[0])
            ax.step(rows["speed_rpm"], rows["probability"], where="post", color=colour, lw=1.8,
                    label=f"{event} ({n} samples)")
            ax.fill_between(rows["speed_rpm"], rows["ci_low"], rows["ci_high"], step="post", color=colour,
                            alpha=0.25, lw=0, label=f"{event}: {confidence:.0%} pointwise (Clopper-Pearson)")
            ax.step(rows["speed_rpm"], rows["band_low"], where="post", color=colour, lw=0.8, ls="--")
            ax.step(rows["speed_rpm"], rows["band_high"], where="post", color=colour, lw=0.8, ls="--",
                    label=f"{event}: {confidence:.0%} simultaneous (DKW)")
        for speed in speeds_rpm:
            ax.axvline(speed, color="0.3", lw=0.9, ls=":")
            ax.annotate(f"{speed:g} rpm", (speed, 1.0), textcoords="offset points", xytext=(3, -12),
                        fontsize=8, color="0.3")
        rows = cdf[cdf["maneuver"] == maneuver]
        rising = rows.loc[rows["probability"] > 0, "speed_rpm"]
        if not rising.empty:  # start a little below the first event: below it the curve is flat at 0
            low, high = rows["speed_rpm"].min(), rows["speed_rpm"].max()
            ax.set_xlim(max(low, rising.min() - 0.1 * (high - rising.min())), high)
        ax.set_xlabel("commanded axle speed v, rpm")
        ax.set_ylabel("P(event at or below v)")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"{maneuver}: critical-speed distribution" if maneuver else "distribution")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def sobol_bars(sobol, confidence, path):
    """First-order and total Sobol' indices with bootstrap CI whiskers, one panel per output."""
    groups = [(key, rows) for key, rows in sobol.groupby(["maneuver", "event", "output"], sort=False)
              if np.isfinite(rows[["S1", "ST"]].to_numpy()).any()]
    fig, axes = plt.subplots(len(groups), 1, figsize=(8.5, 2.6 + 0.28 * sobol["parameter"].nunique()
                                                        * len(groups)), squeeze=False)
    for ax, ((maneuver, event, output), rows) in zip(axes[:, 0], groups):
        rows = rows.sort_values("ST")
        y = np.arange(len(rows))
        ax.barh(y + 0.2, rows["ST"], 0.38, xerr=rows["ST_conf"], color="tab:orange", capsize=3,
                label="total ST")
        ax.barh(y - 0.2, rows["S1"], 0.38, xerr=rows["S1_conf"], color="tab:blue", capsize=3,
                label="first order S1")
        ax.set_yticks(y, rows["parameter"], fontsize=8)
        ax.axvline(0, color="k", lw=0.6)
        ax.set_xlabel(f"Sobol' index (whiskers: {confidence:.0%} bootstrap CI)")
        ax.set_title(f"{maneuver} {event}: {output}".strip(), fontsize=10)
        ax.grid(axis="x", alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def morris_figure(morris, path):
    """Morris mu* against sigma, one panel per output."""
    groups = list(morris.groupby(["maneuver", "event", "output"], sort=False))
    fig, axes = plt.subplots(1, len(groups), figsize=(5.5 * len(groups), 4.4), squeeze=False)
    for ax, ((maneuver, event, output), rows) in zip(axes[0], groups):
        ax.errorbar(rows["mu_star"], rows["sigma"], xerr=rows["mu_star_conf"], fmt="o", capsize=3)
        for _, row in rows.iterrows():
            ax.annotate(row["parameter"], (row["mu_star"], row["sigma"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
        ax.set_xlabel("mu* (mean |elementary effect|)")
        ax.set_ylabel("sigma")
        ax.set_title(f"{maneuver} {event}: {output}".strip(), fontsize=10)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def scatter_most_influential(spec, frame, indices, path):
    """Each quantity's value against its most influential parameter; censored samples marked."""
    key = "ST" if "ST" in indices else "mu_star"
    main = indices[indices["output"].isin(["censored_speed_rpm", "y"])]
    quantities = response_named(spec.response).quantities(spec, frame)
    panels = []
    for q in quantities:
        rows = main[(main["maneuver"] == q.maneuver) & (main["event"] == q.event)]
        if not rows.empty:
            panels.append((q, rows.loc[rows[key].idxmax()]))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.6 * len(panels), 4.4), squeeze=False)
    for ax, (q, top) in zip(axes[0], panels):
        subset = frame if not q.maneuver else frame[frame["maneuver"] == q.maneuver]
        x = subset.sort_values("sample_id")[top["parameter"]].to_numpy(dtype=float)
        y = q.censored()
        found = q.outcome == "found"
        colour = EVENT_COLOURS.get(q.event, "tab:blue")
        ax.scatter(x[found], y[found], s=5, alpha=0.4, color=colour, lw=0, label=f"event found ({found.sum()})")
        if (~found).any():
            ax.scatter(x[~found], y[~found], s=9, marker="^", color="0.35", lw=0,
                       label=f"censored at the search limit ({(~found).sum()})")
        ax.set_xlabel(top["parameter"])
        ax.set_ylabel(f"critical commanded axle speed, {q.unit}" if q.unit == "rpm" else q.event)
        ax.set_title(f"{q.label}: most influential ({key} = {top[key]:.2f})", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
