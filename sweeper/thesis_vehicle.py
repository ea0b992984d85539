"""The thesis vehicle: every quantity ``sixwh_ini.m`` sets, as per-vehicle parameters.

This is the one place the listing's values live. Each entry gives the value in the
parameter's unit, and where it comes from; ``APPENDIX_A_DIFFERS`` notes where the
thesis's Appendix A states something else (the listing is the reference).
"""

import math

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

THESIS_VEHICLE = {
    "chassis_mass_lbm": (_CHASSIS_MASS_LBM, "chassis.m2 = 60 (chassis and tires)"),
    "chassis_roll_inertia_lbm_in2": (_JXX, "J2xx = m2 (12^2 + 7^2) / 12"),
    "chassis_pitch_inertia_lbm_in2": (_JYY, "J2yy = m2 (30^2 + 7^2) / 12 - JL - JR"),
    "chassis_yaw_inertia_lbm_in2": (_JZZ, "J2zz = m2 (30^2 + 12^2) / 12"),
    "left_wheels_inertia_lbm_in2": (_TRIPLET_INERTIA_LBM_IN2, "JL = 3 tire.J, tire.J = m R^2 / 2"),
    "right_wheels_inertia_lbm_in2": (_TRIPLET_INERTIA_LBM_IN2, "JR = 3 tire.J"),
    "cg_x_in": (-10.125, "chassis.sG2wrtD2_D2(1): G over the middle axle"),
    "cg_y_in": (0.0, "chassis.sG2wrtD2_D2(2)"),
    "cg_z_in": (-10.0, "chassis.sG2wrtD2_D2(3), z down: 10 in above the axles (second, live assignment)"),
    **{f"hub_{tire}_{axis}_in": (xyz[i], f"chassis.sH{tire}wrtD2_D2({i + 1})")
       for tire, xyz in _HUBS_IN.items() for i, axis in enumerate("xyz")},
    "left_axle_dir_x": (0.0, "chassis.u_L_G2: positive wheel rotation about -y"),
    "left_axle_dir_y": (-1.0, "chassis.u_L_G2"),
    "left_axle_dir_z": (0.0, "chassis.u_L_G2"),
    "right_axle_dir_x": (0.0, "chassis.u_R_G2"),
    "right_axle_dir_y": (-1.0, "chassis.u_R_G2"),
    "right_axle_dir_z": (0.0, "chassis.u_R_G2"),
    "tire_radius_in": (_TIRE_RADIUS_IN, "tire.R = tire.D / 2, D = 8 in"),
    "tire_stiffness_lbf_per_in": (10.0, "tire.k = 10 (k = 20 is commented out)"),
    "tire_damping_lbf_s_per_in": (0.3, "tire.c"),
    "tire_adhesion_coeff": (0.8, "tire.mu_s"),
    "tire_rolling_resistance_coeff": (0.15, "tire.mu_rr (applied, though the text says neglected)"),
    "traction_saturation_slip_ips": (30.0, "V_max_trac in sixwh_tire.m"),
    "lateral_saturation_speed_ips": (30.0, "V_max_lat in sixwh_tire.m"),
    "rolling_resistance_saturation_speed_ips": (1.0, "V_max_rr in sixwh_tire.m"),
    "motor_stall_torque_in_lbf": (500.0, "motor.T_max"),
    "motor_no_load_speed_rpm": (500.0, "n_max; motor.w_max = n_max 2 pi / 60"),
    "gravity_ips2": (32.174 * 12, "ground.gravity = 32.174*12 [0 0 1]"),
    "ground_slope_deg": (0.0, "flat (ramp = 0); the thesis's ramp is 2 deg (tand(2))"),
}
"""Parameter name -> (listing value, origin)."""

APPENDIX_A_DIFFERS = {
    "left_wheels_inertia_lbm_in2": "Appendix A: tire mass 2.5 lbm and tire J 11.8 lbm*in^2 (listing: 3 lbm, 24)",
    "right_wheels_inertia_lbm_in2": "as left",
    "chassis_pitch_inertia_lbm_in2": "Appendix A: 4745 (the listing subtracts JL + JR: 4601)",
    "tire_rolling_resistance_coeff": "the thesis text says rolling resistance was neglected; the listing applies 0.15",
}

UNUSED_LISTING_QUANTITIES = {
    "motor.T_drag": "10 in*lbf*s, set but every line using it is commented out",
    "tire.trac / tire.lat / tire.rr": "Pacejka coefficients, computed but only used in commented-out lines",
    "mu_r_steer": "0: the steering moment m_nor is computed but never applied",
}

THESIS_RAMP_SLOPE_DEG = 2.0
THESIS_DT_S = 0.001


def thesis_defaults():
    """Parameter name -> listing value, in the parameter's unit."""
    return {name: value for name, (value, _) in THESIS_VEHICLE.items()}


assert math.isclose(THESIS_VEHICLE["chassis_pitch_inertia_lbm_in2"][0], 4601.0)
