"""Numba kernels of the six-wheel skid-steer model: pure computation on float64 arrays.

Units throughout are the thesis's: inch, lbm, lbf, second, radian.
"""
