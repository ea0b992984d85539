"""The thesis vehicle: every quantity ``sixwh_ini.m`` sets, as per-vehicle parameters.

This is the one place the listing's values live; each comes with its unit, the
range a physical vehicle allows, and where it comes from.

Where Appendix A of the thesis says otherwise (the listing is the reference):
- tire mass 2.5 lbm and tire J 11.8 lbm*in^2 (listing: 3 lbm, 24 lbm*in^2), so the
  triplet inertias differ;
- chassis pitch inertia 4745 lbm*in^2 (the listing subtracts JL + JR: 4601);
- the text says rolling resistance was neglected; the listing applies 0.15.

Quantities the listing sets but never uses: ``motor.T_drag`` (10 in*lbf*s, every line
using it is commented out); the Pacejka coefficients ``tire.trac/lat/rr`` (computed,
used only in commented-out lines); ``mu_r_steer`` (0: the steering moment is
computed but never applied).
"""

import math

from ..parameter import Parameter
from .layout import PARAM_NAMES

# Values the listing derives, computed the way it does.
_TIRE_RADIUS_IN = 8 / 2  # tire.D / 2
_TIRE_MASS_LBM = 3.0
_TIRE_INERTIA_LBM_IN2 = _TIRE_MASS_LBM * _TIRE_RADIUS_IN * _TIRE_RADIUS_IN / 2  # 24
_TRIPLET_INERTIA_LBM_IN2 = 3 * _TIRE_INERTIA_LBM_IN2 + 0  # JL = JR = 72
_CHASSIS_MASS_LBM = 60.0
_JXX = _CHASSIS_MASS_LBM * (12 * 12 + 7 * 7) / 12  # 965
_JYY = _CHASSIS_MASS_LBM * (30 * 30 + 7 * 7) / 12 - _TRIPLET_INERTIA_LBM_IN2 - _TRIPLET_INERTIA_LBM_IN2
_JZZ = _CHASSIS_MASS_LBM * (30 * 30 + 12 * 12) / 12  # 5220

_HUBS_IN = {  # chassis.sH**wrtD2_D2: hub positions from the design point D (front axle midline)
    "LF": (0.0, -8.0, 0.0), "LM": (-10.125, -8.0, 0.0), "LA": (-20.25, -8.0, 0.0),
    "RF": (0.0, 8.0, 0.0), "RM": (-10.125, 8.0, 0.0), "RA": (-20.25, 8.0, 0.0),
}

PARAMETERS = (
    Parameter("chassis_mass_lbm", "lbm", _CHASSIS_MASS_LBM, "chassis.m2 = 60 (chassis and tires)", "positive"),
    Parameter("chassis_roll_inertia_lbm_in2", "lbm*in^2", _JXX, "J2xx = m2 (12^2 + 7^2) / 12", "positive"),
    Parameter("chassis_pitch_inertia_lbm_in2", "lbm*in^2", _JYY, "J2yy = m2 (30^2 + 7^2) / 12 - JL - JR",
              "positive"),
    Parameter("chassis_yaw_inertia_lbm_in2", "lbm*in^2", _JZZ, "J2zz = m2 (30^2 + 12^2) / 12", "positive"),
    Parameter("left_wheels_inertia_lbm_in2", "lbm*in^2", _TRIPLET_INERTIA_LBM_IN2,
              "JL = 3 tire.J, tire.J = m R^2 / 2", "positive"),
    Parameter("right_wheels_inertia_lbm_in2", "lbm*in^2", _TRIPLET_INERTIA_LBM_IN2, "JR = 3 tire.J", "positive"),
    Parameter("cg_x_in", "in", -10.125, "chassis.sG2wrtD2_D2(1): G over the middle axle"),
    Parameter("cg_y_in", "in", 0.0, "chassis.sG2wrtD2_D2(2)"),
    Parameter("cg_z_in", "in", -10.0,
              "chassis.sG2wrtD2_D2(3), body frame z down: 10 in above the axles (second, live assignment)"),
    *(Parameter(f"hub_{tire}_{axis}_in", "in", xyz[i], f"chassis.sH{tire}wrtD2_D2({i + 1})")
      for tire, xyz in _HUBS_IN.items() for i, axis in enumerate("xyz")),
    Parameter("left_axle_dir_x", "1", 0.0, "chassis.u_L_G2: positive wheel rotation about -y"),
    Parameter("left_axle_dir_y", "1", -1.0, "chassis.u_L_G2"),
    Parameter("left_axle_dir_z", "1", 0.0, "chassis.u_L_G2"),
    Parameter("right_axle_dir_x", "1", 0.0, "chassis.u_R_G2"),
    Parameter("right_axle_dir_y", "1", -1.0, "chassis.u_R_G2"),
    Parameter("right_axle_dir_z", "1", 0.0, "chassis.u_R_G2"),
    Parameter("tire_radius_in", "in", _TIRE_RADIUS_IN, "tire.R = tire.D / 2, D = 8 in", "positive"),
    Parameter("tire_stiffness_lbf_per_in", "lbf/in", 10.0, "tire.k = 10 (k = 20 is commented out)", "positive"),
    Parameter("tire_damping_lbf_s_per_in", "lbf*s/in", 0.3, "tire.c", "non_negative"),
    Parameter("tire_adhesion_coeff", "1", 0.8, "tire.mu_s", "non_negative"),
    Parameter("tire_rolling_resistance_coeff", "1", 0.15,
              "tire.mu_rr (applied, though the text says neglected)", "non_negative"),
    Parameter("traction_saturation_slip_ips", "in/s", 30.0, "V_max_trac in sixwh_tire.m", "positive"),
    Parameter("lateral_saturation_speed_ips", "in/s", 30.0, "V_max_lat in sixwh_tire.m", "positive"),
    Parameter("rolling_resistance_saturation_speed_ips", "in/s", 1.0, "V_max_rr in sixwh_tire.m", "positive"),
    Parameter("motor_stall_torque_in_lbf", "in*lbf", 500.0, "motor.T_max", "non_negative"),
    Parameter("motor_no_load_speed_rpm", "rpm", 500.0, "n_max; motor.w_max = n_max 2 pi / 60", "positive"),
    Parameter("gravity_ips2", "in/s^2", 32.174 * 12, "ground.gravity = 32.174*12 [0 0 1]", "positive"),
    Parameter("ground_slope_deg", "deg", 0.0, "flat (ramp = 0); the thesis's ramp is 2 deg (tand(2))",
              "slope"),
    Parameter("wheel_spin_threshold_rad_per_s", "rad/s", 0.0001,
              "sixwh_tire.m: below this |w| the rolling direction comes from the axle and the "
              "rolling speed is 0 (a jump in the model; 0 makes it continuous)", "non_negative"),
)
"""Every parameter of the `thesis` variant with its listing value, in ``PARAM_NAMES`` order."""

assert tuple(p.name for p in PARAMETERS) == PARAM_NAMES
assert math.isclose(PARAMETERS[PARAM_NAMES.index("chassis_pitch_inertia_lbm_in2")].default, 4601.0)

THESIS_RAMP_SLOPE_DEG = 2.0
"""The ramp of the listing's commented-out ``ramp = 2`` runs, deg."""
THESIS_DT_S = 0.001
"""The listing's Euler step, s."""


def check_parameters(params, where=""):
    """Raise ValueError if a `thesis` parameter set is not physical beyond each parameter's
    own range (see ``Parameter.check``); the message names the field."""
    suffix = f" ({where})" if where else ""
    for side in ("left", "right"):
        norm = math.sqrt(sum(params[f"{side}_axle_dir_{a}"] ** 2 for a in "xyz"))
        if norm == 0:
            raise ValueError(f"parameters '{side}_axle_dir_x/y/z' must not all be 0{suffix}")
    sink_in = params["chassis_mass_lbm"] / (6 * params["tire_stiffness_lbf_per_in"])
    if not sink_in < params["tire_radius_in"]:
        raise ValueError(
            f"static tire sink chassis_mass_lbm / (6 tire_stiffness_lbf_per_in) = {sink_in:g} in "
            f"must be below tire_radius_in = {params['tire_radius_in']:g} in{suffix}")
