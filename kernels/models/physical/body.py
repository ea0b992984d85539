"""Rigid-body derivative of the `physical` variants (docs/physical.md).

``build(attitude)`` compiles the kernels of one attitude ("quaternion" or
"euler_angles"): the two share every line but the attitude's and the rows after it.
The functions below are plain Python; ``build`` gives each attitude its own copy of
them, whose module constants (``QUATERNION``, the state rows) are that attitude's, and
compiles the copies (Numba cannot inline closures, so the copies are functions with
their own globals rather than closures).
A block's derivative is lane loops like the listing's: the kinematics, the six tires
(one loop per tire), the hull (only in blocks where some corner may touch the
ground), the planks (only in blocks where some vehicle is within reach of one), then
the sums, the motors and the accelerations.
"""

import math
from types import FunctionType

from numba import njit

from ...flags import FAST
from ...layout import CONTROL, LANES, OUTPUT
from ...select import select
from ...throttle import throttle_at
from ...trig import sin_cos
from ..thesis.motor import motor_torque
from .attitude import euler_matrix, euler_rates, quaternion_matrix, quaternion_rates, reported_roll_pitch
from .hull import (
    corner_from_g,
    heightfield_corner_forces,
    heightfield_corner_inside,
    hull_forces,
    lowest_corner_height,
)
from .layout import (
    ATTITUDE,
    ATTITUDE_RATE,
    BLOCK,
    CURRENT_PLANK,
    DERIVED,
    GRID_START,
    HEIGHTFIELD,
    HUB_FROM_G,
    HULL,
    HULL_CORNER_SLOT,
    PLANK,
    PLANK_ROWS,
    PLANK_STRIDE,
    SIDE,
    SIDE_ROWS,
    SIDE_STRIDE,
    TIRE_OUTPUT,
    TIRE_ROWS,
    TIRE_STRIDE,
    TRIG,
    P,
    state_rows,
)
from .parameters import N_PLANKS
from .terrain import GATE_MARGIN_IN, heightfield_cell, heightfield_corners, plank_near, tilt_plane
from .tire import (
    heightfield_tire_contact,
    heightfield_tire_roots,
    heightfield_tire_surface,
    plank_tire_contact,
    side_shape,
    stop_arm,
    tire_contact,
    tread_direction,
)

_TINY = 1e-300


_KERNELS = []


def _kernel(**options):
    """Mark a function as one of the attitude-specialized kernels, compiled with options."""
    def mark(function):
        _KERNELS.append((function, options))
        return function
    return mark


def _constants(attitude):
    """The module constants of one attitude's copy of the kernels."""
    quaternion = attitude == "quaternion"
    Y, YD = state_rows(attitude)
    return dict(QUATERNION=quaternion, Y=Y, A0=Y[3], XD=Y.xd_ips, WX=Y.wx_rad_per_s,
                TH_L=Y.thL_rad, THD_L=Y.thdL_rad_per_s, X_RATE=YD.x_in, A0_RATE=YD[3],
                TH_L_RATE=YD.thL_rad, XD_RATE=YD.xd_ips, WX_RATE=YD.wx_rad_per_s,
                THD_L_RATE=YD.thdL_rad_per_s)


# the quaternion attitude's constants, so the plain functions read as they run
QUATERNION = True
Y, _YD = state_rows("quaternion")
A0, XD, WX, TH_L, THD_L = Y[3], Y.xd_ips, Y.wx_rad_per_s, Y.thL_rad, Y.thdL_rad_per_s
X_RATE, A0_RATE, TH_L_RATE, XD_RATE, WX_RATE, THD_L_RATE = (
    _YD.x_in, _YD[3], _YD.thL_rad, _YD.xd_ips, _YD.wx_rad_per_s, _YD.thdL_rad_per_s)
assert _constants("quaternion") == dict(
    QUATERNION=QUATERNION, Y=Y, A0=A0, XD=XD, WX=WX, TH_L=TH_L, THD_L=THD_L, X_RATE=X_RATE,
    A0_RATE=A0_RATE, TH_L_RATE=TH_L_RATE, XD_RATE=XD_RATE, WX_RATE=WX_RATE, THD_L_RATE=THD_L_RATE)


@_kernel(inline="always", **FAST)
def euler_trig(W):
    """Sines and cosines of the Euler angles into rows TRIG (the Euler-angle variant): one
    inlined sine/cosine for the three angles, in its own lane loop, so it vectorizes."""
    if not QUATERNION:
        for angle in range(3):
            for l in range(LANES):
                sin_a, cos_a = sin_cos(W[(A0 + angle) * LANES + l])
                W[(TRIG.sin_roll + 2 * angle) * LANES + l] = sin_a
                W[(TRIG.cos_roll + 2 * angle) * LANES + l] = cos_a


@_kernel(inline="always", **FAST)
def attitude_and_rates(W, l, wx, wy, wz):
    """A into rows ATTITUDE, and the attitude states' rates into their rate rows."""
    if QUATERNION:
        q0, q1, q2, q3 = (W[A0 * LANES + l], W[(A0 + 1) * LANES + l], W[(A0 + 2) * LANES + l],
                          W[(A0 + 3) * LANES + l])
        a11, a12, a13, a21, a22, a23, a31, a32, a33 = quaternion_matrix(q0, q1, q2, q3)
        r0, r1, r2, r3 = quaternion_rates(q0, q1, q2, q3, wx, wy, wz)
        W[A0_RATE * LANES + l] = r0
        W[(A0_RATE + 1) * LANES + l] = r1
        W[(A0_RATE + 2) * LANES + l] = r2
        W[(A0_RATE + 3) * LANES + l] = r3
    else:
        sphi, cphi = W[TRIG.sin_roll * LANES + l], W[TRIG.cos_roll * LANES + l]
        sth, cth = W[TRIG.sin_pitch * LANES + l], W[TRIG.cos_pitch * LANES + l]
        a11, a12, a13, a21, a22, a23, a31, a32, a33 = euler_matrix(
            sphi, cphi, sth, cth, W[TRIG.sin_yaw * LANES + l], W[TRIG.cos_yaw * LANES + l])
        r0, r1, r2 = euler_rates(sphi, cphi, sth, cth, wx, wy, wz)
        W[A0_RATE * LANES + l] = r0
        W[(A0_RATE + 1) * LANES + l] = r1
        W[(A0_RATE + 2) * LANES + l] = r2
    W[ATTITUDE.a11 * LANES + l] = a11
    W[ATTITUDE.a12 * LANES + l] = a12
    W[ATTITUDE.a13 * LANES + l] = a13
    W[ATTITUDE.a21 * LANES + l] = a21
    W[ATTITUDE.a22 * LANES + l] = a22
    W[ATTITUDE.a23 * LANES + l] = a23
    W[ATTITUDE.a31 * LANES + l] = a31
    W[ATTITUDE.a32 * LANES + l] = a32
    W[ATTITUDE.a33 * LANES + l] = a33
    return a11, a12, a13, a21, a22, a23, a31, a32, a33

@_kernel(inline="always", **FAST)
def side_kinematics(W, l, side, a11, a12, a13, a21, a22, a23, a31, a32, a33, wgx, wgy, wgz, plane):
    """``kinematics`` for one side (0 left, 1 right), from A and the chassis's angular
    velocity in the global frame (rad/s); True if its tires lie on their side."""
    dx, dy, dz = W[DERIVED.down_x * LANES + l], W[DERIVED.down_y * LANES + l], W[DERIVED.down_z * LANES + l]
    threshold_sq = W[DERIVED.spin_threshold_sq * LANES + l]
    axle = P.left_axle_dir_x + 3 * side
    u0x, u0y, u0z = W[axle * LANES + l], W[(axle + 1) * LANES + l], W[(axle + 2) * LANES + l]
    ux = a11 * u0x + a12 * u0y + a13 * u0z
    uy = a21 * u0x + a22 * u0y + a23 * u0z
    uz = a31 * u0x + a32 * u0y + a33 * u0z
    thd = W[(THD_L + side) * LANES + l]
    swx = wgx + thd * ux
    swy = wgy + thd * uy
    swz = wgz + thd * uz
    row = SIDE_ROWS + SIDE_STRIDE * side
    W[(row + SIDE.axle_x) * LANES + l] = ux
    W[(row + SIDE.axle_y) * LANES + l] = uy
    W[(row + SIDE.axle_z) * LANES + l] = uz
    W[(row + SIDE.wheel_wx) * LANES + l] = swx
    W[(row + SIDE.wheel_wy) * LANES + l] = swy
    W[(row + SIDE.wheel_wz) * LANES + l] = swz
    W[(row + SIDE.spinning) * LANES + l] = select(swx * swx + swy * swy + swz * swz > threshold_sq, 1.0, 0.0)
    if not plane:
        return False
    ox, oy, oz, extent, s_sq, inv_s = side_shape(ux, uy, uz, dx, dy, dz, W[DERIVED.shape_plane_in * LANES + l],
                                                 W[DERIVED.shape_down_in * LANES + l],
                                                 W[DERIVED.shape_axle_in * LANES + l])
    W[(row + SIDE.offset_x) * LANES + l] = ox
    W[(row + SIDE.offset_y) * LANES + l] = oy
    W[(row + SIDE.offset_z) * LANES + l] = oz
    W[(row + SIDE.extent_in) * LANES + l] = extent
    ground_normal = W[DERIVED.ground_normal * LANES + l] != 0.0
    # selections of loads made in every lane: a load under a condition kept this
    # lane loop scalar on AVX2 (LLVM would need masked loads to vectorize it)
    nx = select(ground_normal, W[DERIVED.normal_x * LANES + l], 0.0)
    ny = select(ground_normal, W[DERIVED.normal_y * LANES + l], 0.0)
    nz = select(ground_normal, W[DERIVED.normal_z * LANES + l], -1.0)  # the listing's, above ground
    mx, my, mz, m_axle = stop_arm(ox, oy, oz, ux, uy, uz, nx, ny, nz, W[DERIVED.rim_fraction * LANES + l])
    W[(row + SIDE.stop_arm_x) * LANES + l] = mx
    W[(row + SIDE.stop_arm_y) * LANES + l] = my
    W[(row + SIDE.stop_arm_z) * LANES + l] = mz
    W[(row + SIDE.stop_axle_arm) * LANES + l] = m_axle
    # the tread's direction on the plane, for every tire of the side (the listing's
    # vertical normal with either sign: see tire_contact)
    tx, ty, tz, inv_t = tread_direction(ux, uy, uz, nx, ny, nz, s_sq, inv_s)  # d = -n
    W[(row + SIDE.tread_x) * LANES + l] = tx
    W[(row + SIDE.tread_y) * LANES + l] = ty
    W[(row + SIDE.tread_z) * LANES + l] = tz
    W[(row + SIDE.inv_tread) * LANES + l] = inv_t
    return inv_t == 0.0


@_kernel(inline="always", **FAST)
def kinematics(W, l, plane=True):
    """A, A skew(w), and each side's axle, wheel angular velocity and, with ``plane`` (a
    constant; not in a block whose every lane drives on the heightfield, whose tires
    take their shape at each tire's own normal), its tire shape and rim-stop arm on the
    plane. Returns True if, on the plane, some side's tires lie on their side (no tread
    direction: ``tire.tread_direction``)."""
    wx, wy, wz = W[WX * LANES + l], W[(WX + 1) * LANES + l], W[(WX + 2) * LANES + l]
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = attitude_and_rates(W, l, wx, wy, wz)
    W[ATTITUDE_RATE.d11 * LANES + l] = a12 * wz + a13 * -wy
    W[ATTITUDE_RATE.d12 * LANES + l] = a11 * -wz + a13 * wx
    W[ATTITUDE_RATE.d13 * LANES + l] = a11 * wy + a12 * -wx
    W[ATTITUDE_RATE.d21 * LANES + l] = a22 * wz + a23 * -wy
    W[ATTITUDE_RATE.d22 * LANES + l] = a21 * -wz + a23 * wx
    W[ATTITUDE_RATE.d23 * LANES + l] = a21 * wy + a22 * -wx
    W[ATTITUDE_RATE.d31 * LANES + l] = a32 * wz + a33 * -wy
    W[ATTITUDE_RATE.d32 * LANES + l] = a31 * -wz + a33 * wx
    W[ATTITUDE_RATE.d33 * LANES + l] = a31 * wy + a32 * -wx
    wgx = a11 * wx + a12 * wy + a13 * wz
    wgy = a21 * wx + a22 * wy + a23 * wz
    wgz = a31 * wx + a32 * wy + a33 * wz
    # the two sides written out, not a loop: an inner loop LLVM leaves rolled (its body
    # is long) keeps the lane loop around it scalar
    lying = side_kinematics(W, l, 0, a11, a12, a13, a21, a22, a23, a31, a32, a33, wgx, wgy, wgz, plane)
    lying |= side_kinematics(W, l, 1, a11, a12, a13, a21, a22, a23, a31, a32, a33, wgx, wgy, wgz, plane)
    return lying

@_kernel(inline="always", **FAST)
def hub_motion(W, l, tire):
    """The hub of one tire from G (in, global), its position and velocity (in, in/s, global)."""
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    d11, d12, d13 = (W[ATTITUDE_RATE.d11 * LANES + l], W[ATTITUDE_RATE.d12 * LANES + l],
                     W[ATTITUDE_RATE.d13 * LANES + l])
    d21, d22, d23 = (W[ATTITUDE_RATE.d21 * LANES + l], W[ATTITUDE_RATE.d22 * LANES + l],
                     W[ATTITUDE_RATE.d23 * LANES + l])
    d31, d32, d33 = (W[ATTITUDE_RATE.d31 * LANES + l], W[ATTITUDE_RATE.d32 * LANES + l],
                     W[ATTITUDE_RATE.d33 * LANES + l])
    hub = HUB_FROM_G + 3 * tire
    sx, sy, sz = W[hub * LANES + l], W[(hub + 1) * LANES + l], W[(hub + 2) * LANES + l]
    gx_, gy_, gz_ = a11 * sx + a12 * sy + a13 * sz, a21 * sx + a22 * sy + a23 * sz, a31 * sx + a32 * sy + a33 * sz
    hx = W[Y.x_in * LANES + l] + gx_
    hy = W[Y.y_in * LANES + l] + gy_
    hz = W[Y.z_in * LANES + l] + gz_
    vx = W[XD * LANES + l] + (d11 * sx + d12 * sy + d13 * sz)
    vy = W[(XD + 1) * LANES + l] + (d21 * sx + d22 * sy + d23 * sz)
    vz = W[(XD + 2) * LANES + l] + (d31 * sx + d32 * sy + d33 * sz)
    return gx_, gy_, gz_, hx, hy, hz, vx, vy, vz


@_kernel(inline="always", **FAST)
def tire_on_chassis(W, l, tire, listing):
    """Force of one tire on the plane, its moment about G and its axle torque, into the
    tire's rows (``listing``: see ``tire.tire_contact``)."""
    gx_, gy_, gz_, hx, hy, hz, vx, vy, vz = hub_motion(W, l, tire)
    row = SIDE_ROWS + SIDE_STRIDE * (tire // 3)
    ux = W[(row + SIDE.axle_x) * LANES + l]
    uy = W[(row + SIDE.axle_y) * LANES + l]
    uz = W[(row + SIDE.axle_z) * LANES + l]
    fx, fy, fz, rx, ry, rz, f_stop, load, in_contact = tire_contact(W, l, row, hx, hy, hz, vx, vy, vz,
                                                                    listing)
    # the contact point from G: (H - G) + rho
    cx = gx_ + rx
    cy = gy_ + ry
    cz = gz_ + rz
    out = TIRE_ROWS + TIRE_STRIDE * tire
    W[(out + TIRE_OUTPUT.fx_lbf) * LANES + l] = fx
    W[(out + TIRE_OUTPUT.fy_lbf) * LANES + l] = fy
    W[(out + TIRE_OUTPUT.fz_lbf) * LANES + l] = fz
    arm_x = W[(row + SIDE.stop_arm_x) * LANES + l]
    arm_y = W[(row + SIDE.stop_arm_y) * LANES + l]
    arm_z = W[(row + SIDE.stop_arm_z) * LANES + l]
    W[(out + TIRE_OUTPUT.mx_g_in_lbf) * LANES + l] = (cy * fz - cz * fy) + f_stop * arm_x
    W[(out + TIRE_OUTPUT.my_g_in_lbf) * LANES + l] = (cz * fx - cx * fz) + f_stop * arm_y
    W[(out + TIRE_OUTPUT.mz_g_in_lbf) * LANES + l] = (cx * fy - cy * fx) + f_stop * arm_z
    W[(out + TIRE_OUTPUT.axle_torque_in_lbf) * LANES + l] = (
        (ux * (ry * fz - rz * fy) + uy * (rz * fx - rx * fz) + uz * (rx * fy - ry * fx))
        + f_stop * W[(row + SIDE.stop_axle_arm) * LANES + l])
    W[(OUTPUT.normal_force_LF_lbf + tire) * LANES + l] = load
    W[(OUTPUT.contact_LF + tire) * LANES + l] = 1.0 if in_contact else 0.0


@_kernel(inline="always", **FAST)
def plank_on_tire(W, l, tire):
    """Add the current plank's force on one tire, its moment about G and its axle torque
    to the tire's rows (after ``tire_on_chassis``)."""
    gx_, gy_, gz_, hx, hy, hz, vx, vy, vz = hub_motion(W, l, tire)
    row = SIDE_ROWS + SIDE_STRIDE * (tire // 3)
    fx, fy, fz, mx, my, mz, f_nor, in_contact = plank_tire_contact(W, l, row, CURRENT_PLANK, hx, hy, hz,
                                                                   vx, vy, vz)
    surface_force_on_tire(W, l, tire, row, gx_, gy_, gz_, fx, fy, fz, mx, my, mz, f_nor, in_contact, False)


@_kernel(inline="always", **FAST)
def heightfield_surface_of_tire(W, l, tire):
    """The heightfield's tangent plane below one tire's hub (its height, slopes and roots
    in rows HEIGHTFIELD_SURFACE) and the tire's shape and frame on it, into rows
    HEIGHTFIELD_SURFACE."""
    _, _, _, _, _, hz, _, _, _ = hub_motion(W, l, tire)
    heightfield_tire_surface(W, l, SIDE_ROWS + SIDE_STRIDE * (tire // 3), hz)


@_kernel(inline="always", **FAST)
def heightfield_on_tire(W, l, tire, only, listing_direction):
    """Add the heightfield's force on one tire (its tangent plane and frame in rows
    HEIGHTFIELD_SURFACE), its moment about G and its axle torque to the tire's rows
    (after ``tire_on_chassis``); with ``only``, write them instead: the heightfield is
    the tire's whole ground (a block whose every lane drives on it, where
    ``tire_on_chassis``'s plane would give exactly 0). ``listing_direction``: see
    ``tire.contact_force``."""
    gx_, gy_, gz_, _, _, _, vx, vy, vz = hub_motion(W, l, tire)
    row = SIDE_ROWS + SIDE_STRIDE * (tire // 3)
    fx, fy, fz, mx, my, mz, f_nor, in_contact = heightfield_tire_contact(W, l, row, vx, vy, vz,
                                                                         listing_direction)
    surface_force_on_tire(W, l, tire, row, gx_, gy_, gz_, fx, fy, fz, mx, my, mz, f_nor, in_contact, only)


@_kernel(inline="always", **FAST)
def heightfield_forces_on_tire(W, tire, only, listing_direction):
    """``heightfield_on_tire`` in every lane, for ``only`` given as a constant, and with
    ``listing_direction`` made one."""
    if listing_direction:
        for l in range(LANES):
            heightfield_on_tire(W, l, tire, only, True)
    else:
        for l in range(LANES):
            heightfield_on_tire(W, l, tire, only, False)


@_kernel(inline="always", **FAST)
def written_or_added(W, at, value, only):
    """W[at] = value with ``only``, W[at] += value without."""
    W[at] = select(only, value, W[at] + value)


@_kernel(inline="always", **FAST)
def surface_force_on_tire(W, l, tire, row, gx_, gy_, gz_, fx, fy, fz, mx, my, mz, f_nor, in_contact, only):
    """Add a surface's force (lbf) and moment about the hub (in*lbf) on one tire, whose
    hub is at (gx_, gy_, gz_) from G (in), to the tire's rows, or write them (``only``)."""
    out = TIRE_ROWS + TIRE_STRIDE * tire
    torque = (W[(row + SIDE.axle_x) * LANES + l] * mx + W[(row + SIDE.axle_y) * LANES + l] * my
              + W[(row + SIDE.axle_z) * LANES + l] * mz)
    # ``only`` chooses values, not stores: a branch on it in the lane loop compiles to
    # masked loads and stores (vmaskmovpd on AVX2, slow on AMD's cores)
    written_or_added(W, (out + TIRE_OUTPUT.fx_lbf) * LANES + l, fx, only)
    written_or_added(W, (out + TIRE_OUTPUT.fy_lbf) * LANES + l, fy, only)
    written_or_added(W, (out + TIRE_OUTPUT.fz_lbf) * LANES + l, fz, only)
    written_or_added(W, (out + TIRE_OUTPUT.mx_g_in_lbf) * LANES + l, (gy_ * fz - gz_ * fy) + mx, only)
    written_or_added(W, (out + TIRE_OUTPUT.my_g_in_lbf) * LANES + l, (gz_ * fx - gx_ * fz) + my, only)
    written_or_added(W, (out + TIRE_OUTPUT.mz_g_in_lbf) * LANES + l, (gx_ * fy - gy_ * fx) + mz, only)
    written_or_added(W, (out + TIRE_OUTPUT.axle_torque_in_lbf) * LANES + l, torque, only)
    written_or_added(W, (OUTPUT.normal_force_LF_lbf + tire) * LANES + l, f_nor, only)
    at = (OUTPUT.contact_LF + tire) * LANES + l
    touching = in_contact | ((not only) & (W[at] != 0.0))
    W[at] = select(touching, 1.0, 0.0)


@_kernel(inline="always", **FAST)
def tire_sum(W, l, k, first, last):
    total = W[(TIRE_ROWS + TIRE_STRIDE * first + k) * LANES + l]
    for tire in range(first + 1, last + 1):
        total += W[(TIRE_ROWS + TIRE_STRIDE * tire + k) * LANES + l]
    return total


@_kernel(inline="always", **FAST)
def assemble(W, l):
    """Sums of forces and moments, motors, accelerations: the rate rows and OUTPUT."""
    fsx = tire_sum(W, l, TIRE_OUTPUT.fx_lbf, 0, 5) + W[HULL.fx_lbf * LANES + l]
    fsy = tire_sum(W, l, TIRE_OUTPUT.fy_lbf, 0, 5) + W[HULL.fy_lbf * LANES + l]
    fsz = tire_sum(W, l, TIRE_OUTPUT.fz_lbf, 0, 5) + W[HULL.fz_lbf * LANES + l]
    msx = tire_sum(W, l, TIRE_OUTPUT.mx_g_in_lbf, 0, 5) + W[HULL.mx_g_in_lbf * LANES + l]
    msy = tire_sum(W, l, TIRE_OUTPUT.my_g_in_lbf, 0, 5) + W[HULL.my_g_in_lbf * LANES + l]
    msz = tire_sum(W, l, TIRE_OUTPUT.mz_g_in_lbf, 0, 5) + W[HULL.mz_g_in_lbf * LANES + l]
    tau_l = tire_sum(W, l, TIRE_OUTPUT.axle_torque_in_lbf, 0, 2)
    tau_r = tire_sum(W, l, TIRE_OUTPUT.axle_torque_in_lbf, 3, 5)

    thd_l, thd_r = W[THD_L * LANES + l], W[(THD_L + 1) * LANES + l]
    tc_l, tc_r = throttle_at(W, l, W[CONTROL.stage_t_s * LANES + l])
    inv_w_max = W[DERIVED.inv_w_max * LANES + l]
    t_max = W[P.motor_stall_torque_in_lbf * LANES + l]
    torque_drive = W[DERIVED.torque_drive * LANES + l] != 0.0
    torque_l = tc_l if torque_drive else motor_torque(t_max, tc_l, thd_l, inv_w_max)
    torque_r = tc_r if torque_drive else motor_torque(t_max, tc_r, thd_r, inv_w_max)
    net_l = tau_l + torque_l
    net_r = tau_r + torque_r

    row_l, row_r = SIDE_ROWS, SIDE_ROWS + SIDE_STRIDE
    ulx, uly, ulz = (W[(row_l + SIDE.axle_x) * LANES + l], W[(row_l + SIDE.axle_y) * LANES + l],
                     W[(row_l + SIDE.axle_z) * LANES + l])
    urx, ury, urz = (W[(row_r + SIDE.axle_x) * LANES + l], W[(row_r + SIDE.axle_y) * LANES + l],
                     W[(row_r + SIDE.axle_z) * LANES + l])
    nmx = msx - net_l * ulx - net_r * urx
    nmy = msy - net_l * uly - net_r * ury
    nmz = msz - net_l * ulz - net_r * urz
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    nbx = a11 * nmx + a21 * nmy + a31 * nmz
    nby = a12 * nmx + a22 * nmy + a32 * nmz
    nbz = a13 * nmx + a23 * nmy + a33 * nmz

    # w x h, h = J w + sum J_s (u_s . w + thd_s) u_s (body axes), lbm in^2 / s^2
    wx, wy, wz = W[WX * LANES + l], W[(WX + 1) * LANES + l], W[(WX + 2) * LANES + l]
    jxx = W[P.chassis_roll_inertia_lbm_in2 * LANES + l]
    jyy = W[P.chassis_pitch_inertia_lbm_in2 * LANES + l]
    jzz = W[P.chassis_yaw_inertia_lbm_in2 * LANES + l]
    b_lx, b_ly, b_lz = (W[P.left_axle_dir_x * LANES + l], W[P.left_axle_dir_y * LANES + l],
                        W[P.left_axle_dir_z * LANES + l])
    b_rx, b_ry, b_rz = (W[P.right_axle_dir_x * LANES + l], W[P.right_axle_dir_y * LANES + l],
                        W[P.right_axle_dir_z * LANES + l])
    spin_l = W[P.left_wheels_inertia_lbm_in2 * LANES + l] * (b_lx * wx + b_ly * wy + b_lz * wz + thd_l)
    spin_r = W[P.right_wheels_inertia_lbm_in2 * LANES + l] * (b_rx * wx + b_ry * wy + b_rz * wz + thd_r)
    hx = jxx * wx + spin_l * b_lx + spin_r * b_rx
    hy = jyy * wy + spin_l * b_ly + spin_r * b_ry
    hz = jzz * wz + spin_l * b_lz + spin_r * b_rz
    gyro = W[DERIVED.gyroscopic * LANES + l]
    wdx = W[DERIVED.gc_over_jxx * LANES + l] * nbx - gyro * (W[DERIVED.inv_jxx * LANES + l] * (wy * hz - wz * hy))
    wdy = W[DERIVED.gc_over_jyy * LANES + l] * nby - gyro * (W[DERIVED.inv_jyy * LANES + l] * (wz * hx - wx * hz))
    wdz = W[DERIVED.gc_over_jzz * LANES + l] * nbz - gyro * (W[DERIVED.inv_jzz * LANES + l] * (wx * hy - wy * hx))
    thdd_l = W[DERIVED.gc_over_jl * LANES + l] * net_l - gyro * (b_lx * wdx + b_ly * wdy + b_lz * wdz)
    thdd_r = W[DERIVED.gc_over_jr * LANES + l] * net_r - gyro * (b_rx * wdx + b_ry * wdy + b_rz * wdz)

    mass = W[P.chassis_mass_lbm * LANES + l]
    inv_mass = W[DERIVED.inv_mass * LANES + l]
    xdd = (fsx * 32.174 * 12.0) * inv_mass
    ydd = (fsy * 32.174 * 12.0) * inv_mass
    zdd = (fsz * 32.174 * 12.0 + mass * W[P.gravity_ips2 * LANES + l]) * inv_mass

    xd, yd, zd = W[XD * LANES + l], W[(XD + 1) * LANES + l], W[(XD + 2) * LANES + l]
    W[X_RATE * LANES + l] = xd
    W[(X_RATE + 1) * LANES + l] = yd
    W[(X_RATE + 2) * LANES + l] = zd
    W[TH_L_RATE * LANES + l] = thd_l
    W[(TH_L_RATE + 1) * LANES + l] = thd_r
    W[XD_RATE * LANES + l] = xdd
    W[(XD_RATE + 1) * LANES + l] = ydd
    W[(XD_RATE + 2) * LANES + l] = zdd
    W[WX_RATE * LANES + l] = wdx
    W[(WX_RATE + 1) * LANES + l] = wdy
    W[(WX_RATE + 2) * LANES + l] = wdz
    W[THD_L_RATE * LANES + l] = thdd_l
    W[(THD_L_RATE + 1) * LANES + l] = thdd_r

    W[OUTPUT.throttle_left * LANES + l] = tc_l
    W[OUTPUT.throttle_right * LANES + l] = tc_r
    W[OUTPUT.motor_torque_left_in_lbf * LANES + l] = torque_l
    W[OUTPUT.motor_torque_right_in_lbf * LANES + l] = torque_r
    W[OUTPUT.left_wheel_speed_rad_per_s * LANES + l] = thd_l
    W[OUTPUT.right_wheel_speed_rad_per_s * LANES + l] = thd_r


@_kernel(inline="always", **FAST)
def report(W, l):
    """The OUTPUT rows only the event rules and the trajectories read (speeds, heading,
    lateral acceleration, the upright cosine, the reported roll and pitch)."""
    a11, a21 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a21 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    xd, yd, zd = W[XD * LANES + l], W[(XD + 1) * LANES + l], W[(XD + 2) * LANES + l]
    xdd, ydd = W[XD_RATE * LANES + l], W[(XD_RATE + 1) * LANES + l]
    wx, wy, wz = W[WX * LANES + l], W[(WX + 1) * LANES + l], W[(WX + 2) * LANES + l]
    # heading: the body x axis's horizontal direction; |(a11, a21)| = |(a32, a33)| (A's
    # first column and last row have the same a31)
    cos_pitch = math.sqrt(a32 * a32 + a33 * a33)
    inv_heading = 1.0 / (cos_pitch if cos_pitch > _TINY else _TINY)
    hdx, hdy = a11 * inv_heading, a21 * inv_heading
    W[OUTPUT.lateral_accel_ips2 * LANES + l] = -hdy * xdd + hdx * ydd
    W[OUTPUT.forward_speed_ips * LANES + l] = hdx * xd + hdy * yd
    W[OUTPUT.ground_speed_ips * LANES + l] = math.sqrt(xd * xd + yd * yd)
    W[OUTPUT.speed_sq_ips2 * LANES + l] = xd * xd + yd * yd + zd * zd
    W[OUTPUT.angular_speed_sq_rad2_per_s2 * LANES + l] = wx * wx + wy * wy + wz * wz
    W[OUTPUT.upright_cos * LANES + l] = a33
    if QUATERNION:
        roll, pitch = reported_roll_pitch(a31, a32, a33, cos_pitch, W[OUTPUT.roll_rad * LANES + l],
                                          W[OUTPUT.pitch_rad * LANES + l])
    else:
        roll, pitch = W[A0 * LANES + l], W[(A0 + 1) * LANES + l]
    W[OUTPUT.roll_rad * LANES + l] = roll
    W[OUTPUT.pitch_rad * LANES + l] = pitch


@_kernel(inline="always", **FAST)
def load_plank(W, plank):
    """Copy plank slot ``plank``'s rows into the current plank's (``CURRENT_PLANK``)."""
    for k in range(PLANK_STRIDE):
        source = (PLANK_ROWS + PLANK_STRIDE * plank + k) * LANES
        target = (PLANK_ROWS + PLANK_STRIDE * CURRENT_PLANK + k) * LANES
        for l in range(LANES):
            W[target + l] = W[source + l]


@_kernel(**FAST)  # called once per plank, not inlined: one compiled copy serves every plank
def plank_block(W):
    """The current plank's (``load_plank``) forces on every lane's tires and hull, each
    computed only in blocks where some lane's tire (or hull corner) is within reach of it
    (``derivative_block`` calls it only where some lane's vehicle is)."""
    plank = CURRENT_PLANK
    for tire in range(6):
        tire_near = False
        for l in range(LANES):
            _, _, _, hx, hy, hz, _, _, _ = hub_motion(W, l, tire)
            tire_near |= plank_near(W, l, plank, hx, hy, hz, W[P.tire_radius_in * LANES + l])
        if tire_near:
            for l in range(LANES):
                plank_on_tire(W, l, tire)
    hull_near = False
    for l in range(LANES):
        height = lowest_corner_height(W, l, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l],
                                      W[Y.z_in * LANES + l], W[DERIVED.normal_x * LANES + l],
                                      W[DERIVED.normal_y * LANES + l], W[DERIVED.normal_z * LANES + l])
        hull_near |= ((W[DERIVED.hull_contact * LANES + l] != 0.0)
                      & (height < W[(PLANK_ROWS + PLANK_STRIDE * plank + PLANK.height_in) * LANES + l]
                         + GATE_MARGIN_IN))
    if hull_near:
        for l in range(LANES):
            hull_forces(W, l, plank, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l], W[Y.z_in * LANES + l],
                        W[XD * LANES + l], W[(XD + 1) * LANES + l], W[(XD + 2) * LANES + l])


@_kernel(**FAST)  # called, not inlined: compiled once
def heightfield_block(W, only):
    """The heightfield's forces on every lane's tires and hull (the hull's only in blocks
    where some lane's hull may reach it); with ``only`` (a block whose every lane drives
    on the heightfield, where the plane gives nothing) the tires' rows are written, not
    added to."""
    n_x, n_y = W[GRID_START + HEIGHTFIELD.n_x], W[GRID_START + HEIGHTFIELD.n_y]
    x0, y0 = W[GRID_START + HEIGHTFIELD.x0_in], W[GRID_START + HEIGHTFIELD.y0_in]
    inv_spacing = W[GRID_START + HEIGHTFIELD.inv_spacing_per_in]
    # the listing's rolling direction (a square root and a division per tire) only in
    # blocks where some lane rolls along it, or has an axle steep enough to lie along
    # some normal of the grid (there a tire loses its tread direction)
    axle_z_limit = W[GRID_START + HEIGHTFIELD.tread_axle_z_limit]
    listing_direction = False
    for l in range(LANES):
        listing_direction |= W[DERIVED.tread_rolling * LANES + l] == 0.0
        for side in range(2):
            listing_direction |= abs(W[(SIDE_ROWS + SIDE_STRIDE * side + SIDE.axle_z) * LANES + l]) >= axle_z_limit
    for tire in range(6):
        for l in range(LANES):
            _, _, _, hx, hy, _, _, _, _ = hub_motion(W, l, tire)
            heightfield_cell(W, l, hx, hy, n_x, n_y, x0, y0, inv_spacing)
        heightfield_corners(W, tire)
        row = SIDE_ROWS + SIDE_STRIDE * (tire // 3)
        for l in range(LANES):
            heightfield_tire_roots(W, l, row, inv_spacing, tire)
        for l in range(LANES):
            heightfield_surface_of_tire(W, l, tire)
        # each choice a constant of its own loop: a choice inside one compiles to a
        # branch per store
        if only:
            heightfield_forces_on_tire(W, tire, True, listing_direction)
        else:
            heightfield_forces_on_tire(W, tire, False, listing_direction)
    hull_near = False
    top = W[GRID_START + HEIGHTFIELD.max_height_in]
    for l in range(LANES):
        height = lowest_corner_height(W, l, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l],
                                      W[Y.z_in * LANES + l], 0.0, 0.0, -1.0)
        hull_near |= (W[DERIVED.hull_contact * LANES + l] != 0.0) & (height < top + GATE_MARGIN_IN)
    if hull_near:
        # a corner at a time, like a tire: its cell, then its force only in blocks where
        # some lane's corner is below the heightfield
        for k in range(8):
            for l in range(LANES):
                rx, ry, _ = corner_from_g(W, l, k)
                heightfield_cell(W, l, W[Y.x_in * LANES + l] + rx, W[Y.y_in * LANES + l] + ry, n_x, n_y,
                                 x0, y0, inv_spacing)
            heightfield_corners(W, HULL_CORNER_SLOT + k)
            inside = False
            for l in range(LANES):
                inside |= heightfield_corner_inside(W, l, k, W[Y.z_in * LANES + l])
            if inside:
                for l in range(LANES):
                    heightfield_corner_forces(W, l, k, W[Y.z_in * LANES + l], W[XD * LANES + l],
                                              W[(XD + 1) * LANES + l], W[(XD + 2) * LANES + l], inv_spacing)


@_kernel(**FAST)
def derivative_block(W):
    """State derivative of every lane of a block at its stage time (row CONTROL.stage_t_s,
    s), into the rate rows, and the OUTPUT rows the event rules read."""
    tilt_plane(W)
    euler_trig(W)
    # the heightfield: only in blocks where some lane drives on it; the plane only in
    # blocks where some lane does not (it gives a heightfield lane's tires and hull 0)
    heightfield = W[BLOCK.any_heightfield * LANES] != 0.0
    plane = W[BLOCK.any_plane * LANES] != 0.0
    lying = False
    if plane:
        for l in range(LANES):
            lying |= kinematics(W, l)
    else:
        for l in range(LANES):
            kinematics(W, l, False)
    if plane:
        # the listing's rolling direction costs a square root and a division per tire,
        # and its vertical normal a dozen selections: computed only in blocks where some
        # lane takes one of them, drives on the heightfield (where the plane gives 0) or
        # has tires lying on their side (which roll the listing's way)
        listing = (W[BLOCK.any_listing_choice * LANES] != 0.0) | lying
        if listing:
            for tire in range(6):
                for l in range(LANES):
                    tire_on_chassis(W, l, tire, True)
        else:
            for tire in range(6):
                for l in range(LANES):
                    tire_on_chassis(W, l, tire, False)
    touching = False
    for l in range(LANES):
        for row in HULL:
            W[row * LANES + l] = 0.0
    if plane:
        for l in range(LANES):
            height = lowest_corner_height(W, l, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l],
                                          W[Y.z_in * LANES + l], W[DERIVED.normal_x * LANES + l],
                                          W[DERIVED.normal_y * LANES + l], W[DERIVED.normal_z * LANES + l])
            touching |= (W[DERIVED.hull_contact * LANES + l] != 0.0) & (height < GATE_MARGIN_IN)
    if touching:  # the hull's forces only in blocks where some lane's hull meets the ground
        for l in range(LANES):
            hull_forces(W, l, -1, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l], W[Y.z_in * LANES + l],
                        W[XD * LANES + l], W[(XD + 1) * LANES + l], W[(XD + 2) * LANES + l])
    if heightfield:
        heightfield_block(W, not plane)
    # planks: only in blocks where some lane's vehicle is within reach of one
    n_planks = W[BLOCK.most_planks * LANES]
    for plank in range(N_PLANKS):
        if n_planks > plank:
            near = False
            for l in range(LANES):
                near |= plank_near(W, l, plank, W[Y.x_in * LANES + l], W[Y.y_in * LANES + l],
                                   W[Y.z_in * LANES + l], W[DERIVED.reach_in * LANES + l])
            if near:  # some lane's vehicle is within reach of the plank
                load_plank(W, plank)
                plank_block(W)
    for l in range(LANES):
        assemble(W, l)
    # the reports only at a step's start (every lane of a block is at the same stage):
    # the event rules and trajectories read no other stage's
    if W[CONTROL.stage_t_s * LANES] == W[CONTROL.t_s * LANES]:
        for l in range(LANES):
            report(W, l)

@_kernel(**FAST)
def position_rates_block(W):
    """Rates of the position states from the current state, into the rate rows (for
    semi-implicit Euler): velocity of G, attitude rates, wheel speeds."""
    euler_trig(W)
    for l in range(LANES):
        wx, wy, wz = W[WX * LANES + l], W[(WX + 1) * LANES + l], W[(WX + 2) * LANES + l]
        attitude_and_rates(W, l, wx, wy, wz)
        for i in range(3):
            W[(X_RATE + i) * LANES + l] = W[(XD + i) * LANES + l]
        for i in range(2):
            W[(TH_L_RATE + i) * LANES + l] = W[(THD_L + i) * LANES + l]

@_kernel(inline="always", **FAST)
def project_block(W, refused):
    """After a step: the quaternion back to unit length in every lane that stepped."""
    if QUATERNION:
        for l in range(LANES):
            q0, q1, q2, q3 = (W[A0 * LANES + l], W[(A0 + 1) * LANES + l], W[(A0 + 2) * LANES + l],
                              W[(A0 + 3) * LANES + l])
            inv = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
            stepped = (W[CONTROL.active * LANES + l] != 0.0) & (not refused[l])
            W[A0 * LANES + l] = select(stepped, q0 * inv, q0)
            W[(A0 + 1) * LANES + l] = select(stepped, q1 * inv, q1)
            W[(A0 + 2) * LANES + l] = select(stepped, q2 * inv, q2)
            W[(A0 + 3) * LANES + l] = select(stepped, q3 * inv, q3)


def build(attitude):
    """(derivative_block, position_rates_block, project_block) compiled for one attitude."""
    namespace = dict(globals())
    namespace.update(_constants(attitude))
    for function, options in _KERNELS:
        copy = FunctionType(function.__code__, namespace, function.__name__, function.__defaults__)
        # a name of its own: compiled code is linked by name, and two cached copies under
        # one name would resolve to whichever was loaded first
        copy.__qualname__ = f"{function.__qualname__}_{attitude}"
        namespace[function.__name__] = njit(**options)(copy)
    return (namespace["derivative_block"], namespace["position_rates_block"],
            namespace["project_block"])
