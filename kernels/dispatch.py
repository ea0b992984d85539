"""Compile-time dispatch on a model variant's code.

The driver is compiled once per (variant, integrator) pair: both codes reach it as
literals, and each function here resolves, at compile time, to the registered
variant's kernel for that literal (``kernels.integrators`` does the same for
integrators). Each pair is a separate cached specialization, so only the pairs a
process uses are compiled.

``derivative``, ``position_rates``, ``init_variant_lane`` and ``variant_sizes`` are
intrinsics: a direct call of the variant's compiled kernel, or its sizes as constants,
where they stand. As inlined overloads, each was compiled once more as a function of
its own that called the kernel (Numba compiles an overload's body to type it), its
machine code generated with the kernel's linked in: about 1 s of the `thesis` cold
start (2026-12-16, six alternating pairs in either order: 0.8-1.8 s shorter in five,
1.1 s longer in one). ``project`` stays an inlined overload: a variant's project kernel
is inlined into the step.
"""

from numba import types
from numba.extending import intrinsic, overload

from .models import BY_CODE

GLUE = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
"""Jit options of these overloads' implementations: inlined where they are called, never
called from Python, so Numba need not build them wrappers for it."""


def _literal(code):
    """The registered variant a literal code names (None until the code is a literal)."""
    if not isinstance(code, types.IntegerLiteral):
        return None
    return BY_CODE[code.literal_value]


def _forwarding(typingctx, kernel, signature, forwarded):
    """An intrinsic's (signature, codegen) that calls ``kernel`` (a compiled kernel,
    not inlined) with the arguments at the indices ``forwarded``: a direct call where
    the intrinsic stands, without a function of its own to compile."""
    kernel_type = types.Dispatcher(kernel)
    kernel_signature = typingctx.resolve_function_type(
        kernel_type, tuple(signature.args[i] for i in forwarded), {})

    def codegen(context, builder, sig, args):
        call = context.get_function(kernel_type, kernel_signature)
        return call(builder, [args[i] for i in forwarded])
    return signature.replace(return_type=kernel_signature.return_type), codegen


@intrinsic
def derivative(typingctx, W, model):
    """State rates and outputs of every lane of a block at its stage time."""
    entry = _literal(model)
    if entry is None:
        return None
    return _forwarding(typingctx, entry.derivative, types.none(W, model), (0,))


@intrinsic
def position_rates(typingctx, W, model):
    """Rates of the position states from the current velocities."""
    entry = _literal(model)
    if entry is None:
        return None
    return _forwarding(typingctx, entry.position_rates, types.none(W, model), (0,))


@intrinsic
def init_variant_lane(typingctx, W, l, params_row, model):
    """Parameters, derived constants and initial state of lane l."""
    entry = _literal(model)
    if entry is None:
        return None
    return _forwarding(typingctx, entry.init_lane, types.none(W, l, params_row, model), (0, 1, 2))


@intrinsic
def variant_sizes(typingctx, model):
    """(rows of a lane block's work array, states, position states) of the variant."""
    entry = _literal(model)
    if entry is None:
        return None
    sizes = (entry.n_rows, entry.n_states, entry.n_positions)
    sizes_type = types.UniTuple(types.int64, 3)

    def codegen(context, builder, sig, args):
        return context.get_constant_generic(builder, sizes_type, sizes)
    return sizes_type(model), codegen


def project(W, refused, model):
    """Put every lane that stepped back on the variant's state manifold."""


@overload(project, inline="always", jit_options=GLUE)
def _project(W, refused, model):
    entry = _literal(model)
    if entry is None:
        return None
    kernel = entry.project

    def impl(W, refused, model):
        kernel(W, refused)
    return impl
