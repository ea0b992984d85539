"""What a sweep is: a grid and/or a table of rollouts, inline throttle plans, run settings.

A ``SweepSpec`` is built from Python (``sweep_spec``) or read from a TOML file
(``read_spec``; the format is documented in ``docs/sweep_spec.md``). This module checks
the spec's structure (known keys, types, settings); the values of every rollout are
checked when ``sweeper.sweeps.table.rollout_table`` builds the canonical rollout
table, whose ``digest`` is the spec's stable identity (it hashes the rollouts the spec
defines, not the text that defines them).
"""

import hashlib
import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from kernels.layout import EXIT_MODES
from kernels.models import DEFAULT_MODEL, variant

from ..model.maneuvers import Plan, load_plan
from ..model.rollout import Rollout, check_run_settings, resolve_integrator
from ..model.terrain import FLAT, Terrain, resolve_terrain, terrain_from_dict
from ..model.thesis_vehicle import THESIS_DT_S
from ..model.vehicle import parameter_set_by, vehicle_parameters
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG

ROLLOUT_FIELDS = ("maneuver", "peak_throttle", "exit_at")
"""Per-rollout inputs besides the vehicle parameters."""

SETTINGS_KEYS = ("name", "description", "model", "integrator", "dt_s", "overturn_roll_deg", "exit_at",
                 "chunk_size")
PLAN_KEYS = ("name", "times_s", "left", "right", "description")
ROLLOUTS_KEYS = ("csv", "rows")
TOP_LEVEL_KEYS = ("sweep", "plans", "terrain", "grid", "rollouts")

PEAK_THROTTLE_WARN_ABOVE = 2.0
"""A peak throttle above this is run, with an InputWarning.

The throttle scales the motor's voltage (torque T_max (throttle - omega / omega_max)),
so 2 is twice the rated voltage and a no-load axle speed of twice
``motor_no_load_speed_rpm``. The thesis drives 0.83-1.06 (415-530 rpm), the
critical-throttle search stops at 1.5; a value past 2 is more likely a typo (50 for
0.50) or rpm given as throttle than a motor the linear model describes.
"""


class InputWarning(UserWarning):
    """An input that is valid but probably not meant (the CLI prints it as one line)."""


def check_peak_throttle(values, where):
    """Refuse negative peak throttles and warn about those above PEAK_THROTTLE_WARN_ABOVE.

    ``values`` is a number or an array; ``where(i)`` (or the string ``where``) names
    entry ``i`` in a message. A negative peak would run the plan backwards: sweeps
    offer no reverse driving, so it is taken for a mistake.
    """
    label = where if callable(where) else (lambda i: where)
    values = np.atleast_1d(np.asarray(values, dtype=np.float64))
    negative = np.flatnonzero(values < 0)
    if negative.size:
        i = int(negative[0])
        raise ValueError(f"{label(i)}: peak_throttle must be >= 0 (reverse driving is not offered), "
                         f"got {values[i]:g}")
    high = np.flatnonzero(values > PEAK_THROTTLE_WARN_ABOVE)
    if high.size:
        i = int(high[np.argmax(values[high])])
        more = f" (and {high.size - 1} more above it)" if high.size > 1 else ""
        warnings.warn(f"{label(i)}: peak_throttle {values[i]:g}{more} is above {PEAK_THROTTLE_WARN_ABOVE:g}, "
                      f"over twice the motor's rated voltage (the thesis drives 0.83-1.06); "
                      f"running it anyway", InputWarning, stacklevel=3)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: which rollouts to run and how.

    Attributes
    ----------
    grid : dict
        Axis name -> tuple of values; the grid's rollouts are the Cartesian product.
        Axes are "maneuver" (plan names), "peak_throttle", "exit_at" and vehicle
        parameters (``sweeper.parameter_names()``, units in the names).
    tables : tuple of pandas.DataFrame
        Explicit rollouts, one per row: columns "maneuver", "peak_throttle", optionally
        "exit_at", and vehicle parameters. Every cell must hold a value; a parameter a
        table has no column for keeps its base value (the variant's default, or the
        terrain's).
    plans : tuple of Plan
        Throttle plans defined by the spec, referred to by name.
    model : str
        Registered model variant every rollout runs (``kernels.models.VARIANTS``).
    terrain : sweeper.model.terrain.Terrain
        The ground of every rollout; it sets the variant's ``terrain_*`` parameters
        (and ``ground_slope_deg``), which grid axes and table columns may override.
    integrator : str or None
        Registered integrator (``kernels.integrators.INTEGRATORS``); None: the variant's default.
    dt_s : float
        Integrator step, s.
    overturn_roll_deg : float
        |roll| beyond which a vehicle counts as overturned, deg.
    exit_at : str
        Exit mode of rollouts that do not set their own ("never", "liftoff", "overturn").
    chunk_size : int or None
        Rollouts per kernel batch and per part file; None chooses one from the sweep's
        size and the worker count. Results do not depend on it.
    sources : tuple of dict
        Where each table came from (kind, path, row count), for messages and metadata.
    """

    grid: dict = field(default_factory=dict)
    tables: tuple = ()
    plans: tuple = ()
    model: str = DEFAULT_MODEL
    terrain: object = FLAT
    integrator: str = None
    dt_s: float = THESIS_DT_S
    overturn_roll_deg: float = DEFAULT_OVERTURN_ROLL_DEG
    exit_at: str = "never"
    chunk_size: int = None
    name: str = "sweep"
    description: str = ""
    sources: tuple = ()
    spec_file: str = None

    @property
    def n_rows(self):
        return sum(len(t) for t in self.tables)

    def table_name(self, table):
        """Name table number ``table`` in an error message."""
        source = self.sources[table] if table < len(self.sources) else {"kind": "table"}
        return {"csv": source.get("path"), "inline": "[rollouts] rows", "records": "the rollouts"}.get(
            source["kind"], "the rollouts table")

    def row_label(self, table, i):
        """Describe row ``i`` of table number ``table`` for an error message."""
        source = self.sources[table] if table < len(self.sources) else {"kind": "table"}
        if source["kind"] == "csv":
            return f"row {i} of {source['path']} (line {i + 2})"
        if source["kind"] == "inline":
            return f"[rollouts] rows entry {i}"
        if source["kind"] == "records":
            return f"rollout {i}"
        return f"row {i} of the rollouts table"

    def to_dict(self):
        """The spec as JSON-ready data (inline rows included; file and table rows summarized)."""
        return {
            "name": self.name,
            "description": self.description,
            "model": self.model,
            "terrain": self.terrain.to_dict(),
            "integrator": self.integrator,
            "dt_s": self.dt_s,
            "overturn_roll_deg": self.overturn_roll_deg,
            "exit_at": self.exit_at,
            "chunk_size": self.chunk_size,
            "plans": [plan_to_dict(plan) for plan in self.plans],
            "grid": {key: list(values) for key, values in self.grid.items()},
            "rollouts": [dict(source) for source in self.sources],
            "spec_file": self.spec_file,
        }


def plan_to_dict(plan):
    return {"name": plan.name, "times_s": [float(t) for t in plan.times_s],
            "left": [float(v) for v in plan.left], "right": [float(v) for v in plan.right],
            "description": plan.description}


def sweep_spec(rollouts=None, grid=None, *, plans=(), model=DEFAULT_MODEL, terrain=None,
               integrator=None, dt_s=THESIS_DT_S,
               overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, exit_at="never", chunk_size=None,
               name="sweep", description=""):
    """Build a SweepSpec from Python objects.

    Parameters
    ----------
    rollouts : pandas.DataFrame or sequence of Rollout or sequence of dict, optional
        Explicit rollouts. A DataFrame has one row per rollout: "maneuver" (a plan name
        or a Plan), "peak_throttle", optionally "exit_at", and vehicle parameter
        columns (every cell filled). A Rollout or a dict (same keys; missing parameters
        take the thesis values) describes one rollout.
    grid : dict, optional
        Axis -> list of values (a scalar is a one-value axis); the Cartesian product.
        "maneuver" values are plan names or Plans.
    plans : sequence of Plan
        Plans that ``rollouts`` and ``grid`` refer to by name.
    model : str
        Model variant (``kernels.models.VARIANTS``).
    terrain : Terrain, dict or str, optional
        The ground of every rollout (``sweeper.model.terrain``; a dict as a spec's
        ``[terrain]``, a string as ``--terrain``); None: flat.
    integrator : str, optional
        Integrator (None: the variant's default).
    dt_s : float
        Integrator step, s.
    overturn_roll_deg : float
        |roll| that counts as overturned, deg.
    exit_at : str
        Default exit mode: "never", "liftoff" or "overturn".
    chunk_size : int, optional
        Rollouts per batch and per part file (None: automatic).
    name, description : str
        Recorded in the results' metadata.
    """
    registry = _PlanRegistry()
    for plan in plans:
        registry.add(plan, "plans")
    ground = resolve_terrain(terrain)
    spec_grid = _grid_from_python(grid or {}, registry)
    tables, sources = (), ()
    if rollouts is not None:
        if isinstance(rollouts, pd.DataFrame):
            tables = (_frame_with_plan_names(rollouts, registry),)
            sources = ({"kind": "table", "n_rows": len(tables[0])},)
        else:
            _check_model(model)
            _check_terrain(ground, model)
            tables = (_records_frame(list(rollouts), registry, "rollout", exit_at, model, ground,
                                     integrator),)
            sources = ({"kind": "records", "n_rows": len(tables[0])},)
    spec = SweepSpec(grid=spec_grid, tables=tables, plans=registry.plans(), model=model,
                     terrain=ground, integrator=integrator, dt_s=dt_s,
                     overturn_roll_deg=overturn_roll_deg, exit_at=exit_at, chunk_size=chunk_size,
                     name=name, description=description, sources=sources)
    check_settings(spec)
    return spec


def check_settings(spec):
    """Raise ValueError naming the setting unless every run setting is valid."""
    if not isinstance(spec.name, str) or not spec.name:
        raise ValueError(f"name must be a non-empty string, got {spec.name!r}")
    if not isinstance(spec.description, str):
        raise ValueError(f"description must be a string, got {spec.description!r}")
    for setting in ("dt_s", "overturn_roll_deg"):
        value = getattr(spec, setting)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{setting} must be a number, got {value!r}")
    check_run_settings(spec.dt_s, spec.overturn_roll_deg)
    _check_model(spec.model)
    _check_terrain(spec.terrain, spec.model)
    if spec.integrator is not None and not isinstance(spec.integrator, str):
        raise ValueError(f"setting 'integrator' must be an integrator's name, got {spec.integrator!r}")
    resolve_integrator(spec.model, spec.integrator)
    if spec.exit_at not in EXIT_MODES:
        raise ValueError(f"exit_at must be one of {', '.join(EXIT_MODES)}, got {spec.exit_at!r}")
    size = spec.chunk_size
    if size is not None and (isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1):
        raise ValueError(f"chunk_size must be an integer >= 1, got {size!r}")


def _check_model(model):
    if not isinstance(model, str):
        raise ValueError(f"setting 'model' must be a model variant's name, got {model!r}")
    variant(model)  # ValueError naming the registered variants


def _check_terrain(terrain, model):
    """ValueError, in one line, unless ``model`` can run on ``terrain``."""
    if not isinstance(terrain, Terrain):
        raise ValueError(f"terrain must be a sweeper.model.terrain.Terrain, got {terrain!r}")
    try:
        terrain.parameters(model)
    except ValueError as error:
        raise ValueError(f"[terrain]: {error}") from None


def read_spec(path):
    """Read a sweep spec from a TOML file (format: ``docs/sweep_spec.md``).

    Raises ValueError with the file's name for a missing or unreadable file, invalid
    TOML, an unknown key, or a value of the wrong type.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise ValueError(f"cannot read spec {str(path)!r}: {err.strerror or err}") from None
    try:
        document = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ValueError(f"spec {str(path)!r} is not UTF-8 text: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"spec {str(path)!r} is not valid TOML: {err}") from None
    try:
        return spec_from_document(document, path.parent, str(path),
                                  hashlib.sha256(data).hexdigest())
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def spec_from_document(document, base_dir=Path("."), spec_file=None, spec_sha256=None):
    """Build a SweepSpec from a parsed TOML document; CSV paths are relative to base_dir."""
    _check_keys(document, TOP_LEVEL_KEYS, "the spec")
    settings = _table(document, "sweep", "[sweep]")
    _check_keys(settings, SETTINGS_KEYS, "[sweep]")
    registry = _PlanRegistry()
    plan_tables = document.get("plans", [])
    if not isinstance(plan_tables, list):
        raise ValueError("'plans' must be an array of tables ([[plans]])")
    for i, entry in enumerate(plan_tables):
        where = f"[[plans]] entry {i}"
        if isinstance(entry, dict) and "file" in entry:
            entry = _plan_from_file(entry, base_dir, where)
        registry.add(entry, where)
    model = settings.get("model", DEFAULT_MODEL)
    _check_model(model)
    terrain = FLAT
    if "terrain" in document:
        terrain = terrain_from_dict(document["terrain"], "[terrain]", base_dir)
    _check_terrain(terrain, model)
    grid = _table(document, "grid", "[grid]")
    spec_grid = _grid_from_python(grid, registry)
    exit_at = settings.get("exit_at", "never")
    tables, sources = _rows_from_document(_table(document, "rollouts", "[rollouts]"), registry,
                                        base_dir, exit_at, model, terrain)
    spec = SweepSpec(
        grid=spec_grid, tables=tables, plans=registry.plans(), model=model, terrain=terrain,
        integrator=settings.get("integrator"),
        dt_s=settings.get("dt_s", THESIS_DT_S),
        overturn_roll_deg=settings.get("overturn_roll_deg", DEFAULT_OVERTURN_ROLL_DEG),
        exit_at=exit_at, chunk_size=settings.get("chunk_size"),
        name=settings.get("name", Path(spec_file).stem if spec_file else "sweep"),
        description=settings.get("description", ""), sources=sources,
        spec_file=None if spec_file is None else f"{spec_file} (sha256 {spec_sha256})")
    check_settings(spec)
    return spec


def _rows_from_document(rollouts, registry, base_dir, default_exit_at, model, terrain):
    _check_keys(rollouts, ROLLOUTS_KEYS, "[rollouts]")
    frames, sources = [], []
    if "csv" in rollouts:
        csv = rollouts["csv"]
        if not isinstance(csv, str):
            raise ValueError(f"[rollouts] csv must be a path string, got {csv!r}")
        csv_path = Path(base_dir) / csv
        try:
            content = csv_path.read_bytes()
            frame = pd.read_csv(csv_path)
        except OSError as err:
            raise ValueError(f"cannot read rollouts CSV {str(csv_path)!r}: {err.strerror or err}") from None
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
            raise ValueError(f"cannot parse rollouts CSV {str(csv_path)!r}: {err}") from None
        frames.append(_frame_with_plan_names(frame, registry))
        sources.append({"kind": "csv", "path": csv, "sha256": hashlib.sha256(content).hexdigest(),
                        "n_rows": len(frame)})
    if "rows" in rollouts:
        records = rollouts["rows"]
        if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
            raise ValueError("[rollouts] rows must be an array of tables")
        frame = _records_frame(records, registry, "[rollouts] rows entry", default_exit_at, model, terrain)
        named = [{key: (value["name"] if isinstance(value, dict) else value)
                  for key, value in record.items()} for record in records]
        frames.append(frame)
        sources.append({"kind": "inline", "n_rows": len(frame), "rows": named})
    return tuple(frames), tuple(sources)


def _records_frame(records, registry, label, default_exit_at, model, terrain, integrator=None):
    """Rollouts given one by one (Rollout or dict) -> a frame with every column filled.

    A parameter given by some records only is filled, in the others, with its base value
    (the variant's default, or the terrain's); aliases become the parameter they set.
    """
    ground = terrain.parameters(model)
    rows, given = [], {}
    for i, record in enumerate(records):
        where = f"{label} {i}"
        if isinstance(record, Rollout):
            if record.model != model:
                raise ValueError(f"{where}: a Rollout of model {record.model!r} in a sweep of model "
                                 f"{model!r} (the sweep's model runs every rollout)")
            if record.integrator is not None and record.method != resolve_integrator(model, integrator):
                raise ValueError(f"{where}: a Rollout with integrator {record.method!r} in a sweep with "
                                 f"{resolve_integrator(model, integrator)!r} (the sweep's integrator runs "
                                 f"every rollout)")
            if record.terrain is not None and resolve_terrain(record.terrain) != terrain:
                raise ValueError(f"{where}: a Rollout with its own terrain; a sweep has one terrain, "
                                 f"given to sweep_spec(terrain=...) or the spec's [terrain]")
            record = {"maneuver": record.maneuver, "peak_throttle": record.peak_throttle,
                      "exit_at": record.exit_at, **record.overrides}
        if not isinstance(record, dict):
            raise ValueError(f"{where}: expected a Rollout or a dict, got {type(record).__name__}")
        for required in ("maneuver", "peak_throttle"):
            if required not in record:
                raise ValueError(f"{where}: needs a {required!r}")
        overrides = {k: v for k, v in record.items() if k not in ROLLOUT_FIELDS}
        for key, value in overrides.items():
            if isinstance(value, bool):
                raise ValueError(f"parameter {key!r} must be a number, got {value!r} ({where})")
        params = vehicle_parameters({**ground, **overrides}, where, model)
        for key in overrides:
            given.setdefault(parameter_set_by(key), None)
        rows.append({"maneuver": registry.name_of(record["maneuver"], where),
                     "peak_throttle": record["peak_throttle"],
                     "exit_at": record.get("exit_at", default_exit_at), **params})
    return pd.DataFrame(rows, columns=["maneuver", "peak_throttle", "exit_at", *given])


def _frame_with_plan_names(frame, registry):
    """A copy of a rollouts frame whose maneuver column holds plan names (Plans registered)."""
    frame = frame.reset_index(drop=True)
    if "maneuver" in frame.columns and frame["maneuver"].map(lambda m: isinstance(m, Plan)).any():
        frame = frame.copy()
        frame["maneuver"] = [
            registry.name_of(m, f"row {i} of the rollouts table") if isinstance(m, Plan) else m
            for i, m in enumerate(frame["maneuver"])]
    return frame


def _grid_from_python(grid, registry):
    if not isinstance(grid, dict):
        raise ValueError(f"the grid must be a table of axis = [values], got {type(grid).__name__}")
    spec_grid = {}
    for key, values in grid.items():
        if isinstance(values, (str, int, float, dict, Plan)) or values is None:
            values = [values]
        values = [v.item() if isinstance(v, np.generic) else v for v in values]
        if key == "maneuver":
            values = [registry.name_of(v, f"grid axis 'maneuver', entry {i}") for i, v in enumerate(values)]
        spec_grid[key] = tuple(values)
    return spec_grid


def _plan_from_file(entry, base_dir, where):
    """A ``[[plans]]`` entry ``{ file = "plan.toml" }``: the plan file, relative to the spec."""
    _check_keys(entry, ("file",), where)
    if not isinstance(entry["file"], str):
        raise ValueError(f"{where}: file must be a path string, got {entry['file']!r}")
    try:
        return load_plan(Path(base_dir) / entry["file"])
    except FileNotFoundError as err:
        raise ValueError(f"{where}: {err}") from None


def _plan_from_table(entry, where):
    """A plan defined inline, as a table with name, times_s, left, right (description optional)."""
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: a plan is a table with name, times_s, left, right; got {entry!r}")
    _check_keys(entry, PLAN_KEYS, where)
    for key in ("name", "times_s", "left", "right"):
        if key not in entry:
            raise ValueError(f"{where}: plan needs {key!r}")
    if not isinstance(entry["name"], str) or not entry["name"]:
        raise ValueError(f"{where}: plan name must be a non-empty string, got {entry['name']!r}")
    columns = {}
    for key in ("times_s", "left", "right"):
        values = entry[key]
        if not isinstance(values, list) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            raise ValueError(f"{where}: plan {entry['name']!r} {key} must be an array of numbers, "
                             f"got {values!r}")
        columns[key] = tuple(float(v) for v in values)
    return Plan(entry["name"], columns["times_s"], columns["left"], columns["right"],
                entry.get("description", ""))


class _PlanRegistry:
    """The plans a spec defines, by name; one name, one plan.

    Names are kept as given: ``sweeper.sweeps.table`` resolves them, with these plans,
    through ``sweeper.model.maneuvers.resolve_plan``.
    """

    def __init__(self):
        self._plans = {}

    def add(self, plan, where):
        """Register a Plan, or a plan table (``[[plans]]`` entry); return its name."""
        plan = plan if isinstance(plan, Plan) else _plan_from_table(plan, where)
        known = self._plans.get(plan.name)
        if known is not None and not same_plan(known, plan):
            raise ValueError(f"{where}: plan {plan.name!r} is defined twice, differently")
        self._plans.setdefault(plan.name, plan)
        return plan.name

    def name_of(self, maneuver, where):
        """A maneuver given as a name, a Plan or an inline table -> its name."""
        if isinstance(maneuver, str):
            return maneuver
        if isinstance(maneuver, (Plan, dict)):
            return self.add(maneuver, where)
        raise ValueError(f"{where}: maneuver must be a plan name or a plan, got {maneuver!r}")

    def plans(self):
        return tuple(self._plans.values())


def same_plan(a, b):
    """True if two plans have the same breakpoints (names and descriptions aside)."""
    return all(np.array_equal(x, y) for x, y in zip(a.as_arrays(), b.as_arrays()))


def _table(document, key, label):
    value = document.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{label} must be a table, got {value!r}")
    return value


def _check_keys(table, allowed, label):
    for key in table:
        if key not in allowed:
            raise ValueError(f"unknown key {key!r} in {label}; known keys: {', '.join(allowed)}")


def finite_number(value):
    """True for an int or float (not bool) that is finite."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool) \
        and math.isfinite(value)
