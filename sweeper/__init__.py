"""Rollover-onset sweeps of the thesis's six-wheel skid-steer vehicle.

Units: inch, lbm, lbf, second; every column and parameter name carries its unit.
"""

from .maneuvers import LISTING_PEAKS, LISTING_PLANS, Plan, plan_named, plan_names
from .rollout import Rollout, pack
from .simulation import SUMMARY_COLUMNS, simulate, trajectories, trajectory
from .thesis_vehicle import THESIS_VEHICLE, thesis_defaults
from .vehicle import parameter_names, vehicle_parameters

__version__ = "0.1.0"

__all__ = [
    "LISTING_PEAKS", "LISTING_PLANS", "Plan", "Rollout", "SUMMARY_COLUMNS", "THESIS_VEHICLE",
    "pack", "parameter_names", "plan_named", "plan_names", "simulate", "thesis_defaults",
    "trajectories", "trajectory", "vehicle_parameters",
]

# Sweeps at scale (issue 4): specs, canonical rollout tables, parallel runs, Parquet results.
from .results import RESULT_COLUMNS  # noqa: E402
from .spec import SweepSpec, read_spec, sweep_spec  # noqa: E402
from .storage import load_results  # noqa: E402
from .sweeping import SweepReport, run_sweep, sweep, sweep_table  # noqa: E402
from .table import rollout_table  # noqa: E402

__all__ += [
    "RESULT_COLUMNS", "SweepReport", "SweepSpec", "load_results", "read_spec", "rollout_table",
    "run_sweep", "sweep", "sweep_spec", "sweep_table",
]
