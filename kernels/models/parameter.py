"""A model variant's parameter: name (with its unit in it), unit, default, source, range."""

import math
from dataclasses import dataclass

DOMAINS = {
    "any": ("finite", lambda v: True),
    "positive": ("> 0", lambda v: v > 0),
    "non_negative": (">= 0", lambda v: v >= 0),
    "slope": ("in (-90, 90)", lambda v: abs(v) < 90),
}
"""Range name -> (how a message states it, test of a finite value)."""


@dataclass(frozen=True)
class Parameter:
    """One per-vehicle parameter of a model variant.

    ``name`` carries the unit (``tire_stiffness_lbf_per_in``); ``unit`` states it alone;
    ``default`` is in that unit; ``source`` says where the default comes from;
    ``domain`` is a key of ``DOMAINS``.
    """

    name: str
    unit: str
    default: float
    source: str
    domain: str = "any"

    def __post_init__(self):
        if self.domain not in DOMAINS:
            raise ValueError(f"parameter {self.name!r}: unknown domain {self.domain!r}")

    def check(self, value, where=""):
        """Raise ValueError naming the parameter unless value is finite and in its range."""
        suffix = f" ({where})" if where else ""
        if not math.isfinite(value):
            raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}{suffix}")
        text, inside = DOMAINS[self.domain]
        if not inside(value):
            raise ValueError(f"parameter {self.name!r} must be {text}, got {value!r}{suffix}")
