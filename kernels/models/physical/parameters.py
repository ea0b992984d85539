"""Parameters of the `physical` variant: the thesis vehicle, its options, and what the
options need (tire width, rim stop, hull, initial conditions).

Every thesis parameter keeps its name, default and source. The options are choices
(see ``Parameter.choices``); each defaults to the physical choice, and choice 0 of every
option is the listing's behaviour, so with every option at 0 this variant is the
listing (apart from its attitude, chosen by the variant's name).
"""

import math

from ..parameter import Parameter
from ..thesis.parameters import PARAMETERS as THESIS_PARAMETERS

_THESIS = {p.name: p for p in THESIS_PARAMETERS}

OPTIONS = (
    Parameter("option_tire_normal", "choice", 1.0,
              "listing: -rho/|rho|, vertical, reversing when the hub is below the ground; "
              "ground: the ground's normal, never reversing", "choice", ("listing", "ground")),
    Parameter("option_unilateral_tire", "choice", 1.0,
              "off: k (R - Re) - c v_n as the listing (the damper can pull); on: never below 0",
              "choice", ("off", "on")),
    Parameter("option_rim_stop", "choice", 1.0,
              "on: a stiff spring-damper beyond rim_stop_deflection_in keeps the hub off the ground",
              "choice", ("off", "on")),
    Parameter("option_tire_shape", "choice", 1.0,
              "sphere: the listing's (radius R in every direction); torus: 8 in x 2 in tire with a "
              "round 1 in shoulder (default: its contact point moves continuously as the tire "
              "leans, and it has a sidewall to land on); disc: 8 in x 2 in cylinder, square shoulder",
              "choice", ("sphere", "torus", "disc")),
    Parameter("option_gyroscopic", "choice", 1.0,
              "on: w x H for the chassis with the wheels' spin momentum, and the wheels' "
              "reaction to the chassis's angular acceleration", "choice", ("off", "on")),
    Parameter("option_hull_contact", "choice", 1.0,
              "on: the hull box's corners meet the ground (penalty spring-damper, Coulomb friction)",
              "choice", ("off", "on")),
)
"""The variant's options, choice 0 the listing's."""

OPTION_NAMES = tuple(p.name for p in OPTIONS)

EXTRA = (
    Parameter("tire_width_in", "in", 2.0, "Appendix A: unloaded tire width = 2 in", "positive"),
    Parameter("rim_stop_deflection_in", "in", 3.0,
              "assumed (the thesis gives no rim): the stop engages at 3 of the tire's 4 in of "
              "radius (a 2 in rim), scaled by the tire's extent below the hub when it leans",
              "positive"),
    Parameter("rim_stop_stiffness_lbf_per_in", "lbf/in", 1000.0,
              "assumed: 100 times the listing's tire stiffness", "positive"),
    Parameter("rim_stop_damping_lbf_s_per_in", "lbf*s/in", 3.0,
              "assumed: 10 times the listing's tire damping (keeps the stop from bouncing)",
              "non_negative"),
    Parameter("hull_rear_x_in", "in", -25.125,
              "Appendix A: 30 in long, centred on the middle axle (x = -10.125)"),
    Parameter("hull_front_x_in", "in", 4.875, "Appendix A: 30 in long, centred on the middle axle"),
    Parameter("hull_left_y_in", "in", -6.0, "Appendix A: 12 in wide, centred"),
    Parameter("hull_right_y_in", "in", 6.0, "Appendix A: 12 in wide, centred"),
    Parameter("hull_top_z_in", "in", -12.0,
              "chosen (z down): 12 in above the axle plane, 2 in above the thesis's G (10 in above "
              "the axles); Appendix A's 7 in body could not hold that G"),
    Parameter("hull_bottom_z_in", "in", 1.0,
              "chosen: 1 in below the axle plane, 2 in of ground clearance at ride height"),
    Parameter("hull_stiffness_lbf_per_in", "lbf/in", 1000.0,
              "assumed penalty stiffness per corner: 0.015 in of sink at rest on 4 corners",
              "positive"),
    Parameter("hull_damping_lbf_s_per_in", "lbf*s/in", 5.0,
              "assumed per corner: damping ratio ~0.4 on 4 corners", "non_negative"),
    Parameter("hull_friction_coeff", "1", 0.5, "assumed: plastic or aluminium on pavement",
              "non_negative"),
    Parameter("hull_friction_saturation_speed_ips", "in/s", 10.0,
              "chosen: regularized Coulomb friction reaches its full value at 10 in/s. Below it the "
              "friction is a damper of rate mu f g_c / (m V); with 1 in/s an impact's corner load "
              "took that rate past rk4's stability limit at 1 ms (2.8/dt) and a wheelie's landing "
              "amplified rounding by 1e12; at 10 in/s the rate stays below 1/dt up to 1200 lbf",
              "positive"),
    Parameter("initial_height_in", "in", 0.0,
              "G starts at its upright static ride height raised by this (a drop test)"),
    Parameter("initial_roll_deg", "deg", 0.0, "initial roll about G (180: upside down)"),
    Parameter("initial_pitch_deg", "deg", 0.0, "initial pitch about G"),
    Parameter("initial_wx_rad_per_s", "rad/s", 0.0, "initial body-fixed angular velocity, x"),
    Parameter("initial_wy_rad_per_s", "rad/s", 0.0, "initial body-fixed angular velocity, y"),
    Parameter("initial_wz_rad_per_s", "rad/s", 0.0, "initial body-fixed angular velocity, z"),
)
"""What the options need, and the initial conditions (level, at rest by default)."""

_GRAVITY = _THESIS["gravity_ips2"]
PARAMETERS = (
    *(Parameter(p.name, p.unit, p.default, p.source, "non_negative") if p is _GRAVITY else p
      for p in THESIS_PARAMETERS),
    *OPTIONS,
    *EXTRA,
)
"""Every parameter of the `physical` variants: the thesis's (gravity may be 0, for a
free body), the options, then the rest."""

PARAM_NAMES = tuple(p.name for p in PARAMETERS)


def check_parameters(params, where=""):
    """Raise ValueError if a `physical` parameter set is not physical beyond each
    parameter's own range; the message names the field."""
    suffix = f" ({where})" if where else ""
    for side in ("left", "right"):
        norm = math.sqrt(sum(params[f"{side}_axle_dir_{a}"] ** 2 for a in "xyz"))
        if not abs(norm - 1.0) <= 1e-9:
            raise ValueError(f"parameters '{side}_axle_dir_x/y/z' must be a unit vector, got length "
                             f"{norm:.12g}{suffix}")
    radius = params["tire_radius_in"]
    if not params["rim_stop_deflection_in"] < radius:
        raise ValueError(f"parameter 'rim_stop_deflection_in' = {params['rim_stop_deflection_in']:g} in "
                         f"must be below tire_radius_in = {radius:g} in{suffix}")
    if not params["tire_width_in"] < 2 * radius:
        raise ValueError(f"parameter 'tire_width_in' = {params['tire_width_in']:g} in must be below "
                         f"the tire's diameter 2 tire_radius_in = {2 * radius:g} in{suffix}")
    for low, high in (("hull_rear_x_in", "hull_front_x_in"), ("hull_left_y_in", "hull_right_y_in"),
                      ("hull_top_z_in", "hull_bottom_z_in")):
        if not params[high] > params[low]:
            raise ValueError(f"hull extent {high} - {low} = {params[high] - params[low]:g} in "
                             f"must be positive{suffix}")
    for axis, low, high in (("x", "hull_rear_x_in", "hull_front_x_in"), ("y", "hull_left_y_in", "hull_right_y_in"),
                            ("z", "hull_top_z_in", "hull_bottom_z_in")):
        g = params[f"cg_{axis}_in"]
        if not params[low] < g < params[high]:
            raise ValueError(
                f"the hull must enclose G: cg_{axis}_in = {g:g} in is not between {low} = "
                f"{params[low]:g} and {high} = {params[high]:g} in (body axes from D, z down); "
                f"move the hull's side or G{suffix}")
    sink_in = params["chassis_mass_lbm"] / (6 * params["tire_stiffness_lbf_per_in"])
    if not sink_in < radius:
        raise ValueError(
            f"static tire sink chassis_mass_lbm / (6 tire_stiffness_lbf_per_in) = {sink_in:g} in "
            f"must be below tire_radius_in = {radius:g} in{suffix}")
