"""The Adams runs of the thesis's Chapter 4 ("ADAMS SIMULATIONS AND RESULTS"), as data.

Every figure here (torques, times, grades, bump sizes, distances, axle speeds, outcomes) is
the thesis's, not ours: nothing was run or fitted to produce it. The Adams model, its input
figures and its plots are lost (only the prose survives), so each run records what the text
says, with a verbatim quote for each reported figure, and labels as a ``reading`` whatever
the text leaves open (how long a run lasts, how a ramp-down goes, which side drives a
circle, where a bump is). ``notes`` records arithmetic that tests the figures, inconsistencies,
and the cross-references Chapters 5 and 6 make to these runs.

Units are the thesis's: time in s, torque in lbf-in (``*_in_lbf``; the text says "applied to
the wheels" / "on one set of wheels" and never whether the figure is per wheel or per side,
at the motor or at the axle), lengths in inches, angles in degrees, axle speed in rpm.
Vehicle changes are named as the model's parameters (``cg_z_in`` is in the listing's body
frame, z down: the thesis G is ``cg_z_in = -10``, 10 in above the axles).

Quotes are verbatim from the text with runs of whitespace collapsed to one space; `` ... ``
marks a dropped page number. Arithmetic in the notes takes the Appendix A wheel radius,
4 in (8 in OD, unloaded), and an axle speed n [rpm] as a wheel surface speed of
n * 2 pi * 4 / 60 in/s (1 rpm = 0.419 in/s), an upper bound on the vehicle's speed under drive.

Pure data: ``runs()`` returns every run in the thesis's order, ``by_key(key)`` one of them.
"""

from dataclasses import dataclass

__all__ = ["AdamsRun", "Reported", "Terrain", "by_key", "runs"]

OUTCOMES = ("safe", "lifted", "rolled over")
"""Values of ``AdamsRun.outcome``."""

QUANTITIES = ("distance_in", "axle_speed_rpm", "outcome", "overturn_axle_speed_rpm", "threshold")
"""Values of ``Reported.quantity``: distance travelled by G; axle speed reached; the sentence a stated
outcome comes from (``value`` None, ``statement`` says which); the axle speed at which the text says
the vehicle overturned (in this run or in a variant of it); a qualitative threshold statement
(``value`` None)."""


@dataclass(frozen=True)
class Terrain:
    """The ground of one run.

    ``kind``: "flat"; "plane" (``grade_deg`` > 0 rising along the vehicle's initial heading, the
    model's ``ground_slope_deg`` convention); "plank" (a bump of ``height_in`` lying across the
    path, at ``angle_deg`` to the crosswise direction, ``width_in`` along the path, its near edge
    ``start_x_in`` ahead of G's start on the vehicle's centreline). ``assumed`` names the fields
    (or aspects) whose value is ours, not the text's; ``note`` says why.
    """

    kind: str
    grade_deg: float = 0.0
    height_in: float | None = None
    angle_deg: float | None = None
    width_in: float | None = None
    start_x_in: float | None = None
    assumed: tuple[str, ...] = ()
    note: str = ""


@dataclass(frozen=True)
class Reported:
    """One figure or statement the text reports for a run, with the sentence it comes from."""

    quantity: str
    value: float | None
    quote: str
    statement: str = ""  # for thresholds: the statement in short


@dataclass(frozen=True)
class AdamsRun:
    """One Adams run of Chapter 4.

    The torque of each side is piecewise linear through the knots (``times_s``,
    ``*_torque_in_lbf``); None where the text gives no torque (its figure is lost).
    ``input_quotes`` are the sentences the inputs (torque, vehicle) come from; the terrain's are in
    ``terrain.note``. ``end_time_s`` is when the run ends (``end_time_stated`` False: our reading).
    ``outcome`` is one of ``OUTCOMES`` (``outcome_stated`` False: implied, see ``reading``).
    """

    key: str
    section: str
    title: str
    times_s: tuple[float, ...] | None
    left_torque_in_lbf: tuple[float, ...] | None
    right_torque_in_lbf: tuple[float, ...] | None
    input_quotes: tuple[str, ...]
    end_time_s: float | None
    end_time_stated: bool
    terrain: Terrain
    vehicle_changes: tuple[tuple[str, float], ...]
    outcome: str
    outcome_stated: bool
    reported: tuple[Reported, ...]
    reading: tuple[str, ...]
    notes: tuple[str, ...]

    def _value(self, quantity):
        values = [r.value for r in self.reported if r.quantity == quantity]
        return values[0] if values else None

    @property
    def distance_in(self):
        """Distance travelled by G, in (None: the text gives none)."""
        return self._value("distance_in")

    @property
    def axle_speed_rpm(self):
        """Axle speed the run reached, rpm (None: the text gives none)."""
        return self._value("axle_speed_rpm")

    @property
    def thresholds(self):
        """The overturn statements: ``Reported`` rows of quantity overturn_axle_speed_rpm or threshold."""
        return tuple(r for r in self.reported if r.quantity in ("overturn_axle_speed_rpm", "threshold"))

    def torque_at(self, t_s):
        """(left, right) torque at time ``t_s``, lbf-in, linear between knots and held past the last.

        Raises ValueError if the text gives no torque for this run.
        """
        if self.times_s is None:
            raise ValueError(f"{self.key}: the text gives no torque profile (see reading)")
        return _interp(self.times_s, self.left_torque_in_lbf, t_s), _interp(self.times_s, self.right_torque_in_lbf, t_s)


def _interp(times, values, t):
    if t <= times[0]:
        return values[0]
    for (t0, v0), (t1, v1) in zip(zip(times, values), zip(times[1:], values[1:])):
        if t <= t1:
            return v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    return values[-1]


_FLAT = Terrain("flat")

_RAMP_NOTE = ("The text gives the grade (2 deg) but not its direction. Read as uphill along the run: with the same "
              "torque the ramp run covers 760 in against 895 in on the flat (4.1.1.2).")

_BUMP_POSITION_NOTE = ("The text gives no width, cross-section or position of the bump; width_in = 4 (rectangular "
                       "section) and start_x_in = 300 (reached after the 1 s torque ramp, at full speed, in both bump "
                       "runs) are assumed, not the thesis's.")

_RAISED_CG = (("cg_z_in", -15.0),)

_RAISED_CG_READING = ("Vehicle: 'moved up by 5 inches' is taken from the thesis G (cg_z_in = -10, 10 in above the "
                      "axles in the listing and Appendix A) to cg_z_in = -15; the text does not give the Adams G's "
                      "height itself.")


_RUNS = (
    AdamsRun(
        key="straight_constant_torque",
        section="4.1.1.1",
        title="Straight line on a flat road, constant torque",
        times_s=(0.0, 1.0, 6.0),
        left_torque_in_lbf=(0.0, 11.0, 11.0),
        right_torque_in_lbf=(0.0, 11.0, 11.0),
        input_quotes=(
            "In order to achieve a straight line, the same torque was provided on both sides.",
            "The torque was increased to 11 lbf-inch over 1 second and held for 5 seconds",
        ),
        end_time_s=6.0,
        end_time_stated=False,
        terrain=_FLAT,
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("distance_in", 906.0, "The simulated distance travelled by the vehicle was 906 inch."),
        ),
        reading=(
            "Run length: the text does not say the run ends when the 5 s hold ends, nor gives a ramp-down; read as "
            "ending at 6 s with the torque still at 11.",
            "Outcome: the text reports no lift or overturn; read as safe.",
        ),
        notes=(
            "Arithmetic: 906 in / 6 s = 151 in/s mean, i.e. 360 rpm of a 4 in wheel.",
            "Distance method: 'This was measured by plotting the displacement of the center of gravity during the "
            "entire simulation'; the later runs say 'obtained in the same way'.",
            "Chapter 5: the MATLAB flat straight run (5.4.1.1) gives 901 in and makes no comparison; it is 0.55 % "
            "from 906. 5.4.1.2 credits 'the Adams simulations (895 inches) in section 4.1.1.1', but 895 in is "
            "4.1.1.2's figure (accelerating); 4.1.1.1's own text says 906 in.",
        ),
    ),
    AdamsRun(
        key="straight_accelerating",
        section="4.1.1.2",
        title="Accelerating on a flat road",
        times_s=(0.0, 5.0),
        left_torque_in_lbf=(0.0, 31.25),
        right_torque_in_lbf=(0.0, 31.25),
        input_quotes=(
            "the torque applied on both sets of wheels must be the same, and increasing.",
            "The applied torque to achieve this maneuver was increased linearly to 31.25 lbf- inch over 5 seconds.",
        ),
        end_time_s=5.0,
        end_time_stated=False,
        terrain=_FLAT,
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("distance_in", 895.0, "The simulated distance travelled by the vehicle was 895 inch."),
        ),
        reading=(
            "Run length: the text gives only the 5 s linear rise; read as ending at 5 s, at the peak torque.",
            "Outcome: no lift or overturn reported; read as safe.",
        ),
        notes=(
            "Arithmetic: 895 in in 5 s from rest is a mean of 179 in/s (427 rpm of a 4 in wheel), so the peak speed "
            "is well above 427 rpm; with a longer run (e.g. 6 s as the other straight runs) it would be lower. The "
            "text does not settle which.",
            "Chapter 5: 5.4.1.2 (MATLAB, 891 in) says it 'matches the Adams simulations (895 inches) in section "
            "4.1.1.1.' The figure is this section's; the section number is wrong (4.1.1.1 says 906 in).",
        ),
    ),
    AdamsRun(
        key="ramp_accelerating",
        section="4.1.1.3",
        title="Accelerating up a 2 deg ramp",
        times_s=(0.0, 5.0),
        left_torque_in_lbf=(0.0, 31.25),
        right_torque_in_lbf=(0.0, 31.25),
        input_quotes=(
            "a ramp of 2 degrees was created and it was made to move on a straight line by applying equal torque on "
            "both wheels.",
            "The applied torque was increased linearly to 31.25 lbf-inch over 5 seconds.",
        ),
        end_time_s=5.0,
        end_time_stated=False,
        terrain=Terrain("plane", grade_deg=2.0, assumed=("grade direction (uphill)",), note=_RAMP_NOTE),
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("distance_in", 760.0, "The simulated distance travelled by the vehicle was 760 inch."),
        ),
        reading=(
            "Run length: as 4.1.1.2, read as ending at 5 s at the peak torque.",
            "Grade direction: read as uphill (see terrain.note).",
            "Outcome: no lift or overturn reported; read as safe.",
        ),
        notes=(
            "Chapter 5: 5.4.1.3 (MATLAB, 776 in) calls it 'comparable to 761 inches from Adams simulation in "
            "Section 4.1.1.2'. Two slips: this section's own figure is 760 in (not 761), and the section is 4.1.1.3 "
            "(4.1.1.2 is the flat run, 895 in).",
            "Chapter 6: 'deviation of 1.9% (776 inches vs 761 inches)': 15/776 = 1.93 % (relative to MATLAB); "
            "15/761 = 1.97 %; with this section's 760 in, 16/760 = 2.1 %.",
        ),
    ),
    AdamsRun(
        key="oblique_bump",
        section="4.1.1.4",
        title="Straight run over an oblique 2 in bump at 6 deg",
        times_s=(0.0, 1.0, 6.0),
        left_torque_in_lbf=(0.0, 9.0, 9.0),
        right_torque_in_lbf=(0.0, 9.0, 9.0),
        input_quotes=(
            "the torque applied on both sides of the vehicle was increased to 9 lbf-inch over 1 second and held for "
            "5 seconds to get to an axle speed of 275 rpm.",
        ),
        end_time_s=6.0,
        end_time_stated=False,
        terrain=Terrain(
            "plank", height_in=2.0, angle_deg=6.0, width_in=4.0, start_x_in=300.0,
            assumed=("angle reference (to the crosswise direction)", "width_in", "start_x_in", "cross-section"),
            note=("Text: 'hitting an oblique bump (height of bump – 2 inch, angle of the bump – 6 degrees)'. The "
                  "reference of the 6 deg is not given; read as the bump's line turned 6 deg from square to the "
                  "path (the left and right tires, 16 in apart, meet it 16 tan 6 = 1.7 in apart along the path). "
                  "Other readings the words allow: 6 deg to the direction of travel (the sides would meet it "
                  "16 / tan 6 = 152 in apart), or a 6 deg slope of the bump's face. " + _BUMP_POSITION_NOTE),
        ),
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("axle_speed_rpm", 275.0, "the torque applied on both sides of the vehicle was increased to "
                     "9 lbf-inch over 1 second and held for 5 seconds to get to an axle speed of 275 rpm."),
            Reported("outcome", None, "The vehicle rolled over when applied with a higher torque.",
                     statement="safe, by implication: only a higher torque rolled it over"),
            Reported("threshold", None, "The vehicle rolled over when applied with a higher torque.",
                     statement="rolled over with a higher torque (value not given)"),
            Reported("distance_in", 1115.0,
                     "The simulated distance travelled by the vehicle was 1115 inch as shown below in Fig 4.10."),
        ),
        reading=(
            "Run length: read as ending at 6 s (1 s ramp + 5 s hold), as 4.1.1.1.",
            "Outcome: safe, implied by 'rolled over when applied with a higher torque'.",
        ),
        notes=(
            "Inconsistent distance: 275 rpm * 2 pi * 4 in / 60 = 115.2 in/s, so 6 s can cover at most ~691 in "
            "(less with the 1 s ramp), not 1115 in; 1115 in needs 9.7 s at a steady 275 rpm, or a mean of 186 in/s "
            "(443 rpm) over 6 s. Either the run lasted longer than its torque profile, or the distance (or the "
            "275 rpm) belongs to another run, e.g. the higher-torque one that rolled over; the text does not say.",
            "Out of line with its neighbours too: 9 lbf-in here gives 1115 in, while 11 lbf-in (4.1.1.1) gives "
            "906 in and 15 lbf-in (4.1.1.5) 953 in over the same 6 s profile.",
            "Not taken up in Chapters 5 or 6.",
        ),
    ),
    AdamsRun(
        key="straight_bump",
        section="4.1.1.5",
        title="Straight run over a straight 1 in bump",
        times_s=(0.0, 1.0, 6.0),
        left_torque_in_lbf=(0.0, 15.0, 15.0),
        right_torque_in_lbf=(0.0, 15.0, 15.0),
        input_quotes=(
            "the same torque is to be applied on both sets of wheels and a road with a straight bump of about 1 inch "
            "height was used.",
            "The torque applied was increased to 15 lbf-inch over 1 second and held for 5 seconds to get an axle "
            "speed of 455 rpm.",
        ),
        end_time_s=6.0,
        end_time_stated=False,
        terrain=Terrain(
            "plank", height_in=1.0, angle_deg=0.0, width_in=4.0, start_x_in=300.0,
            assumed=("angle_deg (square to the path)", "width_in", "start_x_in", "cross-section"),
            note=("Text: 'a straight bump of about 1 inch height'; 'straight' read as square to the path "
                  "(angle_deg = 0), the counterpart of 4.1.1.4's oblique bump. " + _BUMP_POSITION_NOTE),
        ),
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=True,
        reported=(
            Reported("axle_speed_rpm", 455.0, "The torque applied was increased to 15 lbf-inch over 1 second and "
                     "held for 5 seconds to get an axle speed of 455 rpm."),
            Reported("outcome", None, "the bump at this speed and was still stable.",
                     statement="safe: stable on hitting the bump at 455 rpm"),
            Reported("overturn_axle_speed_rpm", 550.0, "The vehicle rolled over on hitting the same bump when the "
                     "axle speed was increased above 550 rpm.",
                     statement="rolled over on the same bump with the axle speed above 550 rpm"),
            Reported("distance_in", 953.0,
                     "The simulated distance travelled by the vehicle was 953 inch as shown in Fig 4.13."),
        ),
        reading=(
            "Run length: read as ending at 6 s (1 s ramp + 5 s hold).",
        ),
        notes=(
            "Arithmetic fits: 455 rpm -> 190.6 in/s; 953 in is 5.0 s at that speed, within the 6 s run.",
            "The torque of the overturning variant (> 550 rpm) is not given. 550 rpm exceeds Appendix A's motor "
            "maximum speed (500 rpm); the Adams runs are torque-driven, so this is not a contradiction within "
            "Chapter 4.",
            "Not taken up in Chapters 5 or 6.",
        ),
    ),
    AdamsRun(
        key="circle_flat_raised_cg",
        section="4.1.2.1",
        title="Circular motion on a flat road, CG raised 5 in",
        times_s=(0.0, 1.0, 9.0, 10.0),
        left_torque_in_lbf=(0.0, 15.9, 15.9, 0.0),
        right_torque_in_lbf=(0.0, 0.0, 0.0, 0.0),
        input_quotes=(
            "Torque applied on one set of wheels was increased to 15.9 lbf-inch over 1 second, held for 8 seconds, "
            "and brought down to 0 again as shown in Fig 4.15.",
            "On the other side, it was maintained at zero.",
            "The mass center of the vehicle in this case was moved up by 5 inches.",
        ),
        end_time_s=10.0,
        end_time_stated=False,
        terrain=_FLAT,
        vehicle_changes=_RAISED_CG,
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("distance_in", 1638.0,
                     "The simulated distance travelled by the vehicle was 1638 inch as shown in Fig 4.16."),
            Reported("axle_speed_rpm", 398.0, "The simulation produces axle speeds up to 398 rpm."),
            Reported("overturn_axle_speed_rpm", 563.0, "Higher torque shown in Fig 4.18 produced axle speeds up to "
                     "563 rpm at which the vehicle overturned.",
                     statement="overturned with a higher torque, at up to 563 rpm (run circle_flat_raised_cg_higher)"),
        ),
        reading=(
            "Driven side: the text says 'one set of wheels', not which. Read as the left driven and the right at "
            "zero (a right turn), the thesis's habit: its J-turn (4.1.4) keeps the left and cuts the right, as do "
            "the listing's turning plans.",
            "Ramp-down: 'brought down to 0 again' gives no duration; read as 1 s, like the ramp-up, so the run ends "
            "at 10 s (the text gives no run length either).",
            "Outcome: safe, implied by the next sentence (only the higher torque overturned).",
            _RAISED_CG_READING,
        ),
        notes=(
            "Distance vs speed: 398 rpm -> 166.7 in/s at the driven wheels; 1638 in needs 9.8 s at that speed, 98 % "
            "of the 10 s read above, with ramps at both ends, while on a circle G moves slower than the outer "
            "(driven) side. Tight to implausible unless the run went on after the torque ended or the ramp-down was "
            "slower; the text gives neither.",
            "Method: a circle's 'displacement of the center of gravity' (4.1.1.1's method) is bounded by the circle's "
            "diameter, so 1638 in must be a path length.",
            "Not taken up in Chapters 5 or 6 (Chapter 6 calls curve motion future work for the MATLAB model).",
        ),
    ),
    AdamsRun(
        key="circle_flat_raised_cg_higher",
        section="4.1.2.1",
        title="Circular motion on a flat road, CG raised 5 in, higher torque (overturned)",
        times_s=None,
        left_torque_in_lbf=None,
        right_torque_in_lbf=None,
        input_quotes=(
            "Higher torque shown in Fig 4.18 produced axle speeds up to 563 rpm at which the vehicle overturned.",
        ),
        end_time_s=None,
        end_time_stated=False,
        terrain=_FLAT,
        vehicle_changes=_RAISED_CG,
        outcome="rolled over",
        outcome_stated=True,
        reported=(
            Reported("axle_speed_rpm", 563.0, "Higher torque shown in Fig 4.18 produced axle speeds up to 563 rpm at "
                     "which the vehicle overturned."),
            Reported("outcome", None, "Higher torque shown in Fig 4.18 produced axle speeds up to 563 rpm at which "
                     "the vehicle overturned.", statement="rolled over"),
            Reported("overturn_axle_speed_rpm", 563.0, "Higher torque shown in Fig 4.18 produced axle speeds up to "
                     "563 rpm at which the vehicle overturned.", statement="overturned at up to 563 rpm"),
            Reported("distance_in", 1108.0, "The simulated distance travelled was 1108 inch as shown in Fig 4.19."),
        ),
        reading=(
            "Torque: given only by the lost Fig 4.18, so none is recorded; presumably the 4.1.2.1 shape (one side, "
            "1 s up, held, down) with a peak above 15.9 lbf-in (the list of figures captions Fig 4.18 'Input torque "
            "applied to one set of wheels', the body 'Input torque applied to the wheels').",
            _RAISED_CG_READING,
        ),
        notes=(
            "Arithmetic fits: 563 rpm -> 235.8 in/s; 1108 in needs at least 4.7 s.",
            "563 rpm exceeds Appendix A's motor maximum speed (500 rpm); torque-driven, so not a contradiction "
            "within Chapter 4.",
        ),
    ),
    AdamsRun(
        key="circle_ramp_raised_cg",
        section="4.1.2.2",
        title="Circular motion on a 2 deg ramp",
        times_s=(0.0, 1.0, 9.0, 10.0),
        left_torque_in_lbf=(0.0, 15.9, 15.9, 0.0),
        right_torque_in_lbf=(0.0, 0.0, 0.0, 0.0),
        input_quotes=(
            "a torque of 15.9 lbf-inch was increased over 1 second, held for 8 ... seconds, and brought down to 0 "
            "again on one side of the vehicle as shown in Fig 4.21.",
            "The other side was held at zero.",
        ),
        end_time_s=10.0,
        end_time_stated=False,
        terrain=Terrain(
            "plane", grade_deg=2.0, assumed=("heading relative to the grade (starts uphill)",),
            note=("Text: 'moving on a ramp with a slope of 2 degrees'. The start heading relative to the grade is "
                  "not given; assumed to start up the grade, as the straight ramp run 4.1.1.3 is read."),
        ),
        vehicle_changes=_RAISED_CG,
        outcome="rolled over",
        outcome_stated=False,
        reported=(
            Reported("overturn_axle_speed_rpm", 530.0,
                     "The vehicle over turned at an axle speed of about 530 rpm on this ramp.",
                     statement="overturned at about 530 rpm on the ramp"),
            Reported("distance_in", 932.0,
                     "The simulated distance travelled by the vehicle was 932 inch as shown in Fig 4.22."),
        ),
        reading=(
            "Outcome: read as this 15.9 lbf-in run itself overturning, at ~530 rpm: the section shows one torque "
            "figure (Fig 4.21), gives no safe axle speed, and its 932 in is short of the flat circle's 1638 in. The "
            "words also allow 530 rpm as the threshold of an unshown higher-torque run, this run being safe.",
            "Vehicle: the section does not restate the 5 in CG raise; assumed kept from 4.1.2.1 (same torque "
            "profile, same subsection). " + _RAISED_CG_READING,
            "Driven side and ramp-down: as 4.1.2.1 (left driven, 1 s ramp-down, run ends at 10 s), not stated.",
        ),
        notes=(
            "Under the chosen reading the same 15.9 lbf-in that peaks at 398 rpm on the flat reaches ~530 rpm on a "
            "2 deg ramp, a third more; the text does not explain it (downhill stretches of the circle could add "
            "speed). 530 < 563 rpm (flat overturn) fits a ramp lowering the threshold.",
            "Not taken up in Chapters 5 or 6.",
        ),
    ),
    AdamsRun(
        key="lane_change",
        section="4.1.3",
        title="Lane change",
        times_s=(0.0, 1.0, 4.0, 5.0, 6.0),
        left_torque_in_lbf=(0.0, 10.5, 10.5, 0.0, 10.5),
        right_torque_in_lbf=(0.0, 10.5, 10.5, 10.5, 10.5),
        input_quotes=(
            "The torque that was applied was 10.5 lbf-inch increased over 1 second and held for 4 seconds on the "
            "right set of wheels.",
            "The same value was applied on the left set of wheels but was held for only 3 seconds and then dropped "
            "to 0 over one second and back up again on both the wheels.",
            "The entire simulation was run for 6 seconds, to achieve an axle speed of 430 rpm.",
        ),
        end_time_s=6.0,
        end_time_stated=True,
        terrain=_FLAT,
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("axle_speed_rpm", 430.0,
                     "The entire simulation was run for 6 seconds, to achieve an axle speed of 430 rpm."),
            Reported("overturn_axle_speed_rpm", 510.0,
                     "The vehicle rolled over when the same maneuver was performed at an axle speed of 510 rpm.",
                     statement="rolled over in the same maneuver at 510 rpm"),
        ),
        reading=(
            "Left: up over 0-1 s, held 1-4 s ('only 3 seconds'), down to 0 over 4-5 s, 'back up again' over 5-6 s "
            "(the run ends at 6 s, so the rise takes the last second).",
            "Right: up over 0-1 s, held 1-5 s ('4 seconds'); the text gives nothing for 5-6 s beyond 'back up again "
            "on both the wheels', read as the right staying at 10.5 to the end. The opening sentence ('decreased "
            "while the other was held at maximum and vice versa') implies a second dip on the right, for which the "
            "6 s run leaves no time; not modelled.",
            "Outcome: safe, implied by 'rolled over when the same maneuver was performed at ... 510 rpm'.",
        ),
        notes=(
            "As read, the profile is a single left-side dip (one heading change), not the two opposite dips of a "
            "lane change. The listing's S-turn plan03 cuts the right over 3-4 s and the left over 4-5 s, runs 8 s, "
            "and is built with speed = 1.02, i.e. 1.02 * 500 = 510 rpm, this section's overturn speed.",
            "No distance is given (only the path, Fig 4.26).",
            "Chapter 5: 5.4.2 repeats these words for the MATLAB throttle (430 rpm, 'held for 4 seconds on the "
            "right', left 3 s) and says the 510 rpm overturn 'matched Adams simulations in Section 4.1.3.'; Chapter "
            "6: 'The Axle speed at which the vehicle overturns, matched exactly in both the models.' In Chapter 5 "
            "the axle speed is the commanded throttle * 500 rpm (430 = 0.86 * 500, 510 = 1.02 * 500); Chapter 4 "
            "does not say where or when its Adams axle speed is read.",
            "Torque vs speed: 10.5 lbf-in here gives 430 rpm, while the J-turn (4.1.4) at 11.5 lbf-in gives 415 rpm, "
            "though both drive straight with both sides at full torque from 1 to 4 s.",
        ),
    ),
    AdamsRun(
        key="jturn",
        section="4.1.4",
        title="J-turn",
        times_s=(0.0, 1.0, 4.0, 5.0, 6.0),
        left_torque_in_lbf=(0.0, 11.5, 11.5, 11.5, 0.0),
        right_torque_in_lbf=(0.0, 11.5, 11.5, 0.0, 0.0),
        input_quotes=(
            "Torque on the left set of wheels was increased to 11.5 lbf-in over 1 second and held for 4 seconds.",
            "It was reduced and the right set of wheels were held for 3 seconds and reduced to 0 and maintained "
            "there.",
            "This simulation was run for 6 seconds to get an axle speed of about 415 rpm.",
        ),
        end_time_s=6.0,
        end_time_stated=True,
        terrain=_FLAT,
        vehicle_changes=(),
        outcome="safe",
        outcome_stated=False,
        reported=(
            Reported("axle_speed_rpm", 415.0,
                     "This simulation was run for 6 seconds to get an axle speed of about 415 rpm."),
            Reported("overturn_axle_speed_rpm", 530.0,
                     "The vehicle over turned when the same maneuver was performed at an axle speed of 530 rpm.",
                     statement="overturned in the same maneuver at 530 rpm"),
            Reported("distance_in", 867.0,
                     "The simulated distance travelled by the vehicle was 867 inch as shown in Fig 4.29"),
        ),
        reading=(
            "Left: up over 0-1 s, held 1-5 s; 'It was reduced' read as down to 0 over 5-6 s (the run ends at 6 s).",
            "Right: the text gives neither its ramp nor its value; read as the left's (up to 11.5 over 0-1 s, a "
            "straight approach), held 1-4 s ('3 seconds'), 'reduced to 0' read as over 4-5 s (1 s, like the lane "
            "change's drop), then held at 0. This is the shape of the listing's plan02.",
            "Outcome: safe, implied by 'over turned when the same maneuver was performed at ... 530 rpm'.",
        ),
        notes=(
            "Arithmetic fits: 415 rpm -> 173.8 in/s; 867 in needs at least 5.0 s of the 6 s.",
            "Chapter 5: 5.4.3 (MATLAB, peak throttle 0.83 = 415/500) repeats '415 rpm' and 'about 530 rpm' in the "
            "same words; Chapter 6 says the overturn speeds 'matched exactly'.",
            "Chapter 6 compares the MATLAB J-turn and straight runs ('600 inch vs 901 inch') to argue that skidding "
            "costs much distance; the Adams pair, this 867 in (11.5 lbf-in, 6 s) and 4.1.1.1's 906 in (11 lbf-in, "
            "6 s), differs by only 4 %.",
        ),
    ),
)

_BY_KEY = {run.key: run for run in _RUNS}
assert len(_BY_KEY) == len(_RUNS), "duplicate run keys"


def runs():
    """Every Adams run of Chapter 4, in the thesis's order."""
    return _RUNS


def by_key(key):
    """The run named ``key``; KeyError (listing the keys) if there is none."""
    try:
        return _BY_KEY[key]
    except KeyError:
        raise KeyError(f"no Adams run {key!r}; known: {', '.join(_BY_KEY)}") from None
