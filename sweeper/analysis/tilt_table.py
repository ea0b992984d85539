"""Static tip-over on a cross-slope (a tilt table, as SAE J2180 tests it).

The rigid answer is the static stability factor: a vehicle on rigid tires tips when
tan(theta) = (track / 2) / h, h the height of G above the ground. On compliant tires the
body rolls toward the low side as the slope rises, which moves G downhill and the
tipping angle down. ``compliant_tipping_angle_deg`` derives that angle for the
thesis-style vehicle (three tires a side, G above the middle axle, spring tires of
stiffness k): at the tipping angle theta the uphill tires carry nothing and the three
downhill ones share the normal weight m cos(theta), so each is sunk by
m cos(theta) / (3 k) along the normal and the body is rolled by phi relative to the
plane, with track * sin(phi) = m cos(theta) / (3 k). In the plane's frame, G is then
(lateral, from the downhill contact line, and along the normal)

    a = (t/2) cos(phi) - (h_a + s) sin(phi)
    b = c(phi) - m cos(theta) / (3 k) + (t/2) sin(phi) + h_a cos(phi)

(t: track, h_a: height of G above the axle plane; for the listing's sphere s = 0 and
c = R, the contact straight below the hub; for the torus of tube radius r the contact
sits below the wheel plane's lowest point, s = R - r and c = (R - r) cos(phi) + r), and
the vehicle tips when tan(theta) = a / b. ``simulated_tipping_angle_deg`` measures the
same angle on the `physical` variant by tilting the plane slowly until the uphill side
tips up. Units: inches, lbm, degrees.
"""

import math

from ..model.maneuvers import Plan
from ..model.rollout import Rollout
from ..model.vehicle import vehicle_parameters
from ..run.simulation import simulate

SHAPES = ("sphere", "torus", "disc")


def track_in(params):
    """Distance between the left and right hubs, in (the thesis vehicle: 16 in)."""
    return params["hub_RM_y_in"] - params["hub_LM_y_in"]


def cg_height_above_ground_in(params):
    """Height of G above level ground at rest: above the axle plane + tire radius - the
    static sink m/(6k), in."""
    return (-params["cg_z_in"] + params["tire_radius_in"]
            - params["chassis_mass_lbm"] / (6.0 * params["tire_stiffness_lbf_per_in"]))


def static_stability_factor(params):
    """SSF = (track / 2) / (height of G above the ground at rest): the rigid vehicle's
    tipping tan(theta) on a cross-slope, and its lateral acceleration (g) at tip-up."""
    return 0.5 * track_in(params) / cg_height_above_ground_in(params)


def rigid_tipping_angle_deg(params):
    """atan(SSF), deg: the tilt-table angle of the vehicle on rigid tires."""
    return math.degrees(math.atan(static_stability_factor(params)))


def compliant_tipping_angle_deg(params, shape=None):
    """The tilt-table angle (deg) corrected for the tires' compliance (module docstring),
    for the tire shape ``shape`` (default: the parameter ``option_tire_shape``, else the
    sphere)."""
    if shape is None:
        code = params.get("option_tire_shape", 0.0)
        shape = SHAPES[int(code)]
    if shape not in ("sphere", "torus"):
        raise ValueError(f"the compliant tilt-table angle is derived for the sphere and the torus, "
                         f"not {shape!r}")
    track = track_in(params)
    above_axle = -params["cg_z_in"]
    radius = params["tire_radius_in"]
    tube = 0.5 * params.get("tire_width_in", 2.0)
    per_tire = params["chassis_mass_lbm"] / (3.0 * params["tire_stiffness_lbf_per_in"])
    theta = math.atan(static_stability_factor(params))
    for _ in range(100):  # a contraction: the sink changes slowly with theta
        sink = per_tire * math.cos(theta)
        phi = math.asin(sink / track)
        if shape == "sphere":
            shift, contact = 0.0, radius
        else:
            shift, contact = radius - tube, (radius - tube) * math.cos(phi) + tube
        a = 0.5 * track * math.cos(phi) - (above_axle + shift) * math.sin(phi)
        b = contact - sink + 0.5 * track * math.sin(phi) + above_axle * math.cos(phi)
        theta_new = math.atan2(a, b)
        if abs(theta_new - theta) < 1e-15:
            break
        theta = theta_new
    return math.degrees(theta)


def simulated_tipping_angle_deg(overrides=None, start_deg=None, rate_deg_per_s=0.5, dt_s=0.001,
                                max_deg=60.0):
    """The cross-slope (deg) at which the `physical` variant's uphill side tips up (all
    three of its tires off) while the plane tilts at ``rate_deg_per_s`` from
    ``start_deg`` (default: 10 deg below the compliant estimate); NaN if it does not tip
    before ``max_deg``. The vehicle starts at rest on the plane at its static ride height.
    """
    overrides = dict(overrides or {})
    params = vehicle_parameters(overrides, model="physical")
    if start_deg is None:
        start_deg = max(0.0, math.floor(compliant_tipping_angle_deg(params)) - 10.0)
    duration = (max_deg - start_deg) / rate_deg_per_s
    still = Plan("tilt_table", (0.0, duration), (0.0, 0.0), (0.0, 0.0),
                 f"motors off while the plane tilts at {rate_deg_per_s:g} deg/s")
    overrides.update(terrain_cross_slope_deg=start_deg, terrain_tilt_rate_deg_per_s=rate_deg_per_s)
    row = simulate([Rollout(still, 1.0, overrides, exit_at="tipup", model="physical")], dt_s).iloc[0]
    tipped = row["tipup_time_s"]
    return start_deg + rate_deg_per_s * tipped if tipped == tipped else math.nan
