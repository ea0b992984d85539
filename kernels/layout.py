"""Lane-block work-array layout, generated from named fields.

A batch is processed in blocks of ``LANES`` vehicles. Each block owns one flat
float64 work array; quantity ``row`` of lane ``l`` lives at ``row * LANES + l``.
Keeping every per-lane quantity in one array at constant offsets lets LLVM
vectorize the lane loops without runtime alias checks.

Rows come in groups, each a named tuple of row numbers generated from its field
names (``STATE.roll_rad`` is a row, ``STATE[0]`` the group's first). Numba freezes
global named tuples of ints as compile-time constants. The groups here are shared by
every model variant and come first; a variant's own rows (parameters, kinematics,
tire outputs) follow from ``COMMON_ROWS`` (see ``kernels.models``).
"""

from collections import namedtuple

LANES = 16
"""Vehicles per lane block (a multiple of the 8 doubles of an AVX-512 vector)."""

GC_LBM_IN_PER_LBF_S2 = 32.174 * 12
"""g_c, lbm*in/(lbf*s^2): converts lbf to lbm*in/s^2, as the listing writes it."""

TIRES = ("LF", "LM", "LA", "RF", "RM", "RA")
"""Tire order of the listing: left front, middle, aft, then right."""

MAX_STATES = 24
"""State rows reserved for every variant; a variant uses the first ``n_states``."""


class RowAllocator:
    """Hands out consecutive rows of a work array, group by group."""

    def __init__(self, first_row=0):
        self.next_row = first_row

    def group(self, name, fields):
        """A named tuple ``name`` mapping each field to its own row."""
        rows = namedtuple(name, fields)(*range(self.next_row, self.next_row + len(fields)))
        self.next_row += len(fields)
        return rows

    def span(self, count):
        """First row of ``count`` consecutive rows (an array indexed from it)."""
        first = self.next_row
        self.next_row += count
        return first


def index_of(names):
    """{name: position} of a tuple of names."""
    return {name: i for i, name in enumerate(names)}


_rows = RowAllocator()

CONTROL = _rows.group("Control", (
    "t_s",             # the lane's step clock, steps * dt, s
    "stage_t_s",       # the time the derivative is evaluated at (an integrator stage), s
    "step",            # steps the lane has taken
    "active",          # 1.0 while the lane is stepping
    "n_steps",         # steps this lane must take
    "exit_mode",       # EXIT_* code
    "overturn_rad",    # |roll| threshold of an overturn, rad
    "diverged",        # 1.0 once a non-finite state was refused
    "inv_gravity_s2_per_in",  # 1 / the variant's gravity, for accelerations in g (set by its init_lane)
    "step_distance_in",  # horizontal distance of the step being taken, added when it commits
))
TOUCHED = _rows.group("Touched", TIRES)  # 1.0 once the tire has touched the ground

SEGMENT = _rows.group("Segment", (
    "t0_s", "t1_s", "left0", "left_per_s", "right0", "right_per_s", "advance_at_s"))
"""The throttle-plan segment in force: start and end time, per side the value at the
start and the slope (1/s), and the time the lane moves to its next segment (s)."""

OUTPUT_FIELDS = (
    "throttle_left", "throttle_right",
    "motor_torque_left_in_lbf", "motor_torque_right_in_lbf",
    *(f"normal_force_{tire}_lbf" for tire in TIRES),
    *(f"contact_{tire}" for tire in TIRES),
    "roll_rad", "pitch_rad",
    "left_wheel_speed_rad_per_s", "right_wheel_speed_rad_per_s",
    "forward_speed_ips",        # velocity of G along the heading
    "ground_speed_ips",         # horizontal speed of G, for the distance travelled
    "lateral_accel_ips2",       # acceleration of G toward the heading's right
    "speed_ips",                # |velocity of G|, 3-D, for the rest rule
    "angular_speed_rad_per_s",  # |chassis angular velocity|, for the rest rule
    "upright_cos",              # global-down component of the body's z axis: 1 upright, -1 on the roof
)
OUTPUT = _rows.group("Output", OUTPUT_FIELDS)
"""What a variant's derivative reports besides the state rates, at the state it is
evaluated on: the event rules and the trajectories read these."""

STATE = _rows.span(MAX_STATES)      # the state, in the variant's order
RATE = _rows.span(MAX_STATES)       # its time derivative at the stage
STAGE_START = _rows.span(MAX_STATES)  # integrator scratch: state at the step's start
STAGE_SUM = _rows.span(MAX_STATES)    # integrator scratch: weighted sum of stage rates

SUMMARY_FIELDS = (
    "status_code",
    "steps_taken",
    "first_liftoff_time_s",
    "first_liftoff_tire_index",
    "forward_speed_at_liftoff_ips",
    "left_wheel_speed_at_liftoff_rpm",
    "right_wheel_speed_at_liftoff_rpm",
    "lateral_accel_at_liftoff_g",
    "roll_at_liftoff_deg",
    "overturn_time_s",
    "pitchover_time_s",
    "max_abs_roll_deg",
    "max_abs_pitch_deg",
    "distance_travelled_in",
    *(f"liftoff_time_{tire}_s" for tire in TIRES),
    *(f"min_normal_force_{tire}_lbf" for tire in TIRES),
)
SUMMARY = _rows.group("Summary", SUMMARY_FIELDS)
"""Per-lane event summary, copied out when the lane stops (then final states follow)."""

COMMON_ROWS = _rows.next_row
"""Rows shared by every variant; a variant's own rows start here."""

NOT_YET = -1.0
"""Event times before the event: times are >= 0 (no NaN sentinel, so the kernels can
be compiled assuming finite arithmetic)."""

NO_LOAD_YET = 1e300
"""Minimum-load accumulator before any load was seen (becomes NaN in the result)."""


def result_names(state_names):
    """Columns of a kernel result row: the summary, then ``final_<state>``."""
    return (*SUMMARY_FIELDS, *(f"final_{name}" for name in state_names))


def trajectory_names(state_names):
    """Columns of a recorded trajectory row: time, the state, the derivative's outputs."""
    return ("t_s", *state_names, "throttle_left", "throttle_right",
            "motor_torque_left_in_lbf", "motor_torque_right_in_lbf",
            *(f"normal_force_{tire}_lbf" for tire in TIRES), "reported_roll_rad", "reported_pitch_rad")


TRAJ_OUTPUTS = (OUTPUT.throttle_left, OUTPUT.throttle_right, OUTPUT.motor_torque_left_in_lbf,
                OUTPUT.motor_torque_right_in_lbf,
                *(getattr(OUTPUT, f"normal_force_{tire}_lbf") for tire in TIRES),
                OUTPUT.roll_rad, OUTPUT.pitch_rad)
"""OUTPUT rows recorded in a trajectory row after the state, in ``trajectory_names`` order."""

# ---- codes ------------------------------------------------------------------------------
STATUS_NAMES = ("finished", "lifted", "overturned", "diverged", "pitched_over")
"""finished: every tire on the ground throughout; lifted: a tire left the ground after
touching it; overturned: |roll| passed the overturn angle; diverged: the state became
non-finite (frozen at its last finite value); pitched_over: |pitch| passed 90 deg
(flipped end over end) without a roll overturn."""
STATUS = namedtuple("Status", STATUS_NAMES)(*range(len(STATUS_NAMES)))

EXIT_MODES = ("never", "liftoff", "overturn", "pitchover")
"""never: run to the end of the plan; otherwise stop a lane at that event."""
EXIT = namedtuple("Exit", EXIT_MODES)(*range(len(EXIT_MODES)))

PITCHOVER_RAD = 1.5707963267948966
"""|pitch| beyond which a vehicle has flipped end over end, rad (90 deg)."""
