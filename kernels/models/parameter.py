"""A model variant's parameter: name (with its unit in it), unit, default, source, range."""

import math
from dataclasses import dataclass

DOMAINS = {
    "any": ("finite", lambda v: True),
    "positive": ("> 0", lambda v: v > 0),
    "non_negative": (">= 0", lambda v: v >= 0),
    "slope": ("in (-90, 90)", lambda v: abs(v) < 90),
    "choice": ("one of its choices", None),  # tested against Parameter.choices
}
"""Range name -> (how a message states it, test of a finite value)."""


@dataclass(frozen=True)
class Parameter:
    """One per-vehicle parameter of a model variant.

    ``name`` carries the unit (``tire_stiffness_lbf_per_in``); ``unit`` states it alone;
    ``default`` is in that unit; ``source`` says where the default comes from;
    ``domain`` is a key of ``DOMAINS``. An option (domain "choice") has the names of its
    ``choices``; its value is the position of the chosen one (0, 1, ...), and
    ``code_of`` turns a name into that position.
    """

    name: str
    unit: str
    default: float
    source: str
    domain: str = "any"
    choices: tuple = ()

    def __post_init__(self):
        if self.domain not in DOMAINS:
            raise ValueError(f"parameter {self.name!r}: unknown domain {self.domain!r}")
        if (self.domain == "choice") != bool(self.choices):
            raise ValueError(f"parameter {self.name!r}: choices go with the domain 'choice'")

    def code_of(self, value, where=""):
        """The float value of a choice given by name or code; other values pass unchanged."""
        if self.choices and isinstance(value, str):
            if value not in self.choices:
                suffix = f" ({where})" if where else ""
                raise ValueError(f"parameter {self.name!r} must be one of {', '.join(self.choices)}, "
                                 f"got {value!r}{suffix}")
            return float(self.choices.index(value))
        return value

    def check(self, value, where=""):
        """Raise ValueError naming the parameter unless value is finite and in its range."""
        suffix = f" ({where})" if where else ""
        if not math.isfinite(value):
            raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}{suffix}")
        if self.choices:
            if value not in range(len(self.choices)):
                raise ValueError(f"parameter {self.name!r} must be one of "
                                 f"{', '.join(f'{c} ({i})' for i, c in enumerate(self.choices))}, "
                                 f"got {value!r}{suffix}")
            return
        text, inside = DOMAINS[self.domain]
        if not inside(value):
            raise ValueError(f"parameter {self.name!r} must be {text}, got {value!r}{suffix}")
