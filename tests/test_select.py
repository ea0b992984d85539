"""kernels.select: the lane loops' branch-free conditional, and ``kept``.

It must give what Python's ``if_true if condition else if_false`` gives, in the type
Numba unifies the two branches to (an int and a float give a float), for every kind of
condition the kernels pass it (a comparison, a combination of booleans, a boolean array
element).
"""

import math
import platform
import re

import numpy as np
import pytest
from numba import njit

from kernels.driver import _commit
from kernels.flags import FAST
from kernels.integrators import euler_step
from kernels.layout import LANES
from kernels.models import VARIANTS
from kernels.models.physical.terrain import _NODE_BIAS, _NODE_BIAS_BITS
from kernels.select import bits_of, kept, masked, select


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


# --- kept: a value the backend cannot see as the one just read from where it is stored

@njit(**FAST)
def _kept_each(values):
    out = np.empty(values.size)
    for i in range(values.size):
        out[i] = kept(values[i])
    return out


def test_kept_is_its_value_but_for_negative_zero_which_it_adds_zero_to():
    """Same bits for every finite value and for +0.0; -0.0 + 0.0 = +0.0, so a kept that
    LLVM (or an edit) reduced to the value itself would give -0.0 back and fail here."""
    rng = np.random.default_rng(11)
    values = np.concatenate([rng.normal(scale=1e3, size=1000), [0.0, 1e-310, -1e-310, 1e300, -1.0, 5.0]])
    assert np.array_equal(_kept_each(values).view(np.int64), values.view(np.int64))
    assert np.signbit(-0.0) and not np.signbit(_kept_each(np.array([-0.0]))[0])


@njit(**FAST)
def _masked_each(values, masks):
    out = np.empty(values.size)
    for i in range(values.size):
        out[i] = masked(values[i], masks[i])
    return out


def test_masked_is_the_value_under_a_full_mask_and_plus_zero_under_an_empty_one():
    values = np.array([1.5, -0.0, -3e-310, 1e300, np.inf, np.nan, -2.0])
    full = _masked_each(values, np.full(values.size, -1, np.int64))
    assert np.array_equal(full.view(np.int64), values.view(np.int64))
    empty = _masked_each(values, np.zeros(values.size, np.int64))
    assert np.array_equal(empty.view(np.int64), np.zeros(values.size, np.int64))  # +0.0, NaN included


@njit(**FAST)
def _bits_each(values):
    out = np.empty(values.size, np.int64)
    for i in range(values.size):
        out[i] = bits_of(values[i])
    return out


def test_bits_of_is_the_floats_bits_and_a_biased_node_holds_its_index_in_them():
    """``bits_of`` is a bitcast (NaN and -0.0 included); the heightfield's corner lookup
    reads a node's index from the bits of node + 2^52, which must be the node for every
    whole node from 0 to past any grid's size (2^40)."""
    values = np.array([1.5, -0.0, 0.0, -3e-310, 1e300, np.inf, np.nan, -2.0])
    assert np.array_equal(_bits_each(values), values.view(np.int64))
    nodes = np.concatenate([np.arange(0, 4096), np.random.default_rng(3).integers(0, 2**40, 4096)])
    assert np.array_equal(_bits_each(nodes.astype(np.float64) + _NODE_BIAS) - _NODE_BIAS_BITS, nodes)


_MASKED_STORE = re.compile(
    r"vmaskmovp[sd]\s+%[xy]mm\d+,\s*%[xy]mm\d+,\s*[^%\s]"  # AVX2: vmaskmovpd %src, %mask, memory
    r"|vmov\w*\s+%[xyz]mm\d+,\s*[^%\s][^\n{]*\{%k\d\}")  # AVX-512: a store under a k mask
_THESIS = VARIANTS["thesis"].code


@njit(**FAST)
def _commit_and_euler_update(W, W_bits, refused, segment, vehicles, plan_times_s, plan_left, plan_right,
                             plan_rows, peak):
    euler_step(W, W_bits, 0.001, _THESIS, refused, segment, vehicles, plan_times_s, plan_left, plan_right,
               plan_rows, peak)
    _commit(W, 0.001, refused)


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86 masked stores")
def test_the_euler_update_and_the_step_commit_store_no_masked_vectors():
    """Every step stores the state and the step's counters in every lane: as selections
    storing back what they read they compiled to masked stores (vmaskmovpd, microcoded on
    AMD's cores: 87-95 against 71-74 ns per thesis vehicle-step with these and the event
    rules' written as blends). Fails if the update goes back into the check's loop, or a
    counter's ``kept`` is dropped."""
    W = np.zeros(VARIANTS["thesis"].n_rows * LANES)
    plans = np.zeros((LANES, 2))
    _commit_and_euler_update(W, W.view(np.int64), np.zeros(LANES, np.bool_), np.zeros(LANES, np.int64),
                             np.full(LANES, -1, np.int64), plans, plans, plans, np.full(LANES, 2, np.int64),
                             np.zeros(LANES))
    asm = _commit_and_euler_update.inspect_asm(_commit_and_euler_update.signatures[0])
    assert "vfmadd" in asm or "vmulpd" in asm  # the update compiled vectorized
    assert not _MASKED_STORE.findall(asm)
