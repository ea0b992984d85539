"""The side-slope study (studies/side_slope.py) runs end to end in its quick mode and its
summary says what its tables hold."""

import json
import re

import numpy as np
import pandas as pd
import pytest

from studies import side_slope
from sweeper.model.maneuvers import plan_named
from sweeper.sweeps.provenance import read_provenance

FIGURES = ("critical_speed_vs_slope.png", "tilt_table.png", "straight_traverse.png")
TABLES = ("side_slope.parquet", "tilt_table.parquet", "checks.parquet")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("side_slope")
    code = side_slope.main(["--out", str(out), "--quick"])
    return code, out


def test_turn_direction_is_read_from_the_plan():
    """A skid-steer turns away from the side it drives harder: the J-turn cuts its right side
    first and the circle drives only its left, so both turn right, toward +y (uphill)."""
    assert side_slope.turn_direction(plan_named("jturn")) == "uphill"
    assert side_slope.turn_direction(plan_named("circle")) == "uphill"
    assert side_slope.turn_direction(plan_named("jturn_mirrored")) == "downhill"
    assert side_slope.turn_direction(plan_named("straight")) == "none"
    variants = side_slope.maneuver_variants([plan_named("jturn_mirrored"), plan_named("straight")])
    assert [(p.name, d) for p, _, d in variants] == [("jturn", "uphill"), ("jturn_mirrored", "downhill"),
                                                    ("straight", "none")]


def test_quick_run_writes_its_files_with_provenance(quick_run):
    code, out = quick_run
    assert code == 0
    for name in TABLES:
        assert (out / name).is_file()
        record = read_provenance(out / name)
        assert record["made_by"] == "studies.side_slope"
        assert record["model_variant"] == "physical" and record["integrator"] == "rk4"
        assert record["arguments"]["slopes_deg"] == list(side_slope.QUICK_SLOPES_DEG)
        assert record["arguments"]["cg_heights_in"] == list(side_slope.QUICK_CG_HEIGHTS_IN)
        assert [m["turn_direction"] for m in record["arguments"]["maneuvers"]] == ["uphill", "downhill"]
        assert {"git_commit", "kernel_sources_digest", "versions", "vehicle_defaults"} <= set(record)
    for name in FIGURES:
        assert (out / "figures" / name).stat().st_size > 10_000
    summary = (out / "summary.md").read_text()
    assert "made by: `studies.side_slope`" in summary and "integrator rk4" in summary
    manifest = json.loads((out / "_study.json").read_text())
    assert manifest["study"] == "studies.side_slope"
    assert sorted(manifest["files"]) == sorted(str(p.relative_to(out)) for p in out.rglob("*")
                                               if p.is_file() and p.name != "_study.json")


def test_side_slope_table_has_one_row_per_configuration_and_event(quick_run):
    _, out = quick_run
    frame = pd.read_parquet(out / "side_slope.parquet")
    for name in ("maneuver", "base_maneuver", "turn_direction", "terrain_cross_slope_deg", "cg_height_above_axle_in",
                 "event", "outcome", "critical_throttle", "critical_commanded_axle_speed_rpm", "reading", "model",
                 "integrator", "first_liftoff_tire", "non_monotone"):
        assert name in frame.columns, name
    # 2 directions x 2 slopes x 1 CG height x 3 events
    assert len(frame) == 12
    assert set(zip(frame["maneuver"], frame["turn_direction"])) == {("jturn", "uphill"),
                                                                    ("jturn_mirrored", "downhill")}
    assert set(frame["event"]) == {"liftoff", "tipup", "overturn"}
    assert frame.loc[frame["outcome"] != "found", "critical_commanded_axle_speed_rpm"].isna().all()
    assert frame.loc[frame["outcome"] == "found", "critical_commanded_axle_speed_rpm"].notna().all()


def _liftoff_bound_rpm(frame, maneuver, slope):
    """The lift-off speed, or for an event already at the lowest throttle searched, that throttle's speed."""
    row = frame[(frame["maneuver"] == maneuver) & (frame["terrain_cross_slope_deg"] == slope)
                & (frame["event"] == "liftoff")].iloc[0]
    if row["outcome"] == "found":
        return float(row["critical_commanded_axle_speed_rpm"])
    assert row["outcome"] == "below_range", row["outcome"]
    return side_slope.floor_rpm(row)


def test_a_side_slope_lowers_the_downhill_j_turns_liftoff_speed(quick_run):
    """On a 10 deg cross-slope the uphill tires start with less load, so the J-turn turning
    downhill lifts a tire at a lower commanded speed than on level ground, by more than the
    search's resolution (0.5 rpm); on level ground both directions agree (mirror images)."""
    _, out = quick_run
    frame = pd.read_parquet(out / "side_slope.parquet")
    flat = _liftoff_bound_rpm(frame, "jturn_mirrored", 0.0)
    steep = _liftoff_bound_rpm(frame, "jturn_mirrored", 10.0)
    assert steep < flat - 10.0, (steep, flat)
    assert abs(_liftoff_bound_rpm(frame, "jturn", 0.0) - flat) <= 1.0


def test_checks_confirm_the_turn_directions(quick_run):
    """On level ground the J-turn's heading and y grow (a right turn, toward +y: uphill once
    the plane is tilted); the mirrored J-turn's shrink."""
    _, out = quick_run
    checks = pd.read_parquet(out / "checks.parquet")
    level = checks[(checks["run"] == "maneuver") & (checks["terrain_cross_slope_deg"] == 0.0)]
    right = level[level["maneuver"] == "jturn"].iloc[0]
    left = level[level["maneuver"] == "jturn_mirrored"].iloc[0]
    assert right["heading_change_in_turn_deg"] > 30 and right["y_change_in_turn_in"] > 0
    assert left["heading_change_in_turn_deg"] < -30 and left["y_change_in_turn_in"] < 0
    rest = checks[(checks["run"] == "at rest") & (checks["terrain_cross_slope_deg"] == 10.0)].iloc[0]
    # the listing's friction creeps: V_l tan(theta) / mu = 30 x tan(10 deg) / 0.8 = 6.6 in/s
    assert rest["predicted_creep_speed_ips"] == pytest.approx(30.0 * np.tan(np.radians(10.0)) / 0.8)
    assert rest["downhill_speed_last_second_ips"] == pytest.approx(rest["predicted_creep_speed_ips"], rel=0.02)


def _markdown_table(summary, heading):
    """The first table after ``heading`` in summary.md as {first cell: {column name: cell}}."""
    lines = summary[summary.index(heading):].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("|"))
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    rows = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = dict(zip(header, cells))
    return rows


def _expected_cell(row):
    if row["outcome"] == "found":
        text = f"{row['critical_commanded_axle_speed_rpm']:.0f}"
    elif row["outcome"] == "below_range":
        text = f"<={side_slope.floor_rpm(row):.0f}"
    else:
        text = "-"
    return text + ("*" if row["non_monotone"] else "")


def test_summary_numbers_are_the_parquet_numbers(quick_run):
    _, out = quick_run
    summary = (out / "summary.md").read_text()
    frame = pd.read_parquet(out / "side_slope.parquet")
    names = {"liftoff": "lift-off", "tipup": "tip-up", "overturn": "overturn"}
    for maneuver, direction in (("jturn", "turning uphill"), ("jturn_mirrored", "turning downhill")):
        table = _markdown_table(summary, f"#### {maneuver}, {direction}")
        for _, row in frame[frame["maneuver"] == maneuver].iterrows():
            column = f"{names[row['event']]}, CG {row['cg_height_above_axle_in']:g} in"
            assert table[f"{row['terrain_cross_slope_deg']:g}"][column] == _expected_cell(row), (maneuver, column)

    tilt = pd.read_parquet(out / "tilt_table.parquet")
    table = _markdown_table(summary, "## Static tilt table")
    for _, row in tilt.iterrows():
        cells = table[f"{row['cg_height_above_axle_in']:g}"]
        assert cells["SSF"] == f"{row['static_stability_factor']:.3f}"
        assert cells["rigid atan(SSF) [deg]"] == f"{row['rigid_tipping_angle_deg']:.1f}"
        assert cells["compliance-corrected [deg]"] == f"{row['compliant_tipping_angle_deg']:.1f}"
        assert cells["simulated tilt table [deg]"] == f"{row['simulated_tipping_angle_deg']:.1f}"
    # the thesis vehicle on the tilt table: within 0.5 deg of the compliance-corrected angle (tests/test_terrain.py)
    assert abs(tilt["simulated_tipping_angle_deg"] - tilt["compliant_tipping_angle_deg"]).max() < 0.5

    # the sentence on lift-off against slope: two slopes found, so the least-squares line is their difference
    for maneuver, direction in (("jturn_mirrored", "turning downhill"), ("jturn", "turning uphill")):
        flat, steep = (_liftoff_bound_rpm(frame, maneuver, s) for s in side_slope.QUICK_SLOPES_DEG)
        per_5_deg = (flat - steep) / (side_slope.QUICK_SLOPES_DEG[1] - side_slope.QUICK_SLOPES_DEG[0]) * 5.0
        match = re.search(rf"{direction} \(`{maneuver}`\) by (-?\d+) rpm", summary)
        assert match and int(match.group(1)) == round(per_5_deg), (direction, match, per_5_deg)


def test_bad_slopes_are_one_line_naming_the_option(tmp_path, capsys):
    assert side_slope.main(["--out", str(tmp_path / "x"), "--quick", "--slopes=-5,10"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("side_slope: error: --slopes") and "\n" not in err
    assert not (tmp_path / "x").exists()
