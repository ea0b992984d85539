"""A `thesis` lane's parameters, derived constants and initial state (``sixwh_ini.m``)."""

import math

from numba import njit

from ...flags import EXACT
from ...layout import CONTROL, GC_LBM_IN_PER_LBF_S2, LANES
from .layout import COLUMN, DERIVED, PARAM_NAMES, P, Y

N_PARAMS = len(PARAM_NAMES)


@njit(**EXACT)
def init_lane(W, l, params):
    """Load one vehicle's parameter row (``PARAM_NAMES`` order) into lane l, with the
    constants derived from it and the listing's initial state: level, at rest, every
    tire sunk by m/(6k)."""
    for p in range(N_PARAMS):
        W[(P[0] + p) * LANES + l] = params[p]
    W[DERIVED.gc_over_jxx * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[COLUMN.chassis_roll_inertia_lbm_in2])
    W[DERIVED.gc_over_jyy * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[COLUMN.chassis_pitch_inertia_lbm_in2])
    W[DERIVED.gc_over_jzz * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / params[COLUMN.chassis_yaw_inertia_lbm_in2])
    W[DERIVED.inv_w_max * LANES + l] = 1.0 / (params[COLUMN.motor_no_load_speed_rpm] * 2.0 * math.pi / 60.0)
    W[DERIVED.gc_over_jl * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[COLUMN.left_wheels_inertia_lbm_in2]
    W[DERIVED.gc_over_jr * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[COLUMN.right_wheels_inertia_lbm_in2]
    W[DERIVED.inv_mass * LANES + l] = 1.0 / params[COLUMN.chassis_mass_lbm]
    W[DERIVED.inv_vsat_trac * LANES + l] = 1.0 / params[COLUMN.traction_saturation_slip_ips]
    W[DERIVED.inv_vsat_lat * LANES + l] = 1.0 / params[COLUMN.lateral_saturation_speed_ips]
    W[DERIVED.inv_vsat_rr * LANES + l] = 1.0 / params[COLUMN.rolling_resistance_saturation_speed_ips]
    W[CONTROL.inv_gravity_s2_per_in * LANES + l] = 1.0 / params[COLUMN.gravity_ips2]
    threshold = params[COLUMN.wheel_spin_threshold_rad_per_s]
    W[DERIVED.spin_threshold_sq * LANES + l] = threshold * threshold
    # Octave's tand(x) is tan(x/180 * pi)
    W[DERIVED.tan_slope * LANES + l] = math.tan(params[COLUMN.ground_slope_deg] / 180.0 * math.pi)

    # static ride height of the listing: every tire sunk by m/(6k), level, at rest
    z_design = (-params[COLUMN.tire_radius_in]
                + params[COLUMN.chassis_mass_lbm] / (6.0 * params[COLUMN.tire_stiffness_lbf_per_in]))
    W[Y.x_in * LANES + l] = 0.0 + params[COLUMN.cg_x_in]
    W[Y.y_in * LANES + l] = 0.0 + params[COLUMN.cg_y_in]
    W[Y.z_in * LANES + l] = z_design + params[COLUMN.cg_z_in]
