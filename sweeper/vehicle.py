"""Vehicle parameter sets: the thesis defaults plus named overrides, checked at the edge."""

import math

from kernels.layout import PARAM_NAMES

from .thesis_vehicle import thesis_defaults

PARAMETER_ALIASES = {
    "cg_height_above_axle_in": ("cg_z_in", lambda height_in: -height_in),
}
"""Convenience names that set a kernel parameter: name -> (parameter, value -> parameter value).

``cg_height_above_axle_in`` is the height of G above the axle plane, positive up
(the listing's ``cg_z_in`` is measured in the body frame, z down).
"""

_POSITIVE = (
    "chassis_mass_lbm", "chassis_roll_inertia_lbm_in2", "chassis_pitch_inertia_lbm_in2",
    "chassis_yaw_inertia_lbm_in2", "left_wheels_inertia_lbm_in2", "right_wheels_inertia_lbm_in2",
    "tire_radius_in", "tire_stiffness_lbf_per_in", "traction_saturation_slip_ips",
    "lateral_saturation_speed_ips", "rolling_resistance_saturation_speed_ips",
    "motor_no_load_speed_rpm", "gravity_ips2",
)
_NON_NEGATIVE = (
    "tire_damping_lbf_s_per_in", "tire_adhesion_coeff", "tire_rolling_resistance_coeff",
    "motor_stall_torque_in_lbf",
)


def parameter_names():
    """Every accepted parameter name: the kernel's, then the aliases."""
    return tuple(PARAM_NAMES) + tuple(PARAMETER_ALIASES)


def vehicle_parameters(overrides=None, where=""):
    """The thesis vehicle with ``overrides`` applied, as {parameter name: value}.

    Raises ValueError naming the parameter and the value for an unknown name, a
    non-finite value, or a value outside its physical range. ``where`` (for example
    "rollout 12") is added to the message.
    """
    params = thesis_defaults()
    suffix = f" ({where})" if where else ""
    overrides = overrides or {}
    for alias, (target, _) in PARAMETER_ALIASES.items():
        if alias in overrides and target in overrides:
            raise ValueError(f"parameters {alias!r} and {target!r} set the same quantity; "
                             f"give one of them{suffix}")
    for name, value in overrides.items():
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} must be a number, got {value!r}{suffix}") from None
        if name in PARAMETER_ALIASES:
            target, convert = PARAMETER_ALIASES[name]
            if not math.isfinite(value):
                raise ValueError(f"parameter {name!r} must be finite, got {value!r}{suffix}")
            params[target] = convert(value)
        elif name in params:
            params[name] = value
        else:
            raise ValueError(
                f"unknown parameter {name!r}{suffix}; valid names: {', '.join(parameter_names())}")
    check_parameters(params, where)
    return params


def check_parameters(params, where=""):
    """Raise ValueError if a parameter set is not physical; the message names the field."""
    suffix = f" ({where})" if where else ""
    for name in PARAM_NAMES:
        value = params[name]
        if not math.isfinite(value):
            raise ValueError(f"parameter {name!r} must be finite, got {value!r}{suffix}")
    for name in _POSITIVE:
        if not params[name] > 0:
            raise ValueError(f"parameter {name!r} must be > 0, got {params[name]!r}{suffix}")
    for name in _NON_NEGATIVE:
        if not params[name] >= 0:
            raise ValueError(f"parameter {name!r} must be >= 0, got {params[name]!r}{suffix}")
    if not abs(params["ground_slope_deg"]) < 90:
        raise ValueError(
            f"parameter 'ground_slope_deg' must be in (-90, 90), got {params['ground_slope_deg']!r}{suffix}")
    for side in ("left", "right"):
        norm = math.sqrt(sum(params[f"{side}_axle_dir_{a}"] ** 2 for a in "xyz"))
        if norm == 0:
            raise ValueError(f"parameters '{side}_axle_dir_x/y/z' must not all be 0{suffix}")
    sink_in = params["chassis_mass_lbm"] / (6 * params["tire_stiffness_lbf_per_in"])
    if not sink_in < params["tire_radius_in"]:
        raise ValueError(
            f"static tire sink chassis_mass_lbm / (6 tire_stiffness_lbf_per_in) = {sink_in:g} in "
            f"must be below tire_radius_in = {params['tire_radius_in']:g} in{suffix}")
