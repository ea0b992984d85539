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

from numba import njit

from .layout import (
    C_T,
    D_GC_OVER_JL, D_GC_OVER_JR, D_GC_OVER_JXX, D_GC_OVER_JYY, D_GC_OVER_JZZ, D_INV_MASS,
    D_INV_VSAT_LAT, D_INV_VSAT_RR, D_INV_VSAT_TRAC, D_INV_WMAX, D_TAN_SLOPE, K_CONTACT,
    K_FWD_SPEED, K_LAT_ACC, K_LOAD, K_TC_L, K_TC_R, K_TM_L, K_TM_R, KIN_A, KIN_AD,
    KIN_AXLE_SIDE, KIN_COS_YAW, KIN_EULER_RATES, KIN_RD, KIN_RDD, KIN_ROLL_DIR_SIDE,
    KIN_SIN_YAW, KIN_SPIN_SIDE,
    LANES, P_AXLE_L, P_AXLE_R, P_CG, P_DAMP, P_GRAVITY, P_HUB, P_MASS, P_MU, P_MU_RR,
    P_RADIUS, P_STIFF, P_TMAX, TIRE_OUT, TIRE_OUT_STRIDE, Y, YD,
)
from .motor import motor_torque
from .throttle import throttle_at
from .tire import rolling_direction, tire_contact
from .trig import sin_cos


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _kinematics(W, l):
    """Attitude matrix, its derivative, Euler rates, wheel spins and the design point."""
    roll, pitch, yaw = W[(Y + 3) * LANES + l], W[(Y + 4) * LANES + l], W[(Y + 5) * LANES + l]
    wx, wy, wz = W[(Y + 11) * LANES + l], W[(Y + 12) * LANES + l], W[(Y + 13) * LANES + l]

    # A = Az Ay Ax and Ad = A skew(w)  (sixwh_makeA)
    sphi, cphi = sin_cos(roll)
    sth, cth = sin_cos(pitch)
    spsi, cpsi = sin_cos(yaw)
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
    W[(KIN_A + 0) * LANES + l] = a11
    W[(KIN_A + 1) * LANES + l] = a12
    W[(KIN_A + 2) * LANES + l] = a13
    W[(KIN_A + 3) * LANES + l] = a21
    W[(KIN_A + 4) * LANES + l] = a22
    W[(KIN_A + 5) * LANES + l] = a23
    W[(KIN_A + 6) * LANES + l] = a31
    W[(KIN_A + 7) * LANES + l] = a32
    W[(KIN_A + 8) * LANES + l] = a33
    W[(KIN_AD + 0) * LANES + l] = d11
    W[(KIN_AD + 1) * LANES + l] = d12
    W[(KIN_AD + 2) * LANES + l] = d13
    W[(KIN_AD + 3) * LANES + l] = d21
    W[(KIN_AD + 4) * LANES + l] = d22
    W[(KIN_AD + 5) * LANES + l] = d23
    W[(KIN_AD + 6) * LANES + l] = d31
    W[(KIN_AD + 7) * LANES + l] = d32
    W[(KIN_AD + 8) * LANES + l] = d33
    W[KIN_SIN_YAW * LANES + l] = spsi
    W[KIN_COS_YAW * LANES + l] = cpsi

    # Euler angle rates, T w / cos(pitch); singular at pitch +-90 deg, as in the listing
    inv_cth = 1.0 / cth
    t12 = sth * sphi * inv_cth
    t13 = sth * cphi * inv_cth
    t22 = cth * cphi * inv_cth
    t23 = -cth * sphi * inv_cth
    t32 = sphi * inv_cth
    t33 = cphi * inv_cth
    W[(KIN_EULER_RATES + 0) * LANES + l] = wx + t12 * wy + t13 * wz  # T11 = cos/cos = 1
    W[(KIN_EULER_RATES + 1) * LANES + l] = t22 * wy + t23 * wz
    W[(KIN_EULER_RATES + 2) * LANES + l] = t32 * wy + t33 * wz

    # chassis angular velocity, axle directions and wheel angular velocities, global
    wgx = a11 * wx + a12 * wy + a13 * wz
    wgy = a21 * wx + a22 * wy + a23 * wz
    wgz = a31 * wx + a32 * wy + a33 * wz
    ulx0, uly0, ulz0 = W[P_AXLE_L * LANES + l], W[(P_AXLE_L + 1) * LANES + l], W[(P_AXLE_L + 2) * LANES + l]
    urx0, ury0, urz0 = W[P_AXLE_R * LANES + l], W[(P_AXLE_R + 1) * LANES + l], W[(P_AXLE_R + 2) * LANES + l]
    ulx = a11 * ulx0 + a12 * uly0 + a13 * ulz0
    uly = a21 * ulx0 + a22 * uly0 + a23 * ulz0
    ulz = a31 * ulx0 + a32 * uly0 + a33 * ulz0
    urx = a11 * urx0 + a12 * ury0 + a13 * urz0
    ury = a21 * urx0 + a22 * ury0 + a23 * urz0
    urz = a31 * urx0 + a32 * ury0 + a33 * urz0
    thd_l, thd_r = W[(Y + 14) * LANES + l], W[(Y + 15) * LANES + l]
    W[(KIN_AXLE_SIDE + 0) * LANES + l] = ulx
    W[(KIN_AXLE_SIDE + 1) * LANES + l] = uly
    W[(KIN_AXLE_SIDE + 2) * LANES + l] = ulz
    W[(KIN_AXLE_SIDE + 3) * LANES + l] = urx
    W[(KIN_AXLE_SIDE + 4) * LANES + l] = ury
    W[(KIN_AXLE_SIDE + 5) * LANES + l] = urz
    ux, uy, spin = rolling_direction(wgx + thd_l * ulx, wgy + thd_l * uly, wgz + thd_l * ulz,
                                     ulx, uly)
    W[(KIN_ROLL_DIR_SIDE + 0) * LANES + l] = ux
    W[(KIN_ROLL_DIR_SIDE + 1) * LANES + l] = uy
    W[(KIN_SPIN_SIDE + 0) * LANES + l] = spin
    ux, uy, spin = rolling_direction(wgx + thd_r * urx, wgy + thd_r * ury, wgz + thd_r * urz,
                                     urx, ury)
    W[(KIN_ROLL_DIR_SIDE + 2) * LANES + l] = ux
    W[(KIN_ROLL_DIR_SIDE + 3) * LANES + l] = uy
    W[(KIN_SPIN_SIDE + 1) * LANES + l] = spin

    # design point D (front axle midline): rD = rG - A sG, rdD = rdG - Ad sG
    sgx, sgy, sgz = W[P_CG * LANES + l], W[(P_CG + 1) * LANES + l], W[(P_CG + 2) * LANES + l]
    W[(KIN_RD + 0) * LANES + l] = W[(Y + 0) * LANES + l] - (a11 * sgx + a12 * sgy + a13 * sgz)
    W[(KIN_RD + 1) * LANES + l] = W[(Y + 1) * LANES + l] - (a21 * sgx + a22 * sgy + a23 * sgz)
    W[(KIN_RD + 2) * LANES + l] = W[(Y + 2) * LANES + l] - (a31 * sgx + a32 * sgy + a33 * sgz)
    W[(KIN_RDD + 0) * LANES + l] = W[(Y + 8) * LANES + l] - (d11 * sgx + d12 * sgy + d13 * sgz)
    W[(KIN_RDD + 1) * LANES + l] = W[(Y + 9) * LANES + l] - (d21 * sgx + d22 * sgy + d23 * sgz)
    W[(KIN_RDD + 2) * LANES + l] = W[(Y + 10) * LANES + l] - (d31 * sgx + d32 * sgy + d33 * sgz)


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _tire_on_chassis(W, l, tire):
    """Force of one tire and its moments about G and about its hub, into the tire's rows."""
    a11, a12, a13 = W[(KIN_A + 0) * LANES + l], W[(KIN_A + 1) * LANES + l], W[(KIN_A + 2) * LANES + l]
    a21, a22, a23 = W[(KIN_A + 3) * LANES + l], W[(KIN_A + 4) * LANES + l], W[(KIN_A + 5) * LANES + l]
    a31, a32, a33 = W[(KIN_A + 6) * LANES + l], W[(KIN_A + 7) * LANES + l], W[(KIN_A + 8) * LANES + l]
    d11, d12, d13 = W[(KIN_AD + 0) * LANES + l], W[(KIN_AD + 1) * LANES + l], W[(KIN_AD + 2) * LANES + l]
    d21, d22, d23 = W[(KIN_AD + 3) * LANES + l], W[(KIN_AD + 4) * LANES + l], W[(KIN_AD + 5) * LANES + l]
    d31, d32, d33 = W[(KIN_AD + 6) * LANES + l], W[(KIN_AD + 7) * LANES + l], W[(KIN_AD + 8) * LANES + l]
    hub = P_HUB + 3 * tire
    sx, sy, sz = W[hub * LANES + l], W[(hub + 1) * LANES + l], W[(hub + 2) * LANES + l]
    # rH = rD + A sH, rdH = rdD + Ad sH
    hx = W[(KIN_RD + 0) * LANES + l] + (a11 * sx + a12 * sy + a13 * sz)
    hy = W[(KIN_RD + 1) * LANES + l] + (a21 * sx + a22 * sy + a23 * sz)
    hz = W[(KIN_RD + 2) * LANES + l] + (a31 * sx + a32 * sy + a33 * sz)
    vx = W[(KIN_RDD + 0) * LANES + l] + (d11 * sx + d12 * sy + d13 * sz)
    vy = W[(KIN_RDD + 1) * LANES + l] + (d21 * sx + d22 * sy + d23 * sz)
    vz = W[(KIN_RDD + 2) * LANES + l] + (d31 * sx + d32 * sy + d33 * sz)
    side = tire // 3
    cz, fx, fy, fz, in_contact = tire_contact(
        hx, hy, hz, vx, vy, vz,
        W[(KIN_ROLL_DIR_SIDE + 2 * side) * LANES + l], W[(KIN_ROLL_DIR_SIDE + 2 * side + 1) * LANES + l],
        W[(KIN_SPIN_SIDE + side) * LANES + l],
        W[P_RADIUS * LANES + l], W[P_STIFF * LANES + l], W[P_DAMP * LANES + l],
        W[P_MU * LANES + l], W[P_MU_RR * LANES + l], W[D_INV_VSAT_TRAC * LANES + l],
        W[D_INV_VSAT_LAT * LANES + l], W[D_INV_VSAT_RR * LANES + l], W[D_TAN_SLOPE * LANES + l])
    # moment about G of the force at the contact point C = (hx, hy, cz)
    dx = hx - W[(Y + 0) * LANES + l]
    dy = hy - W[(Y + 1) * LANES + l]
    dz = cz - W[(Y + 2) * LANES + l]
    # moment about the hub: C - H = (0, 0, cz - hz)
    rho_z = cz - hz
    out = TIRE_OUT + TIRE_OUT_STRIDE * tire
    W[(out + 0) * LANES + l] = fx
    W[(out + 1) * LANES + l] = fy
    W[(out + 2) * LANES + l] = fz
    W[(out + 3) * LANES + l] = dy * fz - dz * fy
    W[(out + 4) * LANES + l] = dz * fx - dx * fz
    W[(out + 5) * LANES + l] = dx * fy - dy * fx
    W[(out + 6) * LANES + l] = -(rho_z * fy)
    W[(out + 7) * LANES + l] = rho_z * fx
    W[(K_LOAD + tire) * LANES + l] = -fz if in_contact else 0.0
    W[(K_CONTACT + tire) * LANES + l] = 1.0 if in_contact else 0.0


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _tire_sum(W, l, k, first, last):
    """Sum of component k of the tire rows over tires first..last, in the listing's order."""
    total = W[(TIRE_OUT + TIRE_OUT_STRIDE * first + k) * LANES + l]
    for tire in range(first + 1, last + 1):
        total += W[(TIRE_OUT + TIRE_OUT_STRIDE * tire + k) * LANES + l]
    return total


@njit(inline="always", error_model="numpy", fastmath={"contract"})
def _assemble(W, l):
    """Sums of tire forces and moments, motors, accelerations: rows YD and K_*."""
    fsx = _tire_sum(W, l, 0, 0, 5)
    fsy = _tire_sum(W, l, 1, 0, 5)
    fsz = _tire_sum(W, l, 2, 0, 5)
    msx = _tire_sum(W, l, 3, 0, 5)
    msy = _tire_sum(W, l, 4, 0, 5)
    msz = _tire_sum(W, l, 5, 0, 5)
    # the triplets' moments about their axles have no z part: C - H is vertical
    mlx = _tire_sum(W, l, 6, 0, 2)
    mly = _tire_sum(W, l, 7, 0, 2)
    mrx = _tire_sum(W, l, 6, 3, 5)
    mry = _tire_sum(W, l, 7, 3, 5)

    thd_l, thd_r = W[(Y + 14) * LANES + l], W[(Y + 15) * LANES + l]
    tc_l, tc_r = throttle_at(W, l, W[C_T * LANES + l])
    inv_w_max = W[D_INV_WMAX * LANES + l]
    t_max = W[P_TMAX * LANES + l]
    torque_l = motor_torque(t_max, tc_l, thd_l, inv_w_max)
    torque_r = motor_torque(t_max, tc_r, thd_r, inv_w_max)

    ulx, uly, ulz = W[(KIN_AXLE_SIDE + 0) * LANES + l], W[(KIN_AXLE_SIDE + 1) * LANES + l], W[(KIN_AXLE_SIDE + 2) * LANES + l]
    urx, ury, urz = W[(KIN_AXLE_SIDE + 3) * LANES + l], W[(KIN_AXLE_SIDE + 4) * LANES + l], W[(KIN_AXLE_SIDE + 5) * LANES + l]
    net_l = (ulx * mlx + uly * mly + ulz * 0.0) + torque_l
    net_r = (urx * mrx + ury * mry + urz * 0.0) + torque_r

    # chassis moment: tires minus the motors' reaction, to body-fixed axes by A'
    nmx = msx - net_l * ulx - net_r * urx
    nmy = msy - net_l * uly - net_r * ury
    nmz = msz - net_l * ulz - net_r * urz
    a11, a12, a13 = W[(KIN_A + 0) * LANES + l], W[(KIN_A + 1) * LANES + l], W[(KIN_A + 2) * LANES + l]
    a21, a22, a23 = W[(KIN_A + 3) * LANES + l], W[(KIN_A + 4) * LANES + l], W[(KIN_A + 5) * LANES + l]
    a31, a32, a33 = W[(KIN_A + 6) * LANES + l], W[(KIN_A + 7) * LANES + l], W[(KIN_A + 8) * LANES + l]
    nbx = a11 * nmx + a21 * nmy + a31 * nmz
    nby = a12 * nmx + a22 * nmy + a32 * nmz
    nbz = a13 * nmx + a23 * nmy + a33 * nmz

    mass = W[P_MASS * LANES + l]
    inv_mass = W[D_INV_MASS * LANES + l]
    # the listing writes sumF2*32.174*12, evaluated left to right
    xdd = (fsx * 32.174 * 12.0) * inv_mass
    ydd = (fsy * 32.174 * 12.0) * inv_mass
    zdd = (fsz * 32.174 * 12.0 + mass * W[P_GRAVITY * LANES + l]) * inv_mass

    xd, yd = W[(Y + 8) * LANES + l], W[(Y + 9) * LANES + l]
    W[(YD + 0) * LANES + l] = xd
    W[(YD + 1) * LANES + l] = yd
    W[(YD + 2) * LANES + l] = W[(Y + 10) * LANES + l]
    W[(YD + 3) * LANES + l] = W[(KIN_EULER_RATES + 0) * LANES + l]
    W[(YD + 4) * LANES + l] = W[(KIN_EULER_RATES + 1) * LANES + l]
    W[(YD + 5) * LANES + l] = W[(KIN_EULER_RATES + 2) * LANES + l]
    W[(YD + 6) * LANES + l] = thd_l
    W[(YD + 7) * LANES + l] = thd_r
    W[(YD + 8) * LANES + l] = xdd
    W[(YD + 9) * LANES + l] = ydd
    W[(YD + 10) * LANES + l] = zdd
    W[(YD + 11) * LANES + l] = W[D_GC_OVER_JXX * LANES + l] * nbx
    W[(YD + 12) * LANES + l] = W[D_GC_OVER_JYY * LANES + l] * nby
    W[(YD + 13) * LANES + l] = W[D_GC_OVER_JZZ * LANES + l] * nbz
    W[(YD + 14) * LANES + l] = W[D_GC_OVER_JL * LANES + l] * net_l
    W[(YD + 15) * LANES + l] = W[D_GC_OVER_JR * LANES + l] * net_r

    W[K_TC_L * LANES + l] = tc_l
    W[K_TC_R * LANES + l] = tc_r
    W[K_TM_L * LANES + l] = torque_l
    W[K_TM_R * LANES + l] = torque_r
    spsi, cpsi = W[KIN_SIN_YAW * LANES + l], W[KIN_COS_YAW * LANES + l]
    W[K_LAT_ACC * LANES + l] = -spsi * xdd + cpsi * ydd
    W[K_FWD_SPEED * LANES + l] = cpsi * xd + spsi * yd


@njit(error_model="numpy", fastmath={"contract"})
def derivative_block(W):
    """State derivative of every lane of a block at its lane's clock (row C_T, s), into rows YD.

    Also writes the throttles, motor torques (in*lbf), tire normal forces (lbf, positive
    pushing the vehicle up), contact flags, forward speed (in/s) and lateral
    acceleration (in/s^2) into the K_* rows.
    """
    for l in range(LANES):
        _kinematics(W, l)
    for tire in range(6):
        for l in range(LANES):
            _tire_on_chassis(W, l, tire)
    for l in range(LANES):
        _assemble(W, l)
