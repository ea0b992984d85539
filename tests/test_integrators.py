"""Integrators: observed order on a smooth run, agreement with the NumPy reference's own
implementation, and the registry."""

import numpy as np
import pytest

from kernels import driver
from kernels.integrators import INTEGRATORS, integrator
from kernels.models import variant
from kernels.reference import reference_rollout
from sweeper.model.maneuvers import Plan

THESIS = variant("thesis")

SMOOTH = {
    # the listing's model has three non-smooth features; a smooth run switches them off,
    # or any integrator's error is dominated by them and shows order ~1 (measured: RK4
    # 1.05-1.22 on the J-turn with the listing's values)
    "tire_rolling_resistance_coeff": 0.0,     # kink where v_roll reaches 1 in/s
    "traction_saturation_slip_ips": 300.0,    # kinks where |slip| reaches 30 in/s
    "lateral_saturation_speed_ips": 300.0,
    "wheel_spin_threshold_rad_per_s": 0.0,    # jump in rolling speed at 1e-4 rad/s
}
"""The J-turn's straight part (peak 0.8, below any lift-off) with the kinks removed."""

T_CHECK_S = 3.0


def _params(overrides):
    values = THESIS.defaults()
    values.update(overrides)
    return np.array([[values[name] for name in THESIS.param_names]])


def state_at_3s(method, dt_s, overrides=SMOOTH, peak=0.8):
    """The 16 states at exactly t = 3 s of the J-turn's first 3 s (throttle up over 1 s, held)."""
    times = np.array([[0.0, 1.0, 4.0]])
    left = np.array([[0.0, 1.0, 1.0]])
    every = int(round(T_CHECK_S / dt_s))
    _, traj, _ = driver.run("thesis", method, _params(overrides), times, left, left.copy(),
                            np.array([3]), np.array([peak]), np.zeros(1, np.int64), dt_s, 90.0,
                            record_every=every, max_records=4)
    assert traj[0, 1, 0] == pytest.approx(T_CHECK_S, abs=1e-9)
    return traj[0, 1, 1:1 + THESIS.n_states]


@pytest.mark.parametrize("method, steps_s", [
    ("euler", (0.002, 0.001, 0.0005)),
    ("semi_implicit_euler", (0.002, 0.001, 0.0005)),
    # RK4 reaches the reference's rounding (~1e-12 relative) below 2.5 ms
    ("rk4", (0.02, 0.01, 0.005)),
])
def test_observed_order_matches_the_stated_order(method, steps_s):
    """log2 of the error ratio when dt halves, against RK4 at dt = 0.25 ms, within 0.15."""
    reference = state_at_3s("rk4", 0.00025)
    scale = np.maximum(np.abs(reference), 1.0)
    errors = [np.max(np.abs(state_at_3s(method, dt) - reference) / scale) for dt in steps_s]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    stated = INTEGRATORS[method].order
    assert np.all(np.abs(orders - stated) <= 0.15), (method, errors, orders)


@pytest.mark.parametrize("method", list(INTEGRATORS))
def test_kernel_integrators_match_the_reference_stepper(method):
    """The kernel's stages (throttle at each stage's time) against the NumPy reference's,
    written apart, on the listing's J-turn with its kinks: 1e-11 relative."""
    plan = Plan("jturn_3s", (0.0, 1.0, 3.0), (0, 1, 1), (0, 1, 1))
    dt_s = 0.002
    params = THESIS.defaults()
    states, _ = reference_rollout(params, plan, 0.8, dt_s, integrator=method)
    times, left, right = (np.array([a]) for a in plan.as_arrays())
    out, _, _ = driver.run("thesis", method, _params({}), times, left, right, np.array([3]),
                           np.array([0.8]), np.zeros(1, np.int64), dt_s, 90.0)
    first = THESIS.result_names.index("final_x_in")
    final = out[0, first:first + THESIS.n_states]
    assert np.max(np.abs(final - states[-1]) / np.maximum(np.abs(states[-1]), 1.0)) < 1e-11


def test_unknown_integrator_is_refused_naming_the_registered_ones():
    with pytest.raises(ValueError, match="unknown integrator 'rk45'.*euler, semi_implicit_euler, rk4"):
        integrator("rk45")


def test_every_integrator_states_its_order_in_its_docstring():
    for entry in INTEGRATORS.values():
        assert f"order {entry.order}" in entry.step.__doc__, entry.name
