"""Throttle plans (maneuvers) as data: breakpoint times (s) and left/right throttle.

Entries are fractions of the peak throttle: the listing's ``speed`` is the peak, and
every nonzero entry of its plans is ``speed``, so here they are 1.0 and a rollout's
peak throttle multiplies them.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Plan:
    """A throttle plan: ``times_s`` from 0, increasing; ``left``/``right`` per breakpoint."""

    name: str
    times_s: tuple
    left: tuple
    right: tuple
    description: str = ""

    @property
    def duration_s(self):
        return self.times_s[-1]

    def mirrored(self):
        """The same plan with left and right swapped (turns the other way)."""
        return Plan(self.name + "_mirrored", self.times_s, self.right, self.left,
                    f"{self.description} (left and right swapped)")

    def as_arrays(self):
        return (np.asarray(self.times_s, float), np.asarray(self.left, float),
                np.asarray(self.right, float))


LISTING_PLANS = {
    "straight": Plan("straight", (0.0, 2.0, 6.0, 8.0), (0, 1, 1, 1), (0, 1, 1, 1),
                     "plan01: ramp up over 2 s, hold to 8 s (the listing never slows down)"),
    "jturn": Plan("jturn", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0), (0, 1, 1, 1, 1, 0), (0, 1, 1, 1, 0, 0),
                  "plan02: J-turn, up over 1 s, straight to 4 s, right cut to 0 by 5 s, left by 6 s"),
    "lane_change": Plan("lane_change", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0, 8.0),
                        (0, 1, 1, 1, 0, 1, 1), (0, 1, 1, 0, 1, 1, 1),
                        "plan03: S-turn / lane change, 8 s"),
    "sturn_long": Plan("sturn_long", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0, 11.0),
                       (0, 1, 1, 1, 0, 1, 1), (0, 1, 1, 0, 1, 1, 1),
                       "plan04: plan03 held to 11 s"),
}
"""The listing's plan01..plan04 (sixwh_throttle.m), normalized to a peak of 1."""

LISTING_PEAKS = {"straight": 0.87, "jturn": 0.90, "lane_change": 1.02, "sturn_long": 1.02}
"""The ``speed`` each listing plan is built with."""


def plan_names():
    """Names accepted by ``plan_named``: the listing's plans and their mirrored versions."""
    return tuple(LISTING_PLANS) + tuple(f"{name}_mirrored" for name in LISTING_PLANS)


def plan_named(name):
    """The plan called ``name``; a "_mirrored" suffix swaps left and right."""
    if name in LISTING_PLANS:
        return LISTING_PLANS[name]
    if name.endswith("_mirrored") and name[: -len("_mirrored")] in LISTING_PLANS:
        return LISTING_PLANS[name[: -len("_mirrored")]].mirrored()
    raise KeyError(f"unknown maneuver {name!r}; known: {', '.join(plan_names())}")
