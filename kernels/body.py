"""Rigid-body derivative of the thesis model (listings ``sixwh_yd.m`` and ``sixwh_makeA.m``).

Chassis with two wheel triplets, 16 states in the listing's order:
x, y, z of the mass center G (in, global, z down), roll, pitch, yaw (rad, z-y-x Euler
angles), left and right triplet angles (rad), the velocity of G (in/s, global), the
body-fixed angular velocity (rad/s), left and right wheel speeds (rad/s).

This is the faithful variant: no w x (J w) term in the chassis's Euler equation, the
wheel triplets' gyroscopic moments neglected, and the listing's order of operations.
"""

from numba import njit

from .layout import (
    D_GC_OVER_JXX, D_GC_OVER_JYY, D_GC_OVER_JZZ, D_TAN_SLOPE, D_WMAX, GC_LBM_IN_PER_LBF_S2,
    K_CONTACT, K_FWD_SPEED, K_LAT_ACC, K_LOAD, K_TC_L, K_TC_R, K_TM_L, K_TM_R, LANES, P_AXLE_L, P_AXLE_R,
    P_CG, P_DAMP, P_GRAVITY, P_HUB, P_JL, P_JR, P_MASS, P_MU, P_MU_RR, P_RADIUS, P_STIFF,
    P_TMAX, P_VSAT_LAT, P_VSAT_RR, P_VSAT_TRAC, Y, YD,
)
from .motor import motor_torque
from .throttle import throttle_at
from .tire import tire_contact
from .trig import sin_cos


@njit(inline="always", error_model="numpy")
def _p(W, row, l):
    return W[row * LANES + l]


@njit(inline="always", error_model="numpy")
def _tire_on_chassis(W, l, tire, A, Ad, rD, rdD, w_wheel, axle, rG):
    """One tire's force and its moments about G and about its own hub, global frame.

    Returns (fx, fy, fz, mGx, mGy, mGz, mHx, mHy, normal_force_lbf, in_contact).
    """
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = A
    d11, d12, d13, d21, d22, d23, d31, d32, d33 = Ad
    sx = _p(W, P_HUB + 3 * tire, l)
    sy = _p(W, P_HUB + 3 * tire + 1, l)
    sz = _p(W, P_HUB + 3 * tire + 2, l)
    hx = rD[0] + (a11 * sx + a12 * sy + a13 * sz)
    hy = rD[1] + (a21 * sx + a22 * sy + a23 * sz)
    hz = rD[2] + (a31 * sx + a32 * sy + a33 * sz)
    vx = rdD[0] + (d11 * sx + d12 * sy + d13 * sz)
    vy = rdD[1] + (d21 * sx + d22 * sy + d23 * sz)
    vz = rdD[2] + (d31 * sx + d32 * sy + d33 * sz)
    cz, fx, fy, fz, in_contact = tire_contact(
        hx, hy, hz, vx, vy, vz, w_wheel[0], w_wheel[1], w_wheel[2], axle[0], axle[1],
        _p(W, P_RADIUS, l), _p(W, P_STIFF, l), _p(W, P_DAMP, l), _p(W, P_MU, l),
        _p(W, P_MU_RR, l), _p(W, P_VSAT_TRAC, l), _p(W, P_VSAT_LAT, l), _p(W, P_VSAT_RR, l),
        _p(W, D_TAN_SLOPE, l))
    # moment about G of the force at the contact point C = (hx, hy, cz)
    dx = hx - rG[0]
    dy = hy - rG[1]
    dz = cz - rG[2]
    mgx = dy * fz - dz * fy
    mgy = dz * fx - dx * fz
    mgz = dx * fy - dy * fx
    # moment about the hub: C - H = (0, 0, cz - hz)
    rho_z = cz - hz
    mhx = -(rho_z * fy)
    mhy = rho_z * fx
    normal_force = -fz if in_contact else 0.0
    return fx, fy, fz, mgx, mgy, mgz, mhx, mhy, normal_force, in_contact


@njit(inline="always", error_model="numpy")
def derivative_lane(W, l, t):
    """Write the state derivative of lane l at time t (s) into rows YD, and the throttles,
    motor torques (in*lbf), tire normal forces (lbf), contact flags and lateral
    acceleration (in/s^2) into the K_* rows."""
    x, y, z = W[(Y + 0) * LANES + l], W[(Y + 1) * LANES + l], W[(Y + 2) * LANES + l]
    roll, pitch, yaw = W[(Y + 3) * LANES + l], W[(Y + 4) * LANES + l], W[(Y + 5) * LANES + l]
    xd, yd, zd = W[(Y + 8) * LANES + l], W[(Y + 9) * LANES + l], W[(Y + 10) * LANES + l]
    wx, wy, wz = W[(Y + 11) * LANES + l], W[(Y + 12) * LANES + l], W[(Y + 13) * LANES + l]
    thd_l, thd_r = W[(Y + 14) * LANES + l], W[(Y + 15) * LANES + l]

    # attitude matrix A = Az Ay Ax and its derivative A skew(w)  (sixwh_makeA)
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
    A = (a11, a12, a13, a21, a22, a23, a31, a32, a33)
    Ad = (d11, d12, d13, d21, d22, d23, d31, d32, d33)

    # Euler angle rates; singular at pitch +-90 deg, as in the listing
    t11 = cth / cth
    t12 = sth * sphi / cth
    t13 = sth * cphi / cth
    t22 = cth * cphi / cth
    t23 = -cth * sphi / cth
    t32 = sphi / cth
    t33 = cphi / cth
    roll_rate = t11 * wx + t12 * wy + t13 * wz
    pitch_rate = t22 * wy + t23 * wz
    yaw_rate = t32 * wy + t33 * wz

    # chassis and wheel angular velocities, global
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
    w_left = (wgx + thd_l * ulx, wgy + thd_l * uly, wgz + thd_l * ulz)
    w_right = (wgx + thd_r * urx, wgy + thd_r * ury, wgz + thd_r * urz)

    # design point D (front axle midline): position and velocity
    sgx, sgy, sgz = W[P_CG * LANES + l], W[(P_CG + 1) * LANES + l], W[(P_CG + 2) * LANES + l]
    rD = (x - (a11 * sgx + a12 * sgy + a13 * sgz),
          y - (a21 * sgx + a22 * sgy + a23 * sgz),
          z - (a31 * sgx + a32 * sgy + a33 * sgz))
    rdD = (xd - (d11 * sgx + d12 * sgy + d13 * sgz),
           yd - (d21 * sgx + d22 * sgy + d23 * sgz),
           zd - (d31 * sgx + d32 * sgy + d33 * sgz))
    rG = (x, y, z)
    axle_l = (ulx, uly)
    axle_r = (urx, ury)

    f0 = _tire_on_chassis(W, l, 0, A, Ad, rD, rdD, w_left, axle_l, rG)
    f1 = _tire_on_chassis(W, l, 1, A, Ad, rD, rdD, w_left, axle_l, rG)
    f2 = _tire_on_chassis(W, l, 2, A, Ad, rD, rdD, w_left, axle_l, rG)
    f3 = _tire_on_chassis(W, l, 3, A, Ad, rD, rdD, w_right, axle_r, rG)
    f4 = _tire_on_chassis(W, l, 4, A, Ad, rD, rdD, w_right, axle_r, rG)
    f5 = _tire_on_chassis(W, l, 5, A, Ad, rD, rdD, w_right, axle_r, rG)

    fsx = f0[0] + f1[0] + f2[0] + f3[0] + f4[0] + f5[0]
    fsy = f0[1] + f1[1] + f2[1] + f3[1] + f4[1] + f5[1]
    fsz = f0[2] + f1[2] + f2[2] + f3[2] + f4[2] + f5[2]
    msx = f0[3] + f1[3] + f2[3] + f3[3] + f4[3] + f5[3]
    msy = f0[4] + f1[4] + f2[4] + f3[4] + f4[4] + f5[4]
    msz = f0[5] + f1[5] + f2[5] + f3[5] + f4[5] + f5[5]
    # the triplets' moments about their axles have no z part: C - H is vertical
    mlx = f0[6] + f1[6] + f2[6]
    mly = f0[7] + f1[7] + f2[7]
    mrx = f3[6] + f4[6] + f5[6]
    mry = f3[7] + f4[7] + f5[7]

    tc_l, tc_r = throttle_at(W, l, t)
    w_max = W[D_WMAX * LANES + l]
    t_max = W[P_TMAX * LANES + l]
    torque_l = motor_torque(t_max, tc_l, thd_l, w_max)
    torque_r = motor_torque(t_max, tc_r, thd_r, w_max)

    gc = GC_LBM_IN_PER_LBF_S2
    net_l = (ulx * mlx + uly * mly + ulz * 0.0) + torque_l
    net_r = (urx * mrx + ury * mry + urz * 0.0) + torque_r
    thdd_l = gc * net_l / W[P_JL * LANES + l]
    thdd_r = gc * net_r / W[P_JR * LANES + l]

    nmx = msx - net_l * ulx - net_r * urx
    nmy = msy - net_l * uly - net_r * ury
    nmz = msz - net_l * ulz - net_r * urz
    nbx = a11 * nmx + a21 * nmy + a31 * nmz
    nby = a12 * nmx + a22 * nmy + a32 * nmz
    nbz = a13 * nmx + a23 * nmy + a33 * nmz

    mass = W[P_MASS * LANES + l]
    # the listing writes sumF2*32.174*12, evaluated left to right
    xdd = (fsx * 32.174 * 12.0) / mass
    ydd = (fsy * 32.174 * 12.0) / mass
    zdd = (fsz * 32.174 * 12.0 + mass * W[P_GRAVITY * LANES + l]) / mass

    out = (xd, yd, zd, roll_rate, pitch_rate, yaw_rate, thd_l, thd_r, xdd, ydd, zdd,
           W[D_GC_OVER_JXX * LANES + l] * nbx, W[D_GC_OVER_JYY * LANES + l] * nby,
           W[D_GC_OVER_JZZ * LANES + l] * nbz, thdd_l, thdd_r)
    for i in range(16):
        W[(YD + i) * LANES + l] = out[i]

    W[K_TC_L * LANES + l] = tc_l
    W[K_TC_R * LANES + l] = tc_r
    W[K_TM_L * LANES + l] = torque_l
    W[K_TM_R * LANES + l] = torque_r
    W[(K_LOAD + 0) * LANES + l] = f0[8]
    W[(K_LOAD + 1) * LANES + l] = f1[8]
    W[(K_LOAD + 2) * LANES + l] = f2[8]
    W[(K_LOAD + 3) * LANES + l] = f3[8]
    W[(K_LOAD + 4) * LANES + l] = f4[8]
    W[(K_LOAD + 5) * LANES + l] = f5[8]
    W[(K_CONTACT + 0) * LANES + l] = 1.0 if f0[9] else 0.0
    W[(K_CONTACT + 1) * LANES + l] = 1.0 if f1[9] else 0.0
    W[(K_CONTACT + 2) * LANES + l] = 1.0 if f2[9] else 0.0
    W[(K_CONTACT + 3) * LANES + l] = 1.0 if f3[9] else 0.0
    W[(K_CONTACT + 4) * LANES + l] = 1.0 if f4[9] else 0.0
    W[(K_CONTACT + 5) * LANES + l] = 1.0 if f5[9] else 0.0
    W[K_LAT_ACC * LANES + l] = -spsi * xdd + cpsi * ydd
    W[K_FWD_SPEED * LANES + l] = cpsi * xd + spsi * yd
