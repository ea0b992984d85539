"""Tire contact of the `physical` variants, one tire of one lane (docs/physical.md).

The listing's law (sixwh_tire.m) with its choices made options: the contact normal,
a unilateral normal force, a rim stop, and the tire's shape (sphere, torus, disc).
"""

import math

from numba import njit

from ...flags import FAST
from ...layout import LANES
from ..thesis.tire import friction_forces
from .layout import DERIVED, SIDE, P

_TINY_SQ = 1e-24
"""|v|^2 below which a direction is taken as undefined (in^2/s^2 or in^2)."""


@njit(inline="always", **FAST)
def side_shape(ux, uy, uz, dx, dz, radius, half_width, torus, disc):
    """The undeformed lowest point of a side's tires from their hubs, o (in, global), and
    the tire's extent below the hub E = o . d (in), for the unit axle (ux, uy, uz) and the
    unit "down" d = (dx, 0, dz). Sphere unless torus or disc is 1."""
    c = ux * dx + uz * dz
    s_sq = 1.0 - c * c
    s = math.sqrt(s_sq if s_sq > 0.0 else 0.0)
    inv_s = 1.0 / s if s > 1e-12 else 0.0
    ex = (dx - c * ux) * inv_s  # the wheel plane's down direction
    ey = (0.0 - c * uy) * inv_s
    ez = (dz - c * uz) * inv_s
    ring = radius - half_width
    sigma = (1.0 if c > 0.0 else 0.0) - (1.0 if c < 0.0 else 0.0)  # a level disc: its tread's centre
    # sphere R d; torus (R - r) e + r d; disc R e + r sigma u
    ox = radius * dx
    oy = 0.0
    oz = radius * dz
    extent = radius
    ox = ring * ex + half_width * dx if torus else ox
    oy = ring * ey if torus else oy
    oz = ring * ez + half_width * dz if torus else oz
    extent = ring * s + half_width if torus else extent
    ox = radius * ex + half_width * sigma * ux if disc else ox
    oy = radius * ey + half_width * sigma * uy if disc else oy
    oz = radius * ez + half_width * sigma * uz if disc else oz
    extent = radius * s + half_width * abs(c) if disc else extent
    return ox, oy, oz, extent


@njit(inline="always", **FAST)
def stop_arm(ox, oy, oz, ux, uy, uz, nx, nz, rim_fraction):
    """Moment (in) of a unit rim-stop force along the normal (nx, 0, nz), and its part along
    the axle u: the rim's contact point is C - rim_fraction o_t (o_t: o along the
    ground), so the force f_stop n there is f_stop n at C plus f_stop (-rim_fraction o_t x n)."""
    along_o = ox * nx + oz * nz
    sx = -rim_fraction * (ox - along_o * nx)
    sy = -rim_fraction * oy
    sz = -rim_fraction * (oz - along_o * nz)
    mx = sy * nz
    my = sz * nx - sx * nz
    mz = -sy * nx
    return mx, my, mz, ux * mx + uy * my + uz * mz


@njit(inline="always", **FAST)
def tire_contact(W, l, side_row, hx, hy, hz, vx, vy, vz):
    """Force of the ground on one tire and its lever from the hub, global frame (z down).

    Parameters: lane l of the work array, the first row of the tire's side (its axle,
    wheel angular velocity and shape, ``layout.SIDE``), the hub position H (in) and
    velocity (in/s). The tire's parameters and options are the lane's.

    Returns the force at the contact point C, fx, fy, fz (lbf), its lever rho = C - H
    (in), the rim stop's part of the normal force (lbf, signed for ``stop_arm``'s normal
    above the ground: it acts at the rim's contact point, not at C), the reported load
    (lbf) and whether the tire touches the ground.
    """
    wx = W[(side_row + SIDE.wheel_wx) * LANES + l]
    wy = W[(side_row + SIDE.wheel_wy) * LANES + l]
    wz = W[(side_row + SIDE.wheel_wz) * LANES + l]
    spinning = W[(side_row + SIDE.spinning) * LANES + l] != 0.0
    ux = W[(side_row + SIDE.axle_x) * LANES + l]
    uy = W[(side_row + SIDE.axle_y) * LANES + l]
    uz = W[(side_row + SIDE.axle_z) * LANES + l]
    ox = W[(side_row + SIDE.offset_x) * LANES + l]
    oy = W[(side_row + SIDE.offset_y) * LANES + l]
    oz = W[(side_row + SIDE.offset_z) * LANES + l]
    extent = W[(side_row + SIDE.extent_in) * LANES + l]
    ground_normal = W[DERIVED.ground_normal * LANES + l] != 0.0
    nx_g = W[DERIVED.normal_x * LANES + l]
    nz_g = W[DERIVED.normal_z * LANES + l]
    tan_slope = W[DERIVED.tan_slope * LANES + l]
    stiffness = W[P.tire_stiffness_lbf_per_in * LANES + l]
    damping = W[P.tire_damping_lbf_s_per_in * LANES + l]
    unilateral = W[DERIVED.unilateral * LANES + l] != 0.0
    rim_stop = W[DERIVED.rim_stop * LANES + l] != 0.0
    rim_fraction = W[DERIVED.rim_fraction * LANES + l]
    stop_stiffness = W[P.rim_stop_stiffness_lbf_per_in * LANES + l]
    stop_damping = W[P.rim_stop_damping_lbf_s_per_in * LANES + l]
    mu = W[P.tire_adhesion_coeff * LANES + l]
    mu_rr = W[P.tire_rolling_resistance_coeff * LANES + l]
    inv_vsat_trac = W[DERIVED.inv_vsat_trac * LANES + l]
    inv_vsat_lat = W[DERIVED.inv_vsat_lat * LANES + l]
    inv_vsat_rr = W[DERIVED.inv_vsat_rr * LANES + l]

    # the listing's frame: vertical, reversing when the hub is below the ground
    rho_z_listing = -tan_slope * hx - hz
    n_z_listing = -1.0 if rho_z_listing > 0.0 else 1.0
    dist_listing = abs(rho_z_listing)
    dist_ground = hx * nx_g + hz * nz_g  # the plane passes through the origin
    nx = nx_g if ground_normal else 0.0
    nz = nz_g if ground_normal else n_z_listing
    dist = dist_ground if ground_normal else dist_listing
    deflection = extent - dist
    in_contact = deflection > 0.0
    # C = P pushed back onto the plane (o - delta d), or the listing's vertical lever
    rx = ox + deflection * nx_g if ground_normal else ox
    ry = oy
    rz = oz + deflection * nz_g if ground_normal else rho_z_listing

    v_nor = nx * vx + nz * vz
    f_tire = stiffness * deflection - damping * v_nor
    f_tire = (f_tire if f_tire > 0.0 else 0.0) if unilateral else f_tire
    # the rim: the tire's shape scaled about the hub by 1 - rim_fraction
    stop = rim_fraction * extent
    f_stop = stop_stiffness * (deflection - stop) - stop_damping * v_nor
    f_stop = (f_stop if f_stop > 0.0 else 0.0) if unilateral else f_stop
    f_stop = f_stop if rim_stop & (deflection > stop) else 0.0
    f_nor = f_tire + f_stop
    # a unilateral tire whose force is clamped to 0 is not pressing on the ground: it is
    # leaving it faster than it springs back, so it does not count as touching
    in_contact = in_contact & ((not unilateral) | (f_nor > 0.0))

    # rolling direction: -(w x rho) along the ground (the axle's u x rho when still)
    ax = wx if spinning else ux
    ay = wy if spinning else uy
    az = wz if spinning else uz
    px = ay * rz - az * ry
    py = az * rx - ax * rz
    pz = ax * ry - ay * rx
    along_n = px * nx + pz * nz
    px = px - along_n * nx
    pz = pz - along_n * nz
    p_sq = px * px + py * py + pz * pz
    p_norm = math.sqrt(p_sq)
    inv_p = 1.0 / p_norm if p_sq > _TINY_SQ else 0.0
    r_x = -px * inv_p
    r_y = -py * inv_p
    r_z = -pz * inv_p
    v_roll = p_norm if spinning else 0.0
    # lateral = normal x rolling
    l_x = -nz * r_y
    l_y = nz * r_x - nx * r_z
    l_z = nx * r_y

    v_rol = r_x * vx + r_y * vy + r_z * vz
    v_lat = l_x * vx + l_y * vy + l_z * vz
    f_rol, f_lat = friction_forces(f_nor, v_roll - v_rol, v_lat, v_roll, mu, mu_rr, inv_vsat_trac,
                                   inv_vsat_lat, inv_vsat_rr)

    fx = f_nor * nx + f_rol * r_x + f_lat * l_x
    fy = f_rol * r_y + f_lat * l_y
    fz = f_nor * nz + f_rol * r_z + f_lat * l_z
    load = f_nor if ground_normal else -fz
    fx = fx if in_contact else 0.0
    fy = fy if in_contact else 0.0
    fz = fz if in_contact else 0.0
    load = load if in_contact else 0.0
    # stop_arm's moment is for the normal above the ground; the listing's reverses below it
    f_stop = f_stop if in_contact else 0.0
    return fx, fy, fz, rx, ry, rz, (f_stop if ground_normal else -n_z_listing * f_stop), load, in_contact
