"""Memory layout shared by the batch kernels: parameter order, lane-block rows, result columns.

A batch is processed in blocks of ``LANES`` vehicles. Each block owns one flat
float64 work array of ``N_ROWS * LANES`` values; quantity ``ROW`` of lane ``l``
lives at ``ROW * LANES + l``. Keeping every per-lane quantity in one array at
constant offsets lets LLVM vectorize the lane loop without runtime alias checks.

All indices here are plain module-level ints, which Numba freezes as
compile-time constants.
"""

LANES = 16
"""Vehicles per lane block (a multiple of the 8 doubles of an AVX-512 vector)."""

GC_LBM_IN_PER_LBF_S2 = 32.174 * 12
"""g_c, lbm*in/(lbf*s^2): converts lbf to lbm*in/s^2, as the listing writes it."""

TIRES = ("LF", "LM", "LA", "RF", "RM", "RA")
"""Tire order of the listing: left front, middle, aft, then right."""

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
)
N_PARAMS = len(PARAM_NAMES)
PARAM_INDEX = {name: i for i, name in enumerate(PARAM_NAMES)}

# ---- rows of the lane-block work array -------------------------------------------------
# Parameters occupy rows 0 .. N_PARAMS-1 in PARAM_NAMES order.
P_MASS = PARAM_INDEX["chassis_mass_lbm"]
P_JXX = PARAM_INDEX["chassis_roll_inertia_lbm_in2"]
P_JYY = PARAM_INDEX["chassis_pitch_inertia_lbm_in2"]
P_JZZ = PARAM_INDEX["chassis_yaw_inertia_lbm_in2"]
P_JL = PARAM_INDEX["left_wheels_inertia_lbm_in2"]
P_JR = PARAM_INDEX["right_wheels_inertia_lbm_in2"]
P_CG = PARAM_INDEX["cg_x_in"]
P_HUB = PARAM_INDEX["hub_LF_x_in"]  # hub t, axis a at P_HUB + 3*t + a
P_AXLE_L = PARAM_INDEX["left_axle_dir_x"]
P_AXLE_R = PARAM_INDEX["right_axle_dir_x"]
P_RADIUS = PARAM_INDEX["tire_radius_in"]
P_STIFF = PARAM_INDEX["tire_stiffness_lbf_per_in"]
P_DAMP = PARAM_INDEX["tire_damping_lbf_s_per_in"]
P_MU = PARAM_INDEX["tire_adhesion_coeff"]
P_MU_RR = PARAM_INDEX["tire_rolling_resistance_coeff"]
P_VSAT_TRAC = PARAM_INDEX["traction_saturation_slip_ips"]
P_VSAT_LAT = PARAM_INDEX["lateral_saturation_speed_ips"]
P_VSAT_RR = PARAM_INDEX["rolling_resistance_saturation_speed_ips"]
P_TMAX = PARAM_INDEX["motor_stall_torque_in_lbf"]
P_NMAX = PARAM_INDEX["motor_no_load_speed_rpm"]
P_GRAVITY = PARAM_INDEX["gravity_ips2"]
P_SLOPE = PARAM_INDEX["ground_slope_deg"]

_row = N_PARAMS


def _rows(count):
    global _row
    first = _row
    _row += count
    return first


# Quantities derived once per lane from the parameters. Divisions by a per-vehicle
# constant become multiplications by its reciprocal: a vector divide costs ~16 times a
# multiply, and the rounding difference (<= 1 ulp) is far inside the golden tolerance.
D_GC_OVER_JXX = _rows(1)  # g_c / J, 1/(lbf*s^2*in) scaled as the listing's gc*inv(J)
D_GC_OVER_JYY = _rows(1)
D_GC_OVER_JZZ = _rows(1)
D_INV_WMAX = _rows(1)  # 1 / motor no-load speed, s/rad
D_TAN_SLOPE = _rows(1)  # tan(ground slope)
D_GC_OVER_JL = _rows(1)  # g_c / left triplet inertia
D_GC_OVER_JR = _rows(1)
D_INV_MASS = _rows(1)  # 1 / chassis mass, 1/lbm
D_INV_VSAT_TRAC = _rows(1)  # 1 / saturation speeds, s/in
D_INV_VSAT_LAT = _rows(1)
D_INV_VSAT_RR = _rows(1)

# Throttle segment in force for each lane (advanced by a scalar pass each step).
S_T1 = _rows(1)  # end time of the current segment, s
S_T0 = _rows(1)
S_SLOPE_L = _rows(1)  # 1/s
S_Y0_L = _rows(1)
S_SLOPE_R = _rows(1)
S_Y0_R = _rows(1)

# Kinematics of the current step, shared by the six tires.
KIN_A = _rows(9)  # attitude matrix, row-major
KIN_AD = _rows(9)  # its time derivative, 1/s
KIN_RD = _rows(3)  # design point D, in
KIN_RDD = _rows(3)  # velocity of D, in/s
KIN_ROLL_DIR_SIDE = _rows(4)  # unit (w x rho) / rho_z, horizontal: left xy then right xy
KIN_SPIN_SIDE = _rows(2)  # |w x rho| / |rho_z|, rad/s: left, right (0 for a still wheel)
KIN_AXLE_SIDE = _rows(6)  # axle unit direction, global: left xyz then right xyz
KIN_EULER_RATES = _rows(3)  # roll, pitch, yaw rates, rad/s
KIN_SIN_YAW = _rows(1)
KIN_COS_YAW = _rows(1)

# Per tire t, row TIRE_OUT + TIRE_OUT_STRIDE * t + k: force on the tire (k = 0..2, lbf,
# global), its moment about G (3..5, in*lbf) and about its hub (6, 7; the z part is 0).
TIRE_OUT_STRIDE = 8
TIRE_OUT = _rows(6 * TIRE_OUT_STRIDE)

# The 16 states in the listing's order.
Y = _rows(16)
N_STATES = 16
# Their derivative at the current step.
YD = _rows(16)

# What the derivative reports besides YD (the listing's ``keep``, and contact flags).
K_TC_L = _rows(1)
K_TC_R = _rows(1)
K_TM_L = _rows(1)
K_TM_R = _rows(1)
K_LOAD = _rows(6)  # tire normal force, lbf, positive pushing the vehicle up (= -fz)
K_CONTACT = _rows(6)  # 1.0 while the tire touches the ground
K_LAT_ACC = _rows(1)  # acceleration of G toward the heading's right, in/s^2
K_FWD_SPEED = _rows(1)  # velocity of G along the heading, in/s

# Lane control.
C_T = _rows(1)  # the lane's clock: C_STEP * dt, s
C_STEP = _rows(1)  # Euler steps the lane has taken
C_ACTIVE = _rows(1)  # 1.0 while the lane is stepping
C_N_STEPS = _rows(1)  # steps this lane must take
C_EXIT_MODE = _rows(1)  # EXIT_* code
C_OVERTURN_RAD = _rows(1)  # |roll| threshold for overturn, rad
C_TOUCHED = _rows(6)  # 1.0 once the tire has touched the ground: only then can it lift off

# Summary accumulators, copied out per vehicle at the end (see RESULT_NAMES).
R_FIRST = _row

RESULT_NAMES = (
    "status_code",
    "steps_taken",
    "first_liftoff_time_s",
    "first_liftoff_tire_index",
    "forward_speed_at_liftoff_ips",
    "left_wheel_speed_at_liftoff_rpm",
    "right_wheel_speed_at_liftoff_rpm",
    "lateral_accel_at_liftoff_g",
    "roll_at_liftoff_deg",
    "overturn_time_s",
    "max_abs_roll_deg",
    "max_abs_pitch_deg",
    "distance_travelled_in",
    *(f"liftoff_time_{tire}_s" for tire in TIRES),
    *(f"min_normal_force_{tire}_lbf" for tire in TIRES),
    *(f"final_{name}" for name in (
        "x_in", "y_in", "z_in", "roll_rad", "pitch_rad", "yaw_rad", "thL_rad", "thR_rad",
        "xd_ips", "yd_ips", "zd_ips", "wx_rps", "wy_rps", "wz_rps", "thdL_rps", "thdR_rps")),
)
N_RESULTS = len(RESULT_NAMES)
RESULT_INDEX = {name: i for i, name in enumerate(RESULT_NAMES)}

R_STATUS = _rows(1)
R_STEPS = _rows(1)
R_LIFT_T = _rows(1)
R_LIFT_TIRE = _rows(1)
R_LIFT_VFWD = _rows(1)
R_LIFT_NL = _rows(1)
R_LIFT_NR = _rows(1)
R_LIFT_ALAT = _rows(1)
R_LIFT_ROLL = _rows(1)
R_OVERTURN_T = _rows(1)
R_MAX_ROLL = _rows(1)
R_MAX_PITCH = _rows(1)
R_DISTANCE = _rows(1)
R_TIRE_LIFT_T = _rows(6)
R_TIRE_MIN_LOAD = _rows(6)
R_FINAL = _rows(16)
assert _row - R_FIRST == N_RESULTS

N_ROWS = _row
BLOCK_SIZE = N_ROWS * LANES

# ---- codes ------------------------------------------------------------------------------
STATUS_FINISHED = 0  # ran to the end of its plan, every tire on the ground throughout
STATUS_LIFTED = 1  # at least one tire left the ground, no overturn
STATUS_OVERTURNED = 2  # |roll| exceeded the overturn threshold
STATUS_DIVERGED = 3  # the state became non-finite; frozen at its last finite value
STATUS_NAMES = ("finished", "lifted", "overturned", "diverged")

EXIT_NEVER = 0  # run every lane to the end of its plan
EXIT_AT_LIFTOFF = 1  # stop a lane at its first tire lift-off
EXIT_AT_OVERTURN = 2  # stop a lane when it overturns
EXIT_MODES = ("never", "liftoff", "overturn")

# Trajectory columns recorded per step (see kernels.stepping.run_trajectories).
TRAJ_NAMES = (
    "t_s",
    "x_in", "y_in", "z_in", "roll_rad", "pitch_rad", "yaw_rad", "thL_rad", "thR_rad",
    "xd_ips", "yd_ips", "zd_ips", "wx_rps", "wy_rps", "wz_rps", "thdL_rps", "thdR_rps",
    "throttle_left", "throttle_right", "motor_torque_left_in_lbf", "motor_torque_right_in_lbf",
    *(f"normal_force_{tire}_lbf" for tire in TIRES),
)
N_TRAJ = len(TRAJ_NAMES)
