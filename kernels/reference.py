"""Plain NumPy reference stepper of the faithful thesis model, one vehicle at a time.

Written for reading, not speed: it follows the listing (``sixwh_makeA.m``,
``sixwh_tire.m``, ``sixwh_yd.m``, ``sixwh_main03.m``) line by line with 3x3 matrices
and general 3-vectors, where the batch kernels work on scalars with the zeros of the
flat-ground geometry folded in. It shares nothing with ``body.py``, ``tire.py``,
``throttle.py`` or ``trig.py`` on purpose: it is the oracle the kernels are tested
against and the baseline the benchmarks measure.

Units are the listing's: inch, lbm, lbf, second, radian; z points down.

State vector (16,), in the listing's order: position of the mass center G (in,
global), Euler angles roll, pitch, yaw (rad, z-y-x), left and right wheel-triplet
angles (rad), velocity of G (in/s, global), body-fixed angular velocity (rad/s),
left and right wheel speeds (rad/s).
"""

import numpy as np

from .driver import steps_for
from .layout import GC_LBM_IN_PER_LBF_S2, TIRES

KEEP_NAMES = ("tcL", "tcR", "TmotorL_inlbf", "TmotorR_inlbf", *(f"fz{tire}_lbf" for tire in TIRES))
"""The listing's ``keep`` row: throttles, motor torques (in*lbf), global z force of each tire (lbf)."""


def skew(v):
    """Skew-symmetric matrix of a 3-vector, ``skew(v) @ u == cross(v, u)`` (skew_sym.m)."""
    return np.array([[0.0, -v[2], v[1]],
                     [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


def cross(a, b):
    """Cross product of two 3-vectors, as MATLAB's ``cross``.

    The same products and differences as ``np.cross``, which costs about 18 us per call
    on 3-vectors (it handles axes and broadcasting): 24 calls a step would make it most
    of this stepper's time.
    """
    return np.array([a[1] * b[2] - a[2] * b[1],
                     a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def unit(v):
    """v / |v| (unit.m)."""
    return v / np.linalg.norm(v)


def attitude(euler_rad, w_body_rps):
    """Attitude matrix, its derivative and the Euler angle rates (sixwh_makeA.m).

    Parameters
    ----------
    euler_rad : (3,) array
        Roll (about local x), pitch (intermediate y), yaw (global z), rad.
    w_body_rps : (3,) array
        Body-fixed angular velocity, rad/s.

    Returns
    -------
    A : (3, 3) array
        Body-to-global rotation, ``A = Az Ay Ax``.
    Ad : (3, 3) array
        Its time derivative ``A skew(w)``, 1/s.
    euler_rate_rps : (3,) array
        Time derivative of the Euler angles, rad/s; singular at pitch +-90 deg.
    """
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
    A = Az @ Ay @ Ax
    Ad = A @ skew(w_body_rps)
    T = np.array([[np.cos(theta_y), np.sin(theta_y) * np.sin(phi_x), np.sin(theta_y) * np.cos(phi_x)],
                  [0.0, np.cos(theta_y) * np.cos(phi_x), -np.cos(theta_y) * np.sin(phi_x)],
                  [0.0, np.sin(phi_x), np.cos(phi_x)]])
    T = T / np.cos(theta_y)
    return A, Ad, T @ w_body_rps


def vehicle_arrays(params):
    """The parameter dict as the vectors and matrices the listing uses.

    Parameters
    ----------
    params : dict
        {name: value} in ``layout.PARAM_NAMES`` names and units, as returned by
        ``sweeper.vehicle.vehicle_parameters``.

    Returns
    -------
    dict
        ``m2`` (lbm), ``J2`` (3x3, lbm*in^2), ``JL``, ``JR`` (lbm*in^2), ``sG`` (in, G from
        the design point D, body frame), ``sH`` (6x3, in, hubs from D, body frame, order
        ``layout.TIRES``), ``u_L``, ``u_R`` (axle directions, body frame), ``R``, ``k``,
        ``c`` (in, lbf/in, lbf*s/in), ``mu_s``, ``mu_rr``, ``V_max_trac``, ``V_max_lat``,
        ``V_max_rr`` (in/s), ``T_max`` (in*lbf), ``w_max`` (rad/s), ``gravity`` (3,
        in/s^2), ``tan_slope``.
    """
    p = params
    return {
        "m2": p["chassis_mass_lbm"],
        "J2": np.diag([p["chassis_roll_inertia_lbm_in2"], p["chassis_pitch_inertia_lbm_in2"],
                       p["chassis_yaw_inertia_lbm_in2"]]),
        "JL": p["left_wheels_inertia_lbm_in2"],
        "JR": p["right_wheels_inertia_lbm_in2"],
        "sG": np.array([p["cg_x_in"], p["cg_y_in"], p["cg_z_in"]]),
        "sH": np.array([[p[f"hub_{tire}_{axis}_in"] for axis in "xyz"] for tire in TIRES]),
        "u_L": np.array([p[f"left_axle_dir_{axis}"] for axis in "xyz"]),
        "u_R": np.array([p[f"right_axle_dir_{axis}"] for axis in "xyz"]),
        "R": p["tire_radius_in"],
        "k": p["tire_stiffness_lbf_per_in"],
        "c": p["tire_damping_lbf_s_per_in"],
        "mu_s": p["tire_adhesion_coeff"],
        "mu_rr": p["tire_rolling_resistance_coeff"],
        "V_max_trac": p["traction_saturation_slip_ips"],
        "V_max_lat": p["lateral_saturation_speed_ips"],
        "V_max_rr": p["rolling_resistance_saturation_speed_ips"],
        "T_max": p["motor_stall_torque_in_lbf"],
        "w_max": p["motor_no_load_speed_rpm"] * 2 * np.pi / 60,
        "gravity": p["gravity_ips2"] * np.array([0.0, 0.0, 1.0]),
        # Octave's tand(x) is tan(x/180 * pi)
        "tan_slope": np.tan(p["ground_slope_deg"] / 180 * np.pi),
        # sixwh_tire.m: below this |w| (rad/s) the rolling direction comes from the axle
        "w_spin_min": p["wheel_spin_threshold_rad_per_s"],
    }


def tire_force(r_hub, rd_hub, w_wheel, u_axle, veh):
    """Contact point and contact force of one tire, global frame (sixwh_tire.m).

    Parameters
    ----------
    r_hub, rd_hub : (3,) array
        Hub position (in) and velocity (in/s).
    w_wheel : (3,) array
        Wheel angular velocity, rad/s.
    u_axle : (3,) array
        Axle unit direction.
    veh : dict
        As returned by ``vehicle_arrays``.

    Returns
    -------
    r_contact : (3,) array
        Contact point, in: the hub projected straight down onto the ground
        z = -tan(slope) x.
    f_contact : (3,) array
        Force of the ground on the tire, lbf; zero when the hub is a radius or more
        above the ground.
    """
    r_contact = np.array([r_hub[0], r_hub[1], -veh["tan_slope"] * r_hub[0]])
    rho = r_contact - r_hub
    Re = np.linalg.norm(rho)
    if not Re < veh["R"]:
        return r_contact, np.zeros(3)

    if np.linalg.norm(w_wheel) > veh["w_spin_min"]:
        v_contact_wrt_hub = cross(w_wheel, rho)
        v_roll = np.linalg.norm(v_contact_wrt_hub)
    else:
        v_contact_wrt_hub = cross(u_axle, rho)
        v_roll = 0.0
    u_nor = -unit(rho)
    u_rol = -unit(v_contact_wrt_hub)
    u_lat = cross(u_nor, u_rol)

    v_nor = u_nor @ rd_hub
    v_rol = u_rol @ rd_hub
    v_lat = u_lat @ rd_hub

    slip = v_roll - v_rol
    # Octave's min([x 1]) ignores a NaN x, as np.fmin does
    mu_trac = veh["mu_s"] * np.fmin(abs(slip) / veh["V_max_trac"], 1.0)
    mu_lat = veh["mu_s"] * np.fmin(abs(v_lat) / veh["V_max_lat"], 1.0)
    mu_rr = veh["mu_rr"] * np.fmin(v_roll / veh["V_max_rr"], 1.0)

    f_nor = veh["k"] * (veh["R"] - Re) - veh["c"] * v_nor
    f_rol_trac = mu_trac * f_nor * np.sign(slip)
    f_rol_rr = -mu_rr * f_nor
    f_rol = f_rol_trac + f_rol_rr
    f_lat = -mu_lat * f_nor * np.sign(v_lat)
    return r_contact, f_nor * u_nor + f_rol * u_rol + f_lat * u_lat


def _derivative(t, y, veh, plan_times_s, throttle_left, throttle_right):
    """sixwh_yd.m on a prepared vehicle and throttle table (values already times the peak)."""
    rG, aG = y[0:3], y[3:6]
    rdG, wG_body = y[8:11], y[11:14]
    thdL, thdR = y[14], y[15]

    A, Ad, euler_rate = attitude(aG, wG_body)
    wG = A @ wG_body
    u_L = A @ veh["u_L"]
    u_R = A @ veh["u_R"]
    wL = wG + thdL * u_L
    wR = wG + thdR * u_R

    rD = rG - A @ veh["sG"]
    rdD = rdG - Ad @ veh["sG"]

    r_hubs, r_contacts, f_contacts = [], [], []
    for j, tire in enumerate(TIRES):
        r_hub = rD + A @ veh["sH"][j]
        rd_hub = rdD + Ad @ veh["sH"][j]
        left = tire.startswith("L")
        r_contact, f_contact = tire_force(r_hub, rd_hub, wL if left else wR, u_L if left else u_R, veh)
        r_hubs.append(r_hub)
        r_contacts.append(r_contact)
        f_contacts.append(f_contact)

    f = f_contacts
    sumF2 = f[0] + f[1] + f[2] + f[3] + f[4] + f[5]
    moments_G = [cross(r_contacts[j] - rG, f_contacts[j]) for j in range(6)]
    sumM2 = moments_G[0] + moments_G[1] + moments_G[2] + moments_G[3] + moments_G[4] + moments_G[5]
    moments_hub = [cross(r_contacts[j] - r_hubs[j], f_contacts[j]) for j in range(6)]
    sumML = moments_hub[0] + moments_hub[1] + moments_hub[2]
    sumMR = moments_hub[3] + moments_hub[4] + moments_hub[5]

    tcL = np.interp(t, plan_times_s, throttle_left)
    tcR = np.interp(t, plan_times_s, throttle_right)
    TmotorL = veh["T_max"] * (tcL - thdL / veh["w_max"])
    TmotorR = veh["T_max"] * (tcR - thdR / veh["w_max"])
    keep = np.array([tcL, tcR, TmotorL, TmotorR, *(f[2] for f in f_contacts)])

    gc = GC_LBM_IN_PER_LBF_S2
    # the listing drops motor.T_drag: every line using it is commented out
    netML = u_L @ sumML + TmotorL
    netMR = u_R @ sumMR + TmotorR
    thddL = gc * netML / veh["JL"]
    thddR = gc * netMR / veh["JR"]

    # no w x (J w) term, as in the listing
    netM2 = sumM2 - netML * u_L - netMR * u_R
    netM2_body = A.T @ netM2
    wdG_body = gc * np.linalg.inv(veh["J2"]) @ netM2_body

    # the listing writes sumF2*32.174*12, evaluated left to right
    rddG = (sumF2 * 32.174 * 12 + veh["m2"] * veh["gravity"]) / veh["m2"]

    yd = np.concatenate([rdG, euler_rate, [thdL, thdR], rddG, wdG_body, [thddL, thddR]])
    return yd, keep


def reference_derivative(t, y, params, plan_times_s, plan_left, plan_right, peak):
    """State derivative and the listing's ``keep`` values at time t (sixwh_yd.m).

    Parameters
    ----------
    t : float
        Time, s.
    y : (16,) array
        State in the listing's order and units (see the module docstring).
    params : dict
        {name: value} as returned by ``sweeper.vehicle.vehicle_parameters``.
    plan_times_s, plan_left, plan_right : (P,) arrays
        Throttle plan: breakpoint times (s, from 0, increasing) and left/right entries
        as fractions of the peak.
    peak : float
        Peak throttle multiplying the plan's entries (the listing's ``speed``).

    Returns
    -------
    yd : (16,) array
        Time derivative of y (in/s, rad/s, in/s^2, rad/s^2).
    keep : (10,) array
        Left and right throttle, left and right motor torque (in*lbf), and the global z
        component (z down, lbf) of the contact force on tires LF LM LA RF RM RA: negative
        pushes the vehicle up, exactly 0 off the ground (``KEEP_NAMES``).
    """
    times = np.asarray(plan_times_s, float)
    return _derivative(t, np.asarray(y, float), vehicle_arrays(params), times,
                       np.asarray(plan_left, float) * peak, np.asarray(plan_right, float) * peak)


def initial_state(params):
    """The listing's initial posture: level, at rest, every tire sunk by m/(6k), (16,) array.

    The design point D sits at the static ride height z_D = -R + m/(6k) (in, z down)
    and G at D + sG.
    """
    veh = vehicle_arrays(params)
    rD = np.array([0.0, 0.0, -veh["R"] + veh["m2"] / (6 * veh["k"])])
    A, Ad, _ = attitude(np.zeros(3), np.zeros(3))
    rG = rD + A @ veh["sG"]
    rdG = np.zeros(3) + Ad @ veh["sG"]
    return np.concatenate([rG, np.zeros(3), [0.0, 0.0], rdG, np.zeros(3), [0.0, 0.0]])


def reference_rollout(params, plan, peak, dt_s=0.001, n_steps=None, integrator="euler"):
    """One vehicle over the listing's time vector (sixwh_main03.m), with an integrator.

    Parameters
    ----------
    params : dict
        {name: value} as returned by ``sweeper.model.vehicle.vehicle_parameters``.
    plan : sweeper.model.maneuvers.Plan
        Throttle plan; its entries are fractions of ``peak``.
    peak : float
        Peak throttle (the listing's ``speed``).
    dt_s : float
        Step, s.
    n_steps : int, optional
        Number of steps; default ``kernels.driver.steps_for(plan duration, dt_s)``,
        the length of the listing's ``0:dt:t_end``.
    integrator : str
        "euler" (the listing's y = y + yd dt), "semi_implicit_euler" (velocities
        first, then positions from the new velocities) or "rk4" (classic Runge-Kutta,
        stages at t, t + dt/2, t + dt/2, t + dt, the throttle read at each).

    Returns
    -------
    states : (n + 1, 16) array
        ``states[0]`` is the initial state; ``states[i + 1]`` the state after the step
        made at t_i = i dt (s).
    keep : (n, 10) array
        The ``keep`` values of the derivative at (t_i, states[i]) (see ``reference_derivative``).
    """
    times, left, right = plan.as_arrays()
    n = steps_for(times[-1], dt_s) if n_steps is None else int(n_steps)
    veh = vehicle_arrays(params)
    throttle_left, throttle_right = left * peak, right * peak

    def f(t, y):
        return _derivative(t, y, veh, times, throttle_left, throttle_right)

    states = np.empty((n + 1, 16))
    keep = np.empty((n, len(KEEP_NAMES)))
    y = initial_state(params)
    states[0] = y
    for i in range(n):
        t = i * dt_s
        k1, keep[i] = f(t, y)
        if integrator == "euler":
            y = y + k1 * dt_s
        elif integrator == "semi_implicit_euler":
            v = y[8:] + k1[8:] * dt_s
            # position rates at the old positions and the new velocities
            _, _, euler_rate = attitude(y[3:6], v[3:6])
            q_rate = np.concatenate([v[0:3], euler_rate, v[6:8]])
            y = np.concatenate([y[:8] + q_rate * dt_s, v])
        elif integrator == "rk4":
            k2, _ = f((i + 0.5) * dt_s, y + 0.5 * dt_s * k1)
            k3, _ = f((i + 0.5) * dt_s, y + 0.5 * dt_s * k2)
            k4, _ = f((i + 1.0) * dt_s, y + dt_s * k3)
            y = y + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        else:
            raise ValueError(f"unknown integrator {integrator!r}")
        states[i + 1] = y
    return states, keep
