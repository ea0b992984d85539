"""kernels.select.select: the lane loops' branch-free conditional.

It must give what Python's ``if_true if condition else if_false`` gives, in the type
Numba unifies the two branches to (an int and a float give a float), for every kind of
condition the kernels pass it (a comparison, a combination of booleans, a boolean array
element).
"""

import math

import numpy as np
import pytest
from numba import njit

from kernels.select import select


@njit
def _select_each(condition, if_true, if_false):
    out = np.empty(condition.size)
    for i in range(condition.size):
        out[i] = select(condition[i], if_true[i], if_false[i])
    return out


@njit
def _select_mixed(flag, whole, real):
    return select(flag, whole, real), select(flag, real, whole), select(flag & (real > 0.0), True, False)


@njit
def _select_comparison(x):
    return select(x > 0.0, x, -x), select(x != x, 1.0, 0.0)


def test_select_picks_the_branch_of_its_condition_elementwise():
    rng = np.random.default_rng(7)
    condition = rng.random(1000) < 0.5
    if_true, if_false = rng.normal(size=1000), rng.normal(size=1000)
    assert np.array_equal(_select_each(condition, if_true, if_false), np.where(condition, if_true, if_false))


@pytest.mark.parametrize("flag", [True, False])
def test_select_unifies_an_int_and_a_float_as_a_conditional_expression_does(flag):
    as_int, as_float, as_bool = _select_mixed(flag, 3, 2.5)
    assert as_int == (3 if flag else 2.5) and isinstance(as_int, float)
    assert as_float == (2.5 if flag else 3) and isinstance(as_float, float)
    assert as_bool is flag


def test_select_on_a_comparison_and_outside_fast_math_sees_nan():
    assert _select_comparison(-2.0) == (2.0, 0.0)
    assert _select_comparison(math.nan)[1] == 1.0
