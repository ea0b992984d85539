"""Terrain of the `physical` variants (docs/physical.md, "Ground: the terrain"): tilted
planes, a tilt table, a step climb, planks, torque drive, and bad input.

Every bound is stated with the reason for its size. Units: in, lbm, lbf, s, deg.
"""

import hashlib
import math

import numpy as np
import pytest
from numba import njit

from kernels.layout import LANES, TIRES
from kernels.models import variant
from kernels.models.physical.layout import (
    CORNER_ROWS,
    CORNERS,
    CORNERS_STRIDE,
    GRID_START,
    HEIGHTFIELD,
    HEIGHTFIELD_CELL,
    SIDE_ROWS,
)
from kernels.models.physical.terrain import _NODE_BIAS, heightfield_corners
from kernels.models.physical.tire import plank_tire_contact, shape_coefficients, side_shape, slope_shape, tire_contact
from sweeper import Rollout, pack, simulate, trajectory
from sweeper.analysis.tilt_table import (
    compliant_tipping_angle_deg,
    rigid_tipping_angle_deg,
    simulated_tipping_angle_deg,
    static_stability_factor,
)
from sweeper.model.maneuvers import Plan
from sweeper.model.terrain import Heightfield, Plank, Terrain, parse_terrain, terrain_from_dict
from sweeper.model.vehicle import vehicle_parameters

G_IPS2 = 386.088
MASS_LBM = 60.0
LOADS = [f"normal_force_{tire}_lbf" for tire in TIRES]


def still(seconds):
    return Plan("still", (0.0, seconds), (0.0, 0.0), (0.0, 0.0), "motors off")


# ---- tilted planes -----------------------------------------------------------------------

@pytest.mark.parametrize("grade_deg, cross_deg", [(0, 0), (10, 0), (0, 10), (-20, 0), (0, -20), (30, 0),
                                                  (0, 30), (20, 22)])
def test_normal_loads_on_a_tilted_plane_sum_to_the_normal_weight(grade_deg, cross_deg):
    """At rest (or sliding steadily) on a plane tilted theta, the tires' normal loads sum
    to m cos(theta) lbf. G is lowered to 4 in above the axles so that 30 deg either way
    is below tipping (the thesis's G tips at 26.5 deg across, sideways, and pitches over
    backwards sliding down 30 deg, dynamically). The vehicle starts standing on the plane with every tire sunk by
    its static share, so only the load transfer's small transient is left after 3 s; it
    decays with the damping ratio of the bounce mode (~0.1), and 1e-6 of the weight is
    far above what is left of it (measured: <= 2e-9) and far below any modelling error
    (a tire normal off by 0.1 deg would give 3e-6 at 10 deg)."""
    frame = trajectory(Rollout(still(3.0), 1.0, {"cg_z_in": -4.0}, model="physical",
                               terrain=Terrain("plane", grade_deg, cross_deg)), every=100)
    tan_g, tan_c = math.tan(math.radians(grade_deg)), math.tan(math.radians(cross_deg))
    cos_tilt = 1.0 / math.sqrt(1.0 + tan_g ** 2 + tan_c ** 2)
    total = frame[LOADS].iloc[-1].sum()
    assert abs(total - MASS_LBM * cos_tilt) <= 1e-6 * MASS_LBM, (total, MASS_LBM * cos_tilt)
    assert frame[LOADS].to_numpy().min() > 0  # every tire stays on the ground


@pytest.mark.parametrize("cross_deg", [8.0, 15.0])
def test_below_the_sliding_limit_it_creeps_at_the_friction_laws_speed(cross_deg):
    """The listing's friction is mu N min(|v| / V_l, 1) across the tire: no stiction, so
    below the sliding limit (tan theta < mu) the vehicle creeps down the slope at the
    speed where mu (v / V_l) m cos(theta) = m sin(theta), v = V_l tan(theta) / mu, and
    holds still only as V_l -> 0. mu = 0.8 x 0.5 (friction scale) = 0.4, V_l = 1 in/s:
    0.35 in/s at 8 deg, 0.67 at 15. The creep's own time constant V_l / (mu g) is 6.5 ms,
    but the roll wobble it starts decays slowly (the friction is its only damper across
    the slope: at 3 s G still moves with it by 1e-4 rad/s x 10 in, 2.6e-3 of the creep);
    after 6 s it is gone, and G's along-slope speed is the creep within 1e-5 (measured
    2e-7)."""
    overrides = {"lateral_saturation_speed_ips": 1.0}
    terrain = Terrain("plane", 0.0, cross_deg, friction_scale=0.5)
    frame = trajectory(Rollout(still(6.0), 1.0, overrides, model="physical", terrain=terrain), every=100)
    last = frame.iloc[-1]
    along = math.hypot(last["yd_ips"], last["zd_ips"])
    expected = 1.0 * math.tan(math.radians(cross_deg)) / 0.4
    assert abs(along - expected) <= 1e-5 * expected, (along, expected)
    assert last["yd_ips"] < 0  # downhill: the plane rises toward +y


def test_above_the_sliding_limit_it_slides_at_the_coulomb_acceleration():
    """Above tan(theta) = mu it slides: a = g (sin theta - mu cos theta) down the slope
    once the sliding speed exceeds V_l (1 in/s here, reached in 0.07 s). mu = 0.4
    (atan 0.4 = 21.8 deg), theta = 24 deg: 15.95 in/s^2. The vehicle cannot tip while it
    slides (the friction's tipping ratio mu = 0.4 is below the SSF, 0.62). Measured over
    1-3 s: within 1e-4 (the bound covers the residual roll transient)."""
    overrides = {"lateral_saturation_speed_ips": 1.0}
    terrain = Terrain("plane", 0.0, 24.0, friction_scale=0.5)
    frame = trajectory(Rollout(still(3.0), 1.0, overrides, model="physical", terrain=terrain), every=100)
    theta = math.radians(24.0)
    along = np.hypot(frame["yd_ips"], frame["zd_ips"]).to_numpy()
    t = frame["t_s"].to_numpy()
    i1, i3 = np.searchsorted(t, 1.0), len(t) - 1
    measured = (along[i3] - along[i1]) / (t[i3] - t[i1])
    expected = G_IPS2 * (math.sin(theta) - 0.4 * math.cos(theta))
    assert abs(measured - expected) <= 1e-4 * expected, (measured, expected)


# ---- the tilt table ----------------------------------------------------------------------

@pytest.mark.parametrize("shape", ["sphere", "torus"])
@pytest.mark.parametrize("cg_height_above_axle_in", [8.0, 10.0])
def test_tilt_table_tips_at_the_compliance_corrected_static_angle(shape, cg_height_above_axle_in):
    """Raising the cross-slope at 0.5 deg/s, the uphill tires leave the ground at the
    static angle corrected for the tires' compliance (sweeper.analysis.tilt_table)
    within 0.5 deg. The correction is 2.9-5.1 deg here (rigid: atan(SSF)), so a model
    that ignored it would fail; the measured difference (0.02-0.04 deg) is the
    quasi-static lag of a 0.5 deg/s tilt (measured 0.024-0.037 deg). (A lower G would slide first: at tan(theta) =
    mu = 0.8, 38.7 deg, and a sliding vehicle cannot tip when mu < SSF.)"""
    overrides = {"option_tire_shape": shape, "cg_z_in": -cg_height_above_axle_in}
    params = vehicle_parameters(overrides, model="physical")
    expected = compliant_tipping_angle_deg(params)
    rigid = rigid_tipping_angle_deg(params)
    measured = simulated_tipping_angle_deg(overrides)
    assert abs(measured - expected) <= 0.5, (measured, expected, rigid)
    assert rigid - expected > 2.0  # the correction matters
    assert math.isclose(math.tan(math.radians(rigid)), static_stability_factor(params), rel_tol=1e-12)


# ---- the step climb ----------------------------------------------------------------------

@njit
def _push_wheel(W, push_lbf, load_lbf, x0_in, z0_in, mass_lbm, damping_lbf_s_per_in, dt_s, steps,
                ramp_steps):
    """A wheel hub moving in the x-z plane (y = 0), pressed down by load_lbf and pushed
    along +x by a force rising from 0 to push_lbf over ramp_steps steps, then held,
    against the plane and plank 0, with the kernel's own contact functions; a hub damper
    settles it. Returns the hub's largest rise (in) and its final x (in)."""
    x, z, vx, vz = x0_in, z0_in, 0.0, 0.0
    rise = 0.0
    gc = 386.088
    for i in range(steps):
        push = push_lbf * min(1.0, i / ramp_steps)
        f = tire_contact(W, 0, SIDE_ROWS, x, 0.0, z, vx, 0.0, vz, True)
        g = plank_tire_contact(W, 0, SIDE_ROWS, 0, x, 0.0, z, vx, 0.0, vz)
        fx = f[0] + g[0] + push - damping_lbf_s_per_in * vx
        fz = f[2] + g[2] + load_lbf - damping_lbf_s_per_in * vz
        vx += fx * gc / mass_lbm * dt_s
        vz += fz * gc / mass_lbm * dt_s
        x += vx * dt_s
        z += vz * dt_s
        rise = max(rise, z0_in - z)
    return rise, x


def _wheel_lane(step_height_in, edge_radius_in, shape):
    """A lane of the physical variant, level and still, its tires rigid (5000 lbf/in) and
    frictionless, with a step (a wide plank) whose near edge is at x = 10 in."""
    model = variant("physical")
    params = vehicle_parameters({
        "tire_stiffness_lbf_per_in": 5000.0, "tire_damping_lbf_s_per_in": 5.0, "tire_adhesion_coeff": 0.0,
        "tire_rolling_resistance_coeff": 0.0, "option_tire_shape": shape, "option_rim_stop": "off",
        "terrain_plank1_height_in": step_height_in, "terrain_plank1_width_in": 100.0,
        "terrain_plank1_x_in": 60.0, "terrain_plank1_edge_radius_in": edge_radius_in}, model="physical")
    W = np.zeros(model.n_rows * LANES)
    model.init_lane(W, 0, np.array([params[name] for name in model.param_names]))
    model.derivative(W)  # the sides' axle, shape and stop rows for the level, still pose
    return W, params


@pytest.mark.parametrize("shape", ["sphere", "torus"])
@pytest.mark.parametrize("height_in, edge_radius_in", [(1.0, 0.0), (2.0, 0.0), (1.0, 0.5)])
def test_a_rigid_wheel_climbs_a_step_when_pushed_by_w_tan_theta(shape, height_in, edge_radius_in):
    """A rigid wheel of radius R at a step of height H with edges rounded by r needs a
    horizontal push W tan(theta), cos(theta) = (R - H + r) / (R + r) (the edge's normal
    through the hub; r = 0: (R - H) / R, 0.88 W for 1 in and 1.73 W for 2 in). Resting
    against the edge and pushed quasi-statically (the push rising over 1 s, then held
    for 2 s; hub damper 0.5 lbf s/in) by 5 % less it stays at the foot
    (rises < 0.05 H), by 5 % more it climbs onto the step (rises > 0.9 H, passes the
    edge). The tire is 5000 lbf/in: its 0.002 in sink moves theta by 0.03 %; frictionless,
    so no friction moment holds the wheel (the analytic case is the free-rolling one).
    The torus meets the straight edge in its own plane, where it is the sphere."""
    W, params = _wheel_lane(height_in, edge_radius_in, shape)
    radius, load = params["tire_radius_in"], 10.0
    theta = math.acos((radius - height_in + edge_radius_in) / (radius + edge_radius_in))
    needed = load * math.tan(theta)
    z0 = -(radius - load / params["tire_stiffness_lbf_per_in"])
    # touching the edge: the hub R + r from the edge's centre of curvature
    x0 = 10.0 - edge_radius_in - math.sqrt((radius + edge_radius_in) ** 2
                                           - (-z0 - (height_in - edge_radius_in)) ** 2)
    for factor, climbs in ((0.95, False), (1.05, True)):
        rise, x = _push_wheel(W, factor * needed, load, x0, z0, 2.0, 0.5, 2e-5, 150_000, 50_000)
        if climbs:
            assert rise > 0.9 * height_in and x > 10.0, (factor, rise, x)
        else:
            assert rise < 0.05 * height_in and x < 10.0, (factor, rise, x)


# ---- planks on the whole vehicle ---------------------------------------------------------

def test_a_straight_plank_lifts_the_vehicle_by_its_height_and_rolls_it_not():
    """Driving square over a 1 in plank (4 in wide, at x = 60 in), G rises by 0.4-1 in
    (the front axle, then the middle, then the rear ride over it: one axle up of three
    lifts G by H/3 in pitch and some as the tires bounce), the vehicle stays level in
    roll (symmetric: |roll| < 1e-9 deg), and every tire's reported load on the plank
    exceeds its static share somewhere."""
    terrain = Terrain("planks", planks=(Plank(1.0, 4.0, 0.25, 60.0, 0.0),))
    frame = trajectory(Rollout("straight", 0.6, {}, model="physical", terrain=terrain), every=5)
    rise = frame["z_in"].iloc[0] - frame["z_in"].min()
    assert 0.4 < rise < 1.0, rise
    assert np.degrees(np.abs(frame["reported_roll_rad"])).max() < 1e-9
    assert (frame[LOADS].max() > MASS_LBM / 6).all()


def test_an_oblique_plank_rolls_the_vehicle_and_the_flat_run_does_not_see_it():
    """An oblique 2 in plank (6 deg) reaches the two sides at different times, so the
    vehicle rolls; a plank far beyond the path (x = 1e5 in) changes nothing: the run is
    the flat one to the last bit (the plank's contact is computed only near it)."""
    near = Terrain("planks", planks=(Plank(2.0, 4.0, 0.5, 60.0, 6.0),))
    far = Terrain("planks", planks=(Plank(2.0, 4.0, 0.5, 1e5, 6.0),))
    runs = [trajectory(Rollout("straight", 0.6, {}, model="physical", terrain=t), every=5)
            for t in (near, Terrain(), far)]
    assert np.degrees(np.abs(runs[0]["reported_roll_rad"])).max() > 0.5
    names = list(variant("physical").state_names)
    np.testing.assert_array_equal(runs[1][names].to_numpy(), runs[2][names].to_numpy())


# ---- heightfields --------------------------------------------------------------------------

def _plane_heightfield(grade_deg, cross_deg):
    xs, ys = np.arange(-100.0, 1001.0, 2.0), np.arange(-700.0, 301.0, 2.0)
    x, y = np.meshgrid(xs, ys)
    heights = x * math.tan(math.radians(grade_deg)) + y * math.tan(math.radians(cross_deg))
    return Heightfield(heights, 2.0, xs[0], ys[0])


@njit
def _corners_of_slot(W, slot):
    heightfield_corners(W, slot)


def test_a_corner_slot_reads_the_grid_in_the_lanes_whose_cell_changed_and_only_there():
    """A tire's (or hull corner's) slot keeps the corner heights of the cell it read them
    for, and reads the grid again only in a lane whose cell is another: each lane's
    heights are its cell's corners in the grid (row by row along y), a fresh slot (zeros)
    reads even node 0, and after the grid is changed under it (which no run does: a
    batch's grid is fixed) the lanes whose cell stayed keep the heights they held, the
    others get the changed grid's."""
    n_x, n_y = 7, 5
    rng = np.random.default_rng(3)
    grid = rng.normal(size=n_x * n_y)
    start = GRID_START
    W = np.zeros(start + len(HEIGHTFIELD) + grid.size)
    W[start + HEIGHTFIELD.n_x], W[start + HEIGHTFIELD.n_y] = n_x, n_y
    W[start + len(HEIGHTFIELD):] = grid
    slot = 4
    row = CORNER_ROWS + CORNERS_STRIDE * slot

    def expect(lanes, nodes, heights):
        for l in lanes:
            node = nodes[l]
            corners = [heights[node], heights[node + 1], heights[node + n_x], heights[node + n_x + 1]]
            held = [W[(row + k) * LANES + l] for k in (CORNERS.h00, CORNERS.h10, CORNERS.h01, CORNERS.h11)]
            assert held == corners, (l, node)

    nodes = rng.integers(0, (n_y - 1) * n_x - 1, size=LANES)
    nodes[0] = 0
    W[HEIGHTFIELD_CELL.node * LANES:(HEIGHTFIELD_CELL.node + 1) * LANES] = nodes + _NODE_BIAS
    _corners_of_slot(W, slot)
    expect(range(LANES), nodes, grid)

    changed = grid + 100.0
    W[start + len(HEIGHTFIELD):] = changed
    moved = nodes.copy()
    moved[::2] = (nodes[::2] + 1) % ((n_y - 1) * n_x - 1)
    W[HEIGHTFIELD_CELL.node * LANES:(HEIGHTFIELD_CELL.node + 1) * LANES] = moved + _NODE_BIAS
    _corners_of_slot(W, slot)
    expect(range(0, LANES, 2), moved, changed)
    expect(range(1, LANES, 2), nodes, grid)


@pytest.mark.parametrize("shape", ["sphere", "torus", "disc"])
def test_a_tires_shape_on_a_slope_is_its_shape_along_the_slopes_normal(shape):
    """``slope_shape`` (the heightfield's: two square roots and one division) gives
    ``side_shape``'s o, E, s^2 and 1/s for d = (dh/dx, dh/dy, 1) / m, and 1 / m, for
    random axles and slopes up to 1.5 along each axis (65 deg at most). The two round
    differently in about ten operations each; where |u . d| <= 0.999 the difference is
    amplified by at most 1 / s^2 = 500: 500 x 4 ulp = 4.4e-13, so 5e-13 of each value's
    scale (at least 1); observed 6e-14.
    A tire lying on its side along d gets no tread direction (1/s = 0) either way."""
    coefficients = shape_coefficients(4.0, 1.0, shape == "torus", shape == "disc")
    rng = np.random.default_rng(7)
    tested = 0
    for _ in range(500):
        dh_dx, dh_dy = rng.uniform(-1.5, 1.5, 2)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        m = math.sqrt(1.0 + dh_dx * dh_dx + dh_dy * dh_dy)
        d = np.array([dh_dx, dh_dy, 1.0]) / m
        if abs(u @ d) > 0.999:
            continue
        expected = side_shape(*u, *d, *coefficients)
        got = slope_shape(*u, dh_dx, dh_dy, *coefficients)
        for name, want, have in zip(("ox", "oy", "oz", "extent", "s_sq", "inv_s"), expected, got):
            assert abs(have - want) <= 5e-13 * max(abs(want), 1.0), (name, want, have)
        assert abs(got[6] * m - 1.0) <= 5e-13
        tested += 1
    assert tested > 450
    lying = slope_shape(0.0, 0.0, 1.0, 0.0, 0.0, *coefficients)
    assert lying[5] == 0.0 and lying[6] == 1.0
    assert lying[:6] == side_shape(0.0, 0.0, 1.0, 0.0, 0.0, 1.0, *coefficients)


def test_a_heightfield_sampled_from_a_plane_is_the_plane():
    """Bilinear interpolation of a plane is the plane, so a J-turn on a heightfield
    sampled from the plane (grade 3 deg, cross-slope 8 deg, 2 in grid) is the J-turn on
    the plane terrain within rounding: 1e-12 of each state's scale (measured 5e-14;
    the two paths compute the same contact in another order)."""
    plane = Terrain("plane", 3.0, 8.0)
    field = Terrain("heightfield", heightfield=_plane_heightfield(3.0, 8.0))
    a, b = (trajectory(Rollout("jturn", 0.8, {}, model="physical", terrain=t), every=10) for t in (plane, field))
    names = list(variant("physical").state_names)
    scale = np.maximum(np.abs(a[names].to_numpy()).max(axis=0), 1.0)
    assert (np.abs(a[names].to_numpy() - b[names].to_numpy()).max(axis=0) / scale).max() <= 1e-12
    assert a["y_in"].min() > -690  # the run stays on the grid


def test_an_overturn_on_a_heightfield_sampled_from_a_plane_is_the_overturn_on_the_plane():
    """The hull on the heightfield: a J-turn at peak 1.3 overturns on the plane (grade 3
    deg, cross-slope 8 deg) and its hull strikes it (without hull contact the states
    differ by far more than 1 % of their scale), and on the heightfield sampled from that
    plane the states stay within 1e-9 of each state's scale of the plane's (measured
    1.3e-11: the two paths' 5e-14 rounding difference, grown through the impacts; a hull
    that missed the heightfield would differ like the run without hull contact)."""
    plane = Terrain("plane", 3.0, 8.0)
    field = Terrain("heightfield", heightfield=_plane_heightfield(3.0, 8.0))
    runs = [trajectory(Rollout("jturn", 1.3, overrides, model="physical", terrain=t), every=10)
            for t, overrides in ((plane, {}), (field, {}), (plane, {"option_hull_contact": 0.0}))]
    names = list(variant("physical").state_names)
    on_plane, on_field, no_hull = (run[names].to_numpy() for run in runs)
    scale = np.maximum(np.abs(on_plane).max(axis=0), 1.0)
    assert (np.abs(on_plane - no_hull).max(axis=0) / scale).max() > 0.01
    assert (np.abs(on_plane - on_field).max(axis=0) / scale).max() <= 1e-9
    assert simulate([Rollout("jturn", 1.3, {}, model="physical", terrain=field)]).status.iloc[0] == "overturned"


def test_a_heightfield_rollout_is_the_same_beside_another():
    """A block computes a hull corner's heightfield contact only where some lane's corner
    is below the ground: an overturning vehicle's row must be the same bits alone and
    beside another whose corners strike at other times."""
    field = Terrain("heightfield", heightfield=_plane_heightfield(3.0, 8.0))
    overturning = Rollout("jturn", 1.3, {}, model="physical", terrain=field)
    other = Rollout("lane_change", 1.4, {}, model="physical", terrain=field)
    alone = simulate([overturning])
    beside = simulate([overturning, other])
    numbers = alone.select_dtypes("number").columns
    np.testing.assert_array_equal(beside[numbers].to_numpy()[0], alone[numbers].to_numpy()[0])
    assert beside.status.iloc[1] != "finished"


def test_no_normal_of_a_heightfield_is_steeper_than_its_tread_limit_allows():
    """The kernel skips the listing's rolling direction where every axle's |u_z| is below
    the grid's ``tread_axle_z_limit`` (then no axle lies along a normal, and every tire
    has a tread direction): the bilinear slope at 4,000 random points of a rough random
    grid must never exceed the steepest angle that limit allows (cos(angle + 0.01 rad))."""
    rng = np.random.default_rng(7)
    field = Heightfield(rng.normal(0.0, 1.0, (20, 30)), 0.7)
    heights = field.heights_in
    j, i = rng.integers(0, 19, 4000), rng.integers(0, 29, 4000)
    fu, fv = rng.random(4000), rng.random(4000)
    dh_du = (1 - fv) * (heights[j, i + 1] - heights[j, i]) + fv * (heights[j + 1, i + 1] - heights[j + 1, i])
    dh_dv = (1 - fu) * (heights[j + 1, i] - heights[j, i]) + fu * (heights[j + 1, i + 1] - heights[j, i + 1])
    steepest = np.arctan(np.hypot(dh_du, dh_dv) / field.spacing_in).max()
    assert math.cos(steepest + 0.01) >= field.tread_axle_z_limit()
    plane = _plane_heightfield(3.0, 8.0)  # a plane's limit is its own slope's
    slope = math.atan(math.hypot(math.tan(math.radians(3.0)), math.tan(math.radians(8.0))))
    assert plane.tread_axle_z_limit() == pytest.approx(math.cos(slope + 0.01), rel=1e-12)


def test_a_tread_rollout_on_a_heightfield_is_the_same_beside_a_listing_rolling_one():
    """Heightfield blocks where some lane rolls along the listing's direction compute its
    norm for every tire, and the others skip it; a tread-rolling vehicle's row must be
    the same bits in both."""
    field = Terrain("heightfield", heightfield=_plane_heightfield(3.0, 8.0))
    tread = Rollout("jturn", 1.05, {}, model="physical", terrain=field)
    listing = Rollout("lane_change", 0.9, {"option_rolling_direction": 0.0}, model="physical", terrain=field)
    alone = simulate([tread])
    beside = simulate([tread, listing])
    numbers = alone.select_dtypes("number").columns
    np.testing.assert_array_equal(beside[numbers].to_numpy()[0], alone[numbers].to_numpy()[0])
    assert alone.status.iloc[0] != "finished"  # it lifts, so its tires' rolling speeds matter


def test_a_heightfields_bump_lifts_the_wheels_that_cross_it():
    """A smooth 1 in bump across the path (a cosine over 8 in at x = 60 in) on a 0.5 in
    grid: driving over it, G rises, by less than the bump (each axle lifts it by a part
    of H, and the tires soak some up as they cross the narrow crest in 0.06 s; measured
    0.28 in, 0.54 over the flat-topped 1 in plank), and the vehicle stays level in roll
    (the bump is the same for both sides)."""
    xs, ys = np.arange(-50.0, 800.0, 0.5), np.arange(-40.0, 40.5, 0.5)
    x, _ = np.meshgrid(xs, ys)
    heights = np.where(np.abs(x - 60.0) < 4.0, 0.5 * (1 + np.cos(np.pi * (x - 60.0) / 4.0)), 0.0)
    terrain = Terrain("heightfield", heightfield=Heightfield(heights, 0.5, xs[0], ys[0]))
    frame = trajectory(Rollout("straight", 0.6, {}, model="physical", terrain=terrain), every=5)
    rise = frame["z_in"].iloc[0] - frame["z_in"].min()
    assert 0.1 < rise < 1.0, rise
    assert np.degrees(np.abs(frame["reported_roll_rad"])).max() < 1e-6


def test_heightfield_files_are_read_and_bad_ones_refused(tmp_path):
    xs, ys = np.arange(0.0, 4.0), np.arange(0.0, 3.0)
    x, y = np.meshgrid(xs, ys)
    table = {"x_in": x.ravel(), "y_in": y.ravel(), "height_in": (0.1 * x + 0.2 * y).ravel()}
    import pandas as pd
    frame = pd.DataFrame(table)
    frame.to_csv(tmp_path / "grid.csv", index=False)
    frame.to_parquet(tmp_path / "grid.parquet")
    for name in ("grid.csv", "grid.parquet"):
        field = parse_terrain(f"heightfield,file={tmp_path / name}").heightfield
        np.testing.assert_array_equal(field.heights_in, (0.1 * x + 0.2 * y))
        assert (field.spacing_in, field.x0_in, field.y0_in) == (1.0, 0.0, 0.0)
    frame.iloc[[1, 0, *range(2, len(frame))]].to_csv(tmp_path / "unsorted.csv", index=False)
    with pytest.raises(ValueError, match=r"rows must be sorted by y_in, then x_in \(row 2 is out of order\)"):
        parse_terrain(f"heightfield,file={tmp_path / 'unsorted.csv'}")
    frame.assign(height_in=frame.height_in.where(frame.index != 4)).to_csv(tmp_path / "nan.csv", index=False)
    with pytest.raises(ValueError, match=r"'heights_in' must be finite, got nan at node \(row 1, column 0\)"):
        parse_terrain(f"heightfield,file={tmp_path / 'nan.csv'}")
    frame.drop(index=5).to_csv(tmp_path / "holes.csv", index=False)
    with pytest.raises(ValueError, match=r"not a complete grid of 4 x values by 3 y values"):
        parse_terrain(f"heightfield,file={tmp_path / 'holes.csv'}")


def test_rollouts_on_two_heightfields_run_in_their_own_batches():
    """simulate() groups rollouts by heightfield: each gets its own grid, and the results
    are those of running each alone."""
    fields = [Terrain("heightfield", heightfield=_plane_heightfield(0.0, c)) for c in (5.0, 10.0)]
    rollouts = [Rollout(still(0.3), 1.0, {}, model="physical", terrain=t) for t in fields]
    together = simulate(rollouts)
    alone = [simulate([r]) for r in rollouts]
    for i in range(2):
        assert together["final_y_in"].iloc[i] == alone[i]["final_y_in"].iloc[0]
    assert together["final_y_in"].iloc[0] != together["final_y_in"].iloc[1]


def test_a_heightfield_is_gridded_and_hashed_once_however_many_rollouts_drive_on_it(monkeypatch):
    """Packing hashes each rollout's terrain to find the batch's heightfield: with the
    grid and its SHA-256 made anew each time, 512 rollouts on a 551 x 601 grid took 7.5 s
    to pack (0.07 s made once). A heightfield cannot be changed after it is made (its
    placement is read-only, and a change to the grid it hands out does not reach it)."""
    field = _plane_heightfield(3.0, 8.0)
    made, hashed = [], []
    kernel_grid, sha256 = Heightfield._kernel_grid, hashlib.sha256
    monkeypatch.setattr(Heightfield, "_kernel_grid", lambda self: made.append(1) or kernel_grid(self))
    monkeypatch.setattr(hashlib, "sha256", lambda data: hashed.append(1) or sha256(data))
    terrain = Terrain("heightfield", heightfield=field)
    packed = pack([Rollout("jturn", 0.5 + 0.01 * i, {}, model="physical", terrain=terrain) for i in range(50)],
                  0.001)
    assert len(made) == 1 and len(hashed) == 1
    digest = field.digest()
    grid = packed.terrain_grid()
    grid[:] = 0.0
    assert field.digest() == digest and field.grid()[-1] == field.heights_in[-1, -1]
    with pytest.raises(AttributeError):
        field.spacing_in = 1.0


# ---- torque drive ------------------------------------------------------------------------

def test_torque_drive_applies_the_plan_as_motor_torque_and_reports_the_axle_speed():
    """With drive = torque the plan (times the peak) is each side's motor torque, in*lbf.
    In free flight (no gravity, far above the ground) a torque T on both sides spins the
    wheels against the chassis: dthd/dt = g_c T (1/J_w + 2/J_yy) (relative to the chassis,
    whose pitch reaction is -2 g_c T / J_yy), exactly; the summary's largest axle speed
    is the final one."""
    torque = Plan("torque_step", (0.0, 1.0), (2.0, 2.0), (2.0, 2.0), "2 in*lbf each side")
    overrides = {"drive": "torque", "gravity_ips2": 0.0, "initial_height_in": 100.0}
    frame = trajectory(Rollout(torque, 1.5, overrides, model="physical"), every=100)
    params = vehicle_parameters(overrides, model="physical")
    t_in_lbf = 3.0
    assert np.allclose(frame["motor_torque_left_in_lbf"], t_in_lbf, rtol=0, atol=1e-12)
    rate = G_IPS2 * t_in_lbf * (1.0 / params["left_wheels_inertia_lbm_in2"]
                                + 2.0 / params["chassis_pitch_inertia_lbm_in2"])
    last = frame.iloc[-1]
    assert math.isclose(last["thdL_rad_per_s"], rate * last["t_s"], rel_tol=1e-9)
    summary = simulate([Rollout(torque, 1.5, overrides, model="physical")]).iloc[0]
    assert math.isnan(summary["commanded_axle_speed_rpm"])  # a torque plan commands no speed
    # the summary's last state is one step after the trajectory's last row
    assert math.isclose(summary["max_left_wheel_speed_rpm"], rate * summary["simulated_time_s"] * 30 / math.pi,
                        rel_tol=1e-9)


# ---- terrain as data, and bad input ------------------------------------------------------

def test_terrain_round_trips_and_sets_the_physical_parameters():
    terrain = Terrain("planks", 2.0, -5.0, friction_scale=0.7,
                      planks=(Plank(1.0, 4.0, 0.25, 300.0, 0.0), Plank(2.0, 6.0, 0.5, 500.0, 6.0)))
    assert terrain_from_dict(terrain.to_dict()) == terrain
    values = terrain.parameters("physical")
    assert values["ground_slope_deg"] == 2.0 and values["terrain_cross_slope_deg"] == -5.0
    assert values["terrain_plank2_angle_deg"] == 6.0 and values["terrain_friction_scale"] == 0.7
    assert parse_terrain("planks,height_in=1,x_in=300,cross_slope_deg=3") == Terrain(
        "planks", cross_slope_deg=3.0, planks=(Plank(1.0, x_in=300.0),))
    # a rollout's own override of a terrain parameter wins (a sweep of the cross-slope)
    a = simulate([Rollout(still(0.2), 1.0, {"terrain_cross_slope_deg": 5.0}, model="physical",
                          terrain=Terrain("plane", 0.0, 12.0))])
    b = simulate([Rollout(still(0.2), 1.0, {}, model="physical", terrain=Terrain("plane", 0.0, 5.0))])
    assert a["final_y_in"].iloc[0] == b["final_y_in"].iloc[0]


@pytest.mark.parametrize("make, message", [
    (lambda: Terrain("plane", 90.0), r"terrain field 'grade_deg' must be in \(-90, 90\) deg, got 90.0"),
    (lambda: Terrain("plane", 0.0, -95.0), r"'cross_slope_deg' must be in \(-90, 90\)"),
    (lambda: Terrain("planks", planks=(Plank(-1.0),)), r"'planks\[1\].height_in' must be > 0 in, got -1.0"),
    (lambda: Terrain("planks", planks=(Plank(1.0, 4.0, 3.0),)), r"'planks\[1\].edge_radius_in' must be in"),
    (lambda: Terrain("flat", 5.0), r"terrain 'flat' has no grade"),
    (lambda: Terrain("plane", planks=(Plank(1.0),)), r"terrain 'plane' has no planks"),
    (lambda: Terrain("hills"), r"'kind' must be one of flat, plane, planks, heightfield, got 'hills'"),
    (lambda: Terrain("heightfield"), r"terrain field 'heightfield' \(a Heightfield\) goes with kind 'heightfield'"),
    (lambda: Heightfield([[0.0, np.nan], [0.0, 0.0]], 1.0),
     r"'heights_in' must be finite, got nan at node \(row 0, column 1\)"),
    (lambda: Heightfield([[0.0, 1.0]], 1.0), r"at least 2 x 2 nodes, got shape \(1, 2\)"),
    (lambda: Heightfield(np.zeros((3, 3)), 0.0), r"heightfield 'spacing_in' must be > 0 in, got 0.0"),
    (lambda: parse_terrain("heightfield,file=no_such_grid.csv"), r"heightfield file 'no_such_grid.csv' does not exist"),
    (lambda: parse_terrain("no_such_terrain.toml"), r"terrain file 'no_such_terrain.toml' does not exist"),
    (lambda: parse_terrain("plane,slope=3"), r"unknown field 'slope'"),
    (lambda: terrain_from_dict({"kind": "planks", "planks": [{"height_in": 1, "hieght_in": 2}]}),
     r"unknown field 'planks\[1\].hieght_in'"),
])
def test_bad_terrain_is_refused_in_one_line_naming_the_field(make, message):
    with pytest.raises(ValueError, match=message) as error:
        make()
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("rollout, message", [
    (Rollout(model="thesis", terrain=Terrain("plane", 0.0, 10.0)),
     r"model 'thesis' has the listing's ground only .* needs model 'physical' \(rollout 0\)"),
    (Rollout(model="physical", terrain=Terrain("plane", 0.0, 10.0), overrides={"option_tire_normal": "listing"}),
     r"parameter 'terrain_cross_slope_deg': option_tire_normal = listing has the listing's ground only"),
    (Rollout(model="physical", overrides={"terrain_tilt_rate_deg_per_s": 1.0, "ground_slope_deg": 2.0}),
     r"a tilt table turns about the x axis and has no grade"),
    (Rollout(model="physical", overrides={"terrain_plank1_height_in": 1.0, "terrain_plank1_edge_radius_in": 2.0}),
     r"'terrain_plank1_edge_radius_in' = 2 in must be at most the plank's height"),
])
def test_terrains_a_model_cannot_represent_are_refused_before_anything_runs(rollout, message):
    with pytest.raises(ValueError, match=message) as error:
        simulate([rollout])
    assert "\n" not in str(error.value)
