"""The kernels' Numba pipeline: Numba's own, with the layout's row arithmetic folded
before typing.

A kernel addresses its work array as ``W[(ATTITUDE.a11) * LANES + l]``: a global named
tuple's field times a global constant. Numba types and lowers each of those pieces
(load the tuple, take the field, multiply) at every access, some thousands of times
per kernel, and most of a cold start is Numba's own work per IR statement (LLVM folds
the constants anyway). ``FoldIntegerConstants`` rewrites, after inlining and before
typing, every integer field of a global named tuple to its value and every ``+``, ``-``,
``*`` or ``//`` of two integer constants to its result, then drops the definitions
nothing reads any more. Only Python ints are folded, so the arithmetic is exact and
the machine code the same.

``remembered_compile_work``, around the driver's compile, types each operator on
scalars and each integer index into an array once per argument types instead of at
each of its thousands of uses (in typing and again in lowering), tries ``typeof`` on a
builtin such as ``operator.getitem`` once (it fails, with a formatted error, at each
use), turns an inlined callee into untyped IR once instead of at each place it is
inlined, copies that IR once per place instead of once per block, and formats Numba's
error messages (thousands of failed typing attempts) without terminal colours: the
same IR, signatures and machine code, a shorter cold start.
"""

import copy
import operator
import threading
import types as pytypes
from contextlib import contextmanager

import numpy as np
from numba.core import compiler_machinery, errors, inline_closurecall, ir, typeinfer, types, utils
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.typing import typeof as typeof_module
from numba.core.typing.context import BaseContext
from numba.core.typing.typeof import Purpose, typeof
from numba.core.untyped_passes import InlineInlinables

_FOLDABLE = (operator.add, operator.sub, operator.mul, operator.floordiv)


def _is_int(value):
    return isinstance(value, int) and not isinstance(value, bool)


@register_pass(mutates_CFG=False, analysis_only=False)
class FoldIntegerConstants(FunctionPass):
    """Fold named-tuple fields and integer arithmetic on constants into constants."""

    _name = "fold_integer_constants"

    def __init__(self):
        FunctionPass.__init__(self)

    def run_pass(self, state):
        func_ir = state.func_ir
        constants = _single_definitions(func_ir)
        changed = False
        for block in func_ir.blocks.values():
            for stmt in block.body:
                if not isinstance(stmt, ir.Assign):
                    continue
                value = _folded(stmt.value, constants)
                if value is None:
                    continue
                definitions = func_ir._definitions[stmt.target.name]
                const = ir.Const(value, stmt.value.loc)
                definitions[definitions.index(stmt.value)] = const
                stmt.value = const
                if len(definitions) == 1:  # a variable assigned elsewhere too stays a variable
                    constants[stmt.target.name] = value
                changed = True
        if changed:
            _drop_unread_constants(func_ir)
        return changed


def _single_definitions(func_ir):
    """{variable name: its value} for variables assigned once, from a constant or a global."""
    values = {}
    for name, definitions in func_ir._definitions.items():
        if len(definitions) == 1 and isinstance(definitions[0], (ir.Const, ir.Global, ir.FreeVar)):
            values[name] = definitions[0].value
    return values


def _folded(value, constants):
    """The int ``value`` (an IR expression) always has, or None."""
    if not isinstance(value, ir.Expr):
        return None
    if value.op == "getattr":
        base = constants.get(value.value.name)
        if isinstance(base, tuple) and hasattr(base, "_fields") and value.attr in base._fields:
            field = getattr(base, value.attr)
            return field if _is_int(field) else None
        return None
    if value.op == "binop" and value.fn in _FOLDABLE:
        lhs, rhs = constants.get(value.lhs.name), constants.get(value.rhs.name)
        if _is_int(lhs) and _is_int(rhs) and not (value.fn is operator.floordiv and rhs == 0):
            return value.fn(lhs, rhs)
    return None


def _drop_unread_constants(func_ir):
    """Remove assignments of constants and globals to variables nothing reads."""
    while True:
        read = set()
        for block in func_ir.blocks.values():
            for stmt in block.body:
                if isinstance(stmt, ir.Assign):
                    if isinstance(stmt.value, ir.Var):
                        read.add(stmt.value.name)
                    elif isinstance(stmt.value, ir.Expr):
                        read.update(var.name for var in stmt.value.list_vars())
                else:
                    read.update(var.name for var in stmt.list_vars())
        dropped = False
        for block in func_ir.blocks.values():
            kept = []
            for stmt in block.body:
                if (isinstance(stmt, ir.Assign) and stmt.target.name not in read
                        and isinstance(stmt.value, (ir.Const, ir.Global, ir.FreeVar))):
                    func_ir._definitions.pop(stmt.target.name, None)
                    dropped = True
                    continue
                kept.append(stmt)
            block.body = kept
        if not dropped:
            return


class KernelCompiler(CompilerBase):
    """Numba's nopython pipeline with ``FoldIntegerConstants`` after inlining."""

    def define_pipelines(self):
        pipeline = DefaultPassBuilder.define_nopython_pipeline(self.state)
        pipeline.add_pass_after(FoldIntegerConstants, InlineInlinables)
        pipeline.finalize()
        return [pipeline]


_SCALAR = (types.Number, types.Boolean)
_OPERATORS = frozenset(utils.OPERATORS_TO_BUILTINS)


def _on_scalars(typing_key, args):
    """Is this an operator on scalars (``a * b``, ``a < b``)?"""
    return typing_key in _OPERATORS and all(isinstance(a, _SCALAR) for a in args)


def _array_element(typing_key, args):
    """Is this an integer index into an array read (getitem), or a scalar stored at one
    (setitem)?"""
    if not (len(args) >= 2 and isinstance(args[0], types.Array) and isinstance(args[1], types.Integer)):
        return False
    if typing_key is operator.getitem:
        return len(args) == 2
    return typing_key is operator.setitem and len(args) == 3 and isinstance(args[2], _SCALAR)


def _call_key(inferer, fnty, pos_args, kw_args):
    """``TypeInferer.resolve_call``'s memo key and the context it types with: an
    operator on scalars or an integer index into an array (None: not remembered)."""
    if kw_args:
        return None
    if isinstance(fnty, types.Function):
        remembered = _on_scalars(fnty.typing_key, pos_args)
    else:
        remembered = fnty is operator.getitem and _array_element(fnty, pos_args)
    return ((inferer.context, fnty, *pos_args), inferer.context) if remembered else None


def _setitem_key(context, target, index, value):
    """``BaseContext.resolve_setitem``'s memo key and context: a scalar stored at an
    integer index of an array (None: not remembered)."""
    if _array_element(operator.setitem, (target, index, value)):
        return (context, operator.setitem, target, index, value), context
    return None


_CALL_TYPE = object()
"""Tags ``BaseFunction.get_call_type``'s memo keys apart from ``resolve_call``'s."""


def _call_type_key(function_type, context, args, kws):
    """``BaseFunction.get_call_type``'s memo key and context: as ``_call_key``'s, and a
    scalar stored at an integer index of an array. Lowering asks for these again, at
    each operator, index and store of a kernel, through every template of the operator
    (None: not remembered)."""
    if kws or not isinstance(function_type, types.Function):
        return None
    if _on_scalars(function_type.typing_key, args) or _array_element(function_type.typing_key, args):
        return (context, function_type, _CALL_TYPE, *args), context
    return None


_memo_lock = threading.Lock()
_memo_depth = 0
_memo = {}
_numbas_own = []
"""(class, name, Numba's method) while remembered compile work lasts."""
_UNRECORDED = object()
"""A signature typing recorded no implementation for (not remembered)."""


def _remember(key, value):
    """``value``, stored under ``key`` while compile work is remembered (a call under
    way when the last remembering ends stores nothing for the next to find)."""
    with _memo_lock:
        if _memo_depth > 0:
            _memo[key] = value
    return value


def _function_type(context, fnty):
    """The ``types.Function`` whose templates type a call of fnty (an operator's type, or
    the operator itself)."""
    return fnty if isinstance(fnty, types.Function) else context.resolve_value_type(fnty)


def _remembering(method, key_of):
    """``method``, answering a call whose key it has seen from the memo.

    Typing a call also records, in the operator's function type, which implementation
    its signature lowers to (``_impl_keys``); a remembered answer records it again, so
    that lowering finds what it would have found after typing the call anew."""
    def remembered(*args):
        keyed = key_of(*args)
        if keyed is None:
            return method(*args)
        key, context = keyed
        known = _memo.get(key)
        if known is not None:
            signature, function_type, implementation = known
            function_type._impl_keys[signature.args] = implementation
            return signature
        signature = method(*args)
        if signature is not None:
            function_type = _function_type(context, key[1])
            implementation = function_type._impl_keys.get(signature.args, _UNRECORDED)
            if implementation is not _UNRECORDED:
                _remember(key, (signature, function_type, implementation))
        return signature
    return remembered


def _inlining_remembered(method):
    """``InlineWorker.inline_function`` taking a kernel's inlined callee's untyped IR
    from the memo: Numba runs the callee's bytecode through its untyped passes again at
    every place it is inlined, and each place's copy (``inline_ir`` deep-copies the IR
    before it changes anything) then starts from the same IR. Only for the kernels'
    own pipeline with no declared locals, whose callees' untyped IR depends on the
    function alone."""
    def inline_function(self, caller_ir, block, i, function, arg_typs=None):
        if not isinstance(self.pipeline, KernelCompiler) or self.locals:
            return method(self, caller_ir, block, i, function, arg_typs)
        key = ("untyped IR", function)
        callee_ir = _memo.get(key)
        if callee_ir is None:
            callee_ir = _remember(key, self.run_untyped_passes(function))
        return self.inline_ir(caller_ir, block, i, callee_ir, function.__code__.co_freevars,
                              arg_typs=arg_typs)
    return inline_function


def _copying_once(method):
    """``InlineWorker.inline_ir`` copying the callee's IR with ``_CalleeBlockCopier``, for
    the kernels' own pipeline: its untyped inlining (``InlineInlinables``, through
    ``inline_function``) and its typed inlining of overloads (``InlineOverloads``)."""
    def inline_ir(self, caller_ir, block, i, callee_ir, callee_freevars, arg_typs=None):
        if not isinstance(self.pipeline, KernelCompiler):
            return method(self, caller_ir, block, i, callee_ir, callee_freevars, arg_typs)
        inline_closurecall.copy = _CalleeBlockCopier()
        try:
            _, callee_blocks, var_dict, new_blocks = method(
                self, caller_ir, block, i, callee_ir, callee_freevars, arg_typs)
        finally:
            inline_closurecall.copy = copy
        # no unchanged copy of the callee's IR was made: None in its place, where both
        # of Numba's callers drop it
        return None, callee_blocks, var_dict, new_blocks
    return inline_ir


class _CalleeBlockCopier:
    """Stands for the ``copy`` module in ``inline_closurecall`` while one callee is
    inlined. ``inline_ir`` deep-copies the callee's IR a block at a time, so each block's
    copy copies the callee's whole variable scope again (blocks x variables), and then
    copies that copy once more, unchanged, for a caller that wants the callee's IR
    before the inlining changed it (``InlineInlinables`` drops it). Here the blocks of
    one IR share one copy of their scope, as the original's do, and the second copy is
    the first's blocks themselves, which the inlining then changes (so the patched
    ``inline_ir`` returns None for that copy). The inlined IR is the same, with
    the same names."""

    def __init__(self):
        self._memos = {}
        self._copied_scopes = set()

    def deepcopy(self, value, memo=None):
        if memo is not None or not isinstance(value, ir.Block):
            return copy.deepcopy(value, memo)
        if id(value.scope) in self._copied_scopes:
            return value
        block = copy.deepcopy(value, self._memos.setdefault(id(value.scope), {}))
        self._copied_scopes.add(id(block.scope))
        return block


_CONSTANT_CALLABLES = (pytypes.BuiltinFunctionType, type, np.ufunc)


_TYPEOF_FAILS = object()
"""Tags ``resolve_value_type``'s memo keys: ``typeof`` fails for the value."""


def _value_type_key(context, value):
    """``BaseContext.resolve_value_type``'s memo key: a builtin function (an operator,
    ``min``, ``range``), a class or a NumPy ufunc. Typing and lowering ask for
    ``operator.getitem``'s and the other operators' types at each use, and Numba first
    tries ``typeof``, which fails for a builtin with a formatted error, the same at each
    use (None: not remembered)."""
    if not isinstance(value, _CONSTANT_CALLABLES):
        return None
    try:
        hash(value)
    except TypeError:  # a class whose metaclass makes it unhashable
        return None
    return context, _TYPEOF_FAILS, value


def _value_remembering(method):
    """``resolve_value_type``, not trying ``typeof`` again on a value it has seen it fail
    for. The type Numba gives such a value (its global type) is looked up each time:
    an overload registered while compile work is remembered changes it."""
    def remembered(context, value):
        key = _value_type_key(context, value)
        if key is not None:
            if key in _memo:
                global_type = context._get_global_type(value)
                if global_type is not None:
                    return global_type
            else:
                try:
                    typeof(value, Purpose.constant)
                except ValueError:
                    _remember(key, True)
        return method(context, value)
    return remembered


class _PlainColours(errors._DummyColorScheme):
    """Numba's error messages without terminal colours. Where colorama is installed,
    Numba colours every message it formats, including those of the thousands of
    typing attempts a compile makes and drops, and each colouring wraps and unwraps
    the standard streams."""

    def code(self, msg):
        return msg

    errmsg = filename = indicate = highlight = reset = code


_PLAIN_COLOURS = _PlainColours()
_COLOUR_SCHEMES = ((errors, "_termcolor_inst"), *((module, "_termcolor") for module in (
    ir, typeinfer, compiler_machinery, typeof_module, types.functions)))
"""Where Numba holds the colour scheme it formats messages with: ``errors.termcolor()``'s
instance, and the modules that took it at import."""


_REMEMBERED = ((typeinfer.TypeInferer, "resolve_call", lambda method: _remembering(method, _call_key)),
               (BaseContext, "resolve_setitem", lambda method: _remembering(method, _setitem_key)),
               (types.functions.BaseFunction, "get_call_type",
                lambda method: _remembering(method, _call_type_key)),
               (BaseContext, "resolve_value_type", _value_remembering),
               (inline_closurecall.InlineWorker, "inline_function", _inlining_remembered),
               (inline_closurecall.InlineWorker, "inline_ir", _copying_once),
               *((module, name, lambda numbas: _PLAIN_COLOURS) for module, name in _COLOUR_SCHEMES))
"""The methods replaced while compile work is remembered, each with the function that
makes its replacement from Numba's method."""


@contextmanager
def remembered_compile_work():
    """While it lasts, Numba types each operator on scalars (``a * b``, ``a < b``) and
    each integer index into an array, read or written, once per argument types, not
    again at each of the thousands of places a kernel uses them (a signature of these
    depends on the argument types alone), and runs a callee a kernel inlines through
    the untyped passes once, not at each place it is inlined. The `thesis` variant's
    compile makes about 5,200 such typing calls of about 300 distinct kinds (typing
    each anew took about 1.5 s of an 11 s cold start), lowering asks about 2,300 more
    of about 300 kinds, it asks the type of some 40 builtins 8,100 times (``typeof``
    fails for each, and is tried once per builtin here), and it inlines about 50
    callees of 25 functions. Inlining copies a callee's blocks with one copy of their
    variable scope (Numba's copies the scope with each block), and Numba's messages are
    formatted without terminal colours (``_PlainColours``). Nested or concurrent uses
    share one memo, dropped when the last ends. An overload registered meanwhile is
    seen by the next compile: the memo's keys hold the operator's function type, which
    an overload replaces, and a builtin's type is looked up at each ask."""
    global _memo_depth
    with _memo_lock:
        if _memo_depth == 0:
            for owner, name, replacement in _REMEMBERED:
                method = getattr(owner, name)
                _numbas_own.append((owner, name, method))
                setattr(owner, name, replacement(method))
        _memo_depth += 1
    try:
        yield
    finally:
        with _memo_lock:
            _memo_depth -= 1
            if _memo_depth == 0:
                for owner, name, method in _numbas_own:
                    setattr(owner, name, method)
                _numbas_own.clear()
                _memo.clear()
