"""The `physical` variants (docs/physical.md): the listing with its options off, each option
below lift-off, a free rigid body, drops, a rollover to rest, bottoming, bad input, and the
kernel against its NumPy reference (kernels/reference_physical.py, written apart from it).

States are compared as |difference| / max(max |state|, 1) over the run: in, rad, in/s,
rad/s and the unit quaternion all have natural scales near 1, and states that are zero
by symmetry (a straight run's yaw rate) carry rounding noise of 1e-18 that no relative
measure of their own can judge.
"""

import math

import numpy as np
import pytest

from kernels import reference_physical as rp
from kernels.layout import TIRES
from kernels.models import variant
from sweeper import Rollout, simulate, trajectory
from sweeper.model.maneuvers import Plan, plan_named, with_settle
from sweeper.model.vehicle import vehicle_parameters

OPTIONS = ("option_tire_normal", "option_unilateral_tire", "option_rim_stop", "option_tire_shape",
           "option_rolling_direction", "option_gyroscopic", "option_hull_contact")
OFF = dict.fromkeys(OPTIONS, 0.0)
LOADS = [f"normal_force_{tire}_lbf" for tire in TIRES]
STILL = Plan("still", (0.0, 6.0), (0.0, 0.0), (0.0, 0.0), "no throttle")
MASS_LBM = 60.0


def scaled_difference(a, b):
    """max over the rows of |a - b| / max(max |b|, 1), per column, and its maximum."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    per_column = np.abs(a - b).max(axis=0) / np.maximum(np.abs(b).max(axis=0), 1.0)
    return per_column.max()


def states_of(frame, model):
    return frame[list(variant(model).state_names)].to_numpy()


# ---- the listing, with every option off ------------------------------------------------

@pytest.mark.parametrize("maneuver, peak, status", [("jturn", 0.9, "lifted"), ("lane_change", 0.86, "finished")])
def test_every_option_off_is_the_listing(maneuver, peak, status):
    """physical_euler_angles with every option at its listing choice (0) is `thesis`: the
    same equations, in another order (measured: 5e-13 of each state's scale)."""
    thesis = Rollout(maneuver, peak)
    listing = Rollout(maneuver, peak, OFF, model="physical_euler_angles", integrator="euler")
    a, b = trajectory(listing, every=1), trajectory(thesis, every=1)
    assert scaled_difference(states_of(a, "physical_euler_angles"), states_of(b, "thesis")) <= 1e-6
    summaries = simulate([listing, thesis])
    lift_columns = ["first_liftoff_time_s", *(f"liftoff_time_{tire}_s" for tire in TIRES)]
    assert summaries["status"].iloc[0] == summaries["status"].iloc[1] == status
    np.testing.assert_array_equal(summaries[lift_columns].iloc[0], summaries[lift_columns].iloc[1])


# ---- each option alone, below lift-off --------------------------------------------------

def _option_alone(name, choice=1.0):
    return "physical_euler_angles", {**OFF, name: choice}


BELOW_LIFTOFF = ((10.0, 0.8), (20.0, 0.7))
"""(tire stiffness lbf/in, J-turn peak): the thesis vehicle does not lift a tire (a
peak of 0.8 lifts one at k = 20)."""

SAME_EQUATIONS = (1e-9, 1e-9, 1e-9)
"""(path in, roll deg, load lbf) bounds of an option that changes nothing below lift-off
(measured: 1e-13)."""

OPTION_BOUNDS = {
    # these act only past lift-off or bottoming: a hub below the ground (the normal), a
    # pulling damper (min thesis load +0.50 lbf at k = 20, +1.46 at k = 10), a deflection
    # beyond 3 in (max load 19.5 lbf: 1.95 in), a hull corner at the ground
    "option_tire_normal": SAME_EQUATIONS,
    "option_unilateral_tire": SAME_EQUATIONS,
    "option_rim_stop": SAME_EQUATIONS,
    "option_hull_contact": SAME_EQUATIONS,
    # the torus's contact point moves inboard by (R - w/2) sin(roll) = 0.2 in at the 4 deg
    # roll: the track narrows by 2.5 %, and the ~9 lbf load transfer grows by about 0.25
    # lbf; its extent below the hub shrinks by (R - w/2)(1 - cos roll) = 0.007 in, 0.07 lbf
    # of load. Measured: 0.65 / 0.35 lbf, 0.24 / 0.09 deg, path 1.6 / 0.9 in
    "torus": (3.0, 0.5, 1.3),
    # the disc's contact point jumps to its tread's edge (w/2 = 1 in) once it leans: the
    # track changes by 1 in per side, 12 % of the 16 in track. Measured: 2.8 / 4.9 lbf,
    # 1.5 / 0.9 deg, path 7.7 / 10.2 in
    "disc": (20.0, 3.0, 10.0),
    # the wheels' spin momentum turned by the yaw rate: 2 J_s thd r / g_c = 2 x 72 x 37 x
    # 2.1 / 386 = 28 in*lbf about the roll axis, 1.8 lbf across the 16 in track, 0.6 per
    # tire. Measured: 0.47 / 0.47 lbf, 0.18 / 0.12 deg, path 1.9 / 1.7 in
    "option_gyroscopic": (4.0, 0.4, 1.0),
    # the listing rolls the tire along -(w x rho) of the wheels' whole angular velocity:
    # the chassis's roll rate tilts that direction off the tread by w_x / thd (~0.01 at
    # speed, more while the wheels spin up), turning a part of the ~8 lbf traction across
    # the tire. Measured: 0.08 / 0.54 lbf, 0.04 / 0.10 deg, path 0.12 / 0.10 in
    "option_rolling_direction": (0.5, 0.3, 1.2),
}
"""(path in, roll deg, load lbf): the largest difference from `thesis` over the run with
the option on alone, and why it is that size."""


def _differences(model, options, k, peak, integrator="euler"):
    base = trajectory(Rollout("jturn", peak, {"tire_stiffness_lbf_per_in": k}), every=1)
    run = Rollout("jturn", peak, {**options, "tire_stiffness_lbf_per_in": k}, model=model,
                  integrator=integrator)
    other = trajectory(run, every=1)
    assert simulate([run])["status"].iloc[0] == "finished"
    path = np.hypot(other.x_in - base.x_in, other.y_in - base.y_in).max()
    roll = math.degrees(np.abs(other.reported_roll_rad - base.reported_roll_rad).max())
    load = np.abs(other[LOADS].to_numpy() - base[LOADS].to_numpy()).max()
    return path, roll, load


@pytest.mark.parametrize("k, peak", BELOW_LIFTOFF)
@pytest.mark.parametrize("option", list(OPTION_BOUNDS))
def test_each_option_alone_below_liftoff(option, k, peak):
    if option == "torus":
        model, options = _option_alone("option_tire_shape", 1.0)
    elif option == "disc":
        model, options = _option_alone("option_tire_shape", 2.0)
    else:
        model, options = _option_alone(option)
    differences = _differences(model, options, k, peak)
    assert all(d <= bound for d, bound in zip(differences, OPTION_BOUNDS[option])), differences


@pytest.mark.parametrize("k, peak", BELOW_LIFTOFF)
def test_quaternion_attitude_alone_changes_less_than_the_step_error(k, peak):
    """The quaternion and the Euler angles are the same rotation; with Euler steps they
    differ by a coordinate-dependent part of the step's own error, so the difference
    must stay well below that error: `thesis` at 1 ms against 0.25 ms (measured: the
    attitude's 1.7e-3 in of path and 2e-3 lbf against the step's 0.3 in and 0.2 lbf)."""
    attitude = _differences("physical", OFF, k, peak)
    coarse = trajectory(Rollout("jturn", peak, {"tire_stiffness_lbf_per_in": k}), every=4)
    fine = trajectory(Rollout("jturn", peak, {"tire_stiffness_lbf_per_in": k}), dt_s=0.00025, every=16)
    n = min(len(coarse), len(fine))
    step_path = np.hypot(coarse.x_in[:n] - fine.x_in[:n].to_numpy(), coarse.y_in[:n] - fine.y_in[:n].to_numpy()).max()
    step_load = np.abs(coarse[LOADS][:n].to_numpy() - fine[LOADS][:n].to_numpy()).max()
    assert attitude[0] < 0.1 * step_path and attitude[2] < 0.1 * step_load, (attitude, step_path, step_load)


def test_every_option_on_below_liftoff():
    """All options together, with the variant's rk4: the torus and the gyroscopic terms
    dominate (bounds as theirs, added)."""
    for k, peak in BELOW_LIFTOFF:
        path, roll, load = _differences("physical", {}, k, peak, integrator="rk4")
        assert path <= 7.0 and roll <= 0.9 and load <= 2.3, (k, path, roll, load)


# ---- a free rigid body ------------------------------------------------------------------

FREE_BODY = dict(gravity_ips2=0.0, initial_height_in=1e4, motor_stall_torque_in_lbf=0.0,
                 initial_wy_rad_per_s=2.0, initial_wx_rad_per_s=0.01)
"""No gravity, far from the ground, no motor torque: a spin of 2 rad/s about the
intermediate principal axis (pitch: 965 < 4601 + 144 < 5220 lbm in^2), slightly
perturbed."""
FREE_PLAN = Plan("coast", (0.0, 10.0), (0.0, 0.0), (0.0, 0.0), "10 s of coasting")


def _invariants(frame, params):
    states = states_of(frame, "physical")
    energy = np.array([rp.kinetic_energy(y, params) for y in states])
    momentum = np.array([rp.angular_momentum_global(y, params) for y in states])
    return energy, momentum, np.linalg.norm(states[:, 3:7], axis=1)


def test_free_rigid_body_conserves_energy_and_momentum_and_flips():
    params = vehicle_parameters(FREE_BODY, model="physical")
    frame = trajectory(Rollout(FREE_PLAN, 1.0, FREE_BODY, model="physical"), every=10)
    energy, momentum, q_norm = _invariants(frame, params)
    assert np.abs(energy / energy[0] - 1).max() <= 1e-6
    assert np.linalg.norm(momentum - momentum[0], axis=1).max() <= 1e-6 * np.linalg.norm(momentum[0])
    assert np.abs(q_norm - 1).max() <= 1e-12
    # Dzhanibekov: the spin about the intermediate axis turns over (wy changes sign)
    assert frame.wy_rad_per_s.min() < -0.5 * 2.0


@pytest.mark.parametrize("method", ["euler", "semi_implicit_euler"])
def test_first_order_integrators_gain_energy_on_the_free_body(method):
    """Why `rk4` is the variant's default: explicit Euler's error on w x Jw adds energy
    (+0.32 % in 10 s at 1 ms); semi-implicit Euler is the same here, as the rates of the
    velocities do not depend on the positions."""
    params = vehicle_parameters(FREE_BODY, model="physical")
    frame = trajectory(Rollout(FREE_PLAN, 1.0, FREE_BODY, model="physical", integrator=method), every=10)
    energy, _, q_norm = _invariants(frame, params)
    assert (energy / energy[0] - 1).max() > 1e-3
    # each step's (1 + (w dt / 2)^2) growth of |q| is projected away
    assert np.abs(q_norm - 1).max() <= 1e-12
    assert variant("physical").default_integrator == "rk4"


# ---- drops --------------------------------------------------------------------------------

def test_dropped_upright_settles_to_a_sixth_of_the_weight_per_tire():
    frame = trajectory(Rollout(STILL, 1.0, {"initial_height_in": 1.0}, model="physical"), every=100)
    assert frame[LOADS].iloc[0].max() == 0.0  # it starts in the air
    np.testing.assert_allclose(frame[LOADS].iloc[-1], MASS_LBM / 6, atol=1e-3)


def _total_energy(frame, params, model="physical"):
    states = states_of(frame, model)
    return np.array([rp.kinetic_energy(y, params) + rp.potential_energy(y, params) for y in states])


def test_dropped_upside_down_rests_on_its_hull_and_loses_energy():
    """Penetration at rest: the weight on the roof's 4 corners, m / (4 k_h) = 0.015 in;
    bound 0.02 in. Energy (kinetic + gravity + springs) may rise only by the integrator's
    error, 1e-9 of the drop's energy per step (measured: no rise above 1e-12)."""
    overrides = {"initial_roll_deg": 180.0}
    params = vehicle_parameters(overrides, model="physical")
    frame = trajectory(Rollout(STILL, 1.0, overrides, model="physical"), every=1)
    energy = _total_energy(frame, params)
    drop = energy[0] - energy[-1]
    assert drop > 0
    assert np.diff(energy).max() <= 1e-9 * drop
    final = states_of(frame, "physical")[-1]
    A = rp.quaternion_matrix(final[3:7])
    veh = rp.vehicle_arrays(params)
    top_corners = [A @ (s - veh["sG"]) + final[0:3] for s in veh["s_hull"] if s[2] == params["hull_top_z_in"]]
    depth = [corner[2] for corner in top_corners]  # z down: below the ground is positive
    assert 0 < min(depth) and max(depth) <= 0.02
    assert abs(final[-5:]).max() < 1e-6  # at rest


# ---- a forced rollover --------------------------------------------------------------------

def _lowest_feature_depth(y, params):
    """How far below G the lowest point of the rigid vehicle lies along the ground normal
    (in): the hull's corners and every tire's undeformed lowest point."""
    veh = rp.vehicle_arrays(params)
    A = rp.quaternion_matrix(y[3:7])
    n_g = veh["n_g"]
    depths = [-(A @ (s - veh["sG"])) @ n_g for s in veh["s_hull"]]
    for j, tire in enumerate(TIRES):
        side = 0 if tire.startswith("L") else 1
        o, _ = rp.tire_shape(A @ veh["u_bar"][side], -n_g, veh)
        depths.append(-(A @ (veh["sH"][j] - veh["sG"]) + o) @ n_g)
    return max(depths)


def test_forced_rollover_comes_to_rest_on_its_roof():
    """A J-turn at 1.6 (800 rpm) overturns the default vehicle; it rolls onto its roof and
    stops there: |roll| near 180 deg, and G as high above the ground as the hull's top
    lies above G, less the corners' penetration (bound 0.5 in; at rest 0.015 in)."""
    run = Rollout(with_settle(plan_named("jturn"), 2.0), 1.6, model="physical")  # 2 s to settle
    frame = trajectory(run, every=10)
    summary = simulate([run]).iloc[0]
    assert summary.status == "overturned"
    # the events say so: it tipped up (a side's three tires off at once), overturned, and
    # came to rest on its roof before the plan's end
    assert summary.tipup_time_s < summary.overturn_time_s < summary.rest_time_s < frame.t_s.iloc[-1]
    assert summary.rest_position == "roof"
    final = states_of(frame, "physical")[-1]
    params = vehicle_parameters({}, model="physical")
    height_of_g = -final[2]
    assert abs(abs(math.degrees(frame.reported_roll_rad.iloc[-1])) - 180.0) < 10.0
    assert abs(height_of_g - _lowest_feature_depth(final, params)) <= 0.5
    # at rest: G slower than 0.1 in/s (it creeps under the regularized friction, 0.009
    # in/s at the end), the chassis turning slower than 0.01 rad/s
    assert abs(final[-8:-5]).max() < 0.1 and abs(final[-5:-2]).max() < 0.01


# ---- bottoming ----------------------------------------------------------------------------

def _min_hub_clearance(frame, params):
    veh = rp.vehicle_arrays(params)
    clearance = np.inf
    for y in states_of(frame, "physical"):
        A = rp.quaternion_matrix(y[3:7])
        for j in range(6):
            clearance = min(clearance, float((y[0:3] + A @ (veh["sH"][j] - veh["sG"])) @ veh["n_g"]))
    return clearance


@pytest.mark.parametrize("shape", ["sphere", "torus", "disc"])
@pytest.mark.parametrize("roll_deg", [0.0, 25.0])
def test_a_tire_pressed_past_its_rim_stop_keeps_its_hub_above_the_ground(shape, roll_deg):
    """A 30 in drop onto the k = 10 tires: 1800 in*lbf the tires' springs alone would take
    7.7 in of deflection to store, beyond their 4 in radius; the rim stop takes it."""
    overrides = {"initial_height_in": 30.0, "initial_roll_deg": roll_deg, "option_tire_shape": shape}
    plan = Plan("drop", (0.0, 1.5), (0.0, 0.0), (0.0, 0.0))
    params = vehicle_parameters(overrides, model="physical")
    assert _min_hub_clearance(trajectory(Rollout(plan, 1.0, overrides, model="physical"), every=1),
                              params) > 0.0
    if roll_deg == 0.0:  # without the stop the same drop puts the hubs through the ground
        no_stop = {**overrides, "option_rim_stop": "off", "option_hull_contact": "off"}
        assert _min_hub_clearance(trajectory(Rollout(plan, 1.0, no_stop, model="physical"), every=1),
                                  params) < 0.0


# ---- reported angles ----------------------------------------------------------------------

def test_reported_pitch_is_continuous_through_90_degrees():
    """A backflip (G near the aft axle, full throttle): the reported pitch goes past 90 deg
    to the roof at 180 without a jump, and the pitch-over is an event."""
    run = Rollout("straight", 1.2, {"cg_x_in": -19.5}, model="physical")
    frame = trajectory(run, every=1)
    pitch = np.degrees(frame.reported_pitch_rad.to_numpy())
    assert np.abs(pitch).max() > 170.0
    assert np.abs(np.diff(pitch)).max() < 2.0  # per 1 ms step
    assert simulate([run])["status"].iloc[0] == "pitched_over"


# ---- bad input ------------------------------------------------------------------------------

@pytest.mark.parametrize("overrides, field", [
    ({"hull_front_x_in": -30.0}, "hull_front_x_in"),
    ({"hull_top_z_in": 2.0}, "hull_bottom_z_in"),
    ({"rim_stop_deflection_in": 4.5}, "rim_stop_deflection_in"),
    ({"rim_stop_stiffness_lbf_per_in": -5.0}, "rim_stop_stiffness_lbf_per_in"),
    ({"hull_stiffness_lbf_per_in": -1.0}, "hull_stiffness_lbf_per_in"),
    ({"option_tire_shape": "donut"}, "option_tire_shape"),
    ({"option_hull": 1.0}, "option_hull"),
    ({"option_gyroscopic": 0.5}, "option_gyroscopic"),
    ({"cg_height_above_axle_in": 20.0}, "cg_z_in"),
])
def test_bad_physical_input_is_refused_naming_the_field(overrides, field):
    with pytest.raises(ValueError, match=field) as error:
        simulate([Rollout("jturn", 0.5, overrides, model="physical")])
    assert "\n" not in str(error.value)


# ---- the kernel against its NumPy reference -------------------------------------------------

REFERENCE_CASES = {
    "overturn onto the roof (hull contact)": ("jturn", 1.6, {}, "physical", "rk4"),
    "k = 40 J-turn": ("jturn", 1.0, {"tire_stiffness_lbf_per_in": 40.0}, "physical", "rk4"),
    "wheelie": ("straight", 1.6, {"cg_x_in": -18.0}, "physical", "rk4"),
    "backflip through 90 deg pitch": ("straight", 1.2, {"cg_x_in": -19.5}, "physical", "rk4"),
    "disc lane change, semi-implicit Euler": ("lane_change", 1.2, {"option_tire_shape": "disc"},
                                              "physical", "semi_implicit_euler"),
    "upside-down drop": (STILL, 1.0, {"initial_roll_deg": 150.0, "initial_height_in": 2.0}, "physical", "rk4"),
    "Euler angles, every option on": ("jturn", 0.9, {}, "physical_euler_angles", "euler"),
}


@pytest.mark.parametrize("case", list(REFERENCE_CASES))
def test_kernel_agrees_with_the_reference(case):
    """The two implement docs/physical.md apart; they differ by rounding (measured: at
    most 1.1e-11 of a state's scale, over the rollover onto the roof, whose impacts
    amplify rounding most)."""
    maneuver, peak, overrides, model, method = REFERENCE_CASES[case]
    run = Rollout(maneuver, peak, overrides, model=model, integrator=method)
    frame = trajectory(run, every=1)
    attitude = "quaternion" if model == "physical" else "euler_angles"
    states, outputs = rp.rollout(vehicle_parameters(overrides, model=model), run.plan, peak,
                                 integrator=method, attitude=attitude)
    kernel = states_of(frame, model)
    assert scaled_difference(kernel, states[: len(kernel)]) <= 1e-9
    loads = np.column_stack([outputs[name] for name in LOADS])
    assert scaled_difference(frame[LOADS].to_numpy()[:-1], loads[: len(kernel) - 1]) <= 1e-9
    angles = np.column_stack([outputs["roll_rad"], outputs["pitch_rad"]])
    reported = frame[["reported_roll_rad", "reported_pitch_rad"]].to_numpy()[:-1]
    assert scaled_difference(reported, angles[: len(kernel) - 1]) <= 1e-9


# ---- the two attitudes' compiled code, cached by separate processes -------------------------

_RUN_ONE = """
import json, sys
from sweeper import Rollout, simulate
runs = {"physical": Rollout("jturn", 0.8, model="physical", integrator="euler"),
        "physical_euler_angles": Rollout("jturn", 0.8, model="physical_euler_angles", integrator="euler")}
out = {}
for name in sys.argv[1:]:
    s = simulate([runs[name]]).iloc[0]
    out[name] = [s.status, float(s.max_abs_roll_deg), float(s.final_x_in)]
print(json.dumps(out))
"""


def test_each_attitude_runs_its_own_code_when_both_come_from_the_cache(tmp_path):
    """The two attitudes are copies of the same functions. Each copy compiled in its own
    process and cached, then both loaded into one process, must still be itself: with one
    name for both copies, the second loaded called the first's code (the Euler-angle run
    overturned, the quaternion run diverged)."""
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}

    def run(*names):
        done = subprocess.run([sys.executable, "-c", _RUN_ONE, *names], env=env, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        return json.loads(done.stdout.strip().splitlines()[-1])

    alone = {**run("physical"), **run("physical_euler_angles")}  # each compiled and cached apart
    assert run("physical", "physical_euler_angles") == alone
    assert run("physical_euler_angles", "physical") == alone


# ---- a row does not depend on the vehicles beside it ------------------------------------

def test_a_listing_rollout_refilled_into_a_block_of_tread_ones_is_the_one_run_alone():
    """A block decides from its lanes' parameters, at each lane's start, which of the
    listing's choices its derivative computes; a listing-rolling vehicle that enters a
    block of tread-rolling ones when a lane refills (after their early exits) must get
    the row it gets alone, so the block's choices follow the refill."""
    tread = [Rollout("jturn", 1.1, {}, "liftoff", model="physical", integrator="euler")] * 38
    listing = Rollout("lane_change", 1.0, {"option_rolling_direction": 0.0}, model="physical",
                      integrator="euler")
    batch = simulate(tread + [listing, listing], n_threads=1)  # two chunks of 20: lanes refill
    alone = simulate([listing])
    numbers = alone.select_dtypes("number").columns
    np.testing.assert_array_equal(batch[numbers].to_numpy()[38], alone[numbers].to_numpy()[0])
    np.testing.assert_array_equal(batch[numbers].to_numpy()[39], alone[numbers].to_numpy()[0])
    assert (batch.status.iloc[:38] == "lifted").all()


@pytest.mark.parametrize("listing_option", ["option_rolling_direction", "option_tire_normal"])
def test_a_rollout_is_the_same_beside_one_that_takes_a_listing_choice(listing_option):
    """Blocks where some lane takes the listing's rolling direction or its vertical normal
    compute them and choose per lane, and blocks where none does skip them; a vehicle
    taking neither must get the same bits in both (and so whatever the batch it is in)."""
    tread = Rollout("jturn", 1.05, model="physical", integrator="euler")
    listing = Rollout("lane_change", 0.9, {listing_option: 0.0}, model="physical", integrator="euler")
    alone = simulate([tread])
    beside = simulate([tread, listing])
    numbers = alone.select_dtypes("number").columns
    assert len(numbers) > 40
    np.testing.assert_array_equal(beside[numbers].to_numpy()[0], alone[numbers].to_numpy()[0])
    assert alone.status.iloc[0] != "finished"  # it lifts, so its tires' rolling speeds matter
