"""Attitude of the `physical` variants: A (body to global) and the reported roll and pitch.

The quaternion's A comes from q/|q|, so the derivative is exact between the
renormalizations the variant applies after each step. The reported angles are z-y-x
angles of A on the branch nearest the previous report, so they are continuous and
unbounded like the listing's Euler-angle states (see docs/physical.md).
"""

import math

import numpy as np
from numba import njit

from ...flags import FAST
from ...select import select
from ...trig import atan2_pair

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@njit(inline="always", **FAST)
def quaternion_matrix(q0, q1, q2, q3):
    """A of the unit quaternion q/|q| (scalar first), row by row."""
    s = 2.0 / (q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    a11 = 1.0 - s * (q2 * q2 + q3 * q3)
    a12 = s * (q1 * q2 - q0 * q3)
    a13 = s * (q1 * q3 + q0 * q2)
    a21 = s * (q1 * q2 + q0 * q3)
    a22 = 1.0 - s * (q1 * q1 + q3 * q3)
    a23 = s * (q2 * q3 - q0 * q1)
    a31 = s * (q1 * q3 - q0 * q2)
    a32 = s * (q2 * q3 + q0 * q1)
    a33 = 1.0 - s * (q1 * q1 + q2 * q2)
    return a11, a12, a13, a21, a22, a23, a31, a32, a33


@njit(inline="always", **FAST)
def quaternion_rates(q0, q1, q2, q3, wx, wy, wz):
    """dq/dt = q (0, w) / 2 for the body-fixed angular velocity w, 1/s."""
    return (-0.5 * (q1 * wx + q2 * wy + q3 * wz),
            0.5 * (q0 * wx + q2 * wz - q3 * wy),
            0.5 * (q0 * wy + q3 * wx - q1 * wz),
            0.5 * (q0 * wz + q1 * wy - q2 * wx))


@njit(inline="always", **FAST)
def euler_matrix(sphi, cphi, sth, cth, spsi, cpsi):
    """A = Rz(yaw) Ry(pitch) Rx(roll) from the angles' sines and cosines, as the
    listing's sixwh_makeA."""
    b13 = cpsi * sth
    b23 = spsi * sth
    return (cpsi * cth, -spsi * cphi + b13 * sphi, -spsi * -sphi + b13 * cphi,
            spsi * cth, cpsi * cphi + b23 * sphi, cpsi * -sphi + b23 * cphi,
            -sth, cth * sphi, cth * cphi)


@njit(inline="always", **FAST)
def euler_rates(sphi, cphi, sth, cth, wx, wy, wz):
    """The listing's z-y-x Euler rates T w / cos(pitch), rad/s (singular at +-90 deg pitch)."""
    inv_cth = 1.0 / cth
    return (wx + (sth * sphi * inv_cth) * wy + (sth * cphi * inv_cth) * wz,
            (cth * cphi * inv_cth) * wy + (-cth * sphi * inv_cth) * wz,
            (sphi * inv_cth) * wy + (cphi * inv_cth) * wz)


@njit(inline="always", **FAST)
def _near(angle, previous):
    """angle + 2 pi k nearest previous."""
    return angle + _TWO_PI * np.floor((previous - angle) * _INV_TWO_PI + 0.5)


@njit(inline="always", **FAST)
def reported_roll_pitch(a31, a32, a33, cos_pitch, roll_before, pitch_before):
    """z-y-x roll and pitch of A (rad) on the branch nearest the previous report;
    cos_pitch is sqrt(a32^2 + a33^2)."""
    pitch, roll = atan2_pair(-a31, cos_pitch, a32, a33)
    pitch1 = _near(pitch, pitch_before)
    roll1 = _near(roll, roll_before)
    pitch2 = _near(math.pi - pitch, pitch_before)
    roll2 = _near(roll + math.pi, roll_before)
    first = (abs(pitch1 - pitch_before) + abs(roll1 - roll_before)
             <= abs(pitch2 - pitch_before) + abs(roll2 - roll_before))
    return select(first, roll1, roll2), select(first, pitch1, pitch2)
