"""Chassis hull contact of the `physical` variants: the hull box's corners on the ground.

On a plane the deepest point of a box is a corner, so its 8 corners are the whole
box-plane contact; on a plank they are its contact with the plank's faces and rounded
edges (a hull edge across a plank's edge is not seen). Each touching corner gets a penalty spring-damper normal force
(never pulling) and regularized Coulomb friction (docs/physical.md).
"""

import math

from numba import njit

from ...flags import FAST
from ...layout import LANES
from ...select import select
from .layout import ATTITUDE, ATTITUDE_RATE, CORNER_FROM_G, DERIVED, HULL, HULL_CORNER, HULL_CORNER_SLOT, P
from .terrain import (
    GATE_MARGIN_IN,
    heightfield_cell_distance,
    heightfield_cell_height,
    plank_distance,
    plank_exists,
)


@njit(inline="always", **FAST)
def lowest_corner_height(W, l, gx, gy, gz, nx, ny, nz):
    """Height (in) of the hull's lowest corner above the plane, for G at (gx, gy, gz)
    (in, global) and the plane's unit upward normal n."""
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    # the normal in body axes, A' n; a corner's height is G's plus nb . (corner - G)
    nbx = a11 * nx + a21 * ny + a31 * nz
    nby = a12 * nx + a22 * ny + a32 * nz
    nbz = a13 * nx + a23 * ny + a33 * nz
    height = gx * nx + gy * ny + gz * nz
    for axis, nb in ((0, nbx), (1, nby), (2, nbz)):
        low = nb * W[(CORNER_FROM_G + axis) * LANES + l]       # corner 0: rear, left, top
        high = nb * W[(CORNER_FROM_G + 3 * 7 + axis) * LANES + l]  # corner 7: front, right, bottom
        height += select(low < high, low, high)
    return height


@njit(inline="always", **FAST)
def hull_forces(W, l, plank, gx, gy, gz, vx, vy, vz):
    """Add the corners' forces (lbf) and moments about G (in*lbf), global, on the plane
    (``plank`` = -1) or on plank ``plank`` (>= 0), to rows HULL, for G at (gx, gy, gz)
    (in) moving at (vx, vy, vz) (in/s), global (the heightfield's:
    ``heightfield_corner_forces``)."""
    a11, a12, a13 = W[ATTITUDE.a11 * LANES + l], W[ATTITUDE.a12 * LANES + l], W[ATTITUDE.a13 * LANES + l]
    a21, a22, a23 = W[ATTITUDE.a21 * LANES + l], W[ATTITUDE.a22 * LANES + l], W[ATTITUDE.a23 * LANES + l]
    a31, a32, a33 = W[ATTITUDE.a31 * LANES + l], W[ATTITUDE.a32 * LANES + l], W[ATTITUDE.a33 * LANES + l]
    d11, d12, d13 = W[ATTITUDE_RATE.d11 * LANES + l], W[ATTITUDE_RATE.d12 * LANES + l], W[ATTITUDE_RATE.d13 * LANES + l]
    d21, d22, d23 = W[ATTITUDE_RATE.d21 * LANES + l], W[ATTITUDE_RATE.d22 * LANES + l], W[ATTITUDE_RATE.d23 * LANES + l]
    d31, d32, d33 = W[ATTITUDE_RATE.d31 * LANES + l], W[ATTITUDE_RATE.d32 * LANES + l], W[ATTITUDE_RATE.d33 * LANES + l]
    pnx = W[DERIVED.normal_x * LANES + l]
    pny = W[DERIVED.normal_y * LANES + l]
    pnz = W[DERIVED.normal_z * LANES + l]
    stiffness = W[P.hull_stiffness_lbf_per_in * LANES + l]
    damping = W[P.hull_damping_lbf_s_per_in * LANES + l]
    mu = W[DERIVED.hull_mu * LANES + l]
    v_sat = W[P.hull_friction_saturation_speed_ips * LANES + l]
    tilt_rate = W[DERIVED.tilt_rate_rad_per_s * LANES + l]
    heightfield = W[DERIVED.heightfield * LANES + l] != 0.0
    # the surface (a constant) is the lane's: a plank slot holding one of its planks, or
    # the plane where its ground is not the heightfield
    surface_is_lanes = plank_exists(W, l, plank) if plank >= 0 else not heightfield
    on = (W[DERIVED.hull_contact * LANES + l] != 0.0) & surface_is_lanes
    fsx = fsy = fsz = msx = msy = msz = 0.0
    for k in range(8):
        sx = W[(CORNER_FROM_G + 3 * k) * LANES + l]
        sy = W[(CORNER_FROM_G + 3 * k + 1) * LANES + l]
        sz = W[(CORNER_FROM_G + 3 * k + 2) * LANES + l]
        rx = a11 * sx + a12 * sy + a13 * sz  # the corner from G, global
        ry = a21 * sx + a22 * sy + a23 * sz
        rz = a31 * sx + a32 * sy + a33 * sz
        cvx = vx + (d11 * sx + d12 * sy + d13 * sz)
        cvy = vy + (d21 * sx + d22 * sy + d23 * sz)
        cvz = vz + (d31 * sx + d32 * sy + d33 * sz)
        if plank < 0:
            nx, ny, nz = pnx, pny, pnz
            depth = -((gx + rx) * nx + (gy + ry) * ny + (gz + rz) * nz)
            cvy = cvy - tilt_rate * (gz + rz)  # relative to a tilt table's surface
            cvz = cvz + tilt_rate * (gy + ry)
        else:
            distance, nx, ny, nz = plank_distance(W, l, plank, gx + rx, gy + ry, gz + rz)
            depth = -distance
        # a branch, not selections: this loop runs a lane at a time (LLVM does not
        # vectorize it) and most corners touch nothing, so most skip the force's square
        # root and division (with selections, df32749, the benchmark's planks took 233
        # against 202 ns per rk4 step, flat ground 178)
        if on & (depth > 0.0):
            fx, fy, fz = corner_force(depth, nx, ny, nz, cvx, cvy, cvz, stiffness, damping, mu, v_sat)
            fsx += fx
            fsy += fy
            fsz += fz
            msx += ry * fz - rz * fy
            msy += rz * fx - rx * fz
            msz += rx * fy - ry * fx
    W[HULL.fx_lbf * LANES + l] += fsx
    W[HULL.fy_lbf * LANES + l] += fsy
    W[HULL.fz_lbf * LANES + l] += fsz
    W[HULL.mx_g_in_lbf * LANES + l] += msx
    W[HULL.my_g_in_lbf * LANES + l] += msy
    W[HULL.mz_g_in_lbf * LANES + l] += msz


@njit(inline="always", **FAST)
def corner_force(depth, nx, ny, nz, cvx, cvy, cvz, stiffness, damping, mu, v_sat):
    """Force (lbf, global) on a hull corner ``depth`` (in) inside a surface whose unit
    outward normal is n, moving at cv (in/s) relative to it: a penalty spring-damper
    (never pulling) and Coulomb friction regularized below the speed v_sat (in/s)."""
    v_n = cvx * nx + cvy * ny + cvz * nz
    f_n = stiffness * depth - damping * v_n
    f_n = select(f_n > 0.0, f_n, 0.0)
    tx = cvx - v_n * nx
    ty = cvy - v_n * ny
    tz = cvz - v_n * nz
    speed = math.sqrt(tx * tx + ty * ty + tz * tz)
    scale = -mu * f_n / select(speed > v_sat, speed, v_sat)
    return f_n * nx + scale * tx, f_n * ny + scale * ty, f_n * nz + scale * tz


@njit(inline="always", **FAST)
def corner_from_g(W, l, k):
    """Hull corner k from G (in, global), into rows HULL_CORNER; returns it."""
    sx = W[(CORNER_FROM_G + 3 * k) * LANES + l]
    sy = W[(CORNER_FROM_G + 3 * k + 1) * LANES + l]
    sz = W[(CORNER_FROM_G + 3 * k + 2) * LANES + l]
    rx = W[ATTITUDE.a11 * LANES + l] * sx + W[ATTITUDE.a12 * LANES + l] * sy + W[ATTITUDE.a13 * LANES + l] * sz
    ry = W[ATTITUDE.a21 * LANES + l] * sx + W[ATTITUDE.a22 * LANES + l] * sy + W[ATTITUDE.a23 * LANES + l] * sz
    rz = W[ATTITUDE.a31 * LANES + l] * sx + W[ATTITUDE.a32 * LANES + l] * sy + W[ATTITUDE.a33 * LANES + l] * sz
    W[HULL_CORNER.from_g_x * LANES + l] = rx
    W[HULL_CORNER.from_g_y * LANES + l] = ry
    W[HULL_CORNER.from_g_z * LANES + l] = rz
    return rx, ry, rz


@njit(inline="always", **FAST)
def hull_meets_heightfield(W, l):
    """True if lane l has hull contact on and its ground is the heightfield."""
    return (W[DERIVED.hull_contact * LANES + l] != 0.0) & (W[DERIVED.heightfield * LANES + l] != 0.0)


@njit(inline="always", **FAST)
def heightfield_corner_inside(W, l, k, gz):
    """True if lane l's hull corner k, in rows HULL_CORNER (its cell below in rows
    HEIGHTFIELD_CELL, the cell's corners in the corner's slot), is below the heightfield
    there or within ``GATE_MARGIN_IN`` of it, for G at height z = gz (in, global, z
    down), and the lane's hull meets the heightfield (the tangent plane's distance has
    the same sign)."""
    depth = gz + W[HULL_CORNER.from_g_z * LANES + l] + heightfield_cell_height(W, l, HULL_CORNER_SLOT + k)
    return hull_meets_heightfield(W, l) & (depth > -GATE_MARGIN_IN)


@njit(inline="always", **FAST)
def heightfield_corner_forces(W, l, k, gz, vx, vy, vz, inv_spacing):
    """Add hull corner k's force (lbf) and moment about G (in*lbf) on the heightfield, the
    corner in rows HULL_CORNER (its cell below in rows HEIGHTFIELD_CELL, the cell's
    corners in the corner's slot), to rows HULL, global, for G at height z = gz (in,
    global, z down) moving at (vx, vy, vz) (in/s), global, and the grid's 1 / spacing
    (1/in)."""
    sx = W[(CORNER_FROM_G + 3 * k) * LANES + l]
    sy = W[(CORNER_FROM_G + 3 * k + 1) * LANES + l]
    sz = W[(CORNER_FROM_G + 3 * k + 2) * LANES + l]
    rx = W[HULL_CORNER.from_g_x * LANES + l]
    ry = W[HULL_CORNER.from_g_y * LANES + l]
    rz = W[HULL_CORNER.from_g_z * LANES + l]
    cvx = vx + (W[ATTITUDE_RATE.d11 * LANES + l] * sx + W[ATTITUDE_RATE.d12 * LANES + l] * sy
                + W[ATTITUDE_RATE.d13 * LANES + l] * sz)
    cvy = vy + (W[ATTITUDE_RATE.d21 * LANES + l] * sx + W[ATTITUDE_RATE.d22 * LANES + l] * sy
                + W[ATTITUDE_RATE.d23 * LANES + l] * sz)
    cvz = vz + (W[ATTITUDE_RATE.d31 * LANES + l] * sx + W[ATTITUDE_RATE.d32 * LANES + l] * sy
                + W[ATTITUDE_RATE.d33 * LANES + l] * sz)
    distance, nx, ny, nz = heightfield_cell_distance(W, l, gz + rz, inv_spacing, HULL_CORNER_SLOT + k)
    depth = -distance
    fx, fy, fz = corner_force(depth, nx, ny, nz, cvx, cvy, cvz, W[P.hull_stiffness_lbf_per_in * LANES + l],
                              W[P.hull_damping_lbf_s_per_in * LANES + l], W[DERIVED.hull_mu * LANES + l],
                              W[P.hull_friction_saturation_speed_ips * LANES + l])
    touching = hull_meets_heightfield(W, l) & (depth > 0.0)
    # the same sums as hull_forces's: its register sums start at 0, and so do these
    # rows on a heightfield lane (the plane gives it nothing)
    W[HULL.fx_lbf * LANES + l] = select(touching, W[HULL.fx_lbf * LANES + l] + fx, W[HULL.fx_lbf * LANES + l])
    W[HULL.fy_lbf * LANES + l] = select(touching, W[HULL.fy_lbf * LANES + l] + fy, W[HULL.fy_lbf * LANES + l])
    W[HULL.fz_lbf * LANES + l] = select(touching, W[HULL.fz_lbf * LANES + l] + fz, W[HULL.fz_lbf * LANES + l])
    mx = W[HULL.mx_g_in_lbf * LANES + l]
    my = W[HULL.my_g_in_lbf * LANES + l]
    mz = W[HULL.mz_g_in_lbf * LANES + l]
    W[HULL.mx_g_in_lbf * LANES + l] = select(touching, mx + (ry * fz - rz * fy), mx)
    W[HULL.my_g_in_lbf * LANES + l] = select(touching, my + (rz * fx - rx * fz), my)
    W[HULL.mz_g_in_lbf * LANES + l] = select(touching, mz + (rx * fy - ry * fx), mz)
