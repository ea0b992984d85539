"""A `physical` lane's parameters, derived constants and initial state (docs/physical.md)."""

import math
from types import FunctionType

from numba import njit

from ...flags import EXACT
from ...layout import CONTROL, GC_LBM_IN_PER_LBF_S2, LANES, TIRES
from .layout import (
    BLOCK,
    COLUMN,
    CORNER_FROM_G,
    DERIVED,
    HUB_FROM_G,
    PARAM_NAMES,
    PLANK,
    PLANK_ROWS,
    PLANK_STRIDE,
    P,
    state_rows,
)
from .parameters import N_PLANKS
from .terrain import heightfield_sample
from .tire import shape_coefficients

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
    constants derived from it and its initial state: standing on the ground plane (level
    with the listing's tire normal) at its static ride height, raised by
    initial_height_in along the normal, turned about G by the initial roll and pitch,
    spinning at the initial body rates, otherwise at rest."""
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
    tan_grade = math.tan(slope)
    cross = params[COLUMN.terrain_cross_slope_deg] * _DEG
    tan_cross = math.tan(cross)
    W[DERIVED.tan_slope * LANES + l] = tan_grade
    inv_n = 1.0 / math.sqrt(1.0 + tan_grade * tan_grade + tan_cross * tan_cross)
    nx, ny, nz = -tan_grade * inv_n, -tan_cross * inv_n, -inv_n  # the plane's upward normal
    W[DERIVED.normal_x * LANES + l] = nx
    W[DERIVED.normal_y * LANES + l] = ny
    W[DERIVED.normal_z * LANES + l] = nz
    ground_normal = params[COLUMN.option_tire_normal] != 0.0
    W[DERIVED.down_x * LANES + l] = -nx if ground_normal else 0.0
    W[DERIVED.down_y * LANES + l] = -ny if ground_normal else 0.0
    W[DERIVED.down_z * LANES + l] = -nz if ground_normal else 1.0
    W[DERIVED.tan_grade * LANES + l] = tan_grade
    W[DERIVED.cross_slope_rad * LANES + l] = cross
    W[DERIVED.tilt_rate_rad_per_s * LANES + l] = params[COLUMN.terrain_tilt_rate_deg_per_s] * _DEG
    W[DERIVED.tilting * LANES + l] = 1.0 if params[COLUMN.terrain_tilt_rate_deg_per_s] != 0.0 else 0.0
    W[DERIVED.tire_mu * LANES + l] = params[COLUMN.tire_adhesion_coeff] * params[COLUMN.terrain_friction_scale]
    W[DERIVED.hull_mu * LANES + l] = params[COLUMN.hull_friction_coeff] * params[COLUMN.terrain_friction_scale]
    W[DERIVED.torque_drive * LANES + l] = params[COLUMN.drive]
    W[DERIVED.tread_rolling * LANES + l] = params[COLUMN.option_rolling_direction]
    W[DERIVED.heightfield * LANES + l] = params[COLUMN.terrain_heightfield]
    # the planks with a height, in slots 0, 1, ...: m across each, along the plane
    along = nx  # x . n
    t1x, t1y, t1z = 1.0 - along * nx, -along * ny, -along * nz
    inv_t1 = 1.0 / math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x, t1y, t1z = t1x * inv_t1, t1y * inv_t1, t1z * inv_t1
    t2x, t2y, t2z = t1y * nz - t1z * ny, t1z * nx - t1x * nz, t1x * ny - t1y * nx  # t1 x n: +y when level
    n_planks = 0
    top = 0.0
    for i in range(N_PLANKS):
        first = COLUMN.terrain_plank1_height_in + 5 * i
        height = params[first]
        if height > 0.0:
            angle = params[first + 4] * _DEG
            ca, sa = math.cos(angle), math.sin(angle)
            mx, my, mz = ca * t1x - sa * t2x, ca * t1y - sa * t2y, ca * t1z - sa * t2z
            x0 = params[first + 3]
            row = PLANK_ROWS + PLANK_STRIDE * n_planks
            W[(row + PLANK.across_x) * LANES + l] = mx
            W[(row + PLANK.across_y) * LANES + l] = my
            W[(row + PLANK.across_z) * LANES + l] = mz
            W[(row + PLANK.centre_in) * LANES + l] = mx * x0 + mz * (-x0 * tan_grade)
            W[(row + PLANK.half_width_in) * LANES + l] = 0.5 * params[first + 1]
            W[(row + PLANK.height_in) * LANES + l] = height
            W[(row + PLANK.edge_radius_in) * LANES + l] = params[first + 2]
            W[(row + PLANK.exists) * LANES + l] = 1.0
            top = height if height > top else top
            n_planks += 1
    for j in range(n_planks, N_PLANKS + 1):  # and the current plank's slot
        for k in range(PLANK_STRIDE):
            W[(PLANK_ROWS + PLANK_STRIDE * j + k) * LANES + l] = 0.0
    W[DERIVED.n_planks * LANES + l] = float(n_planks)
    W[DERIVED.plank_top_in * LANES + l] = top
    W[DERIVED.inv_mass * LANES + l] = 1.0 / params[COLUMN.chassis_mass_lbm]
    W[DERIVED.inv_vsat_trac * LANES + l] = 1.0 / params[COLUMN.traction_saturation_slip_ips]
    W[DERIVED.inv_vsat_lat * LANES + l] = 1.0 / params[COLUMN.lateral_saturation_speed_ips]
    W[DERIVED.inv_vsat_rr * LANES + l] = 1.0 / params[COLUMN.rolling_resistance_saturation_speed_ips]
    threshold = params[COLUMN.wheel_spin_threshold_rad_per_s]
    W[DERIVED.spin_threshold_sq * LANES + l] = threshold * threshold
    W[DERIVED.rim_fraction * LANES + l] = params[COLUMN.rim_stop_deflection_in] / params[COLUMN.tire_radius_in]
    W[DERIVED.ground_normal * LANES + l] = 1.0 if ground_normal else 0.0
    W[DERIVED.unilateral * LANES + l] = params[COLUMN.option_unilateral_tire]
    W[DERIVED.rim_stop * LANES + l] = params[COLUMN.option_rim_stop]
    W[DERIVED.gyroscopic * LANES + l] = params[COLUMN.option_gyroscopic]
    W[DERIVED.hull_contact * LANES + l] = params[COLUMN.option_hull_contact]
    shape = params[COLUMN.option_tire_shape]
    a, b, g = shape_coefficients(params[COLUMN.tire_radius_in], 0.5 * params[COLUMN.tire_width_in], shape == 1.0,
                                 shape == 2.0)
    W[DERIVED.shape_plane_in * LANES + l] = a
    W[DERIVED.shape_down_in * LANES + l] = b
    W[DERIVED.shape_axle_in * LANES + l] = g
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

    reach = 0.0
    for k in range(8):
        corner = CORNER_FROM_G + 3 * k
        r = math.sqrt(W[corner * LANES + l] ** 2 + W[(corner + 1) * LANES + l] ** 2
                      + W[(corner + 2) * LANES + l] ** 2)
        reach = r if r > reach else reach
    for tire in range(len(TIRES)):
        hub = HUB_FROM_G + 3 * tire
        r = params[COLUMN.tire_radius_in] + math.sqrt(
            W[hub * LANES + l] ** 2 + W[(hub + 1) * LANES + l] ** 2 + W[(hub + 2) * LANES + l] ** 2)
        reach = r if r > reach else reach
    W[DERIVED.reach_in * LANES + l] = reach

    # on the ground plane (level for the listing's normal) at the static ride height: every
    # tire sunk by m cos(tilt) / (6k) along the normal; then turned about G by the initial
    # roll and pitch and raised by initial_height_in along the normal
    placed = ground_normal
    px, py, pz = (nx, ny, nz) if placed else (0.0, 0.0, -1.0)
    ground_z = 0.0  # the ground below D: the plane passes through the origin
    if params[COLUMN.terrain_heightfield] != 0.0:  # on the heightfield's tangent plane below D
        h, dh_dx, dh_dy = heightfield_sample(W, 0.0, 0.0)
        inv = 1.0 / math.sqrt(1.0 + dh_dx * dh_dx + dh_dy * dh_dy)
        px, py, pz = -dh_dx * inv, -dh_dy * inv, -inv
        ground_z = -h
    sink = params[COLUMN.chassis_mass_lbm] * -pz / (6.0 * params[COLUMN.tire_stiffness_lbf_per_in])
    lift = params[COLUMN.tire_radius_in] - sink + params[COLUMN.initial_height_in]
    # the plane's attitude, z-y-x with yaw 0: body z along -n, body x along the plane's x
    plane_roll = -math.asin(-py)
    plane_pitch = math.atan2(-px, -pz)
    pr = _quaternion_zyx(plane_roll, plane_pitch)
    a = _matrix(pr)
    W[Y.x_in * LANES + l] = lift * px + (a[0] * sgx + a[1] * sgy + a[2] * sgz)
    W[Y.y_in * LANES + l] = lift * py + (a[3] * sgx + a[4] * sgy + a[5] * sgz)
    W[Y.z_in * LANES + l] = ground_z + lift * pz + (a[6] * sgx + a[7] * sgy + a[8] * sgz)
    user = _quaternion_zyx(params[COLUMN.initial_roll_deg] * _DEG, params[COLUMN.initial_pitch_deg] * _DEG)
    q = _product(pr, user)
    if QUATERNION:
        for i in range(4):
            W[(Y[3] + i) * LANES + l] = q[i]
    elif px == 0.0 and py == 0.0:  # level: the initial angles as given
        W[Y.roll_rad * LANES + l] = params[COLUMN.initial_roll_deg] * _DEG
        W[Y.pitch_rad * LANES + l] = params[COLUMN.initial_pitch_deg] * _DEG
    else:
        m = _matrix(q)
        W[Y.roll_rad * LANES + l] = math.atan2(m[7], m[8])
        W[Y.pitch_rad * LANES + l] = -math.asin(m[6])
        W[Y.yaw_rad * LANES + l] = math.atan2(m[3], m[0])
    W[Y.wx_rad_per_s * LANES + l] = params[COLUMN.initial_wx_rad_per_s]
    W[Y.wy_rad_per_s * LANES + l] = params[COLUMN.initial_wy_rad_per_s]
    W[Y.wz_rad_per_s * LANES + l] = params[COLUMN.initial_wz_rad_per_s]
    block_flags(W)


@njit(**EXACT)
def block_flags(W):
    """Rows BLOCK from every lane's parameters: which contacts and choices the block's
    derivative must compute (a lane's start changes them, nothing else does)."""
    any_heightfield = any_plane = any_listing = any_tilting = False
    most_planks = 0.0
    for l in range(LANES):
        on_heightfield = W[DERIVED.heightfield * LANES + l] != 0.0
        any_heightfield |= on_heightfield
        any_plane |= not on_heightfield
        any_listing |= ((W[DERIVED.tread_rolling * LANES + l] == 0.0) | (W[DERIVED.ground_normal * LANES + l] == 0.0)
                        | on_heightfield)
        any_tilting |= W[DERIVED.tilting * LANES + l] != 0.0
        n = W[DERIVED.n_planks * LANES + l]
        most_planks = n if n > most_planks else most_planks
    W[BLOCK.any_heightfield * LANES] = 1.0 if any_heightfield else 0.0
    W[BLOCK.any_plane * LANES] = 1.0 if any_plane else 0.0
    W[BLOCK.any_listing_choice * LANES] = 1.0 if any_listing else 0.0
    W[BLOCK.any_tilting * LANES] = 1.0 if any_tilting else 0.0
    W[BLOCK.most_planks * LANES] = most_planks


@njit(**EXACT)
def _quaternion_zyx(roll, pitch):
    """The unit quaternion (scalar first) of z-y-x angles with yaw 0 (rad)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    return (cr * cp, sr * cp, cr * sp, -sr * sp)


@njit(**EXACT)
def _product(p, q):
    """The quaternion product p q (scalar first): q's turn, then p's."""
    return (p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
            p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
            p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
            p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0])


@njit(**EXACT)
def _matrix(q):
    """A (body to global) of a unit quaternion, row by row."""
    q0, q1, q2, q3 = q
    return (1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2),
            2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1),
            2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
