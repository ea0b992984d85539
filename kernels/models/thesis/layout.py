"""Rows of the `thesis` variant in the lane-block work array (after ``layout.COMMON_ROWS``).

Parameters, the constants derived from them once per lane, the kinematics every tire
of a step shares, and each tire's force and moments. Every row is a field of a named
tuple generated from its name; see ``kernels.layout``.
"""

from collections import namedtuple

from ...layout import COMMON_ROWS, RATE, STATE, TIRES, RowAllocator

PARAM_NAMES = (
    "chassis_mass_lbm",
    "chassis_roll_inertia_lbm_in2",
    "chassis_pitch_inertia_lbm_in2",
    "chassis_yaw_inertia_lbm_in2",
    "left_wheels_inertia_lbm_in2",
    "right_wheels_inertia_lbm_in2",
    "cg_x_in",
    "cg_y_in",
    "cg_z_in",
    *(f"hub_{tire}_{axis}_in" for tire in TIRES for axis in "xyz"),
    "left_axle_dir_x",
    "left_axle_dir_y",
    "left_axle_dir_z",
    "right_axle_dir_x",
    "right_axle_dir_y",
    "right_axle_dir_z",
    "tire_radius_in",
    "tire_stiffness_lbf_per_in",
    "tire_damping_lbf_s_per_in",
    "tire_adhesion_coeff",
    "tire_rolling_resistance_coeff",
    "traction_saturation_slip_ips",
    "lateral_saturation_speed_ips",
    "rolling_resistance_saturation_speed_ips",
    "motor_stall_torque_in_lbf",
    "motor_no_load_speed_rpm",
    "gravity_ips2",
    "ground_slope_deg",
    "wheel_spin_threshold_rad_per_s",
)
"""Per-vehicle parameters, in the order of a packed parameter row."""

STATE_NAMES = (
    "x_in", "y_in", "z_in",                      # mass center G, global, z down
    "roll_rad", "pitch_rad", "yaw_rad",          # z-y-x Euler angles
    "thL_rad", "thR_rad",                        # left and right wheel-triplet angles
    "xd_ips", "yd_ips", "zd_ips",                # velocity of G, global
    "wx_rad_per_s", "wy_rad_per_s", "wz_rad_per_s",  # body-fixed angular velocity
    "thdL_rad_per_s", "thdR_rad_per_s",          # wheel speeds
)
"""The listing's 16 states, in its order."""

N_POSITIONS = 8
"""The first 8 states are positions, the last 8 their velocities (semi-implicit Euler)."""

COLUMN = namedtuple("ThesisParamColumn", PARAM_NAMES)(*range(len(PARAM_NAMES)))
"""Position of each parameter in a packed parameter row."""

_rows = RowAllocator(COMMON_ROWS)
P = _rows.group("ThesisParams", PARAM_NAMES)
"""Rows of the parameters in the work array."""

# Divisions by a per-vehicle constant become multiplications by its reciprocal: a
# vector divide costs ~16 times a multiply, and the rounding difference (<= 1 ulp) is
# far inside the golden tolerance.
DERIVED = _rows.group("ThesisDerived", (
    "gc_over_jxx", "gc_over_jyy", "gc_over_jzz",  # g_c / chassis inertias
    "gc_over_jl", "gc_over_jr",                   # g_c / triplet inertias
    "inv_w_max",                                  # 1 / motor no-load speed, s/rad
    "tan_slope",
    "inv_mass",                                   # 1 / chassis mass, 1/lbm
    "inv_vsat_trac", "inv_vsat_lat", "inv_vsat_rr",  # 1 / saturation speeds, s/in
    "spin_threshold_sq",                          # wheel spin threshold squared, rad^2/s^2
))

# Kinematics of the current stage, shared by the six tires.
TRIG = _rows.group("Trig", ("sin_roll", "cos_roll", "sin_pitch", "cos_pitch", "sin_yaw", "cos_yaw"))
"""Sines and cosines of the Euler angles (in the order of the angle states)."""
ATTITUDE = _rows.group("Attitude", ("a11", "a12", "a13", "a21", "a22", "a23", "a31", "a32", "a33"))
ATTITUDE_RATE = _rows.group("AttitudeRate", (
    "d11", "d12", "d13", "d21", "d22", "d23", "d31", "d32", "d33"))  # 1/s
DESIGN_POINT = _rows.group("DesignPoint", ("x_in", "y_in", "z_in"))  # D, the front axle midline
DESIGN_POINT_VELOCITY = _rows.group("DesignPointVelocity", ("x_ips", "y_ips", "z_ips"))
ROLL_DIRECTION = _rows.group("RollDirection", ("left_x", "left_y", "right_x", "right_y"))
"""Unit (w x rho) / rho_z per side, horizontal."""
SPIN = _rows.group("Spin", ("left_rad_per_s", "right_rad_per_s"))
"""|w x rho| / |rho_z| per side (0 for a still wheel)."""
AXLE = _rows.group("Axle", ("left_x", "left_y", "left_z", "right_x", "right_y", "right_z"))
"""Axle unit directions, global."""
EULER_RATES = _rows.group("EulerRates", ("roll", "pitch", "yaw"))  # rad/s

TIRE_OUTPUT = namedtuple("TireOutput", (
    "fx_lbf", "fy_lbf", "fz_lbf",               # force on the tire, global
    "mx_g_in_lbf", "my_g_in_lbf", "mz_g_in_lbf",  # its moment about G
    "mx_hub_in_lbf", "my_hub_in_lbf",           # its moment about the hub (the z part is 0)
))(*range(8))
"""Offsets within one tire's rows; tire t's rows start at ``TIRE_ROWS + len(TIRE_OUTPUT) * t``."""
TIRE_STRIDE = len(TIRE_OUTPUT)
TIRE_ROWS = _rows.span(len(TIRES) * TIRE_STRIDE)

N_ROWS = _rows.next_row

Y = namedtuple("ThesisState", STATE_NAMES)(*range(STATE, STATE + len(STATE_NAMES)))
"""Rows of the states."""
YD = namedtuple("ThesisRate", STATE_NAMES)(*range(RATE, RATE + len(STATE_NAMES)))
"""Rows of their derivatives."""
