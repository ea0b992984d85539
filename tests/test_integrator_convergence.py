"""The integrator-convergence study: thresholds move toward RK4's as the step shrinks."""

import pytest

from studies import integrator_convergence as study

TOLERANCE = 0.001  # throttle; 0.5 rpm


@pytest.fixture(scope="module")
def table():
    return study.convergence_table(TOLERANCE, integrators=("euler", "rk4"), steps_s=(0.004, 0.001))


def threshold(table, method, dt_s):
    row = table[(table["integrator"] == method) & (table["dt_s"] == dt_s)]
    return float(row["liftoff_peak_throttle"].iloc[0])


def test_rk4_threshold_is_converged_at_4_ms(table):
    assert abs(threshold(table, "rk4", 0.004) - threshold(table, "rk4", 0.001)) <= TOLERANCE


def test_euler_threshold_approaches_rk4_first_order(table):
    """Euler's error from RK4 shrinks about 4x from 4 ms to 1 ms (first order), within the
    bisection tolerance on each threshold."""
    converged = threshold(table, "rk4", 0.001)
    coarse = converged - threshold(table, "euler", 0.004)
    fine = converged - threshold(table, "euler", 0.001)
    assert coarse > 2 * TOLERANCE  # 4 ms Euler is measurably off (2.1 rpm = 0.0042 throttle)
    assert fine == pytest.approx(coarse / 4, abs=2 * TOLERANCE)


def test_summary_names_every_integrator_and_step(table):
    text = study.summary_markdown(table, TOLERANCE)
    assert "euler (order 1)" in text and "rk4 (order 4)" in text
    assert "| 4 |" in text and "| 1 |" in text
