"""Rollover-onset sweeps of the thesis's six-wheel skid-steer vehicle.

Units: inch, lbm, lbf, second; every column and parameter name carries its unit.

Layers, each importing only those before it: ``model`` (parameter sets, plans,
rollouts packed for the kernels), ``run`` (kernel calls, threads, workers),
``sweeps`` (specs, rollout tables, results folders) and ``analysis`` (critical-throttle
search, figures), then ``cli``.
"""

from .model.maneuvers import LISTING_PEAKS, LISTING_PLANS, Plan, plan_named, plan_names
from .model.rollout import Rollout, pack
from .model.thesis_vehicle import THESIS_VEHICLE, thesis_defaults
from .model.vehicle import parameter_names, vehicle_parameters
from .run.simulation import SUMMARY_COLUMNS, simulate, trajectories, trajectory

__version__ = "0.1.0"

__all__ = [
    "LISTING_PEAKS", "LISTING_PLANS", "Plan", "Rollout", "SUMMARY_COLUMNS", "THESIS_VEHICLE",
    "pack", "parameter_names", "plan_named", "plan_names", "simulate", "thesis_defaults",
    "trajectories", "trajectory", "vehicle_parameters",
]

# Sweeps at scale (issue 4): specs, canonical rollout tables, parallel runs, Parquet results.
from .model.terrain import Heightfield, Plank, Terrain  # noqa: E402
from .sweeps.results import RESULT_COLUMNS, result_columns  # noqa: E402
from .sweeps.spec import SweepSpec, read_spec, sweep_spec  # noqa: E402
from .sweeps.storage import load_results  # noqa: E402
from .sweeps.sweeping import SweepReport, run_sweep, sweep, sweep_table  # noqa: E402
from .sweeps.table import rollout_table  # noqa: E402

__all__ += [
    "Heightfield", "Plank", "RESULT_COLUMNS", "SweepReport", "SweepSpec", "Terrain", "load_results",
    "read_spec", "result_columns", "rollout_table",
    "run_sweep", "sweep", "sweep_spec", "sweep_table",
]

# The critical-throttle search; the figures (sweeper.analysis.plots) stay out: matplotlib is slow to import.
from .analysis.search import Configuration, find_critical_throttles  # noqa: E402

__all__ += ["Configuration", "find_critical_throttles"]
