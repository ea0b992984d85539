"""The Adams-runs study (``studies.adams_scenarios``): its quick mode end to end, and its inputs."""

import math

import numpy as np
import pandas as pd
import pytest

from studies import adams_runs, adams_scenarios
from sweeper.model.vehicle import vehicle_parameters
from sweeper.sweeps.provenance import read_provenance

COLUMNS = (
    "key", "section", "torque_source", "torque_scale", "peak_torque_left_in_lbf", "peak_torque_right_in_lbf",
    "end_time_s", "terrain", "physical_status", "physical_outcome", "physical_distance_in",
    "physical_displacement_in", "physical_max_left_axle_speed_rpm", "physical_max_right_axle_speed_rpm",
    "physical_first_liftoff_time_s", "physical_tipup_time_s", "physical_overturn_time_s", "physical_pitchover_time_s",
    "physical_max_g_rise_in", "thesis_distance_in", "thesis_axle_speed_rpm", "thesis_outcome",
    "thesis_overturn_axle_speed_rpm", "distance_difference_in", "axle_speed_difference_rpm", "outcome_agrees",
    "no_rr_distance_in", "rr_distance_effect_in", "rr_share_of_distance_gap", "lossless_distance_bound_in",
    "no_slip_distance_in", "explanation",
)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("adams_scenarios")
    code = adams_scenarios.main(["--out", str(out), "--quick"])
    return code, out, pd.read_parquet(out / "adams_scenarios.parquet").set_index("key", drop=False)


def test_quick_mode_writes_the_table_figures_and_summary(quick_run):
    code, out, table = quick_run
    assert code == 0
    for name in ("adams_scenarios.parquet", "summary.md", "figures/distance_and_axle_speed.png",
                 "figures/axle_speed_vs_time.png", "figures/paths.png"):
        assert (out / name).is_file(), name
    assert not (out / "adams_thresholds.parquet").exists()  # --quick runs no threshold search
    assert list(table["key"]) == list(adams_scenarios.QUICK_KEYS)
    assert set(COLUMNS) <= set(table.columns)
    assert (table["torque_source"] == "text").all() and (table["torque_scale"] == 1.0).all()
    assert table["explanation"].str.len().min() > 200
    summary = (out / "summary.md").read_text()
    assert "made by: `studies.adams_scenarios`" in summary
    for _, row in table.iterrows():  # each physical distance is in the table next to the section
        assert f"| {row['section']} | {row['label']} | {row['physical_distance_in']:.0f} |" in summary


def test_provenance_is_in_the_parquet_footer(quick_run):
    _, out, _ = quick_run
    record = read_provenance(out / "adams_scenarios.parquet")
    assert record["made_by"] == "studies.adams_scenarios"
    assert record["model_variant"] == "physical" and record["integrator"] == "rk4"
    assert record["arguments"]["quick"] is True and record["arguments"]["drive"] == "torque"
    assert record["arguments"]["runs"] == list(adams_scenarios.QUICK_KEYS)


def _same(value, expected):
    return (expected is None and pd.isna(value)) or value == expected


def test_each_rows_thesis_figures_are_adams_runs(quick_run):
    _, _, table = quick_run
    for key, row in table.iterrows():
        run = adams_runs.by_key(key)
        assert row["section"] == run.section
        assert _same(row["thesis_distance_in"], run.distance_in)
        assert _same(row["thesis_axle_speed_rpm"], run.axle_speed_rpm)
        assert row["thesis_outcome"] == run.outcome
        overturn = next((r.value for r in run.reported if r.quantity == "overturn_axle_speed_rpm"), None)
        assert _same(row["thesis_overturn_axle_speed_rpm"], overturn)
        assert row["peak_torque_left_in_lbf"] == max(run.left_torque_in_lbf)
        if run.distance_in is not None:
            assert row["distance_difference_in"] == pytest.approx(row["physical_distance_in"] - run.distance_in)


def test_the_ramp_run_travels_less_than_the_same_torque_on_flat_ground(quick_run):
    _, _, table = quick_run
    flat, ramp = adams_runs.by_key("straight_accelerating"), adams_runs.by_key("ramp_accelerating")
    assert (flat.times_s, flat.left_torque_in_lbf, flat.right_torque_in_lbf) == (
        ramp.times_s, ramp.left_torque_in_lbf, ramp.right_torque_in_lbf)
    assert ramp.terrain.grade_deg == 2.0 and flat.terrain.kind == "flat"
    on_flat, on_ramp = table.loc["straight_accelerating"], table.loc["ramp_accelerating"]
    assert on_ramp["physical_displacement_in"] < on_flat["physical_displacement_in"] - 50.0
    assert on_ramp["physical_distance_in"] < on_flat["physical_distance_in"]


def test_g_rises_while_the_straight_bump_is_crossed(quick_run):
    _, _, table = quick_run
    bump = table.loc["straight_bump"]
    height = adams_runs.by_key("straight_bump").terrain.height_in
    # G rises by a good part of the bump's height while the tires are on it, and not at all on flat ground
    assert 0.4 * height < bump["physical_max_g_rise_in"] < 1.5 * height
    assert table.loc["straight_accelerating", "physical_max_g_rise_in"] < 0.05
    # the tires bounce off the bump (a tire lifts) and G's highest point comes after the 1 s torque ramp
    assert bump["physical_status"] == "lifted" and bump["physical_max_g_rise_time_s"] > 1.0


def test_the_bump_is_a_plank_whose_near_edge_is_the_assumed_distance_ahead_of_g():
    for key in ("straight_bump", "oblique_bump"):
        run = adams_runs.by_key(key)
        (plank,) = adams_scenarios.terrain_of(run).planks
        assert (plank.height_in, plank.width_in, plank.angle_deg) == (
            run.terrain.height_in, run.terrain.width_in, run.terrain.angle_deg)
        near_edge = plank.x_in - 0.5 * plank.width_in / math.cos(math.radians(plank.angle_deg))
        assert near_edge - adams_scenarios.DEFAULTS["cg_x_in"] == pytest.approx(run.terrain.start_x_in)


def test_the_raised_cg_gets_a_hull_that_encloses_it():
    overrides = adams_scenarios.vehicle_overrides(adams_runs.by_key("circle_flat_raised_cg"))
    assert overrides["cg_z_in"] == -15.0 and overrides["hull_top_z_in"] == -17.0
    vehicle_parameters(overrides, "raised CG", "physical")  # accepted by the variant
    with pytest.raises(ValueError):
        vehicle_parameters({"cg_z_in": -15.0}, "raised CG, default hull", "physical")


def test_the_lossless_bound_is_the_closed_form_for_a_ramp_and_hold():
    run = adams_runs.by_key("straight_constant_torque")  # 0 -> 11 lbf*in over 1 s, held to 6 s
    accel = 2 * 11.0 / 4.0 * adams_scenarios.G_C / 60.0
    expected = accel * (1 / 6 + 0.5 * 5 + 0.5 * 25)  # ramp: a t^3/6; hold: v(1) = a/2 for 5 s, plus a 5^2/2
    assert adams_scenarios.lossless_distance_bound_in(run) == pytest.approx(expected, rel=1e-6)
    assert adams_scenarios.torque_factor_for(run, 2 * expected) == pytest.approx(2.0)
    assert adams_scenarios.lossless_distance_bound_in(adams_runs.by_key("jturn")) is None
    assert np.isclose(adams_scenarios.LOADED_RADIUS_IN, 3.0)
