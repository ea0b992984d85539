"""Terrain of the `physical` variants: a plane through the origin with planks on it
(docs/physical.md, "Terrain").

The plane's height is x tan(grade) + y tan(cross-slope); its upward unit normal n is
-(tan grade, tan cross, 1) / sqrt(1 + tan^2 grade + tan^2 cross) in the global frame
(z down). A plank is a box across the plane, as long as the plane, whose two top edges
are rounded; its cross-section lies in the plane of m (across it, along the ground) and
n. A point's contact with each piece is taken apart: the plane's height n . p, and
the plank's signed distance with its outward normal, so a tire at a plank's foot
presses on both the plane and the plank's side.
"""

import math

import numpy as np
from numba import njit

from ...flags import FAST
from ...layout import CONTROL, LANES
from ...select import bits_of, select
from ...trig import sin_cos
from .layout import (
    BLOCK,
    CORNER_ROWS,
    CORNERS,
    CORNERS_STRIDE,
    DERIVED,
    GRID_START,
    HEIGHTFIELD,
    HEIGHTFIELD_CELL,
    PLANK,
    PLANK_ROWS,
    PLANK_STRIDE,
)

_TINY = 1e-12
"""A distance (in) below which a box's outer distance counts as 0 (the point is on or in it)."""

GATE_MARGIN_IN = 1e-6
"""Slack (in) of the cheap tests that decide whether a block computes a contact: a block
computes it where some lane is within this of touching, so that rounding in the cheap
test cannot leave out a lane whose exact test touches (which would make that lane's row
depend on the vehicles beside it). Far above the rounding of positions of up to 1e4 in
(about 1e-12 in), far below any contact's depth that matters."""


_NODE_BIAS = 4503599627370496.0
"""2^52: a whole number n in [0, 2^52) plus it is a float whose low 52 bits are n."""
_NODE_BIAS_BITS = 0x4330000000000000
"""The bits of 2^52 as a float64."""


@njit(inline="always", **FAST)
def plane_normal(tan_grade, tan_cross):
    """Upward unit normal (global, z down) of the plane z = -x tan_grade - y tan_cross."""
    inv = 1.0 / math.sqrt(1.0 + tan_grade * tan_grade + tan_cross * tan_cross)
    return -tan_grade * inv, -tan_cross * inv, -inv


@njit(inline="always", **FAST)
def tilt_plane(W):
    """A tilt table: the plane's normal and the tires' "down" at each lane's stage time,
    in every block where some lane's plane tilts (nothing in the others)."""
    if W[BLOCK.any_tilting * LANES] != 0.0:
        for l in range(LANES):
            cross = (W[DERIVED.cross_slope_rad * LANES + l]
                     + W[DERIVED.tilt_rate_rad_per_s * LANES + l] * W[CONTROL.stage_t_s * LANES + l])
            sin_c, cos_c = sin_cos(cross)
            nx, ny, nz = plane_normal(W[DERIVED.tan_grade * LANES + l], sin_c / cos_c)
            on = W[DERIVED.tilting * LANES + l] != 0.0
            ground_normal = W[DERIVED.ground_normal * LANES + l] != 0.0
            W[DERIVED.normal_x * LANES + l] = select(on, nx, W[DERIVED.normal_x * LANES + l])
            W[DERIVED.normal_y * LANES + l] = select(on, ny, W[DERIVED.normal_y * LANES + l])
            W[DERIVED.normal_z * LANES + l] = select(on, nz, W[DERIVED.normal_z * LANES + l])
            W[DERIVED.down_x * LANES + l] = select(on & ground_normal, -nx, W[DERIVED.down_x * LANES + l])
            W[DERIVED.down_y * LANES + l] = select(on & ground_normal, -ny, W[DERIVED.down_y * LANES + l])
            W[DERIVED.down_z * LANES + l] = select(on & ground_normal, -nz, W[DERIVED.down_z * LANES + l])


@njit(inline="always", **FAST)
def plank_distance(W, l, plank, px, py, pz):
    """Signed distance (in) of the point p (in, global) from plank ``plank`` (negative
    inside it), and the plank's outward unit normal (global) at its nearest point."""
    row = PLANK_ROWS + PLANK_STRIDE * plank
    mx = W[(row + PLANK.across_x) * LANES + l]
    my = W[(row + PLANK.across_y) * LANES + l]
    mz = W[(row + PLANK.across_z) * LANES + l]
    nx = W[DERIVED.normal_x * LANES + l]
    ny = W[DERIVED.normal_y * LANES + l]
    nz = W[DERIVED.normal_z * LANES + l]
    half_width = W[(row + PLANK.half_width_in) * LANES + l]
    height = W[(row + PLANK.height_in) * LANES + l]
    radius = W[(row + PLANK.edge_radius_in) * LANES + l]
    across = px * mx + py * my + pz * mz - W[(row + PLANK.centre_in) * LANES + l]
    up = px * nx + py * ny + pz * nz
    # the box [-w/2, w/2] x [-h, h] in (across, up) with its corners rounded by r: the
    # lower half is under the plane, so only its top edges are ever met
    qa = abs(across) - (half_width - radius)
    qu = abs(up) - (height - radius)
    oa = select(qa > 0.0, qa, 0.0)
    ou = select(qu > 0.0, qu, 0.0)
    outer = math.sqrt(oa * oa + ou * ou)
    inner = select(qa > qu, qa, qu)
    inner = select(inner < 0.0, inner, 0.0)
    distance = outer + inner - radius
    rounded = outer > _TINY
    inv = select(rounded, 1.0 / outer, 0.0)
    ga = select(rounded, oa * inv, select(qa > qu, 1.0, 0.0))
    gu = select(rounded, ou * inv, select(qa > qu, 0.0, 1.0))
    ga = select(across < 0.0, -ga, ga)
    gu = select(up < 0.0, -gu, gu)
    return distance, ga * mx + gu * nx, ga * my + gu * ny, ga * mz + gu * nz


@njit(inline="always", **FAST)
def plank_near(W, l, plank, px, py, pz, reach):
    """Whether some point within ``reach`` (in) of p (in, global) may touch the plank
    (with ``GATE_MARGIN_IN`` of slack)."""
    row = PLANK_ROWS + PLANK_STRIDE * plank
    across = (px * W[(row + PLANK.across_x) * LANES + l] + py * W[(row + PLANK.across_y) * LANES + l]
              + pz * W[(row + PLANK.across_z) * LANES + l] - W[(row + PLANK.centre_in) * LANES + l])
    up = px * W[DERIVED.normal_x * LANES + l] + py * W[DERIVED.normal_y * LANES + l] + pz * W[
        DERIVED.normal_z * LANES + l]
    reach = reach + GATE_MARGIN_IN
    return ((abs(across) < W[(row + PLANK.half_width_in) * LANES + l] + reach)
            & (up < W[(row + PLANK.height_in) * LANES + l] + reach)
            & plank_exists(W, l, plank))


@njit(inline="always", **FAST)
def plank_exists(W, l, plank):
    """Whether plank slot ``plank`` (>= 0) holds one of lane l's planks."""
    return W[(PLANK_ROWS + PLANK_STRIDE * plank + PLANK.exists) * LANES + l] != 0.0


@njit(inline="always", **FAST)
def grid_cell(x, y, n_x, n_y, x0, y0, inv_spacing):
    """The heightfield cell below (x, y) (in, global) for the grid's header values: its
    first node's index (a float, j n_x + i), the point's fractions fu, fv across it, and
    whether it is inside the grid along x and along y (beyond the grid it is the edge's
    cell, the fractions clamped to it)."""
    u = (x - x0) * inv_spacing
    v = (y - y0) * inv_spacing
    inside_u = (u > 0.0) & (u < n_x - 1.0)
    inside_v = (v > 0.0) & (v < n_y - 1.0)
    u = select(u > 0.0, u, 0.0)
    u = select(u < n_x - 1.0, u, n_x - 1.0)
    v = select(v > 0.0, v, 0.0)
    v = select(v < n_y - 1.0, v, n_y - 1.0)
    # the floor as a float (the same value as float(int(u)) for these u, v >= 0): a
    # float -> int conversion kept the lane loop scalar in the separately compiled
    # heightfield_block that a process which compiles the kernels runs (508 against
    # 380 ns per rk4 step of the benchmark's heightfield batch); a rounding vectorizes
    i = np.floor(u)
    j = np.floor(v)
    i = select(i < n_x - 2.0, i, n_x - 2.0)
    j = select(j < n_y - 2.0, j, n_y - 2.0)
    return j * n_x + i, u - i, v - j, inside_u, inside_v


@njit(inline="always", **FAST)
def bilinear(fu, fv, h00, h10, h01, h11, inside_u, inside_v, inv_spacing):
    """Height (in, up) at the fractions fu, fv across a cell with corner heights h00,
    h10, h01, h11 and its slopes dh/dx, dh/dy (0 along an axis the point is beyond the
    grid on), for the grid's 1 / spacing (1/in)."""
    h = (1.0 - fv) * ((1.0 - fu) * h00 + fu * h10) + fv * ((1.0 - fu) * h01 + fu * h11)
    dh_du = (1.0 - fv) * (h10 - h00) + fv * (h11 - h01)
    dh_dv = (1.0 - fu) * (h01 - h00) + fu * (h11 - h10)
    dh_dx = select(inside_u, dh_du * inv_spacing, 0.0)
    dh_dy = select(inside_v, dh_dv * inv_spacing, 0.0)
    return h, dh_dx, dh_dy


@njit(inline="always", **FAST)
def heightfield_sample(W, x, y):
    """Height (in, up) of the batch's heightfield at (x, y) (in, global) and its slopes
    dh/dx, dh/dy: bilinear in the grid's cell, the edge's values beyond the grid (flat
    there). The grid lies in the work array after the lane rows (``HEIGHTFIELD``)."""
    grid = GRID_START
    n_x = W[grid + HEIGHTFIELD.n_x]
    inv_spacing = W[grid + HEIGHTFIELD.inv_spacing_per_in]
    node, fu, fv, inside_u, inside_v = grid_cell(x, y, n_x, W[grid + HEIGHTFIELD.n_y],
                                                 W[grid + HEIGHTFIELD.x0_in], W[grid + HEIGHTFIELD.y0_in],
                                                 inv_spacing)
    first = grid + len(HEIGHTFIELD) + int(node)
    row = int(n_x)
    return bilinear(fu, fv, W[first], W[first + 1], W[first + row], W[first + row + 1], inside_u, inside_v,
                    inv_spacing)


@njit(inline="always", **FAST)
def heightfield_cell(W, l, x, y, n_x, n_y, x0, y0, inv_spacing):
    """Find the heightfield cell below (x, y) (in, global) into rows HEIGHTFIELD_CELL (its
    first node as a float index, the fractions, inside flags; not the heights), for the
    grid's header values (read once, outside the lane loops: a load at a fixed place in
    W inside them keeps LLVM from vectorizing them)."""
    node, fu, fv, inside_u, inside_v = grid_cell(x, y, n_x, n_y, x0, y0, inv_spacing)
    W[HEIGHTFIELD_CELL.node * LANES + l] = node + _NODE_BIAS
    W[HEIGHTFIELD_CELL.fu * LANES + l] = fu
    W[HEIGHTFIELD_CELL.fv * LANES + l] = fv
    W[HEIGHTFIELD_CELL.inside_u * LANES + l] = select(inside_u, 1.0, 0.0)
    W[HEIGHTFIELD_CELL.inside_v * LANES + l] = select(inside_v, 1.0, 0.0)


@njit(inline="always", **FAST)
def heightfield_corners(W, slot):
    """The heights at the corners of every lane's cell (rows HEIGHTFIELD_CELL) into corner
    slot ``slot`` (rows CORNER_ROWS: a tire's, or a hull corner's), read from the grid only
    in lanes whose cell is not the one the slot holds: a tire stays in a cell for many
    derivatives (on a 2 in grid at 100 in/s, 20 steps of 1 ms), and a cell's heights are
    the grid's, whichever lane or step read them last (the work array starts at 0, which
    is no node + 2^52). The one lane loop with indexed loads, kept apart so it alone runs
    scalar; reading only on a change took the benchmark's heightfield batch from 496-505
    to 484-496 ns per rk4 step (alternating runs, AMD EPYC, 2026-12-17), the same bits."""
    # the node's index from its float's bits: node + 2^52 holds it in its low bits
    first = np.uint64(GRID_START + len(HEIGHTFIELD)) - np.uint64(_NODE_BIAS_BITS)
    n_x = np.uint64(W[GRID_START + HEIGHTFIELD.n_x])
    row = CORNER_ROWS + CORNERS_STRIDE * slot
    for l in range(LANES):
        cell = W[HEIGHTFIELD_CELL.node * LANES + l]
        if cell != W[(row + CORNERS.node) * LANES + l]:
            node = first + np.uint64(bits_of(cell))
            W[(row + CORNERS.h00) * LANES + l] = W[node]
            W[(row + CORNERS.h10) * LANES + l] = W[node + np.uint64(1)]
            W[(row + CORNERS.h01) * LANES + l] = W[node + n_x]
            W[(row + CORNERS.h11) * LANES + l] = W[node + n_x + np.uint64(1)]
            W[(row + CORNERS.node) * LANES + l] = cell


@njit(inline="always", **FAST)
def heightfield_cell_height(W, l, slot):
    """Height (in, up) of the heightfield at the point whose cell is in rows
    HEIGHTFIELD_CELL, its corners in corner slot ``slot``."""
    h, _, _ = heightfield_cell_slopes(W, l, 1.0, slot)  # the height does not depend on the spacing
    return h


@njit(inline="always", **FAST)
def heightfield_cell_slopes(W, l, inv_spacing, slot):
    """Height (in, up) of the heightfield at the point whose cell is in rows
    HEIGHTFIELD_CELL, its corners in corner slot ``slot``, and its slopes dh/dx, dh/dy
    (0 along an axis the point is beyond the grid on), for the grid's 1 / spacing (1/in)."""
    row = CORNER_ROWS + CORNERS_STRIDE * slot
    return bilinear(W[HEIGHTFIELD_CELL.fu * LANES + l], W[HEIGHTFIELD_CELL.fv * LANES + l],
                    W[(row + CORNERS.h00) * LANES + l], W[(row + CORNERS.h10) * LANES + l],
                    W[(row + CORNERS.h01) * LANES + l], W[(row + CORNERS.h11) * LANES + l],
                    W[HEIGHTFIELD_CELL.inside_u * LANES + l] != 0.0,
                    W[HEIGHTFIELD_CELL.inside_v * LANES + l] != 0.0, inv_spacing)


@njit(inline="always", **FAST)
def heightfield_cell_distance(W, l, pz, inv_spacing, slot):
    """Distance (in) of the point whose cell is in rows HEIGHTFIELD_CELL, its corners in
    corner slot ``slot``, at height z = pz (in, global, z down), from the heightfield's
    tangent plane straight below it (negative below), and that plane's upward unit normal
    (global), for the grid's 1 / spacing (1/in)."""
    h, dh_dx, dh_dy = heightfield_cell_slopes(W, l, inv_spacing, slot)
    inv = 1.0 / math.sqrt(1.0 + dh_dx * dh_dx + dh_dy * dh_dy)
    return -(pz + h) * inv, -dh_dx * inv, -dh_dy * inv, -inv
