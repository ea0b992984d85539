"""The `thesis` model variant: the faithful port of the listing (``sixwh_main03.m``), quirks kept.

Rolling resistance applied (the text says neglected), no w x (J w) term, the tire
normal vertical even on the ramp, no chassis-ground contact (an overturned body falls
through the ground), Euler angles (singular at +-90 deg pitch).
"""

from .body import derivative_block, position_rates_block, project_block
from .layout import N_POSITIONS, N_ROWS, PARAM_NAMES, STATE_NAMES
from .parameters import PARAMETERS, THESIS_DT_S, THESIS_RAMP_SLOPE_DEG, check_parameters
from .state import init_lane

__all__ = [
    "N_POSITIONS", "N_ROWS", "PARAMETERS", "PARAM_NAMES", "STATE_NAMES", "THESIS_DT_S",
    "THESIS_RAMP_SLOPE_DEG", "check_parameters", "derivative_block", "init_lane",
    "position_rates_block", "project_block",
]
