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
from .layout import ATTITUDE, ATTITUDE_RATE, CORNER_FROM_G, DERIVED, HULL, P
from .terrain import heightfield_distance, plank_distance, plank_exists

HEIGHTFIELD_SURFACE = -2
"""``hull_forces``'s surface code for the heightfield."""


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
        height += low if low < high else high
    return height


@njit(inline="always", **FAST)
def hull_forces(W, l, plank, gx, gy, gz, vx, vy, vz):
    """Add the corners' forces (lbf) and moments about G (in*lbf), global, on the plane
    (``plank`` = -1), on the batch's heightfield (``HEIGHTFIELD_SURFACE``) or on plank
    ``plank`` (>= 0), to rows HULL, for G at (gx, gy, gz) (in) moving at (vx, vy, vz)
    (in/s), global."""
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
    # the one of the plane and the heightfield its ground is
    if plank >= 0:
        surface_is_lanes = plank_exists(W, l, plank)
    elif plank == HEIGHTFIELD_SURFACE:
        surface_is_lanes = heightfield
    else:
        surface_is_lanes = not heightfield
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
        if plank == HEIGHTFIELD_SURFACE:
            distance, nx, ny, nz = heightfield_distance(W, gx + rx, gy + ry, gz + rz)
            depth = -distance
        elif plank < 0:
            nx, ny, nz = pnx, pny, pnz
            depth = -((gx + rx) * nx + (gy + ry) * ny + (gz + rz) * nz)
            cvy = cvy - tilt_rate * (gz + rz)  # relative to a tilt table's surface
            cvz = cvz + tilt_rate * (gy + ry)
        else:
            distance, nx, ny, nz = plank_distance(W, l, plank, gx + rx, gy + ry, gz + rz)
            depth = -distance
        v_n = cvx * nx + cvy * ny + cvz * nz
        f_n = stiffness * depth - damping * v_n
        f_n = f_n if f_n > 0.0 else 0.0
        tx = cvx - v_n * nx
        ty = cvy - v_n * ny
        tz = cvz - v_n * nz
        speed = math.sqrt(tx * tx + ty * ty + tz * tz)
        scale = -mu * f_n / (speed if speed > v_sat else v_sat)
        fx = f_n * nx + scale * tx
        fy = f_n * ny + scale * ty
        fz = f_n * nz + scale * tz
        touching = on & (depth > 0.0)
        fsx = fsx + fx if touching else fsx
        fsy = fsy + fy if touching else fsy
        fsz = fsz + fz if touching else fsz
        msx = msx + (ry * fz - rz * fy) if touching else msx
        msy = msy + (rz * fx - rx * fz) if touching else msy
        msz = msz + (rx * fy - ry * fx) if touching else msz
    W[HULL.fx_lbf * LANES + l] += fsx
    W[HULL.fy_lbf * LANES + l] += fsy
    W[HULL.fz_lbf * LANES + l] += fsz
    W[HULL.mx_g_in_lbf * LANES + l] += msx
    W[HULL.my_g_in_lbf * LANES + l] += msy
    W[HULL.mz_g_in_lbf * LANES + l] += msz
