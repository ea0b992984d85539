"""Marginal distributions of uncertain parameters, each a quantile function on (0, 1).

Every sampling design (Monte Carlo, Saltelli/Sobol', Morris) draws points in the unit
hypercube and maps each coordinate through its parameter's quantile function
(``ppf``), so one definition of a distribution serves every method. Values are in the
parameter's own unit (the unit in its name).

Kinds (the ``distribution`` key of a ``[parameters.NAME]`` table):

- ``normal``: ``mean``, ``sd`` (> 0), optional truncation ``low`` and/or ``high``;
- ``uniform``: ``low`` < ``high``;
- ``triangular``: ``low`` <= ``mode`` <= ``high``, ``low`` < ``high``;
- ``lognormal``: ``median`` (> 0) and ``sigma`` (> 0, the standard deviation of the
  natural logarithm: ``median * exp(sigma)`` is one sigma up);
- ``discrete``: ``values`` (distinct numbers) with ``weights`` (>= 0, summing to 1).
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

KINDS = ("normal", "uniform", "triangular", "lognormal", "discrete")
KEYS = {
    "normal": ("mean", "sd", "low", "high"),
    "uniform": ("low", "high"),
    "triangular": ("low", "mode", "high"),
    "lognormal": ("median", "sigma"),
    "discrete": ("values", "weights"),
}
REQUIRED = {
    "normal": ("mean", "sd"),
    "uniform": ("low", "high"),
    "triangular": ("low", "mode", "high"),
    "lognormal": ("median", "sigma"),
    "discrete": ("values", "weights"),
}
WEIGHT_SUM_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Distribution:
    """One parameter's marginal distribution (see the module docstring for the kinds)."""

    kind: str
    mean: float = None
    sd: float = None
    low: float = None
    high: float = None
    mode: float = None
    median: float = None
    sigma: float = None
    values: tuple = None
    weights: tuple = None
    reason: str = ""

    def ppf(self, u):
        """Quantile function: values (parameter's unit) at probabilities ``u`` in (0, 1)."""
        u = np.asarray(u, dtype=float)
        if self.kind != "discrete":
            return self.frozen().ppf(u)
        cumulative = np.cumsum(self.weights)
        index = np.searchsorted(cumulative, u, side="right")
        return np.asarray(self.values, dtype=float)[np.minimum(index, len(self.values) - 1)]

    def cdf(self, x):
        """P(value <= x), for tests and figures."""
        x = np.asarray(x, dtype=float)
        if self.kind == "discrete":
            values = np.asarray(self.values, dtype=float)
            return np.array([np.sum(np.asarray(self.weights)[values <= v]) for v in np.ravel(x)]).reshape(x.shape)
        return self.frozen().cdf(x)

    def frozen(self):
        """The scipy.stats frozen distribution (not for ``discrete``)."""
        if self.kind == "normal":
            if self.low is None and self.high is None:
                return stats.norm(loc=self.mean, scale=self.sd)
            a = -np.inf if self.low is None else (self.low - self.mean) / self.sd
            b = np.inf if self.high is None else (self.high - self.mean) / self.sd
            return stats.truncnorm(a, b, loc=self.mean, scale=self.sd)
        if self.kind == "uniform":
            return stats.uniform(loc=self.low, scale=self.high - self.low)
        if self.kind == "triangular":
            width = self.high - self.low
            return stats.triang((self.mode - self.low) / width, loc=self.low, scale=width)
        if self.kind == "lognormal":
            return stats.lognorm(self.sigma, scale=self.median)
        raise ValueError("a discrete distribution has no scipy.stats frozen form here")

    def describe(self):
        """A short text such as 'normal(mean 10, sd 1, truncated to [7, 13])'."""
        if self.kind == "normal":
            text = f"normal(mean {self.mean:g}, sd {self.sd:g}"
            if self.low is not None or self.high is not None:
                low = "-inf" if self.low is None else f"{self.low:g}"
                high = "inf" if self.high is None else f"{self.high:g}"
                text += f", truncated to [{low}, {high}]"
            return text + ")"
        if self.kind == "uniform":
            return f"uniform({self.low:g}, {self.high:g})"
        if self.kind == "triangular":
            return f"triangular(low {self.low:g}, mode {self.mode:g}, high {self.high:g})"
        if self.kind == "lognormal":
            return f"lognormal(median {self.median:g}, sigma of ln {self.sigma:g})"
        pairs = ", ".join(f"{v:g}: {w:g}" for v, w in zip(self.values, self.weights))
        return f"discrete({pairs})"

    def to_dict(self):
        keys = ("kind",) + KEYS[self.kind] + ("reason",)
        out = {}
        for key in keys:
            value = getattr(self, key)
            if value is not None:
                out[key] = list(value) if isinstance(value, tuple) else value
        return out


def distribution_from_table(table, where):
    """A checked Distribution from a spec table; ValueError naming ``where.key`` otherwise.

    ``where`` names the table, e.g. ``parameters.cg_height_above_axle_in``.
    """
    if isinstance(table, Distribution):
        table = table.to_dict() | {"distribution": table.kind}
        table.pop("kind")
    if not isinstance(table, dict):
        raise ValueError(f"{where} must be a table with a 'distribution' key, got {table!r}")
    kind = table.get("distribution")
    if kind not in KINDS:
        raise ValueError(f"{where}.distribution must be one of {', '.join(KINDS)}, got {kind!r}")
    allowed = KEYS[kind] + ("distribution", "reason")
    for key in table:
        if key not in allowed:
            raise ValueError(f"unknown key {key!r} in {where} ({kind}); known keys: {', '.join(allowed)}")
    for key in REQUIRED[kind]:
        if key not in table:
            raise ValueError(f"{where}.{key} is required for a {kind} distribution")
    reason = table.get("reason", "")
    if not isinstance(reason, str):
        raise ValueError(f"{where}.reason must be a string, got {reason!r}")
    if kind == "discrete":
        return _discrete(table, where, reason)
    fields = {key: _number(table[key], f"{where}.{key}") for key in KEYS[kind] if key in table}
    if kind == "normal":
        if not fields["sd"] > 0:
            raise ValueError(f"{where}.sd must be > 0, got {fields['sd']!r}")
        low, high = fields.get("low"), fields.get("high")
        if low is not None and high is not None and not low < high:
            raise ValueError(f"{where}.low must be < {where}.high, got low {low!r} >= high {high!r}")
        if low is not None or high is not None:
            # a truncation many sd from the mean leaves the quantile function no mass to place
            mass = (stats.norm.cdf(math.inf if high is None else high, fields["mean"], fields["sd"])
                    - stats.norm.cdf(-math.inf if low is None else low, fields["mean"], fields["sd"]))
            if not mass > 1e-12:
                raise ValueError(f"{where}: the truncation [{low}, {high}] leaves no probability of "
                                 f"normal(mean {fields['mean']:g}, sd {fields['sd']:g})")
        return Distribution(kind, reason=reason, **fields)
    if kind == "uniform":
        if not fields["low"] < fields["high"]:
            raise ValueError(f"{where}.low must be < {where}.high, got low {fields['low']!r} >= "
                             f"high {fields['high']!r}")
    elif kind == "triangular":
        if not fields["low"] < fields["high"]:
            raise ValueError(f"{where}.low must be < {where}.high, got low {fields['low']!r} >= "
                             f"high {fields['high']!r}")
        if not fields["low"] <= fields["mode"] <= fields["high"]:
            raise ValueError(f"{where}.mode must be in [low, high] = [{fields['low']:g}, {fields['high']:g}], "
                             f"got {fields['mode']!r}")
    elif kind == "lognormal":
        if not fields["median"] > 0:
            raise ValueError(f"{where}.median must be > 0, got {fields['median']!r}")
        if not fields["sigma"] > 0:
            raise ValueError(f"{where}.sigma must be > 0, got {fields['sigma']!r}")
    return Distribution(kind, reason=reason, **fields)


def _discrete(table, where, reason):
    values, weights = table["values"], table["weights"]
    for key, items in (("values", values), ("weights", weights)):
        if not isinstance(items, (list, tuple)) or not items:
            raise ValueError(f"{where}.{key} must be a non-empty array of numbers, got {items!r}")
    values = tuple(_number(v, f"{where}.values") for v in values)
    weights = tuple(_number(w, f"{where}.weights") for w in weights)
    if len(values) != len(weights):
        raise ValueError(f"{where}.weights must have one entry per value ({len(values)}), got {len(weights)}")
    if len(set(values)) != len(values):
        raise ValueError(f"{where}.values must be distinct, got {list(values)!r}")
    if any(w < 0 for w in weights):
        raise ValueError(f"{where}.weights must be >= 0, got {list(weights)!r}")
    total = math.fsum(weights)
    if abs(total - 1.0) > WEIGHT_SUM_TOLERANCE:
        raise ValueError(f"{where}.weights must sum to 1, got {list(weights)!r} (sum {total:.12g})")
    return Distribution("discrete", values=values, weights=weights, reason=reason)


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    return float(value)
