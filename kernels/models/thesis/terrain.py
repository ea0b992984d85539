"""The ground of the thesis model (listing ``sixwh_tire.m``): flat, or its 2-degree ramp."""

from numba import njit

from ...flags import FAST


@njit(inline="always", **FAST)
def ground_z_below(x_in, tan_slope):
    """Height (in, global, z down) of the ground straight below a point at x (in).

    The listing's ramp rises along +x: z = -tan(slope) x; a slope of 0 is its flat
    ground z = 0. The contact point is this point straight below the hub, so the tire
    normal stays vertical even on the ramp, and gravity stays vertical too.
    """
    return -tan_slope * x_in
