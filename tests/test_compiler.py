"""kernels.compiler: the kernels' pipeline folds layout arithmetic, and nothing else;
remembered compile work types and inlines as Numba does.

A kernel compiled with ``KernelCompiler`` must compute what Numba's own pipeline
computes; the fields of a global named tuple, and integer arithmetic on constants, must
reach typing as constants (that is the compile time it saves); anything that is not a
Python int known at compile time must be left alone. While ``remembered_compile_work``
lasts, a function must get the types and the inlined code it gets without it, and
after it Numba's own methods must be back.
"""

import operator
import re
from collections import namedtuple

import numpy as np
import pytest
from numba import njit, types
from numba.core import errors, ir, typeinfer
from numba.core.compiler import Flags
from numba.core.inline_closurecall import InlineWorker
from numba.core.registry import cpu_target
from numba.core.typing.context import BaseContext
from numba.extending import overload

from kernels import compiler
from kernels.compiler import KernelCompiler, remembered_compile_work
from kernels.flags import FAST
from kernels.layout import CONTROL, LANES, SUMMARY

Rows = namedtuple("Rows", "first second ratio flag")
ROWS = Rows(3, 5, 0.5, True)
STRIDE = 7


def _both(function):
    """(function under Numba's pipeline, function under the kernels')."""
    return njit(function), njit(pipeline_class=KernelCompiler)(function)


def _layout_reads(W, l):
    return (W[CONTROL.t_s * LANES + l] + 2.0 * W[(SUMMARY.distance_travelled_in + 1) * LANES + l]
            - W[(ROWS.second - ROWS.first) * STRIDE + l // 2])


def _non_integers(W, l):
    # a float field, a bool field, a division of constants by zero: none is folded
    scale = ROWS.ratio * STRIDE
    return W[l] * scale + (1.0 if ROWS.flag else 0.0) + (W[l] if l > 0 else STRIDE // (STRIDE - 7))


def _reassigned(W, l):
    row = ROWS.first
    if l > 2:
        row = ROWS.second
    return W[row * LANES + l]


def _typed_ir(dispatcher):
    (signature,) = dispatcher.signatures
    return dispatcher.overloads[signature].type_annotation.__str__()


@pytest.mark.parametrize("function", [_layout_reads, _non_integers, _reassigned])
def test_the_kernels_pipeline_computes_what_numbas_computes(function):
    W = np.random.default_rng(3).normal(size=4096)
    numba_default, kernels = _both(function)
    for lane in range(1, LANES):  # lane 0 of _non_integers divides by zero
        assert kernels(W, lane) == numba_default(W, lane)


def test_named_tuple_fields_and_their_integer_arithmetic_reach_typing_as_constants():
    _, kernels = _both(_layout_reads)
    kernels(np.zeros(4096), 1)
    typed = _typed_ir(kernels)
    assert "getattr" not in typed
    assert f"const(int, {CONTROL.t_s * LANES})" in typed
    assert f"const(int, {(SUMMARY.distance_travelled_in + 1) * LANES})" in typed
    assert f"const(int, {(ROWS.second - ROWS.first) * STRIDE})" in typed


def test_a_float_field_a_bool_field_and_a_division_by_zero_are_left_alone():
    _, kernels = _both(_non_integers)
    kernels(np.zeros(64), 1)
    typed = _typed_ir(kernels)
    assert "attr=ratio" in typed and "attr=flag" in typed
    assert re.search(r"\$binop_sub[\d.]+ = const\(int, 0\)", typed)  # STRIDE - 7, folded
    assert re.search(r"= \$[\w.]+ // \$binop_sub", typed)  # STRIDE // 0, left to run (and raise)


def test_a_row_assigned_on_two_paths_stays_a_variable():
    numba_default, kernels = _both(_reassigned)
    W = np.arange(4096.0)
    assert [kernels(W, lane) for lane in range(LANES)] == [numba_default(W, lane) for lane in range(LANES)]
    assert [kernels(W, lane) for lane in (1, 3)] == [ROWS.first * LANES + 1, ROWS.second * LANES + 3]


def test_the_kernels_flags_use_the_kernels_pipeline():
    assert FAST["pipeline_class"] is KernelCompiler


def _mixed_operators(W, k, flag):
    # one operator on several argument types, so a memo keyed on less than the types
    # would hand one of them another's signature
    i = k * 3
    x = W[i] * 2.5
    y = x * k
    z = (k // 2) * (k - 1)
    b = (x < y) & flag
    W[i + 1] = z
    W[i + 2] = b
    W[np.int32(i) + np.int32(3)] = np.float32(x) * np.float32(2.0)
    return x + y + z + (1.0 if b else 0.0), -x, abs(k), i * flag


def test_remembered_typing_types_a_function_as_numba_does():
    W = np.linspace(1.0, 2.0, 64)
    numba_own = njit(_mixed_operators)
    expected = numba_own(W.copy(), 5, True)
    with remembered_compile_work():
        njit(_layout_reads)(np.zeros(4096), 1)  # some signatures remembered first
        remembered = njit(_mixed_operators)
        got = remembered(W.copy(), 5, True)
        assert len(compiler._memo) > 10  # the memo was used, so the comparison means something
    assert _typed_ir(remembered) == _typed_ir(numba_own)
    assert got == expected


def test_numbas_typing_is_back_when_the_last_remembered_typing_ends():
    resolve_call, resolve_setitem = typeinfer.TypeInferer.resolve_call, BaseContext.resolve_setitem
    inline_function, inline_ir = InlineWorker.inline_function, InlineWorker.inline_ir
    get_call_type, resolve_value_type = types.Function.get_call_type, BaseContext.resolve_value_type
    colours = [getattr(module, name) for module, name in compiler._COLOUR_SCHEMES]
    with remembered_compile_work():
        with remembered_compile_work():
            njit(_mixed_operators)(np.zeros(64), 5, True)
        assert typeinfer.TypeInferer.resolve_call is not resolve_call  # the outer one still lasts
        assert compiler._memo
    assert typeinfer.TypeInferer.resolve_call is resolve_call
    assert BaseContext.resolve_setitem is resolve_setitem
    assert InlineWorker.inline_function is inline_function
    assert InlineWorker.inline_ir is inline_ir
    assert types.Function.get_call_type is get_call_type
    assert BaseContext.resolve_value_type is resolve_value_type
    assert [getattr(module, name) for module, name in compiler._COLOUR_SCHEMES] == colours
    assert not compiler._memo
    compiler._remember(("a typing call under way when the remembering ended",), None)
    assert not compiler._memo  # stores nothing for the next remembering to find
    with pytest.raises(ZeroDivisionError), remembered_compile_work():
        njit(_non_integers)(np.zeros(64), 0)  # STRIDE // 0 raises
    assert typeinfer.TypeInferer.resolve_call is resolve_call


def test_a_remembered_answer_records_the_implementation_typing_records():
    # lowering finds a call's implementation where typing it last recorded it; an answer
    # from the memo must record it again (another call may have recorded another since)
    context = cpu_target.typing_context
    context.refresh()
    array = types.float64[::1]
    setitem = context.resolve_value_type(operator.setitem)
    with remembered_compile_work():
        signature = context.resolve_setitem(array, types.int64, types.float64)
        implementation = setitem._impl_keys[signature.args]
        setitem._impl_keys[signature.args] = "another call's"
        assert context.resolve_setitem(array, types.int64, types.float64) is signature  # remembered
        assert setitem._impl_keys[signature.args] == implementation


@njit(inline="always", **FAST)
def _weighted(W, l, k):
    total = 0.0
    for j in range(3):
        total += W[(k + j) * LANES + l] * (j + 1)
    return total


@njit(inline="always", **FAST)
def _spread(W, l, k):
    return W[(k + 2) * LANES + l] - W[k * LANES + l]


def _inlines_two_callees_twice(W, l):
    # two callees, each inlined at two places: one callee's remembered IR standing in
    # for the other's, or one place's changes reaching the next, changes the result
    return _weighted(W, l, 1) - 2.0 * _weighted(W, l, 5) + _spread(W, l, 2) * _spread(W, l, 7)


def test_a_callee_inlined_from_remembered_ir_computes_what_numbas_inlining_computes():
    W = np.random.default_rng(5).normal(size=16 * LANES)
    numba_own = njit(**FAST)(_inlines_two_callees_twice)
    expected = [numba_own(W, lane) for lane in range(LANES)]
    with remembered_compile_work():
        remembered = njit(**FAST)(_inlines_two_callees_twice)
        got = [remembered(W, lane) for lane in range(LANES)]
        assert ("untyped IR", _weighted.py_func) in compiler._memo  # inlined from the memo
        assert ("untyped IR", _spread.py_func) in compiler._memo
    assert got == expected
    assert _typed_ir(remembered) == _typed_ir(numba_own)  # the same code, the same names


@pytest.fixture
def block_copies(monkeypatch):
    """The types of what ``_CalleeBlockCopier``s are asked to copy, in order."""
    used = []

    class Counting(compiler._CalleeBlockCopier):
        def deepcopy(self, value, memo=None):
            used.append(type(value))
            return super().deepcopy(value, memo)

    monkeypatch.setattr(compiler, "_CalleeBlockCopier", Counting)
    return used


def test_each_inlined_callee_is_copied_by_the_block_copier(block_copies):
    with remembered_compile_work():
        njit(**FAST)(_inlines_two_callees_twice)(np.zeros(16 * LANES), 1)
    # four places inlined, each copying its callee's blocks (_weighted has a loop, so
    # several) twice
    assert block_copies.count(ir.Block) >= 4 * 2 * 2


def _clipped(x, limit):
    """Stands for a function the kernels call through an overload inlined when typed."""


@overload(_clipped, inline="always")
def _clipped_typed(x, limit):
    def impl(x, limit):
        if x > limit:  # several blocks
            return limit
        return x
    return impl


def _clips_twice(W, l):
    return _clipped(W[l], 0.5) + 2.0 * _clipped(W[l + 1], -0.5)


def test_an_overload_inlined_when_typed_is_copied_by_the_block_copier_and_computes_the_same(block_copies):
    W = np.random.default_rng(7).normal(size=LANES + 1)
    expected = [njit(**FAST)(_clips_twice)(W, lane) for lane in range(LANES)]
    assert not block_copies  # Numba's own inlining, outside remembered work
    with remembered_compile_work():
        remembered = njit(**FAST)(_clips_twice)
        got = [remembered(W, lane) for lane in range(LANES)]
    assert block_copies.count(ir.Block) >= 2 * 2 * 2  # two places, each copying several blocks twice
    assert got == expected


def _callee_blocks():
    worker = InlineWorker(cpu_target.typing_context, cpu_target.target_context, {},
                          KernelCompiler, Flags())
    return worker.run_untyped_passes(_weighted).blocks


def test_the_block_copier_copies_a_callees_blocks_with_one_copy_of_their_scope():
    blocks = _callee_blocks()
    assert len(blocks) >= 3 and len({id(block.scope) for block in blocks.values()}) == 1
    copier = compiler._CalleeBlockCopier()
    copied = {label: copier.deepcopy(block) for label, block in blocks.items()}
    (scope,) = {id(block.scope) for block in copied.values()}
    assert scope != id(next(iter(blocks.values())).scope)
    for label, block in blocks.items():
        assert copied[label] is not block and copied[label] == block
        assert all(var.scope is copied[label].scope for stmt in copied[label].body
                   for var in stmt.list_vars())
    # the unchanged copy inline_ir makes of its own copy, which its caller drops
    assert all(copier.deepcopy(block) is block for block in copied.values())
    assert copier.deepcopy([1, [2]]) == [1, [2]]  # anything else: copy.deepcopy


def test_remembered_lowering_types_an_operator_index_and_store_as_numba_does():
    # lowering asks each operator, index and store for its signature again
    context = cpu_target.typing_context
    context.refresh()
    array = types.float64[::1]
    # one operator on two argument types: a key without them would answer one with the other's
    cases = [(operator.mul, (types.float64, types.int64)), (operator.mul, (types.int64, types.int64)),
             (operator.lt, (types.int64, types.int64)),
             (operator.getitem, (array, types.int64)),
             (operator.setitem, (array, types.int64, types.float64))]
    expected = [context.resolve_value_type(op).get_call_type(context, args, {}) for op, args in cases]
    with remembered_compile_work():
        for (op, args), signature in zip(cases, expected):
            function_type = context.resolve_value_type(op)
            first = function_type.get_call_type(context, args, {})
            assert first == signature
            implementation = function_type._impl_keys[first.args]
            function_type._impl_keys[first.args] = "another call's"
            assert function_type.get_call_type(context, args, {}) is first  # remembered
            assert function_type._impl_keys[first.args] == implementation
        assert sum(1 for key in compiler._memo if compiler._CALL_TYPE in key) == len(cases)


def _typeof_fails_remembered():
    return sum(1 for key in compiler._memo if compiler._TYPEOF_FAILS in key)


def test_remembered_value_types_are_numbas_and_other_values_are_typed_each_time():
    context = cpu_target.typing_context
    context.refresh()
    values = [operator.getitem, min, range, np.sqrt, np.float64]  # typeof fails for all but the last
    expected = [context.resolve_value_type(value) for value in values]
    with remembered_compile_work():
        assert [context.resolve_value_type(value) for value in values] == expected
        assert [context.resolve_value_type(value) for value in values] == expected
        assert _typeof_fails_remembered() == 4
        assert context.resolve_value_type(np.zeros(3)) == types.float64[::1]  # an array: not remembered
        assert _typeof_fails_remembered() == 4


class _Widget:
    """A class only this module's overloads make callable in a kernel."""


@overload(_Widget)
def _widget_of_a_float(x):
    if isinstance(x, types.Float):
        return lambda x: 2.0 * x


def _widget(x):
    return _Widget(x)


def test_a_value_overloaded_again_while_compile_work_is_remembered_is_typed_with_every_overload():
    # the memo keeps only that typeof fails for _Widget; the type Numba gives it gains a
    # template with each overload registered
    with remembered_compile_work():
        assert njit(_widget)(1.5) == 3.0
        assert _typeof_fails_remembered() >= 1

        @overload(_Widget)
        def _widget_of_an_int(x):
            if isinstance(x, types.Integer):
                return lambda x: x + 1

        assert njit(_widget)(2) == 3


def _unknown_attribute(x):
    return x.no_such_attribute


_NOT_A_NUMBA_VALUE = object()


def _untyped_global(x):
    return x + _NOT_A_NUMBA_VALUE


@pytest.mark.parametrize("function, named", [(_unknown_attribute, "no_such_attribute"),
                                              (_untyped_global, "_NOT_A_NUMBA_VALUE")])
def test_numbas_errors_raised_while_compile_work_is_remembered_carry_no_terminal_colours(function, named):
    with remembered_compile_work(), pytest.raises(errors.TypingError) as raised:
        njit(function)(1.0)
    assert named in str(raised.value) and "\x1b[" not in str(raised.value)
