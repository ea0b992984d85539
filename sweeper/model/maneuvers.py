"""Throttle plans (maneuvers) as data: breakpoint times (s) and left/right throttle.

Entries are fractions of the peak throttle: the listing's ``speed`` is the peak, and
every nonzero entry of its plans is ``speed``, so here they are 1.0 and a rollout's
peak throttle multiplies them. Between breakpoints the throttle is linear in time
(the listing's ``interp1``).

Three families of named plans:

- ``LISTING_PLANS``: the listing's plan01..plan04 (``sixwh_throttle.m``).
- ``THESIS_TEXT_PLANS``: maneuvers the thesis describes in prose only (Chapter 4
  circle, Chapter 5 accelerating straight run); their figures are lost, so each
  description says how the text was read.
- ``STUDY_PLANS``: plans this package adds for its studies (not from the thesis).

Every named plan also exists mirrored (left and right swapped), as
``<name>_mirrored``. User plans are read from TOML or CSV with ``load_plan``.

A plan may end with a settle phase (``with_settle``): extra time after the maneuver,
the throttle held at its last value or cut to zero, so that motion the maneuver
started (a roll that has not yet reached 90 deg when the plan ends) can finish.
"""

import csv
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MIRROR_SUFFIX = "_mirrored"


@dataclass(frozen=True)
class Plan:
    """A throttle plan: ``times_s`` from 0, increasing; ``left``/``right`` per breakpoint."""

    name: str
    times_s: tuple
    left: tuple
    right: tuple
    description: str = ""
    settle_s: float = 0.0
    settle_throttle: str = "hold"

    @property
    def duration_s(self):
        """Length of the whole plan, settle phase included, s."""
        return self.times_s[-1]

    @property
    def maneuver_duration_s(self):
        """Length of the plan before its settle phase, s."""
        return self.times_s[-1] - self.settle_s

    def mirrored(self):
        """The same plan with left and right swapped (turns the other way)."""
        return Plan(self.name + MIRROR_SUFFIX, self.times_s, self.right, self.left,
                    f"{self.description} (left and right swapped)", self.settle_s, self.settle_throttle)

    def as_arrays(self):
        return (np.asarray(self.times_s, float), np.asarray(self.left, float),
                np.asarray(self.right, float))


LISTING_PLANS = {
    "straight": Plan("straight", (0.0, 2.0, 6.0, 8.0), (0, 1, 1, 1), (0, 1, 1, 1),
                     "plan01: ramp up over 2 s, hold to 8 s (the listing never slows down)"),
    "jturn": Plan("jturn", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0), (0, 1, 1, 1, 1, 0), (0, 1, 1, 1, 0, 0),
                  "plan02: J-turn, up over 1 s, straight to 4 s, right cut to 0 by 5 s, left by 6 s"),
    "lane_change": Plan("lane_change", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0, 8.0),
                        (0, 1, 1, 1, 0, 1, 1), (0, 1, 1, 0, 1, 1, 1),
                        "plan03: S-turn / lane change, 8 s"),
    "sturn_long": Plan("sturn_long", (0.0, 1.0, 3.0, 4.0, 5.0, 6.0, 11.0),
                       (0, 1, 1, 1, 0, 1, 1), (0, 1, 1, 0, 1, 1, 1),
                       "plan04: plan03 held to 11 s"),
}
"""The listing's plan01..plan04 (sixwh_throttle.m), normalized to a peak of 1."""

LISTING_PEAKS = {"straight": 0.87, "jturn": 0.90, "lane_change": 1.02, "sturn_long": 1.02}
"""The ``speed`` each listing plan is built with."""

THESIS_TEXT_PLANS = {
    "circle": Plan(
        "circle", (0.0, 1.0, 9.0, 10.0), (0, 1, 1, 0), (0, 0, 0, 0),
        "Chapter 4.1.2 circle: one side ramped up over 1 s, held for 8 s and brought back "
        "to 0, the other side held at zero throttle. Read as: left driven (turns right, "
        "like the listing's first turns), the ramp down taken as 1 s like the ramp up "
        "(the text gives no duration); Chapter 4 drives torque in Adams, here the peak is "
        "a throttle."),
    "accelerating_straight": Plan(
        "accelerating_straight", (0.0, 8.0), (0, 1), (0, 1),
        "Chapter 5.4.1.2 accelerating straight run: both sides equal, throttle "
        "'monotonically increasing'. Read as a linear rise from 0 to the peak over 8 s "
        "(the length of plan01; Chapter 4's Adams run rises linearly for 5 s)."),
}
"""Maneuvers the thesis describes only in prose, normalized to a peak of 1."""

STUDY_PLANS = {
    "steady_circle": Plan(
        "steady_circle", (0.0, 40.0), (0, 1), (0, 0),
        "not from the thesis: the circle's driven side (left) rising linearly from 0 to the "
        "peak over 40 s, the other side at zero throttle, so the speed on the circle grows "
        "quasi-statically (used by the static-stability-factor study)."),
}
"""Plans this package adds for its studies, normalized to a peak of 1."""

NAMED_PLANS = {**LISTING_PLANS, **THESIS_TEXT_PLANS, **STUDY_PLANS}
"""Every plan ``plan_named`` knows without the mirror suffix."""


SETTLE_THROTTLES = ("hold", "zero")
"""What the throttle does in a settle phase: stays at the plan's last value, or is cut to zero."""

ZERO_CUT_S = 0.001
"""A settle phase at zero throttle cuts the throttle linearly over this time, s (one thesis step);
a ramp, not a jump, because breakpoint times must increase."""


def with_settle(plan, settle_s, settle_throttle="hold"):
    """``plan`` followed by ``settle_s`` seconds of settle phase, the throttle held or zero.

    Parameters
    ----------
    plan : Plan
        A plan without a settle phase.
    settle_s : float
        Length of the settle phase, s (0: the plan unchanged).
    settle_throttle : {"hold", "zero"}
        "hold" keeps each side's last throttle; "zero" cuts both to zero over
        ``ZERO_CUT_S``. The listing's motor law (torque proportional to throttle x
        no-load speed minus wheel speed) makes zero throttle a strong brake on a
        moving vehicle, so "zero" is a maneuver of its own where the plan ends
        under throttle; plans that end at zero throttle (jturn, circle) settle the
        same either way.

    Returns a Plan of the same name with the phase's breakpoints appended,
    ``settle_s`` and ``settle_throttle`` set. Raises ValueError naming the field.
    """
    if settle_throttle not in SETTLE_THROTTLES:
        raise ValueError(f"settle_throttle must be one of {', '.join(SETTLE_THROTTLES)}, got {settle_throttle!r}")
    if isinstance(settle_s, bool) or not isinstance(settle_s, (int, float)) or not (
            math.isfinite(settle_s) and settle_s >= 0):
        raise ValueError(f"settle_s must be a finite number of seconds >= 0, got {settle_s!r}")
    if plan.settle_s:
        raise ValueError(f"plan {plan.name!r} already has a settle phase of {plan.settle_s:g} s")
    if settle_s == 0:
        return plan
    end = plan.times_s[-1]
    times, left, right = list(plan.times_s), list(plan.left), list(plan.right)
    if settle_throttle == "zero" and (left[-1] != 0 or right[-1] != 0):
        cut = min(ZERO_CUT_S, settle_s / 2.0)
        times.append(end + cut)
        left.append(0.0)
        right.append(0.0)
    times.append(end + float(settle_s))
    left.append(left[-1] if settle_throttle == "hold" else 0.0)
    right.append(right[-1] if settle_throttle == "hold" else 0.0)
    settle = (f"{float(settle_s):g} s settle phase, throttle "
              f"{'held' if settle_throttle == 'hold' else 'cut to zero'}")
    description = f"{plan.description} + {settle}" if plan.description else settle
    return Plan(plan.name, tuple(times), tuple(left), tuple(right), description, float(settle_s),
                settle_throttle)


def plan_names():
    """Names accepted by ``plan_named``: the named plans, then their mirrored versions."""
    return tuple(NAMED_PLANS) + tuple(f"{name}{MIRROR_SUFFIX}" for name in NAMED_PLANS)


def plan_named(name):
    """The plan called ``name``; a "_mirrored" suffix swaps left and right."""
    if name in NAMED_PLANS:
        return NAMED_PLANS[name]
    if name.endswith(MIRROR_SUFFIX) and name[: -len(MIRROR_SUFFIX)] in NAMED_PLANS:
        return NAMED_PLANS[name[: -len(MIRROR_SUFFIX)]].mirrored()
    raise KeyError(f"unknown maneuver {name!r}; known: {', '.join(plan_names())}")


def resolve_plan(maneuver, dt_s=None, where="", plans=None):
    """The checked Plan of a maneuver: a Plan, or the name of one in ``plans`` or of a named plan.

    This is the one place a maneuver becomes a plan.

    Parameters
    ----------
    maneuver : str or Plan
        A plan name (``plans`` first, then ``plan_names()``) or a Plan.
    dt_s : float, optional
        Euler step, s: the plan must last at least one step (None: not checked).
    where : str
        Where the maneuver was given (for example "rollout 12"), added to messages.
    plans : mapping of str to Plan, optional
        Plans known by name besides the named ones (a sweep spec's own).

    Raises ValueError, naming ``where``, for something that is neither a name nor a
    Plan, an unknown name, a plan whose times do not start at 0 and increase or whose
    entries are not finite, or a plan shorter than ``dt_s``.
    """
    suffix = f" ({where})" if where else ""
    plans = plans or {}
    if isinstance(maneuver, Plan):
        plan = maneuver
    elif not isinstance(maneuver, str):
        raise ValueError(f"maneuver must be a plan name or a Plan, got {maneuver!r}{suffix}")
    elif maneuver in plans:
        plan = plans[maneuver]
    else:
        try:
            plan = plan_named(maneuver)
        except KeyError:
            known = ", ".join((*plans, *plan_names()))
            raise ValueError(f"unknown maneuver {maneuver!r}; known: {known}{suffix}") from None
    check_plan(plan, where)
    if dt_s is not None and plan.duration_s < dt_s:
        raise ValueError(f"dt_s = {dt_s!r} s is longer than plan {plan.name!r} "
                         f"({plan.duration_s!r} s){suffix}")
    return plan


def check_plan(plan, where=""):
    """Raise ValueError unless the plan's times start at 0 and increase, all entries finite."""
    suffix = f" ({where})" if where else ""
    times, left, right = plan.as_arrays()
    if times.ndim != 1 or times.size < 2:
        raise ValueError(f"plan {plan.name!r} needs at least 2 breakpoints, got {times.size}{suffix}")
    if left.shape != times.shape or right.shape != times.shape:
        raise ValueError(f"plan {plan.name!r}: times, left and right must have the same length{suffix}")
    for label, values in (("times_s", times), ("left", left), ("right", right)):
        bad = ~np.isfinite(values)
        if bad.any():
            raise ValueError(f"plan {plan.name!r}: {label}[{int(np.argmax(bad))}] must be finite, "
                             f"got {float(values[bad][0])!r}{suffix}")
    if times[0] != 0.0:
        raise ValueError(f"plan {plan.name!r}: times_s must start at 0, got {float(times[0])!r}{suffix}")
    steps = np.diff(times)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        raise ValueError(f"plan {plan.name!r}: times_s must increase, got {float(times[k])!r} after "
                         f"{float(times[k - 1])!r} at row {k}{suffix}")


CSV_COLUMNS = ("times_s", "left", "right")
"""Columns of a CSV plan: the names of the TOML plan's arrays and of a sweep spec's plans."""

_RENAMED = {"time_s": "times_s"}
"""Names plan files used to accept, and the one to use now."""


def _renamed_hint(where, kind, names):
    """A one-line error for the first old name in ``names``, or None."""
    for name in names:
        if name in _RENAMED:
            return ValueError(f"{where}: {kind} {name!r} is called {_RENAMED[name]!r} "
                              f"(one name in CSV and TOML plans and sweep specs)")
    return None


def load_plan(path):
    """Read a user throttle plan from a TOML or CSV file (chosen by the suffix).

    TOML: arrays ``times_s``, ``left``, ``right`` of the same length, and optionally
    ``name`` (default: the file's stem) and ``description``::

        name = "late_swerve"
        times_s = [0.0, 1.0, 4.0, 5.0, 6.0]
        left    = [0.0, 1.0, 1.0, 1.0, 0.0]
        right   = [0.0, 1.0, 1.0, 0.0, 0.0]

    CSV: a header ``times_s,left,right`` (those three columns, any order, no other)
    then one breakpoint a row; lines starting with ``#`` are skipped; the name is the
    file's stem.

    Entries are fractions of the peak throttle (a rollout's peak multiplies them);
    times are in s, start at 0 and increase. Raises ValueError naming the file and
    the problem, FileNotFoundError if there is no such file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no plan file {str(path)!r}")
    suffix = path.suffix.lower()
    if suffix == ".toml":
        plan = _plan_from_toml(path)
    elif suffix == ".csv":
        plan = _plan_from_csv(path)
    else:
        raise ValueError(f"plan file {str(path)!r}: expected a .toml or .csv suffix, got {path.suffix!r}")
    check_plan(plan, str(path))
    return plan


def _numbers(values, label, where):
    if not isinstance(values, list):
        raise ValueError(f"{where}: {label!r} must be an array of numbers, got {values!r}")
    out = []
    for i, value in enumerate(values):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}: {label}[{i}] must be a number, got {value!r}")
        out.append(float(value))
    return tuple(out)


def _plan_from_toml(path):
    where = f"plan file {str(path)!r}"
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where}: not valid TOML: {err}") from None
    unknown = sorted(set(data) - {"name", "description", *CSV_COLUMNS})
    renamed = _renamed_hint(where, "key", unknown)
    if renamed:
        raise renamed
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; expected name, description, times_s, left, right")
    missing = [key for key in ("times_s", "left", "right") if key not in data]
    if missing:
        raise ValueError(f"{where}: missing {', '.join(missing)}")
    return Plan(str(data.get("name", path.stem)),
                _numbers(data["times_s"], "times_s", where),
                _numbers(data["left"], "left", where),
                _numbers(data["right"], "right", where),
                str(data.get("description", f"user plan from {path.name}")))


def _plan_from_csv(path):
    where = f"plan file {str(path)!r}"
    with path.open(newline="") as handle:
        rows = [row for row in csv.reader(handle)
                if row and any(cell.strip() for cell in row) and not row[0].lstrip().startswith("#")]
    if not rows:
        raise ValueError(f"{where}: empty; expected a header {','.join(CSV_COLUMNS)}")
    header = [cell.strip() for cell in rows[0]]
    renamed = _renamed_hint(where, "column", header)
    if renamed:
        raise renamed
    unknown = [name for name in header if name not in CSV_COLUMNS]
    if unknown:
        raise ValueError(f"{where}: unknown column {unknown[0]!r}; expected {','.join(CSV_COLUMNS)}")
    doubled = sorted({name for name in header if header.count(name) > 1})
    if doubled:
        raise ValueError(f"{where}: column {doubled[0]!r} appears twice in the header")
    missing = [name for name in CSV_COLUMNS if name not in header]
    if missing:
        raise ValueError(f"{where}: header {header} lacks {', '.join(missing)} "
                         f"(expected {','.join(CSV_COLUMNS)})")
    columns = {name: [] for name in CSV_COLUMNS}
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{where}: data row {line - 1} has {len(row)} fields, the header {len(header)}")
        for name in CSV_COLUMNS:
            cell = row[header.index(name)].strip()
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"{where}: {name} in data row {line - 1} must be a number, "
                                 f"got {cell!r}") from None
            if not math.isfinite(value):
                raise ValueError(f"{where}: {name} in data row {line - 1} must be finite, got {cell!r}")
            columns[name].append(value)
    return Plan(path.stem, tuple(columns["times_s"]), tuple(columns["left"]), tuple(columns["right"]),
                f"user plan from {path.name}")
