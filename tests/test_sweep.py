"""Sweeps in Python: the table a grid or a rollout list gives, its determinism, its bad inputs."""

import importlib
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from sweep_support import (
    SHORT_CUT,
    SMALL_GRID,
    SMALL_SETTINGS,
    assert_bit_identical,
    failing_compute,
    kill_at_second_chunk,
)

from sweeper import RESULT_COLUMNS, SUMMARY_COLUMNS, Rollout, simulate, sweep
from sweeper.model.vehicle import PARAM_NAMES
from sweeper.run.progress import SweepProgress
from sweeper.sweeps.chunks import ChunkFailed
from sweeper.sweeps.spec import sweep_spec
from sweeper.sweeps.storage import load_results
from sweeper.sweeps.sweeping import WorkerDied, chunk_ranges, run_sweep

DOCS = Path(__file__).resolve().parents[1] / "docs" / "sweep_spec.md"
sweep_module = importlib.import_module("sweeper.sweeps.sweeping")


@pytest.fixture(scope="module")
def reference():
    """The small grid run serially in one process: the table every other run must equal."""
    return sweep(grid=SMALL_GRID, n_jobs=1, chunk_size=16, **SMALL_SETTINGS)


def test_grid_gives_the_product_in_canonical_order_with_fixed_columns(reference):
    assert list(reference.columns) == list(RESULT_COLUMNS)
    assert list(reference.columns[4:7]) == ["model", "integrator", "dt_s"]
    assert list(reference.columns[7:7 + len(PARAM_NAMES)]) == list(PARAM_NAMES)
    assert len(reference) == 2 * 3 * 2 * 3
    assert reference["rollout_id"].tolist() == list(range(len(reference)))
    # sorted by maneuver name, then peak, then parameters in PARAM_NAMES order (cg_z before stiffness)
    key = reference[["maneuver", "peak_throttle", "cg_z_in", "tire_stiffness_lbf_per_in"]]
    assert key.equals(key.sort_values(list(key.columns), kind="stable").reset_index(drop=True))
    assert set(reference["cg_z_in"]) == {-8.0, -12.0}  # the alias, resolved
    assert set(reference["exit_at"]) == {"liftoff"}
    assert set(reference["status"]) <= {"finished", "lifted", "overturned", "diverged"}
    assert (reference["status"] == "lifted").any()


def test_results_equal_simulate_of_the_same_rollouts_bit_for_bit(reference):
    rollouts = [Rollout(SHORT_CUT if row.maneuver == "short_cut" else row.maneuver, row.peak_throttle,
                        {name: getattr(row, name) for name in PARAM_NAMES}, row.exit_at)
                for row in reference.itertuples()]
    expected = simulate(rollouts)
    for name in SUMMARY_COLUMNS:
        ours = reference[name].to_numpy()
        theirs = expected[name].to_numpy()
        if ours.dtype.kind == "f":
            assert np.array_equal(ours.view(np.int64), theirs.astype(np.float64).view(np.int64)), name
        else:
            assert [None if pd.isna(x) else x for x in ours] == [None if pd.isna(x) else x for x in theirs]


@pytest.mark.parametrize("n_jobs, chunk_size", [(2, 5), (2, None), (1, 36), (2, 1)])
def test_same_table_whatever_the_workers_and_chunk_size(reference, n_jobs, chunk_size):
    table = sweep(grid=SMALL_GRID, n_jobs=n_jobs, chunk_size=chunk_size, **SMALL_SETTINGS)
    assert_bit_identical(table, reference)


def test_same_table_whatever_the_order_of_rows_and_axis_values(reference):
    shuffled_grid = {key: list(reversed(values)) for key, values in reversed(list(SMALL_GRID.items()))}
    assert_bit_identical(sweep(grid=shuffled_grid, n_jobs=1, **SMALL_SETTINGS), reference)

    rows = reference[["maneuver", "peak_throttle", "cg_z_in", "tire_stiffness_lbf_per_in"]]
    shuffled = rows.sample(frac=1.0, random_state=7)
    assert not shuffled.index.equals(rows.index)
    from_rows = sweep(shuffled, n_jobs=2, chunk_size=7, **SMALL_SETTINGS)
    assert_bit_identical(from_rows, reference)


def test_rollout_objects_and_dicts_are_rollouts_too():
    rollouts = [Rollout(SHORT_CUT, 1.1, {"tire_stiffness_lbf_per_in": 20.0}),
                {"maneuver": "short_cut", "peak_throttle": 0.9}]
    table = sweep(rollouts, plans=(SHORT_CUT,), n_jobs=1)
    assert table["peak_throttle"].tolist() == [0.9, 1.1]
    assert table["tire_stiffness_lbf_per_in"].tolist() == [10.0, 20.0]


def test_a_diverging_vehicle_is_a_row_with_status_diverged():
    good = pd.DataFrame({"maneuver": ["short_cut"] * 3, "peak_throttle": [0.9, 1.0, 1.1],
                         "chassis_roll_inertia_lbm_in2": [965.0, 965.0, 965.0]})
    bad = pd.DataFrame({"maneuver": ["short_cut"], "peak_throttle": [1.0],
                        "chassis_roll_inertia_lbm_in2": [1e-6]})
    alone = sweep(good, plans=(SHORT_CUT,), n_jobs=1)
    mixed = sweep(pd.concat([bad, good]), plans=(SHORT_CUT,), n_jobs=1)
    diverged = mixed[mixed["chassis_roll_inertia_lbm_in2"] == 1e-6]
    assert diverged["status"].tolist() == ["diverged"]
    neighbours = mixed[mixed["chassis_roll_inertia_lbm_in2"] != 1e-6].drop(columns="rollout_id")
    assert_bit_identical(neighbours.reset_index(drop=True), alone.drop(columns="rollout_id"))


@pytest.mark.parametrize("kwargs, message", [
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": [0.9], "tire_stifness": [10.0]}},
     r"unknown parameter 'tire_stifness' in the grid; valid names: .*tire_stiffness_lbf_per_in"),
    ({"rollouts": pd.DataFrame({"maneuver": ["jturn"], "peak_throttle": [0.9], "mass": [1.0]})},
     r"unknown parameter 'mass' \(a column of the rollouts table\); valid names: .*chassis_mass_lbm"),
    ({"rollouts": pd.DataFrame({"maneuver": ["jturn"] * 3, "peak_throttle": [0.9] * 3,
                                "tire_damping_lbf_s_per_in": [0.3, 0.3, -0.1]})},
     r"parameter 'tire_damping_lbf_s_per_in' must be >= 0, got -0\.1 \(row 2 of the rollouts table\)"),
    ({"rollouts": pd.DataFrame({"maneuver": ["jturn"] * 2, "peak_throttle": [0.9, np.nan]})},
     r"row 1 of the rollouts table, column 'peak_throttle': must be finite, got nan"),
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": [0.9], "ground_slope_deg": [0.0, 95.0]}},
     r"'ground_slope_deg' must be in \(-90, 90\), got 95\.0 \(grid axis 'ground_slope_deg', entry 1\)"),
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": []}}, r"empty grid: axis 'peak_throttle' has no values"),
    ({"grid": {}}, r"the spec defines no rollouts"),
    ({"rollouts": pd.DataFrame({"maneuver": [], "peak_throttle": []})}, r"rollouts table is empty"),
    ({"grid": {"maneuver": ["jturn", "zigzag"], "peak_throttle": [0.9]}},
     r"unknown maneuver 'zigzag'; known: .*jturn.* \(grid axis 'maneuver', entry 1\)"),
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": [0.9, 0.9]}}, r"'peak_throttle' lists 0\.9 twice"),
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": [0.9], "cg_z_in": [-10.0],
               "cg_height_above_axle_in": [10.0]}}, r"'cg_z_in' and 'cg_height_above_axle_in' both set 'cg_z_in'"),
    ({"grid": {"maneuver": ["jturn"], "peak_throttle": [0.9]}, "dt_s": 0.0}, r"dt_s must be a finite number > 0"),
])
def test_bad_input_is_one_clear_error_and_nothing_is_written(tmp_path, kwargs, message):
    out = tmp_path / "results"
    with pytest.raises(ValueError, match=message):
        sweep(**kwargs, out=out, n_jobs=1)
    assert not out.exists()


def test_a_chunk_that_raises_is_named_and_completed_chunks_stay(tmp_path, monkeypatch, reference):
    monkeypatch.setattr(sweep_module, "compute_chunk", failing_compute)
    spec = sweep_spec(grid=SMALL_GRID, chunk_size=8, **SMALL_SETTINGS)
    with pytest.raises(ChunkFailed, match=r"chunk of rollouts 16\.\.23 failed: ValueError: dt_s .*"
                                          r"completed chunks are in"):
        run_sweep(spec, tmp_path, n_jobs=1)
    assert sorted(p.name for p in tmp_path.glob("part-*")) == [
        "part-000000000000-000000000008.parquet", "part-000000000008-000000000016.parquet"]


def test_a_dead_worker_is_reported_with_its_chunk_and_the_sweep_resumes(tmp_path, monkeypatch, reference):
    monkeypatch.setattr(sweep_module, "compute_chunk", kill_at_second_chunk)
    spec = sweep_spec(grid=SMALL_GRID, chunk_size=16, **SMALL_SETTINGS)
    with pytest.raises(WorkerDied, match=r"worker process died .* rollouts [0-9., ]*16\.\.31"):
        run_sweep(spec, tmp_path, n_jobs=2)
    done = {p.name for p in tmp_path.glob("part-*")}
    assert "part-000000000016-000000000032.parquet" not in done
    monkeypatch.undo()
    report = run_sweep(spec, tmp_path, n_jobs=2)
    rows_done = sum(int(name[18:30]) - int(name[5:17]) for name in done)
    assert (report.n_reused, report.n_computed) == (rows_done, 36 - rows_done)
    assert_bit_identical(load_results(tmp_path)[0], reference)


def test_chunks_are_cut_at_multiples_of_the_size():
    assert chunk_ranges([(0, 10)], 4) == [(0, 4), (4, 8), (8, 10)]
    assert chunk_ranges([(3, 9), (12, 13)], 4) == [(3, 4), (4, 8), (8, 9), (12, 13)]


def test_every_column_is_documented():
    text = DOCS.read_text()
    for name in RESULT_COLUMNS[:7] + tuple(SUMMARY_COLUMNS):
        pattern = re.sub(r"_(LF|LM|LA|RF|RM|RA)_", "_{LF", name)
        assert name in text or pattern.split("{")[0] + "{" in text, name


def test_progress_bar_shows_rollouts_done_rate_and_eta(capsys):
    with SweepProgress(1_000_000, 200_000, enabled=True) as bar:
        time.sleep(0.6)
        bar.advance(300_000)
    err = capsys.readouterr().err
    assert "500k/1.00M" in err and "rollouts/s" in err
    assert re.search(r"\[\d\d:\d\d<\d\d:\d\d", err)  # elapsed<remaining


def test_nothing_is_printed_when_stderr_is_not_a_terminal(capsys):
    sweep(grid={"maneuver": ["short_cut"], "peak_throttle": [0.9]}, plans=(SHORT_CUT,), n_jobs=1)
    assert capsys.readouterr() == ("", "")
