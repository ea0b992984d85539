"""Tire contact of the thesis model (listing ``sixwh_tire.m``), one tire of one lane."""

import math

from numba import njit

from ...flags import FAST
from ...select import select
from .terrain import ground_z_below


@njit(inline="always", **FAST)
def rolling_direction(wx, wy, wz, axle_x, axle_y, spin_threshold_sq):
    """Direction of w x rho for the vertical rho = (0, 0, rho_z) of every tire on one side.

    Parameters
    ----------
    wx, wy, wz : float
        Angular velocity of the side's wheels, rad/s, global.
    axle_x, axle_y : float
        Horizontal part of the axle's unit direction, used when the wheels are still.
    spin_threshold_sq : float
        Square of the angular speed (rad/s) below which the wheels count as still.

    Returns
    -------
    ux, uy : float
        Unit horizontal vector; w x rho = (ux, uy) * spin * rho_z for every tire of the side.
    spin : float
        |w x rho| / |rho_z|, rad/s; 0 when the wheels are still (the listing's Vroll = 0).

    Notes
    -----
    The listing normalizes w x rho tire by tire; since rho is vertical for every tire,
    the direction is shared by the side's three tires (rounding aside).
    """
    spinning = wx * wx + wy * wy + wz * wz > spin_threshold_sq
    ex = select(spinning, wy, axle_y)
    ey = select(spinning, -wx, -axle_x)
    norm = math.sqrt(ex * ex + ey * ey)
    inv_norm = 1.0 / norm
    return ex * inv_norm, ey * inv_norm, select(spinning, norm, 0.0)


@njit(inline="always", **FAST)
def friction_forces(f_nor, slip, v_lat, v_roll, mu, mu_rr, inv_vsat_trac, inv_vsat_lat, inv_vsat_rr):
    """The listing's friction law: rolling and lateral force (lbf) of a tire pressed by f_nor
    (lbf) with slip and lateral speed (in/s) and rolling speed v_roll (in/s). Each
    coefficient rises linearly with its speed and saturates at 1 / inv_vsat (in/s)."""
    # min([x 1]) as Octave computes it (a NaN x gives 1); sign(x) as MATLAB's
    mu_trac = abs(slip) * inv_vsat_trac
    mu_trac = mu * select(mu_trac < 1.0, mu_trac, 1.0)
    mu_lat = abs(v_lat) * inv_vsat_lat
    mu_lat = mu * select(mu_lat < 1.0, mu_lat, 1.0)
    mu_roll = v_roll * inv_vsat_rr
    mu_roll = mu_rr * select(mu_roll < 1.0, mu_roll, 1.0)
    sign_slip = select(slip > 0.0, 1.0, 0.0) - select(slip < 0.0, 1.0, 0.0)
    sign_lat = select(v_lat > 0.0, 1.0, 0.0) - select(v_lat < 0.0, 1.0, 0.0)
    f_rol = mu_trac * f_nor * sign_slip + (-(mu_roll * f_nor))
    f_lat = -mu_lat * f_nor * sign_lat
    return f_rol, f_lat


@njit(inline="always", **FAST)
def tire_contact(hub_x, hub_y, hub_z, hub_vx, hub_vy, hub_vz, roll_ux, roll_uy, spin,
                 radius, stiffness, damping, mu, mu_rr, inv_vsat_trac, inv_vsat_lat, inv_vsat_rr,
                 tan_slope):
    """Contact point height and contact force of one tire, global frame (z down).

    Parameters
    ----------
    hub_x, hub_y, hub_z : float
        Hub position, in.
    hub_vx, hub_vy, hub_vz : float
        Hub velocity, in/s.
    roll_ux, roll_uy, spin : float
        The side's ``rolling_direction``: unit direction and rate (rad/s) of w x rho.
    radius, stiffness, damping : float
        Tire radius (in), radial stiffness (lbf/in), radial damping (lbf*s/in).
    mu, mu_rr : float
        Adhesion and rolling-resistance coefficients.
    inv_vsat_trac, inv_vsat_lat, inv_vsat_rr : float
        Reciprocals (s/in) of the slip speeds at which traction, lateral force and rolling
        resistance saturate.
    tan_slope : float
        Tangent of the ground slope; the ground under x is at z = -tan_slope * x.

    Returns
    -------
    contact_z : float
        Height of the contact point (in, z down): the ground straight below the hub.
    fx, fy, fz : float
        Force of the ground on the tire, lbf; all zero when the hub is a radius or more
        above the ground.
    in_contact : bool

    Notes
    -----
    The contact point is the hub projected vertically onto the ground, so the tire
    normal is vertical even on the ramp (the listing's geometry). Normal force is
    spring-damper, k (R - Re) - c v_n, unclamped; traction, lateral and rolling
    resistance coefficients rise linearly with slip speed and saturate.
    """
    contact_z = ground_z_below(hub_x, tan_slope)
    rho_z = contact_z - hub_z  # rho = rC - rH = (0, 0, rho_z)
    rolling_radius = abs(rho_z)
    in_contact = rolling_radius < radius

    # normal (ground to hub) -rho/|rho| = (0, 0, n_z); rolling direction -(w x rho)/|w x rho|
    # = n_z (roll_ux, roll_uy); lateral = normal x rolling = (-roll_uy, roll_ux)
    n_z = select(rho_z > 0.0, -1.0, 1.0)
    r_x = n_z * roll_ux
    r_y = n_z * roll_uy
    v_roll = rolling_radius * spin

    v_nor = n_z * hub_vz
    v_rol = r_x * hub_vx + r_y * hub_vy
    v_lat = roll_ux * hub_vy - roll_uy * hub_vx

    f_nor = stiffness * (radius - rolling_radius) - damping * v_nor
    f_rol, f_lat = friction_forces(f_nor, v_roll - v_rol, v_lat, v_roll, mu, mu_rr, inv_vsat_trac,
                                   inv_vsat_lat, inv_vsat_rr)

    fx = f_rol * r_x - f_lat * roll_uy
    fy = f_rol * r_y + f_lat * roll_ux
    fz = f_nor * n_z
    if not in_contact:
        fx = 0.0
        fy = 0.0
        fz = 0.0
    return contact_z, fx, fy, fz, in_contact
