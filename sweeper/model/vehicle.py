"""Vehicle parameter sets: a model variant's defaults plus named overrides, checked at the edge."""

import math

from kernels.models import DEFAULT_MODEL, variant

PARAMETER_ALIASES = {
    "cg_height_above_axle_in": ("cg_z_in", lambda height_in: -height_in),
}
"""Convenience names that set a kernel parameter: name -> (parameter, value -> parameter value).

``cg_height_above_axle_in`` is the height of G above the axle plane, positive up
(the listing's ``cg_z_in`` is measured in the body frame, z down).
"""

PARAM_NAMES = variant(DEFAULT_MODEL).param_names
"""The default (`thesis`) variant's parameters, in packed-row order."""
PARAM_INDEX = {name: i for i, name in enumerate(PARAM_NAMES)}


def parameter_set_by(name):
    """The kernel parameter a parameter or alias name sets (an alias's target; else itself)."""
    return PARAMETER_ALIASES[name][0] if name in PARAMETER_ALIASES else name


def parameter_names(model=DEFAULT_MODEL):
    """Every accepted parameter name of a model variant: the kernel's, then the aliases."""
    return tuple(variant(model).param_names) + tuple(PARAMETER_ALIASES)


def vehicle_parameters(overrides=None, where="", model=DEFAULT_MODEL):
    """The model variant's vehicle with ``overrides`` applied, as {parameter name: value}.

    Raises ValueError naming the parameter and the value for an unknown name, a
    non-finite value, or a value outside its physical range. ``where`` (for example
    "rollout 12") is added to the message.
    """
    params = variant(model).defaults()
    suffix = f" ({where})" if where else ""
    overrides = overrides or {}
    for alias, (target, _) in PARAMETER_ALIASES.items():
        if alias in overrides and target in overrides:
            raise ValueError(f"parameters {alias!r} and {target!r} set the same quantity; "
                             f"give one of them{suffix}")
    by_name = {p.name: p for p in variant(model).parameters}
    for name, value in overrides.items():
        if name in by_name:
            value = by_name[name].code_of(value, where)  # an option's choice by name
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {name!r} must be a number, got {value!r}{suffix}") from None
        if name in PARAMETER_ALIASES:
            target, convert = PARAMETER_ALIASES[name]
            if not math.isfinite(value):
                raise ValueError(f"parameter {name!r} must be finite, got {value!r}{suffix}")
            params[target] = convert(value)
        elif name in params:
            params[name] = value
        else:
            raise ValueError(
                f"unknown parameter {name!r}{suffix}; valid names: {', '.join(parameter_names(model))}")
    check_parameters(params, where, model)
    return params


def check_parameters(params, where="", model=DEFAULT_MODEL):
    """Raise ValueError if a parameter set is not physical; the message names the field."""
    entry = variant(model)
    for parameter in entry.parameters:
        parameter.check(params[parameter.name], where)
    entry.check_parameters(params, where)
