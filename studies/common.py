"""Helpers shared by the studies: grids from the command line, maneuvers by name or file, output folders."""

import itertools
from pathlib import Path

import numpy as np
import pandas as pd

from sweeper.analysis.search import Configuration
from sweeper.model.maneuvers import load_plan, resolve_plan
from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.model.vehicle import parameter_names

THESIS_CG_HEIGHT_ABOVE_AXLE_IN = -thesis_defaults()["cg_z_in"]  # z points down: G above the axles
THESIS_TIRE_STIFFNESS_LBF_PER_IN = thesis_defaults()["tire_stiffness_lbf_per_in"]


def parse_values(text):
    """'0:20:2.5' (start:stop:step, stop included) or '5,10,20' -> tuple of floats."""
    text = text.strip()
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not step > 0 or stop < start:
                raise ValueError
            count = int(np.floor((stop - start) / step + 1e-9)) + 1
            return tuple(float(v) for v in np.round(start + step * np.arange(count), 12))
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"expected 'start:stop:step' or a comma list of numbers, got {text!r}") from None
    if not values:
        raise ValueError(f"no values in {text!r}")
    return values


def parse_assignment(text, option):
    """'name=value' or 'name=v1,v2' (for sweeps) -> (name, text after '=')."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise ValueError(f"{option} expects NAME=VALUE, got {text!r}")
    name = name.strip()
    if name not in parameter_names():
        raise ValueError(f"{option}: unknown parameter {name!r}; valid names: {', '.join(parameter_names())}")
    return name, value


def resolve_maneuver(text):
    """A plan name (see ``sweeper.plan_names()``) or a path to a TOML/CSV plan file -> its Plan."""
    if text.lower().endswith((".toml", ".csv")):
        return load_plan(text)
    try:
        return resolve_plan(text)
    except ValueError as err:
        raise ValueError(f"{err}; or give a .toml/.csv plan file") from None


def maneuver_label(maneuver):
    return maneuver.name if hasattr(maneuver, "name") else str(maneuver)


def grid_configurations(maneuvers, grid, fixed=None):
    """Every maneuver x every combination of the grid's values (dict name -> values), plus ``fixed``."""
    names = list(grid)
    configurations = []
    for maneuver in maneuvers:
        for values in itertools.product(*(grid[name] for name in names)):
            overrides = dict(fixed or {})
            overrides.update(zip(names, (float(v) for v in values)))
            configurations.append(Configuration(maneuver, overrides))
    return configurations


def output_folder(path):
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "figures").mkdir(exist_ok=True)
    return folder


def format_rpm(value):
    """An rpm value for a table: whole rpm, '-' for a null."""
    return "-" if pd.isna(value) else f"{float(value):.0f}"
