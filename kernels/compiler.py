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
"""

import operator

from numba.core import ir
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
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
