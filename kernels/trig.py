"""Branch-free sine and cosine for the lane loops.

This llvmlite has no vector math library, so ``math.sin``/``math.cos`` would stay
scalar calls and stop LLVM from vectorizing a lane loop. These use the fdlibm
(Sun Microsystems, 1993) reduction and kernel polynomials with selects instead of
branches; the error is within about 1 ulp of the correctly rounded result for
|x| up to about 1e5 rad.
"""

import numpy as np
from numba import njit

from .flags import FAST
from .select import select

_INV_PIO2 = 6.36619772367581382433e-01
# pi/2 split in three 33-bit pieces (fdlibm __ieee754_rem_pio2 "medium" reduction).
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
_PIO2_3T = 8.47842766036889956997e-32

_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10

_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(inline="always", **FAST)
def sin_cos(x):
    """Return (sin x, cos x) for x in radians."""
    k = np.floor(x * _INV_PIO2 + 0.5)  # np.floor stays float; math.floor would return int64
    hi = x - k * _PIO2_1
    w = k * _PIO2_2
    mid = hi - w
    tail = (hi - mid) - w
    # third iteration of the fdlibm reduction, unconditionally
    w2 = k * _PIO2_3
    hi2 = mid
    mid = hi2 - w2
    w = k * _PIO2_3T - ((hi2 - mid) - w2)
    tail = tail - w
    r = mid
    # (r + tail) is x mod pi/2 in [-pi/4, pi/4] to about 2**-100
    z = r * r
    v = z * r
    poly_s = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    s = r - ((z * (0.5 * tail - v * poly_s) - tail) - v * _S1)
    poly_c = z * (_C1 + z * (_C2 + z * _C3)) + (z * z) * (z * z) * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    one_minus_hz = 1.0 - hz
    c = one_minus_hz + (((1.0 - one_minus_hz) - hz) + (z * poly_c - r * tail))
    quadrant = k - 4.0 * np.floor(k * 0.25)
    sin_x = select(quadrant == 0.0, s, select(quadrant == 1.0, c, select(quadrant == 2.0, -s, -c)))
    cos_x = select(quadrant == 0.0, c, select(quadrant == 1.0, -s, select(quadrant == 2.0, -c, s)))
    return sin_x, cos_x


# Cephes atan (Moshier, 1984-2000): atan(x) = x + x z P(z)/Q(z), z = x^2, for |x| <= 0.66
_AT_P0 = -8.750608600031904122785e-01
_AT_P1 = -1.615753718733365076637e+01
_AT_P2 = -7.500855792314704667340e+01
_AT_P3 = -1.228866684490136173410e+02
_AT_P4 = -6.485021904942025371773e+01
_AT_Q0 = 2.485846490142306297962e+01
_AT_Q1 = 1.650270098316988542046e+02
_AT_Q2 = 4.328810604912902668951e+02
_AT_Q3 = 4.853903996359136964868e+02
_AT_Q4 = 1.945506571482613964425e+02
_PIO4 = 7.85398163397448309616e-01
_PIO2 = 1.57079632679489661923e+00
_PI = 3.14159265358979323846e+00
_MOREBITS = 6.123233995736765886130e-17  # pi/2 - its double


@njit(inline="always", **FAST)
def atan2(y, x):
    """Angle of (x, y) in (-pi, pi], rad; 0 for (0, 0). Branch-free (selects), within a
    few ulp of the correctly rounded result, and never divides by zero or forms an
    infinity (the kernels are compiled assuming finite arithmetic)."""
    numerator, denominator, upper, steep = _atan2_reduce(y, x)
    t = numerator / denominator
    p, q = _atan2_pq(t)
    return _atan2_finish(t, p / q, upper, steep, x, y)


@njit(inline="always", **FAST)
def _atan2_reduce(y, x):
    """The numerator and denominator of atan2's reduced argument t, |t| <= 0.66."""
    ax = abs(x)
    ay = abs(y)
    big = select(ax > ay, ax, ay)
    small = select(ax > ay, ay, ax)
    upper = small > 0.66 * big
    numerator = select(upper, small - big, small)
    denominator = select(upper, small + big, big)
    return numerator, select(denominator > 0.0, denominator, 1.0), upper, ay > ax


@njit(inline="always", **FAST)
def _atan2_finish(t, p_over_q, upper, steep, x, y):
    z = t * t
    r = t + t * z * p_over_q
    r = select(upper, (_PIO4 + 0.5 * _MOREBITS) + r, r)
    r = select(steep, (_PIO2 - r) + _MOREBITS, r)
    r = select(x < 0.0, (_PI - r) + 2.0 * _MOREBITS, r)
    return select(y < 0.0, -r, r)


@njit(inline="always", **FAST)
def _atan2_pq(t):
    z = t * t
    p = (((_AT_P0 * z + _AT_P1) * z + _AT_P2) * z + _AT_P3) * z + _AT_P4
    q = ((((z + _AT_Q0) * z + _AT_Q1) * z + _AT_Q2) * z + _AT_Q3) * z + _AT_Q4
    return p, q


@njit(inline="always", **FAST)
def atan2_pair(y1, x1, y2, x2):
    """(atan2(y1, x1), atan2(y2, x2)) with two divisions instead of four: each pair of
    quotients shares one reciprocal. Within a few ulp of ``atan2``'s results while
    max(|x|, |y|) of the two pairs multiply to more than 1e-300."""
    n1, d1, upper1, steep1 = _atan2_reduce(y1, x1)
    n2, d2, upper2, steep2 = _atan2_reduce(y2, x2)
    inv_d = 1.0 / (d1 * d2)
    t1 = n1 * (d2 * inv_d)
    t2 = n2 * (d1 * inv_d)
    p1, q1 = _atan2_pq(t1)
    p2, q2 = _atan2_pq(t2)
    inv_q = 1.0 / (q1 * q2)
    return (_atan2_finish(t1, p1 * (q2 * inv_q), upper1, steep1, x1, y1),
            _atan2_finish(t2, p2 * (q1 * inv_q), upper2, steep2, x2, y2))
