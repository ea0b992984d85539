"""Tire contact of the `physical` variants, one tire of one lane (docs/physical.md).

The listing's law (sixwh_tire.m) with its choices made options: the contact normal,
a unilateral normal force, a rim stop, and the tire's shape (sphere, torus, disc).
"""

import math

from numba import njit

from ...flags import EXACT, FAST
from ...layout import LANES
from ...select import select
from ..thesis.tire import friction_forces
from .layout import DERIVED, HEIGHTFIELD_SURFACE, SIDE, P
from .terrain import heightfield_cell_slopes, plank_distance, plank_exists

_TINY_SQ = 1e-24
"""|v|^2 below which a direction is taken as undefined (in^2/s^2 or in^2)."""


@njit(inline="always", **FAST)
def side_shape(ux, uy, uz, dx, dy, dz, a, b, g):
    """The undeformed lowest point of a side's tires from their hubs, o (in, global), and
    the tire's extent below the hub E = o . d (in), for the unit axle (ux, uy, uz), the
    unit "down" (dx, dy, dz) and the tire shape's coefficients a, b, g (in,
    ``shape_coefficients``). Also s^2 = 1 - (u . d)^2 and 1 / s (0 where s <= 1e-12):
    s = |u x d|, the length of the tread's direction."""
    c = ux * dx + uy * dy + uz * dz
    s_sq = 1.0 - c * c
    s = math.sqrt(select(s_sq > 0.0, s_sq, 0.0))
    inv_s = select(s > 1e-12, 1.0 / s, 0.0)
    ox, oy, oz, extent = shape_point(ux, uy, uz, dx, dy, dz, c, s, inv_s, a, b, g)
    return ox, oy, oz, extent, s_sq, inv_s


@njit(inline="always", **FAST)
def slope_shape(ux, uy, uz, dh_dx, dh_dy, a, b, g):
    """``side_shape`` for the "down" of a surface z = -h(x, y) with slopes dh/dx, dh/dy:
    d = (dh/dx, dh/dy, 1) / m, m = sqrt(1 + |grad h|^2). Returns o, E, s^2, 1 / s as
    ``side_shape`` does, and 1 / m (``slope_roots``, then ``shape_on_slope``)."""
    c, s, inv_s, inv_m = slope_roots(ux, uy, uz, dh_dx, dh_dy)
    return shape_on_slope(ux, uy, uz, dh_dx, dh_dy, c, s, inv_s, inv_m, a, b, g)


@njit(inline="always", **FAST)
def slope_roots(ux, uy, uz, dh_dx, dh_dy):
    """For the unit axle u and the "down" d = (dh/dx, dh/dy, 1) / m of a surface
    z = -h(x, y), m = sqrt(1 + |grad h|^2): c = u . d, s = |u x d|, 1 / s (0 where
    s <= 1e-12: no tread direction) and 1 / m.

    m s = sqrt(m^2 - (u . (dh/dx, dh/dy, 1))^2), so 1 / m and 1 / s come from two square
    roots and one division, 1 / (m (m s)), where ``side_shape`` after normalizing d takes
    two of each."""
    q = 1.0 + dh_dx * dh_dx + dh_dy * dh_dy
    b = ux * dh_dx + uy * dh_dy + uz  # m (u . d)
    a = q - b * b                     # (m s)^2
    m = math.sqrt(q)
    ms = math.sqrt(select(a > 0.0, a, 0.0))
    lying = ms <= 1e-12 * m           # s <= 1e-12: no tread direction
    w = 1.0 / (m * select(lying, 1.0, ms))
    inv_m = select(lying, w, ms * w)
    inv_s = select(lying, 0.0, q * w)
    return b * inv_m, ms * inv_m, inv_s, inv_m


@njit(inline="always", **FAST)
def shape_on_slope(ux, uy, uz, dh_dx, dh_dy, c, s, inv_s, inv_m, a, b, g):
    """``slope_shape`` from ``slope_roots``' c, s, 1 / s and 1 / m."""
    dx = dh_dx * inv_m
    dy = dh_dy * inv_m
    dz = inv_m
    ox, oy, oz, extent = shape_point(ux, uy, uz, dx, dy, dz, c, s, inv_s, a, b, g)
    return ox, oy, oz, extent, s * s, inv_s, inv_m


@njit(inline="always", **EXACT)  # a lane's start computes them once
def shape_coefficients(radius, half_width, torus, disc):
    """The coefficients a, b, g (in) of a tire's shape (``shape_point``) for its radius R
    and half width r (in): sphere (0, R, 0) unless torus, (R - r, r, 0), or disc, (R, 0, r)."""
    if torus:
        return radius - half_width, half_width, 0.0
    if disc:
        return radius, 0.0, half_width
    return 0.0, radius, 0.0


@njit(inline="always", **FAST)
def shape_point(ux, uy, uz, dx, dy, dz, c, s, inv_s, a, b, g):
    """o and E of ``side_shape`` from c = u . d, s = |u x d| and 1 / s: a tire's lowest
    point from its hub is o = a e + b d + g sigma u, for the wheel plane's down direction
    e = (d - c u) / s and sigma = sign(c) (a level disc: its tread's centre), and
    E = o . d = a s + b + g |c|, for the shape's coefficients (``shape_coefficients``)."""
    ex = (dx - c * ux) * inv_s
    ey = (dy - c * uy) * inv_s
    ez = (dz - c * uz) * inv_s
    g_sigma = select(c > 0.0, g, 0.0) - select(c < 0.0, g, 0.0)
    ox = a * ex + b * dx + g_sigma * ux
    oy = a * ey + b * dy + g_sigma * uy
    oz = a * ez + b * dz + g_sigma * uz
    extent = a * s + b + g * abs(c)
    return ox, oy, oz, extent


@njit(inline="always", **FAST)
def stop_arm(ox, oy, oz, ux, uy, uz, nx, ny, nz, rim_fraction):
    """Moment (in) of a unit rim-stop force along the normal n, and its part along the
    axle u: the rim's contact point is C - rim_fraction o_t (o_t: o along the ground),
    so the force f_stop n there is f_stop n at C plus f_stop (-rim_fraction o_t x n),
    and o_t x n = o x n (o's part along n is parallel to n)."""
    mx = -rim_fraction * (oy * nz - oz * ny)
    my = -rim_fraction * (oz * nx - ox * nz)
    mz = -rim_fraction * (ox * ny - oy * nx)
    return mx, my, mz, ux * mx + uy * my + uz * mz


@njit(inline="always", **FAST)
def contact_force(W, l, side_row, vx, vy, vz, nx, ny, nz, deflection, rx, ry, rz, extent, tx, ty, tz,
                  inv_t, listing_direction):
    """The listing's tire law at one contact: normal force along the unit normal n (lbf,
    its damper on the hub's velocity v along n, in/s), the rim stop, and the listing's
    friction in the plane normal to n, for a tire of the side starting at ``side_row``
    deflected by ``deflection`` (in) with its contact point at rho = (rx, ry, rz) from
    the hub (in, global) and extent ``extent`` (in) below the hub along -n. t is the
    tread's direction u x n (either sign) and inv_t 1 / |t| (``tread_direction``).
    ``listing_direction`` (a constant) False: no lane of the block rolls along the
    listing's direction (each has the tread option and a tread direction), so its norm,
    a square root and a division per tire, is not computed.

    Returns the force (lbf, global), the rim stop's part of the normal force (lbf; it
    acts at the rim's contact point), the normal force (lbf) and whether it touches.
    """
    wx = W[(side_row + SIDE.wheel_wx) * LANES + l]
    wy = W[(side_row + SIDE.wheel_wy) * LANES + l]
    wz = W[(side_row + SIDE.wheel_wz) * LANES + l]
    spinning = W[(side_row + SIDE.spinning) * LANES + l] != 0.0
    ux = W[(side_row + SIDE.axle_x) * LANES + l]
    uy = W[(side_row + SIDE.axle_y) * LANES + l]
    uz = W[(side_row + SIDE.axle_z) * LANES + l]
    stiffness = W[P.tire_stiffness_lbf_per_in * LANES + l]
    damping = W[P.tire_damping_lbf_s_per_in * LANES + l]
    unilateral = W[DERIVED.unilateral * LANES + l] != 0.0
    rim_stop = W[DERIVED.rim_stop * LANES + l] != 0.0
    rim_fraction = W[DERIVED.rim_fraction * LANES + l]
    stop_stiffness = W[P.rim_stop_stiffness_lbf_per_in * LANES + l]
    stop_damping = W[P.rim_stop_damping_lbf_s_per_in * LANES + l]
    mu = W[DERIVED.tire_mu * LANES + l]
    mu_rr = W[P.tire_rolling_resistance_coeff * LANES + l]
    inv_vsat_trac = W[DERIVED.inv_vsat_trac * LANES + l]
    inv_vsat_lat = W[DERIVED.inv_vsat_lat * LANES + l]
    inv_vsat_rr = W[DERIVED.inv_vsat_rr * LANES + l]

    in_contact = deflection > 0.0
    v_nor = nx * vx + ny * vy + nz * vz
    f_tire = stiffness * deflection - damping * v_nor
    f_tire = select(unilateral, select(f_tire > 0.0, f_tire, 0.0), f_tire)
    # the rim: the tire's shape scaled about the hub by 1 - rim_fraction
    stop = rim_fraction * extent
    f_stop = stop_stiffness * (deflection - stop) - stop_damping * v_nor
    f_stop = select(unilateral, select(f_stop > 0.0, f_stop, 0.0), f_stop)
    f_stop = select(rim_stop & (deflection > stop), f_stop, 0.0)
    f_nor = f_tire + f_stop
    # a unilateral tire whose force is clamped to 0 is not pressing on the ground: it is
    # leaving it faster than it springs back, so it does not count as touching
    in_contact = in_contact & ((not unilateral) | (f_nor > 0.0))

    # rolling direction, listing: -(w x rho) along the ground (the axle's u x rho when
    # still), so a chassis turning about any axis rolls its wheels that way
    ax = select(spinning, wx, ux)
    ay = select(spinning, wy, uy)
    az = select(spinning, wz, uz)
    px = ay * rz - az * ry
    py = az * rx - ax * rz
    pz = ax * ry - ay * rx
    # tread: the tire rolls only along its tread, t = u x n, at the tread's speed
    # -(w x rho) . t (t . n = 0, so w x rho's part along n does not count), the sign
    # choosing +-t (a tire lying on its side, |u x n| ~ 0, keeps the listing's direction)
    tread_speed = -(px * tx + py * ty + pz * tz) * inv_t
    sign_t = select(tread_speed < 0.0, -inv_t, inv_t)  # so +-t gives the same r below
    # listing: along w x rho projected on the ground; computed only where some lane of
    # the block needs it, and a tread lane's values do not depend on whether it is (the
    # choice below stays in either kind of block: without it LLVM fuses the tread's
    # multiplies and adds differently)
    p_norm = 0.0
    inv_p = 0.0
    if listing_direction:
        along_n = px * nx + py * ny + pz * nz
        px = px - along_n * nx
        py = py - along_n * ny
        pz = pz - along_n * nz
        p_sq = px * px + py * py + pz * pz
        p_norm = math.sqrt(p_sq)
        inv_p = select(p_sq > _TINY_SQ, 1.0 / p_norm, 0.0)
    r_x = -px * inv_p
    r_y = -py * inv_p
    r_z = -pz * inv_p
    v_roll = select(spinning, p_norm, 0.0)
    tread = (W[DERIVED.tread_rolling * LANES + l] != 0.0) & (inv_t > 0.0)
    r_x = select(tread, tx * sign_t, r_x)
    r_y = select(tread, ty * sign_t, r_y)
    r_z = select(tread, tz * sign_t, r_z)
    v_roll = select(tread, select(spinning, abs(tread_speed), 0.0), v_roll)
    # lateral = normal x rolling
    l_x = ny * r_z - nz * r_y
    l_y = nz * r_x - nx * r_z
    l_z = nx * r_y - ny * r_x

    v_rol = r_x * vx + r_y * vy + r_z * vz
    v_lat = l_x * vx + l_y * vy + l_z * vz
    f_rol, f_lat = friction_forces(f_nor, v_roll - v_rol, v_lat, v_roll, mu, mu_rr, inv_vsat_trac,
                                   inv_vsat_lat, inv_vsat_rr)

    fx = f_nor * nx + f_rol * r_x + f_lat * l_x
    fy = f_nor * ny + f_rol * r_y + f_lat * l_y
    fz = f_nor * nz + f_rol * r_z + f_lat * l_z
    fx = select(in_contact, fx, 0.0)
    fy = select(in_contact, fy, 0.0)
    fz = select(in_contact, fz, 0.0)
    f_stop = select(in_contact, f_stop, 0.0)
    f_nor = select(in_contact, f_nor, 0.0)
    return fx, fy, fz, f_stop, f_nor, in_contact


@njit(inline="always", **FAST)
def tread_direction(ux, uy, uz, nx, ny, nz, s_sq, inv_s):
    """The tread's direction t = u x n for the unit axle u and ground normal n, and 1 / |t|
    (0 where |t|^2 <= 1e-12: a tire lying on its side, which keeps the listing's
    rolling direction), from ``side_shape``'s s^2 and 1 / s for d = -n: |u x n| = s."""
    tx = uy * nz - uz * ny
    ty = uz * nx - ux * nz
    tz = ux * ny - uy * nx
    return tx, ty, tz, select(s_sq > 1e-12, inv_s, 0.0)


@njit(inline="always", **FAST)
def tire_contact(W, l, side_row, hx, hy, hz, vx, vy, vz, listing):
    """Force of the ground plane on one tire and its lever from the hub, global frame (z down).

    Parameters: lane l of the work array, the first row of the tire's side (its axle,
    wheel angular velocity and shape, ``layout.SIDE``), the hub position H (in) and
    velocity (in/s). The tire's parameters and options are the lane's.

    Returns the force at the contact point C, fx, fy, fz (lbf), its lever rho = C - H
    (in), the rim stop's part of the normal force (lbf, signed for ``stop_arm``'s normal
    above the ground: it acts at the rim's contact point, not at C), the reported load
    (lbf) and whether the tire touches the ground.

    ``listing`` (a constant) False: no lane of the block takes any of the listing's
    choices here (its vertical normal, its rolling direction: ``contact_force``) or
    drives on the heightfield, so their selections are not computed; a lane that takes
    none of them gets the same values either way.
    """
    ox = W[(side_row + SIDE.offset_x) * LANES + l]
    oy = W[(side_row + SIDE.offset_y) * LANES + l]
    oz = W[(side_row + SIDE.offset_z) * LANES + l]
    extent = W[(side_row + SIDE.extent_in) * LANES + l]
    ground_normal = W[DERIVED.ground_normal * LANES + l] != 0.0
    nx_g = W[DERIVED.normal_x * LANES + l]
    ny_g = W[DERIVED.normal_y * LANES + l]
    nz_g = W[DERIVED.normal_z * LANES + l]
    tan_slope = W[DERIVED.tan_slope * LANES + l]

    dist_ground = hx * nx_g + hy * ny_g + hz * nz_g  # the plane passes through the origin
    nx, ny, nz = nx_g, ny_g, nz_g
    deflection = extent - dist_ground
    # C = P pushed back onto the plane (o - delta d)
    rx = ox + deflection * nx_g
    ry = oy + deflection * ny_g
    rz = oz + deflection * nz_g
    n_z_listing = 1.0
    if listing:
        # the listing's frame: vertical, reversing when the hub is below the ground (its
        # ground has no cross-slope: check_parameters), and its vertical lever; chosen
        # after the ground's values are computed as above, so that a lane on the ground
        # gets the same bits here as in a block that has no listing lane (LLVM fuses
        # multiplies and adds differently across a choice)
        rho_z_listing = -tan_slope * hx - hz
        n_z_listing = select(rho_z_listing > 0.0, -1.0, 1.0)
        nx = select(ground_normal, nx_g, 0.0)
        ny = select(ground_normal, ny_g, 0.0)
        nz = select(ground_normal, nz_g, n_z_listing)
        deflection = select(ground_normal, deflection, extent - abs(rho_z_listing))
        rx = select(ground_normal, rx, ox)
        ry = select(ground_normal, ry, oy)
        rz = select(ground_normal, rz, rho_z_listing)
        deflection = select(W[DERIVED.heightfield * LANES + l] != 0.0, -1.0, deflection)  # no plane there
    # a tilt table's surface at C moves at w_t (0, C_z, -C_y) (it turns by -w_t about x):
    # the contact feels the hub's velocity relative to it
    tilt_rate = W[DERIVED.tilt_rate_rad_per_s * LANES + l]
    vy = vy - tilt_rate * (hz + rz)
    vz = vz + tilt_rate * (hy + ry)
    # the side's tread direction on the plane (``kinematics``): the listing's vertical
    # normal, which reverses below the ground, gives -t or t, and either gives the same
    # rolling direction and speed
    fx, fy, fz, f_stop, f_nor, in_contact = contact_force(
        W, l, side_row, vx, vy, vz, nx, ny, nz, deflection, rx, ry, rz, extent,
        W[(side_row + SIDE.tread_x) * LANES + l], W[(side_row + SIDE.tread_y) * LANES + l],
        W[(side_row + SIDE.tread_z) * LANES + l], W[(side_row + SIDE.inv_tread) * LANES + l],
        listing)
    if not listing:
        return fx, fy, fz, rx, ry, rz, f_stop, f_nor, in_contact
    load = select(ground_normal, f_nor, -fz)
    # stop_arm's moment is for the normal above the ground; the listing's reverses below it
    return fx, fy, fz, rx, ry, rz, select(ground_normal, f_stop, -n_z_listing * f_stop), load, in_contact


@njit(inline="always", **FAST)
def surface_tire_contact(W, l, side_row, distance, nx, ny, nz, exists, vx, vy, vz, listing_direction):
    """Force of a surface on one tire, for the hub's signed distance ``distance`` (in)
    from it and the surface's outward unit normal n at its point nearest the hub.

    The tire's contact point is its shape's lowest point along -n pushed back by the
    deflection (exact for the sphere, and for an upright torus or disc meeting an edge
    along its axle; see docs/physical.md). Returns the force (lbf), its moment about
    the hub (in*lbf), both global, and the normal force (lbf); zero unless ``exists``.
    ``listing_direction``: see ``contact_force``.
    """
    ox, oy, oz, extent, s_sq, inv_s = side_shape(
        W[(side_row + SIDE.axle_x) * LANES + l], W[(side_row + SIDE.axle_y) * LANES + l],
        W[(side_row + SIDE.axle_z) * LANES + l], -nx, -ny, -nz, W[DERIVED.shape_plane_in * LANES + l],
        W[DERIVED.shape_down_in * LANES + l], W[DERIVED.shape_axle_in * LANES + l])
    return shaped_contact(W, l, side_row, distance, nx, ny, nz, exists, vx, vy, vz, ox, oy, oz, extent,
                          s_sq, inv_s, listing_direction)


@njit(inline="always", **FAST)
def shaped_contact(W, l, side_row, distance, nx, ny, nz, exists, vx, vy, vz, ox, oy, oz, extent, s_sq,
                   inv_s, listing_direction):
    """``surface_tire_contact`` for the tire's shape on the surface (``side_shape`` with
    d = -n) already found."""
    tx, ty, tz, inv_t, arm_x, arm_y, arm_z = surface_frame(
        W[(side_row + SIDE.axle_x) * LANES + l], W[(side_row + SIDE.axle_y) * LANES + l],
        W[(side_row + SIDE.axle_z) * LANES + l], nx, ny, nz, ox, oy, oz, s_sq, inv_s,
        W[DERIVED.rim_fraction * LANES + l])
    return framed_contact(W, l, side_row, distance, nx, ny, nz, exists, vx, vy, vz, ox, oy, oz, extent,
                          tx, ty, tz, inv_t, arm_x, arm_y, arm_z, listing_direction)


@njit(inline="always", **FAST)
def surface_frame(ux, uy, uz, nx, ny, nz, ox, oy, oz, s_sq, inv_s, rim_fraction):
    """For a tire with the unit axle u whose shape o (in) on a surface with the unit
    normal n is known (``side_shape``'s o, s^2 and 1 / s for d = -n): the tread's
    direction t and 1 / |t| (``tread_direction``) and the rim stop's moment arm (in,
    ``stop_arm``)."""
    tx, ty, tz, inv_t = tread_direction(ux, uy, uz, nx, ny, nz, s_sq, inv_s)
    arm_x, arm_y, arm_z, _ = stop_arm(ox, oy, oz, ux, uy, uz, nx, ny, nz, rim_fraction)
    return tx, ty, tz, inv_t, arm_x, arm_y, arm_z


@njit(inline="always", **FAST)
def framed_contact(W, l, side_row, distance, nx, ny, nz, exists, vx, vy, vz, ox, oy, oz, extent, tx, ty,
                   tz, inv_t, arm_x, arm_y, arm_z, listing_direction):
    """``shaped_contact`` for the tire's frame on the surface (``surface_frame``) already found."""
    deflection = extent - distance
    deflection = select(exists, deflection, -1.0)
    rx = ox + deflection * nx
    ry = oy + deflection * ny
    rz = oz + deflection * nz
    fx, fy, fz, f_stop, f_nor, in_contact = contact_force(W, l, side_row, vx, vy, vz, nx, ny, nz,
                                                          deflection, rx, ry, rz, extent, tx, ty, tz, inv_t,
                                                          listing_direction)
    mx = (ry * fz - rz * fy) + f_stop * arm_x
    my = (rz * fx - rx * fz) + f_stop * arm_y
    mz = (rx * fy - ry * fx) + f_stop * arm_z
    return fx, fy, fz, mx, my, mz, f_nor, in_contact


@njit(inline="always", **FAST)
def plank_tire_contact(W, l, side_row, plank, hx, hy, hz, vx, vy, vz):
    """Force of plank ``plank`` on one tire with its hub at H (in) moving at v (in/s),
    global (the plane's part is ``tire_contact``'s): ``surface_tire_contact`` with the
    plank's distance and normal at the hub; zero where the plank is not the lane's."""
    distance, nx, ny, nz = plank_distance(W, l, plank, hx, hy, hz)
    return surface_tire_contact(W, l, side_row, distance, nx, ny, nz,
                                plank_exists(W, l, plank), vx, vy, vz, True)


@njit(inline="always", **FAST)
def heightfield_tire_roots(W, l, side_row, inv_spacing, tire):
    """The heightfield's height and slopes below tire ``tire``'s hub, whose cell is in rows
    HEIGHTFIELD_CELL and its corners in the tire's corner slot (``terrain.heightfield_cell``,
    ``heightfield_corners``), and the tire's ``slope_roots`` there, into rows
    HEIGHTFIELD_SURFACE, for the grid's 1 / spacing (1/in). A lane loop of its own: little
    in it waits on the roots, so a core overlaps their latency across lanes, where in one
    loop with the tire's shape and frame, whose every value waits on them, it did not
    (that loop took 36 ns per four lanes, its samples on the instructions waiting for the
    roots, on the AMD EPYC of 2026-12-17)."""
    h, dh_dx, dh_dy = heightfield_cell_slopes(W, l, inv_spacing, tire)
    c, s, inv_s, inv_m = slope_roots(W[(side_row + SIDE.axle_x) * LANES + l], W[(side_row + SIDE.axle_y) * LANES + l],
                                     W[(side_row + SIDE.axle_z) * LANES + l], dh_dx, dh_dy)
    W[HEIGHTFIELD_SURFACE.height_in * LANES + l] = h
    W[HEIGHTFIELD_SURFACE.dh_dx * LANES + l] = dh_dx
    W[HEIGHTFIELD_SURFACE.dh_dy * LANES + l] = dh_dy
    W[HEIGHTFIELD_SURFACE.axle_cos * LANES + l] = c
    W[HEIGHTFIELD_SURFACE.axle_sin * LANES + l] = s
    W[HEIGHTFIELD_SURFACE.inv_axle_sin * LANES + l] = inv_s
    W[HEIGHTFIELD_SURFACE.inv_slope_norm * LANES + l] = inv_m


@njit(inline="always", **FAST)
def heightfield_tire_surface(W, l, side_row, hz):
    """The heightfield's tangent plane below one tire's hub, at height z = hz (in, global,
    z down), the tire's shape on it (``shape_on_slope``) and 1 / |t| of its tread's
    direction t (``tread_direction``), into rows HEIGHTFIELD_SURFACE, from
    ``heightfield_tire_roots``."""
    S = HEIGHTFIELD_SURFACE
    h, dh_dx, dh_dy = W[S.height_in * LANES + l], W[S.dh_dx * LANES + l], W[S.dh_dy * LANES + l]
    inv_m = W[S.inv_slope_norm * LANES + l]
    ux = W[(side_row + SIDE.axle_x) * LANES + l]
    uy = W[(side_row + SIDE.axle_y) * LANES + l]
    uz = W[(side_row + SIDE.axle_z) * LANES + l]
    ox, oy, oz, extent, s_sq, inv_s, inv_m = shape_on_slope(
        ux, uy, uz, dh_dx, dh_dy, W[S.axle_cos * LANES + l], W[S.axle_sin * LANES + l],
        W[S.inv_axle_sin * LANES + l], inv_m, W[DERIVED.shape_plane_in * LANES + l],
        W[DERIVED.shape_down_in * LANES + l], W[DERIVED.shape_axle_in * LANES + l])
    nx, ny, nz = -dh_dx * inv_m, -dh_dy * inv_m, -inv_m
    _, _, _, inv_t = tread_direction(ux, uy, uz, nx, ny, nz, s_sq, inv_s)
    W[HEIGHTFIELD_SURFACE.distance_in * LANES + l] = -(hz + h) * inv_m
    W[HEIGHTFIELD_SURFACE.normal_x * LANES + l] = nx
    W[HEIGHTFIELD_SURFACE.normal_y * LANES + l] = ny
    W[HEIGHTFIELD_SURFACE.normal_z * LANES + l] = nz
    W[HEIGHTFIELD_SURFACE.offset_x * LANES + l] = ox
    W[HEIGHTFIELD_SURFACE.offset_y * LANES + l] = oy
    W[HEIGHTFIELD_SURFACE.offset_z * LANES + l] = oz
    W[HEIGHTFIELD_SURFACE.extent_in * LANES + l] = extent
    W[HEIGHTFIELD_SURFACE.inv_tread * LANES + l] = inv_t


@njit(inline="always", **FAST)
def heightfield_tire_contact(W, l, side_row, vx, vy, vz, listing_direction):
    """Force of the batch's heightfield on one tire whose hub moves at v (in/s, global),
    its tangent plane and shape in rows HEIGHTFIELD_SURFACE (``heightfield_tire_surface``):
    ``framed_contact`` on that plane; zero unless the lane's ground is the heightfield
    (``listing_direction``: see ``contact_force``)."""
    S = HEIGHTFIELD_SURFACE
    nx, ny, nz = W[S.normal_x * LANES + l], W[S.normal_y * LANES + l], W[S.normal_z * LANES + l]
    ox, oy, oz = W[S.offset_x * LANES + l], W[S.offset_y * LANES + l], W[S.offset_z * LANES + l]
    ux = W[(side_row + SIDE.axle_x) * LANES + l]
    uy = W[(side_row + SIDE.axle_y) * LANES + l]
    uz = W[(side_row + SIDE.axle_z) * LANES + l]
    # the tread's direction and the rim stop's arm taken here from n and o, where the
    # surface's loop stored them before (6 rows): 487-488 -> 482 ns per rk4 step of the
    # benchmark's heightfield batch, alternating runs on the AMD EPYC of 2026-12-17
    tx, ty, tz, _ = tread_direction(ux, uy, uz, nx, ny, nz, 1.0, 1.0)  # its 1 / |t| is the surface's
    arm_x, arm_y, arm_z, _ = stop_arm(ox, oy, oz, ux, uy, uz, nx, ny, nz, W[DERIVED.rim_fraction * LANES + l])
    return framed_contact(
        W, l, side_row, W[S.distance_in * LANES + l], nx, ny, nz, W[DERIVED.heightfield * LANES + l] != 0.0,
        vx, vy, vz, ox, oy, oz, W[S.extent_in * LANES + l], tx, ty, tz, W[S.inv_tread * LANES + l], arm_x,
        arm_y, arm_z, listing_direction)
