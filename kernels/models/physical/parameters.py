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
    Parameter("option_rolling_direction", "choice", 1.0,
              "listing: -(w x rho) of the wheels' whole angular velocity, chassis rates included "
              "(a still vehicle that rolls or yaws rolls its tires sideways); tread: along the "
              "tread, u x n, at the tread's speed", "choice", ("listing", "tread")),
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

N_PLANKS = 4
"""Planks a terrain can carry (``terrain_plank1_*`` ... ``terrain_plank4_*``)."""

TERRAIN = (
    Parameter("terrain_cross_slope_deg", "deg", 0.0,
              "the plane rises toward +y (the vehicle's right at heading 0) at this angle: its height "
              "is x tan(ground_slope_deg) + y tan(terrain_cross_slope_deg) (ground_slope_deg is its "
              "grade, the listing's ramp)", "slope"),
    Parameter("terrain_tilt_rate_deg_per_s", "deg/s", 0.0,
              "a tilt table: the cross-slope grows at this rate from terrain_cross_slope_deg (the "
              "plane turns about the x axis, and the tires and hull feel its motion; no grade)"),
    Parameter("terrain_heightfield", "choice", 0.0,
              "on: the ground is the batch's heightfield (a grid of heights, bilinear; given as a "
              "terrain of kind heightfield, see sweeper.model.terrain) instead of the plane",
              "choice", ("off", "on")),
    Parameter("terrain_friction_scale", "1", 1.0,
              "the terrain's friction relative to the pavement the thesis's coefficients are for: "
              "multiplies tire_adhesion_coeff and hull_friction_coeff", "non_negative"),
    *(parameter for i in range(1, N_PLANKS + 1) for parameter in (
        Parameter(f"terrain_plank{i}_height_in", "in", 0.0,
                  f"plank {i}: height above the plane (0: no plank {i})", "non_negative"),
        Parameter(f"terrain_plank{i}_width_in", "in", 6.0,
                  f"plank {i}: width across it, along the plane", "positive"),
        Parameter(f"terrain_plank{i}_edge_radius_in", "in", 0.25,
                  f"plank {i}: radius of its two top edges (0: square; at most its height and "
                  f"half its width)", "non_negative"),
        Parameter(f"terrain_plank{i}_x_in", "in", 0.0,
                  f"plank {i}: where its centre line crosses the x axis (the path at heading 0)"),
        Parameter(f"terrain_plank{i}_angle_deg", "deg", 0.0,
                  f"plank {i}: angle of its centre line to the crosswise (y) direction, toward +x "
                  f"at +y (0: straight across the path)", "slope"),
    )),
)
"""The terrain the vehicle drives on: a plane (grade, cross-slope, tilting) with planks on it.
``sweeper.model.terrain`` builds these from a terrain description."""
TERRAIN_NAMES = tuple(p.name for p in TERRAIN) + ("ground_slope_deg",)

DRIVE = (
    Parameter("drive", "choice", 0.0,
              "throttle: the plan is the motors' throttle (the listing's motor law); torque: the "
              "plan is each side's motor torque in in*lbf (the thesis's Adams runs), times the "
              "rollout's peak", "choice", ("throttle", "torque")),
)

_GRAVITY = _THESIS["gravity_ips2"]
PARAMETERS = (
    *(Parameter(p.name, p.unit, p.default, p.source, "non_negative") if p is _GRAVITY else p
      for p in THESIS_PARAMETERS),
    *OPTIONS,
    *EXTRA,
    *TERRAIN,
    *DRIVE,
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
    _check_terrain(params, suffix)
    sink_in = params["chassis_mass_lbm"] / (6 * params["tire_stiffness_lbf_per_in"])
    if not sink_in < radius:
        raise ValueError(
            f"static tire sink chassis_mass_lbm / (6 tire_stiffness_lbf_per_in) = {sink_in:g} in "
            f"must be below tire_radius_in = {radius:g} in{suffix}")


def plank_names(i):
    """Parameter names of plank i (1-based)."""
    return tuple(f"terrain_plank{i}_{field}" for field in ("height_in", "width_in", "edge_radius_in",
                                                            "x_in", "angle_deg"))


def _check_terrain(params, suffix):
    planks = [i for i in range(1, N_PLANKS + 1) if params[f"terrain_plank{i}_height_in"] > 0]
    for i in planks:
        height, width, radius = (params[f"terrain_plank{i}_{f}"] for f in ("height_in", "width_in",
                                                                          "edge_radius_in"))
        if not radius <= min(height, 0.5 * width):
            raise ValueError(f"parameter 'terrain_plank{i}_edge_radius_in' = {radius:g} in must be at "
                             f"most the plank's height ({height:g} in) and half its width "
                             f"({0.5 * width:g} in){suffix}")
    listing_ground = params["option_tire_normal"] == 0.0
    tilting = params["terrain_tilt_rate_deg_per_s"] != 0.0
    if listing_ground and (planks or tilting or params["terrain_cross_slope_deg"] != 0.0):
        what = (f"terrain_plank{planks[0]}_height_in" if planks else
                "terrain_tilt_rate_deg_per_s" if tilting else "terrain_cross_slope_deg")
        raise ValueError(f"parameter {what!r}: option_tire_normal = listing has the listing's ground "
                         f"only (flat, or its ramp ground_slope_deg); use option_tire_normal = ground"
                         f"{suffix}")
    if params["terrain_heightfield"] != 0.0:
        for name in ("ground_slope_deg", "terrain_cross_slope_deg", "terrain_tilt_rate_deg_per_s"):
            if params[name] != 0.0:
                raise ValueError(f"parameter {name!r}: a heightfield is the whole ground (no plane, tilt "
                                 f"or planks under it){suffix}")
        if planks:
            raise ValueError(f"parameter 'terrain_plank{planks[0]}_height_in': a heightfield is the whole "
                             f"ground (no plane, tilt or planks under it){suffix}")
        if listing_ground:
            raise ValueError(f"parameter 'terrain_heightfield': option_tire_normal = listing has the "
                             f"listing's ground only; use option_tire_normal = ground{suffix}")
    if tilting and params["ground_slope_deg"] != 0.0:
        raise ValueError(f"parameter 'terrain_tilt_rate_deg_per_s': a tilt table turns about the x "
                         f"axis and has no grade (ground_slope_deg = {params['ground_slope_deg']:g}){suffix}")
    if tilting and planks:
        raise ValueError(f"parameter 'terrain_tilt_rate_deg_per_s': a tilting plane carries no planks "
                         f"(terrain_plank{planks[0]}_height_in > 0){suffix}")
