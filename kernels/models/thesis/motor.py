"""DC motor law of the thesis (listing ``sixwh_yd.m``)."""

from numba import njit

from ...flags import FAST


@njit(inline="always", **FAST)
def motor_torque(stall_torque_in_lbf, throttle, wheel_speed_rps, inv_no_load_speed_s):
    """Motor torque on a wheel triplet, in*lbf: T_max (throttle - omega / omega_max).

    ``inv_no_load_speed_s`` is 1 / omega_max, s/rad.
    """
    return stall_torque_in_lbf * (throttle - wheel_speed_rps * inv_no_load_speed_s)
