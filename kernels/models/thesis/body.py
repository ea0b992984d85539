"""Rigid-body derivative of the thesis model (listings ``sixwh_yd.m`` and ``sixwh_makeA.m``).

Chassis with two wheel triplets, 16 states in the listing's order:
x, y, z of the mass center G (in, global, z down), roll, pitch, yaw (rad, z-y-x Euler
angles), left and right triplet angles (rad), the velocity of G (in/s, global), the
body-fixed angular velocity (rad/s), left and right wheel speeds (rad/s).

This is the faithful variant: no w x (J w) term in the chassis's Euler equation, the
wheel triplets' gyroscopic moments neglected, and the listing's order of operations.

A block's derivative is three vectorized lane loops: the kinematics every tire needs,
then the six tires (one loop per tire, so the tire code is compiled once), then the
sums of forces and moments, the motors, and the accelerations.
"""

import math

from numba import njit

from ...flags import FAST
from ...layout import CONTROL, LANES, OUTPUT
from ...select import select
from ...throttle import throttle_at
from ...trig import sin_cos
from .layout import (
    ATTITUDE,
    ATTITUDE_RATE,
    AXLE,
    DERIVED,
    DESIGN_POINT,
    DESIGN_POINT_VELOCITY,
    EULER_RATES,
    ROLL_DIRECTION,
    SPIN,
    TIRE_OUTPUT,
    TIRE_ROWS,
    TIRE_STRIDE,
    TRIG,
    YD,
    P,
    Y,
)
from .motor import motor_torque
from .tire import rolling_direction, tire_contact


@njit(inline="always", **FAST)
def _kinematics(W, l):
    """Attitude matrix, its derivative, Euler rates, wheel spins and the design point."""
    wx, wy, wz = W[Y.wx_rad_per_s * LANES + l], W[Y.wy_rad_per_s * LANES + l], W[Y.wz_rad_per_s * LANES + l]

    # A = Az Ay Ax and Ad = A skew(w)  (sixwh_makeA)
    sphi, cphi = W[TRIG.sin_roll * LANES + l], W[TRIG.cos_roll * LANES + l]
    sth, cth = W[TRIG.sin_pitch * LANES + l], W[TRIG.cos_pitch * LANES + l]
    spsi, cpsi = W[TRIG.sin_yaw * LANES + l], W[TRIG.cos_yaw * LANES + l]
    b13 = cpsi * sth
    b23 = spsi * sth
    a11 = cpsi * cth
    a12 = -spsi * cphi + b13 * sphi
    a13 = -spsi * -sphi + b13 * cphi
    a21 = spsi * cth
    a22 = cpsi * cphi + b23 * sphi
    a23 = cpsi * -sphi + b23 * cphi
    a31 = -sth
    a32 = cth * sphi
    a33 = cth * cphi
    d11 = a12 * wz + a13 * -wy
    d12 = a11 * -wz + a13 * wx
    d13 = a11 * wy + a12 * -wx
    d21 = a22 * wz + a23 * -wy
    d22 = a21 * -wz + a23 * wx
    d23 = a21 * wy + a22 * -wx
    d31 = a32 * wz + a33 * -wy
    d32 = a31 * -wz + a33 * wx
    d33 = a31 * wy + a32 * -wx
    W[ATTITUDE.a11 * LANES + l] = a11
    W[ATTITUDE.a12 * LANES + l] = a12
    W[ATTITUDE.a13 * LANES + l] = a13
    W[ATTITUDE.a21 * LANES + l] = a21
    W[ATTITUDE.a22 * LANES + l] = a22
    W[ATTITUDE.a23 * LANES + l] = a23
    W[ATTITUDE.a31 * LANES + l] = a31
    W[ATTITUDE.a32 * LANES + l] = a32
    W[ATTITUDE.a33 * LANES + l] = a33
    W[ATTITUDE_RATE.d11 * LANES + l] = d11
    W[ATTITUDE_RATE.d12 * LANES + l] = d12
    W[ATTITUDE_RATE.d13 * LANES + l] = d13
    W[ATTITUDE_RATE.d21 * LANES + l] = d21
    W[ATTITUDE_RATE.d22 * LANES + l] = d22
    W[ATTITUDE_RATE.d23 * LANES + l] = d23
    W[ATTITUDE_RATE.d31 * LANES + l] = d31
    W[ATTITUDE_RATE.d32 * LANES + l] = d32
    W[ATTITUDE_RATE.d33 * LANES + l] = d33

    # Euler angle rates, T w / cos(pitch); singular at pitch +-90 deg, as in the listing
    inv_cth = 1.0 / cth
    t12 = sth * sphi * inv_cth
    t13 = sth * cphi * inv_cth
    t22 = cth * cphi * inv_cth
    t23 = -cth * sphi * inv_cth
    t32 = sphi * inv_cth
    t33 = cphi * inv_cth
    W[EULER_RATES.roll * LANES + l] = wx + t12 * wy + t13 * wz  # T11 = cos/cos = 1
    W[EULER_RATES.pitch * LANES + l] = t22 * wy + t23 * wz
    W[EULER_RATES.yaw * LANES + l] = t32 * wy + t33 * wz

    # chassis angular velocity, axle directions and wheel angular velocities, global
    wgx = a11 * wx + a12 * wy + a13 * wz
    wgy = a21 * wx + a22 * wy + a23 * wz
    wgz = a31 * wx + a32 * wy + a33 * wz
    ulx0 = W[P.left_axle_dir_x * LANES + l]
    uly0 = W[P.left_axle_dir_y * LANES + l]
    ulz0 = W[P.left_axle_dir_z * LANES + l]
    urx0 = W[P.right_axle_dir_x * LANES + l]
    ury0 = W[P.right_axle_dir_y * LANES + l]
    urz0 = W[P.right_axle_dir_z * LANES + l]
    ulx = a11 * ulx0 + a12 * uly0 + a13 * ulz0
    uly = a21 * ulx0 + a22 * uly0 + a23 * ulz0
    ulz = a31 * ulx0 + a32 * uly0 + a33 * ulz0
    urx = a11 * urx0 + a12 * ury0 + a13 * urz0
    ury = a21 * urx0 + a22 * ury0 + a23 * urz0
    urz = a31 * urx0 + a32 * ury0 + a33 * urz0
    thd_l, thd_r = W[Y.thdL_rad_per_s * LANES + l], W[Y.thdR_rad_per_s * LANES + l]
    W[AXLE.left_x * LANES + l] = ulx
    W[AXLE.left_y * LANES + l] = uly
    W[AXLE.left_z * LANES + l] = ulz
    W[AXLE.right_x * LANES + l] = urx
    W[AXLE.right_y * LANES + l] = ury
    W[AXLE.right_z * LANES + l] = urz
    ux, uy, spin = rolling_direction(wgx + thd_l * ulx, wgy + thd_l * uly, wgz + thd_l * ulz,
                                     ulx, uly, W[DERIVED.spin_threshold_sq * LANES + l])
    W[ROLL_DIRECTION.left_x * LANES + l] = ux
    W[ROLL_DIRECTION.left_y * LANES + l] = uy
    W[SPIN.left_rad_per_s * LANES + l] = spin
    ux, uy, spin = rolling_direction(wgx + thd_r * urx, wgy + thd_r * ury, wgz + thd_r * urz,
                                     urx, ury, W[DERIVED.spin_threshold_sq * LANES + l])
    W[ROLL_DIRECTION.right_x * LANES + l] = ux
    W[ROLL_DIRECTION.right_y * LANES + l] = uy
    W[SPIN.right_rad_per_s * LANES + l] = spin

    # design point D (front axle midline): rD = rG - A sG, rdD = rdG - Ad sG
    sgx, sgy, sgz = W[P.cg_x_in * LANES + l], W[P.cg_y_in * LANES + l], W[P.cg_z_in * LANES + l]
    W[DESIGN_POINT.x_in * LANES + l] = W[Y.x_in * LANES + l] - (a11 * sgx + a12 * sgy + a13 * sgz)
    W[DESIGN_POINT.y_in * LANES + l] = W[Y.y_in * LANES + l] - (a21 * sgx + a22 * sgy + a23 * sgz)
    W[DESIGN_POINT.z_in * LANES + l] = W[Y.z_in * LANES + l] - (a31 * sgx + a32 * sgy + a33 * sgz)
    W[DESIGN_POINT_VELOCITY.x_ips * LANES + l] = W[Y.xd_ips * LANES + l] - (d11 * sgx + d12 * sgy + d13 * sgz)
    W[DESIGN_POINT_VELOCITY.y_ips * LANES + l] = W[Y.yd_ips * LANES + l] - (d21 * sgx + d22 * sgy + d23 * sgz)
    W[DESIGN_POINT_VELOCITY.z_ips * LANES + l] = W[Y.zd_ips * LANES + l] - (d31 * sgx + d32 * sgy + d33 * sgz)


@njit(inline="always", **FAST)
def _tire_on_chassis(W, l, tire):
    """Force of one tire and its moments about G and about its hub, into the tire's rows."""
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    d11, d12, d13 = W[ATTITUDE_RATE.d11 * LANES + l], W[ATTITUDE_RATE.d12 * LANES + l], W[ATTITUDE_RATE.d13 * LANES + l]
    d21, d22, d23 = W[ATTITUDE_RATE.d21 * LANES + l], W[ATTITUDE_RATE.d22 * LANES + l], W[ATTITUDE_RATE.d23 * LANES + l]
    d31, d32, d33 = W[ATTITUDE_RATE.d31 * LANES + l], W[ATTITUDE_RATE.d32 * LANES + l], W[ATTITUDE_RATE.d33 * LANES + l]
    hub = P.hub_LF_x_in + 3 * tire  # hubs x, y, z in TIRES order
    sx, sy, sz = W[hub * LANES + l], W[(hub + 1) * LANES + l], W[(hub + 2) * LANES + l]
    # rH = rD + A sH, rdH = rdD + Ad sH
    hx = W[DESIGN_POINT.x_in * LANES + l] + (a11 * sx + a12 * sy + a13 * sz)
    hy = W[DESIGN_POINT.y_in * LANES + l] + (a21 * sx + a22 * sy + a23 * sz)
    hz = W[DESIGN_POINT.z_in * LANES + l] + (a31 * sx + a32 * sy + a33 * sz)
    vx = W[DESIGN_POINT_VELOCITY.x_ips * LANES + l] + (d11 * sx + d12 * sy + d13 * sz)
    vy = W[DESIGN_POINT_VELOCITY.y_ips * LANES + l] + (d21 * sx + d22 * sy + d23 * sz)
    vz = W[DESIGN_POINT_VELOCITY.z_ips * LANES + l] + (d31 * sx + d32 * sy + d33 * sz)
    side = tire // 3
    cz, fx, fy, fz, in_contact = tire_contact(
        hx, hy, hz, vx, vy, vz,
        W[(ROLL_DIRECTION.left_x + 2 * side) * LANES + l],
        W[(ROLL_DIRECTION.left_y + 2 * side) * LANES + l],
        W[(SPIN.left_rad_per_s + side) * LANES + l],
        W[P.tire_radius_in * LANES + l], W[P.tire_stiffness_lbf_per_in * LANES + l],
        W[P.tire_damping_lbf_s_per_in * LANES + l], W[P.tire_adhesion_coeff * LANES + l],
        W[P.tire_rolling_resistance_coeff * LANES + l], W[DERIVED.inv_vsat_trac * LANES + l],
        W[DERIVED.inv_vsat_lat * LANES + l], W[DERIVED.inv_vsat_rr * LANES + l],
        W[DERIVED.tan_slope * LANES + l])
    # moment about G of the force at the contact point C = (hx, hy, cz)
    dx = hx - W[Y.x_in * LANES + l]
    dy = hy - W[Y.y_in * LANES + l]
    dz = cz - W[Y.z_in * LANES + l]
    # moment about the hub: C - H = (0, 0, cz - hz)
    rho_z = cz - hz
    out = TIRE_ROWS + TIRE_STRIDE * tire
    W[(out + TIRE_OUTPUT.fx_lbf) * LANES + l] = fx
    W[(out + TIRE_OUTPUT.fy_lbf) * LANES + l] = fy
    W[(out + TIRE_OUTPUT.fz_lbf) * LANES + l] = fz
    W[(out + TIRE_OUTPUT.mx_g_in_lbf) * LANES + l] = dy * fz - dz * fy
    W[(out + TIRE_OUTPUT.my_g_in_lbf) * LANES + l] = dz * fx - dx * fz
    W[(out + TIRE_OUTPUT.mz_g_in_lbf) * LANES + l] = dx * fy - dy * fx
    W[(out + TIRE_OUTPUT.mx_hub_in_lbf) * LANES + l] = -(rho_z * fy)
    W[(out + TIRE_OUTPUT.my_hub_in_lbf) * LANES + l] = rho_z * fx
    W[(OUTPUT.normal_force_LF_lbf + tire) * LANES + l] = select(in_contact, -fz, 0.0)
    W[(OUTPUT.contact_LF + tire) * LANES + l] = select(in_contact, 1.0, 0.0)


@njit(inline="always", **FAST)
def _tire_sum(W, l, k, first, last):
    """Sum of component k of the tire rows over tires first..last, in the listing's order."""
    total = W[(TIRE_ROWS + TIRE_STRIDE * first + k) * LANES + l]
    for tire in range(first + 1, last + 1):
        total += W[(TIRE_ROWS + TIRE_STRIDE * tire + k) * LANES + l]
    return total


@njit(inline="always", **FAST)
def _assemble(W, l):
    """Sums of tire forces and moments, motors, accelerations: rows YD and OUTPUT."""
    fsx = _tire_sum(W, l, TIRE_OUTPUT.fx_lbf, 0, 5)
    fsy = _tire_sum(W, l, TIRE_OUTPUT.fy_lbf, 0, 5)
    fsz = _tire_sum(W, l, TIRE_OUTPUT.fz_lbf, 0, 5)
    msx = _tire_sum(W, l, TIRE_OUTPUT.mx_g_in_lbf, 0, 5)
    msy = _tire_sum(W, l, TIRE_OUTPUT.my_g_in_lbf, 0, 5)
    msz = _tire_sum(W, l, TIRE_OUTPUT.mz_g_in_lbf, 0, 5)
    # the triplets' moments about their axles have no z part: C - H is vertical
    mlx = _tire_sum(W, l, TIRE_OUTPUT.mx_hub_in_lbf, 0, 2)
    mly = _tire_sum(W, l, TIRE_OUTPUT.my_hub_in_lbf, 0, 2)
    mrx = _tire_sum(W, l, TIRE_OUTPUT.mx_hub_in_lbf, 3, 5)
    mry = _tire_sum(W, l, TIRE_OUTPUT.my_hub_in_lbf, 3, 5)

    thd_l, thd_r = W[Y.thdL_rad_per_s * LANES + l], W[Y.thdR_rad_per_s * LANES + l]
    tc_l, tc_r = throttle_at(W, l, W[CONTROL.stage_t_s * LANES + l])
    inv_w_max = W[DERIVED.inv_w_max * LANES + l]
    t_max = W[P.motor_stall_torque_in_lbf * LANES + l]
    torque_l = motor_torque(t_max, tc_l, thd_l, inv_w_max)
    torque_r = motor_torque(t_max, tc_r, thd_r, inv_w_max)

    ulx, uly, ulz = W[AXLE.left_x * LANES + l], W[AXLE.left_y * LANES + l], W[AXLE.left_z * LANES + l]
    urx, ury, urz = W[AXLE.right_x * LANES + l], W[AXLE.right_y * LANES + l], W[AXLE.right_z * LANES + l]
    net_l = (ulx * mlx + uly * mly + ulz * 0.0) + torque_l
    net_r = (urx * mrx + ury * mry + urz * 0.0) + torque_r

    # chassis moment: tires minus the motors' reaction, to body-fixed axes by A'
    nmx = msx - net_l * ulx - net_r * urx
    nmy = msy - net_l * uly - net_r * ury
    nmz = msz - net_l * ulz - net_r * urz
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    nbx = a11 * nmx + a21 * nmy + a31 * nmz
    nby = a12 * nmx + a22 * nmy + a32 * nmz
    nbz = a13 * nmx + a23 * nmy + a33 * nmz

    mass = W[P.chassis_mass_lbm * LANES + l]
    inv_mass = W[DERIVED.inv_mass * LANES + l]
    # the listing writes sumF2*32.174*12, evaluated left to right
    xdd = (fsx * 32.174 * 12.0) * inv_mass
    ydd = (fsy * 32.174 * 12.0) * inv_mass
    zdd = (fsz * 32.174 * 12.0 + mass * W[P.gravity_ips2 * LANES + l]) * inv_mass

    xd, yd = W[Y.xd_ips * LANES + l], W[Y.yd_ips * LANES + l]
    W[YD.x_in * LANES + l] = xd
    W[YD.y_in * LANES + l] = yd
    W[YD.z_in * LANES + l] = W[Y.zd_ips * LANES + l]
    W[YD.roll_rad * LANES + l] = W[EULER_RATES.roll * LANES + l]
    W[YD.pitch_rad * LANES + l] = W[EULER_RATES.pitch * LANES + l]
    W[YD.yaw_rad * LANES + l] = W[EULER_RATES.yaw * LANES + l]
    W[YD.thL_rad * LANES + l] = thd_l
    W[YD.thR_rad * LANES + l] = thd_r
    W[YD.xd_ips * LANES + l] = xdd
    W[YD.yd_ips * LANES + l] = ydd
    W[YD.zd_ips * LANES + l] = zdd
    W[YD.wx_rad_per_s * LANES + l] = W[DERIVED.gc_over_jxx * LANES + l] * nbx
    W[YD.wy_rad_per_s * LANES + l] = W[DERIVED.gc_over_jyy * LANES + l] * nby
    W[YD.wz_rad_per_s * LANES + l] = W[DERIVED.gc_over_jzz * LANES + l] * nbz
    W[YD.thdL_rad_per_s * LANES + l] = W[DERIVED.gc_over_jl * LANES + l] * net_l
    W[YD.thdR_rad_per_s * LANES + l] = W[DERIVED.gc_over_jr * LANES + l] * net_r

    W[OUTPUT.throttle_left * LANES + l] = tc_l
    W[OUTPUT.throttle_right * LANES + l] = tc_r
    W[OUTPUT.motor_torque_left_in_lbf * LANES + l] = torque_l
    W[OUTPUT.motor_torque_right_in_lbf * LANES + l] = torque_r
    spsi, cpsi = W[TRIG.sin_yaw * LANES + l], W[TRIG.cos_yaw * LANES + l]
    W[OUTPUT.lateral_accel_ips2 * LANES + l] = -spsi * xdd + cpsi * ydd
    W[OUTPUT.forward_speed_ips * LANES + l] = cpsi * xd + spsi * yd
    W[OUTPUT.ground_speed_ips * LANES + l] = math.sqrt(xd * xd + yd * yd)
    zd = W[Y.zd_ips * LANES + l]
    W[OUTPUT.speed_sq_ips2 * LANES + l] = xd * xd + yd * yd + zd * zd
    wx, wy, wz = W[Y.wx_rad_per_s * LANES + l], W[Y.wy_rad_per_s * LANES + l], W[Y.wz_rad_per_s * LANES + l]
    W[OUTPUT.angular_speed_sq_rad2_per_s2 * LANES + l] = wx * wx + wy * wy + wz * wz
    W[OUTPUT.upright_cos * LANES + l] = a33
    W[OUTPUT.roll_rad * LANES + l] = W[Y.roll_rad * LANES + l]
    W[OUTPUT.pitch_rad * LANES + l] = W[Y.pitch_rad * LANES + l]
    W[OUTPUT.left_wheel_speed_rad_per_s * LANES + l] = thd_l
    W[OUTPUT.right_wheel_speed_rad_per_s * LANES + l] = thd_r


@njit(**FAST)
def derivative_block(W):
    """State derivative of every lane of a block at its stage time (row CONTROL.stage_t_s, s).

    Writes the 16 rates into rows YD, and into rows OUTPUT the throttles, motor torques
    (in*lbf), tire normal forces (lbf, positive pushing the vehicle up), contact flags,
    roll and pitch (rad), wheel speeds (rad/s), forward, ground and 3-D speed (in/s),
    lateral acceleration (in/s^2), angular speed (rad/s) and the upright cosine.
    """
    for angle in range(3):  # one inlined sine/cosine for the three Euler angles
        for l in range(LANES):
            sin_a, cos_a = sin_cos(W[(Y.roll_rad + angle) * LANES + l])
            W[(TRIG.sin_roll + 2 * angle) * LANES + l] = sin_a
            W[(TRIG.cos_roll + 2 * angle) * LANES + l] = cos_a
    for l in range(LANES):
        _kinematics(W, l)
    for tire in range(6):
        for l in range(LANES):
            _tire_on_chassis(W, l, tire)
    for l in range(LANES):
        _assemble(W, l)


@njit(**FAST)
def position_rates_block(W):
    """Rates of the 8 position states from the current state, into rows YD (for
    semi-implicit Euler): velocity of G, Euler rates T(roll, pitch) w, wheel speeds."""
    for l in range(LANES):
        sphi, cphi = sin_cos(W[Y.roll_rad * LANES + l])
        sth, cth = sin_cos(W[Y.pitch_rad * LANES + l])
        wx, wy, wz = W[Y.wx_rad_per_s * LANES + l], W[Y.wy_rad_per_s * LANES + l], W[Y.wz_rad_per_s * LANES + l]
        inv_cth = 1.0 / cth
        W[YD.x_in * LANES + l] = W[Y.xd_ips * LANES + l]
        W[YD.y_in * LANES + l] = W[Y.yd_ips * LANES + l]
        W[YD.z_in * LANES + l] = W[Y.zd_ips * LANES + l]
        W[YD.roll_rad * LANES + l] = wx + (sth * sphi * inv_cth) * wy + (sth * cphi * inv_cth) * wz
        W[YD.pitch_rad * LANES + l] = (cth * cphi * inv_cth) * wy + (-cth * sphi * inv_cth) * wz
        W[YD.yaw_rad * LANES + l] = (sphi * inv_cth) * wy + (cphi * inv_cth) * wz
        W[YD.thL_rad * LANES + l] = W[Y.thdL_rad_per_s * LANES + l]
        W[YD.thR_rad * LANES + l] = W[Y.thdR_rad_per_s * LANES + l]


@njit(inline="always", **FAST)
def project_block(W, refused):
    """Nothing to project: Euler angles have no constraint."""
