"""Plain NumPy reference of the `physical` variants, one vehicle at a time.

Written from ``docs/physical.md`` alone, apart from the batch kernels of
``kernels/models/physical`` (it reads nothing of them but their parameters' names and
choices), so that the two can catch each other's mistakes. Written for reading, not
speed: 3-vectors and 3x3 matrices, one tire and one hull corner at a time, in the
order the specification states its formulas. With ``attitude="euler_angles"`` and
every option at 0 it is the listing, as ``kernels/reference.py`` is, and it keeps that
file's conventions (plan arrays, ``np.interp`` throttle, ``sumF2*32.174*12`` evaluated
left to right, ``steps_for``).

Units are the listing's: inch, lbm, lbf, second, radian; z points down.

The terrain is the spec's: a plane of grade ``ground_slope_deg`` and cross-slope
``terrain_cross_slope_deg`` (tilting at ``terrain_tilt_rate_deg_per_s``, its motion felt by
the contacts), with up to four planks (rounded boxes, each a contact of its own for every
tire and hull corner). With ``drive`` = torque the plan's entries times the peak are the
motor torques (in*lbf).

State vector, ``attitude="quaternion"`` (variant ``physical``, 17 states): position of
G ``x y z`` (in, global), the attitude quaternion ``q0 q1 q2 q3`` (scalar first, body to
global), left and right wheel-triplet angles (rad, relative to the chassis), velocity
of G (in/s, global), body-fixed angular velocity (rad/s), left and right wheel speeds
(rad/s, relative to the chassis). The first 9 are positions.

``attitude="euler_angles"`` (variant ``physical_euler_angles``, 16 states): the
listing's, roll, pitch, yaw (rad, z-y-x) in place of the quaternion; 8 positions.

Places where the specification leaves a choice, or reads oddly, are marked ``SPEC:``.
"""

import numpy as np

from .driver import steps_for
from .layout import GC_LBM_IN_PER_LBF_S2, TIRES
from .models.physical.parameters import N_PLANKS, PARAMETERS

ATTITUDES = ("quaternion", "euler_angles")
N_STATES = {"quaternion": 17, "euler_angles": 16}
N_POSITIONS = {"quaternion": 9, "euler_angles": 8}

_CHOICES = {p.name: p.choices for p in PARAMETERS if p.choices}

SPIN_SIDE = {tire: (0 if tire.startswith("L") else 1) for tire in TIRES}
"""Tire -> side (0 left, 1 right)."""


# --------------------------------------------------------------------------- vectors

def skew(v):
    """Skew-symmetric matrix of a 3-vector, ``skew(v) @ u == cross(v, u)``."""
    return np.array([[0.0, -v[2], v[1]],
                     [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


def cross(a, b):
    """Cross product of two 3-vectors (``np.cross`` costs ~18 us a call on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _norm(v):
    return float(np.sqrt(v @ v))


# --------------------------------------------------------------------------- attitude

def _check_attitude(attitude):
    if attitude not in ATTITUDES:
        raise ValueError(f"attitude must be one of {', '.join(ATTITUDES)}, got {attitude!r}")


def quaternion_matrix(q):
    """Body-to-global rotation A of the quaternion q (scalar first), normalized first."""
    q0, q1, q2, q3 = np.asarray(q, float) / np.sqrt(q @ q)
    return np.array([[1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
                     [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)],
                     [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)]])


def quaternion_rate(q, w_body_rps):
    """dq/dt of the state q (not normalized) at body angular velocity w, 1/s."""
    q0, q1, q2, q3 = q
    wx, wy, wz = w_body_rps
    return np.array([-(q1 * wx + q2 * wy + q3 * wz) / 2,
                     (q0 * wx + q2 * wz - q3 * wy) / 2,
                     (q0 * wy + q3 * wx - q1 * wz) / 2,
                     (q0 * wz + q1 * wy - q2 * wx) / 2])


def euler_matrix(euler_rad):
    """A = Rz(yaw) Ry(pitch) Rx(roll), as ``kernels.reference.attitude``."""
    phi_x, theta_y, psi_z = euler_rad
    Az = np.array([[np.cos(psi_z), -np.sin(psi_z), 0.0],
                   [np.sin(psi_z), np.cos(psi_z), 0.0],
                   [0.0, 0.0, 1.0]])
    Ay = np.array([[np.cos(theta_y), 0.0, np.sin(theta_y)],
                   [0.0, 1.0, 0.0],
                   [-np.sin(theta_y), 0.0, np.cos(theta_y)]])
    Ax = np.array([[1.0, 0.0, 0.0],
                   [0.0, np.cos(phi_x), -np.sin(phi_x)],
                   [0.0, np.sin(phi_x), np.cos(phi_x)]])
    return Az @ Ay @ Ax


def euler_rate(euler_rad, w_body_rps):
    """The listing's Euler-angle rates (sixwh_makeA.m), singular at pitch +-90 deg."""
    phi_x, theta_y, _ = euler_rad
    T = np.array([[np.cos(theta_y), np.sin(theta_y) * np.sin(phi_x), np.sin(theta_y) * np.cos(phi_x)],
                  [0.0, np.cos(theta_y) * np.cos(phi_x), -np.cos(theta_y) * np.sin(phi_x)],
                  [0.0, np.sin(phi_x), np.cos(phi_x)]])
    T = T / np.cos(theta_y)
    return T @ w_body_rps


def _round_half_up(x):
    return np.floor(x + 0.5)


def reported_angles(A, prev_angles):
    """The z-y-x roll and pitch of A on the branch nearest the previous report.

    Parameters
    ----------
    A : (3, 3) array
        Body-to-global rotation.
    prev_angles : (2,) sequence
        (roll, pitch) reported at the previous derivative evaluation, rad.

    Returns
    -------
    (roll_rad, pitch_rad) : tuple of float
        Continuous in time, unbounded: of the two z-y-x branches of A, each shifted by
        whole turns toward the previous values, the one nearer them (the spec's
        "Reported roll and pitch"; ties to branch 1).
    """
    phi_p, theta_p = prev_angles
    theta1 = np.arctan2(-A[2, 0], np.sqrt(A[2, 1] ** 2 + A[2, 2] ** 2))
    phi1 = np.arctan2(A[2, 1], A[2, 2])
    branches = ((theta1, phi1), (np.pi - theta1, phi1 + np.pi))
    shifted, distance = [], []
    for theta_b, phi_b in branches:
        k_theta = _round_half_up((theta_p - theta_b) / (2 * np.pi))
        k_phi = _round_half_up((phi_p - phi_b) / (2 * np.pi))
        theta_s = theta_b + 2 * np.pi * k_theta
        phi_s = phi_b + 2 * np.pi * k_phi
        shifted.append((phi_s, theta_s))
        distance.append(abs(theta_s - theta_p) + abs(phi_s - phi_p))
    roll, pitch = shifted[0] if distance[0] <= distance[1] else shifted[1]
    return float(roll), float(pitch)


def _attitude_of(y, attitude):
    """(A, rate of the attitude states) of state y."""
    w = y[-5:-2]
    if attitude == "quaternion":
        q = y[3:7]
        return quaternion_matrix(q), quaternion_rate(q, w)
    return euler_matrix(y[3:6]), euler_rate(y[3:6], w)


# --------------------------------------------------------------------------- vehicle

def _choice(params, name):
    """The chosen option's name (the params hold its position among the choices)."""
    value = params[name]
    choices = _CHOICES[name]
    if isinstance(value, str):
        if value not in choices:
            raise ValueError(f"parameter {name!r} must be one of {', '.join(choices)}, got {value!r}")
        return value
    index = int(value)
    if index != value or not 0 <= index < len(choices):
        raise ValueError(f"parameter {name!r} must be one of "
                         f"{', '.join(f'{c} ({i})' for i, c in enumerate(choices))}, got {value!r}")
    return choices[index]


def vehicle_arrays(params):
    """The parameter dict as the vectors, matrices and option choices the model uses.

    Parameters
    ----------
    params : dict
        {name: value} in ``kernels/models/physical/parameters.py`` names and units;
        options as their choice's position (0, 1, ...) or name.

    Returns
    -------
    dict
        Mass ``m`` (lbm), inertias ``Jc`` (3x3), ``Js`` (2,) (lbm*in^2), ``sG``, ``sH``
        (6x3), hull corners ``s_hull`` (8x3) (in, from D, body), axle directions
        ``u_bar`` (2x3, body, as given: not normalized), tire, rim-stop, hull, motor
        constants (the friction coefficients times ``terrain_friction_scale``), the
        terrain (the plane's normal ``n_g`` and planks ``planks`` at t = 0, with what
        ``terrain_at`` needs for another time) and the chosen option names.
    """
    p = params
    alpha = p["ground_slope_deg"] / 180 * np.pi
    corners = np.array([[x, y, z]
                        for x in (p["hull_rear_x_in"], p["hull_front_x_in"])
                        for y in (p["hull_left_y_in"], p["hull_right_y_in"])
                        for z in (p["hull_top_z_in"], p["hull_bottom_z_in"])])
    planks = [{"height": p[f"terrain_plank{i}_height_in"],
               "half_width": p[f"terrain_plank{i}_width_in"] / 2,
               "radius": p[f"terrain_plank{i}_edge_radius_in"],
               "x0": p[f"terrain_plank{i}_x_in"],
               "angle": p[f"terrain_plank{i}_angle_deg"] / 180 * np.pi}
              for i in range(1, N_PLANKS + 1) if p[f"terrain_plank{i}_height_in"] > 0]
    normal = _choice(p, "option_tire_normal")
    cross_slope = p["terrain_cross_slope_deg"] / 180 * np.pi
    tilt_rate = p["terrain_tilt_rate_deg_per_s"] / 180 * np.pi
    if normal == "listing" and (cross_slope != 0 or tilt_rate != 0 or planks):
        raise ValueError("option_tire_normal = listing has the listing's ground only: "
                         "terrain_cross_slope_deg, terrain_tilt_rate_deg_per_s and planks must be 0")
    if tilt_rate != 0 and (alpha != 0 or planks):
        raise ValueError("a tilt table (terrain_tilt_rate_deg_per_s) turns about the x axis: "
                         "ground_slope_deg must be 0 and it carries no planks")
    friction_scale = p["terrain_friction_scale"]
    veh = {
        "m": p["chassis_mass_lbm"],
        "Jc": np.diag([p["chassis_roll_inertia_lbm_in2"], p["chassis_pitch_inertia_lbm_in2"],
                       p["chassis_yaw_inertia_lbm_in2"]]),
        "Js": np.array([p["left_wheels_inertia_lbm_in2"], p["right_wheels_inertia_lbm_in2"]]),
        "sG": np.array([p["cg_x_in"], p["cg_y_in"], p["cg_z_in"]]),
        "sH": np.array([[p[f"hub_{tire}_{axis}_in"] for axis in "xyz"] for tire in TIRES]),
        # SPEC: the dynamics' u_bar_s is the axle direction parameter as given (the
        # listing's, not normalized); only the tire shape normalizes it ("u_bar =
        # u_s/|u_s|" there reuses the name for the global unit axle).
        "u_bar": np.array([[p[f"{side}_axle_dir_{axis}"] for axis in "xyz"]
                           for side in ("left", "right")]),
        "R": p["tire_radius_in"],
        "half_width": p["tire_width_in"] / 2,
        "k": p["tire_stiffness_lbf_per_in"],
        "c": p["tire_damping_lbf_s_per_in"],
        "mu": p["tire_adhesion_coeff"] * friction_scale,
        "mu_rr": p["tire_rolling_resistance_coeff"],
        "V_t": p["traction_saturation_slip_ips"],
        "V_l": p["lateral_saturation_speed_ips"],
        "V_rr": p["rolling_resistance_saturation_speed_ips"],
        "w_spin_min": p["wheel_spin_threshold_rad_per_s"],
        "k_s": p["rim_stop_stiffness_lbf_per_in"],
        "c_s": p["rim_stop_damping_lbf_s_per_in"],
        "delta_max": p["rim_stop_deflection_in"],
        "s_hull": corners,
        "k_h": p["hull_stiffness_lbf_per_in"],
        "c_h": p["hull_damping_lbf_s_per_in"],
        "mu_h": p["hull_friction_coeff"] * friction_scale,
        "V_h": p["hull_friction_saturation_speed_ips"],
        "T_max": p["motor_stall_torque_in_lbf"],
        "w_max": p["motor_no_load_speed_rpm"] * 2 * np.pi / 60,
        "torque_drive": _choice(p, "drive") == "torque",
        "g": p["gravity_ips2"],
        # Octave's tand(x) is tan(x/180 * pi), the listing's ground
        "alpha": alpha,
        "tan_slope": np.tan(alpha),
        "cross_slope": cross_slope,
        "tilt_rate": tilt_rate,
        "plank_params": planks,
        "normal": normal,
        "unilateral": _choice(p, "option_unilateral_tire") == "on",
        "rim_stop": _choice(p, "option_rim_stop") == "on",
        "shape": _choice(p, "option_tire_shape"),
        "tread": _choice(p, "option_rolling_direction") == "tread",
        "gyroscopic": _choice(p, "option_gyroscopic") == "on",
        "hull": _choice(p, "option_hull_contact") == "on",
    }
    veh["n_g"], veh["planks"] = _terrain(veh, 0.0)
    return veh


# --------------------------------------------------------------------------- terrain

def plane_normal(tan_alpha, tan_beta):
    """n_g = -(tan a, tan b, 1) / sqrt(1 + tan^2 a + tan^2 b): the plane's unit upward normal."""
    return -np.array([tan_alpha, tan_beta, 1.0]) / np.sqrt(1.0 + tan_alpha ** 2 + tan_beta ** 2)


def _terrain(veh, t):
    """(n_g, planks) at time t: the plane's normal, and each plank's across-vector m,
    m . p0, half width, height and edge radius (spec, "Ground: the terrain")."""
    beta = veh["cross_slope"] + veh["tilt_rate"] * t
    n_g = plane_normal(veh["tan_slope"], np.tan(beta))
    x_hat = np.array([1.0, 0.0, 0.0])
    t1 = x_hat - (x_hat @ n_g) * n_g
    t1 = t1 / _norm(t1)
    t2 = cross(t1, n_g)
    planks = []
    for plank in veh["plank_params"]:
        gamma = plank["angle"]
        m = np.cos(gamma) * t1 - np.sin(gamma) * t2
        p0 = np.array([plank["x0"], 0.0, -plank["x0"] * veh["tan_slope"]])
        planks.append({"m": m, "m_p0": float(m @ p0), "half_width": plank["half_width"],
                       "height": plank["height"], "radius": plank["radius"]})
    return n_g, planks


def plane_velocity(X, veh):
    """v_p(X) = w_t (0, X_z, -X_y): the velocity (in/s) of the tilt table's point X, the
    plane turning about the x axis at -w_t."""
    w_t = veh["tilt_rate"]
    return np.array([0.0, w_t * X[2], -w_t * X[1]])


def terrain_at(veh, t):
    """The vehicle dict with its terrain (n_g, planks) at time t (the tilt table's
    cross-slope at the derivative's stage time); ``veh`` itself when nothing tilts."""
    if veh["tilt_rate"] == 0:
        return veh
    n_g, planks = _terrain(veh, t)
    return {**veh, "n_g": n_g, "planks": planks}


def _sign(x):
    return 1.0 if x >= 0 else -1.0


def plank_distance(X, plank, n_g):
    """(dist, n): signed distance (in, negative inside) of point X from a plank's rounded
    box and its outward unit normal (global)."""
    r = plank["radius"]
    a = float(plank["m"] @ X) - plank["m_p0"]
    h = float(n_g @ X)
    q_a = abs(a) - (plank["half_width"] - r)
    q_h = abs(h) - (plank["height"] - r)
    o_a, o_h = max(q_a, 0.0), max(q_h, 0.0)
    o_norm = np.sqrt(o_a * o_a + o_h * o_h)
    dist = o_norm + min(max(q_a, q_h), 0.0) - r
    if o_norm > 1e-12:
        g_a, g_h = o_a / o_norm, o_h / o_norm
    elif q_a > q_h:
        g_a, g_h = 1.0, 0.0
    else:
        g_a, g_h = 0.0, 1.0
    n = _sign(a) * g_a * plank["m"] + _sign(h) * g_h * n_g
    return float(dist), n


# --------------------------------------------------------------------------- tire

def contact_frame(hub, veh):
    """(n, d, dist, rho_z): the contact normal and "down" direction, the hub's distance
    from the ground (in), and (listing normal) the vertical hub-to-ground offset (in)."""
    if veh["normal"] == "listing":
        c_z = -veh["tan_slope"] * hub[0]
        rho_z = c_z - hub[2]
        n = np.array([0.0, 0.0, -1.0]) if rho_z > 0 else np.array([0.0, 0.0, 1.0])
        return n, np.array([0.0, 0.0, 1.0]), abs(rho_z), rho_z
    n_g = veh["n_g"]
    return n_g, -n_g, float(hub @ n_g), None


def tire_shape(u_axle, d, veh):
    """(o, E): the undeformed tire's lowest point from the hub (in, global) and its
    extent below the hub along d (in), for the chosen shape."""
    R, r = veh["R"], veh["half_width"]
    if veh["shape"] == "sphere":
        return R * d, R
    u = u_axle / _norm(u_axle)
    c = float(u @ d)
    s = np.sqrt(max(0.0, 1.0 - c * c))
    e = (d - c * u) / s if not s < 1e-12 else np.zeros(3)
    if veh["shape"] == "torus":
        return (R - r) * e + r * d, (R - r) * s + r
    # a level disc (c = 0) stands on its tread's centre line; the point moves by r as soon
    # as it leans (a discontinuous force: integrators fall to first order there)
    sigma = float(np.sign(c))
    return R * e + r * sigma * u, R * s + r * abs(c)


def _deflection(hub, u_axle, veh):
    """(delta, n, d, o, E, rho_z) of a tire whose hub is at ``hub``."""
    n, d, dist, rho_z = contact_frame(hub, veh)
    o, E = tire_shape(u_axle, d, veh)
    return E - dist, n, d, o, E, rho_z


def tire_force(hub, v_hub, w_wheel, u_axle, veh):
    """Contact point, force and normal force of one tire on the plane (spec, "Tire contact").

    Parameters
    ----------
    hub, v_hub : (3,) array
        Hub position (in) and velocity (in/s), global (on a tilt table, the velocity
        relative to the plane's point at the contact point is taken here).
    w_wheel : (3,) array
        Angular velocity of the side's wheels, rad/s, global.
    u_axle : (3,) array
        The side's axle direction A u_bar_s, global.
    veh : dict
        As returned by ``vehicle_arrays`` (or ``terrain_at``).

    Returns
    -------
    rho : (3,) array
        Contact point from the hub, in.
    F : (3,) array
        Force of the ground on the tire, lbf; 0 off the ground.
    normal_force_lbf : float
        The reported normal force: f_n (ground normal) or -F_z (listing normal); 0 off
        the ground.
    in_contact : bool
        delta > 0 (and, unilateral, f_n > 0).
    stop_moment : (3,) array
        (C_s - C) x f_s n, the rim stop's moment beyond that of F at C, lbf*in.
    """
    delta, n, d, o, E, rho_z = _deflection(hub, u_axle, veh)
    if veh["normal"] == "listing":
        rho = np.array([o[0], o[1], rho_z])
    else:
        rho = o - delta * d
    if veh["tilt_rate"] != 0:  # the hub's velocity relative to the tilt table's point at C
        v_hub = v_hub - plane_velocity(hub + rho, veh)
    return _tire_law(v_hub, w_wheel, u_axle, n, delta, o, E, rho, veh)


def plank_tire_force(hub, v_hub, w_wheel, u_axle, plank, veh):
    """One tire against one plank (spec, "Planks on a tire"): as ``tire_force``, with the
    plank's dist and n at the hub and the tire's shape taken for d = -n."""
    dist, n = plank_distance(hub, plank, veh["n_g"])
    o, E = tire_shape(u_axle, -n, veh)
    delta = E - dist
    rho = o + delta * n
    return _tire_law(v_hub, w_wheel, u_axle, n, delta, o, E, rho, veh)


def _tire_law(v_hub, w_wheel, u_axle, n, delta, o, E, rho, veh):
    """The tire's normal force, rim stop and friction on a contact of normal n."""
    if not delta > 0:
        return rho, np.zeros(3), 0.0, False, np.zeros(3)

    v_n = float(n @ v_hub)
    f_t = veh["k"] * delta - veh["c"] * v_n
    if veh["unilateral"]:
        f_t = max(f_t, 0.0)
    # the rim: the tire's shape scaled about the hub by 1 - phi, touching at C_s = C - phi o_t
    phi = veh["delta_max"] / veh["R"]
    f_s = 0.0
    if veh["rim_stop"] and delta > phi * E:
        f_s = veh["k_s"] * (delta - phi * E) - veh["c_s"] * v_n
        if veh["unilateral"]:
            f_s = max(f_s, 0.0)
    o_t = o - (o @ n) * n
    stop_moment = cross(-phi * o_t, f_s * n)
    f_n = f_t + f_s

    # the spec's |w|^2 > threshold^2 (the listing's |w| > threshold, up to rounding)
    spinning = w_wheel @ w_wheel > veh["w_spin_min"] ** 2
    v_r = cross(w_wheel, rho) if spinning else cross(u_axle, rho)
    v_t = v_r - (v_r @ n) * n
    tread = cross(u_axle, n)
    tread_sq = float(tread @ tread)
    if veh["tread"] and tread_sq > 1e-12:
        # along the tread, u x n, at the tread's speed (a still tire: along +t, the
        # listing's still direction)
        t_dir = tread / np.sqrt(tread_sq)
        tau = -float(v_t @ t_dir)
        if spinning:
            roll_dir = t_dir if tau >= 0 else -t_dir
            V = abs(tau)
        else:
            roll_dir, V = t_dir, 0.0
    else:  # the listing's (also a tread tire lying flat on its side)
        v_t_sq = float(v_t @ v_t)
        roll_dir = -v_t / np.sqrt(v_t_sq) if not v_t_sq < 1e-24 else np.zeros(3)
        V = np.sqrt(v_t_sq) if spinning else 0.0
    lat_dir = cross(n, roll_dir)

    slip = V - float(v_hub @ roll_dir)
    v_l = float(v_hub @ lat_dir)
    # Octave's min([x 1]) ignores a NaN x, as np.fmin does
    mu_t = veh["mu"] * np.fmin(abs(slip) / veh["V_t"], 1.0)
    mu_l = veh["mu"] * np.fmin(abs(v_l) / veh["V_l"], 1.0)
    mu_rr = veh["mu_rr"] * np.fmin(V / veh["V_rr"], 1.0)
    f_r = mu_t * f_n * np.sign(slip) - mu_rr * f_n
    f_l = -mu_l * f_n * np.sign(v_l)
    F = f_n * n + f_r * roll_dir + f_l * lat_dir
    # SPEC: "f_n along the ground normal" read as f_n itself (F . n_g, since the rolling
    # and lateral directions are along the ground); the listing normal's is -F_z.
    reported = -F[2] if veh["normal"] == "listing" else f_n
    if veh["unilateral"] and not f_n > 0:  # clamped to 0: not pressing, not touching
        return rho, np.zeros(3), 0.0, False, np.zeros(3)
    return rho, F, float(reported), True, stop_moment


# --------------------------------------------------------------------------- hull

def hull_corner_force(P, v, veh):
    """Force of the plane on a hull corner at P moving at v (global; in, in/s), lbf."""
    n_g = veh["n_g"]
    if veh["tilt_rate"] != 0:  # relative to the tilt table's point at P
        v = v - plane_velocity(P, veh)
    return _hull_law(-float(P @ n_g), n_g, v, veh)


def plank_corner_force(P, v, plank, veh):
    """Force of a plank on a hull corner at P moving at v (global; in, in/s), lbf."""
    dist, n = plank_distance(P, plank, veh["n_g"])
    return _hull_law(-dist, n, v, veh)


def _hull_law(depth, n, v, veh):
    """Penalty spring-damper along n and regularized Coulomb friction, lbf."""
    if not depth > 0:
        return np.zeros(3)
    f = max(veh["k_h"] * depth - veh["c_h"] * float(v @ n), 0.0)
    v_t = v - (v @ n) * n
    return f * n - veh["mu_h"] * f * v_t / max(_norm(v_t), veh["V_h"])


# --------------------------------------------------------------------------- body

def _derivative(t, y, veh, plan_times_s, throttle_left, throttle_right, prev_angles, attitude):
    """The spec's state rates and outputs on a prepared vehicle and throttle table."""
    veh = terrain_at(veh, t)
    r_G = y[0:3]
    A, attitude_rate = _attitude_of(y, attitude)
    v_G, w = y[-8:-5], y[-5:-2]
    thd = y[-2:]

    u_body = veh["u_bar"]
    u_axle = [A @ u_body[0], A @ u_body[1]]
    w_global = A @ w
    w_wheels = [w_global + thd[0] * u_axle[0], w_global + thd[1] * u_axle[1]]

    forces, moments_G = [], []
    tau = [0.0, 0.0]
    normal_forces, contacts = {}, {}
    for j, tire in enumerate(TIRES):
        side = SPIN_SIDE[tire]
        arm = veh["sH"][j] - veh["sG"]
        hub = r_G + A @ arm
        v_hub = v_G + A @ cross(w, arm)
        contact = tire_force(hub, v_hub, w_wheels[side], u_axle[side], veh)
        normal_forces[tire], contacts[tire] = 0.0, False
        # the plane first, then each plank: contacts of their own whose forces add
        for rho, F, normal_force, in_contact, stop_moment in (
                contact, *(plank_tire_force(hub, v_hub, w_wheels[side], u_axle[side], plank, veh)
                           for plank in veh["planks"])):
            forces.append(F)
            moments_G.append(cross(hub + rho - r_G, F) + stop_moment)
            tau[side] = tau[side] + float(u_axle[side] @ (cross(rho, F) + stop_moment))
            normal_forces[tire] = normal_forces[tire] + normal_force
            contacts[tire] = contacts[tire] or in_contact

    if veh["hull"]:
        for s_k in veh["s_hull"]:
            arm = s_k - veh["sG"]
            P = r_G + A @ arm
            v = v_G + A @ cross(w, arm)
            for F in (hull_corner_force(P, v, veh),
                      *(plank_corner_force(P, v, plank, veh) for plank in veh["planks"])):
                forces.append(F)
                moments_G.append(cross(P - r_G, F))

    F_sum = forces[0]
    for F in forces[1:]:
        F_sum = F_sum + F
    M_G = moments_G[0]
    for M in moments_G[1:]:
        M_G = M_G + M

    tc = (np.interp(t, plan_times_s, throttle_left), np.interp(t, plan_times_s, throttle_right))
    if veh["torque_drive"]:  # the plan's value times the peak is the motor torque, in*lbf
        torque = [float(tc[s]) for s in (0, 1)]
    else:
        torque = [veh["T_max"] * (tc[s] - thd[s] / veh["w_max"]) for s in (0, 1)]
    net = [torque[s] + tau[s] for s in (0, 1)]

    gc = GC_LBM_IN_PER_LBF_S2
    Jc, Js = veh["Jc"], veh["Js"]
    moment_body = gc * (A.T @ M_G - net[0] * u_body[0] - net[1] * u_body[1])
    if veh["gyroscopic"]:
        h = angular_momentum_body(w, thd, veh)
        moment_body = moment_body - cross(w, h)
    wd = np.linalg.solve(Jc, moment_body)
    thdd = np.array([gc * net[s] / Js[s] for s in (0, 1)])
    if veh["gyroscopic"]:
        thdd = thdd - np.array([u_body[s] @ wd for s in (0, 1)])

    # the listing writes sumF2*32.174*12, evaluated left to right
    a_G = (F_sum * 32.174 * 12 + veh["m"] * veh["g"] * np.array([0.0, 0.0, 1.0])) / veh["m"]

    yd = np.concatenate([v_G, attitude_rate, thd, a_G, wd, thdd])

    if attitude == "quaternion":
        roll, pitch = reported_angles(A, prev_angles)
    else:
        # SPEC: the branch tracking is the quaternion variant's; the Euler-angle variant
        # reports its roll and pitch states, as the listing (and `thesis`) do.
        roll, pitch = float(y[3]), float(y[4])

    heading = np.array([A[0, 0], A[1, 0]])
    heading_norm = _norm(heading)
    # SPEC: the heading is (a11, a21) normalized for both attitudes (`thesis` reads the
    # yaw state; the two differ by a sign once |pitch| passes 90 deg). It is undefined
    # with the body x axis vertical; the forward speed and lateral acceleration are then 0.
    heading = heading / heading_norm if heading_norm > 0 else np.zeros(2)
    outputs = {
        "throttle_left": float(tc[0]), "throttle_right": float(tc[1]),
        "motor_torque_left_in_lbf": float(torque[0]), "motor_torque_right_in_lbf": float(torque[1]),
        **{f"normal_force_{tire}_lbf": normal_forces[tire] for tire in TIRES},
        **{f"contact_{tire}": 1.0 if contacts[tire] else 0.0 for tire in TIRES},
        "roll_rad": roll, "pitch_rad": pitch,
        "left_wheel_speed_rad_per_s": float(thd[0]), "right_wheel_speed_rad_per_s": float(thd[1]),
        "forward_speed_ips": float(heading[0] * v_G[0] + heading[1] * v_G[1]),
        "ground_speed_ips": float(np.sqrt(v_G[0] ** 2 + v_G[1] ** 2)),
        # toward the heading's right, (-h_y, h_x) with z down
        "lateral_accel_ips2": float(-heading[1] * a_G[0] + heading[0] * a_G[1]),
        "speed_sq_ips2": float(v_G @ v_G),
        "angular_speed_sq_rad2_per_s2": float(w @ w),
        "upright_cos": float(A[2, 2]),
    }
    return yd, outputs, (roll, pitch)


def derivative(t, y, params, plan_times_s, plan_left, plan_right, peak, prev_angles=(0.0, 0.0),
               attitude="quaternion"):
    """State derivative and outputs at time t (spec, "Rigid-body dynamics").

    Parameters
    ----------
    t : float
        Time, s.
    y : (17,) or (16,) array
        State (see the module docstring) for ``attitude`` "quaternion" or "euler_angles".
    params : dict
        {name: value} as ``sweeper.model.vehicle.vehicle_parameters(model="physical")``.
    plan_times_s, plan_left, plan_right : (P,) arrays
        Plan: breakpoint times (s) and entries as fractions of the peak.
    peak : float
        Peak multiplying the plan's entries: the throttle, or with ``drive`` = torque the
        motor torque (in*lbf).
    prev_angles : (2,) sequence
        (roll_rad, pitch_rad) reported at the previous derivative evaluation (the third
        return value of that call); (0, 0) at a rollout's start. Unused by "euler_angles",
        which reports its roll and pitch states.
    attitude : {"quaternion", "euler_angles"}

    Returns
    -------
    yd : array like y
        Time derivative of y (in/s, 1/s for the quaternion, rad/s, in/s^2, rad/s^2).
    outputs : dict
        ``layout.OUTPUT_FIELDS`` name -> float: throttles, motor torques (in*lbf),
        normal forces (lbf) and contact flags (1.0/0.0) of the tires, reported roll and
        pitch (rad), wheel speeds (rad/s), forward and ground speed, speed (in/s),
        lateral acceleration (in/s^2), angular speed (rad/s), upright cosine a33.
    angles : tuple
        (roll_rad, pitch_rad) reported, to pass as ``prev_angles`` to the next call.
    """
    _check_attitude(attitude)
    y = np.asarray(y, float)
    if y.shape != (N_STATES[attitude],):
        raise ValueError(f"state of attitude {attitude!r} must have {N_STATES[attitude]} values, "
                         f"got shape {y.shape}")
    return _derivative(t, y, vehicle_arrays(params), np.asarray(plan_times_s, float),
                       np.asarray(plan_left, float) * peak, np.asarray(plan_right, float) * peak,
                       prev_angles, attitude)


# --------------------------------------------------------------------------- initial state

def quaternion_product(a, b):
    """Hamilton product a b of quaternions (scalar first): A(a b) = A(a) A(b)."""
    a0, av = a[0], np.asarray(a[1:], float)
    b0, bv = b[0], np.asarray(b[1:], float)
    return np.concatenate([[a0 * b0 - av @ bv], a0 * bv + b0 * av + cross(av, bv)])


def roll_pitch_quaternion(phi, theta):
    """q(phi, theta) of z-y-x angles with yaw 0: Ry(theta) Rx(phi)."""
    return np.array([np.cos(phi / 2) * np.cos(theta / 2), np.sin(phi / 2) * np.cos(theta / 2),
                     np.cos(phi / 2) * np.sin(theta / 2), -np.sin(phi / 2) * np.sin(theta / 2)])


def initial_state(params, attitude="quaternion"):
    """Initial state (spec, "Initial state"), (17,) or (16,) array.

    Standing on the plane (``ground`` normal: n = n_g at t = 0) or level (``listing``:
    n = (0, 0, -1)): attitude A_p of z-y-x angles roll -asin(-n_y), pitch atan2(-n_x,
    -n_z), yaw 0; D at (R - m (-n_z)/(6k) + h0) n (h0 = ``initial_height_in``), G at
    D + A_p s_G; the body turned about G by ``initial_roll_deg`` and ``initial_pitch_deg``
    (z-y-x, yaw 0) relative to A_p, q = q_p q_u; angular velocity
    ``initial_w*_rad_per_s`` (body), everything else at rest.
    """
    _check_attitude(attitude)
    veh = vehicle_arrays(params)
    n = veh["n_g"] if veh["normal"] == "ground" else np.array([0.0, 0.0, -1.0])
    # SPEC: "body x along the plane's own x direction" is read as the formula given
    # (yaw 0): body x is the plane's line in the x-z plane, which is t1 (the projection
    # of x on the plane) only when the grade or the cross-slope is 0.
    phi_p = -np.arcsin(-n[1])
    theta_p = np.arctan2(-n[0], -n[2])
    q_p = roll_pitch_quaternion(phi_p, theta_p)
    A_p = quaternion_matrix(q_p)
    r_D = (veh["R"] - veh["m"] * (-n[2]) / (6 * veh["k"]) + params["initial_height_in"]) * n
    r_G = r_D + A_p @ veh["sG"]
    phi = params["initial_roll_deg"] / 180 * np.pi
    theta = params["initial_pitch_deg"] / 180 * np.pi
    q = quaternion_product(q_p, roll_pitch_quaternion(phi, theta))
    if attitude == "quaternion":
        orientation = q
    elif n[0] == 0 and n[1] == 0:  # level ground: the given angles themselves
        orientation = np.array([phi, theta, 0.0])
    else:
        A = quaternion_matrix(q)
        orientation = np.array([np.arctan2(A[2, 1], A[2, 2]),
                                np.arctan2(-A[2, 0], np.sqrt(A[2, 1] ** 2 + A[2, 2] ** 2)),
                                np.arctan2(A[1, 0], A[0, 0])])
    w = np.array([params["initial_wx_rad_per_s"], params["initial_wy_rad_per_s"],
                  params["initial_wz_rad_per_s"]])
    return np.concatenate([r_G, orientation, [0.0, 0.0], np.zeros(3), w, [0.0, 0.0]])


# --------------------------------------------------------------------------- rollout

def _normalized(y, attitude):
    if attitude == "quaternion":
        y = y.copy()
        y[3:7] = y[3:7] / np.sqrt(y[3:7] @ y[3:7])
    return y


def rollout(params, plan, peak, dt_s=0.001, n_steps=None, integrator="rk4", attitude="quaternion",
            y0=None):
    """One vehicle over ``0:dt:t_end`` with an integrator.

    Parameters
    ----------
    params : dict
        {name: value} as ``sweeper.model.vehicle.vehicle_parameters(model="physical")``.
    plan : sweeper.model.maneuvers.Plan
        Throttle plan; its entries are fractions of ``peak``.
    peak : float
        Peak throttle.
    dt_s : float
        Step, s.
    n_steps : int, optional
        Number of steps; default ``kernels.driver.steps_for(plan duration, dt_s)``.
    integrator : {"euler", "semi_implicit_euler", "rk4"}
        As ``kernels.reference.reference_rollout``: semi-implicit Euler steps the
        velocities first, then the positions (q included) with the position rates at
        the old positions and the new velocities; rk4 reads the throttle and clock at
        each stage. The quaternion is divided by its norm after every step.
    attitude : {"quaternion", "euler_angles"}
    y0 : array, optional
        Initial state; default ``initial_state(params, attitude)``.

    Returns
    -------
    states : (n + 1, n_states) array
        ``states[0]`` the initial state, ``states[i + 1]`` the state after the step
        made at t_i = i dt.
    outputs : dict
        Output name -> (n,) array, the outputs of the derivative at (t_i, states[i]).
        The reported angles track those reported at the previous step's start (the
        stages after a step's first do not report), from (0, 0).
    """
    _check_attitude(attitude)
    times, left, right = plan.as_arrays()
    n = steps_for(times[-1], dt_s) if n_steps is None else int(n_steps)
    veh = vehicle_arrays(params)
    throttle_left, throttle_right = left * peak, right * peak
    prev = [(0.0, 0.0)]

    def f(t, y, step_start=False):
        yd, out, angles = _derivative(t, y, veh, times, throttle_left, throttle_right, prev[0], attitude)
        if step_start:
            prev[0] = angles
        return yd, out

    n_pos = N_POSITIONS[attitude]
    y = initial_state(params, attitude) if y0 is None else np.asarray(y0, float).copy()
    states = np.empty((n + 1, y.size))
    outputs = None
    states[0] = y
    for i in range(n):
        t = i * dt_s
        k1, out = f(t, y, step_start=True)
        if outputs is None:
            outputs = {name: np.empty(n) for name in out}
        for name, value in out.items():
            outputs[name][i] = value
        if integrator == "euler":
            y = y + k1 * dt_s
        elif integrator == "semi_implicit_euler":
            v = y[n_pos:] + k1[n_pos:] * dt_s
            _, attitude_rate = _attitude_of(np.concatenate([y[:n_pos], v]), attitude)
            position_rate = np.concatenate([v[0:3], attitude_rate, v[-2:]])
            y = np.concatenate([y[:n_pos] + position_rate * dt_s, v])
        elif integrator == "rk4":
            k2, _ = f((i + 0.5) * dt_s, y + 0.5 * dt_s * k1)
            k3, _ = f((i + 0.5) * dt_s, y + 0.5 * dt_s * k2)
            k4, _ = f((i + 1.0) * dt_s, y + dt_s * k3)
            y = y + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        else:
            raise ValueError(f"unknown integrator {integrator!r}")
        y = _normalized(y, attitude)
        states[i + 1] = y
    if outputs is None:
        outputs = {}
    return states, outputs


# --------------------------------------------------------------------------- invariants

def angular_momentum_body(w, thd, veh):
    """h = Jc w + sum_s Js (u_bar_s . w + thd_s) u_bar_s, about G, body axes, lbm*in^2/s."""
    h = veh["Jc"] @ w
    for s in (0, 1):
        u = veh["u_bar"][s]
        h = h + veh["Js"][s] * (u @ w + thd[s]) * u
    return h


def kinetic_energy(y, params, attitude="quaternion"):
    """1/2 m |v_G|^2 + 1/2 w.Jc w + 1/2 sum_s Js (u_bar_s . w + thd_s)^2, lbm*in^2/s^2.

    (Divide by ``GC_LBM_IN_PER_LBF_S2`` for lbf*in.)
    """
    _check_attitude(attitude)
    veh = vehicle_arrays(params)
    y = np.asarray(y, float)
    v_G, w, thd = y[-8:-5], y[-5:-2], y[-2:]
    energy = 0.5 * veh["m"] * (v_G @ v_G) + 0.5 * w @ veh["Jc"] @ w
    for s in (0, 1):
        energy = energy + 0.5 * veh["Js"][s] * (veh["u_bar"][s] @ w + thd[s]) ** 2
    return float(energy)


def angular_momentum_global(y, params, attitude="quaternion"):
    """A h: the angular momentum about G of chassis and wheels, global axes, lbm*in^2/s."""
    _check_attitude(attitude)
    veh = vehicle_arrays(params)
    y = np.asarray(y, float)
    A, _ = _attitude_of(y, attitude)
    return A @ angular_momentum_body(y[-5:-2], y[-2:], veh)


def potential_energy(y, params, attitude="quaternion"):
    """Gravity, tire springs (rim stop included) and hull corner springs, lbm*in^2/s^2.

    -m g z_G, plus g_c k delta^2 / 2 for each tire with delta > 0 (and g_c k_s (delta -
    delta_s)^2 / 2 beyond delta_s with the rim stop on), plus g_c k_h delta_k^2 / 2 for each
    hull corner below the ground (with hull contact on).

    Its gradient is minus the spring forces (a conservative system with the dampers,
    friction and motors off) with the ``ground`` normal, any shape, any slope; and with
    the ``listing`` normal on flat ground with the hubs above it. With the listing
    normal on a slope the listing's vertical normal force is not the gradient of this
    energy (the ground point below the hub moves with H_x), and with a hub below the
    ground the listing's reversed normal pushes it further down: the value is then
    still defined but not conserved.

    The rim stop is a scaled copy of the tire whose force acts at its own contact point,
    so its energy k_s (delta - delta_s)^2 / 2 is exact for every shape too.

    The plane only, at t = 0: the planks' contacts are not included.
    """
    _check_attitude(attitude)
    veh = vehicle_arrays(params)
    y = np.asarray(y, float)
    gc = GC_LBM_IN_PER_LBF_S2
    r_G = y[0:3]
    A, _ = _attitude_of(y, attitude)
    energy = -veh["m"] * veh["g"] * r_G[2]
    for j, tire in enumerate(TIRES):
        hub = r_G + A @ (veh["sH"][j] - veh["sG"])
        delta, _, _, _, E, _ = _deflection(hub, A @ veh["u_bar"][SPIN_SIDE[tire]], veh)
        if delta > 0:
            energy = energy + gc * veh["k"] * delta ** 2 / 2
            delta_s = veh["delta_max"] * E / veh["R"]
            if veh["rim_stop"] and delta > delta_s:
                energy = energy + gc * veh["k_s"] * (delta - delta_s) ** 2 / 2
    if veh["hull"]:
        for s_k in veh["s_hull"]:
            depth = -float((r_G + A @ (s_k - veh["sG"])) @ veh["n_g"])
            if depth > 0:
                energy = energy + gc * veh["k_h"] * depth ** 2 / 2
    return float(energy)
