"""Compile-time dispatch on a model variant's code.

The driver is compiled once per (variant, integrator) pair: both codes reach it as
literals (``numba.literally``), and each function here resolves, at compile time,
to the registered variant's kernel for that literal (``kernels.integrators`` does
the same for integrators). Each pair is a separate cached specialization, so only
the pairs a process uses are compiled.
"""

from numba import types
from numba.extending import overload

from .models import BY_CODE


def _literal(code, kind="model"):
    """The registered variant a literal code names (None until the code is a literal)."""
    if not isinstance(code, types.IntegerLiteral):
        return None
    return BY_CODE[code.literal_value]


def derivative(W, model):
    """State rates and outputs of every lane of a block at its stage time."""


def position_rates(W, model):
    """Rates of the position states from the current velocities."""


def project(W, refused, model):
    """Put every lane that stepped back on the variant's state manifold."""


def init_variant_lane(W, l, params_row, model):
    """Parameters, derived constants and initial state of lane l."""


def variant_sizes(model):
    """(rows of a lane block's work array, states, position states) of the variant."""


@overload(derivative, inline="always")
def _derivative(W, model):
    entry = _literal(model, "model")
    if entry is None:
        return None
    kernel = entry.derivative

    def impl(W, model):
        kernel(W)
    return impl


@overload(position_rates, inline="always")
def _position_rates(W, model):
    entry = _literal(model, "model")
    if entry is None:
        return None
    kernel = entry.position_rates

    def impl(W, model):
        kernel(W)
    return impl


@overload(project, inline="always")
def _project(W, refused, model):
    entry = _literal(model, "model")
    if entry is None:
        return None
    kernel = entry.project

    def impl(W, refused, model):
        kernel(W, refused)
    return impl


@overload(init_variant_lane, inline="always")
def _init_variant_lane(W, l, params_row, model):
    entry = _literal(model, "model")
    if entry is None:
        return None
    kernel = entry.init_lane

    def impl(W, l, params_row, model):
        kernel(W, l, params_row)
    return impl


@overload(variant_sizes, inline="always")
def _variant_sizes(model):
    entry = _literal(model, "model")
    if entry is None:
        return None
    sizes = (entry.n_rows, entry.n_states, entry.n_positions)

    def impl(model):
        return sizes
    return impl
