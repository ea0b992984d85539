"""DC motor law of the thesis (listing ``sixwh_yd.m``)."""

from numba import njit


@njit(inline="always", error_model="numpy")
def motor_torque(stall_torque_in_lbf, throttle, wheel_speed_rps, no_load_speed_rps):
    """Motor torque on a wheel triplet, in*lbf: T_max (throttle - omega / omega_max)."""
    return stall_torque_in_lbf * (throttle - wheel_speed_rps / no_load_speed_rps)
