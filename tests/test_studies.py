"""The studies run end to end on small grids and write readable tables and figures."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from studies import common, rollover_envelope, steady_circle_ssf, thesis_validation
from sweeper import Rollout, simulate
from sweeper.model.maneuvers import LISTING_PLANS
from sweeper.model.thesis_vehicle import thesis_defaults
from sweeper.model.vehicle import vehicle_parameters
from sweeper.sweeps.provenance import read_provenance

SMALL_GRID = ["--cg-heights", "8,14", "--stiffnesses", "10"]


@pytest.fixture(scope="module")
def envelope_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("envelope")
    code = rollover_envelope.main(["--out", str(out), "--quick", *SMALL_GRID])
    return code, out


def test_envelope_study_writes_readable_parquet(envelope_run):
    code, out = envelope_run
    assert code == 0
    envelope = pd.read_parquet(out / "envelope.parquet")
    probes = pd.read_parquet(out / "probes.parquet")
    # 2 models x 3 maneuvers x 2 CG heights x 1 stiffness, three events each
    assert len(envelope) == 36
    assert set(envelope["maneuver"]) == {"jturn", "lane_change", "circle"}
    assert set(envelope["event"]) == {"liftoff", "tipup", "overturn"}
    for name in ("cg_height_above_axle_in", "tire_stiffness_lbf_per_in", "critical_throttle",
                 "critical_commanded_axle_speed_rpm", "left_wheel_speed_at_liftoff_rpm",
                 "right_wheel_speed_at_liftoff_rpm", "forward_speed_at_liftoff_ips",
                 "lateral_accel_at_liftoff_g", "first_liftoff_tire", "outcome", "non_monotone"):
        assert name in envelope.columns
    found = envelope[envelope["outcome"] == "found"]
    assert len(found) > 0 and found["critical_throttle"].notna().all()
    assert envelope.loc[envelope["outcome"] != "found", "critical_throttle"].isna().all()
    no_event = envelope[envelope["outcome"] == "no_event"]
    assert no_event[["critical_throttle_low", "critical_throttle_high"]].isna().all().all()
    # the coarse scan (66 throttles per configuration at the study's 0.02) then one probe per open search a round
    assert rollover_envelope.DEFAULT_COARSE_STEP == 0.02
    assert int((probes["round"] == 0).sum()) == 2 * 6 * 66
    assert set(probes["exit_at"]) <= {"liftoff", "tipup", "overturn"}
    assert {"peak_throttle", "status", "first_liftoff_time_s", "liftoff_seen"} <= set(probes.columns)


def test_envelope_study_writes_the_figures(envelope_run):
    _, out = envelope_run
    names = {"critical_speed_vs_cg.png", "heatmap_jturn.png", "heatmap_lane_change.png", "heatmap_circle.png",
             "detail_path.png", "detail_throttle_wheels.png", "detail_tire_forces.png"}
    paths = [out / "figures" / "critical_speed_vs_cg_models.png"]
    for model in ("thesis", "physical"):  # one folder per model
        assert names == {p.name for p in (out / "figures" / model).iterdir()}
        paths += [out / "figures" / model / name for name in names]
    for path in paths:
        image = imread(path)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200
        assert image[..., :3].std() > 0.01  # not a blank canvas
    summary = (out / "summary.md").read_text()
    assert "wall time" in summary and "lane_change" in summary


def test_envelope_study_help_and_bad_input(capsys):
    with pytest.raises(SystemExit) as exit_info:
        rollover_envelope.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    assert "--quick" in text
    assert "axle speed = throttle x motor_no_load_speed_rpm, 500 rpm for the thesis vehicle" in text
    assert rollover_envelope.main(["--out", "unused", "--maneuvers", "figure_eight"]) == 2
    assert "unknown maneuver 'figure_eight'" in capsys.readouterr().err
    assert rollover_envelope.main(["--out", "unused", "--sweep", "wheel_color=1,2"]) == 2
    assert "unknown parameter 'wheel_color'" in capsys.readouterr().err
    # a physical-only parameter is refused with the thesis among the models, taken without it
    assert rollover_envelope.main(["--out", "unused", "--set", "option_rim_stop=0"]) == 2
    assert "unknown parameter 'option_rim_stop' (models thesis, physical)" in capsys.readouterr().err
    assert not Path("unused").exists()


def test_thesis_point_comes_from_the_thesis_vehicle():
    # the detail plots and the summary pick the configuration nearest the thesis vehicle
    assert common.THESIS_CG_HEIGHT_ABOVE_AXLE_IN == -thesis_defaults()["cg_z_in"] == 10.0
    assert common.THESIS_TIRE_STIFFNESS_LBF_PER_IN == thesis_defaults()["tire_stiffness_lbf_per_in"] == 10.0


def test_envelope_study_takes_a_user_plan_and_extra_sweeps(tmp_path):
    plan = tmp_path / "swerve.toml"
    plan.write_text('times_s = [0.0, 1.0, 3.0, 4.0]\nleft = [0, 1, 1, 1]\nright = [0, 1, 1, 0]\n')
    study = rollover_envelope.run_study(
        tmp_path / "out", [rollover_envelope.resolve_maneuver(str(plan))], (12.0,), (10.0,),
        sweeps={"tire_damping_lbf_s_per_in": (0.3, 1.0)}, throttle_range=(0.4, 1.2), out=open("/dev/null", "w"))
    assert set(study.envelope["maneuver"]) == {"swerve"}
    assert set(study.envelope["tire_damping_lbf_s_per_in"]) == {0.3, 1.0}
    assert set(study.envelope["model"]) == {"thesis", "physical"}
    figures = tmp_path / "out" / "figures"
    for name in ("thesis/critical_speed_vs_cg_tire_damping_lbf_s_per_in=0.3.png",
                 "physical/heatmap_swerve_tire_damping_lbf_s_per_in=1.png",
                 "critical_speed_vs_cg_models_tire_damping_lbf_s_per_in=0.3.png"):
        assert (figures / name).is_file()


@pytest.fixture(scope="module")
def validation_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    table = thesis_validation.run_validation(out, out=open("/dev/null", "w"))
    return table, out


def test_validation_writes_markdown_and_csv(validation_run):
    table, out = validation_run
    csv = pd.read_csv(out / "thesis_validation.csv")
    assert len(csv) == len(table) == 13
    assert set(csv.columns) >= {"statement", "thesis_value", "our_value", "agree", "why_not"}
    markdown = (out / "thesis_validation.md").read_text()
    assert markdown.count("\n| ") == len(table) + 1  # header and one line per statement
    # every disagreement says why, no agreement does
    assert (table.loc[~table["agree"], "why_not"].str.len() > 20).all()
    assert (table.loc[table["agree"], "why_not"] == "").all()


def test_validation_numbers_come_from_the_model(validation_run):
    table, _ = validation_run
    straight = simulate(Rollout("straight", 0.87)).iloc[0]
    distance = straight["final_x_in"] - (-10.125)
    row = table[table["source"] == "5.4.1.1"].iloc[0]
    assert row["our_value"].startswith(f"{distance:.1f} in")
    # change what the model said and the table follows: nothing is typed in
    evidence = thesis_validation.gather_evidence()
    runs = dict(evidence.runs)
    runs["lane_510"] = runs["lane_510"].copy()
    runs["lane_510"]["status"] = "finished"
    runs["straight"] = runs["straight"].copy()
    runs["straight"]["final_x_in"] = 901.0 - 10.125
    altered = thesis_validation.validation_table(dataclasses.replace(evidence, runs=runs))
    assert not altered[altered["thesis_value"] == "510 rpm: overturns"]["agree"].iloc[0]
    assert altered[altered["source"] == "5.4.1.1"]["agree"].iloc[0]
    assert altered[altered["source"] == "5.4.1.1"]["our_value"].iloc[0].startswith("901.0 in")


def test_validation_how_we_ran_it_follows_the_rollouts(validation_run, monkeypatch):
    table, out = validation_run
    how = dict(zip(table["thesis_value"], table["how_we_ran_it"]))
    for thesis_value, key in (("430 rpm: safe", "lane_430"), ("510 rpm: overturns", "lane_510"),
                              ("415 rpm: safe", "jturn_415"), ("530 rpm: overturns", "jturn_530")):
        assert f"at throttle {thesis_validation.ROLLOUTS[key].peak_throttle:g}" in how[thesis_value]
    assert "at the listing's speed 0.87;" in how["901 in"]
    assert "peak throttle x motor_no_load_speed_rpm (500 rpm)" in (out / "thesis_validation.md").read_text()
    # a different run, a different text: nothing about the runs is typed in
    evidence = thesis_validation.gather_evidence()
    monkeypatch.setitem(thesis_validation.ROLLOUTS, "lane_430", Rollout("lane_change", 0.8))
    monkeypatch.setitem(thesis_validation.ROLLOUTS, "jturn_530", Rollout("jturn", 1.1))
    altered = thesis_validation.validation_table(evidence)
    assert "plan03 (lane_change) at throttle 0.8" in set(altered["how_we_ran_it"])
    assert "plan02 (jturn) at throttle 1.1" in set(altered["how_we_ran_it"])


def test_rolling_resistance_explanation_quotes_the_listing_value(monkeypatch):
    why = thesis_validation._rolling_resistance_why(901.0, 850.0, 990.0)
    assert f"mu_rr = {thesis_defaults()['tire_rolling_resistance_coeff']:g})" in why
    monkeypatch.setattr(thesis_validation, "thesis_defaults",
                        lambda: {**thesis_defaults(), "tire_rolling_resistance_coeff": 0.05})
    assert "mu_rr = 0.05)" in thesis_validation._rolling_resistance_why(901.0, 850.0, 990.0)


def test_validation_reports_what_the_model_does_at_the_listing_comments(validation_run):
    table, _ = validation_run
    rows = table[table["source"] == "sixwh_throttle.m"]
    assert len(rows) == 4
    k20 = rows[rows["statement"].str.contains("k=20")].iloc[0]
    expected = simulate(Rollout("jturn", 1.0, {"tire_stiffness_lbf_per_in": 20.0})).iloc[0]
    lifted = "/".join(t for t in ("LF", "LM", "LA", "RF", "RM", "RA")
                      if np.isfinite(expected[f"liftoff_time_{t}_s"]))
    assert lifted in k20["our_value"]
    assert k20["agree"] == (expected["status"] == "lifted" and lifted == "RM/RA")


def test_ssf_study_compares_liftoff_with_the_static_factor(tmp_path):
    table, note = steady_circle_ssf.run_study(tmp_path, (4.0, 16.0), (40.0,), out=open("/dev/null", "w"))
    assert set(table["series"]) == {steady_circle_ssf.STEADY_SERIES, steady_circle_ssf.CIRCLE_SERIES}
    h = table["cg_height_above_axle_in"] + 4.0 - 60.0 / (6 * table["tire_stiffness_lbf_per_in"])
    np.testing.assert_allclose(table["static_stability_factor"], 16.0 / (2 * h))
    lifted = table[table["lifted"]]
    assert len(lifted) > 0
    # the rigid-body factor is an upper bound here: compliance and load transfer only lower it
    assert (lifted["lateral_accel_at_liftoff_g"] < lifted["static_stability_factor"]).all()
    assert "SSF" in note and "compliance" in note
    written = pd.read_parquet(tmp_path / "ssf.parquet")
    assert len(written) == len(table)
    assert imread(tmp_path / "figures" / "ssf_lateral_accel.png").shape[0] > 200
    assert note in (tmp_path / "ssf_summary.md").read_text()
    assert (table["tire_adhesion_coeff"] == thesis_defaults()["tire_adhesion_coeff"]).all()


def _flat_steady_rows(adhesion):
    """Steady-circle rows that lift no tire, SSF 1.2, lateral acceleration topping out at 0.45 g."""
    return pd.DataFrame({
        "series": steady_circle_ssf.STEADY_SERIES, "cg_height_above_axle_in": [4.0, 6.0],
        "tire_stiffness_lbf_per_in": 40.0, "static_stability_factor": 1.2, "tire_adhesion_coeff": adhesion,
        "lifted": False, "max_lateral_accel_g": 0.45, "min_turn_radius_in": 50.0, "final_turn_radius_in": 50.0})


def test_ssf_sliding_sentence_uses_each_rows_adhesion():
    # regression: the sentence used a fixed 0.8, whatever tire_adhesion_coeff the rows were run with
    assert "adhesion 0.8, the tires slide (at most 0.45 g)" in steady_circle_ssf.explain(_flat_steady_rows(0.8))
    assert "adhesion 0.5, the tires slide" in steady_circle_ssf.explain(_flat_steady_rows(0.5))
    assert "adhesion 0.5 to 0.8, the tires slide" in steady_circle_ssf.explain(_flat_steady_rows([0.5, 0.8]))
    # adhesion 0.4 is below the 0.45 g reached: the friction limit is not what stops the tipping
    assert "slide" not in steady_circle_ssf.explain(_flat_steady_rows(0.4))


def test_envelope_outputs_carry_their_provenance(envelope_run):
    _, out = envelope_run
    for name in ("envelope.parquet", "probes.parquet", "transitions.parquet"):
        record = read_provenance(out / name)
        assert record["made_by"] == "studies.rollover_envelope"
        assert record["model_variant"] == "thesis, physical" and record["integrator"] == "euler, rk4"
        assert record["arguments"]["models"] == {"thesis": "euler", "physical": "rk4"}
        assert record["dt_s"] == 0.001 and record["overturn_roll_deg"] == 90.0
        assert record["vehicle_defaults"]["thesis"] == thesis_defaults()
        assert record["vehicle_defaults"]["physical"]["hull_top_z_in"] == -12.0
        assert record["arguments"]["settle_s"] == rollover_envelope.DEFAULT_SETTLE_S
        assert record["arguments"]["grid"]["cg_height_above_axle_in"] == [8.0, 14.0]
        assert record["arguments"]["maneuvers"][0]["times_s"][-1] == 8.0  # jturn's 6 s + 2 s settle
        assert {"package_version", "git_commit", "git_tree_modified", "kernel_sources_digest",
                "created_utc"} <= set(record)
        assert set(record["versions"]) >= {"numba", "numpy", "pandas", "pyarrow", "matplotlib"}
    summary = (out / "summary.md").read_text()
    head = summary[:summary.index("- configurations")]
    assert "made by: `studies.rollover_envelope`" in head and "integrator euler, rk4, dt 0.001 s" in head
    assert "numba " in head and "settle_s = 2.0" in head
    manifest = json.loads((out / "_study.json").read_text())
    assert manifest["study"] == "studies.rollover_envelope"
    assert sorted(manifest["files"]) == sorted(str(p.relative_to(out)) for p in out.rglob("*")
                                               if p.is_file() and p.name != "_study.json")


def test_envelope_summary_names_the_settle_phase_guarantee_and_interruptions(envelope_run):
    _, out = envelope_run
    summary = (out / "summary.md").read_text()
    assert "jturn (6 s plan + 2 s settle (throttle held))" in summary
    assert "settle phase: 2 s, throttle held. In the listing's plans" in summary
    assert "Guarantee: no window of throttles showing the event wider than the step (0.02 throttle, 10 rpm)" in summary
    assert "### Non-monotone searches" in summary
    probes = pd.read_parquet(out / "probes.parquet")
    jturn = probes[probes["maneuver"] == "jturn"]
    assert jturn["simulated_time_s"].max() == pytest.approx(8.0, abs=0.002)  # the settle phase ran


def test_non_monotone_table_says_what_interrupted_each_end():
    envelope = pd.DataFrame({"configuration_id": [0, 1], "model": "thesis", "maneuver": "jturn",
                             "cg_height_above_axle_in": [14.0, 8.0],
                             "tire_stiffness_lbf_per_in": 40.0, "event": "overturn", "non_monotone": [True, False],
                             "interrupted_by": ["pitchover", None],
                             "critical_commanded_axle_speed_rpm": [380.0, 700.0]})
    transitions = pd.DataFrame({"configuration_id": [0, 0], "event": "overturn", "kind": ["onset", "end"],
                                "axle_speed_below_rpm": [379.5, 400.0], "axle_speed_above_rpm": [380.5, 450.0],
                                "status_without_event": ["plan end", "pitchover"]})
    text = rollover_envelope.non_monotone_text(envelope, transitions)
    assert "| thesis | jturn | 14 | 40 | overturn | 380 | onset 379.5-380.5; end 400.0-450.0 | pitchover |" in text
    assert "| 8 |" not in text


def test_envelope_heatmaps_share_one_colour_scale():
    envelope = pd.DataFrame({"maneuver": ["a", "b"], "critical_commanded_axle_speed_rpm": [300.0, 600.0]})
    assert rollover_envelope._rpm_range(envelope) == (300.0, 600.0)


def test_detail_runs_are_apart_and_include_the_thesis_speeds(envelope_run):
    _, out = envelope_run
    envelope = pd.read_parquet(out / "envelope.parquet")
    inputs = envelope.drop_duplicates("configuration_id").sort_values("configuration_id")
    assert list(inputs["configuration_id"]) == list(range(12))  # unique across the models
    configurations = [common.Configuration(row["maneuver"], {
        name: row[name] for name in ("cg_height_above_axle_in", "tire_stiffness_lbf_per_in", "hull_top_z_in")
        if pd.notna(row[name])}) for _, row in inputs.iterrows()]
    for model in ("thesis", "physical"):
        detail = rollover_envelope._detail_runs(envelope, configurations, "lane_change", model)
        assert {run["rollout"].model for run in detail["runs"]} == {model}
        rpm = sorted(run["throttle"] * 500.0 for run in detail["runs"])
        assert min(np.diff(rpm)) >= rollover_envelope.DETAIL_MIN_SEPARATION_RPM
        labels = " ".join(run["label"] for run in detail["runs"])
        assert "thesis's safe speed: 430.0 rpm" in labels and "thesis's overturn speed: 510.0 rpm" in labels


def test_study_refuses_a_folder_with_files_it_did_not_write(tmp_path, capsys):
    (tmp_path / "part-000000000000-000000000016.parquet").write_bytes(b"a sweep's part")
    (tmp_path / "_sweep.json").write_text("{}")
    assert rollover_envelope.main(["--out", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds '_sweep.json' and 1 more, which studies.rollover_envelope did not write" \
        in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["_sweep.json", "part-000000000000-000000000016.parquet"]


def test_study_refuses_another_studys_folder_and_a_file(envelope_run, tmp_path, capsys):
    _, out = envelope_run
    assert thesis_validation.main(["--out", str(out)]) == 2
    assert "holds the outputs of 'studies.rollover_envelope', not 'studies.thesis_validation'" in \
        capsys.readouterr().err
    a_file = tmp_path / "results.txt"
    a_file.write_text("mine")
    for main in (rollover_envelope.main, thesis_validation.main, steady_circle_ssf.main):
        assert main(["--out", str(a_file)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "is a file, not a folder" in err
        assert main(["--out", str(a_file / "sub")]) == 2
        assert "cannot create the folder" in capsys.readouterr().err
    assert a_file.read_text() == "mine"


def test_rerun_replaces_its_own_outputs_and_leaves_no_stale_file(tmp_path):
    first = common.StudyFolder(tmp_path, "studies.x", {"a": 1})
    first.path("table.parquet").write_text("1")
    first.path("figures/old_facet.png").write_text("1")
    again = common.StudyFolder(tmp_path, "studies.x", {"a": 2})
    assert (tmp_path / "figures" / "old_facet.png").is_file()  # nothing deleted before the first output
    again.path("table.parquet").write_text("2")
    assert not (tmp_path / "figures").exists()
    assert (tmp_path / "table.parquet").read_text() == "2"
    assert json.loads((tmp_path / "_study.json").read_text()) == {
        "study": "studies.x", "files": ["table.parquet"], "provenance": {"a": 2}}
    # a run that stopped half-way: its listed outputs are still its own
    again.path("figures/half.png")
    common.StudyFolder(tmp_path, "studies.x", {}).path("table.parquet")
    assert not (tmp_path / "figures").exists()


def test_bad_grid_values_are_one_line_naming_the_option(capsys):
    for main in (rollover_envelope.main, steady_circle_ssf.main):
        assert main(["--out", "unused", "--cg-heights", "20:0:2"]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1
        assert "--cg-heights: 'start:stop:step' needs step > 0 and stop >= start, got '20:0:2'" in err
        assert "parse_values" not in err
        assert main(["--out", "unused", "--stiffnesses", "1,x"]) == 2
        assert "--stiffnesses: expected 'start:stop:step' or a comma list" in capsys.readouterr().err
    assert rollover_envelope.main(["--out", "unused", "--settle", "-1"]) == 2
    assert "settle_s must be" in capsys.readouterr().err
    assert rollover_envelope.main(["--out", "unused", "--events", "liftoff,wheelie"]) == 2
    assert "events must be" in capsys.readouterr().err
    assert not Path("unused").exists()


def test_thesis_validation_keeps_the_listings_plans():
    for rollout in thesis_validation.ROLLOUTS.values():
        plan = rollout.plan
        assert plan.settle_s == 0
        if plan.name in LISTING_PLANS:
            assert plan == LISTING_PLANS[plan.name]
    for configuration in thesis_validation.SEARCHES.values():
        assert configuration.plan == LISTING_PLANS[configuration.plan.name]


def test_validation_and_ssf_outputs_carry_their_provenance(validation_run, tmp_path):
    _, out = validation_run
    manifest = json.loads((out / "_study.json").read_text())
    assert manifest["provenance"]["made_by"] == "studies.thesis_validation"
    assert set(manifest["files"]) == {"thesis_validation.md", "thesis_validation.csv"}
    assert "- made by: `studies.thesis_validation`" in (out / "thesis_validation.md").read_text()
    steady_circle_ssf.run_study(tmp_path, (4.0,), (40.0,), out=open("/dev/null", "w"))
    record = read_provenance(tmp_path / "ssf.parquet")
    assert record["made_by"] == "studies.steady_circle_ssf"
    assert record["arguments"]["cg_heights_in"] == [4.0]
    assert "- made by: `studies.steady_circle_ssf`" in (tmp_path / "ssf_summary.md").read_text()


def test_detail_runs_leave_out_a_run_too_close_to_another():
    # lift-off just above the thesis's safe 430 rpm: that run would lie on top of the 430 rpm one
    envelope = pd.DataFrame({
        "configuration_id": [0, 0], "maneuver": "lane_change", "event": ["liftoff", "overturn"],
        "outcome": "found", "cg_height_above_axle_in": 10.0, "tire_stiffness_lbf_per_in": 10.0,
        "critical_throttle": [0.862, 0.95], "critical_throttle_low": [0.861, 0.949],
        "critical_throttle_high": [0.863, 0.951], "critical_commanded_axle_speed_rpm": [431.0, 475.0]})
    detail = rollover_envelope._detail_runs(envelope, [common.Configuration("lane_change")], "lane_change")
    labels = [run["label"].split(":")[0] for run in detail["runs"]]
    assert labels == ["thesis's safe speed", "just above overturn", "thesis's overturn speed"]


def _rpm_text(envelope, model, maneuver, event):
    row = envelope[(envelope["model"] == model) & (envelope["maneuver"] == maneuver)
                   & (envelope["event"] == event)].iloc[0]
    return common.format_rpm(row["critical_commanded_axle_speed_rpm"]) + ("*" if row["non_monotone"] else "")


def test_envelope_study_writes_both_models_rows(envelope_run):
    _, out = envelope_run
    for name in ("envelope.parquet", "probes.parquet", "transitions.parquet"):
        table = pd.read_parquet(out / name)
        assert list(table.columns[:3]) == ["configuration_id", "model", "integrator"]
        assert set(zip(table["model"], table["integrator"])) == {("thesis", "euler"), ("physical", "rk4")}
    envelope = pd.read_parquet(out / "envelope.parquet")
    assert envelope.groupby("model").size().to_dict() == {"thesis": 18, "physical": 18}
    assert envelope.groupby("model")["configuration_id"].nunique().to_dict() == {"thesis": 6, "physical": 6}
    # physical's hull top follows G up (CG 14 in: top 16 in above the axles); the thesis has no hull
    hull = envelope.groupby(["model", "cg_height_above_axle_in"])["hull_top_z_in"].first()
    assert hull[("physical", 8.0)] == -12.0 and hull[("physical", 14.0)] == -16.0
    assert envelope.loc[envelope["model"] == "thesis", "hull_top_z_in"].isna().all()
    # the models differ where the thesis model's tires bottom out: its overturns are not physical's
    probes = pd.read_parquet(out / "probes.parquet")
    thesis_min = probes.loc[probes["model"] == "thesis", "min_normal_force_LF_lbf"].min()
    physical_min = probes.loc[probes["model"] == "physical", "min_normal_force_LF_lbf"].min()
    assert thesis_min < 0.0 <= physical_min  # the listing's force turns down; the unilateral tire's never does
    attribution = pd.read_parquet(out / "attribution.parquet")
    assert set(attribution["model"]) == {"physical"}
    assert "every option" in set(attribution["options_at_listing"])
    assert "option_hull_contact = off" in set(attribution["options_at_listing"])


def test_envelope_summary_sets_the_models_side_by_side(envelope_run):
    _, out = envelope_run
    summary = (out / "summary.md").read_text()
    envelope = pd.read_parquet(out / "envelope.parquet")
    section = summary[summary.index("### The models side by side: thesis, physical"):summary.index("### Non-monotone")]
    assert "CG 8 in above the axle, k = 10 lbf/in" in section  # of 8 and 14, the nearer to the thesis's 10
    near = envelope[envelope["cg_height_above_axle_in"] == 8.0]
    for maneuver in ("jturn", "lane_change", "circle"):
        for event, name in (("liftoff", "lift-off"), ("tipup", "tip-up"), ("overturn", "overturn")):
            cells = [_rpm_text(near, model, maneuver, event) for model in ("thesis", "physical")]
            assert f"| {maneuver} | {name} | {cells[0]} | {cells[1]} |" in section
        assert f"- **{maneuver}**: physical " in section
    for model in ("thesis", "physical"):
        odd = int(envelope.loc[envelope["model"] == model, "non_monotone"].sum())
        assert f"{model} {odd} of 18 (" in section
    # the thesis's stated speeds, each held against both models
    for maneuver, rpm in (("lane_change", 510), ("jturn", 530), ("lane_change", 430), ("jturn", 415)):
        line = next(line for line in section.splitlines() if line.startswith(f"| {maneuver} |")
                    and f"at {rpm} rpm (5.4." in line)
        assert line.count("**agrees**") + line.count("**disagrees**") == 2
    assert "`hull_top_z_in` = min(-12, -(h + 2)) in" in section
    assert "| every option |" in section and "| (thesis model) |" in section


def _comparison(hub_below_s=4.9, hull_s=4.5):
    """A Comparison of one maneuver, made up: thesis overturns at 494 rpm, physical at 648."""
    def rows(model, lift, over, odd=False):
        return {"model": model, "maneuver": "jturn", "event": ["liftoff", "overturn"], "outcome": "found",
                "critical_commanded_axle_speed_rpm": [lift, over], "non_monotone": [False, odd],
                "search_limit_axle_speed_rpm": 750.0, "cg_height_above_axle_in": 10.0,
                "tire_stiffness_lbf_per_in": 10.0}
    near = pd.concat([pd.DataFrame(rows("thesis", 440.0, 494.0)), pd.DataFrame(rows("physical", 423.0, 648.0, True))],
                     ignore_index=True)
    run = {"maneuver": "jturn", "commanded_axle_speed_rpm": 494.4, "status": "overturned", "overturn_time_s": 5.24,
           "max_abs_roll_deg": 90.0, "lowest_hub_height_in": -6.0, "hub_below_ground_tire": "LF",
           "hub_below_ground_time_s": hub_below_s, "normal_force_while_below_lbf": -39.0,
           "hull_contact_time_s": np.nan, "hull_contact_side": None}
    physical = {**run, "status": "lifted", "overturn_time_s": np.nan, "max_abs_roll_deg": 6.0,
                "lowest_hub_height_in": 1.4, "hub_below_ground_tire": None, "hub_below_ground_time_s": np.nan,
                "normal_force_while_below_lbf": np.nan, "hull_contact_time_s": hull_s, "hull_contact_side": "bottom"}
    evidence = pd.DataFrame([{"model": "thesis", **run}, {"model": "physical", **physical}])
    attribution = pd.DataFrame({
        "model": "physical", "maneuver": "jturn", "event": ["liftoff", "overturn"] * 2,
        "options_at_listing": ["option_hull_contact = off"] * 2 + ["every option"] * 2,
        "critical_commanded_axle_speed_rpm": [423.0, 537.0, 441.0, 494.0], "non_monotone": False})
    return rollover_envelope.Comparison(near, pd.DataFrame(), attribution, evidence)


def test_why_sentence_says_what_the_runs_measured():
    text = rollover_envelope.why_sentence(_comparison(), "physical", "jturn")
    assert text.startswith("physical overturns at 648 rpm (non-monotone), thesis overturns at 494 rpm: at 494.4 rpm")
    assert "LF hub passes below the ground at 4.90 s, 0.34 s before |roll| passes 90 deg" in text
    assert "its tire force then points down (to -39 lbf" in text
    assert "no hub comes closer than 1.4 in to the ground, the hull's bottom touches the ground at 4.50 s" in text
    assert "`option_hull_contact = off` moves physical's overturn most (to 537 rpm)" in text
    assert "with every option at the listing's it overturns at 494 rpm" in text
    assert "lift-off (423 vs 440 rpm) moves most with `every option`" not in text
    # other measurements, other words: nothing is typed in
    comparison = _comparison(hub_below_s=np.nan, hull_s=np.nan)
    comparison.evidence.loc[comparison.evidence["model"] == "thesis", "lowest_hub_height_in"] = 0.9
    text = rollover_envelope.why_sentence(comparison, "physical", "jturn")
    assert "below the ground" not in text and "hull" not in text.split("; set back")[0]
    assert "the thesis model no hub comes closer than 0.9 in to the ground and it overturns at 5.24 s" in text


def test_envelope_models_option_is_checked(capsys):
    assert rollover_envelope.main(["--out", "unused", "--models", "thesis,fancy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--models: unknown model 'fancy'; registered: thesis, physical, physical_euler_angles" in err
    assert rollover_envelope.main(["--out", "unused", "--models", ","]) == 2
    assert "--models: no model given" in capsys.readouterr().err
    assert not Path("unused").exists()


def test_hull_top_follows_a_raised_cg_for_physical(tmp_path, capsys):
    rule = rollover_envelope.model_overrides
    cg = "cg_height_above_axle_in"
    assert rule({cg: 18.0}, "physical")["hull_top_z_in"] == -20.0  # 2 in above G, as on the default vehicle
    assert rule({cg: 10.0}, "physical")["hull_top_z_in"] == -12.0
    assert rule({cg: 4.0}, "physical")["hull_top_z_in"] == -12.0  # never below the default top
    assert rule({cg: 18.0}, "thesis") == {cg: 18.0}
    assert rule({cg: 18.0, "hull_top_z_in": -30.0}, "physical")["hull_top_z_in"] == -30.0  # given: kept
    with pytest.raises(ValueError, match="the hull must enclose G"):
        vehicle_parameters({cg: 18.0}, model="physical")
    study = rollover_envelope.run_study(tmp_path / "cg18", ["jturn"], (18.0,), (10.0,), models=("physical",),
                                        throttle_range=(0.4, 1.0), coarse_step=0.1, events=("liftoff",),
                                        out=open("/dev/null", "w"))
    row = study.envelope.iloc[0]
    assert row["model"] == "physical" and row["hull_top_z_in"] == -20.0 and row["outcome"] == "found"
    summary = (tmp_path / "cg18" / "summary.md").read_text()
    assert "hull: top raised for CG heights 18 in (to -20 in)" in summary
    assert "The models side by side" not in summary  # one model: nothing to set beside it
    # a hull the user gives that does not enclose G is refused as before: one line
    assert rollover_envelope.main(["--out", str(tmp_path / "refused"), "--models", "physical", "--maneuvers", "jturn",
                                   "--cg-heights", "18", "--stiffnesses", "10", "--set", "hull_top_z_in=-12"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "the hull must enclose G: cg_z_in = -18 in" in err
    assert not (tmp_path / "refused").exists()
