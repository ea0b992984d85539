"""Rows of the `physical` variants in the lane-block work array (after ``layout.COMMON_ROWS``).

Both attitudes share every row but the states: the quaternion variant has one state
more, so the rows after the attitude are ``ATTITUDE_STATES`` further on. Every row is a
field of a named tuple generated from its name; see ``kernels.layout``.
"""

from collections import namedtuple

from ...layout import COMMON_ROWS, LANES, RATE, STATE, TIRES, RowAllocator
from .parameters import N_PLANKS, PARAM_NAMES

POSITION_NAMES = {
    "quaternion": ("x_in", "y_in", "z_in", "q0", "q1", "q2", "q3", "thL_rad", "thR_rad"),
    "euler_angles": ("x_in", "y_in", "z_in", "roll_rad", "pitch_rad", "yaw_rad", "thL_rad", "thR_rad"),
}
"""Position states per attitude: G (in, global, z down), the attitude, the wheel-triplet angles."""
VELOCITY_NAMES = ("xd_ips", "yd_ips", "zd_ips", "wx_rad_per_s", "wy_rad_per_s", "wz_rad_per_s",
                  "thdL_rad_per_s", "thdR_rad_per_s")
"""Velocity states: of G (in/s, global), of the chassis (rad/s, body axes), of the wheels
relative to the chassis (rad/s)."""


def state_names(attitude):
    """State names of the variant with this attitude ("quaternion" or "euler_angles")."""
    return POSITION_NAMES[attitude] + VELOCITY_NAMES


def state_rows(attitude):
    """(rows of the states, rows of their rates) as named tuples."""
    names = state_names(attitude)
    kind = "Quaternion" if attitude == "quaternion" else "EulerAngles"
    return (namedtuple(f"Physical{kind}State", names)(*range(STATE, STATE + len(names))),
            namedtuple(f"Physical{kind}Rate", names)(*range(RATE, RATE + len(names))))


COLUMN = namedtuple("PhysicalParamColumn", PARAM_NAMES)(*range(len(PARAM_NAMES)))
"""Position of each parameter in a packed parameter row."""

_rows = RowAllocator(COMMON_ROWS)
P = _rows.group("PhysicalParams", PARAM_NAMES)
"""Rows of the parameters in the work array."""

DERIVED = _rows.group("PhysicalDerived", (
    "gc_over_jxx", "gc_over_jyy", "gc_over_jzz",  # g_c / chassis inertias
    "inv_jxx", "inv_jyy", "inv_jzz",              # 1 / chassis inertias, 1/(lbm in^2)
    "gc_over_jl", "gc_over_jr",                   # g_c / triplet inertias
    "inv_w_max",                                  # 1 / motor no-load speed, s/rad
    "tan_slope",                                  # the listing's vertical-normal ground
    "normal_x", "normal_y", "normal_z",           # the ground plane's upward unit normal
    "down_x", "down_y", "down_z",                 # the tire's "down": (0, 0, 1) or -normal
    "tan_grade", "cross_slope_rad", "tilt_rate_rad_per_s", "tilting",  # the plane, tilting if 1
    "n_planks",                                   # planks on the plane (their rows: PLANK)
    "plank_top_in",                               # the highest plank's height above the plane
    "reach_in",                                   # farthest hull corner or tire point from G
    "tire_mu", "hull_mu",                         # friction coefficients times the terrain's scale
    "torque_drive",                               # 1: the plan is motor torque (in*lbf)
    "tread_rolling",                              # option_rolling_direction = tread
    "heightfield",                                # 1: the ground is the batch's heightfield
    "inv_mass",
    "inv_vsat_trac", "inv_vsat_lat", "inv_vsat_rr",
    "spin_threshold_sq",
    "rim_fraction",                               # rim_stop_deflection / tire radius
    "ground_normal", "unilateral", "rim_stop", "gyroscopic", "hull_contact",  # options, 0/1
    "shape_plane_in", "shape_down_in", "shape_axle_in",  # option_tire_shape's (``tire.shape_coefficients``)
))

BLOCK = _rows.group("PhysicalBlock", (
    "any_heightfield",  # some lane's ground is the heightfield
    "any_plane",        # some lane's ground is the plane
    "any_listing_choice",  # some lane rolls along the listing's direction, has its normal, or is on the heightfield
    "any_tilting",      # some lane's plane tilts
    "most_planks",      # the most planks of any lane
))
"""What a block's lanes need, from their parameters (``state.block_flags``, at each lane's
start): one value per row, in the row's first lane."""

PLANK = namedtuple("PlankRows", (
    "across_x", "across_y", "across_z",  # m: unit vector across the plank, in the plane
    "centre_in",                         # m . (a point of its centre line)
    "half_width_in", "height_in", "edge_radius_in",
    "exists",                            # 1.0: the lane has this plank
))(*range(8))
"""Offsets within one plank's rows; plank i's rows start at ``PLANK_ROWS + PLANK_STRIDE * i``."""
PLANK_STRIDE = len(PLANK)
PLANK_ROWS = _rows.span((N_PLANKS + 1) * PLANK_STRIDE)
CURRENT_PLANK = N_PLANKS
"""The slot after the planks: a copy of the plank whose forces are being computed, so the
plank code is compiled once and every row it reads is at a constant offset (a plank
index known only at run time stops LLVM's loop vectorizer)."""

HUB_FROM_G = _rows.span(3 * len(TIRES))
"""Hub of tire t from G, body axes (in): rows HUB_FROM_G + 3 t + (0, 1, 2)."""
CORNER_FROM_G = _rows.span(3 * 8)
"""Hull corner k from G, body axes (in): rows CORNER_FROM_G + 3 k + (0, 1, 2)."""

# Kinematics of the current stage, shared by the six tires.
TRIG = _rows.group("Trig", ("sin_roll", "cos_roll", "sin_pitch", "cos_pitch", "sin_yaw", "cos_yaw"))
"""Sines and cosines of the Euler angles (the Euler-angle variant), in the states' order."""
ATTITUDE = _rows.group("Attitude", ("a11", "a12", "a13", "a21", "a22", "a23", "a31", "a32", "a33"))
"""A, body to global."""
ATTITUDE_RATE = _rows.group("AttitudeRate", (
    "d11", "d12", "d13", "d21", "d22", "d23", "d31", "d32", "d33"))
"""A skew(w), 1/s: the velocity of a body point s from G is (A skew(w)) s."""
SIDE = namedtuple("SideRows", (
    "axle_x", "axle_y", "axle_z",        # u_s = A (axle direction as given), global
    "wheel_wx", "wheel_wy", "wheel_wz",  # wheel angular velocity, global, rad/s
    "spinning",                          # 1.0 if |wheel w|^2 > threshold^2
    "offset_x", "offset_y", "offset_z",  # o: undeformed lowest point from the hub, in
    "extent_in",                         # E = o . d
    "stop_arm_x", "stop_arm_y", "stop_arm_z",  # moment of a unit rim-stop force: -phi o_t x n
    "stop_axle_arm",                     # its part along the axle, u . (-phi o_t x n)
    "tread_x", "tread_y", "tread_z",     # t = u x n on the plane (its sign is immaterial)
    "inv_tread",                         # 1 / |t|, 0 where |t|^2 <= 1e-12 (a tire on its side)
))(*range(19))
"""Offsets within one side's rows; side s's rows start at ``SIDE_ROWS + SIDE_STRIDE * s``."""
SIDE_STRIDE = len(SIDE)
SIDE_ROWS = _rows.span(2 * SIDE_STRIDE)

TIRE_OUTPUT = namedtuple("PhysicalTireOutput", (
    "fx_lbf", "fy_lbf", "fz_lbf",                 # force of the ground on the tire, global
    "mx_g_in_lbf", "my_g_in_lbf", "mz_g_in_lbf",  # its moment about G
    "axle_torque_in_lbf",                         # u_s . (rho x F)
))(*range(7))
TIRE_STRIDE = len(TIRE_OUTPUT)
TIRE_ROWS = _rows.span(len(TIRES) * TIRE_STRIDE)

HEIGHTFIELD_CELL = _rows.group("HeightfieldCell", ("node", "fu", "fv", "inside_u", "inside_v"))
"""The heightfield cell below one tire's hub or hull corner (one at a time): its first
node's index (plus 2^52, ``terrain.heightfield_cell``), the point's fractions across
it, whether it is inside the grid along x and y."""

CORNERS = namedtuple("HeightfieldCornerRows", ("node", "h00", "h10", "h01", "h11"))(*range(5))
"""Offsets within one slot of heightfield corner rows (slot k's start at
``CORNER_ROWS + CORNERS_STRIDE * k``): the cell (its HEIGHTFIELD_CELL.node) whose corner
heights (in) the slot holds, 0 (no cell) before the first."""
CORNERS_STRIDE = len(CORNERS)
HULL_CORNER_SLOT = len(TIRES)
"""The corner slot of hull corner 0 (corner k's: ``HULL_CORNER_SLOT + k``); tire t's is t."""
CORNER_ROWS = _rows.span((len(TIRES) + 8) * CORNERS_STRIDE)

HEIGHTFIELD_SURFACE = _rows.group("HeightfieldSurface", (
    "height_in", "dh_dx", "dh_dy",       # the heightfield's height (in, up) and slopes below the hub
    "axle_cos", "axle_sin", "inv_axle_sin", "inv_slope_norm",  # ``tire.slope_roots``
    "distance_in",                       # the hub's height above the tangent plane below it
    "normal_x", "normal_y", "normal_z",  # that plane's upward unit normal, global
    "offset_x", "offset_y", "offset_z",  # o: the tire's undeformed lowest point on it from the hub, in
    "extent_in",                         # E = -o . n
    "inv_tread",                         # 1 / |t| for the tread's t = u x n, 0 for a tire on its side
))
"""The heightfield's tangent plane below one tire's hub and the tire's shape on it (a
tire at a time, from its cell in rows HEIGHTFIELD_CELL and its corner slot), for its
contact."""

HULL_CORNER = _rows.group("HullCorner", ("from_g_x", "from_g_y", "from_g_z"))
"""The hull corner whose heightfield contact is being computed (a corner at a time):
its position from G, global (in)."""

HULL = _rows.group("Hull", (
    "fx_lbf", "fy_lbf", "fz_lbf", "mx_g_in_lbf", "my_g_in_lbf", "mz_g_in_lbf"))
"""Sum of the hull corners' forces and moments about G, global."""

N_ROWS = _rows.next_row

GRID_START = N_ROWS * LANES
"""Where a batch's heightfield starts in a block's work array, after the lane rows: the
header ``HEIGHTFIELD`` then the heights (in, up), row by row along y, each row along x."""
HEIGHTFIELD = namedtuple("HeightfieldHeader", (
    "n_x", "n_y", "x0_in", "y0_in", "spacing_in", "inv_spacing_per_in", "max_height_in",
    "tread_axle_z_limit",  # an axle with |u_z| below this is parallel to no normal of the grid
))(*range(8))
