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
    sin_x = s if quadrant == 0.0 else (c if quadrant == 1.0 else (-s if quadrant == 2.0 else -c))
    cos_x = c if quadrant == 0.0 else (-s if quadrant == 1.0 else (-c if quadrant == 2.0 else s))
    return sin_x, cos_x
