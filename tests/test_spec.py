"""TOML sweep specs: the documented format, the example, the stable hash, each bad spec."""

from pathlib import Path

import pytest

from sweeper import load_results, read_spec, rollout_table
from sweeper.cli import main as cli_main

EXAMPLE = Path(__file__).resolve().parents[1] / "studies" / "example_sweep.toml"

SPEC = """
[sweep]
name = "hash-check"
dt_s = 0.001
exit_at = "liftoff"

[[plans]]
name = "cut"
times_s = [0.0, 0.2, 0.4]
left = [0.0, 1.0, 1.0]
right = [0.0, 1.0, 0.0]

[grid]
maneuver = ["cut", "jturn"]
peak_throttle = [0.8, 1.0]
tire_stiffness_lbf_per_in = [10.0, 20.0]

[rollouts]
rows = [
  { maneuver = "cut", peak_throttle = 0.9, tire_adhesion_coeff = 0.5 },
  { maneuver = "lane_change", peak_throttle = 1.02 },
]
"""

SAME_SPEC_REWRITTEN = """
# the same rollouts: keys, axis values and rows in another order, a chunk size, comments
[rollouts]
rows = [
  { peak_throttle = 1.02, maneuver = "lane_change" },
  { tire_adhesion_coeff = 0.5, peak_throttle = 0.9, maneuver = "cut" },
]

[grid]
tire_stiffness_lbf_per_in = [20.0, 10.0]
peak_throttle = [1.0, 0.8]
maneuver = ["jturn", { name = "cut", times_s = [0.0, 0.2, 0.4], left = [0.0, 1.0, 1.0], right = [0.0, 1.0, 0.0] }]

[sweep]
exit_at = "liftoff"
chunk_size = 3
name = "renamed"
"""


def write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_example_spec_parses_and_runs(tmp_path, capsys):
    spec = read_spec(EXAMPLE)
    table = rollout_table(spec)
    assert table.n_rollouts == 2 * 4 * 4 * 2 + 4 + 2
    assert cli_main(["run", str(EXAMPLE), "--out", str(tmp_path / "out"), "--jobs", "1", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    frame, metadata = load_results(tmp_path / "out")
    assert len(frame) == table.n_rollouts and metadata["spec_hash"] == table.digest
    assert set(frame["maneuver"]) == {"jturn", "quick_cut", "jturn_mirrored", "straight", "lane_change"}
    # the CSV rows and the inline rows: grid first, then the explicit rollouts, sorted
    explicit = frame.iloc[64:]
    assert explicit["maneuver"].tolist() == ["jturn_mirrored"] * 2 + ["lane_change"] * 2 + ["straight"] * 2
    assert explicit["ground_slope_deg"].tolist() == [2.0, 2.0, 0.0, 0.0, 2.0, 2.0]


def test_hash_depends_on_the_rollouts_not_on_how_the_spec_is_written(tmp_path):
    digest = rollout_table(read_spec(write(tmp_path, SPEC))).digest
    assert rollout_table(read_spec(write(tmp_path, SAME_SPEC_REWRITTEN, "b.toml"))).digest == digest
    other_dt = SPEC.replace("dt_s = 0.001", "dt_s = 0.0005")
    assert rollout_table(read_spec(write(tmp_path, other_dt, "c.toml"))).digest != digest
    other_value = SPEC.replace("peak_throttle = 0.9", "peak_throttle = 0.91")
    assert rollout_table(read_spec(write(tmp_path, other_value, "d.toml"))).digest != digest
    other_plan = SPEC.replace("right = [0.0, 1.0, 0.0]", "right = [0.0, 1.0, 0.1]")
    assert rollout_table(read_spec(write(tmp_path, other_plan, "e.toml"))).digest != digest


def test_csv_rows_are_read_relative_to_the_spec_and_named_by_line_in_errors(tmp_path):
    (tmp_path / "rows.csv").write_text("maneuver,peak_throttle,chassis_mass_lbm\n"
                                       "jturn,0.9,60\njturn,0.9,\njturn,0.9,-5\n")
    spec = read_spec(write(tmp_path, '[rollouts]\ncsv = "rows.csv"\n'))
    with pytest.raises(ValueError, match=r"row 1 of rows.csv \(line 3\), column 'chassis_mass_lbm': "
                                         r"must be finite, got nan; leave the column out"):
        rollout_table(spec)
    (tmp_path / "rows.csv").write_text("maneuver,peak_throttle,chassis_mass_lbm\njturn,0.9,60\njturn,0.9,-5\n")
    with pytest.raises(ValueError, match=r"'chassis_mass_lbm' must be > 0, got -5\.0 \(row 1 of rows.csv \(line 3\)\)"):
        rollout_table(read_spec(tmp_path / "spec.toml"))


def test_plans_may_come_from_plan_files(tmp_path):
    (tmp_path / "plans").mkdir()
    (tmp_path / "plans" / "swerve.csv").write_text("times_s,left,right\n0,0,0\n0.2,1,1\n0.4,1,0\n")
    spec = read_spec(write(tmp_path, '[[plans]]\nfile = "plans/swerve.csv"\n'
                                     '[grid]\nmaneuver = ["swerve"]\npeak_throttle = [0.9, 1.0]\n'))
    table = rollout_table(spec)
    assert table.n_rollouts == 2 and table.plans["swerve"].times_s == (0.0, 0.2, 0.4)
    with pytest.raises(ValueError, match=r"\[\[plans\]\] entry 0: no plan file .*nothere.toml"):
        read_spec(write(tmp_path, '[[plans]]\nfile = "nothere.toml"\n', "missing.toml"))


@pytest.mark.parametrize("text, message", [
    ("[sweep]\ndt = 0.001\n", r"unknown key 'dt' in \[sweep\]; known keys: name, description, model, integrator, dt_s"),
    ("[grid\n", r"is not valid TOML"),
    ("[sweep]\nexit_at = 'sometimes'\n", r"exit_at must be one of never, liftoff, overturn, pitchover, tipup, got 'sometimes'"),
    ("[sweep]\nchunk_size = 0\n", r"chunk_size must be an integer >= 1, got 0"),
    ("[sweep]\ndt_s = '1 ms'\n", r"dt_s must be a number, got '1 ms'"),
    ("[[plans]]\nname = 'p'\ntimes_s = [0.0, 1.0]\nleft = [0, 1]\n", r"\[\[plans\]\] entry 0: plan needs 'right'"),
    ("[[plans]]\nname = 'jturn'\ntimes_s = [0.0, 1.0]\nleft = [0, 1]\nright = [0, 1]\n"
     "[grid]\nmaneuver = ['jturn']\npeak_throttle = [0.9]\n", r"plan 'jturn' defined by the spec differs from the built-in"),
    ("[grid]\nmaneuver = [{name='p', times_s=[0.0, 1.0], left=[0, 1], right=[0, 1]}, "
     "{name='p', times_s=[0.0, 2.0], left=[0, 1], right=[0, 1]}]\npeak_throttle = [0.9]\n",
     r"plan 'p' is defined twice, differently"),
    ("[grid]\nmaneuver = [{name='p', times_s=[0.0, 1.0, 0.5], left=[0, 1, 1], right=[0, 1, 1]}]\npeak_throttle = [0.9]\n",
     r"plan 'p': times_s must increase"),
    ("[rollouts]\ncsv = 'missing.csv'\n", r"cannot read rollouts CSV .*missing.csv.*No such file"),
    ("[rollouts]\nrows = [{peak_throttle = 0.9}]\n", r"\[rollouts\] rows entry 0: needs a 'maneuver'"),
    ("[rollouts]\nrows = [{maneuver = 'jturn', peak_throttle = 0.9, k = 1.0}]\n",
     r"unknown parameter 'k' \(\[rollouts\] rows entry 0\); valid names: .*tire_radius_in"),
    ("[grid]\npeak_throttle = [0.9]\n", r"the grid needs a 'maneuver' axis"),
    ("[sweep]\nname = 'nothing'\n", r"the spec defines no rollouts"),
])
def test_each_bad_spec_is_one_clear_error_and_nothing_is_written(tmp_path, text, message, capsys):
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert cli_main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sweeper: error: ") and err.count("\n") == 1
    assert pytest.raises(ValueError, lambda: rollout_table(read_spec(path))).match(message)
    assert not out.exists()


@pytest.mark.parametrize("content, message", [
    (None, r"cannot read spec .*: No such file or directory"),
    (b"\xff\xfe[sweep]", r"is not UTF-8 text"),
])
def test_unreadable_spec_files(tmp_path, content, message):
    path = tmp_path / "spec.toml"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ValueError, match=message):
        read_spec(path)


def test_run_help_explains_every_option_with_an_example(capsys):
    with pytest.raises(SystemExit):
        cli_main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for option in ("--out", "--jobs", "--backend", "--scheduler", "--chunk-size", "--overwrite", "--quiet"):
        assert option in text
    assert "sweeper run studies/example_sweep.toml --out results/example" in text
    assert "e.g. tcp://" in text and "docs/sweep_spec.md" in text
