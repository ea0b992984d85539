"""Sweep specs of any model variant, on any terrain: the `model` setting, the `[terrain]`
section, option parameters given by their choices' names, and the results they write.

A sweep's row must be the rollout `simulate()` runs with the same inputs, bit for bit:
each chunk is an independent kernel batch of the same compiled kernel. Units: in, deg, s.
"""

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kernels.models import variant
from sweeper import Rollout, result_columns, rollout_table, run_sweep, simulate, sweep, sweep_spec
from sweeper.model.maneuvers import Plan
from sweeper.model.terrain import Heightfield, Terrain
from sweeper.sweeps.spec import read_spec
from sweeper.sweeps.storage import SweepFolderError, load_results

SHORT = Plan("short_turn", (0.0, 0.3, 0.6, 0.8), (0.0, 1.0, 1.0, 1.0), (0.0, 1.0, 0.2, 0.2),
             "0.8 s: accelerate, then turn right")
PHYSICAL_SHORT_TURN = """
[sweep]
model = "physical"
exit_at = "liftoff"

[[plans]]
name = "short_turn"
times_s = [0.0, 0.3, 0.6, 0.8]
left = [0.0, 1.0, 1.0, 1.0]
right = [0.0, 1.0, 0.2, 0.2]
"""
"""A physical spec's settings and SHORT as a spec plan, for the tests to add sections to."""
SUMMARY_COMPARED = ["status", "simulated_time_s", "final_x_in", "final_y_in", "final_roll_rad",
                    "max_abs_roll_deg", "first_liftoff_time_s"]


def _same_as_simulate(frame, model, terrain, plans=(SHORT,)):
    """Each results row equals simulate() of the rollout its input columns describe."""
    entry = variant(model)
    named = {plan.name: plan for plan in plans}
    rollouts = [Rollout(named.get(row.maneuver, row.maneuver), row.peak_throttle,
                        {name: getattr(row, name) for name in entry.param_names
                         if name != "terrain_heightfield"},
                        row.exit_at, model, row.integrator, terrain)
                for row in frame.itertuples()]
    expected = simulate(rollouts)
    for column in SUMMARY_COMPARED:
        pd.testing.assert_series_equal(frame[column].reset_index(drop=True), expected[column],
                                       check_names=False, check_dtype=False)


def test_a_physical_spec_on_a_cross_slope_sweeps_terrain_and_options_by_name(tmp_path):
    """`model = "physical"` with a `[terrain]` plane: every rollout stands on it unless an
    axis overrides the terrain's parameter, options are swept by their choices' names,
    the table's columns are the variant's, and each row is simulate()'s rollout."""
    (tmp_path / "spec.toml").write_text(PHYSICAL_SHORT_TURN + """
[terrain]
kind = "plane"
grade_deg = 2.0
cross_slope_deg = 6.0

[grid]
maneuver = ["short_turn"]
peak_throttle = [0.9, 1.2]
option_tire_shape = ["torus", "sphere"]

[rollouts]
rows = [
  { maneuver = "short_turn", peak_throttle = 1.0, terrain_cross_slope_deg = 12.0, option_hull_contact = "off" },
]
""")
    spec = read_spec(tmp_path / "spec.toml")
    assert spec.model == "physical" and spec.terrain == Terrain("plane", 2.0, 6.0)
    run_sweep(spec, tmp_path / "out", n_jobs=1, progress=False)
    frame, metadata = load_results(tmp_path / "out")
    assert list(frame.columns) == list(result_columns("physical"))
    assert (frame["model"] == "physical").all() and (frame["integrator"] == "rk4").all()
    assert metadata["spec"]["terrain"]["cross_slope_deg"] == 6.0
    assert metadata["option_choices"]["option_tire_shape"] == list(
        next(p for p in variant("physical").parameters if p.name == "option_tire_shape").choices)
    shapes = variant("physical").parameters
    codes = {p.name: p.choices for p in shapes if p.choices}
    grid_rows = frame.iloc[:4]
    assert sorted(grid_rows["option_tire_shape"].map(lambda c: codes["option_tire_shape"][int(c)])) == \
        ["sphere", "sphere", "torus", "torus"]
    assert (grid_rows["ground_slope_deg"] == 2.0).all() and (grid_rows["terrain_cross_slope_deg"] == 6.0).all()
    row = frame.iloc[4]
    assert row["terrain_cross_slope_deg"] == 12.0 and row["ground_slope_deg"] == 2.0
    assert codes["option_hull_contact"][int(row["option_hull_contact"])] == "off"
    _same_as_simulate(frame, "physical", None)
    # the slope is felt: the same grid on flat ground ends elsewhere
    flat = sweep(grid={"maneuver": [SHORT], "peak_throttle": [0.9], "option_tire_shape": ["torus"]},
                 model="physical", exit_at="liftoff", n_jobs=1, progress=False)
    slope = frame[(frame["peak_throttle"] == 0.9) & (frame["option_tire_shape"] == codes[
        "option_tire_shape"].index("torus"))]
    assert abs(flat["final_y_in"].iloc[0] - slope["final_y_in"].iloc[0]) > 0.01


def _plane_heightfield(grade_deg, cross_deg, lift_in=0.0):
    xs, ys = np.arange(-100.0, 601.0, 4.0), np.arange(-300.0, 301.0, 4.0)
    x, y = np.meshgrid(xs, ys)
    heights = x * math.tan(math.radians(grade_deg)) + y * math.tan(math.radians(cross_deg)) + lift_in
    return Heightfield(heights, 4.0, xs[0], ys[0])


def _write_heightfield(path, field):
    n_y, n_x = field.heights_in.shape
    x, y = np.meshgrid(field.x0_in + field.spacing_in * np.arange(n_x),
                       field.y0_in + field.spacing_in * np.arange(n_y))
    frame = pd.DataFrame({"x_in": x.ravel(), "y_in": y.ravel(), "height_in": field.heights_in.ravel()})
    frame.to_csv(path, index=False)


def test_a_heightfield_spec_runs_its_grid_and_the_grid_is_part_of_the_specs_identity(tmp_path):
    """`[terrain] kind = "heightfield"` reads its file relative to the spec; the sweep's rows
    are simulate()'s on that heightfield; another grid (the same file name, other heights)
    is another spec, so a resume into the first folder is refused."""
    field = _plane_heightfield(1.0, 5.0)
    _write_heightfield(tmp_path / "ground.csv", field)
    text = PHYSICAL_SHORT_TURN + """
[terrain]
kind = "heightfield"
file = "ground.csv"

[grid]
maneuver = ["short_turn"]
peak_throttle = [0.9, 1.1]
"""
    (tmp_path / "spec.toml").write_text(text)
    spec = read_spec(tmp_path / "spec.toml")
    assert spec.terrain.heightfield == field
    run_sweep(spec, tmp_path / "out", n_jobs=1, progress=False)
    frame, metadata = load_results(tmp_path / "out")
    assert (frame["terrain_heightfield"] == 1.0).all()
    assert metadata["spec"]["terrain"]["heightfield"]["sha256"] == field.digest()
    _same_as_simulate(frame, "physical", Terrain("heightfield", heightfield=field))
    first = rollout_table(spec).digest
    _write_heightfield(tmp_path / "ground.csv", _plane_heightfield(1.0, 5.0, lift_in=0.5))
    moved = read_spec(tmp_path / "spec.toml")
    assert rollout_table(moved).digest != first
    with pytest.raises(SweepFolderError, match="holds results of another spec"):
        run_sweep(moved, tmp_path / "out", n_jobs=1, progress=False)


@pytest.mark.parametrize("model, section, grid, message", [
    ("thesis", '[terrain]\nkind = "plane"\ncross_slope_deg = 5.0\n', "",
     r"\[terrain\]: model 'thesis' has the listing's ground only .* needs model 'physical'"),
    ("physical", '[terrain]\nkind = "plane"\ncross_slope = 5.0\n', "",
     r"\[terrain\]: unknown field 'cross_slope'"),
    ("physical", '[terrain]\nkind = "plane"\ncross_slope_deg = 95.0\n', "",
     r"terrain field 'cross_slope_deg' must be in \(-90, 90\) deg, got 95.0"),
    ("physical", '[terrain]\nkind = "heightfield"\nfile = "nowhere.csv"\n', "",
     r"nowhere.csv"),
    ("physical", "", "terrain_heightfield = [1.0]\n",
     r"parameter 'terrain_heightfield' in the grid is set by the spec's \[terrain\]"),
    ("physical", "", 'option_tire_shape = ["donut"]\n',
     r"parameter 'option_tire_shape' must be one of sphere, .*got 'donut' \(grid axis 'option_tire_shape', "
     r"entry 0\)"),
    ("physical", "", "hull_top_z_in = [-12.0, -12.0]\n", r"grid axis 'hull_top_z_in' lists -12.0 twice"),
    ("thesis", "", 'option_tire_shape = ["torus"]\n', r"unknown parameter 'option_tire_shape' in the grid"),
    ("unicycle", "", "", r"unicycle"),
])
def test_bad_models_terrains_and_options_are_refused_in_one_line(tmp_path, model, section, grid, message):
    (tmp_path / "spec.toml").write_text(f'[sweep]\nmodel = "{model}"\n{section}\n[grid]\nmaneuver = ["jturn"]\n'
                                        f"peak_throttle = [0.8]\n{grid}")
    with pytest.raises(ValueError, match=message) as error:
        rollout_table(read_spec(tmp_path / "spec.toml"))
    assert "\n" not in str(error.value)


def test_python_specs_take_a_terrain_and_refuse_rollouts_of_another_model_or_ground():
    spec = sweep_spec(grid={"maneuver": ["jturn"], "peak_throttle": [0.8]}, model="physical",
                      terrain="plane,cross_slope_deg=4")
    table = rollout_table(spec)
    params = table.inputs(0, 1).params[0]
    assert params[variant("physical").param_names.index("terrain_cross_slope_deg")] == 4.0
    with pytest.raises(ValueError, match=r"rollout 0: a Rollout of model 'thesis' in a sweep of model 'physical'"):
        sweep_spec([Rollout("jturn", 0.8)], model="physical")
    with pytest.raises(ValueError, match=r"rollout 0: a Rollout with integrator 'euler' in a sweep with 'rk4'"):
        sweep_spec([Rollout("jturn", 0.8, model="physical", integrator="euler")], model="physical")
    sweep_spec([Rollout("jturn", 0.8, model="physical", integrator="euler")], model="physical", integrator="euler")
    with pytest.raises(ValueError, match=r"rollout 0: a Rollout with its own terrain"):
        sweep_spec([Rollout("jturn", 0.8, model="physical", terrain="plane,grade_deg=3")], model="physical")
    # rows given as records: a parameter one record sets keeps the terrain's value in the others
    spec = sweep_spec([{"maneuver": "jturn", "peak_throttle": 0.8},
                       {"maneuver": "jturn", "peak_throttle": 0.8, "terrain_cross_slope_deg": 9.0,
                        "option_tire_shape": "sphere"}],
                      model="physical", terrain=Terrain("plane", 0.0, 4.0))
    inputs = rollout_table(spec).inputs(0, 2)
    names = variant("physical").param_names
    cross = inputs.params[:, names.index("terrain_cross_slope_deg")]
    assert sorted(cross) == [4.0, 9.0]


def test_a_thesis_spec_keeps_its_digest_and_columns():
    """The thesis spec's identity did not move with the model-aware tables: a folder a
    thesis sweep wrote before resumes (this digest was computed by the thesis-only code
    of f17f6c1 for the same spec)."""
    spec = sweep_spec(grid={"maneuver": ["jturn"], "peak_throttle": [0.8, 0.9],
                            "cg_height_above_axle_in": [8.0, 10.0]})
    assert rollout_table(spec).digest == "6d925fac7b73647fb3fae0aee2608d1e9b7aa37bb49da47fa694c499bd714aea"
    records = sweep_spec([{"maneuver": "jturn", "peak_throttle": 0.8, "tire_stiffness_lbf_per_in": 20.0},
                          {"maneuver": "lane_change", "peak_throttle": 0.9}])
    assert rollout_table(records).digest == "9f47291c8d2e08c9740390c1c87994350cb0ffa31f5aaff4ed8edd5f02438883"
    assert result_columns("thesis") == result_columns()


def test_the_cross_slope_example_spec_builds_its_144_physical_rollouts():
    spec = read_spec(Path(__file__).resolve().parents[1] / "studies" / "cross_slope_sweep.toml")
    table = rollout_table(spec)
    assert (spec.model, table.integrator, table.n_rollouts) == ("physical", "rk4", 144)
    slopes = table.inputs(0, 144).params[:, variant("physical").param_names.index("terrain_cross_slope_deg")]
    assert sorted(set(slopes)) == [0.0, 5.0, 10.0, 15.0]
