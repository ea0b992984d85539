"""What a sample computes: the critical speeds of the vehicle, or a test function.

A response turns a block of samples (one row of parameter values each) into a table
of outputs, and says which scalar quantities the analysis looks at. The pipeline
(sampling, chunks, folders, Monte Carlo and SALib analyses) is the same for every
response, so the Ishigami function checks the very code that analyses the vehicle.

``critical_speed``
    For every sample and maneuver, the critical-throttle search
    (``sweeper.find_critical_throttles``) of every event. One row per (sample,
    maneuver); per event ``E``: ``E_outcome`` (found, no_event, below_range),
    ``E_critical_throttle``, ``E_critical_throttle_tolerance``,
    ``E_critical_commanded_axle_speed_rpm`` (null unless found), ``E_non_monotone``,
    ``E_n_diverged_probes``; then ``search_low_axle_speed_rpm`` and
    ``search_limit_axle_speed_rpm`` (the searched range in rpm, which moves with the
    sample's ``motor_no_load_speed_rpm``) and ``n_rollouts`` (rollouts the search ran
    for this sample and maneuver).
``ishigami``
    SALib's Ishigami-Homma function y = sin x1 + 7 sin^2 x2 + 0.1 x3^4 sin x1 of the
    parameters ``x1``, ``x2``, ``x3``: one row per sample, output ``y``.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa

from ..analysis.search import Configuration, find_critical_throttles
from ..model.vehicle import parameter_names, vehicle_parameters


@dataclass
class Quantity:
    """One scalar output of every sample, for the analyses.

    ``value``: the output (NaN where the event did not occur in the searched range);
    ``outcome``: "found", "no_event" (above ``high_limit``) or "below_range" (at or
    below ``low_limit``); all three arrays have one entry per sample.
    """

    label: str
    maneuver: str
    event: str
    unit: str
    value: np.ndarray
    outcome: np.ndarray
    low_limit: np.ndarray
    high_limit: np.ndarray

    @property
    def n(self):
        return self.value.size

    def censored(self):
        """The value, with a sample that shows no event in range set to the top of the range it
        searched (a lower bound of its critical speed), and one that shows it at the lowest probe
        set to the bottom of the range (an upper bound): the output of the Sobol' and Morris analyses."""
        value = self.value.copy()
        value[self.outcome == "no_event"] = self.high_limit[self.outcome == "no_event"]
        value[self.outcome == "below_range"] = self.low_limit[self.outcome == "below_range"]
        return value

    def indicator(self):
        """1.0 where the event occurred within the searched range, else 0.0."""
        return (self.outcome != "no_event").astype(float)


class CriticalSpeedResponse:
    """The critical-throttle search of every event, per sample and maneuver."""

    name = "critical_speed"
    unit = "rpm"

    @staticmethod
    def check_parameter(name, where):
        if name == "peak_throttle":
            raise ValueError(f"{where}: peak_throttle is what the critical-throttle search finds; it "
                             f"cannot be uncertain here (give the speeds of interest in uncertainty.speeds_rpm)")
        if name not in parameter_names():
            raise ValueError(f"{where}: unknown parameter {name!r}; valid names: {', '.join(parameter_names())}")

    @staticmethod
    def check_samples(spec, values):
        """ValueError naming the first sample with an unphysical parameter set."""
        names = spec.parameter_names
        for i, row in enumerate(values):
            try:
                vehicle_parameters({**spec.fixed, **dict(zip(names, map(float, row)))}, f"sample {i}")
            except ValueError as err:
                raise ValueError(f"{err}; narrow or truncate that parameter's distribution "
                                 f"(parameters.NAME low/high)") from None

    @staticmethod
    def rows_per_sample(spec):
        return len(spec.maneuvers)

    @staticmethod
    def schema(spec):
        fields = [pa.field("sample_id", pa.int64()), pa.field("maneuver", pa.string())]
        fields += [pa.field(name, pa.float64()) for name in spec.parameter_names]
        for event in spec.events:
            fields += [pa.field(f"{event}_outcome", pa.string()),
                       pa.field(f"{event}_critical_throttle", pa.float64()),
                       pa.field(f"{event}_critical_throttle_tolerance", pa.float64()),
                       pa.field(f"{event}_critical_commanded_axle_speed_rpm", pa.float64()),
                       pa.field(f"{event}_non_monotone", pa.bool_()),
                       pa.field(f"{event}_n_diverged_probes", pa.int64())]
        fields += [pa.field("search_low_axle_speed_rpm", pa.float64()),
                   pa.field("search_limit_axle_speed_rpm", pa.float64()),
                   pa.field("n_rollouts", pa.int64())]
        return pa.schema(fields)

    @classmethod
    def evaluate(cls, spec, first, values, n_threads):
        """Search every sample of ``values`` (rows: samples first, first + 1, ...) in every maneuver."""
        names = spec.parameter_names
        configurations = [Configuration(plan, {**spec.fixed, **dict(zip(names, map(float, row)))})
                          for row in values for plan in spec.maneuvers]
        result = find_critical_throttles(configurations, spec.events, spec.throttle_range, spec.coarse_step,
                                         spec.tolerance, spec.dt_s, spec.overturn_roll_deg, n_threads)
        n_rows = len(configurations)
        envelope = result.envelope
        n_maneuvers = len(spec.maneuvers)
        arrays = {
            "sample_id": np.repeat(np.arange(first, first + len(values), dtype=np.int64), n_maneuvers),
            "maneuver": [plan.name for plan in spec.maneuvers] * len(values),
        }
        for j, name in enumerate(names):
            arrays[name] = np.repeat(np.asarray(values[:, j], dtype=float), n_maneuvers)
        for event in spec.events:
            rows = envelope[envelope["event"] == event].sort_values("configuration_id")
            assert rows["configuration_id"].tolist() == list(range(n_rows))
            arrays[f"{event}_outcome"] = rows["outcome"].tolist()
            for column in ("critical_throttle", "critical_throttle_tolerance", "critical_commanded_axle_speed_rpm"):
                arrays[f"{event}_{column}"] = _floats(rows[column])
            arrays[f"{event}_non_monotone"] = rows["non_monotone"].to_numpy(dtype=bool)
            arrays[f"{event}_n_diverged_probes"] = rows["n_diverged_probes"].to_numpy(dtype=np.int64)
        no_load_rpm = _no_load_speed_rpm(spec, values, n_maneuvers)
        arrays["search_low_axle_speed_rpm"] = spec.throttle_range[0] * no_load_rpm
        arrays["search_limit_axle_speed_rpm"] = spec.throttle_range[1] * no_load_rpm
        counts = result.probes.groupby("configuration_id").size()
        arrays["n_rollouts"] = counts.reindex(range(n_rows), fill_value=0).to_numpy(dtype=np.int64)
        schema = cls.schema(spec)
        return pa.Table.from_arrays([_arrow(arrays[f.name], f.type) for f in schema], schema=schema)

    @staticmethod
    def quantities(spec, frame):
        """One Quantity per (maneuver, event): the critical commanded axle speed, rpm."""
        out = []
        for plan in spec.maneuvers:
            rows = frame[frame["maneuver"] == plan.name].sort_values("sample_id")
            for event in spec.events:
                out.append(Quantity(
                    f"{plan.name} {event}", plan.name, event, "rpm",
                    rows[f"{event}_critical_commanded_axle_speed_rpm"].to_numpy(dtype=float, na_value=np.nan),
                    rows[f"{event}_outcome"].to_numpy(dtype=object),
                    rows["search_low_axle_speed_rpm"].to_numpy(dtype=float),
                    rows["search_limit_axle_speed_rpm"].to_numpy(dtype=float)))
        return out


class IshigamiResponse:
    """SALib's Ishigami-Homma test function (A = 7, B = 0.1) of x1, x2, x3."""

    name = "ishigami"
    unit = "1"
    PARAMETERS = ("x1", "x2", "x3")

    @classmethod
    def check_parameter(cls, name, where):
        if name not in cls.PARAMETERS:
            raise ValueError(f"{where}: unknown parameter {name!r}; the ishigami response takes "
                             f"{', '.join(cls.PARAMETERS)}")

    @classmethod
    def check_samples(cls, spec, values):
        if set(spec.parameter_names) != set(cls.PARAMETERS):
            raise ValueError(f"parameters: the ishigami response needs exactly {', '.join(cls.PARAMETERS)}")

    @staticmethod
    def rows_per_sample(spec):
        return 1

    @staticmethod
    def schema(spec):
        fields = [pa.field("sample_id", pa.int64())]
        fields += [pa.field(name, pa.float64()) for name in spec.parameter_names]
        return pa.schema(fields + [pa.field("y", pa.float64())])

    @classmethod
    def evaluate(cls, spec, first, values, n_threads):
        from SALib.test_functions import Ishigami

        order = [spec.parameter_names.index(name) for name in cls.PARAMETERS]
        arrays = [pa.array(np.arange(first, first + len(values), dtype=np.int64))]
        arrays += [pa.array(np.ascontiguousarray(values[:, j], dtype=float)) for j in range(values.shape[1])]
        arrays.append(pa.array(Ishigami.evaluate(values[:, order])))
        return pa.Table.from_arrays(arrays, schema=cls.schema(spec))

    @staticmethod
    def quantities(spec, frame):
        rows = frame.sort_values("sample_id")
        y = rows["y"].to_numpy(dtype=float)
        nan = np.full(y.size, np.nan)
        return [Quantity("ishigami y", "", "y", "1", y, np.full(y.size, "found", dtype=object), nan, nan)]


RESPONSES = {response.name: response for response in (CriticalSpeedResponse, IshigamiResponse)}


def response_named(name):
    return RESPONSES[name]


def _no_load_speed_rpm(spec, values, n_maneuvers):
    """Each row's motor no-load speed, rpm: the sample's, the fixed one, or the thesis vehicle's."""
    name = "motor_no_load_speed_rpm"
    if name in spec.parameter_names:
        speeds = np.asarray(values[:, spec.parameter_names.index(name)], dtype=float)
    else:
        speeds = np.full(len(values), vehicle_parameters(spec.fixed)[name])
    return np.repeat(speeds, n_maneuvers)


def _floats(column):
    return pd.array(column, dtype="Float64").to_numpy(dtype=float, na_value=np.nan)


def _arrow(values, kind):
    if kind == pa.float64():
        # NaN (no event, or a null search value) is stored as a null
        values = np.asarray(values, dtype=float)
        return pa.array(values, kind, mask=np.isnan(values))
    return pa.array(values, kind)
