"""kernels.trig.sin_cos against the C library's sin and cos (Python's math module).

The kernel's branch-free fdlibm reduction and polynomials are meant to be within 1 ulp
of libm for |x| up to about 1e5 rad, the range a vehicle's yaw can reach.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from kernels.trig import sin_cos

MAX_ABS_X_RAD = 1e5


@njit
def sin_cos_of_array(x_rad):
    sin_x = np.empty_like(x_rad)
    cos_x = np.empty_like(x_rad)
    for i in range(x_rad.size):
        sin_x[i], cos_x[i] = sin_cos(x_rad[i])
    return sin_x, cos_x


def ulps_from_libm(x_rad):
    """|sin_cos - libm| in units of the last place of the libm value, for sin and for cos."""
    ours_sin, ours_cos = sin_cos_of_array(np.asarray(x_rad, float))
    libm_sin = np.array([math.sin(v) for v in x_rad])
    libm_cos = np.array([math.cos(v) for v in x_rad])
    return (np.abs(ours_sin - libm_sin) / np.spacing(np.abs(libm_sin)),
            np.abs(ours_cos - libm_cos) / np.spacing(np.abs(libm_cos)))


@pytest.mark.parametrize("half_width_rad", [0.5, math.pi / 4, math.pi, 10.0, 1e3, MAX_ABS_X_RAD])
def test_within_one_ulp_of_libm_on_uniform_samples(half_width_rad):
    x = np.random.default_rng(1993).uniform(-half_width_rad, half_width_rad, 50_000)
    sin_ulps, cos_ulps = ulps_from_libm(x)
    assert sin_ulps.max() <= 1.0 and cos_ulps.max() <= 1.0, (sin_ulps.max(), cos_ulps.max())


def test_within_one_ulp_of_libm_next_to_multiples_of_half_pi():
    """Where the result is smallest relative to x, the argument reduction must be exact."""
    k = np.arange(-int(MAX_ABS_X_RAD / (math.pi / 2)), int(MAX_ABS_X_RAD / (math.pi / 2)) + 1)
    x = k * (math.pi / 2)
    x = np.concatenate([x, np.nextafter(x, np.inf), np.nextafter(x, -np.inf)])
    sin_ulps, cos_ulps = ulps_from_libm(x)
    assert sin_ulps.max() <= 1.0 and cos_ulps.max() <= 1.0, (sin_ulps.max(), cos_ulps.max())


@settings(max_examples=300, deadline=None)
@given(st.floats(-MAX_ABS_X_RAD, MAX_ABS_X_RAD, allow_nan=False))
def test_within_one_ulp_of_libm_anywhere_in_range(x_rad):
    sin_ulps, cos_ulps = ulps_from_libm([x_rad])
    assert sin_ulps[0] <= 1.0 and cos_ulps[0] <= 1.0


def test_exact_at_zero():
    sin_x, cos_x = sin_cos_of_array(np.array([0.0, -0.0]))
    assert sin_x.tolist() == [0.0, 0.0] and cos_x.tolist() == [1.0, 1.0]
    assert math.copysign(1.0, sin_x[0]) == 1.0 and math.copysign(1.0, sin_x[1]) == -1.0


def test_exact_for_tiny_angles():
    """For |x| below 2**-27, sin x rounds to x and cos x to 1."""
    x = np.array([1e-300, -1e-300, 5e-324, 1e-10, -3e-9])
    sin_x, cos_x = sin_cos_of_array(x)
    np.testing.assert_array_equal(sin_x, x)
    np.testing.assert_array_equal(cos_x, 1.0)


# ---- atan2 ---------------------------------------------------------------------------

from kernels.trig import atan2  # noqa: E402


@njit
def atan2_of_arrays(y, x):
    out = np.empty_like(y)
    for i in range(y.size):
        out[i] = atan2(y[i], x[i])
    return out


def test_atan2_within_two_ulp_of_libm_on_every_quadrant_and_axis():
    """The reported roll and pitch of the quaternion variant come from this atan2; the
    NumPy reference uses libm's. Two ulp of an angle up to pi is 9e-16 rad."""
    rng = np.random.default_rng(2024)
    angle = rng.uniform(-math.pi, math.pi, 200_000)
    radius = 10.0 ** rng.uniform(-6, 3, angle.size)
    y, x = radius * np.sin(angle), radius * np.cos(angle)
    axes = np.array([0.0, 1.0, -1.0, 0.5, -2.0])
    y = np.concatenate([y, np.repeat(axes, axes.size)])
    x = np.concatenate([x, np.tile(axes, axes.size)])
    ours = atan2_of_arrays(y, x)
    libm = np.array([math.atan2(a, b) for a, b in zip(y, x)])
    ulps = np.abs(ours - libm) / np.spacing(np.maximum(np.abs(libm), 1e-300))
    assert ulps.max() <= 2.0, (ulps.max(), y[ulps.argmax()], x[ulps.argmax()])
    assert atan2_of_arrays(np.array([0.0]), np.array([0.0]))[0] == 0.0


from kernels.trig import atan2_pair  # noqa: E402


@njit
def atan2_pair_of_arrays(y1, x1, y2, x2):
    a = np.empty_like(y1)
    b = np.empty_like(y1)
    for i in range(y1.size):
        a[i], b[i] = atan2_pair(y1[i], x1[i], y2[i], x2[i])
    return a, b


def test_atan2_pair_within_four_ulp_of_libm():
    """The shared reciprocals add two roundings to each quotient: 4 ulp (2e-15 rad at pi)."""
    rng = np.random.default_rng(7)
    n = 100_000
    angle1, angle2 = rng.uniform(-math.pi, math.pi, (2, n))
    r1, r2 = 10.0 ** rng.uniform(-6, 1, (2, n))
    y1, x1, y2, x2 = r1 * np.sin(angle1), r1 * np.cos(angle1), r2 * np.sin(angle2), r2 * np.cos(angle2)
    a, b = atan2_pair_of_arrays(y1, x1, y2, x2)
    for ours, y, x in ((a, y1, x1), (b, y2, x2)):
        libm = np.array([math.atan2(p, q) for p, q in zip(y, x)])
        ulps = np.abs(ours - libm) / np.spacing(np.abs(libm))
        assert ulps.max() <= 4.0, ulps.max()
