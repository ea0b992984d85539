"""The `physical` model variants: the thesis vehicle kept a vehicle through a rollover.

Every change from the listing is a named option (docs/physical.md): the attitude (a
unit quaternion, `physical`, or the listing's Euler angles, `physical_euler_angles`),
the tire's contact normal, a unilateral normal force, a rim stop, the tire's shape,
the gyroscopic terms, and the hull's contact with the ground.
"""

from .body import build
from .layout import N_ROWS, PARAM_NAMES, state_names
from .parameters import OPTION_NAMES, OPTIONS, PARAMETERS, check_parameters
from .state import build_init_lane

ATTITUDES = ("quaternion", "euler_angles")


def kernels(attitude):
    """{derivative, position_rates, project, init_lane} of the variant with this attitude."""
    derivative, position_rates, project = build(attitude)
    return {"derivative": derivative, "position_rates": position_rates, "project": project,
            "init_lane": build_init_lane(attitude)}


__all__ = ["ATTITUDES", "N_ROWS", "OPTIONS", "OPTION_NAMES", "PARAMETERS", "PARAM_NAMES",
           "check_parameters", "kernels", "state_names"]
