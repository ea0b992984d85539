"""The NumPy reference of the `physical` variants (kernels/reference_physical.py) against
the thesis oracle, the rigid body's invariants, itself across attitudes, and the kernel on
the terrain (cross-slopes, a tilt table, planks), the torque drive and the initial state
on a plane."""

import numpy as np
import pytest

from kernels import reference_physical as rp
from kernels.layout import OUTPUT_FIELDS, TIRES
from kernels.models import variant
from kernels.models.physical.parameters import OPTION_NAMES, PARAMETERS
from kernels.models.thesis.parameters import PARAMETERS as THESIS_PARAMETERS
from kernels.reference import KEEP_NAMES, reference_rollout
from sweeper import Rollout, trajectory
from sweeper.model.maneuvers import Plan, plan_named
from sweeper.model.vehicle import vehicle_parameters

DEFAULTS = {p.name: p.default for p in PARAMETERS}
COAST = Plan("coast", (0.0, 20.0), (0.0, 0.0), (0.0, 0.0), "zero throttle")
QUICK_JTURN = Plan("quick_jturn", (0.0, 0.5, 1.0, 3.0), (0, 1, 1, 1), (0, 1, 0, 0),
                   "both sides up over 0.5 s, the right cut to 0 by 1 s: a turn within 2 s")
CONSERVATIVE = dict(tire_damping_lbf_s_per_in=0.0, tire_adhesion_coeff=0.0,
                    tire_rolling_resistance_coeff=0.0, motor_stall_torque_in_lbf=0.0,
                    hull_damping_lbf_s_per_in=0.0, hull_friction_coeff=0.0,
                    rim_stop_damping_lbf_s_per_in=0.0)
"""No dampers, no friction, no motors: only springs and gravity."""


def _listing_params():
    return {**DEFAULTS, **{name: 0.0 for name in OPTION_NAMES}}


def test_listing_options_on_euler_angles_are_the_thesis_reference():
    # 5500 steps reach past the J-turn's cut of the right side at 4 s, so roll and yaw
    # are exercised, not only the straight run
    params = _listing_params()
    thesis = {p.name: p.default for p in THESIS_PARAMETERS}
    plan = plan_named("jturn")
    expected, keep = reference_rollout(thesis, plan, 0.9, n_steps=5500, integrator="euler")
    states, outputs = rp.rollout(params, plan, 0.9, n_steps=5500, integrator="euler",
                                 attitude="euler_angles")
    scale = np.abs(expected).max(axis=0)
    np.testing.assert_array_less(np.abs(states - expected).max(axis=0), 2e-12 * scale)
    for j, name in enumerate(("throttle_left", "throttle_right", "motor_torque_left_in_lbf",
                              "motor_torque_right_in_lbf")):
        np.testing.assert_allclose(outputs[name], keep[:, j], rtol=1e-12, atol=1e-9)
    for tire in TIRES:
        fz = keep[:, KEEP_NAMES.index(f"fz{tire}_lbf")]
        np.testing.assert_allclose(outputs[f"normal_force_{tire}_lbf"], -fz, rtol=0, atol=1e-10)


def test_free_rigid_body_conserves_energy_and_momentum_and_flips():
    params = {**DEFAULTS, "gravity_ips2": 0.0, "initial_height_in": 1e4,
              "motor_stall_torque_in_lbf": 0.0, "initial_wy_rad_per_s": 2.0,
              "initial_wx_rad_per_s": 0.01}
    states, outputs = rp.rollout(params, COAST, 1.0, dt_s=0.001, n_steps=10_000, integrator="rk4")
    sample = states[::50]
    energy = np.array([rp.kinetic_energy(y, params) + rp.potential_energy(y, params) for y in sample])
    momentum = np.array([rp.angular_momentum_global(y, params) for y in sample])
    assert np.abs(energy / energy[0] - 1).max() <= 1e-6
    assert np.abs(momentum - momentum[0]).max() <= 1e-6 * np.linalg.norm(momentum[0])
    assert np.abs(np.linalg.norm(states[:, 3:7], axis=1) - 1).max() <= 1e-12
    assert states[:, 13].min() < 0 < states[0, 13]  # the intermediate-axis spin flips
    assert outputs["contact_LF"].max() == 0.0


def _compare_attitudes(plan, peak, seconds):
    n = int(round(seconds / 0.001))
    quat, out_q = rp.rollout(DEFAULTS, plan, peak, n_steps=n, attitude="quaternion")
    euler, _ = rp.rollout(DEFAULTS, plan, peak, n_steps=n, attitude="euler_angles")
    others_q = np.concatenate([quat[:, :3], quat[:, 7:]], axis=1)
    others_e = np.concatenate([euler[:, :3], euler[:, 6:]], axis=1)
    A_q = np.array([rp.quaternion_matrix(y[3:7]) for y in quat])
    A_e = np.array([rp.euler_matrix(y[3:6]) for y in euler])
    return others_q, others_e, A_q, A_e, out_q, euler


@pytest.mark.parametrize("plan, peak, seconds", [(plan_named("jturn"), 0.5, 3.0),
                                                 (QUICK_JTURN, 1.0, 2.0)])
def test_quaternion_and_euler_angles_agree(plan, peak, seconds):
    # Both integrate the same equations; only the attitude's coordinates differ, so they
    # part by RK4's truncation error of the attitude kinematics alone, ~T w^5 dt^4
    # (w <~ 2 rad/s here: ~1e-10), far below the step's error in the contact dynamics
    # they share (~1e-3 in/s by step halving).
    others_q, others_e, A_q, A_e, out_q, euler = _compare_attitudes(plan, peak, seconds)
    scale = np.maximum(np.abs(others_e).max(axis=0), 1.0)
    np.testing.assert_array_less(np.abs(others_q - others_e).max(axis=0), 1e-8 * scale)
    assert np.abs(A_q - A_e).max() < 1e-9
    np.testing.assert_allclose(out_q["roll_rad"], euler[:-1, 3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(out_q["pitch_rad"], euler[:-1, 4], rtol=0, atol=1e-9)


def _energy_rate(params, attitude, roll_deg, pitch_deg, sink_in, rng):
    """d(KE + PE)/dt and dKE/dt at a random motion of a posture, by central differences
    along the state derivative."""
    posed = {**params, "initial_roll_deg": roll_deg, "initial_pitch_deg": pitch_deg,
             "initial_height_in": -sink_in}
    y = rp.initial_state(posed, attitude)
    y[-8:] = rng.normal(size=8) * np.array([5, 5, 5, 0.5, 0.5, 0.5, 3, 3])
    yd, _, _ = rp.derivative(0.0, y, posed, [0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 1.0, attitude=attitude)
    eps = 1e-6

    def rate(f):
        return (f(y + eps * yd) - f(y - eps * yd)) / (2 * eps)

    kinetic = rate(lambda z: rp.kinetic_energy(z, posed, attitude))
    total = rate(lambda z: rp.kinetic_energy(z, posed, attitude) + rp.potential_energy(z, posed, attitude))
    return total, kinetic


POSTURES = ((25, 3, 1.0), (70, -5, 2.5), (10, 2, 2.6), (85, 0, 4.0), (180, 4, 11.3), (150, 0, 9.5))
"""(roll deg, pitch deg, sink in below the upright ride height): on one side's tires with a hull
corner, on the rim stop, near the side's tire shoulders (not flat on them: a disc's
E = R s + r |c| has no derivative there), on the roof and on a roof edge (hull only)."""


@pytest.mark.parametrize("attitude", rp.ATTITUDES)
@pytest.mark.parametrize("shape, slope_deg, rim_stop", [
    (0, 0.0, 0), (0, 5.0, 1), (1, 0.0, 0), (1, 5.0, 0), (2, 0.0, 0), (2, 5.0, 0)])
def test_springs_are_the_gradient_of_potential_energy(attitude, shape, slope_deg, rim_stop):
    params = {**DEFAULTS, **CONSERVATIVE, "option_tire_shape": float(shape),
              "ground_slope_deg": slope_deg, "option_rim_stop": float(rim_stop)}
    rng = np.random.default_rng(shape)
    for roll, pitch, sink in POSTURES:
        total, kinetic = _energy_rate(params, attitude, roll, pitch, sink, rng)
        assert abs(total) < 1e-7 * (abs(kinetic) + 1e5), (roll, pitch, sink, total, kinetic)


@pytest.mark.parametrize("shape", [1, 2])
def test_rim_stop_on_a_leaning_tire_is_conservative(shape):
    # the rim is the tire's shape scaled about the hub and its force acts at its own
    # contact point (docs/physical.md), so k_s (delta - delta_s)^2 / 2 is its energy even
    # when E changes with the lean; with the force at the tire's contact point instead,
    # this posture's energy rate is 0.2-75 % of the kinetic energy's.
    params = {**DEFAULTS, **CONSERVATIVE, "option_tire_shape": float(shape), "option_rim_stop": 1.0}
    total, kinetic = _energy_rate(params, "quaternion", 10, 2, 2.6, np.random.default_rng(1))
    assert abs(total) < 1e-7 * (abs(kinetic) + 1e5), (total, kinetic)


def test_level_ride_wobble_conserves_energy_to_fourth_order():
    params = {**DEFAULTS, **CONSERVATIVE, "initial_wx_rad_per_s": 0.5}
    drift = []
    for dt in (0.002, 0.001):
        states, _ = rp.rollout(params, COAST, 1.0, dt_s=dt, n_steps=int(round(0.4 / dt)))
        energy = [rp.kinetic_energy(y, params) + rp.potential_energy(y, params) for y in states[::10]]
        drift.append(np.abs(np.array(energy) - energy[0]).max() / rp.kinetic_energy(states[0], params))
    assert drift[1] < 1e-7
    assert drift[0] / drift[1] > 10  # about 2^4


def test_reported_pitch_goes_on_past_90_degrees():
    params = {**DEFAULTS, "gravity_ips2": 0.0, "initial_height_in": 1e4, "initial_wy_rad_per_s": 2.0}
    _, outputs = rp.rollout(params, COAST, 1.0, dt_s=0.01, n_steps=300)
    t = np.arange(300) * 0.01
    # the rollout's first output reports branch 1 from (0, 0); a pure pitch spin at 2 rad/s
    np.testing.assert_allclose(outputs["pitch_rad"], 2 * t, atol=1e-9)
    np.testing.assert_allclose(outputs["roll_rad"], 0.0, atol=1e-9)


def test_reported_angles_pick_the_nearer_branch():
    A = rp.euler_matrix([0.3, np.pi - 0.2, 0.0])  # pitch past 90 deg
    assert rp.reported_angles(A, (0.0, 0.0)) == pytest.approx((0.3 + np.pi - 2 * np.pi, 0.2))
    assert rp.reported_angles(A, (0.3, 2.9)) == pytest.approx((0.3, np.pi - 0.2))
    assert rp.reported_angles(A, (0.3 + 2 * np.pi, 2.9 + 4 * np.pi)) == pytest.approx(
        (0.3 + 2 * np.pi, np.pi - 0.2 + 4 * np.pi))


def test_initial_state_and_outputs():
    params = {**DEFAULTS, "initial_roll_deg": 30.0, "initial_pitch_deg": -20.0, "initial_height_in": 2.0,
              "initial_wz_rad_per_s": 0.7}
    yq = rp.initial_state(params)
    ye = rp.initial_state(params, "euler_angles")
    assert yq.shape == (17,) and ye.shape == (16,)
    np.testing.assert_allclose(rp.quaternion_matrix(yq[3:7]), rp.euler_matrix(ye[3:6]), atol=1e-15)
    sink = DEFAULTS["chassis_mass_lbm"] / (6 * DEFAULTS["tire_stiffness_lbf_per_in"])
    assert yq[2] == pytest.approx(-DEFAULTS["tire_radius_in"] + sink + DEFAULTS["cg_z_in"] - 2.0)
    np.testing.assert_array_equal(yq[9:12], 0.0)
    assert yq[14] == 0.7
    _, outputs, angles = rp.derivative(0.0, yq, params, *plan_named("jturn").as_arrays(), 0.9)
    assert set(outputs) == set(OUTPUT_FIELDS)
    assert angles == pytest.approx((np.radians(30.0), np.radians(-20.0)))


def test_listing_normal_reverses_below_the_ground():
    params = {**DEFAULTS, "option_tire_normal": 0.0, "option_tire_shape": 0.0,
              "option_unilateral_tire": 0.0, "option_rim_stop": 0.0, "option_hull_contact": 0.0}
    veh = rp.vehicle_arrays(params)
    hub = np.array([0.0, -8.0, 1.0])  # 1 in below the ground
    u = np.array([0.0, -1.0, 0.0])
    rho, force, normal, contact, _ = rp.tire_force(hub, np.zeros(3), np.zeros(3), u, veh)
    assert contact and force[2] > 0 and normal < 0  # pushes the hub further down
    np.testing.assert_array_equal(rho, [0.0, 0.0, -1.0])
    ground = rp.vehicle_arrays({**params, "option_tire_normal": 1.0})
    _, force, normal, _, _ = rp.tire_force(hub, np.zeros(3), np.zeros(3), u, ground)
    assert force[2] < 0 and normal == pytest.approx(50.0)  # k (R + 1)


def test_plank_distance_is_the_rounded_box_s():
    # level plane, plank across x at x0 = 10: 4 in wide, 1 in high, edges rounded by 0.25 in
    params = {**DEFAULTS, "terrain_plank1_height_in": 1.0, "terrain_plank1_width_in": 4.0,
              "terrain_plank1_edge_radius_in": 0.25, "terrain_plank1_x_in": 10.0}
    veh = rp.vehicle_arrays(params)
    plank, n_g = veh["planks"][0], veh["n_g"]
    up, ahead = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])
    cases = [((10.0, 5.0, -3.0), 2.0, up),             # above its top
             ((13.0, 0.0, -0.5), 1.0, ahead),          # beside its front face
             ((10.5, 0.0, -0.9), -0.1, up),            # inside, nearest the top
             ((11.75 + 0.6, 0.0, -(0.75 + 0.8)), 0.75, (0.6, 0.0, -0.8))]  # off the rounded edge
    for X, dist, n in cases:
        d, normal = rp.plank_distance(np.array(X), plank, n_g)
        assert d == pytest.approx(dist, abs=1e-12)
        np.testing.assert_allclose(normal, n, atol=1e-12)


def test_initial_state_stands_on_the_plane():
    params = {**DEFAULTS, "ground_slope_deg": 5.0, "terrain_cross_slope_deg": -10.0, "initial_height_in": 1.5}
    y = rp.initial_state(params)
    veh = rp.vehicle_arrays(params)
    A = rp.quaternion_matrix(y[3:7])
    n_g = veh["n_g"]
    np.testing.assert_allclose(A[:, 2], -n_g, atol=1e-15)  # body z along -n
    assert A[1, 0] == pytest.approx(0.0, abs=1e-15)  # yaw 0
    sink = veh["m"] * -n_g[2] / (6 * veh["k"])
    for arm in veh["sH"] - veh["sG"]:  # every hub R - sink + h0 above the plane
        assert (y[:3] + A @ arm) @ n_g == pytest.approx(veh["R"] - sink + 1.5, abs=1e-12)


# ---- the kernel against the reference on the terrain and the torque drive --------------------

def _cut(plan, seconds):
    """The plan up to ``seconds`` (a last breakpoint there, interpolated)."""
    times, left, right = plan.as_arrays()
    keep = times < seconds
    return Plan(f"{plan.name}_{seconds:g}s", (*times[keep], seconds),
                (*left[keep], float(np.interp(seconds, times, left))),
                (*right[keep], float(np.interp(seconds, times, right))))


def scaled_difference(a, b):
    """max over the rows of |a - b| / max(max |b|, 1), per column, and its maximum (as
    tests/test_physical.py: states that are zero by symmetry carry rounding noise that no
    relative measure of their own can judge)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return (np.abs(a - b).max(axis=0) / np.maximum(np.abs(b).max(axis=0), 1.0)).max()


LOADS = [f"normal_force_{tire}_lbf" for tire in TIRES]
STILL = Plan("still", (0.0, 1.5), (0.0, 0.0), (0.0, 0.0), "no throttle")
TORQUE_PLAN = Plan("torque_ramp", (0.0, 1.0, 2.0), (0.0, 11.0, 11.0), (0.0, 11.0, 7.0),
                   "motor torques, in*lbf: both up to 11 over 1 s, the right eased to 7 by 2 s")
PLANK = {"terrain_plank1_height_in": 1.0, "terrain_plank1_width_in": 4.0,
         "terrain_plank1_edge_radius_in": 0.25, "terrain_plank1_x_in": 40.0}
OBLIQUE_PLANK = {"terrain_plank1_height_in": 2.0, "terrain_plank1_width_in": 4.0,
                 "terrain_plank1_edge_radius_in": 0.5, "terrain_plank1_x_in": 40.0,
                 "terrain_plank1_angle_deg": 6.0, "terrain_friction_scale": 0.8}
TERRAIN_CASES = {
    # name: (plan, peak, overrides, marks); 1.5-2 s of rk4 at 1 ms, the kernel's default
    "J-turn on a 15 deg cross-slope": (_cut(QUICK_JTURN, 2.0), 1.0, {"terrain_cross_slope_deg": 15.0}, ()),
    "at rest on grade 5, cross-slope -10": (STILL, 1.0, {"ground_slope_deg": 5.0,
                                                         "terrain_cross_slope_deg": -10.0}, ()),
    "tilt table at 5 deg/s": (Plan("still", (0.0, 3.0), (0.0, 0.0), (0.0, 0.0)), 1.0,
                              {"terrain_tilt_rate_deg_per_s": 5.0}, ()),
    "hull sliding on a tilt table": (STILL, 1.0, {"terrain_tilt_rate_deg_per_s": 10.0, "initial_roll_deg": 175.0,
                                                  "initial_height_in": 1.0, "terrain_friction_scale": 0.7}, ()),
    "over a straight plank": (_cut(plan_named("straight"), 2.0), 0.8, PLANK, ()),
    "over an oblique plank": (_cut(plan_named("straight"), 2.0), 0.8, OBLIQUE_PLANK, ()),
    "torque drive": (TORQUE_PLAN, 1.0, {"drive": "torque"}, ()),
    "hull dropped onto a plank": (STILL, 1.0, {"initial_roll_deg": 175.0, "initial_height_in": 2.0,
                                               "terrain_plank1_height_in": 2.0, "terrain_plank1_width_in": 6.0,
                                               "terrain_plank1_x_in": 3.0}, ()),
}


def _kernel_and_reference(plan, peak, overrides, model="physical", method="rk4"):
    run = Rollout(plan, peak, overrides, model=model, integrator=method)
    frame = trajectory(run, every=1)
    attitude = "quaternion" if model == "physical" else "euler_angles"
    states, outputs = rp.rollout(vehicle_parameters(overrides, model=model), run.plan, peak,
                                 integrator=method, attitude=attitude)
    kernel = frame[list(variant(model).state_names)].to_numpy()
    n = len(kernel)
    loads = np.column_stack([outputs[name] for name in LOADS])[: n - 1]
    angles = np.column_stack([outputs["roll_rad"], outputs["pitch_rad"]])[: n - 1]
    return {"states": scaled_difference(kernel, states[:n]),
            "loads": scaled_difference(frame[LOADS].to_numpy()[:-1], loads),
            "angles": scaled_difference(frame[["reported_roll_rad", "reported_pitch_rad"]].to_numpy()[:-1],
                                        angles)}


@pytest.mark.parametrize("case", [pytest.param(name, marks=case[3]) for name, case in TERRAIN_CASES.items()])
def test_kernel_agrees_with_the_reference_on_the_terrain(case):
    """The two implement docs/physical.md apart and differ by rounding: measured at most
    6e-13 of a state's scale and 1.3e-12 of a load's (the J-turn on the cross-slope), the
    others below 4e-14."""
    plan, peak, overrides, _ = TERRAIN_CASES[case]
    differences = _kernel_and_reference(plan, peak, overrides)
    assert max(differences.values()) <= 1e-9, differences


@pytest.mark.xfail(strict=True, reason="kernel reports roll -pi at an exact half-turn tie, the spec's "
                   "round(x) = floor(x + 1/2) gives k = 0 and roll +pi (roll 180 deg, from (0, 0))")
def test_kernel_reports_the_spec_s_branch_at_an_exact_tie():
    plan = Plan("still", (0.0, 0.01), (0.0, 0.0), (0.0, 0.0))
    differences = _kernel_and_reference(plan, 1.0, {"initial_roll_deg": 180.0, "initial_height_in": 30.0})
    assert max(differences.values()) <= 1e-9, differences
