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
    "quiet_since_s",   # start of the running quiet interval after an overturn (NOT_YET: not quiet), s
    "stepping",        # Euler's step: every bit set (read as int64) where the lane is active, else 0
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
    "speed_sq_ips2",            # |velocity of G|^2, 3-D, for the rest rule (squared: no root)
    "angular_speed_sq_rad2_per_s2",  # |chassis angular velocity|^2, for the rest rule
    "upright_cos",              # global-down component of the body's z axis: 1 upright, -1 on the roof
)
OUTPUT = _rows.group("Output", OUTPUT_FIELDS)
"""What a variant's derivative reports besides the state rates, at the state it is
evaluated on: the event rules and the trajectories read these."""

STATE = _rows.span(MAX_STATES)      # the state, in the variant's order
RATE = _rows.span(MAX_STATES)       # its time derivative at the stage
STAGE_START = _rows.span(MAX_STATES)  # integrator scratch: state at the step's start
STAGE_SUM = _rows.span(MAX_STATES)    # integrator scratch: weighted sum of stage rates


def snapshot_fields(event):
    """Summary fields of the vehicle's motion at an event's first time, consecutive rows in
    this order: forward speed of G (in/s), left and right wheel speeds (rpm), lateral
    acceleration of G (g)."""
    return (f"forward_speed_at_{event}_ips", f"left_wheel_speed_at_{event}_rpm",
            f"right_wheel_speed_at_{event}_rpm", f"lateral_accel_at_{event}_g")


SUMMARY_FIELDS = (
    "status_code",
    "steps_taken",
    "first_liftoff_time_s",
    "first_liftoff_tire_index",
    *snapshot_fields("liftoff"),
    "roll_at_liftoff_deg",
    "tipup_time_s",
    *snapshot_fields("tipup"),
    "overturn_time_s",
    *snapshot_fields("overturn"),
    "pitchover_time_s",
    *snapshot_fields("pitchover"),
    "rest_time_s",
    "rest_position_code",
    "max_abs_roll_deg",
    "max_abs_pitch_deg",
    "max_left_wheel_speed_rpm",
    "max_right_wheel_speed_rpm",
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
STATUS_NAMES = ("finished", "lifted", "overturned", "diverged", "pitched_over", "tipped_up")
"""finished: every tire on the ground throughout; lifted: a tire left the ground after
touching it; overturned: |roll| passed the overturn angle; diverged: the state became
non-finite (frozen at its last finite value); pitched_over: |pitch| passed 90 deg
(flipped end over end) without a roll overturn; tipped_up: the three tires of one side
were off the ground at once, each after touching it, without a pitch-over or overturn.

A rollout's status is the most severe that applies: diverged > overturned >
pitched_over > tipped_up > lifted > finished (``kernels.events.finish_summary``).
Codes are positions here and never change: a new status is appended."""
STATUS = namedtuple("Status", STATUS_NAMES)(*range(len(STATUS_NAMES)))

EXIT_MODES = ("never", "liftoff", "overturn", "pitchover", "tipup")
"""never: run to the end of the plan; otherwise stop a lane at that event (liftoff: the
first tire lift-off; overturn, pitchover: as the statuses; tipup: the three tires of one
side off the ground at once). Codes are positions here: a new mode is appended."""
EXIT = namedtuple("Exit", EXIT_MODES)(*range(len(EXIT_MODES)))

PITCHOVER_RAD = 1.5707963267948966
"""|pitch| beyond which a vehicle has flipped end over end, rad (90 deg)."""

REST_SPEED_IPS = 0.5
"""|velocity of G| (3-D) below which an overturned vehicle may be at rest, in/s: small
against the speed of a vehicle rolling over (G moves at 65 to 90 in/s as the thesis
model's J-turn, lane change and circle overturn)."""

REST_RATE_RAD_PER_S = 0.05
"""|angular velocity| below which an overturned vehicle may be at rest, rad/s (about
3 deg/s): small against the 6 to 8 rad/s of the thesis model's overturns."""

REST_HOLD_S = 0.25
"""How long both speeds must stay below their limits, without a break, for an overturned
vehicle to be at rest, s: long enough that the apex of a bounce or the turning point of
a rocking body (where both speeds pass near zero for a few steps) does not count."""

REST_POSITIONS = ("wheels", "side", "roof")
"""How an overturned vehicle came to rest, by the upright cosine (``OUTPUT.upright_cos``)
when rest is declared: wheels: above cos 45 deg; roof: below -cos 45 deg; side: between.
Codes are positions here."""
REST_POSITION = namedtuple("RestPosition", REST_POSITIONS)(*range(len(REST_POSITIONS)))

REST_UPRIGHT_COS = 0.7071067811865476
"""cos 45 deg: the upright cosine bounding "wheels" (above) and "roof" (below its negative)."""
