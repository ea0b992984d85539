"""What an uncertainty study is: uncertain parameters with distributions, a method, a search.

An ``UncertaintySpec`` is built in Python (``uncertainty_spec``) or read from TOML
(``read_uncertainty_spec``; the format is in ``docs/uncertainty.md``). Everything is
checked here, before any sample is drawn or any file written; a message names the
field (``parameters.cg_height_above_axle_in.sd``, ``correlation.rank_matrix``, ...) and
the bad value, on one line.
"""

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.search import (
    DEFAULT_COARSE_STEP,
    DEFAULT_THROTTLE_RANGE,
    DEFAULT_TOLERANCE,
    EVENTS,
    check_search_settings,
)
from ..model.maneuvers import Plan, resolve_plan
from ..model.rollout import check_run_settings
from ..model.thesis_vehicle import THESIS_DT_S
from ..run.simulation import DEFAULT_OVERTURN_ROLL_DEG
from ..sweeps.spec import plan_to_dict
from .distributions import distribution_from_table
from .responses import RESPONSES, response_named

METHODS = ("monte_carlo", "sobol", "morris")
"""monte_carlo: independent draws (rank correlation allowed); sobol: Saltelli/Sobol' design for
Sobol' indices; morris: Morris trajectories for elementary effects."""

SETTINGS_KEYS = ("name", "description", "method", "samples", "seed", "response", "maneuvers", "events",
                 "speeds_rpm", "confidence", "second_order", "levels", "bootstrap", "dt_s",
                 "overturn_roll_deg", "chunk_size")
SEARCH_KEYS = ("throttle_range", "coarse_step", "tolerance")
CORRELATION_KEYS = ("parameters", "rank_matrix")
TOP_LEVEL_KEYS = ("uncertainty", "search", "fixed", "parameters", "correlation")
DEFAULT_SAMPLES = {"monte_carlo": 1000, "sobol": 256, "morris": 20}


@dataclass(frozen=True)
class UncertaintySpec:
    """An uncertainty study.

    Attributes
    ----------
    parameters : tuple of (str, Distribution)
        Uncertain parameters (vehicle parameter names, units in the names) and their
        distributions, in the spec's order.
    fixed : dict
        Parameters set to one value in every sample (name -> value).
    correlation : tuple or None
        (parameter names, Spearman rank-correlation matrix as nested tuples), Monte
        Carlo only.
    method : str
        ``METHODS``.
    samples : int
        monte_carlo: the number of samples; sobol: the base sample N (a power of 2;
        the design has N (D + 2), or N (2 D + 2) with ``second_order``, rows); morris:
        the number of trajectories (N (D + 1) rows).
    seed : int
        Seeds every random draw (the design, the bootstrap): the same seed gives the
        same samples and tables, bit for bit.
    response : str
        What each sample computes: ``critical_speed`` (the critical-throttle search)
        or ``ishigami`` (SALib's test function, for checking the pipeline).
    maneuvers : tuple of Plan
        Each sample is searched in every maneuver.
    events : tuple of str
        Events searched (``sweeper.analysis.search.EVENTS``).
    speeds_rpm : tuple of float
        Commanded axle speeds at which P(event at or below the speed) is reported, rpm.
    confidence : float
        Level of every confidence interval and band, in (0, 1).
    second_order, levels, bootstrap : bool, int, int
        Sobol' second-order indices; Morris grid levels; bootstrap resamples of the CIs.
    throttle_range, coarse_step, tolerance : (float, float), float, float
        The search's settings (``sweeper.find_critical_throttles``).
    dt_s, overturn_roll_deg : float
        Integrator step, s; |roll| counted as overturned, deg.
    chunk_size : int or None
        Samples per task and per part file (None: automatic); results do not depend on it.
    """

    parameters: tuple
    fixed: dict = field(default_factory=dict)
    correlation: tuple = None
    method: str = "monte_carlo"
    samples: int = None
    seed: int = 0
    response: str = "critical_speed"
    maneuvers: tuple = ()
    events: tuple = EVENTS
    speeds_rpm: tuple = ()
    confidence: float = 0.95
    second_order: bool = False
    levels: int = 4
    bootstrap: int = 1000
    throttle_range: tuple = DEFAULT_THROTTLE_RANGE
    coarse_step: float = DEFAULT_COARSE_STEP
    tolerance: float = DEFAULT_TOLERANCE
    dt_s: float = THESIS_DT_S
    overturn_roll_deg: float = DEFAULT_OVERTURN_ROLL_DEG
    chunk_size: int = None
    name: str = "uncertainty"
    description: str = ""
    spec_file: str = None

    @property
    def parameter_names(self):
        return tuple(name for name, _ in self.parameters)

    @property
    def distributions(self):
        return tuple(distribution for _, distribution in self.parameters)

    def to_dict(self):
        """The spec as JSON-ready data."""
        correlation = None
        if self.correlation is not None:
            correlation = {"parameters": list(self.correlation[0]),
                           "rank_matrix": [list(row) for row in self.correlation[1]]}
        return {
            "name": self.name, "description": self.description, "method": self.method,
            "samples": self.samples, "seed": self.seed, "response": self.response,
            "maneuvers": [plan_to_dict(plan) for plan in self.maneuvers], "events": list(self.events),
            "speeds_rpm": list(self.speeds_rpm), "confidence": self.confidence,
            "second_order": self.second_order, "levels": self.levels, "bootstrap": self.bootstrap,
            "search": {"throttle_range": list(self.throttle_range), "coarse_step": self.coarse_step,
                       "tolerance": self.tolerance},
            "dt_s": self.dt_s, "overturn_roll_deg": self.overturn_roll_deg, "chunk_size": self.chunk_size,
            "fixed": dict(self.fixed),
            "parameters": {name: d.to_dict() for name, d in self.parameters},
            "correlation": correlation, "spec_file": self.spec_file,
        }

    def identity(self):
        """What the samples' results depend on (no names, texts, chunking or reasons)."""
        data = self.to_dict()
        for key in ("name", "description", "chunk_size", "spec_file", "speeds_rpm", "confidence",
                    "bootstrap"):
            data.pop(key)
        for entry in data["parameters"].values():
            entry.pop("reason", None)
        for plan in data["maneuvers"]:
            plan.pop("description")
        return data

    def digest(self, design):
        """SHA-256 of the identity and the design's bytes: a changed library that draws other
        samples from the same spec gives another digest, so a folder never mixes the two."""
        text = json.dumps(self.identity(), sort_keys=True).encode()
        return hashlib.sha256(text + np.ascontiguousarray(design, dtype="<f8").tobytes()).hexdigest()


def uncertainty_spec(parameters, *, fixed=None, correlation=None, method="monte_carlo", samples=None,
                     seed=0, response="critical_speed", maneuvers=("jturn",), events=EVENTS,
                     speeds_rpm=(), confidence=0.95, second_order=False, levels=4, bootstrap=1000,
                     throttle_range=DEFAULT_THROTTLE_RANGE, coarse_step=DEFAULT_COARSE_STEP,
                     tolerance=DEFAULT_TOLERANCE, dt_s=THESIS_DT_S,
                     overturn_roll_deg=DEFAULT_OVERTURN_ROLL_DEG, chunk_size=None, name="uncertainty",
                     description="", spec_file=None):
    """Build and check an UncertaintySpec.

    Parameters
    ----------
    parameters : dict
        Parameter name -> distribution table (``{"distribution": "normal", "mean": 10,
        "sd": 1, "low": 7, "high": 13, "reason": "..."}``) or Distribution.
    correlation : dict, optional
        ``{"parameters": [names], "rank_matrix": [[...]]}``: Spearman rank correlations
        (monte_carlo only).
    maneuvers : sequence of str or Plan or dict
        Plan names, Plans, or inline plans ``{name, times_s, left, right}``.

    The other arguments are the attributes of ``UncertaintySpec``. Raises ValueError
    naming the field.
    """
    if method not in METHODS:
        raise ValueError(f"uncertainty.method must be one of {', '.join(METHODS)}, got {method!r}")
    if response not in RESPONSES:
        raise ValueError(f"uncertainty.response must be one of {', '.join(RESPONSES)}, got {response!r}")
    kind = response_named(response)
    if not isinstance(parameters, dict) or not parameters:
        raise ValueError("parameters: give at least one uncertain parameter ([parameters.NAME] tables)")
    checked = []
    for pname, table in parameters.items():
        kind.check_parameter(pname, f"parameters.{pname}")
        checked.append((pname, distribution_from_table(table, f"parameters.{pname}")))
    fixed = _fixed(fixed or {}, kind, parameters)
    samples = DEFAULT_SAMPLES[method] if samples is None else samples
    _integer(samples, "uncertainty.samples", 2 if method == "monte_carlo" else 1)
    if method == "sobol" and samples & (samples - 1):
        raise ValueError(f"uncertainty.samples must be a power of 2 for Sobol' sampling, got {samples}")
    _integer(seed, "uncertainty.seed", 0)
    _integer(levels, "uncertainty.levels", 2)
    _integer(bootstrap, "uncertainty.bootstrap", 10)
    if not isinstance(second_order, bool):
        raise ValueError(f"uncertainty.second_order must be true or false, got {second_order!r}")
    _number(confidence, "uncertainty.confidence")
    if not 0 < confidence < 1:
        raise ValueError(f"uncertainty.confidence must be in (0, 1), got {confidence!r}")
    speeds = tuple(_number(v, "uncertainty.speeds_rpm") for v in _sequence(speeds_rpm, "uncertainty.speeds_rpm"))
    if any(v <= 0 for v in speeds):
        raise ValueError(f"uncertainty.speeds_rpm must be > 0 rpm, got {list(speeds)!r}")
    events = tuple(_sequence(events, "uncertainty.events"))
    _number(dt_s, "uncertainty.dt_s")
    _number(overturn_roll_deg, "uncertainty.overturn_roll_deg")
    check_run_settings(dt_s, overturn_roll_deg)
    try:
        throttle_range = tuple(_number(v, "search.throttle_range") for v in throttle_range)
        if len(throttle_range) != 2:
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f"search.throttle_range must be [low, high], got {throttle_range!r}") from None
    _number(coarse_step, "search.coarse_step")
    _number(tolerance, "search.tolerance")
    try:
        check_search_settings(throttle_range, coarse_step, tolerance, events)
    except ValueError as err:
        raise ValueError(f"search: {err}") from None
    plans = tuple(_maneuver(m, i, dt_s) for i, m in enumerate(_sequence(maneuvers, "uncertainty.maneuvers")))
    if not plans:
        raise ValueError("uncertainty.maneuvers must name at least one maneuver")
    if len({p.name for p in plans}) != len(plans):
        raise ValueError(f"uncertainty.maneuvers names a plan twice: {[p.name for p in plans]!r}")
    if chunk_size is not None:
        _integer(chunk_size, "uncertainty.chunk_size", 1)
    for key, value in (("name", name), ("description", description)):
        if not isinstance(value, str) or (key == "name" and not value):
            raise ValueError(f"uncertainty.{key} must be a {'non-empty ' if key == 'name' else ''}string, "
                             f"got {value!r}")
    names = tuple(p for p, _ in checked)
    correlation = _correlation(correlation, names, method) if correlation is not None else None
    return UncertaintySpec(
        parameters=tuple(checked), fixed=fixed, correlation=correlation, method=method,
        samples=int(samples), seed=int(seed), response=response, maneuvers=plans, events=events,
        speeds_rpm=speeds, confidence=float(confidence), second_order=second_order, levels=int(levels),
        bootstrap=int(bootstrap), throttle_range=throttle_range, coarse_step=float(coarse_step),
        tolerance=float(tolerance), dt_s=float(dt_s), overturn_roll_deg=float(overturn_roll_deg),
        chunk_size=chunk_size, name=name, description=description, spec_file=spec_file)


def read_uncertainty_spec(path):
    """Read and check an uncertainty spec (TOML); ValueError naming the field otherwise."""
    path = Path(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise ValueError(f"cannot read spec {str(path)!r}: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise ValueError(f"spec {str(path)!r} is not UTF-8 text: {err}") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"spec {str(path)!r} is not valid TOML: {err}") from None
    try:
        return spec_from_document(document, default_name=path.stem, spec_file=str(path))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def spec_from_document(document, default_name="uncertainty", spec_file=None):
    """An UncertaintySpec from parsed TOML (a dict)."""
    _check_keys(document, TOP_LEVEL_KEYS, "the spec")
    settings = _table(document, "uncertainty")
    _check_keys(settings, SETTINGS_KEYS, "[uncertainty]")
    search = _table(document, "search")
    _check_keys(search, SEARCH_KEYS, "[search]")
    correlation = document.get("correlation")
    if correlation is not None:
        if not isinstance(correlation, dict):
            raise ValueError(f"[correlation] must be a table, got {correlation!r}")
        _check_keys(correlation, CORRELATION_KEYS, "[correlation]")
    arguments = dict(settings)
    arguments.setdefault("name", default_name)
    arguments.update(search)
    return uncertainty_spec(_table(document, "parameters"), fixed=_table(document, "fixed"),
                            correlation=correlation, spec_file=spec_file, **arguments)


def _fixed(fixed, kind, parameters):
    if not isinstance(fixed, dict):
        raise ValueError(f"[fixed] must be a table of name = value, got {fixed!r}")
    out = {}
    for name, value in fixed.items():
        kind.check_parameter(name, f"fixed.{name}")
        if name in parameters:
            raise ValueError(f"fixed.{name}: the parameter is also uncertain ([parameters.{name}]); give one")
        out[name] = _number(value, f"fixed.{name}")
    return out


def _correlation(correlation, names, method):
    if method != "monte_carlo":
        raise ValueError(f"correlation: Sobol' and Morris indices assume independent parameters; "
                         f"[correlation] applies to method 'monte_carlo' only (this spec: {method!r})")
    if not isinstance(correlation, dict):
        raise ValueError(f"correlation must be a table with parameters and rank_matrix, got {correlation!r}")
    for key in CORRELATION_KEYS:
        if key not in correlation:
            raise ValueError(f"correlation.{key} is required")
    chosen = correlation["parameters"]
    if not isinstance(chosen, (list, tuple)) or len(chosen) < 2:
        raise ValueError(f"correlation.parameters must list at least two uncertain parameters, got {chosen!r}")
    for name in chosen:
        if name not in names:
            raise ValueError(f"correlation.parameters: {name!r} is not an uncertain parameter "
                             f"(uncertain: {', '.join(names)})")
    if len(set(chosen)) != len(chosen):
        raise ValueError(f"correlation.parameters lists a parameter twice: {list(chosen)!r}")
    matrix = correlation["rank_matrix"]
    k = len(chosen)
    if (not isinstance(matrix, (list, tuple)) or len(matrix) != k
            or any(not isinstance(row, (list, tuple)) or len(row) != k for row in matrix)):
        raise ValueError(f"correlation.rank_matrix must be a {k} x {k} array (one row and column per "
                         f"correlation.parameters entry), got {matrix!r}")
    values = np.array([[_number(v, "correlation.rank_matrix") for v in row] for row in matrix])
    if not np.array_equal(values, values.T):
        raise ValueError("correlation.rank_matrix must be symmetric")
    if not np.all(np.diag(values) == 1.0):
        raise ValueError(f"correlation.rank_matrix must have 1 on its diagonal, got {np.diag(values).tolist()!r}")
    if np.any(np.abs(values) > 1):
        raise ValueError("correlation.rank_matrix entries must be in [-1, 1]")
    smallest = float(np.linalg.eigvalsh(values).min())
    if not smallest > 1e-10:
        raise ValueError(f"correlation.rank_matrix is not positive definite (smallest eigenvalue "
                         f"{smallest:.3g})")
    normal = gaussian_copula_matrix(values)
    smallest = float(np.linalg.eigvalsh(normal).min())
    if not smallest > 1e-10:
        raise ValueError(f"correlation.rank_matrix: its Gaussian-copula matrix 2 sin(pi r / 6) is not "
                         f"positive definite (smallest eigenvalue {smallest:.3g})")
    return tuple(chosen), tuple(tuple(float(v) for v in row) for row in values)


def gaussian_copula_matrix(rank_matrix):
    """Correlation of the normal scores that gives Spearman correlations ``rank_matrix``.

    For a bivariate normal pair, Spearman's rho_s = (6 / pi) arcsin(rho / 2) (Pearson 1907;
    Kruskal 1958), so rho = 2 sin(pi rho_s / 6).
    """
    return 2.0 * np.sin(np.pi * np.asarray(rank_matrix, dtype=float) / 6.0)


def _maneuver(entry, i, dt_s):
    where = f"uncertainty.maneuvers[{i}]"
    if isinstance(entry, dict):
        keys = ("name", "times_s", "left", "right", "description")
        _check_keys(entry, keys, where)
        for key in keys[:4]:
            if key not in entry:
                raise ValueError(f"{where}: an inline plan needs {key!r}")
        try:
            entry = Plan(str(entry["name"]), tuple(float(v) for v in entry["times_s"]),
                         tuple(float(v) for v in entry["left"]), tuple(float(v) for v in entry["right"]),
                         str(entry.get("description", "")))
        except (TypeError, ValueError):
            raise ValueError(f"{where}: times_s, left and right must be arrays of numbers") from None
    if not isinstance(entry, (str, Plan)):
        raise ValueError(f"{where} must be a plan name or an inline plan table, got {entry!r}")
    return resolve_plan(entry, dt_s, where)


def _table(document, key):
    value = document.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"[{key}] must be a table, got {value!r}")
    return value


def _check_keys(table, allowed, label):
    for key in table:
        if key not in allowed:
            raise ValueError(f"unknown key {key!r} in {label}; known keys: {', '.join(allowed)}")


def _sequence(value, where):
    if isinstance(value, (str, dict, Plan)):
        return (value,)
    try:
        return tuple(value)
    except TypeError:
        raise ValueError(f"{where} must be an array, got {value!r}") from None


def _integer(value, where, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{where} must be an integer >= {minimum}, got {value!r}")


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    return float(value)
