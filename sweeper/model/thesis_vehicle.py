"""The thesis vehicle's parameter values, as the `thesis` model variant defines them.

The values, their units, ranges and origins (and where Appendix A of the thesis says
otherwise) live with the variant, in ``kernels.models.thesis.parameters``.
"""

from kernels.models import variant
from kernels.models.thesis.parameters import THESIS_DT_S, THESIS_RAMP_SLOPE_DEG

THESIS_VEHICLE = {p.name: (p.default, p.source) for p in variant("thesis").parameters}
"""Parameter name -> (listing value, origin)."""

__all__ = ["THESIS_DT_S", "THESIS_RAMP_SLOPE_DEG", "THESIS_VEHICLE", "thesis_defaults"]


def thesis_defaults():
    """Parameter name -> listing value, in the parameter's unit."""
    return variant("thesis").defaults()
