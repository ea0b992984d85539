"""Figures of envelopes and rollouts, drawn with matplotlib's Agg renderer straight to files.

Every function takes tables this package produces (``SearchResult.envelope``,
``sweeper.trajectory`` histories) and a path, writes one PNG and returns the path.
Figures are built as ``matplotlib.figure.Figure`` objects, not through pyplot, so
nothing here touches the interactive backend or global figure state.
"""

from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from kernels.layout import TIRES

EVENT_TITLES = {"liftoff": "first tire lift-off", "overturn": "overturn"}
RPM_COLUMN = "critical_commanded_axle_speed_rpm"
_RAD_S_TO_RPM = 60.0 / (2.0 * np.pi)


def _floats(series):
    """A column as float64 with NaN for nulls (nullable Float64 columns included)."""
    return series.astype("Float64").to_numpy(dtype=float, na_value=np.nan)


def _save(fig, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def _search_limit_rpm(envelope):
    return float(envelope["search_limit_axle_speed_rpm"].max())


REFERENCE_STYLE = dict(marker="*", ms=15, mfc="none", mec="deepskyblue", mew=1.8, ls="none", zorder=6)
SAFE_STYLE = dict(marker="^", ms=8, mfc="white", mec="forestgreen", mew=2.0, ls="none", zorder=6)
OVERTURNED_STYLE = dict(marker="X", ms=9, mfc="crimson", mec="black", mew=0.6, ls="none", zorder=6)


def _title(model, maneuver, duration, facet):
    parts = [f"{model} model" if model else "", maneuver, f"({duration})" if duration else "", facet]
    return " ".join(part for part in parts if part)


def critical_speed_vs_parameter(envelope, path, x="cg_height_above_axle_in",
                                line="tire_stiffness_lbf_per_in", x_label="CG height above axle [in]",
                                line_label="k = {:g} lbf/in", reference=None, statements=None,
                                durations=None, model="", facet=""):
    """Critical commanded axle speed (rpm) against ``x``, one line per value of ``line``.

    One panel per (event, maneuver): rows are the events, columns the maneuvers.
    Configurations without the event in the searched range leave a gap; hollow
    markers flag non-monotone searches (the first transition is drawn).

    ``reference``: {x, line, label} of a configuration to mark (a star on its point),
    e.g. the thesis vehicle. ``statements``: {maneuver: {"safe_rpm", "overturned_rpm"}},
    stated axle speeds drawn at the reference's ``x``. ``durations``: {maneuver: text}
    for the panel titles; ``model`` and ``facet`` go into the figure's title.
    """
    maneuvers = list(dict.fromkeys(envelope["maneuver"]))
    events = list(dict.fromkeys(envelope["event"]))
    line_values = sorted(envelope[line].unique())
    colors = colormaps["viridis"](np.linspace(0.0, 0.9, len(line_values)))
    durations = durations or {}
    statements = statements or {}
    fig = Figure(figsize=(4.4 * len(maneuvers), 3.4 * len(events) + 1.4), layout="constrained")
    axes = fig.subplots(len(events), len(maneuvers), squeeze=False, sharex=True, sharey=True)
    limit = _search_limit_rpm(envelope)
    marked = set()
    for row, event in enumerate(events):
        for col, maneuver in enumerate(maneuvers):
            ax = axes[row, col]
            part = envelope[(envelope["event"] == event) & (envelope["maneuver"] == maneuver)]
            for value, color in zip(line_values, colors):
                sub = part[part[line] == value].sort_values(x)
                xs = sub[x].to_numpy(float)
                rpm = _floats(sub[RPM_COLUMN])
                ax.plot(xs, rpm, "-o", color=color, ms=3.5, lw=1.4, label=line_label.format(value))
                odd = sub["non_monotone"].to_numpy(bool) & np.isfinite(rpm)
                if odd.any():
                    ax.plot(xs[odd], rpm[odd], "o", mfc="white", mec="crimson", ms=7, mew=1.4)
            if reference is not None:
                at = part[(part[x] == reference["x"]) & (part[line] == reference["line"])]
                rpm = _floats(at[RPM_COLUMN])
                if rpm.size and np.isfinite(rpm[0]):
                    ax.plot([reference["x"]], [rpm[0]], **REFERENCE_STYLE)
                    marked.add("reference")
                stated = statements.get(maneuver)
                if stated:
                    ax.plot([reference["x"]], [stated["safe_rpm"]], **SAFE_STYLE)
                    ax.plot([reference["x"]], [stated["overturned_rpm"]], **OVERTURNED_STYLE)
                    marked.add("statements")
            ax.axhline(limit, color="0.5", ls=":", lw=1)
            ax.set_title(f"{maneuver}: {EVENT_TITLES.get(event, event)}", fontsize=10)
            ax.grid(alpha=0.3)
            if row == len(events) - 1:
                ax.set_xlabel(x_label)
            if col == 0:
                ax.set_ylabel("critical axle speed [rpm]\n(commanded)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    handles.append(axes[0, 0].plot([], [], "o", mfc="white", mec="crimson", ms=7, mew=1.4)[0])
    labels.append("non-monotone in throttle")
    handles.append(axes[0, 0].plot([], [], ":", color="0.5")[0])
    labels.append(f"search limit {limit:.0f} rpm (gap: no event below it)")
    if "reference" in marked:
        handles.append(axes[0, 0].plot([], [], **REFERENCE_STYLE)[0])
        labels.append(reference["label"])
    if "statements" in marked:
        handles.append(axes[0, 0].plot([], [], **SAFE_STYLE)[0])
        labels.append("thesis (listing's plan): safe, no lift-off, at this speed")
        handles.append(axes[0, 0].plot([], [], **OVERTURNED_STYLE)[0])
        labels.append("thesis (listing's plan): overturned at this speed")
    fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4), fontsize=8)
    plans = "; ".join(f"{m}: {durations[m]}" for m in maneuvers if m in durations)
    fig.suptitle(_title(model, "critical commanded axle speed", "", facet)
                 + (f"\n{plans}" if plans else ""), fontsize=10)
    return _save(fig, path)


UNSAFE_CMAP = "YlOrRd_r"
"""Heatmap colours: dark red at the lowest critical speed (the least safe), pale yellow at the highest."""


def critical_speed_heatmap(envelope, maneuver, path, x="cg_height_above_axle_in",
                           y="tire_stiffness_lbf_per_in", x_label="CG height above axle [in]",
                           y_label="tire stiffness [lbf/in]\n(categorical: the values swept, not to scale)",
                           rpm_range=None, reference=None, statements=None, duration="", model="", facet=""):
    """Heatmap of the critical commanded axle speed (rpm) over ``x`` and ``y``, one panel per event.

    Grey hatched cells: no event in the searched throttle range. Cell text: rpm,
    with "*" for a non-monotone search. ``rpm_range`` (low, high) fixes the colour
    scale (give every maneuver's heatmap the same one); default: this maneuver's.
    ``reference``: {x, y, label} of a cell to outline (the thesis vehicle).
    ``statements``: {"safe_rpm", "overturned_rpm"} drawn on the colour bar.
    """
    part = envelope[envelope["maneuver"] == maneuver]
    events = list(dict.fromkeys(part["event"]))
    xs = sorted(part[x].unique())
    ys = sorted(part[y].unique())
    if rpm_range is None:
        rpm_all = _floats(part[RPM_COLUMN])
        rpm_range = (np.nanmin(rpm_all), np.nanmax(rpm_all)) if np.isfinite(rpm_all).any() else (0, 1)
    vmin, vmax = rpm_range
    fig = Figure(figsize=(max(0.62 * len(xs), 3.6) * len(events) + 2.4, max(0.6 * len(ys), 2.4) + 2.2),
                 layout="constrained")
    axes = fig.subplots(1, len(events), squeeze=False)[0]
    cmap = colormaps[UNSAFE_CMAP].with_extremes(bad="0.85")
    image = None
    for ax, event in zip(axes, events):
        grid = np.full((len(ys), len(xs)), np.nan)
        odd = np.zeros_like(grid, dtype=bool)
        sub = part[part["event"] == event]
        for (_, rec), rpm in zip(sub.iterrows(), _floats(sub[RPM_COLUMN])):
            i, j = ys.index(rec[y]), xs.index(rec[x])
            grid[i, j] = rpm
            odd[i, j] = bool(rec["non_monotone"])
        image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap=cmap,
                          vmin=vmin, vmax=vmax)
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(grid[i, j]):
                    shade = (grid[i, j] - vmin) / max(vmax - vmin, 1e-9)
                    ax.text(j, i, f"{grid[i, j]:.0f}{'*' if odd[i, j] else ''}", ha="center",
                            va="center", fontsize=6.5, color="white" if shade < 0.4 else "black")
                else:
                    ax.add_patch(_hatched_cell(j, i))
        if reference is not None and reference["x"] in xs and reference["y"] in ys:
            from matplotlib.patches import Rectangle
            ax.add_patch(Rectangle((xs.index(reference["x"]) - 0.5, ys.index(reference["y"]) - 0.5), 1, 1,
                                   facecolor="none", edgecolor="deepskyblue", lw=2.4, zorder=5))
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=8)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=8)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label, fontsize=9)
        ax.set_title(EVENT_TITLES.get(event, event), fontsize=10)
    bar = fig.colorbar(image, ax=list(axes), shrink=0.95, extend="neither")
    bar.set_label("critical commanded axle speed [rpm]\nlow end (dark red): unsafe, the event comes at a "
                  "lower speed", fontsize=8)
    bar.ax.text(0.5, -0.02, "unsafe", transform=bar.ax.transAxes, ha="center", va="top", fontsize=8,
                color="darkred", weight="bold")
    bar.ax.text(0.5, 1.02, "safer", transform=bar.ax.transAxes, ha="center", va="bottom", fontsize=8)
    notes = [f"hatched: no event up to {_search_limit_rpm(part):.0f} rpm; *: non-monotone in throttle"]
    if reference is not None:
        notes.append(f"outlined: {reference['label']}")
    if statements:
        for key, color, text in (("safe_rpm", "forestgreen", "thesis safe"),
                                 ("overturned_rpm", "crimson", "thesis overturned")):
            rpm = statements[key]
            if vmin <= rpm <= vmax:
                bar.ax.axhline(rpm, color=color, lw=2.2)
                bar.ax.text(-0.15, rpm, f"{text} {rpm:.0f}", transform=bar.ax.get_yaxis_transform(),
                            ha="right", va="center", fontsize=7, color=color, weight="bold")
        notes.append(f"thesis (CG 10 in, k = 10): safe at {statements['safe_rpm']:.0f} rpm, overturned at "
                     f"{statements['overturned_rpm']:.0f} rpm (lines on the colour bar)")
    fig.suptitle(_title(model, maneuver, duration, facet) + ": commanded axle speed at the threshold\n"
                 + "; ".join(notes), fontsize=9)
    return _save(fig, path)


def _hatched_cell(j, i):
    from matplotlib.patches import Rectangle
    return Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="none", edgecolor="0.6", hatch="///", lw=0)


RUN_COLORS = ("tab:blue", "tab:orange", "tab:red", "tab:green", "tab:purple")
RUN_STYLES = (dict(ls="-", lw=2.4), dict(ls="--", lw=1.4), dict(ls="-", lw=1.4), dict(ls="-.", lw=1.4),
              dict(ls=":", lw=1.6))
"""Line styles of successive runs: the first wide and solid so a near-identical second run, dashed, shows on it."""


def _label(history, label):
    return label if label else history.attrs.get("summary", {}).get("maneuver", "")


def path_plot(histories, labels, path, title=""):
    """Path of G, Global Y [in] across and Global X [in] up, as the thesis's Figs 5.12 and 5.15."""
    fig = Figure(figsize=(6.4, 7.6), layout="constrained")
    ax = fig.subplots()
    for history, label, color, style in zip(histories, labels, RUN_COLORS, RUN_STYLES):
        ax.plot(history["y_in"], history["x_in"], color=color, label=_label(history, label), **style)
        ax.plot(history["y_in"].iloc[-1], history["x_in"].iloc[-1], "s", color=color, ms=5)
        lift = history.attrs.get("summary", {}).get("first_liftoff_time_s", np.nan)
        if np.isfinite(lift):
            at = history.iloc[int(np.argmin(np.abs(history["t_s"].to_numpy() - lift)))]
            ax.plot(at["y_in"], at["x_in"], "v", color=color, mec="black", ms=8)
    ax.plot([], [], "v", color="0.6", mec="black", ms=8, label="first tire lift-off")
    ax.plot([], [], "s", color="0.6", ms=5, label="end of run")
    ax.set_xlabel("Global Y [inch]")
    ax.set_ylabel("Global X [inch]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8)
    ax.set_title("Path traced by the vehicle's mass center", fontsize=10)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def throttle_and_wheel_speeds(histories, labels, path, title=""):
    """Throttle command and wheel speeds (rpm) of the left and right sides, as the thesis's Fig 5.11."""
    fig = Figure(figsize=(8.5, 6.0), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for history, label, color, style in zip(histories, labels, RUN_COLORS, RUN_STYLES):
        t = history["t_s"]
        for col, side, throttle, wheel in ((0, "LEFT", "throttle_left", "thdL_rad_per_s"),
                                           (1, "RIGHT", "throttle_right", "thdR_rad_per_s")):
            axes[0, col].plot(t, history[throttle], color=color, label=_label(history, label), **style)
            axes[1, col].plot(t, history[wheel] * _RAD_S_TO_RPM, color=color, **style)
            axes[0, col].set_title(f"Throttle {side}", fontsize=10)
            axes[1, col].set_title(f"Wheels {side}", fontsize=10)
    for ax in axes[0]:
        ax.set_ylabel("throttle command")
    for ax in axes[1]:
        ax.set_ylabel("wheel speed [rpm]")
        ax.set_xlabel("time [s]")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def tire_normal_forces(histories, labels, path, title=""):
    """The six tire normal forces (lbf, positive pushing the vehicle up), as the thesis's Fig 5.13.

    Panels LF RF / LM RM / LA RA. Each run's lift-off of a tire is marked with a
    triangle at its first loss of contact; spans without contact are shaded.
    (The thesis plots the z component, negative up; here up is positive.)
    """
    fig = Figure(figsize=(8.5, 8.0), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True, sharey=True)
    panel = {tire: axes["FMA".index(tire[1]), "LR".index(tire[0])] for tire in TIRES}
    for history, label, color, style in zip(histories, labels, RUN_COLORS, RUN_STYLES):
        t = history["t_s"].to_numpy()
        for tire in TIRES:
            ax = panel[tire]
            force = history[f"normal_force_{tire}_lbf"].to_numpy()
            ax.plot(t, force, color=color, label=_label(history, label), **style)
            off = force == 0.0
            if off.any():
                ax.fill_between(t, 0, 1, where=off, color=color, alpha=0.12, lw=0,
                                transform=ax.get_xaxis_transform())
            lift = history.attrs.get("summary", {}).get(f"liftoff_time_{tire}_s", np.nan)
            if np.isfinite(lift):
                ax.plot([lift], [0.0], "v", color=color, mec="black", ms=8, zorder=5)
    for tire, ax in panel.items():
        ax.set_title(f"Tire {tire}", fontsize=10)
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("normal force [lbf]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles, names = axes[0, 0].get_legend_handles_labels()
    handles.append(axes[0, 0].plot([], [], "v", color="0.6", mec="black", ms=8)[0])
    names.append("tire leaves the ground (shaded: off the ground)")
    fig.legend(handles, names, loc="outside lower center", ncol=2, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def ssf_comparison(frame, path, note=""):
    """Lateral acceleration at lift-off (g) against the static stability factor SSF = track / (2 h).

    ``frame`` has one row per (series, configuration): ``series`` (label),
    ``tire_stiffness_lbf_per_in``, ``cg_height_above_ground_in``,
    ``static_stability_factor``, ``lateral_accel_at_liftoff_g`` (NaN: no lift-off)
    and optionally ``max_lateral_accel_g`` (drawn as x where there was no lift-off).
    Left: both against the CG height above ground; right: simulated against SSF.
    """
    fig = Figure(figsize=(11.0, 5.8), layout="constrained")
    left, right = fig.subplots(1, 2)
    stiffnesses = sorted(frame["tire_stiffness_lbf_per_in"].unique())
    colors = dict(zip(stiffnesses, colormaps["viridis"](np.linspace(0.0, 0.85, len(stiffnesses)))))
    markers = dict(zip(dict.fromkeys(frame["series"]), ("o", "^", "s", "D")))
    for k in stiffnesses:
        sub = frame[frame["tire_stiffness_lbf_per_in"] == k].drop_duplicates("cg_height_above_ground_in")
        sub = sub.sort_values("cg_height_above_ground_in")
        left.plot(sub["cg_height_above_ground_in"], sub["static_stability_factor"], "-", color=colors[k],
                  lw=1.2, label=f"SSF·g, k = {k:g} lbf/in")
    first_series = next(iter(markers))
    for (series, k), sub in frame.groupby(["series", "tire_stiffness_lbf_per_in"], sort=False):
        sub = sub.sort_values("cg_height_above_ground_in")
        filled = markers[series] == "o"
        kwargs = dict(color=colors[k], mfc=colors[k] if filled else "white", mec=colors[k], ms=6,
                      ls="none", marker=markers[series], mew=1.4)
        left.plot(sub["cg_height_above_ground_in"], sub["lateral_accel_at_liftoff_g"],
                  label=f"{series}, k = {k:g}", **kwargs)
        right.plot(sub["static_stability_factor"], sub["lateral_accel_at_liftoff_g"], **kwargs)
        if series == first_series and "max_lateral_accel_g" in sub:
            none = sub[~np.isfinite(sub["lateral_accel_at_liftoff_g"].to_numpy(float))]
            left.plot(none["cg_height_above_ground_in"], none["max_lateral_accel_g"], "x", color=colors[k],
                      ms=6, mew=1.4, label=f"{series}, no lift-off: highest reached, k = {k:g}")
    lifted = np.isfinite(frame["lateral_accel_at_liftoff_g"].to_numpy(float))
    top = 1.2 * float(np.nanmax(frame.loc[lifted, "static_stability_factor"])) if lifted.any() else 1.0
    left.set_xlabel("CG height above ground at rest [in]")
    left.set_ylabel("lateral acceleration of G [g]")
    left.set_ylim(0, max(top, 1.0))
    left.grid(alpha=0.3)
    handles, labels = left.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7.5)
    right.plot([0, top], [0, top], "k--", lw=1, label="simulated = SSF·g")
    right.set_xlabel("static stability factor SSF = track / (2 h)")
    right.set_ylabel("simulated lateral acceleration at lift-off [g]")
    right.set_xlim(0, top)
    right.set_ylim(0, top)
    right.grid(alpha=0.3)
    right.legend(fontsize=8)
    if note:
        fig.suptitle(note, fontsize=9)
    return _save(fig, path)
