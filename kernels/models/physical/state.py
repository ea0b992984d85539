"""A `physical` lane's parameters, derived constants and initial state (docs/physical.md)."""

import math
from types import FunctionType

from numba import njit

from ...flags import EXACT
from ...layout import CONTROL, GC_LBM_IN_PER_LBF_S2, LANES, TIRES
from .layout import COLUMN, CORNER_FROM_G, DERIVED, HUB_FROM_G, PARAM_NAMES, P, state_rows

N_PARAMS = len(PARAM_NAMES)
_DEG = math.pi / 180.0


QUATERNION = True
Y, _ = state_rows("quaternion")
"""The quaternion attitude's constants; ``build_init_lane`` gives each attitude its own."""


def build_init_lane(attitude):
    """init_lane(W, l, params) compiled for the variant with this attitude (a copy of
    ``_init_lane`` whose QUATERNION and Y are that attitude's)."""
    namespace = dict(globals())
    namespace.update(QUATERNION=attitude == "quaternion", Y=state_rows(attitude)[0])
    copy = FunctionType(_init_lane.__code__, namespace, "init_lane")
    copy.__qualname__ = f"init_lane_{attitude}"  # linked by name: one per attitude (see body.build)
    return njit(**EXACT)(copy)


def _init_lane(W, l, params):
    """Load one vehicle's parameter row (``PARAM_NAMES`` order) into lane l, with the
    constants derived from it and its initial state: G at the listing's upright static
    ride height raised by initial_height_in, turned about G by the initial roll and
    pitch, spinning at the initial body rates, otherwise at rest."""
    for p in range(N_PARAMS):
        W[(P[0] + p) * LANES + l] = params[p]
    jxx = params[COLUMN.chassis_roll_inertia_lbm_in2]
    jyy = params[COLUMN.chassis_pitch_inertia_lbm_in2]
    jzz = params[COLUMN.chassis_yaw_inertia_lbm_in2]
    W[DERIVED.gc_over_jxx * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / jxx)
    W[DERIVED.gc_over_jyy * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / jyy)
    W[DERIVED.gc_over_jzz * LANES + l] = GC_LBM_IN_PER_LBF_S2 * (1.0 / jzz)
    W[DERIVED.inv_jxx * LANES + l] = 1.0 / jxx
    W[DERIVED.inv_jyy * LANES + l] = 1.0 / jyy
    W[DERIVED.inv_jzz * LANES + l] = 1.0 / jzz
    W[DERIVED.gc_over_jl * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[COLUMN.left_wheels_inertia_lbm_in2]
    W[DERIVED.gc_over_jr * LANES + l] = GC_LBM_IN_PER_LBF_S2 / params[COLUMN.right_wheels_inertia_lbm_in2]
    W[DERIVED.inv_w_max * LANES + l] = 1.0 / (params[COLUMN.motor_no_load_speed_rpm] * 2.0 * math.pi / 60.0)
    slope = params[COLUMN.ground_slope_deg] / 180.0 * math.pi
    W[DERIVED.tan_slope * LANES + l] = math.tan(slope)
    W[DERIVED.normal_x * LANES + l] = -math.sin(slope)
    W[DERIVED.normal_z * LANES + l] = -math.cos(slope)
    ground_normal = params[COLUMN.option_tire_normal] != 0.0
    W[DERIVED.down_x * LANES + l] = math.sin(slope) if ground_normal else 0.0
    W[DERIVED.down_z * LANES + l] = math.cos(slope) if ground_normal else 1.0
    W[DERIVED.inv_mass * LANES + l] = 1.0 / params[COLUMN.chassis_mass_lbm]
    W[DERIVED.inv_vsat_trac * LANES + l] = 1.0 / params[COLUMN.traction_saturation_slip_ips]
    W[DERIVED.inv_vsat_lat * LANES + l] = 1.0 / params[COLUMN.lateral_saturation_speed_ips]
    W[DERIVED.inv_vsat_rr * LANES + l] = 1.0 / params[COLUMN.rolling_resistance_saturation_speed_ips]
    threshold = params[COLUMN.wheel_spin_threshold_rad_per_s]
    W[DERIVED.spin_threshold_sq * LANES + l] = threshold * threshold
    W[DERIVED.tire_half_width_in * LANES + l] = 0.5 * params[COLUMN.tire_width_in]
    W[DERIVED.rim_fraction * LANES + l] = params[COLUMN.rim_stop_deflection_in] / params[COLUMN.tire_radius_in]
    W[DERIVED.ground_normal * LANES + l] = 1.0 if ground_normal else 0.0
    W[DERIVED.unilateral * LANES + l] = params[COLUMN.option_unilateral_tire]
    W[DERIVED.rim_stop * LANES + l] = params[COLUMN.option_rim_stop]
    W[DERIVED.gyroscopic * LANES + l] = params[COLUMN.option_gyroscopic]
    W[DERIVED.hull_contact * LANES + l] = params[COLUMN.option_hull_contact]
    shape = params[COLUMN.option_tire_shape]
    W[DERIVED.torus * LANES + l] = 1.0 if shape == 1.0 else 0.0
    W[DERIVED.disc * LANES + l] = 1.0 if shape == 2.0 else 0.0
    W[CONTROL.inv_gravity_s2_per_in * LANES + l] = 1.0 / params[COLUMN.gravity_ips2] if (
        params[COLUMN.gravity_ips2] > 0.0) else 0.0

    sgx, sgy, sgz = params[COLUMN.cg_x_in], params[COLUMN.cg_y_in], params[COLUMN.cg_z_in]
    for tire in range(len(TIRES)):
        hub = COLUMN.hub_LF_x_in + 3 * tire
        W[(HUB_FROM_G + 3 * tire) * LANES + l] = params[hub] - sgx
        W[(HUB_FROM_G + 3 * tire + 1) * LANES + l] = params[hub + 1] - sgy
        W[(HUB_FROM_G + 3 * tire + 2) * LANES + l] = params[hub + 2] - sgz
    xs = (params[COLUMN.hull_rear_x_in], params[COLUMN.hull_front_x_in])
    ys = (params[COLUMN.hull_left_y_in], params[COLUMN.hull_right_y_in])
    zs = (params[COLUMN.hull_top_z_in], params[COLUMN.hull_bottom_z_in])
    for k in range(8):  # k = 4 ix + 2 iy + iz: corner 0 rear-left-top, 7 front-right-bottom
        W[(CORNER_FROM_G + 3 * k) * LANES + l] = xs[k // 4] - sgx
        W[(CORNER_FROM_G + 3 * k + 1) * LANES + l] = ys[(k // 2) % 2] - sgy
        W[(CORNER_FROM_G + 3 * k + 2) * LANES + l] = zs[k % 2] - sgz

    # the listing's static ride height: every tire sunk by m/(6k), level
    z_design = (-params[COLUMN.tire_radius_in]
                + params[COLUMN.chassis_mass_lbm] / (6.0 * params[COLUMN.tire_stiffness_lbf_per_in]))
    W[Y.x_in * LANES + l] = 0.0 + sgx
    W[Y.y_in * LANES + l] = 0.0 + sgy
    W[Y.z_in * LANES + l] = z_design + sgz - params[COLUMN.initial_height_in]
    roll = params[COLUMN.initial_roll_deg] * _DEG
    pitch = params[COLUMN.initial_pitch_deg] * _DEG
    if QUATERNION:
        cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
        cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
        W[Y[3] * LANES + l] = cr * cp
        W[Y[4] * LANES + l] = sr * cp
        W[Y[5] * LANES + l] = cr * sp
        W[Y[6] * LANES + l] = -sr * sp
    else:
        W[Y.roll_rad * LANES + l] = roll
        W[Y.pitch_rad * LANES + l] = pitch
    W[Y.wx_rad_per_s * LANES + l] = params[COLUMN.initial_wx_rad_per_s]
    W[Y.wy_rad_per_s * LANES + l] = params[COLUMN.initial_wy_rad_per_s]
    W[Y.wz_rad_per_s * LANES + l] = params[COLUMN.initial_wz_rad_per_s]
