"""Model variants: a registry of named models the driver can step.

A variant is its parameters (``Parameter``: name with unit, default, source, range),
its states, its work-array rows, and four kernels over a lane block:
``derivative(W)`` (state rates and the ``layout.OUTPUT`` rows the event rules read,
at the stage time), ``position_rates(W)`` (the rates of the position states from
the current velocities, for semi-implicit Euler), ``project(W, refused)`` (puts the
state of every lane that stepped back on its manifold after a step, such as a
quaternion to unit length; nothing for most variants) and ``init_lane(W, l, params_row)``.
Adding a variant is a new subpackage and one entry in ``VARIANTS``.
"""

from dataclasses import dataclass

from ..layout import MAX_STATES, result_names, trajectory_names
from . import physical, thesis
from .parameter import Parameter


@dataclass(frozen=True)
class ModelVariant:
    """One registered model (see the module docstring)."""

    name: str
    code: int
    description: str
    parameters: tuple
    state_names: tuple
    n_positions: int
    n_rows: int
    default_integrator: str
    derivative: object
    position_rates: object
    project: object
    init_lane: object
    check_parameters: object
    """Python (params dict, where) -> None; raises ValueError on a combination of
    values no single parameter's range can refuse."""

    @property
    def param_names(self):
        return tuple(p.name for p in self.parameters)

    @property
    def n_states(self):
        return len(self.state_names)

    @property
    def result_names(self):
        """Columns of this variant's raw kernel result rows."""
        return result_names(self.state_names)

    @property
    def trajectory_names(self):
        """Columns of this variant's recorded trajectory rows."""
        return trajectory_names(self.state_names)

    def defaults(self):
        """{parameter name: default value}, in each parameter's unit."""
        return {p.name: p.default for p in self.parameters}


VARIANTS = {
    "thesis": ModelVariant(
        name="thesis", code=0,
        description="the listing (sixwh_main03.m) as written, quirks kept",
        parameters=thesis.PARAMETERS, state_names=thesis.STATE_NAMES,
        n_positions=thesis.N_POSITIONS, n_rows=thesis.N_ROWS, default_integrator="euler",
        derivative=thesis.derivative_block, position_rates=thesis.position_rates_block,
        project=thesis.project_block, init_lane=thesis.init_lane,
        check_parameters=thesis.check_parameters),
}
for _code, (_name, _attitude, _text) in enumerate((
        ("physical", "quaternion", "stays a vehicle through a rollover; attitude a unit quaternion"),
        ("physical_euler_angles", "euler_angles",
         "`physical` with the listing's z-y-x Euler angles (singular at +-90 deg pitch)")), start=1):
    _kernels = physical.kernels(_attitude)
    VARIANTS[_name] = ModelVariant(
        name=_name, code=_code, description=_text, parameters=physical.PARAMETERS,
        state_names=physical.state_names(_attitude), n_positions=9 if _attitude == "quaternion" else 8,
        n_rows=physical.N_ROWS, default_integrator="rk4", derivative=_kernels["derivative"],
        position_rates=_kernels["position_rates"], project=_kernels["project"],
        init_lane=_kernels["init_lane"], check_parameters=physical.check_parameters)
"""Variant name -> ModelVariant. ``code`` is the variant's position here."""

BY_CODE = {variant.code: variant for variant in VARIANTS.values()}
assert sorted(BY_CODE) == list(range(len(VARIANTS)))
assert all(v.n_states <= MAX_STATES for v in VARIANTS.values())

DEFAULT_MODEL = "thesis"


def variant(name):
    """The registered ModelVariant called name; ValueError listing the names otherwise."""
    try:
        return VARIANTS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown model {name!r}; registered: {', '.join(VARIANTS)}") from None


__all__ = ["BY_CODE", "DEFAULT_MODEL", "ModelVariant", "Parameter", "VARIANTS", "variant"]
